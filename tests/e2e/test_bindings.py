"""5. A vehicle's own layout: the paper's manoeuvre (Eq. 26, -8.5 deg, 0.55 Hz,
26.8 m/s, 8 deg bank, T = 0.4 s) in lockstep on zmp.dbc, on the J1939 truck
layout and on a GM's and a Toyota's (opendbc's layouts), with each sensor set the layout carries, zmpd
reading it through a binding file.  The INTERVENING instant is measured
against the zmp.dbc run with every sensor (bank from ROAD, roll angle)."""
import pytest

from conftest import ROOT
from helpers import DEGRADED, INTERVENING, paper_config, record, scenario, zmp_sim_trigger

from zmptools import bind
from zmptools.canlink import Link
from zmptools.replay import send_lockstep

DURATION = 1.2          # s: the trigger comes at about 0.5 s
SETS = {"c": (), "b": ("roll_angle",), "a": ("roll_angle", "roll_rate")}
# the zmp-bind --input names of each dropped input, VSS aliases included
NAMES = {"roll_angle": ("roll_angle=",), "roll_rate": ("roll_rate=", "Vehicle.AngularVelocity.Roll="),
         "bank": ("bank=",)}
LAYOUTS = {"zmp": "zmp.args", "j1939": "j1939-vdc.args", "gm": "gm-global-a.args",
           "toyota": "toyota-2017.args"}
_ref = {}


def make_binding(tmp_path, layout, drop):
    """The shipped binding's zmp-bind arguments without the dropped inputs."""
    lines = (ROOT / "bindings" / LAYOUTS[layout]).read_text().splitlines()
    gone = tuple("--input " + n for d in drop for n in NAMES[d]) \
        + tuple("--invert " + d for d in drop)
    keep = [ln for ln in lines if not ln.startswith(gone)]
    args = [a for ln in keep if ln.strip() and not ln.startswith("#") for a in ln.split(None, 1)]
    out = tmp_path / f"{layout}-{'-'.join(drop) or 'full'}.bind.ini"
    assert bind.main(args + ["-o", str(out)]) == 0
    return out


def run(zmpd_factory, iface, tmp_path, binding):
    z = zmpd_factory("-H", "0.4", "-c", paper_config(tmp_path, "return"), "--binding", str(binding))
    scn = scenario(binding=str(binding), duration=DURATION)
    link = Link(iface, layout=scn.layout)
    try:
        res = send_lockstep(link, scn.frames())
    finally:
        link.close()
    assert all(st is not None for _, st in res.ticks), \
        f"a sample got no ZMP_STATUS; zmpd log:\n{z.text()[-1500:]}"
    states = res.states()
    # DEGRADED only while the inputs qualify at the start (3 frames of
    # each, the slowest message's too: daemon/README.md, Trust), and after
    # an input went stale in a stall of this machine
    lead = next((i for i, s in enumerate(states) if s != DEGRADED), len(states))
    degraded = sum(1 for s in states[lead:] if s == DEGRADED)
    assert degraded <= (z.requalified() if degraded else 0), \
        "zmpd was DEGRADED during the run"
    return res, scn


def reference(zmpd_factory, iface, tmp_path, drop=()):
    """INTERVENING on zmp.dbc with every sensor but `drop`, run once."""
    if drop not in _ref:
        res, _ = run(zmpd_factory, iface, tmp_path, make_binding(tmp_path, "zmp", drop))
        _ref[drop] = res.first((INTERVENING,))
    return _ref[drop]


@pytest.mark.parametrize("layout,sset", [("zmp", "c"), ("zmp", "b"), ("zmp", "a"),
                                         ("j1939", "c"), ("j1939", "b"), ("j1939", "a"),
                                         ("gm", "a"), ("toyota", "a")])
def test_manoeuvre_on_a_layout(zmpd_factory, iface, tmp_path, layout, sset):
    binding = make_binding(tmp_path, layout, SETS[sset])
    probe = zmpd_binding_refusal(binding)
    if probe:
        pytest.skip(f"this zmpd does not run sensor set ({sset}) yet: {probe}")
    t_ref = reference(zmpd_factory, iface, tmp_path)
    if layout == "zmp" and sset == "c":
        # the reference itself, against the library's own simulation
        t_sim = zmp_sim_trigger(0.4, 0.01)
        record("binding_reference", intervening_s=t_ref, zmp_sim_s=t_sim)
        assert abs(t_ref - t_sim) <= 0.01 + 1e-9
        return
    res, scn = run(zmpd_factory, iface, tmp_path, binding)
    t_int = res.first((INTERVENING,))
    record("binding_manoeuvre", layout=layout, sensor_set=sset, intervening_s=t_int,
           reference_s=t_ref, delay_ms=round((t_int - t_ref) * 1000, 1),
           sensors=sorted(scn.layout.sensors))
    assert t_ref > 0 and t_int > 0, "no intervention"
    if layout == "zmp":
        # fewer sensors, the same bus: within the goals (10 ms with a roll
        # sensor, 30 ms with yaw rate and lateral acceleration only)
        assert abs(t_int - t_ref) <= (0.03 if sset == "a" else 0.01) + 1e-9
        return
    # No J1939, GM or Toyota message carries the bank: zmpd takes the 8 deg banked
    # curve for a flat one.  Against zmp.dbc with the same sensors and no
    # bank the layout itself must cost nothing (one sample at most) ...
    t_same = reference(zmpd_factory, iface, tmp_path, SETS[sset] + ("bank",))
    record("binding_same_sensors", layout=layout, sensor_set=sset, intervening_s=t_int,
           zmp_no_bank_s=t_same)
    assert abs(t_int - t_same) <= scn.dt + 1e-9
    # ... and the missing bank stays well inside the 0.4 s preview.
    assert abs(t_int - t_ref) <= 0.1


def zmpd_binding_refusal(binding):
    """zmpd's one-line refusal of a binding (an unsupported sensor set), or None."""
    import subprocess
    from conftest import VEHICLE, ZMPD
    p = subprocess.run([str(ZMPD), "-m", str(VEHICLE), "--binding", str(binding),
                        "--replay", "/dev/null"], capture_output=True, text=True)
    return p.stderr.strip().splitlines()[-1] if p.returncode == 2 else None
