/*
 * table.c - per-speed tables of preview rows and discrete models: built
 * once (all the matrix exponentials happen here), then read on the
 * real-time path by cubic Hermite interpolation in speed.
 *
 * Why Hermite with exact slopes: the rows carry 1/U terms, and plain linear
 * interpolation on a 0.5 m/s grid errs by up to 6e-4 in normalised yZMP;
 * cubic Hermite with the slope dK/dU taken at every node (central
 * difference of exact rows, which is accurate to ~1e-9) brings the error
 * down by three orders of magnitude at the cost of four rows per look-up.
 */
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Half-width of the central difference that gives dK/dU: small against the
 * grid step, large against rounding (rows are O(1), so ~1e-16/1e-3). */
#define SLOPE_DU 1e-3

#define RL ZMP_ROW_LEN
#define ENTRY (2 * RL)

_Static_assert(ZMP_ROW_LEN == ZMP_NR_MAX + ZMP_NU, "row layout");

void zmp_table_config_default(zmp_table_config *cfg)
{
    cfg->kind = ZMP_MODEL_ROLL;
    cfg->speeds.start = 5.0;
    cfg->speeds.step = 0.5;
    cfg->speeds.n = 81;
    cfg->horizons.start = 0.0;
    cfg->horizons.step = 0.01;
    cfg->horizons.n = 151;
    cfg->dt = 0.0;
    cfg->yaw_moment = 0;
}

static int nr_of(zmp_model_kind k)
{
    int idx[ZMP_NR_MAX], nr = 0;
    (void)zmp_model_reduced_index(k, idx, &nr); /* k is checked by config_ok */
    return nr;
}

static size_t disc_len(int nr)
{
    return (size_t)(nr * nr + nr * ZMP_NU);
}

static int config_ok(const zmp_table_config *c)
{
    return c && c->speeds.n >= 2 && c->speeds.n <= ZMP_TABLE_MAX_SPEEDS && c->speeds.step > 0.0 &&
           c->speeds.start - SLOPE_DU > 0.0 && c->horizons.n >= 1 &&
           c->horizons.n <= ZMP_TABLE_MAX_HORIZONS && c->horizons.start >= 0.0 &&
           (c->horizons.n == 1 || c->horizons.step > 0.0) && c->dt >= 0.0 &&
           isfinite(c->speeds.start + c->speeds.step + c->horizons.start + c->horizons.step +
                    c->dt) &&
           (c->kind == ZMP_MODEL_ROLL || c->kind == ZMP_MODEL_ROLL_LAG ||
            c->kind == ZMP_MODEL_RIGID) &&
           (c->yaw_moment == 0 || c->yaw_moment == 1);
}

/* The model a table is built from at speed U: the bank model, or with
 * yaw_moment the same with M_z as its second input. */
static int table_model(const zmp_vehicle *v, const zmp_table_config *c, double U, zmp_model *out)
{
    zmp_model m;
    const int rc = zmp_model_build(v, c->kind, U, &m);
    if (rc != ZMP_OK)
        return rc;
    if (!c->yaw_moment) {
        *out = m;
        return ZMP_OK;
    }
    return zmp_model_yaw_moment(v, &m, out);
}

size_t zmp_table_size(const zmp_table_config *cfg)
{
    if (!config_ok(cfg))
        return 0;
    const size_t ns = (size_t)cfg->speeds.n, nh = (size_t)cfg->horizons.n;
    size_t bytes = ns * nh * ENTRY * sizeof(double);
    if (cfg->dt > 0.0)
        bytes += ns * 2 * disc_len(nr_of(cfg->kind)) * sizeof(double);
    return bytes;
}

/* Normalised rows at one speed for every horizon, reduced to the interior
 * state, accumulated into the table in place: dst[h * stride + j] =
 * keep * dst[...] + add * row[j].  That is how the value (keep 0, add 1) and
 * the central-difference slope (+1/2du at U+du, then -1/2du at U-du) land
 * without scratch memory, so a table can live in the caller's memory alone.
 * The horizons are walked by multiplying the Van Loan block by its one-step
 * exponential, one expm per speed instead of one per horizon. */
static int rows_at(const zmp_vehicle *v, const zmp_table_config *c, double U,
                   const zmp_reduced *red, double *dst, size_t stride, double keep, double add,
                   double *disc)
{
    zmp_model m;
    int rc = table_model(v, c, U, &m);
    if (rc != ZMP_OK)
        return rc;
    const int n = m.nx, N = n + ZMP_NU;
    double A[ZMP_LA_MAX * ZMP_LA_MAX] = { 0 }, step[ZMP_LA_MAX * ZMP_LA_MAX];
    double E[ZMP_LA_MAX * ZMP_LA_MAX], tmp[ZMP_LA_MAX * ZMP_LA_MAX];
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++)
            A[i * N + j] = m.A[i][j];
        for (int j = 0; j < ZMP_NU; j++)
            A[i * N + n + j] = m.B[i][j];
    }
    double M[ZMP_LA_MAX * ZMP_LA_MAX];
    for (int i = 0; i < N * N; i++)
        M[i] = A[i] * c->horizons.start;
    rc = zmp_la_expm(N, M, E);
    if (rc != ZMP_OK)
        return rc;
    if (c->horizons.n > 1) {
        for (int i = 0; i < N * N; i++)
            M[i] = A[i] * c->horizons.step;
        rc = zmp_la_expm(N, M, step);
        if (rc != ZMP_OK)
            return rc;
    }
    const double inv_ht = 1.0 / m.half_track;
    for (int h = 0; h < c->horizons.n; h++) {
        if (h > 0) {
            zmp_la_matmul(N, N, N, E, step, tmp);
            memcpy(E, tmp, sizeof(double) * (size_t)(N * N));
        }
        double Ap[ZMP_NX_MAX][ZMP_NX_MAX], Bp[ZMP_NX_MAX][ZMP_NU];
        for (int i = 0; i < n; i++) {
            for (int j = 0; j < n; j++)
                Ap[i][j] = E[i * N + j];
            for (int j = 0; j < ZMP_NU; j++)
                Bp[i][j] = E[i * N + n + j];
        }
        zmp_rows r;
        zmp_preview_rows_from(&m, (const double(*)[ZMP_NX_MAX])Ap, (const double(*)[ZMP_NU])Bp, &r);
        double row[RL];
        zmp_reduced_row(red, &r, row);
        double *d = dst + (size_t)h * stride;
        for (int j = 0; j < RL; j++)
            d[j] = (keep != 0.0 ? keep * d[j] : 0.0) + add * (row[j] * inv_ht);
    }
    if (disc && c->dt > 0.0) {
        double Ad[ZMP_NX_MAX][ZMP_NX_MAX], Bd[ZMP_NX_MAX][ZMP_NU];
        zmp_reduced rd;
        rc = zmp_discretize(&m, c->dt, Ad, Bd);
        if (rc == ZMP_OK)
            rc = zmp_model_reduce(&m, (const double(*)[ZMP_NX_MAX])Ad, (const double(*)[ZMP_NU])Bd,
                                  &rd);
        if (rc != ZMP_OK)
            return rc;
        zmp_reduced_pack(&rd, disc, disc + rd.nr * rd.nr);
    }
    return ZMP_OK;
}

int zmp_table_build_into(const zmp_vehicle *v, const zmp_table_config *cfg, void *mem,
                         size_t mem_bytes, zmp_table *out)
{
    if (!v || !out || !mem || !config_ok(cfg))
        return ZMP_E_INVAL;
    const size_t need = zmp_table_size(cfg);
    if (mem_bytes < need)
        return ZMP_E_INVAL;
    zmp_table t;
    memset(&t, 0, sizeof t);
    t.cfg = *cfg;
    /* The reduction and the bank term do not depend on the speed. */
    zmp_model m0;
    zmp_reduced red;
    int rc = table_model(v, cfg, cfg->speeds.start, &m0);
    if (rc == ZMP_OK)
        rc = zmp_model_reduce(&m0, NULL, NULL, &red);
    if (rc != ZMP_OK)
        return rc;
    t.nr = red.nr;
    memcpy(t.ridx, red.idx, sizeof t.ridx);
    t.h_bank = red.h_bank;
    t.inv_half_track = 1.0 / m0.half_track;
    t.inv_du = 1.0 / cfg->speeds.step;
    t.rows = mem;
    const int ns = cfg->speeds.n, nh = cfg->horizons.n, nr = t.nr;
    const size_t dl = disc_len(nr);
    t.disc = cfg->dt > 0.0 ? t.rows + (size_t)ns * nh * ENTRY : NULL;
    t.bytes = need;

    double d0[ZMP_NR_MAX * ZMP_NR_MAX + ZMP_NR_MAX * ZMP_NU];
    double dp[sizeof d0 / sizeof d0[0]], dm[sizeof d0 / sizeof d0[0]];
    const size_t stride = (size_t)ns * ENTRY; /* next horizon, same speed */
    const double half = 0.5 / SLOPE_DU;
    for (int s = 0; s < ns && rc == ZMP_OK; s++) {
        const double U = cfg->speeds.start + s * cfg->speeds.step;
        double *e = t.rows + (size_t)s * ENTRY;
        rc = rows_at(v, cfg, U, &red, e, stride, 0.0, 1.0, d0);
        if (rc == ZMP_OK)
            rc = rows_at(v, cfg, U + SLOPE_DU, &red, e + RL, stride, 0.0, half, dp);
        if (rc == ZMP_OK)
            rc = rows_at(v, cfg, U - SLOPE_DU, &red, e + RL, stride, 1.0, -half, dm);
        if (rc == ZMP_OK && t.disc) {
            double *de = t.disc + (size_t)s * 2 * dl;
            for (size_t j = 0; j < dl; j++) {
                de[j] = d0[j];
                de[dl + j] = (dp[j] - dm[j]) * half;
            }
        }
    }
    if (rc != ZMP_OK)
        return rc;
    *out = t;
    return ZMP_OK;
}

int zmp_table_build(const zmp_vehicle *v, const zmp_table_config *cfg, zmp_table *out)
{
    const size_t need = zmp_table_size(cfg);
    if (!v || !out || need == 0)
        return ZMP_E_INVAL;
    void *mem = malloc(need);
    if (!mem)
        return ZMP_E_NOMEM;
    int rc = zmp_table_build_into(v, cfg, mem, need, out);
    if (rc != ZMP_OK)
        free(mem);
    else
        out->owns = 1;
    return rc;
}

void zmp_table_free(zmp_table *t)
{
    if (!t)
        return;
    if (t->owns)
        free(t->rows); /* disc lives in the same block */
    t->owns = 0;
    t->rows = NULL;
    t->disc = NULL;
    t->bytes = 0;
}

int zmp_table_locate(const zmp_table *t, double U, zmp_speed_pos *pos)
{
    const double x = (U - t->cfg.speeds.start) * t->inv_du;
    const int last = t->cfg.speeds.n - 1;
    /* The grid end is reached through rounding too: allow one ulp-ish. */
    if (!(x >= -1e-9 && x <= last + 1e-9))
        return ZMP_E_OUT_OF_TABLE;
    int cell = (int)x;
    if (cell >= last)
        cell = last - 1;
    if (cell < 0)
        cell = 0;
    double s = x - cell;
    if (s < 0.0)
        s = 0.0;
    if (s > 1.0)
        s = 1.0;
    pos->cell = cell;
    zmp_hermite(s, t->cfg.speeds.step, pos->w);
    return ZMP_OK;
}

/* Horizon-major: a look-up at one horizon reads two neighbouring speed
 * nodes, 256 contiguous bytes, and a slowly changing speed stays in cache. */
static inline const double *entry(const zmp_table *t, int speed, int ih)
{
    return t->rows + ((size_t)ih * (size_t)t->cfg.speeds.n + (size_t)speed) * ENTRY;
}

double zmp_table_eval_at(const zmp_table *t, const zmp_speed_pos *pos, int ih, const double *xr,
                         const double u[ZMP_NU])
{
    const double *e0 = entry(t, pos->cell, ih);
    const double *e1 = e0 + ENTRY; /* the next speed node, adjacent */
    const double *w = pos->w;
    double y = t->h_bank * u[ZMP_U_BANK];
    /* Fold the four Hermite terms into each weight before the dot product:
     * 4 multiply-adds per state, no intermediate row. */
    for (int i = 0; i < t->nr; i++)
        y += (w[0] * e0[i] + w[1] * e0[RL + i] + w[2] * e1[i] + w[3] * e1[RL + i]) * xr[i];
    for (int j = 0; j < ZMP_NU; j++) {
        const int i = ZMP_NR_MAX + j;
        y += (w[0] * e0[i] + w[1] * e0[RL + i] + w[2] * e1[i] + w[3] * e1[RL + i]) * u[j];
    }
    return y;
}

int zmp_table_eval(const zmp_table *t, double U, int ih, const double *xr, const double u[ZMP_NU],
                   double *yzmp_norm)
{
    if (!t || !t->rows || !xr || !u || !yzmp_norm || ih < 0 || ih >= t->cfg.horizons.n)
        return ZMP_E_INVAL;
    zmp_speed_pos pos;
    int rc = zmp_table_locate(t, U, &pos);
    if (rc != ZMP_OK)
        return rc;
    *yzmp_norm = zmp_table_eval_at(t, &pos, ih, xr, u);
    return ZMP_OK;
}

void zmp_table_row_at(const zmp_table *t, const zmp_speed_pos *pos, int ih, double row[ZMP_ROW_LEN])
{
    const double *e0 = entry(t, pos->cell, ih);
    const double *e1 = entry(t, pos->cell + 1, ih);
    const double *w = pos->w;
    for (int i = 0; i < RL; i++)
        row[i] = w[0] * e0[i] + w[1] * e0[RL + i] + w[2] * e1[i] + w[3] * e1[RL + i];
}

int zmp_table_disc_at(const zmp_table *t, const zmp_speed_pos *pos,
                      double ad[ZMP_NR_MAX][ZMP_NR_MAX], double bd[ZMP_NR_MAX][ZMP_NU])
{
    if (!t || !t->disc || !pos || !ad || !bd)
        return ZMP_E_INVAL;
    const int nr = t->nr;
    const size_t dl = disc_len(nr);
    const double *e0 = t->disc + (size_t)pos->cell * 2 * dl;
    const double *e1 = e0 + 2 * dl;
    const double *w = pos->w;
    for (int i = 0; i < nr; i++) {
        for (int j = 0; j < nr; j++) {
            const size_t k = (size_t)(i * nr + j);
            ad[i][j] = w[0] * e0[k] + w[1] * e0[dl + k] + w[2] * e1[k] + w[3] * e1[dl + k];
        }
        for (int j = 0; j < ZMP_NU; j++) {
            const size_t k = (size_t)(nr * nr + i * ZMP_NU + j);
            bd[i][j] = w[0] * e0[k] + w[1] * e0[dl + k] + w[2] * e1[k] + w[3] * e1[dl + k];
        }
    }
    return ZMP_OK;
}

int zmp_table_horizon_index(const zmp_table *t, double T, int *ih)
{
    if (!t || !ih || !isfinite(T))
        return ZMP_E_INVAL;
    const zmp_grid *g = &t->cfg.horizons;
    double k = g->n == 1 ? 0.0 : (T - g->start) / g->step;
    if (!(k > -1.0 && k < (double)g->n))
        return ZMP_E_OUT_OF_TABLE; /* before lround: it is unspecified far out */
    long r = lround(k);
    if (g->n == 1 && fabs(T - g->start) > 1e-9)
        return ZMP_E_OUT_OF_TABLE;
    if (r < 0 || r >= g->n)
        return ZMP_E_OUT_OF_TABLE;
    *ih = (int)r;
    return ZMP_OK;
}
