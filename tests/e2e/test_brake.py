"""Braking over a real bus: zmpd --strategy brake in closed loop with the
plant, which is the brake ECU (it applies a ZMP_BRAKE_REQUEST's force on
the named wheel within its limits, and only when it verifies) and the
braking vehicle (the wheel's force as the yaw-moment input of libzmp's
model, the speed falling by force / mass).  Lockstep at the round trip's
pace (zmpd counts IMU samples, [guard] clock = samples): every judgement is
in ticks and frames, none in wall-clock time."""
import csv
import random
import subprocess

import pytest
from conftest import RESULTS, VEHICLE
from helpers import ZMP, paper_config, record, scenario
from test_secoc import WRONG, secoc_config, stats, vehicle_side
from zmptools import plant, rawcan, secoc
from zmptools.dbc import Codec

# The paper's case (-8.5 deg, 0.55 Hz, 26.8 m/s, bank 8 deg): its lift comes

DURATION = 2.0
HORIZON = "0.4"


def brake_config(tmp_path, extra=""):
    p = tmp_path / "zmpd-brake.ini"
    with open(paper_config(tmp_path, "brake")) as f:
        p.write_text(f.read() + extra)
    return str(p)


def zmp_sim_braked(strategy="brake", *extra):
    """`zmp sim --strategy STRATEGY` on the same case, every digit of its
    CSV: (peak |yZMP now|, speed lost by the last sample)."""
    out = subprocess.run([str(ZMP), "sim", "--vehicle", str(VEHICLE), "--maneuver", "1",
                          "--strategy", strategy, "--preview", HORIZON, "--dt", "0.01",
                          "--duration", str(DURATION), "--format", "csv", *extra],
                         check=True, capture_output=True, text=True).stdout
    rows = list(csv.DictReader(line for line in out.splitlines() if "," in line))
    speed = [float(r["speed_mps"]) for r in rows]
    return max(abs(float(r["yzmp_now"])) for r in rows), speed[0] - speed[-1]


def check_braking(res, vehicle_mass):
    """What every braked run must show: requests applied, no steering
    correction, the speed lost exactly the applied force's integral."""
    assert res.trigger_time() > 0
    assert res.brake_requests > 0 and res.brakes_applied > 0
    assert res.corrections == 0
    lost = sum(r["brake_applied_n"] for r in res.rows[:-1]) / vehicle_mass * 0.01
    assert res.speed_lost() == pytest.approx(lost, rel=1e-9, abs=1e-12)
    # the moment is the applied force on the named wheel at half the track
    for r in res.rows:
        if r["brake_applied_n"]:
            assert r["brake_wheel"] in (1, -1)
            assert abs(r["yaw_moment_nm"]) > 0


def test_brake_closed_loop_signed_then_attacks(zmpd_factory, iface, tmp_path):
    """Authenticated both ways: zmpd brakes the paper's case, the plant
    applies only verified requests; then, both restarted, captured genuine
    brake requests replayed and ones signed with a wrong key are applied by
    nobody."""
    codec = Codec()
    brake_id = codec.frame_id("ZMP_BRAKE_REQUEST")
    from zmptools import lib as zl
    mass = zl.load_vehicle(str(VEHICLE)).m

    sniff = rawcan.open_raw(iface, (brake_id,), rcvbuf=16 << 20)
    sniff.setblocking(False)
    cfg = secoc_config(tmp_path, "brake")
    z = zmpd_factory("-H", HORIZON, "-c", cfg)
    signer, verifier = vehicle_side(tmp_path, codec)
    res = plant.run(scenario(duration=DURATION), iface, "lockstep", pace=0.0, signer=signer,
                    verifier=verifier)
    z.stop()
    zs = stats(z)
    res.write_csv(str(RESULTS / "closed-brake.csv"))
    captured = []
    while (r := rawcan.recv(sniff)) is not None:
        captured.append(r[1])
    sniff.close()
    b0, b1 = res.braking_span()
    want, want_lost = zmp_sim_braked()
    record("closed_loop_brake", horizon=float(HORIZON), peak=round(res.peak(), 6),
           baseline_peak=round(res.baseline_peak, 4), trigger_s=res.trigger_time(),
           braking_s=[b0, b1], peak_force_n=max(res.col("brake_applied_n")),
           speed_lost_mps=round(res.speed_lost(), 4), zmp_sim_peak=round(want, 6),
           zmp_sim_speed_lost_mps=round(want_lost, 4),
           brake_requests=res.brake_requests, zmpd_brake_frames=int(zs["brake"]))
    assert res.missing == 0
    check_braking(res, mass)
    assert res.n_auth_rejected("ZMP_BRAKE_REQUEST") == 0 and not res.brake_rejected
    assert int(zs["auth_fail"]) == 0 and int(zs["verified"]) > 0
    # every request went out signed, and the plant saw each one once
    assert all(len(d) == 16 for d in captured)
    assert len(captured) == res.brake_requests == int(zs["brake"])
    # braking the outer front wheel lowers the peak, as much as it can
    assert res.peak() < res.baseline_peak - 0.05
    # zmpd decides on the observer's estimate and interpolated tables, with
    # the request in effect held over the preview and its moment's response
    # in the estimate, the simulation on the true state and exact rows:
    # measured 3e-6 apart in the peak, 1e-4 m/s in the speed lost.  (Here
    # the brake holds to the end; the release the held moment decides is
    # checked in process: test_pipeline's brake closed loop.)
    assert res.peak() == pytest.approx(want, abs=5e-4)
    assert res.speed_lost() == pytest.approx(want_lost, abs=0.005)

    z = zmpd_factory("-H", HORIZON, "-c", cfg)
    signer, verifier = vehicle_side(tmp_path, codec)
    attacker = rawcan.open_raw(iface, (0x7FF,))
    rng = random.Random(11)
    forger = secoc.Signer(WRONG, [brake_id])
    sent = {"replayed": 0, "forged": 0}
    active = [d for d in captured if d[1] & 0x10]          # Active = 1
    calm = scenario(maneuver="none", duration=0.5)
    last_tick = calm.ticks() - 1

    def attack(k, link):
        if k == last_tick:       # nobody listens after the last tick
            return
        attacker.send(rawcan.pack(brake_id, rng.choice(active)))
        sent["replayed"] += 1
        fid, p = codec.encode("ZMP_BRAKE_REQUEST", {"Active": 1, "Strategy": 1,
                                                    "YawMomentRequest": 6000,
                                                    "BrakeForce": 7000, "Wheel": 1,
                                                    "DecelRequest": 2.1})
        attacker.send(rawcan.pack(fid, forger.sign(fid, p)))
        sent["forged"] += 1

    straight = plant.run(calm, iface, "lockstep", pace=0.0, between_ticks=attack,
                         signer=signer, verifier=verifier)
    attacker.close()
    z.stop()
    zs = stats(z)
    rejected = straight.n_auth_rejected("ZMP_BRAKE_REQUEST")
    record("brake_attacks", sent=sent, plant_rejected=rejected,
           plant_accepted=straight.brake_requests, plant_applied=straight.brakes_applied,
           zmpd_brake_frames=int(zs["brake"]))
    assert straight.missing == 0
    assert straight.brake_requests == 0 and straight.brakes_applied == 0
    assert rejected == sent["replayed"] + sent["forged"] > 0
    assert straight.speed_lost() == 0.0
    assert int(zs["triggers"]) == 0 and int(zs["brake"]) == 0


def test_brake_limits_on_both_sides(zmpd_factory, iface, tmp_path):
    """zmpd's [limits] bound every request it sends (force, and rate from
    zero); the brake ECU's own, tighter force limit refuses the rest, by
    reason, and applies nothing above it."""
    z = zmpd_factory("-H", HORIZON, "-c", brake_config(
        tmp_path, "[limits]\nmax_brake_force = 3000\nmax_brake_rate = 40000\n"))
    # the limits bite within 0.2 s of the trigger (0.49 s)
    res = plant.run(scenario(duration=1.0), iface, "lockstep", pace=0.0,
                    brake_limits=plant.BrakeLimits(force=2500.0))
    st = z.stats()
    record("brake_limits", requested_peak_n=res.brake_peak_request,
           requested_max_step_n=res.brake_max_step, applied_peak_n=max(res.col("brake_applied_n")),
           refused=res.brake_rejected, zmpd_limited=int(st["limited"]))
    assert res.missing == 0 and res.brake_requests > 0
    assert res.brake_peak_request <= 3000.0 + 2.0            # one 2 N quantum
    assert res.brake_max_step <= 40000.0 * 0.01 + 2.0
    assert int(st["limited"]) >= 1
    assert res.brake_rejected.get("force", 0) > 0
    assert max(res.col("brake_applied_n")) <= 2500.0
