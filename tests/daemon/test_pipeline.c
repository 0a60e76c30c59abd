/*
 * test_pipeline.c - zmpd's frame path in process: simulated vehicle frames
 * through the monitor (supervision, observer, tables, guard) to captured
 * output frames.  The trigger instant is compared with zmp_simulate's for
 * the same manoeuvre; every kind of bad input is injected.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "monitor.h"
#include "zmpd_fixture.h"
#include "out_frames.h"
#include "sim_frames.h"
#include "plant_loop.h"

#define VEHICLE ZMP_SRCDIR "/vehicles/gmc2500-1989.ini"
#define MAXIN 16384
#define MS 1000000LL

/* Allocation counter: the frame path must not allocate. */
#include "../unit/alloc_count.h"

typedef struct fixture {
    zmpd_config cfg;
    zmpd_tables tables;
    zmpd_monitor mon;
    capture out;
    zmpd_frame in[MAXIN];
    int n_in;
    zmp_vehicle vehicle;
    zsim_config sim;
} fixture;

static int collect(void *ctx, const zmpd_frame *f)
{
    fixture *x = ctx;
    if (x->n_in >= MAXIN)
        return 1;
    x->in[x->n_in++] = *f;
    return 0;
}

static int setup(void **state)
{
    zmpd_log_set_level(ZMPD_LOG_ERR);
    fixture *x = calloc(1, sizeof *x);
    zmpd_config_default(&x->cfg);
    x->cfg.horizon = 0.4;
    x->cfg.guard.strategy = ZMP_STRATEGY_RETURN;
    if (zfix_tables(&x->cfg, VEHICLE, &x->tables, "test_pipeline") != 0)
        fail_msg("no tables");
    x->vehicle = x->tables.vehicle;
    zsim_config_default(&x->sim);
    if (zsim_frames(&x->vehicle, &x->sim, collect, x) != 0)
        fail_msg("simulation failed");
    zmpd_sink sink = { capture_write, &x->out };
    assert_int_equal(zmpd_monitor_init(&x->mon, &x->cfg, &x->tables, sink), 0);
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

static void run_all(fixture *x)
{
    for (int i = 0; i < x->n_in; i++)
        zmpd_monitor_frame(&x->mon, &x->in[i]);
}

static int count_id(const capture *c, uint32_t id)
{
    int n = 0;
    for (int i = 0; i < c->n; i++)
        n += c->f[i].id == id;
    return n;
}

static int count_in(const fixture *x, uint32_t id)
{
    int n = 0;
    for (int i = 0; i < x->n_in; i++)
        n += x->in[i].id == id;
    return n;
}

static double first_state_time(const fixture *x, int state)
{
    const double t0 = (double)x->in[0].t_ns * 1e-9;
    for (int i = 0; i < x->out.n; i++)
        if (x->out.f[i].id == ID_STATUS && status_of(&x->out.f[i]).state == state)
            return status_of(&x->out.f[i]).t - t0;
    return -1.0;
}

/* The daemon's decision instant is the simulation's, within one IMU period
 * (the acceptance criterion), and nothing allocates per frame. */
static void test_trigger_matches_simulation(void **state)
{
    fixture *x = *state;
    allocs = 0;
    run_all(x);
    assert_int_equal(allocs, 0);
    double t_sim;
    assert_int_equal(zsim_trigger_time(&x->vehicle, &x->sim, x->cfg.horizon, &t_sim), 0);
    assert_true(t_sim > 0.0);
    const double t_int = first_state_time(x, ZMPD_STATE_INTERVENING);
    const double t_warn = first_state_time(x, ZMPD_STATE_WARNING);
    print_message("zmp_simulate trigger %.4f s, zmpd INTERVENING %.4f s, WARNING %.4f s\n", t_sim,
                  t_int, t_warn);
    assert_true(t_int >= 0.0);
    assert_true(fabs(t_int - t_sim) <= x->sim.dt + 1e-6);
    assert_true(t_warn >= 0.0 && t_warn <= t_int);
    /* The first correction asks to steer back towards rest. */
    for (int i = 0; i < x->out.n; i++) {
        if (x->out.f[i].id != ID_CORR)
            continue;
        corr_view c = corr_of(&x->out.f[i]);
        assert_int_equal(c.active, 1);
        assert_int_equal(c.strategy, 1);
        assert_true(fabs(c.steer) <= fabs(x->sim.amplitude) + 1e-3);
        break;
    }
}

/* The steering requests of a run, in order. */
static int corrections(const capture *c, double *steer, int max)
{
    int n = 0;
    for (int i = 0; i < c->n && n < max; i++)
        if (c->f[i].id == ID_CORR)
            steer[n++] = corr_of(&c->f[i]).steer;
    return n;
}

/* Receive times jittered by up to +/-3 ms (a late lockstep tick): with the
 * sample clock the corrections are those of the clean run, sample for
 * sample; with the frames' clock they follow the jitter. */
static void test_sample_clock_ignores_jitter(void **state)
{
    fixture *x = *state;
    static double clean[4096], jittered[4096];
    zmpd_sink sink = { capture_write, &x->out };
    for (int clock = 1; clock >= 0; clock--) {
        x->cfg.sample_clock = clock;
        x->out.n = 0;
        assert_int_equal(zmpd_monitor_init(&x->mon, &x->cfg, &x->tables, sink), 0);
        run_all(x);
        const int n_clean = corrections(&x->out, clean, 4096);
        assert_true(n_clean > 10);
        static zmpd_frame saved[MAXIN];
        memcpy(saved, x->in, sizeof(zmpd_frame) * (size_t)x->n_in);
        uint64_t seed = 7;
        for (int i = 0; i < x->n_in; i++) {
            seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
            x->in[i].t_ns += (int64_t)(seed >> 33) % (6 * MS) - 3 * MS;
        }
        x->out.n = 0;
        assert_int_equal(zmpd_monitor_init(&x->mon, &x->cfg, &x->tables, sink), 0);
        run_all(x);
        memcpy(x->in, saved, sizeof(zmpd_frame) * (size_t)x->n_in);
        const int n_jit = corrections(&x->out, jittered, 4096);
        int same = n_jit == n_clean;
        for (int i = 0; same && i < n_clean; i++)
            same = clean[i] == jittered[i];
        if (clock)
            assert_true(same);
        else
            assert_false(same);
    }
}

/* One status per IMU frame, echoing its counter, every CRC good; the
 * correction of a sample precedes its status. */
static void test_status_per_imu(void **state)
{
    fixture *x = *state;
    run_all(x);
    const int n_imu = count_in(x, 0x100);
    assert_int_equal(count_id(&x->out, ID_STATUS), n_imu);
    int k = 0, saw_release = 0;
    for (int i = 0; i < x->out.n; i++) {
        const zmpd_frame *f = &x->out.f[i];
        assert_true(zmpd_e2e_crc_ok(f->id, f->data));
        if (f->id == ID_STATUS) {
            status_view s = status_of(f);
            assert_int_equal(s.echo, (unsigned)(k % 16));
            assert_int_equal(s.counter, (unsigned)(k % 16));
            assert_float_equal(s.horizon, 0.4, 1e-9);
            if (s.state == ZMPD_STATE_INTERVENING) {
                assert_true(i > 0 && x->out.f[i - 1].id == ID_CORR);
                assert_int_equal(corr_of(&x->out.f[i - 1]).active, 1);
            }
            /* Time to lift is within the horizon, and 0 when lifting now. */
            if (s.ttl >= 0.0)
                assert_true(s.ttl <= 0.4 + 0.01);
            if (fabs(s.now) >= 1.0 + 1e-3)
                assert_float_equal(s.ttl, 0.0, 1e-9);
            k++;
        } else if (f->id == ID_CORR && !corr_of(f).active) {
            saw_release = 1;
        }
    }
    assert_true(saw_release);
    /* ZMP_DIAG once per second of log time, all counters zero. */
    const double span = (double)(x->in[x->n_in - 1].t_ns - x->in[0].t_ns) * 1e-9;
    assert_int_equal(count_id(&x->out, ID_DIAG), (int)floor(span));
    for (int i = 0; i < x->out.n; i++)
        if (x->out.f[i].id == ID_DIAG) {
            diag_view d = diag_of(&x->out.f[i]);
            assert_int_equal(d.bad_crc + d.counter_jumps + d.stale + d.out_of_range + d.bus_errors +
                                 d.overruns + d.bad_length,
                             0);
        }
}

/* The same run twice gives the same frames: replays are exact. */
static void test_deterministic(void **state)
{
    fixture *x = *state;
    run_all(x);
    static capture first;
    first = x->out;
    zmpd_sink sink = { capture_write, &x->out };
    x->out.n = 0;
    assert_int_equal(zmpd_monitor_init(&x->mon, &x->cfg, &x->tables, sink), 0);
    run_all(x);
    assert_int_equal(first.n, x->out.n);
    for (int i = 0; i < first.n; i++) {
        assert_true(first.f[i].t_ns == x->out.f[i].t_ns);
        assert_memory_equal(first.f[i].data, x->out.f[i].data, 8);
    }
}

/* Frames that must be dropped -- bad CRC, wrong length, other ids, remote
 * and extended frames -- added to a clean run change no decision: the
 * status and correction frames are identical; ZMP_DIAG counts them. */
static void test_garbage_changes_nothing(void **state)
{
    fixture *x = *state;
    run_all(x);
    static capture clean;
    clean = x->out;

    static zmpd_frame mixed[MAXIN * 3];
    int n = 0;
    uint32_t rnd = 12345;
    unsigned bad_crc = 0, bad_len = 0;
    for (int i = 0; i < x->n_in; i++) {
        mixed[n++] = x->in[i];
        for (int j = 0; j < 2; j++) {
            zmpd_frame g = x->in[i];
            rnd = rnd * 1103515245u + 12345u;
            for (int b = 0; b < 8; b++)
                g.data[b] = (uint8_t)((rnd >> (b * 3)) ^ (rnd >> 16));
            switch ((rnd >> 24) % 5) {
            case 0:
                g.id = 0x100 + (rnd >> 8) % 5;
                g.len = (uint8_t)((rnd >> 4) % 8);
                bad_len++;
                break;
            case 1: g.id = (rnd >> 5) & 0x7ff; break;
            case 2:
                g.flags = ZMPD_FRAME_EFF;
                g.id = 0x100;
                break;
            case 3: g.flags = ZMPD_FRAME_RTR; break;
            default:
                g.id = 0x100 + (rnd >> 8) % 5;
                g.len = 8;
                break;
            }
            /* A random frame on an input id that happens to carry a good
             * CRC is a valid frame, not garbage: make sure it is bad. */
            if (g.len == 8 && !g.flags && g.id >= 0x100 && g.id <= 0x104) {
                if (zmpd_e2e_crc_ok(g.id, g.data))
                    g.data[0] ^= 0x5a;
                bad_crc++;
            }
            mixed[n++] = g;
        }
    }
    zmpd_sink sink = { capture_write, &x->out };
    x->out.n = 0;
    assert_int_equal(zmpd_monitor_init(&x->mon, &x->cfg, &x->tables, sink), 0);
    for (int i = 0; i < n; i++)
        zmpd_monitor_frame(&x->mon, &mixed[i]);

    int a = 0, b = 0;
    unsigned diag_crc = 0;
    for (;;) {
        while (a < clean.n && clean.f[a].id == ID_DIAG)
            a++;
        while (b < x->out.n && x->out.f[b].id == ID_DIAG)
            diag_crc += diag_of(&x->out.f[b++]).bad_crc;
        if (a >= clean.n || b >= x->out.n)
            break;
        assert_int_equal(clean.f[a].id, x->out.f[b].id);
        assert_memory_equal(clean.f[a].data, x->out.f[b].data, 8);
        a++;
        b++;
    }
    assert_int_equal(a, clean.n);
    assert_int_equal(b, x->out.n);
    assert_int_equal(x->mon.total.bad_crc, bad_crc);
    assert_true(x->mon.total.bad_length > 0);
    assert_true(diag_crc > 0 && diag_crc <= bad_crc);
}

/* A corrupted IMU frame gets no answer and no observer step; the next one
 * shows a counter jump (its predecessor was never accepted) and is
 * dropped too: the rule of the DBC comment. */
static void test_bad_imu_dropped(void **state)
{
    fixture *x = *state;
    /* Isolated losses (every fifth IMU frame), so that the IMU never goes
     * stale and no timer status fills the gap. */
    int corrupted = 0, imu = 0;
    for (int i = 0; i < x->n_in; i++)
        if (x->in[i].id == 0x100 && imu++ % 5 == 4 && corrupted < 5) {
            x->in[i].data[3] ^= 0x01;
            corrupted++;
        }
    run_all(x);
    assert_int_equal(count_id(&x->out, ID_STATUS), count_in(x, 0x100) - 10);
    assert_int_equal(x->mon.total.bad_crc, 5);
    assert_int_equal(x->mon.total.counter_jumps, 5);
}

/* Counter jump: the frame after a lost one is dropped, the next is used. */
/* The tables of strategy s (a brake strategy's carry the moment's). */
static void use_strategy(fixture *x, zmp_strategy s)
{
    zmpd_tables_free(&x->tables);
    x->cfg.guard.strategy = s;
    if (zfix_tables(&x->cfg, VEHICLE, &x->tables, "test_pipeline") != 0)
        fail_msg("no tables");
}

static void rerun(fixture *x)
{
    zmpd_sink sink = { capture_write, &x->out };
    x->out.n = 0;
    assert_int_equal(zmpd_monitor_init(&x->mon, &x->cfg, &x->tables, sink), 0);
    run_all(x);
}

static void test_counter_jump(void **state)
{
    fixture *x = *state;
    /* Remove one IMU frame (as if lost on the bus) in the middle. */
    int k = 0, removed = -1;
    for (int i = 0; i < x->n_in; i++) {
        if (x->in[i].id == 0x100 && removed < 0 && i > 300) {
            removed = i;
            continue;
        }
        x->in[k++] = x->in[i];
    }
    x->n_in = k;
    run_all(x);
    assert_int_equal(x->mon.total.counter_jumps, 1);
    assert_int_equal(count_id(&x->out, ID_STATUS), count_in(x, 0x100) - 1);
}

/* A lost IMU frame 0.3 s before the trigger: the IMU re-qualifies (two
 * samples answered DEGRADED), the estimate built from the trusted samples
 * is kept, and the correction starts at the same sample as without it. */
static void test_lost_frame_keeps_the_trigger(void **state)
{
    fixture *x = *state;
    run_all(x);
    const double clean = first_state_time(x, ZMPD_STATE_INTERVENING);
    int k = 0, removed = 0, imu = 0;
    for (int i = 0; i < x->n_in; i++) {
        if (x->in[i].id == 0x100 && imu++ == 20 && !removed) {
            removed = 1;
            continue;
        }
        x->in[k++] = x->in[i];
    }
    x->n_in = k;
    rerun(x);
    int degraded = 0;
    for (int i = 0; i < x->out.n; i++)
        if (x->out.f[i].id == ID_STATUS && status_of(&x->out.f[i]).state == ZMPD_STATE_DEGRADED &&
            status_of(&x->out.f[i]).t - (double)x->in[0].t_ns * 1e-9 > 0.1)
            degraded++;
    assert_int_equal(degraded, x->cfg.trust.qualify_frames - 1);
    assert_true(clean > 0.0);
    assert_float_equal(first_state_time(x, ZMPD_STATE_INTERVENING), clean, 1e-9);
}

static void test_out_of_range(void **state)
{
    fixture *x = *state;
    /* A steering frame with a raw value beyond 0.8 rad, properly
     * protected: counted and dropped, the previous steering stays. */
    for (int i = 0; i < x->n_in; i++)
        if (x->in[i].id == 0x101 && i > 200) {
            zmpd_frame *f = &x->in[i];
            f->data[2] = 0x40;
            f->data[3] = 0x7f; /* 32576 * 5e-5 = 1.63 rad */
            zmpd_e2e_protect(f->id, f->data, zmpd_e2e_counter(f->data));
            break;
        }
    run_all(x);
    assert_int_equal(x->mon.total.out_of_range, 1);
    /* The next STEERING frame is a counter jump (its predecessor was not
     * accepted): drop-and-resync costs one more frame. */
    assert_int_equal(x->mon.total.counter_jumps, 1);
    assert_int_equal(count_id(&x->out, ID_STATUS), count_in(x, 0x100));
}

/* IMU lost: DEGRADED as soon as 3 cycle times have passed since the last
 * frame, no correction while degraded, back when IMU returns. */
static void test_stale_degraded_recovery(void **state)
{
    fixture *x = *state;
    const int64_t t0 = x->in[0].t_ns;
    const int64_t gap_from = t0 + 450 * MS, gap_to = t0 + 650 * MS;
    int k = 0;
    int64_t last_imu = 0;
    for (int i = 0; i < x->n_in; i++) {
        const zmpd_frame *f = &x->in[i];
        if (f->id == 0x100 && f->t_ns >= gap_from && f->t_ns < gap_to)
            continue;
        if (f->id == 0x100 && f->t_ns < gap_from)
            last_imu = f->t_ns;
        x->in[k++] = *f;
    }
    x->n_in = k;
    run_all(x);
    int64_t first_degraded = -1, first_back = -1;
    for (int i = 0; i < x->out.n; i++) {
        const zmpd_frame *f = &x->out.f[i];
        if (f->t_ns < gap_from)
            continue;
        if (f->id == ID_STATUS) {
            status_view s = status_of(f);
            if (s.state == ZMPD_STATE_DEGRADED && first_degraded < 0)
                first_degraded = f->t_ns;
            if (s.state != ZMPD_STATE_DEGRADED && first_degraded >= 0 && first_back < 0)
                first_back = f->t_ns;
        }
        if (f->id == ID_CORR && first_degraded >= 0 && f->t_ns < gap_to)
            assert_int_equal(corr_of(f).active, 0);
    }
    assert_true(first_degraded > 0);
    /* At the exact deadline: more than 3 cycle times after the last frame. */
    assert_true(first_degraded - last_imu == 3 * 10 * MS + 1);
    /* Back after qualify_frames in-sequence IMU frames: the first frames
     * after the silence are answered DEGRADED. */
    const int64_t q = (x->cfg.trust.qualify_frames - 1) * 10 * MS;
    assert_true(first_back >= gap_to + q && first_back < gap_to + q + 10 * MS);
    /* Statuses kept coming from the supervision timer, one per period. */
    int timer_statuses = 0;
    for (int i = 0; i < x->out.n; i++)
        if (x->out.f[i].id == ID_STATUS && x->out.f[i].t_ns >= first_degraded &&
            x->out.f[i].t_ns < gap_to)
            timer_statuses++;
    assert_true(timer_statuses >= 15);
    assert_true(x->mon.total.stale >= 1);
}

static void test_degraded_before_inputs(void **state)
{
    fixture *x = *state;
    /* IMU alone: no steering, no speed. */
    for (int i = 0; i < x->n_in && i < 200; i++)
        if (x->in[i].id == 0x100)
            zmpd_monitor_frame(&x->mon, &x->in[i]);
    assert_true(count_id(&x->out, ID_STATUS) > 0);
    for (int i = 0; i < x->out.n; i++) {
        assert_int_not_equal(x->out.f[i].id, ID_CORR);
        if (x->out.f[i].id == ID_STATUS)
            assert_int_equal(status_of(&x->out.f[i]).state, ZMPD_STATE_DEGRADED);
    }
}

static void test_speed_outside_tables(void **state)
{
    fixture *x = *state;
    for (int i = 0; i < x->n_in; i++)
        if (x->in[i].id == 0x102) {
            const int64_t t = x->in[i].t_ns;
            zsim_speed(60.0, zmpd_e2e_counter(x->in[i].data), &x->in[i]); /* grid ends at 45 */
            x->in[i].t_ns = t;
        }
    run_all(x);
    for (int i = 0; i < x->out.n; i++) {
        if (x->out.f[i].id == ID_STATUS)
            assert_int_equal(status_of(&x->out.f[i]).state, ZMPD_STATE_DEGRADED);
        assert_int_not_equal(x->out.f[i].id, ID_CORR);
    }
}

static void test_error_frames_and_diag(void **state)
{
    fixture *x = *state;
    zmpd_frame e;
    memset(&e, 0, sizeof e);
    e.flags = ZMPD_FRAME_ERR;
    e.len = 8;
    int k = 0;
    static zmpd_frame more[MAXIN + 16];
    for (int i = 0; i < x->n_in; i++) {
        more[k++] = x->in[i];
        if (i == 100 || i == 101) {
            e.t_ns = x->in[i].t_ns + 1000;
            e.id = i == 100 ? 0x40 /* bus off */ : 0x88;
            more[k++] = e;
        }
    }
    for (int i = 0; i < k; i++)
        zmpd_monitor_frame(&x->mon, &more[i]);
    assert_int_equal(x->mon.total.bus_errors, 2);
    assert_int_equal(x->mon.total.bus_off, 1);
    int found = 0;
    for (int i = 0; i < x->out.n && !found; i++)
        if (x->out.f[i].id == ID_DIAG) {
            diag_view d = diag_of(&x->out.f[i]);
            assert_int_equal(d.bus_errors, 2);
            found = 1;
        }
    assert_true(found);
    /* Counters restart with each ZMP_DIAG. */
    int seen = 0;
    for (int i = 0; i < x->out.n; i++)
        if (x->out.f[i].id == ID_DIAG && seen++ > 0)
            assert_int_equal(diag_of(&x->out.f[i]).bus_errors, 0);
}

static void test_tx_overrun_counted(void **state)
{
    fixture *x = *state;
    x->out.fail_with = -ENOBUFS;
    for (int i = 0; i < x->n_in && i < 500; i++)
        zmpd_monitor_frame(&x->mon, &x->in[i]);
    assert_true(x->mon.total.tx_fail > 0);
    x->out.fail_with = 0;
    for (int i = 500; i < x->n_in; i++)
        zmpd_monitor_frame(&x->mon, &x->in[i]);
    int found = 0;
    for (int i = 0; i < x->out.n; i++)
        if (x->out.f[i].id == ID_DIAG && diag_of(&x->out.f[i]).overruns > 0)
            found = 1;
    assert_true(found);
}

/* Time that jumps -- back to 1970, an hour ahead, out of range -- ends each
 * catch-up quickly, drops (and counts) frames whose time is out of range or
 * far behind, and leaves the pipeline working. */
static void test_time_jumps(void **state)
{
    fixture *x = *state;
    const int64_t hour = 3600LL * 1000000000LL;
    for (int i = 0; i < x->n_in; i++) {
        if (i >= 300 && i < 310)
            x->in[i].t_ns = (int64_t)i * MS; /* back to 1970 */
        else if (i >= 600)
            x->in[i].t_ns += hour; /* an hour ahead */
        if (i >= 900 && i < 905)
            x->in[i].t_ns = INT64_MAX - 5 + (i - 900); /* overflow bait */
        if (i >= 905 && i < 908)
            x->in[i].t_ns = -1 - (int64_t)(i - 905);
    }
    run_all(x);
    assert_true(x->out.n < 4 * x->n_in);
    assert_int_equal(x->mon.total.bad_time, 10 + 5 + 3);
    for (int i = 0; i < x->out.n; i++)
        assert_true(x->out.f[i].t_ns >= 0 && x->out.f[i].t_ns <= ZMPD_T_MAX_NS);
    /* The end of the run is ordinary again: statuses with a live state. */
    const zmpd_frame *f = NULL;
    for (int i = x->out.n - 1; i >= 0 && !f; i--)
        if (x->out.f[i].id == ID_STATUS)
            f = &x->out.f[i];
    assert_non_null(f);
    assert_int_not_equal(status_of(f).state, ZMPD_STATE_DEGRADED);
}

/* Authority limits: the defaults leave the paper's corrections alone (both
 * strategies, the e2e settings: latch, counter-steer to 8.5 deg); tight
 * ones bound every request in angle and rate, and end a correction at its
 * maximum duration, handed back and not restarted at once. */
static void test_authority_limits(void **state)
{
    fixture *x = *state;
    x->cfg.guard.latch = 1;
    x->cfg.guard.duration = 0.909090909;
    x->cfg.guard.counter_amplitude = 8.5 * M_PI / 180.0;
    for (int s = ZMP_STRATEGY_RETURN; s <= ZMP_STRATEGY_COUNTER; s++) {
        x->cfg.guard.strategy = (zmp_strategy)s;
        rerun(x);
        assert_true(count_id(&x->out, ID_CORR) > 100);
        assert_int_equal(x->mon.total.limited, 0);
    }
    x->cfg.guard.strategy = ZMP_STRATEGY_COUNTER;
    x->cfg.steer_limits.max = 0.1;
    x->cfg.steer_limits.rate = 0.2;
    rerun(x);
    static double steer[CAPTURE_MAX];
    const int n = corrections(&x->out, steer, CAPTURE_MAX);
    assert_true(n > 100);
    assert_true(x->mon.total.limited >= 1);
    for (int i = 0; i < n; i++) {
        assert_true(fabs(steer[i]) <= 0.1 + 5e-5);
        if (i > 0)
            assert_true(fabs(steer[i] - steer[i - 1]) <= 0.2 * 0.01 + 1e-4);
    }
    /* Duration: latched, the correction would hold to the end of the run. */
    x->cfg.steer_limits.max = 0.5;
    x->cfg.steer_limits.rate = 2.0;
    x->cfg.steer_limits.duration = 0.5;
    x->cfg.guard.strategy = ZMP_STRATEGY_RETURN;
    rerun(x);
    int64_t on = -1, off = -1;
    for (int i = 0; i < x->out.n && off < 0; i++) {
        if (x->out.f[i].id != ID_CORR)
            continue;
        if (corr_of(&x->out.f[i]).active && on < 0)
            on = x->out.f[i].t_ns;
        else if (!corr_of(&x->out.f[i]).active && on >= 0)
            off = x->out.f[i].t_ns;
    }
    assert_true(on > 0 && off > on);
    assert_true(off - on >= 500 * MS && off - on <= 520 * MS);
    assert_int_equal(x->mon.total.limited, x->mon.total.triggers);
}

/* Monitor-only strategy warns but never corrects. */
static void test_strategy_none(void **state)
{
    fixture *x = *state;
    x->cfg.guard.strategy = ZMP_STRATEGY_NONE;
    zmpd_sink sink = { capture_write, &x->out };
    assert_int_equal(zmpd_monitor_init(&x->mon, &x->cfg, &x->tables, sink), 0);
    run_all(x);
    assert_int_equal(count_id(&x->out, ID_CORR), 0);
    assert_true(first_state_time(x, ZMPD_STATE_WARNING) > 0.0);
    assert_true(first_state_time(x, ZMPD_STATE_INTERVENING) < 0.0);
}

/* The MPC strategy through the whole pipeline: corrections marked MPC (3)
 * on the bus, bounded by the actuator's angle, each one rate-limited
 * against the last, and no allocation per frame with the QP solves. */
static void test_strategy_mpc(void **state)
{
    fixture *x = *state;
    x->cfg.horizon = 0.34;
    use_strategy(x, ZMP_STRATEGY_MPC);
    zmpd_sink sink = { capture_write, &x->out };
    x->out.n = 0;
    assert_int_equal(zmpd_monitor_init(&x->mon, &x->cfg, &x->tables, sink), 0);
    allocs = 0;
    run_all(x);
    const long n_alloc = allocs;
    assert_int_equal(n_alloc, 0);
    zmp_mpc_config mc;
    assert_int_equal(zmpd_mpc_config(&x->cfg, &x->vehicle, &mc), ZMP_OK);
    assert_int_equal(mc.horizon, 17);
    int active = 0;
    double prev = NAN;
    for (int i = 0; i < x->out.n; i++) {
        if (x->out.f[i].id != ID_CORR)
            continue;
        corr_view c = corr_of(&x->out.f[i]);
        assert_int_equal(c.strategy, 3);
        if (!c.active)
            continue;
        active++;
        assert_true(fabs(c.steer) <= mc.max_angle + 1e-4);
        if (!isnan(prev)) /* 5e-5 rad: the signal's resolution */
            assert_true(fabs(c.steer - prev) <= mc.max_rate * mc.period + 1e-4);
        prev = c.steer;
    }
    assert_true(active > 10);
    assert_true(x->mon.total.triggers >= 1);
    zmpd_monitor_free(&x->mon);
}

/* The MPC's corrections obey [limits] as every strategy's: it plans within
 * max_angle and max_rate, the request is cut to them, and the duration limit
 * hands back. */
static void mpc_rerun(fixture *x)
{
    zmpd_monitor_free(&x->mon);
    x->cfg.horizon = 0.34;
    use_strategy(x, ZMP_STRATEGY_MPC);
    rerun(x);
}

static void test_mpc_authority_limits(void **state)
{
    fixture *x = *state;
    x->cfg.steer_limits.max = 0.03;
    x->cfg.steer_limits.rate = 0.1;
    mpc_rerun(x);
    zmp_mpc_config mc;
    assert_int_equal(zmpd_mpc_config(&x->cfg, &x->vehicle, &mc), ZMP_OK);
    assert_true(mc.max_angle == 0.03 && mc.max_rate == 0.1);
    static double steer[CAPTURE_MAX];
    const int n = corrections(&x->out, steer, CAPTURE_MAX);
    assert_true(n > 10);
    for (int i = 0; i < n; i++) {
        assert_true(fabs(steer[i]) <= 0.03 + 5e-5);
        if (i > 0)
            assert_true(fabs(steer[i] - steer[i - 1]) <= 0.1 * 0.01 + 1e-4);
    }
    /* Duration: the hand-back comes at the limit, and no new take-over
     * follows while the preview stays high. */
    x->cfg.steer_limits.max = 0.5;
    x->cfg.steer_limits.rate = 2.0;
    x->cfg.steer_limits.duration = 0.2;
    mpc_rerun(x);
    int64_t on = -1, off = -1;
    int takeovers = 0, was = 0;
    for (int i = 0; i < x->out.n; i++) {
        if (x->out.f[i].id != ID_CORR)
            continue;
        const int a = corr_of(&x->out.f[i]).active;
        if (a && !was && ++takeovers == 1)
            on = x->out.f[i].t_ns;
        if (!a && was && off < 0)
            off = x->out.f[i].t_ns;
        was = a;
    }
    assert_true(on > 0 && off > on);
    assert_true(off - on >= 200 * MS && off - on <= 220 * MS);
    assert_true(x->mon.total.limited >= 1);
    assert_int_equal(x->mon.total.limited, x->mon.total.triggers);
    zmpd_monitor_free(&x->mon);
}

/* The active brake requests of a run, in order, and where the first one
 * and the release are. */
typedef struct brake_run {
    int n, releases, first, last, release;
    double force[CAPTURE_MAX];
} brake_run;

static void brake_requests(const capture *c, brake_run *b)
{
    b->n = b->releases = 0;
    b->first = b->last = b->release = -1;
    for (int i = 0; i < c->n; i++) {
        if (c->f[i].id != ID_BRAKE)
            continue;
        const brake_view v = brake_of(&c->f[i]);
        if (v.active) {
            if (b->first < 0)
                b->first = i;
            b->last = i;
            b->force[b->n++] = v.force;
        } else {
            b->releases++;
            b->release = i;
        }
    }
}

/* zmpd --strategy brake on the paper's manoeuvre: from the trigger on,
 * after each IMU sample, a ZMP_BRAKE_REQUEST on the outer front wheel (the
 * left: the manoeuvre turns right) whose yaw moment and deceleration are the
 * force's, within the guard's cap; one release at the end; no steering
 * correction; ZMP_DIAG2 says it braked; nothing allocates per frame. */
static void test_strategy_brake(void **state)
{
    fixture *x = *state;
    use_strategy(x, ZMP_STRATEGY_BRAKE);
    zmpd_sink sink = { capture_write, &x->out };
    x->out.n = 0;
    assert_int_equal(zmpd_monitor_init(&x->mon, &x->cfg, &x->tables, sink), 0);
    allocs = 0;
    run_all(x);
    assert_int_equal(allocs, 0);
    assert_int_equal(count_id(&x->out, ID_CORR), 0);
    static brake_run b;
    brake_requests(&x->out, &b);
    assert_true(b.n > 100);
    assert_int_equal(b.releases, 1);
    assert_true(b.release > b.last);
    /* the request comes first, then the status of the same sample */
    assert_int_equal(x->out.f[b.first + 1].id, ID_STATUS);
    assert_int_equal(status_of(&x->out.f[b.first + 1]).state, ZMPD_STATE_INTERVENING);
    const zmp_vehicle *v = &x->vehicle;
    const double cap = ZMP_BRAKE_MU * v->m * v->g * v->b / (2.0 * (v->a + v->b));
    double peak = 0.0;
    for (int i = b.first; i <= b.last; i++) {
        if (x->out.f[i].id != ID_BRAKE)
            continue;
        const brake_view r = brake_of(&x->out.f[i]);
        assert_int_equal(r.strategy, 1);
        assert_int_equal(r.wheel, 1);
        assert_true(r.force <= cap + 2.0);
        /* the resolutions: 2 N m, 0.01 m/s^2 */
        assert_true(fabs(r.mz - r.force * 0.5 * v->t_r) <= 2.0 + 1.0);
        assert_true(fabs(r.ax - r.force / v->m) <= 0.006);
        peak = fmax(peak, r.force);
    }
    assert_true(peak > 0.9 * cap);
    assert_true(x->mon.total.brake_out == (uint64_t)(b.n + b.releases));
    int braked = 0;
    for (int i = 0; i < x->out.n; i++)
        if (x->out.f[i].id == ID_DIAG2)
            braked += (int)diag2_of(&x->out.f[i]).braked;
    assert_true(braked >= 1);
    /* the first samples, before any braking, said not braked */
    for (int i = 0; i < b.first; i++)
        if (x->out.f[i].id == ID_DIAG2)
            assert_int_equal(diag2_of(&x->out.f[i]).braked, 0);
}

/* zmpd previews a braked run as zmp_simulate does: the request in effect
 * (the one it sent last, after its limiter) held over the preview.  At every
 * braked sample zmpd's current and previewed yZMP equal the library's
 * stepper (exact rows at the bus's speed, the moment added by superposition)
 * on zmpd's own estimate, and differ from the preview without the moment. */
static void test_brake_preview_holds_the_moment(void **state)
{
    fixture *x = *state;
    use_strategy(x, ZMP_STRATEGY_BRAKE);
    zmpd_sink sink = { capture_write, &x->out };
    x->out.n = 0;
    assert_int_equal(zmpd_monitor_init(&x->mon, &x->cfg, &x->tables, sink), 0);
    const zmp_table *tb = &x->tables.table;
    zmp_stepper st;
    assert_int_equal(
        zmp_stepper_init(&st, &x->vehicle, ZMP_MODEL_ROLL, x->sim.dt, x->cfg.horizon, x->sim.speed),
        ZMP_OK);
    assert_int_equal(zmp_stepper_add_yaw_moment(&st), ZMP_OK);
    int braked = 0;
    double err = 0.0, part = 0.0;
    allocs = 0;
    for (int i = 0; i < x->n_in; i++) {
        const double mz = x->mon.brake_mz;
        const uint64_t samples = x->mon.total.imu;
        zmpd_monitor_frame(&x->mon, &x->in[i]);
        if (mz == 0.0 || x->mon.total.imu == samples || x->mon.state == ZMPD_STATE_DEGRADED)
            continue;
        double xf[ZMP_NX_MAX] = { 0 };
        for (int k = 0; k < tb->nr; k++)
            xf[tb->ridx[k]] = x->mon.x_est[k];
        const double u[ZMP_NU] = { x->mon.q[ZMPD_Q_STEER], x->mon.q[ZMPD_Q_BANK] };
        assert_int_equal(zmp_stepper_set_speed(&st, x->mon.q[ZMPD_Q_SPEED]), ZMP_OK);
        double yn, yp, yn0, yp0;
        zmp_stepper_yzmp_mz(&st, xf, u, mz, &yn, &yp);
        zmp_stepper_yzmp(&st, xf, u, &yn0, &yp0);
        err = fmax(err, fmax(fabs(x->mon.last.yzmp_now - yn), fabs(x->mon.last.yzmp_preview - yp)));
        part = fmax(part, fabs(yp - yp0));
        braked++;
    }
    assert_int_equal(allocs, 0);
    print_message("%d braked samples: zmpd - library %.2e, the held moment's part up to %.3f\n",
                  braked, err, part);
    assert_true(braked > 100);
    assert_true(part > 0.1);
    assert_true(err < 1e-6);
}

/* The library's braked run (zmp_simulate, strategy brake, the guard's
 * settings of zmp_paper_guard) against zmpd in closed loop with the same
 * model: ZMP_BRAKE_REQUEST applied from the next sample on. */
static void brake_loop(fixture *x, double amplitude, double frequency, zloop_result *r,
                       zmp_sim_summary *s)
{
    use_strategy(x, ZMP_STRATEGY_BRAKE);
    x->cfg.sample_clock = 1;
    x->sim.amplitude = amplitude;
    x->sim.frequency = frequency;
    x->sim.duration = 3.0;
    allocs = 0;
    assert_int_equal(zloop_run(&x->mon, &x->cfg, &x->tables, &x->sim, NULL, r), 0);
    assert_int_equal(allocs, 0);
    zmp_sim_config sc;
    zmp_sim_config_default(&sc);
    sc.scn.speed = x->sim.speed;
    sc.scn.bank = x->sim.bank;
    sc.scn.dt = x->sim.dt;
    sc.scn.duration = x->sim.duration;
    sc.driver.amplitude = amplitude;
    sc.driver.frequency = frequency;
    sc.strategy = ZMP_STRATEGY_BRAKE;
    sc.preview = x->cfg.horizon;
    assert_int_equal(zmp_simulate(&x->vehicle, &sc, NULL, NULL, s), ZMP_OK);
    print_message("%+.1f deg %.2f Hz: zmpd in the loop peak %.4f at %.2f s, braking %.2f s, "
                  "%d release(s), speed lost %.3f m/s; zmp_simulate %.4f at %.2f s, %.2f s, "
                  "%.3f m/s\n",
                  amplitude / (M_PI / 180.0), frequency, r->peak, r->t_peak, r->t_brake,
                  r->brake_releases, r->speed_lost, s->peak_now, s->t_peak, s->t_brake,
                  s->speed_lost);
}

/* In closed loop zmpd brakes as zmp_simulate does: the same trigger, the
 * same peak, and, on a case the brake keeps below lift, the same release and
 * re-application, which the held moment in the preview decides (without it
 * zmpd brakes 1 m/s more there) on an estimate that carries the moment's
 * response (without it zmpd releases a sample late). */
static void test_brake_closed_loop_matches_simulation(void **state)
{
    fixture *x = *state;
    zloop_result r;
    zmp_sim_summary s;
    brake_loop(x, -8.5 * M_PI / 180.0, 0.55, &r, &s); /* the paper's case */
    assert_true(fabs(r.t_trigger - s.t_trigger) < 1e-9);
    assert_true(fabs(r.peak - s.peak_now) < 5e-4);
    zmpd_monitor_free(&x->mon);
    brake_loop(x, -4.0 * M_PI / 180.0, 0.9, &r, &s);
    assert_true(s.peak_now < 1.0 && r.peak < 1.0);
    assert_true(fabs(r.t_trigger - s.t_trigger) < 1e-9);
    assert_true(fabs(r.peak - s.peak_now) < 5e-4);
    assert_true(fabs(r.t_brake - s.t_brake) < 0.015); /* a sample */
    assert_true(fabs(r.speed_lost - s.speed_lost) < 0.005);
}

/* [limits] bounds every brake request in force (and by max_decel x mass),
 * in rate against the last one (from 0 at the start), and in duration;
 * a cut request counts in Limited once. */
static void test_brake_authority_limits(void **state)
{
    fixture *x = *state;
    use_strategy(x, ZMP_STRATEGY_BRAKE);
    rerun(x);
    assert_int_equal(x->mon.total.limited, 0); /* the defaults cut nothing */
    static brake_run b;
    x->cfg.brake_limits.max = 3000.0;
    x->cfg.brake_limits.rate = 20000.0;
    rerun(x);
    brake_requests(&x->out, &b);
    assert_true(b.n > 100);
    assert_int_equal(x->mon.total.limited, 1);
    for (int i = 0; i < b.n; i++) {
        assert_true(b.force[i] <= 3000.0 + 2.0);
        const double prev = i > 0 ? b.force[i - 1] : 0.0;
        assert_true(fabs(b.force[i] - prev) <= 20000.0 * 0.01 + 2.0);
    }
    x->cfg.brake_limits = (zmpd_authority){ 20000.0, 2e5, 10.0 };
    x->cfg.max_decel = 0.5;
    rerun(x);
    brake_requests(&x->out, &b);
    for (int i = 0; i < b.n; i++)
        assert_true(b.force[i] <= 0.5 * x->vehicle.m + 2.0);
    x->cfg.max_decel = 10.0;
    x->cfg.brake_limits.duration = 0.3;
    rerun(x);
    brake_requests(&x->out, &b);
    const int64_t on = x->out.f[b.first].t_ns, off = x->out.f[b.release].t_ns;
    assert_true(off - on >= 300 * MS && off - on <= 320 * MS);
    assert_int_equal(x->mon.total.limited, x->mon.total.triggers);
}

static capture loop_log;

/* The largest step into an Active brake request (from 0 N after a
 * release) and the longest run of Active ones, in the loop's log. */
static void brake_steps(const capture *c, double *worst, int64_t *longest)
{
    double prev = 0.0;
    int64_t on = -1;
    *worst = 0.0;
    *longest = 0;
    for (int i = 0; i < c->n; i++) {
        if (c->f[i].id != ID_BRAKE)
            continue;
        const brake_view b = brake_of(&c->f[i]);
        /* a release (Active 0) hands the wheel back at once, from any force */
        if (b.active)
            *worst = fmax(*worst, fabs(b.force - prev));
        prev = b.active ? b.force : 0.0;
        if (!b.active)
            on = -1;
        else if (on < 0)
            on = c->f[i].t_ns;
        else if (c->f[i].t_ns - on > *longest)
            *longest = c->f[i].t_ns - on;
    }
}

/* The brake re-applied while its release still holds a force (-4 deg,
 * 0.9 Hz: BRAKE_RELEASE -> BRAKING, a guard trigger) continues the Active
 * request zmpd is sending, as the brake ECU sees it: [limits]' duration
 * counts from its first application and its rate from the force sent.
 * zmpd restarted its limiter at every re-application (its clock from there,
 * its rate from 0 N): with max_brake_duration 1 s one Active request ran
 * 2.38 s. */
static void test_brake_reapplied_continues_the_request(void **state)
{
    fixture *x = *state;
    use_strategy(x, ZMP_STRATEGY_BRAKE);
    x->cfg.brake_limits.rate = 50000.0;
    x->cfg.sample_clock = 1;
    x->sim.amplitude = -4.0 * M_PI / 180.0;
    x->sim.frequency = 0.9;
    x->sim.duration = 3.0;
    zloop_result r;
    double worst;
    int64_t longest;
    loop_log.n = 0;
    assert_int_equal(zloop_run(&x->mon, &x->cfg, &x->tables, &x->sim, &loop_log, &r), 0);
    assert_true(x->mon.total.triggers >= 2); /* released, then re-applied */
    brake_steps(&loop_log, &worst, &longest);
    print_message("re-applied brake: largest step %.0f N (allowed %.0f), longest request %.2f s\n",
                  worst, 50000.0 * 0.01, (double)longest * 1e-9);
    assert_true(worst <= 50000.0 * 0.01 + 4.0);
    zmpd_monitor_free(&x->mon);
    /* the duration bounds the whole Active request, re-application included */
    x->cfg.brake_limits.duration = 1.0;
    loop_log.n = 0;
    assert_int_equal(zloop_run(&x->mon, &x->cfg, &x->tables, &x->sim, &loop_log, &r), 0);
    brake_steps(&loop_log, &worst, &longest);
    print_message("max_brake_duration 1 s: longest request %.2f s\n", (double)longest * 1e-9);
    assert_true(longest <= 1010 * MS);
    zmpd_monitor_free(&x->mon);
}

/* A required input lost while braking releases the brakes at once, and no
 * request follows while it re-qualifies: the steering correction's trust
 * path. */
static void test_brake_released_on_lost_input(void **state)
{
    fixture *x = *state;
    use_strategy(x, ZMP_STRATEGY_BRAKE);
    rerun(x);
    static brake_run b;
    brake_requests(&x->out, &b);
    const int64_t t_mid = x->out.f[b.first].t_ns + 200 * MS;
    /* STEERING silent for 100 ms from there: stale after 3 cycles */
    for (int i = 0; i < x->n_in; i++)
        if (x->in[i].id == 0x101 && x->in[i].t_ns >= t_mid && x->in[i].t_ns < t_mid + 100 * MS)
            x->in[i].id = 0x555;
    rerun(x);
    brake_requests(&x->out, &b);
    int released = -1;
    for (int i = 0; i < x->out.n && released < 0; i++)
        if (x->out.f[i].id == ID_BRAKE && !brake_of(&x->out.f[i]).active &&
            x->out.f[i].t_ns >= t_mid)
            released = i;
    assert_true(released > 0);
    assert_true(x->out.f[released].t_ns <= t_mid + 40 * MS);
    for (int i = released; i < x->out.n; i++) {
        if (x->out.f[i].id == ID_BRAKE && brake_of(&x->out.f[i]).active)
            assert_true(x->out.f[i].t_ns >= t_mid + 100 * MS);
    }
}

/* ---- brake+steer ---------------------------------------------------------- */
static double signed_force(const brake_view *b)
{
    return b->wheel == 1 ? b->force : (b->wheel == 2 ? -b->force : 0.0);
}

/* When each actuator's request first went active and first went back to
 * Active 0 after that (-1: never), in the capture's order. */
typedef struct span {
    int64_t on, off;
} span;

static span active_span(const capture *c, uint32_t id)
{
    span sp = { -1, -1 };
    for (int i = 0; i < c->n; i++) {
        if (c->f[i].id != id)
            continue;
        const int a = id == ID_CORR ? corr_of(&c->f[i]).active : brake_of(&c->f[i]).active;
        if (a && sp.on < 0)
            sp.on = c->f[i].t_ns;
        if (!a && sp.on >= 0 && sp.off < 0)
            sp.off = c->f[i].t_ns;
    }
    return sp;
}

/* zmpd --strategy brake+steer in closed loop on the paper's case against
 * zmp_simulate's brake+steer with the driver held as zmpd holds it: both
 * requests go out (ZMP_CORRECTION Strategy MPC, ZMP_BRAKE_REQUEST Strategy
 * BRAKE_STEER) within the MPC's limits, each IMU sample answered
 * correction, brake request, status; the same peak; no allocation. */
static void test_strategy_brake_steer(void **state)
{
    fixture *x = *state;
    use_strategy(x, ZMP_STRATEGY_BRAKE_STEER);
    x->cfg.sample_clock = 1;
    x->sim.duration = 3.0;
    zloop_result r;
    loop_log.n = 0;
    allocs = 0;
    assert_int_equal(zloop_run(&x->mon, &x->cfg, &x->tables, &x->sim, &loop_log, &r), 0);
    assert_int_equal(allocs, 0);
    zmp_mpc_config mc;
    assert_int_equal(zmpd_mpc_config(&x->cfg, &x->vehicle, &mc), ZMP_OK);
    double cap;
    assert_int_equal(zmp_brake_force_cap(&x->vehicle, &cap), ZMP_OK);
    assert_true(mc.brake == 1 && mc.brake_force_max == cap);
    assert_true(fabs(mc.brake_rate - cap / x->cfg.guard.brake_tau) < 1e-9);
    zmp_sim_config sc;
    zmp_sim_config_default(&sc);
    sc.scn.dt = x->sim.dt;
    sc.scn.duration = x->sim.duration;
    sc.strategy = ZMP_STRATEGY_BRAKE_STEER;
    sc.preview = x->cfg.horizon;
    sc.mpc_hold_driver = 1;
    zmp_sim_summary s;
    assert_int_equal(zmp_simulate(&x->vehicle, &sc, NULL, NULL, &s), ZMP_OK);
    print_message("brake+steer: zmpd in the loop peak %.5f, steering dev %.4f rad, brake peak "
                  "%.0f N, %.2f s braked, %.3f m/s lost; zmp_simulate (driver held) %.5f, %.4f "
                  "rad, %.0f N, %.2f s, %.3f m/s\n",
                  r.peak, r.dev_peak, r.brake_peak, r.t_brake, r.speed_lost, s.peak_now, s.dev_peak,
                  s.brake_peak, s.t_brake, s.speed_lost);
    assert_true(r.corrections > 10 && r.brake_peak > 0.0);
    assert_true(fabs(r.peak - s.peak_now) < 2e-3);
    int corr = 0, brk = 0;
    double prev_f = 0.0, prev_d = NAN;
    for (int i = 0; i < loop_log.n; i++) {
        const zmpd_frame *f = &loop_log.f[i];
        if (f->id == ID_CORR && corr_of(f).active) {
            const corr_view c = corr_of(f);
            assert_int_equal(c.strategy, 3);
            assert_true(fabs(c.steer) <= mc.max_angle + 1e-4);
            if (!isnan(prev_d))
                assert_true(fabs(c.steer - prev_d) <= mc.max_rate * mc.period + 1e-4);
            prev_d = c.steer;
            /* the sample's brake request and status follow */
            assert_int_equal(loop_log.f[i + 1].id, ID_BRAKE);
            assert_int_equal(loop_log.f[i + 2].id, ID_STATUS);
            assert_int_equal(status_of(&loop_log.f[i + 2]).state, ZMPD_STATE_INTERVENING);
            corr++;
        }
        if (f->id == ID_BRAKE && brake_of(f).active) {
            const brake_view b = brake_of(f);
            assert_int_equal(b.strategy, 2);
            assert_true(b.force <= mc.brake_force_max + 2.0);
            /* 2 N: the signal's resolution */
            assert_true(fabs(signed_force(&b) - prev_f) <= mc.brake_rate * mc.period + 4.0);
            assert_true(fabs(b.mz - signed_force(&b) * 0.5 * x->vehicle.t_r) <= 3.0);
            prev_f = signed_force(&b);
            brk++;
        }
    }
    assert_int_equal(corr, brk);
    zmpd_monitor_free(&x->mon);
}

/* brake+steer within [limits]: the MPC plans within the lowered angle,
 * rate, force and force rate, and each request is cut to them; each
 * actuator's duration limit hands both back at once, and no take-over
 * follows while the preview stays high. */
static void brake_steer_rerun(fixture *x)
{
    zmpd_monitor_free(&x->mon);
    use_strategy(x, ZMP_STRATEGY_BRAKE_STEER);
    rerun(x);
}

static void test_brake_steer_authority_limits(void **state)
{
    fixture *x = *state;
    x->cfg.steer_limits.max = 0.03;
    x->cfg.steer_limits.rate = 0.1;
    x->cfg.brake_limits.max = 3000.0;
    x->cfg.brake_limits.rate = 20000.0;
    brake_steer_rerun(x);
    zmp_mpc_config mc;
    assert_int_equal(zmpd_mpc_config(&x->cfg, &x->vehicle, &mc), ZMP_OK);
    assert_true(mc.max_angle == 0.03 && mc.max_rate == 0.1);
    assert_true(mc.brake_force_max == 3000.0 && mc.brake_rate == 20000.0);
    int nc = 0, nb = 0;
    double prev_d = NAN, prev_f = 0.0;
    for (int i = 0; i < x->out.n; i++) {
        const zmpd_frame *f = &x->out.f[i];
        if (f->id == ID_CORR && corr_of(f).active) {
            const double d = corr_of(f).steer;
            assert_true(fabs(d) <= 0.03 + 5e-5);
            if (!isnan(prev_d))
                assert_true(fabs(d - prev_d) <= 0.1 * 0.01 + 1e-4);
            prev_d = d;
            nc++;
        } else if (f->id == ID_BRAKE && brake_of(f).active) {
            const brake_view b = brake_of(f);
            assert_true(b.force <= 3000.0 + 2.0);
            assert_true(fabs(signed_force(&b) - prev_f) <= 20000.0 * 0.01 + 4.0);
            prev_f = signed_force(&b);
            nb++;
        }
    }
    assert_true(nc > 10 && nb == nc);
    for (int which = 0; which < 2; which++) {
        x->cfg.steer_limits = (zmpd_authority){ 0.5, 2.0, which == 0 ? 0.2 : 10.0 };
        x->cfg.brake_limits = (zmpd_authority){ 20000.0, 2e5, which == 1 ? 0.2 : 10.0 };
        brake_steer_rerun(x);
        const span sc = active_span(&x->out, ID_CORR), sb = active_span(&x->out, ID_BRAKE);
        assert_true(sc.on > 0 && sc.on == sb.on);
        assert_true(sc.off - sc.on >= 200 * MS && sc.off - sc.on <= 220 * MS);
        assert_true(sb.off == sc.off);
        assert_true(x->mon.total.limited >= 1);
        assert_int_equal(x->mon.total.triggers, 1);
    }
    zmpd_monitor_free(&x->mon);
}

/* A required input lost in the middle of brake+steer's intervention
 * releases both actuators at once, and neither goes active again while it
 * re-qualifies. */
static void test_brake_steer_released_on_lost_input(void **state)
{
    fixture *x = *state;
    brake_steer_rerun(x);
    const int64_t t_mid = active_span(&x->out, ID_CORR).on + 200 * MS;
    for (int i = 0; i < x->n_in; i++)
        if (x->in[i].id == 0x101 && x->in[i].t_ns >= t_mid && x->in[i].t_ns < t_mid + 100 * MS)
            x->in[i].id = 0x555;
    brake_steer_rerun(x);
    int64_t off_c = -1, off_b = -1;
    for (int i = 0; i < x->out.n; i++) {
        const zmpd_frame *f = &x->out.f[i];
        if (f->t_ns < t_mid)
            continue;
        const int a = f->id == ID_CORR    ? corr_of(f).active
                      : f->id == ID_BRAKE ? brake_of(f).active
                                          : -1;
        if (a == 0 && f->id == ID_CORR && off_c < 0)
            off_c = f->t_ns;
        if (a == 0 && f->id == ID_BRAKE && off_b < 0)
            off_b = f->t_ns;
        /* once released, nothing until STEERING is back and re-qualified */
        if (a == 1 && off_c >= 0)
            assert_true(f->t_ns >= t_mid + 100 * MS);
    }
    assert_true(off_c > 0 && off_c == off_b && off_c <= t_mid + 40 * MS);
    zmpd_monitor_free(&x->mon);
}

/* A reload (SIGHUP) swaps in a rebuilt vehicle: the MPC takes the new
 * vehicle's model at the next sample, not when the speed next moves. */
static void test_mpc_model_follows_a_reload(void **state)
{
    fixture *x = *state;
    brake_steer_rerun(x);
    const double U = x->mon.mpc.speed;
    assert_true(isfinite(U));
    double c_old[ZMP_NR_MAX];
    memcpy(c_old, x->mon.mpc.c, sizeof c_old);
    static zmpd_tables other;
    zmpd_config c2 = x->cfg;
    if (zfix_tables(&c2, ZMP_SRCDIR "/vehicles/gmc2500-1989-v2.ini", &other, "test_pipeline"))
        fail_msg("no tables");
    zmpd_monitor_set_tables(&x->mon, &other);
    assert_true(isnan(x->mon.mpc.speed));
    assert_int_equal(
        zmp_mpc_set_speed_mz(&x->mon.mpc, &other.mpc_table, &other.mpc_mz_table, U, 0.05), ZMP_OK);
    zmp_mpc fresh = { .slot = -1 };
    zmp_mpc_config mc = x->mon.mpc.cfg;
    assert_int_equal(zmp_mpc_init(&fresh, &mc), ZMP_OK);
    assert_int_equal(zmp_mpc_set_speed_mz(&fresh, &other.mpc_table, &other.mpc_mz_table, U, 0.05),
                     ZMP_OK);
    double differs = 0.0;
    for (int i = 0; i < fresh.nr; i++) {
        assert_true(x->mon.mpc.c[i] == fresh.c[i] && x->mon.mpc.bd_mz[i] == fresh.bd_mz[i]);
        for (int j = 0; j < fresh.nr; j++)
            assert_true(x->mon.mpc.ad[i][j] == fresh.ad[i][j]);
    }
    for (int i = 0; i < fresh.nr; i++)
        differs = fmax(differs, fabs(fresh.c[i] - c_old[i]));
    assert_true(differs > 1e-3); /* the lowered CG's own model, not the old one */
    zmp_mpc_release(&fresh);
    zmpd_monitor_free(&x->mon);
    zmpd_tables_free(&other);
}

/* A reload that swaps in another vehicle gives brake+steer's MPC that
 * vehicle's brake force cap (zmp_brake_force_cap, max_decel x its mass) and
 * rate: the GMC's 8.1 kN cap was kept for a 1.5 t van whose front wheel
 * takes 3.5 kN, and the MPC planned (and zmpd sent) up to the old one. */
static void test_brake_cap_follows_a_reload(void **state)
{
    fixture *x = *state;
    brake_steer_rerun(x);
    static zmpd_tables van;
    zmpd_config c2 = x->cfg;
    if (zfix_tables(&c2, ZMP_SRCDIR "/vehicles/vw-vanagon.ini", &van, "test_pipeline"))
        fail_msg("no tables");
    zmp_mpc_config want;
    assert_int_equal(zmpd_mpc_config(&x->cfg, &van.vehicle, &want), ZMP_OK);
    assert_true(want.brake_force_max < 0.5 * x->mon.mpc.cfg.brake_force_max);
    zmpd_monitor_set_tables(&x->mon, &van);
    print_message("after the reload: the MPC's cap %.0f N, rate %.0f N/s (the van's %.0f, %.0f)\n",
                  x->mon.mpc.cfg.brake_force_max, x->mon.mpc.cfg.brake_rate, want.brake_force_max,
                  want.brake_rate);
    assert_true(x->mon.mpc.cfg.brake_force_max == want.brake_force_max);
    assert_true(x->mon.mpc.cfg.brake_rate == want.brake_rate);
    zmpd_monitor_free(&x->mon);
    zmpd_tables_free(&van);
}

/* A request that is not a number leaves the limiter as the last real one
 * left it: the next request is still held to the rate from there. */
static void test_limiter_nan_keeps_the_rate(void **state)
{
    (void)state;
    const zmpd_authority a = { 0.1, 1.0, 2.0 }; /* 0.1 rad, 1 rad/s, 2 s */
    zmpd_limiter l;
    int first = -1;
    zmpd_limiter_start(&l, 0.0, 0.0);
    assert_true(fabs(zmpd_limiter_apply(&l, &a, 0.005, 0.01, 0.01, 1, 0.0, &first) - 0.005) <
                1e-12);
    assert_true(isnan(zmpd_limiter_apply(&l, &a, NAN, 0.02, 0.01, 1, 0.0, &first)));
    assert_int_equal(first, 0);
    /* 0.03 s after the last real request at 0.005: at most 0.005 + 0.03 */
    assert_true(fabs(zmpd_limiter_apply(&l, &a, 0.1, 0.04, 0.01, 1, 0.0, &first) - 0.035) < 1e-12);
    assert_int_equal(first, 1);
    assert_true(isinf(zmpd_limiter_apply(&l, &a, INFINITY, 0.05, 0.01, 1, 0.0, &first)));
    assert_true(fabs(zmpd_limiter_apply(&l, &a, -0.1, 0.05, 0.01, 1, 0.0, &first) - 0.025) < 1e-12);
}

/* Correction #2's return of Eq. (28b), triggered while it still counters,
 * continues the Active correction: [limits] max_duration bounds the whole of
 * it, as the steering ECU counts it.  zmpd restarted its limiter there: on
 * the paper's case in closed loop with max_duration 1 s one correction ran
 * 1.86 s. */
static void test_counter_return_within_the_duration(void **state)
{
    fixture *x = *state;
    use_strategy(x, ZMP_STRATEGY_COUNTER);
    x->sim.duration = 4.0;
    x->cfg.sample_clock = 1;
    x->cfg.steer_limits.duration = 1.0;
    zloop_result r;
    loop_log.n = 0;
    assert_int_equal(zloop_run(&x->mon, &x->cfg, &x->tables, &x->sim, &loop_log, &r), 0);
    int64_t on = -1, longest = 0;
    for (int i = 0; i < loop_log.n; i++) {
        if (loop_log.f[i].id != ID_CORR)
            continue;
        if (!corr_of(&loop_log.f[i]).active)
            on = -1;
        else if (on < 0)
            on = loop_log.f[i].t_ns;
        else if (loop_log.f[i].t_ns - on > longest)
            longest = loop_log.f[i].t_ns - on;
    }
    print_message("counter, max_duration 1 s: %llu triggers, longest correction %.2f s\n",
                  (unsigned long long)x->mon.total.triggers, (double)longest * 1e-9);
    assert_true(x->mon.total.triggers >= 2);
    assert_true(longest >= 900 * MS && longest <= 1010 * MS);
    zmpd_monitor_free(&x->mon);
}

#define T(f) cmocka_unit_test_setup_teardown(f, setup, teardown)

int main(void)
{
    const struct CMUnitTest tests[] = {
        T(test_trigger_matches_simulation),
        T(test_status_per_imu),
        T(test_deterministic),
        T(test_garbage_changes_nothing),
        T(test_bad_imu_dropped),
        T(test_counter_jump),
        T(test_out_of_range),
        T(test_stale_degraded_recovery),
        T(test_degraded_before_inputs),
        T(test_speed_outside_tables),
        T(test_error_frames_and_diag),
        T(test_tx_overrun_counted),
        T(test_time_jumps),
        T(test_strategy_none),
        T(test_sample_clock_ignores_jitter),
        T(test_strategy_mpc),
        T(test_mpc_authority_limits),
        T(test_authority_limits),
        T(test_lost_frame_keeps_the_trigger),
        T(test_strategy_brake),
        T(test_brake_preview_holds_the_moment),
        T(test_brake_closed_loop_matches_simulation),
        T(test_brake_authority_limits),
        T(test_brake_released_on_lost_input),
        T(test_brake_reapplied_continues_the_request),
        T(test_strategy_brake_steer),
        T(test_brake_steer_authority_limits),
        T(test_brake_steer_released_on_lost_input),
        T(test_mpc_model_follows_a_reload),
        T(test_brake_cap_follows_a_reload),
        cmocka_unit_test(test_limiter_nan_keeps_the_rate),
        T(test_counter_return_within_the_duration),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
