/*
 * test_mpc.c - the MPC strategy: the generated OSQP solver against a dense
 * scipy reference (tests/data/gen_mpc_ref.py) on random states, its KKT
 * residuals, the driver pass-through, infeasibility and its fallback, the
 * guard and the simulation with the MPC, and no allocation per decision
 * (malloc, calloc and realloc are wrapped at link time: tests/unit/unit.mk).
 */
#include "testutil.h"
#include "mpc_ref.h"

#include <string.h>

void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t s);
void *__real_realloc(void *p, size_t n);
void *__wrap_malloc(size_t n);
void *__wrap_calloc(size_t n, size_t s);
void *__wrap_realloc(void *p, size_t n);
static long allocs;
void *__wrap_malloc(size_t n)
{
    allocs++;
    return __real_malloc(n);
}
void *__wrap_calloc(size_t n, size_t s)
{
    allocs++;
    return __real_calloc(n, s);
}
void *__wrap_realloc(void *p, size_t n)
{
    allocs++;
    return __real_realloc(p, n);
}

static void mpc_at_paper_speed(zmp_mpc *m)
{
    const zmp_vehicle v = gmc();
    zmp_mpc_config c;
    zmp_mpc_config_default(&c);
    ck_assert_int_eq(c.horizon, ZMP_MPC_REF_HORIZON);
    ck_assert_int_eq(ZMP_MPC_N, ZMP_MPC_REF_N);
    ck_assert_int_eq(zmp_mpc_init(m, &c), ZMP_OK);
    ck_assert_int_eq(zmp_mpc_set_vehicle(m, &v, ZMP_MODEL_ROLL, zmp_mpc_ref_speed), ZMP_OK);
}

/* Cost of a plan, the QP's objective in rad^2. */
static double objective(const zmp_mpc_config *c, const double *p, double now, double drv)
{
    double J = 0.0, prev = now;
    for (int k = 0; k < ZMP_MPC_N; k++) {
        J += (p[k] - drv) * (p[k] - drv) + c->rho * (p[k] - prev) * (p[k] - prev);
        prev = p[k];
    }
    return J;
}

START_TEST(qp_matches_dense_reference)
{
    zmp_mpc m;
    mpc_at_paper_speed(&m);
    double worst_plan = 0.0, worst_obj = 0.0;
    for (int i = 0; i < ZMP_MPC_REF_CASES; i++) {
        const double *in = zmp_mpc_ref_in[i];
        zmp_mpc_result r;
        ck_assert_int_eq(zmp_mpc_step(&m, in, zmp_mpc_ref_bank, in[4], in[5], 1, &r), ZMP_OK);
        ck_assert_int_eq(r.status, ZMP_MPC_SOLVED);
        ck_assert_int_gt(r.iterations, 0);
        double plan[ZMP_MPC_N];
        ck_assert_int_eq(zmp_mpc_plan(&m, plan, ZMP_MPC_N), ZMP_OK);
        for (int k = 0; k < ZMP_MPC_N; k++)
            worst_plan = fmax(worst_plan, fabs(plan[k] - zmp_mpc_ref_plan[i][k]));
        /* OSQP stops at 1e-3 (deg, normalised yZMP): its plan may sit a
         * hair outside the bound, so its cost may be a hair below the
         * exact optimum, never far from it. */
        const double J = objective(&m.cfg, plan, in[4], in[5]);
        worst_obj = fmax(worst_obj, fabs(J - zmp_mpc_ref_obj[i]) / zmp_mpc_ref_obj[i]);
        /* KKT: OSQP's primal and dual residuals within its tolerances
         * (1e-3 absolute + 1e-3 relative, in degrees and yZMP) */
        ck_assert_double_lt(r.prim_res, 2e-2);
        ck_assert_double_lt(r.dual_res, 2e-1);
        /* the first move is what goes to the road wheels */
        ck_assert_double_eq_tol(r.delta, zmp_mpc_ref_plan[i][0], 0.02 * DEG);
        /* the plan keeps every previewed yZMP within the bound (+ tolerance) */
        ck_assert_double_le(r.y_plan, m.cfg.y_max + 0.02);
        ck_assert_double_gt(r.y_driver, m.cfg.y_max);
    }
    printf("MPC vs scipy SLSQP over %d states: plan within %.2e deg, objective within %.2e\n",
           ZMP_MPC_REF_CASES, worst_plan / DEG, worst_obj);
    ck_assert_double_lt(worst_plan, 0.05 * DEG);
    ck_assert_double_lt(worst_obj, 1e-2);
    zmp_mpc_release(&m);
}
END_TEST

START_TEST(driver_passes_when_safe)
{
    zmp_mpc m;
    mpc_at_paper_speed(&m);
    const double x[4] = { 0, 0, 0, 0 };
    zmp_mpc_result r;
    ck_assert_int_eq(zmp_mpc_step(&m, x, 0.0, 0.01, 0.02, 0, &r), ZMP_OK);
    ck_assert_int_eq(r.status, ZMP_MPC_DRIVER);
    ck_assert_double_eq(r.delta, 0.02);
    ck_assert_int_eq(r.iterations, 0);
    /* handing back after a take-over respects the rate limit: a jump of
     * 5 deg is more than one period's 0.42 deg, so the QP still steers */
    ck_assert_int_eq(zmp_mpc_step(&m, x, 0.0, 0.0, 5 * DEG, 1, &r), ZMP_OK);
    ck_assert_int_eq(r.status, ZMP_MPC_SOLVED);
    ck_assert_double_le(fabs(r.delta), m.cfg.max_rate * m.cfg.period + 1e-12);
    ck_assert_double_gt(r.delta, 0.0);
    zmp_mpc_release(&m);
}
END_TEST

START_TEST(infeasible_falls_back_to_full_authority)
{
    zmp_mpc m;
    mpc_at_paper_speed(&m);
    /* rolled far toward lift already: yZMP_0 > y_max whatever the steering
     * can do within one period's rate */
    const double x[4] = { 0.0, 0.3, 0.2, 0.4 };
    zmp_mpc_result r;
    const double now = -10 * DEG;
    ck_assert_int_eq(zmp_mpc_step(&m, x, zmp_mpc_ref_bank, now, now, 0, &r), ZMP_OK);
    ck_assert_int_eq(r.status, ZMP_MPC_INFEASIBLE);
    ck_assert_int_eq(m.infeasible, 1);
    /* the strongest move within the limits, toward the safe side */
    ck_assert_double_eq_tol(fabs(r.delta - now), m.cfg.max_rate * m.cfg.period, 1e-12);
    ck_assert_double_lt(r.y_plan, r.y_driver);
    /* at the angle limit it stays there */
    const double lim = m.cfg.max_angle;
    ck_assert_int_eq(zmp_mpc_step(&m, x, zmp_mpc_ref_bank, -lim, -lim, 1, &r), ZMP_OK);
    ck_assert_double_ge(r.delta, -lim);
    zmp_mpc_release(&m);
}
END_TEST

START_TEST(slots_and_bad_arguments)
{
    zmp_mpc m[ZMP_MPC_SLOTS + 1];
    zmp_mpc_config c;
    zmp_mpc_config_default(&c);
    for (int i = 0; i < ZMP_MPC_SLOTS; i++)
        ck_assert_int_eq(zmp_mpc_init(&m[i], &c), ZMP_OK);
    ck_assert_int_eq(zmp_mpc_init(&m[ZMP_MPC_SLOTS], &c), ZMP_E_BUSY);
    zmp_mpc_release(&m[1]);
    zmp_mpc_release(&m[1]); /* twice is harmless */
    ck_assert_int_eq(zmp_mpc_init(&m[ZMP_MPC_SLOTS], &c), ZMP_OK);
    for (int i = 0; i <= ZMP_MPC_SLOTS; i++)
        zmp_mpc_release(&m[i]);
    c.horizon = ZMP_MPC_N + 1;
    ck_assert_int_eq(zmp_mpc_init(&m[0], &c), ZMP_E_INVAL);
    zmp_mpc_config_default(&c);
    c.y_max = NAN;
    ck_assert_int_eq(zmp_mpc_init(&m[0], &c), ZMP_E_INVAL);
    zmp_mpc_config_default(&c);
    ck_assert_int_eq(zmp_mpc_init(&m[0], &c), ZMP_OK);
    const double x[4] = { NAN, 0, 0, 0 };
    zmp_mpc_result r;
    /* no model yet, then a NaN state */
    ck_assert_int_eq(zmp_mpc_step(&m[0], x, 0, 0, 0, 0, &r), ZMP_E_INVAL);
    const zmp_vehicle v = gmc();
    zmp_mpc_set_vehicle(&m[0], &v, ZMP_MODEL_ROLL, 20.0);
    ck_assert_int_eq(zmp_mpc_step(&m[0], x, 0, 0, 0, 0, &r), ZMP_E_INVAL);
    zmp_mpc_release(&m[0]);
    /* the guard refuses MPC without an MPC, and the plain step */
    zmp_guard_config gc;
    zmp_guard_config_default(&gc);
    gc.strategy = ZMP_STRATEGY_MPC;
    zmp_guard g;
    ck_assert_int_eq(zmp_guard_init(&g, &gc), ZMP_OK);
    zmp_guard_out o;
    ck_assert_int_eq(zmp_guard_step(&g, 0, 0.5, 0, &o), ZMP_E_INVAL);
    const zmp_guard_input in = { 0.5, 0, 0, x, 0, 0 };
    ck_assert_int_eq(zmp_guard_step_input(&g, 0, &in, &o), ZMP_E_INVAL);
}
END_TEST

START_TEST(table_model_equals_vehicle_model)
{
    /* zmpd's path: the model from a table (one horizon, dt of the MPC)
     * gives the same decision as the one built from the vehicle */
    const zmp_vehicle v = gmc();
    zmp_table_config tc;
    zmp_table_config_default(&tc);
    tc.horizons.n = 1;
    tc.dt = 0.02;
    zmp_table t;
    ck_assert_int_eq(zmp_table_build(&v, &tc, &t), ZMP_OK);
    zmp_mpc a, b;
    mpc_at_paper_speed(&a);
    zmp_mpc_config c;
    zmp_mpc_config_default(&c);
    ck_assert_int_eq(zmp_mpc_init(&b, &c), ZMP_OK);
    ck_assert_int_eq(zmp_mpc_set_speed(&b, &t, zmp_mpc_ref_speed, 0.05), ZMP_OK);
    ck_assert_double_eq(b.speed, zmp_mpc_ref_speed);
    zmp_mpc_result ra, rb;
    const double *in = zmp_mpc_ref_in[0];
    zmp_mpc_step(&a, in, zmp_mpc_ref_bank, in[4], in[5], 1, &ra);
    zmp_mpc_step(&b, in, zmp_mpc_ref_bank, in[4], in[5], 1, &rb);
    ck_assert_double_eq_tol(ra.delta, rb.delta, 1e-3 * DEG);
    /* within the tolerance nothing is refactored; beyond the grid, an error */
    ck_assert_int_eq(zmp_mpc_set_speed(&b, &t, zmp_mpc_ref_speed + 0.04, 0.05), ZMP_OK);
    ck_assert_double_eq(b.speed, zmp_mpc_ref_speed);
    ck_assert_int_eq(zmp_mpc_set_speed(&b, &t, 80.0, 0.05), ZMP_E_OUT_OF_TABLE);
    zmp_mpc_release(&a);
    zmp_mpc_release(&b);
    zmp_table_free(&t);
}
END_TEST

START_TEST(no_allocation_per_decision)
{
    zmp_mpc m;
    mpc_at_paper_speed(&m);
    const zmp_vehicle v = gmc();
    zmp_table_config tc;
    zmp_table_config_default(&tc);
    tc.horizons.n = 1;
    tc.dt = 0.02;
    zmp_table t;
    ck_assert_int_eq(zmp_table_build(&v, &tc, &t), ZMP_OK);
    zmp_guard_config gc;
    zmp_guard_config_default(&gc);
    gc.strategy = ZMP_STRATEGY_MPC;
    zmp_guard g;
    zmp_guard_init(&g, &gc);
    zmp_guard_attach_mpc(&g, &m);
    /* no ck_assert inside the loop: Check allocates for each one */
    allocs = 0;
    int solved = 0, errors = 0;
    for (int i = 0; i < 200; i++) {
        const double *in = zmp_mpc_ref_in[i % ZMP_MPC_REF_CASES];
        /* speed moving: the solver is refactored on the way */
        errors += zmp_mpc_set_speed(&m, &t, 20.0 + 0.1 * i, 0.05) != ZMP_OK;
        const double steer = zmp_guard_command(&g, i * 0.01, in[5]);
        const zmp_guard_input gin = { 1.2, steer, in[5], in, zmp_mpc_ref_bank, 0.0 };
        zmp_guard_out o;
        errors += zmp_guard_step_input(&g, i * 0.01, &gin, &o) != ZMP_OK;
        solved += g.mpc_last.iterations > 0;
    }
    const long n_alloc = allocs;
    ck_assert_int_eq(n_alloc, 0);
    ck_assert_int_eq(errors, 0);
    ck_assert_int_gt(solved, 100);
    zmp_mpc_release(&m);
    zmp_table_free(&t);
}
END_TEST

START_TEST(simulation_prevents_the_paper_case)
{
    /* (-8.5 deg, 0.55 Hz) at the paper's 0.33 s (17 steps = 0.34 s):
     * no lift, and less deviation from the driver than correction #1 */
    const zmp_vehicle v = gmc();
    zmp_sim_config c;
    zmp_sim_config_default(&c);
    zmp_sim_summary s1, sm;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &s1), ZMP_OK);
    c.strategy = ZMP_STRATEGY_MPC;
    c.preview = 0.34;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &sm), ZMP_OK);
    ck_assert_double_lt(sm.t_lift, 0.0);
    ck_assert_double_lt(sm.peak_now, 0.95);
    ck_assert_double_lt(sm.dev_rms, s1.dev_rms);
    ck_assert_double_lt(sm.dev_peak, s1.dev_peak);
    ck_assert_int_gt(sm.mpc_solves, 0);
    ck_assert_int_eq(sm.mpc_fallbacks, 0);
    ck_assert_double_ge(sm.t_trigger, 0.0);
    /* the driver held at its value before the take-over (zmpd's target):
     * the same trigger, up to the bound, a different run */
    zmp_sim_summary sh;
    c.mpc_hold_driver = 1;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &sh), ZMP_OK);
    ck_assert_double_lt(sh.t_lift, 0.0);
    ck_assert(sh.t_trigger == sm.t_trigger);
    ck_assert_double_gt(sh.peak_now, sm.peak_now);
    ck_assert_double_lt(sh.peak_now, 0.9 + 0.02);
    c.mpc_hold_driver = 0;
    /* correction #1 itself is what it was */
    ck_assert_double_lt(s1.peak_now, 0.98);
    ck_assert_int_eq(s1.mpc_solves, 0);
    /* every slot is free again after the runs */
    zmp_mpc all[ZMP_MPC_SLOTS];
    zmp_mpc_config mc;
    zmp_mpc_config_default(&mc);
    for (int i = 0; i < ZMP_MPC_SLOTS; i++)
        ck_assert_int_eq(zmp_mpc_init(&all[i], &mc), ZMP_OK);
    for (int i = 0; i < ZMP_MPC_SLOTS; i++)
        zmp_mpc_release(&all[i]);
}
END_TEST

/* A sampled series runs the MPC too: at constant speed it is the profile
 * run, sample for sample (which also needs a run not to depend on what ran
 * in its solver's slot before); braking through the manoeuvre the MPC's
 * model follows the speed. */
typedef struct steer_trace {
    int n;
    double steer[20000], now[20000];
} steer_trace;

static int keep_steer(void *ctx, const zmp_sim_sample *smp)
{
    steer_trace *t = ctx;
    if (t->n >= 20000)
        return 1;
    t->steer[t->n] = smp->steer;
    t->now[t->n++] = smp->yzmp_now;
    return 0;
}

START_TEST(series_runs_the_mpc)
{
    const zmp_vehicle v = gmc();
    zmp_sim_config pc;
    zmp_sim_config_default(&pc);
    pc.strategy = ZMP_STRATEGY_MPC;
    pc.preview = 0.34;
    static steer_trace a, b, c;
    a.n = b.n = c.n = 0;
    zmp_sim_summary sa, sb, sc;
    ck_assert_int_eq(zmp_simulate(&v, &pc, keep_steer, &a, &sa), ZMP_OK);
    ck_assert_int_lt(a.n, 20000);
    static zmp_input in[20000];
    for (int k = 0; k < a.n; k++) {
        in[k].steer = zmp_profile_eval(&pc.driver, k * pc.scn.dt);
        in[k].speed = pc.scn.speed;
        in[k].bank = pc.scn.bank;
    }
    zmp_series_config sc_cfg;
    zmp_series_config_default(&sc_cfg);
    sc_cfg.dt = pc.scn.dt;
    sc_cfg.preview = pc.preview;
    sc_cfg.guard.strategy = ZMP_STRATEGY_MPC;
    ck_assert_int_eq(zmp_simulate_series(&v, &sc_cfg, in, a.n, keep_steer, &b, &sb), ZMP_OK);
    ck_assert_int_eq(a.n, b.n);
    for (int k = 0; k < a.n; k++)
        ck_assert(a.steer[k] == b.steer[k] && a.now[k] == b.now[k]);
    ck_assert(sa.peak_now == sb.peak_now && sa.mpc_solves == sb.mpc_solves);
    /* braking at 4 m/s^2 from the trigger on */
    for (int k = 0; k < a.n; k++) {
        const double t = k * pc.scn.dt;
        in[k].speed =
            t < sa.t_trigger ? pc.scn.speed : fmax(5.0, pc.scn.speed - 4.0 * (t - sa.t_trigger));
    }
    ck_assert_int_eq(zmp_simulate_series(&v, &sc_cfg, in, a.n, keep_steer, &c, &sc), ZMP_OK);
    ck_assert_double_lt(sc.t_lift, 0.0);
    ck_assert_int_gt(sc.mpc_solves, 0);
    int differs = 0;
    for (int k = 0; k < a.n; k++)
        differs |= c.steer[k] != a.steer[k];
    ck_assert(differs); /* the MPC saw the slower model */
}
END_TEST

int main(void)
{
    Suite *s = suite_create("mpc");
    TCase *c = tcase_create("core");
    tcase_set_timeout(c, 120);
    tcase_add_test(c, qp_matches_dense_reference);
    tcase_add_test(c, driver_passes_when_safe);
    tcase_add_test(c, infeasible_falls_back_to_full_authority);
    tcase_add_test(c, slots_and_bad_arguments);
    tcase_add_test(c, table_model_equals_vehicle_model);
    tcase_add_test(c, no_allocation_per_decision);
    tcase_add_test(c, simulation_prevents_the_paper_case);
    tcase_add_test(c, series_runs_the_mpc);
    suite_add_tcase(s, c);
    return run_suite(s);
}
