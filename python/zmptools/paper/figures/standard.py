"""The standard tests (NHTSA fishhook, FMVSS 126 sine with dwell) over amplitude x speed."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..scenario import STANDARD_CASE
from .contours import preview_levels

from ..csvdata import Grid


def fig_standard(grids: dict[str, Grid], path: Path) -> None:
    """Minimum preview over amplitude x speed for the two standard tests,
    correction #1: no-rollover cells grey, not-preventable crosses."""
    fig, axes = plt.subplots(1, 2, figsize=(10.4, 4.0), sharey=True)
    levels = preview_levels(*grids.values())
    cs = None
    for ax, (name, g) in zip(axes, grids.items()):
        S, A = np.meshgrid(g.frequencies, g.amplitudes)
        Z = np.ma.masked_invalid(g.preview)
        if np.count_nonzero(~Z.mask) >= 4:
            cs = ax.contourf(S, A, Z, levels=levels, cmap="viridis", extend="both")
            tenths = [lv for lv in levels if abs(lv * 10 - round(lv * 10)) < 1e-6]
            ax.clabel(ax.contour(S, A, Z, levels=tenths, colors="k", linewidths=0.6),
                      fmt="%.1f", fontsize=6.5)
        nr = g.mask("no_rollover")
        if nr.any():
            ax.contourf(S, A, nr.astype(float), levels=[0.5, 1.5], colors=["0.88"], hatches=["///"])
        npv = g.mask("not_preventable")
        if npv.any():
            ia, js = np.nonzero(npv)
            ax.plot(g.frequencies[js], g.amplitudes[ia], "x", color="C3", ms=4, mew=1.2)
        ax.axvline(STANDARD_CASE, color="k", ls=":", lw=0.9)
        ax.set(xlabel="speed U (m/s)", title={"fishhook": "(a) NHTSA fishhook",
                                              "sine_dwell": "(b) FMVSS 126 sine with dwell"}[name])
        ax.grid(False)
    axes[0].set_ylabel("road-wheel amplitude (deg)")
    if cs is not None:
        fig.colorbar(cs, ax=list(axes), pad=0.02).set_label("minimum preview time (s)")
    fig.suptitle("Minimum preview, corrective steering #1, the standard tests (bank 0°; "
                 "grey: no rollover, dotted: 50 mph)")
    fig.savefig(path)
    plt.close(fig)
