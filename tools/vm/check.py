"""Self-test of tools/vcan-run: a CAN_RAW round trip on the vcan interface.

A forked child answers every frame with id 0x101 by one with id 0x102 and
the same payload; the parent times send-to-answer with perf_counter_ns.
Stdlib only, so it checks the interface and the python, nothing else.
Usage: check.py IFACE [FRAMES]
"""
import os
import socket
import statistics
import struct
import sys
import time

CAN_FMT = "=IB3x8s"  # struct can_frame: id, dlc, pad, data
PING, PONG = 0x101, 0x102


def open_raw(iface, want_id):
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER,
                 struct.pack("=II", want_id, socket.CAN_SFF_MASK))
    s.bind((iface,))
    return s


def echo(iface, frames, ready_w):
    rx = open_raw(iface, PING)
    os.write(ready_w, b"1")
    for _ in range(frames):
        _, dlc, data = struct.unpack(CAN_FMT, rx.recv(16))
        rx.send(struct.pack(CAN_FMT, PONG, dlc, data))
    os._exit(0)


def main():
    iface = sys.argv[1] if len(sys.argv) > 1 else "vcan0"
    frames = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
    tx = open_raw(iface, PONG)
    tx.settimeout(5.0)
    ready_r, ready_w = os.pipe()
    pid = os.fork()
    if pid == 0:
        echo(iface, frames, ready_w)
    os.read(ready_r, 1)

    rtt_us = []
    for i in range(frames):
        payload = struct.pack("<Q", i)
        t0 = time.perf_counter_ns()
        tx.send(struct.pack(CAN_FMT, PING, 8, payload))
        can_id, dlc, data = struct.unpack(CAN_FMT, tx.recv(16))
        t1 = time.perf_counter_ns()
        if can_id != PONG or dlc != 8 or data != payload:
            print(f"check: frame {i}: got id {can_id:#x} data {data.hex()}", file=sys.stderr)
            return 1
        rtt_us.append((t1 - t0) / 1000.0)
    _, status = os.waitpid(pid, 0)
    if status != 0:
        print("check: echo process failed", file=sys.stderr)
        return 1

    rtt_us.sort()
    p99 = rtt_us[int(0.99 * (len(rtt_us) - 1))]
    boot = os.environ.get("ZMP_VCAN_BOOT_S", "?")
    print(f"check: {iface} CAN_RAW round trip ok, {frames} frames, "
          f"p50 {statistics.median(rtt_us):.0f} us, p99 {p99:.0f} us "
          f"(python {sys.version.split()[0]}, {os.uname().release}, "
          f"guest uptime at start {boot} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
