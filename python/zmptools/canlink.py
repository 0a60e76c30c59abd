"""The vehicle's side of the bus for the closed-loop plant and the lockstep
replay: a CAN_RAW socket, frames encoded and checked through dbc.Codec.
Receives only zmpd's outputs (kernel filters).  With authenticated frames
(secoc.py) it signs the inputs it sends and accepts only zmpd frames that
verify; what it refuses is counted per message and reason."""
from __future__ import annotations

import errno
import select
import socket
import time
from typing import Any, Iterable

from . import rawcan
from .dbc import Codec, counter_of, crc_ok
from .layout import ZmpLayout

OUTPUTS = ("ZMP_STATUS", "ZMP_CORRECTION", "ZMP_DIAG", "ZMP_BRAKE_REQUEST")


class Received:
    __slots__ = ("name", "sig", "t", "data")

    def __init__(self, name: str, sig: dict[str, Any], t: float, data: bytes):
        self.name, self.sig, self.t, self.data = name, sig, t, data


class Link:
    """zmpd's side of the bus as the vehicle sees it: frames out by name or
    raw, zmpd's frames in (kernel-filtered, Crc-checked, decoded), each with
    its kernel receive timestamp (CLOCK_REALTIME, seconds)."""

    def __init__(self, iface: str, codec: Codec | None = None, names: Iterable[str] = OUTPUTS,
                 layout: Any = None, signer: Any = None, verifier: Any = None):
        self.codec = codec or (layout.zmp if layout is not None and hasattr(layout, "zmp")
                               else Codec())
        self.layout = layout or ZmpLayout(self.codec)
        self.iface = iface
        self.ids = {fid: n for fid, n in self.layout.outputs.items() if n in names}
        self.bad_crc = 0
        self.signer = signer          # secoc.Signer: inputs go out secured
        self.verifier = verifier      # secoc.Verifier: zmpd's frames must verify
        self.auth_rejected: dict[str, dict[str, int]] = {}
        self.open()

    def open(self) -> None:
        self.sock = rawcan.open_raw(self.iface, tuple(self.ids))

    def close(self) -> None:
        self.sock.close()

    def reopen(self) -> None:
        self.close()
        self.open()

    def send(self, name: str, signals: dict[str, Any], counter: int | None = None) -> int:
        """Encode and send; returns the Counter used."""
        fid, data = self.codec.encode(name, signals, counter)
        self.send_raw(fid, data)
        return counter_of(data)

    def send_raw(self, fid: int, data: bytes) -> None:
        """Send a frame; with a signer, an 8-byte payload goes out as its
        secured CAN FD frame (signed now, with the next freshness)."""
        if self.signer is not None and fid in self.signer.ids and len(data) == 8:
            data = self.signer.sign(fid, data)
        self.send_wire(fid, data)

    def send_wire(self, fid: int, data: bytes) -> None:
        """Send exactly these bytes (an attacker's frame, a capture)."""
        while True:
            try:
                self.sock.send(rawcan.pack(fid, data))
                return
            except OSError as e:
                if e.errno != errno.ENOBUFS:
                    raise
                select.select([], [self.sock], [], 0.01)

    def recv(self, timeout: float) -> Received | None:
        """Next frame of zmpd with a good Crc, or None after timeout."""
        deadline = time.monotonic() + timeout
        while True:
            r = rawcan.recv(self.sock, socket.MSG_DONTWAIT)
            if r is None:
                left = deadline - time.monotonic()
                if left <= 0 or not select.select([self.sock], [], [], left)[0]:
                    return None
                continue
            fid, data, ts, _ = r
            name = self.ids.get(fid)
            if name is None:
                continue
            if self.verifier is not None:
                v, payload = self.verifier.check(fid, data)
                if payload is None:
                    per = self.auth_rejected.setdefault(name, {})
                    per[v] = per.get(v, 0) + 1
                    continue
                data = payload
            if len(data) != 8:
                continue
            if not crc_ok(fid, data):
                self.bad_crc += 1
                continue
            sig = self.layout.decode_output(fid, data)
            return Received(name, sig, ts * 1e-9, data)

    def drain(self) -> list[Received]:
        out: list[Received] = []
        while True:
            r = self.recv(0.0)
            if r is None:
                return out
            out.append(r)

    def sync_imu_counter(self, listen_s: float = 0.05) -> None:
        """Start our IMU counter past the one zmpd's timer statuses echo: while
        it has no IMU it reports DEGRADED at the IMU rate with the last
        counter it saw (0 after start-up), so no old status can pass for the
        answer to our first IMU frame.  Frames still to be encoded by this
        link's codec use it."""
        seen = self.drain()
        deadline = time.monotonic() + listen_s
        while time.monotonic() < deadline:
            r = self.recv(max(0.0, deadline - time.monotonic()))
            if r is not None:
                seen.append(r)
        echoes = [r.sig["ImuCounterEcho"] for r in seen if r.name == "ZMP_STATUS"]
        if echoes:
            self.layout.set_next_sample_counter(echoes[-1] + 1)
