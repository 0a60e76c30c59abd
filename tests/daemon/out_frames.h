/*
 * out_frames.h - the tests' view of zmpd's output: frames captured by a
 * sink, decoded with the code cantools generates for the VEHICLE node.
 */
#ifndef ZMPD_OUT_FRAMES_H
#define ZMPD_OUT_FRAMES_H

#include <string.h>
#include "frames.h"
#include "zmp_dbc_vehicle.h"

#define CAPTURE_MAX 8192

typedef struct capture {
    zmpd_frame f[CAPTURE_MAX];
    int n;
    int fail_with; /* non-zero: writes fail with this (-errno) */
} capture;

static inline int capture_write(void *ctx, const zmpd_frame *f)
{
    capture *c = ctx;
    if (c->fail_with)
        return c->fail_with;
    if (c->n < CAPTURE_MAX)
        c->f[c->n++] = *f;
    return 0;
}

typedef struct status_view {
    double t, now, preview, horizon, ttl; /* ttl < 0: none */
    int state;
    unsigned echo, counter;
    int crc_ok;
} status_view;

static inline status_view status_of(const zmpd_frame *f)
{
    struct zmp_dbc_vehicle_zmp_status_t m;
    zmp_dbc_vehicle_zmp_status_unpack(&m, f->data, 8);
    status_view s;
    s.t = (double)f->t_ns * 1e-9;
    s.now = zmp_dbc_vehicle_zmp_status_yzmp_now_decode(m.yzmp_now);
    s.preview = zmp_dbc_vehicle_zmp_status_yzmp_preview_decode(m.yzmp_preview);
    s.horizon = zmp_dbc_vehicle_zmp_status_preview_horizon_decode(m.preview_horizon);
    s.ttl = m.time_to_lift == ZMP_DBC_VEHICLE_ZMP_STATUS_TIME_TO_LIFT_NONE_CHOICE
                ? -1.0
                : zmp_dbc_vehicle_zmp_status_time_to_lift_decode(m.time_to_lift);
    s.state = m.state;
    s.echo = m.imu_counter_echo;
    s.counter = m.counter;
    s.crc_ok = zmpd_e2e_crc_ok(f->id, f->data);
    return s;
}

typedef struct corr_view {
    double steer;
    int active, strategy, fallback;
} corr_view;

static inline corr_view corr_of(const zmpd_frame *f)
{
    struct zmp_dbc_vehicle_zmp_correction_t m;
    zmp_dbc_vehicle_zmp_correction_unpack(&m, f->data, 8);
    corr_view c = { zmp_dbc_vehicle_zmp_correction_steer_request_decode(m.steer_request), m.active,
                    m.strategy, m.fallback };
    return c;
}

typedef struct brake_view {
    double force, mz, ax;
    int active, strategy, wheel;
} brake_view;

static inline brake_view brake_of(const zmpd_frame *f)
{
    struct zmp_dbc_vehicle_zmp_brake_request_t m;
    zmp_dbc_vehicle_zmp_brake_request_unpack(&m, f->data, 8);
    brake_view b = { zmp_dbc_vehicle_zmp_brake_request_brake_force_decode(m.brake_force),
                     zmp_dbc_vehicle_zmp_brake_request_yaw_moment_request_decode(
                         m.yaw_moment_request),
                     zmp_dbc_vehicle_zmp_brake_request_decel_request_decode(m.decel_request),
                     m.active,
                     m.strategy,
                     m.wheel };
    return b;
}

typedef struct diag_view {
    unsigned bad_length, bad_crc, counter_jumps, stale, out_of_range, bus_errors, overruns;
} diag_view;

static inline diag_view diag_of(const zmpd_frame *f)
{
    struct zmp_dbc_vehicle_zmp_diag_t m;
    zmp_dbc_vehicle_zmp_diag_unpack(&m, f->data, 8);
    diag_view d = { m.bad_length,   m.bad_crc,    m.counter_jumps, m.stale_inputs,
                    m.out_of_range, m.bus_errors, m.overruns };
    return d;
}

typedef struct diag2_view {
    unsigned limited, intrusions, forged_errors, fault_sequence, fault_rate, fault_plausibility,
        fault_intrusion, unqualified, implausible, bad_time, braked;
} diag2_view;

static inline diag2_view diag2_of(const zmpd_frame *f)
{
    struct zmp_dbc_vehicle_zmp_diag2_t m;
    zmp_dbc_vehicle_zmp_diag2_unpack(&m, f->data, 8);
    diag2_view d = { m.limited,     m.intrusions,         m.forged_errors,   m.fault_sequence,
                     m.fault_rate,  m.fault_plausibility, m.fault_intrusion, m.unqualified,
                     m.implausible, m.bad_time,           m.braked };
    return d;
}

#define ID_STATUS 0x180u
#define ID_CORR 0x0c0u
#define ID_BRAKE 0x0c1u
#define ID_DIAG 0x6f0u
#define ID_DIAG2 0x6f1u

#endif /* ZMPD_OUT_FRAMES_H */
