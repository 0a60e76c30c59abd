"""zmp-convert: any CAN log python-can reads (.asc, .blf, .trc, .csv, .mf4,
python-can's .log) to a `candump -L` log, the format `zmpd --replay` reads."""
from __future__ import annotations

import argparse
import sys
from typing import Sequence

import can

EPILOG = """\
examples:
  zmp-convert drive.blf drive.log           Vector BLF to candump -L
  zmp-convert trace.asc - | zmpd --binding car.bind.ini --replay -
  zmp-convert --channel can0 bus.trc out.log

Timestamps are kept as the log has them (seconds); error frames, remote
frames and CAN FD frames are written in candump's notation.  Exit status 2
when the input cannot be read.
"""


def candump_line(m: can.Message, channel: str | None) -> str:
    us = int(round(m.timestamp * 1e6))
    if m.is_error_frame:
        ident = f"{(m.arbitration_id & 0x1FFFFFFF) | 0x20000000:08X}"
    elif m.is_extended_id:
        ident = f"{m.arbitration_id:08X}"
    else:
        ident = f"{m.arbitration_id:03X}"
    if m.is_remote_frame:
        body = "R" + (str(m.dlc) if m.dlc else "")
    elif m.is_fd:
        flags = (1 if m.bitrate_switch else 0) | (2 if m.error_state_indicator else 0)
        body = f"#{flags:X}{bytes(m.data).hex().upper()}"
    else:
        body = bytes(m.data).hex().upper()
    return f"({us // 1000000:010d}.{us % 1000000:06d}) {channel or 'can0'} {ident}#{body}\n"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="zmp-convert", description=__doc__.splitlines()[0],
                                 epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("input", help="log file; the format follows the extension")
    ap.add_argument("output", help="candump -L log to write (- for stdout)")
    ap.add_argument("--channel", help="interface name written (default: the log's, else can0)")
    a = ap.parse_args(argv)
    n = 0
    try:
        reader = can.LogReader(a.input)
        out = sys.stdout if a.output == "-" else open(a.output, "w")
        try:
            for m in reader:
                ch = a.channel or (m.channel if isinstance(m.channel, str) else None)
                out.write(candump_line(m, ch))
                n += 1
        finally:
            if out is not sys.stdout:
                out.close()
    except BrokenPipeError:
        return 0
    except (OSError, ValueError, NotImplementedError, can.CanError) as e:
        print(f"zmp-convert: {a.input}: {e}", file=sys.stderr)
        return 2
    if n == 0:
        print(f"zmp-convert: {a.input}: no frames", file=sys.stderr)
        return 2
    print(f"zmp-convert: {n} frames to {a.output}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
