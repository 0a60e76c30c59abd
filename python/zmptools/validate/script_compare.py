"""zmp-validate --script: a manoeuvre script's series on both models."""
from __future__ import annotations

import sys
from typing import Any, TextIO

from .. import lib as z
from .. import mb
from .multibody import MbRunner
from .rows import fmt
from .settings import DT


def script_compare(v: z.Vehicle, path: str, rate_limit: bool = True) -> dict[str, Any]:
    """A manoeuvre script on both models: its series (compiled on the linear
    roll model of v, the driver's loop included) played by the linear model
    and by the multibody vehicle, without and with the script's guard."""
    from .. import script as S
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
        mpc = sc.guard.mpc_config(v) if sc.guard.strategy in S.PLANNING else None
        mr = runner.run_series(series, cfg.guard, sc.guard.preview, record=False, mpc=mpc,
                               hold_driver=bool(cfg.mpc_hold_driver))
        out[label] = {"lin_peak": ls.peak_now, "lin_t_lift": ls.t_lift,
                      "lin_t_trigger": ls.t_trigger, "mb_peak": mr.peak,
                      "mb_t_lift": mr.t_lift, "mb_t_trigger": mr.t_trigger,
                      "mb_min_load": mr.min_load_fraction, "mb_ended": mr.ended}
    return out



def print_script_compare(r: dict[str, Any], f: TextIO = sys.stdout) -> None:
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

