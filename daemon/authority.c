/*
 * authority.c - [limits]: amplitude, rate and duration of an actuator request.
 */
#include <math.h>
#include "authority.h"

void zmpd_limiter_start(zmpd_limiter *l, double t, double from)
{
    l->t0 = t;
    l->last = from;
    l->last_t = t;
    l->cut = 0;
}

double zmpd_limiter_apply(zmpd_limiter *l, const zmpd_authority *a, double req, double t,
                          double period, int running, double from, int *first_cut)
{
    /* A request that is not a number is no request: it goes back as it
     * came (the encoder refuses it, a release goes out), and the state is
     * left as the last real one, whose rate the next request is held to. */
    if (!isfinite(req)) {
        *first_cut = 0;
        return req;
    }
    const double dt = running && t > l->last_t ? t - l->last_t : period;
    const double step = a->rate * dt;
    const double prev = running ? l->last : from;
    l->last_t = t;
    double r = req;
    if (r > prev + step)
        r = prev + step;
    if (r < prev - step)
        r = prev - step;
    if (r > a->max)
        r = a->max;
    if (r < -a->max)
        r = -a->max;
    *first_cut = r != req && !l->cut;
    if (r != req)
        l->cut = 1;
    l->last = r;
    return r;
}

int zmpd_limiter_expired(const zmpd_limiter *l, const zmpd_authority *a, double t)
{
    return t - l->t0 > a->duration;
}
