"""zmp bus tools: libzmp through ctypes, the bus contract of dbc/zmp.dbc,
manoeuvre replay, the closed-loop plant, plots and log decoding."""
from pathlib import Path as _Path


def _version() -> str:
    """The tree's VERSION (one source for the C library and the wheel), or the
    copy the wheel's build put into the package."""
    here = _Path(__file__).resolve().parent
    for p in (here.parents[1] / "VERSION", here / "VERSION"):
        if p.exists():
            return p.read_text().strip()
    from importlib.metadata import version
    return version("zmptools")


__version__ = _version()
