"""REPORT.md for `make paper`: each of our numbers beside the paper's.

The comparison is mechanical: every row states the paper's value, ours, the
criterion and whether ours meets it.  Tolerance +-0.03 s (+-0.02 s for the
(-8.5 deg, 0.55 Hz) case) as issue 3 asks; nothing is adjusted to agree.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .collect import Data
from .csvdata import Grid, driver_side, point_preview
from .figures.brake import brake_vs_c1, speed_lost
from .figures.brake_steer import intrusion_ratios
from .scenario import (AMPLITUDES, BAND, EXAMPLE, FREQUENCIES, SKID_HZ, SPEED_CASE, STANDARD,
                       STANDARD_BANK, STANDARD_CASE, WORST)

TOL = 0.03
TOL_EXAMPLE = 0.02
TREND_MIN = 0.90   # share of adjacent cell pairs that must follow a stated trend


def fmt(x: float, nd: int = 2) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.{nd}f}"


def yesno(ok: bool | None) -> str:
    return "n/a" if ok is None else ("**yes**" if ok else "**NO**")


@dataclass
class Row:
    item: str
    paper: str
    ours: str
    agrees: bool | None
    criterion: str
    note: str = ""


# ---- measures over grids ---------------------------------------------------------
def found(g: Grid) -> np.ndarray:
    return np.asarray(g.preview[np.isfinite(g.preview)])


def grid_range(g: Grid) -> tuple[float, float]:
    v = found(g)
    return (float(v.min()), float(v.max())) if v.size else (math.nan, math.nan)


def grid_max(g: Grid) -> tuple[float, float, float]:
    """Largest min preview and where: (value, amplitude, frequency)."""
    if not np.isfinite(g.preview).any():
        return math.nan, math.nan, math.nan
    i, j = np.unravel_index(np.nanargmax(g.preview), g.preview.shape)
    return float(g.preview[i, j]), float(g.amplitudes[i]), float(g.frequencies[j])


def trend(g: Grid, along: str, fmax: float | None = None) -> tuple[int, int, int]:
    """Adjacent pairs of found cells along frequency (preview should fall as f
    rises) or amplitude (preview should rise with |A|).  Returns (pairs,
    pairs that do not go against the trend, pairs that strictly follow it)."""
    p = g.preview
    if fmax is not None:
        p = p[:, g.frequencies < fmax]
    if along == "frequency":
        d = p[:, :-1] - p[:, 1:]          # > 0: falls with frequency
    else:
        order = np.argsort(np.abs(g.amplitudes))
        q = p[order]
        d = q[1:] - q[:-1]                # > 0: rises with |A|
    d = d[np.isfinite(d)]
    eps = 1e-9
    return int(d.size), int(np.count_nonzero(d >= -eps)), int(np.count_nonzero(d > eps))


def paired(g_ref: Grid, g: Grid, fmax: float | None = None) -> np.ndarray:
    """g - g_ref over the cells found in both (same axes required)."""
    if not (np.allclose(g_ref.amplitudes, g.amplitudes) and np.allclose(g_ref.frequencies, g.frequencies)):
        raise ValueError("grids on different axes")
    d = g.preview - g_ref.preview
    if fmax is not None:
        d = d[:, g.frequencies < fmax]
    return np.asarray(d[np.isfinite(d)])


def band_share(g: Grid) -> tuple[int, int]:
    """Found cells whose peak at the min preview lies in the 0.97-0.98 band."""
    v = g.peak_at_min[np.isfinite(g.peak_at_min)]
    return int(np.count_nonzero((v >= BAND[0] - 1e-9) & (v <= BAND[1] + 1e-9))), int(v.size)


def near(x: float, ref: float, tol: float = TOL) -> bool:
    return math.isfinite(x) and abs(x - ref) <= tol + 1e-9


def stats(d: np.ndarray, unit: str = "cells") -> str:
    if d.size == 0:
        return f"no common {unit}"
    return (f"mean {d.mean():+.3f}, median {np.median(d):+.2f}, "
            f"range {d.min():+.2f}…{d.max():+.2f} s over {d.size} {unit}")


def driver_side_gain(d: Data) -> tuple[np.ndarray, np.ndarray] | None:
    """(#1 - #2 judged on the driver's side only, #1 - #2 as found) over the
    cells of the driver-side diagnostic where all three are found."""
    c = d.driver_side
    if c is None:
        return None
    dd, dboth = [], []
    for a, f, t in zip(c["amplitude_deg"], c["frequency_hz"], c["driver_side_min_preview_s"]):
        t1, s1 = d.grids["grid1"].at(a, f)
        t2, s2 = d.grids["grid2"].at(a, f)
        if math.isfinite(t) and s1 == "found" and s2 == "found":
            dd.append(t1 - t)
            dboth.append(t1 - t2)
    return np.array(dd), np.array(dboth)


def speed_delta(d: Data, below: bool) -> np.ndarray:
    a, b = d.speed["nolag"], d.speed["lag"]
    out = []
    for k, u in enumerate(a["speed_mps"]):
        j = np.flatnonzero(np.isclose(b["speed_mps"], u))
        if not j.size or a["status"][k] != "found" or b["status"][j[0]] != "found":
            continue
        if (u < 16) == below:
            out.append(b["min_preview_s"][j[0]] - a["min_preview_s"][k])
    return np.array(out)


# ---- the rows ----------------------------------------------------------------------
def moose_row(d: Data) -> Row | None:
    """Beyond the paper: the moose test with a driver in the loop."""
    if not d.moose:
        return None
    on, off = d.moose[True], d.moose[False]
    pk_on, pk_off = float(np.max(np.abs(on["yzmp_now"]))), float(np.max(np.abs(off["yzmp_now"])))
    e_on = float(np.nanmax(np.abs(on["path_error_m"])))
    e_off = float(np.nanmax(np.abs(off["path_error_m"])))
    trig = np.flatnonzero(np.asarray(on["state"]) != 0)
    t = f"trigger {on['t_s'][trig[0]]:.2f} s, " if trig.size else ""
    return Row("ISO 3888-2 moose test, 70 km/h, preview driver (not in the paper)", "—",
               f"peak yZMP {fmt(pk_off)} alone, {fmt(pk_on)} with correction #1; "
               f"path error {fmt(e_off, 1)} → {fmt(e_on, 1)} m", None, "—",
               f"{t}the driver takes over after a 0.5 s correction (fig19)")


def rows(d: Data) -> list[Row]:
    g = d.grids
    R: list[Row] = []
    mr = moose_row(d)
    a, f = EXAMPLE

    t1, s1 = point_preview(d.points["example1"], a, f)
    pk = d.points["example1"]["peak_at_min_preview"][0]
    R.append(Row(f"({a:g}°, {f:g} Hz), correction #1: min preview", "0.33 s",
                 f"{fmt(t1)} s" if s1 == "found" else s1, s1 == "found" and near(t1, 0.33, TOL_EXAMPLE),
                 "±0.02 s", f"peak current yZMP at that preview {fmt(pk, 3)} (Fig. 5)"))
    t2, s2 = point_preview(d.points["example2"], a, f)
    R.append(Row(f"({a:g}°, {f:g} Hz), correction #2: min preview", "not stated (Fig. 11)",
                 f"{fmt(t2)} s" if s2 == "found" else s2, None, "—"))

    mx, ma, mf = grid_max(g["grid1"])
    R.append(Row("Largest min preview over the grid, #1", "0.66 s at (−23°, 0.16 Hz)",
                 f"{fmt(mx)} s at ({ma:g}°, {mf:g} Hz)", near(mx, 0.66), "value ±0.03 s",
                 "our grid reaches −24° and 0.15 Hz, a little past the paper's worst cell"))
    tw, sw = point_preview(d.ssf["v1"][1], *WORST)
    R.append(Row(f"Min preview at ({WORST[0]:g}°, {WORST[1]:g} Hz), #1", "0.66 s",
                 f"{fmt(tw)} s" if sw == "found" else sw, sw == "found" and near(tw, 0.66), "±0.03 s"))
    lo, hi = grid_range(g["grid1"])
    R.append(Row("Range of min preview, #1", "≈ 0.1–0.7 s", f"{fmt(lo)}–{fmt(hi)} s",
                 round(lo, 1) == 0.1 and round(hi, 1) == 0.7, "both ends rounded to 0.1 s, as stated",
                 f"{g['grid1'].count('found')} found, {g['grid1'].count('no_rollover')} no rollover, "
                 f"{g['grid1'].count('not_preventable')} not preventable of {g['grid1'].cells} cells"))
    for m, along, claim in ((1, "frequency", "falls as frequency rises"),
                            (1, "amplitude", "rises with the steering magnitude"),
                            (2, "frequency", "falls as frequency rises"),
                            (2, "amplitude", "rises with the steering magnitude")):
        n, ok, strict = trend(g[f"grid{m}"], along)
        share = ok / n if n else math.nan
        R.append(Row(f"Trend, #{m}: preview {claim}",
                     "yes (Figs. 7, 8)" if m == 1 else "same trends as #1 (Figs. 13, 14)",
                     f"{ok}/{n} adjacent pairs ({100 * share:.1f} %) do not go against it; "
                     f"{strict} strictly follow it",
                     n > 0 and share >= TREND_MIN, f"≥ {100 * TREND_MIN:.0f} % of pairs"))

    d21 = -paired(g["grid1"], g["grid2"], SKID_HZ)   # #1 - #2: positive = #2 needs less
    R.append(Row(f"#2 needs less than #1 below {SKID_HZ} Hz", "≈ 0.1 s less",
                 (f"{abs(d21.mean()):.3f} s {'less' if d21.mean() > 0 else 'MORE'} on average"
                  if d21.size else "no common cells"),
                 bool(d21.size) and near(float(d21.mean()), 0.1), "mean ±0.03 s",
                 "(#1 − #2): " + stats(d21)))
    ds_ = driver_side_gain(d)
    if ds_ is not None:
        dd, dboth = ds_
        R.append(Row(f"… the same judged on the driver's side only (diagnostic, {dd.size} cells)",
                     "≈ 0.1 s less",
                     f"{abs(dd.mean()):.3f} s {'less' if dd.mean() > 0 else 'MORE'} on average"
                     if dd.size else "no cells",
                     None, "—",
                     "(#1 − #2, driver's side only): " + stats(dd) + "; the same cells judged on both "
                     f"sides: mean {dboth.mean():+.3f} s" if dd.size else ""))
    for m in (1, 2):
        dl = paired(g[f"grid{m}"], g[f"grid{m}_lag"])
        med = float(np.median(dl)) if dl.size else math.nan
        R.append(Row(f"Tire lag adds, #{m} (whole grid)", "0.01–0.02 s, every cell",
                     f"median {med:+.2f} s", bool(dl.size) and 0.01 - 1e-9 <= med <= 0.02 + 1e-9,
                     "median in 0.01–0.02 s",
                     stats(dl) + f"; {np.count_nonzero(dl > 1e-9)} cells increase, "
                     f"{np.count_nonzero(dl < -1e-9)} decrease"))
    lag_max = max(grid_max(g["grid1_lag"])[0], grid_max(g["grid2_lag"])[0])
    R.append(Row("Largest min preview with tire lag (both corrections)", "0.67 s (0.66 s without)",
                 f"{fmt(lag_max)} s ({fmt(max(grid_max(g['grid1'])[0], grid_max(g['grid2'])[0]))} s without)",
                 near(lag_max, 0.67), "±0.03 s"))
    odd = [f"{u:g} m/s {'with' if key == 'lag' else 'without'} lag: {st}"
           for key in ("nolag", "lag") for u, st in zip(d.speed[key]["speed_mps"], d.speed[key]["status"])
           if st != "found"]
    ds = speed_delta(d, below=True)
    R.append(Row(f"Tire lag adds below 16 m/s ({SPEED_CASE[0]:g}°, {SPEED_CASE[1]:g} Hz)", "≈ 0.04 s",
                 f"{ds.mean():+.3f} s" if ds.size else "no data", bool(ds.size) and near(float(ds.mean()), 0.04),
                 "mean ±0.03 s", stats(ds, "speeds") + ("; not found: " + ", ".join(odd) if odd else "")))
    ds = speed_delta(d, below=False)
    R.append(Row("Tire lag adds at 16 m/s and above", "0.01–0.02 s",
                 f"{ds.mean():+.3f} s" if ds.size else "no data",
                 bool(ds.size) and 0.005 <= float(ds.mean()) <= 0.025, "mean in 0.005–0.025 s", stats(ds, "speeds")))

    for bank, paper_lo, paper_hi in ((0, 0.07, 0.55), (4, 0.10, 0.55)):
        gb = g[f"grid1_bank{bank}"]
        lo, hi = grid_range(gb)
        R.append(Row(f"Range of min preview, bank {bank}°", f"{paper_lo:.2f}–{paper_hi:.2f} s",
                     f"{fmt(lo)}–{fmt(hi)} s", near(lo, paper_lo) and near(hi, paper_hi),
                     "both ends ±0.03 s",
                     f"{gb.count('found')} found, {gb.count('no_rollover')} no rollover, "
                     f"{gb.count('not_preventable')} not preventable"))
    for bank in (0, 4):
        dd = -paired(g["grid1"], g[f"grid1_bank{bank}"])
        gb = g[f"grid1_bank{bank}"]
        dp = g["grid1"].peak_uncorrected - gb.peak_uncorrected
        dp = dp[np.isfinite(dp)]
        R.append(Row(f"Average decrease, bank {bank}° vs 8°", "0.06 s",
                     f"{dd.mean():.3f} s" if dd.size else "no common cells",
                     bool(dd.size) and near(float(dd.mean()), 0.06), "mean ±0.03 s",
                     "(8° − bank): " + stats(dd) + f"; the uncorrected peak yZMP is only "
                     f"{dp.mean():+.3f} higher at 8° on average"))
    n8, n0, n4 = (g[k].count("no_rollover") for k in ("grid1", "grid1_bank0", "grid1_bank4"))
    R.append(Row("No-rollover zone grows on the flat road", "yes (Fig. 18)",
                 f"{n0} cells at 0°, {n4} at 4°, {n8} at 8°", n0 > n8, "cells(0°) > cells(8°)"))

    dv2 = paired(g["grid1"], g["grid1_v2"])
    dv3 = paired(g["grid1_v2"], g["grid1_v3"])
    R.append(Row("Lowered CG needs less preview", "yes (Fig. 16)",
                 f"v2 − v1 mean {fmt(dv2.mean() if dv2.size else math.nan, 3)} s; "
                 f"v3 − v2 mean {fmt(dv3.mean() if dv3.size else math.nan, 3)} s",
                 bool(dv2.size) and bool(dv3.size) and dv2.mean() < 0 and dv3.mean() < 0,
                 "both means < 0",
                 f"cells with more preview: v2 {np.count_nonzero(dv2 > 1e-9)}/{dv2.size}, "
                 f"v3 {np.count_nonzero(dv3 > 1e-9)}/{dv3.size}"))
    c1, c2, c3 = (g[k].count("no_rollover") for k in ("grid1", "grid1_v2", "grid1_v3"))
    R.append(Row("Lowered CG: larger no-rollover zone", "yes (Fig. 16)",
                 f"{c1} → {c2} → {c3} of {g['grid1'].cells} cells (SSF "
                 f"{d.ssf['v1'][0]:.3f}, {d.ssf['v2'][0]:.3f}, {d.ssf['v3'][0]:.3f})",
                 c1 < c2 < c3, "strictly growing"))
    vals = []
    for v in ("v1", "v2", "v3"):
        t, st = point_preview(d.ssf[v][1], *WORST)
        vals.append(t if st == "found" else (0.0 if st == "no_rollover" else math.nan))
    mono = all(math.isfinite(x) for x in vals) and vals[0] > vals[1] > vals[2]
    R.append(Row(f"Preview falls with SSF at ({WORST[0]:g}°, {WORST[1]:g} Hz)", "yes (Fig. 17)",
                 " → ".join(fmt(x) for x in vals) + " s", mono, "strictly falling",
                 "0.00 means no rollover"))

    gt = g["grid1_trim"]
    dt_ = paired(g["grid1"], gt)
    lo, hi = grid_range(gt)
    tt, st = point_preview(d.points["example1_trim"], a, f)
    R.append(Row("Trim initial state instead of zero, #1", "not in the paper (zero state)",
                 f"range {fmt(lo)}–{fmt(hi)} s; ({a:g}°, {f:g} Hz): "
                 f"{fmt(tt) + ' s' if st == 'found' else st}", None, "—",
                 "(trim − zero): " + stats(dt_) + f"; no rollover {gt.count('no_rollover')} vs "
                 f"{g['grid1'].count('no_rollover')} cells"))
    inb, nf = band_share(g["grid1"])
    R.append(Row("Peak at the min preview inside 0.97–0.98, #1", "the paper's stop rule",
                 f"{inb}/{nf} cells", None, "—",
                 "we stop at the first preview with peak < 0.98 on the 0.01 s lattice; "
                 "the peak can fall past 0.97 within one step"))
    if mr is not None:
        R.append(mr)
    return R


def first_below(x: np.ndarray, y: np.ndarray, accept: float = BAND[1]) -> float:
    k = np.flatnonzero(y < accept)
    return float(x[k[0]]) if k.size else math.nan


def second_correction_text(d: Data) -> list[str]:
    """Which lift sets correction #2's preview: the driver's (first) one or
    the one the over-correction provokes on the opposite side."""
    a, f = EXAMPLE
    side = driver_side(d.sims[(2, False)])
    out = []
    if 2 in d.sides and 1 in d.sides:
        drv, opp = ("peak_pos", "peak_neg") if side > 0 else ("peak_neg", "peak_pos")
        s1, s2 = d.sides[1], d.sides[2]
        t1 = first_below(s1["preview_s"], np.maximum(s1["peak_pos"], s1["peak_neg"]))
        t2d = first_below(s2["preview_s"], s2[drv])
        t2o = first_below(s2["preview_s"], s2[opp])
        out.append(
            f"In the ({a:g}°, {f:g} Hz) case (Fig. 11) correction #2 keeps the driver's side below "
            f"0.98 from a preview of {fmt(t2d)} s, against {fmt(t1)} s for correction #1: the harder "
            f"correction does catch the first lift sooner, as the paper argues. But the "
            f"over-correction to +{abs(a):g}° then lifts the opposite wheels unless the second "
            f"correction (28b) is triggered early enough, and that needs {fmt(t2o)} s of preview. "
            f"The paper requires both sides to stay within the thresholds (section 4.2), so the min "
            f"preview of #2 is the larger of the two.")
    ds_ = driver_side_gain(d)
    if ds_ is not None and ds_[0].size:
        dd, dboth = ds_
        lo_, hi_ = sorted((float(dboth.mean()), float(dd.mean())))
        where = ("lies between the two readings" if lo_ <= 0.1 <= hi_ else
                 "matches neither reading")
        def less(x: float) -> str:
            return f"{abs(x):.3f} s {'less' if x > 0 else 'more'}"
        out.append(
            f"Over {dd.size} cells below {SKID_HZ} Hz (every other amplitude and frequency), #2 "
            f"judged on the driver's side only needs {less(dd.mean())} than #1 on average; judged on "
            f"both sides, as the procedure says, {less(dboth.mean())}. The paper's ≈ 0.1 s less "
            f"{where}. What our #2 pays for is the opposite-side lift after the over-correction: "
            f"the second correction (28b) starts only when the previewed yZMP crosses the threshold "
            f"on that side, and the preview must be long enough for it to come in time.")
    return out


def bank_text(d: Data) -> str:
    g = d.grids
    parts = []
    for bank in (0, 4):
        gb = g[f"grid1_bank{bank}"]
        dp = (g["grid1"].peak_uncorrected - gb.peak_uncorrected)
        rel = dp / g["grid1"].peak_uncorrected
        parts.append(f"{bank}°: {np.nanmean(dp):+.3f} ({100 * np.nanmean(rel):+.1f} %)")
    t8, _ = g["grid1"].at(-4.0, 0.55)
    t0, _ = g["grid1_bank0"].at(-4.0, 0.55)
    far = np.abs(g["grid1"].amplitudes) >= 8
    dfar = np.abs(g["grid1"].preview[far] - g["grid1_bank0"].preview[far])
    edges = []
    for key, bank in (("grid1", 8), ("grid1_bank4", 4), ("grid1_bank0", 0)):
        gb = g[key]
        nr_rows = [abs(a) for a, row in zip(gb.amplitudes, gb.status) if np.any(row == "no_rollover")]
        edges.append(f"{bank}°: {max(nr_rows):g}°" if nr_rows else f"{bank}°: none")
    return ("With the zero initial state the bank changes the uncorrected peak |yZMP| very little: "
            "8° against " + ", against ".join(parts) + " on average (normalised). The min preview "
            "moves most near the no-rollover edge, where the peak barely exceeds 1 (e.g. (−4°, "
            f"0.55 Hz): {fmt(t8)} s at 8°, {fmt(t0)} s at 0°); for amplitudes of 8° and more it "
            f"moves by at most {fmt(float(np.nanmax(dfar)))} s between 8° and 0°. The paper's 0.06 s "
            "average decrease and its 0.55 s upper end at 0° and 4° need a much stronger bank "
            "effect than our model (or its `--initial trim` variant) has. Largest amplitude with a "
            "no-rollover cell: " + ", ".join(edges) + ".")


def standard_text(d: Data) -> list[str]:
    """The standard tests' grids: range, the 50 mph column, lowest lift."""
    out = ["Beyond the paper: the same search (`zmp sweep --maneuver fishhook|sine-dwell`, "
           f"correction #1, bank {STANDARD_BANK:g}°) over road-wheel amplitude × speed. Neither "
           "test is in the paper, so nothing is judged here.", "",
           "| Test | Grid | Min preview range | Near 50 mph (22.35 m/s) | No rollover | Not preventable |",
           "|---|---|---|---|---|---|"]
    for name, g in d.standard.items():
        _, amps, speeds = STANDARD[name]
        lo, hi = grid_range(g)
        j = np.flatnonzero(np.abs(g.frequencies - STANDARD_CASE) <= 0.5)[:1]
        col = "—"
        if j.size:
            c = g.preview[:, j[0]]
            ok = np.isfinite(c)
            if ok.any():
                first = g.amplitudes[np.flatnonzero(ok)[0]]
                col = (f"{fmt(np.nanmin(c))}–{fmt(np.nanmax(c))} s at U = {g.frequencies[j[0]]:g} m/s; "
                       f"lift from {first:g}° on")
        out.append(f"| {name.replace('_', ' ')} | {amps} deg × {speeds} m/s ({g.cells} cells) | "
                   f"{fmt(lo)}–{fmt(hi)} s | {col} | {g.count('no_rollover')} | "
                   f"{g.count('not_preventable')} |")
    out += ["", "The fishhook ramps at a fixed rate, so every amplitude that triggers on the "
            "first ramp sees the same corrected run: the preview depends on speed, hardly on "
            "amplitude. The search scans (no bisection) here: the sine with dwell's two lobes "
            "make the peak non-monotonic in preview; tests/unit/test_search.c checks both against "
            "a brute-force scan of full simulations.", ""]
    return out


def q(x: np.ndarray) -> str:
    """median [quartiles] of a sample."""
    if x.size == 0:
        return "—"
    lo, med, hi = np.percentile(x, [25, 50, 75])
    return f"{med:.2f} [{lo:.2f}–{hi:.2f}]"


def mpc_text(d: Data) -> list[str]:
    """MPC against correction #1 at the same preview, and the MPC's own
    minimum horizon."""
    c, h = d.mpc_compare, d.mpc_horizon
    assert c is not None and h is not None   # render() asks only when both are there
    n = len(c["amplitude_deg"])
    c1_ok = c["c1_lift"] < 0.5
    m_ok = c["mpc_lift"] < 0.5
    both = c1_ok & m_ok
    rms = c["mpc_dev_rms_deg"] / c["c1_dev_rms_deg"]
    pk = c["mpc_dev_peak_deg"] / c["c1_dev_peak_deg"]
    less = int(np.count_nonzero(rms[both] < 1.0))
    lo, hi = grid_range(h)
    out = ["Beyond the paper: the strategy `mpc` (docs/mpc.md) steers as little as it can "
           "away from the driver, subject to |normalised yZMP| ≤ 0.9 over its horizon, the road-wheel "
           "angle (35°) and rate (42.4°/s) limits. On every other cell of the paper's grid where "
           "correction #1 finds a minimum preview T*, both run at that preview (the MPC's horizon is "
           "T* rounded to its 0.02 s steps): `zmp sim --maneuver 1 [--strategy mpc] --preview T*`.", "",
           "| Measure | Correction #1 | MPC |", "|---|---|---|",
           f"| cells without wheel lift | {int(np.count_nonzero(c1_ok))}/{n} | "
           f"{int(np.count_nonzero(m_ok))}/{n} |",
           f"| MPC prevents lift where #1 does | | {int(np.count_nonzero(both))}/"
           f"{int(np.count_nonzero(c1_ok))} |",
           f"| peak \\|yZMP\\|, median [quartiles] | {q(c['c1_peak'])} | {q(c['mpc_peak'])} |",
           f"| RMS deviation from the driver, deg | {q(c['c1_dev_rms_deg'])} | {q(c['mpc_dev_rms_deg'])} |",
           f"| peak deviation, deg | {q(c['c1_dev_peak_deg'])} | {q(c['mpc_dev_peak_deg'])} |",
           f"| time overriding the driver, s | {q(c['c1_override_s'])} | {q(c['mpc_override_s'])} |",
           "", f"**Less intrusive (RMS deviation) in {less} of {int(np.count_nonzero(both))} cells** "
           f"where both prevent lift; ratio MPC / #1 of the RMS deviation {q(rms[both])}, of the peak "
           f"deviation {q(pk[both])} (median [quartiles]). Correction #1 latches at rest (the paper's "
           "open-loop analysis), so it overrides until the end of every run. The MPC hands back as soon "
           "as the driver's held steering is safe again, which on this grid never happens: the driver "
           "holds the amplitude to the end, and that alone would lift the wheel, so both override for "
           "as long.", "",
           f"Minimum MPC horizon (the paper's question asked of the MPC, `zmp sweep --strategy mpc`): "
           f"{fmt(lo)}–{fmt(hi)} s over {h.count('found')} cells with rollover "
           f"({h.count('not_preventable')} not preventable within 0.8 s), against 0.09–0.66 s of preview "
           "for correction #1. The MPC decides every 10 ms and this linear model lets the steering move "
           "yZMP at once (no tire lag), so a closed loop with a short horizon does what the open-loop "
           "half-cosine needs a long preview for; the rate limit is what bounds it.", ""]
    return out


def brake_text(d: Data) -> list[str]:
    """Braking against correction #1: cells prevented, the preview
    difference and the speed lost, with the model's assumptions."""
    assert d.brake is not None and d.brake_cols is not None
    b = d.brake
    t1, diff = brake_vs_c1(b, d.grids["grid1"])
    rollover = b.mask("found") | b.mask("not_preventable")
    n = int(np.count_nonzero(rollover))
    c1_ok = int(np.count_nonzero(np.isfinite(t1) & rollover))
    both = np.isfinite(diff)
    lost = speed_lost(b, d.brake_cols)
    lost = lost[np.isfinite(lost)]
    dd = diff[both]
    return ["Beyond the paper: the strategy `brake` (docs/braking.md) brakes the outer front wheel, as "
            "roll stability control does: its yaw moment (−side · F_b · T_r/2) and deceleration (F_b/m) "
            "are inputs of the linear model, the speed falls (U(t) = U₀ − ∫a_x dt) and the preview rows "
            "follow it. The guard triggers where correction #1 does (|previewed yZMP| ≥ 1) and holds the "
            "brake until |previewed| < 0.8; the actuator builds up with τ = 0.12 s to 0.9 × the static "
            "front wheel load (8.1 kN) for at most 3 s. Assumptions: the friction circle is ignored "
            "(the braked tire keeps its cornering stiffness), no longitudinal load transfer or pitch, "
            "the model quasi-static in U; on the multibody vehicle, whose tires do have combined slip, "
            "braking at the linear model's preview did not keep the wheels down on the validated grid "
            "(docs/validation.md). Every other cell of the "
            "paper's grid: `zmp sweep --maneuver 1 --strategy brake` against the #1 grid.", "",
            "| Measure | Correction #1 | Braking |", "|---|---|---|",
            f"| cells with rollover (uncorrected peak ≥ 1) | {n} | {n} |",
            f"| cells prevented (peak < 0.98) within 1.5 s of preview | {c1_ok}/{n} | "
            f"{b.count('found')}/{n} |",
            f"| braking prevents lift where #1 does | | {int(np.count_nonzero(both))}/{c1_ok} |",
            f"| min preview where both do, s, median [quartiles] | {q(t1[both])} | "
            f"{q(b.preview[both])} |",
            f"| difference braking − #1, s, median [quartiles] (min … max) | | {q(dd)} "
            f"({fmt(float(dd.min()) if dd.size else math.nan)} … "
            f"{fmt(float(dd.max()) if dd.size else math.nan)}) |",
            f"| speed lost U₀ − U(t_end) at the min preview, m/s, median [quartiles] | 0 | {q(lost)} |",
            "", "Braking alone prevents lift only on the cells closest to the lift boundary: one wheel at "
            "its friction limit gives a yaw moment of about 6.6 kN m, which the driver's held steering "
            "out-powers from a few degrees up. Where it does prevent lift it needs about the preview "
            "correction #1 needs, and costs about 3 m/s of speed.", ""]


def brake_steer_text(d: Data) -> list[str]:
    """brake+steer against steering alone: cells prevented, the minimum
    horizon, and at #1's minimum preview the steering intrusiveness and the
    speed it costs."""
    bs, mh, c, m = d.bs_horizon, d.mpc_horizon, d.bs_compare, d.mpc_compare
    assert bs is not None and mh is not None and c is not None and m is not None
    rollover = bs.mask("found") | bs.mask("not_preventable")
    n = int(np.count_nonzero(rollover))
    both = bs.mask("found") & mh.mask("found")
    dh = (bs.preview - mh.preview)[both]
    shorter, longer = int(np.count_nonzero(dh < -1e-9)), int(np.count_nonzero(dh > 1e-9))
    assert d.bs_cols is not None
    lost_min = speed_lost(bs, d.bs_cols)[both]
    ib, im, rms, pk = intrusion_ratios(c, m)
    ok = c["bs_lift"] < 0.5
    less = int(np.count_nonzero(rms < 1.0))
    return ["Beyond the paper: the strategy `brake+steer` (docs/braking.md) is the MPC with the "
            "signed brake force of one front wheel as a second decision variable (cost ρ_b = 1 per kN² "
            "beside the steering's per deg², the same |normalised yZMP| ≤ 0.9 rows; the force up to "
            "0.9 × the static front wheel load, 8.1 kN, built up at most at that over τ = 0.12 s, "
            "braking at most 3 s per override). The same assumptions as braking's (friction circle "
            "ignored, no load transfer, the QP's prediction at the current speed). Every other cell of "
            "the paper's grid: `zmp sweep --maneuver 1 --strategy brake+steer` against "
            "`--strategy mpc` for the minimum horizon, and `zmp sim --maneuver 1 --strategy "
            "brake+steer --preview T*` at correction #1's minimum preview T* (in the MPC's 0.02 s "
            "steps) against the MPC's run of the section above.", "",
            "| Measure | MPC (steering) | brake+steer |", "|---|---|---|",
            f"| cells with rollover (uncorrected peak ≥ 1) | {n} | {n} |",
            f"| cells prevented (peak < 0.98) within a 0.8 s horizon | {mh.count('found')}/{n} | "
            f"{bs.count('found')}/{n} |",
            f"| min horizon where both do, s, median [quartiles] | {q(mh.preview[both])} | "
            f"{q(bs.preview[both])} |",
            f"| cells with a shorter (longer) min horizon than mpc's | | {shorter} ({longer}) of "
            f"{int(np.count_nonzero(both))} |",
            f"| speed lost at the min horizon, m/s, median [quartiles] | 0 | {q(lost_min)} |",
            f"| at T*: cells without wheel lift | {int(np.count_nonzero(m['mpc_lift'] < 0.5))}/"
            f"{len(m['mpc_lift'])} | {int(np.count_nonzero(ok))}/{len(c['bs_lift'])} |",
            f"| at T*: RMS deviation from the driver, deg | {q(m['mpc_dev_rms_deg'][im])} | "
            f"{q(c['bs_dev_rms_deg'][ib])} |",
            f"| at T*: peak deviation, deg | {q(m['mpc_dev_peak_deg'][im])} | "
            f"{q(c['bs_dev_peak_deg'][ib])} |",
            f"| at T*: speed lost, m/s | 0 | {q(c['bs_speed_lost_mps'][ok])} |",
            f"| at T*: peak brake force, kN | 0 | {q(c['bs_brake_peak_n'][ok] / 1000.0)} |",
            f"| at T*: time braking, s | 0 | {q(c['bs_t_brake_s'][ok])} |",
            "", f"**Less steering (RMS deviation) in {less} of {rms.size} cells** where both prevent "
            f"lift at T*; ratio brake+steer / mpc of the RMS deviation {q(rms)}, of the peak "
            f"deviation {q(pk)} (median [quartiles]). The brake buys the driver's steering back with "
            "speed; on the multibody vehicle the linear model's braking is optimistic "
            "(docs/validation.md), which is why ρ_b keeps the brake the smaller part of the plan.", ""]


def render(d: Data, figs: dict[str, str]) -> str:
    R = rows(d)
    out = ["# zmp against the paper, section 4", "",
           "Generated by `make paper` (python/zmptools/paper/) from the `zmp` CLI; "
           "raw CSV and the commands in `data/`. Linear 3-DOF roll model, exact ZOH at 1 ms, "
           f"U = 26.8 m/s, bank 8°, zero initial state unless said. Grid: amplitudes {AMPLITUDES} deg, "
           f"frequencies {FREQUENCIES} Hz. A min preview is the first preview on the 0.01 s lattice "
           "whose corrected peak |current yZMP| is below 0.98.", "",
           "## Our numbers beside the paper's", "",
           "| # | What | Paper | Ours | Criterion | Agrees? | Notes |",
           "|---|---|---|---|---|---|---|"]
    for k, r in enumerate(R, start=1):
        out.append(f"| {k} | {r.item} | {r.paper} | {r.ours} | {r.criterion} | {yesno(r.agrees)} | {r.note} |")
    judged = [r for r in R if r.agrees is not None]
    out += ["", f"**{sum(bool(r.agrees) for r in judged)} of {len(judged)} judged rows agree.**", ""]
    disagree = [r for r in judged if not r.agrees]
    if disagree:
        out += ["Rows that do not agree:", ""]
        out += [f"- {r.item}: paper {r.paper}, ours {r.ours}." for r in disagree]
        out.append("")
    out += ["## Correction #2 against #1", ""]
    for para in second_correction_text(d):
        out += [para, ""]
    out += ["## Bank angle", ""] + [bank_text(d), ""]
    if d.standard:
        out += ["## The standard tests: fishhook and sine with dwell", ""] + standard_text(d)
    if d.mpc_compare is not None and d.mpc_horizon is not None:
        out += ["## MPC: the least intrusive correction", ""] + mpc_text(d)
    if d.brake is not None and d.brake_cols is not None:
        out += ["## Braking against steering", ""] + brake_text(d)
    if (d.bs_horizon is not None and d.bs_cols is not None and d.bs_compare is not None
            and d.mpc_horizon is not None and d.mpc_compare is not None):
        out += ["## brake+steer against steering alone", ""] + brake_steer_text(d)
    out += ["## Inputs that differ from the paper's printed tables", "",
            "- `vehicles/gmc2500-1989.ini` swaps a and b of Table 2 (a = 1.459 m, b = 1.895 m): with the "
            "printed values the truck oversteers near its critical speed at 26.8 m/s and the Fig. 5 "
            "case needs about 0.6 s (see the file's comment).",
            "- Variations #2 and #3 (`-v2`, `-v3`) keep the roll-centre height of the original truck "
            "(h − h_sr = 0.453 m): Table 3's h_sr (1.06 m, 0.75 m) exceed h.",
            "- Fig. 12(b), as in the paper, keeps the over-correction (28a) and omits only the second "
            "correction (28b) (`zmp sim --no-second-correction`).",
            "- The paper's CARSIM results (dotted lines of Fig. 7, panels 8(b) and 14(b)) are not part "
            "of this report: every number here is the linear roll model's.",
            ""]
    out += ["## Sweep wall times", "",
            "Each grid run of `zmp sweep` as seen from Python (process start, preview tables and the "
            "search) and as the CLI counts its own search, on this 2-core machine shared with other "
            "jobs (so these are upper bounds). Goal of issue 3: the full #1 grid in under 2 s.", "",
            "| Run | Cells | Wall (s) | Search (s) | Threads | Cells/s (search) | Command |",
            "|---|---|---|---|---|---|---|"]
    rest = 0.0
    for name, t in d.timings.items():
        if name not in d.grids:
            rest += t["seconds"]
            continue
        cells = t.get("cells", d.grids[name].cells)
        srch = t.get("search_s")
        cps = f"{cells / srch:.0f}" if srch else ""
        out.append(f"| {name} | {cells} | {t['seconds']:.2f} | {fmt(srch) if srch else '—'} | "
                   f"{t.get('threads', '—')} | {cps} | `{t['command']}` |")
    total = sum(t["seconds"] for t in d.timings.values())
    out += ["", f"All other runs (single cells, peaks, sims, Bode, speed and SSF sweeps, the driver-side "
            f"diagnostic) {rest:.1f} s; total CLI wall time {total:.1f} s.", "", "## Figures", ""]
    captions = {
        "peaks1": "Fig. 5 — peak current yZMP against preview, correction #1, (−8.5°, 0.55 Hz)",
        "sim1": "Fig. 6 — yZMP now and previewed, (a) with and (b) without correction #1",
        "lines1": "Fig. 7 — min preview against frequency, correction #1",
        "contour1": "Fig. 8 — min preview contours, correction #1",
        "bode": "Fig. 9 — Bode plot, steering to current and previewed yZMP (T = 0.33 s)",
        "peaks2": "Fig. 11 — peak current yZMP against preview, correction #2",
        "sim2": "Fig. 12 — yZMP (a) with correction #2 and (b) without its second correction (28b)",
        "lines2": "Fig. 13 — min preview against frequency, correction #2",
        "contour2": "Fig. 14 — min preview contours, correction #2",
        "speed": "Fig. 15 — min preview against speed, with and without tire lag",
        "cg": "Fig. 16 — min preview contours, lowered CG variants",
        "ssf": "Fig. 17 — min preview against SSF",
        "bank": "Fig. 18 — min preview contours at bank 0° and 4°",
        "trim": "Fig. 8 grid with the zero and the trim initial state",
        "lag": "Fig. 7 with tire lag",
        "standard": "Min preview over amplitude × speed: NHTSA fishhook and FMVSS 126 sine with dwell",
        "mpc": "MPC against correction #1: intrusiveness and the minimum MPC horizon",
        "brake": "Braking against correction #1: minimum preview and the speed lost",
        "brake_steer": "brake+steer against steering alone (mpc): cells prevented, minimum "
                       "horizon, steering intrusiveness and the speed lost",
        "moose": "The ISO 3888-2 moose test at 70 km/h with the preview driver, with and "
                 "without correction #1 (scenarios/moose-70.toml; docs/scenarios.md)",
    }
    for key, fname in figs.items():
        out += [f"### {captions.get(key, key)}", "", f"![{captions.get(key, key)}]({fname})", ""]
    return "\n".join(out)
