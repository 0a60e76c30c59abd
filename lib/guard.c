/*
 * guard.c - the intervention state machine: watches the previewed yZMP and
 * replaces the driver's steering by the corrections of Eqs. (27) and (28).
 * The simulation and zmpd both drive this one implementation, so what the
 * analysis predicts is what the daemon does; the paper's own open-loop
 * configuration of it (zmp_paper_guard) is here too, for the simulation and
 * the search alike.
 */
#include "internal.h"

#include <math.h>
#include <string.h>

void zmp_guard_config_default(zmp_guard_config *c)
{
    c->strategy = ZMP_STRATEGY_RETURN;
    c->threshold = 1.0;
    c->warn = 0.8;
    c->duration = 0.5 / 0.55;   /* 1/(2f) of the paper's 0.55 Hz case */
    c->counter_amplitude = 0.0; /* 0: mirror the steering at the trigger */
    c->rest = 0.0;
    c->latch = 0;
    c->brake_force_max = 0.0; /* the vehicle's cap */
    c->brake_tau = 0.12;
    c->brake_duration = 3.0;
}

/* counter-only (Fig. 12b) is an analysis case; zmpd refuses it itself */
static const char *const strategy_names[] = { [ZMP_STRATEGY_NONE] = "none",
                                              [ZMP_STRATEGY_RETURN] = "return",
                                              [ZMP_STRATEGY_COUNTER] = "counter",
                                              [ZMP_STRATEGY_COUNTER_ONLY] = "counter-only",
                                              [ZMP_STRATEGY_MPC] = "mpc",
                                              [ZMP_STRATEGY_BRAKE] = "brake",
                                              [ZMP_STRATEGY_BRAKE_STEER] = "brake+steer" };
#define N_STRATEGIES (int)(sizeof strategy_names / sizeof strategy_names[0])

const char *zmp_strategy_name(zmp_strategy s)
{
    return (int)s >= 0 && (int)s < N_STRATEGIES ? strategy_names[s] : "?";
}

int zmp_strategy_parse(const char *name, zmp_strategy *out)
{
    if (!name || !out)
        return ZMP_E_INVAL;
    for (int i = 0; i < N_STRATEGIES; i++)
        if (strcmp(name, strategy_names[i]) == 0) {
            *out = (zmp_strategy)i;
            return ZMP_OK;
        }
    return ZMP_E_INVAL;
}

void zmp_paper_guard(zmp_strategy strategy, double threshold, double amplitude, double correction,
                     double rest, zmp_guard_config *gc)
{
    zmp_guard_config_default(gc);
    /* The brake holds until |previewed| falls below warn: the default
     * guard's hysteresis (zmpd's), scaled to the threshold.  At warn =
     * threshold it would only hover at the threshold (docs/braking.md). */
    const double hold = gc->warn / gc->threshold;
    gc->strategy = strategy;
    gc->threshold = threshold;
    gc->warn = strategy == ZMP_STRATEGY_BRAKE ? hold * threshold : threshold;
    gc->duration = correction;
    gc->counter_amplitude = fabs(amplitude);
    gc->rest = rest;
    gc->latch = 1; /* the paper's open-loop corrections end at rest */
}

int zmp_guard_init(zmp_guard *g, const zmp_guard_config *c)
{
    if (!g || !c || !(c->threshold > 0.0) || !(c->duration > 0.0) || !isfinite(c->warn) ||
        !isfinite(c->rest) || !(c->counter_amplitude >= 0.0) || c->strategy < ZMP_STRATEGY_NONE ||
        c->strategy > ZMP_STRATEGY_BRAKE_STEER)
        return ZMP_E_INVAL;
    if ((c->strategy == ZMP_STRATEGY_BRAKE || c->strategy == ZMP_STRATEGY_BRAKE_STEER) &&
        (!(c->brake_force_max >= 0.0) || !isfinite(c->brake_force_max) || !(c->brake_tau > 0.0) ||
         !isfinite(c->brake_tau) || !(c->brake_duration > 0.0) || !isfinite(c->brake_duration)))
        return ZMP_E_INVAL;
    memset(g, 0, sizeof *g);
    g->cfg = *c;
    g->t_trigger = -1.0;
    g->t_solve = -1.0;
    g->mpc_brake_t0 = -1.0;
    g->state = ZMP_GUARD_DRIVER;
    return ZMP_OK;
}

void zmp_guard_reset(zmp_guard *g)
{
    g->state = ZMP_GUARD_DRIVER;
    g->side = 0;
    g->t_solve = -1.0;
    g->brake_blocked = 0; /* the brake request drops at once */
    g->mpc_force = 0.0;
    g->mpc_brake_t0 = -1.0;
}

int zmp_guard_attach_mpc(zmp_guard *g, zmp_mpc *m)
{
    if (!g || !m || m->slot < 0 ||
        !((g->cfg.strategy == ZMP_STRATEGY_MPC && !m->cfg.brake) ||
          (g->cfg.strategy == ZMP_STRATEGY_BRAKE_STEER && m->cfg.brake)))
        return ZMP_E_INVAL;
    g->mpc = m;
    return ZMP_OK;
}

double zmp_guard_command(const zmp_guard *g, double t, double driver_steer)
{
    switch (g->state) {
    case ZMP_GUARD_RETURNING:
    case ZMP_GUARD_COUNTERING: return zmp_halfcos(g->from, g->to, g->t0, g->cfg.duration, t);
    case ZMP_GUARD_HOLD: return g->cfg.rest;
    case ZMP_GUARD_MPC: return g->mpc_delta;
    case ZMP_GUARD_BRAKING:
    case ZMP_GUARD_BRAKE_RELEASE: /* braking leaves the steering to the driver */
    case ZMP_GUARD_DRIVER:
    default: return driver_steer;
    }
}

static void start(zmp_guard *g, zmp_guard_state s, double t, double from, double to, int side)
{
    if (g->t_trigger < 0.0)
        g->t_trigger = t;
    g->state = s;
    g->t0 = t;
    g->from = from;
    g->to = to;
    g->side = side;
    g->corrections++;
}

/* The brake request as a fraction of the force limit at t (see zmp_guard). */
static double brake_level(const zmp_guard *g, double t)
{
    const double tau = g->cfg.brake_tau;
    switch (g->state) {
    case ZMP_GUARD_BRAKING:
        return t <= g->t0 ? g->brake_level0
                          : 1.0 + (g->brake_level0 - 1.0) * exp(-(t - g->t0) / tau);
    case ZMP_GUARD_BRAKE_RELEASE:
        if (t <= g->brake_t_rel)
            return g->brake_level_rel;
        return t >= g->brake_t_rel + ZMP_BRAKE_RELEASE_TAUS * tau
                   ? 0.0
                   : g->brake_level_rel * exp(-(t - g->brake_t_rel) / tau);
    default: return 0.0;
    }
}

int zmp_brake_force_cap(const zmp_vehicle *v, double *out)
{
    if (!v || !out)
        return ZMP_E_INVAL;
    const double cap = ZMP_BRAKE_MU * v->m * v->g * v->b / (2.0 * (v->a + v->b));
    if (!(cap > 0.0) || !isfinite(cap))
        return ZMP_E_INVAL;
    *out = cap;
    return ZMP_OK;
}

int zmp_guard_brake(const zmp_guard *g, const zmp_vehicle *v, double t, zmp_brake_request *out)
{
    if (!g || !v || !out || !isfinite(t))
        return ZMP_E_INVAL;
    const zmp_brake_request none = { 0.0, 0, 0.0, 0.0 };
    *out = none;
    if (g->cfg.strategy == ZMP_STRATEGY_BRAKE_STEER) {
        /* the MPC's signed force, held between its decisions */
        const double f = g->state == ZMP_GUARD_MPC ? g->mpc_force : 0.0;
        if (f == 0.0 || !isfinite(f))
            return ZMP_OK;
        out->force = fabs(f);
        out->side = f > 0.0 ? 1 : -1;
        out->mz = f * 0.5 * v->t_r;
        out->ax = out->force / v->m;
        return ZMP_OK;
    }
    const double level = g->cfg.strategy == ZMP_STRATEGY_BRAKE ? brake_level(g, t) : 0.0;
    if (!(level > 0.0))
        return ZMP_OK;
    double cap = g->cfg.brake_force_max;
    if (!(cap > 0.0) && zmp_brake_force_cap(v, &cap) != ZMP_OK)
        return ZMP_E_INVAL;
    out->force = level * cap;
    out->side = g->side;
    out->mz = (double)g->side * out->force * 0.5 * v->t_r;
    out->ax = out->force / v->m;
    return ZMP_OK;
}

/* Brake: apply on a threat, hold while it lasts (|previewed| >= warn), then
 * release; one continuous request lasts at most brake_duration.  The wheel
 * is the outer front one of the turn the preview announces (zmp_analysis.h). */
static void step_brake(zmp_guard *g, double t, double yp, int *triggered)
{
    const zmp_guard_config *c = &g->cfg;
    const int over = fabs(yp) >= c->threshold, wheel = yp >= 0.0 ? 1 : -1;
    if (fabs(yp) < c->warn)
        g->brake_blocked = 0;
    switch (g->state) {
    case ZMP_GUARD_BRAKE_RELEASE:
        if (over && !g->brake_blocked) {
            /* re-applied on the same wheel from where it is; on the other
             * wheel from zero (one wheel is braked at a time) */
            const double level = wheel == g->side ? brake_level(g, t) : 0.0;
            g->state = ZMP_GUARD_BRAKING;
            g->t0 = t;
            g->brake_level0 = level;
            g->side = wheel;
            g->corrections++;
            *triggered = 1;
        } else if (t >= g->brake_t_rel + ZMP_BRAKE_RELEASE_TAUS * c->brake_tau) {
            g->state = ZMP_GUARD_DRIVER;
            g->side = 0;
        }
        break;
    case ZMP_GUARD_BRAKING: {
        const int spent = t >= g->brake_start + c->brake_duration;
        if (spent || fabs(yp) < c->warn) {
            g->brake_level_rel = brake_level(g, t);
            g->brake_t_rel = t;
            g->state = ZMP_GUARD_BRAKE_RELEASE;
            g->brake_blocked = spent;
        }
        break;
    }
    default:
        if (over && !g->brake_blocked) {
            start(g, ZMP_GUARD_BRAKING, t, 0.0, 0.0, wheel);
            g->brake_start = t;
            g->brake_level0 = 0.0;
            *triggered = 1;
        }
        break;
    }
}

static int step_out(const zmp_guard *g, double yp, int triggered, zmp_guard_out *out)
{
    out->triggered = triggered;
    out->warning = fabs(yp) >= g->cfg.warn;
    out->state = g->state;
    out->active = g->state != ZMP_GUARD_DRIVER;
    out->infeasible = 0;
    return ZMP_OK;
}

int zmp_guard_step(zmp_guard *g, double t, double yp, double steer_now, zmp_guard_out *out)
{
    if (!g || !out || !isfinite(t) || !isfinite(yp) || !isfinite(steer_now) ||
        g->cfg.strategy == ZMP_STRATEGY_MPC ||
        g->cfg.strategy == ZMP_STRATEGY_BRAKE_STEER) /* need the state: step_input */
        return ZMP_E_INVAL;
    const zmp_guard_config *c = &g->cfg;
    const int over = fabs(yp) >= c->threshold;
    const int side = yp >= 0.0 ? 1 : -1;
    int triggered = 0;

    if (c->strategy == ZMP_STRATEGY_BRAKE) {
        step_brake(g, t, yp, &triggered);
        return step_out(g, yp, triggered, out);
    }
    switch (g->state) {
    case ZMP_GUARD_DRIVER:
        if (over && c->strategy == ZMP_STRATEGY_RETURN) {
            start(g, ZMP_GUARD_RETURNING, t, steer_now, c->rest, side);
            triggered = 1;
        } else if (over && (c->strategy == ZMP_STRATEGY_COUNTER ||
                            c->strategy == ZMP_STRATEGY_COUNTER_ONLY)) {
            /* Eq. (28a): to the opposite amplitude, -A about the rest. */
            const double dev = steer_now - c->rest;
            const double amp = c->counter_amplitude > 0.0 ? c->counter_amplitude : fabs(dev);
            start(g, ZMP_GUARD_COUNTERING, t, steer_now, c->rest - (dev >= 0.0 ? 1.0 : -1.0) * amp,
                  side);
            triggered = 1;
        }
        break;
    case ZMP_GUARD_COUNTERING:
        if (over && side == -g->side && c->strategy == ZMP_STRATEGY_COUNTER) {
            /* Eq. (28b): the over-correction now threatens the other side. */
            start(g, ZMP_GUARD_RETURNING, t, steer_now, c->rest, side);
            triggered = 1;
        } else if (!c->latch && t >= g->t0 + 2.0 * c->duration) {
            /* On a bus nobody holds -A for ever: after one more duration
             * without a threat on the other side, return anyway. */
            start(g, ZMP_GUARD_RETURNING, t, steer_now, c->rest, g->side);
        }
        break;
    case ZMP_GUARD_RETURNING:
        if (t >= g->t0 + c->duration)
            g->state = c->latch ? ZMP_GUARD_HOLD : ZMP_GUARD_DRIVER;
        break;
    case ZMP_GUARD_HOLD:
    case ZMP_GUARD_MPC:
    case ZMP_GUARD_BRAKING:
    case ZMP_GUARD_BRAKE_RELEASE: break;
    }
    return step_out(g, yp, triggered, out);
}

/* MPC and BRAKE_STEER: a decision every period of the MPC, held in
 * between; a take-over (DRIVER -> MPC) counts as a correction and as the
 * trigger.  BRAKE_STEER's braking within one override is bounded by
 * brake_duration: after it the MPC gets cap 0 and ramps the force down. */
static int step_mpc(zmp_guard *g, double t, const zmp_guard_input *in, zmp_guard_out *out)
{
    const int bs = g->cfg.strategy == ZMP_STRATEGY_BRAKE_STEER;
    if (!g->mpc || !in->xr || !isfinite(t) || !isfinite(in->yp) || !isfinite(in->steer_now) ||
        !isfinite(in->driver) || !isfinite(in->bank) || (bs && !isfinite(in->brake_now)))
        return ZMP_E_INVAL;
    const double period = g->mpc->cfg.period;
    int triggered = 0;
    if (g->t_solve < 0.0 || t >= g->t_solve + period * (1.0 - 1e-6) || t < g->t_solve) {
        const int overriding = g->state == ZMP_GUARD_MPC;
        zmp_mpc_result r;
        int rc;
        if (bs) {
            const int spent = overriding && g->mpc_brake_t0 >= 0.0 &&
                              t >= g->mpc_brake_t0 + g->cfg.brake_duration;
            const double cap = spent ? 0.0 : g->mpc->cfg.brake_force_max;
            rc = zmp_mpc_step_brake(g->mpc, in->xr, in->bank, in->steer_now, in->driver,
                                    in->brake_now, cap, overriding, &r);
        } else {
            rc = zmp_mpc_step(g->mpc, in->xr, in->bank, in->steer_now, in->driver, overriding, &r);
        }
        if (rc != ZMP_OK)
            return rc;
        g->t_solve = t;
        g->mpc_last = r;
        if (r.status == ZMP_MPC_DRIVER) {
            g->state = ZMP_GUARD_DRIVER;
            g->mpc_force = 0.0;
            g->mpc_brake_t0 = -1.0;
        } else {
            if (!overriding) {
                triggered = 1;
                g->corrections++;
                if (g->t_trigger < 0.0)
                    g->t_trigger = t;
                g->mpc_brake_t0 = -1.0;
            }
            g->state = ZMP_GUARD_MPC;
            g->mpc_delta = r.delta;
            g->mpc_force = r.force;
            if (r.force != 0.0 && g->mpc_brake_t0 < 0.0)
                g->mpc_brake_t0 = t;
        }
    }
    out->triggered = triggered;
    out->state = g->state;
    out->active = g->state == ZMP_GUARD_MPC;
    out->warning = fabs(in->yp) >= g->cfg.warn || out->active;
    out->infeasible = out->active && g->mpc_last.status >= ZMP_MPC_INFEASIBLE;
    return ZMP_OK;
}

int zmp_guard_step_input(zmp_guard *g, double t, const zmp_guard_input *in, zmp_guard_out *out)
{
    if (!g || !in || !out)
        return ZMP_E_INVAL;
    if (g->cfg.strategy == ZMP_STRATEGY_MPC || g->cfg.strategy == ZMP_STRATEGY_BRAKE_STEER)
        return step_mpc(g, t, in, out);
    return zmp_guard_step(g, t, in->yp, in->steer_now, out);
}
