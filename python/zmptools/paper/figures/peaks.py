"""Figs. 5 and 11: peak |yZMP| against preview."""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..scenario import BAND, EXAMPLE

from ..csvdata import Cols


def fig_peaks(cols: Cols, min_preview: float, maneuver: int, sides: Cols | None, side: int,
              path: Path) -> None:
    """Figs. 5 / 11: peak |current yZMP| against preview, and the peak on
    each side, which shows which lift the preview has to prevent."""
    fig, ax = plt.subplots(figsize=(5.2, 3.4))
    x, y = cols["preview_s"], cols["peak_now"]
    ax.plot(x, y, "o-", ms=4, color="C0", alpha=0.45, lw=2.5,
            label="peak |current $y_{ZMP}$| (corrected run)")
    if sides is not None:
        drv, opp = ("peak_pos", "peak_neg") if side > 0 else ("peak_neg", "peak_pos")
        ax.plot(sides["preview_s"], sides[drv], color="C1", lw=1.2, ls="--",
                label="… on the driver's side")
        ax.plot(sides["preview_s"], sides[opp], color="k", lw=1.0, ls="-.",
                label="… on the opposite side")
    ax.axhspan(*BAND, color="C2", alpha=0.25, label="acceptance band 0.97–0.98")
    ax.axhline(1.0, color="C3", lw=1, label="wheel lift (1.0)")
    if math.isfinite(min_preview):
        k = np.argmin(np.abs(x - min_preview))
        ax.axvline(min_preview, color="k", ls=":", lw=1)
        ax.plot([x[k]], [y[k]], "s", color="k", ms=5)
        ax.annotate(f"T = {min_preview:.2f} s\npeak {y[k]:.3f}", (x[k], y[k]),
                    xytext=(12, 18), textcoords="offset points", fontsize=8,
                    arrowprops=dict(arrowstyle="->", lw=0.8))
    a, f = EXAMPLE
    ax.set(xlabel="preview time T (s)", ylabel="peak normalised $y_{ZMP}$",
           title=f"Fig. {5 if maneuver == 1 else 11}: corrective steering #{maneuver}, "
                 f"{a:g}°, {f:g} Hz")
    ax.legend(loc="upper right")
    fig.savefig(path)
    plt.close(fig)
