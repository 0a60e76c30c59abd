"""Regenerate the figures of the paper's section 4 and a report beside its numbers.

Every number comes from the analysis CLI `zmp` (sweep, peaks, sim, bode,
info); this command only runs it, keeps its CSV output under OUT/data/, draws
the figures and writes REPORT.md beside the paper's numbers.

    PYTHONPATH=python .venv/bin/python -m zmptools.paper --out build/paper
    ... --cached      # redraw from OUT/data/ without running the CLI again
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Sequence

from .. import cli
from .. import paths
from .collect import collect
from .figures import make_figures
from .runner import CliError, Runner


def main(argv: list[str] | None = None) -> int:
    return cli.guard("zmptools.paper", _main, argv)


def _main(argv: Sequence[str] | None) -> int:
    p = cli.Parser(prog="zmptools.paper", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="build/paper", help="output directory (default %(default)s)")
    p.add_argument("--zmp", default=None, help="the zmp CLI (default build/bin/zmp of the tree)")
    p.add_argument("--root", default=None, help="source tree holding vehicles/ (default: this tree)")
    p.add_argument("--jobs", type=cli.number(1, 256, integer=True), default=None,
                   help="--jobs for every sweep, 1..256 (default: all cores)")
    p.add_argument("--cached", action="store_true", help="reuse OUT/data/ instead of running zmp")
    p.add_argument("--dpi", type=cli.number(10, 1200, integer=True), default=150,
                   help="figure resolution, 10..1200 (default %(default)s)")
    a = p.parse_args(argv)
    root = Path(a.root) if a.root else paths.PACKAGE.parents[1]   # the tree above python/zmptools
    zmp = str(Path(a.zmp).resolve()) if a.zmp else str(root / "build" / "bin" / "zmp")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if not a.cached and not os.access(zmp, os.X_OK):
        print(f"zmptools.paper: {zmp} not found; run `make` first", file=sys.stderr)
        return cli.USAGE_ERROR
    runner = Runner(zmp, out / "data", cached=a.cached, jobs=a.jobs, cwd=root)
    try:
        data = collect(runner, root)
    except (CliError, ValueError, OSError) as e:
        print(f"zmptools.paper: {e}", file=sys.stderr)
        return 1
    figs = make_figures(data, out, a.dpi)
    from . import report
    text = report.render(data, figs)
    (out / "REPORT.md").write_text(text)
    print(f"zmptools.paper: {len(figs)} figures and REPORT.md in {out}", file=sys.stderr)
    return 0
