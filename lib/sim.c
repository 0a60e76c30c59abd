/*
 * sim.c - time simulation of a manoeuvre on the linear model, exact
 * zero-order hold at dt, with the guard in the loop (paper section 4).
 */
#include "internal.h"

#include <math.h>
#include <string.h>

void zmp_scenario_default(zmp_scenario *s)
{
    s->kind = ZMP_MODEL_ROLL;
    s->speed = 26.8;                /* 60 mph */
    s->bank = 8.0 * ZMP_PI / 180.0; /* 14 % superelevation */
    s->dt = 1e-3;
    s->duration = 0.0;
    s->initial = ZMP_INITIAL_ZERO;
}

void zmp_sim_config_default(zmp_sim_config *c)
{
    zmp_scenario_default(&c->scn);
    zmp_profile_default(&c->driver, ZMP_PROFILE_EVASIVE);
    c->strategy = ZMP_STRATEGY_RETURN;
    c->preview = 0.33;
    c->threshold = 1.0;
    c->correction_duration = 0.0;
    c->mpc = NULL;
    c->mpc_hold_driver = 0;
    zmp_guard_config gc;
    zmp_guard_config_default(&gc);
    c->brake_force_max = gc.brake_force_max;
    c->brake_tau = gc.brake_tau;
    c->brake_duration = gc.brake_duration;
}

double zmp_correction_duration(const zmp_profile *p, double configured)
{
    if (configured > 0.0)
        return configured;
    /* Eqs. (27)-(28) run "at the same frequency" as the driver's input. */
    return p->frequency > 0.0 ? 0.5 / p->frequency : 0.5;
}

double zmp_run_duration(const zmp_scenario *s, const zmp_profile *p, double correction)
{
    if (s->duration > 0.0)
        return s->duration;
    /* The driver's input, up to two half-cosines of correction (#2), and
     * 3 s for the slowest mode (yaw/lateral, ~0.4 s) to settle. */
    return zmp_profile_end(p) + 2.0 * correction + 3.0;
}

int zmp_scenario_initial(const zmp_model *m, const zmp_scenario *s, double x0[ZMP_NX_MAX],
                         double *delta0)
{
    memset(x0, 0, sizeof(double) * ZMP_NX_MAX);
    *delta0 = 0.0;
    if (s->initial == ZMP_INITIAL_TRIM)
        return zmp_model_trim(m, s->bank, x0, delta0);
    return s->initial == ZMP_INITIAL_ZERO ? ZMP_OK : ZMP_E_INVAL;
}

/* Where a run's driver input comes from: a profile at constant speed and
 * bank, or a sampled series. */
typedef struct source {
    const zmp_profile *driver; /* profile runs */
    double speed, bank;
    const zmp_input *in; /* series runs */
} source;

static zmp_input input_at(const source *src, long k, double t)
{
    if (src->in)
        return src->in[k];
    const zmp_input u = { zmp_profile_eval(src->driver, t), src->speed, src->bank };
    return u;
}

/* What a strategy adds to the run: the MPC's decisions (mpc and
 * brake+steer) and the brake's yaw moment and deceleration (brake and
 * brake+steer, docs/braking.md).  brake+steer is the union of the two. */
static int decides_by_mpc(zmp_strategy s)
{
    return s == ZMP_STRATEGY_MPC || s == ZMP_STRATEGY_BRAKE_STEER;
}

static int brakes(zmp_strategy s)
{
    return s == ZMP_STRATEGY_BRAKE || s == ZMP_STRATEGY_BRAKE_STEER;
}

/* The MPC of a run: its solver and its model, which follows the speed as
 * zmpd's does (refactored past MPC_SPEED_TOL; a simulation may build its
 * model from the vehicle, zmpd interpolates a table). */
#define MPC_SPEED_TOL 0.05
typedef struct sim_mpc {
    zmp_mpc mpc;
    const zmp_vehicle *v;
    zmp_model_kind kind;
    int idx[ZMP_NR_MAX], nr;
} sim_mpc;

/* brake+steer: the brake is a decision variable, its actuator the guard's
 * where the MPC's config leaves it 0: the force limit (gc's, else the
 * vehicle's cap) and the rate that reaches it in one time constant. */
static int brake_steer_config(const zmp_vehicle *v, const zmp_guard_config *gc, zmp_mpc_config *mc)
{
    mc->brake = 1;
    if (mc->brake_force_max == 0.0) {
        int rc = ZMP_OK;
        if (gc->brake_force_max > 0.0)
            mc->brake_force_max = gc->brake_force_max;
        else if ((rc = zmp_brake_force_cap(v, &mc->brake_force_max)) != ZMP_OK)
            return rc;
    }
    if (mc->brake_rate == 0.0) {
        if (!(gc->brake_tau > 0.0))
            return ZMP_E_INVAL;
        mc->brake_rate = mc->brake_force_max / gc->brake_tau;
    }
    return ZMP_OK;
}

static int mpc_open(sim_mpc *sm, const zmp_vehicle *v, zmp_model_kind kind,
                    const zmp_mpc_config *cfg, double preview, double U0, zmp_guard *g)
{
    zmp_mpc_config mc;
    if (cfg) {
        mc = *cfg;
    } else {
        zmp_mpc_config_default(&mc);
        const long h = lround(preview / mc.dt);
        mc.horizon = h < 1 ? 1 : (h > ZMP_MPC_N ? ZMP_MPC_N : (int)h);
    }
    sm->v = v;
    sm->kind = kind;
    int rc = zmp_model_reduced_index(kind, sm->idx, &sm->nr);
    if (rc == ZMP_OK && g->cfg.strategy == ZMP_STRATEGY_BRAKE_STEER)
        rc = brake_steer_config(v, &g->cfg, &mc);
    if (rc != ZMP_OK || (rc = zmp_mpc_init(&sm->mpc, &mc)) != ZMP_OK)
        return rc;
    if ((rc = zmp_mpc_set_vehicle(&sm->mpc, v, kind, U0)) != ZMP_OK ||
        (rc = zmp_guard_attach_mpc(g, &sm->mpc)) != ZMP_OK) {
        zmp_mpc_release(&sm->mpc);
        return rc;
    }
    return ZMP_OK;
}

static int mpc_follow(sim_mpc *sm, double U)
{
    if (fabs(U - sm->mpc.speed) <= MPC_SPEED_TOL)
        return ZMP_OK;
    return zmp_mpc_set_vehicle(&sm->mpc, sm->v, sm->kind, U);
}

/* The run shared by both entry points: n samples at dt, the guard gc in the
 * loop, the model at each sample's speed; strategies mpc and brake+steer
 * with mcfg (NULL: the defaults, horizon = the stepper's preview). */
static int run(zmp_stepper *st, const source *src, long n, double dt, const double x0[ZMP_NX_MAX],
               const zmp_guard_config *gc, const zmp_mpc_config *mcfg, int hold_driver,
               zmp_sim_sink sink, void *ctx, zmp_sim_summary *out)
{
    zmp_guard g;
    int rc = zmp_guard_init(&g, gc);
    if (rc != ZMP_OK)
        return rc;
    /* Braking: the yaw moment through the moment model's columns, the
     * deceleration through the speed (docs/braking.md) */
    const int braking = brakes(gc->strategy);
    if (braking && (rc = zmp_stepper_add_yaw_moment(st)) != ZMP_OK)
        return rc;
    double lost = 0.0;
    sim_mpc smpc, *sm = NULL;
    if (decides_by_mpc(gc->strategy)) {
        sm = &smpc;
        if ((rc = mpc_open(sm, &st->vehicle, st->kind, mcfg, st->preview,
                           input_at(src, 0, 0.0).speed, &g)) != ZMP_OK)
            return rc;
    }
    double x[ZMP_NX_MAX], xn[ZMP_NX_MAX];
    memcpy(x, x0, sizeof x);
    zmp_sim_summary s = { 0, -1e300, 1e300, 0, -1, -1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0 };
    double dev2 = 0.0, held = 0.0;
    int stop = 0;
    for (long k = 0; k < n && !stop; k++) {
        const double t = (double)k * dt;
        const zmp_input in = input_at(src, k, t);
        /* a brake that would stop the vehicle holds it at the model's floor */
        const double U = lost > 0.0 ? fmax(in.speed - lost, ZMP_SPEED_MIN) : in.speed;
        if (!isfinite(in.steer) || !isfinite(in.bank) || !isfinite(in.speed) ||
            zmp_stepper_set_speed(st, U) != ZMP_OK) {
            rc = ZMP_E_INVAL;
            break;
        }
        const double steer = zmp_guard_command(&g, t, in.steer);
        const double u[ZMP_NU] = { steer, in.bank };
        zmp_brake_request br = { 0.0, 0, 0.0, 0.0 };
        if (braking && (rc = zmp_guard_brake(&g, &st->vehicle, t, &br)) != ZMP_OK)
            break;
        double yn, yp;
        if (braking)
            zmp_stepper_yzmp_mz(st, x, u, br.mz, &yn, &yp);
        else
            zmp_stepper_yzmp(st, x, u, &yn, &yp);
        double xr[ZMP_NR_MAX] = { 0 };
        if (sm) {
            if ((rc = mpc_follow(sm, U)) != ZMP_OK)
                break;
            for (int i = 0; i < sm->nr; i++)
                xr[i] = x[sm->idx[i]];
        }
        if (g.state != ZMP_GUARD_MPC)
            held = steer;
        /* brake+steer plans from the signed force in effect (side +1: f > 0) */
        const zmp_guard_input gin = { .yp = yp,
                                      .steer_now = steer,
                                      .driver = hold_driver ? held : in.steer,
                                      .xr = xr,
                                      .bank = in.bank,
                                      .brake_now = (double)br.side * br.force };
        zmp_guard_out go;
        if ((rc = zmp_guard_step_input(&g, t, &gin, &go)) != ZMP_OK)
            break;
        if (sm && g.t_solve == t && g.mpc_last.iterations > 0) {
            s.mpc_solves++;
            s.mpc_fallbacks += g.mpc_last.status >= ZMP_MPC_INFEASIBLE;
            if (g.mpc_last.iterations > s.mpc_iter_max)
                s.mpc_iter_max = g.mpc_last.iterations;
        }
        const double dev = steer - in.steer;
        dev2 += dev * dev;
        s.dev_peak = fmax(s.dev_peak, fabs(dev));
        if (fabs(dev) > 1e-12)
            s.t_override += dt;
        if (fabs(yn) > s.peak_now) {
            s.peak_now = fabs(yn);
            s.t_peak = t;
        }
        s.peak_pos = fmax(s.peak_pos, yn);
        s.peak_neg = fmin(s.peak_neg, yn);
        if (s.t_lift < 0.0 && fabs(yn) >= 1.0)
            s.t_lift = t;
        s.samples++;
        s.brake_peak = fmax(s.brake_peak, br.force);
        if (br.force > 0.0)
            s.t_brake += dt;
        if (sink) {
            const zmp_sim_sample smp = { t,         steer, yn, yp,       go.state,
                                         go.active, x,     U,  br.force, br.side };
            stop = sink(ctx, &smp);
        }
        if (braking)
            zmp_stepper_step_mz(st, x, u, br.mz, xn);
        else
            zmp_stepper_step(st, x, u, xn);
        memcpy(x, xn, sizeof x);
        lost += br.ax * dt; /* U(t) = U0 - integral of a_x */
    }
    if (sm)
        zmp_mpc_release(&sm->mpc);
    if (rc != ZMP_OK)
        return rc; /* summary untouched */
    s.t_trigger = g.t_trigger;
    s.speed_lost = lost;
    s.dev_rms = s.samples ? sqrt(dev2 / s.samples) : 0.0;
    if (out)
        *out = s;
    return stop;
}

/* Samples stream through the sink, so only a runaway length is refused
 * (a day at 1 ms). */
#define RUN_MAX_SAMPLES 1e8

int zmp_simulate(const zmp_vehicle *v, const zmp_sim_config *c, zmp_sim_sink sink, void *ctx,
                 zmp_sim_summary *out)
{
    if (!v || !c || !(c->scn.dt > 0.0) || !(c->preview >= 0.0) || !isfinite(c->scn.bank))
        return ZMP_E_INVAL;
    zmp_model m;
    int rc = zmp_model_build(v, c->scn.kind, c->scn.speed, &m);
    if (rc != ZMP_OK)
        return rc;
    zmp_stepper *st = &(zmp_stepper){ 0 };
    if ((rc = zmp_stepper_init(st, v, c->scn.kind, c->scn.dt, c->preview, c->scn.speed)) != ZMP_OK)
        return rc;
    double x[ZMP_NX_MAX], trim;
    if ((rc = zmp_scenario_initial(&m, &c->scn, x, &trim)) != ZMP_OK)
        return rc;
    zmp_profile driver = c->driver;
    driver.offset += trim;

    const double corr = zmp_correction_duration(&c->driver, c->correction_duration);
    zmp_guard_config gc;
    zmp_paper_guard(c->strategy, c->threshold, c->driver.amplitude, corr, trim, &gc);
    gc.brake_force_max = c->brake_force_max;
    gc.brake_tau = c->brake_tau;
    gc.brake_duration = c->brake_duration;

    const double T_run = zmp_run_duration(&c->scn, &c->driver, corr);
    const double steps = floor(T_run / c->scn.dt + 0.5);
    if (steps > RUN_MAX_SAMPLES)
        return ZMP_E_TOO_LONG;
    const source src = { &driver, c->scn.speed, c->scn.bank, NULL };
    return run(st, &src, (long)steps + 1, c->scn.dt, x, &gc, c->mpc, c->mpc_hold_driver, sink, ctx,
               out);
}

void zmp_series_config_default(zmp_series_config *c)
{
    c->kind = ZMP_MODEL_ROLL;
    c->dt = 0.01;
    c->initial = ZMP_INITIAL_ZERO;
    c->preview = 0.33;
    zmp_paper_guard(ZMP_STRATEGY_RETURN, 1.0, 0.0, 0.5 / 0.55, 0.0, &c->guard);
    c->mpc = NULL;
    c->mpc_hold_driver = 0;
}

int zmp_simulate_series(const zmp_vehicle *v, const zmp_series_config *c, const zmp_input *in,
                        long n, zmp_sim_sink sink, void *ctx, zmp_sim_summary *out)
{
    if (!v || !c || !in || n < 1)
        return ZMP_E_INVAL;
    if ((double)n > RUN_MAX_SAMPLES)
        return ZMP_E_TOO_LONG;
    zmp_stepper *st = &(zmp_stepper){ 0 };
    int rc = zmp_stepper_init(st, v, c->kind, c->dt, c->preview, in[0].speed);
    if (rc != ZMP_OK)
        return rc;
    zmp_model m;
    if ((rc = zmp_model_build(v, c->kind, in[0].speed, &m)) != ZMP_OK)
        return rc;
    zmp_scenario scn;
    zmp_scenario_default(&scn);
    scn.kind = c->kind;
    scn.speed = in[0].speed;
    scn.bank = in[0].bank;
    scn.initial = c->initial;
    double x[ZMP_NX_MAX], trim;
    if (!isfinite(scn.bank) || (rc = zmp_scenario_initial(&m, &scn, x, &trim)) != ZMP_OK)
        return ZMP_E_INVAL;
    zmp_guard_config gc = c->guard;
    if (c->initial == ZMP_INITIAL_TRIM)
        gc.rest = trim;
    const source src = { NULL, 0.0, 0.0, in };
    return run(st, &src, n, c->dt, x, &gc, c->mpc, c->mpc_hold_driver, sink, ctx, out);
}
