"""The bus contract of dbc/zmp.dbc: encoding and decoding with cantools, and
the end-to-end protection every frame carries.

Crc and Counter follow the database comment exactly: CRC-8 SAE J1850
(poly 0x1D, init 0xFF, xorout 0xFF, not reflected) over the 11-bit id as low
byte then high byte, then payload bytes 1..7; the result is byte 0.  The
Counter is the low nibble of byte 1, +1 modulo 16 per frame of a message.
This is the only implementation in the tools; everything that builds or
checks a frame goes through Codec.
"""
from __future__ import annotations

import os
from typing import Any, cast

import cantools
from cantools.database.can import Database, Message

from . import paths

CRC_POLY = 0x1D


def _crc_table() -> list[int]:
    t = []
    for b in range(256):
        c = b
        for _ in range(8):
            c = ((c << 1) ^ CRC_POLY) & 0xFF if c & 0x80 else (c << 1) & 0xFF
        t.append(c)
    return t


_TABLE = _crc_table()


def crc8_bytes(data: bytes) -> int:
    """CRC-8 SAE J1850 of bytes; crc8_bytes(b"123456789") == 0x4B."""
    c = 0xFF
    for b in data:
        c = _TABLE[c ^ b]
    return c ^ 0xFF


def frame_crc(frame_id: int, data: bytes | bytearray) -> int:
    """The Crc byte of a frame: over id low, id high, then data[1..7]."""
    return crc8_bytes(bytes((frame_id & 0xFF, (frame_id >> 8) & 0xFF)) + bytes(data[1:8]))


def protect(frame_id: int, data: bytes, counter: int) -> bytes:
    """Set the Counter nibble and then the Crc of an 8-byte payload."""
    d = bytearray(data)
    d[1] = (d[1] & 0xF0) | (counter & 0x0F)
    d[0] = frame_crc(frame_id, d)
    return bytes(d)


def crc_ok(frame_id: int, data: bytes) -> bool:
    return len(data) == 8 and data[0] == frame_crc(frame_id, data)


def counter_of(data: bytes) -> int:
    return data[1] & 0x0F


def dbc_path() -> str:
    """$ZMP_DBC, else dbc/zmp.dbc of the source tree, the package or the system."""
    env = os.environ.get("ZMP_DBC")
    if env:
        return env
    return paths.find_data("dbc", "zmp.dbc", "reinstall zmptools, apt install zmp-tools, or set ZMP_DBC")


class Codec:
    """Encode and decode zmp frames by message name, with Counter and Crc
    maintained per message."""

    def __init__(self, path: str | None = None):
        # load_file may also return a diagnostics database (a .cdd): ours is a DBC
        self.db = cast(Database, cantools.database.load_file(path or dbc_path()))
        self._next: dict[str, int] = {}

    def message(self, name: str) -> Message:
        return self.db.get_message_by_name(name)

    def frame_id(self, name: str) -> int:
        return int(self.message(name).frame_id)

    def cycle_s(self, name: str) -> float:
        """GenMsgCycleTime of a message in seconds."""
        ct = self.message(name).cycle_time
        if not ct:
            raise ValueError(f"{name} has no GenMsgCycleTime")
        return float(ct / 1000.0)

    def encode(self, name: str, signals: dict[str, Any], counter: int | None = None) -> tuple[int, bytes]:
        """(id, 8 bytes) with the next Counter of this message (or the one
        given, which the following frames then continue from) and its Crc.  Values are clamped to the signal's range, as a
        real sensor saturates."""
        msg = self.message(name)
        vals: dict[str, Any] = {"Crc": 0, "Counter": 0}
        for s in msg.signals:
            if s.name in ("Crc", "Counter"):
                continue
            v = signals.get(s.name, 0)
            if not isinstance(v, str):
                if s.minimum is not None:
                    v = max(s.minimum, v)
                if s.maximum is not None:
                    v = min(s.maximum, v)
            vals[s.name] = v
        data = msg.encode(vals, scaling=True, strict=False)
        data = bytes(data).ljust(8, b"\0")
        if counter is None:
            counter = self._next.get(name, 0)
        self._next[name] = (counter + 1) & 0x0F
        return msg.frame_id, protect(msg.frame_id, data, counter)

    def decode(self, frame_id: int, data: bytes, choices: bool = False) -> tuple[str, dict[str, Any]]:
        """(message name, signals) of a frame; KeyError for an unknown id."""
        msg = self.db.get_message_by_frame_id(frame_id)
        sig: dict[str, Any] = msg.decode(bytes(data), decode_choices=choices, scaling=True)  # type: ignore[assignment]  # one frame decodes to a dict
        return msg.name, sig
