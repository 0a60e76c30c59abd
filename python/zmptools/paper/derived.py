"""Results that take several CLI runs each (kept as one derived CSV): the
peak on each side against preview, correction #2 judged on the driver's
side, MPC and brake+steer against correction #1 cell by cell, and the moose
test in closed loop with the preview driver."""
from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from .csvdata import Grid
from .runner import Runner
from .scenario import BAND, MPC_STEP, SKID_HZ


SIDE_PREVIEWS = np.round(np.arange(0, 0.605, 0.01), 2)

COMPARE_COLS = ("amplitude_deg,frequency_hz,min_preview_s,{s}_peak,{s}_lift,{s}_dev_rms_deg,"
                "{s}_dev_peak_deg,{s}_override_s")
# what each compared correction adds to `zmp sim --maneuver 1 --preview T*`
# (the MPCs at T* rounded to their steps), and brake+steer's braking fields
COMPARE_STRATEGY = {"c1": None, "mpc": "mpc", "bs": "brake+steer"}
BRAKE_FIELDS = ("speed_lost_mps", "brake_peak_n", "t_brake_s")


def parse_intrusion(text: str) -> tuple[float, float, float, float, bool]:
    """(peak |yZMP|, RMS and peak deviation from the driver in deg, time
    overridden in s, wheel lift) from `zmp sim --format summary`."""
    m = re.search(r"peak \|yZMP\| ([0-9.]+)", text)
    d = re.search(r"RMS ([0-9.]+) deg, peak ([0-9.]+) deg, ([0-9.]+) s overridden", text)
    if not m or not d:
        raise ValueError(f"unexpected sim summary: {text.strip()[:200]}")
    return (float(m.group(1)), float(d.group(1)), float(d.group(2)), float(d.group(3)),
            "wheel lift at" in text)


def parse_braking(text: str) -> tuple[float, float, float]:
    """(speed lost m/s, peak force N, time braking s) from a braked run's summary."""
    m = re.search(r"braking ([0-9.]+) s, peak force ([0-9.]+) N, speed lost ([0-9.]+) m/s", text)
    if not m:
        raise ValueError(f"no braking in the sim summary: {text.strip()[:200]}")
    return float(m.group(3)), float(m.group(2)), float(m.group(1))


def compare_cell(r: "Runner", vehicle: str, a: float, f: float, t: float,
                 kinds: tuple[str, ...] = ("c1", "mpc")) -> str:
    base = ["sim", f"--vehicle={vehicle}", "--maneuver=1", f"--amplitude={a}",
            f"--frequency={f}", f"--preview={t:.2f}", "--format=summary"]
    h = max(1, round(t / MPC_STEP)) * MPC_STEP
    out = []
    for kind in kinds:
        strat = COMPARE_STRATEGY[kind]
        extra = [] if strat is None else [f"--strategy={strat}", f"--preview={h:.2f}"]
        text = r.run("", base + extra, keep=False)
        pk, rms, dpk, ov, lift = parse_intrusion(text)
        out += [f"{pk:.6f}", str(int(lift)), f"{rms:.6f}", f"{dpk:.6f}", f"{ov:.3f}"]
        if kind == "bs":
            lost, force, tb = parse_braking(text)
            out += [f"{lost:.4f}", f"{force:.1f}", f"{tb:.3f}"]
    return ",".join(out)


def compare_csv(r: "Runner", vehicle: str, g: Grid, kinds: tuple[str, ...] = ("c1", "mpc")) -> str:
    """Correction #1 at its min preview against the MPCs (kinds: mpc,
    bs = brake+steer) with the same horizon (rounded to their 0.02 s steps),
    on the MPC grid's cells where #1 finds a preview."""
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
        res = list(pool.map(lambda c: compare_cell(r, vehicle, c[0], c[1], c[2], kinds), cells))
    head = ",".join(["amplitude_deg,frequency_hz,min_preview_s"] + [
        f"{s}_{k}" for s in kinds
        for k in ("peak", "lift", "dev_rms_deg", "dev_peak_deg", "override_s")
        + (BRAKE_FIELDS if s == "bs" else ())])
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


def moose_lanes(root: Path) -> list[Any]:
    from zmptools import script as S
    s = S.load(root / MOOSE_SCRIPT)
    return next(seg.follow.lanes for seg in s.segments if seg.follow is not None)
