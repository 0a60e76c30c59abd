"""make demo: zmpd on a vcan with the closed-loop plant on the paper's
scenario (-8.5 deg, 0.55 Hz, bank 8 deg, 26.8 m/s), with and without
zmpd's correction, and with no preview; a short table and the CSVs for
zmp-plot.  Runs where a vcan exists (make demo goes through tools/vcan-run).
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace
from typing import IO, Sequence

from . import lib as z
from . import plant
from .dbc import Codec
from .scenario import Scenario

# The paper's analysis (Fig. 6): each correction is a half-cosine of
# 1/(2 f) and the steering stays at rest once it is done (latch).  zmpd's
# own default hands back to the driver, who in this scenario still holds
# -8.5 deg and would steer straight back into the rollover.
ZMPD_INI = """\
; zmpd settings of the demo: the paper's correction #1 (Eq. 27)
[zmpd]
strategy     = return
stale_cycles = 100     ; an emulated machine stalls; supervision is not the subject
[guard]
duration = 0.909090909 ; 1/(2 f), f = 0.55 Hz
latch    = 1           ; hold rest after the correction, as in the paper
clock    = samples     ; lockstep: the plant's time is the IMU sample count
"""


def start_zmpd(zmpd: str, iface: str, horizon: float, ini: Path,
               log: Path) -> tuple[subprocess.Popen[bytes], IO[str]]:
    f = open(log, "w")
    p = subprocess.Popen([zmpd, "-i", iface, "-m", z.default_vehicle_path(), "-c", str(ini),
                          "-H", str(horizon), "-l", "info"], stdout=subprocess.DEVNULL, stderr=f)
    deadline = time.monotonic() + 60
    while "listening on" not in log.read_text():
        if p.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f"zmpd did not start: {log.read_text()}")
        time.sleep(0.05)
    return p, f


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="zmp-demo", description=__doc__.splitlines()[0])
    ap.add_argument("--zmpd", required=True)
    ap.add_argument("-i", "--iface", default=os.environ.get("ZMP_VCAN_IFACE", "vcan0"))
    ap.add_argument("--out", default="build/demo")
    ap.add_argument("--horizon", type=float, default=0.4)
    ap.add_argument("--runs", default="with,without,horizon0",
                    help="which runs, comma-separated (default all three)")
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    ini = out / "zmpd.ini"
    ini.write_text(ZMPD_INI)
    args = SimpleNamespace(maneuver="1", amplitude=-8.5, frequency=0.55, speed=26.8, bank=8.0,
                           vehicle=None, duration=0.0, imu_noise=0.0, seed=1)
    runs = [("with zmpd's correction", a.horizon, True, "with"),
            ("corrections ignored", a.horizon, False, "without"),
            ("no preview (T = 0)", 0.0, True, "horizon0")]
    runs = [r for r in runs if r[3] in a.runs.split(",")]
    rows = []
    for label, horizon, corr, name in runs:
        zp, zf = start_zmpd(a.zmpd, a.iface, horizon, ini, out / f"zmpd-{name}.log")
        try:
            scn = Scenario.from_args(args, Codec())
            res = plant.run(scn, a.iface, "lockstep", correction=corr, pace=1.0)
        finally:
            zp.send_signal(signal.SIGTERM)
            zp.wait(10)
            zf.close()
        res.write_csv(str(out / f"{name}.csv"))
        # what the library predicts for the same case, open loop
        strategy = z.STRATEGY_RETURN if corr else z.STRATEGY_NONE
        _, lib_s = z.simulate(scn.vehicle, z.sim_config(dt=scn.dt, profile=scn.profile,
                                                        strategy=strategy, preview=horizon))
        lift = res.first(lambda r: abs(r["yzmp_plant"]) >= 1.0)
        t0, t1 = res.correction_span()
        rows.append({"run": label, "horizon_s": horizon, "trigger_s": res.trigger_time(),
                     "correction_s": [t0, t1], "peak": res.peak(), "lift_s": lift,
                     "library_peak": lib_s.peak_now, "missing": res.missing,
                     "timing": res.timing})
    (out / "demo.json").write_text(json.dumps(rows, indent=1) + "\n")
    print("\nzmpd in closed loop over SocketCAN: GMC 2500, -8.5 deg at 0.55 Hz, "
          "26.8 m/s on an 8 deg bank")
    print(f"{'run':26s} {'T (s)':>6s} {'trigger':>8s} {'peak |yZMP|':>12s} "
          f"{'wheel lift':>11s} {'libzmp sim':>11s}")
    for r in rows:
        trig = f"{r['trigger_s']:.2f} s" if r["trigger_s"] >= 0 else "-"
        lift_at = f"at {r['lift_s']:.2f} s" if r["lift_s"] >= 0 else "none"
        print(f"{r['run']:26s} {r['horizon_s']:6.2f} {trig:>8s} {r['peak']:12.3f} "
              f"{lift_at:>11s} {r['library_peak']:11.3f}")
    bad = [r for r in rows if r["missing"]]
    for r in bad:
        print(f"zmp-demo: {r['run']}: {r['missing']} IMU frames got no status", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
