/*
 * test_guard.c - steering profiles (Eqs. 26-28, fishhook, sine with dwell)
 * and the intervention state machine shared by the simulation and zmpd.
 */
#include "testutil.h"

START_TEST(evasive_profile_eq26)
{
    zmp_profile p;
    zmp_profile_default(&p, ZMP_PROFILE_EVASIVE);
    const double A = p.amplitude, f = p.frequency;
    ck_assert_double_eq_tol(A, -8.5 * DEG, 1e-15);
    for (double t = 0.0; t < 3.0; t += 0.0137) {
        const double want =
            t <= 0.5 / f
                ? A / 2 * sin(2 * 3.14159265358979323846 * f * t - 3.14159265358979323846 / 2) +
                      A / 2
                : A;
        ck_assert_double_eq_tol(zmp_profile_eval(&p, t), want, 1e-14);
    }
    ck_assert_double_eq_tol(zmp_profile_end(&p), 0.5 / f, 1e-15);
    p.offset = 0.01; /* trim steering adds to the whole profile */
    ck_assert_double_eq_tol(zmp_profile_eval(&p, 10.0), A + 0.01, 1e-15);
}
END_TEST

START_TEST(halfcos_is_eq27_shape)
{
    /* Eq. 27 from the value at t*: A/2 sin(2 pi f tt + pi/2) + A/2 */
    const double A = -0.15, f = 0.55, ts = 0.7, D = 0.5 / f;
    for (double tt = 0.0; tt <= D; tt += 0.01)
        ck_assert_double_eq_tol(
            zmp_halfcos(A, 0.0, ts, D, ts + tt),
            A / 2 * sin(2 * 3.14159265358979323846 * f * tt + 3.14159265358979323846 / 2) + A / 2,
            1e-14);
    ck_assert_double_eq(zmp_halfcos(A, 0.0, ts, D, ts + D + 1), 0.0);
    ck_assert_double_eq(zmp_halfcos(A, 0.0, ts, D, ts - 1), A);
}
END_TEST

START_TEST(fishhook_and_sine_dwell)
{
    zmp_profile p;
    zmp_profile_default(&p, ZMP_PROFILE_FISHHOOK);
    p.amplitude = 6 * DEG;
    const double t1 = p.amplitude / p.rate;
    ck_assert_double_eq_tol(zmp_profile_eval(&p, t1 + 0.1), p.amplitude, 1e-12); /* dwell */
    const double t3 = t1 + p.dwell + 2 * t1;
    ck_assert_double_eq_tol(zmp_profile_eval(&p, t3 + 1.0), -p.amplitude, 1e-12); /* hold */
    ck_assert_double_eq(zmp_profile_eval(&p, zmp_profile_end(&p) + 0.01), 0.0);
    /* the ramps run at the configured rate */
    ck_assert_double_eq_tol((zmp_profile_eval(&p, t1 * 0.6) - zmp_profile_eval(&p, t1 * 0.4)) /
                                (0.2 * t1),
                            p.rate, 1e-9);

    zmp_profile_default(&p, ZMP_PROFILE_SINE_DWELL);
    p.amplitude = 5 * DEG;
    const double f = p.frequency; /* 0.7 Hz */
    ck_assert_double_eq_tol(f, 0.7, 1e-15);
    ck_assert_double_eq_tol(zmp_profile_eval(&p, 0.25 / f), p.amplitude, 1e-12);
    ck_assert_double_eq_tol(zmp_profile_eval(&p, 0.75 / f + 0.25), -p.amplitude, 1e-12);
    ck_assert_double_eq_tol(zmp_profile_eval(&p, 1.0 / f + 0.5 - 1e-9), 0.0, 1e-6);
    ck_assert_double_eq(zmp_profile_eval(&p, 5.0), 0.0);
}
END_TEST

static zmp_guard make(zmp_strategy s, int latch)
{
    zmp_guard_config c;
    zmp_guard_config_default(&c);
    c.strategy = s;
    c.duration = 1.0;
    c.latch = latch;
    c.counter_amplitude = 0.2;
    zmp_guard g;
    ck_assert_int_eq(zmp_guard_init(&g, &c), ZMP_OK);
    return g;
}

START_TEST(return_strategy)
{
    zmp_guard g = make(ZMP_STRATEGY_RETURN, 1);
    zmp_guard_out o;
    zmp_guard_step(&g, 0.0, 0.5, -0.1, &o);
    ck_assert_int_eq(o.state, ZMP_GUARD_DRIVER);
    ck_assert(!o.active && !o.warning && !o.triggered);
    ck_assert_double_eq(zmp_guard_command(&g, 0.0, -0.1), -0.1); /* driver */
    zmp_guard_step(&g, 0.1, 0.85, -0.12, &o);
    ck_assert(o.warning && !o.active);
    zmp_guard_step(&g, 0.2, 1.0, -0.15, &o); /* |yp| >= 1: trigger */
    ck_assert(o.triggered && o.active);
    ck_assert_int_eq(o.state, ZMP_GUARD_RETURNING);
    ck_assert_double_eq_tol(g.t_trigger, 0.2, 1e-15);
    /* half-cosine from the steering at t* to rest, driver ignored */
    ck_assert_double_eq_tol(zmp_guard_command(&g, 0.7, -0.5), -0.075, 1e-12);
    /* Inside the return (0.2 to 1.2 s), past the threshold again: the
     * correction under way is not restarted. */
    zmp_guard_step(&g, 0.9, 1.5, -0.01, &o);
    ck_assert(!o.triggered);
    ck_assert_int_eq(o.state, ZMP_GUARD_RETURNING);
    ck_assert_double_eq_tol(g.t_trigger, 0.2, 1e-15);
    ck_assert_int_eq(g.corrections, 1);
    zmp_guard_step(&g, 1.2 + 1e-9, 0.2, 0.0, &o);
    ck_assert_int_eq(o.state, ZMP_GUARD_HOLD); /* latched at rest */
    ck_assert_double_eq(zmp_guard_command(&g, 5.0, -0.3), 0.0);
    ck_assert_int_eq(g.corrections, 1);
}
END_TEST

START_TEST(return_hands_back_without_latch)
{
    zmp_guard g = make(ZMP_STRATEGY_RETURN, 0);
    zmp_guard_out o;
    zmp_guard_step(&g, 0.0, -1.2, 0.1, &o);
    ck_assert(o.triggered);
    zmp_guard_step(&g, 1.01, 0.0, 0.0, &o);
    ck_assert_int_eq(o.state, ZMP_GUARD_DRIVER);
    ck_assert_double_eq(zmp_guard_command(&g, 1.02, 0.05), 0.05);
    zmp_guard_step(&g, 1.5, 1.1, 0.05, &o); /* re-armed */
    ck_assert(o.triggered);
    ck_assert_int_eq(g.corrections, 2);
}
END_TEST

START_TEST(counter_strategy_eq28)
{
    zmp_guard g = make(ZMP_STRATEGY_COUNTER, 1);
    zmp_guard_out o;
    zmp_guard_step(&g, 1.0, 1.05, -0.15, &o); /* t*: to the opposite amplitude */
    ck_assert_int_eq(o.state, ZMP_GUARD_COUNTERING);
    ck_assert_double_eq_tol(zmp_guard_command(&g, 1.5, 0), (-0.15 + 0.2) / 2, 1e-12);
    ck_assert_double_eq_tol(zmp_guard_command(&g, 3.0, 0), 0.2, 1e-12); /* holds -A */
    zmp_guard_step(&g, 2.5, 1.3, 0.2, &o);                              /* same side: not t** */
    ck_assert(!o.triggered);
    ck_assert_double_eq_tol(zmp_guard_command(&g, 10.0, 0), 0.2, 1e-12); /* latched: holds */
    zmp_guard_step(&g, 3.0, -1.0, 0.2, &o);                              /* t**: the other side */
    ck_assert(o.triggered);
    ck_assert_int_eq(o.state, ZMP_GUARD_RETURNING);
    ck_assert_double_eq_tol(zmp_guard_command(&g, 3.5, 0), 0.1, 1e-12);
    zmp_guard_step(&g, 4.0, 0.0, 0.0, &o);
    ck_assert_int_eq(o.state, ZMP_GUARD_HOLD);
    ck_assert_int_eq(g.corrections, 2);
}
END_TEST

START_TEST(counter_only_skips_eq28b)
{
    zmp_guard g = make(ZMP_STRATEGY_COUNTER_ONLY, 1);
    zmp_guard_out o;
    zmp_guard_step(&g, 1.0, 1.05, -0.15, &o);
    ck_assert_int_eq(o.state, ZMP_GUARD_COUNTERING);
    zmp_guard_step(&g, 3.0, -1.5, 0.2, &o); /* the other side: no 28b */
    ck_assert(!o.triggered);
    ck_assert_int_eq(o.state, ZMP_GUARD_COUNTERING);
    ck_assert_double_eq_tol(zmp_guard_command(&g, 10.0, 0), 0.2, 1e-12);
}
END_TEST

START_TEST(counter_times_out_on_a_bus)
{
    zmp_guard g = make(ZMP_STRATEGY_COUNTER, 0);
    zmp_guard_out o;
    zmp_guard_step(&g, 0.0, 1.05, -0.15, &o);
    zmp_guard_step(&g, 1.9, 0.3, 0.2, &o);
    ck_assert_int_eq(o.state, ZMP_GUARD_COUNTERING);
    zmp_guard_step(&g, 2.0, 0.3, 0.2, &o); /* 2 durations, no threat: return */
    ck_assert_int_eq(o.state, ZMP_GUARD_RETURNING);
    zmp_guard_step(&g, 3.0, 0.0, 0.0, &o);
    ck_assert_int_eq(o.state, ZMP_GUARD_DRIVER);
}
END_TEST

START_TEST(none_strategy_and_reset)
{
    zmp_guard g = make(ZMP_STRATEGY_NONE, 0);
    zmp_guard_out o;
    zmp_guard_step(&g, 0.0, 3.0, 0.1, &o);
    ck_assert(!o.active && o.warning && !o.triggered);
    g = make(ZMP_STRATEGY_RETURN, 0);
    zmp_guard_step(&g, 0.0, 3.0, 0.1, &o);
    ck_assert(o.active);
    zmp_guard_reset(&g);
    ck_assert_double_eq(zmp_guard_command(&g, 0.1, 0.3), 0.3);
    ck_assert_int_eq(zmp_guard_step(&g, 0.2, NAN, 0.0, &o), ZMP_E_INVAL);
    zmp_guard_config c;
    zmp_guard_config_default(&c);
    c.duration = 0.0;
    ck_assert_int_eq(zmp_guard_init(&g, &c), ZMP_E_INVAL);
}
END_TEST

/* ---- the brake strategy ---------------------------------------------------- */
static zmp_guard make_brake(double force_max)
{
    zmp_guard_config c;
    zmp_guard_config_default(&c);
    c.strategy = ZMP_STRATEGY_BRAKE;
    c.brake_force_max = force_max;
    zmp_guard g;
    ck_assert_int_eq(zmp_guard_init(&g, &c), ZMP_OK);
    return g;
}

static zmp_brake_request brake_at(const zmp_guard *g, const zmp_vehicle *v, double t)
{
    zmp_brake_request r;
    ck_assert_int_eq(zmp_guard_brake(g, v, t, &r), ZMP_OK);
    ck_assert(r.force >= 0.0 && r.ax >= 0.0);
    return r;
}

START_TEST(brake_builds_up_holds_and_releases)
{
    const zmp_vehicle v = gmc();
    zmp_guard g = make_brake(6000.0);
    const double tau = g.cfg.brake_tau, F = 6000.0;
    ck_assert_double_eq(tau, 0.12);
    zmp_guard_out o;
    ck_assert_int_eq(zmp_guard_step(&g, 0.0, 0.9, -0.1, &o), ZMP_OK);
    ck_assert_int_eq(o.state, ZMP_GUARD_DRIVER);
    ck_assert(!o.active && o.warning && !o.triggered);
    zmp_brake_request r = brake_at(&g, &v, 0.0);
    ck_assert(r.force == 0.0 && r.side == 0 && r.mz == 0.0 && r.ax == 0.0);

    zmp_guard_step(&g, 0.2, 1.1, -0.1, &o); /* trigger */
    ck_assert(o.triggered && o.active);
    ck_assert_int_eq(o.state, ZMP_GUARD_BRAKING);
    ck_assert_double_eq_tol(g.t_trigger, 0.2, 1e-15);
    ck_assert_double_eq(zmp_guard_command(&g, 0.3, -0.1), -0.1); /* the driver steers */
    /* first-order build-up at the actuator's time constant, to the limit */
    ck_assert_double_eq(brake_at(&g, &v, 0.2).force, 0.0);
    for (double dt = 0.01; dt < 1.0; dt += 0.07) {
        r = brake_at(&g, &v, 0.2 + dt);
        ck_assert_double_eq_tol(r.force, F * (1.0 - exp(-dt / tau)), 1e-9);
        ck_assert(r.force < F);
    }
    r = brake_at(&g, &v, 0.2 + tau);
    ck_assert_double_eq_tol(r.force, F * (1.0 - exp(-1.0)), 1e-9);
    /* positive previewed yZMP: a turn towards -y, the front wheel at +y */
    ck_assert_int_eq(r.side, 1);
    ck_assert_double_eq_tol(r.mz, r.force * v.t_r / 2.0, 1e-9);
    ck_assert_double_eq_tol(r.ax, r.force / v.m, 1e-12);
    ck_assert_double_eq_tol(brake_at(&g, &v, 2.0).force, F, 1e-6 * F);

    /* held while |previewed| >= warn, even below the threshold */
    zmp_guard_step(&g, 1.0, 0.85, -0.1, &o);
    ck_assert(o.active && !o.triggered);
    ck_assert_int_eq(o.state, ZMP_GUARD_BRAKING);
    /* released below warn, at the actuator's rate, from where it was */
    const double f_rel = brake_at(&g, &v, 1.5).force;
    zmp_guard_step(&g, 1.5, 0.5, -0.1, &o);
    ck_assert_int_eq(o.state, ZMP_GUARD_BRAKE_RELEASE);
    ck_assert(o.active);
    ck_assert_double_eq_tol(brake_at(&g, &v, 1.5).force, f_rel, 1e-9);
    ck_assert_double_eq_tol(brake_at(&g, &v, 1.5 + tau).force, f_rel * exp(-1.0), 1e-9);
    ck_assert_int_eq(brake_at(&g, &v, 1.5 + tau).side, 1);
    /* ended, exactly zero, after ZMP_BRAKE_RELEASE_TAUS time constants */
    const double t_end = 1.5 + ZMP_BRAKE_RELEASE_TAUS * tau;
    zmp_guard_step(&g, t_end - 0.01, 0.5, -0.1, &o);
    ck_assert_int_eq(o.state, ZMP_GUARD_BRAKE_RELEASE);
    zmp_guard_step(&g, t_end, 0.5, -0.1, &o);
    ck_assert_int_eq(o.state, ZMP_GUARD_DRIVER);
    ck_assert(!o.active);
    r = brake_at(&g, &v, t_end);
    ck_assert(r.force == 0.0 && r.side == 0 && r.mz == 0.0);
    ck_assert_int_eq(g.corrections, 1);
}
END_TEST

START_TEST(brake_side_from_the_previewed_sign)
{
    const zmp_vehicle v = gmc();
    zmp_guard g = make_brake(5000.0);
    zmp_guard_out o;
    zmp_guard_step(&g, 0.0, -1.3, 0.1, &o); /* a turn towards +y: the wheel at -y */
    ck_assert(o.triggered);
    const zmp_brake_request r = brake_at(&g, &v, 0.5);
    ck_assert_int_eq(r.side, -1);
    ck_assert(r.mz < 0.0);
    ck_assert_double_eq_tol(r.mz, -r.force * v.t_r / 2.0, 1e-9);

    /* The sign against the model: in a steady right turn (delta > 0, r > 0)
     * yZMP is negative, and the moment the guard asks for lowers |yZMP|. */
    zmp_model m, mm;
    ck_assert_int_eq(zmp_model_build(&v, ZMP_MODEL_ROLL, 26.8, &m), ZMP_OK);
    ck_assert_int_eq(zmp_model_yaw_moment(&v, &m, &mm), ZMP_OK);
    const double u[ZMP_NU] = { 2.0 * DEG, 0.0 }, um[ZMP_NU] = { 0.0, r.mz };
    double x[ZMP_NX_MAX], xm[ZMP_NX_MAX], y, ym;
    ck_assert_int_eq(zmp_model_steady(&m, u, x), ZMP_OK);
    ck_assert_int_eq(zmp_model_steady(&mm, um, xm), ZMP_OK);
    zmp_yzmp_now(&m, x, u, &y);
    zmp_yzmp_now(&mm, xm, um, &ym);
    ck_assert(x[ZMP_X_R] > 0.0 && y < 0.0);
    ck_assert(ym > 0.0 && xm[ZMP_X_R] < 0.0); /* opposes both */
}
END_TEST

START_TEST(brake_duration_bound)
{
    const zmp_vehicle v = gmc();
    zmp_guard g = make_brake(0.0);
    const double D = g.cfg.brake_duration, tau = g.cfg.brake_tau;
    zmp_guard_out o;
    double t = 0.0;
    for (; t < D - 1e-9; t += 0.01) {
        zmp_guard_step(&g, t, 1.5, 0.0, &o);
        ck_assert_int_eq(o.state, ZMP_GUARD_BRAKING);
    }
    zmp_guard_step(&g, D, 1.5, 0.0, &o); /* still threatened: released anyway */
    ck_assert_int_eq(o.state, ZMP_GUARD_BRAKE_RELEASE);
    for (t = D + 0.01; t < D + 3.0; t += 0.01) { /* and not re-applied */
        zmp_guard_step(&g, t, 1.5, 0.0, &o);
        ck_assert(!o.triggered && o.state != ZMP_GUARD_BRAKING);
    }
    ck_assert_int_eq(o.state, ZMP_GUARD_DRIVER);
    ck_assert_double_eq(brake_at(&g, &v, t).force, 0.0);
    ck_assert(D + ZMP_BRAKE_RELEASE_TAUS * tau < D + 3.0);
    zmp_guard_step(&g, t, 0.5, 0.0, &o); /* below warn: re-armed */
    zmp_guard_step(&g, t + 0.01, 1.5, 0.0, &o);
    ck_assert(o.triggered);
    ck_assert_int_eq(g.corrections, 2);
}
END_TEST

START_TEST(brake_reapplied_continuously_and_default_cap)
{
    const zmp_vehicle v = gmc();
    zmp_guard g = make_brake(0.0);
    const double cap = ZMP_BRAKE_MU * v.m * v.g * v.b / (2.0 * (v.a + v.b));
    zmp_guard_out o;
    zmp_guard_step(&g, 0.0, 1.2, 0.0, &o);
    ck_assert_double_eq_tol(brake_at(&g, &v, 3.0).force, cap, 1e-6 * cap);
    /* the one formula, public for brake+steer's callers: 8.1 kN here */
    double pub;
    ck_assert_int_eq(zmp_brake_force_cap(&v, &pub), ZMP_OK);
    ck_assert_double_eq(pub, cap);
    ck_assert(pub > 8.0e3 && pub < 8.2e3);
    zmp_vehicle bad = v;
    bad.m = NAN;
    ck_assert_int_eq(zmp_brake_force_cap(&bad, &pub), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_brake_force_cap(NULL, &pub), ZMP_E_INVAL);
    zmp_guard_step(&g, 0.3, 0.2, 0.0, &o); /* release from ~92 % */
    const double before = brake_at(&g, &v, 0.35).force;
    zmp_guard_step(&g, 0.35, 1.2, 0.0, &o); /* the same wheel again: from there */
    ck_assert(o.triggered);
    ck_assert_int_eq(o.state, ZMP_GUARD_BRAKING);
    ck_assert_double_eq_tol(brake_at(&g, &v, 0.35).force, before, 1e-9);
    ck_assert(brake_at(&g, &v, 0.4).force > before);
    /* the other wheel starts from zero */
    zmp_guard_step(&g, 0.5, 0.2, 0.0, &o);
    zmp_guard_step(&g, 0.55, -1.2, 0.0, &o);
    ck_assert(o.triggered);
    ck_assert_double_eq(brake_at(&g, &v, 0.55).force, 0.0);
    ck_assert_int_eq(brake_at(&g, &v, 0.6).side, -1);
    /* a reset drops the request */
    zmp_guard_reset(&g);
    ck_assert_double_eq(brake_at(&g, &v, 0.6).force, 0.0);
}
END_TEST

START_TEST(brake_none_for_steering_strategies_and_bad_configs)
{
    const zmp_vehicle v = gmc();
    zmp_guard g = make(ZMP_STRATEGY_RETURN, 1);
    zmp_guard_out o;
    zmp_guard_step(&g, 0.0, 1.5, 0.1, &o);
    ck_assert(o.active);
    const zmp_brake_request r = brake_at(&g, &v, 0.5);
    ck_assert(r.force == 0.0 && r.side == 0 && r.mz == 0.0 && r.ax == 0.0);
    ck_assert_int_eq(zmp_guard_brake(NULL, &v, 0.0, &(zmp_brake_request){ 0 }), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_guard_brake(&g, &v, NAN, &(zmp_brake_request){ 0 }), ZMP_E_INVAL);

    zmp_guard_config c;
    zmp_guard_config_default(&c);
    ck_assert(c.brake_force_max == 0.0 && c.brake_tau > 0.0 && c.brake_duration > 0.0);
    c.strategy = (zmp_strategy)(ZMP_STRATEGY_BRAKE_STEER + 1);
    ck_assert_int_eq(zmp_guard_init(&g, &c), ZMP_E_INVAL);
    const double bad[] = { 0.0, -1.0, NAN, INFINITY };
    for (int i = 0; i < 8; i++) { /* brake's actuator, and brake+steer's */
        c.strategy = i < 4 ? ZMP_STRATEGY_BRAKE : ZMP_STRATEGY_BRAKE_STEER;
        zmp_guard_config b = c;
        b.brake_tau = bad[i % 4];
        ck_assert_int_eq(zmp_guard_init(&g, &b), ZMP_E_INVAL);
        b = c;
        b.brake_duration = bad[i % 4];
        ck_assert_int_eq(zmp_guard_init(&g, &b), ZMP_E_INVAL);
        b = c;
        b.brake_force_max = i % 4 ? bad[i % 4] : -0.5;
        ck_assert_int_eq(zmp_guard_init(&g, &b), ZMP_E_INVAL);
    }
    ck_assert_int_eq(zmp_guard_init(&g, &c), ZMP_OK);
}
END_TEST

START_TEST(strategy_names_one_table)
{
    static const char *const names[] = { "none", "return", "counter",    "counter-only",
                                         "mpc",  "brake",  "brake+steer" };
    for (int i = 0; i < 7; i++) {
        zmp_strategy s = ZMP_STRATEGY_NONE;
        ck_assert_int_eq(zmp_strategy_parse(names[i], &s), ZMP_OK);
        ck_assert_int_eq(s, i);
        ck_assert_str_eq(zmp_strategy_name(s), names[i]);
    }
    ck_assert_int_eq(ZMP_STRATEGY_BRAKE, 5);
    ck_assert_int_eq(ZMP_STRATEGY_BRAKE_STEER, 6);
    zmp_strategy s = ZMP_STRATEGY_MPC;
    ck_assert_int_eq(zmp_strategy_parse("brakes", &s), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_strategy_parse("", &s), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_strategy_parse(NULL, &s), ZMP_E_INVAL);
    ck_assert_int_eq(s, ZMP_STRATEGY_MPC);
    ck_assert_str_eq(zmp_strategy_name((zmp_strategy)7), "?");
    ck_assert_str_eq(zmp_strategy_name((zmp_strategy)-1), "?");
}
END_TEST

/* ---- brake+steer: the two-input MPC behind the guard ---------------------- */
static void brake_steer_mpc(const zmp_vehicle *v, zmp_mpc *m)
{
    zmp_mpc_config c = brake_steer_config(v, 1e-3);
    c.max_rate = 1e-9; /* the steering cannot help: the brake must */
    ck_assert_int_eq(zmp_mpc_init(m, &c), ZMP_OK);
    ck_assert_int_eq(zmp_mpc_set_vehicle(m, v, ZMP_MODEL_ROLL, 26.8), ZMP_OK);
}

START_TEST(brake_steer_attach_and_refusals)
{
    const zmp_vehicle v = gmc();
    zmp_guard_config c;
    zmp_guard_config_default(&c);
    c.strategy = ZMP_STRATEGY_BRAKE_STEER;
    zmp_guard g, gm;
    ck_assert_int_eq(zmp_guard_init(&g, &c), ZMP_OK);
    c.brake_tau = 0.0; /* its brake settings are checked as for brake */
    ck_assert_int_eq(zmp_guard_init(&gm, &c), ZMP_E_INVAL);
    zmp_guard_config_default(&c);
    c.strategy = ZMP_STRATEGY_MPC;
    ck_assert_int_eq(zmp_guard_init(&gm, &c), ZMP_OK);
    zmp_mpc mb, ms;
    brake_steer_mpc(&v, &mb);
    zmp_mpc_config sc;
    zmp_mpc_config_default(&sc);
    ck_assert_int_eq(zmp_mpc_init(&ms, &sc), ZMP_OK);
    /* each strategy takes its own family of MPC */
    ck_assert_int_eq(zmp_guard_attach_mpc(&g, &ms), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_guard_attach_mpc(&gm, &mb), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_guard_attach_mpc(&g, &mb), ZMP_OK);
    ck_assert_int_eq(zmp_guard_attach_mpc(&gm, &ms), ZMP_OK);
    zmp_guard_out o;
    ck_assert_int_eq(zmp_guard_step(&g, 0.0, 1.2, 0.0, &o), ZMP_E_INVAL); /* needs the state */
    const double x[4] = { 0 };
    const zmp_guard_input bad = { 0.0, 0.0, 0.0, x, 0.0, NAN };
    ck_assert_int_eq(zmp_guard_step_input(&g, 0.0, &bad, &o), ZMP_E_INVAL);
    /* nothing braked yet: no request */
    zmp_brake_request r;
    ck_assert_int_eq(zmp_guard_brake(&g, &v, 0.0, &r), ZMP_OK);
    ck_assert(r.force == 0.0 && r.side == 0 && r.mz == 0.0);
    zmp_mpc_release(&mb);
    zmp_mpc_release(&ms);
}
END_TEST

START_TEST(brake_steer_builds_up_and_ramps_down_after_its_duration)
{
    /* A threat the steering cannot answer (its rate ~0): the guard takes
     * over, the MPC's signed force builds up at most at its rate per
     * decision, the request is that force (side, mz = f T_r/2, ax = |f|/m),
     * and after brake_duration of braking the cap is 0: the force ramps
     * down at the full rate to 0 while the override goes on. */
    const zmp_vehicle v = gmc();
    zmp_mpc m;
    brake_steer_mpc(&v, &m);
    zmp_guard_config c;
    zmp_guard_config_default(&c);
    c.strategy = ZMP_STRATEGY_BRAKE_STEER;
    c.brake_duration = 0.2;
    zmp_guard g;
    ck_assert_int_eq(zmp_guard_init(&g, &c), ZMP_OK);
    ck_assert_int_eq(zmp_guard_attach_mpc(&g, &m), ZMP_OK);
    const double fs = m.cfg.brake_rate * m.cfg.period;
    double x[4], drv, prev = 0.0, peak = 0.0;
    steady_turn(&v, 26.8, 0.97, x, &drv); /* yZMP +0.97: brake the wheel at +y */
    int took_over = 0, fell_back = 0, up = 1, zero_at = -1;
    for (int i = 0; i < 80; i++) {
        const double t = 0.01 * i;
        zmp_brake_request r;
        ck_assert_int_eq(zmp_guard_brake(&g, &v, t, &r), ZMP_OK);
        const double f = r.side * r.force; /* the force in effect, fed back */
        ck_assert_double_eq_tol(r.mz, f * 0.5 * v.t_r, 1e-9);
        ck_assert_double_eq_tol(r.ax, fabs(f) / v.m, 1e-12);
        const zmp_guard_input in = { 0.97, zmp_guard_command(&g, t, drv), drv, x, 0.0, f };
        zmp_guard_out o;
        ck_assert_int_eq(zmp_guard_step_input(&g, t, &in, &o), ZMP_OK);
        took_over += o.triggered;
        fell_back += o.infeasible;
        ck_assert_int_eq(o.state, ZMP_GUARD_MPC);
        ck_assert(o.active);
        const double fn = g.mpc_force;
        ck_assert_double_le(fabs(fn - f), fs * (1 + 1e-12));
        ck_assert_double_le(fabs(fn), m.cfg.brake_force_max);
        if (t < c.brake_duration - 1e-9) {
            ck_assert_double_ge(fn, 0.0); /* toward the side that lowers it */
        } else {
            if (up)
                peak = prev;
            up = 0;
            ck_assert_double_le(fabs(fn), fmax(fabs(f) - fs, 0.0) + 1e-9); /* ramp down */
            if (fn == 0.0 && zero_at < 0)
                zero_at = i;
        }
        prev = fn;
    }
    ck_assert_int_eq(took_over, 1);
    ck_assert_int_gt(fell_back, 0); /* at first the build-up cannot keep up */
    ck_assert_double_gt(peak, 0.5 * m.cfg.brake_force_max);
    /* down from the peak at the full rate: ceil(peak / fs) decisions */
    ck_assert_int_ge(zero_at, 20);
    ck_assert_int_le(zero_at, 20 + (int)ceil(peak / fs) + 1);
    ck_assert_double_eq(g.mpc_force, 0.0);
    zmp_guard_reset(&g);
    zmp_brake_request r;
    ck_assert_int_eq(zmp_guard_brake(&g, &v, 1.0, &r), ZMP_OK);
    ck_assert_double_eq(r.force, 0.0);
    ck_assert_double_eq(g.mpc_brake_t0, -1.0);
    zmp_mpc_release(&m);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("guard");
    TCase *p = tcase_create("profiles");
    tcase_add_test(p, evasive_profile_eq26);
    tcase_add_test(p, halfcos_is_eq27_shape);
    tcase_add_test(p, fishhook_and_sine_dwell);
    suite_add_tcase(s, p);
    TCase *g = tcase_create("guard");
    tcase_add_test(g, return_strategy);
    tcase_add_test(g, return_hands_back_without_latch);
    tcase_add_test(g, counter_strategy_eq28);
    tcase_add_test(g, counter_only_skips_eq28b);
    tcase_add_test(g, counter_times_out_on_a_bus);
    tcase_add_test(g, none_strategy_and_reset);
    tcase_add_test(g, brake_builds_up_holds_and_releases);
    tcase_add_test(g, brake_side_from_the_previewed_sign);
    tcase_add_test(g, brake_duration_bound);
    tcase_add_test(g, brake_reapplied_continuously_and_default_cap);
    tcase_add_test(g, brake_none_for_steering_strategies_and_bad_configs);
    tcase_add_test(g, strategy_names_one_table);
    tcase_add_test(g, brake_steer_attach_and_refusals);
    tcase_add_test(g, brake_steer_builds_up_and_ramps_down_after_its_duration);
    suite_add_tcase(s, g);
    return run_suite(s);
}
