"""Every shipped manoeuvre script in closed loop with zmpd over a real bus
(lockstep, as fast as the round trip: zmpd times its corrections by IMU
samples), the driver model in the loop for the follow segments; and each
run's recorded steering trace replayed through `zmp sim --input`.

Each run is recorded (trigger, peaks with and without zmpd, path errors):
`make scenarios-table` turns those records into docs/scenarios.md's table."""
import os
import subprocess
from pathlib import Path

import pytest

from conftest import ROOT, VEHICLE
from helpers import ZMP, closed_run, record

from zmptools import plant
from zmptools import script as S
from zmptools.dbc import Codec
from zmptools.scenario import Scenario

# Functional runs of paths the other e2e files already drive: under
# ASan+UBSan the same zmpd plays every script's frames offline
# (tests/python/test_script_zmpd.py, zmpd --replay), so the sanitized pass
# leaves the scripts' bus runs (minutes under TCG) to the plain one.
pytestmark = pytest.mark.skipif(os.environ.get("ZMP_SANITIZE") == "1",
                                reason="functional bus run: the plain pass runs it; "
                                       "the sanitized zmpd plays the same frames offline")

# make check runs three (the paper's case, the moose test, the braking lane
# change that crosses zmpd's tables: about 1,800 lockstep ticks); `make
# scenarios-table` sets ZMP_E2E_ALL_SCRIPTS=1 and runs every shipped script.
CHECK_SUBSET = ("paper-case-1", "moose-70", "braking-lane-change")
SCRIPTS = sorted(p for p in (ROOT / "scenarios").glob("*.toml")
                 if os.environ.get("ZMP_E2E_ALL_SCRIPTS") == "1" or p.stem in CHECK_SUBSET)


def zmpd_ini(tmp_path: Path, s: S.Script) -> str:
    p = tmp_path / f"zmpd-{s.name}.ini"
    # the closed-loop tests' supervision room under TCG (helpers.LOCKSTEP_STALE_CYCLES)
    p.write_text(s.guard.zmpd_ini("stale_cycles = 100\n"))
    return str(p)


@pytest.mark.parametrize("path", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_script_in_closed_loop_with_zmpd(path, zmpd_factory, iface, tmp_path):
    scn = Scenario.from_script(str(path), Codec())
    s = scn.script
    z = zmpd_factory("-c", zmpd_ini(tmp_path, s))
    # z: a stall of the machine longer than stale_cycles makes an input stale
    # and zmpd re-qualify it (counted), as in the other closed-loop tests
    res = closed_run(scn, iface, f"script-{s.name}", pace=0.0, z=z)
    lib_on, lib_off = S.closed_loop(s, True), S.closed_loop(s, False)
    record(f"script_{s.name}", trigger_s=res.trigger_time(),
           lib_trigger_s=lib_on.t_trigger, peak_zmpd=round(res.peak(), 4),
           peak_lib=round(lib_on.peak(), 4), peak_without=round(res.baseline_peak, 4),
           path_error_zmpd=round(res.peak_path_error(), 3),
           path_error_without=round(lib_off.peak_path_error(), 3),
           driver=s.has_driver(), corrections=res.corrections)
    # zmpd decides on the sample the library's guard does (the same guard,
    # an observer instead of the exact state, tables instead of exact rows)
    if lib_on.t_trigger >= 0:
        assert res.trigger_time() == pytest.approx(lib_on.t_trigger, abs=0.0101)
    else:
        assert res.trigger_time() < 0
    assert res.peak() == pytest.approx(lib_on.peak(), abs=0.05)
    if lib_on.peak() < 0.95:
        assert res.peak() < 1.0
    assert res.baseline_peak == pytest.approx(lib_off.peak(), abs=1e-12)
    if res.brakes_applied:
        # a series has no column for the brake's yaw moment: the trace of a
        # braked run replays the steering and speed only, not the vehicle
        assert s.guard.strategy in S.BRAKING
        return
    replay_trace(res, tmp_path, s.name)


def replay_trace(res: plant.Run, tmp_path: Path, name: str) -> None:
    """The steering zmp-plant put on the wheels (zmpd's corrections in it),
    with the run's speed and bank, replayed open loop through `zmp sim
    --input`: the plant's yZMP back to 1e-9 (zmp sim prints 9 significant
    digits, so 1e-9 of max(1, |yZMP|))."""
    trace = tmp_path / "trace.csv"
    res.write_trace(str(trace))
    out = subprocess.run([str(ZMP), "sim", "--vehicle", str(VEHICLE), "--input", str(trace),
                          "--strategy", "none"], check=True, capture_output=True,
                         text=True).stdout.splitlines()
    assert out[0].split(",")[2] == "yzmp_now"
    ys = [float(line.split(",")[2]) for line in out[1:]]
    assert len(ys) == len(res.rows)
    worst = max(abs(a - r["yzmp_plant"]) / max(1.0, abs(r["yzmp_plant"]))
                for a, r in zip(ys, res.rows))
    record(f"trace_replay_{name}", samples=len(ys), worst=worst)
    assert worst <= 1e-9
