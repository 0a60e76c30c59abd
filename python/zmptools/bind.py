"""zmp-bind: write the binding file that tells zmpd which frames of a
vehicle's own DBC carry its inputs (docs/binding.md).

The DBC is read with cantools; units are converted to SI from the DBC's
unit strings, cycle times give each input's staleness, a counter signal
of a bound message is checked by zmpd, and the output ids are refused
where the vehicle's bus already uses them.
"""
from __future__ import annotations

import argparse
import math
import re
import sys
from dataclasses import dataclass, field
from typing import Any, Iterable, NoReturn, Sequence

EPILOG = """\
Arguments can come from a file: zmp-bind @vehicle.args -o vehicle.bind.ini
(one option and its value a line, # comments; bindings/*.args).

examples:
  # the zmp.dbc layout itself (bindings/zmp.bind.ini, zmpd's default)
  zmp-bind --dbc dbc/zmp.dbc --input yaw_rate=IMU.YawRate --input lat_accel=IMU.LatAccel \\
      --input roll_rate=IMU.RollRate --input road_wheel_angle=STEERING.RoadWheelAngle \\
      --input speed=VEHICLE_SPEED.Speed --checksum zmp_crc8 --unused-bits zero -o zmp.bind.ini

  # a passenger car (no roll sensors), ZMP_STATUS moved off an id the car uses
  zmp-bind --dbc car.dbc --input yaw_rate=KINEMATICS.YAW_RATE \\
      --input lat_accel=KINEMATICS.ACCEL_Y --input steering_wheel_angle=STEER_ANGLE_SENSOR.STEER_ANGLE \\
      --steering-ratio 15.4 --input speed=SPEED.SPEED --invert yaw_rate \\
      --cycle-time KINEMATICS=10 --output-id status=0x7A0 -o car.bind.ini

  # a J1939 truck: PGNs, any source address unless --source-address
  zmp-bind --dbc dbc/j1939-vdc.dbc --input Vehicle.AngularVelocity.Yaw=VDC2.YawRate ... -o truck.bind.ini

Input names: road_wheel_angle or steering_wheel_angle (with --steering-ratio),
speed, yaw_rate, lat_accel, and optional roll_rate, roll_angle, bank; the COVESA
VSS names Vehicle.Chassis.SteeringWheel.Angle, Vehicle.Speed,
Vehicle.AngularVelocity.Yaw, Vehicle.Acceleration.Lateral and
Vehicle.AngularVelocity.Roll are accepted for the same inputs.
A multiplexed signal is MESSAGE.SIGNAL@VALUE, VALUE the multiplexer value it
is sent with.  Exit status 2 on any error, with a one-line message.
"""

INPUTS = ("road_wheel_angle", "steering_wheel_angle", "speed", "yaw_rate", "lat_accel",
          "roll_rate", "roll_angle", "bank")
VSS = {
    "Vehicle.Chassis.SteeringWheel.Angle": "steering_wheel_angle",
    "Vehicle.Speed": "speed",
    "Vehicle.AngularVelocity.Yaw": "yaw_rate",
    "Vehicle.Acceleration.Lateral": "lat_accel",
    "Vehicle.AngularVelocity.Roll": "roll_rate",
}
# What each input measures, for the unit check.
KIND = {"road_wheel_angle": "angle", "steering_wheel_angle": "angle", "roll_angle": "angle",
        "bank": "angle", "speed": "speed", "yaw_rate": "rate", "roll_rate": "rate",
        "lat_accel": "accel"}
DEG = math.pi / 180.0
G0 = 9.80665
UNITS = {
    "angle": {"rad": 1.0, "radian": 1.0, "radians": 1.0, "deg": DEG, "degree": DEG,
              "degrees": DEG, "°": DEG, "mrad": 1e-3},
    "rate": {"rad/s": 1.0, "rad/sec": 1.0, "radians/s": 1.0, "deg/s": DEG, "deg/sec": DEG,
             "degree/s": DEG, "degrees/s": DEG, "degrees/sec": DEG, "degree/sec": DEG,
             "°/s": DEG, "°/sec": DEG, "dps": DEG, "mrad/s": 1e-3},
    "speed": {"m/s": 1.0, "mps": 1.0, "km/h": 1 / 3.6, "kph": 1 / 3.6, "kmh": 1 / 3.6,
              "km/hr": 1 / 3.6, "kmph": 1 / 3.6, "mph": 0.44704, "ft/s": 0.3048, "kn": 1852 / 3600},
    "accel": {"m/s^2": 1.0, "m/s2": 1.0, "m/s²": 1.0, "m/s/s": 1.0, "m/sec^2": 1.0,
              "mps2": 1.0, "g": G0, "mg": G0 * 1e-3, "ft/s^2": 0.3048, "ft/s2": 0.3048},
}
OUTPUTS = {"status": ("ZMP_STATUS", 0x180), "correction": ("ZMP_CORRECTION", 0x0C0),
           "diag": ("ZMP_DIAG", 0x6F0), "brake": ("ZMP_BRAKE_REQUEST", 0x0C1)}
COUNTER_NAMES = re.compile(r"^(counter|rolling_?counter|alive_?counter|msg_?counter|"
                           r"message_?counter|.*_counter|ctr|cnt)$", re.I)
CHECKSUM_NAMES = re.compile(r"^(checksum|crc|crc8|.*_checksum|.*_crc|chksum|cs)$", re.I)
CHECKSUM_KINDS = ("zmp_crc8", "toyota")
MAX_EXACT_BITS = 53     # raw values beyond this do not survive a double exactly


class BindError(Exception):
    """A one-line reason; main() prints it and exits 2."""


def canonical_input(name: str) -> str:
    n = VSS.get(name, name)
    if n not in INPUTS:
        raise BindError(f"unknown input '{name}' (one of {', '.join(INPUTS)}, or a VSS name: "
                        f"{', '.join(VSS)})")
    return n


def si_scale(signal: Any, kind: str, what: str) -> float:
    unit = (signal.unit or "").strip()
    table = UNITS[kind]
    for key in (unit, unit.lower()):
        if key in table:
            return table[key]
    other = [k for k, t in UNITS.items() if unit in t or unit.lower() in t]
    if other:
        raise BindError(f"{what}: unit '{unit}' is a {other[0]}, {kind} expected: wrong signal? "
                        f"(or force it with --scale)")
    shown = f"'{unit}'" if unit else "none"
    raise BindError(f"{what}: unknown unit {shown}; give its factor to SI with --scale "
                    f"NAME=K (SI = DBC value x K)")


def parse_kv(items: Iterable[str] | None, what: str) -> dict[str, str]:
    out = {}
    for it in items or ():
        if "=" not in it:
            raise BindError(f"{what} '{it}': expected NAME=VALUE")
        k, v = it.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def parse_id(text: str, what: str) -> tuple[int, bool]:
    try:
        v = int(text, 0)
    except ValueError:
        raise BindError(f"{what}: '{text}' is not an id (0x7A0, or 8 hex digits for 29 bits)")
    if not 0 <= v <= 0x1FFFFFFF:
        raise BindError(f"{what}: 0x{v:X} is outside 0..0x1FFFFFFF")
    digits = text[2:] if text.lower().startswith("0x") else ""
    return v, v > 0x7FF or len(digits) == 8


def fmt_id(v: int, ext: bool) -> str:
    return f"0x{v:08X}" if ext else f"0x{v:03X}"


@dataclass
class Bound:
    name: str
    message: Any       # cantools' Message
    signal: Any        # cantools' Signal
    mux_value: int | None
    scale: float
    invert: bool


@dataclass
class Binding:
    dbc_path: str
    db: Any            # cantools' Database
    inputs: list[Bound] = field(default_factory=list)
    messages: list[Any] = field(default_factory=list)   # in first-use order


def load_dbc(path: str) -> Any:
    import cantools
    try:
        return cantools.database.load_file(path, strict=True)
    except FileNotFoundError:
        raise BindError(f"{path}: no such file")
    except (OSError, UnicodeDecodeError) as e:
        raise BindError(f"{path}: {e}")
    except Exception as e:   # cantools' parse and strict-layout errors
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        if "overlap" in msg.lower():
            raise BindError(f"{path}: overlapping signals: {msg}")
        raise BindError(f"{path}: not a DBC cantools can read: {msg}")


def find_signal(db: Any, ref: str, what: str) -> tuple[Any, Any, int | None]:
    spec, mux = ref, None
    if "@" in ref:
        spec, mv = ref.rsplit("@", 1)
        try:
            mux = int(mv, 0)
        except ValueError:
            raise BindError(f"{what}: '{mv}' is not a multiplexer value")
    if "." not in spec:
        raise BindError(f"{what}: '{ref}' is not MESSAGE.SIGNAL")
    mname, sname = spec.split(".", 1)
    try:
        msg = db.get_message_by_name(mname)
    except KeyError:
        raise BindError(f"{what}: no message '{mname}' in the DBC")
    sig = next((s for s in msg.signals if s.name == sname), None)
    if sig is None:
        raise BindError(f"{what}: no signal '{sname}' in message {mname} "
                        f"(it has {', '.join(s.name for s in msg.signals)})")
    if sig.is_multiplexer and sig.multiplexer_ids:
        raise BindError(f"{what}: {mname}.{sname} is a multiplexer inside another "
                        f"multiplexer (nested multiplexing is not supported)")
    if sig.multiplexer_ids:
        ids = list(sig.multiplexer_ids)
        if mux is None:
            raise BindError(f"{what}: {mname}.{sname} is multiplexed (sent with multiplexer "
                            f"value {', '.join(map(str, ids))}); bind it as "
                            f"{mname}.{sname}@{ids[0]}")
        if mux not in ids:
            raise BindError(f"{what}: {mname}.{sname} is not sent with multiplexer value {mux}")
        muxers = [s for s in msg.signals if s.is_multiplexer]
        if len(muxers) != 1 or muxers[0].multiplexer_ids:
            raise BindError(f"{what}: {mname} needs exactly one top-level multiplexer signal")
    elif mux is not None:
        raise BindError(f"{what}: {mname}.{sname} is not multiplexed; drop '@{mux}'")
    if sig.length > MAX_EXACT_BITS:
        raise BindError(f"{what}: {mname}.{sname} is {sig.length} bits: raw values above "
                        f"{MAX_EXACT_BITS} bits are not exact in zmpd's arithmetic")
    if not sig.is_float and sig.scale == 0:
        raise BindError(f"{what}: {mname}.{sname} has a factor of 0")
    if sig.is_float:
        raise BindError(f"{what}: {mname}.{sname} is an IEEE float signal (not supported)")
    return msg, sig, mux


def overlap_check(msg: Any, path: str) -> None:
    """cantools' strict load refuses most overlaps; this also covers signals
    that share bits only under the same multiplexer value."""
    def bits(s: Any) -> int:
        one = {s.name: (-1 if s.is_signed else (1 << s.length) - 1)}
        rest = {o.name: 0 for o in msg.signals if o.name != s.name}
        try:
            raw = msg.encode({**rest, **one}, scaling=False, strict=False, padding=False)
        except Exception:
            return 0
        return int.from_bytes(bytes(raw), "little")
    sigs = list(msg.signals)
    if any(s.multiplexer_ids for s in sigs):
        return   # cantools checked each multiplexed layout when it loaded
    for i, a in enumerate(sigs):
        for b in sigs[i + 1:]:
            if bits(a) & bits(b):
                raise BindError(f"{path}: signals {msg.name}.{a.name} and {msg.name}.{b.name} "
                                "overlap")


def used_bits(msg: Any) -> str:
    """Bits some signal of the message uses (all multiplexed layouts)."""
    mask = bytearray(msg.length)
    for s in msg.signals:
        one = {o.name: 0 for o in msg.signals}
        one[s.name] = -1 if s.is_signed else (1 << s.length) - 1
        for m in msg.signals:
            if m.is_multiplexer and s.multiplexer_ids:
                one[m.name] = s.multiplexer_ids[0]
        try:
            raw = msg.encode(one, scaling=False, strict=False, padding=False)
        except Exception:
            continue
        for i, b in enumerate(bytes(raw)[:msg.length]):
            mask[i] |= b
    return bytes(mask).ljust(8, b"\0").hex().upper()


def field_lines(prefix: str, sig: Any) -> list[str]:
    order = "intel" if sig.byte_order == "little_endian" else "motorola"
    return [f"{prefix}start_bit = {sig.start}", f"{prefix}length = {sig.length}",
            f"{prefix}byte_order = {order}", f"{prefix}signed = {int(sig.is_signed)}"]


def num(x: float) -> str:
    return repr(float(x)) if not float(x).is_integer() else str(int(x)) if abs(x) < 1e15 else repr(float(x))


def build(a: argparse.Namespace) -> str:
    db = load_dbc(a.dbc)
    scales = parse_kv(a.scale, "--scale")
    cycles = parse_kv(a.cycle_time, "--cycle-time")
    sas = parse_kv(a.source_address, "--source-address")
    outs = parse_kv(a.output_id, "--output-id")
    inverts = {canonical_input(n) for n in (a.invert or ())}
    scales = {canonical_input(k): v for k, v in scales.items()}
    if not a.input:
        raise BindError("no --input given")
    bound: list[Bound] = []
    seen: dict[str, str] = {}
    for item in a.input:
        if "=" not in item:
            raise BindError(f"--input '{item}': expected NAME=MESSAGE.SIGNAL")
        name, ref = item.split("=", 1)
        name = canonical_input(name.strip())
        what = f"--input {name}"
        q = "steering" if name in ("road_wheel_angle", "steering_wheel_angle") else name
        if q in seen:
            raise BindError(f"{what}: {q} is already bound by --input {seen[q]}")
        seen[q] = name
        msg, sig, mux = find_signal(db, ref.strip(), what)
        if name in scales:
            try:
                k = float(scales[name])
            except ValueError:
                raise BindError(f"--scale {name}: '{scales[name]}' is not a number")
            if not math.isfinite(k) or k == 0:
                raise BindError(f"--scale {name}: must be a non-zero number")
        else:
            k = si_scale(sig, KIND[name], f"{what} ({msg.name}.{sig.name})")
        bound.append(Bound(name, msg, sig, mux, k, name in inverts))
    for n in inverts:
        if n not in {b.name for b in bound}:
            raise BindError(f"--invert {n}: that input is not bound")
    for n in scales:
        if n not in {b.name for b in bound}:
            raise BindError(f"--scale {n}: that input is not bound")
    need = ["steering", "speed", "yaw_rate", "lat_accel"]
    missing = [n for n in need if n not in seen]
    if missing:
        raise BindError(f"missing --input for {', '.join(missing)} (steering is "
                        "road_wheel_angle or steering_wheel_angle)")
    wheel = "steering_wheel_angle" in seen.values()
    if wheel and a.steering_ratio is None:
        raise BindError("steering_wheel_angle needs --steering-ratio (road-wheel = SWA / ratio)")
    if not wheel and a.steering_ratio is not None:
        raise BindError("--steering-ratio is only for steering_wheel_angle")
    if a.steering_ratio is not None and not 1.0 <= a.steering_ratio <= 100.0:
        raise BindError(f"--steering-ratio {a.steering_ratio}: outside [1, 100]")

    messages = []
    for b in bound:
        if b.message not in messages:
            messages.append(b.message)
    for m in messages:
        overlap_check(m, a.dbc)
    for given in list(cycles) + list(sas):
        if given not in {m.name for m in messages}:
            raise BindError(f"--cycle-time/--source-address {given}: not a bound message")
    sample = a.sample_on or next(b.message.name for b in bound if b.name == "yaw_rate")
    if sample not in {m.name for m in messages}:
        raise BindError(f"--sample-on {sample}: not a message of a bound input "
                        f"({', '.join(m.name for m in messages)})")
    if a.checksum and a.checksum not in CHECKSUM_KINDS:
        raise BindError(f"--checksum {a.checksum}: not one of {', '.join(CHECKSUM_KINDS)}")

    # output ids: the vehicle's own messages must keep theirs
    out_ids = {}
    for n in outs:
        if n not in OUTPUTS:
            raise BindError(f"--output-id {n}: not one of {', '.join(OUTPUTS)}")
    for n, (mname, default) in OUTPUTS.items():
        fid, ext = parse_id(outs[n], f"--output-id {n}") if n in outs else (default, False)
        for m in db.messages:
            if m.name == mname:
                continue   # the DBC is zmp's own contract
            if m.frame_id == fid and bool(m.is_extended_frame) == ext:
                hint = "" if n in outs else f" (zmp's default); choose a free id with --output-id {n}=0x..."
                raise BindError(f"output {n} id {fmt_id(fid, ext)} collides with message "
                                f"{m.name} of {a.dbc}{hint}")
        out_ids[n] = (fid, ext)
    if len({v for v in out_ids.values()}) != len(out_ids):
        raise BindError("--output-id: two outputs share an id")

    return render(a, db, bound, messages, sample, cycles, sas, out_ids)


def counter_signal(msg: Any, a: argparse.Namespace) -> Any:
    if a.no_counter:
        return None
    c = [s for s in msg.signals if COUNTER_NAMES.match(s.name) and not s.multiplexer_ids]
    return c[0] if len(c) == 1 else None


def checksum_signal(msg: Any) -> Any:
    c = [s for s in msg.signals if CHECKSUM_NAMES.match(s.name) and not s.multiplexer_ids]
    return c[0] if len(c) == 1 else None


def render(a: argparse.Namespace, db: Any, bound: list[Bound], messages: list[Any], sample: str,
           cycles: dict[str, str], sas: dict[str, str],
           out_ids: dict[str, tuple[int, bool]]) -> str:
    from cantools import j1939
    L = [f"; zmpd binding, written by zmp-bind from {a.dbc}: which frames carry zmpd's",
         "; inputs.  Every key: docs/binding.md.  zmpd's signs are dbc/zmp.dbc's: positive",
         "; left (steering, lateral acceleration) and counter-clockwise seen from above",
         "; (yaw rate); SI units after scale.",
         "", "[binding]", f"name = {a.name or 'vehicle'}",
         f"dbc = {a.dbc_ref or a.dbc}", f"sample_on = {sample}"]
    if a.steering_ratio is not None:
        L.append(f"steering_ratio = {num(a.steering_ratio)}")
    L += ["", "[output]"]
    for n, (fid, ext) in out_ids.items():
        L.append(f"{n} = {fmt_id(fid, ext)}")
    for m in messages:
        L += ["", f"[message {m.name}]"]
        if (m.protocol == "j1939") or a.j1939:
            fi = j1939.frame_id_unpack(m.frame_id)
            pgn = j1939.pgn_from_frame_id(m.frame_id)
            L.append(f"pgn = {pgn}                 ; J1939 PGN 0x{pgn:05X} (DBC id "
                     f"0x{m.frame_id:08X}, priority {fi.priority} ignored)")
            if m.name in sas:
                try:
                    sa = int(sas[m.name], 0)
                except ValueError:
                    raise BindError(f"--source-address {m.name}: '{sas[m.name]}' is not a number")
                if not 0 <= sa <= 253:
                    raise BindError(f"--source-address {m.name}: {sa} outside 0..253")
                L.append(f"source_address = 0x{sa:02X}")
        else:
            if m.name in sas:
                raise BindError(f"--source-address {m.name}: not a J1939 message")
            L.append(f"id = {fmt_id(m.frame_id, bool(m.is_extended_frame))}")
        L.append(f"length = {m.length}")
        if m.name in cycles:
            try:
                ct = int(cycles[m.name], 0)
            except ValueError:
                raise BindError(f"--cycle-time {m.name}: '{cycles[m.name]}' is not a number of ms")
        elif m.cycle_time:
            ct = int(m.cycle_time)
        else:
            raise BindError(f"message {m.name} has no GenMsgCycleTime in {a.dbc}; give "
                            f"--cycle-time {m.name}=MS (staleness is judged from it)")
        if not 1 <= ct <= 60000:
            raise BindError(f"cycle time of {m.name}: {ct} ms outside 1..60000")
        L.append(f"cycle_ms = {ct}")
        c = counter_signal(m, a)
        if c is not None:
            if c.is_signed or c.length > 16:
                raise BindError(f"{m.name}.{c.name}: a counter must be unsigned, <= 16 bits")
            L.append(f"; counter: {m.name}.{c.name}")
            L += field_lines("counter_", c)[:3]
            mod = (int(c.maximum) + 1) if c.maximum is not None and c.scale == 1 and c.offset == 0 \
                else 1 << c.length
            L.append(f"counter_modulus = {min(mod, 1 << c.length)}")
        k = checksum_signal(m)
        if k is not None and a.checksum:
            L.append(f"; checksum: {m.name}.{k.name}")
            L += field_lines("checksum_", k)
            L.append(f"checksum_kind = {a.checksum}")
        elif k is not None:
            print(f"zmp-bind: note: {m.name}.{k.name} looks like a checksum; zmpd checks it only "
                  f"with --checksum KIND ({', '.join(CHECKSUM_KINDS)})", file=sys.stderr)
        mux = [s for s in m.signals if s.is_multiplexer]
        if mux and any(b.mux_value is not None for b in bound if b.message is m):
            L.append(f"; multiplexer: {m.name}.{mux[0].name}")
            L += field_lines("mux_", mux[0])[:3]
        L.append(f"used_bits = {used_bits(m)}")
        L.append(f"unused_bits = {a.unused_bits}")
    for b in bound:
        s = b.signal
        L += ["", f"[input {b.name}]", f"message = {b.message.name}", f"signal = {s.name}"]
        L += field_lines("", s)
        L.append(f"factor = {num(s.scale)}")
        L.append(f"offset = {num(s.offset)}")
        if s.minimum is not None:
            L.append(f"minimum = {num(s.minimum)}")
        if s.maximum is not None:
            L.append(f"maximum = {num(s.maximum)}")
        L.append(f"unit = {s.unit or '-'}")
        L.append(f"scale = {num(b.scale)}")
        L.append(f"invert = {int(b.invert)}" + ("                ; --invert: the DBC's sign is "
                                                "opposite to zmpd's" if b.invert else ""))
        if b.mux_value is not None:
            L.append(f"mux_value = {b.mux_value}")
    return "\n".join(L) + "\n"


class _Parser(argparse.ArgumentParser):
    """@FILE reads arguments from a file: one option a line, # comments."""

    def convert_arg_line_to_args(self, line: str) -> list[str]:
        line = line.strip()
        return [] if not line or line.startswith("#") else line.split(None, 1)

    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        print(f"zmp-bind: {message}", file=sys.stderr)
        sys.exit(2)


def make_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="zmp-bind", description=__doc__.split("\n\n")[0], epilog=EPILOG,
                 formatter_class=argparse.RawDescriptionHelpFormatter, fromfile_prefix_chars="@")
    ap.add_argument("--dbc", required=True, metavar="VEHICLE.dbc", help="the vehicle's DBC")
    ap.add_argument("--input", action="append", metavar="NAME=MESSAGE.SIGNAL",
                    help="bind an input to a DBC signal (repeatable)")
    ap.add_argument("--steering-ratio", type=float, metavar="R",
                    help="with steering_wheel_angle: road-wheel angle = SWA / R")
    ap.add_argument("--sample-on", metavar="MESSAGE",
                    help="the message whose arrival runs one observer step and one ZMP_STATUS "
                         "(default: the one carrying yaw_rate)")
    ap.add_argument("--invert", action="append", metavar="NAME",
                    help="negate an input whose DBC sign is opposite to zmpd's (SAE vs ISO)")
    ap.add_argument("--scale", action="append", metavar="NAME=K",
                    help="SI = DBC value x K, for a unit zmp-bind does not know")
    ap.add_argument("--output-id", action="append", metavar="NAME=0xID",
                    help="status, correction, diag or brake at this id (8 hex digits: 29-bit); "
                         "refused if the DBC already uses it")
    ap.add_argument("--cycle-time", action="append", metavar="MESSAGE=MS",
                    help="cycle time of a message the DBC gives none for")
    ap.add_argument("--source-address", action="append", metavar="MESSAGE=SA",
                    help="J1939: accept this message only from this source address")
    ap.add_argument("--j1939", action="store_true",
                    help="match every bound 29-bit message by PGN even if the DBC does not say J1939")
    ap.add_argument("--checksum", metavar="KIND",
                    help="check the bound messages' checksum signal: zmp_crc8 (dbc/zmp.dbc) or "
                         "toyota (opendbc's toyota_checksum)")
    ap.add_argument("--no-counter", action="store_true",
                    help="do not check counter signals (found by name: COUNTER, Counter, ...)")
    ap.add_argument("--unused-bits", choices=("ignore", "zero"), default="ignore",
                    help="zero: drop frames with a bit set outside every DBC signal (default ignore)")
    ap.add_argument("--name", help="a name for the binding (default vehicle)")
    ap.add_argument("--dbc-ref", metavar="PATH",
                    help="the DBC path written into the file (default: --dbc as given)")
    ap.add_argument("-o", "--output", required=True, metavar="FILE", help="binding file (- for stdout)")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    ap = make_parser()
    a = ap.parse_args(argv)
    try:
        text = build(a)
    except BindError as e:
        print(f"zmp-bind: {e}", file=sys.stderr)
        return 2
    if a.output == "-":
        sys.stdout.write(text)
        return 0
    try:
        with open(a.output, "w") as f:
            f.write(text)
    except OSError as e:
        print(f"zmp-bind: {a.output}: {e.strerror}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
