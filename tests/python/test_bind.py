"""zmp-bind: what it writes from real layouts, and the one-line refusal (exit
2, no traceback) of every bad DBC or binding request."""
import math
import subprocess
import sys
from pathlib import Path

import pytest

from zmptools import bind

ROOT = Path(__file__).resolve().parents[2]
GM = str(ROOT / "dbc" / "vehicles" / "gm_global_a_trimmed.dbc")
J1939 = str(ROOT / "dbc" / "j1939-vdc.dbc")
ZMP = str(ROOT / "dbc" / "zmp.dbc")

GM_ARGS = ["--dbc", GM, "--input", "yaw_rate=EBCMVehicleDynamic.YawRate2",
           "--scale", "yaw_rate=0.017453292519943295",
           "--input", "lat_accel=EBCMVehicleDynamic.LateralAcceleration",
           "--input", "steering_wheel_angle=PSCMSteeringAngle.SteeringWheelAngle",
           "--steering-ratio", "16", "--input", "speed=ECMVehicleSpeed.VehicleSpeed",
           "--cycle-time", "EBCMVehicleDynamic=10", "--cycle-time", "PSCMSteeringAngle=10",
           "--cycle-time", "ECMVehicleSpeed=100"]


class Done:
    def __init__(self, rc, err):
        self.returncode, self.stderr = rc, err


@pytest.fixture
def run(capsys, monkeypatch):
    """zmp-bind in this process (cantools imported once), from the tree's
    root like a user in a checkout; any exception escaping is a failure."""
    monkeypatch.chdir(ROOT)

    def go(args, tmp_path):
        out = tmp_path / "out.bind.ini"
        capsys.readouterr()
        try:
            rc = bind.main([*args, "-o", str(out)])
        except SystemExit as e:
            rc = e.code
        return Done(rc, capsys.readouterr().err), out
    return go


def ini(text):
    """{section: {key: value}} of a binding file."""
    out, sec = {}, None
    for line in text.splitlines():
        line = line.split(" ;")[0].strip()
        if not line or line.startswith(";"):
            continue
        if line.startswith("["):
            sec = out.setdefault(line[1:-1], {})
        else:
            k, v = (x.strip() for x in line.split("=", 1))
            sec[k] = v
    return out


def refused(p, *words):
    assert p.returncode == 2, p.stderr
    assert "Traceback" not in p.stderr
    lines = [l for l in p.stderr.splitlines() if l.startswith("zmp-bind:")]
    assert len(lines) == 1, p.stderr
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


def test_gm_default_status_id_collides_with_lka_steering(run, tmp_path):
    p, _ = run(GM_ARGS, tmp_path)
    refused(p, "0x180", "ASCMLKASteeringCmd", "--output-id status=")


def test_gm_binding_with_free_ids(run, tmp_path):
    p, out = run(GM_ARGS + ["--output-id", "status=0x7A0", "--output-id", "correction=0x7A1",
                            "--output-id", "diag=0x000007A2"], tmp_path)
    assert p.returncode == 0, p.stderr
    b = ini(out.read_text())
    # the brake request keeps zmp's default, free on this bus
    assert b["output"] == {"status": "0x7A0", "correction": "0x7A1", "diag": "0x000007A2",
                           "brake": "0x0C1"}
    sw = b["input steering_wheel_angle"]
    assert (sw["start_bit"], sw["length"], sw["byte_order"], sw["signed"]) == ("15", "16", "motorola", "1")
    assert float(sw["scale"]) == pytest.approx(math.pi / 180)
    assert b["binding"]["steering_ratio"] == "16"
    assert b["binding"]["sample_on"] == "EBCMVehicleDynamic"
    assert float(b["input speed"]["scale"]) == pytest.approx(0.44704)   # mph
    assert float(b["input lat_accel"]["scale"]) == 1.0                   # m/s2
    assert b["message EBCMVehicleDynamic"]["cycle_ms"] == "10"


def test_output_id_the_car_uses_is_refused(run, tmp_path):
    p, _ = run(GM_ARGS + ["--output-id", "status=0x1E5"], tmp_path)
    refused(p, "0x1E5", "PSCMSteeringAngle")


def test_j1939_by_pgn_and_vss_names(run, tmp_path):
    p, out = run(["@" + str(ROOT / "bindings" / "j1939-vdc.args")], tmp_path)
    assert p.returncode == 0, p.stderr
    b = ini(out.read_text())
    assert b["message VDC2"]["pgn"] == "61449"
    assert b["message CCVS1"]["pgn"] == "65265"
    assert float(b["input speed"]["scale"]) == pytest.approx(1 / 3.6)
    assert float(b["input roll_rate"]["scale"]) == pytest.approx(math.pi / 180)
    assert "id" not in b["message VDC2"]
    p, out = run(["@" + str(ROOT / "bindings" / "j1939-vdc.args"),
                  "--source-address", "VDC2=0x0B"], tmp_path)
    assert ini(out.read_text())["message VDC2"]["source_address"] == "0x0B"


def test_zmp_layout_counter_and_crc(run, tmp_path):
    p, out = run(["@" + str(ROOT / "bindings" / "zmp.args")], tmp_path)
    assert p.returncode == 0, p.stderr
    m = ini(out.read_text())["message IMU"]
    assert (m["counter_start_bit"], m["counter_length"], m["counter_modulus"]) == ("8", "4", "16")
    assert m["checksum_kind"] == "zmp_crc8" and m["unused_bits"] == "zero"


BASE = ["--dbc", ZMP, "--input", "yaw_rate=IMU.YawRate", "--input", "lat_accel=IMU.LatAccel",
        "--input", "road_wheel_angle=STEERING.RoadWheelAngle", "--input", "speed=VEHICLE_SPEED.Speed"]


@pytest.mark.parametrize("change,words", [
    (["--input", "roll_rate=NOPE.RollRate"], ["no message 'NOPE'"]),
    (["--input", "roll_rate=IMU.Nope"], ["no signal 'Nope' in message IMU", "YawRate"]),
    (["--input", "roll_rate=IMU"], ["not MESSAGE.SIGNAL"]),
    (["--input", "pitch=IMU.RollRate"], ["unknown input 'pitch'"]),
    (["--input", "roll_angle=IMU.RollRate"], ["rad/s", "is a rate, angle expected"]),
    (["--input", "yaw_rate=IMU.RollRate"], ["yaw_rate is already bound"]),
    (["--steering-ratio", "15"], ["only for steering_wheel_angle"]),
    (["--invert", "bank"], ["--invert bank: that input is not bound"]),
    (["--scale", "yaw_rate=abc"], ["not a number"]),
    (["--sample-on", "ZMP_DIAG"], ["not a message of a bound input"]),
    (["--checksum", "honda"], ["not one of zmp_crc8, toyota"]),
    (["--output-id", "status=0x101"], ["collides with message STEERING"]),
    (["--output-id", "status=0x20000000"], ["outside 0..0x1FFFFFFF"]),
    (["--output-id", "horn=0x7A0"], ["not one of status, correction, diag, brake"]),
    (["--output-id", "status=0x7A0", "--output-id", "brake=0x7A0"], ["share an id"]),
    (["--output-id", "status=0x7A0", "--output-id", "diag=0x7A0"], ["share an id"]),
    (["--source-address", "IMU=0x0B"], ["not a J1939 message"]),
])
def test_bad_requests(run, tmp_path, change, words):
    p, _ = run(BASE + change, tmp_path)
    refused(p, *words)


def test_missing_inputs_and_ratio(run, tmp_path):
    p, _ = run(["--dbc", ZMP, "--input", "yaw_rate=IMU.YawRate"], tmp_path)
    refused(p, "missing --input for steering, speed, lat_accel")
    p, _ = run(["--dbc", J1939, "--input", "yaw_rate=VDC2.YawRate", "--input",
                "lat_accel=VDC2.LateralAcceleration", "--input",
                "steering_wheel_angle=VDC2.SteeringWheelAngle", "--input",
                "speed=CCVS1.WheelBasedVehicleSpeed"], tmp_path)
    refused(p, "needs --steering-ratio")


def test_unknown_unit_asks_for_scale(run, tmp_path):
    i = GM_ARGS.index("--scale")
    args = GM_ARGS[:i] + GM_ARGS[i + 2:]
    p, _ = run(args + ["--output-id", "status=0x7A0"], tmp_path)
    refused(p, "EBCMVehicleDynamic.YawRate2", "unknown unit 'grad/s'", "--scale")


def test_missing_cycle_time(run, tmp_path):
    i = GM_ARGS.index("ECMVehicleSpeed=100")
    args = GM_ARGS[:i - 1] + GM_ARGS[i + 1:]
    p, _ = run(args + ["--output-id", "status=0x7A0"], tmp_path)
    refused(p, "ECMVehicleSpeed has no GenMsgCycleTime", "--cycle-time ECMVehicleSpeed=MS")


def write_dbc(tmp_path, body):
    p = tmp_path / "bad.dbc"
    p.write_text('VERSION ""\nNS_ :\nBS_:\nBU_: A\n' + body +
                 'BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;\n'
                 'BA_DEF_DEF_ "GenMsgCycleTime" 10;\n')
    return str(p)


REQ = ("BO_ 256 SENS: 8 A\n"
       " SG_ Yaw : 0|16@1- (0.01,0) [-300|300] \"deg/s\" A\n"
       " SG_ Ay : 16|16@1- (0.001,0) [-30|30] \"m/s^2\" A\n"
       " SG_ Swa : 32|16@1- (0.1,0) [-900|900] \"deg\" A\n"
       " SG_ V : 48|16@1+ (0.01,0) [0|300] \"km/h\" A\n")
REQ_ARGS = ["--input", "yaw_rate=SENS.Yaw", "--input", "lat_accel=SENS.Ay",
            "--input", "steering_wheel_angle=SENS.Swa", "--steering-ratio", "15",
            "--input", "speed=SENS.V"]


def test_a_good_hand_written_dbc(run, tmp_path):
    p, out = run(["--dbc", write_dbc(tmp_path, REQ)] + REQ_ARGS, tmp_path)
    assert p.returncode == 0, p.stderr
    assert float(ini(out.read_text())["input speed"]["scale"]) == pytest.approx(1 / 3.6)


@pytest.mark.parametrize("extra,args,words", [
    # overlapping signals: cantools' strict load refuses the DBC
    (" SG_ Roll : 40|16@1- (0.01,0) [-300|300] \"deg/s\" A\n", [], ["overlapping"]),
    # a multiplexed signal bound without its multiplexer value
    ("BO_ 257 MUXED: 8 A\n SG_ Page M : 0|8@1+ (1,0) [0|255] \"\" A\n"
     " SG_ Roll m3 : 8|16@1- (0.01,0) [-300|300] \"deg/s\" A\n",
     ["--input", "roll_rate=MUXED.Roll"], ["multiplexed", "MUXED.Roll@3"]),
    ("BO_ 257 MUXED: 8 A\n SG_ Page M : 0|8@1+ (1,0) [0|255] \"\" A\n"
     " SG_ Roll m3 : 8|16@1- (0.01,0) [-300|300] \"deg/s\" A\n",
     ["--input", "roll_rate=MUXED.Roll@4"], ["not sent with multiplexer value 4"]),
    # a 64-bit signal
    ("BO_ 258 WIDE: 8 A\n SG_ Roll : 0|64@1- (1e-12,0) [-3|3] \"rad/s\" A\n",
     ["--input", "roll_rate=WIDE.Roll"], ["64 bits", "not exact"]),
    # a unit nobody knows
    ("BO_ 258 ODD: 8 A\n SG_ Roll : 0|16@1- (0.01,0) [-3|3] \"furlong/fortnight\" A\n",
     ["--input", "roll_rate=ODD.Roll"], ["ODD.Roll", "unknown unit 'furlong/fortnight'", "--scale"]),
    # and no DBC at all
    ("BO_ garbage\n", [], ["not a DBC cantools can read"]),
])
def test_bad_dbcs(run, tmp_path, extra, args, words):
    body = REQ + extra if not extra.startswith(" SG_") else REQ + extra
    p, _ = run(["--dbc", write_dbc(tmp_path, body)] + REQ_ARGS + args, tmp_path)
    refused(p, *words)


def test_a_multiplexed_signal_with_its_value(run, tmp_path):
    extra = ("BO_ 257 MUXED: 8 A\n SG_ Page M : 0|8@1+ (1,0) [0|255] \"\" A\n"
             " SG_ Roll m3 : 8|16@1- (0.01,0) [-300|300] \"deg/s\" A\n")
    p, out = run(["--dbc", write_dbc(tmp_path, REQ + extra)] + REQ_ARGS +
                 ["--input", "roll_rate=MUXED.Roll@3"], tmp_path)
    assert p.returncode == 0, p.stderr
    b = ini(out.read_text())
    assert b["input roll_rate"]["mux_value"] == "3"
    assert b["message MUXED"]["mux_start_bit"] == "0"


def test_no_such_dbc(run, tmp_path):
    p, _ = run(["--dbc", str(tmp_path / "none.dbc")] + REQ_ARGS, tmp_path)
    refused(p, "no such file")


def test_units_table():
    class S:
        unit = "degrees/sec"
    assert bind.si_scale(S, "rate", "x") == pytest.approx(math.pi / 180)
    for unit, kind, k in (("kph", "speed", 1 / 3.6), ("m/s2", "accel", 1.0), ("g", "accel", 9.80665),
                          ("°", "angle", math.pi / 180), ("rad/s", "rate", 1.0), ("mph", "speed", 0.44704)):
        S.unit = unit
        assert bind.si_scale(S, kind, "x") == pytest.approx(k)


def test_help_has_examples():
    p = subprocess.run([sys.executable, "-m", "zmptools.bind", "--help"], capture_output=True,
                       text=True, cwd=ROOT, env={"PYTHONPATH": str(ROOT / "python")})
    assert p.returncode == 0 and "examples:" in p.stdout and "--output-id" in p.stdout
