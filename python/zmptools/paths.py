"""Where the tools find what they did not bring in code: the DBC files, the
vehicle files and libzmp.

In order: the source tree this package sits in (a developer's checkout),
the copies inside the installed package (a wheel ships dbc/ and vehicles/
as package data, copied by its build from the tree: one source), then the
system's install (the zmp-tools Debian package, or `make install`).
Environment variables (ZMP_DBC, ZMP_LIB) still override, but nothing needs
them.
"""
from __future__ import annotations

from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
SYSTEM_DATA = (Path("/usr/local/share/zmp"), Path("/usr/share/zmp"))


class MissingPiece(FileNotFoundError):
    """Something the tool needs is not installed; the message says what to
    install, on one line."""


def repo_root() -> Path | None:
    """The source tree this package sits in (python/zmptools/..), if any."""
    root = PACKAGE.parents[1]
    return root if (root / "lib" / "include" / "zmp.h").exists() else None


def data_candidates(kind: str, name: str) -> list[Path]:
    """kind is the tree's directory (dbc, vehicles); the system layout keeps
    the DBC at share/zmp/NAME and the vehicles at share/zmp/vehicles/NAME."""
    cands = []
    root = repo_root()
    if root is not None:
        cands.append(root / kind / name)
    cands.append(PACKAGE / "data" / kind / name)
    sub = "" if kind == "dbc" else kind
    cands += [d / sub / name for d in SYSTEM_DATA]
    return cands


def find_data(kind: str, name: str, hint: str) -> str:
    """The first existing candidate, or MissingPiece naming what to do."""
    for c in data_candidates(kind, name):
        if c.exists():
            return str(c)
    raise MissingPiece(f"{kind}/{name} not found (not in the package, nor in "
                       f"/usr/share/zmp or /usr/local/share/zmp): {hint}")


def bundled_library() -> str | None:
    """The libzmp a platform wheel carries, built from the same sources as the
    struct mirrors of zmptools.lib."""
    found = sorted(PACKAGE.glob("_libzmp*.so"))
    return str(found[0]) if found else None
