"""Authenticated frames, the profile of daemon/secoc.h, byte for byte.

A secured frame is one CAN FD frame on the message's own id:

    bytes 0..7        the classical payload (Crc and Counter as always)
    next F bytes      the freshness value's F least significant bytes, big-endian
    next M bytes      the M most significant bytes of
                      AES-128-CMAC(key, DataID || payload || FV)

DataID is the CAN id as 4 bytes big-endian (bit 31 set for a 29-bit id), FV
the full 64-bit freshness value, big-endian.  Defaults F = 2, M = 6: a
16-byte frame.  A receiver rebuilds the full FV as the smallest value above
its last accepted one with the received low bytes, accepts it only within its
window and with a matching MAC, and then makes it its last.

Keys: a root-only file of lines "ID HEX32"; freshness: a file of lines
"tx|rx ID BOUND" written ahead with fsync and rename (daemon/README.md).
The CMAC is the `cryptography` package's (OpenSSL), never our own AES.
"""
from __future__ import annotations

import argparse
import hmac
import os
import stat
from dataclasses import dataclass, field
from typing import Iterable, TYPE_CHECKING

from cryptography.hazmat.primitives.ciphers import algorithms
from cryptography.hazmat.primitives.cmac import CMAC

if TYPE_CHECKING:
    from .dbc import Codec

PAYLOAD = 8
KEY_LEN = 16
FV_LIMIT = 1 << 62
RESERVE_DEFAULT = 1024
FD_LENGTHS = (12, 16, 20, 24)

OK, NOT_SECURED, STALE, BAD_MAC = "authentic", "not a secured frame", \
    "freshness outside the window", "MAC verification failed"


class SecocError(Exception):
    """A bad key file, freshness file or profile: the message says which."""


@dataclass(frozen=True)
class Profile:
    fv_len: int = 2
    mac_len: int = 6
    window: int = 1 << 15

    def __post_init__(self) -> None:
        if not 1 <= self.fv_len <= 4 or not 4 <= self.mac_len <= 8:
            raise SecocError(f"freshness {self.fv_len} / MAC {self.mac_len} bytes: "
                             "must be 1-4 / 4-8")
        if PAYLOAD + self.fv_len + self.mac_len not in FD_LENGTHS:
            raise SecocError(f"8 + {self.fv_len} + {self.mac_len} is not a CAN FD length")
        if not 1 <= self.window <= 1 << (8 * self.fv_len):
            raise SecocError(f"window {self.window}: must be 1 to {1 << (8 * self.fv_len)}")

    @property
    def frame_len(self) -> int:
        return PAYLOAD + self.fv_len + self.mac_len


def cmac(key: bytes, msg: bytes) -> bytes:
    """Full AES-128-CMAC (RFC 4493)."""
    c = CMAC(algorithms.AES(key))
    c.update(msg)
    return c.finalize()


def auth_data(fid: int, payload: bytes, fv: int, eff: bool = False) -> bytes:
    data_id = (fid & 0x1FFFFFFF) | 0x80000000 if eff else fid & 0x7FF
    return data_id.to_bytes(4, "big") + bytes(payload) + fv.to_bytes(8, "big")


def sign(key: bytes, fid: int, payload: bytes, fv: int, profile: Profile = Profile(),
         eff: bool = False) -> bytes:
    """The secured frame's data for an 8-byte payload with freshness fv."""
    if len(payload) != PAYLOAD:
        raise ValueError(f"a secured payload is {PAYLOAD} bytes, not {len(payload)}")
    mac = cmac(key, auth_data(fid, payload, fv, eff))
    low = fv & ((1 << (8 * profile.fv_len)) - 1)
    return bytes(payload) + low.to_bytes(profile.fv_len, "big") + mac[:profile.mac_len]


def fv_rebuild(last: int, low: int, fv_len: int) -> int:
    """The smallest freshness value > last whose low fv_len bytes are low."""
    mod = 1 << (8 * fv_len)
    cand = (last & ~(mod - 1)) | (low & (mod - 1))
    return cand + mod if cand <= last else cand


def verify(key: bytes, fid: int, data: bytes, last: int, profile: Profile = Profile(),
           eff: bool = False) -> tuple[str, int | None, bytes | None]:
    """(verdict, full freshness or None, payload or None) of a received frame
    against the last accepted freshness of its id.  Changes nothing."""
    data = bytes(data)
    if len(data) != profile.frame_len:
        return NOT_SECURED, None, None
    payload = data[:PAYLOAD]
    low = int.from_bytes(data[PAYLOAD:PAYLOAD + profile.fv_len], "big")
    cand = fv_rebuild(last, low, profile.fv_len)
    if cand >= FV_LIMIT or cand - last > profile.window:
        return STALE, None, None
    mac = cmac(key, auth_data(fid, payload, cand, eff))[:profile.mac_len]
    if not hmac.compare_digest(mac, data[PAYLOAD + profile.fv_len:]):
        return BAD_MAC, None, None
    return OK, cand, payload


# ---- key file ------------------------------------------------------------------
def load_keys(path: str) -> dict[int, bytes]:
    """{id: key} of a key file; refuses one that group or others may read or
    write, or that neither root nor we own.  Messages never hold a key."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError as e:
        raise SecocError(f"{path}: cannot open key file: {e.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise SecocError(f"{path}: not a regular file")
        mode = stat.S_IMODE(st.st_mode)
        if mode & 0o077:
            raise SecocError(f"{path}: mode {mode:04o}: a key file must not be readable or "
                             f"writable by group or others (chmod 600 {path})")
        if st.st_uid not in (0, os.geteuid()):
            raise SecocError(f"{path}: mode {mode:04o}, owned by uid {st.st_uid}: a key file "
                             f"must be owned by root or this user (uid {os.geteuid()})")
        raw = os.read(fd, 8193)
    finally:
        os.close(fd)
    if len(raw) > 8192:
        raise SecocError(f"{path}: longer than 8192 bytes")
    keys: dict[int, bytes] = {}
    for n, line in enumerate(raw.decode("ascii", "replace").splitlines(), 1):
        line = line.strip()
        if not line or line[0] in "#;":
            continue
        parts = line.split("#", 1)[0].split()
        if not parts[0].isdigit() or int(parts[0]) > 65535:
            raise SecocError(f"{path}:{n}: key id: not a number 0 to 65535")
        kid = int(parts[0])
        if kid in keys:
            raise SecocError(f"{path}:{n}: key {kid}: defined twice")
        if len(parts) != 2 or len(parts[1]) != 32 or \
                any(c not in "0123456789abcdefABCDEF" for c in parts[1]):
            raise SecocError(f"{path}:{n}: key {kid}: not 32 hex digits (an AES-128 key)")
        keys[kid] = bytes.fromhex(parts[1])
    if not keys:
        raise SecocError(f'{path}: no keys (lines "ID HEX32")')
    return keys


def write_keys(path: str, keys: dict[int, bytes]) -> None:
    """A key file as zmpd wants it: mode 0600, ours."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w") as f:
        os.fchmod(f.fileno(), 0o600)
        f.write("# zmp SecOC keys: ID AES-128-KEY (32 hex digits)\n")
        for kid, k in sorted(keys.items()):
            f.write(f"{kid} {k.hex()}\n")


def key_of(path: str, kid: int) -> bytes:
    keys = load_keys(path)
    if kid not in keys:
        raise SecocError(f"{path}: no key {kid}")
    return keys[kid]


# ---- freshness file ------------------------------------------------------------
@dataclass
class Store:
    """Freshness bounds per (direction, id), persisted ahead like zmpd's:
    TX never sends a value >= its bound, RX never accepts one <= its bound
    after a restart.  path None: in memory (offline, tests)."""
    path: str | None = None
    reserve: int = RESERVE_DEFAULT
    bound: dict[tuple[str, int], int] = field(default_factory=dict)    # (dir, id) -> persisted bound
    value: dict[tuple[str, int], int] = field(default_factory=dict)    # TX: next to send; RX: last accepted
    writes: int = 0

    @classmethod
    def open(cls, path: str | None, channels: Iterable[tuple[str, int]],
             reserve: int = RESERVE_DEFAULT) -> "Store":
        st = cls(path, reserve)
        if path and os.path.exists(path):
            with open(path) as f:
                for n, line in enumerate(f, 1):
                    line = line.strip()
                    if not line or line.startswith("#"):
                        continue
                    p = line.split()
                    try:
                        if len(p) != 3 or p[0] not in ("tx", "rx"):
                            raise ValueError
                        key, b = (p[0], int(p[1], 16)), int(p[2])
                    except ValueError:
                        raise SecocError(f'{path}:{n}: not "tx|rx ID VALUE"') from None
                    if not 0 <= b < FV_LIMIT:
                        raise SecocError(f"{path}:{n}: freshness {b}: outside 0 to 2^62")
                    st.bound[key] = max(b, st.bound.get(key, 0))
        for ch in channels:
            st.bound.setdefault(ch, 0)
        for (d, fid), b in st.bound.items():
            if d == "tx":
                st.value[(d, fid)] = b + reserve
                st.bound[(d, fid)] = b + 2 * reserve
            else:
                st.value[(d, fid)] = b
        st.write()
        return st

    def write(self) -> None:
        if not self.path:
            return
        tmp = self.path + ".tmp"
        text = "# zmp freshness bounds (tx: never sent; rx: never accepted again)\n" + "".join(
            f"{d} {fid:03X} {b}\n" for (d, fid), b in sorted(self.bound.items()))
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW, 0o600)
        try:
            os.write(fd, text.encode())
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, self.path)
        dfd = os.open(os.path.dirname(os.path.abspath(self.path)), os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
        self.writes += 1

    def next_tx(self, fid: int) -> int:
        k = ("tx", fid)
        fv = self.value[k]
        if fv >= self.bound[k]:
            self.bound[k] = fv + self.reserve
            self.write()
        self.value[k] = fv + 1
        return fv

    def last_rx(self, fid: int) -> int:
        return self.value[("rx", fid)]

    def accept_rx(self, fid: int, fv: int) -> None:
        k = ("rx", fid)
        if fv > self.bound[k]:
            self.bound[k] = fv + self.reserve
            self.write()
        self.value[k] = fv


class _Party:
    """One side of the secured ids: the key, the profile and the freshness
    store holding (direction, id) for each id.  store: a Store (shared
    between a Signer and a Verifier), or a freshness file name (None: in
    memory)."""
    direction = ""

    def __init__(self, key: bytes, ids: Iterable[int], store: Store | str | None = None,
                 profile: Profile = Profile(),
                 reserve: int = RESERVE_DEFAULT):
        self.key, self.profile, self.ids = key, profile, set(ids)
        self.store = store if isinstance(store, Store) else \
            Store.open(store, [(self.direction, i) for i in ids], reserve)


class Signer(_Party):
    """Signs classical payloads into secured frames, one freshness per id
    ("tx" in the store)."""
    direction = "tx"

    def __init__(self, key: bytes, ids: Iterable[int], store: Store | str | None = None,
                 profile: Profile = Profile(),
                 reserve: int = RESERVE_DEFAULT):
        super().__init__(key, ids, store, profile, reserve)
        self.signed = 0

    def sign(self, fid: int, payload: bytes) -> bytes:
        self.signed += 1
        return sign(self.key, fid, payload, self.store.next_tx(fid), self.profile)


class Verifier(_Party):
    """Checks secured frames of some ids ("rx" in the store); counts what it
    rejects and why."""
    direction = "rx"

    def __init__(self, key: bytes, ids: Iterable[int], store: Store | str | None = None,
                 profile: Profile = Profile(),
                 reserve: int = RESERVE_DEFAULT):
        super().__init__(key, ids, store, profile, reserve)
        self.accepted = 0
        self.rejected: dict[str, int] = {}

    def check(self, fid: int, data: bytes) -> tuple[str, bytes | None]:
        """(verdict, payload): payload only when authentic (then its
        freshness is consumed)."""
        v, fv, payload = verify(self.key, fid, data, self.store.last_rx(fid), self.profile)
        if v != OK:
            self.rejected[v] = self.rejected.get(v, 0) + 1
            return v, None
        assert fv is not None   # an authentic frame has its freshness
        self.store.accept_rx(fid, fv)
        self.accepted += 1
        return OK, payload

    def n_rejected(self) -> int:
        return sum(self.rejected.values())


# ---- the tools' options ----------------------------------------------------------
INPUTS = ("STEERING", "VEHICLE_SPEED", "IMU", "IMU_ATTITUDE", "ROAD")
OUTPUTS = ("ZMP_STATUS", "ZMP_CORRECTION", "ZMP_BRAKE_REQUEST", "ZMP_DIAG", "ZMP_DIAG2")


def add_args(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("authenticated frames (zmpd [secoc])")
    g.add_argument("--secoc-key", metavar="FILE",
                   help="key file (mode 0600, lines 'ID HEX32'): sign the inputs, and "
                        "accept zmpd's frames only when they verify")
    g.add_argument("--input-key-id", type=int, default=2, metavar="N",
                   help="key signing the inputs (zmpd's input_key, default 2)")
    g.add_argument("--output-key-id", type=int, default=1, metavar="N",
                   help="key zmpd signs its outputs with (output_key, default 1)")
    g.add_argument("--secoc-freshness", metavar="FILE",
                   help="freshness file of this side (default: in memory, from 0)")
    g.add_argument("--plain-inputs", action="store_true",
                   help="with --secoc-key: send the inputs classical (zmpd mode = outputs)")


def from_args(a: argparse.Namespace, codec: Codec | None = None, sign: bool = True,
              verify: bool = True) -> tuple[Signer | None, Verifier | None]:
    """(Signer or None, Verifier or None) for the options of add_args.  The
    ids are zmp.dbc's (codec, default a fresh Codec): the messages zmpd's
    [secoc] signs and verifies."""
    if not getattr(a, "secoc_key", None):
        return None, None
    if getattr(a, "binding", None):
        raise SecocError("--secoc-key covers zmp.dbc's messages; not with --binding")
    if codec is None:
        from .dbc import Codec
        codec = Codec()
    keys = load_keys(a.secoc_key)
    sign = sign and not a.plain_inputs
    for kid, want in ((a.input_key_id, sign), (a.output_key_id, verify)):
        if want and kid not in keys:
            raise SecocError(f"{a.secoc_key}: no key {kid}")
    in_ids = [codec.frame_id(n) for n in INPUTS]
    out_ids = [codec.frame_id(n) for n in OUTPUTS]
    store = Store.open(a.secoc_freshness, ([("tx", i) for i in in_ids] if sign else []) +
                       ([("rx", i) for i in out_ids] if verify else []))
    return (Signer(keys[a.input_key_id], in_ids, store) if sign else None,
            Verifier(keys[a.output_key_id], out_ids, store) if verify else None)
