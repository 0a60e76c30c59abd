/*
 * mpc.c - the MPC guard strategy: the least intrusive steering that keeps
 * the predicted yZMP within bounds, as a QP solved by the OSQP solver that
 * lib/mpc_codegen.py generates at build time (embedded mode 2: the matrices
 * change with speed, the symbolic factorisation does not).  This file only
 * writes the model into the generated solver's data and reads the answer;
 * the QP's layout comes from the generated zmp_mpc_layout.h, so it lives in
 * one place.  No allocation: the solvers are static, one per slot.
 * brake+steer (cfg.brake) uses the second generated family (zmp_osqpbN_,
 * zmp_mpcb_layout.h): the same QP with the signed brake force of each step
 * as N more variables (docs/braking.md); strategy mpc's path is unchanged.
 */
#include "internal.h"

#include <math.h>
#include <stdatomic.h>
#include <string.h>

#include "osqp.h"
#include "zmp_mpc_layout.h"
#include "zmp_mpcb_layout.h"

_Static_assert(ZMP_MPC_GEN_N == ZMP_MPC_N, "ZMP_MPC_N differs from the generated solver's");
_Static_assert(ZMP_MPC_GEN_SLOTS == ZMP_MPC_SLOTS, "ZMP_MPC_SLOTS differs from the generator's");

#define N ZMP_MPC_N
#define NR ZMP_NR_MAX
#define NVAR ZMP_MPC_GEN_NVAR
#define NCON ZMP_MPC_GEN_NCON
_Static_assert(NVAR == N && NCON == 3 * N + 1, "the condensed layout of lib/mpc_codegen.py");
#define NVARB ZMP_MPCB_GEN_NVAR
#define NCONB ZMP_MPCB_GEN_NCON
_Static_assert(ZMP_MPCB_GEN_N == N && ZMP_MPCB_GEN_SLOTS == ZMP_MPC_SLOTS && NVARB == 2 * N &&
                   NCONB == 5 * N + 1 && ZMP_MPCB_ROW_Y == ZMP_MPC_ROW_Y &&
                   ZMP_MPCB_ROW_RATE == ZMP_MPC_ROW_RATE && ZMP_MPCB_ROW_ANGLE == ZMP_MPC_ROW_ANGLE,
               "the brake+steer layout of lib/mpc_codegen.py");
_Static_assert(ZMP_MPCB_GEN_PNNZ >= ZMP_MPC_GEN_PNNZ && ZMP_MPCB_GEN_ANNZ >= ZMP_MPC_GEN_ANNZ,
               "scratch sized by the larger family");
/* The QP works in degrees of steering: OSQP's absolute tolerance (1e-3)
 * then means 1e-3 deg, and its entries have magnitudes near yZMP's.  The
 * brake force is in kN for the same reason (1e-3 kN: 1 N). */
#define RAD_PER_UNIT (ZMP_PI / 180.0)
#define N_PER_UNIT 1000.0

/* [0] strategy mpc's family, [1] brake+steer's */
static OSQPSolver *const solvers[2][ZMP_MPC_SLOTS] = { ZMP_MPC_GEN_SOLVERS, ZMP_MPCB_GEN_SOLVERS };
static atomic_int slot_taken[2][ZMP_MPC_SLOTS];
/* Each slot's generated rho, kept at its first claim: adaptive rho moves it
 * during solves, and a run must not depend on what ran in its slot before
 * (a sweep's cells would then depend on their order). */
static double rho_generated[2][ZMP_MPC_SLOTS];

static OSQPSolver *solver_of(const zmp_mpc *m)
{
    return solvers[m->cfg.brake][m->slot];
}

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
 * d_0 - d_now in its first row, and 2 rho_brake I over the forces (columns
 * N.. of brake+steer); upper triangle, generated order.  Returns its nnz. */
static int p_values(const zmp_mpc_config *c, OSQPFloat px[ZMP_MPCB_GEN_PNNZ])
{
    const int nnz = c->brake ? ZMP_MPCB_GEN_PNNZ : ZMP_MPC_GEN_PNNZ;
    for (int k = 0; k < nnz; k++) {
        const unsigned short *rc = c->brake ? zmp_mpcb_p_rc[k] : zmp_mpc_p_rc[k];
        const int r = rc[0], col = rc[1];
        px[k] = r != col ? -2.0 * c->rho
                : r >= N ? 2.0 * c->rho_brake
                         : 2.0 * (1.0 + c->rho * (r < N - 1 ? 2.0 : 1.0));
    }
    return nnz;
}

int zmp_mpc_init(zmp_mpc *m, const zmp_mpc_config *c)
{
    if (!m)
        return ZMP_E_INVAL;
    /* first: a refused init leaves nothing zmp_mpc_release would free (a
     * caller's zeroed memory names slot 0, another MPC's) */
    memset(m, 0, sizeof *m);
    m->slot = -1;
    if (!config_ok(c))
        return ZMP_E_INVAL;
    m->speed = NAN;
    const int fam = c->brake;
    for (int s = 0; s < ZMP_MPC_SLOTS; s++) {
        int free_ = 0;
        if (atomic_compare_exchange_strong(&slot_taken[fam][s], &free_, 1)) {
            m->slot = s;
            break;
        }
    }
    if (m->slot < 0)
        return ZMP_E_BUSY;
    m->cfg = *c;
    OSQPSolver *sv = solver_of(m);
    double *rho0 = &rho_generated[fam][m->slot];
    sv->settings->max_iter = c->max_iter;
    osqp_cold_start(sv);
    if (*rho0 == 0.0)
        *rho0 = sv->settings->rho;
    else if (sv->settings->rho != *rho0 && osqp_update_rho(sv, *rho0)) {
        zmp_mpc_release(m);
        return ZMP_E_SINGULAR;
    }
    OSQPFloat px[ZMP_MPCB_GEN_PNNZ];
    const int pnnz = p_values(c, px);
    if (osqp_update_data_mat(sv, px, OSQP_NULL, pnnz, OSQP_NULL, OSQP_NULL, 0)) {
        zmp_mpc_release(m);
        return ZMP_E_SINGULAR;
    }
    return ZMP_OK;
}

void zmp_mpc_release(zmp_mpc *m)
{
    if (!m || m->slot < 0 || m->slot >= ZMP_MPC_SLOTS)
        return;
    atomic_store(&slot_taken[m->cfg.brake ? 1 : 0][m->slot], 0);
    m->slot = -1;
}

/* The brake's part of a model (brake+steer), NULL for steering alone. */
typedef struct mz_part {
    const double *bd; /* reduced ZOH column per N m */
    double row, arm;  /* normalised current-yZMP weight per N m; T_r/2 */
} mz_part;

/* x = Ad x (free response, one step). */
static void advance(const zmp_mpc *m, double x[NR])
{
    double xn[NR];
    for (int i = 0; i < NR; i++) {
        double a = 0.0;
        for (int j = 0; j < NR; j++)
            a += m->ad[i][j] * x[j];
        xn[i] = a;
    }
    memcpy(x, xn, sizeof xn);
}

/* Writes a model into the MPC and its solver (zmp_mpc_set_model's and
 * zmp_mpc_set_model_mz's work; mz NULL: steering alone). */
static int load_model(zmp_mpc *m, double U, int nr, double ad[ZMP_NR_MAX][ZMP_NR_MAX],
                      double bd[ZMP_NR_MAX][ZMP_NU], const double row[ZMP_ROW_LEN],
                      double h_bank_norm, const mz_part *mz)
{
    if (!ad || !bd || !row || nr < 1 || nr > NR || !isfinite(U) || !isfinite(h_bank_norm))
        return ZMP_E_INVAL;
    double s = h_bank_norm + row[NR + 1];
    for (int i = 0; i < nr; i++) {
        s += row[i];
        for (int j = 0; j < nr; j++)
            s += ad[i][j];
        s += bd[i][0] + bd[i][1];
    }
    if (mz) {
        s += mz->row + mz->arm;
        for (int i = 0; i < nr; i++)
            s += mz->bd[i];
    }
    if (!isfinite(s + row[NR]) || (mz && !(mz->arm > 0.0)))
        return ZMP_E_INVAL;
    /* Unused states (nr < NR) get zero dynamics and weights: they stay 0. */
    memset(m->ad, 0, sizeof m->ad);
    memset(m->bd, 0, sizeof m->bd);
    memset(m->c, 0, sizeof m->c);
    memset(m->bd_mz, 0, sizeof m->bd_mz);
    for (int i = 0; i < nr; i++) {
        for (int j = 0; j < nr; j++)
            m->ad[i][j] = ad[i][j];
        m->bd[i][0] = bd[i][0];
        m->bd[i][1] = bd[i][1];
        m->c[i] = row[i];
        if (mz)
            m->bd_mz[i] = mz->bd[i];
    }
    m->nr = nr;
    m->d = row[NR];
    m->e = row[NR + 1] + h_bank_norm;
    m->e_mz = mz ? mz->row : 0.0;
    m->arm = mz ? mz->arm : 0.0;
    m->speed = U;

    /* Markov parameters: yZMP_k per rad of steering on step j alone is
     * h[k - j] = c Ad^(k-j-1) bd (k > j), plus d where that step's steering
     * is the one in effect at k (the last one is held at k = N); the same
     * for the yaw moment with bd_mz and e_mz (hm, per N m). */
    double h[N + 1], hm[N + 1], x[NR], xm[NR];
    h[0] = hm[0] = 0.0;
    for (int i = 0; i < NR; i++) {
        x[i] = m->bd[i][0];
        xm[i] = m->bd_mz[i];
    }
    for (int k = 1; k <= N; k++) {
        double y = 0.0, ym = 0.0;
        for (int i = 0; i < NR; i++) {
            y += m->c[i] * x[i];
            ym += m->c[i] * xm[i];
        }
        h[k] = y;
        hm[k] = ym;
        advance(m, x);
        if (mz)
            advance(m, xm);
    }
    const int annz = mz ? ZMP_MPCB_GEN_ANNZ : ZMP_MPC_GEN_ANNZ;
    OSQPFloat ax[ZMP_MPCB_GEN_ANNZ];
    for (int k = 0; k <= N; k++)
        m->gain[k] = m->gain_mz[k] = 0.0;
    for (int e = 0; e < annz; e++) {
        const unsigned short *code = mz ? zmp_mpcb_a_code[e] : zmp_mpc_a_code[e];
        const int k = code[1], j = code[2], held = j == (k < N ? k : N - 1);
        switch (code[0]) {
        case ZMP_MPC_A_ONE: ax[e] = 1.0; break;
        case ZMP_MPC_A_MINUS_ONE: ax[e] = -1.0; break;
        case ZMP_MPCB_A_MARKOV_MZ: {
            const double hk = (hm[k - j] + (held ? m->e_mz : 0.0)) * m->arm; /* per N */
            m->gain_mz[k] += hk;
            ax[e] = hk * N_PER_UNIT;
            break;
        }
        default: {
            const double hk = h[k - j] + (held ? m->d : 0.0);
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
    OSQPFloat px[ZMP_MPCB_GEN_PNNZ], q0[NVARB];
    const int pnnz = p_values(&m->cfg, px);
    for (int k = 0; k < NVARB; k++)
        q0[k] = 0.0;
    OSQPSolver *sv = solver_of(m);
    if (osqp_update_data_vec(sv, q0, OSQP_NULL, OSQP_NULL) ||
        osqp_update_data_mat(sv, px, OSQP_NULL, pnnz, ax, OSQP_NULL, annz))
        return ZMP_E_SINGULAR;
    return ZMP_OK;
}

int zmp_mpc_set_model(zmp_mpc *m, double U, int nr,
                      double ad[ZMP_NR_MAX][ZMP_NR_MAX], /* read only (C11 has no */
                      double bd[ZMP_NR_MAX][ZMP_NU],     /* const 2-D parameters) */
                      const double row[ZMP_ROW_LEN], double h_bank_norm)
{
    if (!m || m->slot < 0 || m->cfg.brake)
        return ZMP_E_INVAL;
    return load_model(m, U, nr, ad, bd, row, h_bank_norm, NULL);
}

int zmp_mpc_set_model_mz(zmp_mpc *m, double U, int nr, double ad[ZMP_NR_MAX][ZMP_NR_MAX],
                         double bd[ZMP_NR_MAX][ZMP_NU], const double row[ZMP_ROW_LEN],
                         double h_bank_norm, const double bd_mz[ZMP_NR_MAX], double row_mz,
                         double arm)
{
    if (!m || m->slot < 0 || !m->cfg.brake || !bd_mz)
        return ZMP_E_INVAL;
    const mz_part mz = { bd_mz, row_mz, arm };
    return load_model(m, U, nr, ad, bd, row, h_bank_norm, &mz);
}

/* A model's discretisation at the MPC's dt reduced, and its normalised
 * current-yZMP row (metres / (T_r/2)). */
static int vehicle_parts(const zmp_mpc *m, const zmp_model *mdl, zmp_reduced *r,
                         double row[ZMP_ROW_LEN])
{
    double Ad[ZMP_NX_MAX][ZMP_NX_MAX], Bd[ZMP_NX_MAX][ZMP_NU];
    zmp_rows now;
    int rc;
    if ((rc = zmp_discretize(mdl, m->cfg.dt, Ad, Bd)) != ZMP_OK ||
        (rc = zmp_preview_rows(mdl, 0.0, ZMP_BP_EXACT, &now)) != ZMP_OK ||
        (rc = zmp_model_reduce(mdl, (const double(*)[ZMP_NX_MAX])Ad, (const double(*)[ZMP_NU])Bd,
                               r)) != ZMP_OK)
        return rc;
    zmp_reduced_row(r, &now, row); /* metres: normalised here, as the search does */
    for (int i = 0; i < ZMP_ROW_LEN; i++)
        row[i] /= mdl->half_track;
    return ZMP_OK;
}

int zmp_mpc_set_vehicle(zmp_mpc *m, const zmp_vehicle *v, zmp_model_kind kind, double U)
{
    if (!m || !v || m->slot < 0)
        return ZMP_E_INVAL;
    zmp_model mdl;
    int rc = zmp_model_build(v, kind, U, &mdl);
    if (rc != ZMP_OK)
        return rc;
    zmp_reduced r;
    double row[ZMP_ROW_LEN];
    if ((rc = vehicle_parts(m, &mdl, &r, row)) != ZMP_OK)
        return rc;
    /* the bank term: h_sr phi_t / (T_r/2), outside the rows */
    const double hb = mdl.d_pos[ZMP_U_BANK] / mdl.half_track;
    if (!m->cfg.brake)
        return zmp_mpc_set_model(m, U, r.nr, r.a, r.b, row, hb);
    zmp_model mm;
    zmp_reduced rm;
    double rowm[ZMP_ROW_LEN], bdm[ZMP_NR_MAX] = { 0 };
    if ((rc = zmp_model_yaw_moment(v, &mdl, &mm)) != ZMP_OK ||
        (rc = vehicle_parts(m, &mm, &rm, rowm)) != ZMP_OK)
        return rc;
    for (int i = 0; i < rm.nr; i++)
        bdm[i] = rm.b[i][ZMP_U_BANK];
    return zmp_mpc_set_model_mz(m, U, r.nr, r.a, r.b, row, hb, bdm, rowm[NR + 1], mdl.half_track);
}

/* A table's discrete model and current-yZMP row at a located speed. */
static int table_parts(const zmp_table *t, const zmp_speed_pos *pos, double ad[NR][NR],
                       double bd[NR][ZMP_NU], double row[ZMP_ROW_LEN])
{
    int ih, rc;
    if ((rc = zmp_table_horizon_index(t, 0.0, &ih)) != ZMP_OK ||
        (rc = zmp_table_disc_at(t, pos, ad, bd)) != ZMP_OK)
        return rc;
    zmp_table_row_at(t, pos, ih, row);
    return ZMP_OK;
}

/* A table the MPC can read: its discrete model at the MPC's dt. */
static int table_ok(const zmp_mpc *m, const zmp_table *t)
{
    return t && t->disc && fabs(t->cfg.dt - m->cfg.dt) <= 1e-12 * m->cfg.dt;
}

int zmp_mpc_set_speed(zmp_mpc *m, const zmp_table *t, double U, double speed_tol)
{
    if (!m || m->cfg.brake || !table_ok(m, t) || t->cfg.yaw_moment || !isfinite(U) ||
        !(speed_tol >= 0.0))
        return ZMP_E_INVAL;
    if (fabs(U - m->speed) <= speed_tol)
        return ZMP_OK;
    zmp_speed_pos pos;
    int rc = zmp_table_locate(t, U, &pos);
    if (rc != ZMP_OK)
        return rc;
    double ad[NR][NR], bd[NR][ZMP_NU], row[ZMP_ROW_LEN];
    if ((rc = table_parts(t, &pos, ad, bd, row)) != ZMP_OK)
        return rc;
    return zmp_mpc_set_model(m, U, t->nr, ad, bd, row, t->h_bank); /* normalised */
}

int zmp_mpc_set_speed_mz(zmp_mpc *m, const zmp_table *t, const zmp_table *tmz, double U,
                         double speed_tol)
{
    if (!m || !m->cfg.brake || !table_ok(m, t) || !table_ok(m, tmz) || t->cfg.yaw_moment ||
        !tmz->cfg.yaw_moment || tmz->cfg.kind != t->cfg.kind ||
        tmz->cfg.speeds.start != t->cfg.speeds.start ||
        tmz->cfg.speeds.step != t->cfg.speeds.step || tmz->cfg.speeds.n != t->cfg.speeds.n ||
        !isfinite(U) || !(speed_tol >= 0.0))
        return ZMP_E_INVAL;
    if (fabs(U - m->speed) <= speed_tol)
        return ZMP_OK;
    zmp_speed_pos pos; /* the same grid: one position for both */
    int rc = zmp_table_locate(t, U, &pos);
    if (rc != ZMP_OK)
        return rc;
    double ad[NR][NR], bd[NR][ZMP_NU], row[ZMP_ROW_LEN];
    double adm[NR][NR], bdm[NR][ZMP_NU], rowm[ZMP_ROW_LEN], col[NR] = { 0 };
    if ((rc = table_parts(t, &pos, ad, bd, row)) != ZMP_OK ||
        (rc = table_parts(tmz, &pos, adm, bdm, rowm)) != ZMP_OK)
        return rc;
    for (int i = 0; i < t->nr; i++)
        col[i] = bdm[i][ZMP_U_BANK];
    return zmp_mpc_set_model_mz(m, U, t->nr, ad, bd, row, t->h_bank, col, rowm[NR + 1],
                                1.0 / t->inv_half_track);
}

/* yZMP_k, k = 0..N, from state x0: with plan (the QP's units, deg then kN,
 * one step each, the last one held) or, plan NULL, the steering delta and
 * the brake force (N) held. */
static void predict(const zmp_mpc *m, const double *x0, double bank, const OSQPFloat *plan,
                    double delta, double force, double y[N + 1])
{
    const int brake = m->cfg.brake;
    double x[NR] = { 0 }, xn[NR];
    for (int i = 0; i < m->nr; i++)
        x[i] = x0[i];
    for (int k = 0; k <= N; k++) {
        const int s = k < N ? k : N - 1;
        const double dk = plan ? plan[s] * RAD_PER_UNIT : delta;
        const double mk = !brake ? 0.0 : (plan ? plan[N + s] * N_PER_UNIT : force) * m->arm;
        double v = m->d * dk + m->e * bank;
        for (int i = 0; i < NR; i++)
            v += m->c[i] * x[i];
        if (brake)
            v += m->e_mz * mk;
        y[k] = v;
        for (int i = 0; i < NR; i++) {
            double a = m->bd[i][0] * dk + m->bd[i][1] * bank;
            for (int j = 0; j < NR; j++)
                a += m->ad[i][j] * x[j];
            if (brake)
                a += m->bd_mz[i] * mk;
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

static double sign(double v)
{
    return v >= 0.0 ? 1.0 : -1.0;
}

/* The sign of an input's effect on yZMP at step `at`, or where it has none
 * there (roll_lag: no direct steering weight now) at the first step after
 * it where it has: sign(0) would pick a side at random. */
static double gain_sign(const double gain[N + 1], int at)
{
    for (int k = at; k <= N; k++)
        if (gain[k] != 0.0)
            return sign(gain[k]);
    return 1.0;
}

/* One decision (zmp_mpc_step and zmp_mpc_step_brake); the brake terms are
 * there only on a brake config, so strategy mpc's arithmetic is what it
 * always was. */
static int decide(zmp_mpc *m, const double *xr, double bank, double delta_now, double delta_driver,
                  double force_now, double cap, int overriding, zmp_mpc_result *out)
{
    if (!m || !xr || !out || m->slot < 0 || !isfinite(m->speed) || !isfinite(bank) ||
        !isfinite(delta_now) || !isfinite(delta_driver) || !isfinite(force_now) || !(cap >= 0.0) ||
        !isfinite(cap))
        return ZMP_E_INVAL;
    for (int i = 0; i < m->nr; i++)
        if (!isfinite(xr[i]))
            return ZMP_E_INVAL;
    const zmp_mpc_config *c = &m->cfg;
    const int brake = c->brake;
    const double amax = c->max_angle, step0 = c->max_rate * c->period;
    const double stepk = c->max_rate * c->dt;
    const double now = clamp(delta_now, -amax, amax);
    /* the brake's rate per period and per step (N), and the bound on |f_0|:
     * the cap, or above it a ramp down from force_now at the full rate */
    const double fstep0 = brake ? c->brake_rate * c->period : 0.0;
    const double fstepk = brake ? c->brake_rate * c->dt : 0.0;
    cap = brake ? (cap < c->brake_force_max ? cap : c->brake_force_max) : 0.0;
    const double fb0 = fabs(force_now) - fstep0 > cap ? fabs(force_now) - fstep0 : cap;
    double y[N + 1];
    int at = 0;
    predict(m, xr, bank, NULL, delta_driver, 0.0, y);
    const double w_drv = worst(m, y, &at);
    out->y_driver = w_drv + c->y_max;
    out->iterations = 0;
    out->prim_res = out->dual_res = 0.0;
    out->force = 0.0;
    if (w_drv <= 0.0 && (!overriding || fabs(delta_driver - delta_now) <= step0) &&
        fabs(force_now) <= fstep0) {
        out->delta = delta_driver;
        out->status = ZMP_MPC_DRIVER;
        out->y_plan = out->y_driver;
        return ZMP_OK;
    }

    /* Bounds and linear cost in the QP's units (deg, kN): yZMP_k is its
     * free response (steering and brake 0) plus the inputs' part. */
    OSQPFloat q[NVARB], l[NCONB], u[NCONB];
    const double drv = clamp(delta_driver, -amax, amax) / RAD_PER_UNIT;
    const double nowu = now / RAD_PER_UNIT;
    for (int k = 0; k < N; k++)
        q[k] = -2.0 * drv;
    q[0] -= 2.0 * c->rho * nowu;
    double yfree[N + 1];
    predict(m, xr, bank, NULL, 0.0, 0.0, yfree);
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
    for (int k = 0; brake && k < N; k++) {
        const double fnow = force_now / N_PER_UNIT, r = (k == 0 ? fstep0 : fstepk) / N_PER_UNIT;
        const double ramp = fabs(force_now) - c->brake_rate * (c->period + k * c->dt);
        const double b = (ramp > cap ? ramp : cap) / N_PER_UNIT;
        q[N + k] = 0.0;
        l[ZMP_MPCB_ROW_BRATE + k] = (k == 0 ? fnow : 0.0) - r;
        u[ZMP_MPCB_ROW_BRATE + k] = (k == 0 ? fnow : 0.0) + r;
        l[ZMP_MPCB_ROW_BAMP + k] = -b;
        u[ZMP_MPCB_ROW_BAMP + k] = b;
    }
    OSQPSolver *sv = solver_of(m);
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
        if (brake)
            out->force = clamp(
                clamp(sv->solution->x[N] * N_PER_UNIT, force_now - fstep0, force_now + fstep0),
                -fb0, fb0);
        out->status = ZMP_MPC_SOLVED;
        double yp[N + 1];
        predict(m, xr, bank, sv->solution->x, 0.0, 0.0, yp);
        out->y_plan = worst(m, yp, &at) + c->y_max;
        return ZMP_OK;
    }
    /* No input within the limits keeps the bound (or no answer in time):
     * the strongest correction there is, full steering rate (and full
     * brake build-up) toward the side that lowers the worst predicted
     * |yZMP|, within the angle limit (and the cap). */
    if (st == OSQP_PRIMAL_INFEASIBLE) {
        out->status = ZMP_MPC_INFEASIBLE;
        m->infeasible++;
    } else {
        out->status = ZMP_MPC_NOT_CONVERGED;
        m->not_converged++;
    }
    const double dir = -sign(y[at]) * gain_sign(m->gain, at);
    out->delta = clamp(now + dir * step0, -amax, amax);
    if (brake)
        out->force = clamp(force_now - sign(y[at]) * gain_sign(m->gain_mz, at) * fstep0, -fb0, fb0);
    double yp[N + 1];
    predict(m, xr, bank, NULL, out->delta, out->force, yp);
    out->y_plan = worst(m, yp, &at) + c->y_max;
    return ZMP_OK;
}

int zmp_mpc_step(zmp_mpc *m, const double *xr, double bank, double delta_now, double delta_driver,
                 int overriding, zmp_mpc_result *out)
{
    return decide(m, xr, bank, delta_now, delta_driver, 0.0, 0.0, overriding, out);
}

int zmp_mpc_step_brake(zmp_mpc *m, const double *xr, double bank, double delta_now,
                       double delta_driver, double force_now, double cap, int overriding,
                       zmp_mpc_result *out)
{
    if (!m || !m->cfg.brake)
        return ZMP_E_INVAL;
    return decide(m, xr, bank, delta_now, delta_driver, force_now, cap, overriding, out);
}

/* n values of the last QP's solution from variable `first`, times scale. */
static int plan_of(const zmp_mpc *m, int first, double scale, double *plan, int n)
{
    if (!m || !plan || m->slot < 0 || n < 0 || n > N)
        return ZMP_E_INVAL;
    const OSQPFloat *x = solver_of(m)->solution->x;
    for (int k = 0; k < n; k++)
        plan[k] = x[first + k] * scale;
    return ZMP_OK;
}

int zmp_mpc_plan(const zmp_mpc *m, double *plan, int n)
{
    return plan_of(m, 0, RAD_PER_UNIT, plan, n);
}

int zmp_mpc_plan_brake(const zmp_mpc *m, double *plan, int n)
{
    if (!m || !m->cfg.brake)
        return ZMP_E_INVAL;
    return plan_of(m, N, N_PER_UNIT, plan, n);
}
