/*
 * test_search.c - simulation and the minimum-preview search: the paper's
 * Fig. 5 case, the statuses, the bisection against the paper's linear
 * scan, and agreement between the search's shortcut and a full simulation.
 */
#include "testutil.h"
#include "reference.h"

#include <string.h>

static zmp_search_ctx *ctx_method(const zmp_vehicle *v, zmp_strategy man, zmp_model_kind kind,
                                  double max_preview, zmp_search_method method)
{
    zmp_search_ctx *c = malloc(zmp_search_size());
    ck_assert_ptr_nonnull(c);
    zmp_scenario s;
    zmp_scenario_default(&s);
    s.kind = kind;
    zmp_search_config sc;
    zmp_search_config_default(&sc);
    sc.strategy = man;
    sc.preview_max = max_preview;
    sc.method = method;
    ck_assert_int_eq(zmp_search_init(c, v, &s, &sc), ZMP_OK);
    return c;
}

static zmp_search_ctx *ctx_for(const zmp_vehicle *v, zmp_strategy man, zmp_model_kind kind,
                               double max_preview)
{
    return ctx_method(v, man, kind, max_preview, ZMP_SEARCH_LINEAR);
}

typedef struct probe {
    double t[5], y[5];
} probe;

static int at_times(void *ctx, const zmp_sim_sample *s)
{
    probe *p = ctx;
    for (int i = 0; i < 5; i++)
        if (fabs(s->t - zmp_ref_sim_t[i]) < 1e-9)
            p->y[i] = s->yzmp_now;
    return 0;
}

START_TEST(uncorrected_run_matches_reference)
{
    const zmp_vehicle v = gmc();
    zmp_sim_config c;
    zmp_sim_config_default(&c);
    c.strategy = ZMP_STRATEGY_NONE;
    c.scn.duration = 6.0;
    probe p;
    memset(&p, 0, sizeof p);
    zmp_sim_summary s;
    ck_assert_int_eq(zmp_simulate(&v, &c, at_times, &p, &s), ZMP_OK);
    for (int i = 0; i < 5; i++)
        ck_assert_double_eq_tol(p.y[i], zmp_ref_sim_ynorm[i], ZMP_REF_TOL_SIM);
    ck_assert_double_eq_tol(s.peak_now, zmp_ref_sim_peak, ZMP_REF_TOL_SIM);
    ck_assert_double_eq_tol(s.t_peak, zmp_ref_sim_peak_t, 1e-9);
    ck_assert_double_eq_tol(s.t_lift, zmp_ref_sim_first_lift_t, 1e-9);
    ck_assert_double_lt(s.t_trigger, 0.0);
}
END_TEST

/* The paper's Fig. 5: (-8.5 deg, 0.55 Hz), correction #1 -> 0.33 s. */
START_TEST(paper_fig5_case)
{
    const zmp_vehicle v = gmc();
    zmp_search_ctx *c = ctx_for(&v, ZMP_STRATEGY_RETURN, ZMP_MODEL_ROLL, 1.5);
    zmp_search_result r;
    ck_assert_int_eq(zmp_search_cell(c, -8.5 * DEG, 0.55, &r), ZMP_OK);
    ck_assert_int_eq(r.status, ZMP_SEARCH_FOUND);
    ck_assert_double_eq_tol(r.min_preview, 0.33, 0.02 + 1e-9);
    ck_assert_double_lt(r.peak_at_min_preview, 0.98);
    ck_assert_double_gt(r.peak_uncorrected, 2.0); /* Fig. 6(b): well above 1 */
    /* one step less does not prevent lift (Fig. 5 falls through 0.98 there) */
    double peaks[40];
    ck_assert_int_eq(zmp_search_peaks(c, -8.5 * DEG, 0.55, peaks, 40), ZMP_OK);
    const int k = (int)lround(r.min_preview / 0.01);
    ck_assert_double_ge(peaks[k - 1], 0.98);
    ck_assert_double_eq_tol(peaks[k], r.peak_at_min_preview, 1e-12);
    /* zero preview corrects only once lift has begun: too late */
    ck_assert_double_gt(peaks[0], 1.0);
    ck_assert_double_lt(peaks[0], r.peak_uncorrected);
    free(c);
}
END_TEST

START_TEST(search_agrees_with_full_simulation)
{
    /* The search replays the guard on the stored driver-only run; a full
     * simulation at the found preview must give the same peak. */
    const zmp_vehicle v = gmc();
    static const double cells[3][2] = { { -8.5, 0.55 }, { -23, 0.16 }, { -12, 0.9 } };
    for (int man = 1; man <= 2; man++) {
        zmp_search_ctx *c = ctx_for(&v, (zmp_strategy)man, ZMP_MODEL_ROLL, 1.5);
        for (int i = 0; i < 3; i++) {
            zmp_search_result r;
            zmp_search_cell(c, cells[i][0] * DEG, cells[i][1], &r);
            ck_assert_int_eq(r.status, ZMP_SEARCH_FOUND);
            zmp_sim_config sc;
            zmp_sim_config_default(&sc);
            sc.strategy = man == 1 ? ZMP_STRATEGY_RETURN : ZMP_STRATEGY_COUNTER;
            sc.driver.amplitude = cells[i][0] * DEG;
            sc.driver.frequency = cells[i][1];
            sc.preview = r.min_preview;
            zmp_sim_summary s;
            zmp_simulate(&v, &sc, NULL, NULL, &s);
            ck_assert_double_eq_tol(s.peak_now, r.peak_at_min_preview, 1e-9);
            ck_assert_double_lt(s.t_lift, 0.0);
        }
        free(c);
    }
}
END_TEST

START_TEST(statuses)
{
    const zmp_vehicle v = gmc();
    zmp_search_ctx *c = ctx_for(&v, ZMP_STRATEGY_RETURN, ZMP_MODEL_ROLL, 1.5);
    zmp_search_result r;
    zmp_search_cell(c, -2.0 * DEG, 0.5, &r); /* mild: never reaches 1 */
    ck_assert_int_eq(r.status, ZMP_SEARCH_NO_ROLLOVER);
    ck_assert_double_lt(r.peak_uncorrected, 1.0);
    ck_assert_double_eq(r.min_preview, -1.0);
    free(c);
    c = ctx_for(&v, ZMP_STRATEGY_RETURN, ZMP_MODEL_ROLL, 0.2);
    zmp_search_cell(c, -23.0 * DEG, 0.16, &r); /* needs ~0.64 s, allowed 0.2 */
    ck_assert_int_eq(r.status, ZMP_SEARCH_NOT_PREVENTABLE);
    ck_assert_double_eq(r.peak_at_min_preview, -1.0);
    ck_assert_int_eq(r.simulations, 21);
    free(c);
}
END_TEST

START_TEST(bisection_equals_linear_scan)
{
    const zmp_vehicle v = gmc();
    for (int man = 1; man <= 2; man++) {
        zmp_search_ctx *lin = ctx_for(&v, (zmp_strategy)man, ZMP_MODEL_ROLL, 1.5);
        zmp_search_ctx *bis =
            ctx_method(&v, (zmp_strategy)man, ZMP_MODEL_ROLL, 1.5, ZMP_SEARCH_BISECT);
        int cells = 0;
        for (double a = -24; a <= -2; a += 2) {
            for (double f = 0.15; f <= 1.2; f += 0.075) {
                zmp_search_result rl, rb;
                zmp_search_cell(lin, a * DEG, f, &rl);
                zmp_search_cell(bis, a * DEG, f, &rb);
                ck_assert_int_eq(rl.status, rb.status);
                ck_assert_double_eq_tol(rl.min_preview, rb.min_preview, 1e-12);
                cells++;
            }
        }
        ck_assert_int_eq(cells, 12 * 15);
        free(lin);
        free(bis);
    }
}
END_TEST

/* The standard tests: the search (scan and bisection) against a brute-force
 * scan of full simulations, preview by preview, over amplitude x speed. */
static double brute_min_preview(const zmp_vehicle *v, zmp_profile_kind kind, double speed,
                                double bank, double amp, int *status)
{
    zmp_sim_config sc;
    zmp_sim_config_default(&sc);
    sc.scn.speed = speed;
    sc.scn.bank = bank;
    zmp_profile_default(&sc.driver, kind);
    sc.driver.amplitude = amp;
    zmp_sim_summary s;
    sc.strategy = ZMP_STRATEGY_NONE;
    ck_assert_int_eq(zmp_simulate(v, &sc, NULL, NULL, &s), ZMP_OK);
    if (s.peak_now < 1.0) {
        *status = ZMP_SEARCH_NO_ROLLOVER;
        return -1.0;
    }
    sc.strategy = ZMP_STRATEGY_RETURN;
    for (int p = 0; p <= 150; p++) {
        sc.preview = p * 0.01;
        ck_assert_int_eq(zmp_simulate(v, &sc, NULL, NULL, &s), ZMP_OK);
        if (s.peak_now < 0.98) {
            *status = ZMP_SEARCH_FOUND;
            return sc.preview;
        }
    }
    *status = ZMP_SEARCH_NOT_PREVENTABLE;
    return -1.0;
}

START_TEST(standard_tests_against_brute_force)
{
    const zmp_vehicle v = gmc();
    static const zmp_profile_kind kinds[2] = { ZMP_PROFILE_FISHHOOK, ZMP_PROFILE_SINE_DWELL };
    static const double speeds[3] = { 13.4, 22.35, 35.0 }; /* 30, 50, 78 mph */
    static const double amps[4] = { -12.0, -6.0, 4.0, 9.0 };
    static const double banks[2] = { 0.0, 8.0 };
    int found = 0;
    for (int k = 0; k < 2; k++)
        for (int b = 0; b < 2; b++)
            for (int iu = 0; iu < 3; iu++) {
                zmp_search_ctx *lin = malloc(zmp_search_size());
                ck_assert_ptr_nonnull(lin);
                zmp_scenario s;
                zmp_scenario_default(&s);
                s.speed = speeds[iu];
                s.bank = banks[b] * DEG;
                zmp_search_config sc;
                zmp_search_config_default(&sc);
                sc.profile = kinds[k];
                ck_assert_int_eq(zmp_search_init(lin, &v, &s, &sc), ZMP_OK);
                zmp_search_ctx *bis = malloc(zmp_search_size());
                ck_assert_ptr_nonnull(bis);
                sc.method = ZMP_SEARCH_BISECT;
                ck_assert_int_eq(zmp_search_init(bis, &v, &s, &sc), ZMP_OK);
                zmp_profile prof;
                zmp_profile_default(&prof, kinds[k]);
                for (int ia = 0; ia < 4; ia++) {
                    zmp_search_result rl, rb;
                    ck_assert_int_eq(zmp_search_cell(lin, amps[ia] * DEG, prof.frequency, &rl),
                                     ZMP_OK);
                    ck_assert_int_eq(zmp_search_cell(bis, amps[ia] * DEG, prof.frequency, &rb),
                                     ZMP_OK);
                    int st;
                    const double t =
                        brute_min_preview(&v, kinds[k], speeds[iu], s.bank, amps[ia] * DEG, &st);
                    ck_assert_int_eq(rl.status, st);
                    ck_assert_int_eq(rb.status, st);
                    ck_assert_double_eq_tol(rl.min_preview, t, 1e-9);
                    ck_assert_double_eq_tol(rb.min_preview, t, 1e-9);
                    found += st == ZMP_SEARCH_FOUND;
                }
                free(lin);
                free(bis);
            }
    ck_assert_int_ge(found, 10); /* the grid is not all trivial cells */
}
END_TEST

START_TEST(paper_trends)
{
    /* The largest preview of the paper's range is 0.66 s at (-23, 0.16)
     * (+/- 0.03); preview falls with frequency, rises with amplitude. */
    const zmp_vehicle v = gmc();
    zmp_search_ctx *c = ctx_for(&v, ZMP_STRATEGY_RETURN, ZMP_MODEL_ROLL, 1.5);
    zmp_search_result r, lo_f, hi_f, small;
    zmp_search_cell(c, -23 * DEG, 0.16, &r);
    ck_assert_double_eq_tol(r.min_preview, 0.66, 0.03 + 1e-9);
    zmp_search_cell(c, -15 * DEG, 0.2, &lo_f);
    zmp_search_cell(c, -15 * DEG, 1.0, &hi_f);
    ck_assert_double_gt(lo_f.min_preview, hi_f.min_preview);
    zmp_search_cell(c, -6 * DEG, 0.2, &small);
    ck_assert_double_lt(small.min_preview, lo_f.min_preview);
    free(c);
    /* tire lag adds a little preview at highway speed (paper: 0.01-0.02 s) */
    zmp_search_ctx *cl = ctx_for(&v, ZMP_STRATEGY_RETURN, ZMP_MODEL_ROLL_LAG, 1.5);
    zmp_search_result rl;
    zmp_search_cell(cl, -23 * DEG, 0.16, &rl);
    ck_assert_double_ge(rl.min_preview, r.min_preview);
    ck_assert_double_le(rl.min_preview, r.min_preview + 0.03 + 1e-9);
    free(cl);
}
END_TEST

START_TEST(trim_initial_state)
{
    /* Straight-line trim: the corrections return to the trim steering, and
     * the run starts from yZMP ~0.16 instead of from the zero state. */
    const zmp_vehicle v = gmc();
    zmp_sim_config c;
    zmp_sim_config_default(&c);
    c.scn.initial = ZMP_INITIAL_TRIM;
    c.strategy = ZMP_STRATEGY_NONE;
    c.driver.kind = ZMP_PROFILE_NONE;
    zmp_sim_summary s;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &s), ZMP_OK);
    ck_assert_double_eq_tol(s.peak_pos, 0.16, 0.01);
    ck_assert_double_eq_tol(s.peak_pos - s.peak_neg, 0.0, 1e-9); /* stays in trim */
}
END_TEST

START_TEST(bad_search_arguments)
{
    const zmp_vehicle v = gmc();
    zmp_search_ctx *c = malloc(zmp_search_size());
    zmp_scenario s;
    zmp_scenario_default(&s);
    zmp_search_config sc;
    zmp_search_config_default(&sc);
    sc.preview_max = 10.0; /* more previews than ZMP_SIM_MAX_PREVIEWS */
    ck_assert_int_eq(zmp_search_init(c, &v, &s, &sc), ZMP_E_TOO_LONG);
    sc.preview_max = 1.5;
    sc.strategy = ZMP_STRATEGY_NONE; /* a search needs a correction */
    ck_assert_int_eq(zmp_search_init(c, &v, &s, &sc), ZMP_E_INVAL);
    sc.strategy = ZMP_STRATEGY_RETURN;
    ck_assert_int_eq(zmp_search_init(c, &v, &s, &sc), ZMP_OK);
    int np = -1;
    ck_assert_int_eq(zmp_search_previews(c, &np), ZMP_OK);
    ck_assert_int_eq(np, 151); /* 0 .. 1.5 s in 0.01 s */
    ck_assert_int_eq(zmp_search_previews(NULL, &np), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_search_previews(c, NULL), ZMP_E_INVAL);
    zmp_search_result r;
    ck_assert_int_eq(zmp_search_cell(c, -8.5 * DEG, 0.0, &r), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_search_cell(c, -8.5 * DEG, 0.01, &r), ZMP_E_TOO_LONG);
    zmp_profile p;
    zmp_profile_default(&p, ZMP_PROFILE_FISHHOOK);
    p.rate = 0.0; /* a fishhook that never ramps */
    ck_assert_int_eq(zmp_search_cell_profile(c, &p, &r), ZMP_E_INVAL);
    sc.profile = (zmp_profile_kind)7;
    ck_assert_int_eq(zmp_search_init(c, &v, &s, &sc), ZMP_E_INVAL);
    free(c);
}
END_TEST

/* The paper's question asked of the MPC (zmp_search_mpc_cell) and of a
 * whole simulation config (zmp_search_horizon_cell): the fewest horizon
 * steps that keep the peak below 0.98, and the run at that horizon. */
START_TEST(mpc_horizon_search)
{
    const zmp_vehicle v = gmc();
    zmp_sim_config c;
    zmp_sim_config_default(&c);
    c.scn.dt = 0.01;
    c.driver.amplitude = -12.0 * DEG; /* (-12 deg, 0.9 Hz): 0.10 s, 5 steps */
    c.driver.frequency = 0.9;
    zmp_mpc_config mc;
    zmp_mpc_config_default(&mc);
    zmp_search_result r, r2;
    ck_assert_int_eq(zmp_search_mpc_cell(&v, &c.scn, &c.driver, &mc, 0.98, &r), ZMP_OK);
    ck_assert_int_eq(r.status, ZMP_SEARCH_FOUND);
    ck_assert_double_gt(r.peak_uncorrected, 1.0);
    const int h = (int)lround(r.min_preview / mc.dt);
    ck_assert_int_eq(r.simulations, h);
    ck_assert_int_gt(h, 2);
    /* the same question through the whole config, with its summary */
    c.strategy = ZMP_STRATEGY_MPC;
    c.mpc = &mc;
    zmp_sim_summary at, s;
    ck_assert_int_eq(zmp_search_horizon_cell(&v, &c, 0.98, &r2, &at), ZMP_OK);
    ck_assert(r2.status == r.status && r2.min_preview == r.min_preview &&
              r2.peak_at_min_preview == r.peak_at_min_preview);
    ck_assert_int_eq(mc.horizon, 17); /* the caller's config is left alone */
    /* the definition: the minimum passes with that summary, one step less
     * does not */
    mc.horizon = h;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &s), ZMP_OK);
    ck_assert(s.peak_now == r.peak_at_min_preview && s.dev_rms == at.dev_rms &&
              s.mpc_solves == at.mpc_solves && s.samples == at.samples);
    if (h > 1) {
        mc.horizon = h - 1;
        ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &s), ZMP_OK);
        ck_assert_double_ge(s.peak_now, 0.98);
    }
    /* zmpd's variant, the driver held at its value before the take-over */
    c.mpc_hold_driver = 1;
    ck_assert_int_eq(zmp_search_horizon_cell(&v, &c, 0.98, &r2, &at), ZMP_OK);
    ck_assert_int_eq(r2.status, ZMP_SEARCH_FOUND);
    /* below lift: nothing to search, the summary zeroed */
    c.driver.amplitude = -2.0 * DEG;
    ck_assert_int_eq(zmp_search_horizon_cell(&v, &c, 0.98, &r2, &at), ZMP_OK);
    ck_assert_int_eq(r2.status, ZMP_SEARCH_NO_ROLLOVER);
    ck_assert(at.samples == 0 && at.peak_now == 0.0);
    /* the MPC's strategies only, with a config */
    c.strategy = ZMP_STRATEGY_BRAKE;
    ck_assert_int_eq(zmp_search_horizon_cell(&v, &c, 0.98, &r2, NULL), ZMP_E_INVAL);
    c.strategy = ZMP_STRATEGY_MPC;
    c.mpc = NULL;
    ck_assert_int_eq(zmp_search_horizon_cell(&v, &c, 0.98, &r2, NULL), ZMP_E_INVAL);
    c.mpc = &mc;
    ck_assert_int_eq(zmp_search_horizon_cell(&v, &c, 0.0, &r2, NULL), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_search_horizon_cell(NULL, &c, 0.98, &r2, NULL), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_search_horizon_cell(&v, &c, 0.98, NULL, NULL), ZMP_E_INVAL);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("search");
    TCase *c = tcase_create("core");
    tcase_set_timeout(c, 120);
    tcase_add_test(c, uncorrected_run_matches_reference);
    tcase_add_test(c, paper_fig5_case);
    tcase_add_test(c, search_agrees_with_full_simulation);
    tcase_add_test(c, statuses);
    tcase_add_test(c, bisection_equals_linear_scan);
    tcase_add_test(c, standard_tests_against_brute_force);
    tcase_add_test(c, paper_trends);
    tcase_add_test(c, trim_initial_state);
    tcase_add_test(c, bad_search_arguments);
    tcase_add_test(c, mpc_horizon_search);
    suite_add_tcase(s, c);
    return run_suite(s);
}
