/*
 * testutil.h - what the Check suites share: the paper's truck, a relative
 * error measure matching tests/data/reference.h, and a runner.
 */
#ifndef ZMP_TESTUTIL_H
#define ZMP_TESTUTIL_H

#include "zmp.h"

#include <check.h>
#include <math.h>
#include <stdlib.h>

#ifndef ZMP_SRCDIR
#define ZMP_SRCDIR "."
#endif
#define DEG (3.14159265358979323846 / 180.0)

static inline zmp_vehicle gmc_variant(const char *file)
{
    zmp_vehicle v;
    zmp_error e;
    char path[512];
    snprintf(path, sizeof path, "%s/vehicles/%s", ZMP_SRCDIR, file);
    int rc = zmp_vehicle_load(path, &v, &e);
    ck_assert_msg(rc == ZMP_OK, "%s", e.message);
    return v;
}

static inline zmp_vehicle gmc(void)
{
    return gmc_variant("gmc2500-1989.ini");
}

/* max |got - ref| / max |ref| over n values, the measure of reference.h. */
static inline double rel_err(const double *got, const double *ref, int n)
{
    double num = 0.0, den = 0.0;
    for (int i = 0; i < n; i++) {
        num = fmax(num, fabs(got[i] - ref[i]));
        den = fmax(den, fabs(ref[i]));
    }
    return den > 0.0 ? num / den : num;
}

/* Copy the n x n (n x m) leading block of a fixed-size model array. */
static inline void flat(int n, int m, int ld, const double *src, double *dst)
{
    for (int i = 0; i < n; i++)
        for (int j = 0; j < m; j++)
            dst[i * m + j] = src[i * ld + j];
}

/* The steady turn at speed U, no bank, whose normalised yZMP is `level`
 * (its sign too): the reduced state [V r phidot phi] and its steering. */
static inline void steady_turn(const zmp_vehicle *v, double U, double level, double xr[4],
                               double *delta)
{
    zmp_model m;
    ck_assert_int_eq(zmp_model_build(v, ZMP_MODEL_ROLL, U, &m), ZMP_OK);
    double x[ZMP_NX_MAX], y;
    const double u1[ZMP_NU] = { 0.01, 0.0 };
    ck_assert_int_eq(zmp_model_steady(&m, u1, x), ZMP_OK);
    ck_assert_int_eq(zmp_yzmp_now(&m, x, u1, &y), ZMP_OK);
    *delta = level / (y / m.half_track) * 0.01; /* linear in the steering */
    const double u[ZMP_NU] = { *delta, 0.0 };
    ck_assert_int_eq(zmp_model_steady(&m, u, x), ZMP_OK);
    xr[0] = x[ZMP_X_V];
    xr[1] = x[ZMP_X_R];
    xr[2] = x[ZMP_X_PHIDOT];
    xr[3] = x[ZMP_X_PHI];
}

/* The MPC's defaults with the brake (brake+steer): rho_brake as given, the
 * vehicle's force cap, its rate from the 0.12 s build-up. */
static inline zmp_mpc_config brake_steer_config(const zmp_vehicle *v, double rho_brake)
{
    zmp_mpc_config c;
    zmp_mpc_config_default(&c);
    c.brake = 1;
    c.rho_brake = rho_brake;
    ck_assert_int_eq(zmp_brake_force_cap(v, &c.brake_force_max), ZMP_OK);
    c.brake_rate = c.brake_force_max / 0.12;
    return c;
}

static inline int run_suite(Suite *s)
{
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    const int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}

#endif
