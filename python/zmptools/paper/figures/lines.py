"""Figs. 7 and 13: minimum preview against frequency, a line per amplitude."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib import colors as mcolors

from ..csvdata import Grid
from .style import skid_line


def fig_lines(g: Grid, maneuver: int, title: str | None, path: Path) -> None:
    """Figs. 7 / 13: min preview against frequency, one line per amplitude."""
    fig, ax = plt.subplots(figsize=(6.2, 3.8))
    cmap = plt.get_cmap("viridis")
    absmax = np.max(np.abs(g.amplitudes))
    absmin = np.min(np.abs(g.amplitudes))
    norm = mcolors.Normalize(absmin, absmax)
    for i, a in enumerate(g.amplitudes):
        ax.plot(g.frequencies, g.preview[i], color=cmap(norm(abs(a))), lw=1)
    skid_line(ax)
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    cb = fig.colorbar(sm, ax=ax, pad=0.02)
    cb.set_label("|steering amplitude| (deg)")
    ax.set(xlabel="steering frequency (Hz)", ylabel="minimum preview time (s)",
           title=title or f"Fig. {7 if maneuver == 1 else 13}: minimum preview, corrective steering #{maneuver}")
    ax.set_xlim(g.frequencies[0], g.frequencies[-1])
    ax.set_ylim(bottom=0)
    fig.savefig(path)
    plt.close(fig)
