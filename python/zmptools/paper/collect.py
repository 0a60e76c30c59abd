"""Every run the figures and the report need, made (or read back) into Data."""
from __future__ import annotations

import re
from functools import partial
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .csvdata import (BODE_COLS, Cols, PEAKS_COLS, SIM_COLS, Grid, point_preview, read_csv, require,
                      speed_grid)
from .derived import MOOSE_COLS, compare_csv, driver_side_csv, moose_csv, moose_lanes, sides_csv
from .runner import Runner
from .scenario import (AMPLITUDES, BODE_PREVIEW, EXAMPLE, FREQUENCIES, GRIDS, MPC_AMPLITUDES,
                       MPC_FREQUENCIES, SPEED_CASE, SPEEDS, STANDARD, STANDARD_BANK, VEHICLES,
                       WORST)


def ini_ssf(path: Path) -> float:
    """SSF = T_r / (2 h), Eq. (31), read from a vehicle file."""
    vals = {}
    for line in path.read_text().splitlines():
        line = line.split(";", 1)[0].split("#", 1)[0]
        if "=" in line:
            k, v = line.split("=", 1)
            vals[k.strip()] = v.strip()
    return float(vals["T_r"]) / (2.0 * float(vals["h"]))


def info_ssf(text: str) -> float | None:
    m = re.search(r"\bSSF\b[^0-9\-]*([0-9]+\.[0-9]+)", text)
    return float(m.group(1)) if m else None


def sweep_args(vehicle: str, maneuver: int, amplitude: str = AMPLITUDES,
               frequency: str = FREQUENCIES, *extra: str) -> list[str]:
    # --opt=value: a negative amplitude must not look like an option
    return ["sweep", f"--vehicle={vehicle}", f"--maneuver={maneuver}",
            f"--amplitude={amplitude}", f"--frequency={frequency}", "--format=csv", *extra]


@dataclass
class Data:
    grids: dict[str, Grid] = field(default_factory=dict)     # name -> Grid
    points: dict[str, Cols] = field(default_factory=dict)    # name -> sweep columns
    peaks: dict[int, Cols] = field(default_factory=dict)     # 1, 2 -> columns
    sides: dict[int, Cols] = field(default_factory=dict)     # 1, 2 -> preview_s, peak_pos, peak_neg
    driver_side: Cols | None = None               # #2 cells judged on the driver's side only
    sims: dict[tuple[int, bool], Cols] = field(default_factory=dict)  # (maneuver, corrected) -> columns
    sim_preview: dict[int, float] = field(default_factory=dict)
    bode: Cols | None = None
    speed: dict[str, Cols] = field(default_factory=dict)     # 'nolag', 'lag' -> columns
    ssf: dict[str, tuple[float, Cols]] = field(default_factory=dict)  # vehicle -> (ssf, columns)
    standard: dict[str, Grid] = field(default_factory=dict)  # STANDARD name -> Grid over (amplitude, speed)
    mpc_horizon: Grid | None = None               # min MPC horizon over the MPC grid
    mpc_compare: Cols | None = None               # columns of compare_csv
    brake: Grid | None = None                     # min preview with braking, the MPC grid
    brake_cols: Cols | None = None                # its sweep (speed_lost_mps)
    bs_horizon: Grid | None = None                # min brake+steer horizon, the MPC grid
    bs_cols: Cols | None = None                   # its sweep (speed_lost_mps, brake_peak_n, ...)
    bs_compare: Cols | None = None                # brake+steer at #1's min preview (compare_csv)
    timings: dict[str, dict[str, Any]] = field(default_factory=dict)
    # True/False (corrected) -> columns; "lanes" -> the moose script's lanes
    moose: dict[Any, Any] = field(default_factory=dict)


def standard_args(vehicle: str, name: str) -> list[str]:
    man, amps, speeds = STANDARD[name]
    return ["sweep", f"--vehicle={vehicle}", f"--maneuver={man}", f"--amplitude={amps}",
            f"--speed={speeds}", f"--bank={STANDARD_BANK:g}", "--format=csv"]


def _moose(_r: Runner, root: Path, corrected: bool) -> str:
    return moose_csv(root, corrected)


def collect(r: Runner, root: Path) -> Data:
    """Run (or read back) everything the figures and the report need."""
    veh = VEHICLES
    d = Data()
    for name, (v, m, extra) in GRIDS.items():
        d.grids[name] = Grid.from_sweep(read_csv(r.run(name, sweep_args(veh[v], m, AMPLITUDES,
                                                                      FREQUENCIES, *extra))))
    a, f = EXAMPLE
    for m in (1, 2):
        d.points[f"example{m}"] = read_csv(r.run(f"example{m}", sweep_args(veh["v1"], m, str(a), str(f))))
        d.points[f"example{m}_trim"] = read_csv(r.run(f"example{m}_trim", sweep_args(
            veh["v1"], m, str(a), str(f), "--initial=trim")))
        d.peaks[m] = read_csv(r.run(f"peaks{m}", [
            "peaks", f"--vehicle={veh['v1']}", f"--maneuver={m}", f"--amplitude={a}",
            f"--frequency={f}", "--max-preview=0.6"]))
        require(d.peaks[m], PEAKS_COLS, "peaks")
        base = ["sim", f"--vehicle={veh['v1']}", f"--maneuver={m}", f"--amplitude={a}",
                f"--frequency={f}"]
        d.sides[m] = read_csv(r.derived(f"sides{m}", partial(sides_csv, base=base)))
        t, st = point_preview(d.points[f"example{m}"], a, f)
        if st != "found":
            t = BODE_PREVIEW  # still draw the case; the report says it was not found
        d.sim_preview[m] = t
        for corrected in (True, False):
            name = f"sim{m}" + ("" if corrected else "_off")
            args = ["sim", f"--vehicle={veh['v1']}", f"--maneuver={m}", f"--amplitude={a}",
                    f"--frequency={f}", f"--preview={t:.2f}", "--format=csv"]
            if not corrected:
                # Fig. 6(b): no correction at all; Fig. 12(b): the
                # over-correction of Eq. 28a kept, only Eq. 28b dropped.
                args.append("--no-correction" if m == 1 else "--no-second-correction")
            d.sims[(m, corrected)] = read_csv(r.run(name, args))
            require(d.sims[(m, corrected)], SIM_COLS, "sim")
    d.driver_side = read_csv(r.derived("driver_side2", lambda rr: driver_side_csv(rr, veh["v1"])))
    d.bode = read_csv(r.run("bode", ["bode", f"--vehicle={veh['v1']}", "--speed=26.8",
                                     f"--preview={BODE_PREVIEW}", "--from=0.01", "--to=10",
                                     "--points=400", "--format=csv"]))
    require(d.bode, BODE_COLS, "bode")
    a, f = SPEED_CASE
    for key, extra in (("nolag", ()), ("lag", ("--tire-lag",))):
        d.speed[key] = read_csv(r.run(f"speed_{key}", sweep_args(
            veh["v1"], 1, str(a), str(f), f"--speed={SPEEDS}", *extra)))
    freqs = f"{WORST[1]},{SPEED_CASE[1]}"
    for v in ("v1", "v2", "v3"):
        info = r.run(f"info_{v}", ["info", f"--vehicle={veh[v]}"], ext="txt")
        ssf = info_ssf(info)
        if ssf is None:
            ssf = ini_ssf(root / VEHICLES[v])
        cols = read_csv(r.run(f"ssf_{v}", sweep_args(veh[v], 1, str(WORST[0]), freqs)))
        d.ssf[v] = (ssf, cols)
    for name in STANDARD:
        d.standard[name] = speed_grid(read_csv(r.run(name, standard_args(veh["v1"], name))))
    d.mpc_horizon = Grid.from_sweep(read_csv(r.run("mpc_horizon", sweep_args(
        veh["v1"], 1, MPC_AMPLITUDES, MPC_FREQUENCIES, "--strategy=mpc"))))
    d.mpc_compare = read_csv(r.derived("mpc_compare",
                                       lambda rr: compare_csv(rr, veh["v1"], d.grids["grid1"])))
    d.brake_cols = read_csv(r.run("brake", sweep_args(
        veh["v1"], 1, MPC_AMPLITUDES, MPC_FREQUENCIES, "--strategy=brake")))
    require(d.brake_cols, "speed_lost_mps", "brake sweep")
    d.brake = Grid.from_sweep(d.brake_cols)
    d.bs_cols = read_csv(r.run("brake_steer", sweep_args(
        veh["v1"], 1, MPC_AMPLITUDES, MPC_FREQUENCIES, "--strategy=brake+steer")))
    require(d.bs_cols, "speed_lost_mps", "brake+steer sweep")
    d.bs_horizon = Grid.from_sweep(d.bs_cols)
    d.bs_compare = read_csv(r.derived("bs_compare", lambda rr: compare_csv(
        rr, veh["v1"], d.grids["grid1"], kinds=("bs",))))
    for corrected in (True, False):
        name = "moose70" + ("" if corrected else "_off")
        d.moose[corrected] = read_csv(r.derived(name, partial(_moose, root=root, corrected=corrected)))
        require(d.moose[corrected], MOOSE_COLS, "moose")
    d.moose["lanes"] = moose_lanes(root)
    d.timings = r.timings
    return d
