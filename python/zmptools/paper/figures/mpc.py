"""MPC against correction #1: intrusiveness and the minimum MPC horizon."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from ..csvdata import Cols, Grid


def ratio_map(fig: Any, ax: Any, f: np.ndarray, a: np.ndarray, ratio: np.ndarray,
              lift: tuple[np.ndarray, np.ndarray, str], label: str, title: str,
              vlim: tuple[float, float] = (0.0, 2.0)) -> None:
    """An intrusiveness ratio per cell over frequency x amplitude; lift =
    (frequencies, amplitudes, who) of the cells where who lifts a wheel."""
    sc = ax.scatter(f, a, c=ratio, cmap="RdYlGn_r", vmin=vlim[0], vmax=vlim[1], s=55, marker="s")
    if lift[0].size:
        ax.plot(lift[0], lift[1], "kx", ms=7, label=f"{lift[2]}: wheel lift")
        ax.legend(loc="lower right")
    fig.colorbar(sc, ax=ax, pad=0.02).set_label(label)
    ax.set(xlabel="steering frequency (Hz)", ylabel="steering amplitude (deg)", title=title)


def ratio_hist(ax: Any, rms: np.ndarray, peak: np.ndarray, bins: np.ndarray, xlabel: str,
               title: str) -> None:
    """The distributions of the RMS and the peak deviation's ratios."""
    ax.hist(rms, bins=bins, alpha=0.6, label="RMS deviation")
    ax.hist(peak, bins=bins, alpha=0.6, label="peak deviation")
    ax.axvline(1.0, color="k", lw=1)
    ax.set(xlabel=xlabel, ylabel="cells", title=title)
    ax.legend()


def fig_mpc(cmp: Cols, horizon: Grid, path: Path) -> None:
    """MPC against correction #1 at the same preview: (a) RMS deviation from
    the driver's steering, ratio MPC / #1 per cell; (b) the distributions of
    that ratio and of the peak deviation's; (c) the fewest MPC horizon steps
    that prevent lift."""
    fig, axes = plt.subplots(1, 3, figsize=(15.5, 4.2))
    a, f = cmp["amplitude_deg"], cmp["frequency_hz"]
    ratio = cmp["mpc_dev_rms_deg"] / cmp["c1_dev_rms_deg"]
    lifted = cmp["mpc_lift"] > 0.5
    ratio_map(fig, axes[0], f, a, ratio, (f[lifted], a[lifted], "MPC"),
              "RMS deviation, MPC / correction #1", "(a) intrusiveness at #1's min preview")
    pk_ratio = cmp["mpc_dev_peak_deg"] / cmp["c1_dev_peak_deg"]
    bins = np.linspace(0, max(2.0, float(np.nanmax([ratio.max(), pk_ratio.max()]))), 41)
    ratio_hist(axes[1], ratio, pk_ratio, bins, "MPC / correction #1",
               f"(b) distribution over {len(ratio)} cells")
    hz = np.ma.masked_invalid(horizon.preview)
    F, A = np.meshgrid(horizon.frequencies, horizon.amplitudes)
    pc = axes[2].pcolormesh(F, A, hz, cmap="viridis", shading="nearest")
    fig.colorbar(pc, ax=axes[2], pad=0.02).set_label("minimum MPC horizon (s)")
    axes[2].set(xlabel="steering frequency (Hz)", ylabel="steering amplitude (deg)",
                title="(c) minimum MPC horizon (grey: no rollover)")
    nr = horizon.mask("no_rollover")
    if nr.any():
        axes[2].pcolormesh(F, A, np.ma.masked_where(~nr, np.ones_like(hz)), cmap="Greys",
                           vmin=0, vmax=2.5, shading="nearest")
    for ax in axes[[0, 2]]:
        ax.grid(False)
    fig.suptitle("MPC (least intrusive steering, y_max 0.9) against correction #1 on the "
                 "paper's grid (every other cell; 26.8 m/s, bank 8°)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
