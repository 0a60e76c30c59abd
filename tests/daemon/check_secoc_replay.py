#!/usr/bin/env python3
"""zmpd --replay with [secoc] against the Python side of the profile, as
processes: inputs signed by zmp-replay (Python) are verified by zmpd (C), and
zmpd's signed outputs are verified by zmptools.secoc; their payloads are
exactly those of the classical run.  One corrupted MAC costs one IMU frame; a
group-readable key file is refused with a message that names it and shows
no key.

usage: check_secoc_replay.py ZMPD VEHICLE"""
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "python"))
from zmptools import replay, secoc  # noqa: E402
from zmptools.dbc import Codec  # noqa: E402

KEYS = {1: bytes.fromhex("3a1f5c0e9b7d2468ace013579bdf0246"),
        2: bytes.fromhex("c0ffee00112233445566778899aabbcc")}


def frames(path):
    out = []
    for line in Path(path).read_text().splitlines():
        _, _, fr = line.split()
        fid, data = fr.split("#", 1)
        out.append((int(fid, 16), bytes.fromhex(data.lstrip("#")[1:] if data.startswith("#")
                                                else data)))
    return out


def zmpd(exe, vehicle, cfg, log, out):
    r = subprocess.run([exe, "-m", vehicle, "-c", cfg, "--replay", log, "-o", out, "--stats",
                        "-l", "notice"], capture_output=True, text=True)
    return r.returncode, r.stderr


def fail(msg):
    print(f"check_secoc_replay: {msg}", file=sys.stderr)
    sys.exit(1)


def main(exe, vehicle):
    d = Path(tempfile.mkdtemp(prefix="zmpd-secoc-"))
    keys = d / "keys"
    secoc.write_keys(str(keys), KEYS)
    plain_ini, sec_ini = d / "plain.ini", d / "secoc.ini"
    plain_ini.write_text("[zmpd]\nhorizon = 0.4\n")
    sec_ini.write_text(f"[zmpd]\nhorizon = 0.4\n[secoc]\nmode = inputs+outputs\nkey_file = {keys}\n")
    common = ["--vehicle", vehicle]
    if replay.main(["-o", str(d / "plain.log")] + common) != 0 or \
            replay.main(["-o", str(d / "signed.log"), "--secoc-key", str(keys)] + common) != 0:
        fail("zmp-replay failed")
    rc0, _ = zmpd(exe, vehicle, str(plain_ini), str(d / "plain.log"), str(d / "out0.log"))
    rc1, err1 = zmpd(exe, vehicle, str(sec_ini), str(d / "signed.log"), str(d / "out1.log"))
    if rc0 or rc1:
        fail(f"zmpd exited {rc0}/{rc1}: {err1}")
    plain, signed = frames(d / "out0.log"), frames(d / "out1.log")
    codec = Codec()
    ver = secoc.Verifier(KEYS[1], [codec.frame_id(n) for n in secoc.OUTPUTS])
    payloads = []
    for fid, data in signed:
        v, p = ver.check(fid, data)
        if v != secoc.OK:
            fail(f"zmpd frame {fid:03X} {data.hex()}: {v}")
        payloads.append((fid, p))
    if payloads != plain or not any(f == codec.frame_id("ZMP_CORRECTION") for f, _ in plain):
        fail(f"signed run differs from the classical one ({len(payloads)} vs {len(plain)} frames)")
    if "auth_fail=0" not in err1 or f"verified={len(frames(d / 'signed.log'))}" not in err1:
        fail(f"unexpected counters: {err1}")

    # one IMU frame with a wrong MAC bit: dropped and counted; the next IMU
    # frame then counts a counter jump (a lost frame costs its successor too)
    lines = (d / "signed.log").read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if " 100##" in ln and k > 100)
    last = lines[i][-1]
    lines[i] = lines[i][:-1] + ("0" if last != "0" else "1")
    (d / "tampered.log").write_text("\n".join(lines) + "\n")
    rc2, err2 = zmpd(exe, vehicle, str(sec_ini), str(d / "tampered.log"), str(d / "out2.log"))
    st0 = sum(1 for f, _ in signed if f == codec.frame_id("ZMP_STATUS"))
    st2 = sum(1 for f, _ in frames(d / "out2.log") if f == codec.frame_id("ZMP_STATUS"))
    if rc2 or "auth_fail=1" not in err2 or "bad_mac=1" not in err2 or \
            "counter_jumps=1" not in err2 or st2 != st0 - 2:
        fail(f"a corrupted MAC: exit {rc2}, {st2} statuses of {st0}: {err2}")

    # a key file others may read: refused, named, no key shown
    os.chmod(keys, 0o640)
    rc3, err3 = zmpd(exe, vehicle, str(sec_ini), str(d / "signed.log"), str(d / "out3.log"))
    if rc3 == 0 or str(keys) not in err3 or "mode 0640" not in err3 or \
            any(k.hex()[:8] in err3.lower() for k in KEYS.values()):
        fail(f"group-readable key file: exit {rc3}: {err3}")
    for p in d.iterdir():
        p.unlink()
    d.rmdir()
    print(f"secoc replay: {len(signed)} zmpd frames signed and verified, payloads equal to the "
          f"classical run; a bad MAC dropped 1 IMU frame; a 0640 key file refused")


if __name__ == "__main__":
    main(*sys.argv[1:3])
