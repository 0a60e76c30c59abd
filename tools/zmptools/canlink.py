"""The vehicle's side of the bus: python-can on SocketCAN, frames encoded and
checked through dbc.Codec.  Receives only zmpd's outputs (kernel filters)."""
from __future__ import annotations

import time

import can

from .dbc import Codec, counter_of, crc_ok

OUTPUTS = ("ZMP_STATUS", "ZMP_CORRECTION", "ZMP_DIAG")


class Received:
    __slots__ = ("name", "sig", "t", "data")

    def __init__(self, name, sig, t, data):
        self.name, self.sig, self.t, self.data = name, sig, t, data


class Link:
    def __init__(self, iface: str, codec: Codec | None = None, names=OUTPUTS):
        self.codec = codec or Codec()
        self.iface = iface
        self.ids = {self.codec.frame_id(n): n for n in names}
        self.bad_crc = 0
        self.open()

    def open(self) -> None:
        self.bus = can.Bus(interface="socketcan", channel=self.iface,
                           can_filters=[{"can_id": i, "can_mask": 0x7FF,
                                         "extended": False} for i in self.ids])

    def close(self) -> None:
        self.bus.shutdown()

    def reopen(self) -> None:
        self.close()
        self.open()

    def send(self, name: str, signals: dict, counter: int | None = None) -> int:
        """Encode and send; returns the Counter used."""
        fid, data = self.codec.encode(name, signals, counter)
        self.send_raw(fid, data)
        return counter_of(data)

    def send_raw(self, fid: int, data: bytes) -> None:
        self.bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False))

    def recv(self, timeout: float) -> Received | None:
        """Next frame of zmpd with a good Crc, or None after timeout."""
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            m = self.bus.recv(timeout=max(0.0, left))
            if m is None:
                return None
            name = self.ids.get(m.arbitration_id)
            data = bytes(m.data)
            if name is None or m.is_error_frame:
                continue
            if not crc_ok(m.arbitration_id, data):
                self.bad_crc += 1
                continue
            _, sig = self.codec.decode(m.arbitration_id, data)
            return Received(name, sig, m.timestamp, data)

    def drain(self) -> list[Received]:
        out = []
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
            self.codec._next["IMU"] = (echoes[-1] + 1) & 0x0F
