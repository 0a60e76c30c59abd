/*
 * plant_loop.c - zmpd's monitor in closed loop with libzmp's model, in one
 * process (the vehicle side of zmptools/plant.py, without the bus).
 */
#include <errno.h>
#include <math.h>
#include <string.h>
#include "plant_loop.h"

#define TICK_MAX 16 /* zmpd's frames per IMU sample: a handful */

typedef struct tick_out {
    zmpd_frame f[TICK_MAX];
    int n;
    capture *log;
} tick_out;

static int take(void *ctx, const zmpd_frame *f)
{
    tick_out *b = ctx;
    if (b->n >= TICK_MAX)
        return -ENOBUFS;
    b->f[b->n++] = *f;
    return b->log ? capture_write(b->log, f) : 0;
}

/* What the IMU reads at speed U: the model's sensor rows (gravity and the
 * bank included), plus the yaw moment's part, which the accelerometer feels
 * at once through Vdot (a_Gy = Vdot + U r; the moment model's own sensor
 * rows would read its second input as a bank). */
typedef struct imu_rows {
    double U;
    double c[ZMP_NM][ZMP_NX_MAX], d[ZMP_NM][ZMP_NU];
    double ay_mz; /* m/s^2 per N m */
} imu_rows;

static int imu_at(const zmp_vehicle *v, double U, imu_rows *r)
{
    if (r->U == U)
        return 0;
    zmp_model m, mm;
    if (zmp_model_build(v, ZMP_MODEL_ROLL, U, &m) != ZMP_OK ||
        zmp_sensor_rows(&m, 0.0, 0.0, r->c, r->d) != ZMP_OK ||
        zmp_model_yaw_moment(v, &m, &mm) != ZMP_OK)
        return -1;
    r->ay_mz = mm.B[ZMP_X_V][ZMP_U_BANK];
    r->U = U;
    return 0;
}

static double sense(const imu_rows *r, int i, const double *x, const double u[ZMP_NU], int nx)
{
    double z = r->d[i][0] * u[0] + r->d[i][1] * u[1];
    for (int j = 0; j < nx; j++)
        z += r->c[i][j] * x[j];
    return z;
}

int zloop_run(zmpd_monitor *mon, const zmpd_config *cfg, const zmpd_tables *tables,
              const zsim_config *c, capture *log, zloop_result *out)
{
    const zmp_vehicle *v = &tables->vehicle;
    static tick_out buf;
    buf.log = log;
    const zmpd_sink sink = { take, &buf };
    if (zmpd_monitor_init(mon, cfg, tables, sink) != 0)
        return -1;
    zmp_scenario scn;
    zmp_scenario_default(&scn);
    scn.speed = c->speed;
    scn.bank = c->bank;
    scn.dt = c->dt;
    zmp_model m;
    double x[ZMP_NX_MAX] = { 0 }, xn[ZMP_NX_MAX], trim = 0.0;
    zmp_stepper st;
    /* zmp_simulate's start: at rest, or trimmed on the bank */
    if (zmp_model_build(v, ZMP_MODEL_ROLL, c->speed, &m) != ZMP_OK ||
        (scn.initial == ZMP_INITIAL_TRIM && zmp_model_trim(&m, c->bank, x, &trim) != ZMP_OK) ||
        zmp_stepper_init(&st, v, ZMP_MODEL_ROLL, c->dt, 0.0, c->speed) != ZMP_OK ||
        zmp_stepper_add_yaw_moment(&st) != ZMP_OK)
        return -1;
    zmp_profile drv;
    zmp_profile_default(&drv, ZMP_PROFILE_EVASIVE);
    drv.amplitude = c->amplitude;
    drv.frequency = c->frequency;
    drv.offset += trim;
    imu_rows imu = { .U = NAN };

    memset(out, 0, sizeof *out);
    out->t_trigger = -1.0;
    int corr_on = 0, brake_on = 0, side = 0;
    double corr_req = 0.0, force = 0.0, lost = 0.0;
    unsigned ctr[5] = { 0 };
    const long n = lround(c->duration / c->dt) + 1;
    for (long k = 0; k < n; k++) {
        const double t = (double)k * c->dt;
        const double U = fmax(c->speed - lost, ZMP_SPEED_MIN);
        if (zmp_stepper_set_speed(&st, U) != ZMP_OK || imu_at(v, U, &imu) != 0)
            return -1;
        const double driver = zmp_profile_eval(&drv, t);
        const double steer = corr_on ? corr_req : driver;
        const double f = brake_on ? force : 0.0;
        const double mz = side * f * 0.5 * v->t_r, ax = f / v->m;
        const double u[ZMP_NU] = { steer, c->bank };
        double yn;
        zmp_stepper_yzmp_mz(&st, x, u, mz, &yn, NULL);
        if (fabs(yn) > out->peak) {
            out->peak = fabs(yn);
            out->t_peak = t;
        }
        out->corrections += corr_on;
        out->dev_peak = fmax(out->dev_peak, fabs(steer - driver));
        out->brake_peak = fmax(out->brake_peak, f);
        if (f > 0.0)
            out->t_brake += c->dt;

        /* the vehicle's frames of this tick, the IMU last (sim_frames.c's
         * order and offsets) */
        const int64_t t_ns = c->t0_ns + (int64_t)llround(t * 1e9);
        zmpd_frame fr;
        buf.n = 0;
        zsim_steering(steer, ctr[0]++, &fr);
        fr.t_ns = t_ns;
        zmpd_monitor_frame(mon, &fr);
        if (k % 2 == 0) {
            zsim_speed(U, ctr[1]++, &fr);
            fr.t_ns = t_ns + 100000;
            zmpd_monitor_frame(mon, &fr);
        }
        if (k % 10 == 0) {
            zsim_road(c->bank, ctr[4]++, &fr);
            fr.t_ns = t_ns + 200000;
            zmpd_monitor_frame(mon, &fr);
        }
        zsim_imu(sense(&imu, ZMP_Z_YAW_RATE, x, u, m.nx), sense(&imu, ZMP_Z_ROLL_RATE, x, u, m.nx),
                 sense(&imu, ZMP_Z_LAT_ACCEL, x, u, m.nx) + imu.ay_mz * mz, ctr[2]++, &fr);
        fr.t_ns = t_ns + 300000;
        zmpd_monitor_frame(mon, &fr);

        /* zmpd's answers hold from the next tick on */
        for (int i = 0; i < buf.n; i++) {
            const zmpd_frame *o = &buf.f[i];
            if (o->id == ID_CORR) {
                const corr_view cv = corr_of(o);
                corr_on = cv.active;
                corr_req = cv.steer;
            } else if (o->id == ID_BRAKE) {
                const brake_view bv = brake_of(o);
                brake_on = bv.active && (bv.wheel == 1 || bv.wheel == 2);
                force = brake_on ? bv.force : 0.0;
                side = bv.wheel == 1 ? 1 : -1;
                out->brake_releases += !bv.active;
            } else if (o->id == ID_STATUS && out->t_trigger < 0.0 &&
                       status_of(o).state == ZMPD_STATE_INTERVENING) {
                out->t_trigger = t;
            }
        }
        zmp_stepper_step_mz(&st, x, u, mz, xn);
        memcpy(x, xn, sizeof x);
        lost += ax * c->dt;
    }
    out->speed_lost = lost;
    return 0;
}
