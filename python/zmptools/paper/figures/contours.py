"""Figs. 8, 14, 16 and 18: minimum preview contoured over amplitude x frequency."""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.contour import QuadContourSet

from ..csvdata import Grid
from .style import skid_line


def preview_levels(*grids: Grid) -> np.ndarray:
    """Contour levels every 0.05 s over the grids' found previews."""
    vals = np.concatenate([g.preview[np.isfinite(g.preview)] for g in grids] + [np.array([])])
    if vals.size == 0:
        return np.linspace(0, 1, 11)
    lo = math.floor(vals.min() / 0.05) * 0.05
    hi = math.ceil(vals.max() / 0.05) * 0.05 + 1e-9
    if hi - lo < 0.05:
        hi = lo + 0.05
    return np.arange(lo, hi + 0.025, 0.05)


def _fill_nearest(z: np.ndarray, where: np.ndarray) -> np.ndarray:
    """z with the cells `where` set to the nearest finite cell of their
    column (else row), so that filled contours run under an overlay."""
    out = z.copy()
    for i, j in zip(*np.nonzero(where)):
        for line, k in ((z[:, j], i), (z[i, :], j)):
            ok = np.flatnonzero(np.isfinite(line))
            if ok.size:
                out[i, j] = line[ok[np.argmin(np.abs(ok - k))]]
                break
    return out


def draw_contour(ax: Axes, g: Grid, levels: np.ndarray) -> QuadContourSet | None:
    """Filled contours of the min preview; the no-rollover zone grey and
    hatched, bounded where the uncorrected peak |yZMP| crosses 1 (interpolated
    like the contours, so no white seam between the two); not-preventable
    cells crossed.  Returns the filled contour set."""
    F, A = np.meshgrid(g.frequencies, g.amplitudes)
    nr = g.mask("no_rollover")
    Z = np.ma.masked_invalid(_fill_nearest(g.preview, nr) if nr.any() else g.preview)
    cs = None
    if np.count_nonzero(~Z.mask) >= 4:
        cs = ax.contourf(F, A, Z, levels=levels, cmap="viridis", extend="both", zorder=1)
        tenths = [lv for lv in levels if abs(lv * 10 - round(lv * 10)) < 1e-6]
        lines = ax.contour(F, A, Z, levels=tenths, colors="k", linewidths=0.6, zorder=2)
        ax.clabel(lines, fmt="%.1f", fontsize=6.5)
    if nr.any():
        pk = g.peak_uncorrected
        lo = float(np.nanmin(pk)) - 1.0
        ax.contourf(F, A, np.nan_to_num(pk, nan=2.0), levels=[lo, 1.0], colors=["0.88"],
                    hatches=["///"], zorder=3)
        ax.contour(F, A, np.nan_to_num(pk, nan=2.0), levels=[1.0], colors="0.3",
                   linewidths=0.8, zorder=3)
        ia, jf = np.nonzero(nr)
        ax.text(np.median(g.frequencies[jf]), np.median(g.amplitudes[ia]), "No rollover",
                ha="center", va="center", fontsize=8, zorder=5,
                bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="0.5", lw=0.5))
    npv = g.mask("not_preventable")
    if npv.any():
        ia, jf = np.nonzero(npv)
        ax.plot(g.frequencies[jf], g.amplitudes[ia], "x", color="C3", ms=4, mew=1.2, zorder=6,
                clip_on=False)
    skid_line(ax, bottom=True)
    ax.set(xlabel="steering frequency (Hz)", ylabel="steering amplitude (deg)")
    ax.set_xlim(g.frequencies[0], g.frequencies[-1])
    ax.set_ylim(g.amplitudes[0], g.amplitudes[-1])
    ax.grid(False)
    return cs


def fig_contours(panels: list[tuple[Grid, str]], title: str, path: Path) -> None:
    """Figs. 8 / 14 / 16 / 18: contours over amplitude x frequency, shared scale."""
    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(5.4 * n if n > 1 else 6.0, 4.0), squeeze=False,
                             sharey=True)
    levels = preview_levels(*(g for g, _ in panels))
    cs = None
    for ax, (g, sub) in zip(axes[0], panels):
        cs = draw_contour(ax, g, levels) or cs
        n_np = g.count("not_preventable")
        ax.set_title(sub + (f"  (red ×: {n_np} not preventable)" if n_np else ""))
    for ax in axes[0][1:]:
        ax.set_ylabel("")
    if cs is not None:
        cb = fig.colorbar(cs, ax=list(axes[0]), pad=0.02)
        cb.set_label("minimum preview time (s)")
    fig.suptitle(title)
    fig.savefig(path)
    plt.close(fig)
