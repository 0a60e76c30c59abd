"""4. Faults: inputs that stop, frames that are bad, garbage on the bus, the
interface going away.  zmpd must degrade or drop, count, never crash."""
import os
import random
import subprocess
import time

import can
import pytest

from helpers import DEGRADED, INTERVENING, QUALIFY_FRAMES, paper_config, record, scenario

from zmptools import dbc
from zmptools.canlink import Link
from zmptools.pacing import Pacer
from zmptools.replay import send_lockstep

STALE_CYCLES = 3


def z_profile_at(scn, t):
    from zmptools import lib
    return lib.profile_eval(scn.profile, t)


def faults_config(tmp_path, stale_cycles=None):
    """The paper's settings; the supervision at zmpd's default of 3 cycle
    times only where it is the subject (see helpers.LOCKSTEP_STALE_CYCLES)."""
    if stale_cycles is None:
        return paper_config(tmp_path, "return")
    return paper_config(tmp_path, "return", stale_cycles=stale_cycles)


def answers(res):
    """Statuses that answered no IMU frame we sent, leaving out the DEGRADED
    ones zmpd's timer sends before the first IMU frame."""
    return [(k, st) for k, st in res.unmatched
            if not (int(st["State"]) == DEGRADED and k == 0)]


def lockstep(iface, scn, between=None, upto=None):
    link = Link(iface, scn.codec)
    frames = scn.frames()
    if upto is not None:
        frames = (f for f in frames if f[0] <= upto + 1e-9)
    try:
        return send_lockstep(link, frames, between=between), link
    finally:
        if upto is None:
            link.close()


def estimates(res):
    """What zmpd concluded at each IMU frame: the numbers, not the timing."""
    return [(st["YzmpNow"], st["YzmpPreview"], st["TimeToLift"]) for _, st in res.ticks]


def diag_sum(diags, key):
    return sum(d[key] for d in diags)


def collect_diags(link, n=2, timeout=3.0):
    """The next n ZMP_DIAG frames (1 Hz): counts of the interval just ended."""
    out, deadline = [], time.monotonic() + timeout
    while len(out) < n and time.monotonic() < deadline:
        r = link.recv(max(0.0, deadline - time.monotonic()))
        if r is not None and r.name == "ZMP_DIAG":
            out.append(r.sig)
    return out


def test_imu_stops_degraded_within_three_cycles_no_correction(zmpd_factory, iface, tmp_path):
    zmpd_factory("-H", "0.4", "-c", faults_config(tmp_path, STALE_CYCLES))
    scn = scenario()
    # our own IMU and STEERING frames as the kernel passed them on: their
    # send times on the bus clock
    imu_id, steer_id = scn.codec.frame_id("IMU"), scn.codec.frame_id("STEERING")
    mon = can.Bus(interface="socketcan", channel=iface,
                  can_filters=[{"can_id": imu_id, "can_mask": 0x7FF},
                               {"can_id": steer_id, "can_mask": 0x7FF}])
    # the manoeuvre in lockstep until zmpd is correcting
    res, link = lockstep(iface, scn, upto=0.6)
    try:
        assert res.states()[-1] == INTERVENING
        # IMU stops; STEERING and VEHICLE_SPEED go on at their cycle times
        t_last_imu = None
        pacer = Pacer(lead_s=0.0)
        steer = z_profile_at(scn, res.ticks[-1][0])
        frames_after = []
        m = mon.recv(0.5)
        while m is not None:           # the last IMU frame of the lockstep part
            if m.arbitration_id == imu_id:
                t_last_imu = m.timestamp
            m = mon.recv(0.0)
        assert t_last_imu is not None
        for k in range(40):            # 0.4 s
            pacer.wait(k * scn.dt)
            link.send("STEERING", {"RoadWheelAngle": steer})
            if k % 2 == 0:
                link.send("VEHICLE_SPEED", {"Speed": scn.speed})
            frames_after += link.drain()
        time.sleep(0.05)
        frames_after += link.drain()
        sent = []                      # the kernel's stamps of the 40 sends
        m = mon.recv(0.0)
        while m is not None:
            if m.arbitration_id == steer_id and m.timestamp > t_last_imu:
                sent.append(m.timestamp)
            m = mon.recv(0.0)
        mon.shutdown()
    finally:
        link.close()
    statuses = [r for r in frames_after if r.name == "ZMP_STATUS"]
    deg = [r for r in statuses if int(r.sig["State"]) == DEGRADED]
    assert deg, "no DEGRADED status after the IMU stopped"
    delay = deg[0].t - t_last_imu
    # How far the machine itself stalled while zmpd's deadline ran: the
    # lateness of our own sends, on the same kernel clock as the statuses
    # (the first against the last IMU frame, the others against the first
    # on the 10 ms schedule).  Under ASan in an emulated VM on a shared host
    # the whole guest stops for tens of ms now and then; that is the
    # machine's delay, not zmpd's, so the bound adds what was measured.
    assert len(sent) == 40, f"{len(sent)} of our 40 STEERING frames seen"
    before = [ts for ts in sent if ts <= deg[0].t]
    stall = max([before[0] - t_last_imu if before else 0.0]
                + [ts - sent[0] - k * scn.dt for k, ts in enumerate(before)])
    record("imu_stop_degraded", delay_ms=round(delay * 1e3, 2),
           limit_ms=STALE_CYCLES * scn.dt * 1e3, machine_stall_ms=round(stall * 1e3, 2))
    # never before the deadline: 3 cycle times after the last frame (zmpd
    # arms its timer for it; the exact instant is tests/daemon's
    # test_stale_degraded_recovery, on log time) less the 1 ms the kernel
    # stamps can disagree by
    assert delay >= STALE_CYCLES * scn.dt - 0.001
    # and soon after it: 25 ms of scheduling slack plus the stall measured
    assert delay <= STALE_CYCLES * scn.dt + 0.025 + max(stall, 0.0)
    # the correction was released at once, and none after
    corr = [r for r in frames_after if r.name == "ZMP_CORRECTION"]
    release = [r for r in corr if not r.sig["Active"]]
    assert release and release[0].t <= deg[0].t + 1e-6
    assert not [r for r in corr if r.sig["Active"] and r.t > deg[0].t]
    # statuses keep coming (from zmpd's timer) and stay DEGRADED
    assert len(deg) >= 10 and all(int(r.sig["State"]) == DEGRADED for r in statuses
                                  if r.t > deg[0].t)


def test_bad_frames_are_counted_and_ignored(zmpd_factory, iface, tmp_path):
    # the reference: the manoeuvre with nothing wrong
    z = zmpd_factory("-H", "0.4", "-c", faults_config(tmp_path))
    clean, _ = lockstep(iface, scenario())
    z.stop()

    zmpd_factory("-H", "0.4", "-c", faults_config(tmp_path))
    scn = scenario()
    c = scn.codec
    injected = {"BadCrc": 0, "BadLength": 0, "OutOfRange": 0}
    imu_id, steer_id = c.frame_id("IMU"), c.frame_id("STEERING")

    def inject(k, link):
        if k % 10 == 3:   # IMU with wild values and a wrong Crc
            fid, d = c.encode("IMU", {"LatAccel": 25.0, "YawRate": 2.0},
                              counter=c._next["IMU"])
            c._next["IMU"] = (c._next["IMU"] - 1) & 0x0F   # not a real sample
            link.send_raw(fid, bytes([d[0] ^ 0x5A]) + d[1:])
            injected["BadCrc"] += 1
        if k % 10 == 5:   # STEERING with a wrong Crc
            fid, d = c.encode("STEERING", {"RoadWheelAngle": 0.5},
                              counter=c._next["STEERING"])
            c._next["STEERING"] = (c._next["STEERING"] - 1) & 0x0F
            link.send_raw(fid, bytes([d[0] ^ 0x01]) + d[1:])
            injected["BadCrc"] += 1
        if k % 50 == 9:   # a short IMU frame
            link.send_raw(imu_id, b"\x00\x01\x02\x03")
            injected["BadLength"] += 1
        if k % 50 == 13:  # a good IMU frame as CAN FD, 16 bytes: not the contract's
            fid, d = c.encode("IMU", {"LatAccel": 25.0}, counter=c._next["IMU"])
            c._next["IMU"] = (c._next["IMU"] - 1) & 0x0F
            link.send_raw(fid, d + bytes(8))
            injected["BadLength"] += 1
        if k % 50 == 11:  # STEERING beyond its range (raw 32767 = 1.64 rad), good
            # Crc and the expected Counter: only the value is wrong, and a
            # dropped frame leaves the sequence where it was
            ctr = c._next["STEERING"]
            d = dbc.protect(steer_id, bytes([0, ctr, 0xFF, 0x7F, 0, 0, 0, 0]), ctr)
            link.send_raw(steer_id, d)
            injected["OutOfRange"] += 1

    res, link = lockstep(iface, scn, between=inject, upto=1e9)
    try:
        diags = res.diags + collect_diags(link, 2)
    finally:
        link.close()
    record("bad_frames", injected=injected,
           counted={k: diag_sum(diags, k) for k in injected})
    assert not answers(res), f"statuses for dropped IMU frames: {answers(res)[:3]}"
    assert estimates(res) == estimates(clean)
    assert res.first((INTERVENING,)) == clean.first((INTERVENING,))
    for k, n in injected.items():
        assert diag_sum(diags, k) == n, k


def test_counter_jump_requalifies(zmpd_factory, iface, tmp_path):
    """A repeated IMU Counter is counted and dropped, and the IMU is not
    trusted again until QUALIFY_FRAMES in-sequence frames: the ones between
    are answered DEGRADED; after that zmpd decides as before."""
    z = zmpd_factory("-H", "0.4", "-c", faults_config(tmp_path))
    clean, _ = lockstep(iface, scenario())
    z.stop()

    zmpd_factory("-H", "0.4", "-c", faults_config(tmp_path))
    scn = scenario()
    c = scn.codec
    at = 20

    def inject(k, link):
        if k == at:       # the last IMU frame again, other values
            fid, d = c.encode("IMU", {"LatAccel": -25.0}, counter=(c._next["IMU"] - 1) & 0x0F)
            link.send_raw(fid, d)

    res, link = lockstep(iface, scn, between=inject, upto=1e9)
    try:
        diags = res.diags + collect_diags(link, 2)
    finally:
        link.close()
    assert diag_sum(diags, "CounterJumps") == 1
    states = res.states()
    assert states[at + 1:at + QUALIFY_FRAMES] == [DEGRADED] * (QUALIFY_FRAMES - 1)
    assert DEGRADED not in states[at + QUALIFY_FRAMES:at + 40]
    assert abs(res.first((INTERVENING,)) - clean.first((INTERVENING,))) <= scn.dt + 1e-9


def random_frames(rng, n, protected_ids, own_ids=()):
    """n random classical frames on any id, none of which happens to be a
    valid zmp frame (a good Crc on one of its ids, 8 bytes), and none on
    zmpd's own ids (anything there is a masquerade: test_attacks.py)."""
    out = []
    while len(out) < n:
        fid = rng.randrange(0x800)
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(9)))
        if fid in own_ids or (fid in protected_ids and dbc.crc_ok(fid, data)):
            continue
        out.append((fid, data))
    return out


def test_random_flood_changes_no_decision(zmpd_factory, iface, tmp_path):
    z = zmpd_factory("-H", "0.4", "-c", faults_config(tmp_path))
    clean, _ = lockstep(iface, scenario())
    z.stop()

    z = zmpd_factory("-H", "0.4", "-c", faults_config(tmp_path))
    scn = scenario()
    rng = random.Random(1234)
    ids = {m.frame_id for m in scn.codec.db.messages}
    own = {m.frame_id for m in scn.codec.db.messages if "ZMPD" in m.senders}
    sent = [0]

    def flood(k, link):
        for fid, data in random_frames(rng, 8, ids, own):
            link.send_raw(fid, data)
            sent[0] += 1

    res, _ = lockstep(iface, scn, between=flood)
    record("random_flood", frames=sent[0])
    assert z.alive()
    assert not answers(res)
    assert estimates(res) == estimates(clean)
    assert res.first((INTERVENING,)) == clean.first((INTERVENING,))


@pytest.mark.skipif(os.geteuid() != 0, reason="ip link set needs root")
def test_interface_down_and_up_zmpd_resumes(zmpd_factory, iface, tmp_path):
    z = zmpd_factory("-H", "0.4", "-c", faults_config(tmp_path))
    scn = scenario(maneuver="none", duration=0.3)
    res, _ = lockstep(iface, scn)
    assert all(st is not None for _, st in res.ticks)

    subprocess.run(["ip", "link", "set", iface, "down"], check=True)
    time.sleep(2.5)
    assert z.alive()
    subprocess.run(["ip", "link", "set", iface, "up"], check=True)
    t_up = time.monotonic()
    # zmpd retries once a second: send ticks until it answers again
    link = Link(iface, scn.codec)
    answered = None
    seen_diags = []   # a ZMP_DIAG that comes before the first answer counts too
    try:
        link.sync_imu_counter()
        while answered is None and time.monotonic() - t_up < 10.0:
            link.send("VEHICLE_SPEED", {"Speed": scn.speed})
            link.send("STEERING", {"RoadWheelAngle": 0.0})
            ctr = link.send("IMU", {"YawRate": 0.0, "RollRate": 0.0, "LatAccel": 0.0})
            deadline = time.monotonic() + scn.dt
            while time.monotonic() < deadline:
                r = link.recv(max(0.0, deadline - time.monotonic()))
                if r is not None and r.name == "ZMP_DIAG":
                    seen_diags.append(r.sig)
                if (r is not None and r.name == "ZMP_STATUS"
                        and r.sig["ImuCounterEcho"] == ctr and int(r.sig["State"]) != DEGRADED):
                    answered = time.monotonic() - t_up
                    break
        diags = seen_diags + collect_diags(link, 2)
    finally:
        link.close()
    record("link_down_up", resumed_after_s=answered,
           bus_errors_in_diag=diag_sum(diags, "BusErrors"))
    assert answered is not None, f"zmpd did not resume; log:\n{z.text()[-1500:]}"
    assert answered < 3.0
    assert z.alive()
    log = z.text()
    assert "retrying" in log or "lost" in log
    # the DBC: BusErrors counts interface losses too
    assert diag_sum(diags, "BusErrors") >= 1
