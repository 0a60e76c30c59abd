"""The tools in a vehicle's own layout (--binding): frames encoded from a
binding decode, with cantools and the vehicle's DBC, to the values sent;
and offline, zmp-replay --binding into zmpd --binding --replay gives the
intervention of the zmp.dbc run, also through the .blf/.asc converter."""
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from zmptools.layout import EFF, BoundLayout, ZmpLayout, quantities

ROOT = Path(__file__).resolve().parents[2]
ZMPD = Path(os.environ.get("ZMP_ZMPD", ROOT / "build" / "bin" / "zmpd"))
VEHICLE = str(ROOT / "vehicles" / "gmc2500-1989.ini")
BINDINGS = ("zmp", "j1939-vdc", "gm-global-a", "toyota-2017")
Q = quantities(steer=-0.05, speed=26.8, bank=math.radians(8), imu=(0.21, -0.03, 3.4), phi=0.04)


@pytest.mark.parametrize("name", BINDINGS)
def test_frames_decode_to_the_values_sent(name, monkeypatch):
    monkeypatch.chdir(ROOT)
    lay = BoundLayout(str(ROOT / "bindings" / f"{name}.bind.ini"))
    frames = lay.frames(0, lay.sample_period(), Q)
    assert frames[-1][0] == lay.sample_id           # the sample message last
    seen = set()
    for fid, data in frames:
        msg = lay.db.get_message_by_frame_id(fid & ~EFF)
        assert bool(fid & EFF) == msg.is_extended_frame
        sig = msg.decode(data, decode_choices=False)
        for i in lay.msgs[msg.name]["inputs"]:
            got = sig[i["sig"].name] * i["k"]
            step = abs(i["sig"].scale * i["k"])
            assert got == pytest.approx(Q[i["q"]], abs=step), (msg.name, i["q"])
            seen.add(i["q"])
    assert seen == lay.sensors


def test_zmp_binding_layout_is_the_codec_layout(monkeypatch):
    """The zmp.dbc binding encodes like the tools' own codec (bank and roll
    angle messages apart, which the codec layout does not send)."""
    monkeypatch.chdir(ROOT)
    a = BoundLayout(str(ROOT / "bindings" / "zmp.bind.ini"))
    b = ZmpLayout()
    fa = {fid: d for fid, d in a.frames(0, 0.01, Q)}
    fb = {fid: d for fid, d in b.frames(0, 0.01, Q)}
    for fid in (0x100, 0x101, 0x102, 0x104):
        assert fa[fid] == fb[fid], hex(fid)


def intervening(log, binding=None):
    args = [str(ZMPD), "-m", VEHICLE, "-H", "0.4", "-c", str(ROOT / "tests/daemon/golden/zmpd.ini"),
            "--replay", str(log)]
    if binding:
        args += ["--binding", str(binding)]
    p = subprocess.run(args, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    t = [l for l in p.stderr.splitlines() if "correction return started" in l]
    assert t, p.stderr[-800:]
    return float(t[0].split("t=")[1].split(" ")[0])


def replay(tmp_path, out, *args):
    p = subprocess.run([sys.executable, "-m", "zmptools.replay", "-m", "1", "--duration", "1.2",
                        "-o", str(out), *args], capture_output=True, text=True, cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT / "python")})
    assert p.returncode == 0, p.stderr


@pytest.mark.skipif(not ZMPD.exists(), reason="zmpd not built")
def test_offline_pipeline_on_each_layout(tmp_path):
    ref = tmp_path / "ref.log"
    replay(tmp_path, ref)
    t_ref = intervening(ref)
    assert t_ref == pytest.approx(0.49, abs=1e-9)
    z = tmp_path / "zmp.log"
    replay(tmp_path, z, "--binding", "bindings/zmp.bind.ini")
    assert intervening(z, ROOT / "bindings/zmp.bind.ini") == pytest.approx(t_ref, abs=0.0101)
    # a truck: J1939 PGNs, no bank on its bus, through a Vector BLF log
    blf = tmp_path / "truck.blf"
    replay(tmp_path, blf, "--binding", "bindings/j1939-vdc.bind.ini")
    conv = tmp_path / "truck.log"
    p = subprocess.run([sys.executable, "-m", "zmptools.convert", str(blf), str(conv)],
                       capture_output=True, text=True, cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT / "python")})
    assert p.returncode == 0, p.stderr
    assert "18FEF100#" in conv.read_text()
    t_truck = intervening(conv, ROOT / "bindings/j1939-vdc.bind.ini")
    assert t_ref <= t_truck <= t_ref + 0.1


def test_convert_refuses_what_it_cannot_read(tmp_path):
    bad = tmp_path / "x.asc"
    bad.write_text("")
    p = subprocess.run([sys.executable, "-m", "zmptools.convert", str(bad), str(tmp_path / "o.log")],
                       capture_output=True, text=True, cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT / "python")})
    assert p.returncode == 2 and "Traceback" not in p.stderr
