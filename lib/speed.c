/*
 * speed.c - the linear model stepped at a varying speed: exact ZOH models
 * on a speed grid anchored at the run's first speed, built once as the
 * speed crosses their nodes and blended linearly in between, so a braking
 * manoeuvre costs one model build per ZMP_SPEED_STEP crossed, not one
 * matrix exponential per sample.
 */
#include "internal.h"

#include <limits.h>
#include <math.h>
#include <string.h>

static int build_node(const zmp_stepper *s, double U, zmp_speed_node *n)
{
    zmp_model m;
    int rc = zmp_model_build(&s->vehicle, s->kind, U, &m);
    if (rc != ZMP_OK)
        return rc;
    if ((rc = zmp_discretize(&m, s->dt, n->ad, n->bd)) != ZMP_OK ||
        (rc = zmp_preview_rows(&m, 0.0, ZMP_BP_EXACT, &n->now)) != ZMP_OK ||
        (rc = zmp_preview_rows(&m, s->preview, ZMP_BP_EXACT, &n->prev)) != ZMP_OK)
        return rc;
    n->speed = U;
    if (!s->yaw_moment)
        return ZMP_OK;
    /* the moment model's input 1 is M_z: its columns beside the bank's */
    zmp_model mm;
    double ad[ZMP_NX_MAX][ZMP_NX_MAX], bd[ZMP_NX_MAX][ZMP_NU];
    zmp_rows now, prev;
    if ((rc = zmp_model_yaw_moment(&s->vehicle, &m, &mm)) != ZMP_OK ||
        (rc = zmp_discretize(&mm, s->dt, ad, bd)) != ZMP_OK ||
        (rc = zmp_preview_rows(&mm, 0.0, ZMP_BP_EXACT, &now)) != ZMP_OK ||
        (rc = zmp_preview_rows(&mm, s->preview, ZMP_BP_EXACT, &prev)) != ZMP_OK)
        return rc;
    for (int i = 0; i < ZMP_NX_MAX; i++)
        n->bd_mz[i] = bd[i][ZMP_U_BANK];
    n->ku_mz_now = now.ku[ZMP_U_BANK];
    n->ku_mz_prev = prev.ku[ZMP_U_BANK];
    return ZMP_OK;
}

int zmp_stepper_init(zmp_stepper *s, const zmp_vehicle *v, zmp_model_kind kind, double dt,
                     double preview, double U0)
{
    if (!s || !v || !(dt > 0.0) || !isfinite(dt) || !(preview >= 0.0) || !isfinite(preview) ||
        !(U0 >= ZMP_SPEED_MIN) || !isfinite(U0))
        return ZMP_E_INVAL;
    zmp_stepper t;
    memset(&t, 0, sizeof t);
    t.vehicle = *v;
    t.kind = kind;
    t.dt = dt;
    t.preview = preview;
    t.base = U0;
    t.step = ZMP_SPEED_STEP;
    zmp_model m;
    int rc = zmp_model_build(v, kind, U0, &m);
    if (rc != ZMP_OK)
        return rc;
    t.nx = m.nx;
    t.half_track = m.half_track;
    if ((rc = build_node(&t, U0, &t.node[0])) != ZMP_OK)
        return rc;
    t.k[0] = 0;
    for (int i = 1; i < ZMP_SPEED_CACHE; i++)
        t.k[i] = LONG_MIN;
    t.builds = 1;
    t.speed = U0;
    t.cur = t.node[0];
    *s = t;
    return ZMP_OK;
}

/* The cached node of grid index k; a build evicts the slot farthest from
 * k in speed (an empty one first), so speed noise around a node and a
 * monotone brake both build each node once. */
static int node_at(zmp_stepper *s, long k, const zmp_speed_node **out)
{
    int slot = 0;
    double far = -1.0;
    for (int i = 0; i < ZMP_SPEED_CACHE; i++) {
        if (s->k[i] == k) {
            *out = &s->node[i];
            return ZMP_OK;
        }
        const double d = s->k[i] == LONG_MIN ? 1e300 : fabs((double)s->k[i] - (double)k);
        if (d > far) {
            far = d;
            slot = i;
        }
    }
    const int rc = build_node(s, s->base + (double)k * s->step, &s->node[slot]);
    if (rc != ZMP_OK) {
        s->k[slot] = LONG_MIN;
        return rc;
    }
    s->k[slot] = k;
    s->builds++;
    *out = &s->node[slot];
    return ZMP_OK;
}

static void blend(const zmp_speed_node *a, const zmp_speed_node *b, double w, zmp_speed_node *out)
{
    const double wa = 1.0 - w;
    for (int i = 0; i < ZMP_NX_MAX; i++) {
        for (int j = 0; j < ZMP_NX_MAX; j++)
            out->ad[i][j] = wa * a->ad[i][j] + w * b->ad[i][j];
        for (int j = 0; j < ZMP_NU; j++)
            out->bd[i][j] = wa * a->bd[i][j] + w * b->bd[i][j];
        out->now.kx[i] = wa * a->now.kx[i] + w * b->now.kx[i];
        out->prev.kx[i] = wa * a->prev.kx[i] + w * b->prev.kx[i];
    }
    for (int j = 0; j < ZMP_NU; j++) {
        out->now.ku[j] = wa * a->now.ku[j] + w * b->now.ku[j];
        out->prev.ku[j] = wa * a->prev.ku[j] + w * b->prev.ku[j];
    }
    for (int i = 0; i < ZMP_NX_MAX; i++)
        out->bd_mz[i] = wa * a->bd_mz[i] + w * b->bd_mz[i];
    out->ku_mz_now = wa * a->ku_mz_now + w * b->ku_mz_now;
    out->ku_mz_prev = wa * a->ku_mz_prev + w * b->ku_mz_prev;
    out->now.nx = out->prev.nx = a->now.nx;
    out->now.h_bank = a->now.h_bank;
    out->prev.h_bank = a->prev.h_bank;
}

int zmp_stepper_set_speed(zmp_stepper *s, double U)
{
    if (!s || !(U >= ZMP_SPEED_MIN) || !isfinite(U))
        return ZMP_E_INVAL;
    if (U == s->speed)
        return ZMP_OK;
    const double pos = (U - s->base) / s->step;
    if (!(fabs(pos) < 1e9))
        return ZMP_E_INVAL;
    const long k = (long)floor(pos);
    const double w = pos - (double)k;
    const zmp_speed_node *a, *b;
    int rc = node_at(s, k, &a);
    if (rc != ZMP_OK)
        return rc;
    if (w == 0.0) {
        s->cur = *a;
    } else {
        /* a is 1 from k + 1 and two of the four slots are farther: a stays */
        if ((rc = node_at(s, k + 1, &b)) != ZMP_OK)
            return rc;
        blend(a, b, w, &s->cur);
    }
    s->cur.speed = U;
    s->speed = U;
    return ZMP_OK;
}

void zmp_stepper_yzmp(const zmp_stepper *s, const double *x, const double u[ZMP_NU], double *now,
                      double *preview)
{
    const double inv_ht = 1.0 / s->half_track;
    if (now)
        *now = zmp_rows_eval(&s->cur.now, x, u) * inv_ht;
    if (preview)
        *preview = zmp_rows_eval(&s->cur.prev, x, u) * inv_ht;
}

void zmp_stepper_step(const zmp_stepper *s, const double *x, const double u[ZMP_NU], double *xn)
{
    for (int i = 0; i < s->nx; i++) {
        double a = s->cur.bd[i][0] * u[0] + s->cur.bd[i][1] * u[1];
        for (int j = 0; j < s->nx; j++)
            a += s->cur.ad[i][j] * x[j];
        xn[i] = a;
    }
}

int zmp_stepper_add_yaw_moment(zmp_stepper *s)
{
    if (!s || !(s->nx > 0))
        return ZMP_E_INVAL;
    if (s->yaw_moment)
        return ZMP_OK;
    zmp_stepper t = *s;
    t.yaw_moment = 1;
    for (int i = 0; i < ZMP_SPEED_CACHE; i++) {
        if (t.k[i] == LONG_MIN)
            continue;
        const int rc = build_node(&t, t.base + (double)t.k[i] * t.step, &t.node[i]);
        if (rc != ZMP_OK)
            return rc;
        t.builds++;
    }
    const double U = t.speed;
    t.speed = NAN; /* the model in use again, from the rebuilt nodes */
    const int rc = zmp_stepper_set_speed(&t, U);
    if (rc != ZMP_OK)
        return rc;
    *s = t;
    return ZMP_OK;
}

void zmp_stepper_yzmp_mz(const zmp_stepper *s, const double *x, const double u[ZMP_NU], double mz,
                         double *now, double *preview)
{
    const double inv_ht = 1.0 / s->half_track;
    zmp_stepper_yzmp(s, x, u, now, preview);
    if (now)
        *now += s->cur.ku_mz_now * mz * inv_ht;
    if (preview)
        *preview += s->cur.ku_mz_prev * mz * inv_ht;
}

void zmp_stepper_step_mz(const zmp_stepper *s, const double *x, const double u[ZMP_NU], double mz,
                         double *xn)
{
    zmp_stepper_step(s, x, u, xn);
    for (int i = 0; i < s->nx; i++)
        xn[i] += s->cur.bd_mz[i] * mz;
}
