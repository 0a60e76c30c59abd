"""Fig. 15: minimum preview against speed."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..scenario import SPEED_CASE

from ..csvdata import Cols


def fig_speed(nolag: Cols, lag: Cols, path: Path) -> None:
    """Fig. 15: min preview against speed, with and without tire lag."""
    fig, ax = plt.subplots(figsize=(5.2, 3.4))
    for k, (cols, label, style) in enumerate(((nolag, "roll model", "o-"),
                                              (lag, "roll model with tire lag", "s--"))):
        ok = cols["status"] == "found"
        ax.plot(cols["speed_mps"][ok], cols["min_preview_s"][ok], style, ms=3.5, label=label)
        bad = cols["status"] == "not_preventable"
        if bad.any():
            ax.plot(cols["speed_mps"][bad], np.full(bad.sum(), 0.98), "x", color=f"C{k}", ms=6,
                    mew=1.5, transform=ax.get_xaxis_transform(), clip_on=False,
                    label=f"{label}: not preventable")
    ax.axvline(16, color="0.5", ls=":", lw=0.9)
    a, f = SPEED_CASE
    ax.set(xlabel="longitudinal speed U (m/s)", ylabel="minimum preview time (s)",
           title=f"Fig. 15: preview against speed ({a:g}°, {f:g} Hz, #1)")
    ax.legend()
    fig.savefig(path)
    plt.close(fig)
