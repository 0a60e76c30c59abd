/*
 * test_observer.c - the steady-state Kalman observer (lib/observer.c).
 *
 * Reference gains from tests/data/gen_observer_ref.py (scipy's
 * solve_discrete_are), the discrete model also against the shared
 * tests/data/reference.h; then behaviour on simulated data: convergence,
 * steady-state error along the paper's manoeuvre, consistency with the
 * filter's own covariance, and rejection of bad input.
 */
#include <check.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "zmp.h"
#include "alloc_count.h"
#include "observer_ref.h"
#include "rng.h"
#include "reference.h"

#ifndef ZMP_SRCDIR
#define ZMP_SRCDIR "."
#endif
#define VEHICLE_FILE ZMP_SRCDIR "/vehicles/gmc2500-1989.ini"

#define DEG (3.14159265358979323846 / 180.0)
#define PI 3.14159265358979323846

/* The paper's manoeuvre: U = 26.8 m/s, 8 deg bank, Eq. 26 steering. */
#define MAN_U 26.8
#define MAN_BANK (8.0 * DEG)
#define MAN_A (-8.5 * DEG)
#define MAN_F 0.55
#define SIM_DT 0.001 /* truth integration step, s */
#define IMU_EVERY 10 /* IMU period = 10 truth steps = 0.01 s */

static zmp_vehicle veh;

static void load_vehicle(void)
{
    zmp_error err;
    int rc = zmp_vehicle_load(VEHICLE_FILE, &veh, &err);
    ck_assert_msg(rc == ZMP_OK, "%s: %s", VEHICLE_FILE, err.message);
}

/* ---- helpers -------------------------------------------------------------- */
static double relerr(const double *got, const double *ref, int n)
{
    double e = 0.0, s = 0.0;
    for (int i = 0; i < n; i++) {
        if (fabs(got[i] - ref[i]) > e)
            e = fabs(got[i] - ref[i]);
        if (fabs(ref[i]) > s)
            s = fabs(ref[i]);
    }
    return s > 0.0 ? e / s : e;
}

static void config_at(zmp_observer_config *c, double U)
{
    zmp_observer_config_default(c);
    c->speeds.start = U;
    c->speeds.step = 0.5;
    c->speeds.n = 2;
}

/* Eq. (26) */
static double steer_eq26(double t)
{
    if (t <= 0.0)
        return 0.0;
    if (t <= 1.0 / (2.0 * MAN_F))
        return MAN_A / 2.0 * sin(2.0 * PI * MAN_F * t - PI / 2.0) + MAN_A / 2.0;
    return MAN_A;
}

/* The sensor sets of docs/observer.md: (a) an ESC cluster's yaw rate and
 * lateral accelerometer, (b) with a roll-rate gyro, (c) with roll angle. */
#define SET_A (ZMP_SENSE_YAW_RATE | ZMP_SENSE_LAT_ACCEL)
#define SET_B (SET_A | ZMP_SENSE_ROLL_RATE)
#define SET_C ZMP_SENSE_ALL
static const unsigned sets3[3] = { SET_A, SET_B, SET_C };

/* IMU measurement of the full state x at input u, written out here rather
 * than taken from zmp_sensor_rows: the accelerometer on the roll axis reads
 * the specific force a_Gy - g (phi + phi_t), a_Gy from Eq. (13). */
static void measure(const zmp_model *m, const double *x, const double u[ZMP_NU], double z[ZMP_NM])
{
    double vdot = m->B[ZMP_X_V][0] * u[0] + m->B[ZMP_X_V][1] * u[1];
    for (int j = 0; j < m->nx; j++)
        vdot += m->A[ZMP_X_V][j] * x[j];
    z[ZMP_Z_YAW_RATE] = x[ZMP_X_R];
    z[ZMP_Z_ROLL_RATE] = x[ZMP_X_PHIDOT];
    z[ZMP_Z_LAT_ACCEL] = vdot + m->speed * x[ZMP_X_R] - veh.g * (x[ZMP_X_PHI] + u[ZMP_U_BANK]);
    z[ZMP_Z_ROLL] = x[ZMP_X_PHI];
}

/* Normalised current yZMP, Eq. (14), from the model's output weights. */
static double yzmp_norm(const zmp_model *m, const double *x, const double u[ZMP_NU])
{
    double y = m->d_pos[0] * u[0] + m->d_pos[1] * u[1];
    for (int i = 0; i < m->nx; i++) {
        double xd = m->B[i][0] * u[0] + m->B[i][1] * u[1];
        for (int j = 0; j < m->nx; j++)
            xd += m->A[i][j] * x[j];
        y += m->c_acc[i] * xd + m->c_pos[i] * x[i];
    }
    return y / m->half_track;
}

static const int ridx[ZMP_NR] = { ZMP_X_V, ZMP_X_R, ZMP_X_PHIDOT, ZMP_X_PHI };

/* A full-size state from the reduced estimate (y, psi do not matter). */
static void full_from_reduced(const double *xr, double *x)
{
    memset(x, 0, sizeof(double) * ZMP_NX_MAX);
    for (int i = 0; i < ZMP_NR; i++)
        x[ridx[i]] = xr[i];
}

typedef struct run_stats {
    double rms[ZMP_NR]; /* RMS estimation error per state */
    double rms_yzmp;    /* RMS error of normalised yZMP */
    double peak_yzmp;   /* peak |true normalised yZMP| */
    int samples;
} run_stats;

/* The paper's manoeuvre at 1 ms, the observer at every tenth step with
 * seeded measurement noise (sigma scaled by noise, 0 = noise-free); errors
 * from t_from on.  The truth runs the vehicle `truth`; the estimated yZMP
 * uses the nominal one, as the daemon does. */
static void run_maneuver(const zmp_observer_gains *g, const zmp_vehicle *truth, unsigned set,
                         double noise, uint64_t seed, double t_from, double t_end, run_stats *st)
{
    zmp_model m, mn;
    double Ad[ZMP_NX_MAX][ZMP_NX_MAX], Bd[ZMP_NX_MAX][ZMP_NU];
    double x[ZMP_NX_MAX] = { 0 }, xn[ZMP_NX_MAX], xe[ZMP_NX_MAX];
    const double sig[ZMP_NM] = { g->cfg.r_yaw_rate, g->cfg.r_roll_rate, g->cfg.r_lat_accel,
                                 g->cfg.r_roll };
    double se[ZMP_NR] = { 0 }, sy = 0.0;
    zmp_observer o;
    rng r = { seed, 0, 0.0 };
    const int steps = (int)lround(t_end / SIM_DT);

    ck_assert_int_eq(zmp_model_build(truth, ZMP_MODEL_ROLL, MAN_U, &m), ZMP_OK);
    ck_assert_int_eq(zmp_model_build(&veh, ZMP_MODEL_ROLL, MAN_U, &mn), ZMP_OK);
    ck_assert_int_eq(zmp_discretize(&m, SIM_DT, Ad, Bd), ZMP_OK);
    zmp_observer_reset(&o);
    memset(st, 0, sizeof(*st));
    for (int k = 0; k <= steps; k++) {
        const double t = k * SIM_DT;
        const double u[ZMP_NU] = { steer_eq26(t), MAN_BANK };
        if (k % IMU_EVERY == 0) {
            double z[ZMP_NM];
            measure(&m, x, u, z);
            for (int i = 0; i < ZMP_NM; i++)
                z[i] += noise * sig[i] * rng_gauss(&r);
            ck_assert_int_eq(zmp_observer_step(g, &o, MAN_U, u, z, set), ZMP_OK);
            if (t >= t_from - 1e-9) {
                for (int i = 0; i < ZMP_NR; i++) {
                    const double e = o.x[i] - x[ridx[i]];
                    se[i] += e * e;
                }
                full_from_reduced(o.x, xe);
                const double yt = yzmp_norm(&m, x, u);
                const double ey = yzmp_norm(&mn, xe, u) - yt;
                sy += ey * ey;
                if (fabs(yt) > st->peak_yzmp)
                    st->peak_yzmp = fabs(yt);
                st->samples++;
            }
        }
        for (int i = 0; i < m.nx; i++) {
            double a = Bd[i][0] * u[0] + Bd[i][1] * u[1];
            for (int j = 0; j < m.nx; j++)
                a += Ad[i][j] * x[j];
            xn[i] = a;
        }
        memcpy(x, xn, sizeof(x));
    }
    for (int i = 0; i < ZMP_NR; i++)
        st->rms[i] = sqrt(se[i] / st->samples);
    st->rms_yzmp = sqrt(sy / st->samples);
}

/* ---- (1) reference: scipy's DARE and the shared discrete model ---------- */
START_TEST(test_reference_gain)
{
    const int k = _i; /* speed index */
    zmp_observer_config c;
    zmp_observer_gains g;

    load_vehicle();
    config_at(&c, zmp_oref_speeds[k]);
    c.dt = zmp_oref_dt;
    c.q_steer = zmp_oref_q_steer;
    c.q_lateral = zmp_oref_q_lateral;
    c.q_roll = zmp_oref_q_roll;
    c.r_yaw_rate = zmp_oref_sigma[0];
    c.r_roll_rate = zmp_oref_sigma[1];
    c.r_lat_accel = zmp_oref_sigma[2];
    c.r_roll = zmp_oref_sigma[3];
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_OK);
    ck_assert_int_eq(g.nr, ZMP_NR);
    ck_assert_int_eq(g.n, 2);

    const zmp_observer_node *nd = &g.node[0];
    double ad[16], bd[8], qd[16], cm[16], dm[8];
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < 4; j++) {
            ad[i * 4 + j] = nd->ad[i][j];
            qd[i * 4 + j] = nd->qd[i][j];
            cm[i * 4 + j] = nd->c[i][j];
        }
        for (int j = 0; j < 2; j++) {
            bd[i * 2 + j] = nd->bd[i][j];
            dm[i * 2 + j] = nd->d[i][j];
        }
    }
    ck_assert_double_le(relerr(ad, &zmp_oref_Ad[k][0][0], 16), ZMP_OREF_TOL_MODEL);
    ck_assert_double_le(relerr(bd, &zmp_oref_Bd[k][0][0], 8), ZMP_OREF_TOL_MODEL);
    ck_assert_double_le(relerr(qd, &zmp_oref_Qd[k][0][0], 16), ZMP_OREF_TOL_MODEL);
    ck_assert_double_le(relerr(cm, &zmp_oref_C[k][0][0], 16), ZMP_OREF_TOL_MODEL);
    ck_assert_double_le(relerr(dm, &zmp_oref_D[k][0][0], 8), ZMP_OREF_TOL_MODEL);

    /* The other helper's independent model (its first three rows of C),
     * which reads a gravity-free a_Gy: put gravity back to compare. */
    ck_assert_double_eq_tol(zmp_ref_kf_speeds[k], zmp_oref_speeds[k], 1e-12);
    ck_assert_double_le(relerr(ad, &zmp_ref_kf_Ad[k][0][0], 16), ZMP_REF_TOL_MODEL);
    ck_assert_double_le(relerr(bd, &zmp_ref_kf_Bd[k][0][0], 8), ZMP_REF_TOL_MODEL);
    cm[ZMP_Z_LAT_ACCEL * 4 + 3] += veh.g;
    dm[ZMP_Z_LAT_ACCEL * 2 + 1] += veh.g;
    ck_assert_double_le(relerr(cm, &zmp_ref_kf_C[k][0][0], 12), ZMP_REF_TOL_MODEL);
    ck_assert_double_le(relerr(dm, &zmp_ref_kf_D[k][0][0], 6), ZMP_REF_TOL_MODEL);

    /* Every sensor set: the observability figure always, the gains of the
     * sets the build kept.  A set is kept iff it observes at both nodes. */
    for (int k2 = 0; k2 < ZMP_OREF_NSETS; k2++) {
        const unsigned s = zmp_oref_sets[k2];
        const int kept = g.node[0].retained[s] <= ZMP_OBSERVER_MAX_RETAINED &&
                         g.node[1].retained[s] <= ZMP_OBSERVER_MAX_RETAINED;
        double p[16], l[16];
        ck_assert_double_eq_tol(nd->retained[s], zmp_oref_retained[k][k2],
                                1e-6 * zmp_oref_retained[k][k2]);
        ck_assert_int_eq(zmp_observer_usable(&g, s), kept);
        if (!kept)
            continue;
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) {
                p[i * 4 + j] = nd->p[s][i][j];
                l[i * 4 + j] = nd->l[s][i][j];
            }
        ck_assert_msg(relerr(p, &zmp_oref_P[k][k2][0][0], 16) <= ZMP_OREF_TOL_GAIN, "set %u P: %g",
                      s, relerr(p, &zmp_oref_P[k][k2][0][0], 16));
        ck_assert_msg(relerr(l, &zmp_oref_L[k][k2][0][0], 16) <= ZMP_OREF_TOL_GAIN, "set %u L: %g",
                      s, relerr(l, &zmp_oref_L[k][k2][0][0], 16));
        ck_assert_int_gt(nd->iterations[s], 1);
        ck_assert_int_lt(nd->iterations[s], ZMP_OBSERVER_MAX_ITER);
    }
    /* The sets of docs/observer.md are all kept, a single sensor never. */
    ck_assert(zmp_observer_usable(&g, SET_A));
    ck_assert(zmp_observer_usable(&g, SET_B));
    ck_assert(zmp_observer_usable(&g, SET_C));
    for (int i = 0; i < ZMP_NM; i++)
        ck_assert(!zmp_observer_usable(&g, 1u << i));
    zmp_observer_free(&g);
}
END_TEST

START_TEST(test_defaults)
{
    zmp_observer_config c;
    zmp_observer_gains g;

    zmp_observer_config_default(&c);
    ck_assert_double_eq(c.dt, 0.01);
    ck_assert_double_eq(c.speeds.start, 5.0);
    ck_assert_double_eq(c.speeds.step, 0.5);
    ck_assert_int_eq(c.speeds.n, 81);
    /* The reference header is generated for the defaults. */
    ck_assert_double_eq(c.q_steer, zmp_oref_q_steer);
    ck_assert_double_eq(c.q_lateral, zmp_oref_q_lateral);
    ck_assert_double_eq(c.q_roll, zmp_oref_q_roll);
    ck_assert_double_eq(c.r_yaw_rate, zmp_oref_sigma[0]);
    ck_assert_double_eq(c.r_roll_rate, zmp_oref_sigma[1]);
    ck_assert_double_eq(c.r_lat_accel, zmp_oref_sigma[2]);
    ck_assert_double_eq(c.r_roll, zmp_oref_sigma[3]);

    load_vehicle();
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_OK);
    ck_assert_int_eq(g.n, 81);
    ck_assert_ptr_nonnull(g.node);
    ck_assert_uint_eq(g.bytes, 81 * sizeof(zmp_observer_node));
    ck_assert_double_eq_tol(g.node[80].speed, 45.0, 1e-12);

    /* Every node's error dynamics (I - L C) A_d are stable: 600 steps
     * (6 s; 10 s for set a) shrink any initial error by three orders of
     * magnitude. */
    for (int i = 0; i < g.n; i++) {
        for (int si = 0; si < 3; si++) {
            const unsigned s = sets3[si];
            /* Set (a) has the slowest mode, -1.0/s at 5 m/s. */
            const int steps = s == SET_A ? 1000 : 600;
            const zmp_observer_node *nd = &g.node[i];
            double e[4][4], f[4][4];
            for (int a = 0; a < 4; a++)
                for (int b = 0; b < 4; b++)
                    e[a][b] = a == b;
            for (int it = 0; it < steps; it++) {
                double t[4][4];
                for (int a = 0; a < 4; a++)
                    for (int b = 0; b < 4; b++) {
                        double acc = 0.0;
                        for (int q = 0; q < 4; q++)
                            acc += nd->ad[a][q] * e[q][b];
                        t[a][b] = acc;
                    }
                for (int a = 0; a < 4; a++)
                    for (int b = 0; b < 4; b++) {
                        double acc = t[a][b];
                        for (int mm = 0; mm < ZMP_NM; mm++)
                            for (int q = 0; q < 4; q++)
                                acc -= nd->l[s][a][mm] * nd->c[mm][q] * t[q][b];
                        f[a][b] = acc;
                    }
                memcpy(e, f, sizeof(e));
            }
            double nrm = 0.0;
            for (int a = 0; a < 4; a++)
                for (int b = 0; b < 4; b++)
                    nrm = fmax(nrm, fabs(e[a][b]));
            ck_assert_msg(nrm < 1e-3, "node %d set %u: |((I-LC)Ad)^%d| = %g", i, s, steps, nrm);
            /* A sensor not in the set has a zero column of L. */
            for (int a = 0; a < 4; a++)
                for (int mm = 0; mm < ZMP_NM; mm++)
                    if (!(s & (1u << mm)))
                        ck_assert_double_eq(nd->l[s][a][mm], 0.0);
        }
    }
    zmp_observer_free(&g);
    ck_assert_ptr_null(g.node);
    ck_assert_uint_eq(g.bytes, 0);
    zmp_observer_free(&g); /* twice is harmless */
}
END_TEST

/* ---- (2) convergence from a wrong initial state, noise-free ------------ */
START_TEST(test_convergence)
{
    const unsigned set = sets3[_i];
    zmp_observer_config c;
    zmp_observer_gains g;
    zmp_model m;
    double Ad[ZMP_NX_MAX][ZMP_NX_MAX], Bd[ZMP_NX_MAX][ZMP_NU];
    double x[ZMP_NX_MAX] = { 0 }, xn[ZMP_NX_MAX], delta0;
    zmp_observer o;
    /* The error norm, scaled per state so that V (m/s) does not swamp the
     * angles: 1 m/s ~ 0.1 rad/s ~ 0.05 rad. */
    const double scale[ZMP_NR] = { 1.0, 10.0, 10.0, 20.0 };
    double e0 = 0.0, e_at[4] = { 0 };
    const double t_check[4] = { 0.5, 1.0, 1.5, 2.0 };

    load_vehicle();
    zmp_observer_config_default(&c);
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_OK);
    ck_assert_int_eq(zmp_model_build(&veh, ZMP_MODEL_ROLL, MAN_U, &m), ZMP_OK);
    ck_assert_int_eq(zmp_discretize(&m, SIM_DT, Ad, Bd), ZMP_OK);
    /* Truth: straight on the bank in trim, then the Eq. 26 steer on top. */
    ck_assert_int_eq(zmp_model_trim(&m, MAN_BANK, x, &delta0), ZMP_OK);

    /* Observer seeded far off: 1 m/s, 0.1 rad/s, 0.1 rad/s, 0.05 rad. */
    zmp_observer_reset(&o);
    o.x[0] = x[ZMP_X_V] + 1.0;
    o.x[1] = x[ZMP_X_R] + 0.1;
    o.x[2] = x[ZMP_X_PHIDOT] - 0.1;
    o.x[3] = x[ZMP_X_PHI] + 0.05;
    o.u_prev[0] = delta0;
    o.u_prev[1] = MAN_BANK;
    o.initialised = 1;
    for (int i = 0; i < ZMP_NR; i++)
        e0 = fmax(e0, scale[i] * fabs(o.x[i] - x[ridx[i]]));

    for (int k = 0; k <= 2000; k++) {
        const double t = k * SIM_DT;
        const double u[ZMP_NU] = { delta0 + steer_eq26(t), MAN_BANK };
        if (k % IMU_EVERY == 0 && k > 0) {
            double z[ZMP_NM];
            measure(&m, x, u, z);
            ck_assert_int_eq(zmp_observer_step(&g, &o, MAN_U, u, z, set), ZMP_OK);
            double e = 0.0;
            for (int i = 0; i < ZMP_NR; i++)
                e = fmax(e, scale[i] * fabs(o.x[i] - x[ridx[i]]));
            for (int j = 0; j < 4; j++)
                if (fabs(t - t_check[j]) < 1e-9)
                    e_at[j] = e;
        }
        for (int i = 0; i < m.nx; i++) {
            double a = Bd[i][0] * u[0] + Bd[i][1] * u[1];
            for (int j = 0; j < m.nx; j++)
                a += Ad[i][j] * x[j];
            xn[i] = a;
        }
        memcpy(x, xn, sizeof(x));
    }
    printf("convergence set %u: scaled error %.3g -> %.3g (0.5 s) "
           "%.3g (1 s) %.3g (1.5 s) %.3g (2 s)\n",
           set, e0, e_at[0], e_at[1], e_at[2], e_at[3]);
    /* The slowest error pole at 26.8 m/s (docs/observer.md): 100x within
     * 2 s and 10x within 1 s with a roll-rate gyro; without one the roll
     * error dies out at -2.3/s after a transient, 40x within 2 s. */
    ck_assert_double_lt(e_at[3], e0 / (set == SET_A ? 40.0 : 100.0));
    ck_assert_double_lt(e_at[1], e0 / (set == SET_A ? 2.0 : 10.0));
    zmp_observer_free(&g);
}
END_TEST

/* ---- (3) steady-state error along the paper's manoeuvre ----------------- */
/* Bounds: about 1.5x the worst of three seeds with the defaults
 * (docs/observer.md), for both measurement sets: V m/s, r rad/s,
 * phidot rad/s, phi rad, normalised yZMP. */
static const double bound_rms[3][ZMP_NR + 1] = {
    { 0.014, 0.0050, 0.009, 0.0009, 0.004 },
    { 0.010, 0.0050, 0.0055, 0.0006, 0.003 },
    { 0.010, 0.0050, 0.0055, 0.0006, 0.003 },
};

START_TEST(test_maneuver_rms)
{
    zmp_observer_config c;
    zmp_observer_gains g;
    run_stats st[3];

    load_vehicle();
    zmp_observer_config_default(&c);
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_OK);
    for (int seed = 1; seed <= 3; seed++) {
        for (int hr = 0; hr < 3; hr++) {
            run_maneuver(&g, &veh, sets3[hr], 1.0, (uint64_t)seed, 1.0, 6.0, &st[hr]);
            printf("maneuver seed %d set %u: RMS V %.4f m/s, r %.5f, "
                   "phidot %.5f rad/s, phi %.5f rad, yZMP %.5f (peak %.2f, "
                   "%d samples)\n",
                   seed, sets3[hr], st[hr].rms[0], st[hr].rms[1], st[hr].rms[2], st[hr].rms[3],
                   st[hr].rms_yzmp, st[hr].peak_yzmp, st[hr].samples);
            for (int i = 0; i < ZMP_NR; i++)
                ck_assert_double_lt(st[hr].rms[i], bound_rms[hr][i]);
            ck_assert_double_lt(st[hr].rms_yzmp, bound_rms[hr][ZMP_NR]);
            /* The filter must beat the raw rate gyros it is fed. */
            ck_assert_double_lt(st[hr].rms[1], c.r_yaw_rate);
            if (sets3[hr] & ZMP_SENSE_ROLL_RATE)
                ck_assert_double_lt(st[hr].rms[2], c.r_roll_rate);
        }
        /* the manoeuvre is the severe one: wheel lift in the truth */
        ck_assert_double_gt(st[0].peak_yzmp, 1.0);
    }
    /* Noise-free: only the steering's inter-sample variation is left. */
    for (int hr = 0; hr < 3; hr++) {
        run_maneuver(&g, &veh, sets3[hr], 0.0, 1, 1.0, 6.0, &st[0]);
        printf("maneuver noise-free set %u: RMS V %.2e, phi %.2e, yZMP %.2e\n", sets3[hr],
               st[0].rms[0], st[0].rms[3], st[0].rms_yzmp);
        ck_assert_double_lt(st[0].rms_yzmp, 1e-3);
    }
    zmp_observer_free(&g);
}
END_TEST

/* ---- (4) the roll-angle sensor ------------------------------------------- */
/* Adding a measurement never increases the optimal error covariance: the
 * a-posteriori roll-angle variance with IMU_ATTITUDE is below the one
 * without, at every node. */
static double pplus_diag(const zmp_observer_node *nd, unsigned set, int i)
{
    double s = nd->p[set][i][i];
    for (int k = 0; k < ZMP_NM; k++)
        for (int q = 0; q < 4; q++)
            s -= nd->l[set][i][k] * nd->c[k][q] * nd->p[set][q][i];
    return s;
}

START_TEST(test_roll_sensor_covariance)
{
    zmp_observer_config c;
    zmp_observer_gains g;

    load_vehicle();
    zmp_observer_config_default(&c);
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_OK);
    for (int i = 0; i < g.n; i++) {
        const double v0 = pplus_diag(&g.node[i], SET_B, 3);
        const double v1 = pplus_diag(&g.node[i], SET_C, 3);
        ck_assert_double_gt(v1, 0.0);
        ck_assert_double_lt(v1, v0);
    }
    printf("sqrt(P+) phi at 26.5 m/s: %.5f rad without, %.5f rad with roll\n",
           sqrt(pplus_diag(&g.node[43], SET_B, 3)), sqrt(pplus_diag(&g.node[43], SET_C, 3)));
    zmp_observer_free(&g);
}
END_TEST

/* Where the roll sensor pays off: the real roll stiffness differs from the
 * model (suspension nonlinearity, load), here by -20 % and +20 %. */
START_TEST(test_roll_sensor_mismatch)
{
    const double factor = _i == 0 ? 0.8 : 1.2;
    zmp_observer_config c;
    zmp_observer_gains g;
    zmp_vehicle truth = veh;
    run_stats st[3];

    load_vehicle();
    truth = veh;
    truth.k_phi *= factor;
    zmp_observer_config_default(&c);
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_OK);
    for (int hr = 0; hr < 3; hr++) {
        run_maneuver(&g, &truth, sets3[hr], 1.0, 3, 1.0, 6.0, &st[hr]);
        printf("K_phi x %.1f set %u: RMS V %.4f m/s, phi %.5f rad, "
               "yZMP %.5f\n",
               factor, sets3[hr], st[hr].rms[0], st[hr].rms[3], st[hr].rms_yzmp);
    }
    /* The specific force already ties phi to the measured f_y, so the roll
     * angle sensor adds less than it did to a gravity-free a_Gy: still a
     * third less yZMP error (docs/observer.md). */
    ck_assert_double_lt(st[2].rms[3], 0.8 * st[1].rms[3]);
    ck_assert_double_lt(st[2].rms_yzmp, 0.75 * st[1].rms_yzmp);
    zmp_observer_free(&g);
}
END_TEST

/* Cornering stiffness 20 % below the model (worn tires, wet road): lateral
 * velocity is the weakly observable state and goes wrong by the model
 * error, while yZMP, carried mostly by the measured a_y, stays usable. */
START_TEST(test_cornering_mismatch)
{
    zmp_observer_config c;
    zmp_observer_gains g;
    zmp_vehicle truth;
    run_stats st;

    load_vehicle();
    truth = veh;
    truth.c_f *= 0.8;
    truth.c_r *= 0.8;
    zmp_observer_config_default(&c);
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_OK);
    for (int hr = 0; hr < 3; hr++) {
        run_maneuver(&g, &truth, sets3[hr], 1.0, 5, 1.0, 6.0, &st);
        printf("C x 0.8 set %u: RMS V %.3f m/s, phi %.5f rad, "
               "yZMP %.5f\n",
               sets3[hr], st.rms[0], st.rms[3], st.rms_yzmp);
        ck_assert_double_lt(st.rms_yzmp, 0.045);
        ck_assert_double_lt(st.rms[3], 0.012);
    }
    zmp_observer_free(&g);
}
END_TEST

/* Off-node speed: linear interpolation between 26.5 and 27.0 against a
 * grid with a node at 26.8. */
START_TEST(test_interpolation)
{
    zmp_observer_config c;
    zmp_observer_gains gi, gn;
    run_stats si, sn;

    load_vehicle();
    zmp_observer_config_default(&c);
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &gi), ZMP_OK);
    config_at(&c, MAN_U);
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &gn), ZMP_OK);
    run_maneuver(&gi, &veh, SET_C, 1.0, 7, 1.0, 6.0, &si);
    run_maneuver(&gn, &veh, SET_C, 1.0, 7, 1.0, 6.0, &sn);
    printf("interpolated vs node: yZMP RMS %.5f vs %.5f\n", si.rms_yzmp, sn.rms_yzmp);
    ck_assert_double_lt(fabs(si.rms_yzmp - sn.rms_yzmp), 0.05 * sn.rms_yzmp);
    for (int i = 0; i < ZMP_NR; i++)
        ck_assert_double_lt(fabs(si.rms[i] - sn.rms[i]), 0.05 * sn.rms[i]);
    zmp_observer_free(&gi);
    zmp_observer_free(&gn);
}
END_TEST

/* The filter is the Kalman filter of its own model: with the truth driven
 * by its Q_d and R, the error covariance is its a-posteriori P. */
START_TEST(test_consistency)
{
    const unsigned set = sets3[_i];
    zmp_observer_config c;
    zmp_observer_gains g;
    zmp_observer o;
    rng r = { 12345, 0, 0.0 };
    double chol[4][4] = { { 0 } }, x[4] = { 0 }, xn[4], se[4] = { 0 };
    double pplus[4][4];
    const int n = 40000; /* 400 s */

    load_vehicle();
    config_at(&c, MAN_U);
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_OK);
    const zmp_observer_node *nd = &g.node[0];
    const double sig[ZMP_NM] = { c.r_yaw_rate, c.r_roll_rate, c.r_lat_accel, c.r_roll };
    for (int i = 0; i < 4; i++)
        for (int j = 0; j <= i; j++) {
            double s = nd->qd[i][j];
            for (int k = 0; k < j; k++)
                s -= chol[i][k] * chol[j][k];
            chol[i][j] = i == j ? sqrt(s) : s / chol[j][j];
        }
    /* P+ = (I - L C) P */
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            double s = nd->p[set][i][j];
            for (int k = 0; k < ZMP_NM; k++)
                for (int q = 0; q < 4; q++)
                    s -= nd->l[set][i][k] * nd->c[k][q] * nd->p[set][q][j];
            pplus[i][j] = s;
        }

    zmp_observer_reset(&o);
    o.initialised = 1; /* truth and estimate both start at zero */
    const double u[ZMP_NU] = { 0.0, 0.0 };
    for (int k = 0; k < n; k++) {
        double w[4], z[ZMP_NM];
        for (int i = 0; i < 4; i++)
            w[i] = rng_gauss(&r);
        for (int i = 0; i < 4; i++) {
            double a = 0.0;
            for (int j = 0; j < 4; j++)
                a += nd->ad[i][j] * x[j];
            for (int j = 0; j <= i; j++)
                a += chol[i][j] * w[j];
            xn[i] = a;
        }
        memcpy(x, xn, sizeof(x));
        for (int i = 0; i < ZMP_NM; i++) {
            double a = sig[i] * rng_gauss(&r);
            for (int j = 0; j < 4; j++)
                a += nd->c[i][j] * x[j];
            z[i] = a;
        }
        ck_assert_int_eq(zmp_observer_step(&g, &o, MAN_U, u, z, set), ZMP_OK);
        if (k >= 1000)
            for (int i = 0; i < 4; i++)
                se[i] += (o.x[i] - x[i]) * (o.x[i] - x[i]);
    }
    for (int i = 0; i < 4; i++) {
        const double got = sqrt(se[i] / (n - 1000)), want = sqrt(pplus[i][i]);
        printf("consistency set %u state %d: RMS %.5g, sqrt(P+) %.5g\n", set, i, got, want);
        ck_assert_double_lt(fabs(got / want - 1.0), 0.10);
    }
    zmp_observer_free(&g);
}
END_TEST

/* ---- (5) bad input, limits ------------------------------------------------ */
START_TEST(test_bad_input)
{
    zmp_observer_config c;
    zmp_observer_gains g;
    zmp_observer o, before;
    const double u[ZMP_NU] = { 0.01, 0.0 };
    double z[ZMP_NM] = { 0.02, 0.001, 0.5, 0.01 };

    load_vehicle();
    zmp_observer_config_default(&c);
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_OK);
    zmp_observer_reset(&o);
    ck_assert_int_eq(zmp_observer_step(&g, &o, 20.0, u, z, SET_C), ZMP_OK);
    ck_assert_int_eq(o.initialised, 1);
    before = o;

    ck_assert_int_eq(zmp_observer_step(NULL, &o, 20.0, u, z, SET_C), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_observer_step(&g, NULL, 20.0, u, z, SET_C), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_observer_step(&g, &o, 20.0, NULL, z, 1), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_observer_step(&g, &o, 20.0, u, NULL, 1), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_observer_step(&g, &o, NAN, u, z, SET_C), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_observer_step(&g, &o, INFINITY, u, z, SET_C), ZMP_E_INVAL);
    const double ubad[ZMP_NU] = { NAN, 0.0 };
    ck_assert_int_eq(zmp_observer_step(&g, &o, 20.0, ubad, z, SET_C), ZMP_E_INVAL);
    const double ubad2[ZMP_NU] = { 0.0, -INFINITY };
    ck_assert_int_eq(zmp_observer_step(&g, &o, 20.0, ubad2, z, SET_B), ZMP_E_INVAL);
    for (int i = 0; i < ZMP_NM; i++) {
        const double keep = z[i];
        z[i] = NAN;
        ck_assert_int_eq(zmp_observer_step(&g, &o, 20.0, u, z, SET_C), ZMP_E_INVAL);
        z[i] = keep;
    }
    ck_assert_mem_eq(&o, &before, sizeof(o));

    /* Without the roll sensor its slot is not read. */
    z[ZMP_Z_ROLL] = NAN;
    ck_assert_int_eq(zmp_observer_step(&g, &o, 20.0, u, z, SET_B), ZMP_OK);
    ck_assert_double_eq(o.innov[ZMP_Z_ROLL], 0.0);
    z[ZMP_Z_ROLL] = 0.01;

    /* Outside the grid: clamped, updated, flagged; never a crash. */
    before = o;
    ck_assert_int_eq(zmp_observer_step(&g, &o, 1.0, u, z, SET_C), ZMP_E_OUT_OF_TABLE);
    ck_assert_int_ne(memcmp(&o, &before, sizeof(o)), 0);
    ck_assert_int_eq(zmp_observer_step(&g, &o, 80.0, u, z, SET_C), ZMP_E_OUT_OF_TABLE);
    ck_assert_int_eq(zmp_observer_step(&g, &o, -3.0, u, z, SET_C), ZMP_E_OUT_OF_TABLE);
    ck_assert_int_eq(zmp_observer_step(&g, &o, 45.0, u, z, SET_C), ZMP_OK);
    ck_assert_int_eq(zmp_observer_step(&g, &o, 5.0, u, z, SET_C), ZMP_OK);
    for (int i = 0; i < ZMP_NR; i++)
        ck_assert(isfinite(o.x[i]));

    /* A set the gains do not hold: refused, state untouched. */
    before = o;
    ck_assert_int_eq(zmp_observer_step(&g, &o, 20.0, u, z, ZMP_SENSE_YAW_RATE), ZMP_E_UNOBSERVABLE);
    ck_assert_int_eq(zmp_observer_step(&g, &o, 20.0, u, z, 0), ZMP_E_UNOBSERVABLE);
    ck_assert_int_eq(zmp_observer_step(&g, &o, 20.0, u, z, 0x1Fu), ZMP_E_UNOBSERVABLE);
    ck_assert_mem_eq(&o, &before, sizeof(o));
    /* Only the sensors of the sample are read. */
    double zs[ZMP_NM] = { 0.02, NAN, 0.5, NAN };
    ck_assert_int_eq(zmp_observer_step(&g, &o, 20.0, u, zs, SET_A), ZMP_OK);
    ck_assert_double_eq(o.innov[ZMP_Z_ROLL_RATE], 0.0);
    ck_assert_uint_eq(zmp_observer_select(&g, ZMP_SENSE_ALL), SET_C);
    ck_assert_uint_eq(zmp_observer_select(&g, SET_B), SET_B);
    ck_assert_uint_eq(zmp_observer_select(&g, SET_A), SET_A);
    ck_assert_uint_eq(zmp_observer_select(&g, ZMP_SENSE_LAT_ACCEL), 0);
    ck_assert_uint_eq(zmp_observer_select(NULL, SET_C), 0);

    /* A zeroed gains struct is refused, not dereferenced. */
    zmp_observer_gains empty;
    memset(&empty, 0, sizeof(empty));
    ck_assert_int_eq(zmp_observer_step(&empty, &o, 20.0, u, z, SET_C), ZMP_E_INVAL);
    zmp_observer_free(&empty);
    zmp_observer_free(NULL);
    zmp_observer_reset(NULL);
    zmp_observer_free(&g);
}
END_TEST

START_TEST(test_bad_config)
{
    zmp_observer_config c;
    zmp_observer_gains g;

    load_vehicle();
    memset(&g, 0x5a, sizeof(g));
    const zmp_observer_gains untouched = g;
    zmp_observer_config_default(&c);
    ck_assert_int_eq(zmp_observer_build(NULL, &c, &g), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_observer_build(&veh, NULL, &g), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_observer_build(&veh, &c, NULL), ZMP_E_INVAL);

#define BAD(field, value)                                                                          \
    do {                                                                                           \
        zmp_observer_config_default(&c);                                                           \
        c.field = value;                                                                           \
        ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_E_INVAL);                           \
    } while (0)
    BAD(dt, 0.0);
    BAD(dt, -0.01);
    BAD(dt, NAN);
    BAD(speeds.n, 1);
    BAD(speeds.n, ZMP_TABLE_MAX_SPEEDS + 1);
    BAD(speeds.start, 0.0);
    BAD(speeds.step, 0.0);
    BAD(speeds.step, INFINITY);
    BAD(q_steer, -1.0);
    BAD(q_lateral, NAN);
    BAD(q_roll, INFINITY);
    BAD(r_yaw_rate, 0.0);
    BAD(r_roll_rate, -0.1);
    BAD(r_lat_accel, NAN);
    BAD(r_roll, 0.0);
    BAD(sensors, 0x10);
    BAD(sensors, 0x1Fu);
    BAD(accel_x, NAN);
    BAD(accel_z, 100.0);
#undef BAD
    ck_assert_mem_eq(&g, &untouched, sizeof(g));

    /* An invalid vehicle is refused by its validation. */
    zmp_vehicle bad = veh;
    bad.c_f = 1000.0;
    zmp_observer_config_default(&c);
    ck_assert_int_ne(zmp_observer_build(&bad, &c, &g), ZMP_OK);
    ck_assert_mem_eq(&g, &untouched, sizeof(g));

    /* Zero process noise is a valid (if trusting) model. */
    c.q_steer = c.q_lateral = c.q_roll = 0.0;
    c.speeds.n = 3;
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_OK);
    zmp_observer_free(&g);
}
END_TEST

/* ---- (6) sensor sets ------------------------------------------------------ */
/* A set that cannot observe the state is refused with its own code, and a
 * build for a vehicle's set holds that set and its observable subsets only. */
START_TEST(test_sensor_sets)
{
    zmp_observer_config c;
    zmp_observer_gains g;

    load_vehicle();
    memset(&g, 0x5a, sizeof(g));
    const zmp_observer_gains untouched = g;
    for (int i = 0; i < ZMP_NM; i++) {
        zmp_observer_config_default(&c);
        c.sensors = 1u << i;
        ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_E_UNOBSERVABLE);
        ck_assert_mem_eq(&g, &untouched, sizeof(g));
    }
    /* No sensor at all. */
    zmp_observer_config_default(&c);
    c.sensors = 0;
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_E_UNOBSERVABLE);
    ck_assert_mem_eq(&g, &untouched, sizeof(g));
    /* Roll rate and roll angle alone: nothing sees the lateral motion. */
    zmp_observer_config_default(&c);
    c.sensors = ZMP_SENSE_ROLL_RATE | ZMP_SENSE_ROLL_ANGLE;
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_E_UNOBSERVABLE);
    ck_assert_str_eq(zmp_strerror(ZMP_E_UNOBSERVABLE),
                     "the sensor set cannot observe the vehicle's state "
                     "(docs/observer.md: sensor sets)");

    for (int k = 0; k < 3; k++) {
        zmp_observer_config_default(&c);
        c.sensors = sets3[k];
        ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_OK);
        for (unsigned s = 1; s < ZMP_SENSE_SETS; s++)
            if (s & ~sets3[k])
                ck_assert(!zmp_observer_usable(&g, s));
        ck_assert(zmp_observer_usable(&g, sets3[k]));
        ck_assert_uint_eq(zmp_observer_select(&g, ZMP_SENSE_ALL), sets3[k]);
        double worst = 0.0;
        for (int i = 0; i < g.n; i++)
            worst = fmax(worst, g.node[i].retained[sets3[k]]);
        printf("set %u: worst retained variance fraction %.4f\n", sets3[k], worst);
        zmp_observer_free(&g);
    }
}
END_TEST

/* The sensors' output rows against the independent reference: the
 * accelerometer's specific force with gravity, at two mounts. */
START_TEST(test_sensor_rows)
{
    zmp_model m;
    double C[ZMP_NM][ZMP_NX_MAX], D[ZMP_NM][ZMP_NU];
    double cm[16], dm[8];

    load_vehicle();
    for (int k = 0; k < 2; k++) {
        const double ax = k ? ZMP_OREF_MOUNT_X : 0.0, az = k ? ZMP_OREF_MOUNT_Z : 0.0;
        ck_assert_int_eq(zmp_model_build(&veh, ZMP_MODEL_ROLL, zmp_oref_speeds[0], &m), ZMP_OK);
        ck_assert_int_eq(zmp_sensor_rows(&m, ax, az, C, D), ZMP_OK);
        for (int i = 0; i < ZMP_NM; i++) {
            for (int j = 0; j < ZMP_NR; j++)
                cm[i * 4 + j] = C[i][ridx[j]];
            ck_assert_double_eq(C[i][ZMP_X_Y], 0.0);
            ck_assert_double_eq(C[i][ZMP_X_PSI], 0.0);
            dm[i * 2] = D[i][0];
            dm[i * 2 + 1] = D[i][1];
        }
        ck_assert_double_le(relerr(cm, k ? &zmp_oref_Cmount[0][0][0] : &zmp_oref_C[0][0][0], 16),
                            ZMP_OREF_TOL_MODEL);
        ck_assert_double_le(relerr(dm, k ? &zmp_oref_Dmount[0][0][0] : &zmp_oref_D[0][0][0], 8),
                            ZMP_OREF_TOL_MODEL);
    }
    /* With no tire force yet (zero state) the vehicle falls freely along
     * the bank: the accelerometer reads no lateral force from the bank. */
    ck_assert_int_eq(zmp_model_build(&veh, ZMP_MODEL_ROLL, 20.0, &m), ZMP_OK);
    ck_assert_int_eq(zmp_sensor_rows(&m, 0.0, 0.0, C, D), ZMP_OK);
    ck_assert_double_eq_tol(D[ZMP_Z_LAT_ACCEL][ZMP_U_BANK], 0.0, 1e-12);
    /* The trim on the bank: the tires hold the vehicle, a_Gy = 0, and the
     * accelerometer sees gravity's share along its rolled axis. */
    double x[ZMP_NX_MAX], d0;
    ck_assert_int_eq(zmp_model_trim(&m, MAN_BANK, x, &d0), ZMP_OK);
    const double u[ZMP_NU] = { d0, MAN_BANK };
    double fy = D[ZMP_Z_LAT_ACCEL][0] * u[0] + D[ZMP_Z_LAT_ACCEL][1] * u[1];
    for (int j = 0; j < m.nx; j++)
        fy += C[ZMP_Z_LAT_ACCEL][j] * x[j];
    ck_assert_double_eq_tol(fy, -veh.g * (x[ZMP_X_PHI] + MAN_BANK), 1e-9);
    /* The rigid model: the body sits on the road, so no roll term. */
    ck_assert_int_eq(zmp_model_build(&veh, ZMP_MODEL_RIGID, 20.0, &m), ZMP_OK);
    ck_assert_int_eq(zmp_sensor_rows(&m, 0.0, 0.0, C, D), ZMP_OK);
    ck_assert_double_eq(C[ZMP_Z_LAT_ACCEL][ZMP_X_PHI], 0.0);
    ck_assert_double_eq_tol(D[ZMP_Z_LAT_ACCEL][ZMP_U_BANK], m.B[ZMP_X_V][ZMP_U_BANK] - veh.g,
                            1e-12);
    ck_assert_int_eq(zmp_sensor_rows(NULL, 0.0, 0.0, C, D), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_sensor_rows(&m, NAN, 0.0, C, D), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_sensor_rows(&m, 0.0, 0.0, NULL, D), ZMP_E_INVAL);
}
END_TEST

/* A mounted accelerometer: the observer built for its mount reads its
 * signal as well as the default one reads the roll-axis signal. */
START_TEST(test_mount)
{
    zmp_observer_config c;
    zmp_observer_gains g;
    zmp_model m;
    double C[ZMP_NM][ZMP_NX_MAX], D[ZMP_NM][ZMP_NU], x[ZMP_NX_MAX] = { 0 };
    double Ad[ZMP_NX_MAX][ZMP_NX_MAX], Bd[ZMP_NX_MAX][ZMP_NU], xn[ZMP_NX_MAX];
    zmp_observer o;
    double se = 0.0;
    int n = 0;

    load_vehicle();
    config_at(&c, MAN_U);
    c.accel_x = ZMP_OREF_MOUNT_X;
    c.accel_z = ZMP_OREF_MOUNT_Z;
    ck_assert_int_eq(zmp_observer_build(&veh, &c, &g), ZMP_OK);
    ck_assert_int_eq(zmp_model_build(&veh, ZMP_MODEL_ROLL, MAN_U, &m), ZMP_OK);
    ck_assert_int_eq(zmp_sensor_rows(&m, c.accel_x, c.accel_z, C, D), ZMP_OK);
    ck_assert_int_eq(zmp_discretize(&m, SIM_DT, Ad, Bd), ZMP_OK);
    zmp_observer_reset(&o);
    for (int k = 0; k <= 4000; k++) {
        const double t = k * SIM_DT;
        const double u[ZMP_NU] = { steer_eq26(t), MAN_BANK };
        if (k % IMU_EVERY == 0) {
            double z[ZMP_NM];
            for (int i = 0; i < ZMP_NM; i++) {
                z[i] = D[i][0] * u[0] + D[i][1] * u[1];
                for (int j = 0; j < m.nx; j++)
                    z[i] += C[i][j] * x[j];
            }
            ck_assert_int_eq(zmp_observer_step(&g, &o, MAN_U, u, z, SET_A), ZMP_OK);
            if (t >= 1.0) {
                se += (o.x[3] - x[ZMP_X_PHI]) * (o.x[3] - x[ZMP_X_PHI]);
                n++;
            }
        }
        for (int i = 0; i < m.nx; i++) {
            double a = Bd[i][0] * u[0] + Bd[i][1] * u[1];
            for (int j = 0; j < m.nx; j++)
                a += Ad[i][j] * x[j];
            xn[i] = a;
        }
        memcpy(x, xn, sizeof(x));
    }
    printf("mounted accelerometer, set a, noise-free: RMS phi error %.2e rad\n", sqrt(se / n));
    ck_assert_double_lt(sqrt(se / n), 1e-4);
    zmp_observer_free(&g);
}
END_TEST

/* The real-time path allocates nothing, whatever the set. */
START_TEST(test_step_no_alloc)
{
    zmp_observer_config c;
    zmp_observer_gains g;
    zmp_observer o;
    const double u[ZMP_NU] = { 0.01, 0.1 };
    const double z[ZMP_NM] = { 0.02, 0.001, 0.5, 0.01 };

    load_vehicle();
    zmp_observer_config_default(&c);
    /* No Check macro inside the counted stretches: they allocate. */
    allocs = 0;
    int rc = zmp_observer_build(&veh, &c, &g);
    const long build_allocs = allocs;
    ck_assert_int_eq(rc, ZMP_OK);
    ck_assert_int_eq(build_allocs, 1); /* the one allocation of the build */
    zmp_observer_reset(&o);
    int bad = 0;
    allocs = 0;
    for (int k = 0; k < 3000; k++) {
        const unsigned s = zmp_observer_select(&g, sets3[k % 3]);
        bad += zmp_observer_step(&g, &o, 5.0 + 0.013 * k, u, z, s) != ZMP_OK;
    }
    const long step_allocs = allocs;
    ck_assert_int_eq(bad, 0);
    ck_assert_int_eq(step_allocs, 0);
    zmp_observer_free(&g);
}
END_TEST

static Suite *observer_suite(void)
{
    Suite *s = suite_create("observer");
    TCase *core = tcase_create("core");
    TCase *sim = tcase_create("simulation");
    TCase *limits = tcase_create("limits");

    tcase_add_loop_test(core, test_reference_gain, 0, ZMP_OREF_N);
    tcase_add_test(core, test_defaults);
    tcase_set_timeout(core, 30);
    tcase_add_loop_test(sim, test_convergence, 0, 3);
    tcase_add_test(sim, test_maneuver_rms);
    tcase_add_test(sim, test_interpolation);
    tcase_add_test(core, test_roll_sensor_covariance);
    tcase_add_loop_test(sim, test_roll_sensor_mismatch, 0, 2);
    tcase_add_test(sim, test_cornering_mismatch);
    tcase_add_loop_test(sim, test_consistency, 0, 3);
    tcase_set_timeout(sim, 60);
    tcase_add_test(limits, test_bad_input);
    tcase_add_test(limits, test_bad_config);
    tcase_add_test(limits, test_sensor_sets);
    tcase_add_test(limits, test_step_no_alloc);
    tcase_add_test(core, test_sensor_rows);
    tcase_add_test(sim, test_mount);
    tcase_set_timeout(limits, 30);
    suite_add_tcase(s, core);
    suite_add_tcase(s, sim);
    suite_add_tcase(s, limits);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(observer_suite());
    srunner_run_all(sr, CK_NORMAL);
    const int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
