"""zmp-validate contour: minimum preview over amplitude x frequency on
both models (the paper's Fig. 8(a)/(b)), its CSV and its figure."""
from __future__ import annotations

import csv
import math
import time
from pathlib import Path
from typing import TextIO

import numpy as np

from .. import lib as z
from .linear import LinearSearch
from .maneuver import up_slope_sign
from .mb_search import mb_min_preview
from .multibody import MbRunner
from .rows import fmt
from .settings import SPEED


# (amplitude, frequency) -> (linear status, multibody status, multibody runs,
# rate-clipped steps, passes at zero)
CellStatus = dict[tuple[float, float], tuple[str, str, int, int, int]]


def contour_grid(v: z.Vehicle, runner: MbRunner, amplitudes_deg: list[float], freqs: list[float],
                 log: TextIO | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, CellStatus, float]:
    ls = LinearSearch(v, runner.speed, runner.bank, runner.dt)
    gs = LinearSearch(v, runner.speed, runner.bank, runner.dt, kind=z.MODEL_ROLL_LAG)
    rate = runner.params.steering.v_max
    lin = np.full((len(amplitudes_deg), len(freqs)), np.nan)
    lag = np.full_like(lin, np.nan)
    mbg = np.full_like(lin, np.nan)
    status: CellStatus = {}
    t0 = time.perf_counter()
    for i, a in enumerate(amplitudes_deg):
        for j, f in enumerate(freqs):
            sa = math.radians(a) * up_slope_sign(runner.bank)
            lr = ls.cell(sa, f)
            gr = gs.cell(sa, f)
            mr = mb_min_preview(runner, sa, f, rate)
            if lr["status"] == "found":
                lin[i, j] = lr["min_preview"]
            if gr["status"] == "found":
                lag[i, j] = gr["min_preview"]
            if mr["status"] == "found":
                mbg[i, j] = mr["min_preview"]
            status[(a, f)] = (lr["status"], mr["status"], mr["simulations"], mr["clipped"],
                              int(mr["passes_at_zero"]))
            if log:
                print("  %5.2f deg %5.2f Hz  lin %-15s %5s  mb %-15s %5s  (%d mb runs, "
                      "%d steps rate-clipped)" % (
                          a, f, lr["status"], fmt(lin[i, j], ".2f"), mr["status"],
                          fmt(mbg[i, j], ".2f"), mr["simulations"], mr["clipped"]),
                      file=log, flush=True)
    return lin, lag, mbg, status, time.perf_counter() - t0



def write_contour_csv(path: Path, amps: list[float], freqs: list[float], lin: np.ndarray,
                      lag: np.ndarray, mbg: np.ndarray, status: CellStatus) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["amplitude_deg", "frequency_hz", "lin_min_preview_s", "lin_status",
                    "mb_min_preview_s", "mb_status", "mb_runs", "mb_rate_clipped_steps",
                    "mb_passes_at_zero", "lin_lag_min_preview_s"])
        for i, a in enumerate(amps):
            for j, fr in enumerate(freqs):
                s = status[(a, fr)]
                w.writerow(["%g" % a, "%g" % round(fr, 6), fmt(lin[i, j], ".2f"), s[0],
                            fmt(mbg[i, j], ".2f"),
                            s[1], s[2], s[3], s[4], fmt(lag[i, j], ".2f")])


def draw_contours(amps: np.ndarray, freqs: np.ndarray, lin: np.ndarray, mbg: np.ndarray,
                  path: Path, title_extra: str = "", clip: np.ndarray | None = None,
                  speed: float = SPEED, bank_deg: float = 0.0,
                  lag: np.ndarray | None = None) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if lag is None:
        lag = np.full_like(lin, np.nan)
    fig, ax4 = plt.subplots(2, 2, figsize=(12, 9.5), sharex=True, sharey=True,
                            layout="constrained")
    axs = [ax4[0, 0], ax4[0, 1], ax4[1, 1], ax4[1, 0]]   # a, b, diff, c
    vals = np.concatenate([d[np.isfinite(d)] for d in (lin, mbg, lag)])
    vmax = max(0.05, float(vals.max())) if vals.size else 1.0
    levels = np.linspace(0.0, vmax, 11)
    F, A = np.meshgrid(freqs, amps)
    for ax, data, name in ((axs[0], lin, "(a) linear roll model (libzmp)"),
                           (axs[1], mbg, "(b) CommonRoad multibody"),
                           (axs[3], lag, "(c) linear with tire lag (sigma from the bridge)")):
        cs = ax.contourf(F, A, np.ma.masked_invalid(data), levels=levels, cmap="viridis")
        ax.contour(F, A, np.ma.masked_invalid(data), levels=levels, colors="k",
                   linewidths=0.4)
        nr = ~np.isfinite(data)
        if nr.any():
            ax.scatter(F[nr], A[nr], marker="x", color="0.4", s=14, label="no lift / not found")
            ax.legend(loc="lower right", fontsize=8)
        if clip is not None and ax is axs[1] and clip.any():
            ax.scatter(F[clip], A[clip], marker="o", facecolors="none", edgecolors="w",
                       s=22, label="steering rate clipped (0.4 rad/s)", clip_on=False)
            ax.legend(loc="lower right", fontsize=8)
        ax.set_title(name)
        fig.colorbar(cs, ax=ax, label="minimum preview (s), correction #1")
    for ax in ax4[1]:
        ax.set_xlabel("steering frequency (Hz)")
    for ax in ax4[:, 0]:
        ax.set_ylabel("steering amplitude, road wheel (deg)")
    diff = mbg - lin
    lim = max(0.02, float(np.nanmax(np.abs(diff)))) if np.isfinite(diff).any() else 0.1
    cd = axs[2].contourf(F, A, np.ma.masked_invalid(diff), levels=np.linspace(-lim, lim, 13),
                         cmap="RdBu_r")
    axs[2].contour(F, A, np.ma.masked_invalid(diff), levels=[0.0], colors="k", linewidths=1.0)
    dl = mbg - lag
    title = "(b) - (a): > 0 where the linear model asks too little"
    if np.isfinite(dl).any() and np.nanmin(dl) < 0 < np.nanmax(dl):
        axs[2].contour(F, A, np.ma.masked_invalid(dl), levels=[0.0], colors="k",
                       linewidths=1.0, linestyles="--")
        title += "\ndashed: (b) - (c) = 0"
    elif np.isfinite(dl).any() and np.nanmax(dl) <= 0:
        title += "\n(c) asks at least (b) everywhere"
    axs[2].set_title(title, fontsize=10)
    fig.colorbar(cd, ax=axs[2], label="preview difference (s)")
    fig.suptitle("VW Vanagon, %.1f m/s, bank %g deg%s" % (speed, bank_deg, title_extra))
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)

