"""zmp-decode: print any CAN log (candump -L .log, .asc, .blf, ...) decoded
with dbc/zmp.dbc, one frame a line, with each frame's Crc and Counter
checked the way zmpd checks them."""
from __future__ import annotations

import sys
from typing import Sequence


from . import cli
from .dbc import Codec, counter_of, crc_ok


def describe(codec: Codec, fid: int, data: bytes) -> str:
    # A secured CAN FD frame ([secoc]): the payload, then freshness and MAC
    # (not verified here: that takes the key, see zmptools.secoc).
    secured = ""
    if len(data) in (12, 16, 20, 24):
        secured = f" SECURED(auth {data[8:].hex()})"
        data = data[:8]
    try:
        name, sig = codec.decode(fid, data, choices=True)
    except KeyError:
        return f"{fid:03X} [unknown] {data.hex()}"
    except Exception as e:  # wrong length or a value the DBC cannot hold
        return f"{fid:03X} [undecodable: {e}] {data.hex()}"
    flags = "" if crc_ok(fid, data) else " BAD-CRC"
    vals = " ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}"
                    for k, v in sig.items() if k not in ("Crc", "Counter"))
    return f"{name} #{counter_of(data)}{flags}{secured} {vals}"


def main(argv: Sequence[str] | None = None) -> int:
    return cli.guard("zmp-decode", _main, argv)


def _main(argv: Sequence[str] | None) -> int:
    ap = cli.Parser(prog="zmp-decode", description=__doc__.splitlines()[0])
    ap.add_argument("file", type=cli.input_path,
                    help="log file (format by extension; candump -L for .log)")
    ap.add_argument("--only", action="append", metavar="MSG",
                    help="show only these messages (repeatable)")
    a = ap.parse_args(argv)
    codec = Codec()
    only = set(a.only or ())
    t0 = None
    try:
        for m in cli.read_log(a.file):
            if m.is_error_frame:
                print(f"{m.timestamp:.6f} ERROR-FRAME {bytes(m.data).hex()}")
                continue
            if t0 is None:
                t0 = m.timestamp
            line = describe(codec, m.arbitration_id, bytes(m.data))
            if only and line.split(" ", 1)[0] not in only:
                continue
            print(f"{m.timestamp - t0:10.6f} {line}")
    except BrokenPipeError:
        return 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
