/*
 * monitor.h - zmpd's per-frame pipeline, independent of where frames come
 * from: supervision, observer, current and previewed yZMP, time to lift,
 * the shared guard, and the output frames.  Everything is preallocated:
 * after zmpd_tables_build() nothing allocates.
 */
#ifndef ZMPD_MONITOR_H
#define ZMPD_MONITOR_H

#include <stdint.h>
#include "auth.h"
#include "bus.h"
#include "config.h"
#include "frames.h"
#include "authority.h"
#include "log.h"
#include "plausibility.h"
#include "tables.h"
#include "trust.h"
#include "zmp.h"

/* Totals since start (SIGUSR1, --stats). */
typedef struct zmpd_counts {
    uint64_t frames, imu, foreign, bad_length, bad_crc, counter_jumps, out_of_range, stale,
        bus_errors, bus_off, link_losses, kernel_drops, tx_fail, status_out, correction_out,
        brake_out, diag_out, degraded_imu, triggers, mpc_fallbacks, intrusions, forged_errors,
        bad_time, faults, qualifying, limited, implausible,
        auth_fail, /* secured inputs dropped (counted as BadCrc) */
        bad_out;   /* outputs with a NaN, sent as DEGRADED / hand-back */
} zmpd_counts;

enum {
    ZMPD_RL_FRAME,
    ZMPD_RL_BUS,
    ZMPD_RL_TX,
    ZMPD_RL_STATE,
    ZMPD_RL_IDS,
    ZMPD_RL_TIME,
    ZMPD_RL_COUNT
};

typedef struct zmpd_monitor {
    const zmpd_config *cfg;
    const zmpd_tables *tables;
    const zmpd_binding *bind; /* cfg->bind, or the built-in zmp.dbc one */
    unsigned required_msgs;   /* messages carrying a required quantity */
    zmpd_sink sink;
    zmpd_trust trust;       /* staleness, qualification, faults */
    zmpd_plaus plaus;       /* inputs against each other and the model */
    int implausible_run;    /* consecutive implausible samples */
    int64_t plaus_until_ns; /* PLAUSIBILITY fault until then; 0: none */
    int plaus_rewarm;       /* after that fault: no correction until
                               the check has run (zmpd_plaus_warm) */
    /* Authority limits of the running correction (config [limits]). */
    zmpd_limiter steer_lim; /* the running correction's SteerRequest */
    zmpd_limiter brake_lim; /* the running brake request's BrakeForce */
    int brake_active;       /* last ZMP_BRAKE_REQUEST said Active ... */
    int brake_side;         /* ... on this wheel (+1 left front, -1 right) */
    double brake_mz;        /* N m: its yaw moment, the request in effect
                               at the next sample (0 after a release) */
    double brake_force;     /* N, signed as the MPC's f (+ the left front
                               wheel): the force of that request */
    double mz_now;          /* N m: the moment in effect at the last sample */
    /* The brake moment's own response, stepped beside the observer (whose
     * model has no moment) and superposed: x_est = obs.x + xm. */
    double xm[ZMP_NR_MAX];
    double x_est[ZMP_NR_MAX]; /* the reduced state the last sample decided on */
    int limit_block;          /* ended by the duration limit: no new
                                 one until |preview| < warn */
    zmpd_auth *auth;          /* NULL: classical frames (secoc off) */
    zmp_observer obs;
    zmp_guard guard;
    zmp_mpc mpc; /* strategy mpc: holds a generated solver */

    double q[ZMPD_Q_COUNT]; /* latest accepted inputs */
    int corr_active;        /* last ZMP_CORRECTION said Active */
    int corr_fallback;      /* this correction is the MPC's fallback */
    double driver_held;     /* the driver's steering before an MPC take-over */
    zmpd_state state;
    zmpd_status_msg last; /* last status sent */

    int have_time;
    int64_t now_ns;             /* pipeline time: never goes back */
    int64_t t0_ns;              /* time origin of the guard's clock */
    int64_t intrusion_until_ns; /* INTRUSION fault until then; 0: none */
    int64_t intrusion_hold_ns;
    unsigned faults_seen; /* fault bits last logged */
    uint64_t imu_samples; /* samples handled: the sample clock */
    int64_t period_ns, next_tick_ns, next_diag_ns;
    unsigned ctr_status, ctr_corr, ctr_brake, ctr_diag, ctr_diag2;
    unsigned imu_counter; /* the sample's counter (echoed) */

    zmpd_counts total;
    zmpd_diag_msg interval;   /* since the last ZMP_DIAG */
    zmpd_diag2_msg interval2; /* since the last ZMP_DIAG2 (counts) */
    zmpd_ratelimit rl[ZMPD_RL_COUNT];
} zmpd_monitor;

int zmpd_monitor_init(zmpd_monitor *m, const zmpd_config *c, const zmpd_tables *tables,
                      zmpd_sink sink);
/* Gives back what init took (the MPC's solver); safe to call twice. */
void zmpd_monitor_free(zmpd_monitor *m);
/* Swap in a rebuilt model (SIGHUP), between corrections: the guard starts
 * over, the estimate carries over (same states). */
void zmpd_monitor_set_tables(zmpd_monitor *m, const zmpd_tables *tables);
/* One received frame (any id, error frames too), at f->t_ns.  A time
 * outside [0, ZMPD_T_MAX_NS], or more than a second before the previous
 * one, drops the frame (counted); less counts as the previous one. */
void zmpd_monitor_frame(zmpd_monitor *m, const zmpd_frame *f);
/* Run the timed events due up to now (see zmpd_monitor_next_event).
 * Called before every frame and by the live loop's timer. */
void zmpd_monitor_advance(zmpd_monitor *m, int64_t now_ns);
/* Time of the next timed event (staleness deadline, DEGRADED status while
 * the IMU is missing, ZMP_DIAG); INT64_MAX before the first advance. */
int64_t zmpd_monitor_next_event(const zmpd_monitor *m);
/* Faults in force now (ZMPD_FAULT_*): any of them means DEGRADED. */
unsigned zmpd_monitor_faults(const zmpd_monitor *m);
/* Events outside the frames themselves. */
void zmpd_monitor_kernel_drops(zmpd_monitor *m, int64_t now_ns, uint32_t n);
void zmpd_monitor_link_lost(zmpd_monitor *m, int err);
void zmpd_monitor_log_stats(const zmpd_monitor *m);

#endif /* ZMPD_MONITOR_H */
