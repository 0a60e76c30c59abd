"""zmp-validate defaults: zmpd's shipped settings on the multibody vehicle."""
from __future__ import annotations

import sys
from typing import TextIO

from .. import lib as z
from .multibody import MbRunner
from .rows import Row
from .settings import ZMPD_HORIZON, ZMPD_Y_MAX


def defaults_grid(v: z.Vehicle, runner: MbRunner, amplitudes_deg: list[float],
                  freqs: list[float], horizon: float = ZMPD_HORIZON, y_max: float = ZMPD_Y_MAX,
                  log: TextIO | None = None, brake_steer: bool = False) -> list[Row]:
    """zmpd's shipped settings on every cell of the contour grid, on the
    multibody vehicle: correction #1 with zmpd's guard (not the paper's
    latched one), and the MPC at the same horizon (brake_steer: and
    brake+steer, the MPC with its default rho_brake and zmpd's actuator
    rule); the driver alone for reference.  A cell passes when no tire drops
    below LIFT_FRACTION."""
    from .mpc import mpc_kw
    rows = []
    mpcs = [("mpc", z.STRATEGY_MPC, False)] + ([("bs", z.STRATEGY_BRAKE_STEER, True)]
                                               if brake_steer else [])
    for a, fr, prof, off in runner.driver_alone_cells(amplitudes_deg, freqs):
        g1 = z.GuardLogic.default_config()
        r1 = runner.run(prof, preview=horizon, record=False, guard_cfg=g1)
        row = {"amplitude_deg": a, "frequency_hz": round(fr, 6),
               "driver_lift": off.t_lift >= 0, "driver_min_load": off.min_load_fraction,
               "return_lift": r1.t_lift >= 0, "return_min_load": r1.min_load_fraction}
        for key, strategy, brake in mpcs:
            gm = z.GuardLogic.default_config()
            gm.strategy = strategy
            # the MPC plans with the parameter set's own steering rate limit
            runner.mpc_kw = mpc_kw(v, runner, y_max, brake)
            rm = runner.run(prof, preview=horizon, record=False, guard_cfg=gm)
            row.update({f"{key}_lift": rm.t_lift >= 0, f"{key}_min_load": rm.min_load_fraction,
                        f"{key}_fallbacks": rm.fallbacks})
            if brake:
                row.update(bs_brake_peak=rm.brake_peak, bs_speed_lost=rm.speed_lost)
        rows.append(row)
        if log:
            print("  %4.1f deg %4.2f Hz: driver %s, return %s (%.3f)" % (
                a, fr, "LIFT" if row["driver_lift"] else "-",
                "LIFT" if row["return_lift"] else "ok", r1.min_load_fraction) + "".join(
                    ", %s %s (%.3f)" % (k, "LIFT" if row[f"{k}_lift"] else "ok",
                                        row[f"{k}_min_load"]) for k, _, _ in mpcs), file=log)
    return rows



def print_defaults(rows: list[Row], horizon: float, y_max: float, seconds: float,
                   out: TextIO = sys.stdout) -> None:
    n = len(rows)
    lifts = sum(r["driver_lift"] for r in rows)
    for key, name in (("return", "correction #1 (zmpd's guard)"),
                      ("mpc", "mpc, y_max %.2f" % y_max), ("bs", "brake+steer, y_max %.2f" % y_max)):
        if key + "_lift" not in rows[0]:
            continue
        bad = [r for r in rows if r[key + "_lift"]]
        worst = min(rows, key=lambda r: r[key + "_min_load"])
        print("%-30s horizon %.2f s: lift in %d of %d cells; smallest tire load %.1f %% of "
              "static (%g deg, %g Hz)" % (name, horizon, len(bad), n,
                                          100 * worst[key + "_min_load"],
                                          worst["amplitude_deg"], worst["frequency_hz"]),
              file=out)
        for r in bad:
            print("  LIFT at %g deg, %g Hz" % (r["amplitude_deg"], r["frequency_hz"]), file=out)
    if "bs_lift" in rows[0]:
        print("brake+steer: peak brake force %.2f-%.2f kN, speed lost %.2f-%.2f m/s" % (
            min(r["bs_brake_peak"] for r in rows) / 1e3, max(r["bs_brake_peak"] for r in rows) / 1e3,
            min(r["bs_speed_lost"] for r in rows), max(r["bs_speed_lost"] for r in rows)), file=out)
    print("# %d cells, %d of them lift a wheel with the driver alone; %.0f s" %
          (n, lifts, seconds), file=out)
