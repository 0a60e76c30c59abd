"""Figs. 6 and 12: one corrected and one uncorrected run over time."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..scenario import EXAMPLE

from ..csvdata import Cols


def fig_sim(on: Cols, off: Cols, preview: float, maneuver: int, path: Path) -> None:
    """Figs. 6 / 12: yZMP now and previewed (a) with and (b) without correction."""
    fig, axes = plt.subplots(2, 2, figsize=(8, 4.8), sharex=True,
                             gridspec_kw={"height_ratios": [2.2, 1]})
    ymax = 1.1 * max(np.nanmax(np.abs(c[k])) for c in (on, off) for k in ("yzmp_now", "yzmp_preview"))
    smax = 1.1 * max(np.nanmax(np.abs(np.degrees(c["steer_rad"]))) for c in (on, off))
    off_label = "(b) without correction" if maneuver == 1 else "(b) without the second correction"
    for col, (cols, label) in enumerate(((on, "(a) with correction"), (off, off_label))):
        t = cols["t_s"]
        ax = axes[0, col]
        ax.plot(t, cols["yzmp_now"], color="C0", label="current $y_{ZMP}$")
        ax.plot(t, cols["yzmp_preview"], color="C1", ls="--", label=f"previewed $y_{{ZMP}}(t+{preview:.2f})$")
        for s in (1, -1):
            ax.axhline(s, color="C3", lw=0.9)
        ax.set_ylim(-ymax, ymax)
        ax.set_title(label)
        states = np.asarray(cols["state"], dtype=str)
        trig = np.flatnonzero(states != "DRIVER")
        if trig.size and col == 0:
            t_star = t[trig[0]]
            for a_ in axes[:, col]:
                a_.axvline(t_star, color="0.4", ls=":", lw=0.9)
            ax.text(t_star, -0.92 * ymax, " t*", fontsize=8, color="0.3")
        axes[1, col].plot(t, np.degrees(cols["steer_rad"]), color="k")
        axes[1, col].set_ylim(-smax, smax)
        axes[1, col].set_xlabel("time (s)")
        ax.legend(loc="lower right" if np.nanmax(cols["yzmp_now"]) > -np.nanmin(cols["yzmp_now"])
                  else "upper right")
    axes[0, 0].set_ylabel("normalised $y_{ZMP}$")
    axes[1, 0].set_ylabel("steering δ (deg)")
    a, f = EXAMPLE
    fig.suptitle(f"Fig. {6 if maneuver == 1 else 12}: corrective steering #{maneuver}, "
                 f"{a:g}°, {f:g} Hz, T = {preview:.2f} s", y=1.0)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
