"""zmp-validate brake: the brake strategy on both models, on the validated
grid: the linear model's minimum preview for braking, and whether the
multibody vehicle, braked by the same guard at that preview, keeps its
wheels down."""
from __future__ import annotations

import sys
from typing import TextIO

from .. import lib as z
from .. import mb
from .multibody import MbRunner
from .rows import Row
from .settings import ACCEPT, PREVIEW_MAX, PREVIEW_STEP


def brake_guard() -> z.GuardConfig:
    """The paper's guard for braking (zmp_paper_guard): trigger at 1, hold
    the brake to 0.8, the actuator's defaults."""
    gc = z.GuardLogic.default_config()
    hold = gc.warn / gc.threshold
    gc.strategy, gc.threshold = z.STRATEGY_BRAKE, 1.0
    gc.warn = hold * gc.threshold
    return gc


def linear_min_preview(v: z.Vehicle, runner: MbRunner,
                       prof: z.Profile) -> tuple[str, float, float, float]:
    """(status, minimum preview, its peak, speed lost) for braking on the
    linear model, the paper's upward scan (zmp_search_brake_cell's)."""
    cfg = z.sim_config(speed=runner.speed, bank=runner.bank, dt=runner.dt, profile=prof,
                       strategy=z.STRATEGY_NONE)
    if z.simulate_summary(v, cfg).peak_now < 1.0:
        return "no_rollover", -1.0, -1.0, 0.0
    cfg.strategy = z.STRATEGY_BRAKE
    for i in range(int(round(PREVIEW_MAX / PREVIEW_STEP)) + 1):
        cfg.preview = i * PREVIEW_STEP
        s = z.simulate_summary(v, cfg)
        if s.peak_now < ACCEPT:
            return "found", cfg.preview, s.peak_now, s.speed_lost
    return "not_preventable", -1.0, -1.0, 0.0


def brake_grid(v: z.Vehicle, runner: MbRunner, amplitudes_deg: list[float],
               freqs: list[float], log: TextIO | None = None) -> list[Row]:
    """Each cell: the driver alone on the multibody vehicle, the linear
    model's minimum preview for braking, and the multibody vehicle braked
    by the same guard at that preview (lift = a tire below LIFT_FRACTION)."""
    rows = []
    for a, fr, prof, off in runner.driver_alone_cells(amplitudes_deg, freqs):
        st, t, peak, lost = linear_min_preview(v, runner, prof)
        row: Row = {"amplitude_deg": a, "frequency_hz": round(fr, 6),
                    "driver_lift": off.t_lift >= 0, "lin_status": st, "lin_preview": t,
                    "lin_peak": peak, "lin_speed_lost": lost, "mb_lift": None,
                    "mb_min_load": None, "mb_speed_lost": None, "mb_brake_peak": None}
        if st == "found":
            rb = runner.run(prof, preview=t, record=False, guard_cfg=brake_guard())
            row.update({"mb_lift": rb.t_lift >= 0, "mb_min_load": rb.min_load_fraction,
                        "mb_speed_lost": rb.speed_lost, "mb_brake_peak": rb.brake_peak})
        rows.append(row)
        if log:
            mbs = ("-" if row["mb_lift"] is None else
                   "LIFT" if row["mb_lift"] else "ok (%.3f)" % row["mb_min_load"])
            print("  %4.1f deg %4.2f Hz: driver %s, linear %s %s, multibody %s" % (
                a, fr, "LIFT" if row["driver_lift"] else "-", st,
                "%.2f s" % t if st == "found" else "", mbs), file=log)
    return rows


def print_brake(rows: list[Row], seconds: float, out: TextIO = sys.stdout) -> None:
    n = len(rows)
    found = [r for r in rows if r["lin_status"] == "found"]
    lifted = [r for r in found if r["mb_lift"]]
    print("brake (outer front wheel, linear preview): %d of %d cells, the linear model "
          "finds a preview in %d (%d no rollover, %d not preventable within %.1f s)" % (
              n, n, len(found), sum(r["lin_status"] == "no_rollover" for r in rows),
              sum(r["lin_status"] == "not_preventable" for r in rows), PREVIEW_MAX), file=out)
    if found:
        worst = min(found, key=lambda r: r["mb_min_load"])
        print("multibody at that preview: lift in %d of %d; smallest tire load %.1f %% of static "
              "(%g deg, %g Hz); speed lost linear %.2f-%.2f m/s, multibody %.2f-%.2f m/s" % (
                  len(lifted), len(found), 100 * worst["mb_min_load"], worst["amplitude_deg"],
                  worst["frequency_hz"], min(r["lin_speed_lost"] for r in found),
                  max(r["lin_speed_lost"] for r in found),
                  min(r["mb_speed_lost"] for r in found),
                  max(r["mb_speed_lost"] for r in found)), file=out)
    for r in lifted:
        print("  LIFT at %g deg, %g Hz (linear preview %.2f s)" % (
            r["amplitude_deg"], r["frequency_hz"], r["lin_preview"]), file=out)
    print("# %d cells, %d of them lift a wheel with the driver alone; lift = a tire below "
          "%.1f %% of static; %.0f s" % (n, sum(r["driver_lift"] for r in rows),
                                          100 * mb.LIFT_FRACTION, seconds), file=out)
