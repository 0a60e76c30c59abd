"""Bare CAN_RAW sockets, for where python-can's per-frame cost would be
what is measured or would eat the tick: the load test, and the plant's
lockstep link (under emulation python-can costs milliseconds a frame).

Sockets take CAN FD frames too (CAN_RAW_FD_FRAMES): a classical frame is
CAN_MTU (16) bytes on the socket, an FD frame CANFD_MTU (72); the size a
read returns is the frame's kind, as for zmpd (daemon/bus.c)."""
from __future__ import annotations

import socket
import struct
from typing import Iterable

CAN_FMT = "=IB3x8s"
FRAME = struct.calcsize(CAN_FMT)
CANFD_FMT = "=IBB2x64s"
FD_FRAME = struct.calcsize(CANFD_FMT)
CANFD_BRS = 0x01
CANFD_ESI = 0x02
# Lengths a CAN FD DLC can code.
FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)
SO_RXQ_OVFL = 40
SO_TIMESTAMPNS = 35
SCM_TIMESTAMPNS = SO_TIMESTAMPNS
SO_RCVBUFFORCE = 33
CAN_RAW_RECV_OWN_MSGS = 4
CAN_RAW_FD_FRAMES = 5


def open_raw(iface: str, ids: Iterable[int] = (), own: bool = False,
             rcvbuf: int = 0) -> socket.socket:
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    if ids:
        # 29-bit ids carry CAN_EFF_FLAG (as recv returns them)
        filt = b"".join(struct.pack("=II", i, (socket.CAN_EFF_MASK if i & socket.CAN_EFF_FLAG
                                               else socket.CAN_SFF_MASK)
                                    | socket.CAN_EFF_FLAG | socket.CAN_RTR_FLAG) for i in ids)
        s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, filt)
    else:
        s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, b"")
    if own:
        s.setsockopt(socket.SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, 1)
    s.setsockopt(socket.SOL_CAN_RAW, CAN_RAW_FD_FRAMES, 1)
    if rcvbuf:
        try:
            s.setsockopt(socket.SOL_SOCKET, SO_RCVBUFFORCE, rcvbuf)
        except PermissionError:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.setsockopt(socket.SOL_SOCKET, SO_RXQ_OVFL, 1)
    s.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
    s.bind((iface,))
    return s


def pack(fid: int, data: bytes, fd: bool | None = None, brs: bool = False) -> bytes:
    """The kernel's struct can_frame, or struct canfd_frame when fd (by
    default: when the payload does not fit a classical frame); a 29-bit id
    has CAN_EFF_FLAG set."""
    data = bytes(data)
    if fd is None:
        fd = len(data) > 8
    if not fd:
        if len(data) > 8:
            raise ValueError(f"{len(data)} bytes do not fit a classical CAN frame")
        return struct.pack(CAN_FMT, fid, len(data), data.ljust(8, b"\0"))
    if len(data) not in FD_LENGTHS:
        raise ValueError(f"{len(data)} bytes is no CAN FD length {FD_LENGTHS}")
    return struct.pack(CANFD_FMT, fid, len(data), CANFD_BRS if brs else 0,
                       data.ljust(64, b"\0"))


def unpack(msg: bytes) -> tuple[int, bytes, bool]:
    """(raw can_id, data, is FD) of a frame as read from the socket."""
    if len(msg) == FD_FRAME:
        fid, n, _, data = struct.unpack(CANFD_FMT, msg)
        return fid, data[:min(n, 64)], True
    fid, dlc, data = struct.unpack(CAN_FMT, msg[:FRAME])
    return fid, data[:min(dlc, 8)], False


def recv(s: socket.socket, flags: int = 0) -> tuple[int, bytes, int, int] | None:
    """(id, data, kernel timestamp ns, kernel drops so far) or None (EAGAIN);
    data is up to 8 bytes of a classical frame or up to 64 of an FD one.
    A 29-bit id keeps CAN_EFF_FLAG."""
    try:
        msg, anc, _, _ = s.recvmsg(FD_FRAME, 64, flags)
    except BlockingIOError:
        return None
    fid, data, _ = unpack(msg)
    ts, drops = 0, 0
    for lvl, typ, val in anc:
        if lvl == socket.SOL_SOCKET and typ == SCM_TIMESTAMPNS:
            sec, nsec = struct.unpack("=qq", val[:16])
            ts = sec * 1_000_000_000 + nsec
        elif lvl == socket.SOL_SOCKET and typ == SO_RXQ_OVFL:
            drops = struct.unpack("=I", val[:4])[0]
    if fid & socket.CAN_EFF_FLAG:
        return fid & (socket.CAN_EFF_MASK | socket.CAN_EFF_FLAG), data, ts, drops
    return fid & socket.CAN_SFF_MASK, data, ts, drops
