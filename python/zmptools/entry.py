"""The console scripts.  Each runs its tool's main(); a piece that is not
installed (an optional dependency, libzmp, the DBC) ends it with one line
that says what to install and exit status 2, never a traceback."""
from __future__ import annotations

import importlib
import sys

from .paths import MissingPiece

# Optional dependencies and the extra that brings each.
EXTRAS = {"vehiclemodels": "validate"}


def _install_hint(module: str) -> str:
    top = module.split(".")[0]
    if top in EXTRAS:
        return f"pip install 'zmptools[{EXTRAS[top]}]'"
    return f"pip install {top} (or reinstall zmptools with its dependencies)"


def _run(prog: str, module: str) -> int:
    try:
        main = importlib.import_module(f"zmptools.{module}").main
        rc: int = main()
        return rc
    except ModuleNotFoundError as e:
        print(f"{prog}: missing Python module '{e.name}': {_install_hint(e.name or '')}",
              file=sys.stderr)
    except MissingPiece as e:
        print(f"{prog}: {e}", file=sys.stderr)
    return 2


def replay() -> int:
    return _run("zmp-replay", "replay")


def plant() -> int:
    return _run("zmp-plant", "plant")


def plot() -> int:
    return _run("zmp-plot", "plot")


def decode() -> int:
    return _run("zmp-decode", "decode")


def paper() -> int:
    return _run("zmp-paper", "paper")


def validate() -> int:
    return _run("zmp-validate", "validate")


def bridge() -> int:
    return _run("zmp-bridge", "bridge")


def bind() -> int:
    return _run("zmp-bind", "bind")


def convert() -> int:
    return _run("zmp-convert", "convert")


def script() -> int:
    return _run("zmp-script", "script")
