"""CommonRoad's multibody vehicle (vehicle_dynamics_mb) as a plant.

The model itself is the package's own right-hand side
(vehiclemodels.vehicle_dynamics_mb, commonroad-vehicle-models, BSD, (c) TUM
Cyber-Physical Systems Group, M. Althoff); this module only integrates it,
feeds it, and reads it out in the linear roll model's terms:

  - steering: the model's input is the road-wheel steering RATE.  A road-wheel
    angle trajectory becomes, each step, the rate that reaches the next
    target, clipped to the parameter set's [v_min, v_max] (0.4 rad/s for all
    three sets).  Every clipped step is counted, and the largest rate asked
    for and the largest angle error are kept (SteerStats).
  - speed: held by a proportional acceleration command; the linear model's
    U is constant.  Braking (set_brake): a brake torque F_b R_w on one wheel's
    spin, added to the package's right-hand side for that wheel alone (its
    own acceleration input brakes both sides alike, so it cannot make a yaw
    moment); the tire model then turns the slip into F_x and, by its combined
    slip, less F_y.  From the first brake on the speed hold is off (the
    driver coasts), as the linear model's speed only falls by F_b / m.
  - bank: the model has none.  A bank phi_t is emulated as the road-plane
    component of gravity: +g sin(phi_t) on the lateral acceleration of the
    sprung mass and of both axles, and g cos(phi_t) instead of g on their
    vertical accelerations (sign: positive bank makes the vehicle drift and
    roll the way the linear model's positive bank does).
  - vertical tire forces: the model computes them inside its right-hand side
    and does not return them; vertical_forces() repeats its four lines
    (same BSD licence, attribution above).
  - state map to the linear model [y V r phidot phi psi] (SAE, y right): the
    package uses ISO axes (y left, z up).  Driving both with the same number
    for the road-wheel angle gives mirror-image manoeuvres in which V, r and
    yZMP carry the same sign and the roll angle the opposite one:
      V = v_s + h_sr phidot_s (lateral velocity of the roll axis, which the
          set puts on the ground), r = r, phidot = -phidot_s, phi = -phi_s.
  - yZMP from the tire forces: y = sum(F_z,i y_i) / sum(F_z,i) with y_i =
    +-T_f/2, +-T_r/2 (ISO: left positive), normalised by T/2 of the bridge
    (static-load weighted track), which is the lateral centre of the vertical
    loads and the same sign as the linear yZMP.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any, Sequence

from vehiclemodels.init_mb import init_mb
from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb

from . import bridge

G = bridge.G

# States of vehicle_dynamics_mb (0-based), from its header comment.
S_DELTA, S_U, S_PSI, S_R = 2, 3, 4, 5
S_PHI, S_PHIDOT, S_V = 6, 7, 10
S_PHI_F, S_ZU_F, S_PHI_R, S_ZU_R = 13, 16, 18, 21
S_OMEGA = 23                # wheel spin LF, RF, LR, RR: 23..26
LAT_ACC = (10, 15, 20)      # d/dt of the three lateral velocities
VERT_ACC = (12, 17, 22)     # d/dt of the three vertical velocities

SPEED_GAIN = 5.0            # 1/s: the speed hold's proportional gain
SETTLE_S = 2.0              # straight running before t = 0: the init_mb()
                            # state is not an equilibrium (vertical modes)
LIFT_FRACTION = 0.025       # wheel lift: F_z below 2.5 % of static (the
                            # paper's CarSim criterion, 2-3 %)


def vertical_forces(x: Sequence[float], p: Any) -> tuple[float, float, float, float]:
    """F_z of the LF, RF, LR, RR tires, N: vehicle_dynamics_mb's own lines."""
    fl = (x[S_ZU_F] + p.R_w * (math.cos(x[S_PHI_F]) - 1) - 0.5 * p.T_f * math.sin(x[S_PHI_F])) * p.K_zt
    fr = (x[S_ZU_F] + p.R_w * (math.cos(x[S_PHI_F]) - 1) + 0.5 * p.T_f * math.sin(x[S_PHI_F])) * p.K_zt
    rl = (x[S_ZU_R] + p.R_w * (math.cos(x[S_PHI_R]) - 1) - 0.5 * p.T_r * math.sin(x[S_PHI_R])) * p.K_zt
    rr = (x[S_ZU_R] + p.R_w * (math.cos(x[S_PHI_R]) - 1) + 0.5 * p.T_r * math.sin(x[S_PHI_R])) * p.K_zt
    return fl, fr, rl, rr


def load_centre(fz: Sequence[float], p: Any) -> float:
    """Lateral centre of the vertical loads, m, ISO (left positive)."""
    fl, fr, rl, rr = fz
    return float((0.5 * p.T_f * (fr - fl) + 0.5 * p.T_r * (rr - rl)) / (fl + fr + rl + rr))


@dataclass
class SteerStats:
    steps: int = 0
    clipped: int = 0             # steps whose rate hit v_min or v_max
    max_rate_asked: float = 0.0  # rad/s, largest |rate| of the target trajectory
    max_error: float = 0.0       # rad, largest |target - actual| after a step

    def as_dict(self) -> dict[str, float]:
        return {"steps": self.steps, "clipped": self.clipped,
                "max_rate_asked": self.max_rate_asked, "max_error": self.max_error}


# (id of the set, speed, dt) -> (settled state, its static F_z)
_settled: dict[tuple[int, float, float], tuple[list[float], tuple[float, float, float, float]]] = {}
_unlimited_sets: dict[int, tuple[Any, Any]] = {}   # id(p) -> (p, p without a rate limit)


def _unlimited(p: Any) -> Any:
    if id(p) not in _unlimited_sets:
        q = copy.deepcopy(p)
        q.steering.v_max, q.steering.v_min = 1e3, -1e3
        _unlimited_sets[id(p)] = (p, q)   # keep p alive: the key is its id
    return _unlimited_sets[id(p)][1]


class MultibodyVehicle:
    """vehicle_dynamics_mb integrated by classical RK4 at a fixed step.

    dt = 2 ms: the fastest modes of the Vanagon set (wheel spin, axle
    lateral compliance, ~200 1/s) sit well inside RK4's stability region
    there; docs/validation.md gives the step-size check.
    """

    def __init__(self, p: Any = None, speed: float = 26.8, dt: float = 2e-3,
                 bank: float = 0.0, rate_limit: bool = True, vehicle_id: int = 3):
        self.p = p if p is not None else bridge.load_params(vehicle_id)
        if not rate_limit:
            # vehicle_dynamics_mb clips the rate itself (steering_constraints):
            # lifting the limit means widening it in a copy of the set.
            self.p = _unlimited(self.p)
        self.speed, self.dt, self.bank = speed, dt, bank
        self.rate_limit = rate_limit
        self.h_sr: float = self.p.h_s - 0.5 * (self.p.h_raf + self.p.h_rar)
        self.half_track = 0.5 * bridge.mean_track(self.p)
        self.stats = SteerStats()
        self._last_target: float | None = None
        self.t = 0.0
        self.brake_wheel, self.brake_force, self.coasting = 0, 0.0, False
        key = (id(self.p), speed, dt)
        if key not in _settled:
            _settled[key] = self._settle()
        self.x, self.fz_static = list(_settled[key][0]), _settled[key][1]
        self.f_last = self._rhs(self.x, 0.0)

    def set_brake(self, side: int, force: float) -> None:
        """Brake force (N, >= 0) on one front wheel, held until changed.
        side as zmp_brake_request's: +1 the linear model's front wheel at
        +y, -1 at -y, which are the package's RF (x[24]) and LF (x[23]) in
        the mirror-image manoeuvre: braking RF alone from straight running
        yaws the package's vehicle to r > 0 and yZMP < 0, as braking the
        linear model's wheel at +y does, against the turn a positive yZMP
        (negative steering, r < 0) announces (tests/python/test_mb_brake.py)."""
        self.brake_wheel = 1 if side > 0 else 0
        self.brake_force = max(0.0, force)
        self.coasting = self.coasting or self.brake_force > 0.0

    # -- integration -------------------------------------------------------
    def _rhs(self, x: Sequence[float], rate: float) -> list[float]:
        acc = 0.0 if self.coasting else SPEED_GAIN * (self.speed - x[S_U])
        # The package clamps negative wheel speeds by writing into x: give it
        # a copy so RK4's stage states stay ours.
        f: list[float] = vehicle_dynamics_mb(list(x), [rate, acc], self.p)
        if self.bank != 0.0:
            sb, cb = G * math.sin(self.bank), G * (1.0 - math.cos(self.bank))
            for i in LAT_ACC:
                f[i] += sb
            for i in VERT_ACC:
                f[i] -= cb
        if self.brake_force > 0.0:
            f[S_OMEGA + self.brake_wheel] -= self.brake_force * self.p.R_w / self.p.I_y_w
        return f

    def _rk4(self, rate: float) -> None:
        x, h = self.x, self.dt
        k1 = self._rhs(x, rate)
        k2 = self._rhs([a + 0.5 * h * b for a, b in zip(x, k1)], rate)
        k3 = self._rhs([a + 0.5 * h * b for a, b in zip(x, k2)], rate)
        k4 = self._rhs([a + h * b for a, b in zip(x, k3)], rate)
        self.x = [a + h / 6.0 * (b + 2 * c + 2 * d + e)
                  for a, b, c, d, e in zip(x, k1, k2, k3, k4)]
        self.t += h

    def _settle(self) -> tuple[list[float], tuple[float, float, float, float]]:
        bank, self.bank = self.bank, 0.0
        self.x = init_mb([0, 0, 0, self.speed, 0, 0, 0], self.p)
        for _ in range(int(round(SETTLE_S / self.dt))):
            self._rk4(0.0)
        self.bank = bank
        x = list(self.x)
        x[0] = x[1] = x[S_PSI] = 0.0
        return x, vertical_forces(x, self.p)

    def step(self, steer_target: float) -> None:
        """Advance one dt, steering towards the road-wheel angle
        steer_target (rad) at the rate the limits allow."""
        want = (steer_target - self.x[S_DELTA]) / self.dt
        st = self.p.steering
        rate = want
        if self.rate_limit:
            rate = min(max(want, st.v_min), st.v_max)
        s = self.stats
        s.steps += 1
        last = self._last_target if self._last_target is not None else self.x[S_DELTA]
        s.max_rate_asked = max(s.max_rate_asked, abs(steer_target - last) / self.dt)
        self._last_target = steer_target
        if abs(rate - want) > 1e-6:      # not rounding at exactly the limit
            s.clipped += 1
        self._rk4(rate)
        s.max_error = max(s.max_error, abs(steer_target - self.x[S_DELTA]))
        self.f_last = self._rhs(self.x, 0.0)

    # -- read-outs ---------------------------------------------------------
    @property
    def steer(self) -> float:
        return self.x[S_DELTA]

    def vertical_forces(self) -> tuple[float, float, float, float]:
        return vertical_forces(self.x, self.p)

    def min_load_fraction(self) -> float:
        """Smallest F_z / static F_z over the four tires."""
        return min(f / f0 for f, f0 in zip(self.vertical_forces(), self.fz_static))

    def yzmp(self) -> float:
        """Normalised lateral centre of the vertical loads (linear sign)."""
        return load_centre(self.vertical_forces(), self.p) / self.half_track

    def linear_state(self) -> list[float]:
        """[y V r phidot phi psi] of the linear roll model (y, psi zero: they
        never reach yZMP)."""
        x = self.x
        return [0.0, x[S_V] - self.h_sr * x[S_PHIDOT], x[S_R],
                x[S_PHIDOT], x[S_PHI], 0.0]

    def lat_accel(self) -> float:
        """What an accelerometer on the roll axis reads: specific force along
        the body's y axis, a_Gy cos(phi) - g sin(phi + phi_t), with a_Gy =
        Vdot + U r of the roll axis (Eq. 13) in the road plane and phi the
        body's roll on it (exact trig: this plant is nonlinear)."""
        f, x = self.f_last, self.x
        a_gy = f[S_V] - self.h_sr * f[S_PHIDOT] + x[S_U] * x[S_R]
        phi = self.linear_state()[4]
        return a_gy * math.cos(phi) - G * math.sin(phi + self.bank)

    def imu(self) -> tuple[float, float, float]:
        """(yaw rate, roll rate, lateral acceleration), linear signs."""
        return self.x[S_R], self.x[S_PHIDOT], self.lat_accel()


class MultibodyPlant:
    """The multibody vehicle behind the interface of zmptools.lib.Plant, for
    zmp-plant --plant mb.  params: a CommonRoad parameter set (None: the
    Vanagon).  The steering passed to step() is a road-wheel angle target."""

    def __init__(self, params: Any = None, speed: float = 26.8, dt: float = 0.01,
                 bank: float = 0.0, substep: float = 2e-3, rate_limit: bool = True):
        self.n_sub = max(1, int(round(dt / substep)))
        self.mb = MultibodyVehicle(params, speed=speed, dt=dt / self.n_sub,
                                   bank=bank, rate_limit=rate_limit)
        self.dt, self.speed, self.bank = dt, speed, bank
        self.trim_steer = 0.0

    @property
    def x(self) -> list[float]:
        return self.mb.linear_state()

    def yzmp_now(self, steer: float | None = None) -> float:
        """Normalised yZMP from the tire forces (steer is accepted for the
        lib.Plant interface; the forces already reflect it)."""
        return self.mb.yzmp()

    def imu(self, steer: float | None = None) -> tuple[float, float, float]:
        return self.mb.imu()

    def step(self, steer_rad: float) -> dict[str, Any]:
        for _ in range(self.n_sub):
            self.mb.step(steer_rad)
        r, p, ay = self.mb.imu()
        return {"state": self.x, "yaw_rate": r, "roll_rate": p, "lat_accel": ay,
                "roll": self.x[4], "yzmp_now": self.mb.yzmp(),
                "steer": self.mb.steer, "min_load_fraction": self.mb.min_load_fraction()}
