"""zmp-plant: the vehicle in closed loop with zmpd over a CAN bus.

Each IMU period the plant (libzmp's model, discretised exactly at the
period) sends its inputs and IMU frame; zmpd answers with ZMP_CORRECTION
(while correcting) then ZMP_STATUS echoing the IMU counter.  A correction's
SteerRequest is the steering for the next tick.

Modes:
  lockstep  wait for the status of every IMU frame before the next tick
            (no frame ever crosses a tick), ticks paced on the absolute
            schedule of the IMU period (--pace 1, zmpd's timers run on the
            bus clock) or as fast as the round trip goes (--pace 0).
  realtime  send on the schedule and take whatever zmpd has answered by
            the next tick, like a vehicle would.

The plant is the steering ECU too: it applies a ZMP_CORRECTION only within
its limits (road-wheel angle, rate against the steering it applied last,
continuous duration), and with --secoc-key only when the frame is
authenticated and fresh (secoc.py); every refused frame is counted by
reason and reported.  It is the brake ECU the same way: a
ZMP_BRAKE_REQUEST's force on the named wheel within its limits (force, rate,
duration), and the vehicle then brakes: the wheel's force gives the model a
yaw moment (libzmp's yaw-moment model, docs/braking.md) and the speed falls
by force / mass.
"""
from __future__ import annotations

import argparse
import csv
import sys
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Sequence

from . import cli
from . import lib as z
from . import secoc
from .canlink import Link, Received
from .dbc import Codec
from .layout import LayoutError
from .pacing import Pacer
from .scenario import Scenario, add_scenario_args

if TYPE_CHECKING:
    from .mb import MultibodyPlant

STATES = ("OK", "WARNING", "INTERVENING", "DEGRADED")
INTERVENING = 2
MIN_SPEED = 1.0     # m/s: braking stops here (the plant's model needs U > 0)

EPILOG = """\
examples:
  zmp-plant -i vcan0 -o run.csv                 the paper's case with zmpd's correction
  zmp-plant -i vcan0 --no-correction -o base.csv  the same, corrections ignored
  zmp-plot run.csv -o fig6.png
  zmp-plant -i vcan0 --binding bindings/j1939-vdc.bind.ini   a truck's own frames
                                                (zmpd --binding the same file)
  zmp-plant -i vcan0 --script scenarios/moose-60.toml --trace moose.csv
                                                the moose test, the driver in the loop
"""

COLUMNS = ("t_s", "driver_rad", "steer_rad", "yzmp_plant", "yzmp_now", "yzmp_preview",
           "state", "time_to_lift_s", "horizon_s", "corr_active", "corr_request_rad", "corr_applied",
           "rtt_us", "late_us", "V", "r", "phidot", "phi", "speed_mps", "bank_rad",
           "path_error_m", "brake_active", "brake_request_n", "brake_wheel", "brake_applied_n",
           "yaw_moment_nm", "decel_mps2")


@dataclass
class Run:
    rows: list[dict[str, Any]] = field(default_factory=list)
    missing: int = 0            # IMU frames with no status before the timeout
    corrections: int = 0        # ZMP_CORRECTION frames received
    diag: list[dict[str, Any]] = field(default_factory=list)   # ZMP_DIAG signals
    timing: str = ""
    baseline_peak: float = float("nan")
    baseline_lift: float = -1.0
    corrections_applied: int = 0    # ZMP_CORRECTION frames the ECU accepted
    rejected: dict[str, int] = field(default_factory=dict)        # limit -> frames refused
    # message -> {reason: frames}
    auth_rejected: dict[str, dict[str, int]] = field(default_factory=dict)
    brake_requests: int = 0         # ZMP_BRAKE_REQUEST frames received
    brakes_applied: int = 0         # ticks the brake ECU applied a request
    brake_rejected: dict[str, int] = field(default_factory=dict)  # limit -> frames refused
    brake_peak_request: float = 0.0  # largest BrakeForce zmpd asked for, N
    brake_max_step: float = 0.0      # largest change between its requests (from 0), N
    _brake_last: float = 0.0

    def col(self, name: str) -> list[Any]:
        return [r[name] for r in self.rows]

    def peak(self) -> float:
        return float(max(abs(r["yzmp_plant"]) for r in self.rows))

    def first(self, pred: Callable[[dict[str, Any]], bool]) -> float:
        for r in self.rows:
            if pred(r):
                return float(r["t_s"])
        return -1.0

    def trigger_time(self) -> float:
        return self.first(lambda r: r["state"] == INTERVENING)

    def correction_span(self) -> tuple[float, float]:
        ts = [r["t_s"] for r in self.rows if r["corr_applied"]]
        return (ts[0], ts[-1]) if ts else (-1.0, -1.0)

    def write_csv(self, path: str) -> None:
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(COLUMNS)
            for r in self.rows:
                w.writerow([f"{r[c]:.12g}" if isinstance(r[c], float) else r[c] for c in COLUMNS])

    def write_trace(self, path: str) -> None:
        """What reached the road wheels, as the series `zmp sim --input`
        plays: t_s,steer_rad,speed_mps,bank_rad, every digit."""
        from .script import write_csv as write_series
        with open(path, "w") as f:
            write_series([(r["t_s"], r["steer_rad"], r["speed_mps"], r["bank_rad"])
                          for r in self.rows], f)

    def braking_span(self) -> tuple[float, float]:
        ts = [r["t_s"] for r in self.rows if r["brake_applied_n"] > 0.0]
        return (ts[0], ts[-1]) if ts else (-1.0, -1.0)

    def speed_lost(self) -> float:
        return self.rows[0]["speed_mps"] - self.rows[-1]["speed_mps"] if self.rows else 0.0

    def peak_path_error(self) -> float:
        e = [abs(r["path_error_m"]) for r in self.rows if r["path_error_m"] == r["path_error_m"]]
        return max(e) if e else float("nan")

    def summary(self, label: str = "") -> str:
        t0, t1 = self.correction_span()
        lift = self.first(lambda r: abs(r["yzmp_plant"]) >= 1.0)
        s = [f"{label}peak |yZMP| {self.peak():.3f} (wheel lift {'at %.2f s' % lift if lift >= 0 else 'none'})",
             f"trigger {self.trigger_time():.2f} s" if self.trigger_time() >= 0 else "no trigger",
             f"correction {t0:.2f}-{t1:.2f} s" if t0 >= 0 else "no correction applied",
             f"open-loop peak without correction {self.baseline_peak:.3f}"]
        if any(r["path_error_m"] == r["path_error_m"] for r in self.rows):
            s.append(f"peak path error {self.peak_path_error():.2f} m")
        if self.missing:
            s.append(f"{self.missing} IMU frames unanswered")
        b0, b1 = self.braking_span()
        if b0 >= 0:
            s.append(f"braking {b0:.2f}-{b1:.2f} s, peak {max(self.col('brake_applied_n')):.0f} N, "
                     f"speed lost {self.speed_lost():.2f} m/s")
        if self.rejected:
            s.append("corrections refused by the steering ECU: " +
                     ", ".join(f"{n} {k}" for k, n in sorted(self.rejected.items())))
        if self.brake_rejected:
            s.append("brake requests refused by the brake ECU: " +
                     ", ".join(f"{n} {k}" for k, n in sorted(self.brake_rejected.items())))
        for name, per in sorted(self.auth_rejected.items()):
            s.append(f"{name} frames failing authentication: " +
                     ", ".join(f"{n} {k}" for k, n in sorted(per.items())))
        return "; ".join(s)

    def n_auth_rejected(self, name: str = "ZMP_CORRECTION") -> int:
        return sum(self.auth_rejected.get(name, {}).values())


@dataclass
class Limits:
    """What the steering ECU accepts from zmpd.  Defaults: 0.6 rad of
    road-wheel angle (a truck's lock is about 0.6), 1 rad/s (the paper's
    corrections need under 0.6, libzmp's simulation of cases 1 and 2 at
    +/-12 deg), 8 s of continuous correction (they run about 5.3 s)."""
    angle: float = 0.6
    rate: float = 1.0
    duration: float = 8.0


class SteeringEcu:
    """The ECU's gate on ZMP_CORRECTION frames that passed the link (Crc
    and, with a key, authentication).  A frame beyond a limit is refused and
    counted, and the ECU hands steering back to the driver; after the
    duration limit it refuses until zmpd releases (Active=0)."""

    # a quantum of SteerRequest (5e-05 rad) each side, and float noise
    RATE_SLACK = 1e-4

    def __init__(self, limits: Limits, dt: float):
        self.limits, self.dt = limits, dt
        self.active, self.request = False, 0.0
        self.applied = 0.0          # steering applied on the last tick
        self.since: float | None = None   # plant time the running correction began
        self.rejected: dict[str, int] = {}
        self.accepted = 0
        self.brake: BrakeEcu | None = None     # the brake ECU beside it (run)

    def _refuse(self, why: str) -> None:
        self.rejected[why] = self.rejected.get(why, 0) + 1
        self.active = False

    def correction(self, sig: dict[str, Any], t: float) -> None:
        req = sig["SteerRequest"]
        if not sig["Active"]:
            self.active, self.since = False, None
            self.accepted += 1
            return
        lim = self.limits
        if abs(req) > lim.angle:
            return self._refuse("angle")
        if abs(req - self.applied) > lim.rate * self.dt + self.RATE_SLACK:
            return self._refuse("rate")
        if self.since is not None and t - self.since > lim.duration:
            return self._refuse("duration")
        if self.since is None:
            self.since = t
        self.active, self.request = True, req
        self.accepted += 1


@dataclass
class BrakeLimits:
    """What the brake ECU accepts from zmpd.  Defaults: 20 kN on one wheel
    (above the truck's mu F_z of about 8 kN), 150 kN/s against the force it
    applied the tick before (the guard's build-up at tau = 0.12 s asks under
    70 kN/s), 8 s of continuous braking (the guard's own cap is 3 s)."""
    force: float = 20000.0
    rate: float = 150000.0
    duration: float = 8.0


class BrakeEcu:
    """The ESC's gate on ZMP_BRAKE_REQUEST frames that passed the link (Crc
    and, with a key, authentication), as SteeringEcu's on corrections: a
    request beyond a limit, or naming no wheel, is refused and counted, and
    the brakes are released; after the duration limit it refuses until zmpd
    releases (Active=0)."""

    # a quantum of BrakeForce (2 N) each side, and float noise
    RATE_SLACK = 4.0

    def __init__(self, limits: BrakeLimits, dt: float, brakes: bool = True):
        self.limits, self.dt, self.brakes = limits, dt, brakes
        self.active, self.force, self.side = False, 0.0, 0
        self.applied = 0.0          # force applied on the last tick ...
        self.applied_side = 0       # ... on this wheel (+1 left, -1 right, 0 none)
        self.since: float | None = None
        self.rejected: dict[str, int] = {}
        self.accepted = 0

    def _refuse(self, why: str) -> None:
        self.rejected[why] = self.rejected.get(why, 0) + 1
        self.active, self.force, self.side = False, 0.0, 0

    def request(self, sig: dict[str, Any], t: float) -> None:
        if not sig["Active"]:
            self.active, self.force, self.side, self.since = False, 0.0, 0, None
            self.accepted += 1
            return
        f, lim = sig["BrakeForce"], self.limits
        if not self.brakes:
            return self._refuse("no brake model")
        if sig["Wheel"] not in (1, 2) and f > 0.0:
            return self._refuse("wheel")
        if f > lim.force:
            return self._refuse("force")
        side = {1: 1, 2: -1}.get(sig["Wheel"], 0)
        # each wheel's pressure moves at most at the rate: a request that
        # moves the force to the other wheel (brake+steer's signed force)
        # releases the one and builds the other from 0
        now = _wheels(f, side)
        was = _wheels(self.applied, self.applied_side)
        if max(abs(a - b) for a, b in zip(now, was)) > lim.rate * self.dt + self.RATE_SLACK:
            return self._refuse("rate")
        if self.since is not None and t - self.since > lim.duration:
            return self._refuse("duration")
        if self.since is None:
            self.since = t
        self.active, self.force, self.side = True, f, side
        self.accepted += 1

    def moment(self, v: z.Vehicle) -> tuple[float, float]:
        """(yaw moment N m, deceleration m/s^2) of the force on its wheel:
        a front wheel at +-T_r/2 pulled back turns the vehicle towards its
        side (counter-clockwise from above for the left), and slows it."""
        if not self.active:
            return 0.0, 0.0
        return self.side * self.force * 0.5 * v.t_r, self.force / v.m


def _wheels(force: float, side: int) -> tuple[float, float]:
    """(left, right) front wheel forces of a force on one side."""
    return (force if side == 1 else 0.0, force if side == -1 else 0.0)


def baseline(scn: Scenario) -> tuple[float, float]:
    """Peak |yZMP| and lift time of the driver-only run, libzmp open loop."""
    if scn.script is not None:
        from .script import closed_loop
        rows = closed_loop(scn.script, correction=False).rows
        lift = next((r["t"] for r in rows if abs(r["yzmp"]) >= 1.0), -1.0)
        return max(abs(r["yzmp"]) for r in rows), lift
    cfg = z.sim_config(speed=scn.speed, bank=scn.bank, dt=scn.dt, profile=scn.profile,
                       strategy=z.STRATEGY_NONE, duration=scn.duration)
    _, s = z.simulate(scn.vehicle, cfg)
    return s.peak_now, s.t_lift


def make_plant(scn: Scenario, kind: str = "linear") -> z.Plant | MultibodyPlant:
    """The vehicle on the other side of the bus: libzmp's linear model, or
    CommonRoad's multibody model (mb: a vehicle the library did not model;
    run zmpd with vehicles/vw-vanagon.ini, the roll model bridged from it)."""
    if kind == "mb":
        from .mb import MultibodyPlant   # imports commonroad only when asked
        return MultibodyPlant(None, scn.speed, scn.dt, scn.bank)
    if kind != "linear":
        raise ValueError(f"unknown plant '{kind}' (linear or mb)")
    if scn.script is not None and scn.script.initial == "trim":
        return z.Plant(scn.vehicle, scn.speed, scn.dt, scn.bank, initial=z.INITIAL_TRIM)
    return z.Plant(scn.vehicle, scn.speed, scn.dt, scn.bank)


class _Inputs:
    """The driver's steering, speed and bank each tick: the scenario's series,
    or for a script with a driver segment its Player, which sees the plant
    (its pose) after every step and holds the wheel where a correction puts
    it (the driver keeps steering through it and takes over after)."""

    def __init__(self, scn: Scenario):
        from . import driver as drv
        from . import script as S
        self.scn = scn
        self.player: S.Player | None = None
        self.pose: drv.Pose | None = None
        self.trim = 0.0
        if scn.script is not None and scn.script.has_driver():
            self.player = S.Player(scn.script)
            self.pose = drv.Pose(0.0, 0.0, 0.0)
            self.player.observe(self.pose)
            self.trim = S.trim_steer(scn.script)

    def at(self, k: int) -> tuple[float, float, float]:
        if self.player is None:
            return self.scn.inputs(k)
        d, speed, bank = self.player.inputs(k)
        return d + self.trim, speed, bank

    def applied(self, driver: float, steer: float) -> None:
        if self.player is not None and self.player.driver is not None and steer != driver:
            self.player.driver.hands_on(steer)

    def path_error(self) -> float:
        if self.player is None or self.player.driver is None:
            return float("nan")
        e: float = self.player.driver.path_error(self.pose)   # a driver.Driver, typed Any
        return e

    def stepped(self, x: Sequence[float], speed: float) -> None:
        if self.player is not None and self.pose is not None:   # a script's driver
            self.pose = self.pose.advance(x, speed, self.scn.dt)
            self.player.observe(self.pose)


def run(scn: Scenario, iface: str, mode: str = "lockstep", correction: bool = True,
        pace: float = 1.0, timeout: float = 1.0, link: Link | None = None,
        between_ticks: Callable[[int, Link], None] | None = None,
        on_tick: Callable[[int, dict[str, Any]], None] | None = None, plant_kind: str = "linear",
        limits: Limits | None = None, signer: secoc.Signer | None = None,
        verifier: secoc.Verifier | None = None,
        brake_limits: BrakeLimits | None = None) -> Run:
    """Drive the plant through a scenario against zmpd on iface.

    between_ticks(k, link) runs after tick k's status (fault injection);
    on_tick(k, row) sees each recorded row.  signer/verifier (secoc.py):
    the inputs go out secured, zmpd's frames must verify."""
    own = link is None
    pacer = None
    link = link or Link(iface, layout=scn.layout, signer=signer, verifier=verifier)
    ecu = SteeringEcu(limits or Limits(), scn.dt)
    # only the library's model carries a braking yaw moment and speed
    ecu.brake = BrakeEcu(brake_limits or BrakeLimits(), scn.dt, plant_kind == "linear")
    lost = 0.0                  # speed the brakes took, m/s
    plant = make_plant(scn, plant_kind)
    noise = scn.noise()
    first_noise = next(noise)   # any import it needs happens before the clock starts
    out = Run()
    out.baseline_peak, out.baseline_lift = baseline(scn)
    last_status = None
    inputs = _Inputs(scn)
    scripted = scn.script is not None and plant_kind == "linear"
    try:
        link.sync_imu_counter()
        scn.layout.warm_up()
        if mode == "realtime":
            pacer = Pacer()
        elif pace > 0:
            pacer = Pacer(rebase_s=2 * scn.dt * pace)
        r: Received | None   # a frame of zmpd's, or None at a timeout
        for k in range(scn.ticks()):
            t = k * scn.dt
            if pacer and mode == "realtime":
                pacer.wait(t)
                for r in link.drain():
                    last_status = _take(out, r, ecu, t, last_status)
            driver, speed, bank = inputs.at(k)
            brk = ecu.brake
            braking = correction and brk.active
            mz, ax = brk.moment(scn.vehicle) if braking else (0.0, 0.0)
            brk.applied = brk.force if braking else 0.0
            brk.applied_side = brk.side if braking else 0
            out.brakes_applied += braking
            speed = max(speed - lost, MIN_SPEED)
            if scripted or lost or mz or brk.applied:
                # only the linear plant gets here: a script drives it alone,
                # and the brake ECU of any other refuses every request
                assert isinstance(plant, z.Plant)
                plant.set_inputs(speed, bank, mz)
            applied = correction and ecu.active
            steer = ecu.request if applied else driver
            inputs.applied(driver, steer)
            out.corrections_applied += applied
            ecu.applied = steer
            y_plant = plant.yzmp_now(steer)
            imu = plant.imu(steer)
            e = first_noise if k == 0 else next(noise)
            imu = tuple(a + b for a, b in zip(imu, e))
            # encoded before the deadline: at it, only the sends remain
            frames = scn.tick_frames(k, steer, imu, plant.x[z.X_PHI], speed, bank)
            if pacer and mode == "lockstep":
                pacer.wait(t * pace)
            t_send = time.monotonic()
            t_wall = time.time()
            for fid, data in frames:
                link.send_raw(fid, data)
            imu_ctr = scn.layout.sample_counter(frames[-1][1])
            if pacer:
                pacer.sent(t * (pace if mode == "lockstep" else 1.0))
            status: Received | None = None
            if mode == "lockstep":
                deadline = time.monotonic() + timeout
                while status is None:
                    r = link.recv(max(0.0, deadline - time.monotonic()))
                    if r is None:
                        out.missing += 1
                        break
                    last_status = _take(out, r, ecu, t, last_status)
                    # zmpd's timer reports DEGRADED with the last IMU counter
                    # while no IMU comes: only a status after our IMU answers it.
                    if (r.name == "ZMP_STATUS" and r.sig["ImuCounterEcho"] == imu_ctr
                            and r.t >= t_wall - 1e-3):
                        status = r
            else:
                status = last_status
            rtt = (time.monotonic() - t_send) * 1e6 if mode == "lockstep" else float("nan")
            st = status.sig if status is not None else None
            row = {"t_s": t, "driver_rad": driver, "steer_rad": steer, "yzmp_plant": y_plant,
                   "yzmp_now": st["YzmpNow"] if st else float("nan"),
                   "yzmp_preview": st["YzmpPreview"] if st else float("nan"),
                   "state": int(st["State"]) if st else -1,
                   "time_to_lift_s": st["TimeToLift"] if st else float("nan"),
                   "horizon_s": st["PreviewHorizon"] if st else float("nan"),
                   "corr_active": int(ecu.active), "corr_request_rad": ecu.request,
                   "corr_applied": int(applied), "rtt_us": rtt,
                   "late_us": pacer.errors_us[-1] if pacer else 0.0,
                   "V": plant.x[z.X_V], "r": plant.x[z.X_R],
                   "phidot": plant.x[z.X_PHIDOT], "phi": plant.x[z.X_PHI],
                   "speed_mps": speed, "bank_rad": bank, "path_error_m": inputs.path_error(),
                   "brake_active": int(brk.active), "brake_request_n": brk.force,
                   "brake_wheel": brk.side, "brake_applied_n": brk.applied,
                   "yaw_moment_nm": mz, "decel_mps2": ax}
            out.rows.append(row)
            if on_tick:
                on_tick(k, row)
            if between_ticks:
                between_ticks(k, link)
            x_before = list(plant.x)
            plant.step(steer)
            inputs.stepped(x_before, speed)
            lost += ax * scn.dt
    finally:
        if own:
            link.close()
    out.rejected = dict(ecu.rejected)
    out.brake_rejected = dict(ecu.brake.rejected)
    out.auth_rejected = {n: dict(per) for n, per in link.auth_rejected.items()}
    if pacer and pacer.errors_us:
        out.timing = pacer.report()
    return out


def _take(out: Run, r: Received, ecu: SteeringEcu, t: float,
          last_status: Received | None) -> Received | None:
    if r.name == "ZMP_CORRECTION":
        out.corrections += 1
        ecu.correction(r.sig, t)
    elif r.name == "ZMP_BRAKE_REQUEST":
        out.brake_requests += 1
        f = r.sig["BrakeForce"] if r.sig["Active"] else 0.0
        if r.sig["Active"]:
            out.brake_peak_request = max(out.brake_peak_request, f)
            out.brake_max_step = max(out.brake_max_step, abs(f - out._brake_last))
        out._brake_last = f
        assert ecu.brake is not None   # run() gives the steering ECU its brake ECU
        ecu.brake.request(r.sig, t)
    elif r.name == "ZMP_DIAG":
        out.diag.append(r.sig)
    elif r.name == "ZMP_STATUS":
        last_status = r
    return last_status


def main(argv: Sequence[str] | None = None) -> int:
    return cli.guard("zmp-plant", _main, argv)


def _main(argv: Sequence[str] | None) -> int:
    ap = cli.Parser(prog="zmp-plant", description=__doc__.split("\n\n")[0],
                                 epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-i", "--iface", default="vcan0", help="CAN interface (default vcan0)")
    ap.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    ap.add_argument("--pace", type=cli.number(0.0, 1000.0), default=1.0,
                    help="lockstep: ticks at PACE x the IMU period on the wall clock; "
                         "0 = as fast as the round trip (default 1)")
    ap.add_argument("--timeout", type=cli.number(0.0, 3600.0, lo_open=True), default=1.0,
                    metavar="S",
                    help="lockstep: wait this long for each status (default 1)")
    ap.add_argument("--no-correction", action="store_true",
                    help="ignore ZMP_CORRECTION: the uncorrected run over the bus")
    ap.add_argument("-o", "--output", metavar="CSV", type=cli.output_path,
                    help="write every tick as CSV")
    ap.add_argument("--trace", metavar="CSV", type=cli.output_path,
                    help="write the steering that reached the wheels, with speed and bank, "
                         "as the series `zmp sim --input` plays (t_s,steer_rad,speed_mps,"
                         "bank_rad)")
    ap.add_argument("--plant", choices=("linear", "mb"), default="linear",
                    help="linear: libzmp's roll model (default); mb: CommonRoad's multibody "
                         "VW Vanagon (run zmpd with vehicles/vw-vanagon.ini)")
    g = ap.add_argument_group("steering ECU limits on ZMP_CORRECTION")
    d = Limits()
    g.add_argument("--max-angle", type=float, default=d.angle, metavar="RAD",
                   help=f"largest |SteerRequest| applied (default {d.angle})")
    g.add_argument("--max-rate", type=float, default=d.rate, metavar="RAD/S",
                   help=f"largest change per second against the applied steering "
                        f"(default {d.rate})")
    g.add_argument("--max-duration", type=float, default=d.duration, metavar="S",
                   help=f"longest continuous correction (default {d.duration})")
    g = ap.add_argument_group("brake ECU limits on ZMP_BRAKE_REQUEST")
    bd = BrakeLimits()
    g.add_argument("--max-brake-force", type=float, default=bd.force, metavar="N",
                   help=f"largest BrakeForce applied (default {bd.force:g})")
    g.add_argument("--max-brake-rate", type=float, default=bd.rate, metavar="N/S",
                   help=f"largest change per second against the applied force "
                        f"(default {bd.rate:g})")
    g.add_argument("--max-brake-duration", type=float, default=bd.duration, metavar="S",
                   help=f"longest continuous braking (default {bd.duration:g})")
    secoc.add_args(ap)
    add_scenario_args(ap)
    a = ap.parse_args(argv)
    for name in ("max_angle", "max_rate", "max_duration", "max_brake_force", "max_brake_rate",
                 "max_brake_duration"):
        v = getattr(a, name)
        if not v > 0 or v == float("inf"):
            ap.error(f"--{name.replace('_', '-')} must be a positive number")
    from .script import ScriptError
    try:
        scn = Scenario.from_args(a, Codec())
        signer, verifier = secoc.from_args(a, scn.codec)
    except (ScriptError, z.ZmpError) as e:
        print(f"zmp-plant: {e}", file=sys.stderr)
        return 2
    except secoc.SecocError as e:
        print(f"zmp-plant: {e}", file=sys.stderr)
        return 2
    if scn.script is not None and a.plant != "linear":
        print("zmp-plant: --script drives the linear plant (--plant mb holds one speed "
              "and bank: use zmp-validate --script)", file=sys.stderr)
        return 2
    try:
        res = run(scn, a.iface, a.mode, not a.no_correction, a.pace, a.timeout,
                  plant_kind=a.plant, limits=Limits(a.max_angle, a.max_rate, a.max_duration),
                  signer=signer, verifier=verifier,
                  brake_limits=BrakeLimits(a.max_brake_force, a.max_brake_rate,
                                           a.max_brake_duration))
    except secoc.SecocError as e:
        print(f"zmp-plant: {e}", file=sys.stderr)
        return 2
    except (OSError, z.ZmpError, LayoutError) as e:
        print(f"zmp-plant: {e}", file=sys.stderr)
        return 1
    if a.output:
        res.write_csv(a.output)
    if a.trace:
        res.write_trace(a.trace)
    print(("without correction: " if a.no_correction else "with correction: ") + res.summary())
    if res.timing:
        print(f"zmp-plant: {res.timing}", file=sys.stderr)
    return 0 if res.missing == 0 else 3


if __name__ == "__main__":
    sys.exit(main())
