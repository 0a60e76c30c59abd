/*
 * mpc.c - the MPC guard strategy: the least intrusive steering that keeps
 * the predicted yZMP within bounds, as a QP solved by the OSQP solver that
 * lib/mpc_codegen.py generates at build time (embedded mode 2: the matrices
 * change with speed, the symbolic factorisation does not).  This file only
 * writes the model into the generated solver's data and reads the answer;
 * the QP's layout comes from the generated zmp_mpc_layout.h, so it lives in
 * one place.  No allocation: the solvers are static, one per slot.
 */
#include "internal.h"

#include <math.h>
#include <stdatomic.h>
#include <string.h>

#include "osqp.h"
#include "zmp_mpc_layout.h"

_Static_assert(ZMP_MPC_GEN_N == ZMP_MPC_N, "ZMP_MPC_N differs from the generated solver's");
_Static_assert(ZMP_MPC_GEN_SLOTS == ZMP_MPC_SLOTS, "ZMP_MPC_SLOTS differs from the generator's");

#define N ZMP_MPC_N
#define NR ZMP_NR_MAX
#define NVAR ZMP_MPC_GEN_NVAR
#define NCON ZMP_MPC_GEN_NCON
_Static_assert(NVAR == N && NCON == 3 * N + 1, "the condensed layout of lib/mpc_codegen.py");
/* The QP works in degrees of steering: OSQP's absolute tolerance (1e-3)
 * then means 1e-3 deg, and its entries have magnitudes near yZMP's. */
#define RAD_PER_UNIT (ZMP_PI / 180.0)

static OSQPSolver *const solvers[ZMP_MPC_SLOTS] = ZMP_MPC_GEN_SOLVERS;
static atomic_int slot_taken[ZMP_MPC_SLOTS];
/* Each slot's generated rho, kept at its first claim: adaptive rho moves it
 * during solves, and a run must not depend on what ran in its slot before
 * (a sweep's cells would then depend on their order). */
static double rho_generated[ZMP_MPC_SLOTS];

void zmp_mpc_config_default(zmp_mpc_config *c)
{
    c->dt = 0.02;
    c->horizon = 17; /* 0.34 s: the paper's 0.33 s case */
    c->y_max = 0.9;
    c->rho = 1.0;
    c->max_angle = 35.0 * ZMP_PI / 180.0;
    c->max_rate = 720.0 / 17.0 * ZMP_PI / 180.0;
    c->period = 0.01;
    c->max_iter = 4000;
    c->brake = 0;
    c->rho_brake = ZMP_MPC_RHO_BRAKE;
    c->brake_force_max = 0.0; /* a brake config needs the vehicle's */
    c->brake_rate = 0.0;
}

static int config_ok(const zmp_mpc_config *c)
{
    return c && c->dt > 0.0 && c->dt <= 1.0 && c->horizon >= 1 && c->horizon <= N &&
           c->y_max > 0.0 && c->y_max < 10.0 && c->rho >= 0.0 && c->rho < 1e6 &&
           c->max_angle > 0.0 && c->max_angle < 1.6 && c->max_rate > 0.0 && c->max_rate < 100.0 &&
           c->period > 0.0 && c->period <= 1.0 && c->max_iter >= 1 && c->max_iter <= 1000000 &&
           (c->brake == 0 || c->brake == 1) && c->rho_brake > 0.0 && c->rho_brake < 1e6 &&
           (!c->brake || (c->brake_force_max > 0.0 && c->brake_force_max < 1e6 &&
                          c->brake_rate > 0.0 && c->brake_rate < 1e8));
}

/* P = 2 (I + rho D'D) over the steering, D the difference operator with
 * d_0 - d_now in its first row; upper triangle, generated order. */
static void p_values(const zmp_mpc_config *c, OSQPFloat px[ZMP_MPC_GEN_PNNZ])
{
    for (int k = 0; k < ZMP_MPC_GEN_PNNZ; k++) {
        const int r = zmp_mpc_p_rc[k][0], col = zmp_mpc_p_rc[k][1];
        px[k] = r == col ? 2.0 * (1.0 + c->rho * (r < N - 1 ? 2.0 : 1.0)) : -2.0 * c->rho;
    }
}

int zmp_mpc_init(zmp_mpc *m, const zmp_mpc_config *c)
{
    if (!m || !config_ok(c) || c->brake) /* brake+steer: not built yet */
        return ZMP_E_INVAL;
    memset(m, 0, sizeof *m);
    m->slot = -1;
    m->speed = NAN;
    for (int s = 0; s < ZMP_MPC_SLOTS; s++) {
        int free_ = 0;
        if (atomic_compare_exchange_strong(&slot_taken[s], &free_, 1)) {
            m->slot = s;
            break;
        }
    }
    if (m->slot < 0)
        return ZMP_E_BUSY;
    m->cfg = *c;
    OSQPSolver *sv = solvers[m->slot];
    sv->settings->max_iter = c->max_iter;
    osqp_cold_start(sv);
    if (rho_generated[m->slot] == 0.0)
        rho_generated[m->slot] = sv->settings->rho;
    else if (sv->settings->rho != rho_generated[m->slot] &&
             osqp_update_rho(sv, rho_generated[m->slot])) {
        zmp_mpc_release(m);
        return ZMP_E_SINGULAR;
    }
    OSQPFloat px[ZMP_MPC_GEN_PNNZ];
    p_values(c, px);
    if (osqp_update_data_mat(sv, px, OSQP_NULL, ZMP_MPC_GEN_PNNZ, OSQP_NULL, OSQP_NULL, 0)) {
        zmp_mpc_release(m);
        return ZMP_E_SINGULAR;
    }
    return ZMP_OK;
}

void zmp_mpc_release(zmp_mpc *m)
{
    if (!m || m->slot < 0 || m->slot >= ZMP_MPC_SLOTS)
        return;
    atomic_store(&slot_taken[m->slot], 0);
    m->slot = -1;
}

int zmp_mpc_set_model(zmp_mpc *m, double U, int nr,
                      double ad[ZMP_NR_MAX][ZMP_NR_MAX], /* read only (C11 has no */
                      double bd[ZMP_NR_MAX][ZMP_NU],     /* const 2-D parameters) */
                      const double row[ZMP_ROW_LEN], double h_bank_norm)
{
    if (!m || m->slot < 0 || m->cfg.brake || !ad || !bd || !row || nr < 1 || nr > NR ||
        !isfinite(U) || !isfinite(h_bank_norm))
        return ZMP_E_INVAL;
    double s = h_bank_norm + row[NR + 1];
    for (int i = 0; i < nr; i++) {
        s += row[i];
        for (int j = 0; j < nr; j++)
            s += ad[i][j];
        s += bd[i][0] + bd[i][1];
    }
    if (!isfinite(s + row[NR]))
        return ZMP_E_INVAL;
    /* Unused states (nr < NR) get zero dynamics and weights: they stay 0. */
    memset(m->ad, 0, sizeof m->ad);
    memset(m->bd, 0, sizeof m->bd);
    memset(m->c, 0, sizeof m->c);
    for (int i = 0; i < nr; i++) {
        for (int j = 0; j < nr; j++)
            m->ad[i][j] = ad[i][j];
        m->bd[i][0] = bd[i][0];
        m->bd[i][1] = bd[i][1];
        m->c[i] = row[i];
    }
    m->nr = nr;
    m->d = row[NR];
    m->e = row[NR + 1] + h_bank_norm;
    m->speed = U;

    /* Markov parameters: yZMP_k per rad of steering on step j alone is
     * h[k - j] = c Ad^(k-j-1) bd (k > j), plus d where that step's steering
     * is the one in effect at k (the last one is held at k = N). */
    double h[N + 1], x[NR], xn[NR];
    h[0] = 0.0;
    for (int i = 0; i < NR; i++)
        x[i] = m->bd[i][0];
    for (int k = 1; k <= N; k++) {
        double y = 0.0;
        for (int i = 0; i < NR; i++)
            y += m->c[i] * x[i];
        h[k] = y;
        for (int i = 0; i < NR; i++) {
            double a = 0.0;
            for (int j = 0; j < NR; j++)
                a += m->ad[i][j] * x[j];
            xn[i] = a;
        }
        memcpy(x, xn, sizeof x);
    }
    OSQPFloat ax[ZMP_MPC_GEN_ANNZ];
    for (int k = 0; k <= N; k++)
        m->gain[k] = 0.0;
    for (int e = 0; e < ZMP_MPC_GEN_ANNZ; e++) {
        const int k = zmp_mpc_a_code[e][1], j = zmp_mpc_a_code[e][2];
        switch (zmp_mpc_a_code[e][0]) {
        case ZMP_MPC_A_ONE: ax[e] = 1.0; break;
        case ZMP_MPC_A_MINUS_ONE: ax[e] = -1.0; break;
        default: {
            const double hk = h[k - j] + (j == (k < N ? k : N - 1) ? m->d : 0.0);
            m->gain[k] += hk;
            ax[e] = hk * RAD_PER_UNIT;
            break;
        }
        }
    }
    /* The update recomputes OSQP's scaling from P, A and q: P is given
     * again (rescaling the one in the workspace would carry its rounding
     * from model to model) and q is zeroed first, as generated (else the
     * scaling, and every solve after it, would depend on the last QP of
     * whatever ran in this slot before). */
    OSQPFloat px[ZMP_MPC_GEN_PNNZ], q0[NVAR];
    p_values(&m->cfg, px);
    for (int k = 0; k < NVAR; k++)
        q0[k] = 0.0;
    if (osqp_update_data_vec(solvers[m->slot], q0, OSQP_NULL, OSQP_NULL) ||
        osqp_update_data_mat(solvers[m->slot], px, OSQP_NULL, ZMP_MPC_GEN_PNNZ, ax, OSQP_NULL,
                             ZMP_MPC_GEN_ANNZ))
        return ZMP_E_SINGULAR;
    return ZMP_OK;
}

int zmp_mpc_set_vehicle(zmp_mpc *m, const zmp_vehicle *v, zmp_model_kind kind, double U)
{
    if (!m || !v)
        return ZMP_E_INVAL;
    zmp_model mdl;
    int rc = zmp_model_build(v, kind, U, &mdl);
    if (rc != ZMP_OK)
        return rc;
    double Ad[ZMP_NX_MAX][ZMP_NX_MAX], Bd[ZMP_NX_MAX][ZMP_NU];
    zmp_rows now;
    zmp_reduced r;
    if ((rc = zmp_discretize(&mdl, m->cfg.dt, Ad, Bd)) != ZMP_OK ||
        (rc = zmp_preview_rows(&mdl, 0.0, ZMP_BP_EXACT, &now)) != ZMP_OK ||
        (rc = zmp_model_reduce(&mdl, (const double(*)[ZMP_NX_MAX])Ad, (const double(*)[ZMP_NU])Bd,
                               &r)) != ZMP_OK)
        return rc;
    double row[ZMP_ROW_LEN];
    zmp_reduced_row(&r, &now, row); /* metres: normalised here, as the search does */
    for (int i = 0; i < ZMP_ROW_LEN; i++)
        row[i] /= mdl.half_track;
    return zmp_mpc_set_model(m, U, r.nr, r.a, r.b, row, now.h_bank / mdl.half_track);
}

int zmp_mpc_set_speed(zmp_mpc *m, const zmp_table *t, double U, double speed_tol)
{
    if (!m || !t || !t->disc || !isfinite(U) || !(speed_tol >= 0.0) ||
        fabs(t->cfg.dt - m->cfg.dt) > 1e-12 * m->cfg.dt)
        return ZMP_E_INVAL;
    if (fabs(U - m->speed) <= speed_tol)
        return ZMP_OK;
    zmp_speed_pos pos;
    int rc = zmp_table_locate(t, U, &pos);
    if (rc != ZMP_OK)
        return rc;
    int ih;
    if ((rc = zmp_table_horizon_index(t, 0.0, &ih)) != ZMP_OK)
        return rc;
    double ad[NR][NR], bd[NR][ZMP_NU], row[ZMP_ROW_LEN];
    if ((rc = zmp_table_disc_at(t, &pos, ad, bd)) != ZMP_OK)
        return rc;
    zmp_table_row_at(t, &pos, ih, row);
    return zmp_mpc_set_model(m, U, t->nr, ad, bd, row, t->h_bank); /* normalised */
}

/* yZMP_k, k = 0..N, with the steering held at delta from state x0. */
static void predict_held(const zmp_mpc *m, const double *x0, double bank, double delta,
                         double y[N + 1])
{
    double x[NR] = { 0 }, xn[NR];
    for (int i = 0; i < m->nr; i++)
        x[i] = x0[i];
    for (int k = 0; k <= N; k++) {
        double v = m->d * delta + m->e * bank;
        for (int i = 0; i < NR; i++)
            v += m->c[i] * x[i];
        y[k] = v;
        for (int i = 0; i < NR; i++) {
            double a = m->bd[i][0] * delta + m->bd[i][1] * bank;
            for (int j = 0; j < NR; j++)
                a += m->ad[i][j] * x[j];
            xn[i] = a;
        }
        memcpy(x, xn, sizeof x);
    }
}

/* yZMP_k, k = 0..N, for a plan in the QP's units (deg), one step each,
 * the last one held. */
static void predict_plan(const zmp_mpc *m, const double *x0, double bank, const OSQPFloat *plan,
                         double y[N + 1])
{
    double x[NR] = { 0 }, xn[NR];
    for (int i = 0; i < m->nr; i++)
        x[i] = x0[i];
    for (int k = 0; k <= N; k++) {
        const double dk = plan[k < N ? k : N - 1] * RAD_PER_UNIT;
        double v = m->d * dk + m->e * bank;
        for (int i = 0; i < NR; i++)
            v += m->c[i] * x[i];
        y[k] = v;
        for (int i = 0; i < NR; i++) {
            double a = m->bd[i][0] * dk + m->bd[i][1] * bank;
            for (int j = 0; j < NR; j++)
                a += m->ad[i][j] * x[j];
            xn[i] = a;
        }
        memcpy(x, xn, sizeof x);
    }
}

/* Largest |y_k| - y_max over the constrained steps and where. */
static double worst(const zmp_mpc *m, const double y[N + 1], int *at)
{
    double w = -INFINITY;
    for (int k = 0; k <= m->cfg.horizon; k++)
        if (fabs(y[k]) - m->cfg.y_max > w) {
            w = fabs(y[k]) - m->cfg.y_max;
            *at = k;
        }
    return w;
}

static double clamp(double v, double lo, double hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

int zmp_mpc_step(zmp_mpc *m, const double *xr, double bank, double delta_now, double delta_driver,
                 int overriding, zmp_mpc_result *out)
{
    if (!m || !xr || !out || m->slot < 0 || !isfinite(m->speed) || !isfinite(bank) ||
        !isfinite(delta_now) || !isfinite(delta_driver))
        return ZMP_E_INVAL;
    for (int i = 0; i < m->nr; i++)
        if (!isfinite(xr[i]))
            return ZMP_E_INVAL;
    const zmp_mpc_config *c = &m->cfg;
    const double amax = c->max_angle, step0 = c->max_rate * c->period;
    const double stepk = c->max_rate * c->dt;
    const double now = clamp(delta_now, -amax, amax);
    double y[N + 1];
    int at = 0;
    predict_held(m, xr, bank, delta_driver, y);
    const double w_drv = worst(m, y, &at);
    out->y_driver = w_drv + c->y_max;
    out->iterations = 0;
    out->prim_res = out->dual_res = 0.0;
    out->force = 0.0;
    if (w_drv <= 0.0 && (!overriding || fabs(delta_driver - delta_now) <= step0)) {
        out->delta = delta_driver;
        out->status = ZMP_MPC_DRIVER;
        out->y_plan = out->y_driver;
        return ZMP_OK;
    }

    /* Bounds and linear cost in the QP's units (deg): yZMP_k is its free
     * response (steering 0) plus the steering's part. */
    OSQPFloat q[NVAR], l[NCON], u[NCON];
    const double drv = clamp(delta_driver, -amax, amax) / RAD_PER_UNIT;
    const double nowu = now / RAD_PER_UNIT;
    for (int k = 0; k < N; k++)
        q[k] = -2.0 * drv;
    q[0] -= 2.0 * c->rho * nowu;
    double yfree[N + 1];
    predict_held(m, xr, bank, 0.0, yfree);
    for (int k = 0; k <= N; k++) {
        const int on = k <= c->horizon;
        l[ZMP_MPC_ROW_Y + k] = on ? -c->y_max - yfree[k] : -OSQP_INFTY;
        u[ZMP_MPC_ROW_Y + k] = on ? c->y_max - yfree[k] : OSQP_INFTY;
    }
    for (int k = 0; k < N; k++) {
        const double r = (k == 0 ? step0 : stepk) / RAD_PER_UNIT;
        l[ZMP_MPC_ROW_RATE + k] = (k == 0 ? nowu : 0.0) - r;
        u[ZMP_MPC_ROW_RATE + k] = (k == 0 ? nowu : 0.0) + r;
        l[ZMP_MPC_ROW_ANGLE + k] = -amax / RAD_PER_UNIT;
        u[ZMP_MPC_ROW_ANGLE + k] = amax / RAD_PER_UNIT;
    }
    OSQPSolver *sv = solvers[m->slot];
    if (osqp_update_data_vec(sv, q, l, u))
        return ZMP_E_INVAL;
    osqp_solve(sv);
    m->solves++;
    out->iterations = (int)sv->info->iter;
    out->prim_res = sv->info->prim_res;
    out->dual_res = sv->info->dual_res;
    m->iterations += sv->info->iter;
    const OSQPInt st = sv->info->status_val;
    if (st == OSQP_SOLVED || st == OSQP_SOLVED_INACCURATE) {
        const double d0 = sv->solution->x[0] * RAD_PER_UNIT;
        /* ADMM satisfies the bounds only to its tolerance: clip to the
         * actuator's so that a command never exceeds them. */
        out->delta = clamp(clamp(d0, now - step0, now + step0), -amax, amax);
        out->status = ZMP_MPC_SOLVED;
        double yp[N + 1];
        predict_plan(m, xr, bank, sv->solution->x, yp);
        out->y_plan = worst(m, yp, &at) + c->y_max;
        return ZMP_OK;
    }
    /* No steering within the limits keeps the bound (or no answer in
     * time): the strongest correction there is, full rate toward the side
     * that lowers the worst predicted |yZMP|, within the angle limit. */
    if (st == OSQP_PRIMAL_INFEASIBLE) {
        out->status = ZMP_MPC_INFEASIBLE;
        m->infeasible++;
    } else {
        out->status = ZMP_MPC_NOT_CONVERGED;
        m->not_converged++;
    }
    const double dir = -(y[at] >= 0.0 ? 1.0 : -1.0) * (m->gain[at] >= 0.0 ? 1.0 : -1.0);
    out->delta = clamp(now + dir * step0, -amax, amax);
    double yp[N + 1];
    predict_held(m, xr, bank, out->delta, yp);
    out->y_plan = worst(m, yp, &at) + c->y_max;
    return ZMP_OK;
}

int zmp_mpc_plan(const zmp_mpc *m, double *plan, int n)
{
    if (!m || !plan || m->slot < 0 || n < 0 || n > N)
        return ZMP_E_INVAL;
    const OSQPFloat *x = solvers[m->slot]->solution->x;
    for (int k = 0; k < n; k++)
        plan[k] = x[k] * RAD_PER_UNIT;
    return ZMP_OK;
}

int zmp_mpc_set_model_mz(zmp_mpc *m, double U, int nr, double ad[ZMP_NR_MAX][ZMP_NR_MAX],
                         double bd[ZMP_NR_MAX][ZMP_NU], const double row[ZMP_ROW_LEN],
                         double h_bank_norm, const double bd_mz[ZMP_NR_MAX], double row_mz,
                         double arm)
{
    (void)m, (void)U, (void)nr, (void)ad, (void)bd, (void)row, (void)h_bank_norm, (void)bd_mz,
        (void)row_mz, (void)arm;
    return ZMP_E_INVAL; /* brake+steer: not built yet */
}

int zmp_mpc_set_speed_mz(zmp_mpc *m, const zmp_table *t, const zmp_table *tmz, double U,
                         double speed_tol)
{
    (void)m, (void)t, (void)tmz, (void)U, (void)speed_tol;
    return ZMP_E_INVAL; /* brake+steer: not built yet */
}

int zmp_mpc_step_brake(zmp_mpc *m, const double *xr, double bank, double delta_now,
                       double delta_driver, double force_now, double cap, int overriding,
                       zmp_mpc_result *out)
{
    (void)m, (void)xr, (void)bank, (void)delta_now, (void)delta_driver, (void)force_now, (void)cap,
        (void)overriding, (void)out;
    return ZMP_E_INVAL; /* brake+steer: not built yet */
}

int zmp_mpc_plan_brake(const zmp_mpc *m, double *plan, int n)
{
    (void)m, (void)plan, (void)n;
    return ZMP_E_INVAL; /* brake+steer: not built yet */
}
