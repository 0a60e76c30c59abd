"""zmp-plant as the steering ECU and the brake ECU: which ZMP_CORRECTION and
ZMP_BRAKE_REQUEST frames it applies, alone and together."""
from zmptools.plant import Limits, SteeringEcu


def corr(req, active=1):
    return {"SteerRequest": req, "Active": active, "Strategy": 1}


def test_within_limits_applied_and_released():
    e = SteeringEcu(Limits(angle=0.6, rate=1.0, duration=8.0), 0.01)
    e.applied = 0.05
    e.correction(corr(0.055), 0.0)
    assert e.active and e.request == 0.055
    e.applied = 0.055
    e.correction(corr(0.06), 0.01)
    assert e.active and e.accepted == 2
    e.correction(corr(0.0, active=0), 0.02)
    assert not e.active and not e.rejected


def test_angle_rate_and_duration_refused():
    lim = Limits(angle=0.3, rate=1.0, duration=0.5)
    e = SteeringEcu(lim, 0.01)
    e.correction(corr(0.31), 0.0)
    assert not e.active and e.rejected == {"angle": 1}
    e.applied = 0.0
    e.correction(corr(0.02), 0.0)            # 2 rad/s from the applied 0
    assert not e.active and e.rejected["rate"] == 1
    # a correction that runs past its duration is dropped until released
    for k in range(60):
        e.applied = 0.001 * k
        e.correction(corr(0.001 * (k + 1)), 0.01 * k)
    assert not e.active and e.rejected["duration"] >= 1
    e.correction(corr(0.0, active=0), 0.7)
    e.applied = 0.0
    e.correction(corr(0.005), 0.71)           # a new correction starts afresh
    assert e.active


# ---- the brake ECU and the braking vehicle ------------------------------------
def brake(force, wheel=1, active=1):
    return {"Active": active, "Strategy": 1, "BrakeForce": force, "Wheel": wheel,
            "YawMomentRequest": 0.0, "DecelRequest": 0.0}


def test_brake_within_limits_applied_and_released():
    from zmptools.plant import BrakeEcu, BrakeLimits
    e = BrakeEcu(BrakeLimits(force=9000.0, rate=1e5, duration=8.0), 0.01)
    e.request(brake(650.0), 0.0)
    assert e.active and (e.force, e.side) == (650.0, 1)
    e.applied, e.applied_side = 650.0, 1     # what the plant applied last tick
    e.request(brake(1600.0, wheel=1), 0.01)
    assert e.active and e.accepted == 2
    e.request(brake(0.0, wheel=0, active=0), 0.02)
    assert not e.active and e.force == 0.0 and not e.rejected


def test_brake_force_rate_wheel_and_duration_refused():
    from zmptools.plant import BrakeEcu, BrakeLimits
    e = BrakeEcu(BrakeLimits(force=5000.0, rate=1e5, duration=0.5), 0.01)
    e.request(brake(5100.0), 0.0)
    assert not e.active and e.rejected == {"force": 1}
    e.request(brake(1100.0), 0.0)             # 110 kN/s from the applied 0
    assert not e.active and e.rejected["rate"] == 1
    e.request(brake(500.0, wheel=0), 0.0)      # a force on no wheel
    assert not e.active and e.rejected["wheel"] == 1
    e.request(brake(0.0, wheel=0), 0.0)        # nothing held: fine
    assert e.active and e.force == 0.0
    for k in range(60):
        e.applied = 10.0 * k if e.active else 0.0
        e.request(brake(10.0 * (k + 1)), 0.01 * k)
    assert not e.active and e.rejected["duration"] >= 1
    e.request(brake(0.0, active=0), 0.7)
    e.applied = 0.0
    e.request(brake(500.0, wheel=2), 0.71)     # a new request starts afresh
    assert e.active and e.side == -1
    # the multibody plant has no brake model: refused, never pretended
    m = BrakeEcu(BrakeLimits(), 0.01, brakes=False)
    m.request(brake(100.0), 0.0)
    assert not m.active and m.rejected == {"no brake model": 1}


def test_braked_wheel_turns_the_vehicle_towards_it():
    """A front wheel pulled back turns the vehicle towards its side: the left
    one counter-clockwise (the yaw rate's positive sign), by F T_r / 2, and
    slows it by F / m; the plant's step is the steering model's plus the
    yaw-moment model's ZOH column (superposition)."""
    from zmptools import lib as z
    from zmptools.plant import BrakeEcu, BrakeLimits
    v = z.load_vehicle()
    e = BrakeEcu(BrakeLimits(rate=1e9), 0.01)
    e.request(brake(4000.0, wheel=1), 0.0)
    mz, ax = e.moment(v)
    assert mz == 4000.0 * v.t_r / 2 and ax == 4000.0 / v.m
    e.request(brake(4000.0, wheel=2), 0.0)
    assert e.moment(v)[0] == -mz
    p, q = z.Plant(v, 26.8, 0.01), z.Plant(v, 26.8, 0.01)
    p.set_inputs(26.8, 0.0, mz)
    for _ in range(30):
        p.step(0.0)
        q.step(0.0)
    assert p.x[z.X_R] > 0.0 and q.x[z.X_R] == 0.0
    ym = z.yaw_moment_model(v, z.build_model(v, 26.8))
    ad, bd = z.discretize(ym, 0.01)
    x = [0.0] * p.nx
    for _ in range(30):
        x = [sum(ad[i][j] * x[j] for j in range(p.nx)) + bd[i][1] * mz for i in range(p.nx)]
    assert max(abs(a - b) for a, b in zip(p.x, x)) < 1e-9
    # the accelerometer feels it at once (Vdot), yZMP only through the states
    p0 = z.Plant(v, 26.8, 0.01)
    p0.set_inputs(26.8, 0.0, mz)
    assert p0.imu(0.0)[2] == ym.B[z.X_V][1] * mz
    assert abs(p0.yzmp_now(0.0)) < 1e-3


def test_brake_moved_to_the_other_wheel_is_rate_checked_per_wheel():
    """brake+steer's signed force may move from one front wheel to the
    other: the wheel it moves to builds from 0, so a jump there is refused
    even when the magnitude stays."""
    from zmptools.plant import BrakeEcu, BrakeLimits
    e = BrakeEcu(BrakeLimits(force=9000.0, rate=1e5, duration=8.0), 0.01)   # 1000 N a tick
    e.applied, e.applied_side = 800.0, 1
    e.request(brake(800.0, wheel=2), 0.0)      # left 800 -> 0, right 0 -> 800: within
    assert e.active and e.side == -1
    e.applied, e.applied_side = 3000.0, 1
    e.request(brake(3000.0, wheel=2), 0.01)    # the right wheel 0 -> 3000 in one tick
    assert not e.active and e.rejected == {"rate": 1}
    e.applied, e.applied_side = 0.0, 0
    e.request(brake(0.0, wheel=0), 0.02)       # brake+steer holding 0 N: no wheel
    from zmptools import lib as z
    assert e.active and e.side == 0 and e.moment(z.load_vehicle()) == (0.0, 0.0)


def test_steering_and_brakes_applied_together(tmp_path):
    """zmpd's brake+steer sends both requests after the same IMU sample: the
    plant (steering ECU beside brake ECU) applies both on the next tick, the
    steering as the road-wheel angle and the force as the yaw moment and
    deceleration of the same step."""
    from zmptools import lib as z
    from zmptools.plant import BrakeEcu, BrakeLimits, Limits, SteeringEcu
    v = z.load_vehicle()
    steer = SteeringEcu(Limits(), 0.01)
    steer.brake = BrakeEcu(BrakeLimits(), 0.01)
    steer.correction({"SteerRequest": -0.004, "Active": 1, "Strategy": 3}, 0.0)
    steer.brake.request(dict(brake(600.0, wheel=1), Strategy=2), 0.0)
    assert steer.active and steer.request == -0.004
    mz, ax = steer.brake.moment(v)
    assert mz == 600.0 * v.t_r / 2 and ax == 600.0 / v.m
    p, q = z.Plant(v, 26.8, 0.01), z.Plant(v, 26.8, 0.01)
    p.set_inputs(26.8, 0.0, mz)
    p.step(steer.request)
    q.step(steer.request)
    ym = z.yaw_moment_model(v, z.build_model(v, 26.8))
    _, bd = z.discretize(ym, 0.01)
    assert max(abs(a - b - c * mz) for a, b, c in zip(p.x, q.x, (r[1] for r in bd))) < 1e-12
