"""zmp-validate mpc: the MPC strategy on both models, for each y_max tried."""
from __future__ import annotations

import argparse
import math
from typing import TextIO

from .. import lib as z
from .. import mb
from .maneuver import DEFAULT_SET, up_slope
from .multibody import MbRunner
from .rows import Row
from .settings import MPC_STEP, MPC_Y_MAX


def mpc_table(v: z.Vehicle, args: argparse.Namespace, f: TextIO) -> list[Row]:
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
                               strategy=z.STRATEGY_MPC, preview=args.horizon, mpc=mc)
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

