"""Braking one wheel of the multibody vehicle (zmptools.mb.set_brake): the
side convention matches the linear model's zmp_brake_request, the speed
falls, and the other wheel is left alone."""
import math

import pytest

pytest.importorskip("vehiclemodels")

from zmptools import lib as z  # noqa: E402
from zmptools import mb  # noqa: E402


def _run(side: int, force: float, steer: float = 0.0, t: float = 0.5) -> mb.MultibodyVehicle:
    veh = mb.MultibodyVehicle(speed=26.8, dt=2e-3)
    if force:
        veh.set_brake(side, force)
    for _ in range(int(round(t / 2e-3))):
        veh.step(steer)
    return veh


def test_brake_side_yaws_like_the_linear_model():
    # the linear model: the front wheel at +y (side +1) gives mz > 0, which
    # drives r > 0 and yZMP < 0 from straight running
    v = z.load_vehicle()
    m = z.build_model(v, 26.8)
    assert v.t_r > 0 and m.half_track > 0
    plus = _run(+1, 2000.0)
    minus = _run(-1, 2000.0)
    assert plus.x[mb.S_R] > 0.05 and plus.yzmp() < -0.1
    assert minus.x[mb.S_R] < -0.05 and minus.yzmp() > 0.1
    # a negative steer (the positive yZMP the guard answers with side -1)
    turn = _run(0, 0.0, steer=math.radians(-0.5), t=1.0)
    assert turn.x[mb.S_R] < 0 and turn.yzmp() > 0


def test_brake_slows_the_braked_wheel_and_the_vehicle():
    free = _run(0, 0.0)
    plus = _run(+1, 2000.0)
    w = mb.S_OMEGA
    assert plus.x[w + 1] < plus.x[w] - 1.0            # RF spins slower than LF
    assert abs(free.x[w] - free.x[w + 1]) < 0.1
    assert plus.x[mb.S_U] < free.x[mb.S_U] - 0.3      # the hold is off: it slows
    assert plus.coasting and not free.coasting
