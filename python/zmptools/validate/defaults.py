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
                  log: TextIO | None = None) -> list[Row]:
    """zmpd's shipped settings on every cell of the contour grid, on the
    multibody vehicle: correction #1 with zmpd's guard (not the paper's
    latched one), and the MPC at the same horizon; the driver alone for
    reference.  A cell passes when no tire drops below LIFT_FRACTION."""
    rows = []
    vmax = runner.params.steering.v_max
    for a, fr, prof, off in runner.driver_alone_cells(amplitudes_deg, freqs):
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



def print_defaults(rows: list[Row], horizon: float, y_max: float, seconds: float,
                   out: TextIO = sys.stdout) -> None:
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
