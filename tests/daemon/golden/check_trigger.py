#!/usr/bin/env python3
"""The issue's acceptance check, from the outside: `zmpd --replay` of the
correction-#1 manoeuvre log goes INTERVENING within one IMU period of the
instant `zmp sim` reports for the same manoeuvre at the same sample period.

Every frame of the input and output logs is also decoded with cantools from
dbc/zmp.dbc and its Crc checked with an implementation of the DBC comment's
rule written here, independent of zmpd's C code.
Usage: check_trigger.py ZMP_CLI ZMPD_OUT_LOG INPUT_LOG VEHICLE HORIZON
"""
import re
import subprocess
import sys
from pathlib import Path

import cantools

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "python"))
from zmptools.dbc import crc_ok  # noqa: E402  (Python's Crc, not zmpd's)


def frames(path):
    for line in open(path):
        ts, _iface, frame = line.split()
        fid, data = frame.split("#")
        yield float(ts[1:-1]), int(fid, 16), bytes.fromhex(data)


def main():
    cli, out_log, in_log, vehicle, horizon = sys.argv[1:6]
    db = cantools.database.load_file("dbc/zmp.dbc")
    t0 = None
    for t, fid, data in frames(in_log):
        t0 = t if t0 is None else t0
        assert crc_ok(fid, bytes(data)), (t, fid)
        db.decode_message(fid, data)
    t_int = t_warn = None
    echo = 0
    for t, fid, data in frames(out_log):
        assert crc_ok(fid, bytes(data)), (t, fid)
        sig = db.decode_message(fid, data, decode_choices=False)
        if fid == db.get_message_by_name("ZMP_STATUS").frame_id:
            assert sig["ImuCounterEcho"] == echo % 16
            echo += 1
            if sig["State"] == 1 and t_warn is None:
                t_warn = t - t0
            if sig["State"] == 2 and t_int is None:
                t_int = t - t0
    dt = 0.01
    summary = subprocess.run(
        [cli, "sim", "--vehicle", vehicle, "--maneuver", "1", "--preview", horizon,
         "--dt", str(dt), "--format", "summary"],
        check=True, capture_output=True, text=True)
    m = re.search(r"correction triggered at t = ([0-9.]+) s", summary.stdout + summary.stderr)
    assert m, "no trigger instant in `zmp sim` output:\n" + summary.stderr
    t_sim = float(m.group(1))
    print("zmp sim trigger %.4f s; zmpd WARNING %.4f s, INTERVENING %.4f s; %d statuses"
          % (t_sim, t_warn, t_int, echo))
    assert t_int is not None and abs(t_int - t_sim) <= dt + 1e-6
    assert t_warn is not None and t_warn <= t_int


if __name__ == "__main__":
    main()
