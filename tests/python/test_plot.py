"""zmp-plot draws a run CSV (here from a library simulation, no bus)."""
import math

import pytest

from zmptools import lib as z
from zmptools import plot
from zmptools.plant import COLUMNS, Run


def library_run(strategy):
    v = z.load_vehicle()
    p = z.make_profile(z.PROFILE_EVASIVE)
    samples, _ = z.simulate(v, z.sim_config(dt=0.01, profile=p, strategy=strategy, preview=0.4))
    r = Run()
    for s in samples:
        x = s["x"]
        row = {c: 0.0 for c in COLUMNS}
        row.update(t_s=s["t"], driver_rad=z.profile_eval(p, s["t"]), steer_rad=s["steer"],
                   yzmp_plant=s["yzmp_now"], yzmp_now=s["yzmp_now"],
                   yzmp_preview=s["yzmp_preview"], state=2 if s["active"] else 0,
                   horizon_s=0.4, corr_applied=s["active"], V=x[z.X_V], r=x[z.X_R],
                   phidot=x[z.X_PHIDOT], phi=x[z.X_PHI])
        r.rows.append(row)
    return r


def test_plot_writes_a_png_of_two_runs(tmp_path):
    a, b = library_run(z.STRATEGY_RETURN), library_run(z.STRATEGY_NONE)
    assert a.peak() < 1.0 < b.peak()
    pa, pb = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_csv(str(pa))
    b.write_csv(str(pb))
    back = plot.read_run(str(pa))
    assert back.kind == "plant"
    assert math.isclose(max(back.series["yzmp_plant"][1]), a.peak(), rel_tol=1e-5)
    out = tmp_path / "fig.png"
    assert plot.main([str(pa), str(pb), "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out.stat().st_size > 20000


def test_plot_reads_a_zmp_sim_csv_and_omits_what_it_lacks(tmp_path):
    # the columns of `zmp sim`: no plant, no roll; the guard's state by name
    p = tmp_path / "sim.csv"
    lines = ["t_s,steer_rad,yzmp_now,yzmp_preview,state"]
    for k in range(300):
        t = k * 0.01
        st = "DRIVER" if t < 0.5 else ("RETURNING" if t < 1.4 else "HOLD")
        lines.append(f"{t:.2f},{-0.1 * math.sin(t):.6g},{0.9 * math.sin(t):.6g},{1.1 * math.sin(t):.6g},{st}")
    p.write_text("\n".join(lines) + "\n")
    run = plot.read_run(str(p))
    assert run.kind == "sim"
    assert plot.trigger_time(run) == 0.5
    out = tmp_path / "sim.png"
    assert plot.plot([("sim", run)], str(out)) == ["steer", "yzmp", "state"]
    assert out.read_bytes()[:4] == b"\x89PNG"


def write_bus_log(path, codec, n=200, trigger=80):
    """What candump -L records on zmpd's bus: the vehicle's frames and zmpd's
    answers, each with its Counter and Crc."""
    lines = []
    for k in range(n):
        t = k * 0.01
        frames = [codec.encode("STEERING", {"RoadWheelAngle": -0.15 * math.sin(2 * t)}),
                  codec.encode("IMU", {"YawRate": 0.1, "RollRate": 0.2 * math.sin(2 * t), "LatAccel": 1.0}),
                  codec.encode("ZMP_STATUS", {"ImuCounterEcho": k & 15, "YzmpNow": 0.01 * k,
                                              "YzmpPreview": 0.012 * k, "PreviewHorizon": 0.4,
                                              "State": 2 if k >= trigger else 0, "TimeToLift": 0.3})]
        if k >= trigger:
            frames.append(codec.encode("ZMP_CORRECTION", {"SteerRequest": -0.05, "Active": 1, "Strategy": 1}))
        for fid, data in frames:
            lines.append(f"({1000 + t:.6f}) vcan0 {fid:03X}#{data.hex().upper()}")
    lines.append("(1002.500000) vcan0 7FF#0011223344556677")     # not in zmp.dbc: skipped
    path.write_text("\n".join(lines) + "\n")


def test_plot_reads_a_candump_log_of_the_bus(tmp_path):
    from zmptools.dbc import Codec
    log = tmp_path / "bus.log"
    write_bus_log(log, Codec())
    run = plot.read_run(str(log))
    assert run.kind == "log"
    assert len(run.series["yzmp_preview"][0]) == 200
    assert run.horizon == 0.4
    assert math.isclose(plot.trigger_time(run), 0.8, abs_tol=1e-6)
    assert plot.correction_span(run)[0] == plot.trigger_time(run)
    out = tmp_path / "bus.png"
    assert plot.main([str(log), "-o", str(out)]) == 0
    assert plot.plot([("bus", run)], str(out)) == ["steer", "yzmp", "state", "roll"]


def test_plot_refuses_what_it_cannot_read_in_one_line(tmp_path, capsys):
    bad = tmp_path / "x.csv"
    bad.write_text("a,b\n1,2\n")
    assert plot.main([str(bad), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a candump -L log" in err[0]


# ---- the braking panel ------------------------------------------------------

def zmp_sim_csv(tmp_path, *args):
    """`zmp sim`'s CSV of the paper's case (CLI, as a user makes it)."""
    import subprocess
    from conftest import ROOT
    p = tmp_path / "sim.csv"
    with open(p, "w") as f:
        subprocess.run([str(ROOT / "build" / "bin" / "zmp"), "sim", "--vehicle",
                        str(ROOT / "vehicles" / "gmc2500-1989.ini"), "--maneuver", "1",
                        "--amplitude", "-4", "--frequency", "0.6", "--dt", "0.01", *args],
                       stdout=f, stderr=subprocess.DEVNULL, check=True)
    return p


def test_braking_panel_of_a_zmp_sim_brake_run(tmp_path):
    """zmp sim --strategy brake's CSV (speed_mps, brake_force_n, the guard's
    BRAKING/BRAKE_RELEASE states by name): a braking panel with the force and
    the speed it costs; the same run without braking has none."""
    braked = plot.read_run(str(zmp_sim_csv(tmp_path, "--strategy", "brake", "--preview", "0.4")))
    assert braked.kind == "sim" and plot.brakes(braked)
    force = braked.series["brake_force_n"][1]
    speed = braked.series["speed_mps"][1]
    assert max(force) > 5000 and speed[0] - speed[-1] > 1.0
    states = set(braked.series["state"][1])
    assert {plot.GUARD_STATES.index("BRAKING"), plot.GUARD_STATES.index("BRAKE_RELEASE")} <= states
    assert plot.trigger_time(braked) == next(t for t, f in zip(*braked.series["brake_force_n"])
                                             if f > 0) - 0.01
    plain = plot.read_run(str(zmp_sim_csv(tmp_path, "--no-correction")))
    assert not plot.brakes(plain)
    out = tmp_path / "brake.png"
    assert plot.plot([("brake", braked), ("driver alone", plain)], str(out)) == \
        ["steer", "yzmp", "state", "brake"]
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert plot.panels_for([("driver alone", plain)]) == ["steer", "yzmp", "state"]


def test_braking_panel_of_a_plant_run(tmp_path, capsys):
    """A zmp-plant CSV with the brake ECU's columns (brake_request_n,
    brake_applied_n, speed_mps): the panel appears when the brakes acted, not
    for a steering run whose brake columns are all zero."""
    v = z.load_vehicle()
    p = z.make_profile(z.PROFILE_EVASIVE, -4 * math.pi / 180, 0.6)
    samples, summ = z.simulate(v, z.sim_config(dt=0.01, profile=p, strategy=z.STRATEGY_BRAKE,
                                               preview=0.4))
    r = library_run(z.STRATEGY_RETURN)
    assert not plot.brakes(plot.read_run(_write(r, tmp_path / "steer.csv")))
    r = Run()
    for s in samples:
        row = {c: 0.0 for c in COLUMNS}
        row.update(t_s=s["t"], steer_rad=s["steer"], yzmp_plant=s["yzmp_now"],
                   yzmp_now=s["yzmp_now"], yzmp_preview=s["yzmp_preview"],
                   speed_mps=s["speed"], brake_request_n=s["brake_force"],
                   brake_applied_n=s["brake_force"], brake_active=int(s["brake_force"] > 0))
        r.rows.append(row)
    run = plot.read_run(_write(r, tmp_path / "brake.csv"))
    assert run.kind == "plant" and plot.brakes(run)
    assert max(run.series["brake_applied_n"][1]) == pytest.approx(summ.brake_peak, rel=1e-6)
    out = tmp_path / "plant.png"
    assert plot.main([str(tmp_path / "brake.csv"), "-o", str(out)]) == 0
    assert "(plant: steer, yzmp, state, brake, roll)" in capsys.readouterr().err


def test_braking_panel_of_a_bus_log(tmp_path):
    """ZMP_BRAKE_REQUEST's BrakeForce and VEHICLE_SPEED from a candump log."""
    from zmptools.dbc import Codec
    codec = Codec()
    log = tmp_path / "bus.log"
    write_bus_log(log, codec)
    lines = log.read_text().splitlines()
    for k in range(200):
        fid, data = codec.encode("VEHICLE_SPEED", {"Speed": 26.8 - 0.01 * max(0, k - 80)})
        lines.append(f"({1000 + k * 0.01:.6f}) vcan0 {fid:03X}#{data.hex().upper()}")
        if k >= 80:
            fid, data = codec.encode("ZMP_BRAKE_REQUEST", {
                "Active": 1, "Strategy": 1, "BrakeForce": min(8000, 100 * (k - 79)),
                "Wheel": 1, "YawMomentRequest": 0, "DecelRequest": 1.0})
            lines.append(f"({1000 + k * 0.01:.6f}) vcan0 {fid:03X}#{data.hex().upper()}")
    log.write_text("\n".join(sorted(lines[:-1]) + lines[-1:]) + "\n")
    run = plot.read_run(str(log))
    assert plot.brakes(run) and max(run.series["brake_request_n"][1]) == 8000
    assert plot.speed_of(run) == "V_x"
    assert plot.plot([("bus", run)], str(tmp_path / "bus.png")) == \
        ["steer", "yzmp", "state", "brake", "roll"]


def _write(r, path):
    r.write_csv(str(path))
    return str(path)
