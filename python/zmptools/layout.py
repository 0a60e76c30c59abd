"""Where the vehicle's sensor values go on the bus: zmp.dbc's own layout, or
a vehicle's, from a binding file (docs/binding.md) and the DBC it names.

A layout turns the quantities of one tick (SI, zmpd's signs) into encoded
frames, due by each message's cycle time, the sample message last; and it
knows zmpd's output ids.  Extended ids carry the Linux CAN_EFF_FLAG
(0x80000000), as rawcan sends and receives them.
"""
from __future__ import annotations

import configparser
from pathlib import Path
from typing import Any, Sequence, cast

from cantools.database.can import Database

from .dbc import Codec, counter_of, crc8_bytes

EFF = 0x80000000
OUTPUTS = {"status": "ZMP_STATUS", "correction": "ZMP_CORRECTION", "diag": "ZMP_DIAG",
           "brake": "ZMP_BRAKE_REQUEST"}
OPTIONAL_OUTPUTS = ("brake",)   # a binding without one cannot brake
# binding input names (and VSS aliases) -> the quantity names of a tick
QUANTITY = {"road_wheel_angle": "steer", "steering_wheel_angle": "steer", "speed": "speed",
            "yaw_rate": "yaw_rate", "lat_accel": "lat_accel", "roll_rate": "roll_rate",
            "roll_angle": "roll_angle", "bank": "bank",
            "Vehicle.Chassis.SteeringWheel.Angle": "steer", "Vehicle.Speed": "speed",
            "Vehicle.AngularVelocity.Yaw": "yaw_rate",
            "Vehicle.Acceleration.Lateral": "lat_accel",
            "Vehicle.AngularVelocity.Roll": "roll_rate"}


class LayoutError(Exception):
    pass


class ZmpLayout:
    """dbc/zmp.dbc: what the tools always sent (ROAD, VEHICLE_SPEED,
    STEERING, IMU; no IMU_ATTITUDE)."""
    ORDER = ("ROAD", "VEHICLE_SPEED", "STEERING", "IMU")

    def __init__(self, codec: Codec | None = None):
        self.codec = codec or Codec()
        self.sample_id = self.codec.frame_id("IMU")
        self.outputs = {self.codec.frame_id(n): n for n in OUTPUTS.values()}
        self.sensors = {"steer", "speed", "yaw_rate", "roll_rate", "lat_accel", "bank"}

    def sample_period(self) -> float:
        return self.codec.cycle_s("IMU")

    def frames(self, k: int, dt: float, q: dict[str, float]) -> list[tuple[int, bytes]]:
        vals = {"ROAD": {"BankAngle": q["bank"]}, "VEHICLE_SPEED": {"Speed": q["speed"]},
                "STEERING": {"RoadWheelAngle": q["steer"]},
                "IMU": {"YawRate": q["yaw_rate"], "RollRate": q["roll_rate"],
                        "LatAccel": q["lat_accel"]}}
        out = []
        for name in self.ORDER:
            if k % max(1, round(self.codec.cycle_s(name) / dt)) == 0:
                out.append(self.codec.encode(name, vals[name]))
        return out

    def sample_counter(self, data: bytes) -> int:
        return counter_of(data)

    def set_next_sample_counter(self, c: int) -> None:
        self.codec._next["IMU"] = c & 0x0F

    def decode_output(self, fid: int, data: bytes) -> dict[str, Any]:
        return self.codec.decode(fid, data)[1]

    def warm_up(self) -> None:
        saved = dict(self.codec._next)
        for m in self.codec.db.messages:
            fid, data = self.codec.encode(m.name, {}, counter=0)
            self.codec.decode(fid, data)
        self.codec._next = saved


def _read_ini(path: str) -> configparser.ConfigParser:
    cp = configparser.ConfigParser(inline_comment_prefixes=(";", "#"), interpolation=None,
                                   strict=True)
    cp.optionxform = str  # type: ignore[assignment,method-assign]  # keys keep their case
    try:
        with open(path) as f:
            cp.read_file(f)
    except (OSError, configparser.Error) as e:
        raise LayoutError(f"{path}: {e}")
    return cp


class BoundLayout:
    """A vehicle's layout: the binding file's messages, encoded with cantools
    from the DBC it names; counters and checksums as the binding says."""

    def __init__(self, path: str, dbc: str | None = None):
        import cantools
        cp = _read_ini(path)
        self.path = path
        b = cp["binding"] if cp.has_section("binding") else {}
        ref = dbc or b.get("dbc")
        if not ref:
            raise LayoutError(f"{path}: no dbc = in [binding]; give the DBC")
        self.dbc = self._resolve(ref, Path(path).parent)
        try:
            # a DBC gives the CAN Database (load_file may also give a diagnostics one)
            self.db = cast(Database, cantools.database.load_file(self.dbc, strict=False))
        except Exception as e:
            raise LayoutError(f"{self.dbc}: {e}")
        self.ratio = float(b.get("steering_ratio", "1"))
        self.zmp = Codec()
        self.msgs: dict[str, dict[str, Any]] = {}
        self.sensors: set[str] = set()
        for sec in cp.sections():
            if sec.startswith("message "):
                self._add_message(sec[8:].strip(), cp[sec])
        for sec in cp.sections():
            if sec.startswith("input "):
                self._add_input(sec[6:].strip(), cp[sec])
        sample = b.get("sample_on") or next(
            (n for n, m in self.msgs.items() if any(i["q"] == "yaw_rate" for i in m["inputs"])), None)
        if sample not in self.msgs:
            raise LayoutError(f"{path}: sample message {sample} not bound")
        self.sample = sample
        self.sample_id = self.msgs[sample]["fid"]
        self.samples_sent = 0
        self.outputs = {}
        o = cp["output"]
        for key, name in OUTPUTS.items():
            if key in OPTIONAL_OUTPUTS and key not in o:
                continue
            text = o[key]
            v = int(text, 0)
            ext = v > 0x7FF or (text.lower().startswith("0x") and len(text) == 10)
            self.outputs[v | (EFF if ext else 0)] = name

    @staticmethod
    def _resolve(ref: str, here: Path) -> str:
        from .lib import repo_root
        for base in (Path.cwd(), here, repo_root() or Path.cwd()):
            p = base / ref
            if p.exists():
                return str(p)
        raise LayoutError(f"the binding's DBC {ref} is not found (from {Path.cwd()}, {here})")

    def _add_message(self, name: str, s: configparser.SectionProxy) -> None:
        try:
            msg = self.db.get_message_by_name(name)
        except KeyError:
            raise LayoutError(f"{self.dbc}: no message {name} (the binding names it)")
        fid = msg.frame_id | (EFF if msg.is_extended_frame else 0)
        ctr = chk = mux = None
        for pre in ("counter_", "checksum_", "mux_"):
            if pre + "start_bit" in s:
                st, ln = int(s[pre + "start_bit"], 0), int(s[pre + "length"], 0)
                sig = next((g for g in msg.signals if g.start == st and g.length == ln), None)
                if sig is None:
                    raise LayoutError(f"{name}: no DBC signal at {pre}start_bit {st}")
                if pre == "counter_":
                    ctr = (sig, int(s.get("counter_modulus", str(1 << ln)), 0))
                elif pre == "checksum_":
                    chk = (st // 8, s["checksum_kind"])
                else:
                    mux = sig
        self.msgs[name] = {"msg": msg, "fid": fid, "cycle_s": int(s["cycle_ms"], 0) / 1000.0,
                           "counter": ctr, "checksum": chk, "mux": mux, "inputs": [], "next": 0}

    def _add_input(self, name: str, s: configparser.SectionProxy) -> None:
        q = QUANTITY.get(name)
        m = self.msgs.get(s["message"])
        if q is None or m is None:
            raise LayoutError(f"{self.path}: [input {name}] unknown or its message unbound")
        sig = next((g for g in m["msg"].signals if g.name == s.get("signal")), None)
        if sig is None:
            raise LayoutError(f"{self.dbc}: no signal {s.get('signal')} in {s['message']}")
        k = float(s.get("scale", "1")) * (-1.0 if s.get("invert", "0") == "1" else 1.0)
        if name in ("steering_wheel_angle", "Vehicle.Chassis.SteeringWheel.Angle"):
            k /= self.ratio
        mv = int(s["mux_value"], 0) if "mux_value" in s else None
        m["inputs"].append({"q": q, "sig": sig, "k": k, "mux": mv})
        self.sensors.add(q)

    def sample_period(self) -> float:
        return float(self.msgs[self.sample]["cycle_s"])

    @staticmethod
    def _raw(sig: Any, phys: float) -> int:
        """Physical DBC value to the raw integer, saturated to the signal's
        range like a sensor saturates, and to its bits."""
        if sig.minimum is not None:
            phys = max(phys, sig.minimum)
        if sig.maximum is not None:
            phys = min(phys, sig.maximum)
        raw = int(round((phys - sig.offset) / sig.scale))
        lo, hi = ((-(1 << (sig.length - 1)), (1 << (sig.length - 1)) - 1) if sig.is_signed
                  else (0, (1 << sig.length) - 1))
        return int(min(max(raw, lo), hi))

    def _encode(self, m: dict[str, Any], q: dict[str, float], mux_value: Any) -> tuple[int, bytes]:
        msg = m["msg"]
        raw = {}
        for g in msg.signals:
            if g.multiplexer_ids and (mux_value is None or mux_value not in g.multiplexer_ids):
                continue
            raw[g.name] = 0
        for i in m["inputs"]:
            if i["mux"] == mux_value or i["mux"] is None:
                raw[i["sig"].name] = self._raw(i["sig"], q[i["q"]] / i["k"])
        if m["mux"] is not None:
            raw[m["mux"].name] = mux_value
        if m["counter"] is not None:
            sig, mod = m["counter"]
            raw[sig.name] = m["next"]
            m["next"] = (m["next"] + 1) % mod
        data = bytearray(msg.encode(raw, scaling=False, strict=False, padding=False))
        data = data.ljust(msg.length, b"\0")
        if m["checksum"] is not None:
            at, kind = m["checksum"]
            fid = m["fid"] & ~EFF
            rest = bytes(b for j, b in enumerate(data) if j != at)
            if kind == "zmp_crc8":
                data[at] = crc8_bytes(bytes((fid & 0xFF, (fid >> 8) & 0xFF)) + rest)
            elif kind == "toyota":
                s = len(data) + sum(rest)
                a = fid
                while a:
                    s += a & 0xFF
                    a >>= 8
                data[at] = s & 0xFF
            else:
                raise LayoutError(f"checksum kind {kind} is not supported")
        return m["fid"], bytes(data)

    def frames(self, k: int, dt: float, q: dict[str, float]) -> list[tuple[int, bytes]]:
        out, last = [], None
        for name, m in self.msgs.items():
            if k % max(1, round(m["cycle_s"] / dt)) != 0:
                continue
            muxes = sorted({i["mux"] for i in m["inputs"]}, key=lambda v: -1 if v is None else v)
            frames = [self._encode(m, q, mv) for mv in muxes]
            if name == self.sample:
                last = frames
                self.samples_sent += 1
            else:
                out += frames
        return out + (last or [])

    def sample_counter(self, data: bytes) -> int:
        """What zmpd echoes for the sample frame just encoded: its counter,
        or without one its number modulo 16 (zmpd counts samples from 0)."""
        c = self.msgs[self.sample]["counter"]
        if c is None:
            return (self.samples_sent - 1) & 0x0F
        sig = c[0]
        return int(self.msgs[self.sample]["msg"].decode(data, decode_choices=False, scaling=False,
                                                        allow_truncated=True)[sig.name])

    def set_next_sample_counter(self, c: int) -> None:
        m = self.msgs[self.sample]
        if m["counter"] is not None:
            m["next"] = c % m["counter"][1]

    def decode_output(self, fid: int, data: bytes) -> dict[str, Any]:
        # one frame decodes to a dict of signals
        return cast("dict[str, Any]", self.zmp.message(self.outputs[fid]).decode(
            bytes(data), decode_choices=False))

    def warm_up(self) -> None:
        q = dict.fromkeys(QUANTITY.values(), 0.0)
        saved = {n: m["next"] for n, m in self.msgs.items()}
        for m in self.msgs.values():
            fid, data = self._encode(m, q, m["inputs"][0]["mux"])
            m["msg"].decode(data)
        for n, v in saved.items():
            self.msgs[n]["next"] = v
        for n in OUTPUTS.values():
            self.zmp.message(n).decode(bytes(8), decode_choices=False)


def open_layout(binding: str | None) -> ZmpLayout | BoundLayout:
    """The layout of a binding file, or zmp.dbc's without one."""
    return BoundLayout(binding) if binding else ZmpLayout()


def quantities(steer: float, speed: float, bank: float, imu: Sequence[float],
               phi: float = 0.0) -> dict[str, float]:
    """A tick's values by quantity name (imu: yaw rate, roll rate, a_y)."""
    return {"steer": steer, "speed": speed, "bank": bank, "yaw_rate": imu[0],
            "roll_rate": imu[1], "lat_accel": imu[2], "roll_angle": phi}
