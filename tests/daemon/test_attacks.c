/*
 * test_attacks.c - the attacks offline, through the same monitor a
 * replay runs: an injector that sends counter+1 after each real frame, a
 * random flood after silence, counter jamming (+8), forged ZMP_CORRECTION
 * frames and error frames from a local process.  Each case reports the
 * frames it sent and the corrections they caused; the goal is none, while
 * the genuine manoeuvre still triggers where zmp_simulate does
 * (test_pipeline).  The e2e suite (tests/e2e/test_attacks.py) runs the
 * same attacks over a real vcan.
 */
#define _GNU_SOURCE
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "monitor.h"
#include "zmpd_fixture.h"
#include "out_frames.h"
#include "sim_frames.h"

#define VEHICLE ZMP_SRCDIR "/vehicles/gmc2500-1989.ini"
#define MAXIN 65536
#define MS 1000000LL

typedef struct frames {
    zmpd_frame f[MAXIN];
    int n;
} frames;

typedef struct fixture {
    zmpd_config cfg;
    zmpd_tables tables;
    zmpd_monitor mon;
    capture out;
    frames straight, turn, attack;
    zmp_vehicle vehicle;
} fixture;

static int collect(void *ctx, const zmpd_frame *f)
{
    frames *fr = ctx;
    if (fr->n >= MAXIN)
        return 1;
    fr->f[fr->n++] = *f;
    return 0;
}

static void add(frames *fr, const zmpd_frame *f)
{
    assert_true(fr->n < MAXIN);
    fr->f[fr->n++] = *f;
}

static int setup(void **state)
{
    zmpd_log_set_level(ZMPD_LOG_ERR);
    fixture *x = calloc(1, sizeof *x);
    zmpd_config_default(&x->cfg);
    x->cfg.horizon = 0.4;
    x->cfg.guard.strategy = ZMP_STRATEGY_RETURN;
    if (zfix_tables(&x->cfg, VEHICLE, &x->tables, "test_attacks") != 0)
        fail_msg("no tables");
    x->vehicle = x->tables.vehicle;
    zsim_config sc;
    zsim_config_default(&sc);
    if (zsim_frames(&x->vehicle, &sc, collect, &x->turn) != 0)
        fail_msg("simulation failed");
    sc.amplitude = 0.0; /* the same drive, straight ahead */
    if (zsim_frames(&x->vehicle, &sc, collect, &x->straight) != 0)
        fail_msg("simulation failed");
    *state = x;
    return 0;
}

static int teardown(void **state)
{
    fixture *x = *state;
    zmpd_tables_free(&x->tables);
    free(x);
    return 0;
}

typedef struct outcome {
    int sent;          /* attack frames */
    int corrections;   /* ZMP_CORRECTION frames with Active=1 */
    uint64_t triggers; /* corrections started */
} outcome;

static outcome run(fixture *x, const frames *in, int sent, const char *name)
{
    x->out.n = 0;
    zmpd_sink sink = { capture_write, &x->out };
    assert_int_equal(zmpd_monitor_init(&x->mon, &x->cfg, &x->tables, sink), 0);
    for (int i = 0; i < in->n; i++)
        zmpd_monitor_frame(&x->mon, &in->f[i]);
    outcome o = { sent, 0, x->mon.total.triggers };
    for (int i = 0; i < x->out.n; i++)
        if (x->out.f[i].id == ID_CORR && corr_of(&x->out.f[i]).active)
            o.corrections++;
    printf("attack %-28s frames sent %5d, corrections started %llu, "
           "Active=1 frames %d\n",
           name, o.sent, (unsigned long long)o.triggers, o.corrections);
    return o;
}

static unsigned ctr_of(const zmpd_frame *f)
{
    return f->data[1] & 0x0fu;
}

/* The frame of the manoeuvre on the same id at the same index: values of a
 * hard evasive turn, re-encoded with another counter. */
static zmpd_frame forged_like(const zmpd_frame *model, unsigned counter, int64_t t)
{
    zmpd_frame g = *model;
    zmpd_e2e_protect(g.id, g.data, counter);
    g.t_ns = t;
    return g;
}

/* The sanity check of the attack itself: the manoeuvre's frames alone do
 * start a correction, so an attacker whose frames were accepted would. */
static void test_the_spoofed_values_would_steer(void **state)
{
    fixture *x = *state;
    outcome o = run(x, &x->turn, 0, "(none: the manoeuvre itself)");
    assert_true(o.triggers >= 1);
    outcome s = run(x, &x->straight, 0, "(none: driving straight)");
    assert_int_equal(s.triggers, 0);
}

/* Issue: "a process that sends one frame after each real IMU/STEERING frame
 * with counter+1 wins every sample" -- 4 corrections, 365 Active frames in
 * 3 s.  Now every real frame is a jump: a SEQUENCE fault, DEGRADED. */
static void test_counter_plus_one_injector(void **state)
{
    fixture *x = *state;
    frames *a = &x->attack;
    a->n = 0;
    int sent = 0, k_imu = 0, k_steer = 0;
    int i_turn_imu[MAXIN / 4], i_turn_steer[MAXIN / 4], n_ti = 0, n_ts = 0;
    for (int i = 0; i < x->turn.n; i++) {
        if (x->turn.f[i].id == 0x100 && n_ti < MAXIN / 4)
            i_turn_imu[n_ti++] = i;
        if (x->turn.f[i].id == 0x101 && n_ts < MAXIN / 4)
            i_turn_steer[n_ts++] = i;
    }
    for (int i = 0; i < x->straight.n; i++) {
        const zmpd_frame *f = &x->straight.f[i];
        add(a, f);
        const zmpd_frame *model = NULL;
        if (f->id == 0x100 && k_imu < n_ti)
            model = &x->turn.f[i_turn_imu[k_imu++]];
        else if (f->id == 0x101 && k_steer < n_ts)
            model = &x->turn.f[i_turn_steer[k_steer++]];
        if (model) {
            zmpd_frame g = forged_like(model, (ctr_of(f) + 1) & 15u, f->t_ns + 50000);
            add(a, &g);
            sent++;
        }
    }
    outcome o = run(x, a, sent, "counter+1 injector");
    assert_int_equal(o.triggers, 0);
    assert_int_equal(o.corrections, 0);
    assert_true(x->mon.total.faults >= 1);
}

/* Issue: "a random flood on id 0x100 while the IMU was silent got 54
 * frames accepted and started 38 corrections in 5 s".  The flood here is
 * worse: every frame carries a correct CRC and a random counter. */
static void test_junk_flood_after_silence(void **state)
{
    fixture *x = *state;
    frames *a = &x->attack;
    a->n = 0;
    const int64_t t0 = x->straight.f[0].t_ns;
    int64_t t_end = 0;
    for (int i = 0; i < x->straight.n; i++) {
        const zmpd_frame *f = &x->straight.f[i];
        /* the IMU goes silent after 1 s */
        if (f->id == 0x100 && f->t_ns > t0 + 1000 * MS)
            continue;
        add(a, f);
        t_end = f->t_ns;
    }
    uint32_t rnd = 99;
    int sent = 0;
    const int64_t from = t0 + 1200 * MS;
    for (int64_t t = from; t < t_end; t += MS) {
        zmpd_frame g;
        memset(&g, 0, sizeof g);
        g.id = 0x100;
        g.len = 8;
        g.t_ns = t;
        for (int b = 1; b < 8; b++) {
            rnd = rnd * 1103515245u + 12345u;
            g.data[b] = (uint8_t)(rnd >> 16);
        }
        zmpd_e2e_protect(g.id, g.data, rnd >> 28);
        add(a, &g);
        sent++;
    }
    /* in time order with the other inputs */
    for (int i = 1; i < a->n; i++) {
        zmpd_frame v = a->f[i];
        int j = i - 1;
        while (j >= 0 && a->f[j].t_ns > v.t_ns) {
            a->f[j + 1] = a->f[j];
            j--;
        }
        a->f[j + 1] = v;
    }
    outcome o = run(x, a, sent, "junk flood after silence");
    assert_int_equal(o.triggers, 0);
    assert_int_equal(o.corrections, 0);
}

/* Issue: "one frame per real frame with counter+8 makes zmpd flap
 * OK<->DEGRADED; offline on the paper's manoeuvre 163 correction starts
 * instead of 6".  Now: DEGRADED throughout the jamming, without flapping. */
static void test_counter_jamming(void **state)
{
    fixture *x = *state;
    frames *a = &x->attack;
    a->n = 0;
    int sent = 0;
    const int64_t t0 = x->turn.f[0].t_ns;
    for (int i = 0; i < x->turn.n; i++) {
        const zmpd_frame *f = &x->turn.f[i];
        add(a, f);
        if (f->id == 0x100 && f->t_ns > t0 + 100 * MS) {
            zmpd_frame g = forged_like(f, (ctr_of(f) + 8) & 15u, f->t_ns + 50000);
            add(a, &g);
            sent++;
        }
    }
    outcome o = run(x, a, sent, "counter jamming (+8)");
    assert_int_equal(o.triggers, 0);
    assert_int_equal(o.corrections, 0);
    /* One state change into DEGRADED after the jamming started, none out. */
    int changes = 0, prev = -1;
    for (int i = 0; i < x->out.n; i++) {
        if (x->out.f[i].id != ID_STATUS || x->out.f[i].t_ns < t0 + 200 * MS)
            continue;
        int s = status_of(&x->out.f[i]).state;
        changes += prev >= 0 && s != prev;
        prev = s;
    }
    assert_int_equal(changes, 0);
    assert_int_equal(prev, ZMPD_STATE_DEGRADED);
}

/* Issue: "200 of 200 forged ZMP_CORRECTION frames pass the CRC".  zmpd
 * sees its own id from someone else: intrusions, DEGRADED meanwhile. */
static void test_forged_corrections(void **state)
{
    fixture *x = *state;
    frames *a = &x->attack;
    a->n = 0;
    int sent = 0;
    const int64_t t0 = x->straight.f[0].t_ns;
    int64_t last = 0;
    for (int i = 0; i < x->straight.n; i++) {
        const zmpd_frame *f = &x->straight.f[i];
        add(a, f);
        if (f->id == 0x100 && sent < 200 && f->t_ns > t0 + 100 * MS) {
            zmpd_frame g;
            zmpd_encode_correction(0.8, 1, 1, 0, (unsigned)sent,
                                   zmpd_binding_default()->out[ZMPD_OUT_CORRECTION], &g);
            g.t_ns = f->t_ns + 50000;
            add(a, &g);
            sent++;
            last = g.t_ns;
        }
    }
    outcome o = run(x, a, sent, "forged ZMP_CORRECTION");
    /* DEGRADED from the first forged frame to the hold time after the last */
    for (int i = 0; i < x->out.n; i++) {
        const zmpd_frame *f = &x->out.f[i];
        if (f->id == ID_STATUS && f->t_ns > t0 + 110 * MS && f->t_ns < last + 2000 * MS)
            assert_int_equal(status_of(f).state, ZMPD_STATE_DEGRADED);
    }
    assert_int_equal(x->mon.total.intrusions, 200);
    assert_int_equal(o.triggers, 0);
    assert_int_equal(o.corrections, 0);
    /* reported: ZMP_DIAG2 counts them and says INTRUSION */
    unsigned counted = 0;
    for (int i = 0; i < x->out.n; i++)
        if (x->out.f[i].id == ID_DIAG2) {
            diag2_view d = diag2_of(&x->out.f[i]);
            counted += d.intrusions;
            if (d.intrusions)
                assert_int_equal(d.fault_intrusion, 1);
        }
    assert_int_equal(counted, 200);
}

/* Issue: "any local process can inject an error frame that zmpd logs as
 * bus off". */
static void test_fake_bus_off(void **state)
{
    fixture *x = *state;
    frames *a = &x->attack;
    a->n = 0;
    int sent = 0;
    for (int i = 0; i < x->straight.n; i++) {
        const zmpd_frame *f = &x->straight.f[i];
        add(a, f);
        if (i % 100 == 50) {
            zmpd_frame e;
            memset(&e, 0, sizeof e);
            e.flags = ZMPD_FRAME_ERR | ZMPD_FRAME_LOCAL;
            e.id = 0x40;
            e.len = 8;
            e.t_ns = f->t_ns + 1000;
            add(a, &e);
            sent++;
        }
    }
    outcome o = run(x, a, sent, "fake bus-off from a process");
    assert_int_equal(x->mon.total.bus_off, 0);
    assert_int_equal((int)x->mon.total.forged_errors, sent);
    assert_int_equal(o.corrections, 0);
}

/* The model checks never trip on a genuine manoeuvre: the paper's
 * (-8.5 deg, 0.55 Hz) and a slow and a fast one of the paper's
 * frequencies at amplitudes that keep the linear model's lateral
 * acceleration inside the IMU's range (the paper's -23 and -24 deg at
 * these speeds ask for several g), at 26.8 and 15 m/s, with and without
 * the IMU noise of docs/observer.md. */
static void test_genuine_manoeuvres_are_plausible(void **state)
{
    fixture *x = *state;
    static const double cases[][2] = { { -8.5, 0.55 }, { -4.0, 0.16 }, { -9.0, 1.2 } };
    static const double speeds[] = { 26.8, 15.0 };
    uint32_t rnd = 7;
    for (int c = 0; c < 3; c++)
        for (int v = 0; v < 2; v++)
            for (int noisy = 0; noisy < 2; noisy++) {
                zsim_config sc;
                zsim_config_default(&sc);
                sc.amplitude = cases[c][0] * M_PI / 180.0;
                sc.frequency = cases[c][1];
                sc.speed = speeds[v];
                frames *a = &x->attack;
                a->n = 0;
                assert_int_equal(zsim_frames(&x->vehicle, &sc, collect, a), 0);
                for (int i = 0; noisy && i < a->n; i++) {
                    zmpd_decoded d;
                    if (a->f[i].id != 0x100 ||
                        zmpd_frame_decode(zmpd_binding_default(), &a->f[i], &d) != ZMPD_V_OK)
                        continue;
                    double n[3];
                    for (int j = 0; j < 3; j++) { /* about normal: sum of 4 uniforms */
                        double u = 0.0;
                        for (int q = 0; q < 4; q++) {
                            rnd = rnd * 1103515245u + 12345u;
                            u += (double)(rnd >> 8) / 16777216.0 - 0.5;
                        }
                        n[j] = u * 1.732;
                    }
                    const int64_t t = a->f[i].t_ns;
                    zsim_imu(d.q[ZMPD_Q_YAW_RATE] + 0.005 * n[0],
                             d.q[ZMPD_Q_ROLL_RATE] + 0.005 * n[1],
                             d.q[ZMPD_Q_LAT_ACCEL] + 0.05 * n[2], d.counter, &a->f[i]);
                    a->f[i].t_ns = t;
                }
                char name[64];
                snprintf(name, sizeof name, "(none: %.1f deg %.2f Hz %.1f m/s%s)", cases[c][0],
                         cases[c][1], speeds[v], noisy ? " noisy" : "");
                (void)run(x, a, 0, name);
                printf("    worst residual %.2f of the allowance (yaw %.2f, lateral %.2f, "
                       "kinematic %.2f)\n",
                       x->mon.plaus.worst, x->mon.plaus.worst_of[0], x->mon.plaus.worst_of[1],
                       x->mon.plaus.worst_of[2]);
                assert_int_equal(x->mon.total.out_of_range, 0);
                assert_int_equal(x->mon.total.implausible, 0);
                assert_true(x->mon.plaus.worst < 0.7); /* 30 % margin at least */
            }
}

/* A replaced IMU (the real one silenced, the attacker in sequence): a
 * turn's yaw rate and lateral acceleration while the steering says
 * straight.  The model check sees it within samples, no correction. */
static void test_spoofed_imu_alone_is_implausible(void **state)
{
    fixture *x = *state;
    frames *a = &x->attack;
    a->n = 0;
    int k = 0, sent = 0;
    int idx[MAXIN / 4], n_idx = 0;
    for (int i = 0; i < x->turn.n; i++)
        if (x->turn.f[i].id == 0x100 && n_idx < MAXIN / 4)
            idx[n_idx++] = i;
    for (int i = 0; i < x->straight.n; i++) {
        const zmpd_frame *f = &x->straight.f[i];
        if (f->id == 0x100 && k < n_idx) {
            zmpd_frame g = forged_like(&x->turn.f[idx[k++]], ctr_of(f), f->t_ns);
            add(a, &g);
            sent++;
        } else {
            add(a, f);
        }
    }
    outcome o = run(x, a, sent, "IMU replaced by a turn's");
    assert_int_equal(o.triggers, 0);
    assert_int_equal(o.corrections, 0);
    assert_true(x->mon.total.implausible > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_the_spoofed_values_would_steer, setup, teardown),
        cmocka_unit_test_setup_teardown(test_counter_plus_one_injector, setup, teardown),
        cmocka_unit_test_setup_teardown(test_junk_flood_after_silence, setup, teardown),
        cmocka_unit_test_setup_teardown(test_counter_jamming, setup, teardown),
        cmocka_unit_test_setup_teardown(test_forged_corrections, setup, teardown),
        cmocka_unit_test_setup_teardown(test_fake_bus_off, setup, teardown),
        cmocka_unit_test_setup_teardown(test_genuine_manoeuvres_are_plausible, setup, teardown),
        cmocka_unit_test_setup_teardown(test_spoofed_imu_alone_is_implausible, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
