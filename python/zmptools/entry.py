"""The console scripts.  Each runs its tool's main(); a piece that is not
installed (an optional dependency, libzmp, the DBC) ends it with one line
that says what to install and exit status 2, never a traceback."""
from __future__ import annotations

import importlib
import sys
from typing import Callable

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


def _script(prog: str, module: str) -> Callable[[], int]:
    """The console script prog: zmptools.MODULE's main() under _run."""
    def run() -> int:
        return _run(prog, module)
    run.__name__ = module
    return run


# pyproject.toml's [project.scripts] names these.
replay = _script("zmp-replay", "replay")
plant = _script("zmp-plant", "plant")
plot = _script("zmp-plot", "plot")
decode = _script("zmp-decode", "decode")
paper = _script("zmp-paper", "paper")
validate = _script("zmp-validate", "validate")
bridge = _script("zmp-bridge", "bridge")
bind = _script("zmp-bind", "bind")
convert = _script("zmp-convert", "convert")
script = _script("zmp-script", "script")

