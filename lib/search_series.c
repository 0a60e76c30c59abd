/*
 * search_series.c - the minimum-preview question of section 4 asked of a
 * sampled input series (a script of docs/scenarios.md): steering, speed and
 * bank vary along the run, and the model follows each sample's speed.
 *
 * search.c shares one driver-only run across every preview because its
 * model is fixed; here the previewed rows change with the speed, so each
 * candidate preview is its own zmp_simulate_series run.  A failing preview
 * stops at the sample its peak reaches the acceptance level.  The scan is
 * linear: a script's peak is not monotonic in the preview (a sine with
 * dwell's second lobe, a bank drift late in the run), so bisection could
 * skip the smallest passing preview.
 */
#include "internal.h"

#include <math.h>

/* Returned by the sink to stop a run: no zmp_status has this value. */
#define STOPPED 1000

static int stop_at(void *ctx, const zmp_sim_sample *smp)
{
    return fabs(smp->yzmp_now) >= *(const double *)ctx ? STOPPED : 0;
}

/* Peak |current yZMP| of the run with preview T (stopped at stop > 0). */
static int peak_at(const zmp_vehicle *v, const zmp_series_config *c, const zmp_input *in, long n,
                   double T, double stop, double *peak)
{
    zmp_series_config r = *c;
    r.preview = T;
    zmp_sim_summary s;
    const int rc = zmp_simulate_series(v, &r, in, n, stop > 0.0 ? stop_at : NULL, &stop, &s);
    if (rc != ZMP_OK && rc != STOPPED)
        return rc;
    *peak = s.peak_now;
    return ZMP_OK;
}

int zmp_search_series(const zmp_vehicle *v, const zmp_series_config *c, const zmp_input *in, long n,
                      const zmp_search_config *sc, zmp_search_result *out)
{
    if (!v || !c || !in || !sc || !out || c->guard.strategy == ZMP_STRATEGY_NONE ||
        c->guard.strategy == ZMP_STRATEGY_MPC || c->guard.strategy == ZMP_STRATEGY_BRAKE_STEER ||
        !(sc->accept > 0.0) || !isfinite(sc->accept) || !(sc->preview_step > 0.0) ||
        !(sc->preview_max >= 0.0) || !isfinite(sc->preview_max))
        return ZMP_E_INVAL;
    const double npd = sc->preview_max / sc->preview_step;
    if (!(npd < ZMP_SIM_MAX_PREVIEWS))
        return ZMP_E_TOO_LONG;
    const int np = (int)lround(npd) + 1;

    zmp_series_config none = *c;
    none.guard.strategy = ZMP_STRATEGY_NONE;
    zmp_search_result r = { ZMP_SEARCH_NOT_PREVENTABLE, -1.0, 0.0, -1.0, 0 };
    int rc = peak_at(v, &none, in, n, 0.0, 0.0, &r.peak_uncorrected);
    if (rc != ZMP_OK)
        return rc;
    if (r.peak_uncorrected < 1.0) {
        r.status = ZMP_SEARCH_NO_ROLLOVER;
        *out = r;
        return ZMP_OK;
    }
    for (int p = 0; p < np; p++) {
        double peak;
        r.simulations++;
        if ((rc = peak_at(v, c, in, n, p * sc->preview_step, sc->accept, &peak)) != ZMP_OK)
            return rc;
        if (peak < sc->accept) {
            r.status = ZMP_SEARCH_FOUND;
            r.min_preview = p * sc->preview_step;
            r.peak_at_min_preview = peak; /* the run was not stopped */
            break;
        }
    }
    *out = r;
    return ZMP_OK;
}

int zmp_search_series_peaks(const zmp_vehicle *v, const zmp_series_config *c, const zmp_input *in,
                            long n, double preview_step, double *peaks, int n_out)
{
    if (!v || !c || !in || !peaks || n_out < 0 || n_out > ZMP_SIM_MAX_PREVIEWS ||
        !(preview_step > 0.0) || !isfinite(preview_step))
        return ZMP_E_INVAL;
    double tmp[ZMP_SIM_MAX_PREVIEWS];
    for (int p = 0; p < n_out; p++) {
        const int rc = peak_at(v, c, in, n, p * preview_step, 0.0, &tmp[p]);
        if (rc != ZMP_OK)
            return rc;
    }
    for (int p = 0; p < n_out; p++)
        peaks[p] = tmp[p];
    return ZMP_OK;
}
