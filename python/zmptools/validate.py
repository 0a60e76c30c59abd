"""zmp-validate: libzmp's linear roll model against CommonRoad's multibody model.

The paper checked its linear model against CarSim (its Figs. 6, 8(b), 14(b));
this is the open equivalent.  The same steering goes through

  linear      libzmp's zmp_simulate / zmp_search_cell (ctypes, zmptools.lib);
  multibody   vehicle_dynamics_mb of commonroad-vehicle-models (zmptools.mb),
              with the library's guard (zmp_guard_step/command) in the loop and
              the library's preview rows evaluated on the multibody state mapped
              to [V r phidot phi].

Wheel lift: linear |normalised yZMP| >= 1; multibody any vertical tire force
below 2.5 % of its static load (the paper's CarSim criterion, 2-3 %).

    python -m zmptools.validate table                 lift times, peaks, min preview
    python -m zmptools.validate contour --out DIR     Fig. 8(a)/(b)-style contours
    python -m zmptools.validate trace --amplitude 3 --frequency 0.6 --out f.png
"""
from __future__ import annotations

import argparse
import csv
import ctypes
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import cli
from . import lib as z
from . import paths

try:                        # the [validate] extra: commonroad-vehicle-models
    from . import mb
except ImportError as _e:   # --help still works; main() says what to install
    mb = None
    _MB_MISSING = _e


SPEED = 26.8             # m/s, the paper's 60 mph
BANK = 0.0               # the multibody model has no bank; see docs/validation.md
DT = 2e-3                # s, both models (RK4 step of the multibody model)
ACCEPT = 0.98            # linear: corrected peak below this counts as prevented
PREVIEW_STEP = 0.01
PREVIEW_MAX = 1.5
SETTLE_AFTER = 1.5       # s simulated after a correction ends before "no lift"
SCAN_TOP = 0.6           # s: the multibody search scans down from here ...
SCAN_COARSE = 0.05       # s: ... in these steps, then in PREVIEW_STEP
MPC_STEP = 0.02          # s: the MPC's prediction step (zmp_mpc_config_default)
MPC_Y_MAX = (0.9, 0.7, 0.5)   # bounds tried on the multibody model

KINDS = {"evasive": z.PROFILE_EVASIVE, "fishhook": z.PROFILE_FISHHOOK,
         "sine-dwell": z.PROFILE_SINE_DWELL}


def default_vehicle() -> str:
    return paths.find_data("vehicles", "vw-vanagon.ini", "pass --vehicle")


# ---- the library's minimum-preview search (zmp_search_*, bound in lib.py) ----
def LinearSearch(v: z.Vehicle, speed=SPEED, bank=BANK, dt=DT, kind=z.MODEL_ROLL) -> z.Search:
    """The linear model's minimum preview per cell, on this module's lattice."""
    return z.Search(v, speed, bank, dt, kind, accept=ACCEPT, preview_step=PREVIEW_STEP,
                    preview_max=PREVIEW_MAX)


# ---- one manoeuvre through both models ---------------------------------------
@dataclass
class Maneuver:
    kind: str = "evasive"
    amplitude_deg: float = 3.0
    frequency: float = 0.6

    def profile(self, rate_limit: float) -> z.Profile:
        p = z.make_profile(KINDS[self.kind], math.radians(self.amplitude_deg), self.frequency)
        if self.kind == "fishhook":
            # NHTSA's 720 deg/s at the handwheel (0.74 rad/s at the road wheels
            # over 17:1) is above what the parameter set allows: ramp at the
            # set's limit in BOTH models so that they see the same steering.
            p.rate = rate_limit
        return p

    @property
    def label(self) -> str:
        if self.kind == "evasive":
            return f"evasive {self.amplitude_deg:g} deg {self.frequency:g} Hz"
        return f"{self.kind} {self.amplitude_deg:g} deg"


def up_slope_sign(bank: float) -> float:
    """Sign that makes an amplitude steer up the slope (the paper's case)."""
    return -1.0 if bank > 0.0 else 1.0


def up_slope(m: Maneuver, bank: float) -> Maneuver:
    if bank == 0.0:
        return m
    return Maneuver(m.kind, up_slope_sign(bank) * abs(m.amplitude_deg), m.frequency)


def linear_run(v, prof, strategy=z.STRATEGY_NONE, preview=0.0, speed=SPEED,
               bank=BANK, dt=DT, duration=0.0):
    cfg = z.sim_config(speed=speed, bank=bank, dt=dt, profile=prof, strategy=strategy,
                       preview=preview, duration=duration)
    samples, summ = z.simulate(v, cfg)
    return {"t": np.array([s["t"] for s in samples]),
            "steer": np.array([s["steer"] for s in samples]),
            "yzmp": np.array([s["yzmp_now"] for s in samples]),
            "yzmp_preview": np.array([s["yzmp_preview"] for s in samples]),
            "t_lift": summ.t_lift, "peak": summ.peak_now, "t_trigger": summ.t_trigger}


@dataclass
class MbResult:
    t: list = field(default_factory=list)
    steer: list = field(default_factory=list)
    yzmp: list = field(default_factory=list)          # from the tire forces
    yzmp_lin: list = field(default_factory=list)      # rows(T=0) on the mapped state
    yzmp_preview: list = field(default_factory=list)  # rows(T) on the mapped state
    min_load: list = field(default_factory=list)      # min F_z / F_z,static
    t_lift: float = -1.0
    t_trigger: float = -1.0
    peak: float = 0.0
    min_load_fraction: float = 1.0
    steer_stats: dict = field(default_factory=dict)
    ended: str = "duration"   # or "lift", "after-lift", "diverged"
    dev_peak: float = 0.0     # MPC: largest |command - driver|, rad
    fallbacks: int = 0        # MPC: decisions that fell back


class MbRunner:
    """The multibody model under the library's guard and preview rows."""

    def __init__(self, v: z.Vehicle, params=None, speed=SPEED, bank=BANK, dt=DT,
                 rate_limit=True, mpc_kw=None):
        self.v, self.speed, self.bank, self.dt = v, speed, bank, dt
        self.mpc_kw = mpc_kw or {}      # zmp_mpc_config fields for STRATEGY_MPC
        self.params = params if params is not None else mb.bridge.load_params(3)
        self.rate_limit = rate_limit
        self.model = z.build_model(v, speed, z.MODEL_ROLL)
        self.rows_now = z.preview_rows(self.model, 0.0)
        self._rows = {}
        self.inv_ht = 1.0 / self.model.half_track

    def rows(self, T):
        key = round(T, 6)
        if key not in self._rows:
            self._rows[key] = z.preview_rows(self.model, T)
        return self._rows[key]

    def vehicle(self):
        return mb.MultibodyVehicle(self.params, speed=self.speed, dt=self.dt,
                                   bank=self.bank, rate_limit=self.rate_limit)

    def guard(self, prof, strategy):
        gc = z.GuardLogic.default_config()
        gc.strategy = strategy
        gc.threshold = gc.warn = 1.0
        gc.duration = 0.5 / prof.frequency if prof.frequency > 0 else 0.5
        gc.counter_amplitude = abs(prof.amplitude)
        gc.rest, gc.latch = 0.0, 1
        return z.GuardLogic(gc)

    def run(self, prof, strategy=z.STRATEGY_NONE, preview=0.0, duration=None,
            stop_at_lift=False, record=True, start=None, after_lift=0.5,
            guard_cfg=None) -> MbResult:
        """zmp_simulate's loop with the multibody vehicle as the plant.
        start = (k, MultibodyVehicle) resumes a run at sample k.  The model
        has no lift-off (a lifted tire's force goes negative), so a run ends
        after_lift seconds after the lift at the latest.  guard_cfg: this
        guard (its strategy) instead of the paper's for the profile."""
        dt = self.dt
        if duration is None:
            corr = 0.5 / prof.frequency if prof.frequency > 0 else 0.5
            duration = z.profile_end(prof) + 2 * corr + 3.0
        n = int(math.floor(duration / dt + 0.5)) + 1
        if guard_cfg is not None:
            strategy = guard_cfg.strategy
            g = z.GuardLogic(guard_cfg)
        else:
            g = self.guard(prof, strategy)
        if strategy == z.STRATEGY_MPC:
            # the MPC decides every sample of this loop, horizon = preview
            g.attach_mpc(self.v, self.speed, z.mpc_config(
                horizon=max(1, round(preview / MPC_STEP)), period=dt, **self.mpc_kw))

        def drive(k):
            return z.profile_eval(prof, k * dt), self.speed, self.bank
        return self._loop(drive, n, g, preview, stop_at_lift, record, start, after_lift)

    def run_series(self, series, guard_cfg, preview, record=True) -> MbResult:
        """The multibody vehicle playing a sampled series [(steer, speed,
        bank)] under the library's guard: its speed hold follows each
        sample's speed, its road-plane gravity each sample's bank, and the
        preview rows are the linear model's at that speed."""
        self.stepper = z.Stepper(self.v, self.dt, preview, series[0][1])
        return self._loop(lambda k: series[min(k, len(series) - 1)], len(series),
                          z.GuardLogic(guard_cfg), preview, False, record, None, 0.5)

    def _loop(self, drive, n, g, preview, stop_at_lift, record, start, after_lift) -> MbResult:
        dt = self.dt
        k0, veh = start if start is not None else (0, self.vehicle())
        rows_p = self.rows(preview)
        res = MbResult()
        t_end = None
        for k in range(k0, n):
            t = k * dt
            steer = veh.steer
            _, speed, bank = drive(k)
            u = (steer, bank)
            xl = veh.linear_state()
            if speed == self.speed:
                yp = z.rows_eval(rows_p, xl, u) * self.inv_ht
                yl = z.rows_eval(self.rows_now, xl, u) * self.inv_ht if record else 0.0
            else:   # a script's varying speed: the stepper's rows at this speed
                self.stepper.set_speed(speed)
                yl, yp = self.stepper.yzmp(xl, u)
            if getattr(g, "mpc", None) is not None:
                # the MPC's model is the run's one speed (run(), not run_series)
                driver, driver_next = drive(k)[0], drive(k + 1)[0]
                out = g.step_input(t, yp, steer, driver, xl[1:5], bank)
                res.dev_peak = max(res.dev_peak, abs(g.command(t + dt, driver_next) - driver_next))
                res.fallbacks += out.infeasible
            else:
                out = g.step(t, yp, steer)
            y = veh.yzmp()
            lf = veh.min_load_fraction()
            res.peak = max(res.peak, abs(y))
            res.min_load_fraction = min(res.min_load_fraction, lf)
            if out.triggered and res.t_trigger < 0:
                res.t_trigger = t
            if record:
                res.t.append(t); res.steer.append(steer); res.yzmp.append(y)
                res.yzmp_preview.append(yp); res.min_load.append(lf)
                res.yzmp_lin.append(yl)
            if res.t_lift < 0 and lf < mb.LIFT_FRACTION:
                res.t_lift = t
                if stop_at_lift:
                    res.ended = "lift"
                    break
            if res.t_lift >= 0 and t >= res.t_lift + after_lift:
                res.ended = "after-lift"
                break
            if out.state == z.GUARD_HOLD and t_end is None:
                t_end = t + SETTLE_AFTER
            if t_end is not None and t >= t_end and stop_at_lift:
                break
            try:
                veh.speed, veh.bank = speed, bank   # held over the step, as the series'
                veh.step(g.command(t + dt, drive(k + 1)[0]))
            except (ZeroDivisionError, ValueError, OverflowError):
                res.ended = "diverged"   # e.g. a wheel speed reaching zero
                break
        res.steer_stats = veh.stats.as_dict()
        g.release()
        return res


def mb_min_preview(runner: MbRunner, amplitude: float, frequency: float,
                   rate_limit: float) -> dict:
    """Smallest preview on the 0.01 s lattice from which on correction #1
    keeps every multibody tire above 2.5 % of its static load.

    Not the paper's upward scan: on the multibody model the trigger instant
    is not monotonic in the preview (the linear rows see a saturated-tire
    state), so near the lift threshold a short preview can prevent lift
    while longer ones up to ~0.15 s do not.  A horizon that works only by
    that accident is no design value, so the search scans DOWN from
    SCAN_TOP, first in 0.05 s then in 0.01 s steps, and reports the last
    preview before the first failure; passes_at_zero flags the accident.
    The driver-only run is simulated once and kept; a corrected run restarts
    from its state at the trigger instant."""
    prof = Maneuver("evasive", math.degrees(amplitude), frequency).profile(rate_limit)
    dt = runner.dt
    veh = runner.vehicle()
    corr = 0.5 / frequency
    n = int(math.floor((z.profile_end(prof) + 2 * corr + 3.0) / dt + 0.5)) + 1
    snaps, xs, us = [], [], []
    lifted = False
    sims = 1
    for k in range(n):
        snaps.append((list(veh.x), veh.t))
        xs.append(veh.linear_state())
        us.append(veh.steer)
        if veh.min_load_fraction() < mb.LIFT_FRACTION:
            lifted = True
            break
        veh.step(z.profile_eval(prof, (k + 1) * dt))
    clipped = veh.stats.clipped       # the driver's input, up to the lift
    base = {"simulations": sims, "clipped": clipped, "passes_at_zero": False}
    if not lifted:
        return dict(base, status="no-rollover", min_preview=-1.0)
    X = np.array(xs)
    U = np.array(us)
    cache = {}

    def prevented(ip: int) -> bool:
        if ip in cache:
            return cache[ip]
        r = runner.rows(ip * PREVIEW_STEP)
        kx = np.array(r.kx[:6])
        yp = (X @ kx + U * r.ku[0] + runner.bank * (r.ku[1] + r.h_bank)) * runner.inv_ht
        over = np.nonzero(np.abs(yp) >= 1.0)[0]
        if over.size == 0:
            cache[ip] = False      # no trigger before the lift
            return False
        k = int(over[0])
        v2 = runner.vehicle()
        v2.x, v2.t = list(snaps[k][0]), snaps[k][1]
        base["simulations"] += 1
        res = runner.run(prof, z.STRATEGY_RETURN, ip * PREVIEW_STEP, stop_at_lift=True,
                         record=False, start=(k, v2))
        cache[ip] = res.t_lift < 0
        return cache[ip]

    coarse = int(round(SCAN_COARSE / PREVIEW_STEP))
    top = int(round(SCAN_TOP / PREVIEW_STEP))
    top_max = int(round(PREVIEW_MAX / PREVIEW_STEP))
    while not prevented(top):
        top += coarse
        if top > top_max:
            return dict(base, status="not-preventable", min_preview=-1.0)
    ip = top
    while ip - coarse >= 0 and prevented(ip - coarse):
        ip -= coarse
    while ip - 1 >= 0 and prevented(ip - 1):
        ip -= 1
    base["passes_at_zero"] = ip == 0 or prevented(0)
    return dict(base, status="found", min_preview=ip * PREVIEW_STEP)


# ---- the comparison table ----------------------------------------------------
DEFAULT_SET = [
    Maneuver("evasive", 2.0, 0.6), Maneuver("evasive", 3.0, 0.3),
    Maneuver("evasive", 3.0, 1.2), Maneuver("evasive", 4.0, 0.6),
    Maneuver("evasive", 6.0, 1.0), Maneuver("fishhook", 3.0, 0.7),
    Maneuver("sine-dwell", 3.0, 0.7),
]


def compare(v, runner: MbRunner, m: Maneuver, with_preview=True, lin_search=None,
            lag_search=None) -> dict:
    rate = runner.params.steering.v_max
    prof = m.profile(rate)
    lin = linear_run(v, prof, speed=runner.speed, bank=runner.bank, dt=runner.dt)
    mbr = runner.run(prof, stop_at_lift=True, record=False)
    row = {"maneuver": m.label, "kind": m.kind, "amplitude_deg": m.amplitude_deg,
           "frequency_hz": m.frequency, "lin_t_lift": lin["t_lift"],
           "mb_t_lift": mbr.t_lift,
           "dt_lift": (mbr.t_lift - lin["t_lift"]) if lin["t_lift"] >= 0 and mbr.t_lift >= 0
           else float("nan"),
           # yZMP of each model at the instant the multibody model lifts a wheel
           "lin_yzmp_at_mb_lift": float("nan"), "mb_yzmp_at_lift": float("nan"),
           "mb_min_load": mbr.min_load_fraction,
           "steer_clipped_steps": mbr.steer_stats["clipped"],
           "steer_max_rate_asked": mbr.steer_stats["max_rate_asked"],
           "lin_min_preview": float("nan"), "mb_min_preview": float("nan"),
           "lin_lag_min_preview": float("nan")}
    if mbr.t_lift >= 0:
        k = int(round(mbr.t_lift / runner.dt))
        if k < len(lin["yzmp"]):
            row["lin_yzmp_at_mb_lift"] = float(lin["yzmp"][k])
        again = runner.run(prof, duration=mbr.t_lift, record=True)
        row["mb_yzmp_at_lift"] = again.yzmp[-1]
    if with_preview and m.kind == "evasive":
        ls = lin_search or LinearSearch(v, runner.speed, runner.bank, runner.dt)
        lr = ls.cell(math.radians(m.amplitude_deg), m.frequency)
        mr = mb_min_preview(runner, math.radians(m.amplitude_deg), m.frequency, rate)
        row["lin_min_preview"] = lr["min_preview"] if lr["status"] == "found" else float("nan")
        gs = lag_search or LinearSearch(v, runner.speed, runner.bank, runner.dt,
                                        kind=z.MODEL_ROLL_LAG)
        gr = gs.cell(math.radians(m.amplitude_deg), m.frequency)
        row["lin_lag_min_preview"] = gr["min_preview"] if gr["status"] == "found" \
            else float("nan")
        row["mb_min_preview"] = mr["min_preview"] if mr["status"] == "found" else float("nan")
        row["lin_search"], row["mb_search"] = lr["status"], mr["status"]
        row["mb_passes_at_zero"] = mr["passes_at_zero"]
    return row


def write_csv(rows, f):
    keys = list(dict.fromkeys(k for r in rows for k in r))
    w = csv.DictWriter(f, fieldnames=keys)
    w.writeheader()
    w.writerows(rows)


def fmt(x, spec=".3f"):
    return "-" if isinstance(x, float) and (math.isnan(x) or x < 0) else format(x, spec)


def print_table(rows, out=sys.stdout):
    hdr = ("manoeuvre", "t_lift lin", "t_lift mb", "mb-lin", "yzmp lin@mb",
           "yzmp mb@lift", "Tmin lin", "Tmin mb", "Tmin lag", "clip")
    print("%-26s %10s %10s %7s %11s %12s %8s %8s %8s %5s" % hdr, file=out)
    for r in rows:
        print("%-26s %10s %10s %7s %11s %12s %8s %8s %8s %5d" % (
            r["maneuver"], fmt(r["lin_t_lift"]), fmt(r["mb_t_lift"]),
            format(r["dt_lift"], "+.3f") if not math.isnan(r["dt_lift"]) else "-",
            fmt(abs(r["lin_yzmp_at_mb_lift"]), ".2f"), fmt(abs(r["mb_yzmp_at_lift"]), ".2f"),
            fmt(r["lin_min_preview"], ".2f"), fmt(r["mb_min_preview"], ".2f"),
            fmt(r["lin_lag_min_preview"], ".2f"), r["steer_clipped_steps"]), file=out)


# ---- contour (Fig. 8 a/b) ----------------------------------------------------
def contour_grid(v, runner, amplitudes_deg, freqs, log=None):
    ls = LinearSearch(v, runner.speed, runner.bank, runner.dt)
    gs = LinearSearch(v, runner.speed, runner.bank, runner.dt, kind=z.MODEL_ROLL_LAG)
    rate = runner.params.steering.v_max
    lin = np.full((len(amplitudes_deg), len(freqs)), np.nan)
    lag = np.full_like(lin, np.nan)
    mbg = np.full_like(lin, np.nan)
    status = {}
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


def draw_contours(amps, freqs, lin, mbg, path, title_extra="", clip=None, speed=SPEED,
                  bank_deg=0.0, lag=None):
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


def parse_list(s: str) -> list[float]:
    if ":" in s:
        a, b, n = s.split(":")
        return [float(x) for x in np.linspace(float(a), float(b), int(n))]
    return [float(x) for x in s.split(",")]


# ---- trace (Fig. 6 style) ------------------------------------------------------
def draw_trace(v, runner, m: Maneuver, preview, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    prof = m.profile(runner.params.steering.v_max)
    fig, axs = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for ax, strat, name in ((axs[0], z.STRATEGY_RETURN, "(a) with correction #1, T = %.2f s" % preview),
                            (axs[1], z.STRATEGY_NONE, "(b) without correction")):
        lin = linear_run(v, prof, strategy=strat, preview=preview, speed=runner.speed,
                         bank=runner.bank, dt=runner.dt)
        r = runner.run(prof, strategy=strat, preview=preview)
        ax.plot(lin["t"], lin["yzmp"], "b-", label="linear yZMP")
        ax.plot(lin["t"], lin["yzmp_preview"], "b--", label="linear yZMP(t+T)")
        ax.plot(r.t, r.yzmp, "r-", label="multibody yZMP (tire loads)")
        ax.plot(r.t, r.yzmp_preview, "r--", label="rows(T) on multibody state")
        ax.plot(r.t, r.min_load, "g:", label="multibody min F_z / F_z,static")
        for y in (1, -1):
            ax.axhline(y, color="k", lw=0.5)
        if r.t_lift >= 0:
            ax.axvline(r.t_lift, color="r", lw=0.6)
        ax.set_title(name)
        ax.set_ylabel("normalised yZMP")
        ax.set_ylim(-3, 3)
        ax.legend(fontsize=7, loc="lower left")
    axs[1].set_xlabel("t (s)")
    fig.suptitle("%s, VW Vanagon %.1f m/s, bank %g deg" % (m.label, runner.speed,
                                                        math.degrees(runner.bank)))
    fig.savefig(path, dpi=120)
    plt.close(fig)


def list_arg(lo: float, hi: float, most: int = 200):
    """argparse type of a parse_list() value: every value finite in [lo, hi],
    at most `most` of them (a count is what linspace would allocate)."""
    def parse(s: str) -> str:
        parts = s.split(":")
        value = cli.number(lo, hi)
        if len(parts) == 3:
            cli.number(1, most, integer=True)(parts[2])
            value(parts[0])
            value(parts[1])
        elif len(parts) == 1:
            values = s.split(",")
            if len(values) > most:
                raise argparse.ArgumentTypeError(f"more than {most} values")
            for x in values:
                value(x)
        else:
            raise argparse.ArgumentTypeError(f"{s!r} is not a,b,c or start:stop:count")
        return s
    parse.__name__ = "list"
    return parse


def script_compare(v, path: str, rate_limit: bool = True) -> dict:
    """A manoeuvre script on both models: its series (compiled on the linear
    roll model of v, the driver's loop included) played by the linear model
    and by the multibody vehicle, without and with the script's guard."""
    from . import script as S
    sc = S.load(path)
    sc.vehicle = v
    # both models step at the multibody RK4 step: the script is sampled there
    if any(seg.csv is not None for seg in sc.segments) and abs(sc.dt - DT) > 1e-12:
        raise S.ScriptError(f"{path}:1: dt_s: a recorded csv segment plays in zmp-validate "
                            f"only at its {DT:g} s step")
    sc.dt = DT
    for seg in sc.segments:
        if seg.follow is not None:
            seg.follow.dt = DT
    series = [r[1:] for r in S.compile_series(sc)]
    runner = MbRunner(v, speed=series[0][1], bank=series[0][2], rate_limit=rate_limit)
    out = {"script": sc.name, "samples": len(series)}
    for label, strat in (("uncorrected", z.STRATEGY_NONE), ("corrected", None)):
        cfg = sc.guard.config(sc.dt)
        if strat is not None:
            cfg.guard.strategy = strat
        _, ls = z.simulate_series(v, cfg, series)
        mr = runner.run_series(series, cfg.guard, sc.guard.preview, record=False)
        out[label] = {"lin_peak": ls.peak_now, "lin_t_lift": ls.t_lift,
                      "lin_t_trigger": ls.t_trigger, "mb_peak": mr.peak,
                      "mb_t_lift": mr.t_lift, "mb_t_trigger": mr.t_trigger,
                      "mb_min_load": mr.min_load_fraction, "mb_ended": mr.ended}
    return out


def print_script_compare(r: dict, f=sys.stdout) -> None:
    print(f"script {r['script']} ({r['samples']} samples): linear roll model vs CommonRoad "
          f"multibody, both playing the script's series", file=f)
    print(f"{'run':12} {'lin peak':>9} {'lin lift':>9} {'lin trig':>9} {'mb peak':>9} "
          f"{'mb lift':>9} {'mb trig':>9} {'mb min Fz':>9}", file=f)
    for label in ("uncorrected", "corrected"):
        x = r[label]
        print(f"{label:12} {x['lin_peak']:9.3f} {fmt(x['lin_t_lift'], '.2f'):>9} "
              f"{fmt(x['lin_t_trigger'], '.2f'):>9} {x['mb_peak']:9.3f} "
              f"{fmt(x['mb_t_lift'], '.2f'):>9} {fmt(x['mb_t_trigger'], '.2f'):>9} "
              f"{x['mb_min_load']:9.3f}", file=f)
    print("# lift: linear |yZMP| >= 1, multibody F_z < %.1f %% static; -1: none" %
          (100 * mb.LIFT_FRACTION), file=f)


def main(argv=None) -> int:
    return cli.guard("zmp-validate", _main, argv)


def _main(argv) -> int:
    ap = cli.Parser(
        prog="zmp-validate", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n"
               "  zmp-validate table\n"
               "  zmp-validate table --format csv -o table.csv --no-preview\n"
               "  zmp-validate contour --amplitudes 2:8:4 --frequencies 0.3:1.5:4 --out build/paper/validate\n"
               "  zmp-validate trace --amplitude 3 --frequency 0.6 --preview 0.2 --out trace.png\n"
               "  zmp-validate --script scenarios/fishhook.toml\n")
    ap.add_argument("--vehicle", default=None, help="roll-model INI (default vehicles/vw-vanagon.ini)")
    ap.add_argument("--speed", type=cli.number(0.0, 80.0, lo_open=True), default=SPEED,
                    help="m/s, (0, 80] (default %(default)s)")
    ap.add_argument("--bank", type=cli.number(-28.0, 28.0), default=0.0,
                    help="deg (default 0); emulated in the multibody model by the road-plane "
                         "component of gravity.  With a bank, amplitudes steer up the slope "
                         "(their sign is made opposite to the bank's), as in the paper")
    ap.add_argument("--no-rate-limit", action="store_true",
                    help="let the multibody steering move faster than the set's 0.4 rad/s")
    ap.add_argument("--script", metavar="FILE.toml",
                    help="compare the two models on a manoeuvre script (docs/scenarios.md) "
                         "instead of a subcommand; the script's vehicle is replaced by --vehicle")
    ap.add_argument("--format", dest="script_format", choices=("text", "json"), default="text",
                    help="with --script: text table or JSON")
    sub = ap.add_subparsers(dest="cmd")
    t = sub.add_parser("table", help="lift times, yZMP at lift, minimum previews")
    t.add_argument("--format", choices=("text", "csv", "json"), default="text")
    t.add_argument("-o", "--output", default="-", type=cli.output_path)
    t.add_argument("--csv", default=None, type=cli.output_path,
                   help="also write the rows as CSV to this file")
    t.add_argument("--no-preview", action="store_true", help="skip the minimum-preview searches")
    c = sub.add_parser("contour", help="minimum preview over amplitude x frequency, both models")
    c.add_argument("--amplitudes", default="2:8:4", type=list_arg(-45.0, 45.0),
                   help="deg: a,b,c or start:stop:count (at most 200)")
    c.add_argument("--frequencies", default="0.3:1.5:5", type=list_arg(0.01, 10.0),
                   help="Hz: a,b,c or start:stop:count (at most 200)")
    c.add_argument("--out", required=True, help="directory for contour.png and contour.csv")
    q = sub.add_parser("mpc", help="the MPC strategy on both models: lift, margin, y_max")
    q.add_argument("--horizon", type=float, default=0.34, help="s (default 0.34)")
    q.add_argument("-o", "--output", default="-")
    d = sub.add_parser("defaults", help="zmpd's shipped settings on the contour grid, "
                                        "multibody vehicle: lift per cell")
    d.add_argument("--amplitudes", default="2:8:7", type=list_arg(-45.0, 45.0),
                   help="deg: a,b,c or start:stop:count (default: the contour's 2:8:7)")
    d.add_argument("--frequencies", default="0.2:1.6:8", type=list_arg(0.01, 10.0),
                   help="Hz (default: the contour's 0.2:1.6:8)")
    d.add_argument("--horizon", type=cli.number(0.02, 0.8), default=ZMPD_HORIZON,
                   help="s (default 0.4, zmpd's)")
    d.add_argument("--y-max", type=cli.number(0.05, 2.0), default=ZMPD_Y_MAX,
                   help="MPC bound (default 0.9, zmpd's)")
    d.add_argument("--csv", default=None, type=cli.output_path, help="also write the rows")
    r = sub.add_parser("trace", help="yZMP time traces of one evasive manoeuvre, both models")
    r.add_argument("--amplitude", type=cli.number(-45.0, 45.0), default=3.0, help="deg")
    r.add_argument("--frequency", type=cli.number(0.0, 10.0, lo_open=True), default=0.6,
                   help="Hz")
    r.add_argument("--preview", type=cli.number(0.0, 2.55), default=0.2, help="s")
    r.add_argument("--out", required=True, type=cli.output_path, help="PNG file")
    args = ap.parse_args(argv)
    if mb is None:
        print(f"zmp-validate: {_MB_MISSING}: the multibody model is an extra: "
              "pip install 'zmptools[validate]'", file=sys.stderr)
        return 2

    try:
        v = z.load_vehicle(args.vehicle or default_vehicle())
    except (z.ZmpError, FileNotFoundError, paths.MissingPiece) as e:
        print(f"zmp-validate: {e}", file=sys.stderr)
        return 2
    if args.script:
        from .script import ScriptError
        if args.cmd:
            ap.error("--script runs instead of a subcommand")
        try:
            r = script_compare(v, args.script, not args.no_rate_limit)
        except ScriptError as e:
            print(f"zmp-validate: {e}", file=sys.stderr)
            return 2
        if args.script_format == "json":
            json.dump(r, sys.stdout, indent=1)
            print()
        else:
            print_script_compare(r)
        return 0
    if not args.cmd:
        ap.error("a subcommand (table, contour, defaults, mpc, trace) or --script FILE")
    runner = MbRunner(v, speed=args.speed, bank=math.radians(args.bank),
                      rate_limit=not args.no_rate_limit)

    if args.cmd == "table":
        t0 = time.perf_counter()
        ls = gs = None
        if not args.no_preview:
            ls = LinearSearch(v, runner.speed, runner.bank, runner.dt)
            gs = LinearSearch(v, runner.speed, runner.bank, runner.dt, kind=z.MODEL_ROLL_LAG)
        rows = [compare(v, runner, up_slope(m, runner.bank), with_preview=not args.no_preview,
                        lin_search=ls, lag_search=gs) for m in DEFAULT_SET]
        el = time.perf_counter() - t0
        f = sys.stdout if args.output == "-" else open(args.output, "w", newline="")
        if args.format == "text":
            print_table(rows, f)
            print("# %.1f s; lift: linear |yZMP| >= 1, multibody F_z < %.1f %% static; "
                  "clip = multibody steps at the steering-rate limit" %
                  (el, 100 * mb.LIFT_FRACTION), file=f)
        elif args.format == "csv":
            write_csv(rows, f)
        else:
            json.dump({"rows": rows, "seconds": el}, f, indent=1)
        if f is not sys.stdout:
            f.close()
        if args.csv:
            with open(args.csv, "w", newline="") as g:
                write_csv(rows, g)
        return 0

    if args.cmd == "contour":
        amps, freqs = parse_list(args.amplitudes), parse_list(args.frequencies)
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        print("zmp-validate: %d x %d cells" % (len(amps), len(freqs)), file=sys.stderr)
        lin, lag, mbg, status, el = contour_grid(v, runner, amps, freqs, log=sys.stderr)
        with open(out / "contour.csv", "w", newline="") as f:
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
        clip = np.array([[status[(a, fr)][3] > 0 for fr in freqs] for a in amps])
        draw_contours(np.array(amps), np.array(freqs), lin, mbg, out / "contour.png", clip=clip,
                      speed=args.speed, bank_deg=args.bank, lag=lag)
        print("zmp-validate: %s/contour.png, contour.csv (%.1f s, %.2f s per cell)" %
              (out, el, el / (len(amps) * len(freqs))), file=sys.stderr)
        return 0

    if args.cmd == "defaults":
        t0 = time.perf_counter()
        rows = defaults_grid(v, runner, parse_list(args.amplitudes),
                             parse_list(args.frequencies), args.horizon, args.y_max,
                             log=sys.stderr)
        print_defaults(rows, args.horizon, args.y_max, time.perf_counter() - t0)
        if args.csv:
            with open(args.csv, "w", newline="") as g:
                write_csv(rows, g)
        return 0 if not any(r["return_lift"] or r["mpc_lift"] for r in rows) else 1

    if args.cmd == "mpc":
        f = sys.stdout if args.output == "-" else open(args.output, "w")
        mpc_table(v, args, f)
        return 0

    m = up_slope(Maneuver("evasive", args.amplitude, args.frequency), runner.bank)
    draw_trace(v, runner, m, args.preview, args.out)
    return 0


# zmpd's shipped settings (daemon/zmpd.ini, zmpd_config_default): model roll,
# horizon 0.4 s, the guard's defaults (threshold 1, half-cosines of 0.909 s,
# hand-back), and for strategy = mpc the MPC's y_max 0.9.
ZMPD_HORIZON = 0.4
ZMPD_Y_MAX = 0.9


def defaults_grid(v, runner, amplitudes_deg, freqs, horizon=ZMPD_HORIZON, y_max=ZMPD_Y_MAX,
                  log=None) -> list[dict]:
    """zmpd's shipped settings on every cell of the contour grid, on the
    multibody vehicle: correction #1 with zmpd's guard (not the paper's
    latched one), and the MPC at the same horizon; the driver alone for
    reference.  A cell passes when no tire drops below LIFT_FRACTION."""
    rows = []
    vmax = runner.params.steering.v_max
    for a in amplitudes_deg:
        for fr in freqs:
            prof = up_slope(Maneuver("evasive", a, fr), runner.bank).profile(vmax)
            off = runner.run(prof, z.STRATEGY_NONE, 0.0, stop_at_lift=True, record=False)
            g1 = z.GuardLogic.default_config()
            r1 = runner.run(prof, preview=horizon, record=False, guard_cfg=g1)
            gm = z.GuardLogic.default_config()
            gm.strategy = z.STRATEGY_MPC
            # the MPC plans with the parameter set's own steering rate limit
            runner.mpc_kw = {"y_max": y_max, "max_rate": vmax}
            rm = runner.run(prof, preview=horizon, record=False, guard_cfg=gm)
            row = {"amplitude_deg": a, "frequency_hz": round(fr, 6),
                   "driver_lift": off.t_lift >= 0, "driver_min_load": off.min_load_fraction,
                   "return_lift": r1.t_lift >= 0, "return_min_load": r1.min_load_fraction,
                   "mpc_lift": rm.t_lift >= 0, "mpc_min_load": rm.min_load_fraction,
                   "mpc_fallbacks": rm.fallbacks}
            rows.append(row)
            if log:
                print("  %4.1f deg %4.2f Hz: driver %s, return %s (%.3f), mpc %s (%.3f)" % (
                    a, fr, "LIFT" if row["driver_lift"] else "-",
                    "LIFT" if row["return_lift"] else "ok", r1.min_load_fraction,
                    "LIFT" if row["mpc_lift"] else "ok", rm.min_load_fraction), file=log)
    return rows


def print_defaults(rows, horizon, y_max, seconds, out=sys.stdout):
    n = len(rows)
    lifts = sum(r["driver_lift"] for r in rows)
    for key, name in (("return", "correction #1 (zmpd's guard)"),
                      ("mpc", "mpc, y_max %.2f" % y_max)):
        bad = [r for r in rows if r[key + "_lift"]]
        worst = min(rows, key=lambda r: r[key + "_min_load"])
        print("%-30s horizon %.2f s: lift in %d of %d cells; smallest tire load %.1f %% of "
              "static (%g deg, %g Hz)" % (name, horizon, len(bad), n,
                                          100 * worst[key + "_min_load"],
                                          worst["amplitude_deg"], worst["frequency_hz"]),
              file=out)
        for r in bad:
            print("  LIFT at %g deg, %g Hz" % (r["amplitude_deg"], r["frequency_hz"]), file=out)
    print("# %d cells, %d of them lift a wheel with the driver alone; %.0f s" %
          (n, lifts, seconds), file=out)


def mpc_table(v, args, f) -> list[dict]:
    """Each manoeuvre of DEFAULT_SET under the MPC at one horizon, for each
    y_max of MPC_Y_MAX: the linear model's run (zmp_simulate) and the
    multibody one with the same decisions made on its mapped state."""
    rows = []
    f.write(f"MPC horizon {args.horizon:.2f} s, {args.speed:g} m/s, bank {args.bank:g} deg, "
            f"steering rate limit of the parameter set; multibody lift = a tire below "
            f"{mb.LIFT_FRACTION:.1%} of its static load\n")
    f.write("%-26s %5s | %-22s | %-34s\n" % ("maneuver", "y_max", "linear: peak, lift",
                                              "multibody: lift, min load, fallbacks"))
    for y_max in MPC_Y_MAX:
        runner = MbRunner(v, speed=args.speed, bank=math.radians(args.bank),
                          rate_limit=not args.no_rate_limit)
        # the MPC plans with the parameter set's own steering rate limit
        kw = {"y_max": y_max, "max_rate": runner.params.steering.v_max}
        runner.mpc_kw = kw
        mc = z.mpc_config(horizon=max(1, round(args.horizon / MPC_STEP)), **kw)
        for m in DEFAULT_SET:
            m = up_slope(m, runner.bank)
            prof = m.profile(runner.params.steering.v_max)
            cfg = z.sim_config(speed=runner.speed, bank=runner.bank, dt=runner.dt, profile=prof,
                               strategy=z.STRATEGY_MPC, preview=args.horizon)
            cfg.mpc = ctypes.pointer(mc)
            _, lin = z.simulate(v, cfg)
            mbr = runner.run(prof, z.STRATEGY_MPC, args.horizon, stop_at_lift=True, record=False)
            row = {"maneuver": m.label, "y_max": y_max, "lin_peak": lin.peak_now,
                   "lin_lift": lin.t_lift >= 0, "mb_lift": mbr.t_lift >= 0,
                   "mb_min_load": mbr.min_load_fraction, "mb_fallbacks": mbr.fallbacks,
                   "mb_dev_peak_deg": math.degrees(mbr.dev_peak)}
            rows.append(row)
            f.write("%-26s %5.2f | %6.3f %-15s | %-9s %7.3f %5d\n" % (
                m.label, y_max, lin.peak_now, "LIFT" if row["lin_lift"] else "no lift",
                "LIFT" if row["mb_lift"] else "no lift", mbr.min_load_fraction, mbr.fallbacks))
            f.flush()
    return rows


if __name__ == "__main__":
    sys.exit(main())
