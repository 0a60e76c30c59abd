"""zmp-validate mpc and brake+steer: the MPC strategy, steering alone or
with the brake force as a second decision variable, on both models, for
each y_max tried."""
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


def mpc_kw(v: z.Vehicle, runner: MbRunner, y_max: float, brake: bool,
           rho_brake: float | None = None) -> dict[str, float]:
    """The MPC's settings on both models: y_max, the parameter set's own
    steering rate limit; brake+steer also the brake as a decision variable
    with the guard's actuator (the linear vehicle's cap, the rate reaching it
    in one tau: zmp_simulate's defaults), rho_brake if given."""
    kw = {"y_max": y_max, "max_rate": runner.params.steering.v_max}
    if brake:
        cap = z.brake_force_cap(v)
        kw.update(brake=1, brake_force_max=cap,
                  brake_rate=cap / z.GuardLogic.default_config().brake_tau)
        if rho_brake is not None:
            kw["rho_brake"] = rho_brake
    return kw


def mpc_table(v: z.Vehicle, args: argparse.Namespace, f: TextIO, brake: bool = False) -> list[Row]:
    """Each manoeuvre of DEFAULT_SET under the MPC (brake: brake+steer) at
    one horizon, for each y_max of MPC_Y_MAX: the linear model's run
    (zmp_simulate) and the multibody one with the same decisions made on its
    mapped state (braked: the force on the multibody wheel, the speed its
    own)."""
    rows = []
    strategy = z.STRATEGY_BRAKE_STEER if brake else z.STRATEGY_MPC
    rho_brake = getattr(args, "rho_brake", None)
    f.write(f"{'brake+steer' if brake else 'MPC'} horizon {args.horizon:.2f} s, {args.speed:g} "
            f"m/s, bank {args.bank:g} deg, steering rate limit of the parameter set"
            + (f", rho_brake {rho_brake:g}" if brake and rho_brake is not None else "")
            + f"; multibody lift = a tire below {mb.LIFT_FRACTION:.1%} of its static load\n")
    extra = " | %-33s" % "brake peak kN, speed lost lin/mb" if brake else ""
    f.write("%-26s %5s | %-22s | %-34s | %-9s%s\n" % (
        "maneuver", "y_max", "linear: peak, lift", "multibody: lift, min load, fallbacks",
        "steer dev", extra))
    for y_max in MPC_Y_MAX:
        runner = MbRunner(v, speed=args.speed, bank=math.radians(args.bank),
                          rate_limit=not args.no_rate_limit)
        kw = mpc_kw(v, runner, y_max, brake, rho_brake)
        runner.mpc_kw = kw
        mc = z.mpc_config(horizon=max(1, round(args.horizon / MPC_STEP)), **kw)
        for m in DEFAULT_SET:
            m = up_slope(m, runner.bank)
            prof = m.profile(runner.params.steering.v_max)
            cfg = z.sim_config(speed=runner.speed, bank=runner.bank, dt=runner.dt, profile=prof,
                               strategy=strategy, preview=args.horizon, mpc=mc)
            _, lin = z.simulate(v, cfg)
            mbr = runner.run(prof, strategy, args.horizon, stop_at_lift=True, record=False)
            row = {"maneuver": m.label, "y_max": y_max, "lin_peak": lin.peak_now,
                   "lin_lift": lin.t_lift >= 0, "mb_lift": mbr.t_lift >= 0,
                   "mb_min_load": mbr.min_load_fraction, "mb_fallbacks": mbr.fallbacks,
                   "mb_dev_peak_deg": math.degrees(mbr.dev_peak)}
            if brake:
                row.update(lin_brake_peak=lin.brake_peak, lin_speed_lost=lin.speed_lost,
                           mb_brake_peak=mbr.brake_peak, mb_speed_lost=mbr.speed_lost,
                           lin_dev_peak_deg=math.degrees(lin.dev_peak))
            rows.append(row)
            more = " | %5.2f %5.2f %5.2f / %5.2f" % (
                lin.brake_peak / 1e3, mbr.brake_peak / 1e3, lin.speed_lost,
                mbr.speed_lost) if brake else ""
            f.write("%-26s %5.2f | %6.3f %-15s | %-9s %7.3f %5d | %5.2f deg%s\n" % (
                m.label, y_max, lin.peak_now, "LIFT" if row["lin_lift"] else "no lift",
                "LIFT" if row["mb_lift"] else "no lift", mbr.min_load_fraction, mbr.fallbacks,
                row["mb_dev_peak_deg"], more))
            f.flush()
    return rows
