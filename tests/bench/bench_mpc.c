/*
 * bench_mpc.c - cost of the MPC strategies per decision: the QPs that the
 * paper's grid asks of mpc and of brake+steer (the two-input QP), timed one
 * by one, in one run so that the two rows see the same machine.
 *
 * Each cell runs once through zmp_simulate with the strategy (horizon = the
 * given preview); the sink keeps the inputs of every decision (state,
 * steering in effect, driver's steering, the signed brake force in effect,
 * the speed), which are then fed again, in the same order and so with the
 * same warm starts, to a fresh guard and MPC (zmp_guard_step_input: the
 * guard's brake-duration cap included) and timed with CLOCK_MONOTONIC.
 * brake+steer's speed falls: its model is re-set (as the simulation does,
 * when the speed moved 0.05 m/s) outside the timer.  Decisions that solve no
 * QP (the driver's input is safe) are timed apart: they are the cost of
 * every other sample.
 */
#define _POSIX_C_SOURCE 200809L
#include <zmp.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define DEG (3.14159265358979323846 / 180.0)
#define MAX_DEC 200000

typedef struct decision {
    double t, xr[ZMP_NR_MAX], steer, driver, brake_now, speed;
} decision;

typedef struct rec {
    zmp_profile driver;
    int idx[ZMP_NR_MAX], nr;
    double period, next;
    decision *d;
    long n;
} rec;

static int keep(void *ctx, const zmp_sim_sample *s)
{
    rec *r = ctx;
    if (s->t + 1e-9 < r->next || r->n >= MAX_DEC)
        return 0;
    r->next = s->t + r->period * (1.0 - 1e-6);
    decision *d = &r->d[r->n++];
    for (int i = 0; i < r->nr; i++)
        d->xr[i] = s->x[r->idx[i]];
    d->t = s->t;
    d->steer = s->steer;
    d->driver = zmp_profile_eval(&r->driver, s->t);
    d->brake_now = s->brake_side * s->brake_force;
    d->speed = s->speed;
    return 0;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* This thread's CPU time: on a machine shared with other jobs the wall
 * time of a solve includes the time others ran. */
static double cpu(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double pct(double *v, long n, double p)
{
    if (n == 0)
        return NAN;
    return v[(long)fmin((double)(n - 1), floor(p * (double)n))];
}

typedef struct samples {
    double *t_qp, *c_qp, *t_drv, *it;
    long nq, nd, fallbacks, cells, refits;
} samples;

/* Every cell of the grid with strategy st and MPC config mc: simulated,
 * then its decisions replayed and timed. */
static int run(const zmp_vehicle *v, const zmp_mpc_config *mc, zmp_strategy st, double preview,
               rec *r, samples *out)
{
    for (double A = -24; A <= -4 + 1e-9; A += 4) {
        for (double f = 0.2; f <= 1.2 + 1e-9; f += 0.2) {
            zmp_sim_config c;
            zmp_sim_config_default(&c);
            c.driver.amplitude = A * DEG;
            c.driver.frequency = f;
            c.strategy = st;
            c.preview = preview;
            c.mpc = mc;
            r->driver = c.driver;
            r->n = 0;
            r->next = 0.0;
            zmp_sim_summary s;
            if (zmp_simulate(v, &c, keep, r, &s) != ZMP_OK)
                return 1;
            /* the same decisions again, timed */
            zmp_guard_config gc;
            zmp_guard_config_default(&gc);
            gc.strategy = st;
            gc.brake_duration = c.brake_duration;
            zmp_guard g;
            zmp_mpc mpc;
            if (zmp_guard_init(&g, &gc) || zmp_mpc_init(&mpc, mc) ||
                zmp_mpc_set_vehicle(&mpc, v, c.scn.kind, c.scn.speed) ||
                zmp_guard_attach_mpc(&g, &mpc))
                return 1;
            for (long k = 0; k < r->n; k++) {
                const decision *d = &r->d[k];
                if (fabs(d->speed - mpc.speed) > 0.05) {
                    if (zmp_mpc_set_vehicle(&mpc, v, c.scn.kind, d->speed))
                        return 1;
                    out->refits++;
                }
                const zmp_guard_input in = { 0.0,   d->steer,   d->driver,
                                             d->xr, c.scn.bank, d->brake_now };
                zmp_guard_out o;
                const double t0 = now(), c0 = cpu();
                const int rc = zmp_guard_step_input(&g, d->t, &in, &o);
                const double dt = now() - t0, dc = cpu() - c0;
                if (rc != ZMP_OK)
                    return 1;
                const zmp_mpc_result *res = &g.mpc_last;
                if (res->iterations > 0) {
                    out->it[out->nq] = res->iterations;
                    out->c_qp[out->nq] = dc * 1e6;
                    out->t_qp[out->nq++] = dt * 1e6;
                } else {
                    out->t_drv[out->nd++] = dt * 1e6;
                }
                out->fallbacks += res->status >= ZMP_MPC_INFEASIBLE;
            }
            zmp_mpc_release(&mpc);
            out->cells++;
        }
    }
    return 0;
}

static void report(const char *label, const zmp_mpc_config *mc, samples *s)
{
    const long nq = s->nq, nd = s->nd;
    qsort(s->t_qp, (size_t)nq, sizeof *s->t_qp, cmp);
    qsort(s->c_qp, (size_t)nq, sizeof *s->c_qp, cmp);
    qsort(s->t_drv, (size_t)nd, sizeof *s->t_drv, cmp);
    qsort(s->it, (size_t)nq, sizeof *s->it, cmp);
    printf("%s (%d steps of %g s = %.2f s horizon, y_max %g; QP of %d variables, %d "
           "constraints%s)\n",
           label, mc->horizon, mc->dt, mc->horizon * mc->dt, mc->y_max,
           (mc->brake ? 2 : 1) * ZMP_MPC_N, (mc->brake ? 5 : 3) * ZMP_MPC_N + 1,
           mc->brake ? ", rho_brake from the defaults" : "");
    printf("  %ld cells of the paper's grid (-24:-4:4 deg x 0.2:1.2:0.2 Hz), %ld decisions, "
           "%ld model re-sets (falling speed, untimed)\n",
           s->cells, nq + nd, s->refits);
    printf(
        "  QP solves: %ld, wall us per solve median %.1f, p99 %.1f, max %.1f (goal p99 < 1000)\n",
        nq, pct(s->t_qp, nq, 0.5), pct(s->t_qp, nq, 0.99), nq ? s->t_qp[nq - 1] : NAN);
    printf("    thread CPU us per solve median %.1f, p99 %.1f, max %.1f\n", pct(s->c_qp, nq, 0.5),
           pct(s->c_qp, nq, 0.99), nq ? s->c_qp[nq - 1] : NAN);
    printf("    iterations median %.0f, p99 %.0f, max %.0f; fallbacks %ld\n", pct(s->it, nq, 0.5),
           pct(s->it, nq, 0.99), nq ? s->it[nq - 1] : NAN, s->fallbacks);
    printf("  decisions without a QP (driver safe): %ld, us median %.2f, p99 %.2f\n", nd,
           pct(s->t_drv, nd, 0.5), pct(s->t_drv, nd, 0.99));
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : "vehicles/gmc2500-1989.ini";
    const double preview = argc > 2 ? atof(argv[2]) : 0.34;
    zmp_vehicle v;
    zmp_error e;
    if (zmp_vehicle_load(path, &v, &e)) {
        fprintf(stderr, "%s\n", e.message);
        return 1;
    }
    zmp_mpc_config mc, mcb;
    zmp_mpc_config_default(&mc);
    mc.horizon = (int)lround(preview / mc.dt);
    mcb = mc;
    mcb.brake = 1;
    zmp_guard_config gd;
    zmp_guard_config_default(&gd);
    if (zmp_brake_force_cap(&v, &mcb.brake_force_max))
        return 1;
    mcb.brake_rate = mcb.brake_force_max / gd.brake_tau;
    rec r;
    memset(&r, 0, sizeof r);
    r.d = malloc(sizeof *r.d * MAX_DEC);
    samples s[2];
    for (int i = 0; i < 2; i++) {
        memset(&s[i], 0, sizeof s[i]);
        s[i].t_qp = malloc(sizeof(double) * MAX_DEC);
        s[i].c_qp = malloc(sizeof(double) * MAX_DEC);
        s[i].t_drv = malloc(sizeof(double) * MAX_DEC);
        s[i].it = malloc(sizeof(double) * MAX_DEC);
        if (!s[i].t_qp || !s[i].c_qp || !s[i].t_drv || !s[i].it)
            return 1;
    }
    if (!r.d)
        return 1;
    zmp_model_reduced_index(ZMP_MODEL_ROLL, r.idx, &r.nr);
    r.period = mc.period;
    if (run(&v, &mc, ZMP_STRATEGY_MPC, preview, &r, &s[0]) ||
        run(&v, &mcb, ZMP_STRATEGY_BRAKE_STEER, preview, &r, &s[1]))
        return 1;
    printf("%s\n", v.name);
    report("MPC strategy mpc", &mc, &s[0]);
    report("MPC strategy brake+steer", &mcb, &s[1]);
    for (int i = 0; i < 2; i++) {
        free(s[i].t_qp);
        free(s[i].c_qp);
        free(s[i].t_drv);
        free(s[i].it);
    }
    free(r.d);
    return 0;
}
