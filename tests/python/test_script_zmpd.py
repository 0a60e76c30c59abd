"""zmpd against `zmp sim` on the same script, offline: the script's frames
(zmp-replay -o) through `zmpd --replay`, sample by sample against the series
through `zmp sim --input`.  The braking lane change crosses 30 nodes of
zmpd's 0.5 m/s tables within the run."""
import os
import subprocess

import cantools
import pytest

from conftest import ROOT
from zmptools import script as S
from zmptools.dbc import Codec
from zmptools.replay import write_log
from zmptools.scenario import Scenario

ZMP = os.environ.get("ZMP_CLI", str(ROOT / "build" / "bin" / "zmp"))
ZMPD = os.environ.get("ZMP_ZMPD", str(ROOT / "build" / "bin" / "zmpd"))
VEH = str(ROOT / "vehicles" / "gmc2500-1989.ini")
SCRIPTS = sorted((ROOT / "scenarios").glob("*.toml"))
OK, WARNING, INTERVENING, DEGRADED = 0, 1, 2, 3
# zmpd trusts an input after 3 in-sequence frames (daemon/README.md, Trust):
# the first samples, until VEHICLE_SPEED (20 ms) has sent its third, are
# answered DEGRADED; the comparison starts after them.
QUALIFY_TICKS = 5
# ROAD (100 ms cycle) qualifies only with its third frame, ~0.2 s in; until
# then bank counts as 0 and the estimate drifts from the banked vehicle's,
# then converges back (about 0.6 s).  States and values are compared, to the
# same 0.005, from 1 s on.
CONVERGED_TICKS = 100


def zmpd_statuses(scn, tmp_path):
    log, out, ini = tmp_path / "in.log", tmp_path / "out.log", tmp_path / "zmpd.ini"
    write_log(str(log), scn.frames(), "vcan0")
    ini.write_text(scn.script.guard.zmpd_ini())
    subprocess.run([ZMPD, "--replay", str(log), "-o", str(out), "-m", VEH, "-c", str(ini)],
                   check=True, capture_output=True)
    db = cantools.database.load_file(str(ROOT / "dbc" / "zmp.dbc"))
    sid = db.get_message_by_name("ZMP_STATUS").frame_id
    st = []
    for line in open(out):
        _, _, fr = line.split()
        fid, data = fr.split("#")
        if int(fid, 16) == sid:
            st.append(db.decode_message(sid, bytes.fromhex(data), decode_choices=False))
    return st


def sim_uncorrected(scn, tmp_path):
    csv = tmp_path / "series.csv"
    with open(csv, "w") as f:
        S.write_csv([(k * scn.dt,) + r for k, r in enumerate(scn.series)], f)
    out = subprocess.run([ZMP, "sim", "--vehicle", VEH, "--input", str(csv), "--strategy",
                          "none", "--preview", repr(scn.script.guard.preview)],
                         check=True, capture_output=True, text=True).stdout.splitlines()
    return [[float(v) for v in line.split(",")[:4]] for line in out[1:]]


@pytest.mark.parametrize("path", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_zmpd_statuses_are_zmp_sims(path, tmp_path):
    scn = Scenario.from_script(str(path), Codec())
    zs, sim = zmpd_statuses(scn, tmp_path), sim_uncorrected(scn, tmp_path)
    assert len(zs) == len(sim) == scn.ticks()
    # the open-loop log does not answer zmpd's corrections: compare up to and
    # with the first trigger, where both see the same vehicle
    warn, thr = 0.8, 1.0
    first = next((k for k, s in enumerate(sim) if abs(s[3]) >= thr), len(sim) - 1)
    lead = next(k for k, z in enumerate(zs) if z["State"] != DEGRADED)
    assert lead <= QUALIFY_TICKS
    assert all(z["State"] != DEGRADED for z in zs[lead:])
    # the trigger falls on the same sample once converged; before, the
    # missing bank can only make zmpd trigger early (the fishhook, 0.22 s in:
    # 50 ms early), never late
    if first < len(sim) - 1:
        k_zmpd = next(k for k, z in enumerate(zs) if z["State"] == INTERVENING)
        assert k_zmpd == first if first >= CONVERGED_TICKS else k_zmpd <= first
    for k in range(CONVERGED_TICKS, first + 1):
        want = INTERVENING if abs(sim[k][3]) >= thr else WARNING if abs(sim[k][3]) >= warn else OK
        # an observer and Hermite tables against the exact model: only a
        # sample within 0.005 of a threshold may come out on the other side
        if min(abs(abs(sim[k][3]) - warn), abs(abs(sim[k][3]) - thr)) > 0.005:
            assert zs[k]["State"] == want, (k, zs[k], sim[k])
    # zmpd's yZMP adds the moment of the brake request it holds (the
    # library's preview does the same), which the open-loop log never
    # answers: a braking script's values agree up to its first trigger
    end = first + 1 if scn.script.guard.strategy in S.BRAKING else len(sim)
    for z, s in zip(zs[CONVERGED_TICKS:end], sim[CONVERGED_TICKS:end]):
        assert z["YzmpNow"] == pytest.approx(s[2], abs=0.005)
        assert z["YzmpPreview"] == pytest.approx(s[3], abs=0.005)


def test_braking_run_crosses_the_tables_and_triggers_on_the_same_sample(tmp_path):
    scn = Scenario.from_script(str(ROOT / "scenarios" / "braking-lane-change.toml"), Codec())
    speeds = [r[1] for r in scn.series]
    assert max(speeds) - min(speeds) > 15.0          # 30 nodes of 0.5 m/s
    zs, sim = zmpd_statuses(scn, tmp_path), sim_uncorrected(scn, tmp_path)
    k_sim = next(k for k, s in enumerate(sim) if abs(s[3]) >= 1.0)
    k_zmpd = next(k for k, z in enumerate(zs) if z["State"] == INTERVENING)
    assert k_zmpd == k_sim
    assert 1.0 < k_sim * scn.dt < 2.0 and speeds[k_sim] < speeds[0] - 3.0
