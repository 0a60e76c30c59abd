"""Braking against correction #1: the minimum preview each needs on the
paper's grid (the paper's question asked of braking) and the speed lost."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..csvdata import Cols, Grid


def brake_vs_c1(brake: Grid, c1: Grid) -> tuple[np.ndarray, np.ndarray]:
    """#1's minimum preview on the brake grid's cells (NaN unless found)
    and the difference brake - #1 where both find one."""
    t1 = np.full(brake.preview.shape, np.nan)
    for i, a in enumerate(brake.amplitudes):
        for j, f in enumerate(brake.frequencies):
            t, st = c1.at(float(a), float(f))
            if st == "found":
                t1[i, j] = t
    return t1, brake.preview - t1


def speed_lost(brake: Grid, cols: Cols) -> np.ndarray:
    """Speed lost (m/s) at braking's minimum preview, on the grid (NaN unless found)."""
    out = np.full(brake.preview.shape, np.nan)
    ia = np.searchsorted(brake.amplitudes, np.round(cols["amplitude_deg"], 6))
    jf = np.searchsorted(brake.frequencies, np.round(cols["frequency_hz"], 6))
    for k in range(ia.size):
        if str(cols["status"][k]) == "found":
            out[ia[k], jf[k]] = cols["speed_lost_mps"][k]
    return out


def fig_brake(brake: Grid, cols: Cols, c1: Grid, path: Path) -> None:
    """(a) braking's minimum preview (grey: no rollover, hatched: braking
    cannot prevent lift within 1.5 s, where #1 can); (b) the difference
    brake - #1 where both prevent lift; (c) the speed lost at the minimum."""
    fig, axes = plt.subplots(1, 3, figsize=(15.5, 4.2))
    F, A = np.meshgrid(brake.frequencies, brake.amplitudes)
    t1, diff = brake_vs_c1(brake, c1)
    pv = np.ma.masked_invalid(brake.preview)
    pc = axes[0].pcolormesh(F, A, pv, cmap="viridis", shading="nearest", vmin=0, vmax=1.5)
    fig.colorbar(pc, ax=axes[0], pad=0.02).set_label("minimum preview, braking (s)")
    nr = brake.mask("no_rollover")
    axes[0].pcolormesh(F, A, np.ma.masked_where(~nr, np.ones(nr.shape)), cmap="Greys",
                       vmin=0, vmax=3, shading="nearest")
    npv = brake.mask("not_preventable") & np.isfinite(t1)
    axes[0].pcolormesh(F, A, np.ma.masked_where(~npv, np.ones(npv.shape)), cmap="Reds",
                       vmin=0, vmax=4, shading="nearest")
    axes[0].set(xlabel="steering frequency (Hz)", ylabel="steering amplitude (deg)",
                title=f"(a) braking: {brake.count('found')} cells prevented (red: not)")
    d = diff[np.isfinite(diff)]
    if d.size:
        axes[1].hist(d, bins=np.arange(np.floor(d.min() * 50) / 50 - 0.01, d.max() + 0.03, 0.02))
    axes[1].axvline(0.0, color="k", lw=1)
    axes[1].set(xlabel="min preview, braking - correction #1 (s)", ylabel="cells",
                title=f"(b) where both prevent lift ({d.size} cells)")
    lost = np.ma.masked_invalid(speed_lost(brake, cols))
    pl = axes[2].pcolormesh(F, A, lost, cmap="magma", shading="nearest")
    fig.colorbar(pl, ax=axes[2], pad=0.02).set_label("speed lost U0 - U(t_end) (m/s)")
    axes[2].set(xlabel="steering frequency (Hz)", ylabel="steering amplitude (deg)",
                title="(c) speed lost at braking's minimum preview")
    fig.suptitle("Braking the outer front wheel against corrective steering #1 "
                 "(linear roll model, 26.8 m/s, bank 8°; friction circle ignored)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
