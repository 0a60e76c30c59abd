"""End-to-end fixtures: a real SocketCAN interface and zmpd as a separate
process on it.  Run through tools/vcan-run (make check-e2e), which provides
the interface on the host or in a VM; without one every test is skipped
with the reason."""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

IFACE = os.environ.get("ZMP_VCAN_IFACE", "vcan0")
ZMPD = Path(os.environ.get("ZMP_ZMPD", ROOT / "build" / "bin" / "zmpd"))
VEHICLE = ROOT / "vehicles" / "gmc2500-1989.ini"
RESULTS = Path(os.environ.get("ZMP_RESULTS", ROOT / "build" / "e2e"))

# An ASan+UBSan zmpd started as root drops to `nobody` (daemon/README.md,
# Least privilege); LeakSanitizer's check at exit then cannot list the
# process's threads in /proc and aborts with a fatal error.  Here, over the
# bus, the sanitizers look for memory errors and undefined behaviour; leaks
# are checked by the cmocka and Check suites under SANITIZE=1.
if os.environ.get("ZMP_SANITIZE") == "1":
    os.environ["ASAN_OPTIONS"] = ":".join(
        o for o in (os.environ.get("ASAN_OPTIONS", ""), "detect_leaks=0") if o)


def vcan_problem() -> str | None:
    """Why there is no usable CAN interface, or None."""
    if not hasattr(socket, "AF_CAN"):
        return "this python has no AF_CAN"
    try:
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    except OSError as e:
        return f"no CAN_RAW sockets in this kernel ({e}); run through tools/vcan-run"
    try:
        s.bind((IFACE,))
    except OSError as e:
        return f"{IFACE}: {e}; run through tools/vcan-run"
    finally:
        s.close()
    return None


def pytest_collection_modifyitems(config, items):
    why = vcan_problem()
    if why and os.environ.get("ZMP_E2E_REQUIRE") == "1":
        raise pytest.UsageError(f"ZMP_E2E_REQUIRE=1 but no vcan: {why}")
    if why:
        mark = pytest.mark.skip(reason=f"no vcan: {why}")
        for it in items:
            it.add_marker(mark)


class Zmpd:
    """zmpd running on the test interface, its stderr in the results dir."""

    def __init__(self, name: str, *args: str):
        RESULTS.mkdir(parents=True, exist_ok=True)
        self.log_path = RESULTS / f"zmpd-{name}.log"
        self.args = [str(ZMPD), "-i", IFACE, "-m", str(VEHICLE), "-l", "info", *args]
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen(self.args, stdout=subprocess.DEVNULL, stderr=self.log)
        self._wait_for("listening on", 60.0)

    def _wait_for(self, text: str, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if text in self.log_path.read_text():
                return
            if self.proc.poll() is not None:
                raise RuntimeError(f"zmpd exited with {self.proc.returncode}: "
                                   f"{self.log_path.read_text()}")
            time.sleep(0.05)
        raise RuntimeError(f"zmpd did not log '{text}' within {timeout} s")

    def alive(self) -> bool:
        return self.proc.poll() is None

    def text(self) -> str:
        return self.log_path.read_text()

    def stats(self) -> dict:
        """zmpd's counters now (SIGUSR1 makes it log them)."""
        n = self.text().count("stats: ")
        self.proc.send_signal(signal.SIGUSR1)
        deadline = time.monotonic() + 20.0
        while self.text().count("stats: ") == n and time.monotonic() < deadline:
            time.sleep(0.05)
        line = [ln for ln in self.text().splitlines() if "stats: " in ln][-1]
        return {k: v for k, v in (w.split("=", 1) for w in line.split("stats: ", 1)[1].split()
                                  if "=" in w)}

    def requalified(self) -> int:
        """IMU samples zmpd answered DEGRADED while an input re-qualified
        after going stale (a stall of this shared, emulated machine longer
        than stale_cycles): QUALIFY_FRAMES - 1 per stale input at most."""
        return 2 * int(self.stats().get("stale", "0"))

    def stop(self) -> int:
        """SIGTERM; returns the exit status (128 + 15 is a clean exit)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()
        return self.proc.returncode


@pytest.fixture
def zmpd_factory(request):
    started = []

    def start(*args: str) -> Zmpd:
        z = Zmpd(f"{request.node.name}-{len(started)}", *args)
        started.append(z)
        return z
    yield start
    for z in started:
        rc = z.stop()
        # A signal exit is zmpd's clean exit; anything else (a crash, a
        # sanitizer report) fails the test that ran it.
        assert rc in (0, 128 + signal.SIGTERM, -signal.SIGTERM), \
            f"zmpd exited with {rc}; log {z.log_path}:\n{z.text()[-2000:]}"


@pytest.fixture
def iface():
    return IFACE
