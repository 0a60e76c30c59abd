"""brake+steer against steering alone (the MPC): the cells each prevents
and its minimum horizon, the steering it spares the driver at the same
horizon, and the speed that costs."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..csvdata import Cols, Grid
from .mpc import ratio_hist, ratio_map


def paired(bs: Cols, mpc: Cols) -> tuple[np.ndarray, np.ndarray]:
    """Row indices of the cells both comparisons ran, bs's and mpc's, joined
    by (amplitude, frequency)."""
    key = {(round(float(a), 6), round(float(f), 6)): k
           for k, (a, f) in enumerate(zip(mpc["amplitude_deg"], mpc["frequency_hz"]))}
    ib, im = [], []
    for k, (a, f) in enumerate(zip(bs["amplitude_deg"], bs["frequency_hz"])):
        j = key.get((round(float(a), 6), round(float(f), 6)))
        if j is not None:
            ib.append(k)
            im.append(j)
    return np.array(ib, dtype=int), np.array(im, dtype=int)


def intrusion_ratios(bs: Cols, mpc: Cols) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(bs rows, mpc rows, RMS ratio, peak ratio) of the steering deviation
    from the driver's, brake+steer / mpc at the same horizon, on the cells
    where both prevent lift."""
    ib, im = paired(bs, mpc)
    ok = (bs["bs_lift"][ib] < 0.5) & (mpc["mpc_lift"][im] < 0.5)
    ib, im = ib[ok], im[ok]
    with np.errstate(divide="ignore", invalid="ignore"):
        rms = bs["bs_dev_rms_deg"][ib] / mpc["mpc_dev_rms_deg"][im]
        pk = bs["bs_dev_peak_deg"][ib] / mpc["mpc_dev_peak_deg"][im]
    return ib, im, rms, pk


def fig_brake_steer(bs: Cols, mpc: Cols, bs_h: Grid, mpc_h: Grid, path: Path) -> None:
    """(a) brake+steer's minimum horizon less the MPC's (cells each prevents
    in the title); at #1's minimum preview T* (both MPCs at T* in their
    steps): (b) the RMS steering deviation, brake+steer / mpc; (c) the
    distributions of that ratio and of the peak deviation's; (d) the speed
    brake+steer loses."""
    fig, axes = plt.subplots(2, 2, figsize=(13.5, 8.6))
    ax = axes.ravel()
    F, A = np.meshgrid(bs_h.frequencies, bs_h.amplitudes)
    diff = np.ma.masked_invalid(bs_h.preview - mpc_h.preview)
    lim = max(0.02, float(np.nanmax(np.abs(diff.filled(np.nan)))) if diff.count() else 0.02)
    pc = ax[0].pcolormesh(F, A, diff, cmap="RdBu_r", vmin=-lim, vmax=lim, shading="nearest")
    fig.colorbar(pc, ax=ax[0], pad=0.02).set_label("min horizon, brake+steer − mpc (s)")
    nr = bs_h.mask("no_rollover")
    ax[0].pcolormesh(F, A, np.ma.masked_where(~nr, np.ones(nr.shape)), cmap="Greys",
                     vmin=0, vmax=3, shading="nearest")
    ax[0].set(xlabel="steering frequency (Hz)", ylabel="steering amplitude (deg)",
              title=f"(a) cells prevented: brake+steer {bs_h.count('found')}, "
                    f"mpc {mpc_h.count('found')} (grey: no rollover)")
    ib, im, rms, pk = intrusion_ratios(bs, mpc)
    a, f = bs["amplitude_deg"], bs["frequency_hz"]
    # centred on 1 (as intrusive as the MPC), wide enough for the cells' spread
    fin = rms[np.isfinite(rms)]
    w = max(0.05, float(np.max(np.abs(fin - 1.0)))) if fin.size else 1.0
    lifted = bs["bs_lift"] > 0.5
    ratio_map(fig, ax[1], f[ib], a[ib], rms, (f[lifted], a[lifted], "brake+steer"),
              "RMS steering deviation, brake+steer / mpc",
              "(b) steering intrusiveness at #1's min preview", (1 - w, 1 + w))
    finite = np.concatenate([rms[np.isfinite(rms)], pk[np.isfinite(pk)], [1.0]])
    bins = np.linspace(float(finite.min()) - 0.01, float(finite.max()) + 0.01, 41)
    ratio_hist(ax[2], rms[np.isfinite(rms)], pk[np.isfinite(pk)], bins, "brake+steer / mpc",
               f"(c) distribution over {rms.size} cells where both prevent lift")
    sl = ax[3].scatter(f, a, c=bs["bs_speed_lost_mps"], cmap="magma", s=55, marker="s")
    fig.colorbar(sl, ax=ax[3], pad=0.02).set_label("speed lost U0 − U(t_end) (m/s)")
    ax[3].set(xlabel="steering frequency (Hz)", ylabel="steering amplitude (deg)",
              title="(d) speed brake+steer loses at #1's min preview")
    for x in ax[[0, 1, 3]]:
        x.grid(False)
    fig.suptitle("brake+steer (the MPC with the brake force of one front wheel, ρ_b = 1) against "
                 "steering alone (mpc), y_max 0.9, on the paper's grid (every other cell; "
                 "26.8 m/s, bank 8°)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
