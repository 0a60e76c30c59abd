#!/usr/bin/env python3
"""Write a C header with the used-bit mask of every message of a DBC.

zmpd drops a frame with a set bit outside every signal (the DBC says unused
bits are 0): a random frame that happens to carry a good CRC and counter is
then still rejected, unless it also matches the layout.  Run at build time
by daemon/daemon.mk, next to `cantools generate_c_source`.
Usage: gen_masks.py DBC PREFIX > header
"""
import sys

import cantools


def main():
    db = cantools.database.load_file(sys.argv[1])
    prefix = sys.argv[2]
    guard = prefix.upper() + "_MASKS_H"
    print("/* Generated from %s by dbc/gen_masks.py: bits used by a signal. */" % sys.argv[1])
    print("#ifndef %s\n#define %s\n#include <stdint.h>\n" % (guard, guard))
    for m in sorted(db.messages, key=lambda m: m.frame_id):
        ones = {}
        for s in m.signals:
            ones[s.name] = (-1 if s.is_signed else (1 << s.length) - 1)
        raw = m.encode(ones, scaling=False, strict=False, padding=False)
        print("static const uint8_t %s_%s_USED[%d] = { %s };" % (
            prefix.upper(), m.name, m.length, ", ".join("0x%02x" % b for b in raw)))
    print("\n#endif")


if __name__ == "__main__":
    main()
