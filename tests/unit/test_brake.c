/*
 * test_brake.c - braking as the intervention in the model (docs/braking.md):
 * the yaw moment's columns in the varying-speed stepper, a braked run of
 * zmp_simulate against the model rebuilt exactly at every sample's falling
 * speed with the moment added by superposition, and the minimum-preview
 * search asked of braking.
 */
#include "testutil.h"

#include <string.h>

#define DT 0.01
#define NMAX 2048

typedef struct trace {
    int n;
    double now[NMAX], prev[NMAX], steer[NMAX], speed[NMAX], force[NMAX];
} trace;

static int keep(void *ctx, const zmp_sim_sample *s)
{
    trace *t = ctx;
    ck_assert_int_lt(t->n, NMAX);
    t->now[t->n] = s->yzmp_now;
    t->prev[t->n] = s->yzmp_preview;
    t->steer[t->n] = s->steer;
    t->speed[t->n] = s->speed;
    t->force[t->n] = s->brake_force;
    t->n++;
    return 0;
}

/* The paper's Eq. 26 cell (-4 deg, 0.9 Hz) at 26.8 m/s on the 8 deg bank:
 * just past lift uncorrected, the kind of cell braking alone can save. */
static zmp_sim_config brake_cell(double amplitude_deg, double preview)
{
    zmp_sim_config c;
    zmp_sim_config_default(&c);
    c.scn.dt = DT;
    c.driver.amplitude = amplitude_deg * DEG;
    c.driver.frequency = 0.9;
    c.strategy = ZMP_STRATEGY_BRAKE;
    c.preview = preview;
    return c;
}

START_TEST(stepper_moment_columns_superpose)
{
    const zmp_vehicle v = gmc();
    zmp_stepper plain, st;
    ck_assert_int_eq(zmp_stepper_init(&plain, &v, ZMP_MODEL_ROLL, DT, 0.4, 26.8), ZMP_OK);
    st = plain;
    ck_assert_int_eq(zmp_stepper_add_yaw_moment(&st), ZMP_OK);
    ck_assert_int_eq(st.yaw_moment, 1);
    const double U[3] = { 26.8, 24.33, 20.05 }; /* a node, then blends */
    for (int i = 0; i < 3; i++) {
        ck_assert_int_eq(zmp_stepper_set_speed(&plain, U[i]), ZMP_OK);
        ck_assert_int_eq(zmp_stepper_set_speed(&st, U[i]), ZMP_OK);
        zmp_model m, mm;
        ck_assert_int_eq(zmp_model_build(&v, ZMP_MODEL_ROLL, U[i], &m), ZMP_OK);
        ck_assert_int_eq(zmp_model_yaw_moment(&v, &m, &mm), ZMP_OK);
        double Ad[ZMP_NX_MAX][ZMP_NX_MAX], Bd[ZMP_NX_MAX][ZMP_NU];
        zmp_rows now, prev;
        ck_assert_int_eq(zmp_discretize(&mm, DT, Ad, Bd), ZMP_OK);
        ck_assert_int_eq(zmp_preview_rows(&mm, 0.0, ZMP_BP_EXACT, &now), ZMP_OK);
        ck_assert_int_eq(zmp_preview_rows(&mm, 0.4, ZMP_BP_EXACT, &prev), ZMP_OK);
        /* a moment alone from rest: the moment model's column and rows */
        const double x0[ZMP_NX_MAX] = { 0 }, u0[ZMP_NU] = { 0 }, mz = 5000.0;
        const double um[ZMP_NU] = { 0.0, mz };
        double xn[ZMP_NX_MAX], yn, yp;
        zmp_stepper_step_mz(&st, x0, u0, mz, xn);
        const double tol = i ? 1e-5 : 1e-12; /* the blend's error between nodes */
        for (int k = 0; k < m.nx; k++)
            ck_assert_double_eq_tol(xn[k], Bd[k][1] * mz, tol * fabs(Bd[ZMP_X_R][1] * mz));
        zmp_stepper_yzmp_mz(&st, x0, u0, mz, &yn, &yp);
        const double yn_ref = zmp_rows_eval(&now, x0, um) / m.half_track;
        const double yp_ref = zmp_rows_eval(&prev, x0, um) / m.half_track;
        ck_assert_double_eq_tol(yn, yn_ref, tol * fabs(yn_ref) + 1e-12);
        ck_assert_double_eq_tol(yp, yp_ref, tol * fabs(yp_ref) + 1e-12);
        /* steering and bank: the moment's columns change nothing of theirs */
        const double x[ZMP_NX_MAX] = { 0.1, -0.3, 0.05, 0.01, 0.02, 0.0 };
        const double u[ZMP_NU] = { -2.0 * DEG, 8.0 * DEG };
        double a[ZMP_NX_MAX], b[ZMP_NX_MAX], ya, yb, pa, pb;
        zmp_stepper_step(&plain, x, u, a);
        zmp_stepper_step_mz(&st, x, u, 0.0, b);
        for (int k = 0; k < m.nx; k++)
            ck_assert(a[k] == b[k]);
        zmp_stepper_yzmp(&plain, x, u, &ya, &pa);
        zmp_stepper_yzmp_mz(&st, x, u, 0.0, &yb, &pb);
        ck_assert(ya == yb && pa == pb);
    }
    ck_assert_int_eq(zmp_stepper_add_yaw_moment(NULL), ZMP_E_INVAL);
}
END_TEST

START_TEST(braked_run_matches_exact_rebuild)
{
    const zmp_vehicle v = gmc();
    const zmp_sim_config c = brake_cell(-4.0, 0.33);
    static trace tr;
    tr.n = 0;
    zmp_sim_summary s;
    ck_assert_int_eq(zmp_simulate(&v, &c, keep, &tr, &s), ZMP_OK);
    ck_assert_int_eq(tr.n, s.samples);
    ck_assert(s.t_trigger > 0.0 && s.brake_peak > 0.0 && s.t_brake > 0.0);

    /* The reference: the speed integrated from the request, U_k+1 = U_k -
     * F_k / m dt, and at every sample the model, the moment model, their
     * ZOH and rows rebuilt exactly at U_k; the moment added by superposition.
     * A negative steer (a turn towards -y) previews a positive yZMP: the
     * front wheel at +y, mz = +F T_r / 2. */
    double x[ZMP_NX_MAX] = { 0 }, xn[ZMP_NX_MAX], U = c.scn.speed, worst = 0.0;
    for (int k = 0; k < tr.n; k++) {
        ck_assert_double_eq_tol(tr.speed[k], U, 1e-9);
        zmp_model m, mm;
        double Ad[ZMP_NX_MAX][ZMP_NX_MAX], Bd[ZMP_NX_MAX][ZMP_NU], Am[ZMP_NX_MAX][ZMP_NX_MAX],
            Bm[ZMP_NX_MAX][ZMP_NU];
        zmp_rows now, prev, mnow, mprev;
        ck_assert_int_eq(zmp_model_build(&v, ZMP_MODEL_ROLL, U, &m), ZMP_OK);
        ck_assert_int_eq(zmp_model_yaw_moment(&v, &m, &mm), ZMP_OK);
        ck_assert_int_eq(zmp_discretize(&m, DT, Ad, Bd), ZMP_OK);
        ck_assert_int_eq(zmp_discretize(&mm, DT, Am, Bm), ZMP_OK);
        ck_assert_int_eq(zmp_preview_rows(&m, 0.0, ZMP_BP_EXACT, &now), ZMP_OK);
        ck_assert_int_eq(zmp_preview_rows(&m, 0.33, ZMP_BP_EXACT, &prev), ZMP_OK);
        ck_assert_int_eq(zmp_preview_rows(&mm, 0.0, ZMP_BP_EXACT, &mnow), ZMP_OK);
        ck_assert_int_eq(zmp_preview_rows(&mm, 0.33, ZMP_BP_EXACT, &mprev), ZMP_OK);
        const double mz = tr.force[k] * v.t_r / 2.0;
        const double u[ZMP_NU] = { tr.steer[k], c.scn.bank }, um[ZMP_NU] = { 0.0, mz };
        const double x0[ZMP_NX_MAX] = { 0 };
        const double yn = (zmp_rows_eval(&now, x, u) + zmp_rows_eval(&mnow, x0, um)) / m.half_track;
        const double yp =
            (zmp_rows_eval(&prev, x, u) + zmp_rows_eval(&mprev, x0, um)) / m.half_track;
        worst = fmax(worst, fmax(fabs(yn - tr.now[k]), fabs(yp - tr.prev[k])));
        for (int i = 0; i < m.nx; i++) {
            xn[i] = Bd[i][0] * u[0] + Bd[i][1] * u[1] + Bm[i][1] * mz;
            for (int j = 0; j < m.nx; j++)
                xn[i] += Ad[i][j] * x[j];
        }
        memcpy(x, xn, sizeof x);
        U -= tr.force[k] / v.m * DT;
    }
    printf("braked run: worst |stepper - exact| = %.3g normalised yZMP, speed lost %.3f m/s\n",
           worst, s.speed_lost);
    ck_assert_double_le(worst, 1e-5);
    ck_assert_double_eq_tol(s.speed_lost, c.scn.speed - U, 1e-9);
    ck_assert_double_gt(s.speed_lost, 1.0);

    /* braking keeps this cell's wheels down; uncorrected it lifts */
    ck_assert_double_lt(s.peak_now, 0.98);
    ck_assert_double_lt(s.t_lift, 0.0);
    zmp_sim_config off = c;
    off.strategy = ZMP_STRATEGY_NONE;
    zmp_sim_summary s0;
    ck_assert_int_eq(zmp_simulate(&v, &off, NULL, NULL, &s0), ZMP_OK);
    ck_assert_double_gt(s0.peak_now, 1.0);
    ck_assert(s0.speed_lost == 0.0 && s0.brake_peak == 0.0 && s0.t_brake == 0.0);
}
END_TEST

START_TEST(steering_strategies_never_brake)
{
    const zmp_vehicle v = gmc();
    zmp_sim_config c = brake_cell(-8.5, 0.33);
    c.strategy = ZMP_STRATEGY_RETURN;
    static trace tr;
    tr.n = 0;
    zmp_sim_summary s;
    ck_assert_int_eq(zmp_simulate(&v, &c, keep, &tr, &s), ZMP_OK);
    ck_assert(s.t_trigger > 0.0);
    ck_assert(s.speed_lost == 0.0 && s.brake_peak == 0.0 && s.t_brake == 0.0);
    for (int k = 0; k < tr.n; k++)
        ck_assert(tr.speed[k] == c.scn.speed && tr.force[k] == 0.0);
}
END_TEST

START_TEST(brake_search_minimum_preview)
{
    const zmp_vehicle v = gmc();
    zmp_search_config sc;
    zmp_search_config_default(&sc);
    sc.preview_max = 0.6;
    const zmp_sim_config base = brake_cell(-4.0, 0.0);
    zmp_search_result r;
    zmp_sim_summary at;
    ck_assert_int_eq(zmp_search_brake_cell(&v, &base, &sc, &r, &at), ZMP_OK);
    ck_assert_int_eq(r.status, ZMP_SEARCH_FOUND);
    ck_assert_double_gt(r.min_preview, 0.0);
    ck_assert_double_lt(r.peak_at_min_preview, sc.accept);
    ck_assert_double_gt(r.peak_uncorrected, 1.0);
    /* the definition: the minimum passes, the lattice point below fails */
    zmp_sim_config c = base;
    zmp_sim_summary s;
    c.preview = r.min_preview;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &s), ZMP_OK);
    ck_assert(s.peak_now == r.peak_at_min_preview);
    ck_assert(at.speed_lost == s.speed_lost && s.speed_lost > 0.0);
    c.preview = r.min_preview - sc.preview_step;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &s), ZMP_OK);
    ck_assert_double_ge(s.peak_now, sc.accept);

    /* below lift, and the paper's case: braking alone cannot keep -8.5 deg */
    c = brake_cell(-3.0, 0.0);
    ck_assert_int_eq(zmp_search_brake_cell(&v, &c, &sc, &r, &at), ZMP_OK);
    ck_assert_int_eq(r.status, ZMP_SEARCH_NO_ROLLOVER);
    ck_assert(at.speed_lost == 0.0);
    c = brake_cell(-8.5, 0.0);
    sc.preview_max = 0.3;
    ck_assert_int_eq(zmp_search_brake_cell(&v, &c, &sc, &r, NULL), ZMP_OK);
    ck_assert_int_eq(r.status, ZMP_SEARCH_NOT_PREVENTABLE);
    ck_assert_int_eq(r.simulations, 31);

    sc.preview_step = 0.0;
    ck_assert_int_eq(zmp_search_brake_cell(&v, &c, &sc, &r, NULL), ZMP_E_INVAL);
    sc.preview_step = 0.01;
    sc.preview_max = 10.0;
    ck_assert_int_eq(zmp_search_brake_cell(&v, &c, &sc, &r, NULL), ZMP_E_TOO_LONG);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("brake");
    TCase *t = tcase_create("braking");
    tcase_set_timeout(t, 60);
    tcase_add_test(t, stepper_moment_columns_superpose);
    tcase_add_test(t, braked_run_matches_exact_rebuild);
    tcase_add_test(t, steering_strategies_never_brake);
    tcase_add_test(t, brake_search_minimum_preview);
    suite_add_tcase(s, t);
    return run_suite(s);
}
