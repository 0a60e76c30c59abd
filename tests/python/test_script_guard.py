"""A script's [guard] with the strategies beyond the paper's corrections
(brake, mpc, brake+steer): the names are the library's table, the brake
actuator and MPC keys reach every tool that plays the script (`zmp sim
--input` through --sim-args, the series through lib.py, zmpd's config, the
library's closed loop), and bad values are `file:line: key: what`, exit 2."""
import subprocess
import sys

import pytest

from conftest import ROOT
from test_script import ENV, PY, compile_to, zmp_sim
from test_script_zmpd import ZMPD
from zmptools import lib as z
from zmptools import script as S

SINE_BRAKE = ROOT / "scenarios" / "sine-brake.toml"

HEAD = "version = 1\n[start]\nspeed_mps = 26.8\nbank_deg = 8\n[guard]\n"
SEG = ("[[segment]]\nduration_s = 2.5\n"
       "steer = { kind = \"sine\", amplitude_deg = -5, frequency_hz = 0.4 }\n")


def script(tmp_path, guard, name="g.toml"):
    p = tmp_path / name
    p.write_text(HEAD + guard + SEG)
    return p


def summary(stdout):
    """zmp sim's summary as numbers: peak, speed lost (0 without braking)."""
    peak = float(stdout.split("peak |yZMP| ")[1].split()[0])
    lost = float(stdout.split("speed lost ")[1].split()[0]) if "speed lost" in stdout else 0.0
    return peak, lost


def test_brake_script_is_the_same_run_in_zmp_sim_the_series_and_the_closed_loop(tmp_path):
    """The shipped braking script: zmp sim --input with its --sim-args, the
    series through lib.py (Guard.config) and the library's closed loop give
    one run (9 printed digits; the two Python paths to 1e-12)."""
    s, csv = compile_to(SINE_BRAKE, tmp_path)
    assert s.guard.strategy == "brake" and s.guard.brake_tau == 0.12
    assert "--brake-duration" in s.guard.sim_args()
    peak, lost = summary(zmp_sim("--input", str(csv), *s.guard.sim_args(),
                                 "--format", "summary").stdout)
    rows = [r[1:] for r in S.compile_series(s)]
    samples, summ = z.simulate_series(s.vehicle, s.guard.config(s.dt), rows)
    assert summ.peak_now == pytest.approx(peak, abs=1e-4)
    assert summ.speed_lost == pytest.approx(lost, abs=1e-3)
    loop = S.closed_loop(s)
    assert max(abs(a["yzmp_now"] - b["yzmp"]) for a, b in zip(samples, loop.rows)) < 1e-12
    assert max(abs(a["brake_force"] - b["brake_force"]) for a, b in zip(samples, loop.rows)) < 1e-9
    # braking keeps this lane change's wheels down; the driver alone lifts one
    off = S.closed_loop(s, correction=False)
    assert off.peak() > 1.05 and loop.peak() < 0.95
    assert 1.0 < summ.speed_lost < 3.0 and summ.brake_peak > 5000


def test_brake_in_the_driver_loop_takes_the_integrated_request_off_the_speed(tmp_path):
    """The ISO 3888-2 driver script braked by the guard: each sample's speed
    is the script's minus the integral of F_b / m, the vehicle's pose moves
    at it, and the driver keeps the steering (brake only)."""
    text = (ROOT / "scenarios" / "moose-70.toml").read_text()
    start = text.index("[guard]")
    end = text.index("[[segment]]")
    p = tmp_path / "moose-brake.toml"
    p.write_text(text[:start] + '[guard]\nstrategy = "brake"\npreview_s = 0.4\n'
                 'latch = false\n\n' + text[end:])
    s = S.load(p)
    free = S.closed_loop(s, correction=False).rows
    run = S.closed_loop(s)
    lost = 0.0
    for r, f in zip(run.rows, free):
        assert r["speed"] == pytest.approx(max(f["speed"] - lost, z.SPEED_MIN), abs=1e-9)
        assert r["steer"] == r["driver"]
        lost += r["brake_force"] / s.vehicle.m * s.dt
    assert lost > 0.5 and run.t_trigger > 0


def test_zmpd_config_of_a_brake_script(tmp_path):
    s = S.load(SINE_BRAKE)
    ini = s.guard.zmpd_ini()
    assert "strategy = brake\n" in ini and "brake_tau = 0.12\n" in ini
    assert "brake_force_max = 0.0\n" in ini and "brake_duration = 3.0\n" in ini
    r = subprocess.run(PY + [str(SINE_BRAKE), "--zmpd-config"], capture_output=True, text=True,
                       env=ENV)
    assert r.returncode == 0 and r.stdout == ini
    # an actuator key left out stays zmpd's default: no line for it
    p = script(tmp_path, 'strategy = "brake"\nbrake_force_kn = 5\n')
    ini = S.load(p).guard.zmpd_ini()
    assert "brake_force_max = 5000.0\n" in ini and "brake_tau" not in ini
    assert S.load(p).guard.sim_args()[-2:] == ["--brake-force", "5000.0"]


def test_mpc_script_is_one_run_in_zmp_sim_the_series_and_the_closed_loop(tmp_path):
    """strategy mpc with its weights: zmp sim --input with --sim-args, the
    series through lib.py and the library's closed loop are one run, the
    MPC's target the driver held at each take-over as zmpd holds it."""
    p = script(tmp_path, 'strategy = "mpc"\npreview_s = 0.4\ny_max = 0.85\nrho = 2\n')
    s, csv = compile_to(p, tmp_path)
    args = s.guard.sim_args()
    assert args[-6:] == ["--mpc-driver", "held", "--y-max", "0.85", "--mpc-rho", "2.0"]
    peak, _ = summary(zmp_sim("--input", str(csv), *args, "--format", "summary").stdout)
    samples, summ = z.simulate_series(s.vehicle, s.guard.config(s.dt),
                                      [r[1:] for r in S.compile_series(s)])
    assert summ.peak_now == pytest.approx(peak, abs=1e-4) and summ.mpc_solves > 0
    assert peak < 0.85 + 0.01
    loop = S.closed_loop(s)
    assert max(abs(a["yzmp_now"] - b["yzmp"]) for a, b in zip(samples, loop.rows)) < 1e-12
    assert max(abs(a["steer"] - b["steer"]) for a, b in zip(samples, loop.rows)) < 1e-12


def test_zmpd_config_of_an_mpc_script_and_zmpd_takes_it(tmp_path):
    """The MPC's weights go to zmpd's [mpc]; zmpd plays the script's frames
    with that config (zmpd --replay) and intervenes."""
    from zmptools.dbc import Codec
    from zmptools.replay import write_log
    from zmptools.scenario import Scenario
    p = script(tmp_path, 'strategy = "brake+steer"\npreview_s = 0.4\ny_max = 0.8\n'
                         'rho_brake = 0.5\nbrake_tau_s = 0.15\n')
    ini = S.load(p).guard.zmpd_ini()
    assert ini.endswith("[mpc]\ny_max = 0.8\nrho_brake = 0.5\n") and "brake_tau = 0.15\n" in ini
    assert "[mpc]" not in S.load(script(tmp_path, 'strategy = "mpc"\n', "d.toml")).guard.zmpd_ini()
    cfg, log, out = tmp_path / "zmpd.ini", tmp_path / "in.log", tmp_path / "out.log"
    cfg.write_text(ini)
    write_log(str(log), Scenario.from_script(str(p), Codec()).frames(), "vcan0")
    r = subprocess.run([ZMPD, "--replay", str(log), "-o", str(out), "-m",
                        str(ROOT / "vehicles" / "gmc2500-1989.ini"), "-c", str(cfg)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "0C1#" in out.read_text()      # ZMP_BRAKE_REQUEST: zmpd braked


def test_strategy_names_are_the_librarys():
    """Every name of zmp_strategy_name's table is one a script takes, or
    refuses only because this libzmp's guard does not run it yet."""
    assert z.strategy_names()[:7] == ["none", "return", "counter", "counter-only", "mpc",
                                      "brake", "brake+steer"]
    for i, n in enumerate(z.strategy_names()):
        assert z.strategy_parse(n) == i


BAD_GUARDS = [
    ("unknown strategy", 'strategy = "abs"',
     ":6: guard.strategy: 'abs' is not one of none, return, counter, counter-only, mpc, brake"),
    ("force without unit", 'strategy = "brake"\nbrake_force = 5000',
     ":7: guard.brake_force: a number needs its unit in the key: brake_force_n or brake_force_kn"),
    ("negative force", 'strategy = "brake"\nbrake_force_n = -1',
     ":7: guard.brake_force_n: -1 must not be negative"),
    ("force beyond zmpd", 'strategy = "brake"\nbrake_force_kn = 70',
     ":7: guard.brake_force_kn: 70000 N beyond zmpd's 60000 N"),
    ("two force units", 'strategy = "brake"\nbrake_force_n = 5000\nbrake_force_kn = 5',
     ":8: guard.brake_force_kn: given twice"),
    ("tau", 'strategy = "brake"\nbrake_tau_s = 5', ":7: guard.brake_tau_s: 5 s outside 0.01..2 s"),
    ("duration", 'strategy = "brake"\nbrake_duration_s = 0',
     ":7: guard.brake_duration_s: 0 s outside 0.01..60 s"),
    ("tau nan", 'strategy = "brake"\nbrake_tau_s = nan',
     ":7: guard.brake_tau_s: nan is not a finite number"),
    ("brake key, steering strategy", 'strategy = "return"\nbrake_tau_s = 0.1',
     ":7: guard.brake_tau_s: only with strategy brake or brake+steer (this one is return)"),
    ("brake key, default strategy", 'brake_duration_s = 2',
     ":6: guard.brake_duration_s: only with strategy brake or brake+steer (this one is return)"),
    ("y_max with brake", 'strategy = "brake"\ny_max = 0.8',
     ":7: guard.y_max: only with strategy mpc or brake+steer (this one is brake)"),
    ("rho_brake with mpc", 'strategy = "mpc"\nrho_brake = 1',
     ":7: guard.rho_brake: only with strategy brake+steer (this one is mpc)"),
    ("y_max range", 'strategy = "mpc"\ny_max = 0', ":7: guard.y_max: 0 outside 0.1..1"),
    ("rho_brake zero", 'strategy = "brake+steer"\nrho_brake = 0',
     ":7: guard.rho_brake: 0 outside 1e-06..100000"),
    ("y_max string", 'strategy = "mpc"\ny_max = "high"', ":7: guard.y_max: 'high' is not a number"),
    ("rho negative", 'strategy = "mpc"\nrho = -1', ":7: guard.rho: -1 outside 0..10000"),
    ("mpc horizon", 'strategy = "mpc"\npreview_s = 1.0',
     ":7: guard.preview_s: the MPC's horizon is 0.02 to 0.8 s (steps of 0.02 s)"),
]


@pytest.mark.parametrize("what,guard,msg", BAD_GUARDS, ids=[b[0] for b in BAD_GUARDS])
def test_bad_guard_names_file_line_key(what, guard, msg, tmp_path):
    p = script(tmp_path, guard + "\n")
    r = subprocess.run(PY + [str(p)], capture_output=True, text=True, env=ENV)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert f"{p}{msg}" in r.stderr, r.stderr


def test_brake_steer_is_taken_once_the_librarys_guard_runs_it(tmp_path):
    """The name is in the library's table from the start; a script takes it
    exactly when zmp_guard_init does, with its keys."""
    gc = z.GuardLogic.default_config()
    gc.strategy = z.STRATEGY_BRAKE_STEER
    try:
        z.GuardLogic(gc)
        built = True
    except z.ZmpError:
        built = False
    p = script(tmp_path, 'strategy = "brake+steer"\nrho_brake = 0.5\nbrake_tau_s = 0.1\n')
    r = subprocess.run(PY + [str(p), "--sim-args"], capture_output=True, text=True, env=ENV)
    if not built:
        assert r.returncode == 2
        assert f"{p}:6: guard.strategy: 'brake+steer' is not built in this libzmp" in r.stderr
        return
    assert r.returncode == 0, r.stderr
    assert "--strategy brake+steer" in r.stdout and "--rho-brake 0.5" in r.stdout
    assert "--brake-tau 0.1" in r.stdout


def test_brake_steer_paper_case_in_zmp_sim_the_series_and_the_closed_loop(tmp_path):
    """The paper's case with [guard] strategy = "brake+steer" at its 0.33 s
    (17 MPC steps, the CLI's lround: round() would give 16): zmp sim --input,
    the series through lib.py and the library's closed loop are one run; it
    keeps the wheels down, and both brakes and steers."""
    text = (ROOT / "scenarios" / "paper-case-1.toml").read_text()
    p = tmp_path / "paper-bs.toml"
    p.write_text(text.replace('strategy = "return"', 'strategy = "brake+steer"'))
    s, csv = compile_to(p, tmp_path)
    assert s.guard.strategy == "brake+steer" and s.guard.mpc_config().horizon == 17
    out = zmp_sim("--input", str(csv), *s.guard.sim_args(), "--format", "summary").stdout
    peak, lost = summary(out)
    _, summ = z.simulate_series(s.vehicle, s.guard.config(s.dt),
                                [r[1:] for r in S.compile_series(s)])
    assert summ.peak_now == pytest.approx(peak, abs=1e-4)
    assert summ.speed_lost == pytest.approx(lost, abs=1e-3)
    assert peak < 0.9 + 0.01 and summ.brake_peak > 0 and summ.dev_rms > 0
    loop = S.closed_loop(s)
    assert loop.peak() < 0.95
    assert max(r["brake_force"] for r in loop.rows) > 0
    # the MPC's target the driver held at the take-over in both (zmpd's)
    assert loop.peak() == pytest.approx(summ.peak_now, abs=1e-12)
    assert any(r["steer"] != r["driver"] for r in loop.rows)
    assert loop.rows[-1]["speed"] < loop.rows[0]["speed"] - 0.1


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
