"""Regenerate the figures of the paper's section 4 and a report beside its numbers.

Every number comes from the analysis CLI `zmp` (sweep, peaks, sim, bode,
info); this package only runs it, keeps its CSV output under OUT/data/, draws
the figures and writes REPORT.md beside the paper's numbers.

    PYTHONPATH=python .venv/bin/python -m zmptools.paper --out build/paper
    ... --cached      # redraw from OUT/data/ without running the CLI again

One module per job: scenario (the paper's cases and grids), runner (runs
`zmp`, keeps or reads back each output), csvdata (the CLI's CSV read back:
columns, the Grid), derived (results that take several runs), collect
(every run the figures and the report need, into Data), figures/ (one module
per figure family, make_figures draws them all), report (REPORT.md) and
command (the command line).  A new figure: a module in figures/, a line in
make_figures, a row in report.py if it has a number to compare.
"""
from .command import main

__all__ = ["main"]
