/*
 * test_brake_steer.c - strategy brake+steer in the simulation and the
 * search (docs/braking.md): the MPC that also brakes one front wheel, run
 * through zmp_simulate and zmp_simulate_series with the yaw moment and the
 * falling speed of braking, and its minimum horizon.  The QP itself is
 * tests/unit/test_mpc.c's.
 */
#include "testutil.h"

#include <string.h>

#define DT 0.01
#define NMAX 2048

typedef struct trace {
    int n;
    double steer[NMAX], now[NMAX], speed[NMAX], force[NMAX];
    int side[NMAX], state[NMAX];
} trace;

static int keep(void *ctx, const zmp_sim_sample *s)
{
    trace *t = ctx;
    ck_assert_int_lt(t->n, NMAX);
    t->steer[t->n] = s->steer;
    t->now[t->n] = s->yzmp_now;
    t->speed[t->n] = s->speed;
    t->force[t->n] = s->brake_force;
    t->side[t->n] = s->brake_side;
    t->state[t->n] = s->state;
    t->n++;
    return 0;
}

/* The paper's case (-8.5 deg, 0.55 Hz, 26.8 m/s, 8 deg bank) at 10 ms, the
 * MPC's period, with strategy s and a horizon of h steps. */
static zmp_sim_config paper_case(zmp_strategy s, int h, zmp_mpc_config *mc)
{
    zmp_sim_config c;
    zmp_sim_config_default(&c);
    c.scn.dt = DT;
    c.strategy = s;
    zmp_mpc_config_default(mc);
    mc->horizon = h;
    mc->brake = s == ZMP_STRATEGY_BRAKE_STEER;
    c.mpc = mc;
    return c;
}

static double cap(const zmp_vehicle *v)
{
    double f;
    ck_assert_int_eq(zmp_brake_force_cap(v, &f), ZMP_OK);
    return f;
}

START_TEST(brake_steer_prevents_the_paper_case_with_less_steering)
{
    const zmp_vehicle v = gmc();
    zmp_mpc_config mb, ms;
    /* At the MPC's default horizon (17 steps, the paper's 0.33 s) both keep
     * the wheels down; with the brake the MPC steers less. */
    zmp_sim_summary ss, sb;
    zmp_sim_config c = paper_case(ZMP_STRATEGY_MPC, 17, &ms);
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &ss), ZMP_OK);
    c = paper_case(ZMP_STRATEGY_BRAKE_STEER, 17, &mb);
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &sb), ZMP_OK);
    printf("paper's case, 17 steps: peak mpc %.4f brake+steer %.4f; RMS deviation %.3f / "
           "%.3f deg, peak %.3f / %.3f deg; brake+steer brakes %.2f s, peak %.0f N, "
           "loses %.3f m/s\n",
           ss.peak_now, sb.peak_now, ss.dev_rms / DEG, sb.dev_rms / DEG, ss.dev_peak / DEG,
           sb.dev_peak / DEG, sb.t_brake, sb.brake_peak, sb.speed_lost);
    ck_assert_double_lt(ss.t_lift, 0.0);
    ck_assert_double_lt(sb.t_lift, 0.0);
    ck_assert_double_lt(sb.peak_now, 0.98);
    ck_assert_double_lt(sb.dev_rms, ss.dev_rms);
    ck_assert_double_lt(sb.dev_peak, ss.dev_peak);
    ck_assert_double_gt(sb.brake_peak, 0.0);
    ck_assert_double_gt(sb.speed_lost, 0.0);
    ck_assert(ss.speed_lost == 0.0 && ss.brake_peak == 0.0 && ss.t_brake == 0.0);

    /* A slow steering actuator (5 deg/s at the road wheels, a tenth of
     * NHTSA's rate): steering alone needs a longer horizon, and at
     * brake+steer's minimum it lifts a wheel; the brake keeps them down.
     * zmp_search_mpc_cell with brake = 1 asks zmp_search_horizon_cell's
     * question of brake+steer's default actuator. */
    zmp_search_result rs, rb, rb2;
    zmp_sim_summary at;
    c = paper_case(ZMP_STRATEGY_MPC, 1, &ms);
    ms.max_rate = 5.0 * DEG;
    ck_assert_int_eq(zmp_search_mpc_cell(&v, &c.scn, &c.driver, &ms, 0.98, &rs), ZMP_OK);
    c = paper_case(ZMP_STRATEGY_BRAKE_STEER, 1, &mb);
    mb.max_rate = ms.max_rate;
    ck_assert_int_eq(zmp_search_horizon_cell(&v, &c, 0.98, &rb, &at), ZMP_OK);
    ck_assert_int_eq(zmp_search_mpc_cell(&v, &c.scn, &c.driver, &mb, 0.98, &rb2), ZMP_OK);
    ck_assert_int_eq(rs.status, ZMP_SEARCH_FOUND);
    ck_assert_int_eq(rb.status, ZMP_SEARCH_FOUND);
    ck_assert(rb2.status == rb.status && rb2.min_preview == rb.min_preview &&
              rb2.peak_at_min_preview == rb.peak_at_min_preview);
    printf("paper's case, steering at 5 deg/s: minimum horizon mpc %.2f s, brake+steer %.2f s\n",
           rs.min_preview, rb.min_preview);
    ck_assert_double_lt(rb.min_preview, rs.min_preview);
    /* the definition: brake+steer's minimum passes with *at's run, one step
     * less does not; steering alone at that horizon lifts a wheel */
    const int h = (int)lround(rb.min_preview / mb.dt);
    ck_assert_int_gt(h, 1);
    mb.horizon = h;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &sb), ZMP_OK);
    ck_assert(sb.peak_now == rb.peak_at_min_preview && sb.speed_lost == at.speed_lost &&
              sb.brake_peak == at.brake_peak && sb.dev_rms == at.dev_rms && sb.speed_lost > 0.0);
    mb.horizon = h - 1;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &sb), ZMP_OK);
    ck_assert_double_ge(sb.peak_now, 0.98);
    c = paper_case(ZMP_STRATEGY_MPC, h, &ms);
    ms.max_rate = mb.max_rate;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &ss), ZMP_OK);
    ck_assert_double_ge(ss.t_lift, 0.0);
}
END_TEST

START_TEST(outputs_are_bounded)
{
    const zmp_vehicle v = gmc();
    zmp_mpc_config mc;
    zmp_sim_config c = paper_case(ZMP_STRATEGY_BRAKE_STEER, 10, &mc);
    c.brake_duration = 0.5; /* short enough to be reached */
    static trace tr;
    tr.n = 0;
    zmp_sim_summary s;
    ck_assert_int_eq(zmp_simulate(&v, &c, keep, &tr, &s), ZMP_OK);
    const double fmax_ = cap(&v), rate = fmax_ / c.brake_tau; /* the defaults' rule */
    double longest = 0.0, run = 0.0;
    for (int k = 0; k < tr.n; k++) {
        ck_assert_double_le(fabs(tr.steer[k]), mc.max_angle + 1e-12);
        ck_assert_double_le(tr.force[k], fmax_ * (1.0 + 1e-9));
        ck_assert(tr.force[k] >= 0.0 && (tr.force[k] > 0.0) == (tr.side[k] != 0));
        if (k > 0) {
            /* one decision per sample at 10 ms: each moves at most a
             * period's rate, the force signed (a change of wheel passes 0) */
            const double f0 = tr.side[k - 1] * tr.force[k - 1], f1 = tr.side[k] * tr.force[k];
            ck_assert_double_le(fabs(f1 - f0), rate * mc.period * (1.0 + 1e-6));
            if (tr.state[k] == ZMP_GUARD_MPC && tr.state[k - 1] == ZMP_GUARD_MPC)
                ck_assert_double_le(fabs(tr.steer[k] - tr.steer[k - 1]),
                                    mc.max_rate * mc.period * (1.0 + 1e-6));
        }
        run = tr.force[k] > 0.0 ? run + DT : 0.0;
        longest = fmax(longest, run);
    }
    printf("bounded: longest braking %.2f s (duration 0.5 s, ramp-down %.2f s), peak %.0f N of "
           "%.0f N\n",
           longest, c.brake_tau, s.brake_peak, fmax_);
    ck_assert_double_gt(s.t_brake, 0.0);
    /* the duration bound, then a ramp down at the rate from at most the cap */
    ck_assert_double_le(longest, c.brake_duration + c.brake_tau + 2.0 * DT);
}
END_TEST

START_TEST(speed_lost_is_the_integrated_force)
{
    const zmp_vehicle v = gmc();
    zmp_mpc_config mc;
    const zmp_sim_config c = paper_case(ZMP_STRATEGY_BRAKE_STEER, 10, &mc);
    static trace tr;
    tr.n = 0;
    zmp_sim_summary s;
    ck_assert_int_eq(zmp_simulate(&v, &c, keep, &tr, &s), ZMP_OK);
    double U = c.scn.speed, peak = 0.0, braking = 0.0;
    for (int k = 0; k < tr.n; k++) {
        ck_assert_double_eq_tol(tr.speed[k], U, 1e-9);
        U -= tr.force[k] / v.m * DT;
        peak = fmax(peak, tr.force[k]);
        braking += tr.force[k] > 0.0 ? DT : 0.0;
    }
    ck_assert_double_gt(s.speed_lost, 0.1);
    ck_assert_double_eq_tol(s.speed_lost, c.scn.speed - U, 1e-9);
    ck_assert(s.brake_peak == peak);
    ck_assert_double_eq_tol(s.t_brake, braking, 1e-9);
    /* the summary's other fields: steering intrusiveness and the MPC's */
    ck_assert_int_eq(s.samples, tr.n);
    ck_assert_int_gt(s.mpc_solves, 0);
    ck_assert_int_gt(s.mpc_iter_max, 0);
    ck_assert_double_ge(s.t_trigger, 0.0);
    ck_assert_double_gt(s.t_override, 0.0);
    ck_assert_double_ge(s.dev_peak, s.dev_rms);
    /* both wheels are told apart: the brake is the outer front wheel of
     * the turn, the one at +y while yZMP is positive (a turn to -y) */
    int first = 0;
    for (int k = 0; k < tr.n && !first; k++)
        first = tr.side[k];
    ck_assert_int_eq(first, 1);
}
END_TEST

START_TEST(series_at_constant_speed_is_the_profile_run)
{
    const zmp_vehicle v = gmc();
    zmp_mpc_config mc;
    const zmp_sim_config pc = paper_case(ZMP_STRATEGY_BRAKE_STEER, 10, &mc);
    static trace a, b;
    a.n = b.n = 0;
    zmp_sim_summary sa, sb;
    ck_assert_int_eq(zmp_simulate(&v, &pc, keep, &a, &sa), ZMP_OK);
    static zmp_input in[NMAX];
    for (int k = 0; k < a.n; k++) {
        in[k].steer = zmp_profile_eval(&pc.driver, k * DT);
        in[k].speed = pc.scn.speed;
        in[k].bank = pc.scn.bank;
    }
    zmp_series_config sc;
    zmp_series_config_default(&sc);
    sc.dt = DT;
    sc.preview = pc.preview;
    sc.guard.strategy = ZMP_STRATEGY_BRAKE_STEER;
    sc.mpc = &mc;
    ck_assert_int_eq(zmp_simulate_series(&v, &sc, in, a.n, keep, &b, &sb), ZMP_OK);
    ck_assert_int_eq(a.n, b.n);
    for (int k = 0; k < a.n; k++)
        ck_assert(a.steer[k] == b.steer[k] && a.now[k] == b.now[k] && a.force[k] == b.force[k] &&
                  a.speed[k] == b.speed[k]);
    ck_assert(sa.peak_now == sb.peak_now && sa.speed_lost == sb.speed_lost &&
              sa.mpc_solves == sb.mpc_solves);
    /* the braking's loss comes on top of the series' own speeds */
    ck_assert_double_gt(sb.speed_lost, 0.0);
    ck_assert_double_lt(b.speed[b.n - 1], pc.scn.speed - 0.5 * sb.speed_lost);
    /* and zmpd's variant, the driver held before each take-over, alike */
    zmp_sim_config ph = pc;
    ph.mpc_hold_driver = sc.mpc_hold_driver = 1;
    a.n = b.n = 0;
    ck_assert_int_eq(zmp_simulate(&v, &ph, keep, &a, &sa), ZMP_OK);
    ck_assert_int_eq(zmp_simulate_series(&v, &sc, in, a.n, keep, &b, &sb), ZMP_OK);
    for (int k = 0; k < a.n; k++)
        ck_assert(a.steer[k] == b.steer[k] && a.force[k] == b.force[k]);
    ck_assert(sa.peak_now == sb.peak_now && sa.dev_rms == sb.dev_rms);
}
END_TEST

START_TEST(held_driver_and_defaults)
{
    const zmp_vehicle v = gmc();
    zmp_mpc_config mc;
    zmp_sim_config c = paper_case(ZMP_STRATEGY_BRAKE_STEER, 10, &mc);
    zmp_sim_summary live, held, dflt;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &live), ZMP_OK);
    /* zmpd's target: the driver's steering before the take-over */
    c.mpc_hold_driver = 1;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &held), ZMP_OK);
    printf("held driver: peak %.4f (live %.4f), speed lost %.3f (live %.3f) m/s\n", held.peak_now,
           live.peak_now, held.speed_lost, live.speed_lost);
    ck_assert(held.t_trigger == live.t_trigger);
    ck_assert_double_lt(held.t_lift, 0.0);
    ck_assert(held.peak_now != live.peak_now || held.dev_rms != live.dev_rms);
    /* no MPC config: the defaults with the horizon of the preview, the brake
     * on; a config with the brake off is turned on by the strategy */
    c.mpc_hold_driver = 0;
    c.mpc = NULL;
    c.preview = 10 * mc.dt;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &dflt), ZMP_OK);
    ck_assert(dflt.peak_now == live.peak_now && dflt.speed_lost == live.speed_lost);
    mc.brake = 0;
    c.mpc = &mc;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &dflt), ZMP_OK);
    ck_assert(dflt.peak_now == live.peak_now);
    /* an explicit actuator: half the cap brakes at most half of it */
    mc.brake_force_max = 0.5 * cap(&v);
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &dflt), ZMP_OK);
    ck_assert_double_le(dflt.brake_peak, mc.brake_force_max * (1.0 + 1e-9));
    mc.brake_force_max = 0.0;
    c.brake_force_max = 0.25 * cap(&v);
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &dflt), ZMP_OK);
    ck_assert_double_le(dflt.brake_peak, c.brake_force_max * (1.0 + 1e-9));
    ck_assert_double_gt(dflt.brake_peak, 0.0);
    /* the MPC with the brake under strategy mpc is refused */
    c = paper_case(ZMP_STRATEGY_MPC, 10, &mc);
    mc.brake = 1;
    mc.brake_force_max = cap(&v);
    mc.brake_rate = mc.brake_force_max / 0.12;
    ck_assert_int_eq(zmp_simulate(&v, &c, NULL, NULL, &dflt), ZMP_E_INVAL);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("brake_steer");
    TCase *t = tcase_create("brake+steer");
    tcase_set_timeout(t, 120);
    tcase_add_test(t, brake_steer_prevents_the_paper_case_with_less_steering);
    tcase_add_test(t, outputs_are_bounded);
    tcase_add_test(t, speed_lost_is_the_integrated_force);
    tcase_add_test(t, series_at_constant_speed_is_the_profile_run);
    tcase_add_test(t, held_driver_and_defaults);
    suite_add_tcase(s, t);
    return run_suite(s);
}
