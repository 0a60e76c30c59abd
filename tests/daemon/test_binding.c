/*
 * test_binding.c - the generic decoder against cantools (bind_vectors.h:
 * every start bit, both byte orders, signed and unsigned, 1..64 bits), and
 * the binding file: what it accepts, and the file:line: key: what of what
 * it refuses.
 */
#define _GNU_SOURCE
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "binding.h"
#include "crc.h"
#include "frames.h"
#include "bind_vectors.h"

#define N(a) (sizeof(a) / sizeof((a)[0]))

static void test_fields_match_cantools(void **state)
{
    (void)state;
    for (size_t i = 0; i < N(BIND_VEC); i++) {
        const bind_vec *v = &BIND_VEC[i];
        zmpd_field f = { .start = v->start,
                         .length = v->length,
                         .motorola = v->motorola,
                         .is_signed = v->is_signed };
        if (zmpd_field_setup(&f, 8) < 0)
            fail_msg("vector %zu: start %u length %u rejected", i, v->start, v->length);
        uint64_t raw = zmpd_field_raw(&f, v->data);
        const uint64_t mask = v->length == 64 ? UINT64_MAX : (UINT64_C(1) << v->length) - 1;
        if (raw != (v->raw & mask))
            fail_msg("vector %zu (%s start %u len %u): raw %llx, cantools %llx", i,
                     v->motorola ? "motorola" : "intel", v->start, v->length,
                     (unsigned long long)raw, (unsigned long long)(v->raw & mask));
        if (v->is_signed) {
            int64_t want;
            memcpy(&want, &v->raw, sizeof want);
            assert_true(zmpd_field_signed(&f, raw) == want);
            assert_true(zmpd_field_value(&f, v->data) == (double)want);
        } else {
            assert_true(zmpd_field_value(&f, v->data) == (double)raw);
        }
    }
}

/* A field that does not fit the frame is refused, whatever the order. */
static void test_fields_that_do_not_fit(void **state)
{
    (void)state;
    zmpd_field f = { .start = 60, .length = 8 };
    assert_int_equal(zmpd_field_setup(&f, 8), -1);
    f = (zmpd_field){ .start = 0, .length = 17 };
    assert_int_equal(zmpd_field_setup(&f, 2), -1);
    f = (zmpd_field){ .start = 0, .length = 16 };
    assert_int_equal(zmpd_field_setup(&f, 2), 0);
    /* Motorola: start 7 is the MSB of byte 0; 64 bits fill the frame. */
    f = (zmpd_field){ .start = 7, .length = 64, .motorola = 1 };
    assert_int_equal(zmpd_field_setup(&f, 8), 0);
    f = (zmpd_field){ .start = 0, .length = 2, .motorola = 1 }; /* runs into byte 1 */
    assert_int_equal(zmpd_field_setup(&f, 1), -1);
    f = (zmpd_field){ .start = 0, .length = 0 };
    assert_int_equal(zmpd_field_setup(&f, 8), -1);
}

/* ---- binding files -------------------------------------------------------- */
static char err[512];

static int parse(const char *text, zmpd_binding *b)
{
    err[0] = '\0';
    return zmpd_binding_parse(text, strlen(text), "t.ini", b, err, sizeof err);
}

/* A vehicle-like layout: Motorola, offsets, km/h, a wheel angle, a J1939
 * message, a multiplexed roll rate, a counter, a Toyota checksum. */
static const char *const CAR = "[binding]\n"
                               "name = car\n"
                               "steering_ratio = 16 ; road-wheel = SWA / 16\n"
                               "[output]\n"
                               "status = 0x7A0\n"
                               "correction = 0x000007A1\n"
                               "diag = 0x7A2\n"
                               "[message KIN]\n"
                               "id = 0x24\n"
                               "length = 8\n"
                               "cycle_ms = 10\n"
                               "checksum_start_bit = 63\n"
                               "checksum_length = 8\n"
                               "checksum_byte_order = motorola\n"
                               "checksum_kind = toyota\n"
                               "[input Vehicle.AngularVelocity.Yaw]\n"
                               "message = KIN\n"
                               "start_bit = 1\n"
                               "length = 10\n"
                               "byte_order = motorola\n"
                               "factor = 1\n"
                               "offset = -512\n"
                               "unit = deg/s\n"
                               "scale = 0.017453292519943295\n"
                               "invert = 1\n"
                               "[input lat_accel]\n"
                               "message = KIN\n"
                               "start_bit = 17\n"
                               "length = 10\n"
                               "byte_order = motorola\n"
                               "factor = 0.03\n"
                               "offset = -15.36\n"
                               "scale = 9.80665\n"
                               "[message SWA]\n"
                               "id = 0x25\n"
                               "length = 8\n"
                               "cycle_ms = 12\n"
                               "[input steering_wheel_angle]\n"
                               "message = SWA\n"
                               "start_bit = 3\n"
                               "length = 12\n"
                               "byte_order = motorola\n"
                               "signed = 1\n"
                               "factor = 1.5\n"
                               "scale = 0.017453292519943295\n"
                               "minimum = -1500\n"
                               "maximum = 1500\n"
                               "[message SPD]\n"
                               "pgn = 65265\n"
                               "source_address = 0x0B\n"
                               "length = 8\n"
                               "cycle_ms = 100\n"
                               "counter_start_bit = 0\n"
                               "counter_length = 4\n"
                               "counter_modulus = 15\n"
                               "[input speed]\n"
                               "message = SPD\n"
                               "start_bit = 8\n"
                               "length = 16\n"
                               "factor = 0.00390625\n"
                               "scale = 0.2777777777777778\n"
                               "[message ARI]\n"
                               "pgn = 61482\n"
                               "length = 8\n"
                               "cycle_ms = 10\n"
                               "mux_start_bit = 0\n"
                               "mux_length = 4\n"
                               "[input roll_rate]\n"
                               "message = ARI\n"
                               "mux_value = 2\n"
                               "start_bit = 16\n"
                               "length = 16\n"
                               "factor = 0.0001\n"
                               "offset = -3.2\n";

static void test_vehicle_layout(void **state)
{
    (void)state;
    static zmpd_binding b;
    if (parse(CAR, &b) < 0)
        fail_msg("%s", err);
    assert_int_equal(b.n_msg, 4);
    assert_int_equal(b.sample, b.q_msg[ZMPD_Q_YAW_RATE]); /* default sample_on */
    assert_int_equal(b.out[ZMPD_OUT_STATUS].ext, 0);
    assert_int_equal(b.out[ZMPD_OUT_CORRECTION].ext, 1); /* eight digits */
    /* no brake id: that binding cannot brake (zmpd_config_check) */
    assert_int_equal(b.out_set, ZMPD_OUT_REQUIRED);

    /* KIN: yaw 0x2FF -> (767 - 512) deg/s, inverted; ay raw 0x155. */
    zmpd_frame f = { .id = 0x24, .len = 8 };
    f.data[0] = 0x02; /* Motorola start 1, 10 bits: bits 1..0 of byte 0 */
    f.data[1] = 0xFF; /* then byte 1 */
    f.data[2] = 0x01; /* ay start 17: bits 1..0 of byte 2 = 01 */
    f.data[3] = 0x55; /* then byte 3: raw 0x155 = 341 */
    unsigned s = 8 + 0x24;
    for (int i = 0; i < 7; i++)
        s += f.data[i];
    f.data[7] = (uint8_t)s;
    zmpd_decoded d;
    assert_int_equal(zmpd_frame_decode(&b, &f, &d), ZMPD_V_OK);
    assert_true(d.present == (ZMPD_QBIT(ZMPD_Q_YAW_RATE) | ZMPD_QBIT(ZMPD_Q_LAT_ACCEL)));
    assert_float_equal(d.q[ZMPD_Q_YAW_RATE], -(767.0 - 512.0) * M_PI / 180.0, 1e-12);
    assert_float_equal(d.q[ZMPD_Q_LAT_ACCEL], (341 * 0.03 - 15.36) * 9.80665, 1e-9);
    f.data[7] ^= 1;
    assert_int_equal(zmpd_frame_decode(&b, &f, &d), ZMPD_V_BAD_CRC);
    f.len = 7;
    assert_int_equal(zmpd_frame_decode(&b, &f, &d), ZMPD_V_BAD_LENGTH);

    /* SWA: signed Motorola 12 bits from bit 3: -100 raw = 0xF9C. */
    zmpd_frame w = { .id = 0x25, .len = 8 };
    w.data[0] = 0x0F;
    w.data[1] = 0x9C;
    assert_int_equal(zmpd_frame_decode(&b, &w, &d), ZMPD_V_OK);
    assert_float_equal(d.q[ZMPD_Q_STEER], -100 * 1.5 * (M_PI / 180.0) / 16.0, 1e-12);
    w.data[0] = 0x04; /* +1024 * 1.5 = 1536 > 1500: out of range */
    w.data[1] = 0x00;
    assert_int_equal(zmpd_frame_decode(&b, &w, &d), ZMPD_V_OUT_OF_RANGE);
    w.flags = ZMPD_FRAME_EFF;
    assert_int_equal(zmpd_frame_decode(&b, &w, &d), ZMPD_V_FOREIGN);

    /* J1939 CCVS1 at any priority from SA 0x0B, not from another SA. */
    zmpd_frame c = { .id = 0x18FEF10B, .len = 8, .flags = ZMPD_FRAME_EFF };
    c.data[0] = 7;
    c.data[1] = 0x00;
    c.data[2] = 0x64; /* 100 km/h */
    assert_int_equal(zmpd_frame_decode(&b, &c, &d), ZMPD_V_OK);
    assert_true(d.has_counter && d.counter == 7);
    assert_float_equal(d.q[ZMPD_Q_SPEED], 100.0 / 3.6, 1e-9);
    c.id = 0x0CFEF10B;
    assert_int_equal(zmpd_frame_decode(&b, &c, &d), ZMPD_V_OK);
    c.id = 0x18FEF117;
    assert_int_equal(zmpd_frame_decode(&b, &c, &d), ZMPD_V_FOREIGN);
    /* ... and its modulus-15 counter wraps 14 -> 0. */
    zmpd_supervisor sup;
    zmpd_supervisor_init(&sup, &b, 3);
    d.msg = b.q_msg[ZMPD_Q_SPEED];
    d.counter = 13;
    assert_int_equal(zmpd_supervise_frame(&sup, &d, 0), ZMPD_V_OK);
    d.counter = 14;
    assert_int_equal(zmpd_supervise_frame(&sup, &d, 1), ZMPD_V_OK);
    d.counter = 0;
    assert_int_equal(zmpd_supervise_frame(&sup, &d, 2), ZMPD_V_OK);
    d.counter = 2;
    assert_int_equal(zmpd_supervise_frame(&sup, &d, 3), ZMPD_V_COUNTER_JUMP);

    /* ARI, a PDU1 PGN from any SA: the roll rate only under mux 2. */
    zmpd_frame r = { .id = 0x0CF02A80, .len = 8, .flags = ZMPD_FRAME_EFF };
    r.data[0] = 2;
    r.data[2] = 0x10;
    r.data[3] = 0x7D; /* 32016 * 1e-4 - 3.2 */
    assert_int_equal(zmpd_frame_decode(&b, &r, &d), ZMPD_V_OK);
    assert_true(d.present == ZMPD_QBIT(ZMPD_Q_ROLL_RATE));
    assert_float_equal(d.q[ZMPD_Q_ROLL_RATE], 32016 * 1e-4 - 3.2, 1e-12);
    r.data[0] = 3;
    assert_int_equal(zmpd_frame_decode(&b, &r, &d), ZMPD_V_OK);
    assert_int_equal(d.present, 0);

    /* Socket filters: one per message, the J1939 ones on the PGN. */
    uint32_t ids[8], masks[8];
    int n = zmpd_binding_filters(&b, ids, masks, 8);
    assert_int_equal(n, 4);
    assert_true(ids[0] == 0x24 && masks[0] == (0x7FFu | 0xC0000000u));
    assert_true(ids[2] == (0x80000000u | 0xFEF10Bu) && masks[2] == (0x03FFFFFFu | 0xC0000000u));
    assert_true(masks[3] == (0x03FFFF00u | 0xC0000000u)); /* PF 0xF0: PDU2 */
}

/* The default binding is bindings/zmp.bind.ini: the zmp.dbc layout. */
static void test_default_binding(void **state)
{
    (void)state;
    const zmpd_binding *b = zmpd_binding_default();
    assert_int_equal(b->n_msg, 5);
    assert_string_equal(b->msg[b->sample].name, "IMU");
    assert_int_equal(b->out[ZMPD_OUT_STATUS].id, 0x180);
    assert_int_equal(b->out[ZMPD_OUT_CORRECTION].id, 0x0C0);
    assert_int_equal(b->out[ZMPD_OUT_DIAG].id, 0x6F0);
    assert_int_equal(b->out[ZMPD_OUT_BRAKE].id, 0x0C1);
    assert_int_equal(b->out_set, (1u << ZMPD_OUT_COUNT) - 1u);
    static zmpd_binding f;
    if (zmpd_binding_load(ZMP_SRCDIR "/bindings/zmp.bind.ini", &f, err, sizeof err) < 0)
        fail_msg("%s", err);
    assert_int_equal(memcmp(&f, b, sizeof f), 0);
}

typedef struct bad_case {
    const char *edit_from, *edit_to; /* applied to CAR */
    const char *want;                /* expected in the message */
} bad_case;

static const bad_case BAD[] = {
    { "[message KIN]\n", "[message KIN]\nbogus = 1\n",
      "t.ini:9: bogus: unknown key in [message KIN]" },
    { "id = 0x24\n", "id = 0x24\nid = 0x25\n", "t.ini:10: id: given twice" },
    { "start_bit = 1\n", "start_bit = 64\n", "t.ini:18: start_bit: '64' is not a bit number" },
    { "length = 10\n", "length = 0\n", "t.ini:19: length: '0' is not a length" },
    { "byte_order = motorola\nfactor = 1\n", "byte_order = big\nfactor = 1\n",
      "t.ini:20: byte_order: 'big' is not intel or motorola" },
    { "factor = 1\n", "factor = 0\n", "t.ini:21: factor: 0: must be non-zero" },
    { "factor = 1\n", "factor = 1e999\n", "t.ini:21: factor: '1e999' is not a finite number" },
    { "message = KIN\nstart_bit = 1", "message = NOPE\nstart_bit = 1",
      "t.ini:17: message: no [message NOPE]" },
    { "[input lat_accel]", "[input lateral]", "t.ini:26: [input lateral]: unknown input" },
    { "[input lat_accel]", "[input Vehicle.AngularVelocity.Yaw]", "is already bound at line 16" },
    { "cycle_ms = 12\n", "", "t.ini:34: [message SWA]: cycle_ms: missing" },
    { "id = 0x25\n", "id = 0x25\npgn = 65265\n", "give exactly one of id and pgn" },
    { "steering_ratio = 16 ; road-wheel = SWA / 16\n", "",
      "steering_wheel_angle needs steering_ratio" },
    { "status = 0x7A0\n", "status = 0x25\n", "t.ini:5: status: 0x25 is an input: [message SWA]" },
    { "diag = 0x7A2\n", "diag = 0x7A0\n", "t.ini:7: diag: same id as status" },
    { "diag = 0x7A2\n", "", "[output]: diag: missing" },
    { "diag = 0x7A2\n", "diag = 0x7A2\nbrake = 0x7A0\n", "t.ini:8: brake: same id as status" },
    { "diag = 0x7A2\n", "diag = 0x7A2\nbrake = 0x7A3\n",
      "t.ini:8: brake: same id as ZMP_DIAG2 (diag + 1)" },
    { "diag = 0x7A2\n", "diag = 0x7A2\nbrake = 0x25\n",
      "t.ini:8: brake: 0x25 is an input: [message SWA]" },
    { "start_bit = 17\n", "start_bit = 3\n", "overlaps" },
    { "checksum_start_bit = 63\n", "checksum_start_bit = 51\n",
      "t.ini:8: checksum_kind: this kind needs an unsigned 8-bit checksum on one byte" },
    { "checksum_kind = toyota\n", "checksum_kind = honda\n",
      "t.ini:15: checksum_kind: 'honda' is not zmp_crc8 or toyota" },
    { "counter_modulus = 15\n", "counter_modulus = 17\n",
      "counter_modulus: 17 exceeds the 16 values of 4 bits" },
    { "mux_value = 2\n", "mux_value = 16\n", "mux_value: 16 does not fit the 4-bit multiplexer" },
    { "mux_start_bit = 0\nmux_length = 4\n", "", "mux_value: [message ARI] has no mux_start_bit" },
    { "source_address = 0x0B\n", "source_address = 254\n",
      "source_address: '254' is not a J1939 source address" },
    { "pgn = 61482\n", "pgn = 61185\n", "a PDU1 PGN (PF < 240) has a zero PS byte" },
    { "pgn = 61482\n", "pgn = 65265\n", "matches the same frames as [message SPD]" },
    { "[input lat_accel]", "[input roll_angle]", "no [input lat_accel]" },
    { "[binding]\n", "[bindings]\n", "t.ini:1: [bindings]: unknown section" },
    { "name = car\n", "name car\n", "t.ini:2: expected KEY = VALUE" },
    { "[output]\n", "[output\n", "t.ini:4: a section header is [NAME]" },
    { "[message SWA]\n", "[message KIN]\n",
      "t.ini:34: [message KIN]: message given twice (first at line 8)" },
    { "unit = deg/s\n", "unit = deg/s\nsample_on = KIN\n",
      "t.ini:24: sample_on: unknown key in [input Vehicle.AngularVelocity.Yaw]" },
    { "name = car\n", "name = car\nsample_on = NOPE\n", "t.ini:3: sample_on: no [message NOPE]" },
    { "steering_ratio = 16", "steering_ratio = 0.5",
      "steering_ratio: '0.5' is not a ratio in [1, 100]" },
    { "length = 8\ncycle_ms = 10\nchecksum", "length = 9\ncycle_ms = 10\nchecksum",
      "length: '9' is not a frame length" },
};

static void test_bad_bindings(void **state)
{
    (void)state;
    static char text[8192];
    static zmpd_binding b;
    for (size_t i = 0; i < N(BAD); i++) {
        const char *at = strstr(CAR, BAD[i].edit_from);
        if (!at)
            fail_msg("case %zu: '%s' not in the base file", i, BAD[i].edit_from);
        size_t pre = (size_t)(at - CAR);
        snprintf(text, sizeof text, "%.*s%s%s", (int)pre, CAR, BAD[i].edit_to,
                 at + strlen(BAD[i].edit_from));
        if (parse(text, &b) == 0)
            fail_msg("case %zu: accepted", i);
        if (!strstr(err, BAD[i].want))
            fail_msg("case %zu: message '%s', want '%s'", i, err, BAD[i].want);
    }
    /* Not a file of this kind at all. */
    assert_int_equal(parse("", &b), -1);
    assert_non_null(strstr(err, "no [message NAME] section"));
    assert_int_equal(parse("key = 1\n", &b), -1);
    assert_non_null(strstr(err, "t.ini:1: key: outside any section"));
    static char longline[1024];
    memset(longline, 'x', sizeof longline - 1);
    assert_int_equal(parse(longline, &b), -1);
    assert_non_null(strstr(err, "t.ini:1: line longer than"));
    assert_int_equal(zmpd_binding_load("/nonexistent.ini", &b, err, sizeof err), -1);
    assert_non_null(strstr(err, "/nonexistent.ini: cannot open"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fields_match_cantools), cmocka_unit_test(test_fields_that_do_not_fit),
        cmocka_unit_test(test_vehicle_layout),        cmocka_unit_test(test_default_binding),
        cmocka_unit_test(test_bad_bindings),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
