#!/usr/bin/env python3
"""Write tests/data/secoc_vectors.txt: the vectors both the C suite
(tests/daemon/test_secoc.c) and the Python suite (tests/python/test_secoc.py)
check, so zmpd and the tools sign and verify byte for byte alike.

The cmac lines are RFC 4493's own examples (section 4), copied from the RFC,
not computed here.  The sign and verify lines come from zmptools.secoc; run
once, commit the output, and regenerate only with an intended profile change:

    .venv/bin/python tests/data/gen_secoc_vectors.py > tests/data/secoc_vectors.txt
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "python"))
from zmptools import secoc  # noqa: E402

RFC_KEY = "2b7e151628aed2a6abf7158809cf4f3c"
RFC_MSG = ("6bc1bee22e409f96e93d7e117393172aae2d8a571e03ac9c9eb76fac45af8e51"
           "30c81c46a35ce411e5fbc1191a0a52eff69f2445df4f9b17ad2b417be66c3710")
RFC = [(0, "bb1d6929e95937287fa37d129b756746"), (16, "070a16b46b4d4144f79bdd9dd04a287c"),
       (40, "dfa66747de9ae63030ca32611497c827"), (64, "51f0bebf7e3b9d92fc49741779363cfe")]

KEY = bytes.fromhex("000102030405060708090a0b0c0d0e0f")
OTHER = bytes.fromhex("f0e1d2c3b4a5968778695a4b3c2d1e0f")
# A ZMP_CORRECTION payload (Crc, Counter, SteerRequest -0.1 rad, Active 1)
CORR = bytes.fromhex("6e03f0d8010000" "00")
IMU = bytes.fromhex("a10bf401000014" "05")


def verdict_token(v):
    return {secoc.OK: "ok", secoc.NOT_SECURED: "not_secured", secoc.STALE: "stale",
            secoc.BAD_MAC: "bad_mac"}[v]


def main():
    out = ["# AES-128-CMAC and secured-frame vectors (tests/data/gen_secoc_vectors.py).",
           "# cmac KEY MSG|- MAC",
           "# sign KEY ID FVLEN MACLEN FV PAYLOAD FRAME",
           "# verify KEY ID FVLEN MACLEN WINDOW LAST FRAME VERDICT FV"]
    for n, mac in RFC:
        out.append(f"cmac {RFC_KEY} {RFC_MSG[:2 * n] or '-'} {mac}")
    d = secoc.Profile()
    profiles = [d, secoc.Profile(3, 5, 1 << 23), secoc.Profile(4, 8, 1 << 31),
                secoc.Profile(1, 7, 128), secoc.Profile(4, 4, 1 << 31)]
    for p in profiles:
        for fid, payload, fv in ((0x0C0, CORR, 1024), (0x100, IMU, 0xFFFF),
                                 (0x180, bytes(8), (1 << 40) + 0x1234567),
                                 (0x6F0, bytes(range(8)), 0)):
            frame = secoc.sign(KEY, fid, payload, fv, p)
            out.append(f"sign {KEY.hex()} {fid:03X} {p.fv_len} {p.mac_len} {fv} "
                       f"{payload.hex()} {frame.hex()}")

    def ver(p, fid, last, frame, key=KEY):
        v, fv, _ = secoc.verify(key, fid, frame, last, p)
        out.append(f"verify {key.hex()} {fid:03X} {p.fv_len} {p.mac_len} {p.window} {last} "
                   f"{frame.hex()} {verdict_token(v)} {fv if fv is not None else '-'}")

    m = 1 << 16
    # window 2^16: a replay is no longer "stale", and the MAC over the full
    # freshness refuses it
    for p in (d, secoc.Profile(2, 6, 100), secoc.Profile(2, 6, 1 << 16)):
        f = lambda fv, fid=0x0C0, key=KEY: secoc.sign(key, fid, CORR, fv, p)  # noqa: E731
        ver(p, 0x0C0, 1023, f(1024))                 # the next one
        ver(p, 0x0C0, 1000, f(1024))                 # a few lost
        ver(p, 0x0C0, m - 3, f(m + 2))               # across the truncation wrap
        ver(p, 0x0C0, 5 * m - 1, f(5 * m))           # exactly at a wrap
        ver(p, 0x0C0, 1024, f(1024))                 # the same frame again: replay
        ver(p, 0x0C0, 2000, f(1024))                 # an old frame: replay
        ver(p, 0x0C0, 1024 + m, f(1024))             # one truncation period old
        ver(p, 0x0C0, 1023, f(1024 + 150))           # beyond a window of 100
        ver(p, 0x0C0, 1023, f(1024 + (1 << 15)))     # beyond the default window
        ver(p, 0x100, 1023, f(1024))                 # moved to another id
        ver(p, 0x0C0, 1023, f(1024, key=OTHER))      # signed with another key
        ver(p, 0x0C0, 1023, f(1024)[:-1] + bytes([f(1024)[-1] ^ 1]))   # one MAC bit
        ver(p, 0x0C0, 1023, bytes([f(1024)[0] ^ 0x80]) + f(1024)[1:])   # one payload bit
        ver(p, 0x0C0, 1023, f(1024)[:15])            # short
        ver(p, 0x0C0, 1023, CORR)                    # classical
    print("\n".join(out))


if __name__ == "__main__":
    main()
