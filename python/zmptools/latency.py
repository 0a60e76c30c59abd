"""Latency of zmpd on a SocketCAN interface against the floor.

One IMU frame at a time: the time from the IMU frame's kernel timestamp (our
socket receives its own frame, CAN_RAW_RECV_OWN_MSGS) to the receive
timestamp of zmpd's ZMP_STATUS echoing its counter, and in the same run to
the answer of zmp-echo (tools/echo), a bare C program that receives the
frames of the same ids as zmpd (its binding's) and answers each sample (IMU)
frame with one frame, so both do the same I/O.  With strace on the host,
the system calls each makes per sample (strace -c attached for part of the
run).  Then the same for a straightforward python-can + cantools monitor,
with its CPU time per frame.

Run it where there is a vcan (make bench-latency goes through tools/vcan-run):
  python -m zmptools.latency --zmpd build/bin/zmpd --echo build/bin/zmp-echo
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, IO, Iterable, Sequence

from .dbc import Codec, counter_of
from .lib import default_vehicle_path

CAN_FMT = "=IB3x8s"
FRAME = struct.calcsize(CAN_FMT)
SO_TIMESTAMPNS = 35
CAN_RAW_RECV_OWN_MSGS = 4
ECHO_ID, PYMON_ID = 0x7E1, 0x7E2


def open_raw(iface: str, ids: Iterable[int]) -> socket.socket:
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER,
                 b"".join(struct.pack("=II", i, socket.CAN_SFF_MASK) for i in ids))
    s.setsockopt(socket.SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, 1)
    s.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
    s.bind((iface,))
    return s


def recv_ts(s: socket.socket) -> tuple[int, bytes, int]:
    msg, anc, _, _ = s.recvmsg(FRAME, 64)
    fid, dlc, data = struct.unpack(CAN_FMT, msg)
    ts = 0
    for lvl, typ, val in anc:
        if lvl == socket.SOL_SOCKET and typ == SO_TIMESTAMPNS:
            sec, nsec = struct.unpack("=qq", val[:16])
            ts = sec * 1_000_000_000 + nsec
    return fid & socket.CAN_SFF_MASK, data[:dlc], ts


def pct(xs: Iterable[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * (len(xs) - 1) + 0.5))]


def measure(iface: str, codec: Codec, n: int, responders: Sequence[int], timeout: float = 2.0
            ) -> tuple[dict[int, list[float]], dict[int, int]]:
    """Send n IMU frames one at a time; per responder id the latencies (us)
    from our IMU frame's kernel timestamp to the answer's."""
    imu = codec.frame_id("IMU")
    status = codec.frame_id("ZMP_STATUS")
    s = open_raw(iface, [imu] + list(responders))
    s.settimeout(timeout)
    # per responder: its kernel stamp (ns), None while unanswered, then the latency (us)
    lat: dict[int, list[Any]] = {r: [] for r in responders}
    lost = {r: 0 for r in responders}
    try:
        for k in range(n):
            for name, sig in (("STEERING", {"RoadWheelAngle": 0.01}),
                              ("VEHICLE_SPEED", {"Speed": 26.8})):
                s.send(struct.pack(CAN_FMT, *_frame(codec, name, sig)))
            fid, data = codec.encode("IMU", {"YawRate": 0.02, "RollRate": 0.0, "LatAccel": 0.5})
            ctr = counter_of(data)
            s.send(struct.pack(CAN_FMT, fid, 8, data))
            t_imu, pending = None, set(responders)
            try:
                while pending or t_imu is None:
                    rid, d, ts = recv_ts(s)
                    if rid == imu and counter_of(d) == ctr:
                        t_imu = ts
                    elif rid in pending:
                        echo = (d[1] >> 4) if rid == status else (d[1] & 0x0F)
                        if echo == ctr:
                            pending.discard(rid)
                            lat[rid].append(ts)
            except socket.timeout:
                for r in pending:
                    lost[r] += 1
                    lat[r].append(None)
            for r in responders:
                if lat[r][-1] is not None and t_imu is not None:
                    lat[r][-1] = (lat[r][-1] - t_imu) / 1000.0
                else:
                    lat[r].pop()
    finally:
        s.close()
    return lat, lost


def _frame(codec: Codec, name: str, sig: dict[str, Any]) -> tuple[int, int, bytes]:
    fid, data = codec.encode(name, sig)
    return fid, 8, data


def python_monitor(iface: str, n: int) -> None:
    """The straightforward monitor: python-can receive, cantools decode, the
    Crc checked, one cantools-encoded answer per IMU frame."""
    import can
    from .dbc import crc_ok
    codec = Codec()
    bus = can.Bus(interface="socketcan", channel=iface,
                  can_filters=[{"can_id": m.frame_id, "can_mask": 0x7FF}
                               for m in codec.db.messages if m.senders == ["VEHICLE"]])
    print("ready", flush=True)
    t0, done, received = time.process_time(), 0, 0
    while done < n:
        m = bus.recv(5.0)
        if m is None:
            break
        received += 1
        name, sig = codec.decode(m.arbitration_id, bytes(m.data))
        if name == "IMU" and crc_ok(m.arbitration_id, bytes(m.data)):
            data = bytearray(8)
            data[1] = counter_of(bytes(m.data))
            bus.send(can.Message(arbitration_id=PYMON_ID, data=data, is_extended_id=False))
            done += 1
    cpu = time.process_time() - t0
    bus.shutdown()
    print(json.dumps({"frames": received, "imu": done, "cpu_s": cpu}), flush=True)


def start(cmd: list[str], ready_text: str, log: IO[str]) -> subprocess.Popen[str]:
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE if ready_text == "ready" else subprocess.DEVNULL,
                         stderr=log, text=True)
    deadline = time.monotonic() + 60
    if ready_text == "ready":
        assert p.stdout is not None   # a pipe: asked for above
        line = p.stdout.readline()
        if line.strip() != "ready":
            raise RuntimeError(f"{cmd[0]} did not start")
        return p
    while time.monotonic() < deadline:
        if ready_text in Path(log.name).read_text():
            return p
        if p.poll() is not None:
            raise RuntimeError(f"{cmd[0]} exited: {Path(log.name).read_text()}")
        time.sleep(0.05)
    raise RuntimeError(f"{cmd[0]} did not start")


def input_ids() -> tuple[list[int], int]:
    """The ids zmpd receives with its default binding, and its sample id."""
    from .layout import BoundLayout
    from .lib import repo_root
    lay = BoundLayout(str((repo_root() or Path.cwd()) / "bindings" / "zmp.bind.ini"))
    return [m["fid"] for m in lay.msgs.values()], lay.sample_id


def strace_attach(pid: int, out: Path) -> subprocess.Popen[bytes] | None:
    """strace -c on a running process, or None without strace."""
    import shutil
    if not shutil.which("strace"):
        return None
    p = subprocess.Popen(["strace", "-c", "-f", "-p", str(pid), "-o", str(out)],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(1.0)   # attached before the counted frames go out
    return p


def strace_calls(p: subprocess.Popen[bytes] | None, out: Path) -> int | None:
    """Total system calls strace -c counted, after stopping it."""
    if p is None:
        return None
    p.send_signal(signal.SIGINT)
    try:
        p.wait(20)
    except subprocess.TimeoutExpired:
        p.kill()
        return None
    for line in out.read_text().splitlines():
        f = line.split()
        if f and f[-1] == "total":
            return int(f[3])
    return None


def strace_clock_calls(out: Path) -> int:
    """clock_gettime calls in a finished strace -c summary: system calls only
    where the clocksource has no vDSO (hpet, acpi_pm: the TCG guest's), free
    on a vehicle's TSC."""
    if not out.exists():
        return 0
    for line in out.read_text().splitlines():
        f = line.split()
        if f and f[-1] == "clock_gettime":
            return int(f[3])
    return 0


def clocksource() -> str:
    try:
        return Path("/sys/devices/system/clocksource/clocksource0/"
                    "current_clocksource").read_text().strip()
    except OSError:
        return "?"


def stop(p: subprocess.Popen[str]) -> None:
    p.send_signal(signal.SIGTERM)
    try:
        p.wait(10)
    except subprocess.TimeoutExpired:
        p.kill()


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="zmp-latency", description=__doc__.splitlines()[0])
    ap.add_argument("-i", "--iface", default=os.environ.get("ZMP_VCAN_IFACE", "vcan0"))
    ap.add_argument("--zmpd", required=True)
    ap.add_argument("--echo", required=True)
    ap.add_argument("--frames", type=int, default=10000)
    ap.add_argument("--python-frames", type=int, default=2000)
    ap.add_argument("--strace-frames", type=int, default=1000,
                    help="samples sent while strace -c counts system calls")
    ap.add_argument("--out", default=os.environ.get("ZMP_RESULTS", "."))
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    codec = Codec()
    status = codec.frame_id("ZMP_STATUS")
    with tempfile.TemporaryDirectory() as td:
        ini = Path(td) / "zmpd.ini"
        # a stall of an emulated machine must not turn the pipeline into the
        # (shorter) DEGRADED path, nor must the bench's frame rate (as fast
        # as answered: on a vehicle, the rate signature of a second sender)
        ini.write_text("[zmpd]\nstale_cycles = 100\n[trust]\nrate_factor = 0\n")
        zlog = open(out / "latency-zmpd.log", "w")
        elog = open(out / "latency-echo.log", "w")
        zp = start([a.zmpd, "-i", a.iface, "-m", default_vehicle_path(), "-c", str(ini),
                    "-l", "notice"], "listening on", zlog)
        ids, sample = input_ids()
        ep = start([a.echo, "-i", a.iface, "-r", ",".join(f"{i:X}" for i in ids),
                    "-s", f"{sample:X}"], "answering", elog)
        try:
            measure(a.iface, codec, 200, (status, ECHO_ID))   # warm-up
            lat, lost = measure(a.iface, codec, a.frames, (status, ECHO_ID))
            # system calls per sample, counted apart (strace slows both down)
            zs = strace_attach(zp.pid, out / "strace-zmpd.txt")
            es = strace_attach(ep.pid, out / "strace-echo.txt")
            measure(a.iface, codec, a.strace_frames, (status, ECHO_ID))
            z_calls, e_calls = strace_calls(zs, out / "strace-zmpd.txt"), \
                strace_calls(es, out / "strace-echo.txt")
        finally:
            stop(ep)
            stop(zp)
        pm = subprocess.Popen([sys.executable, "-m", "zmptools.latency", "--python-monitor",
                               a.iface, str(a.python_frames + 100)],
                              stdout=subprocess.PIPE, text=True)
        assert pm.stdout is not None
        if pm.stdout.readline().strip() != "ready":
            raise RuntimeError("python monitor did not start")
        try:
            measure(a.iface, codec, 100, (PYMON_ID,))
            plat, plost = measure(a.iface, codec, a.python_frames, (PYMON_ID,))
        finally:
            pstats = json.loads(pm.stdout.readline() or "{}")
            pm.wait(10)
    res = {
        "frames": a.frames, "kernel": os.uname().release,
        "vm_boot_s": os.environ.get("ZMP_VCAN_BOOT_S"),
        "zmpd_us": {"p50": pct(lat[status], 0.5), "p99": pct(lat[status], 0.99),
                    "lost": lost[status]},
        "echo_us": {"p50": pct(lat[ECHO_ID], 0.5), "p99": pct(lat[ECHO_ID], 0.99),
                    "lost": lost[ECHO_ID]},
        "python_monitor_us": {"frames": a.python_frames, "p50": pct(plat[PYMON_ID], 0.5),
                              "p99": pct(plat[PYMON_ID], 0.99), "lost": plost[PYMON_ID],
                              "cpu_us_per_frame": 1e6 * pstats.get("cpu_s", float("nan"))
                              / max(1, pstats.get("frames", 1))},
    }
    res["p99_ratio_zmpd_over_echo"] = res["zmpd_us"]["p99"] / res["echo_us"]["p99"]
    per = a.strace_frames
    res["syscalls_per_sample"] = {"zmpd": z_calls / per if z_calls is not None else None,
                                  "echo": e_calls / per if e_calls is not None else None,
                                  "frames_per_sample": 3,
                                  "clocksource": clocksource()}
    if z_calls is not None:
        res["syscalls_per_sample"]["zmpd_without_clock"] = \
            (z_calls - strace_clock_calls(out / "strace-zmpd.txt")) / per
    (out / "latency.json").write_text(json.dumps(res, indent=1) + "\n")
    print(f"latency IMU -> answer on {a.iface} ({a.frames} frames, kernel timestamps)")
    print(f"  {'':24s} {'p50 us':>8s} {'p99 us':>8s}")
    for k, label in (("zmpd_us", "zmpd ZMP_STATUS"), ("echo_us", "zmp-echo (floor)"),
                     ("python_monitor_us", "python-can + cantools")):
        print(f"  {label:24s} {res[k]['p50']:8.0f} {res[k]['p99']:8.0f}")
    print(f"  zmpd p99 / echo p99 = {res['p99_ratio_zmpd_over_echo']:.2f} (goal <= 1.2)")
    sc = res["syscalls_per_sample"]
    if sc["zmpd"] is not None:
        print(f"  system calls per sample (3 input frames, strace -c): zmpd {sc['zmpd']:.2f}, "
              f"zmp-echo {sc['echo']:.2f}; zmpd without clock_gettime "
              f"{sc['zmpd_without_clock']:.2f} (clocksource {sc['clocksource']}: "
              f"{'system calls' if sc['clocksource'] in ('hpet', 'acpi_pm') else 'vDSO'})")
    print(f"  python-can + cantools monitor: {res['python_monitor_us']['cpu_us_per_frame']:.0f} us "
          f"CPU per frame received (receive, decode, Crc; an answer per IMU frame)")
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--python-monitor":
        python_monitor(sys.argv[2], int(sys.argv[3]))
        sys.exit(0)
    sys.exit(main())
