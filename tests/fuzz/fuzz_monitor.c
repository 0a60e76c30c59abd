/*
 * fuzz_monitor.c - libFuzzer target: arbitrary frames with arbitrary
 * timestamps through zmpd's whole pipeline (supervision, observer, tables,
 * guard, encoders), with the strategy return, brake or brake+steer in turn
 * (by the input's length).  Whatever arrives, every output frame is a
 * well-formed zmpd frame with a good CRC, each actuator's only from a
 * strategy that drives it, and no correction or brake request is ever held
 * while the state is DEGRADED.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "monitor.h"
#include "zmpd_fixture.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static zmpd_config cfg;
static zmpd_tables tables;
static zmpd_monitor mon;
static int ready;
static int last_corr_active, last_brake_active;

static int check_out(void *ctx, const zmpd_frame *f)
{
    (void)ctx;
    if (f->len != 8 || f->flags || !zmpd_e2e_crc_ok(f->id, f->data))
        abort();
    if (f->id != 0x180 && f->id != 0x0c0 && f->id != 0x0c1 && f->id != 0x6f0 && f->id != 0x6f1)
        abort();
    /* each actuator's request only from a strategy that drives it */
    const zmp_strategy s = cfg.guard.strategy;
    if ((f->id == 0x0c0 && s == ZMP_STRATEGY_BRAKE) ||
        (f->id == 0x0c1 && s != ZMP_STRATEGY_BRAKE && s != ZMP_STRATEGY_BRAKE_STEER))
        abort();
    /* Output times are pipeline times: in range whatever came in. */
    if (f->t_ns < 0 || f->t_ns > ZMPD_T_MAX_NS)
        abort();
    if (f->id == 0x0c0)
        last_corr_active = f->data[4] & 1;
    if (f->id == 0x0c1)
        last_brake_active = (f->data[1] >> 4) & 1;
    /* A DEGRADED status never follows an active request unreleased. */
    if (f->id == 0x180 && ((f->data[6] >> 4) & 3) == ZMPD_STATE_DEGRADED &&
        (last_corr_active || last_brake_active))
        abort();
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!ready) {
        zmpd_log_set_level(ZMPD_LOG_ERR);
        zmpd_config_default(&cfg);
        /* brake+steer's tables (the moment's and the MPC's too) serve all */
        cfg.guard.strategy = ZMP_STRATEGY_BRAKE_STEER;
        /* Wild states keep the QP from converging: a few iterations reach
         * the same fallback path, and the fuzzer looks at the pipeline's
         * invariants, not at the plans (40x the inputs per second). */
        cfg.mpc.max_iter = 50;
        if (zfix_tables(&cfg, ZMP_SRCDIR "/vehicles/gmc2500-1989.ini", &tables, "fuzz_monitor"))
            abort();
        ready = 1;
    }
    zmpd_sink sink = { check_out, NULL };
    last_corr_active = last_brake_active = 0;
    static const zmp_strategy each[] = { ZMP_STRATEGY_RETURN, ZMP_STRATEGY_BRAKE,
                                         ZMP_STRATEGY_BRAKE_STEER };
    cfg.guard.strategy = each[(size / 16) % 3];
    if (zmpd_monitor_init(&mon, &cfg, &tables, sink) != 0)
        abort();
    /* 16-byte records: time step in us (3, signed), id selector, len,
     * flags, counter/crc mode, spare, data (8).  The mode byte can make a
     * frame valid (right counter, right CRC) so that the fuzzer reaches the
     * observer and the guard, not only the rejections. */
    int64_t t = 1700000000LL * 1000000000LL;
    unsigned ctr[5] = { 0 };
    for (size_t off = 0; off + 16 <= size; off += 16) {
        const uint8_t *r = data + off;
        int32_t dt = (int32_t)((uint32_t)r[0] | ((uint32_t)r[1] << 8) | ((uint32_t)r[2] << 16));
        if (dt & 0x800000)
            dt -= 0x1000000;
        t += (int64_t)dt * 1000;
        zmpd_frame f;
        memset(&f, 0, sizeof f);
        f.t_ns = t;
        /* Now and then a time far outside: the overflow bait of the issue. */
        if ((r[7] & 0xf0) == 0xf0)
            f.t_ns = (r[7] & 1) ? INT64_MAX - (int64_t)r[0] : INT64_MIN + (int64_t)r[0];
        f.id = (r[3] & 0x80) ? (uint32_t)(0x100 + (r[3] & 0x7f) % 5) : (uint32_t)(r[3] * 8u);
        f.len = r[4] & 0x0f;
        f.flags = (uint8_t)(r[5] & (0x07 | ZMPD_FRAME_LOCAL));
        memcpy(f.data, r + 8, 8);
        if ((r[6] & 0x01) && f.id >= 0x100 && f.id <= 0x104) {
            unsigned k = f.id - 0x100;
            f.len = 8;
            f.flags = 0;
            if (r[6] & 0x02) {
                /* Clear the unused bits too, as a real sender would. */
                if (f.id != 0x100)
                    memset(f.data + 4, 0, 4);
                f.data[1] &= 0x0f;
            }
            zmpd_e2e_protect(f.id, f.data, ctr[k]++);
        }
        zmpd_monitor_frame(&mon, &f);
        /* A fault always hands steering and the brakes back, at once. */
        if (zmpd_monitor_faults(&mon) && (last_corr_active || last_brake_active))
            abort();
    }
    zmpd_monitor_free(&mon); /* brake+steer's MPC gives its solver back */
    return 0;
}
