"""Bare CAN_RAW sockets, for where python-can's per-frame cost would be
what is measured or would eat the tick: the load test, and the plant's
lockstep link (under emulation python-can costs milliseconds a frame)."""
from __future__ import annotations

import socket
import struct

CAN_FMT = "=IB3x8s"
FRAME = struct.calcsize(CAN_FMT)
SO_RXQ_OVFL = 40
SO_TIMESTAMPNS = 35
SCM_TIMESTAMPNS = SO_TIMESTAMPNS
SO_RCVBUFFORCE = 33
CAN_RAW_RECV_OWN_MSGS = 4


def open_raw(iface: str, ids=(), own: bool = False, rcvbuf: int = 0) -> socket.socket:
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    if ids:
        filt = b"".join(struct.pack("=II", i, socket.CAN_SFF_MASK | socket.CAN_EFF_FLAG
                                    | socket.CAN_RTR_FLAG) for i in ids)
        s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, filt)
    else:
        s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, b"")
    if own:
        s.setsockopt(socket.SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, 1)
    if rcvbuf:
        try:
            s.setsockopt(socket.SOL_SOCKET, SO_RCVBUFFORCE, rcvbuf)
        except PermissionError:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.setsockopt(socket.SOL_SOCKET, SO_RXQ_OVFL, 1)
    s.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
    s.bind((iface,))
    return s


def pack(fid: int, data: bytes) -> bytes:
    return struct.pack(CAN_FMT, fid, len(data), bytes(data).ljust(8, b"\0"))


def recv(s: socket.socket, flags: int = 0):
    """(id, data, kernel timestamp ns, kernel drops so far) or None (EAGAIN)."""
    try:
        msg, anc, _, _ = s.recvmsg(FRAME, 64, flags)
    except BlockingIOError:
        return None
    fid, dlc, data = struct.unpack(CAN_FMT, msg)
    ts, drops = 0, 0
    for lvl, typ, val in anc:
        if lvl == socket.SOL_SOCKET and typ == SCM_TIMESTAMPNS:
            sec, nsec = struct.unpack("=qq", val[:16])
            ts = sec * 1_000_000_000 + nsec
        elif lvl == socket.SOL_SOCKET and typ == SO_RXQ_OVFL:
            drops = struct.unpack("=I", val[:4])[0]
    return fid & socket.CAN_SFF_MASK, data[:dlc], ts, drops
