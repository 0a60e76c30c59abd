/*
 * authority.h - the authority of a request zmpd sends to an actuator
 * ([limits]): bounded in amplitude, in rate against what it sent last (or
 * what the actuator held when the request started), and in duration from
 * its start.  The steering correction and the brake request both go
 * through it, each with its own bounds and state.
 */
#ifndef ZMPD_AUTHORITY_H
#define ZMPD_AUTHORITY_H

typedef struct zmpd_authority {
    double max;      /* |request| */
    double rate;     /* change per second */
    double duration; /* s, from the start */
} zmpd_authority;

typedef struct zmpd_limiter {
    double t0;     /* guard time of the start */
    double last;   /* last request sent ... */
    double last_t; /* ... at this guard time */
    int cut;       /* a limit cut this request (reported once) */
} zmpd_limiter;

/* A request starts at guard time t from what the actuator holds. */
void zmpd_limiter_start(zmpd_limiter *l, double t, double from);
/* The request req at guard time t bounded in amplitude and rate: it moves
 * at most rate x the time since the last one (one period from `from`, the
 * actuator's value, when not running yet).  *first_cut is 1 the first time
 * a limit cuts this request (to count and log it once).  A non-finite req
 * is returned as it is and changes no state. */
double zmpd_limiter_apply(zmpd_limiter *l, const zmpd_authority *a, double req, double t,
                          double period, int running, double from, int *first_cut);
/* 1 when the request has run longer than its duration at guard time t. */
int zmpd_limiter_expired(const zmpd_limiter *l, const zmpd_authority *a, double t);

#endif /* ZMPD_AUTHORITY_H */
