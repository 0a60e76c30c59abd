/*
 * test_mpc.c - the MPC strategy: the generated OSQP solver against a dense
 * scipy reference (tests/data/gen_mpc_ref.py) on random states, its KKT
 * residuals, the driver pass-through, infeasibility and its fallback, the
 * guard and the simulation with the MPC, and no allocation per decision
 * (malloc, calloc and realloc are wrapped at link time: tests/unit/unit.mk).
 * brake+steer's two-input QP the same way (its own reference cases), the
 * brake's sign and bounds, its table path, and how far a run whose speed
 * falls with the braking departs from the QP's constant-speed prediction.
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

/* zmpd's tables for the MPC (one horizon, the MPC's dt): the bank's and
 * the yaw moment's (brake+steer) */
static void mpc_tables(const zmp_vehicle *v, zmp_table *t, zmp_table *tm)
{
    zmp_table_config tc;
    zmp_table_config_default(&tc);
    tc.horizons.n = 1;
    tc.dt = 0.02;
    ck_assert_int_eq(zmp_table_build(v, &tc, t), ZMP_OK);
    tc.yaw_moment = 1;
    ck_assert_int_eq(zmp_table_build(v, &tc, tm), ZMP_OK);
}

/* brake+steer at the paper's speed with the reference's weights */
static void mpcb_at_paper_speed(zmp_mpc *m)
{
    const zmp_vehicle v = gmc();
    zmp_mpc_config c;
    zmp_mpc_config_default(&c);
    c.brake = 1;
    c.rho_brake = zmp_mpcb_ref_rho_brake;
    c.brake_force_max = zmp_mpcb_ref_force_max;
    c.brake_rate = zmp_mpcb_ref_rate;
    ck_assert_int_eq(zmp_mpc_init(m, &c), ZMP_OK);
    ck_assert_int_eq(zmp_mpc_set_vehicle(m, &v, ZMP_MODEL_ROLL, zmp_mpc_ref_speed), ZMP_OK);
}

/* Every output within the actuators' bounds: angle, both rates, the cap
 * (or the ramp down from force_now); 0 when one is exceeded. */
static int within_bounds(const zmp_mpc *m, const zmp_mpc_result *r, double now, double fnow,
                         double cap)
{
    const zmp_mpc_config *c = &m->cfg;
    const double fs = c->brake_rate * c->period;
    const double fb = fmax(fmin(cap, c->brake_force_max), fabs(fnow) - fs);
    const double a = fmin(fmax(now, -c->max_angle), c->max_angle);
    const int steer_ok = fabs(r->delta) <= c->max_angle &&
                         fabs(r->delta - a) <= c->max_rate * c->period * (1 + 1e-12) + 1e-12;
    const int brake_ok = fabs(r->force - fnow) <= fs * (1 + 1e-12) + 1e-9 &&
                         fabs(r->force) <= fb * (1 + 1e-12) + 1e-9;
    return r->status == ZMP_MPC_DRIVER ? r->force == 0.0 : steer_ok && brake_ok;
}

START_TEST(brake_qp_matches_dense_reference)
{
    zmp_mpc m;
    mpcb_at_paper_speed(&m);
    double worst_d = 0.0, worst_f = 0.0, worst_obj = 0.0;
    for (int i = 0; i < ZMP_MPCB_REF_CASES; i++) {
        const double *in = zmp_mpcb_ref_in[i];
        const double *ref = zmp_mpcb_ref_plan[i];
        zmp_mpc_result r;
        ck_assert_int_eq(
            zmp_mpc_step_brake(&m, in, zmp_mpc_ref_bank, in[4], in[5], in[6], in[7], 1, &r),
            ZMP_OK);
        ck_assert_int_eq(r.status, ZMP_MPC_SOLVED);
        double d[ZMP_MPC_N], f[ZMP_MPC_N];
        ck_assert_int_eq(zmp_mpc_plan(&m, d, ZMP_MPC_N), ZMP_OK);
        ck_assert_int_eq(zmp_mpc_plan_brake(&m, f, ZMP_MPC_N), ZMP_OK);
        /* the objective in the QP's units (deg, kN) */
        double J = 0.0, prev = in[4] / DEG;
        for (int k = 0; k < ZMP_MPC_N; k++) {
            worst_d = fmax(worst_d, fabs(d[k] / DEG - ref[k]));
            worst_f = fmax(worst_f, fabs(f[k] / 1e3 - ref[ZMP_MPC_N + k]));
            const double dk = d[k] / DEG, fk = f[k] / 1e3;
            J += (dk - in[5] / DEG) * (dk - in[5] / DEG) + m.cfg.rho * (dk - prev) * (dk - prev) +
                 m.cfg.rho_brake * fk * fk;
            prev = dk;
        }
        worst_obj = fmax(worst_obj, fabs(J - zmp_mpcb_ref_obj[i]) / zmp_mpcb_ref_obj[i]);
        /* KKT residuals of the generated solver within its tolerances */
        ck_assert_double_lt(r.prim_res, 2e-2);
        ck_assert_double_lt(r.dual_res, 2e-1);
        /* the first moves go to the wheels: steering and the signed force */
        ck_assert_double_eq_tol(r.delta / DEG, ref[0], 0.02);
        ck_assert_double_eq_tol(r.force / 1e3, ref[ZMP_MPC_N], 0.02);
        ck_assert(within_bounds(&m, &r, in[4], in[6], in[7]));
        ck_assert_double_le(r.y_plan, m.cfg.y_max + 0.02);
    }
    printf("brake+steer vs scipy SLSQP over %d states: steering within %.2e deg, force within "
           "%.2e kN, objective within %.2e\n",
           ZMP_MPCB_REF_CASES, worst_d, worst_f, worst_obj);
    ck_assert_double_lt(worst_d, 0.05);
    ck_assert_double_lt(worst_f, 0.05);
    ck_assert_double_lt(worst_obj, 1e-2);
    /* the steering-only family answers the steering-only calls alone */
    zmp_mpc_result r;
    const double *in = zmp_mpcb_ref_in[0];
    double ad[ZMP_NR_MAX][ZMP_NR_MAX] = { { 0 } }, bd[ZMP_NR_MAX][ZMP_NU] = { { 0 } };
    const double row[ZMP_ROW_LEN] = { 0 }, col[ZMP_NR_MAX] = { 0 };
    ck_assert_int_eq(zmp_mpc_set_model(&m, 20.0, 4, ad, bd, row, 0.0), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_mpc_step(&m, in, 0.0, in[4], in[5], 1, &r), ZMP_OK);
    ck_assert_double_eq(r.force, 0.0); /* cap 0 and no force in effect */
    ck_assert_int_eq(zmp_mpc_step_brake(&m, in, 0.0, in[4], in[5], NAN, 0.0, 1, &r), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_mpc_step_brake(&m, in, 0.0, in[4], in[5], 0.0, -1.0, 1, &r), ZMP_E_INVAL);
    zmp_mpc_release(&m);
    zmp_mpc s;
    mpc_at_paper_speed(&s);
    ck_assert_int_eq(zmp_mpc_step_brake(&s, in, 0.0, in[4], in[5], 0.0, 0.0, 1, &r), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_mpc_set_model_mz(&s, 20.0, 4, ad, bd, row, 0.0, col, 0.0, 0.8),
                     ZMP_E_INVAL);
    double plan[ZMP_MPC_N];
    ck_assert_int_eq(zmp_mpc_plan_brake(&s, plan, ZMP_MPC_N), ZMP_E_INVAL);
    zmp_mpc_release(&s);
    /* a brake config needs its actuator */
    zmp_mpc_config c;
    zmp_mpc_config_default(&c);
    ck_assert_int_eq(c.brake, 0);
    ck_assert_double_eq(c.rho_brake, ZMP_MPC_RHO_BRAKE);
    c.brake = 1;
    ck_assert_int_eq(zmp_mpc_init(&m, &c), ZMP_E_INVAL);
}
END_TEST

START_TEST(brake_sign_lowers_the_threat)
{
    /* The steering held (no rate): the brake alone must lower the threat.
     * A positive predicted yZMP brakes the wheel at +y (f > 0, mz > 0), as
     * docs/braking.md's brake strategy does; a negative one the other. */
    const zmp_vehicle v = gmc();
    zmp_mpc_config c = brake_steer_config(&v, 1e-3);
    c.max_rate = 1e-9;
    zmp_mpc m;
    ck_assert_int_eq(zmp_mpc_init(&m, &c), ZMP_OK);
    ck_assert_int_eq(zmp_mpc_set_vehicle(&m, &v, ZMP_MODEL_ROLL, 26.8), ZMP_OK);
    /* per N of force held, yZMP falls from the first steps on */
    for (int k = 1; k <= 17; k++)
        ck_assert_double_lt(m.gain_mz[k], 0.0);
    /* steady turns whose yZMP is `level` (of either sign s), the steering
     * held: just above y_max (the QP), far above (infeasible at once) */
    for (int s = -1; s <= 1; s += 2)
        for (int far = 0; far <= 1; far++) {
            const double level = far ? 2.0 : 0.95;
            double x[4], drv;
            steady_turn(&v, 26.8, s * level, x, &drv);
            zmp_mpc_result r;
            ck_assert_int_eq(
                zmp_mpc_step_brake(&m, x, 0.0, drv, drv, 0.0, c.brake_force_max, 0, &r), ZMP_OK);
            ck_assert_double_eq_tol(r.y_driver, level, 1e-6);
            ck_assert_int_ne(r.status, ZMP_MPC_DRIVER);
            ck_assert_double_gt(s * r.force, 0.0);
            ck_assert_double_lt(r.y_plan, r.y_driver);
            ck_assert(within_bounds(&m, &r, drv, 0.0, c.brake_force_max));
            if (far) { /* the fallback: full build-up toward the same side */
                ck_assert_int_eq(r.status, ZMP_MPC_INFEASIBLE);
                ck_assert_double_eq_tol(r.force, s * c.brake_rate * c.period, 1e-9);
            }
            /* and the guard's request from it: the wheel at +y for s > 0 */
            zmp_guard_config gc;
            zmp_guard_config_default(&gc);
            gc.strategy = ZMP_STRATEGY_BRAKE_STEER;
            zmp_guard g;
            ck_assert_int_eq(zmp_guard_init(&g, &gc), ZMP_OK);
            ck_assert_int_eq(zmp_guard_attach_mpc(&g, &m), ZMP_OK);
            const zmp_guard_input in = { level, drv, drv, x, 0.0, 0.0 };
            zmp_guard_out o;
            ck_assert_int_eq(zmp_guard_step_input(&g, 0.0, &in, &o), ZMP_OK);
            zmp_brake_request br;
            ck_assert_int_eq(zmp_guard_brake(&g, &v, 0.0, &br), ZMP_OK);
            ck_assert_int_eq(br.side, s);
            ck_assert_double_gt(s * br.mz, 0.0);
        }
    zmp_mpc_release(&m);
}
END_TEST

START_TEST(brake_bounds_hold_on_every_output)
{
    /* random states, forces in effect and caps (the ramp down among them):
     * every command within the angle, both rates and the cap */
    zmp_mpc m;
    mpcb_at_paper_speed(&m);
    unsigned long long seed = 88172645463325252ull;
    int solved = 0, fell_back = 0, bad = 0;
    for (int i = 0; i < 400; i++) {
        double u[9];
        for (int j = 0; j < 9; j++) {
            seed ^= seed << 13, seed ^= seed >> 7, seed ^= seed << 17;
            u[j] = (double)(seed >> 11) / 9007199254740992.0; /* [0, 1) */
        }
        const double s = u[0] < 0.5 ? -1.0 : 1.0;
        const double x[4] = { s * (2 * u[1] - 1), s * 0.4 * u[2], s * 0.3 * u[3], s * 0.45 * u[4] };
        const double drv = -s * 0.2 * u[5], now = drv * u[6];
        const double fmax = m.cfg.brake_force_max;
        const double fnow = fmax * (2 * u[7] - 1), cap = u[8] < 0.3 ? 0.0 : fmax * u[8];
        zmp_mpc_result r;
        if (zmp_mpc_step_brake(&m, x, zmp_mpc_ref_bank, now, drv, fnow, cap, 1, &r) != ZMP_OK)
            bad++;
        bad += !within_bounds(&m, &r, now, fnow, cap);
        solved += r.status == ZMP_MPC_SOLVED;
        fell_back += r.status >= ZMP_MPC_INFEASIBLE;
    }
    printf("brake+steer bounds: 400 decisions, %d solved, %d fell back (%ld not converged), %d "
           "out of bounds\n",
           solved, fell_back, m.not_converged, bad);
    ck_assert_int_eq(bad, 0);
    ck_assert_int_gt(solved, 50);
    ck_assert_int_gt(fell_back, 5);
    zmp_mpc_release(&m);
}
END_TEST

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

START_TEST(fallback_steers_to_safety_without_direct_feedthrough)
{
    /* roll_lag: the tires' lag leaves the current yZMP no direct steering
     * weight (gain[0] = 0).  A turn already above y_max whose driver
     * unwinds has its worst predicted yZMP now (k = 0): the fallback must
     * still steer the way that lowers the steps it can reach, as the roll
     * model's does (it steered into the turn, raising the plan's peak). */
    const zmp_vehicle v = gmc();
    for (int brake = 0; brake <= 1; brake++) {
        zmp_model md;
        ck_assert_int_eq(zmp_model_build(&v, ZMP_MODEL_ROLL_LAG, 26.8, &md), ZMP_OK);
        double x[ZMP_NX_MAX], y, u[ZMP_NU] = { 0.01, 0.0 };
        ck_assert_int_eq(zmp_model_steady(&md, u, x), ZMP_OK);
        ck_assert_int_eq(zmp_yzmp_now(&md, x, u, &y), ZMP_OK);
        const double now = 1.2 / (y / md.half_track) * 0.01, drv = 0.7 * now;
        u[0] = now;
        ck_assert_int_eq(zmp_model_steady(&md, u, x), ZMP_OK);
        int idx[ZMP_NR_MAX], nr;
        ck_assert_int_eq(zmp_model_reduced_index(ZMP_MODEL_ROLL_LAG, idx, &nr), ZMP_OK);
        double xr[ZMP_NR_MAX];
        for (int i = 0; i < nr; i++)
            xr[i] = x[idx[i]];
        zmp_mpc_config c;
        zmp_mpc_config_default(&c);
        if (brake)
            c = brake_steer_config(&v, 1.0);
        zmp_mpc m;
        ck_assert_int_eq(zmp_mpc_init(&m, &c), ZMP_OK);
        ck_assert_int_eq(zmp_mpc_set_vehicle(&m, &v, ZMP_MODEL_ROLL_LAG, 26.8), ZMP_OK);
        ck_assert_double_eq(m.gain[0], 0.0);
        zmp_mpc_result r;
        ck_assert_int_eq(zmp_mpc_step_brake(&m, xr, 0.0, now, drv, 0.0, c.brake_force_max, 0, &r),
                         brake ? ZMP_OK : ZMP_E_INVAL);
        if (!brake)
            ck_assert_int_eq(zmp_mpc_step(&m, xr, 0.0, now, drv, 0, &r), ZMP_OK);
        ck_assert_int_eq(r.status, ZMP_MPC_INFEASIBLE);
        ck_assert_double_eq_tol(r.y_driver, 1.2, 1e-6); /* now, the worst */
        /* yZMP > 0 with now < 0: out of the turn is toward 0 */
        ck_assert_double_eq_tol((r.delta - now), m.cfg.max_rate * m.cfg.period, 1e-12);
        ck_assert_double_le(r.y_plan, r.y_driver + 1e-9);
        zmp_mpc_release(&m);
    }
}
END_TEST

START_TEST(failed_init_releases_nothing)
{
    /* A caller's zeroed memory (python's GuardLogic.attach_mpc) whose
     * zmp_mpc_init is refused, then released as the header allows: it
     * freed slot 0 of the family, still held by another MPC, which the
     * next claim then shared.  Both families. */
    for (int brake = 0; brake <= 1; brake++) {
        const zmp_vehicle v = gmc();
        zmp_mpc_config c;
        zmp_mpc_config_default(&c);
        if (brake)
            c = brake_steer_config(&v, 1.0);
        zmp_mpc held[ZMP_MPC_SLOTS], z, next;
        for (int i = 0; i < ZMP_MPC_SLOTS; i++)
            ck_assert_int_eq(zmp_mpc_init(&held[i], &c), ZMP_OK);
        memset(&z, 0, sizeof z);
        zmp_mpc_config bad = c;
        bad.y_max = NAN;
        ck_assert_int_eq(zmp_mpc_init(&z, &bad), ZMP_E_INVAL);
        zmp_mpc_release(&z);
        ck_assert_int_eq(zmp_mpc_init(&next, &c), ZMP_E_BUSY);
        for (int i = 0; i < ZMP_MPC_SLOTS; i++)
            zmp_mpc_release(&held[i]);
    }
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

START_TEST(speed_mz_from_tables_equals_vehicle_model)
{
    /* zmpd's path for brake+steer: the bank table and the moment table
     * give the model set_vehicle builds (at a node: exactly up to the
     * slopes' rounding) and the same decision */
    const zmp_vehicle v = gmc();
    zmp_table t, tm;
    mpc_tables(&v, &t, &tm);
    zmp_mpc a, b;
    mpcb_at_paper_speed(&a);
    ck_assert_int_eq(zmp_mpc_init(&b, &a.cfg), ZMP_OK);
    ck_assert_int_eq(zmp_mpc_set_speed(&b, &t, 26.8, 0.05), ZMP_E_INVAL);         /* brake: _mz */
    ck_assert_int_eq(zmp_mpc_set_speed_mz(&b, &tm, &t, 26.8, 0.05), ZMP_E_INVAL); /* order */
    ck_assert_int_eq(zmp_mpc_set_speed_mz(&b, &t, &tm, zmp_mpc_ref_speed, 0.05), ZMP_OK);
    double worst = 0.0;
    for (int i = 0; i < 4; i++) {
        worst = fmax(worst, fabs(a.bd_mz[i] - b.bd_mz[i]) / fabs(a.bd_mz[i]));
        worst = fmax(worst, fabs(a.c[i] - b.c[i]) / (fabs(a.c[i]) + 1e-12));
    }
    worst = fmax(worst, fabs(a.e_mz - b.e_mz) / fabs(a.e_mz));
    ck_assert_double_eq_tol(a.arm, b.arm, 1e-15);
    ck_assert_double_lt(worst, 1e-5); /* Hermite between nodes 26.5 and 27 */
    for (int i = 0; i < ZMP_MPCB_REF_CASES; i++) {
        const double *in = zmp_mpcb_ref_in[i];
        zmp_mpc_result ra, rb;
        zmp_mpc_step_brake(&a, in, zmp_mpc_ref_bank, in[4], in[5], in[6], in[7], 1, &ra);
        zmp_mpc_step_brake(&b, in, zmp_mpc_ref_bank, in[4], in[5], in[6], in[7], 1, &rb);
        ck_assert_double_eq_tol(ra.delta, rb.delta, 2e-3 * DEG);
        ck_assert_double_eq_tol(ra.force, rb.force, 2.0);
    }
    ck_assert_int_eq(zmp_mpc_set_speed_mz(&b, &t, &tm, 80.0, 0.05), ZMP_E_OUT_OF_TABLE);
    zmp_mpc_release(&a);
    zmp_mpc_release(&b);
    zmp_table_free(&t);
    zmp_table_free(&tm);
}
END_TEST

START_TEST(falling_speed_against_the_constant_speed_prediction)
{
    /* The QP holds the speed over its horizon.  Braking lowers it by
     * |f|/m per second: play the QP's plan (steering and force per 20 ms
     * step) on the varying-speed stepper with the moment, once at constant
     * speed and once with the speed falling with the planned force, and
     * compare the yZMP the two predict over the horizon.  Hard braking
     * (rho_brake small, steering slow) makes the loss largest. */
    const zmp_vehicle v = gmc();
    zmp_mpc_config c = brake_steer_config(&v, 1e-3);
    c.max_rate *= 0.25;
    zmp_mpc m;
    ck_assert_int_eq(zmp_mpc_init(&m, &c), ZMP_OK);
    const double U0 = zmp_mpc_ref_speed;
    ck_assert_int_eq(zmp_mpc_set_vehicle(&m, &v, ZMP_MODEL_ROLL, U0), ZMP_OK);
    double worst = 0.0, worst_plan = 0.0, lost = 0.0;
    for (int i = 0; i < ZMP_MPCB_REF_CASES; i++) {
        const double *in = zmp_mpcb_ref_in[i];
        zmp_mpc_result r;
        ck_assert_int_eq(zmp_mpc_step_brake(&m, in, zmp_mpc_ref_bank, in[4], in[5], 0.0,
                                            c.brake_force_max, 0, &r),
                         ZMP_OK);
        if (r.status != ZMP_MPC_SOLVED)
            continue;
        double d[ZMP_MPC_N], f[ZMP_MPC_N];
        zmp_mpc_plan(&m, d, ZMP_MPC_N);
        zmp_mpc_plan_brake(&m, f, ZMP_MPC_N);
        zmp_stepper sc, sf;
        ck_assert_int_eq(zmp_stepper_init(&sc, &v, ZMP_MODEL_ROLL, c.dt, 0.0, U0), ZMP_OK);
        ck_assert_int_eq(zmp_stepper_add_yaw_moment(&sc), ZMP_OK);
        sf = sc;
        double xc[8] = { 0, in[0], in[1], in[2], in[3], 0 }, xf[8], xn[8];
        memcpy(xf, xc, sizeof xf);
        double U = U0, yc_max = 0.0;
        for (int k = 0; k <= c.horizon; k++) {
            const double u[2] = { d[k], zmp_mpc_ref_bank }, mz = f[k] * m.arm;
            double yc, yf, p;
            zmp_stepper_yzmp_mz(&sc, xc, u, mz, &yc, &p);
            zmp_stepper_yzmp_mz(&sf, xf, u, mz, &yf, &p);
            worst = fmax(worst, fabs(yf - yc));
            yc_max = fmax(yc_max, fabs(yc));
            zmp_stepper_step_mz(&sc, xc, u, mz, xn);
            memcpy(xc, xn, sizeof xn);
            zmp_stepper_step_mz(&sf, xf, u, mz, xn);
            memcpy(xf, xn, sizeof xn);
            U -= fabs(f[k]) / v.m * c.dt;
            ck_assert_int_eq(zmp_stepper_set_speed(&sf, U), ZMP_OK);
        }
        /* the stepper at constant speed is the QP's own prediction */
        worst_plan = fmax(worst_plan, fabs(yc_max - r.y_plan));
        lost = fmax(lost, U0 - U);
    }
    printf("brake+steer: a falling speed (up to %.3f m/s lost over the %.2f s horizon) departs "
           "from the constant-speed prediction by at most %.2e in normalised yZMP (the "
           "prediction itself reproduced within %.1e)\n",
           lost, c.horizon * c.dt, worst, worst_plan);
    ck_assert_double_gt(lost, 0.1);
    ck_assert_double_lt(worst_plan, 1e-6);
    ck_assert_double_lt(worst, 0.01); /* against y_max's margin of 0.1 */
    zmp_mpc_release(&m);
}
END_TEST

START_TEST(no_allocation_per_decision)
{
    zmp_mpc m;
    mpc_at_paper_speed(&m);
    const zmp_vehicle v = gmc();
    zmp_table t, tm;
    mpc_tables(&v, &t, &tm);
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
    /* brake+steer: the guard, the moment table, moving speed */
    zmp_mpc mb;
    mpcb_at_paper_speed(&mb);
    gc.strategy = ZMP_STRATEGY_BRAKE_STEER;
    ck_assert_int_eq(zmp_guard_init(&g, &gc), ZMP_OK);
    ck_assert_int_eq(zmp_guard_attach_mpc(&g, &mb), ZMP_OK);
    allocs = 0;
    solved = errors = 0;
    for (int i = 0; i < 200; i++) {
        const double *in = zmp_mpcb_ref_in[i % ZMP_MPCB_REF_CASES];
        errors += zmp_mpc_set_speed_mz(&mb, &t, &tm, 20.0 + 0.1 * i, 0.05) != ZMP_OK;
        const double steer = zmp_guard_command(&g, i * 0.01, in[5]);
        zmp_brake_request br;
        errors += zmp_guard_brake(&g, &v, i * 0.01, &br) != ZMP_OK;
        const zmp_guard_input gin = { 1.2, steer, in[5], in, zmp_mpc_ref_bank, br.mz / mb.arm };
        zmp_guard_out o;
        errors += zmp_guard_step_input(&g, i * 0.01, &gin, &o) != ZMP_OK;
        solved += g.mpc_last.iterations > 0;
    }
    const long n_alloc_b = allocs;
    ck_assert_int_eq(n_alloc_b, 0);
    ck_assert_int_eq(errors, 0);
    ck_assert_int_gt(solved, 100);
    zmp_mpc_release(&mb);
    zmp_table_free(&tm);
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

START_TEST(simulation_brake_steer_on_the_paper_case)
{
    /* brake+steer on the paper's case at the same horizon as mpc: no lift,
     * less steering against the driver (the brake does part of the work),
     * the force within the cap, braking bounded by brake_duration plus the
     * ramp down, and the speed lost what the force took (|f|/m) */
    const zmp_vehicle v = gmc();
    zmp_sim_config c;
    zmp_sim_config_default(&c);
    c.strategy = ZMP_STRATEGY_MPC;
    c.preview = 0.34;
    c.scn.dt = 0.01;
    zmp_sim_summary sm, sb;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &sm), ZMP_OK);
    c.strategy = ZMP_STRATEGY_BRAKE_STEER;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &sb), ZMP_OK);
    double cap;
    ck_assert_int_eq(zmp_brake_force_cap(&v, &cap), ZMP_OK);
    ck_assert_double_lt(sb.t_lift, 0.0);
    ck_assert_double_lt(sb.peak_now, 0.9 + 0.02);
    ck_assert_double_lt(sb.dev_rms, sm.dev_rms);
    ck_assert_double_gt(sb.speed_lost, 0.0);
    ck_assert_double_le(sb.speed_lost, sb.brake_peak / v.m * sb.t_brake + 1e-9);
    ck_assert_double_gt(sb.brake_peak, 0.0);
    ck_assert_double_le(sb.brake_peak, cap * (1 + 1e-12));
    /* the ramp down from the cap at cap / brake_tau takes brake_tau */
    ck_assert_double_le(sb.t_brake, c.brake_duration + c.brake_tau + 0.02);
    ck_assert_int_eq(sb.mpc_fallbacks, 0);
    ck_assert(sb.t_trigger == sm.t_trigger); /* the same take-over */
    printf("brake+steer on the paper's case: RMS deviation %.2f deg (mpc %.2f), peak force %.0f "
           "N, speed lost %.2f m/s\n",
           sb.dev_rms / DEG, sm.dev_rms / DEG, sb.brake_peak, sb.speed_lost);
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
    tcase_add_test(c, brake_qp_matches_dense_reference);
    tcase_add_test(c, brake_sign_lowers_the_threat);
    tcase_add_test(c, brake_bounds_hold_on_every_output);
    tcase_add_test(c, speed_mz_from_tables_equals_vehicle_model);
    tcase_add_test(c, falling_speed_against_the_constant_speed_prediction);
    tcase_add_test(c, driver_passes_when_safe);
    tcase_add_test(c, infeasible_falls_back_to_full_authority);
    tcase_add_test(c, fallback_steers_to_safety_without_direct_feedthrough);
    tcase_add_test(c, failed_init_releases_nothing);
    tcase_add_test(c, slots_and_bad_arguments);
    tcase_add_test(c, table_model_equals_vehicle_model);
    tcase_add_test(c, no_allocation_per_decision);
    tcase_add_test(c, simulation_prevents_the_paper_case);
    tcase_add_test(c, simulation_brake_steer_on_the_paper_case);
    tcase_add_test(c, series_runs_the_mpc);
    suite_add_tcase(s, c);
    return run_suite(s);
}
