/*
 * test_frames.c - zmpd's bus contract in C against cantools' Python codec
 * (vectors.h), the CRC and counter rule, the candump -L parser and
 * writer, supervision and the INI settings.
 */
#define _GNU_SOURCE
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <errno.h>
#include <fcntl.h>
#include <unistd.h>
#include <cmocka.h>

#include "bus.h"
#include "config.h"
#include "crc.h"
#include "frames.h"
#include "trust.h"
#include "sim_frames.h"
#include "tables.h"
#include "vectors.h"
#include "zmp_dbc_vehicle.h"

#define N(a) (sizeof(a) / sizeof((a)[0]))

static zmpd_frame mkframe(uint32_t id, const uint8_t data[8])
{
    zmpd_frame f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = 8;
    memcpy(f.data, data, 8);
    return f;
}

static void test_crc_parameters(void **state)
{
    (void)state;
    /* The catalogue check value of CRC-8/SAE-J1850. */
    assert_int_equal(zmpd_crc8_bytes((const uint8_t *)"123456789", 9), 0x4b);
    const uint8_t d[8] = { 0, 0x13, 0x37, 0, 0xff, 1, 2, 3 };
    const uint8_t seq[9] = { 0x01, 0x01, 0x13, 0x37, 0, 0xff, 1, 2, 3 };
    assert_int_equal(zmpd_crc8(0x101, d), zmpd_crc8_bytes(seq, 9));
}

#define BIND zmpd_binding_default()
#define OUT(k) (BIND->out[k])

/* The values of a decoded zmp.dbc frame in the order of its signals. */
static void zmp_values(const zmpd_decoded *d, double v[3])
{
    static const int order[][3] = {
        { ZMPD_Q_YAW_RATE, ZMPD_Q_ROLL_RATE, ZMPD_Q_LAT_ACCEL },
        { ZMPD_Q_STEER, -1, -1 },
        { ZMPD_Q_SPEED, -1, -1 },
        { ZMPD_Q_ROLL_ANGLE, -1, -1 },
        { ZMPD_Q_BANK, -1, -1 },
    };
    const uint32_t id = BIND->msg[d->msg].id;
    assert_true(id >= 0x100 && id <= 0x104);
    for (int k = 0; k < 3; k++) {
        int q = order[id - 0x100][k];
        v[k] = q >= 0 ? d->q[q] : 0.0;
        if (q >= 0)
            assert_true(d->present & ZMPD_QBIT(q));
    }
}

static void test_input_vectors_decode(void **state)
{
    (void)state;
    for (size_t i = 0; i < N(VEC_IN); i++) {
        const vec_in *v = &VEC_IN[i];
        zmpd_frame f = mkframe(v->id, v->data);
        zmpd_decoded d;
        zmpd_verdict r = zmpd_frame_decode(BIND, &f, &d);
        if ((int)r != v->verdict)
            fail_msg("vector %zu (%s): verdict %s, want %d", i, v->name, zmpd_verdict_name(r),
                     v->verdict);
        if (r != ZMPD_V_OK)
            continue;
        assert_int_equal(d.counter, v->counter);
        assert_int_equal(BIND->msg[d.msg].id, v->id);
        double vals[3];
        zmp_values(&d, vals);
        for (int k = 0; k < 3; k++)
            assert_float_equal(vals[k], v->v[k], 1e-12);
    }
}

/* The VEHICLE-side encoders (used by the simulated logs) give the bytes
 * Python gives. */
static void test_input_vectors_encode(void **state)
{
    (void)state;
    for (size_t i = 0; i < N(VEC_IN); i++) {
        const vec_in *v = &VEC_IN[i];
        if (v->verdict != VEC_OK)
            continue;
        zmpd_frame f;
        switch (v->id) {
        case 0x101: zsim_steering(v->v[0], v->counter, &f); break;
        case 0x102: zsim_speed(v->v[0], v->counter, &f); break;
        case 0x100: zsim_imu(v->v[0], v->v[1], v->v[2], v->counter, &f); break;
        case 0x103: zsim_attitude(v->v[0], v->counter, &f); break;
        case 0x104: zsim_road(v->v[0], v->counter, &f); break;
        default: fail();
        }
        assert_int_equal(f.id, v->id);
        assert_memory_equal(f.data, v->data, 8);
    }
}

static void test_status_vectors(void **state)
{
    (void)state;
    for (size_t i = 0; i < N(VEC_STATUS); i++) {
        const vec_status *v = &VEC_STATUS[i];
        zmpd_status_msg m = {
            v->now, v->preview, v->horizon, v->ttl, (zmpd_state)v->state, v->echo
        };
        zmpd_frame f;
        zmpd_encode_status(&m, v->counter, OUT(ZMPD_OUT_STATUS), &f);
        assert_int_equal(f.id, 0x180);
        assert_int_equal(f.len, 8);
        assert_memory_equal(f.data, v->data, 8);
    }
}

static void test_correction_vectors(void **state)
{
    (void)state;
    for (size_t i = 0; i < N(VEC_CORR); i++) {
        const vec_corr *v = &VEC_CORR[i];
        zmpd_frame f;
        /* the bus's 3 is the library's ZMP_STRATEGY_MPC */
        zmpd_encode_correction(v->steer, v->active,
                               v->strategy == 3 ? ZMP_STRATEGY_MPC : v->strategy, v->fallback,
                               v->counter, OUT(ZMPD_OUT_CORRECTION), &f);
        assert_int_equal(f.id, 0x0c0);
        assert_memory_equal(f.data, v->data, 8);
    }
}

static void test_brake_vectors(void **state)
{
    (void)state;
    for (size_t i = 0; i < N(VEC_BRAKE); i++) {
        const vec_brake *v = &VEC_BRAKE[i];
        const zmpd_brake_msg m = {
            v->force, v->mz,     v->ax,
            v->side,  v->active, v->strategy == 2 ? ZMPD_STRATEGY_BRAKE_STEER : ZMPD_STRATEGY_BRAKE
        };
        zmpd_frame f;
        assert_int_equal(zmpd_encode_brake(&m, v->counter, OUT(ZMPD_OUT_BRAKE), &f), 0);
        assert_int_equal(f.id, 0x0c1);
        assert_memory_equal(f.data, v->data, 8);
    }
}

/* Beyond the DBC's range the request saturates; a NaN anywhere releases
 * the brakes (counted by the caller), as an inactive request does. */
static void test_brake_saturation_and_nan(void **state)
{
    (void)state;
    const zmpd_outid br = OUT(ZMPD_OUT_BRAKE);
    zmpd_frame a, b;
    const zmpd_brake_msg big = { 1e6, -1e9, 99.0, -1, 1, ZMPD_STRATEGY_BRAKE };
    const zmpd_brake_msg top = { 60000.0, -60000.0, 15.0, -1, 1, ZMPD_STRATEGY_BRAKE };
    assert_int_equal(zmpd_encode_brake(&big, 4, br, &a), 0);
    assert_int_equal(zmpd_encode_brake(&top, 4, br, &b), 0);
    assert_memory_equal(a.data, b.data, 8);
    const zmpd_brake_msg off = { 0.0, 0.0, 0.0, 0, 0, ZMPD_STRATEGY_BRAKE };
    assert_int_equal(zmpd_encode_brake(&off, 4, br, &b), 0);
    for (int i = 0; i < 3; i++) {
        zmpd_brake_msg m = { 5000.0, 4000.0, 1.5, 1, 1, ZMPD_STRATEGY_BRAKE };
        double *v[3] = { &m.force, &m.mz, &m.ax };
        *v[i] = NAN;
        assert_int_equal(zmpd_encode_brake(&m, 4, br, &a), 1);
        assert_memory_equal(a.data, b.data, 8);
    }
    /* an inactive request carries no force, whatever it was given */
    const zmpd_brake_msg stale = { 5000.0, 4000.0, 1.5, 1, 0, ZMPD_STRATEGY_BRAKE };
    assert_int_equal(zmpd_encode_brake(&stale, 4, br, &a), 0);
    assert_memory_equal(a.data, b.data, 8);
}

static void test_diag_vectors(void **state)
{
    (void)state;
    for (size_t i = 0; i < N(VEC_DIAG); i++) {
        const vec_diag *v = &VEC_DIAG[i];
        zmpd_diag_msg m = { v->v[0], v->v[1], v->v[2], v->v[3], v->v[4], v->v[5], v->v[6] };
        zmpd_frame f;
        zmpd_encode_diag(&m, v->counter, OUT(ZMPD_OUT_DIAG), &f);
        assert_int_equal(f.id, 0x6f0);
        assert_memory_equal(f.data, v->data, 8);
    }
}

/* Outside the DBC range the encoders saturate instead of wrapping. */
static void test_output_saturation(void **state)
{
    (void)state;
    zmpd_frame a, b;
    zmpd_status_msg big = { 10.0, -1e9, 9.0, 50.0, ZMPD_STATE_WARNING, 1 };
    zmpd_status_msg sat = { 4.0, -4.0, 2.55, 10.22, ZMPD_STATE_WARNING, 1 };
    const zmpd_outid st = OUT(ZMPD_OUT_STATUS), dg = OUT(ZMPD_OUT_DIAG),
                     co = OUT(ZMPD_OUT_CORRECTION);
    assert_int_equal(zmpd_encode_status(&big, 0, st, &a), 0);
    assert_int_equal(zmpd_encode_status(&sat, 0, st, &b), 0);
    assert_memory_equal(a.data, b.data, 8);
    assert_int_equal(zmpd_encode_correction(-3.0, 1, 1, 0, 2, co, &a), 0);
    assert_int_equal(zmpd_encode_correction(-0.8, 1, 1, 0, 2, co, &b), 0);
    assert_memory_equal(a.data, b.data, 8);
    zmpd_diag_msg many = { 1000, 1000, 1000, 1000, 1000, 1000, 1000 };
    zmpd_diag_msg full = { 15, 255, 255, 255, 255, 255, 255 };
    zmpd_encode_diag(&many, 3, dg, &a);
    zmpd_encode_diag(&full, 3, dg, &b);
    assert_memory_equal(a.data, b.data, 8);
}

/* A NaN is a bad value, counted by the caller, never encoded as a number:
 * each one alone makes the status DEGRADED with no yZMP and no time to
 * lift, and a correction a hand-back. */
static void test_output_nan(void **state)
{
    (void)state;
    zmpd_frame a, b;
    const zmpd_outid st = OUT(ZMPD_OUT_STATUS), co = OUT(ZMPD_OUT_CORRECTION);
    const zmpd_status_msg degraded = { 0.0, 0.0, 0.4, -1.0, ZMPD_STATE_DEGRADED, 5 };
    assert_int_equal(zmpd_encode_status(&degraded, 7, st, &b), 0);
    for (int i = 0; i < 4; i++) {
        zmpd_status_msg m = { 0.3, 0.9, 0.4, 0.5, ZMPD_STATE_WARNING, 5 };
        double *v[4] = { &m.yzmp_now, &m.yzmp_preview, &m.horizon, &m.time_to_lift };
        *v[i] = NAN;
        assert_int_equal(zmpd_encode_status(&m, 7, st, &a), 1);
        if (i != 2) /* a NaN horizon is sent as 0 s */
            assert_memory_equal(a.data, b.data, 8);
        struct zmp_dbc_vehicle_zmp_status_t s; /* as the vehicle reads it */
        assert_int_equal(zmp_dbc_vehicle_zmp_status_unpack(&s, a.data, 8), 0);
        assert_int_equal(s.state, ZMPD_STATE_DEGRADED);
        assert_int_equal(s.yzmp_now, 0);
        assert_int_equal(s.yzmp_preview, 0);
        assert_int_equal(s.time_to_lift, ZMP_DBC_VEHICLE_ZMP_STATUS_TIME_TO_LIFT_NONE_CHOICE);
    }
    assert_int_equal(zmpd_encode_correction(NAN, 1, 1, 1, 2, co, &a), 1);
    assert_int_equal(zmpd_encode_correction(0.0, 0, 1, 0, 2, co, &b), 0);
    assert_memory_equal(a.data, b.data, 8);
}

static void test_counter_rule(void **state)
{
    (void)state;
    zmpd_seq s = { 0, 0 };
    assert_int_equal(zmpd_seq_check(&s, 14), ZMPD_SEQ_INIT);
    assert_int_equal(zmpd_seq_check(&s, 15), ZMPD_SEQ_OK);
    assert_int_equal(zmpd_seq_check(&s, 0), ZMPD_SEQ_OK);   /* wraps */
    assert_int_equal(zmpd_seq_check(&s, 0), ZMPD_SEQ_JUMP); /* repeated */
    assert_int_equal(zmpd_seq_check(&s, 1), ZMPD_SEQ_OK);   /* resynchronised */
    assert_int_equal(zmpd_seq_check(&s, 5), ZMPD_SEQ_JUMP);
    assert_int_equal(zmpd_seq_check(&s, 6), ZMPD_SEQ_OK);
    zmpd_seq_reset(&s);
    assert_int_equal(zmpd_seq_check(&s, 9), ZMPD_SEQ_INIT);
}

static void test_decode_rejects(void **state)
{
    (void)state;
    zmpd_frame f;
    zsim_imu(0.1, 0.2, 3.0, 4, &f);
    zmpd_decoded d;
    assert_int_equal(zmpd_frame_decode(BIND, &f, &d), ZMPD_V_OK);
    zmpd_frame g = f;
    g.len = 7;
    assert_int_equal(zmpd_frame_decode(BIND, &g, &d), ZMPD_V_BAD_LENGTH);
    g = f;
    g.flags = ZMPD_FRAME_EFF; /* the same id as a 29-bit id is another frame */
    assert_int_equal(zmpd_frame_decode(BIND, &g, &d), ZMPD_V_FOREIGN);
    g = f;
    g.flags = ZMPD_FRAME_RTR;
    assert_int_equal(zmpd_frame_decode(BIND, &g, &d), ZMPD_V_FOREIGN);
    g = f;
    g.id = 0x180; /* our own output is not an input */
    assert_int_equal(zmpd_frame_decode(BIND, &g, &d), ZMPD_V_FOREIGN);
    /* Every single-bit error in the payload is caught. */
    for (int byte = 0; byte < 8; byte++)
        for (int bit = 0; bit < 8; bit++) {
            g = f;
            g.data[byte] ^= (uint8_t)(1u << bit);
            assert_int_equal(zmpd_frame_decode(BIND, &g, &d), ZMPD_V_BAD_CRC);
        }
    /* Unused bits must be 0, even under a good CRC. */
    zsim_steering(0.1, 3, &f);
    f.data[5] = 0x01;
    zmpd_e2e_protect(f.id, f.data, 3);
    assert_int_equal(zmpd_frame_decode(BIND, &f, &d), ZMPD_V_UNUSED_BITS);
    zsim_imu(0.1, 0.2, 3.0, 4, &f);
    f.data[1] |= 0x80;
    zmpd_e2e_protect(f.id, f.data, 4);
    assert_int_equal(zmpd_frame_decode(BIND, &f, &d), ZMPD_V_UNUSED_BITS);
    /* The id is protected too: the same payload under another input id. */
    zsim_road(0.1, 2, &f);
    f.id = 0x103;
    assert_int_equal(zmpd_frame_decode(BIND, &f, &d), ZMPD_V_BAD_CRC);
}

/* Staleness and re-qualification: an input is used only after a run of
 * qualify_frames in-sequence frames, and after any gap or jump again. */
static void test_supervision(void **state)
{
    (void)state;
    zmpd_supervisor s;
    zmpd_supervisor_init(&s, BIND, 3);
    const int64_t ms = 1000000;
    /* Messages 0, 1, 2 of bindings/zmp.bind.ini. */
    assert_string_equal(BIND->msg[0].name, "IMU");
    assert_string_equal(BIND->msg[1].name, "STEERING");
    assert_string_equal(BIND->msg[2].name, "VEHICLE_SPEED");
    zmpd_decoded imu = { .msg = 0, .has_counter = 1 };
    zmpd_decoded steer = { .msg = 1, .has_counter = 1 };
    zmpd_decoded speed = { .msg = 2, .has_counter = 1 };
    assert_false(zmpd_supervisor_required_ok(&s));
    assert_int_equal(zmpd_supervise_frame(&s, &imu, 0), ZMPD_V_OK);
    assert_int_equal(zmpd_supervise_frame(&s, &steer, 0), ZMPD_V_OK);
    assert_int_equal(zmpd_supervise_frame(&s, &speed, 0), ZMPD_V_OK);
    assert_true(zmpd_supervisor_required_ok(&s));
    /* IMU: 10 ms cycle, stale after more than 30 ms; speed 20 ms -> 60. */
    assert_int_equal(zmpd_supervise_tick(&s, 30 * ms), 0);
    unsigned went = zmpd_supervise_tick(&s, 31 * ms);
    assert_int_equal(went, (1u << 0) | (1u << 1));
    assert_false(zmpd_supervisor_required_ok(&s));
    assert_int_equal(zmpd_supervise_tick(&s, 61 * ms), 1u << 2);
    /* Back after a gap: any counter starts a new sequence. */
    imu.counter = 9;
    assert_int_equal(zmpd_supervise_frame(&s, &imu, 70 * ms), ZMPD_V_OK);
    imu.counter = 11;
    assert_int_equal(zmpd_supervise_frame(&s, &imu, 80 * ms), ZMPD_V_COUNTER_JUMP);
}

/* Staleness and re-qualification: a message is used only after a run of
 * qualify_frames in-sequence frames, and after any gap or jump again. */
enum { IMU_M = 0, STEER_M = 1, SPEED_M = 2 }; /* bindings/zmp.bind.ini */

static void test_trust_requalify(void **state)
{
    (void)state;
    zmpd_trust s;
    zmpd_trust_config tc;
    zmpd_trust_config_default(&tc);
    zmpd_trust_init(&s, &tc, BIND, 10000000);
    const int64_t ms = 1000000;
    unsigned nf;
    assert_false(zmpd_trust_required_ok(&s));
    for (unsigned k = 0; k < 3; k++) {
        const zmpd_trust_verdict want = k < 2 ? ZMPD_TRUST_QUALIFYING : ZMPD_TRUST_USE;
        assert_int_equal(zmpd_trust_sample(&s, IMU_M, 1, k, (int64_t)k * 10 * ms, &nf), want);
        assert_int_equal(zmpd_trust_sample(&s, STEER_M, 1, k, (int64_t)k * 10 * ms, &nf), want);
        assert_int_equal(zmpd_trust_sample(&s, SPEED_M, 1, k, (int64_t)k * 20 * ms, &nf), want);
        assert_int_equal(nf, 0);
    }
    assert_true(zmpd_trust_required_ok(&s));
    /* IMU: 10 ms cycle, stale after more than 30 ms; speed 20 ms -> 60. */
    assert_int_equal(zmpd_trust_tick(&s, 50 * ms), 0);
    unsigned went = zmpd_trust_tick(&s, 51 * ms);
    assert_int_equal(went, (1u << IMU_M) | (1u << STEER_M));
    assert_false(zmpd_trust_required_ok(&s));
    assert_int_equal(zmpd_trust_tick(&s, 101 * ms), 1u << SPEED_M);
    /* Back after a gap: any counter starts a new sequence, which must
     * qualify again: the first frame after silence is never used. */
    assert_int_equal(zmpd_trust_sample(&s, IMU_M, 1, 9, 110 * ms, &nf), ZMPD_TRUST_QUALIFYING);
    assert_int_equal(zmpd_trust_sample(&s, IMU_M, 1, 11, 120 * ms, &nf), ZMPD_TRUST_JUMP);
    assert_int_equal(zmpd_trust_sample(&s, IMU_M, 1, 12, 130 * ms, &nf), ZMPD_TRUST_QUALIFYING);
    assert_int_equal(zmpd_trust_sample(&s, IMU_M, 1, 13, 140 * ms, &nf), ZMPD_TRUST_QUALIFYING);
    assert_int_equal(zmpd_trust_sample(&s, IMU_M, 1, 14, 150 * ms, &nf), ZMPD_TRUST_USE);
    /* One lost frame: a jump, then qualify_frames good ones before use. */
    assert_int_equal(zmpd_trust_sample(&s, IMU_M, 1, 0, 170 * ms, &nf), ZMPD_TRUST_JUMP);
    assert_false(s.have & (1u << IMU_M));
    assert_int_equal(zmpd_trust_sample(&s, IMU_M, 1, 1, 180 * ms, &nf), ZMPD_TRUST_QUALIFYING);
    assert_int_equal(zmpd_trust_sample(&s, IMU_M, 1, 2, 190 * ms, &nf), ZMPD_TRUST_QUALIFYING);
    assert_int_equal(zmpd_trust_sample(&s, IMU_M, 1, 3, 200 * ms, &nf), ZMPD_TRUST_USE);
    assert_int_equal(zmpd_trust_faults(&s), 0);
}

/* An injector interleaving counter+1 frames with the real sender: every
 * real frame jumps; the jump count in the window is a SEQUENCE fault that
 * holds for fault_hold after the last evidence, then the input qualifies
 * again.  The doubled frame rate is a RATE fault on its own. */
static void test_trust_faults(void **state)
{
    (void)state;
    zmpd_trust s;
    zmpd_trust_config tc;
    zmpd_trust_config_default(&tc);
    tc.rate_factor = 0.0; /* the sequence rule alone first */
    zmpd_trust_init(&s, &tc, BIND, 10000000);
    const int64_t ms = 1000000;
    unsigned nf, faults = 0;
    int64_t t = 0;
    unsigned c = 0;
    for (int k = 0; k < 10; k++, c++, t += 10 * ms)
        (void)zmpd_trust_sample(&s, IMU_M, 1, c, t, &nf);
    assert_true(s.have & (1u << IMU_M));
    int used = 0, k_fault = -1;
    for (int k = 0; k < 50; k++, t += 10 * ms) {
        /* real frame c, then the injected c + 1 right after it */
        used += zmpd_trust_sample(&s, IMU_M, 1, c, t, &nf) == ZMPD_TRUST_USE;
        faults |= nf;
        if (nf && k_fault < 0)
            k_fault = k;
        used += zmpd_trust_sample(&s, IMU_M, 1, c + 1, t + ms, &nf) == ZMPD_TRUST_USE;
        c++;
    }
    /* The real frame before the first injected one, and that one: nothing
     * tells it from the genuine next frame until the real one repeats it. */
    assert_int_equal(used, 2);
    assert_int_equal(faults, ZMPD_FAULT_SEQUENCE);
    assert_true(k_fault >= 0 && k_fault <= 3); /* the third jump */
    /* The injector stops: still faulted until the hold has passed. */
    c++;
    const int64_t stop = t;
    for (; t < stop + 2100 * ms; t += 10 * ms, c++) {
        zmpd_trust_tick(&s, t);
        zmpd_trust_verdict v = zmpd_trust_sample(&s, IMU_M, 1, c, t, &nf);
        if (t < stop + 1900 * ms)
            assert_int_equal(v, ZMPD_TRUST_QUALIFYING);
    }
    assert_int_equal(zmpd_trust_faults(&s), 0);
    assert_true(s.have & (1u << IMU_M));

    /* Rate: the genuine one, with a 0.1 s stall and its catch-up burst,
     * passes; twice the rate (a second sender) is a fault. */
    zmpd_trust_config_default(&tc);
    zmpd_trust_init(&s, &tc, BIND, 10000000);
    faults = 0;
    for (int k = 0; k < 200; k++) {
        int64_t at = (int64_t)k * 10 * ms;
        if (k >= 100 && k < 110)
            at = 1100 * ms + (int64_t)(k - 100) * 100000; /* late, then a burst */
        faults |= zmpd_trust_seen(&s, STEER_M, at);
    }
    assert_int_equal(faults, 0);
    for (int k = 0; k < 200; k++)
        faults |= zmpd_trust_seen(&s, STEER_M, 2000 * ms + (int64_t)k * 5 * ms);
    assert_int_equal(faults, ZMPD_FAULT_RATE);
}

/* ---- candump -L ------------------------------------------------------- */
/* 65 bytes of hex: one more than a CAN FD frame holds. */
#define FD_HEX16 "00112233445566778899AABBCCDDEEFF"
#define FD_HEX64 FD_HEX16 FD_HEX16 FD_HEX16 FD_HEX16
#define FD_HEX65 FD_HEX64 "01"

static void test_log_parse(void **state)
{
    (void)state;
    zmpd_frame f;
    char ifn[ZMPD_IFNAME_MAX];
    const char *l1 = "(1436509053.850870) vcan0 101#11223344556677AA\n";
    assert_int_equal(zmpd_log_parse_line(l1, strlen(l1), &f, ifn), ZMPD_PARSE_FRAME);
    assert_string_equal(ifn, "vcan0");
    assert_true(f.t_ns == 1436509053850870000LL);
    assert_int_equal(f.id, 0x101);
    assert_int_equal(f.len, 8);
    assert_int_equal(f.flags, 0);
    assert_int_equal(f.data[7], 0xaa);

    const char *l2 = "(0.5) can1 1234ABCD#";
    assert_int_equal(zmpd_log_parse_line(l2, strlen(l2), &f, ifn), ZMPD_PARSE_FRAME);
    assert_int_equal(f.flags, ZMPD_FRAME_EFF);
    assert_int_equal(f.id, 0x1234abcd);
    assert_int_equal(f.len, 0);
    assert_true(f.t_ns == 500000000LL);

    const char *l3 = "(1.000001) can0 20000040#0000000000000000";
    assert_int_equal(zmpd_log_parse_line(l3, strlen(l3), &f, NULL), ZMPD_PARSE_FRAME);
    assert_int_equal(f.flags, ZMPD_FRAME_ERR);
    assert_int_equal(f.id, 0x40);

    const char *l4 = "(1.0) can0 123#R";
    assert_int_equal(zmpd_log_parse_line(l4, strlen(l4), &f, NULL), ZMPD_PARSE_FRAME);
    assert_int_equal(f.flags, ZMPD_FRAME_RTR);

    /* CAN FD: ID##F, F the flags digit (BRS 1, ESI 2, FDF 4 implied). */
    const char *l5 = "(1.0) can0 123##311223344";
    assert_int_equal(zmpd_log_parse_line(l5, strlen(l5), &f, NULL), ZMPD_PARSE_FRAME);
    assert_int_equal(f.flags, ZMPD_FRAME_FD | ZMPD_FRAME_BRS | ZMPD_FRAME_ESI);
    assert_int_equal(f.len, 4);
    assert_int_equal(f.data[3], 0x44);
    const char *l6 = "(1.0) can0 0C0##4" FD_HEX64 "\n";
    assert_int_equal(zmpd_log_parse_line(l6, strlen(l6), &f, NULL), ZMPD_PARSE_FRAME);
    assert_int_equal(f.flags, ZMPD_FRAME_FD);
    assert_int_equal(f.len, 64);
    assert_int_equal(f.data[63], 0xff);
    const char *l7 = "(1.0) can0 1ABCDEF0##0";
    assert_int_equal(zmpd_log_parse_line(l7, strlen(l7), &f, NULL), ZMPD_PARSE_FRAME);
    assert_int_equal(f.flags, ZMPD_FRAME_FD | ZMPD_FRAME_EFF);
    assert_int_equal(f.len, 0);
    for (unsigned n = 0; n <= 64; n++) {
        char l[ZMPD_LOG_LINE_MAX];
        int k = snprintf(l, sizeof l, "(1.0) can0 123##1%.*s", 2 * (int)n, FD_HEX64);
        zmpd_parse want = zmpd_fd_len_ok(n) ? ZMPD_PARSE_FRAME : ZMPD_PARSE_ERROR;
        assert_int_equal(zmpd_log_parse_line(l, (size_t)k, &f, NULL), want);
        if (want == ZMPD_PARSE_FRAME)
            assert_int_equal(f.len, n);
    }

    /* candump -x -L and python-can's .log: the direction after the data,
     * and candump's CAN FD flag letters. */
    const char *dirs[] = { "(1.0) can0 123#00 R",       "(1.0) can0 123#00 T\n",
                           "(1.0) can0 123#00\tR \r\n", "(1.0) can0 123#00 T B",
                           "(1.0) can0 123#00 R BE",    "(1.0) can0 123#R T" };
    for (size_t i = 0; i < N(dirs); i++)
        if (zmpd_log_parse_line(dirs[i], strlen(dirs[i]), &f, NULL) != ZMPD_PARSE_FRAME)
            fail_msg("refused '%s'", dirs[i]);
    const char *skips[] = { "", "\n", "   \r\n", "# comment" };
    for (size_t i = 0; i < N(skips); i++)
        assert_int_equal(zmpd_log_parse_line(skips[i], strlen(skips[i]), &f, NULL),
                         ZMPD_PARSE_SKIP);
    const char *bad[] = {
        "1.0 can0 123#00",
        "(1.0)can0 123#00",
        "(1.0) can0 123#0",
        "(1.0) can0 800#00",
        "(1.0) can0 12#00",
        "(1.0) can0 123#001122334455667788",
        "(1.0) can0 123#00 x",
        "(.5) can0 123#00",
        "(1.) can0 123#00",
        "(1.0) can0 123",
        "(1.0) 123#00",
        "(1.0) averyveryverylongname 123#00",
        "(1234567890123.0) can0 123#00",
        "(1.0123456789) can0 123#00",
        "(1.0) can0 123#G0",
        "(1.0) ca\x01n0 123#00",
        "(9223372036.0) can0 123#00",
        "(99999999999.0) can0 123#00",
        /* CAN FD: a flags digit is required, lengths are DLC lengths */
        "(1.0) can0 123##",
        "(1.0) can0 123##G00",
        "(1.0) can0 123##8",
        "(1.0) can0 123##0001122334455667788",
        "(1.0) can0 123##0R",
        "(1.0) can0 20000040##000",
        "(1.0) can0 123##0" FD_HEX65,
        "(1.0) can0 123#00 X",
        "(1.0) can0 123#00 TR",
        "(1.0) can0 123#00R",
        "(1.0) can0 123#00 R Q",
        "(1.0) can0 123#00 R B E -",
        "(1.0) can0 123#00 B",
    };
    for (size_t i = 0; i < N(bad); i++)
        if (zmpd_log_parse_line(bad[i], strlen(bad[i]), &f, NULL) != ZMPD_PARSE_ERROR)
            fail_msg("accepted '%s'", bad[i]);
}

static void test_log_format_text(void **state)
{
    (void)state;
    zmpd_frame f, g;
    char line[ZMPD_LOG_LINE_MAX];
    memset(&f, 0, sizeof f);
    f.t_ns = 1700000001000123999LL; /* truncated to microseconds */
    f.id = 0x0c0;
    f.len = 8;
    for (int i = 0; i < 8; i++)
        f.data[i] = (uint8_t)(0x10 * i + 0x0f);
    size_t n = zmpd_log_format(&f, "vcan0", line);
    line[n] = '\0';
    assert_string_equal(line, "(1700000001.000123) vcan0 0C0#0F1F2F3F4F5F6F7F\n");
    assert_int_equal(zmpd_log_parse_line(line, n, &g, NULL), ZMPD_PARSE_FRAME);
    assert_int_equal(g.id, f.id);
    assert_memory_equal(g.data, f.data, 8);
    assert_true(g.t_ns == 1700000001000123000LL);
    f.flags = ZMPD_FRAME_EFF;
    f.id = 0x1abcdef;
    f.len = 2;
    n = zmpd_log_format(&f, "can0", line);
    line[n] = '\0';
    assert_string_equal(line, "(1700000001.000123) can0 01ABCDEF#0F1F\n");
    assert_int_equal(zmpd_log_parse_line(line, n, &g, NULL), ZMPD_PARSE_FRAME);
    assert_int_equal(g.flags, ZMPD_FRAME_EFF);
    assert_int_equal(g.len, 2);

    /* CAN FD, as candump -L writes it, and back. */
    f.flags = ZMPD_FRAME_FD | ZMPD_FRAME_BRS;
    f.id = 0x0c0;
    f.len = 12;
    for (int i = 0; i < 12; i++)
        f.data[i] = (uint8_t)(0x11 * i);
    n = zmpd_log_format(&f, "vcan0", line);
    line[n] = '\0';
    assert_string_equal(line, "(1700000001.000123) vcan0 0C0##100112233445566778899AABB\n");
    assert_int_equal(zmpd_log_parse_line(line, n, &g, NULL), ZMPD_PARSE_FRAME);
    assert_int_equal(g.flags, f.flags);
    assert_int_equal(g.len, 12);
    assert_memory_equal(g.data, f.data, 12);
    f.len = 64;
    f.flags = ZMPD_FRAME_FD | ZMPD_FRAME_EFF | ZMPD_FRAME_ESI;
    f.id = 0x1fffffff;
    memset(f.data, 0xee, 64);
    memset(line, 0, sizeof line);
    n = zmpd_log_format(&f, "abcdefghijklmno", line);
    assert_true(n < ZMPD_LOG_LINE_MAX);
    assert_int_equal(zmpd_log_parse_line(line, n, &g, NULL), ZMPD_PARSE_FRAME);
    assert_int_equal(g.flags, f.flags);
    assert_int_equal(g.id, f.id);
    assert_memory_equal(g.data, f.data, 64);
}

static void test_log_source(void **state)
{
    (void)state;
    char path[] = "/tmp/zmpd-test-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    const char text[] = "(1.000000) vcan0 101#0011223344556677\n"
                        "garbage line\n"
                        "\n"
                        "(2.000000) vcan0 102#00\r\n"
                        "(2.500000) vcan0 0C0##1" FD_HEX16 "\n"
                        "(3.000000) vcan0 103#AABB"; /* no final newline */
    assert_int_equal(write(fd, text, sizeof text - 1), (ssize_t)(sizeof text - 1));
    lseek(fd, 0, SEEK_SET);
    static zmpd_logsrc src;
    zmpd_logsrc_init(&src, fd);
    zmpd_frame f;
    assert_int_equal(zmpd_logsrc_read(&src, &f), 1);
    assert_int_equal(f.id, 0x101);
    assert_int_equal(zmpd_logsrc_read(&src, &f), 1);
    assert_int_equal(f.id, 0x102);
    assert_int_equal(f.len, 1);
    assert_int_equal(zmpd_logsrc_read(&src, &f), 1);
    assert_int_equal(f.id, 0x0c0);
    assert_int_equal(f.len, 16);
    assert_int_equal(f.flags, ZMPD_FRAME_FD | ZMPD_FRAME_BRS);
    assert_int_equal(zmpd_logsrc_read(&src, &f), 1);
    assert_int_equal(f.id, 0x103);
    assert_int_equal(zmpd_logsrc_read(&src, &f), -1);
    assert_int_equal(src.bad_lines, 1);
    assert_int_equal(src.lineno, 6);
    close(fd);
    unlink(path);
}

/* A log source over text written to a temporary file. */
static int text_fd(const char *text, size_t n)
{
    char path[] = "/tmp/zmpd-test-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    unlink(path);
    size_t off = 0;
    while (off < n) {
        ssize_t w = write(fd, text + off, n - off);
        assert_true(w > 0);
        off += (size_t)w;
    }
    lseek(fd, 0, SEEK_SET);
    return fd;
}

/* Defect 1: the tail of an over-long line was read as a frame, and the
 * bad-line count could exceed the line count ("16 of 0"). */
static void test_log_source_long_line(void **state)
{
    (void)state;
    static char text[4 * ZMPD_LOG_BUF];
    size_t n = 0;
    for (int i = 0; i < 65536; i++)
        text[n++] = 'X';
    n += (size_t)sprintf(text + n, "(1.000000) vcan0 101#0011223344556677\n");
    for (int i = 0; i < 2 * ZMPD_LOG_BUF + 10; i++)
        text[n++] = 'Y';
    n += (size_t)sprintf(text + n, "\n(2.000000) vcan0 102#00\n");
    int fd = text_fd(text, n);
    static zmpd_logsrc src;
    zmpd_logsrc_init(&src, fd);
    zmpd_frame f;
    assert_int_equal(zmpd_logsrc_read(&src, &f), 1);
    assert_int_equal(f.id, 0x102);
    assert_int_equal(zmpd_logsrc_read(&src, &f), -1);
    assert_int_equal(src.lineno, 3);
    assert_int_equal(src.bad_lines, 2);
    assert_int_equal(src.first_bad, 1);
    assert_int_equal(src.frames, 1);
    close(fd);
}

/* Replayed time: the issue's INT64-edge stamp is a bad line, not a hang;
 * a line going back more than a second is a bad line, less counts as the
 * latest time. */
static void test_log_source_time_bounds(void **state)
{
    (void)state;
    const char text[] = "(9223372035.900000) vcan0 101#4600000000000000\n"
                        "(4000000000.000000) vcan0 101#4600000000000000\n"
                        "(3999999999.999999) vcan0 101#4600000000000000\n"
                        "(10.000000) vcan0 101#4600000000000000\n"
                        "(20.000000) vcan0 101#4600000000000000\n"
                        "(19.500000) vcan0 101#4600000000000000\n"
                        "(18.000000) vcan0 101#4600000000000000\n";
    int fd = text_fd(text, sizeof text - 1);
    static zmpd_logsrc src;
    zmpd_logsrc_init(&src, fd);
    zmpd_frame f;
    /* the third line: the largest time there is; then everything earlier
     * by more than a second is refused */
    assert_int_equal(zmpd_logsrc_read(&src, &f), 1);
    assert_true(f.t_ns == 3999999999999999000LL);
    assert_int_equal(zmpd_logsrc_read(&src, &f), -1);
    assert_int_equal(src.bad_lines, 6);
    assert_int_equal(src.bad_time, 4);
    close(fd);
    const char text2[] = "(20.000000) vcan0 101#4600000000000000\n"
                         "(19.500000) vcan0 101#4600000000000000\n"
                         "(18.000000) vcan0 101#4600000000000000\n"
                         "(21.000000) vcan0 101#4600000000000000\n";
    fd = text_fd(text2, sizeof text2 - 1);
    zmpd_logsrc_init(&src, fd);
    assert_int_equal(zmpd_logsrc_read(&src, &f), 1);
    assert_int_equal(zmpd_logsrc_read(&src, &f), 1);
    assert_true(f.t_ns == 20000000000LL); /* held at the latest */
    assert_int_equal(zmpd_logsrc_read(&src, &f), 1);
    assert_true(f.t_ns == 21000000000LL);
    assert_int_equal(src.bad_time, 1);
    close(fd);
}

/* Defect 2: a directory or a closed descriptor is a read error. */
static void test_log_source_read_error(void **state)
{
    (void)state;
    static zmpd_logsrc src;
    zmpd_frame f;
    int fd = open("/tmp", O_RDONLY);
    assert_true(fd >= 0);
    zmpd_logsrc_init(&src, fd);
    assert_int_equal(zmpd_logsrc_read(&src, &f), -1);
    assert_int_equal(src.err, EISDIR);
    close(fd);
    zmpd_logsrc_init(&src, fd); /* closed now */
    assert_int_equal(zmpd_logsrc_read(&src, &f), -1);
    assert_int_equal(src.err, EBADF);
}

/* ---- settings ------------------------------------------------------------- */
static void test_config_example(void **state)
{
    (void)state;
    zmpd_config c, d;
    char err[600];
    zmpd_config_default(&c);
    zmpd_config_default(&d);
    if (zmpd_config_load(ZMP_SRCDIR "/daemon/zmpd.ini", &c, err, sizeof err) != 0)
        fail_msg("%s", err);
    /* The example spells out the defaults. */
    assert_float_equal(c.horizon, d.horizon, 0);
    assert_int_equal(c.guard.strategy, d.guard.strategy);
    assert_float_equal(c.guard.warn, d.guard.warn, 0);
    assert_float_equal(c.guard.duration, d.guard.duration, 1e-3);
    assert_float_equal(c.observer.q_roll, d.observer.q_roll, 0);
    assert_float_equal(c.observer.r_lat_accel, d.observer.r_lat_accel, 0);
    assert_int_equal(c.speeds.n, d.speeds.n);
    assert_true(c.mpc.y_max == d.mpc.y_max && c.mpc.rho == d.mpc.rho);
    assert_true(c.mpc.rho_brake == d.mpc.rho_brake && c.mpc.max_iter == d.mpc.max_iter);
    assert_int_equal(zmpd_config_check(&c, err, sizeof err), 0);
}

static void test_config_errors(void **state)
{
    (void)state;
    zmpd_config c;
    char err[600];
    zmpd_config_default(&c);
    assert_int_equal(zmpd_config_set(&c, "zmpd", "strategy", "counter", err, sizeof err), 0);
    assert_int_equal(c.guard.strategy, ZMP_STRATEGY_COUNTER);
    assert_int_equal(zmpd_config_set(&c, "zmpd", "strategy", "mpc", err, sizeof err), 0);
    assert_int_equal(c.guard.strategy, ZMP_STRATEGY_MPC);
    assert_string_equal(zmpd_strategy_name(ZMP_STRATEGY_MPC), "mpc");
    assert_string_equal(zmpd_strategy_name(ZMP_STRATEGY_COUNTER_ONLY), "?");
    assert_int_equal(zmpd_config_set(&c, "zmpd", "strategy", "counter", err, sizeof err), 0);
    assert_int_equal(zmpd_config_set(&c, "", "horizon", "0.25", err, sizeof err), 0);
    assert_float_equal(c.horizon, 0.25, 0);
    assert_int_equal(zmpd_config_set(&c, "zmpd", "horizon", "3", err, sizeof err), -1);
    assert_non_null(strstr(err, "outside"));
    assert_int_equal(zmpd_config_set(&c, "zmpd", "horizon", "0.4s", err, sizeof err), -1);
    assert_int_equal(zmpd_config_set(&c, "zmpd", "strategy", "brake", err, sizeof err), 0);
    assert_int_equal(c.guard.strategy, ZMP_STRATEGY_BRAKE);
    assert_int_equal(zmpd_config_check(&c, err, sizeof err), 0);
    assert_int_equal(zmpd_config_set(&c, "zmpd", "strategy", "counter-only", err, sizeof err), -1);
    /* brake+steer runs; [mpc] reaches the MPC, [limits] lower its actuator */
    assert_int_equal(zmpd_config_set(&c, "zmpd", "strategy", "brake+steer", err, sizeof err), 0);
    assert_int_equal(c.guard.strategy, ZMP_STRATEGY_BRAKE_STEER);
    assert_int_equal(zmpd_config_check(&c, err, sizeof err), 0);
    assert_int_equal(zmpd_config_set(&c, "mpc", "y_max", "0.8", err, sizeof err), 0);
    assert_int_equal(zmpd_config_set(&c, "mpc", "rho_brake", "3", err, sizeof err), 0);
    assert_int_equal(zmpd_config_set(&c, "mpc", "max_iter", "500", err, sizeof err), 0);
    assert_int_equal(zmpd_config_set(&c, "mpc", "y_max", "1.5", err, sizeof err), -1);
    assert_non_null(strstr(err, "y_max: 1.5 outside [0.1, 1]"));
    assert_int_equal(zmpd_config_set(&c, "mpc", "max_iter", "0", err, sizeof err), -1);
    assert_int_equal(zmpd_config_set(&c, "mpc", "rho_brake", "0", err, sizeof err), -1);
    {
        /* every value [mpc] accepts is one the MPC takes: rho_brake = 1e6,
         * the top of its range, passed here and failed at start-up with
         * "bad guard or timing settings" (the library wants < 1e6) */
        zmp_vehicle v;
        zmp_error ve;
        assert_int_equal(zmp_vehicle_load(ZMP_SRCDIR "/vehicles/gmc2500-1989.ini", &v, &ve),
                         ZMP_OK);
        static const char *const ends[][2] = { { "y_max", "0.1" },      { "y_max", "1" },
                                               { "rho", "0" },          { "rho", "1e4" },
                                               { "rho_brake", "1e-6" }, { "rho_brake", "1e5" },
                                               { "rho_brake", "1e6" },  { "max_iter", "1" },
                                               { "max_iter", "100000" } };
        int taken = 0;
        for (size_t i = 0; i < sizeof ends / sizeof ends[0]; i++) {
            zmpd_config e = c;
            if (zmpd_config_set(&e, "mpc", ends[i][0], ends[i][1], err, sizeof err) != 0)
                continue;
            taken++;
            zmp_mpc_config mc;
            assert_int_equal(zmpd_mpc_config(&e, &v, &mc), ZMP_OK);
            zmp_mpc mpc = { .slot = -1 };
            if (zmp_mpc_init(&mpc, &mc) != ZMP_OK)
                fail_msg("[mpc] %s = %s accepted, refused by the MPC", ends[i][0], ends[i][1]);
            zmp_mpc_release(&mpc);
        }
        assert_int_equal(taken, 8); /* all but rho_brake = 1e6 */
    }
    {
        zmp_vehicle v;
        zmp_error ve;
        assert_int_equal(zmp_vehicle_load(ZMP_SRCDIR "/vehicles/gmc2500-1989.ini", &v, &ve),
                         ZMP_OK);
        zmp_mpc_config mc;
        double cap;
        assert_int_equal(zmpd_mpc_config(&c, &v, &mc), ZMP_OK);
        assert_int_equal(zmp_brake_force_cap(&v, &cap), ZMP_OK);
        assert_true(mc.y_max == 0.8 && mc.rho_brake == 3.0 && mc.max_iter == 500);
        assert_true(mc.brake == 1 && mc.brake_force_max == cap && mc.max_angle == 0.5);
        assert_true(mc.brake_rate == cap / c.guard.brake_tau);
    }
    assert_int_equal(zmpd_config_set(&c, "limits", "max_brake_force", "8000", err, sizeof err), 0);
    assert_float_equal(c.brake_limits.max, 8000.0, 0);
    assert_int_equal(zmpd_config_set(&c, "limits", "max_brake_rate", "5e4", err, sizeof err), 0);
    assert_int_equal(zmpd_config_set(&c, "limits", "max_brake_duration", "2", err, sizeof err), 0);
    assert_int_equal(zmpd_config_set(&c, "limits", "max_decel", "16", err, sizeof err), -1);
    assert_non_null(strstr(err, "max_decel: 16 outside [0.01, 15]"));
    assert_int_equal(zmpd_config_set(&c, "guard", "brake_tau", "0.15", err, sizeof err), 0);
    assert_float_equal(c.guard.brake_tau, 0.15, 0);
    assert_int_equal(zmpd_config_set(&c, "zmpd", "strategy", "counter", err, sizeof err), 0);
    assert_int_equal(zmpd_config_set(&c, "guard", "clock", "samples", err, sizeof err), 0);
    assert_int_equal(c.sample_clock, 1);
    assert_int_equal(zmpd_config_set(&c, "guard", "clock", "wall", err, sizeof err), -1);
    assert_int_equal(zmpd_config_set(&c, "guard", "horizon", "0.4", err, sizeof err), -1);
    assert_non_null(strstr(err, "unknown key"));
    assert_int_equal(
        zmpd_config_set(&c, "zmpd", "interface", "a-name-longer-than-ifnamsiz", err, sizeof err),
        -1);

    char path[] = "/tmp/zmpd-ini-XXXXXX";
    int fd = mkstemp(path);
    const char text[] = "[zmpd]\nhorizon = 0.3\n\n[guard]\nwran = 0.7\n";
    assert_int_equal(write(fd, text, sizeof text - 1), (ssize_t)(sizeof text - 1));
    close(fd);
    assert_int_equal(zmpd_config_load(path, &c, err, sizeof err), -1);
    assert_non_null(strstr(err, ":5: unknown key 'wran'"));
    unlink(path);
    assert_int_equal(zmpd_config_load("/nonexistent/zmpd.ini", &c, err, sizeof err), -1);

    zmpd_config_default(&c);
    c.guard.warn = 1.5;
    assert_int_equal(zmpd_config_check(&c, err, sizeof err), -1);
}

/* Lines as zmp_ini_parse reads them: a long comment stays one comment,
 * inline comments after a value, over-long lines refused by number, and
 * only regular files. */
static void test_config_lines(void **state)
{
    (void)state;
    zmpd_config c;
    char err[600], text[1200];
    zmpd_config_default(&c);
    /* inih's 200-byte buffer used to hand "horizon = 2.0" back as a line */
    int n = snprintf(text, sizeof text, "[zmpd]\n;");
    for (int i = 0; i < 198; i++)
        text[n++] = 'c';
    n += snprintf(text + n, sizeof text - (size_t)n, "horizon = 2.0\n");
    assert_int_equal(zmpd_config_parse(text, (size_t)n, "long.ini", &c, err, sizeof err), 0);
    assert_float_equal(c.horizon, 0.4, 0);

    const char inl[] = "[zmpd]\nhorizon = 0.3 # s\nstrategy = counter ; #2\n[guard]\n"
                       "warn = 0.7\t# below the threshold\r\n";
    if (zmpd_config_parse(inl, sizeof inl - 1, "inline.ini", &c, err, sizeof err) != 0)
        fail_msg("%s", err);
    assert_float_equal(c.horizon, 0.3, 0);
    assert_int_equal(c.guard.strategy, ZMP_STRATEGY_COUNTER);
    assert_float_equal(c.guard.warn, 0.7, 0);

    /* a value that does not fit is refused, never split */
    n = snprintf(text, sizeof text, "[zmpd]\n\nvehicle = /");
    for (int i = 0; i < 300; i++)
        text[n++] = 'v';
    text[n++] = '\n';
    assert_int_equal(zmpd_config_parse(text, (size_t)n, "big.ini", &c, err, sizeof err), -1);
    assert_non_null(strstr(err, "big.ini:3: line longer than"));
    const char nul[] = "[zmpd]\nhorizon = 0.3\0x\n";
    assert_int_equal(zmpd_config_parse(nul, sizeof nul - 1, "nul.ini", &c, err, sizeof err), -1);
    assert_non_null(strstr(err, "nul.ini:2: a NUL byte"));
    const char bad[] = "[zmpd]\nhorizon = 0.3 s\n";
    assert_int_equal(zmpd_config_parse(bad, sizeof bad - 1, "bad.ini", &c, err, sizeof err), -1);
    assert_non_null(strstr(err, "bad.ini:2: horizon: not a number"));
    const char syn[] = "[zmpd]\nhorizon\n";
    assert_int_equal(zmpd_config_parse(syn, sizeof syn - 1, "syn.ini", &c, err, sizeof err), -1);
    assert_non_null(strstr(err, "syn.ini:2: syntax error"));

    assert_int_equal(zmpd_config_load("/tmp", &c, err, sizeof err), -1);
    assert_non_null(strstr(err, "/tmp: a directory, not a regular file"));
    assert_int_equal(zmpd_config_load("/dev/zero", &c, err, sizeof err), -1);
    assert_non_null(strstr(err, "/dev/zero: a device, not a regular file"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc_parameters),
        cmocka_unit_test(test_input_vectors_decode),
        cmocka_unit_test(test_input_vectors_encode),
        cmocka_unit_test(test_status_vectors),
        cmocka_unit_test(test_correction_vectors),
        cmocka_unit_test(test_diag_vectors),
        cmocka_unit_test(test_brake_vectors),
        cmocka_unit_test(test_brake_saturation_and_nan),
        cmocka_unit_test(test_output_saturation),
        cmocka_unit_test(test_output_nan),
        cmocka_unit_test(test_counter_rule),
        cmocka_unit_test(test_decode_rejects),
        cmocka_unit_test(test_supervision),
        cmocka_unit_test(test_trust_requalify),
        cmocka_unit_test(test_trust_faults),
        cmocka_unit_test(test_log_parse),
        cmocka_unit_test(test_log_format_text),
        cmocka_unit_test(test_log_source),
        cmocka_unit_test(test_log_source_long_line),
        cmocka_unit_test(test_log_source_time_bounds),
        cmocka_unit_test(test_log_source_read_error),
        cmocka_unit_test(test_config_example),
        cmocka_unit_test(test_config_errors),
        cmocka_unit_test(test_config_lines),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
