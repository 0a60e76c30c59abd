"""Manoeuvres and what the vehicle's sensors put on the bus for them.

A scenario is the paper's set-up (speed, bank, a driver's steering profile)
sampled at the IMU period.  Every tick the vehicle sends the messages whose
cycle time is due, on zmp.dbc ROAD, VEHICLE_SPEED and STEERING, then IMU (or
a vehicle's own, --binding), the sample message last: zmpd answers each
sample with the inputs of that tick in hand.
"""
from __future__ import annotations

import argparse
import math
from types import SimpleNamespace
from dataclasses import dataclass, field
from typing import Any, Iterator, Sequence

from . import lib as z
from .cli import number
from .dbc import Codec
from .layout import ZmpLayout, open_layout, quantities

MANEUVERS = ("1", "2", "fishhook", "sine-dwell", "none")
# Typical MEMS IMU noise (1 sigma per sample) that --imu-noise scales.
IMU_SIGMA = (0.002, 0.002, 0.05)   # rad/s, rad/s, m/s^2
# -m's default when not given: manoeuvre 1, told apart so --script can refuse
# an explicit -m
MANEUVER_DEFAULT_UNSET = None


def add_scenario_args(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("scenario")
    g.add_argument("--maneuver", "-m", choices=MANEUVERS, default=MANEUVER_DEFAULT_UNSET,
                   help="1/2: the paper's evasive input, Eq. 26 (the correction "
                        "strategy is zmpd's); fishhook; sine-dwell; none (default 1)")
    # Ranges: what the bus carries (dbc/zmp.dbc: RoadWheelAngle and
    # BankAngle +/-0.8 and 0.5 rad, Speed 0..80 m/s) and what a run can hold.
    g.add_argument("--amplitude", "-A", type=number(-45.0, 45.0), default=None, metavar="DEG",
                   help="road-wheel amplitude, deg, -45..45 (default -8.5 for 1/2)")
    g.add_argument("--frequency", "-f", type=number(0.0, 10.0, lo_open=True), default=None,
                   metavar="HZ", help="frequency, Hz, (0, 10] (default 0.55 for 1/2, 0.7 sine-dwell)")
    g.add_argument("--speed", "-U", type=number(0.0, 80.0, lo_open=True), default=26.8,
                   metavar="M/S", help="speed, m/s, (0, 80] (default 26.8)")
    g.add_argument("--bank", type=number(-28.0, 28.0), default=8.0, metavar="DEG",
                   help="terrain bank, deg, -28..28 (default 8)")
    g.add_argument("--vehicle", default=None, metavar="FILE",
                   help="vehicle INI file (default vehicles/gmc2500-1989.ini)")
    g.add_argument("--duration", type=number(0.0, 600.0), default=0.0, metavar="S",
                   help="run length, s, 0..600 (default 0: the manoeuvre + 3 s)")
    g.add_argument("--imu-noise", type=number(0.0, 100.0), default=0.0, metavar="K",
                   help="IMU noise, K times a typical MEMS unit (yaw rate %g rad/s, "
                        "roll rate %g rad/s, lat. accel %g m/s^2, 1 sigma)" % IMU_SIGMA)
    g.add_argument("--seed", type=number(0, 2**32 - 1, integer=True), default=1,
                   help="noise seed (default 1)")
    g.add_argument("--binding", metavar="FILE", default=None,
                   help="send in a vehicle's own layout: a zmpd binding file (zmp-bind) and "
                        "the DBC it names; only the sensors it binds (default: dbc/zmp.dbc)")
    g.add_argument("--script", metavar="FILE.toml", default=None,
                   help="play a manoeuvre script (docs/scenarios.md: segments of steering, "
                        "speed and bank, recorded inputs, a path-following driver) instead "
                        "of -m/-A/-f/-U/--bank/--duration; its vehicle unless --vehicle")


# What --script replaces: refused together, rather than one silently winning.
_SCRIPT_EXCLUDES = (("maneuver", "--maneuver"), ("amplitude", "--amplitude"),
                    ("frequency", "--frequency"), ("duration", "--duration"))


def profile_from_args(a: argparse.Namespace | SimpleNamespace) -> z.Profile:
    kind = z.PROFILE_KINDS["1" if a.maneuver == MANEUVER_DEFAULT_UNSET else a.maneuver]
    amp = None if a.amplitude is None else math.radians(a.amplitude)
    return z.make_profile(kind, amp, a.frequency)


@dataclass
class Scenario:
    vehicle: z.Vehicle
    profile: z.Profile
    speed: float
    bank: float          # rad
    dt: float            # IMU period, s
    duration: float      # s
    imu_noise: float = 0.0
    seed: int = 1
    codec: Codec = field(default_factory=Codec)
    layout: Any = None      # where the values go on the bus (layout.py: ZmpLayout, BoundLayout)
    # a script's parts (None for a -m manoeuvre): the script and its sampled
    # series (steer, speed, bank); a driver segment's player lives in the
    # closed loop (plant.py)
    script: Any = None
    series: list[tuple[float, float, float]] | None = None

    def __post_init__(self) -> None:
        if self.layout is None:
            self.layout = ZmpLayout(self.codec)

    @classmethod
    def from_args(cls, a: argparse.Namespace | SimpleNamespace,
                  codec: Codec | None = None) -> "Scenario":
        binding = getattr(a, "binding", None)
        layout: Any = open_layout(binding) if binding else ZmpLayout(codec or Codec())
        if getattr(a, "script", None):
            return cls.from_script(a.script, layout, a)
        v = z.load_vehicle(a.vehicle)
        p = profile_from_args(a)
        dur = a.duration
        if dur <= 0:
            dur = z.profile_end(p) + 3.0
        return cls(v, p, a.speed, math.radians(a.bank), layout.sample_period(),
                   dur, a.imu_noise, a.seed, getattr(layout, "codec", None) or layout.zmp, layout)

    @classmethod
    def from_script(cls, path: str, layout: Any = None,
                    a: argparse.Namespace | SimpleNamespace | None = None) -> "Scenario":
        """A scenario playing a script at the bus's sample period (layout:
        zmp.dbc's by default, or a binding's).  ScriptError (file:line: key:
        what) for a bad script or a period that is not the bus's."""
        from . import script as S
        if layout is None or isinstance(layout, Codec):
            layout = ZmpLayout(layout or Codec())
        if a is not None:
            for attr, flag in _SCRIPT_EXCLUDES:
                if getattr(a, attr, None) not in (None, 0.0, MANEUVER_DEFAULT_UNSET):
                    raise S.ScriptError(f"{path}: --script: {flag} is the script's to set")
        sc = S.load(path)
        if a is not None and getattr(a, "vehicle", None):
            sc.vehicle, sc.vehicle_path = z.load_vehicle(a.vehicle), a.vehicle
        dt = layout.sample_period()
        if abs(sc.dt - dt) > 1e-12:
            raise S.ScriptError(f"{path}:1: dt_s: {sc.dt:g} s is not the bus's sample period "
                                f"{dt:g} s")
        series = [r[1:] for r in S.compile_series(sc)]
        scn = cls(sc.vehicle, z.make_profile(z.PROFILE_NONE), sc.speed0, sc.bank0, dt,
                  sc.duration, getattr(a, "imu_noise", 0.0) if a is not None else 0.0,
                  getattr(a, "seed", 1) if a is not None else 1,
                  getattr(layout, "codec", None) or layout.zmp, layout)
        scn.script, scn.series = sc, series
        return scn

    def inputs(self, k: int) -> tuple[float, float, float]:
        """(driver steering, speed, bank) of tick k, open loop."""
        if self.series is not None:
            steer, speed, bank = self.series[k]
            return steer, speed, bank
        return z.profile_eval(self.profile, k * self.dt), self.speed, self.bank

    def ticks(self) -> int:
        return int(math.floor(self.duration / self.dt + 0.5)) + 1

    def noise(self) -> Iterator[tuple[Any, ...]]:   # numpy floats, or 0.0
        import numpy as np
        rng = np.random.default_rng(self.seed)
        k = self.imu_noise
        while True:
            if k > 0:
                e = rng.normal(size=3)
                yield tuple(k * s * x for s, x in zip(IMU_SIGMA, e))
            else:
                yield (0.0, 0.0, 0.0)

    def tick_frames(self, k: int, steer: float, imu: Sequence[float], phi: float = 0.0,
                    speed: float | None = None, bank: float | None = None
                    ) -> list[tuple[int, bytes]]:
        """The frames due at tick k, encoded, the sample message last (speed
        and bank: the tick's, default the scenario's)."""
        frames: list[tuple[int, bytes]] = self.layout.frames(k, self.dt, quantities(
            steer, self.speed if speed is None else speed,
            self.bank if bank is None else bank, imu, phi))
        return frames

    def open_loop(self) -> Iterator[tuple[int, float, float, tuple[float, ...], dict[str, Any]]]:
        """Driver-only open-loop run through zmp_simulate at the IMU period:
        yields (tick, t, steer, imu, sample) with imu the sensor values
        (noise added) and sample the library's sample dict."""
        if self.series is not None:
            yield from self._open_loop_series()
            return
        cfg = z.sim_config(speed=self.speed, bank=self.bank, dt=self.dt,
                           profile=self.profile, strategy=z.STRATEGY_NONE,
                           duration=self.duration)
        samples, _ = z.simulate(self.vehicle, cfg)
        sensors = z.Sensors(z.build_model(self.vehicle, self.speed))
        noise = self.noise()
        for k, s in enumerate(samples):
            x, u = s["x"], (s["steer"], self.bank)
            e = next(noise)
            imu = tuple(v + ei for v, ei in zip(sensors.imu(x, u), e))
            yield k, s["t"], s["steer"], imu, s

    def _open_loop_series(self
                          ) -> Iterator[tuple[int, float, float, tuple[float, ...], dict[str, Any]]]:
        """The script's series on the library's model at each tick's speed
        (zmp_simulate_series without a guard, tick by tick for the IMU)."""
        assert self.series is not None   # a script's scenario
        plant = z.Plant(self.vehicle, self.series[0][1], self.dt, self.series[0][2])
        noise = self.noise()
        for k, (steer, speed, bank) in enumerate(self.series):
            plant.set_inputs(speed, bank)
            e = next(noise)
            imu = tuple(a + b for a, b in zip(plant.imu(steer), e))
            s = {"t": k * self.dt, "steer": steer, "yzmp_now": plant.yzmp_now(steer),
                 "speed": speed, "bank": bank, "x": list(plant.x)}
            yield k, k * self.dt, steer, imu, s
            plant.step(steer)

    def frames(self, t0: float = 0.0) -> Iterator[tuple[float, int, bytes]]:
        """(timestamp, id, data) of the whole open-loop run, in send order."""
        for k, t, steer, imu, s in self.open_loop():
            for fid, data in self.tick_frames(k, steer, imu, s["x"][z.X_PHI],
                                              s.get("speed"), s.get("bank")):
                yield t0 + t, fid, data
