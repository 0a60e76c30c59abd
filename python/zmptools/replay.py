"""zmp-replay: put a synthetic manoeuvre (or any recorded log) on the bus.

The manoeuvre is simulated open loop by libzmp (the model zmpd uses), its
sensor values are encoded with cantools from dbc/zmp.dbc, each message at
its GenMsgCycleTime, and either sent in real time with python-can or
written to a log file whose format follows the extension.
"""
from __future__ import annotations

import argparse
import sys
from typing import Any, Callable, Container, IO, Iterable, Iterator, Sequence

import can

from . import cli
from . import secoc
from .dbc import Codec
from .pacing import Pacer
from .scenario import Scenario, add_scenario_args

# (offset or timestamp in s, id, data) of each frame, in order
Frames = Iterable[tuple[float, int, bytes]]

EPILOG = """\
examples:
  zmp-replay -i vcan0                        the paper's case, real time
  zmp-replay -m fishhook -A 6 -o fish.log    candump -L log (zmpd --replay reads it)
  zmp-replay -m 1 --imu-noise 1 --seed 7 -o run.blf
  zmp-replay --log run.asc -i vcan0          play any recorded log onto the bus
  zmp-replay --script scenarios/banked-curve.toml -o curve.log
                                             a manoeuvre script, open loop (a driver
                                             segment plays its uncorrected run)
  zmp-replay -i vcan0 --lockstep             wait for zmpd's answer to every IMU frame
  zmp-replay --binding bindings/j1939-vdc.bind.ini -o truck.log   the truck's own frames
  zmp-replay -o signed.log --secoc-key keys    inputs as secured CAN FD frames (key 2)

Log formats by extension: .log (candump -L), .asc, .blf, .csv, .trc, .txt
(python-can's writers and readers).
"""


def open_bus(iface: str) -> can.BusABC:
    return can.Bus(interface="socketcan", channel=iface, receive_own_messages=False, fd=True)


EFF = 0x80000000   # a 29-bit id, as rawcan and layout.py carry it


def message(fid: int, data: bytes, channel: str, timestamp: float = 0.0) -> can.Message:
    """A python-can message of a frame: CAN FD when the payload does not fit
    a classical frame (a secured frame); 29-bit when the id has EFF."""
    return can.Message(timestamp=timestamp, arbitration_id=fid & ~EFF, data=data,
                       is_extended_id=bool(fid & EFF), is_fd=len(data) > 8, channel=channel)


def send_paced(bus: can.BusABC, frames: Frames, channel: str) -> Pacer:
    """Send (offset_s, id, data) frames at start + offset, absolute schedule."""
    msgs = [(off, message(fid, data, channel)) for off, fid, data in frames]
    pacer = Pacer()
    for off, msg in msgs:
        pacer.wait(off)
        bus.send(msg)
        pacer.sent(off)
    return pacer


class Lockstep:
    """What zmpd answered during a lockstep replay."""

    def __init__(self) -> None:
        # per IMU frame: (offset, status signals or None)
        self.ticks: list[tuple[float, dict[str, Any] | None]] = []
        self.corrections: list[tuple[int, dict[str, Any]]] = []  # (tick, signals)
        self.diags: list[dict[str, Any]] = []   # signals of every ZMP_DIAG
        # (tick, signals): statuses that answered no IMU we sent
        self.unmatched: list[tuple[int, dict[str, Any]]] = []

    def states(self) -> list[int]:
        return [int(st["State"]) if st else -1 for _, st in self.ticks]

    def first(self, states: Container[int]) -> float:
        return next((t for t, st in self.ticks if st and int(st["State"]) in states), -1.0)


def send_lockstep(link: Any, frames: Frames, timeout: float = 1.0,
                  between: Callable[[int, Any], None] | None = None) -> Lockstep:
    """Send (offset, id, data) frames in order; after each IMU frame wait for
    the ZMP_STATUS echoing its counter (received after it was sent), so no
    frame ever crosses a tick, whatever the machine's speed.  between(k,
    link) runs after the status of IMU frame k (fault injection)."""
    import time
    imu_id = link.layout.sample_id
    res, k = Lockstep(), 0
    link.sync_imu_counter()   # frames is lazy: encoded with the link's codec
    for off, fid, data in frames:
        t_wall = time.time()
        link.send_raw(fid, data)
        if fid != imu_id:
            continue
        ctr, status = link.layout.sample_counter(data), None
        deadline = time.monotonic() + timeout
        while status is None:
            r = link.recv(max(0.0, deadline - time.monotonic()))
            if r is None:
                break
            if r.name == "ZMP_CORRECTION":
                res.corrections.append((k, r.sig))
            elif r.name == "ZMP_DIAG":
                res.diags.append(r.sig)
            elif (r.sig["ImuCounterEcho"] == ctr and r.t >= t_wall - 1e-3):
                status = r.sig
            else:
                res.unmatched.append((k, r.sig))
        res.ticks.append((off, status))
        if between:
            between(k, link)
        k += 1
    return res


def write_candump(f: IO[str], frames: Frames, channel: str) -> int:
    """The can-utils `candump -L` format, exactly: (sec.usec) iface ID#DATA,
    ID##0DATA for a CAN FD frame (python-can's .log writer appends a
    direction flag candump does not)."""
    n = 0
    for ts, fid, data in frames:
        us = int(round(ts * 1e6))
        sep = "##0" if len(data) > 8 else "#"
        ident = f"{fid & ~EFF:08X}" if fid & EFF else f"{fid:03X}"
        f.write(f"({us // 1000000:010d}.{us % 1000000:06d}) {channel} "
                f"{ident}{sep}{bytes(data).hex().upper()}\n")
        n += 1
    return n


def write_log(path: str, frames: Frames, channel: str) -> int:
    if path == "-":
        return write_candump(sys.stdout, frames, channel)
    if path.endswith(".log"):
        with open(path, "w") as f:
            return write_candump(f, frames, channel)
    n = 0
    with can.Logger(path) as w:
        for ts, fid, data in frames:
            w.on_message_received(message(fid, data, channel, ts))
            n += 1
    return n


def log_frames(path: str) -> Iterator[tuple[float, int, bytes]]:
    """(offset from the first frame, id, data) of a recorded log's data frames."""
    t_first = None
    for m in cli.read_log(path):
        if m.is_error_frame or m.is_remote_frame:
            continue
        if t_first is None:
            t_first = m.timestamp
        yield (m.timestamp - t_first, m.arbitration_id | (EFF if m.is_extended_id else 0),
               bytes(m.data))


def signed(frames: Frames, signer: secoc.Signer) -> Iterator[tuple[float, int, bytes]]:
    """The frames with every classical input payload replaced by its secured
    CAN FD frame, signed in order with the signer's freshness."""
    for t, fid, data in frames:
        if fid in signer.ids and len(data) == 8:
            data = signer.sign(fid, data)
        yield t, fid, data


def main(argv: Sequence[str] | None = None) -> int:
    return cli.guard("zmp-replay", _main, argv)


def _main(argv: Sequence[str] | None) -> int:
    ap = cli.Parser(prog="zmp-replay", description=__doc__.splitlines()[0],
                                 epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-i", "--iface", help="send in real time on this SocketCAN interface")
    ap.add_argument("-o", "--output", metavar="FILE", type=cli.output_path, help="write a log instead (format by extension; - is candump -L on stdout)")
    ap.add_argument("--log", metavar="FILE", type=cli.input_path, help="play this recorded log onto -i IFACE")
    ap.add_argument("--lockstep", action="store_true",
                    help="with -i: after each IMU frame wait for zmpd's ZMP_STATUS "
                         "instead of the clock, and report when zmpd warned and intervened")
    ap.add_argument("--channel", default=None,
                    help="interface name written into logs (default: -i or vcan0)")
    ap.add_argument("--t0", type=cli.number(0.0, 4e9), default=0.0, metavar="S",
                    help="timestamp of the first frame in a written log (default 0)")
    secoc.add_args(ap)
    add_scenario_args(ap)
    a = ap.parse_args(argv)
    if bool(a.iface) == bool(a.output) and not a.log:
        ap.error("give exactly one of -i IFACE and -o FILE")
    if a.log and not a.iface:
        ap.error("--log needs -i IFACE")
    channel = a.channel or a.iface or "vcan0"

    if a.log:
        frames: Frames = log_frames(a.log)
    else:
        from .script import ScriptError
        try:
            scn = Scenario.from_args(a, Codec())
        except ScriptError as e:
            print(f"zmp-replay: {e}", file=sys.stderr)
            return 2
        except Exception as e:  # a bad vehicle file, a missing library
            print(f"zmp-replay: {e}", file=sys.stderr)
            return cli.USAGE_ERROR
        frames = scn.frames(a.t0 if a.output else 0.0)
    try:
        signer, verifier = secoc.from_args(a, scn.codec if not a.log else Codec(),
                                           verify=a.lockstep)
    except (secoc.SecocError, OSError) as e:
        print(f"zmp-replay: {e}", file=sys.stderr)
        return 2
    if signer is not None and not a.lockstep:
        frames = signed(frames, signer)   # the lockstep link signs as it sends

    if a.output:
        try:
            n = write_log(a.output, frames, channel)
        except BrokenPipeError:  # zmp-replay -o - | head
            return 0
        print(f"zmp-replay: wrote {n} frames to {a.output}", file=sys.stderr)
        return 0
    if a.lockstep:
        from .canlink import Link
        link = (Link(a.iface, layout=scn.layout, signer=signer, verifier=verifier)
                if not a.log else Link(a.iface, Codec(), signer=signer, verifier=verifier))
        try:
            res = send_lockstep(link, frames)
        finally:
            link.close()
        n_none = sum(1 for _, st in res.ticks if st is None)
        print(f"zmp-replay: {len(res.ticks)} IMU frames in lockstep, {n_none} unanswered; "
              f"first WARNING at {res.first((1, 2)):.2f} s, INTERVENING at {res.first((2,)):.2f} s "
              f"(-1: never)", file=sys.stderr)
        return 0 if n_none == 0 else 3
    # everything computed (the simulation, the encoding) before the clock starts
    frames = list(frames)
    try:
        bus = open_bus(a.iface)
    except OSError as e:
        print(f"zmp-replay: cannot open {a.iface}: {e}", file=sys.stderr)
        return 1
    try:
        pacer = send_paced(bus, frames, channel)
    finally:
        bus.shutdown()
    print(f"zmp-replay: sent {len(pacer.errors_us)} frames on {a.iface}; {pacer.report()}",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
