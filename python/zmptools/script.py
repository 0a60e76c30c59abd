"""zmptools.script: manoeuvre scripts (TOML, docs/scenarios.md) compiled to
the sampled input series every consumer plays.

A script is a vehicle, a start (speed, bank, steering) and a sequence of
segments, each setting the steering, the speed and the bank over its time
span, or playing a recorded CSV, or handing the steering to a path-following
driver (zmptools.driver).  compile() samples it once at the period into
rows of (t, steer, speed, bank), the columns of `zmp sim --input`; a script
with a driver segment needs the vehicle's state, so Player plays it in the
loop of whoever owns the vehicle (zmp-plant, the closed-loop runs here) and
compile() records the driver-only run for the open-loop consumers.

zmp-script FILE.toml [-o FILE.csv] (python -m zmptools.script) writes the series.
Every bad input is one line `file:line: key: what` and exit 2.
"""
from __future__ import annotations

import argparse
import ctypes
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, IO, Iterable, NoReturn, Sequence

from . import lib as z

try:
    import tomllib
except ModuleNotFoundError:   # Python < 3.11: the tools run, scripts do not
    tomllib = None  # type: ignore[assignment]

VERSION = 1
COLUMNS = "t_s,steer_rad,speed_mps,bank_rad"
MAX_DURATION_S = 600.0         # a script is a manoeuvre, not a journey
MAX_CSV_ROWS = 1_000_000       # the C reader's CLI_INPUT_MAX_ROWS
MAX_CSV_LINE = 256             # its CLI_INPUT_MAX_LINE
SPEED_MIN = 2.0                # m/s: brakes stop here (above ZMP_SPEED_MIN = 1)
SPEED_MAX = 100.0
STEER_MAX = 1.0                # rad, as the C reader
BANK_MAX = 0.5
G = 9.80665

# unit suffix -> factor to SI (angles rad, speeds m/s); pct is a slope
UNITS = {"deg": math.pi / 180.0, "rad": 1.0, "s": 1.0, "hz": 1.0, "kmh": 1 / 3.6,
         "mps": 1.0, "mps2": 1.0, "g": G, "m": 1.0, "pct": None,
         "deg_s": math.pi / 180.0, "rad_s": 1.0, "n": 1.0, "kn": 1000.0}
ANGLE = ("deg", "rad")
ANGLE_OR_SLOPE = ("deg", "rad", "pct")
FORCE = ("n", "kn")


class ScriptError(Exception):
    """A bad script: str() is `file:line: key: what`."""


# ---- where a key sits in the source (tomllib gives no line numbers) ------

_HDR = re.compile(r'^\s*\[(\[?)\s*([A-Za-z0-9_.\-" ]+?)\s*\]\]?\s*(#.*)?$')
_KEY = re.compile(r'^\s*([A-Za-z0-9_\-]+(?:\s*\.\s*[A-Za-z0-9_\-]+)*)\s*=')


def _depth_change(line: str) -> int:
    """Net [ minus ] outside strings and comments: multi-line arrays."""
    d, q = 0, None
    for ch in line:
        if q:
            if ch == q:
                q = None
        elif ch in "\"'":
            q = ch
        elif ch == "#":
            break
        elif ch == "[":
            d += 1
        elif ch == "]":
            d -= 1
    return d


class Lines:
    """Line of each table header and key: ("segment", 2, "steer", "kind")."""

    def __init__(self, text: str):
        self.at: dict[tuple[Any, ...], int] = {}
        counts: dict[str, int] = {}
        table: tuple[Any, ...] = ()
        depth = 0
        for no, line in enumerate(text.splitlines(), 1):
            if depth > 0:
                depth += _depth_change(line)
                continue
            m = _KEY.match(line)
            if m:
                key = tuple(p.strip() for p in m.group(1).split("."))
                self.at.setdefault(table + key, no)
                depth = max(0, _depth_change(line[m.end():]))
                continue
            h = _HDR.match(line)
            if h:
                parts = tuple(p.strip().strip('"') for p in h.group(2).split("."))
                if h.group(1):   # [[array]]: one more element
                    name = ".".join(parts)
                    counts[name] = counts.get(name, -1) + 1
                    table = parts + (counts[name],)
                else:            # [a.b] under the last [[a]] element
                    table = ()
                    for i in range(len(parts)):
                        table += (parts[i],)
                        name = ".".join(parts[:i + 1])
                        if name in counts and i < len(parts) - 1:
                            table += (counts[name],)
                    if parts[0] in counts and len(parts) == 1:
                        table = parts
                self.at.setdefault(table, no)

    def of(self, path: tuple[Any, ...]) -> int:
        """The key's line, else its nearest enclosing key or table's."""
        p = tuple(path)
        while p:
            if p in self.at:
                return self.at[p]
            p = p[:-1]
        return 1


# ---- typed access to one table with its unit rules -------------------------

class Table:
    """A TOML table read key by key: every key must be known, numbers carry
    their unit in the key (amplitude_deg), and what is left over is an
    unknown key."""

    def __init__(self, ctx: "Ctx", data: dict[str, Any], path: tuple[Any, ...]):
        if not isinstance(data, dict):
            ctx.fail(path, "must be a table")
        self.ctx, self.data, self.path = ctx, data, path
        self.used: set[str] = set()

    def fail(self, key: str, what: str) -> NoReturn:
        self.ctx.fail(self.path + (key,), what)

    def has(self, name: str, units: Sequence[str] = ()) -> bool:
        return name in self.data or any(f"{name}_{u}" in self.data for u in units)

    def qty(self, name: str, units: Sequence[str], default: float | None = None,
            required: bool = False, positive: bool = False, nonneg: bool = False) -> Any:
        """A number in SI from NAME_UNIT; a bare NAME is a missing unit."""
        if name in self.data:
            self.used.add(name)
            self.fail(name, "a number needs its unit in the key: " +
                      " or ".join(f"{name}_{u}" for u in units))
        found = [u for u in units if f"{name}_{u}" in self.data]
        if len(found) > 1:
            self.fail(f"{name}_{found[1]}", f"given twice ({name}_{found[0]} too)")
        if not found:
            if required:
                self.fail(name, "missing (" + " or ".join(f"{name}_{u}" for u in units) + ")")
            return default
        key = f"{name}_{found[0]}"
        v = self._finite(key)
        if positive and not v > 0:
            self.fail(key, f"{v:g} must be positive")
        if nonneg and v < 0:
            self.fail(key, f"{v:g} must not be negative")
        if found[0] == "pct":
            return math.atan(v / 100.0)
        scale = UNITS[found[0]]
        assert scale is not None   # only pct has none, handled above
        return v * scale

    def _finite(self, key: str) -> float:
        """The key's value, used: a finite number, else a failure."""
        self.used.add(key)
        v = self.data[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(key, f"{v!r} is not a number")
        v = float(v)
        if not math.isfinite(v):
            self.fail(key, f"{v} is not a finite number")
        return v

    def number(self, name: str, lo: float, hi: float) -> float | None:
        """A dimensionless number (a weight, a normalised bound): a bare key,
        within [lo, hi]."""
        if name not in self.data:
            return None
        v = self._finite(name)
        if not lo <= v <= hi:
            self.fail(name, f"{v:g} outside {lo:g}..{hi:g}")
        return v

    def key_of(self, name: str, units: Sequence[str]) -> str:
        """The key a quantity was given under (for a range message)."""
        return next((f"{name}_{u}" for u in units if f"{name}_{u}" in self.data), name)

    def text(self, name: str, choices: Sequence[str] | None = None, default: str | None = None,
             required: bool = False) -> Any:
        if name not in self.data:
            if required:
                self.fail(name, "missing")
            return default
        self.used.add(name)
        v = self.data[name]
        if not isinstance(v, str):
            self.fail(name, f"{v!r} is not a string")
        if choices and v not in choices:
            self.fail(name, f"'{v}' is not one of " + ", ".join(choices))
        return v

    def flag(self, name: str, default: bool) -> bool:
        if name not in self.data:
            return default
        self.used.add(name)
        v = self.data[name]
        if not isinstance(v, bool):
            self.fail(name, f"{v!r} is not true or false")
        return v

    def sub(self, name: str) -> "Table | None":
        if name not in self.data:
            return None
        self.used.add(name)
        return Table(self.ctx, self.data[name], self.path + (name,))

    def raw(self, name: str) -> Any:
        if name in self.data:
            self.used.add(name)
            return self.data[name]
        return None

    def done(self) -> None:
        for k in self.data:
            if k not in self.used:
                self.fail(k, "unknown key")


@dataclass
class Ctx:
    file: str
    lines: Lines

    def fail(self, path: tuple[Any, ...], what: str) -> NoReturn:
        key = ".".join(str(p) for p in path if not isinstance(p, int)) or "script"
        raise ScriptError(f"{self.file}:{self.lines.of(path)}: {key}: {what}")


# ---- the parts of a script ------------------------------------------------

@dataclass
class Channel:
    """One of steer / speed / bank over a segment: kind and SI parameters."""
    kind: str
    p: dict[str, Any] = field(default_factory=dict)
    profile: Any = None        # a libzmp profile for evasive/fishhook/sine_dwell


@dataclass
class Segment:
    index: int
    t0: float
    t1: float
    steer: Channel | None = None
    speed: Channel | None = None
    bank: Channel | None = None
    csv: list[tuple[float, float, float]] | None = None   # [(steer, speed, bank)] at the script's dt
    follow: Any = None          # a driver.Course plus driver parameters
    line: int = 0


def mpc_steps(preview: float) -> int:
    """The MPC horizon in steps for a preview, as the CLI's lround (half
    away from zero: 0.33 s is 17 steps, where round() would give 16)."""
    return int(math.floor(preview / z.mpc_config().dt + 0.5))


# the guard's actuator and MPC settings: which strategies take them
BRAKING = ("brake", "brake+steer")
PLANNING = ("mpc", "brake+steer")
BRAKE_FORCE_MAX = 60000.0      # N: zmpd's [guard] brake_force_max range
MPC_N = 40                     # ZMP_MPC_N: the generated solver's steps


@dataclass
class Guard:
    """The script's [guard]: the strategy (a name of the library's table)
    and, where the strategy takes them, the brake actuator (None: the
    library's default; brake_force 0 is the vehicle's cap) and the MPC's
    weights, as `zmp sim`'s --brake-force/--brake-tau/--brake-duration,
    --y-max/--mpc-rho and --rho-brake."""
    strategy: str = "return"
    preview: float = 0.4
    duration: float = 0.5 / 0.55
    counter_amplitude: float = 0.0
    latch: bool = True
    brake_force: float | None = None     # N
    brake_tau: float | None = None       # s
    brake_duration: float | None = None  # s
    y_max: float | None = None
    rho: float | None = None
    rho_brake: float | None = None

    def strategy_code(self) -> int:
        return z.strategy_parse(self.strategy)

    def sim_args(self) -> list[str]:
        """The same guard for `zmp sim --input`."""
        out = ["--strategy", self.strategy, "--preview", repr(self.preview),
               "--correction-duration", repr(self.duration),
               "--counter-amplitude", repr(math.degrees(self.counter_amplitude)),
               "--latch", "1" if self.latch else "0"]
        if self.strategy in PLANNING:   # zmpd's target: the driver held at the take-over
            out += ["--mpc-driver", "held"]
        for opt, v in (("--brake-force", self.brake_force), ("--brake-tau", self.brake_tau),
                       ("--brake-duration", self.brake_duration), ("--y-max", self.y_max),
                       ("--mpc-rho", self.rho), ("--rho-brake", self.rho_brake)):
            if v is not None:
                out += [opt, repr(v)]
        return out

    def zmpd_ini(self, extra: str = "") -> str:
        """The same guard for zmpd (strategy counter-only has no zmpd name):
        [zmpd], [guard] with the brake actuator's keys given, and [mpc] with
        the MPC's weights given (a key left out is zmpd's default, which is
        the library's)."""
        def keys(pairs: Sequence[tuple[str, float | None]]) -> str:
            return "".join(f"{k} = {v!r}\n" for k, v in pairs if v is not None)
        strat = {"counter-only": "counter"}.get(self.strategy, self.strategy)
        brake = keys((("brake_force_max", self.brake_force), ("brake_tau", self.brake_tau),
                      ("brake_duration", self.brake_duration)))
        mpc = keys((("y_max", self.y_max), ("rho", self.rho), ("rho_brake", self.rho_brake)))
        return (f"[zmpd]\nstrategy = {strat}\nhorizon = {self.preview!r}\n{extra}"
                f"[guard]\nlatch = {1 if self.latch else 0}\nduration = {self.duration!r}\n"
                f"counter_amplitude = {self.counter_amplitude!r}\nclock = samples\n{brake}"
                + (f"[mpc]\n{mpc}" if mpc else ""))

    def mpc_config(self, v: z.Vehicle | None = None) -> "z.MpcConfig":
        """The MPC of strategy mpc or brake+steer as `zmp sim --strategy`
        builds it: the library's defaults, horizon = the preview in its
        steps; brake+steer with the brake as a decision variable, its force
        limit and rate left 0 for zmp_simulate_series to fill from the
        guard's actuator, or with v filled here as it fills them (the force
        limit, else the vehicle's cap; the rate that reaches it in one tau)."""
        kw: dict[str, float] = {"horizon": max(1, mpc_steps(self.preview))}
        if self.y_max is not None:
            kw["y_max"] = self.y_max
        if self.rho is not None:
            kw["rho"] = self.rho
        if self.strategy == "brake+steer":
            kw["brake"] = 1
            if self.rho_brake is not None:
                kw["rho_brake"] = self.rho_brake
            if v is not None:
                cap = self.brake_force or z.brake_force_cap(v)
                tau = self.brake_tau or z.GuardLogic.default_config().brake_tau
                kw["brake_force_max"], kw["brake_rate"] = cap, cap / tau
        return z.mpc_config(**kw)

    def config(self, dt: float, initial: int = z.INITIAL_ZERO) -> "z.SeriesConfig":
        c = z.series_config(dt=dt, preview=self.preview, strategy=self.strategy_code(),
                            duration=self.duration,
                            counter_amplitude=self.counter_amplitude,
                            latch=1 if self.latch else 0, initial=initial)
        g = c.guard
        if self.strategy == "brake":
            d = z.GuardLogic.default_config()
            g.warn = d.warn / d.threshold * g.threshold   # the CLI's: the brake's hysteresis
        if self.strategy in BRAKING:
            for f, v in (("brake_force_max", self.brake_force), ("brake_tau", self.brake_tau),
                         ("brake_duration", self.brake_duration)):
                if v is not None:
                    setattr(g, f, v)
        if self.strategy in PLANNING:
            c.mpc = ctypes.pointer(self.mpc_config())   # the pointer keeps it alive
            c.mpc_hold_driver = 1                       # as zmpd and closed_loop
        return c


def _guard_table(gt: Table, g: Guard) -> None:
    """[guard]: the strategy by the library's own names, each actuator or
    MPC key only where its strategy uses it, every range as `zmp sim` and
    zmpd take it."""
    names = z.strategy_names()
    g.strategy = gt.text("strategy", names, default=g.strategy)
    try:   # a name in the table that this libzmp's guard does not run yet
        gc = z.GuardLogic.default_config()
        gc.strategy = z.strategy_parse(g.strategy)
        z.GuardLogic(gc)
    except z.ZmpError:
        gt.fail("strategy", f"'{g.strategy}' is not built in this libzmp (zmp_guard_init "
                            f"refuses it)")
    g.preview = gt.qty("preview", ("s",), default=g.preview, nonneg=True)
    g.duration = gt.qty("correction_duration", ("s",), default=g.duration, positive=True)
    g.counter_amplitude = abs(gt.qty("counter_amplitude", ANGLE, default=g.counter_amplitude))
    g.latch = gt.flag("latch", g.latch)
    if g.preview > 2.55:
        gt.fail("preview_s", "beyond zmpd's 2.55 s")

    def only(keys: Sequence[tuple[str, Sequence[str]]], strategies: Sequence[str]) -> bool:
        """Whether any of these keys is given; one the strategy does not take is refused."""
        given = [gt.key_of(k, u) for k, u in keys if gt.has(k, u)]
        if given and g.strategy not in strategies:
            gt.fail(given[0], f"only with strategy {' or '.join(strategies)} "
                              f"(this one is {g.strategy})")
        return bool(given)

    if only((("brake_force", FORCE), ("brake_tau", ("s",)), ("brake_duration", ("s",))),
            BRAKING):
        g.brake_force = gt.qty("brake_force", FORCE, nonneg=True)
        if g.brake_force is not None and g.brake_force > BRAKE_FORCE_MAX:
            gt.fail(gt.key_of("brake_force", FORCE),
                    f"{g.brake_force:g} N beyond zmpd's {BRAKE_FORCE_MAX:g} N (0: the vehicle's cap)")
        for name, lo, hi in (("brake_tau", 0.01, 2.0), ("brake_duration", 0.01, 60.0)):
            v = gt.qty(name, ("s",))
            if v is not None and not lo <= v <= hi:
                gt.fail(f"{name}_s", f"{v:g} s outside {lo:g}..{hi:g} s (zmpd's range)")
            setattr(g, name, v)
    if only((("y_max", ()), ("rho", ())), PLANNING):   # zmpd's [mpc] ranges
        g.y_max = gt.number("y_max", 0.1, 1.0)
        g.rho = gt.number("rho", 0.0, 1e4)
    if only((("rho_brake", ()),), ("brake+steer",)):
        g.rho_brake = gt.number("rho_brake", 1e-6, 1e5)
    if g.strategy in PLANNING:
        h = mpc_steps(g.preview)
        dt = z.mpc_config().dt
        if not 1 <= h <= MPC_N:
            gt.fail("preview_s", f"the MPC's horizon is {dt:g} to {MPC_N * dt:g} s "
                                 f"(steps of {dt:g} s)")
    gt.done()


@dataclass
class Script:
    path: str
    name: str
    description: str
    vehicle_path: str
    vehicle: z.Vehicle
    dt: float
    initial: str
    speed0: float
    bank0: float
    steer0: float
    guard: Guard
    segments: list[Segment]
    duration: float

    def has_driver(self) -> bool:
        return any(s.follow is not None for s in self.segments)

    def ticks(self) -> int:
        return int(math.floor(self.duration / self.dt + 0.5)) + 1


def _repo_root() -> Path:
    return Path(__file__).resolve().parents[2]


def _resolve(base: Path, name: str) -> Path:
    p = Path(name)
    if p.is_absolute():
        return p
    for cand in (base / p, _repo_root() / p):
        if cand.exists():
            return cand
    return base / p


# steering kinds and their parameters: name -> (units, required)
_PROFILE_KIND = {"evasive": z.PROFILE_EVASIVE, "fishhook": z.PROFILE_FISHHOOK,
                 "sine_dwell": z.PROFILE_SINE_DWELL}


def _steer_channel(t: Table) -> Channel:
    kind = t.text("kind", ("hold", "ramp", "sine", "sine_dwell", "fishhook", "evasive"),
                  required=True)
    c = Channel(kind)
    if kind == "hold":
        c.p["angle"] = t.qty("angle", ANGLE)
    elif kind == "ramp":
        c.p["to"] = t.qty("to", ANGLE, required=True)
    elif kind == "sine":
        c.p["amplitude"] = t.qty("amplitude", ANGLE, required=True)
        c.p["frequency"] = t.qty("frequency", ("hz",), required=True, positive=True)
    else:
        amp = t.qty("amplitude", ANGLE, required=True)
        freq = t.qty("frequency", ("hz",), positive=True)
        prof = z.make_profile(_PROFILE_KIND[kind], amp, freq)
        if kind == "fishhook":
            prof.rate = t.qty("rate", ("deg_s", "rad_s"), default=prof.rate, positive=True)
            prof.hold = t.qty("hold", ("s",), default=prof.hold, nonneg=True)
        if kind in ("fishhook", "sine_dwell"):
            prof.dwell = t.qty("dwell", ("s",), default=prof.dwell, nonneg=True)
        elif freq is None and kind == "evasive":
            t.fail("frequency", "missing (frequency_hz)")
        c.profile = prof
    t.done()
    return c


def _speed_channel(t: Table) -> Channel:
    kind = t.text("kind", ("constant", "ramp", "brake"), required=True)
    c = Channel(kind)
    units = ("kmh", "mps")
    if kind == "constant":
        c.p["speed"] = t.qty("speed", units, positive=True)
    elif kind == "ramp":
        c.p["to"] = t.qty("to", units, required=True, positive=True)
    else:
        c.p["decel"] = t.qty("decel", ("mps2", "g"), required=True, positive=True)
        c.p["to"] = t.qty("to", units, default=SPEED_MIN, positive=True)
    for k in ("speed", "to"):
        v = c.p.get(k)
        if v is not None and not (SPEED_MIN <= v <= SPEED_MAX):
            t.fail(t.key_of(k, units), f"{v:.4g} m/s outside {SPEED_MIN:g}..{SPEED_MAX:g} m/s")
    t.done()
    return c


def _bank_channel(t: Table) -> Channel:
    kind = t.text("kind", ("constant", "ramp", "curve"), required=True)
    c = Channel(kind)
    if kind == "constant":
        c.p["angle"] = t.qty("angle", ANGLE_OR_SLOPE)
    elif kind == "ramp":
        c.p["to"] = t.qty("to", ANGLE_OR_SLOPE, required=True)
    else:
        c.p["radius"] = t.qty("radius", ("m",), required=True, positive=True)
        fall = t.qty("crossfall", ANGLE_OR_SLOPE, required=True)
        side = 1.0 if t.text("direction", ("left", "right"), required=True) == "right" else -1.0
        c.p["side"] = side
        # superelevation lowers the inside of the curve: +bank (right side
        # down, SAE) for a right-hand curve
        c.p["angle"] = side * abs(fall)
        c.p["transition"] = t.qty("transition", ("s",), default=1.0, nonneg=True)
    for k in ("angle", "to"):
        v = c.p.get(k)
        if v is not None and abs(v) > BANK_MAX:
            t.fail(t.key_of(k, ANGLE_OR_SLOPE), f"{math.degrees(v):.3g} deg beyond +-{math.degrees(BANK_MAX):.3g} deg")
    t.done()
    return c


def read_series_csv(path: Path, origin: str, dt: float,
                    ctx_fail: Callable[[str], NoReturn]) -> list[tuple[float, float, float]]:
    """A recorded (t, steer, speed, bank) series at the script's period, as
    strict as `zmp sim --input`: header, finite numbers, time from 0 on the
    grid, increasing, and at most MAX_CSV_ROWS rows (a larger file is refused
    by its size before it is read)."""
    try:
        size = path.stat().st_size
    except OSError as e:
        ctx_fail(f"{path}: {e.strerror}")
    if size > (MAX_CSV_ROWS + 1) * (MAX_CSV_LINE + 1):
        ctx_fail(f"{path}: {size} bytes: more than {MAX_CSV_ROWS} rows of at most "
                 f"{MAX_CSV_LINE} characters can hold")
    rows: list[tuple[float, float, float, float]] = []
    names = COLUMNS.split(",")
    with open(path, newline="") as f:
        head = f.readline().rstrip("\r\n")
        if head != COLUMNS:
            raise ScriptError(f"{path}:1: header: not '{COLUMNS}'")
        for no, line in enumerate(f, 2):
            line = line.rstrip("\r\n")
            if len(line) > MAX_CSV_LINE:
                raise ScriptError(f"{path}:{no}: row: longer than {MAX_CSV_LINE} characters")
            if len(rows) >= MAX_CSV_ROWS:
                raise ScriptError(f"{path}:{no}: row: more than {MAX_CSV_ROWS} rows")
            parts = line.split(",")
            if len(parts) != 4:
                raise ScriptError(f"{path}:{no}: row: not 4 comma-separated fields")
            vals = []
            for name, s in zip(names, parts):
                try:
                    v = float(s)
                except ValueError:
                    raise ScriptError(f"{path}:{no}: {name}: '{s[:40]}' is not a finite number") from None
                if not math.isfinite(v):
                    raise ScriptError(f"{path}:{no}: {name}: '{s[:40]}' is not a finite number")
                vals.append(v)
            t, steer, speed, bank = vals
            k = len(rows)
            if k and not t > rows[-1][0]:
                raise ScriptError(f"{path}:{no}: t_s: {t:.9g} does not follow "
                                  f"{rows[-1][0]:.9g}: time must increase")
            if abs(t - k * dt) > 1e-6 + 1e-9 * abs(t):
                raise ScriptError(f"{path}:{no}: t_s: {t:.9g} is off the script's {dt:g} s "
                                  f"sample grid (expected {k * dt:.9g})")
            if abs(steer) > STEER_MAX:
                raise ScriptError(f"{path}:{no}: steer_rad: {steer:.9g} beyond +-{STEER_MAX:g} rad")
            if not (1.0 <= speed <= SPEED_MAX):
                raise ScriptError(f"{path}:{no}: speed_mps: {speed:.9g} outside 1..{SPEED_MAX:g} m/s")
            if abs(bank) > BANK_MAX:
                raise ScriptError(f"{path}:{no}: bank_rad: {bank:.9g} beyond +-{BANK_MAX:g} rad")
            rows.append((t, steer, speed, bank))
    if len(rows) < 2:
        raise ScriptError(f"{path}: row: at least 2 samples are needed")
    return [(steer, speed, bank) for _, steer, speed, bank in rows]


def load(path: str | Path) -> Script:
    """Parse and check a script; ScriptError on anything wrong."""
    from . import driver as drv
    path = Path(path)
    origin = str(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise ScriptError(f"{origin}: file: {e.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScriptError(f"{origin}:1: file: not UTF-8 ({e.reason})") from None
    if tomllib is None:
        raise ScriptError(f"{origin}: python: scripts need Python 3.11 or later (tomllib)")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"\(at line (\d+), column (\d+)\)", str(e))
        line = m.group(1) if m else "1"
        what = re.sub(r"\s*\(at line \d+, column \d+\)", "", str(e))
        raise ScriptError(f"{origin}:{line}: toml: {what}") from None
    ctx = Ctx(origin, Lines(text))
    top = Table(ctx, data, ())
    ver = top.raw("version")
    if ver is None:
        ctx.fail(("version",), f"missing (this reader knows version = {VERSION})")
    if ver != VERSION or isinstance(ver, bool):
        ctx.fail(("version",), f"{ver!r}: this reader knows version = {VERSION}")
    name = top.text("name", default=path.stem)
    desc = top.text("description", default="")
    vname = top.text("vehicle", default="vehicles/gmc2500-1989.ini")
    vpath = _resolve(path.parent, vname)
    try:
        vehicle = z.load_vehicle(vpath)
    except z.ZmpError as e:
        ctx.fail(("vehicle",), str(e))
    dt = top.qty("dt", ("s",), default=0.01, positive=True)
    if not 1e-4 <= dt <= 0.1:
        ctx.fail(("dt_s",), f"{dt:g} s outside 0.0001..0.1 s")
    initial = top.text("initial", ("zero", "trim"), default="zero")

    st = top.sub("start")
    if st is None:
        ctx.fail(("start",), "missing: [start] with speed_kmh or speed_mps")
    speed0 = st.qty("speed", ("kmh", "mps"), required=True, positive=True)
    if not SPEED_MIN <= speed0 <= SPEED_MAX:
        st.fail(st.key_of("speed", ("kmh", "mps")), f"{speed0:.4g} m/s outside {SPEED_MIN:g}..{SPEED_MAX:g} m/s")
    bank0 = st.qty("bank", ANGLE_OR_SLOPE, default=0.0)
    steer0 = st.qty("steer", ANGLE, default=0.0)
    if abs(bank0) > BANK_MAX:
        st.fail(st.key_of("bank", ANGLE_OR_SLOPE), f"beyond +-{math.degrees(BANK_MAX):.3g} deg")
    st.done()

    g = Guard()
    gt = top.sub("guard")
    if gt is not None:
        _guard_table(gt, g)

    segs_raw = top.raw("segment")
    if segs_raw is None:
        ctx.fail(("segment",), "missing: at least one [[segment]]")
    if not isinstance(segs_raw, list) or not segs_raw:
        ctx.fail(("segment",), "must be an array of tables [[segment]]")
    top.done()

    segments, t_end = [], 0.0
    for i, sd in enumerate(segs_raw):
        t = Table(ctx, sd, ("segment", i))
        start = t.qty("start", ("s",), nonneg=True)
        dur = t.qty("duration", ("s",))
        if dur is not None and not dur > 0:
            t.fail("duration_s", f"{dur:g}: a duration must be positive")
        if start is None:
            start = t_end
        elif start < t_end - 1e-9:
            t.fail("start_s", f"{start:g} s overlaps segment {i} which ends at {t_end:g} s")
        seg = Segment(i, start, start, line=ctx.lines.of(("segment", i)))
        csv_name = t.text("csv")
        fol = t.sub("follow")
        for nm in ("steer", "speed", "bank"):
            sub = t.sub(nm)
            if sub is None:
                continue
            if csv_name is not None:
                sub.fail("kind", "a csv segment takes all three inputs from its file")
            if nm == "steer" and fol is not None:
                sub.fail("kind", "a follow segment's steering is the driver's")
            setattr(seg, nm, {"steer": _steer_channel, "speed": _speed_channel,
                              "bank": _bank_channel}[nm](sub))
        if seg.bank and seg.bank.kind == "curve" and seg.steer:
            t.fail("steer", "a curve sets the steering of its radius; drop steer here")
        if csv_name is not None:
            if fol is not None:
                t.fail("follow", "a csv segment takes its steering from its file")

            def cfail(what: str, _t: Table = t) -> NoReturn:
                _t.fail("csv", what)
            seg.csv = read_series_csv(_resolve(path.parent, csv_name), origin, dt, cfail)
            n_dur = (len(seg.csv) - 1) * dt
            if dur is not None and dur > n_dur + 1e-9:
                t.fail("duration_s", f"{dur:g} s is longer than the file's {n_dur:g} s")
            dur = n_dur if dur is None else dur
        if fol is not None:
            seg.follow = drv.follow_from_table(fol, vehicle)
            if dur is None:
                L = drv.Path(seg.follow.pts).length()
                t.fail("duration_s", f"missing: the driver follows the {L:.1f} m course "
                                     f"for as long as the segment lasts")
        if dur is None:
            t.fail("duration_s", "missing")
        t.done()
        seg.t1 = start + dur
        t_end = seg.t1
        if t_end > MAX_DURATION_S:
            t.fail("duration_s", f"the script runs to {t_end:g} s, beyond {MAX_DURATION_S:g} s")
        segments.append(seg)
    s = Script(origin, name, desc, str(vpath), vehicle, dt, initial, speed0, bank0, steer0,
               g, segments, t_end)
    for seg in segments:
        if seg.follow is not None:
            seg.follow.bind(s, seg)
    return s


# ---- sampling -------------------------------------------------------------

class _Steady:
    """Steady-state steering per yaw rate and bank at a speed (for curves)."""

    def __init__(self, v: z.Vehicle):
        self.v = v
        self.cache: dict[float, tuple[float, float]] = {}

    def steer_for(self, speed: float, radius: float, side: float, bank: float) -> float:
        key = round(speed, 6)
        if key not in self.cache:
            m = z.build_model(self.v, speed)
            gd = z.steady_state(m, 1.0, 0.0)[z.X_R]
            gb = z.steady_state(m, 0.0, 1.0)[z.X_R]
            self.cache[key] = (gd, gb)
        gd, gb = self.cache[key]
        return (side * speed / radius - gb * bank) / gd


class Player:
    """Plays a script sample by sample.  inputs(k) gives the driver's
    steering, the speed and the bank of sample k; a driver segment reads the
    vehicle through observe(x, steer_applied), which the owner of the vehicle
    calls after each step."""

    def __init__(self, s: Script):
        self.s = s
        self.steady = _Steady(s.vehicle)
        self.cur = [s.steer0, s.speed0, s.bank0]   # values at the segment start
        self.seg_i = -1
        self.last = (s.steer0, s.speed0, s.bank0)
        self.driver: Any = None     # a driver.Driver while a follow segment plays
        self.pose: Any = None

    def _segment_at(self, t: float) -> Segment | None:
        segs = self.s.segments
        while self.seg_i + 1 < len(segs) and t >= segs[self.seg_i + 1].t0 - 1e-9:
            self.seg_i += 1
            self.cur = list(self.last)
            seg = segs[self.seg_i]
            if seg.follow is not None:
                self.driver = seg.follow.driver(self.last[0])
            else:
                self.driver = None
        return segs[self.seg_i] if self.seg_i >= 0 else None

    def inputs(self, k: int) -> tuple[float, float, float]:
        t = k * self.s.dt
        seg = self._segment_at(t)
        if seg is None or t > seg.t1 + 1e-9:   # before the first or in a gap: hold
            return self.last
        tt = t - seg.t0
        steer0, speed0, bank0 = self.cur
        if seg.csv is not None:
            i = min(int(round(tt / self.s.dt)), len(seg.csv) - 1)
            self.last = seg.csv[i]
            return self.last
        speed = _speed(seg.speed, speed0, tt, seg.t1 - seg.t0)
        bank = _bank(seg.bank, bank0, tt, seg.t1 - seg.t0)
        if seg.bank is not None and seg.bank.kind == "curve":
            c = seg.bank.p
            target = self.steady.steer_for(speed, c["radius"], c["side"], bank)
            steer = _blend(steer0, target, tt, c["transition"])
        elif seg.follow is not None:
            steer = self.driver.command(t, speed, self.pose)
        else:
            steer = _steer(seg.steer, steer0, seg.t0, tt, seg.t1 - seg.t0, t)
        self.last = (steer, speed, bank)
        return self.last

    def observe(self, pose: Any) -> None:
        """The vehicle's global pose after the step: (X, Y, psi) (driver.Pose)."""
        self.pose = pose


def _blend(a: float, b: float, tt: float, T: float) -> float:
    if T <= 0 or tt >= T:
        return b
    return a + (b - a) * tt / T


def _steer(c: Channel | None, v0: float, t0: float, tt: float, T: float, t: float) -> float:
    if c is None:
        return v0
    if c.kind == "hold":
        return v0 if c.p["angle"] is None else c.p["angle"]
    if c.kind == "ramp":
        return _blend(v0, c.p["to"], tt, T)
    if c.kind == "sine":
        return float(v0 + c.p["amplitude"] * math.sin(2 * math.pi * c.p["frequency"] * tt))
    c.profile.start, c.profile.offset = t0, v0
    return z.profile_eval(c.profile, t)


def _level(c: Channel | None, v0: float, tt: float, T: float, key: str) -> float:
    """constant (a new value or keep) and ramp, shared by speed and bank."""
    if c is None:
        return v0
    if c.kind == "constant":
        return v0 if c.p[key] is None else c.p[key]
    return _blend(v0, c.p["to"], tt, T)


def _speed(c: Channel | None, v0: float, tt: float, T: float) -> float:
    if c is not None and c.kind == "brake":
        return max(c.p["to"], v0 - c.p["decel"] * tt) if v0 > c.p["to"] else v0
    return _level(c, v0, tt, T, "speed")


def _bank(c: Channel | None, v0: float, tt: float, T: float) -> float:
    if c is not None and c.kind == "curve":
        return _blend(v0, c.p["angle"], tt, c.p["transition"])
    return _level(c, v0, tt, T, "angle")


def trim_steer(s: Script) -> float:
    if s.initial != "trim":
        return 0.0
    return z.trim(z.build_model(s.vehicle, s.speed0), s.bank0)[1]


def compile_series(s: Script) -> list[tuple[float, float, float, float]]:
    """(t, steer, speed, bank) at every sample; driver segments are played
    in the loop on the library's model without any correction."""
    if s.has_driver():
        return [(r["t"], r["driver"], r["speed"], r["bank"]) for r in closed_loop(s, False).rows]
    p = Player(s)
    out = []
    trim = trim_steer(s)
    for k in range(s.ticks()):
        steer, speed, bank = p.inputs(k)
        out.append((k * s.dt, steer + trim, speed, bank))
    return out


def write_csv(rows: Iterable[Sequence[float]], f: IO[str]) -> None:
    """The series exactly: %.17g reads back to the same doubles."""
    f.write(COLUMNS + "\n")
    for t, steer, speed, bank in rows:
        f.write(f"{t:.6f},{steer:.17g},{speed:.17g},{bank:.17g}\n")


# ---- the closed loop on the library's model (driver scripts) ------------------

@dataclass
class LoopRun:
    rows: list[dict[str, Any]] = field(default_factory=list)
    t_trigger: float = -1.0

    def peak(self) -> float:
        return float(max(abs(r["yzmp"]) for r in self.rows))

    def peak_path_error(self) -> float:
        e = [abs(r["path_error"]) for r in self.rows if r["path_error"] == r["path_error"]]
        return max(e) if e else float("nan")


def closed_loop(s: Script, correction: bool = True) -> LoopRun:
    """The script on the library's model with the driver in the loop and,
    with correction, the library's guard (the decision zmpd makes): the
    driver keeps steering during a correction and takes over after it.
    Braking (brake, brake+steer) adds the request's yaw moment through the
    moment model and takes a_x dt off the speed each sample, on top of the
    script's own profile, as zmp_simulate_series does; the MPC (mpc,
    brake+steer) plans from the state with the driver's steering held at
    its value before each take-over, as zmpd holds it."""
    from .driver import Pose
    player = Player(s)
    st = z.Stepper(s.vehicle, s.dt, s.guard.preview, s.speed0)
    gc = s.guard.config(s.dt).guard
    if not correction:
        gc.strategy = z.STRATEGY_NONE
    trim = trim_steer(s)
    x = [0.0] * st.nx
    if s.initial == "trim":
        x = z.trim(z.build_model(s.vehicle, s.speed0), s.bank0)[0]
        gc.rest = trim
    guard = z.GuardLogic(gc)
    braking = gc.strategy in (z.STRATEGY_BRAKE, z.STRATEGY_BRAKE_STEER)
    if braking:
        st.add_yaw_moment()
    planning = gc.strategy in (z.STRATEGY_MPC, z.STRATEGY_BRAKE_STEER)
    if planning:
        guard.attach_mpc(s.vehicle, s.speed0, s.guard.mpc_config(s.vehicle))
    mpc_speed, held, lost = s.speed0, 0.0, 0.0
    pose = Pose(0.0, 0.0, 0.0)
    player.observe(pose)
    out = LoopRun()
    try:
        for k in range(s.ticks()):
            t = k * s.dt
            d, speed, bank = player.inputs(k)
            d += trim
            # a brake that would stop the vehicle holds it at the model's floor
            U = max(speed - lost, z.SPEED_MIN) if lost > 0 else speed
            st.set_speed(U)
            steer = guard.command(t, d)
            u = (steer, bank)
            br = guard.brake(s.vehicle, t) if braking else z.BrakeRequest()
            yn, yp = st.yzmp_mz(x, u, br.mz) if braking else st.yzmp(x, u)
            if planning:
                if abs(U - mpc_speed) > z.MPC_SPEED_TOL:
                    guard.set_mpc_speed(s.vehicle, U)
                    mpc_speed = U
                if guard.g.state != z.GUARD_MPC:
                    held = steer
                # brake+steer plans from the signed force in effect (side +1: f > 0)
                go = guard.step_input(t, yp, steer, held, x[z.X_V:z.X_PHI + 1], bank,
                                      br.side * br.force)
            else:
                go = guard.step(t, yp, steer)
            if player.driver is not None and steer != d:
                player.driver.hands_on(steer)
            if out.t_trigger < 0 and go.triggered:
                out.t_trigger = t
            err = player.driver.path_error(pose) if player.driver is not None else float("nan")
            out.rows.append({"t": t, "driver": d, "steer": steer, "speed": U, "bank": bank,
                             "yzmp": yn, "yzmp_preview": yp, "state": go.state,
                             "brake_force": br.force, "X": pose.X, "Y": pose.Y,
                             "psi": pose.psi, "path_error": err})
            xn = st.step_mz(x, u, br.mz) if braking else st.step(x, u)
            pose = pose.advance(x, U, s.dt)
            x = xn
            player.observe(pose)
            lost += br.ax * s.dt   # U(t) = U0 - integral of a_x
    finally:
        guard.release()
    return out


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="zmp-script",
                                 description="Compile a manoeuvre script (docs/scenarios.md) "
                                             "to the sampled series zmp sim --input plays.")
    ap.add_argument("script", help="the TOML script")
    ap.add_argument("-o", "--output", default="-", help="CSV to write (default stdout)")
    ap.add_argument("--sim-args", action="store_true",
                    help="print the zmp sim options of the script's guard instead")
    ap.add_argument("--zmpd-config", action="store_true",
                    help="print the script's guard as zmpd.ini sections ([zmpd], [guard]) instead")
    a = ap.parse_args(argv)
    try:
        s = load(a.script)
        if a.sim_args:
            print(" ".join(s.guard.sim_args() + (["--initial", "trim"] if s.initial == "trim" else [])))
            return 0
        if a.zmpd_config:
            sys.stdout.write(s.guard.zmpd_ini())
            return 0
        rows = compile_series(s)
    except ScriptError as e:
        print(f"zmp-script: {e}", file=sys.stderr)
        return 2
    except z.ZmpError as e:
        print(f"zmp-script: {a.script}: {e}", file=sys.stderr)
        return 2
    if a.output == "-":
        write_csv(rows, sys.stdout)
    else:
        with open(a.output, "w") as f:
            write_csv(rows, f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
