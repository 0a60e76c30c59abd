/*
 * search.c - the minimum-preview search of section 4: for one steering
 * (amplitude, frequency), the smallest preview on a 0.01 s lattice for which
 * the corrected manoeuvre keeps |normalised current yZMP| below 0.98.
 *
 * Work shared between previews: the driver-only run is simulated once per
 * cell; a preview only decides where on it the guard triggers (one dot
 * product per sample), and the corrected run starts from the stored state at
 * that instant.  A failing preview stops as soon as its peak reaches the
 * acceptance level, so the paper's linear scan costs little more than the
 * one successful run.
 */
#include "internal.h"

#include <math.h>
#include <string.h>

/* The context behind zmp_analysis.h's opaque type. */
struct zmp_search_ctx {
    zmp_vehicle vehicle;
    zmp_scenario scn;
    zmp_search_config cfg;
    int nr, nprev;
    double half_track, h_bank;
    double ad[ZMP_NR_MAX][ZMP_NR_MAX], bd[ZMP_NR_MAX][ZMP_NU];
    double rows[ZMP_SIM_MAX_PREVIEWS][ZMP_ROW_LEN]; /* normalised */
    double x0[ZMP_NR_MAX], trim_delta;
    /* the driver-only run of the current cell */
    int n;
    double xs[ZMP_SIM_MAX_SAMPLES][ZMP_NR_MAX];
    double steer[ZMP_SIM_MAX_SAMPLES];
    double ynow[ZMP_SIM_MAX_SAMPLES];
    double prefix_peak[ZMP_SIM_MAX_SAMPLES];
};

_Static_assert(sizeof((zmp_search_ctx *)0)->ad == sizeof((zmp_reduced *)0)->a &&
                   sizeof((zmp_search_ctx *)0)->bd == sizeof((zmp_reduced *)0)->b,
               "the context holds the reduced model as is");

void zmp_search_config_default(zmp_search_config *c)
{
    c->strategy = ZMP_STRATEGY_RETURN;
    c->accept = 0.98;   /* the paper's 0.97-0.98 band */
    c->threshold = 1.0; /* |previewed yZMP| >= T_r/2 */
    c->preview_step = 0.01;
    c->preview_max = 1.5;
    c->method = ZMP_SEARCH_LINEAR;
    c->profile = ZMP_PROFILE_EVASIVE;
    c->correction_duration = 0.0;
}

size_t zmp_search_size(void)
{
    return sizeof(zmp_search_ctx);
}

int zmp_search_previews(const zmp_search_ctx *ctx, int *n)
{
    if (!ctx || !n)
        return ZMP_E_INVAL;
    *n = ctx->nprev;
    return ZMP_OK;
}

int zmp_search_init(zmp_search_ctx *ctx, const zmp_vehicle *v, const zmp_scenario *s,
                    const zmp_search_config *c)
{
    if (!ctx || !v || !s || !c || !(s->dt > 0.0) || !(c->preview_step > 0.0) ||
        !(c->preview_max >= 0.0) || !(c->accept > 0.0) || !(c->correction_duration >= 0.0) ||
        c->profile < ZMP_PROFILE_NONE || c->profile > ZMP_PROFILE_SINE_DWELL ||
        (c->strategy != ZMP_STRATEGY_RETURN && c->strategy != ZMP_STRATEGY_COUNTER))
        return ZMP_E_INVAL;
    /* Bounded as a double first: lround of an overflowing quotient is
     * unspecified (LONG_MIN on x86, which would pass the test below). */
    const double npd = c->preview_max / c->preview_step;
    if (!(npd < ZMP_SIM_MAX_PREVIEWS))
        return ZMP_E_TOO_LONG;
    const long np = lround(npd) + 1;
    if (np > ZMP_SIM_MAX_PREVIEWS)
        return ZMP_E_TOO_LONG;

    zmp_model m;
    int rc = zmp_model_build(v, s->kind, s->speed, &m);
    if (rc != ZMP_OK)
        return rc;
    double Ad[ZMP_NX_MAX][ZMP_NX_MAX], Bd[ZMP_NX_MAX][ZMP_NU];
    zmp_reduced red;
    if ((rc = zmp_discretize(&m, s->dt, Ad, Bd)) != ZMP_OK ||
        (rc = zmp_model_reduce(&m, (const double(*)[ZMP_NX_MAX])Ad, (const double(*)[ZMP_NU])Bd,
                               &red)) != ZMP_OK)
        return rc;
    double x0[ZMP_NX_MAX];
    if ((rc = zmp_scenario_initial(&m, s, x0, &ctx->trim_delta)) != ZMP_OK)
        return rc;

    ctx->vehicle = *v;
    ctx->scn = *s;
    ctx->cfg = *c;
    ctx->nprev = (int)np;
    ctx->half_track = m.half_track;
    ctx->nr = red.nr;
    ctx->h_bank = red.h_bank;
    zmp_reduced_gather(&red, x0, ctx->x0);
    memcpy(ctx->ad, red.a, sizeof ctx->ad);
    memcpy(ctx->bd, red.b, sizeof ctx->bd);
    for (int p = 0; p < ctx->nprev; p++) {
        zmp_rows r;
        if ((rc = zmp_preview_rows(&m, p * c->preview_step, ZMP_BP_EXACT, &r)) != ZMP_OK)
            return rc;
        zmp_reduced_row(&red, &r, ctx->rows[p]);
        for (int j = 0; j < ZMP_ROW_LEN; j++)
            ctx->rows[p][j] /= m.half_track;
    }
    ctx->n = 0;
    return ZMP_OK;
}

/* Normalised yZMP of a row for reduced state x and steering delta. */
static inline double row_eval(const zmp_search_ctx *c, const double *row, const double *x,
                              double delta)
{
    double y = (row[ZMP_NR_MAX + 1] + c->h_bank) * c->scn.bank + row[ZMP_NR_MAX] * delta;
    for (int i = 0; i < c->nr; i++)
        y += row[i] * x[i];
    return y;
}

static inline void step(const zmp_search_ctx *c, const double *x, double delta, double *xn)
{
    for (int i = 0; i < c->nr; i++) {
        double a = c->bd[i][0] * delta + c->bd[i][1] * c->scn.bank;
        for (int j = 0; j < c->nr; j++)
            a += c->ad[i][j] * x[j];
        xn[i] = a;
    }
}

typedef struct cell {
    zmp_profile driver;
    zmp_guard_config guard;
} cell;

/* The driver-only run of a cell, kept in ctx for every preview. */
static int driver_run(zmp_search_ctx *c, const zmp_profile *driver, cell *cl)
{
    if (!driver || !isfinite(driver->amplitude) || !isfinite(driver->offset) ||
        !isfinite(driver->start) || !isfinite(driver->frequency) ||
        (driver->kind != ZMP_PROFILE_FISHHOOK && !(driver->frequency > 0.0)) ||
        (driver->kind == ZMP_PROFILE_FISHHOOK &&
         !(fabs(driver->rate) > 0.0 && driver->dwell >= 0.0 && driver->hold >= 0.0)) ||
        (driver->kind == ZMP_PROFILE_SINE_DWELL && !(driver->dwell >= 0.0)))
        return ZMP_E_INVAL;
    cl->driver = *driver;
    cl->driver.offset += c->trim_delta;
    const double corr = zmp_correction_duration(&cl->driver, c->cfg.correction_duration);
    const double T = zmp_run_duration(&c->scn, &cl->driver, corr);
    const double nd = T / c->scn.dt;
    if (!(nd < ZMP_SIM_MAX_SAMPLES))
        return ZMP_E_TOO_LONG;
    const long n = lround(nd) + 1;
    if (n > ZMP_SIM_MAX_SAMPLES)
        return ZMP_E_TOO_LONG;

    zmp_paper_guard(c->cfg.strategy, c->cfg.threshold, driver->amplitude, corr, c->trim_delta,
                    &cl->guard);

    c->n = (int)n;
    memcpy(c->xs[0], c->x0, sizeof c->x0);
    double peak = 0.0;
    for (int k = 0; k < c->n; k++) {
        const double t = k * c->scn.dt;
        const double d = zmp_profile_eval(&cl->driver, t);
        c->steer[k] = d;
        c->ynow[k] = row_eval(c, c->rows[0], c->xs[k], d);
        peak = fmax(peak, fabs(c->ynow[k]));
        c->prefix_peak[k] = peak;
        if (k + 1 < c->n)
            step(c, c->xs[k], d, c->xs[k + 1]);
    }
    return ZMP_OK;
}

/* Peak |current yZMP| of the run corrected with preview index p.  With
 * stop_at > 0 the run ends as soon as the peak reaches it. */
static double corrected_peak(zmp_search_ctx *c, const cell *cl, int p, double stop_at)
{
    const double *row = c->rows[p];
    const double thr = c->cfg.threshold;
    int k0 = -1;
    for (int k = 0; k < c->n; k++) {
        if (stop_at > 0.0 && c->prefix_peak[k] >= stop_at)
            return c->prefix_peak[k];
        if (fabs(row_eval(c, row, c->xs[k], c->steer[k])) >= thr) {
            k0 = k;
            break;
        }
    }
    if (k0 < 0)
        return c->prefix_peak[c->n - 1];

    /* Replay the guard from the trigger sample on the stored state. */
    zmp_guard g;
    zmp_guard_init(&g, &cl->guard);
    double peak = c->prefix_peak[k0];
    double x[ZMP_NR_MAX], xn[ZMP_NR_MAX];
    memcpy(x, c->xs[k0], sizeof x);
    for (int k = k0; k < c->n; k++) {
        const double t = k * c->scn.dt;
        const double d =
            k == k0 ? c->steer[k] : zmp_guard_command(&g, t, zmp_profile_eval(&cl->driver, t));
        if (k > k0) {
            const double yn = fabs(row_eval(c, c->rows[0], x, d));
            if (yn > peak) {
                peak = yn;
                if (stop_at > 0.0 && peak >= stop_at)
                    return peak;
            }
        }
        zmp_guard_out go;
        zmp_guard_step(&g, t, row_eval(c, row, x, d), d, &go);
        step(c, x, d, xn);
        memcpy(x, xn, sizeof x);
    }
    return peak;
}

/* The configured kind's default profile with the cell's A and f. */
static int cell_profile(const zmp_search_ctx *ctx, double amplitude, double frequency,
                        zmp_profile *p)
{
    if (!isfinite(amplitude) || !(frequency > 0.0))
        return ZMP_E_INVAL;
    zmp_profile_default(p, ctx->cfg.profile);
    p->amplitude = amplitude;
    p->frequency = frequency;
    return ZMP_OK;
}

int zmp_search_cell(zmp_search_ctx *ctx, double amplitude, double frequency, zmp_search_result *out)
{
    if (!ctx || !out)
        return ZMP_E_INVAL;
    zmp_profile p;
    const int rc = cell_profile(ctx, amplitude, frequency, &p);
    return rc != ZMP_OK ? rc : zmp_search_cell_profile(ctx, &p, out);
}

int zmp_search_cell_profile(zmp_search_ctx *ctx, const zmp_profile *driver, zmp_search_result *out)
{
    if (!ctx || !out)
        return ZMP_E_INVAL;
    cell cl;
    int rc = driver_run(ctx, driver, &cl);
    if (rc != ZMP_OK)
        return rc;
    zmp_search_result r = { ZMP_SEARCH_NOT_PREVENTABLE, -1.0, ctx->prefix_peak[ctx->n - 1], -1.0,
                            0 };
    if (r.peak_uncorrected < 1.0) {
        r.status = ZMP_SEARCH_NO_ROLLOVER;
        *out = r;
        return ZMP_OK;
    }
    const double acc = ctx->cfg.accept;
    int found = -1;
    /* Bisection only for Eq. 26: the sine with dwell's two lobes make the
     * peak non-monotonic below its first pass (a preview that triggers on
     * the first lobe can pass where a slightly longer one, triggering on the
     * same lobe later, fails: (-6 deg, 22.35 m/s, 8 deg bank) passes at 0.17 s,
     * fails at 0.18-0.21 s), and the scan is exact. */
    if (ctx->cfg.method == ZMP_SEARCH_LINEAR || cl.driver.kind != ZMP_PROFILE_EVASIVE) {
        for (int p = 0; p < ctx->nprev; p++) {
            r.simulations++;
            if (corrected_peak(ctx, &cl, p, acc) < acc) {
                found = p;
                break;
            }
        }
    } else {
        /* Gallop up from 0 (0, 1, 2, 4, ... steps) to the first passing
         * preview, then bisect between it and the last failing one.  Not
         * from the top: the peak is not monotonic in preview (far too much
         * preview triggers so early that the bank's own drift brings the
         * peak back up), but it is monotonic below its first pass on the
         * paper's grid, which the tests check against the scan. */
        int lo = -1, hi = -1;
        for (int p = 0;; p = p ? 2 * p : 1) {
            if (p > ctx->nprev - 1)
                p = ctx->nprev - 1;
            r.simulations++;
            if (corrected_peak(ctx, &cl, p, acc) < acc) {
                hi = p;
                break;
            }
            lo = p;
            if (p == ctx->nprev - 1)
                break;
        }
        if (hi >= 0) {
            while (hi - lo > 1) {
                const int mid = lo + (hi - lo) / 2;
                r.simulations++;
                if (corrected_peak(ctx, &cl, mid, acc) < acc)
                    hi = mid;
                else
                    lo = mid;
            }
            found = hi;
        }
    }
    if (found >= 0) {
        r.status = ZMP_SEARCH_FOUND;
        r.min_preview = found * ctx->cfg.preview_step;
        r.peak_at_min_preview = corrected_peak(ctx, &cl, found, 0.0);
    }
    *out = r;
    return ZMP_OK;
}

int zmp_search_peaks(zmp_search_ctx *ctx, double amplitude, double frequency, double *peaks,
                     int n_out)
{
    if (!ctx || !peaks || n_out < 0 || n_out > ctx->nprev)
        return ZMP_E_INVAL;
    zmp_profile prof;
    cell cl;
    int rc = cell_profile(ctx, amplitude, frequency, &prof);
    if (rc == ZMP_OK)
        rc = driver_run(ctx, &prof, &cl);
    if (rc != ZMP_OK)
        return rc;
    for (int p = 0; p < n_out; p++)
        peaks[p] = corrected_peak(ctx, &cl, p, 0.0);
    return ZMP_OK;
}

/* Stops a simulation once |current yZMP| reaches the acceptance level,
 * with a value no zmp_status has. */
#define STOPPED 1000
static int stop_at(void *ctx, const zmp_sim_sample *smp)
{
    return fabs(smp->yzmp_now) >= *(const double *)ctx ? STOPPED : 0;
}

/* The paper's upward scan by full simulations, shared by the strategies
 * whose runs the reduced search cannot replay: the uncorrected run first,
 * then candidates i = first..last of the strategy's parameter (MPC: mc's
 * horizon steps; otherwise c's preview, i * step) until one keeps the peak
 * below accept.  *at_min (may be NULL) gets that run's summary. */
static int scan_simulations(const zmp_vehicle *v, zmp_sim_config *c, zmp_strategy strategy,
                            zmp_mpc_config *mc, int first, int last, double step, double accept,
                            zmp_search_result *out, zmp_sim_summary *at_min)
{
    c->strategy = ZMP_STRATEGY_NONE;
    zmp_sim_summary sm;
    int rc = zmp_simulate(v, c, NULL, NULL, &sm);
    if (rc != ZMP_OK)
        return rc;
    zmp_search_result r = { ZMP_SEARCH_NOT_PREVENTABLE, -1.0, sm.peak_now, -1.0, 0 };
    memset(&sm, 0, sizeof sm);
    if (r.peak_uncorrected < 1.0) {
        r.status = ZMP_SEARCH_NO_ROLLOVER;
        first = last + 1;
    }
    c->strategy = strategy;
    double acc = accept;
    for (int i = first; i <= last; i++) {
        if (mc)
            mc->horizon = i;
        else
            c->preview = i * step;
        r.simulations++;
        rc = zmp_simulate(v, c, stop_at, &acc, &sm);
        if (rc != ZMP_OK && rc != STOPPED)
            return rc;
        if (rc == ZMP_OK && sm.peak_now < accept) {
            r.status = ZMP_SEARCH_FOUND;
            r.min_preview = i * step;
            r.peak_at_min_preview = sm.peak_now;
            break;
        }
    }
    if (r.status != ZMP_SEARCH_FOUND)
        memset(&sm, 0, sizeof sm);
    *out = r;
    if (at_min)
        *at_min = sm;
    return ZMP_OK;
}

int zmp_search_horizon_cell(const zmp_vehicle *v, const zmp_sim_config *base, double accept,
                            zmp_search_result *out, zmp_sim_summary *at_min)
{
    if (!v || !base || !base->mpc || !out || !(accept > 0.0) ||
        (base->strategy != ZMP_STRATEGY_MPC && base->strategy != ZMP_STRATEGY_BRAKE_STEER))
        return ZMP_E_INVAL;
    zmp_sim_config c = *base;
    zmp_mpc_config mc = *base->mpc;
    c.mpc = &mc;
    return scan_simulations(v, &c, base->strategy, &mc, 1, ZMP_MPC_N, mc.dt, accept, out, at_min);
}

int zmp_search_mpc_cell(const zmp_vehicle *v, const zmp_scenario *s, const zmp_profile *driver,
                        const zmp_mpc_config *base, double accept, zmp_search_result *out)
{
    if (!v || !s || !driver || !base || !out || !(accept > 0.0))
        return ZMP_E_INVAL;
    zmp_sim_config c;
    zmp_sim_config_default(&c);
    c.scn = *s;
    c.driver = *driver;
    c.strategy = base->brake ? ZMP_STRATEGY_BRAKE_STEER : ZMP_STRATEGY_MPC;
    c.mpc = base;
    return zmp_search_horizon_cell(v, &c, accept, out, NULL);
}

int zmp_search_brake_cell(const zmp_vehicle *v, const zmp_sim_config *base,
                          const zmp_search_config *sc, zmp_search_result *out,
                          zmp_sim_summary *at_min)
{
    if (!v || !base || !sc || !out || !(sc->accept > 0.0) || !(sc->preview_step > 0.0) ||
        !(sc->preview_max >= 0.0) || !isfinite(sc->preview_max))
        return ZMP_E_INVAL;
    const double n = floor(sc->preview_max / sc->preview_step + 0.5);
    if (n >= ZMP_SIM_MAX_PREVIEWS)
        return ZMP_E_TOO_LONG;
    zmp_sim_config c = *base;
    c.mpc = NULL;
    return scan_simulations(v, &c, ZMP_STRATEGY_BRAKE, NULL, 0, (int)n, sc->preview_step,
                            sc->accept, out, at_min);
}
