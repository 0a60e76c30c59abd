/*
 * test_search_series.c - the minimum-preview search over a sampled input
 * series: at constant speed it gives the cell search's answer (a different
 * code path: full model and stepper instead of the reduced shared run); a
 * braking manoeuvre is judged by the definition of the minimum preview and
 * against the constant-speed runs it lies between; statuses and refusals.
 */
#include "testutil.h"

#include <stdlib.h>

#define DT 0.01
#define MAX_N 2000

static zmp_input series[MAX_N];

/* Eq. 26 at (A, f) sampled at DT for the cell search's run length, the
 * speed from U0 braking at decel (m/s^2) from t_brake on, down to U_min. */
static long evasive_series(double A, double f, double U0, double decel, double t_brake,
                           double U_min)
{
    zmp_scenario s;
    zmp_scenario_default(&s);
    zmp_profile p;
    zmp_profile_default(&p, ZMP_PROFILE_EVASIVE);
    p.amplitude = A;
    p.frequency = f;
    /* the cell search's length: the input, two corrections of 1/(2f), 3 s */
    const double T = zmp_profile_end(&p) + 2.0 * (0.5 / f) + 3.0;
    const long n = lround(T / DT) + 1;
    ck_assert_int_le(n, MAX_N);
    for (long k = 0; k < n; k++) {
        const double t = (double)k * DT;
        series[k].steer = zmp_profile_eval(&p, t);
        series[k].speed = t < t_brake ? U0 : fmax(U_min, U0 - decel * (t - t_brake));
        series[k].bank = s.bank;
    }
    return n;
}

static zmp_series_config paper_guard(double A, double f)
{
    zmp_series_config c;
    zmp_series_config_default(&c);
    c.dt = DT;
    /* correction #1 as the paper runs it: half-cosines of 1/(2f), latched */
    c.guard.strategy = ZMP_STRATEGY_RETURN;
    c.guard.counter_amplitude = fabs(A);
    c.guard.duration = 0.5 / f;
    return c;
}

static zmp_search_config lattice(double max)
{
    zmp_search_config sc;
    zmp_search_config_default(&sc);
    sc.preview_max = max;
    return sc;
}

START_TEST(constant_speed_equals_cell_search)
{
    const zmp_vehicle v = gmc();
    zmp_scenario s;
    zmp_scenario_default(&s);
    s.dt = DT;
    const zmp_search_config sc = lattice(1.0);
    zmp_search_ctx *ctx = malloc(zmp_search_size());
    ck_assert_ptr_nonnull(ctx);
    ck_assert_int_eq(zmp_search_init(ctx, &v, &s, &sc), ZMP_OK);
    static const double cells[][2] = {
        { -8.5, 0.55 }, { -12.0, 0.3 }, { -6.0, 0.9 }, { -16.0, 0.2 }, { -3.0, 0.5 },
    };
    int found = 0;
    for (size_t i = 0; i < sizeof cells / sizeof cells[0]; i++) {
        const double A = cells[i][0] * DEG, f = cells[i][1];
        zmp_search_result rc, rs;
        ck_assert_int_eq(zmp_search_cell(ctx, A, f, &rc), ZMP_OK);
        const long n = evasive_series(A, f, s.speed, 0.0, 0.0, s.speed);
        const zmp_series_config c = paper_guard(A, f);
        ck_assert_int_eq(zmp_search_series(&v, &c, series, n, &sc, &rs), ZMP_OK);
        ck_assert_int_eq(rs.status, rc.status);
        ck_assert_double_eq_tol(rs.peak_uncorrected, rc.peak_uncorrected, 1e-9);
        ck_assert_double_eq_tol(rs.min_preview, rc.min_preview, 1e-12);
        if (rc.status == ZMP_SEARCH_FOUND) {
            ck_assert_double_eq_tol(rs.peak_at_min_preview, rc.peak_at_min_preview, 1e-9);
            found++;
        }
    }
    ck_assert_int_ge(found, 3);
    free(ctx);
}
END_TEST

START_TEST(braking_preview_is_minimal_and_between_the_speeds)
{
    /* (-12 deg, 0.4 Hz) at 30 m/s, braking at 6 m/s^2 from 0.5 s to 20 m/s:
     * the roll peaks during the brake, 100 stepper nodes are crossed. */
    const zmp_vehicle v = gmc();
    const double A = -12.0 * DEG, f = 0.4;
    const zmp_series_config c = paper_guard(A, f);
    const zmp_search_config sc = lattice(1.5);
    zmp_search_result brake, fast, slow;
    long n = evasive_series(A, f, 30.0, 6.0, 0.5, 20.0);
    ck_assert_int_eq(zmp_search_series(&v, &c, series, n, &sc, &brake), ZMP_OK);
    ck_assert_int_eq(brake.status, ZMP_SEARCH_FOUND);
    ck_assert_int_eq(brake.simulations, (int)lround(brake.min_preview / sc.preview_step) + 1);

    /* The definition: the found preview passes, the one below fails. */
    double peaks[ZMP_SIM_MAX_PREVIEWS];
    const int k = (int)lround(brake.min_preview / sc.preview_step);
    ck_assert_int_ge(k, 1);
    ck_assert_int_eq(zmp_search_series_peaks(&v, &c, series, n, sc.preview_step, peaks, k + 1),
                     ZMP_OK);
    ck_assert_double_lt(peaks[k], sc.accept);
    ck_assert_double_eq_tol(peaks[k], brake.peak_at_min_preview, 1e-12);
    for (int p = 0; p < k; p++)
        ck_assert_double_ge(peaks[p], sc.accept);

    /* Lateral acceleration grows with U^2: the braking run needs no more
     * preview than holding 30 m/s and no less than starting at 20 m/s. */
    n = evasive_series(A, f, 30.0, 0.0, 0.0, 30.0);
    ck_assert_int_eq(zmp_search_series(&v, &c, series, n, &sc, &fast), ZMP_OK);
    n = evasive_series(A, f, 20.0, 0.0, 0.0, 20.0);
    ck_assert_int_eq(zmp_search_series(&v, &c, series, n, &sc, &slow), ZMP_OK);
    ck_assert_int_eq(fast.status, ZMP_SEARCH_FOUND);
    ck_assert_double_le(brake.min_preview, fast.min_preview);
    ck_assert_double_gt(brake.peak_uncorrected, 1.0);
    ck_assert_double_lt(brake.peak_uncorrected, fast.peak_uncorrected);
    if (slow.status == ZMP_SEARCH_FOUND)
        ck_assert_double_ge(brake.min_preview, slow.min_preview);
    else
        ck_assert_int_eq(slow.status, ZMP_SEARCH_NO_ROLLOVER);
}
END_TEST

START_TEST(statuses_and_refusals)
{
    const zmp_vehicle v = gmc();
    zmp_series_config c = paper_guard(-2.0 * DEG, 0.5);
    zmp_search_config sc = lattice(1.0);
    zmp_search_result r;
    long n = evasive_series(-2.0 * DEG, 0.5, 26.8, 0.0, 0.0, 26.8);
    ck_assert_int_eq(zmp_search_series(&v, &c, series, n, &sc, &r), ZMP_OK);
    ck_assert_int_eq(r.status, ZMP_SEARCH_NO_ROLLOVER);
    ck_assert_double_eq(r.min_preview, -1.0);
    ck_assert_int_eq(r.simulations, 0);

    c = paper_guard(-23.0 * DEG, 0.16); /* needs about 0.64 s */
    n = evasive_series(-23.0 * DEG, 0.16, 26.8, 0.0, 0.0, 26.8);
    sc = lattice(0.2);
    ck_assert_int_eq(zmp_search_series(&v, &c, series, n, &sc, &r), ZMP_OK);
    ck_assert_int_eq(r.status, ZMP_SEARCH_NOT_PREVENTABLE);
    ck_assert_int_eq(r.simulations, 21);
    ck_assert_double_eq(r.peak_at_min_preview, -1.0);

    const zmp_search_result keep = r;
    c.guard.strategy = ZMP_STRATEGY_NONE; /* nothing to search */
    ck_assert_int_eq(zmp_search_series(&v, &c, series, n, &sc, &r), ZMP_E_INVAL);
    c.guard.strategy = ZMP_STRATEGY_MPC; /* its horizon is not the preview */
    ck_assert_int_eq(zmp_search_series(&v, &c, series, n, &sc, &r), ZMP_E_INVAL);
    c.guard.strategy = ZMP_STRATEGY_BRAKE_STEER; /* nor brake+steer's */
    ck_assert_int_eq(zmp_search_series(&v, &c, series, n, &sc, &r), ZMP_E_INVAL);
    c.guard.strategy = ZMP_STRATEGY_RETURN;
    sc.preview_step = 0.0;
    ck_assert_int_eq(zmp_search_series(&v, &c, series, n, &sc, &r), ZMP_E_INVAL);
    sc.preview_step = 1e-6;
    ck_assert_int_eq(zmp_search_series(&v, &c, series, n, &sc, &r), ZMP_E_TOO_LONG);
    sc.preview_step = 0.01;
    series[n / 2].speed = NAN;
    ck_assert_int_eq(zmp_search_series(&v, &c, series, n, &sc, &r), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_search_series(&v, &c, series, 0, &sc, &r), ZMP_E_INVAL);
    ck_assert_mem_eq(&r, &keep, sizeof r);

    double peaks[3] = { 7.0, 7.0, 7.0 };
    ck_assert_int_eq(zmp_search_series_peaks(&v, &c, series, n, 0.01, peaks, 3), ZMP_E_INVAL);
    ck_assert(peaks[0] == 7.0 && peaks[1] == 7.0 && peaks[2] == 7.0);
    ck_assert_int_eq(
        zmp_search_series_peaks(&v, &c, series, n, 0.01, peaks, ZMP_SIM_MAX_PREVIEWS + 1),
        ZMP_E_INVAL);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("search_series");
    TCase *t = tcase_create("series");
    tcase_set_timeout(t, 120);
    tcase_add_test(t, constant_speed_equals_cell_search);
    tcase_add_test(t, braking_preview_is_minimal_and_between_the_speeds);
    tcase_add_test(t, statuses_and_refusals);
    suite_add_tcase(s, t);
    return run_suite(s);
}
