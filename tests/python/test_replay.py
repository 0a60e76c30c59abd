"""zmp-replay's frames and logs, without a bus: schedule, values, formats."""
import math
import re
from types import SimpleNamespace

import can
import pytest

from zmptools import dbc, lib as z, replay
from zmptools.decode import main as decode_main
from zmptools.dbc import Codec
from zmptools.scenario import Scenario


def args(**kw):
    a = dict(maneuver="1", amplitude=None, frequency=None, speed=26.8, bank=8.0,
             vehicle=None, duration=0.0, imu_noise=0.0, seed=1)
    a.update(kw)
    return SimpleNamespace(**a)


def test_each_message_at_its_cycle_time_imu_last_in_a_tick():
    scn = Scenario.from_args(args(duration=1.0))
    frames = list(scn.frames())
    c = Codec()
    by = {}
    for t, fid, _ in frames:
        by.setdefault(fid, []).append(t)
    assert len(by[c.frame_id("IMU")]) == 101
    assert len(by[c.frame_id("STEERING")]) == 101
    assert len(by[c.frame_id("VEHICLE_SPEED")]) == 51
    assert len(by[c.frame_id("ROAD")]) == 11
    gaps = {round(b - a, 9) for a, b in zip(by[c.frame_id("VEHICLE_SPEED")],
                                            by[c.frame_id("VEHICLE_SPEED")][1:])}
    assert gaps == {0.02}
    # within one tick IMU comes after the inputs it is computed with
    tick0 = [fid for t, fid, _ in frames if t == 0.0]
    assert tick0[-1] == c.frame_id("IMU")
    assert all(dbc.crc_ok(fid, d) for _, fid, d in frames)


def test_signals_are_the_library_simulation():
    scn = Scenario.from_args(args(duration=2.0))
    c = Codec()
    v = z.load_vehicle()
    p = z.make_profile(z.PROFILE_EVASIVE)
    samples, _ = z.simulate(v, z.sim_config(dt=0.01, profile=p, strategy=z.STRATEGY_NONE,
                                            duration=2.0))
    m = z.build_model(v, 26.8)
    imu = [c.decode(fid, d)[1] for _, fid, d in scn.frames() if fid == c.frame_id("IMU")]
    steer = [c.decode(fid, d)[1] for _, fid, d in scn.frames() if fid == c.frame_id("STEERING")]
    for k in (0, 50, 80, 150):
        x = samples[k]["x"]
        assert imu[k]["YawRate"] == pytest.approx(x[z.X_R], abs=1e-4)
        assert imu[k]["RollRate"] == pytest.approx(x[z.X_PHIDOT], abs=1e-4)
        ay = z.lat_accel(m, x, (samples[k]["steer"], math.radians(8)))
        assert imu[k]["LatAccel"] == pytest.approx(ay, abs=1e-3)
        assert steer[k]["RoadWheelAngle"] == pytest.approx(samples[k]["steer"], abs=5e-5)
    assert steer[100]["RoadWheelAngle"] == pytest.approx(math.radians(-8.5), abs=5e-5)


def test_imu_noise_is_seeded():
    c = Codec()

    def imu(seed, k=1.0):
        scn = Scenario.from_args(args(duration=0.2, imu_noise=k, seed=seed))
        return [d for _, fid, d in scn.frames() if fid == c.frame_id("IMU")]
    assert imu(3) == imu(3)
    assert imu(3) != imu(4)
    assert imu(3, 0.0) != imu(3)


@pytest.mark.parametrize("m", ["fishhook", "sine-dwell", "none"])
def test_other_maneuvers(m):
    scn = Scenario.from_args(args(maneuver=m, amplitude=5.0))
    c = Codec()
    steer = [c.decode(fid, d)[1]["RoadWheelAngle"] for _, fid, d in scn.frames()
             if fid == c.frame_id("STEERING")]
    peak = max(abs(s) for s in steer)
    assert peak == pytest.approx(0.0 if m == "none" else math.radians(5.0), abs=1e-4)


def test_candump_log_is_exactly_the_can_utils_format(tmp_path, capsys):
    out = tmp_path / "run.log"
    assert replay.main(["-o", str(out), "--duration", "0.5", "--t0", "1700000000"]) == 0
    lines = out.read_text().splitlines()
    pat = re.compile(r"^\(\d{10}\.\d{6}\) vcan0 [0-9A-F]{3}#[0-9A-F]{16}$")
    assert lines and all(pat.match(l) for l in lines)
    assert lines[0].startswith("(1700000000.000000) ")
    # python-can and zmp-decode read it back
    msgs = list(can.LogReader(str(out)))
    assert len(msgs) == len(lines)
    assert decode_main([str(out)]) == 0
    assert "IMU #0" in capsys.readouterr().out


@pytest.mark.parametrize("ext", [".asc", ".blf", ".log"])
def test_every_log_format_round_trips(tmp_path, ext):
    out = tmp_path / f"run{ext}"
    assert replay.main(["-o", str(out), "--duration", "0.3", "-m", "fishhook"]) == 0
    scn = Scenario.from_args(args(maneuver="fishhook", duration=0.3))
    want = [(fid, d) for _, fid, d in scn.frames()]
    got = [(m.arbitration_id, bytes(m.data)) for m in can.LogReader(str(out))]
    assert got == want
    offs = [t for t, _, _ in replay.log_frames(str(out))]
    assert offs[0] == 0.0 and offs[-1] == pytest.approx(0.3, abs=1e-6)


def test_decode_flags_bad_crc(tmp_path, capsys):
    c = Codec()
    fid, d = c.encode("IMU", {"YawRate": 0.1})
    bad = bytes([d[0] ^ 0x55]) + d[1:]
    p = tmp_path / "x.log"
    p.write_text(f"(0000000001.000000) vcan0 {fid:03X}#{d.hex().upper()}\n"
                 f"(0000000001.010000) vcan0 {fid:03X}#{bad.hex().upper()}\n"
                 f"(0000000001.020000) vcan0 7FF#00\n")
    assert decode_main([str(p)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "BAD-CRC" not in out[0] and "BAD-CRC" in out[1] and "unknown" in out[2]
