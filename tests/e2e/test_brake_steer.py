"""brake+steer over a real bus: zmpd --strategy brake+steer (the MPC with
the brake force as a second decision variable) in closed loop with the
plant, which is the steering ECU and the brake ECU at once.  Lockstep at the
round trip's pace ([guard] clock = samples): every judgement is in ticks and
frames, none in wall-clock time."""
import pytest
from conftest import RESULTS
from helpers import paper_config, record, scenario
from test_brake import DURATION, HORIZON, zmp_sim_braked
from zmptools import plant


def test_brake_steer_keeps_the_wheels_down(zmpd_factory, iface, tmp_path):
    """The paper's case (-8.5 deg, 0.55 Hz, 26.8 m/s, bank 8 deg): zmpd sends
    ZMP_CORRECTION and ZMP_BRAKE_REQUEST after every IMU sample while it
    intervenes, the plant applies both, no wheel lifts, and the plant's peak
    is `zmp sim --strategy brake+steer`'s with the driver's steering held at
    its value before the take-over, as zmpd must hold it (docs/mpc.md).
    seccomp = kill: a system call of the two-input MPC's path missing from
    the allowlist ends the run instead of failing quietly with EPERM."""
    z = zmpd_factory("-H", HORIZON, "-c",
                     paper_config(tmp_path, "brake+steer", zmpd_extra="seccomp = kill\n"))
    res = plant.run(scenario(duration=DURATION), iface, "lockstep", pace=0.0)
    st = z.stats()
    z.stop()
    res.write_csv(str(RESULTS / "closed-brake-steer.csv"))
    want, want_lost = zmp_sim_braked("brake+steer", "--mpc-driver", "held")
    live, _ = zmp_sim_braked("brake+steer")
    b0, b1 = res.braking_span()
    t0, t1 = res.correction_span()
    record("closed_loop_brake_steer", horizon=float(HORIZON), peak=round(res.peak(), 6),
           zmp_sim_peak=round(want, 6), zmp_sim_peak_live_driver=round(live, 6), baseline_peak=round(res.baseline_peak, 4),
           trigger_s=res.trigger_time(), steering_s=[t0, t1], braking_s=[b0, b1],
           peak_force_n=max(res.col("brake_applied_n")), speed_lost_mps=round(res.speed_lost(), 4),
           zmp_sim_speed_lost_mps=round(want_lost, 4), corrections=res.corrections,
           brake_requests=res.brake_requests, zmpd_fallbacks=int(st["mpc_fallbacks"]))
    assert res.missing == 0
    assert res.baseline_peak > 1.0 and res.trigger_time() > 0
    # both actuators driven, each request of a sample beside the other's
    assert res.corrections_applied > 0 and res.brakes_applied > 0
    assert res.corrections == res.brake_requests == int(st["correction"]) == int(st["brake"])
    assert not res.rejected and not res.brake_rejected
    assert res.peak() < 1.0
    # zmpd decides on the observer's estimate and the tables' interpolated
    # models, zmp sim on the true state and the exact ones: measured 9.4e-4
    # apart in the peak, 5e-4 m/s in the speed lost
    assert res.peak() == pytest.approx(want, abs=2e-3)
    assert res.speed_lost() == pytest.approx(want_lost, abs=0.005)
