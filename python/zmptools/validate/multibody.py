"""The multibody vehicle (CommonRoad's, zmptools.mb) as the plant of
zmp_simulate's loop, under the library's guard and preview rows."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Sequence

from .. import bridge, mb
from .. import lib as z
from .maneuver import Maneuver, up_slope
from .settings import BANK, DT, MPC_STEP, SETTLE_AFTER, SPEED


# the strategies whose guard decides with the MPC, and those that brake
PLANS = (z.STRATEGY_MPC, z.STRATEGY_BRAKE_STEER)
BRAKES = (z.STRATEGY_BRAKE, z.STRATEGY_BRAKE_STEER)


@dataclass
class MbResult:
    t: list[float] = field(default_factory=list)
    steer: list[float] = field(default_factory=list)
    yzmp: list[float] = field(default_factory=list)          # from the tire forces
    yzmp_lin: list[float] = field(default_factory=list)      # rows(T=0) on the mapped state
    yzmp_preview: list[float] = field(default_factory=list)  # rows(T) on the mapped state
    min_load: list[float] = field(default_factory=list)      # min F_z / F_z,static
    t_lift: float = -1.0
    t_trigger: float = -1.0
    peak: float = 0.0
    min_load_fraction: float = 1.0
    steer_stats: dict[str, Any] = field(default_factory=dict)
    ended: str = "duration"   # or "lift", "after-lift", "diverged"
    dev_peak: float = 0.0     # MPC: largest |command - driver|, rad
    fallbacks: int = 0        # MPC: decisions that fell back
    speed_lost: float = 0.0   # brake: U0 - U at the end, m/s
    brake_peak: float = 0.0   # brake: largest brake force, N


class MbRunner:
    """The multibody model under the library's guard and preview rows."""

    def __init__(self, v: z.Vehicle, params: Any = None, speed: float = SPEED,
                 bank: float = BANK, dt: float = DT, rate_limit: bool = True,
                 mpc_kw: dict[str, float] | None = None):
        self.v, self.speed, self.bank, self.dt = v, speed, bank, dt
        self.mpc_kw = mpc_kw or {}      # zmp_mpc_config fields for STRATEGY_MPC
        self.params = params if params is not None else bridge.load_params(3)
        self.rate_limit = rate_limit
        self.model = z.build_model(v, speed, z.MODEL_ROLL)
        self.rows_now = z.preview_rows(self.model, 0.0)
        self._rows: dict[float, z.Rows] = {}
        self.inv_ht = 1.0 / self.model.half_track
        self._mpc_speed = speed   # the speed of the attached MPC's model

    def rows(self, T: float) -> z.Rows:
        key = round(T, 6)
        if key not in self._rows:
            self._rows[key] = z.preview_rows(self.model, T)
        return self._rows[key]

    def vehicle(self) -> mb.MultibodyVehicle:
        return mb.MultibodyVehicle(self.params, speed=self.speed, dt=self.dt,
                                   bank=self.bank, rate_limit=self.rate_limit)

    def guard(self, prof: z.Profile, strategy: int) -> z.GuardLogic:
        gc = z.GuardLogic.default_config()
        gc.strategy = strategy
        gc.threshold = gc.warn = 1.0
        gc.duration = 0.5 / prof.frequency if prof.frequency > 0 else 0.5
        gc.counter_amplitude = abs(prof.amplitude)
        gc.rest, gc.latch = 0.0, 1
        return z.GuardLogic(gc)

    def run(self, prof: z.Profile, strategy: int = z.STRATEGY_NONE, preview: float = 0.0,
            duration: float | None = None, stop_at_lift: bool = False, record: bool = True,
            start: tuple[int, mb.MultibodyVehicle] | None = None, after_lift: float = 0.5,
            guard_cfg: z.GuardConfig | None = None) -> MbResult:
        """zmp_simulate's loop with the multibody vehicle as the plant.
        start = (k, MultibodyVehicle) resumes a run at sample k.  The model
        has no lift-off (a lifted tire's force goes negative), so a run ends
        after_lift seconds after the lift at the latest.  guard_cfg: this
        guard (its strategy) instead of the paper's for the profile."""
        dt = self.dt
        if duration is None:
            corr = 0.5 / prof.frequency if prof.frequency > 0 else 0.5
            duration = z.profile_end(prof) + 2 * corr + 3.0
        n = int(math.floor(duration / dt + 0.5)) + 1
        if guard_cfg is not None:
            strategy = guard_cfg.strategy
            g = z.GuardLogic(guard_cfg)
        else:
            g = self.guard(prof, strategy)
        if strategy in PLANS:
            # the MPC decides every sample of this loop, horizon = preview;
            # brake+steer: mpc_kw carries brake = 1 and its actuator
            g.attach_mpc(self.v, self.speed, z.mpc_config(
                horizon=max(1, round(preview / MPC_STEP)), period=dt, **self.mpc_kw))
            self._mpc_speed = self.speed

        def drive(k: int) -> tuple[float, float, float]:
            return z.profile_eval(prof, k * dt), self.speed, self.bank
        return self._loop(drive, n, g, preview, stop_at_lift, record, start, after_lift)

    def driver_alone_cells(self, amplitudes_deg: Sequence[float], freqs: Sequence[float]
                           ) -> Iterator[tuple[float, float, z.Profile, MbResult]]:
        """Each cell of an amplitude x frequency grid, in order: its evasive
        profile (steering up the slope, at the parameter set's rate limit)
        and the driver's run alone, up to the lift."""
        vmax = self.params.steering.v_max
        for a in amplitudes_deg:
            for fr in freqs:
                prof = up_slope(Maneuver("evasive", a, fr), self.bank).profile(vmax)
                yield a, fr, prof, self.run(prof, z.STRATEGY_NONE, 0.0, stop_at_lift=True,
                                            record=False)

    def run_series(self, series: Sequence[tuple[float, float, float]], guard_cfg: z.GuardConfig,
                   preview: float, record: bool = True, mpc: z.MpcConfig | None = None,
                   hold_driver: bool = False) -> MbResult:
        """The multibody vehicle playing a sampled series [(steer, speed,
        bank)] under the library's guard: its speed hold follows each
        sample's speed, its road-plane gravity each sample's bank, and the
        preview rows are the linear model's at that speed.  Strategy mpc or
        brake+steer: the MPC of mpc decides every step, at the parameter
        set's steering rate limit, its model following the speed, its target
        the driver's steering (hold_driver: held at each take-over, zmpd's)."""
        self.stepper = z.Stepper(self.v, self.dt, preview, series[0][1])
        g = z.GuardLogic(guard_cfg)
        if guard_cfg.strategy in PLANS:
            mc = mpc if mpc is not None else z.mpc_config(
                horizon=max(1, round(preview / MPC_STEP)))
            mc.period, mc.max_rate = self.dt, self.params.steering.v_max
            g.attach_mpc(self.v, series[0][1], mc)
            self._mpc_speed = series[0][1]
        return self._loop(lambda k: series[min(k, len(series) - 1)], len(series),
                          g, preview, False, record, None, 0.5, hold_driver)

    def _loop(self, drive: Callable[[int], tuple[float, float, float]], n: int, g: z.GuardLogic,
              preview: float, stop_at_lift: bool, record: bool,
              start: tuple[int, mb.MultibodyVehicle] | None, after_lift: float,
              hold_driver: bool = False) -> MbResult:
        dt = self.dt
        k0, veh = start if start is not None else (0, self.vehicle())
        rows_p = self.rows(preview)
        braking = g.g.cfg.strategy in BRAKES
        if braking:
            # the brake's moment held over the preview, at the vehicle's
            # falling speed: the linear model's rows through its stepper
            brake_rows = z.Stepper(self.v, dt, preview, self.speed)
            brake_rows.add_yaw_moment()
        res = MbResult()
        t_end = None
        held = 0.0   # the driver's steering before the MPC's take-over
        for k in range(k0, n):
            t = k * dt
            steer = veh.steer
            _, speed, bank = drive(k)
            u = (steer, bank)
            xl = veh.linear_state()
            if speed == self.speed:
                yp = z.rows_eval(rows_p, xl, u) * self.inv_ht
                yl = z.rows_eval(self.rows_now, xl, u) * self.inv_ht if record else 0.0
            else:   # a script's varying speed: the stepper's rows at this speed
                self.stepper.set_speed(speed)
                yl, yp = self.stepper.yzmp(xl, u)
            br = z.BrakeRequest()
            if braking:
                br = g.brake(self.v, t)
                veh.set_brake(br.side, br.force)
                res.brake_peak = max(res.brake_peak, br.force)
                brake_rows.set_speed(max(veh.x[mb.S_U], 1.0))
                yl, yp = brake_rows.yzmp_mz(xl, u, br.mz)
            if getattr(g, "mpc", None) is not None:
                # its model follows a series' speed, or the braked vehicle's
                u_mpc = max(veh.x[mb.S_U], 1.0) if braking else speed
                if abs(u_mpc - self._mpc_speed) > z.MPC_SPEED_TOL:
                    g.set_mpc_speed(self.v, u_mpc)
                    self._mpc_speed = u_mpc
                driver, driver_next = drive(k)[0], drive(k + 1)[0]
                if g.g.state != z.GUARD_MPC:
                    held = steer
                # brake+steer plans from the signed force in effect
                out = g.step_input(t, yp, steer, held if hold_driver else driver, xl[1:5], bank,
                                   br.side * br.force)
                res.dev_peak = max(res.dev_peak, abs(g.command(t + dt, driver_next) - driver_next))
                res.fallbacks += out.infeasible
            else:
                out = g.step(t, yp, steer)
            y = veh.yzmp()
            lf = veh.min_load_fraction()
            res.peak = max(res.peak, abs(y))
            res.min_load_fraction = min(res.min_load_fraction, lf)
            if out.triggered and res.t_trigger < 0:
                res.t_trigger = t
            if record:
                res.t.append(t); res.steer.append(steer); res.yzmp.append(y)
                res.yzmp_preview.append(yp); res.min_load.append(lf)
                res.yzmp_lin.append(yl)
            if res.t_lift < 0 and lf < mb.LIFT_FRACTION:
                res.t_lift = t
                if stop_at_lift:
                    res.ended = "lift"
                    break
            if res.t_lift >= 0 and t >= res.t_lift + after_lift:
                res.ended = "after-lift"
                break
            if out.state == z.GUARD_HOLD and t_end is None:
                t_end = t + SETTLE_AFTER
            if t_end is not None and t >= t_end and stop_at_lift:
                break
            try:
                veh.speed, veh.bank = speed, bank   # held over the step, as the series'
                veh.step(g.command(t + dt, drive(k + 1)[0]))
            except (ZeroDivisionError, ValueError, OverflowError):
                res.ended = "diverged"   # e.g. a wheel speed reaching zero
                break
        res.steer_stats = veh.stats.as_dict()
        res.speed_lost = self.speed - veh.x[mb.S_U]
        g.release()
        return res

