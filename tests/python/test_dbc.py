"""The bus contract as the tools implement it: CRC parameters, Counter rule,
encoding against dbc/zmp.dbc."""
import pytest

from zmptools import dbc
from zmptools.dbc import Codec


def test_crc8_check_value_pins_the_parameters():
    # CRC-8 SAE J1850 (poly 0x1D, init 0xFF, xorout 0xFF): check 0x4B.
    assert dbc.crc8_bytes(b"123456789") == 0x4B
    assert dbc.crc8_bytes(b"") == 0x00


def test_frame_crc_covers_id_low_high_then_bytes_1_to_7():
    data = bytes([0, 0x03, 0x10, 0x20, 0x30, 0x40, 0x50, 0x60])
    # the DBC comment's example: 0x101 -> 0x01 0x01
    assert dbc.frame_crc(0x101, data) == dbc.crc8_bytes(b"\x01\x01" + data[1:])
    assert dbc.frame_crc(0x6F0, data) == dbc.crc8_bytes(b"\xf0\x06" + data[1:])
    # byte 0 (the Crc itself) is not covered
    assert dbc.frame_crc(0x101, b"\xff" + data[1:]) == dbc.frame_crc(0x101, data)


def test_protect_sets_counter_nibble_then_crc():
    raw = bytes([0, 0xA0, 1, 2, 3, 4, 5, 6])
    p = dbc.protect(0x100, raw, 0x1B)
    assert p[1] == 0xAB  # high nibble kept, counter modulo 16
    assert dbc.crc_ok(0x100, p)
    assert dbc.counter_of(p) == 0xB
    bad = bytes([p[0] ^ 1]) + p[1:]
    assert not dbc.crc_ok(0x100, bad)
    assert not dbc.crc_ok(0x100, p[:7])
    # the same payload on another id has another Crc (DataID mode BOTH)
    assert not dbc.crc_ok(0x101, p)


def test_every_single_bit_error_is_caught():
    c = Codec()
    fid, data = c.encode("IMU", {"YawRate": 0.1, "RollRate": -0.2, "LatAccel": 3.0})
    for byte in range(1, 8):
        for bit in range(8):
            d = bytearray(data)
            d[byte] ^= 1 << bit
            assert not dbc.crc_ok(fid, bytes(d))


def test_counter_runs_modulo_16_per_message():
    c = Codec()
    ctr = [dbc.counter_of(c.encode("STEERING", {"RoadWheelAngle": 0.0})[1]) for _ in range(20)]
    assert ctr == [k % 16 for k in range(20)]
    # another message has its own sequence
    assert dbc.counter_of(c.encode("IMU", {})[1]) == 0
    # an explicit counter is used and the sequence continues after it
    assert dbc.counter_of(c.encode("STEERING", {}, counter=9)[1]) == 9
    assert dbc.counter_of(c.encode("STEERING", {})[1]) == 10


def test_encode_decode_round_trip_with_scaling():
    c = Codec()
    fid, data = c.encode("IMU", {"YawRate": -0.5145, "RollRate": 0.4221, "LatAccel": -8.359})
    assert fid == c.frame_id("IMU") and len(data) == 8
    name, sig = c.decode(fid, data)
    assert name == "IMU"
    assert sig["YawRate"] == pytest.approx(-0.5145, abs=1e-4)
    assert sig["RollRate"] == pytest.approx(0.4221, abs=1e-4)
    assert sig["LatAccel"] == pytest.approx(-8.359, abs=1e-3)
    assert sig["Crc"] == data[0]


def test_values_saturate_at_the_signal_range():
    c = Codec()
    _, sig = c.decode(*c.encode("IMU", {"LatAccel": 99.0}))
    assert sig["LatAccel"] == pytest.approx(30.0, abs=1e-3)


def test_cycle_times_come_from_the_dbc():
    c = Codec()
    assert c.cycle_s("IMU") == pytest.approx(0.01)
    assert c.cycle_s("VEHICLE_SPEED") == pytest.approx(0.02)
    assert c.cycle_s("ROAD") == pytest.approx(0.1)
    assert c.cycle_s("ZMP_DIAG") == pytest.approx(1.0)


def test_status_state_enum_decodes_by_name():
    c = Codec()
    msg = c.message("ZMP_STATUS")
    data = msg.encode({"Crc": 0, "Counter": 0, "ImuCounterEcho": 3, "YzmpNow": 0.5,
                       "YzmpPreview": -1.2, "PreviewHorizon": 0.4, "State": 2,
                       "TimeToLift": 0.3})
    data = dbc.protect(msg.frame_id, bytes(data), 0)
    _, sig = c.decode(msg.frame_id, data, choices=True)
    assert str(sig["State"]) == "INTERVENING"
    assert sig["YzmpPreview"] == pytest.approx(-1.2, abs=5e-4)
