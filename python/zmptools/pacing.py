"""Real-time pacing on an absolute schedule.

Each deadline is t_start + offset on CLOCK_MONOTONIC and the process sleeps
with clock_nanosleep(TIMER_ABSTIME), so a late wake-up does not push the
following frames back: the error of each send is measured against its own
deadline and never accumulates.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import statistics
import time

CLOCK_MONOTONIC = 1
TIMER_ABSTIME = 1


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


_libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
_libc.clock_nanosleep.argtypes = [ctypes.c_int, ctypes.c_int,
                                  ctypes.POINTER(_Timespec), ctypes.c_void_p]


def sleep_until(t_ns: int) -> None:
    """Sleep until CLOCK_MONOTONIC reaches t_ns (time.monotonic_ns scale)."""
    ts = _Timespec(t_ns // 1_000_000_000, t_ns % 1_000_000_000)
    while _libc.clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, ctypes.byref(ts), None) == 4:
        pass   # EINTR: sleep again towards the same deadline


class Pacer:
    """Deadlines relative to a start instant; records how late each came."""

    def __init__(self, lead_s: float = 0.05, rebase_s: float | None = None):
        """rebase_s: when a deadline is missed by more than this, shift the
        whole schedule instead of catching up with a burst (lockstep: a stall
        stays one long gap, the ticks after it keep their spacing)."""
        self.start_ns = time.monotonic_ns() + int(lead_s * 1e9)
        self.rebase_ns = None if rebase_s is None else int(rebase_s * 1e9)
        self.errors_us: list[float] = []
        self.rebases = 0

    def wait(self, offset_s: float) -> None:
        deadline = self.start_ns + int(round(offset_s * 1e9))
        now = time.monotonic_ns()
        if self.rebase_ns is not None and now - deadline > self.rebase_ns:
            self.start_ns += now - deadline
            self.rebases += 1
            return
        if now < deadline:
            sleep_until(deadline)

    def sent(self, offset_s: float) -> None:
        """Record the lateness of a send due at offset_s (call right after;
        after a shift, against the shifted schedule)."""
        deadline = self.start_ns + int(round(offset_s * 1e9))
        self.errors_us.append((time.monotonic_ns() - deadline) / 1000.0)

    def report(self) -> str:
        e = sorted(self.errors_us)
        if not e:
            return "timing: nothing sent"
        p99 = e[min(len(e) - 1, int(0.99 * (len(e) - 1) + 0.5))]
        return (f"timing error vs the absolute schedule over {len(e)} frames: "
                f"p50 {statistics.median(e):.0f} us, p99 {p99:.0f} us, max {e[-1]:.0f} us"
                + (f", schedule shifted after {self.rebases} stalls" if self.rebases else ""))
