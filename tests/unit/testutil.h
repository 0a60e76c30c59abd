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

static inline int run_suite(Suite *s)
{
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    const int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}

#endif
