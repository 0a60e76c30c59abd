"""Manoeuvre scripts (zmptools.script) and the sampled series `zmp sim
--input` plays: every shipped script compiles and plays, the shorthands give
the numbers of the flags, bad scripts and bad series give `file:line: key:
what` and exit 2."""
import math
import os
import subprocess
import sys

import pytest

from conftest import ROOT
from zmptools import lib as z
from zmptools import script as S

ZMP = os.environ.get("ZMP_CLI", str(ROOT / "build" / "bin" / "zmp"))
VEH = str(ROOT / "vehicles" / "gmc2500-1989.ini")
SCRIPTS = sorted((ROOT / "scenarios").glob("*.toml"))
PY = [sys.executable, "-m", "zmptools.script"]
ENV = dict(os.environ, PYTHONPATH=str(ROOT / "python"))


def zmp_sim(*args, check=True):
    return subprocess.run([ZMP, "sim", "--vehicle", VEH, *args], capture_output=True,
                          text=True, check=check)


def compile_to(path, tmp_path):
    out = tmp_path / (path.stem + ".csv")
    s = S.load(path)
    with open(out, "w") as f:
        S.write_csv(S.compile_series(s), f)
    return s, out


@pytest.mark.parametrize("path", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_every_shipped_script_plays_in_zmp_sim(path, tmp_path):
    s, csv = compile_to(path, tmp_path)
    r = zmp_sim("--input", str(csv), *s.guard.sim_args(), "--format", "summary")
    assert "peak |yZMP|" in r.stdout
    assert s.ticks() == len(csv.read_text().splitlines()) - 1


@pytest.mark.parametrize("name,flags", [
    ("paper-case-1", ["--maneuver", "1", "--dt", "0.01"]),
    ("paper-case-2", ["--maneuver", "2", "--dt", "0.01", "--preview", "0.5"]),
])
def test_paper_scripts_are_the_flags_exactly(name, flags, tmp_path):
    """The shipped script of a built-in manoeuvre and its flags: the same
    CSV to the last digit."""
    s, csv = compile_to(ROOT / "scenarios" / f"{name}.toml", tmp_path)
    a = zmp_sim("--input", str(csv), *s.guard.sim_args()).stdout
    b = zmp_sim(*flags).stdout
    assert a == b


def test_braking_script_crosses_table_speeds(tmp_path):
    s, _ = compile_to(ROOT / "scenarios" / "braking-lane-change.toml", tmp_path)
    speeds = [r[2] for r in S.compile_series(s)]
    assert speeds[0] == pytest.approx(100 / 3.6) and min(speeds) == pytest.approx(12.5)
    assert len({math.floor(u / 0.5) for u in speeds}) >= 20   # zmpd's 0.5 m/s grid


def test_series_run_matches_python_closed_loop_without_driver():
    """closed_loop() (Python, the library's stepper and guard) is
    zmp_simulate_series on a script without a driver."""
    s = S.load(ROOT / "scenarios" / "banked-curve.toml")
    rows = S.compile_series(s)
    samples, _ = z.simulate_series(s.vehicle, s.guard.config(s.dt), [r[1:] for r in rows])
    loop = S.closed_loop(s, True)
    assert max(abs(a["yzmp_now"] - b["yzmp"]) for a, b in zip(samples, loop.rows)) < 1e-12


def test_superelevation_lowers_the_load_transfer():
    """A right-hand curve with positive (right side down) crossfall needs
    less lateral load transfer than the same curve flat."""
    m = z.build_model(z.load_vehicle(VEH), 27.0)
    st = S._Steady(z.load_vehicle(VEH))
    flat = st.steer_for(27.0, 300.0, 1.0, 0.0)
    bank = math.atan(0.06)
    banked = st.steer_for(27.0, 300.0, 1.0, bank)
    r = preview = z.preview_rows(m, 0.0)
    y_flat = z.rows_eval(r, z.steady_state(m, flat, 0.0), (flat, 0.0))
    y_bank = z.rows_eval(preview, z.steady_state(m, banked, bank), (banked, bank))
    assert abs(y_bank) < abs(y_flat)
    assert z.steady_state(m, banked, bank)[z.X_R] == pytest.approx(27.0 / 300.0)


def test_driver_follows_the_lane_change_and_correction_trades_path_for_lift(tmp_path):
    s = S.load(ROOT / "scenarios" / "moose-70.toml")
    free, corr = S.closed_loop(s, False), S.closed_loop(s, True)
    assert free.peak() > 1.0                       # the truck lifts a wheel
    assert corr.t_trigger > 0 and corr.peak() < free.peak()
    assert corr.peak_path_error() > free.peak_path_error()
    p = tmp_path / "calm.toml"   # ISO 3888-1 at 50 km/h: a driver keeps to the lanes
    p.write_text("version = 1\n[start]\nspeed_kmh = 50\n[[segment]]\nduration_s = 10\n"
                 "[segment.follow]\ncourse = 'iso3888-1'\n")
    calm = S.closed_loop(S.load(p), False)
    assert calm.peak_path_error() < 0.3 and calm.peak() < 0.8
    assert abs(calm.rows[-1]["path_error"]) < 0.05   # back on the line after the course


# ---- bad scripts: a table of (what, script text or files, expected message) --

GOOD = """version = 1
[start]
speed_kmh = 80
[[segment]]
duration_s = 1.0
steer = { kind = "hold", angle_deg = 1.0 }
"""

BAD_SCRIPTS = [
    ("unknown top key", "colour = 'red'\n" + GOOD, ":1: colour: unknown key"),
    ("unknown key after a segment", GOOD + "colour = 'red'\n", ":7: segment.colour: unknown key"),
    ("unknown segment key", GOOD.replace("duration_s = 1.0", "duration_s = 1.0\nwobble_s = 2"),
     ":6: segment.wobble_s: unknown key"),
    ("missing unit", GOOD.replace("angle_deg = 1.0", "angle = 1.0"),
     ":6: segment.steer.angle: a number needs its unit in the key: angle_deg or angle_rad"),
    ("missing speed unit", GOOD.replace("speed_kmh = 80", "speed = 80"),
     ":3: start.speed: a number needs its unit"),
    ("two units", GOOD.replace("speed_kmh = 80", "speed_kmh = 80\nspeed_mps = 20"),
     ":4: start.speed_mps: given twice"),
    ("negative duration", GOOD.replace("duration_s = 1.0", "duration_s = -1.0"),
     ":5: segment.duration_s: -1: a duration must be positive"),
    ("nan", GOOD.replace("angle_deg = 1.0", "angle_deg = nan"),
     ":6: segment.steer.angle_deg: nan is not a finite number"),
    ("overlap", GOOD + "[[segment]]\nstart_s = 0.5\nduration_s = 1.0\n",
     ":8: segment.start_s: 0.5 s overlaps segment 1 which ends at 1 s"),
    ("no version", GOOD.replace("version = 1\n", ""), ":1: version: missing"),
    ("wrong version", GOOD.replace("version = 1", "version = 2"), ":1: version: 2"),
    ("bad kind", GOOD.replace('kind = "hold"', 'kind = "wiggle"'),
     ":6: segment.steer.kind: 'wiggle' is not one of"),
    ("toml syntax", GOOD + "oops = \n", ":7: toml:"),
    ("no segments", "version = 1\n[start]\nspeed_kmh = 80\n", ":1: segment: missing"),
    ("too slow", GOOD.replace("speed_kmh = 80", "speed_kmh = 1"), ":3: start.speed_kmh: 0.2778 m/s"),
    ("follow without duration", GOOD.replace(
        'duration_s = 1.0\nsteer = { kind = "hold", angle_deg = 1.0 }',
        '[segment.follow]\ncourse = "iso3888-2"'), ":4: segment.duration_s: missing: the driver"),
    ("follow unknown course", GOOD.replace(
        'steer = { kind = "hold", angle_deg = 1.0 }', '[segment.follow]\ncourse = "monaco"'),
     ":7: segment.follow.course: 'monaco' is not one of"),
    ("curve with steer", GOOD.replace(
        'steer = { kind = "hold", angle_deg = 1.0 }',
        'steer = { kind = "hold" }\nbank = { kind = "curve", radius_m = 300, crossfall_pct = 6, '
        'direction = "left" }'), ":6: segment.steer: a curve sets the steering"),
    ("brake without decel", GOOD.replace('steer = { kind = "hold", angle_deg = 1.0 }',
                                         'speed = { kind = "brake" }'),
     ":6: segment.speed.decel: missing (decel_mps2 or decel_g)"),
]


@pytest.mark.parametrize("what,text,msg", BAD_SCRIPTS, ids=[b[0] for b in BAD_SCRIPTS])
def test_bad_script_names_file_line_key(what, text, msg, tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    r = subprocess.run(PY + [str(p)], capture_output=True, text=True, env=ENV)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert f"{p}{msg}" in r.stderr, r.stderr


def test_good_script_compiles():
    assert subprocess.run(PY + ["/dev/stdin"], input=GOOD, capture_output=True, text=True,
                          env=ENV).returncode == 0


# ---- bad series: the same rules in the C reader and in a script's csv segment --

HEAD = "t_s,steer_rad,speed_mps,bank_rad\n"
ROWS = "".join(f"{k * 0.01:.6f},0.01,20,0\n" for k in range(10))

BAD_SERIES = [
    ("header", "t,steer,speed,bank\n" + ROWS, ":1: header: not 't_s,steer_rad,speed_mps,bank_rad'"),
    ("nan", HEAD + ROWS.replace("0.030000,0.01", "0.030000,nan"),
     ":5: steer_rad: 'nan' is not a finite number"),
    ("backwards", HEAD + ROWS.replace("0.050000", "0.035000"),
     ":7: t_s: 0.035 does not follow 0.04: time must increase"),
    ("off grid", HEAD + ROWS.replace("0.050000", "0.052000"), ":7: t_s: 0.052 is off the"),
    ("fields", HEAD + ROWS.replace("0.020000,0.01,20,0", "0.020000,0.01,20"),
     ":4: row: not 4 comma-separated fields"),
    ("slow", HEAD + ROWS.replace("0.020000,0.01,20", "0.020000,0.01,0.5"), ":4: speed_mps: 0.5"),
    ("steer", HEAD + ROWS.replace("0.020000,0.01", "0.020000,3"), ":4: steer_rad: 3"),
    ("start", HEAD + ROWS.replace("0.000000,", "0.500000,", 1), ":2: t_s: 0.5"),
]


@pytest.mark.parametrize("what,text,msg", BAD_SERIES, ids=[b[0] for b in BAD_SERIES])
def test_bad_series_in_zmp_sim_and_in_a_script(what, text, msg, tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    r = zmp_sim("--input", str(p), check=False)
    assert r.returncode == 2 and f"{p}{msg}" in r.stderr, r.stderr
    if what in ("start",):
        return
    t = tmp_path / "s.toml"
    t.write_text(f"version = 1\n[start]\nspeed_mps = 20\n[[segment]]\ncsv = '{p}'\n")
    r = subprocess.run(PY + [str(t)], capture_output=True, text=True, env=ENV)
    assert r.returncode == 2 and f"{p}{msg}" in r.stderr, r.stderr


def test_huge_series_is_refused_before_it_is_read(tmp_path):
    """A 10^8-row file (sparse: nothing written) is refused by its size at
    once, by the C reader and by a script's csv segment."""
    p = tmp_path / "huge.csv"
    with open(p, "w") as f:
        f.write(HEAD)
        f.truncate(10**8 * 30)
    r = zmp_sim("--input", str(p), check=False)
    assert r.returncode == 2 and "more than 1000000 rows" in r.stderr, r.stderr
    t = tmp_path / "s.toml"
    t.write_text(f"version = 1\n[start]\nspeed_mps = 20\n[[segment]]\ncsv = '{p}'\n")
    r = subprocess.run(PY + [str(t)], capture_output=True, text=True, env=ENV, timeout=30)
    assert r.returncode == 2 and ":5: segment.csv:" in r.stderr and "1000000 rows" in r.stderr


def test_row_limit_stops_the_read(tmp_path):
    """Just over the limit in rows but small in bytes: stopped at the row."""
    p = tmp_path / "long.csv"
    with open(p, "w") as f:
        f.write(HEAD)
        for k in range(1_000_001):
            f.write(f"{k * 0.01:.2f},0,20,0\n")
    r = zmp_sim("--input", str(p), check=False)
    assert r.returncode == 2 and ":1000002: row: more than 1000000 rows" in r.stderr, r.stderr


def test_input_refuses_manoeuvre_flags(tmp_path):
    p = tmp_path / "ok.csv"
    p.write_text(HEAD + ROWS)
    assert zmp_sim("--input", str(p), "--speed", "20", check=False).returncode == 2
    assert zmp_sim("--input", str(p), "--dt", "0.001", check=False).returncode == 2
    assert zmp_sim("--strategy", "return", "--maneuver", "1", check=False).returncode == 2
    assert zmp_sim("--input", str(p), "--dt", "0.01", "--format", "summary").returncode == 0


@pytest.mark.parametrize("path", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_every_shipped_script_plays_in_zmp_replay(path, tmp_path):
    from zmptools import replay
    out = tmp_path / "run.log"
    assert replay.main(["--script", str(path), "-o", str(out)]) == 0
    s = S.load(path)
    frames = out.read_text().splitlines()
    assert len(frames) > s.ticks()  # every tick's IMU plus the inputs due
    assert all(line.startswith("(") and "#" in line for line in frames)


def test_replay_refuses_script_with_manoeuvre_flags(tmp_path, capsys):
    from zmptools import replay
    rc = replay.main(["--script", str(SCRIPTS[0]), "-A", "3", "-o", str(tmp_path / "x.log")])
    assert rc == 2 and "--amplitude is the script's to set" in capsys.readouterr().err
