"""Fig. 17: minimum preview against the static stability factor."""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt

from ..csvdata import Cols, point_preview
from ..scenario import SPEED_CASE, WORST


def fig_ssf(ssf: dict[str, tuple[float, Cols]], path: Path) -> None:
    """Fig. 17: min preview against SSF for the three CG heights."""
    fig, ax = plt.subplots(figsize=(5.2, 3.4))
    names = sorted(ssf, key=lambda v: ssf[v][0])
    for freq, style in ((WORST[1], "o-"), (SPEED_CASE[1], "s--")):
        xs, ys = [], []
        for v in names:
            s, cols = ssf[v]
            t, st = point_preview(cols, WORST[0], freq)
            xs.append(s)
            ys.append(t if st == "found" else (0.0 if st == "no_rollover" else math.nan))
        ax.plot(xs, ys, style, ms=4, label=f"{WORST[0]:g}°, {freq:g} Hz")
        for x, y, v in zip(xs, ys, names):
            if math.isfinite(y) and freq == WORST[1]:
                ax.annotate(f"{v}: {y:.2f} s", (x, y), xytext=(5, 5), textcoords="offset points",
                            fontsize=7)
    ax.set(xlabel="static stability factor SSF = $T_r/2h$", ylabel="minimum preview time (s)",
           title="Fig. 17: preview against SSF (corrective steering #1)")
    ax.set_ylim(0, 1.2 * ax.get_ylim()[1])
    ax.set_xlim(ax.get_xlim()[0], ax.get_xlim()[1] + 0.08)
    ax.legend()
    fig.savefig(path)
    plt.close(fig)
