"""zmp-validate table: lift times, yZMP at lift and minimum previews of
each manoeuvre of DEFAULT_SET on both models."""
from __future__ import annotations

import math
import sys
from typing import TextIO

from .. import lib as z
from .linear import LinearSearch, linear_run
from .maneuver import Maneuver
from .mb_search import mb_min_preview
from .multibody import MbRunner
from .rows import Row, fmt


def compare(v: z.Vehicle, runner: MbRunner, m: Maneuver, with_preview: bool = True,
            lin_search: z.Search | None = None, lag_search: z.Search | None = None) -> Row:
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



def print_table(rows: list[Row], out: TextIO = sys.stdout) -> None:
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

