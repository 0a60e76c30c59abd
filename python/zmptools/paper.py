"""Regenerate the figures of the paper's section 4 and a report beside its numbers.

Every number comes from the analysis CLI `zmp` (sweep, peaks, sim, bode,
info); this module only runs it, keeps its CSV output under OUT/data/, draws
the figures and hands the data to zmptools.report for REPORT.md.

    PYTHONPATH=python .venv/bin/python -m zmptools.paper --out build/paper
    ... --cached      # redraw from OUT/data/ without running the CLI again
"""
from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import re
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
from matplotlib import colors as mcolors  # noqa: E402

from zmptools import cli  # noqa: E402

# ---- the paper's scenario -------------------------------------------------
VEHICLES = {
    "v1": "vehicles/gmc2500-1989.ini",
    "v2": "vehicles/gmc2500-1989-v2.ini",
    "v3": "vehicles/gmc2500-1989-v3.ini",
}
AMPLITUDES = "-24:-2:1"        # deg, steering toward the slope
FREQUENCIES = "0.15:1.2:0.025"  # Hz
SKID_HZ = 0.8                  # tire-skid threshold of the paper's Ref. [26]
BAND = (0.97, 0.98)            # the paper's acceptance band for peak yZMP
EXAMPLE = (-8.5, 0.55)         # Figs. 5, 6, 11, 12
WORST = (-23.0, 0.16)          # the paper's largest preview, Fig. 17
SPEED_CASE = (-23.0, 0.2)      # Fig. 15
SPEEDS = "10:40:2"
BODE_PREVIEW = 0.33
# The standard rollover tests (beyond the paper): NHTSA fishhook and FMVSS 126
# sine with dwell run on flat pavement, so bank 0 and one steering sign
# (the model is symmetric there); road-wheel amplitudes x speeds.
STANDARD = {  # name: (maneuver, amplitudes deg, speeds m/s)
    "fishhook": ("fishhook", "1:15:0.5", "10:40:1"),
    "sine_dwell": ("sine-dwell", "1:15:0.5", "10:40:1"),
}
STANDARD_BANK = 0.0
STANDARD_CASE = 22.35          # m/s, 50 mph: NHTSA's fishhook entry speed
# MPC against correction #1 (beyond the paper): every other amplitude and
# frequency of the paper's grid, so that make paper stays a few minutes.
MPC_AMPLITUDES = "-24:-2:2"
MPC_FREQUENCIES = "0.15:1.2:0.05"
MPC_STEP = 0.02                # s, the MPC's prediction step (zmp_mpc_config_default)


# ---- CSV ----------------------------------------------------------------------
def read_csv(text: str) -> dict[str, np.ndarray]:
    """Columns of a CLI CSV: floats where every cell parses (empty -> NaN),
    strings otherwise.  Lines starting with '#' are comments."""
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
    if not lines:
        raise ValueError("empty CSV")
    rows = list(csv.reader(io.StringIO("\n".join(lines))))
    header = [h.strip() for h in rows[0]]
    body = rows[1:]
    for i, r in enumerate(body, start=2):
        if len(r) != len(header):
            raise ValueError(f"CSV line {i}: {len(r)} fields, header has {len(header)}")
    cols: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        raw = [r[j].strip() for r in body]
        try:
            cols[name] = np.array([float(x) if x != "" else math.nan for x in raw], dtype=float)
        except ValueError:
            cols[name] = np.array(raw, dtype=object)
    return cols


def require(cols: dict, names: str, what: str) -> None:
    missing = [n for n in names.split(",") if n not in cols]
    if missing:
        raise ValueError(f"{what}: missing columns {missing}")


SWEEP_COLS = ("maneuver,speed_mps,bank_deg,amplitude_deg,frequency_hz,min_preview_s,"
              "status,peak_uncorrected,peak_at_min_preview")
PEAKS_COLS = "preview_s,peak_now"
SIM_COLS = "t_s,steer_rad,yzmp_now,yzmp_preview,state"
BODE_COLS = "freq_hz,mag_now,phase_now_deg,mag_preview,phase_preview_deg"


@dataclass
class Grid:
    """A sweep over amplitude x frequency at one speed and bank.
    Arrays are [amplitude, frequency]; amplitudes ascending (most negative first)."""
    amplitudes: np.ndarray
    frequencies: np.ndarray
    preview: np.ndarray       # min preview, NaN unless found
    status: np.ndarray        # 'found', 'no_rollover', 'not_preventable', '' if absent
    peak_uncorrected: np.ndarray
    peak_at_min: np.ndarray

    @classmethod
    def from_sweep(cls, cols: dict) -> "Grid":
        require(cols, SWEEP_COLS, "sweep")
        amps = np.unique(np.round(cols["amplitude_deg"], 6))
        freqs = np.unique(np.round(cols["frequency_hz"], 6))
        shape = (amps.size, freqs.size)
        g = cls(amps, freqs, np.full(shape, math.nan), np.full(shape, "", dtype=object),
                np.full(shape, math.nan), np.full(shape, math.nan))
        ia = np.searchsorted(amps, np.round(cols["amplitude_deg"], 6))
        jf = np.searchsorted(freqs, np.round(cols["frequency_hz"], 6))
        for k in range(ia.size):
            i, j = ia[k], jf[k]
            st = str(cols["status"][k])
            g.status[i, j] = st
            g.peak_uncorrected[i, j] = cols["peak_uncorrected"][k]
            if st == "found":
                g.preview[i, j] = cols["min_preview_s"][k]
                g.peak_at_min[i, j] = cols["peak_at_min_preview"][k]
        return g

    def mask(self, status: str) -> np.ndarray:
        return self.status == status

    def count(self, status: str) -> int:
        return int(np.count_nonzero(self.mask(status)))

    @property
    def cells(self) -> int:
        return int(np.count_nonzero(self.status != ""))

    def at(self, amplitude: float, frequency: float) -> tuple[float, str]:
        i = np.flatnonzero(np.isclose(self.amplitudes, amplitude, atol=1e-6))
        j = np.flatnonzero(np.isclose(self.frequencies, frequency, atol=1e-6))
        if i.size == 0 or j.size == 0:
            return math.nan, ""
        return float(self.preview[i[0], j[0]]), str(self.status[i[0], j[0]])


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


# ---- running the CLI ----------------------------------------------------------
class CliError(RuntimeError):
    pass


@dataclass
class Runner:
    """Runs `zmp` and keeps each output as OUT/data/NAME.csv, or (cached)
    reads those files back.  Wall times go to OUT/data/timings.json."""
    zmp: str
    data_dir: Path
    cached: bool = False
    jobs: int | None = None
    cwd: Path | None = None   # the source tree: vehicle paths are relative to it
    timings: dict = field(default_factory=dict)

    def __post_init__(self):
        self.data_dir.mkdir(parents=True, exist_ok=True)
        tfile = self.data_dir / "timings.json"
        if self.cached and tfile.exists():
            self.timings = json.loads(tfile.read_text())

    def derived(self, name: str, make) -> str:
        """OUT/data/NAME.csv made by make(self) from several runs (or read back)."""
        path = self.data_dir / f"{name}.csv"
        if self.cached:
            return path.read_text()
        t0 = time.perf_counter()
        text = make(self)
        path.write_text(text)
        self.timings[name] = {"seconds": time.perf_counter() - t0, "command": f"(several runs: {name})"}
        (self.data_dir / "timings.json").write_text(json.dumps(self.timings, indent=1))
        return text

    def run(self, name: str, args: list[str], ext: str = "csv", keep: bool = True) -> str:
        path = self.data_dir / f"{name}.{ext}"
        if self.cached:
            return path.read_text()
        if args and args[0] == "sweep" and self.jobs:
            args = args + ["--jobs", str(self.jobs)]
        cmd = [self.zmp] + args
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=self.cwd)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise CliError(f"{shlex.join(cmd)} exited {proc.returncode}: {proc.stderr.strip()}")
        if not keep:
            return proc.stdout + proc.stderr
        path.write_text(proc.stdout)
        self.timings[name] = {"seconds": wall, "command": shlex.join(["build/bin/zmp"] + args)}
        m = re.search(r"(\d+) cells in ([0-9.]+) s on (\d+) thread", proc.stderr)
        if m:  # the CLI's own count of the search, without process start-up
            self.timings[name].update(cells=int(m.group(1)), search_s=float(m.group(2)),
                                      threads=int(m.group(3)))
        (self.data_dir / "timings.json").write_text(json.dumps(self.timings, indent=1))
        print(f"  {name:<14} {wall:6.2f} s  {shlex.join(args)}", file=sys.stderr)
        return proc.stdout


def sweep_args(vehicle: str, maneuver: int, amplitude: str = AMPLITUDES,
               frequency: str = FREQUENCIES, *extra: str) -> list[str]:
    # --opt=value: a negative amplitude must not look like an option
    return ["sweep", f"--vehicle={vehicle}", f"--maneuver={maneuver}",
            f"--amplitude={amplitude}", f"--frequency={frequency}", "--format=csv", *extra]


GRIDS = {  # name: (vehicle, maneuver, extra options)
    "grid1": ("v1", 1, ()),
    "grid2": ("v1", 2, ()),
    "grid1_lag": ("v1", 1, ("--tire-lag",)),
    "grid2_lag": ("v1", 2, ("--tire-lag",)),
    "grid1_trim": ("v1", 1, ("--initial=trim",)),
    "grid1_v2": ("v2", 1, ()),
    "grid1_v3": ("v3", 1, ()),
    "grid1_bank0": ("v1", 1, ("--bank=0",)),
    "grid1_bank4": ("v1", 1, ("--bank=4",)),
}


@dataclass
class Data:
    grids: dict = field(default_factory=dict)     # name -> Grid
    points: dict = field(default_factory=dict)    # name -> sweep columns
    peaks: dict = field(default_factory=dict)     # 1, 2 -> columns
    sides: dict = field(default_factory=dict)     # 1, 2 -> preview_s, peak_pos, peak_neg
    driver_side: dict | None = None               # #2 cells judged on the driver's side only
    sims: dict = field(default_factory=dict)      # (maneuver, corrected) -> columns
    sim_preview: dict = field(default_factory=dict)
    bode: dict | None = None
    speed: dict = field(default_factory=dict)     # 'nolag', 'lag' -> columns
    ssf: dict = field(default_factory=dict)       # vehicle -> (ssf, columns)
    standard: dict = field(default_factory=dict)  # STANDARD name -> Grid over (amplitude, speed)
    mpc_horizon: Grid | None = None               # min MPC horizon over the MPC grid
    mpc_compare: dict | None = None               # columns of compare_csv
    timings: dict = field(default_factory=dict)
    moose: dict = field(default_factory=dict)     # True/False (corrected) -> columns


def standard_args(vehicle: str, name: str) -> list[str]:
    man, amps, speeds = STANDARD[name]
    return ["sweep", f"--vehicle={vehicle}", f"--maneuver={man}", f"--amplitude={amps}",
            f"--speed={speeds}", f"--bank={STANDARD_BANK:g}", "--format=csv"]


def speed_grid(cols: dict) -> Grid:
    """A sweep over amplitude x speed (one frequency) as a Grid whose second
    axis holds the speeds."""
    require(cols, SWEEP_COLS, "sweep")
    return Grid.from_sweep(dict(cols, frequency_hz=cols["speed_mps"]))


SIDE_PREVIEWS = np.round(np.arange(0, 0.605, 0.01), 2)

COMPARE_COLS = ("amplitude_deg,frequency_hz,min_preview_s,{s}_peak,{s}_lift,{s}_dev_rms_deg,"
                "{s}_dev_peak_deg,{s}_override_s")


def parse_intrusion(text: str) -> tuple[float, float, float, float, bool]:
    """(peak |yZMP|, RMS and peak deviation from the driver in deg, time
    overridden in s, wheel lift) from `zmp sim --format summary`."""
    m = re.search(r"peak \|yZMP\| ([0-9.]+)", text)
    d = re.search(r"RMS ([0-9.]+) deg, peak ([0-9.]+) deg, ([0-9.]+) s overridden", text)
    if not m or not d:
        raise ValueError(f"unexpected sim summary: {text.strip()[:200]}")
    return (float(m.group(1)), float(d.group(1)), float(d.group(2)), float(d.group(3)),
            "wheel lift at" in text)


def compare_cell(r: "Runner", vehicle: str, a: float, f: float, t: float) -> str:
    base = ["sim", f"--vehicle={vehicle}", "--maneuver=1", f"--amplitude={a}",
            f"--frequency={f}", f"--preview={t:.2f}", "--format=summary"]
    h = max(1, round(t / MPC_STEP)) * MPC_STEP
    out = []
    for extra in ([], ["--strategy=mpc", f"--preview={h:.2f}"]):
        pk, rms, dpk, ov, lift = parse_intrusion(r.run("", base + extra, keep=False))
        out += [f"{pk:.6f}", str(int(lift)), f"{rms:.6f}", f"{dpk:.6f}", f"{ov:.3f}"]
    return ",".join(out)


def compare_csv(r: "Runner", vehicle: str, g: Grid) -> str:
    """Correction #1 at its min preview against the MPC with the same
    horizon (rounded to its 0.02 s steps), on the MPC grid's cells where #1
    finds a preview."""
    from concurrent.futures import ThreadPoolExecutor
    amps = np.arange(-24, -1.9, 2.0)
    freqs = np.round(np.arange(0.15, 1.2001, 0.05), 3)
    cells = []
    for a in amps:
        for f in freqs:
            t, st = g.at(float(a), float(f))
            if st == "found":
                cells.append((float(a), float(f), t))
    with ThreadPoolExecutor(max_workers=r.jobs or os.cpu_count() or 1) as pool:
        res = list(pool.map(lambda c: compare_cell(r, vehicle, *c), cells))
    head = ",".join(["amplitude_deg,frequency_hz,min_preview_s"] + [
        f"{s}_{k}" for s in ("c1", "mpc") for k in ("peak", "lift", "dev_rms_deg", "dev_peak_deg",
                                                      "override_s")])
    return "\n".join([head] + [f"{a:g},{f:g},{t:.2f},{x}" for (a, f, t), x in zip(cells, res)]) + "\n"


def parse_summary(text: str) -> tuple[float, float]:
    """(largest, -smallest) normalised current yZMP from `zmp sim --format summary`."""
    m = re.search(r"max ([+-]?[0-9.]+), min ([+-]?[0-9.]+)", text)
    if not m:
        raise ValueError(f"unexpected sim summary: {text.strip()[:200]}")
    return float(m.group(1)), -float(m.group(2))


def sides_csv(r: "Runner", base: list[str]) -> str:
    """Peak current yZMP on each side against preview: which side limits."""
    lines = ["preview_s,peak_pos,peak_neg"]
    for t in SIDE_PREVIEWS:
        pos, neg = parse_summary(r.run("", base + [f"--preview={t:.2f}", "--format=summary"],
                                       keep=False))
        lines.append(f"{t:.2f},{pos:.6f},{neg:.6f}")
    return "\n".join(lines) + "\n"


# a coarse copy of the grid below the skid line, every other amplitude and frequency
SIDE_CELLS = [(float(a), round(float(f), 3)) for a in range(-24, -3, 2)
              for f in np.arange(0.15, SKID_HZ - 1e-9, 0.05)]


def driver_side_cell(r: "Runner", vehicle: str, a: float, f: float,
                     accept: float = BAND[1]) -> str:
    """Correction #2's min preview if only the driver's side had to stay
    below `accept` (the paper's scan), as a CSV field ('' if none <= 1.5 s)."""
    base = ["sim", f"--vehicle={vehicle}", "--maneuver=2", f"--amplitude={a}", f"--frequency={f}"]
    pos, neg = parse_summary(r.run("", base + ["--no-correction", "--format=summary"], keep=False))
    side = 0 if pos >= neg else 1
    for t in np.round(np.arange(0, 1.505, 0.01), 2):
        peaks = parse_summary(r.run("", base + [f"--preview={t:.2f}", "--format=summary"], keep=False))
        if peaks[side] < accept:
            return f"{t:.2f}"
    return ""


def driver_side_csv(r: "Runner", vehicle: str) -> str:
    """SIDE_CELLS judged on the driver's side only: set beside the real #2
    (both sides) and #1, it shows what the over-correction's own lift costs."""
    from concurrent.futures import ThreadPoolExecutor
    with ThreadPoolExecutor(max_workers=r.jobs or os.cpu_count() or 1) as pool:
        res = list(pool.map(lambda c: driver_side_cell(r, vehicle, *c), SIDE_CELLS))
    lines = ["amplitude_deg,frequency_hz,driver_side_min_preview_s"]
    lines += [f"{a},{f},{t}" for (a, f), t in zip(SIDE_CELLS, res)]
    return "\n".join(lines) + "\n"


def point_preview(cols: dict, amplitude: float, frequency: float) -> tuple[float, str]:
    k = np.flatnonzero(np.isclose(cols["amplitude_deg"], amplitude)
                       & np.isclose(cols["frequency_hz"], frequency))
    if k.size == 0:
        return math.nan, ""
    return float(cols["min_preview_s"][k[0]]), str(cols["status"][k[0]])


MOOSE_SCRIPT = "scenarios/moose-70.toml"
MOOSE_COLS = "t_s,X_m,Y_m,path_error_m,steer_rad,driver_rad,yzmp_now,state"


def moose_csv(root: Path, corrected: bool) -> str:
    """The moose test (ISO 3888-2 at 70 km/h, the preview driver in the
    loop) on the library's model with and without the guard."""
    from zmptools import script as S
    run = S.closed_loop(S.load(root / MOOSE_SCRIPT), correction=corrected)
    out = [MOOSE_COLS]
    for x in run.rows:
        out.append(f"{x['t']:.3f},{x['X']:.4f},{x['Y']:.4f},{x['path_error']:.4f},"
                   f"{x['steer']:.6g},{x['driver']:.6g},{x['yzmp']:.6g},{x['state']}")
    return "\n".join(out) + "\n"


def moose_lanes(root: Path) -> list:
    from zmptools import script as S
    s = S.load(root / MOOSE_SCRIPT)
    return next(seg.follow.lanes for seg in s.segments if seg.follow is not None)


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
        d.sides[m] = read_csv(r.derived(f"sides{m}", lambda rr, b=base: sides_csv(rr, b)))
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
    for corrected in (True, False):
        name = "moose70" + ("" if corrected else "_off")
        d.moose[corrected] = read_csv(r.derived(name, lambda rr, c=corrected: moose_csv(root, c)))
        require(d.moose[corrected], MOOSE_COLS, "moose")
    d.moose["lanes"] = moose_lanes(root)
    d.timings = r.timings
    return d


# ---- figures ------------------------------------------------------------------
STYLE = {
    "font.size": 9, "axes.titlesize": 10, "axes.labelsize": 9, "legend.fontsize": 8,
    "axes.grid": True, "grid.alpha": 0.3, "figure.dpi": 150, "savefig.bbox": "tight",
    "lines.linewidth": 1.3,
}


def _skid(ax, label: bool = True, bottom: bool = False):
    ax.axvline(SKID_HZ, color="k", ls="--", lw=1.1, zorder=4)
    if label:
        ax.text(SKID_HZ, 0.02 if bottom else 0.98, "Tire skid \nthreshold " if bottom else
                " Tire skid\n threshold", transform=ax.get_xaxis_transform(),
                va="bottom" if bottom else "top", ha="right" if bottom else "left",
                fontsize=7, zorder=5)


def driver_side(uncorrected: dict) -> int:
    """+1 or -1: the sign of yZMP where the driver's input alone lifts the wheels."""
    y = uncorrected["yzmp_now"]
    return 1 if np.nanmax(y) >= -np.nanmin(y) else -1


def fig_peaks(cols: dict, min_preview: float, maneuver: int, sides: dict | None, side: int,
              path: Path) -> None:
    """Figs. 5 / 11: peak |current yZMP| against preview, and the peak on
    each side, which shows which lift the preview has to prevent."""
    fig, ax = plt.subplots(figsize=(5.2, 3.4))
    x, y = cols["preview_s"], cols["peak_now"]
    ax.plot(x, y, "o-", ms=4, color="C0", alpha=0.45, lw=2.5,
            label="peak |current $y_{ZMP}$| (corrected run)")
    if sides is not None:
        drv, opp = ("peak_pos", "peak_neg") if side > 0 else ("peak_neg", "peak_pos")
        ax.plot(sides["preview_s"], sides[drv], color="C1", lw=1.2, ls="--",
                label="… on the driver's side")
        ax.plot(sides["preview_s"], sides[opp], color="k", lw=1.0, ls="-.",
                label="… on the opposite side")
    ax.axhspan(*BAND, color="C2", alpha=0.25, label="acceptance band 0.97–0.98")
    ax.axhline(1.0, color="C3", lw=1, label="wheel lift (1.0)")
    if math.isfinite(min_preview):
        k = np.argmin(np.abs(x - min_preview))
        ax.axvline(min_preview, color="k", ls=":", lw=1)
        ax.plot([x[k]], [y[k]], "s", color="k", ms=5)
        ax.annotate(f"T = {min_preview:.2f} s\npeak {y[k]:.3f}", (x[k], y[k]),
                    xytext=(12, 18), textcoords="offset points", fontsize=8,
                    arrowprops=dict(arrowstyle="->", lw=0.8))
    a, f = EXAMPLE
    ax.set(xlabel="preview time T (s)", ylabel="peak normalised $y_{ZMP}$",
           title=f"Fig. {5 if maneuver == 1 else 11}: corrective steering #{maneuver}, "
                 f"{a:g}°, {f:g} Hz")
    ax.legend(loc="upper right")
    fig.savefig(path)
    plt.close(fig)


def fig_sim(on: dict, off: dict, preview: float, maneuver: int, path: Path) -> None:
    """Figs. 6 / 12: yZMP now and previewed (a) with and (b) without correction."""
    fig, axes = plt.subplots(2, 2, figsize=(8, 4.8), sharex=True,
                             gridspec_kw={"height_ratios": [2.2, 1]})
    ymax = 1.1 * max(np.nanmax(np.abs(c[k])) for c in (on, off) for k in ("yzmp_now", "yzmp_preview"))
    smax = 1.1 * max(np.nanmax(np.abs(np.degrees(c["steer_rad"]))) for c in (on, off))
    off_label = "(b) without correction" if maneuver == 1 else "(b) without the second correction"
    for col, (cols, label) in enumerate(((on, "(a) with correction"), (off, off_label))):
        t = cols["t_s"]
        ax = axes[0, col]
        ax.plot(t, cols["yzmp_now"], color="C0", label="current $y_{ZMP}$")
        ax.plot(t, cols["yzmp_preview"], color="C1", ls="--", label=f"previewed $y_{{ZMP}}(t+{preview:.2f})$")
        for s in (1, -1):
            ax.axhline(s, color="C3", lw=0.9)
        ax.set_ylim(-ymax, ymax)
        ax.set_title(label)
        states = np.asarray(cols["state"], dtype=str)
        trig = np.flatnonzero(states != "DRIVER")
        if trig.size and col == 0:
            t_star = t[trig[0]]
            for a_ in axes[:, col]:
                a_.axvline(t_star, color="0.4", ls=":", lw=0.9)
            ax.text(t_star, -0.92 * ymax, " t*", fontsize=8, color="0.3")
        axes[1, col].plot(t, np.degrees(cols["steer_rad"]), color="k")
        axes[1, col].set_ylim(-smax, smax)
        axes[1, col].set_xlabel("time (s)")
        ax.legend(loc="lower right" if np.nanmax(cols["yzmp_now"]) > -np.nanmin(cols["yzmp_now"])
                  else "upper right")
    axes[0, 0].set_ylabel("normalised $y_{ZMP}$")
    axes[1, 0].set_ylabel("steering δ (deg)")
    a, f = EXAMPLE
    fig.suptitle(f"Fig. {6 if maneuver == 1 else 12}: corrective steering #{maneuver}, "
                 f"{a:g}°, {f:g} Hz, T = {preview:.2f} s", y=1.0)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def fig_lines(g: Grid, maneuver: int, title: str | None, path: Path) -> None:
    """Figs. 7 / 13: min preview against frequency, one line per amplitude."""
    fig, ax = plt.subplots(figsize=(6.2, 3.8))
    cmap = plt.get_cmap("viridis")
    absmax = np.max(np.abs(g.amplitudes))
    absmin = np.min(np.abs(g.amplitudes))
    norm = mcolors.Normalize(absmin, absmax)
    for i, a in enumerate(g.amplitudes):
        ax.plot(g.frequencies, g.preview[i], color=cmap(norm(abs(a))), lw=1)
    _skid(ax)
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    cb = fig.colorbar(sm, ax=ax, pad=0.02)
    cb.set_label("|steering amplitude| (deg)")
    ax.set(xlabel="steering frequency (Hz)", ylabel="minimum preview time (s)",
           title=title or f"Fig. {7 if maneuver == 1 else 13}: minimum preview, corrective steering #{maneuver}")
    ax.set_xlim(g.frequencies[0], g.frequencies[-1])
    ax.set_ylim(bottom=0)
    fig.savefig(path)
    plt.close(fig)


def _levels(*grids: Grid) -> np.ndarray:
    vals = np.concatenate([g.preview[np.isfinite(g.preview)] for g in grids] + [np.array([])])
    if vals.size == 0:
        return np.linspace(0, 1, 11)
    lo = math.floor(vals.min() / 0.05) * 0.05
    hi = math.ceil(vals.max() / 0.05) * 0.05 + 1e-9
    if hi - lo < 0.05:
        hi = lo + 0.05
    return np.arange(lo, hi + 0.025, 0.05)


def _fill_nearest(z: np.ndarray, where: np.ndarray) -> np.ndarray:
    """z with the cells `where` set to the nearest finite cell of their
    column (else row), so that filled contours run under an overlay."""
    out = z.copy()
    for i, j in zip(*np.nonzero(where)):
        for line, k in ((z[:, j], i), (z[i, :], j)):
            ok = np.flatnonzero(np.isfinite(line))
            if ok.size:
                out[i, j] = line[ok[np.argmin(np.abs(ok - k))]]
                break
    return out


def draw_contour(ax, g: Grid, levels: np.ndarray):
    """Filled contours of the min preview; the no-rollover zone grey and
    hatched, bounded where the uncorrected peak |yZMP| crosses 1 (interpolated
    like the contours, so no white seam between the two); not-preventable
    cells crossed.  Returns the filled contour set."""
    F, A = np.meshgrid(g.frequencies, g.amplitudes)
    nr = g.mask("no_rollover")
    Z = np.ma.masked_invalid(_fill_nearest(g.preview, nr) if nr.any() else g.preview)
    cs = None
    if np.count_nonzero(~Z.mask) >= 4:
        cs = ax.contourf(F, A, Z, levels=levels, cmap="viridis", extend="both", zorder=1)
        tenths = [lv for lv in levels if abs(lv * 10 - round(lv * 10)) < 1e-6]
        lines = ax.contour(F, A, Z, levels=tenths, colors="k", linewidths=0.6, zorder=2)
        ax.clabel(lines, fmt="%.1f", fontsize=6.5)
    if nr.any():
        pk = g.peak_uncorrected
        lo = float(np.nanmin(pk)) - 1.0
        ax.contourf(F, A, np.nan_to_num(pk, nan=2.0), levels=[lo, 1.0], colors=["0.88"],
                    hatches=["///"], zorder=3)
        ax.contour(F, A, np.nan_to_num(pk, nan=2.0), levels=[1.0], colors="0.3",
                   linewidths=0.8, zorder=3)
        ia, jf = np.nonzero(nr)
        ax.text(np.median(g.frequencies[jf]), np.median(g.amplitudes[ia]), "No rollover",
                ha="center", va="center", fontsize=8, zorder=5,
                bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="0.5", lw=0.5))
    npv = g.mask("not_preventable")
    if npv.any():
        ia, jf = np.nonzero(npv)
        ax.plot(g.frequencies[jf], g.amplitudes[ia], "x", color="C3", ms=4, mew=1.2, zorder=6,
                clip_on=False)
    _skid(ax, bottom=True)
    ax.set(xlabel="steering frequency (Hz)", ylabel="steering amplitude (deg)")
    ax.set_xlim(g.frequencies[0], g.frequencies[-1])
    ax.set_ylim(g.amplitudes[0], g.amplitudes[-1])
    ax.grid(False)
    return cs


def fig_contours(panels: list[tuple[Grid, str]], title: str, path: Path) -> None:
    """Figs. 8 / 14 / 16 / 18: contours over amplitude x frequency, shared scale."""
    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(5.4 * n if n > 1 else 6.0, 4.0), squeeze=False,
                             sharey=True)
    levels = _levels(*(g for g, _ in panels))
    cs = None
    for ax, (g, sub) in zip(axes[0], panels):
        cs = draw_contour(ax, g, levels) or cs
        n_np = g.count("not_preventable")
        ax.set_title(sub + (f"  (red ×: {n_np} not preventable)" if n_np else ""))
    for ax in axes[0][1:]:
        ax.set_ylabel("")
    if cs is not None:
        cb = fig.colorbar(cs, ax=list(axes[0]), pad=0.02)
        cb.set_label("minimum preview time (s)")
    fig.suptitle(title)
    fig.savefig(path)
    plt.close(fig)


def fig_bode(cols: dict, preview: float, path: Path) -> None:
    """Fig. 9: frequency response from steering to current and previewed yZMP."""
    fig, (am, ap) = plt.subplots(2, 1, figsize=(5.6, 4.6), sharex=True)
    f = cols["freq_hz"]
    am.semilogx(f, 20 * np.log10(cols["mag_now"]), color="C0", label="current $y_{ZMP}$")
    am.semilogx(f, 20 * np.log10(cols["mag_preview"]), color="C1", ls="--",
                label=f"previewed $y_{{ZMP}}$ (T = {preview:.2f} s)")
    ap.semilogx(f, cols["phase_now_deg"], color="C0")
    ap.semilogx(f, cols["phase_preview_deg"], color="C1", ls="--")
    for ax in (am, ap):
        _skid(ax, label=ax is am)
    am.set(ylabel="magnitude (dB, normalised $y_{ZMP}$/rad)",
           title="Fig. 9: Bode plot, steering angle to $y_{ZMP}$ (26.8 m/s)")
    ap.set(xlabel="frequency (Hz)", ylabel="phase (deg)")
    am.legend(loc="lower left")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def fig_speed(nolag: dict, lag: dict, path: Path) -> None:
    """Fig. 15: min preview against speed, with and without tire lag."""
    fig, ax = plt.subplots(figsize=(5.2, 3.4))
    for k, (cols, label, style) in enumerate(((nolag, "roll model", "o-"),
                                              (lag, "roll model with tire lag", "s--"))):
        ok = cols["status"] == "found"
        ax.plot(cols["speed_mps"][ok], cols["min_preview_s"][ok], style, ms=3.5, label=label)
        bad = cols["status"] == "not_preventable"
        if bad.any():
            ax.plot(cols["speed_mps"][bad], np.full(bad.sum(), 0.98), "x", color=f"C{k}", ms=6,
                    mew=1.5, transform=ax.get_xaxis_transform(), clip_on=False,
                    label=f"{label}: not preventable")
    ax.axvline(16, color="0.5", ls=":", lw=0.9)
    a, f = SPEED_CASE
    ax.set(xlabel="longitudinal speed U (m/s)", ylabel="minimum preview time (s)",
           title=f"Fig. 15: preview against speed ({a:g}°, {f:g} Hz, #1)")
    ax.legend()
    fig.savefig(path)
    plt.close(fig)


def fig_ssf(ssf: dict, path: Path) -> None:
    """Fig. 17: min preview against SSF for the three CG heights."""
    fig, ax = plt.subplots(figsize=(5.2, 3.4))
    names = sorted(ssf, key=lambda v: ssf[v][0])
    for freq, style in ((WORST[1], "o-"), (SPEED_CASE[1], "s--")):
        xs, ys = [], []
        for v in names:
            s, cols = ssf[v]
            t, st = point_preview(cols, WORST[0], freq)
            xs.append(s)
            ys.append(t if st == "found" else (0.0 if st == "no_rollover" else math.nan))
        ax.plot(xs, ys, style, ms=4, label=f"{WORST[0]:g}°, {freq:g} Hz")
        for x, y, v in zip(xs, ys, names):
            if math.isfinite(y) and freq == WORST[1]:
                ax.annotate(f"{v}: {y:.2f} s", (x, y), xytext=(5, 5), textcoords="offset points",
                            fontsize=7)
    ax.set(xlabel="static stability factor SSF = $T_r/2h$", ylabel="minimum preview time (s)",
           title="Fig. 17: preview against SSF (corrective steering #1)")
    ax.set_ylim(0, 1.2 * ax.get_ylim()[1])
    ax.set_xlim(ax.get_xlim()[0], ax.get_xlim()[1] + 0.08)
    ax.legend()
    fig.savefig(path)
    plt.close(fig)


def fig_standard(grids: dict, path: Path) -> None:
    """Minimum preview over amplitude x speed for the two standard tests,
    correction #1: no-rollover cells grey, not-preventable crosses."""
    fig, axes = plt.subplots(1, 2, figsize=(10.4, 4.0), sharey=True)
    levels = _levels(*grids.values())
    cs = None
    for ax, (name, g) in zip(axes, grids.items()):
        S, A = np.meshgrid(g.frequencies, g.amplitudes)
        Z = np.ma.masked_invalid(g.preview)
        if np.count_nonzero(~Z.mask) >= 4:
            cs = ax.contourf(S, A, Z, levels=levels, cmap="viridis", extend="both")
            tenths = [lv for lv in levels if abs(lv * 10 - round(lv * 10)) < 1e-6]
            ax.clabel(ax.contour(S, A, Z, levels=tenths, colors="k", linewidths=0.6),
                      fmt="%.1f", fontsize=6.5)
        nr = g.mask("no_rollover")
        if nr.any():
            ax.contourf(S, A, nr.astype(float), levels=[0.5, 1.5], colors=["0.88"], hatches=["///"])
        npv = g.mask("not_preventable")
        if npv.any():
            ia, js = np.nonzero(npv)
            ax.plot(g.frequencies[js], g.amplitudes[ia], "x", color="C3", ms=4, mew=1.2)
        ax.axvline(STANDARD_CASE, color="k", ls=":", lw=0.9)
        ax.set(xlabel="speed U (m/s)", title={"fishhook": "(a) NHTSA fishhook",
                                              "sine_dwell": "(b) FMVSS 126 sine with dwell"}[name])
        ax.grid(False)
    axes[0].set_ylabel("road-wheel amplitude (deg)")
    if cs is not None:
        fig.colorbar(cs, ax=list(axes), pad=0.02).set_label("minimum preview time (s)")
    fig.suptitle("Minimum preview, corrective steering #1, the standard tests (bank 0°; "
                 "grey: no rollover, dotted: 50 mph)")
    fig.savefig(path)
    plt.close(fig)


def fig_mpc(cmp: dict, horizon: Grid, path: Path) -> None:
    """MPC against correction #1 at the same preview: (a) RMS deviation from
    the driver's steering, ratio MPC / #1 per cell; (b) the distributions of
    that ratio and of the peak deviation's; (c) the fewest MPC horizon steps
    that prevent lift."""
    fig, axes = plt.subplots(1, 3, figsize=(15.5, 4.2))
    a, f = cmp["amplitude_deg"], cmp["frequency_hz"]
    ratio = cmp["mpc_dev_rms_deg"] / cmp["c1_dev_rms_deg"]
    sc = axes[0].scatter(f, a, c=ratio, cmap="RdYlGn_r", vmin=0, vmax=2, s=55, marker="s")
    lifted = cmp["mpc_lift"] > 0.5
    if lifted.any():
        axes[0].plot(f[lifted], a[lifted], "kx", ms=7, label="MPC: wheel lift")
        axes[0].legend(loc="lower right")
    fig.colorbar(sc, ax=axes[0], pad=0.02).set_label("RMS deviation, MPC / correction #1")
    axes[0].set(xlabel="steering frequency (Hz)", ylabel="steering amplitude (deg)",
                title="(a) intrusiveness at #1's min preview")
    pk_ratio = cmp["mpc_dev_peak_deg"] / cmp["c1_dev_peak_deg"]
    bins = np.linspace(0, max(2.0, float(np.nanmax([ratio.max(), pk_ratio.max()]))), 41)
    axes[1].hist(ratio, bins=bins, alpha=0.6, label="RMS deviation")
    axes[1].hist(pk_ratio, bins=bins, alpha=0.6, label="peak deviation")
    axes[1].axvline(1.0, color="k", lw=1)
    axes[1].set(xlabel="MPC / correction #1", ylabel="cells",
                title=f"(b) distribution over {len(ratio)} cells")
    axes[1].legend()
    hz = np.ma.masked_invalid(horizon.preview)
    F, A = np.meshgrid(horizon.frequencies, horizon.amplitudes)
    pc = axes[2].pcolormesh(F, A, hz, cmap="viridis", shading="nearest")
    fig.colorbar(pc, ax=axes[2], pad=0.02).set_label("minimum MPC horizon (s)")
    axes[2].set(xlabel="steering frequency (Hz)", ylabel="steering amplitude (deg)",
                title="(c) minimum MPC horizon (grey: no rollover)")
    nr = horizon.mask("no_rollover")
    if nr.any():
        axes[2].pcolormesh(F, A, np.ma.masked_where(~nr, np.ones_like(hz)), cmap="Greys",
                           vmin=0, vmax=2.5, shading="nearest")
    for ax in axes[[0, 2]]:
        ax.grid(False)
    fig.suptitle("MPC (least intrusive steering, y_max 0.9) against correction #1 on the "
                 "paper's grid (every other cell; 26.8 m/s, bank 8°)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def fig_moose(on: dict, off: dict, lanes: list, path: Path) -> None:
    """The moose test with and without zmpd's correction: (a) the path
    through the ISO 3888-2 gates, (b) the current yZMP."""
    fig, (a, b) = plt.subplots(2, 1, figsize=(7.5, 5.2))
    for ln in lanes:
        for y in (ln.y_left, ln.y_right):
            a.plot([ln.x0, ln.x1], [y, y], color="C1", lw=2.2, solid_capstyle="butt")
    for cols, label, c in ((off, "driver alone", "C3"), (on, "with correction #1 (T = 0.4 s)", "C0")):
        a.plot(cols["X_m"], cols["Y_m"], color=c, label=label)
        b.plot(cols["t_s"], cols["yzmp_now"], color=c, label=label)
    a.set_xlim(0, max(ln.x1 for ln in lanes) + 25)
    a.invert_yaxis()   # Y to the right (SAE): the lane change goes left, drawn up
    a.set_xlabel("X (m)")
    a.set_ylabel("Y (m), right +")
    a.set_title("(a) path through the cone gates")
    a.legend(loc="lower right")
    for s_ in (1, -1):
        b.axhline(s_, color="k", lw=0.8, ls="--")
    trig = np.flatnonzero(np.asarray(on["state"]) != 0)
    if trig.size:
        b.axvline(on["t_s"][trig[0]], color="0.4", ls=":", lw=0.9)
    b.set_xlabel("time (s)")
    b.set_ylabel("normalised $y_{ZMP}$")
    b.set_title("(b) current yZMP")
    fig.suptitle("ISO 3888-2 moose test at 70 km/h, GMC truck, preview driver", y=1.0)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def make_figures(d: Data, out: Path, dpi: int = 150) -> dict[str, str]:
    """Every figure into OUT; returns figure key -> file name."""
    plt.rcParams.update(STYLE)
    plt.rcParams["figure.dpi"] = dpi
    figs = {}

    def save(key, fname, fn, *args):
        fn(*args, out / fname)
        figs[key] = fname

    for m in (1, 2):
        a, f = EXAMPLE
        t, _ = point_preview(d.points[f"example{m}"], a, f)
        save(f"peaks{m}", f"fig{5 if m == 1 else 11:02d}_peaks_m{m}.png", fig_peaks, d.peaks[m], t, m,
             d.sides.get(m), driver_side(d.sims[(m, False)]))
        save(f"sim{m}", f"fig{6 if m == 1 else 12:02d}_sim_m{m}.png", fig_sim, d.sims[(m, True)],
             d.sims[(m, False)], d.sim_preview[m], m)
    g = d.grids
    save("lines1", "fig07_lines_m1.png", fig_lines, g["grid1"], 1, None)
    save("contour1", "fig08_contour_m1.png", fig_contours, [(g["grid1"], "linear roll model")],
         "Fig. 8: minimum preview (s), corrective steering #1", )
    save("bode", "fig09_bode.png", fig_bode, d.bode, BODE_PREVIEW)
    save("lines2", "fig13_lines_m2.png", fig_lines, g["grid2"], 2, None)
    save("contour2", "fig14_contour_m2.png", fig_contours, [(g["grid2"], "linear roll model")],
         "Fig. 14: minimum preview (s), corrective steering #2")
    save("speed", "fig15_speed.png", fig_speed, d.speed["nolag"], d.speed["lag"])
    s = {v: d.ssf[v][0] for v in d.ssf}
    save("cg", "fig16_contour_cg.png", fig_contours,
         [(g["grid1_v2"], f"(a) variation #2, SSF {s['v2']:.3f}"),
          (g["grid1_v3"], f"(b) variation #3, SSF {s['v3']:.3f}")],
         "Fig. 16: minimum preview (s), lowered CG, corrective steering #1")
    save("ssf", "fig17_ssf.png", fig_ssf, d.ssf)
    save("bank", "fig18_contour_bank.png", fig_contours,
         [(g["grid1_bank0"], "(a) bank 0°"), (g["grid1_bank4"], "(b) bank 4°")],
         "Fig. 18: minimum preview (s), corrective steering #1")
    save("trim", "fig08_zero_vs_trim.png", fig_contours,
         [(g["grid1"], "(a) zero initial state (the paper's)"),
          (g["grid1_trim"], "(b) straight-line trim on the bank")],
         "Fig. 8 grid, zero vs trim initial state (corrective steering #1)")
    save("lag", "fig07_lag_m1.png", fig_lines, g["grid1_lag"], 1,
         "Fig. 7 with tire lag: minimum preview, corrective steering #1")
    if d.standard:
        save("standard", "std_fishhook_sine_dwell.png", fig_standard, d.standard)
    if d.mpc_compare is not None and d.mpc_horizon is not None:
        save("mpc", "mpc_vs_correction1.png", fig_mpc, d.mpc_compare, d.mpc_horizon)
    if d.moose:
        save("moose", "fig19_moose_70.png", fig_moose, d.moose[True], d.moose[False],
             d.moose["lanes"])
    return figs


# ---- entry point --------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    return cli.guard("zmptools.paper", _main, argv)


def _main(argv) -> int:
    p = cli.Parser(prog="zmptools.paper", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="build/paper", help="output directory (default %(default)s)")
    p.add_argument("--zmp", default=None, help="the zmp CLI (default build/bin/zmp of the tree)")
    p.add_argument("--root", default=None, help="source tree holding vehicles/ (default: this tree)")
    p.add_argument("--jobs", type=cli.number(1, 256, integer=True), default=None,
                   help="--jobs for every sweep, 1..256 (default: all cores)")
    p.add_argument("--cached", action="store_true", help="reuse OUT/data/ instead of running zmp")
    p.add_argument("--dpi", type=cli.number(10, 1200, integer=True), default=150,
                   help="figure resolution, 10..1200 (default %(default)s)")
    a = p.parse_args(argv)
    root = Path(a.root) if a.root else Path(__file__).resolve().parents[2]
    zmp = str(Path(a.zmp).resolve()) if a.zmp else str(root / "build" / "bin" / "zmp")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if not a.cached and not os.access(zmp, os.X_OK):
        print(f"zmptools.paper: {zmp} not found; run `make` first", file=sys.stderr)
        return cli.USAGE_ERROR
    runner = Runner(zmp, out / "data", cached=a.cached, jobs=a.jobs, cwd=root)
    try:
        data = collect(runner, root)
    except (CliError, ValueError, OSError) as e:
        print(f"zmptools.paper: {e}", file=sys.stderr)
        return 1
    figs = make_figures(data, out, a.dpi)
    from zmptools import report
    text = report.render(data, figs)
    (out / "REPORT.md").write_text(text)
    print(f"zmptools.paper: {len(figs)} figures and REPORT.md in {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
