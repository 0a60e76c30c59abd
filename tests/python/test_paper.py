"""zmptools.paper / report on small synthetic CSVs of the CLI's documented format:
parsing, the grid, the measures the report compares, and a full --cached run
that draws every figure and writes REPORT.md."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "python"))

from zmptools import paper  # noqa: E402
from zmptools.paper import collect, csvdata, derived, report, runner, scenario  # noqa: E402

HEADER = ("maneuver,speed_mps,bank_deg,amplitude_deg,frequency_hz,min_preview_s,status,"
          "peak_uncorrected,peak_at_min_preview")


def cell(a, f, scale=1.0, shift=0.0):
    """A made-up but paper-shaped cell: preview falls with f, rises with |A|."""
    peak = abs(a) / 6.0 * scale
    if peak < 1.0:
        return "", "no_rollover", peak, ""
    t = round(shift + 0.1 + 0.5 * math.sqrt(abs(a) / 24.0) * (0.15 / f) ** 0.6, 2)
    if t > 1.5:
        return "", "not_preventable", peak, ""
    return f"{t:.2f}", "found", peak, "0.975"


def sweep_csv(amps, freqs, maneuver=1, speeds=(26.8,), bank=8.0, **kw):
    lines = [HEADER]
    for u in speeds:
        for a in amps:
            for f in freqs:
                t, st, pk, pm = cell(a, f, shift=kw.get("shift", 0.0) + (0.03 if u < 16 else 0.0),
                                     scale=kw.get("scale", 1.0))
                lines.append(f"{maneuver},{u},{bank},{a},{f},{t},{st},{pk:.4f},{pm}")
    return "\n".join(lines) + "\n"


AMPS = [-24, -16, -8, -4]
FREQS = [0.15, 0.3, 0.55, 0.9, 1.2]


def write_synthetic(data: Path) -> None:
    data.mkdir(parents=True)
    shifts = {"grid1": 0, "grid2": -0.1, "grid1_lag": 0.01, "grid2_lag": -0.09, "grid1_trim": 0.02,
              "grid1_bank0": -0.06, "grid1_bank4": -0.06}
    for name in scenario.GRIDS:
        scale = {"grid1_v2": 0.7, "grid1_v3": 0.4, "grid1_bank0": 0.8}.get(name, 1.0)
        (data / f"{name}.csv").write_text(sweep_csv(AMPS, FREQS, shift=shifts.get(name, -0.05),
                                                    scale=scale))
    for m in (1, 2):
        for suffix in ("", "_trim"):
            (data / f"example{m}{suffix}.csv").write_text(sweep_csv([-8.5], [0.55], m))
        pv = np.arange(0, 0.61, 0.01)
        (data / f"peaks{m}.csv").write_text("preview_s,peak_now\n" + "".join(
            f"{p:.2f},{1.4 - 1.3 * p:.4f}\n" for p in pv))
        (data / f"sides{m}.csv").write_text("preview_s,peak_pos,peak_neg\n" + "".join(
            f"{p:.2f},{1.4 - 1.3 * p:.4f},{0.2 + 0.8 * p:.4f}\n" for p in pv))
        t = np.arange(0, 4, 0.01)
        for suffix, state in (("", "RETURNING"), ("_off", "DRIVER")):
            rows = [f"{x:.3f},{-0.15 * min(x, 1):.5f},{-1.2 * math.sin(x):.4f},"
                    f"{-1.3 * math.sin(x + 0.3):.4f},{state if x > 0.8 else 'DRIVER'}" for x in t]
            (data / f"sim{m}{suffix}.csv").write_text("t_s,steer_rad,yzmp_now,yzmp_preview,state\n"
                                                      + "\n".join(rows) + "\n")
    f = np.logspace(-2, 1, 50)
    (data / "bode.csv").write_text("freq_hz,mag_now,phase_now_deg,mag_preview,phase_preview_deg\n"
                                   + "".join(f"{x},{5 / (1 + x)},{-10 * x},{6 / (1 + x / 2)},{-5 * x}\n"
                                             for x in f))
    (data / "driver_side2.csv").write_text(
        "amplitude_deg,frequency_hz,driver_side_min_preview_s\n"
        + "".join(f"{a},{f},{float(cell(a, f)[0] or 'nan') - 0.15:.2f}\n" for a in AMPS for f in FREQS[:3]))
    speeds = list(range(10, 41, 2))
    (data / "speed_nolag.csv").write_text(sweep_csv([-23], [0.2], speeds=speeds))
    lag = sweep_csv([-23], [0.2], speeds=speeds, shift=0.01)
    (data / "speed_lag.csv").write_text(lag)
    for name in scenario.STANDARD:
        (data / f"{name}.csv").write_text(sweep_csv([2, 6, 10, 14], [0.7], speeds=(10, 22.35, 40)))
    (data / "mpc_horizon.csv").write_text(sweep_csv(AMPS, FREQS, shift=-0.2))
    lines = sweep_csv(AMPS, FREQS, shift=0.05).splitlines()
    (data / "brake.csv").write_text("\n".join(
        [lines[0] + ",speed_lost_mps"]
        + [x + (",2.9" if ",found," in x else ",") for x in lines[1:]]) + "\n")
    lines = sweep_csv(AMPS, FREQS, shift=-0.22).splitlines()
    (data / "brake_steer.csv").write_text("\n".join(
        [lines[0] + ",speed_lost_mps,brake_peak_n,t_brake_s"]
        + [x + (",0.9,1500,3.0" if ",found," in x else ",,,") for x in lines[1:]]) + "\n")
    (data / "bs_compare.csv").write_text(
        "amplitude_deg,frequency_hz,min_preview_s,bs_peak,bs_lift,bs_dev_rms_deg,bs_dev_peak_deg,"
        "bs_override_s,bs_speed_lost_mps,bs_brake_peak_n,bs_t_brake_s\n" + "".join(
            f"{a},{f},0.30,0.83,0,{abs(a) * 0.57},{abs(a) * 0.8},3.5,1.2,1500,3.0\n"
            for a in AMPS for f in FREQS))
    head = ("amplitude_deg,frequency_hz,min_preview_s,c1_peak,c1_lift,c1_dev_rms_deg,"
            "c1_dev_peak_deg,c1_override_s,mpc_peak,mpc_lift,mpc_dev_rms_deg,mpc_dev_peak_deg,"
            "mpc_override_s")
    (data / "mpc_compare.csv").write_text(head + "\n" + "".join(
        f"{a},{f},0.30,0.97,0,{abs(a) * 0.9},{abs(a)},4.0,0.85,0,{abs(a) * 0.6},{abs(a) * 0.8},"
        f"3.5\n" for a in AMPS for f in FREQS))
    for suffix, peak in (("", 0.95), ("_off", 2.1)):
        rows = [f"{x:.3f},{19.4 * x:.3f},{-1.5 * math.sin(x):.4f},{0.1 * x:.4f},0.01,0.01,"
                f"{peak * math.sin(x):.4f},{2 if suffix == '' and 1 < x < 1.5 else 0}"
                for x in np.arange(0, 6, 0.01)]
        (data / f"moose70{suffix}.csv").write_text(derived.MOOSE_COLS + "\n" + "\n".join(rows) + "\n")
    for v, ssf, scale in (("v1", 0.654, 1.0), ("v2", 0.808, 0.7), ("v3", 1.155, 0.2)):
        (data / f"info_{v}.txt").write_text(f"name x\nSSF {ssf}\n")
        (data / f"ssf_{v}.csv").write_text(sweep_csv([-23], [0.16, 0.2], scale=scale,
                                                     shift={"v1": 0, "v2": -0.1, "v3": 0}[v]))


def test_read_csv_types_and_empty_cells():
    cols = csvdata.read_csv(sweep_csv([-4, -24], [0.3]))
    assert cols["amplitude_deg"].dtype == float
    assert list(cols["status"]) == ["no_rollover", "found"]
    assert math.isnan(cols["min_preview_s"][0]) and cols["min_preview_s"][1] > 0


def test_read_csv_rejects_ragged_and_empty():
    with pytest.raises(ValueError):
        csvdata.read_csv("a,b\n1\n")
    with pytest.raises(ValueError):
        csvdata.read_csv("# only a comment\n")


def test_grid_shape_lookup_and_counts():
    g = csvdata.Grid.from_sweep(csvdata.read_csv(sweep_csv(AMPS, FREQS)))
    assert g.preview.shape == (4, 5)
    assert list(g.amplitudes) == [-24, -16, -8, -4]
    assert g.count("no_rollover") == 5 and g.count("found") == 15 and g.cells == 20
    t, st = g.at(-24, 0.15)
    assert st == "found" and t == pytest.approx(float(cell(-24, 0.15)[0]))
    assert g.at(-5, 0.15) == (pytest.approx(math.nan, nan_ok=True), "")


def test_measures_follow_the_synthetic_trends():
    g = csvdata.Grid.from_sweep(csvdata.read_csv(sweep_csv(AMPS, FREQS)))
    n, ok, strict = report.trend(g, "frequency")
    assert n == 12 and ok == n and strict == n
    n, ok, _ = report.trend(g, "amplitude")
    assert n == 10 and ok == n
    mx, a, f = report.grid_max(g)
    assert (a, f) == (-24, 0.15) and mx == pytest.approx(np.nanmax(g.preview))
    g2 = csvdata.Grid.from_sweep(csvdata.read_csv(sweep_csv(AMPS, FREQS, shift=-0.1)))
    d = report.paired(g, g2, fmax=0.8)
    assert d.size == 9 and np.allclose(d, -0.1, atol=0.006)
    assert report.band_share(g) == (15, 15)


def test_trend_counts_a_violation():
    text = sweep_csv([-24], [0.15, 0.3, 0.55]).replace(",0.3,0.", ",0.3,9.")
    g = csvdata.Grid.from_sweep(csvdata.read_csv(text))
    n, ok, _ = report.trend(g, "frequency")
    assert (n, ok) == (2, 1)


def test_ssf_from_info_and_ini(tmp_path):
    assert collect.info_ssf("mass 3255 kg\nSSF: 0.654 (T_r/2h)\n") == 0.654
    assert collect.info_ssf("nothing here") is None
    ini = tmp_path / "v.ini"
    ini.write_text("[vehicle]\nh = 1.234 ; m\nT_r = 1.615\n")
    assert collect.ini_ssf(ini) == pytest.approx(0.654, abs=5e-4)


def test_cached_run_draws_every_figure_and_the_report(tmp_path):
    out = tmp_path / "paper"
    write_synthetic(out / "data")
    assert paper.main(["--out", str(out), "--cached", "--dpi", "40"]) == 0
    text = (out / "REPORT.md").read_text()
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert len(pngs) == 20
    assert "moose test, 70 km/h" in text
    for name in pngs:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"]({name})" in text
    assert "| 1 | (-8.5°, 0.55 Hz), correction #1" in text
    assert "Agrees?" in text and "judged rows agree" in text
    assert "## The standard tests: fishhook and sine with dwell" in text
    assert "**Less intrusive (RMS deviation) in 20 of 20 cells**" in text
    assert "## Braking against steering" in text and "| 2.90 [2.90–2.90] |" in text
    assert "## brake+steer against steering alone" in text
    assert "**Less steering (RMS deviation) in 20 of 20 cells**" in text
    assert "| at T*: speed lost, m/s | 0 | 1.20 [1.20–1.20] |" in text


def test_sim_summary_and_driver_side():
    text = ("peak |yZMP| 1.4184 at t = 1.905 s (max +0.9567, min -1.4184); correction triggered "
            "at t = 0.583 s; wheel lift at t = 1.625 s\n")
    assert derived.parse_summary(text) == (0.9567, 1.4184)
    with pytest.raises(ValueError):
        derived.parse_summary("garbage")
    assert csvdata.driver_side({"yzmp_now": np.array([0.0, 2.1, -0.3])}) == 1
    assert csvdata.driver_side({"yzmp_now": np.array([0.0, 0.4, -1.3])}) == -1
    x = np.array([0.0, 0.1, 0.2])
    assert report.first_below(x, np.array([1.2, 0.97, 0.5])) == 0.1
    assert math.isnan(report.first_below(x, np.array([1.2, 1.1, 1.0])))


ROOT = Path(__file__).resolve().parents[2]
ZMP = ROOT / "build" / "bin" / "zmp"


@pytest.mark.skipif(not ZMP.exists(), reason="build/bin/zmp not built (run make)")
def test_runner_against_the_real_cli(tmp_path):
    r = runner.Runner(str(ZMP), tmp_path, cwd=ROOT)
    cols = csvdata.read_csv(r.run("cell", collect.sweep_args(scenario.VEHICLES["v1"], 1, "-8.5,-2", "0.55")))
    g = csvdata.Grid.from_sweep(cols)
    assert g.cells == 2 and g.at(-2, 0.55)[1] == "no_rollover"
    assert r.timings["cell"]["cells"] == 2 and r.timings["cell"]["command"].startswith("build/bin/zmp sweep")
    assert (tmp_path / "cell.csv").read_text().startswith(csvdata.SWEEP_COLS)
    with pytest.raises(runner.CliError):
        r.run("bad", ["sweep", "--vehicle=/nonexistent.ini", "--maneuver=1", "--amplitude=-8", "--frequency=0.5"])
    again = runner.Runner(str(ZMP), tmp_path, cached=True)
    assert again.run("cell", []) == (tmp_path / "cell.csv").read_text()
