/*
 * observer.c - steady-state Kalman filter on the reduced roll model.
 *
 * Build time (once per vehicle): at every speed node the exact ZOH model of
 * the interior states [V r phidot phi], the discrete process noise by Van
 * Loan's method, and the a-priori steady-state covariance by iterating the
 * discrete Riccati equation, for the 3- and 4-measurement sets.
 * Run time (every IMU sample): linear interpolation in speed, one predict
 * and one correct.  Derivation, units and tuning: docs/observer.md.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "linalg.h"
#include "zmp.h"

/* Relative change of P between Riccati iterations that counts as settled:
 * the error left is about change / (1 - rho^2), rho the closed-loop
 * spectral radius, i.e. under 1e-10 for the slowest node at 100 Hz. */
#define RICCATI_TOL 1e-12

/* The speed grid may miss its end by rounding when a caller computes U the
 * same way the grid does; that is not "outside". */
#define GRID_SLACK 1e-9

enum { NW = 3 };   /* process noise inputs: steering, lateral force, roll moment */

void zmp_observer_config_default(zmp_observer_config *c)
{
    if (c == NULL)
        return;
    memset(c, 0, sizeof(*c));
    c->dt = 0.01;
    c->speeds.start = 5.0;
    c->speeds.step = 0.5;
    c->speeds.n = 81;
    /* Road-wheel angle error of 0.5 deg (compliance steer, ratio
     * nonlinearity) correlated over 0.1 s: 2 * 0.0087^2 * 0.1. */
    c->q_steer = 1.5e-5;
    /* Lateral force error of 1.6 kN (10 % of the tire force at 5 m/s^2 on a
     * 3.3 t truck: the linear-tire error dominates) over 0.2 s. */
    c->q_lateral = 1.0e6;
    /* Roll moment of 100 N m (road input, aero) over 0.05 s.  Larger
     * values make phi an integral of phidot (slow to converge) and the
     * estimate less robust to a roll-stiffness error: docs/observer.md. */
    c->q_roll = 1.0e3;
    /* A 6-axis automotive IMU at 100 Hz (noise density ~0.03 deg/s/sqrt(Hz)
     * plus quantisation, ~0.5 mg/sqrt(Hz) plus vibration). */
    c->r_yaw_rate = 0.005;
    c->r_roll_rate = 0.005;
    c->r_lat_accel = 0.05;
    c->r_roll = 0.005;
}

void zmp_observer_reset(zmp_observer *o)
{
    if (o != NULL)
        memset(o, 0, sizeof(*o));
}

void zmp_observer_free(zmp_observer_gains *g)
{
    if (g == NULL)
        return;
    free(g->node);
    memset(g, 0, sizeof(*g));
}

static int finite_positive(double x)
{
    return isfinite(x) && x > 0.0;
}

static int config_valid(const zmp_observer_config *c)
{
    if (!finite_positive(c->dt) || c->dt > 1.0)
        return 0;
    if (c->speeds.n < 2 || c->speeds.n > ZMP_TABLE_MAX_SPEEDS)
        return 0;
    /* The model has 1/U terms: the grid must stay clear of standstill. */
    if (!finite_positive(c->speeds.start) || !finite_positive(c->speeds.step))
        return 0;
    if (!isfinite(c->speeds.start + (c->speeds.n - 1) * c->speeds.step))
        return 0;
    /* Zero process noise is allowed (a perfect model); zero measurement
     * noise is not: C P C^T + R must stay invertible. */
    if (!isfinite(c->q_steer) || c->q_steer < 0.0 ||
        !isfinite(c->q_lateral) || c->q_lateral < 0.0 ||
        !isfinite(c->q_roll) || c->q_roll < 0.0)
        return 0;
    return finite_positive(c->r_yaw_rate) && finite_positive(c->r_roll_rate) &&
           finite_positive(c->r_lat_accel) && finite_positive(c->r_roll);
}

/* Where the disturbances enter, as state derivatives [Vdot rdot phiddot
 * phidot]: the columns of M_int^{-1} (Eq. 5) for a unit lateral force on
 * the lateral equation and a unit roll moment on the roll equation. */
static int disturbance_columns(const zmp_vehicle *v, double gf[ZMP_NR],
                               double gm[ZMP_NR])
{
    const double mh = v->m_s * v->h_sr;
    const double M[ZMP_NR * ZMP_NR] = {
        v->m, 0.0,     mh,                          0.0,
        mh,   -v->i_xz, v->i_xx + mh * v->h_sr,     0.0,
        0.0,  v->i_zz, -v->i_xz,                    0.0,
        0.0,  0.0,     0.0,                         1.0,
    };
    double Minv[ZMP_NR * ZMP_NR];
    int rc = zmp_la_inverse(ZMP_NR, M, Minv);

    if (rc != ZMP_OK)
        return rc;
    for (int i = 0; i < ZMP_NR; i++) {
        gf[i] = Minv[i * ZMP_NR + 0];
        gm[i] = Minv[i * ZMP_NR + 1];
    }
    return ZMP_OK;
}

/* Van Loan (1978): with F = [[-A, G Qc G^T], [0, A^T]] dt and E = e^F,
 * Ad = E22^T and Q_d = int_0^dt e^{As} G Qc G^T e^{A^T s} ds = Ad E12. */
static int discrete_noise(int n, const double *A, const double *W, double dt,
                          double *Ad, double *Qd)
{
    const int n2 = 2 * n;
    double F[ZMP_LA_MAX * ZMP_LA_MAX] = { 0 };
    double E[ZMP_LA_MAX * ZMP_LA_MAX];
    double E12[ZMP_NR_MAX * ZMP_NR_MAX];
    int rc;

    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            F[i * n2 + j] = -A[i * n + j] * dt;
            F[i * n2 + n + j] = W[i * n + j] * dt;
            F[(n + i) * n2 + n + j] = A[j * n + i] * dt;
        }
    rc = zmp_la_expm(n2, F, E);
    if (rc != ZMP_OK)
        return rc;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            Ad[i * n + j] = E[(n + j) * n2 + n + i];
            E12[i * n + j] = E[i * n2 + n + j];
        }
    zmp_la_matmul(n, n, n, Ad, E12, Qd);
    for (int i = 0; i < n; i++)
        for (int j = 0; j < i; j++) {
            const double s = 0.5 * (Qd[i * n + j] + Qd[j * n + i]);
            Qd[i * n + j] = s;
            Qd[j * n + i] = s;
        }
    return ZMP_OK;
}

/* X = S^{-1} C P with S = C P C^T + R, and PCt = P C^T, so that the gain
 * is L = PCt S^{-1} = X^T (S and P symmetric).  C is m x n, r the m
 * variances. */
static int gain_terms(int n, int m, const double *P, const double *C,
                      const double *CT, const double *r, double *PCt,
                      double *X)
{
    double S[ZMP_NM * ZMP_NM];

    zmp_la_matmul(n, n, m, P, CT, PCt);
    zmp_la_matmul(m, n, m, C, PCt, S);
    for (int i = 0; i < m; i++)
        S[i * m + i] += r[i];
    zmp_la_transpose(n, m, PCt, X);
    return zmp_la_solve(m, S, X, n);
}

/* Iterate the a-priori Riccati recursion
 *   P <- Ad (P - P C^T (C P C^T + R)^{-1} C P) Ad^T + Qd
 * from P (a warm start: the previous node's answer) until the largest
 * change is below RICCATI_TOL of the largest entry, and give the gain of
 * the settled P, L = P C^T (C P C^T + R)^{-1} (n x m). */
static int riccati(int n, int m, const double *Ad, const double *Qd,
                   const double *C, const double *r, double *P, double *L,
                   int *iterations)
{
    double AdT[ZMP_NR_MAX * ZMP_NR_MAX], CT[ZMP_NR_MAX * ZMP_NM];
    double PCt[ZMP_NR_MAX * ZMP_NM], X[ZMP_NM * ZMP_NR_MAX];
    double KCP[ZMP_NR_MAX * ZMP_NR_MAX], Pp[ZMP_NR_MAX * ZMP_NR_MAX];
    double T[ZMP_NR_MAX * ZMP_NR_MAX], Pn[ZMP_NR_MAX * ZMP_NR_MAX];
    int rc;

    zmp_la_transpose(n, n, Ad, AdT);
    zmp_la_transpose(m, n, C, CT);
    for (int it = 1; it <= ZMP_OBSERVER_MAX_ITER; it++) {
        double change = 0.0, size = 0.0;

        rc = gain_terms(n, m, P, C, CT, r, PCt, X);
        if (rc != ZMP_OK)
            return rc;
        zmp_la_matmul(n, m, n, PCt, X, KCP);
        for (int i = 0; i < n * n; i++)
            Pp[i] = P[i] - KCP[i];
        zmp_la_matmul(n, n, n, Ad, Pp, T);
        zmp_la_matmul(n, n, n, T, AdT, Pn);
        /* Symmetrise: rounding must not grow a skew part over thousands
         * of iterations. */
        for (int i = 0; i < n; i++)
            for (int j = 0; j <= i; j++) {
                const double s = 0.5 * (Pn[i * n + j] + Pn[j * n + i]) +
                                 Qd[i * n + j];
                Pn[i * n + j] = s;
                Pn[j * n + i] = s;
            }
        for (int i = 0; i < n * n; i++) {
            if (fabs(Pn[i] - P[i]) > change)
                change = fabs(Pn[i] - P[i]);
            if (fabs(Pn[i]) > size)
                size = fabs(Pn[i]);
        }
        memcpy(P, Pn, sizeof(double) * (size_t)(n * n));
        if (!isfinite(size))
            return ZMP_E_NOCONV;
        if (change <= RICCATI_TOL * size) {
            rc = gain_terms(n, m, P, C, CT, r, PCt, X);
            if (rc != ZMP_OK)
                return rc;
            zmp_la_transpose(m, n, X, L);
            *iterations = it;
            return ZMP_OK;
        }
    }
    return ZMP_E_NOCONV;
}

static int build_node(const zmp_vehicle *v, const zmp_observer_config *c,
                      const int ridx[ZMP_NR_MAX], int nr, double U,
                      const double gf[ZMP_NR], const double gm[ZMP_NR],
                      double P0[2][ZMP_NR_MAX * ZMP_NR_MAX],
                      zmp_observer_node *nd)
{
    zmp_model mod;
    double A[ZMP_NR_MAX * ZMP_NR_MAX], B[ZMP_NR_MAX * ZMP_NU];
    double Ad[ZMP_NR_MAX * ZMP_NR_MAX], Bd[ZMP_NR_MAX * ZMP_NU];
    double Ad2[ZMP_NR_MAX * ZMP_NR_MAX], Qd[ZMP_NR_MAX * ZMP_NR_MAX];
    double G[ZMP_NR_MAX * NW], W[ZMP_NR_MAX * ZMP_NR_MAX];
    double C[ZMP_NM * ZMP_NR_MAX] = { 0 }, L[ZMP_NR_MAX * ZMP_NM];
    const double qc[NW] = { c->q_steer, c->q_lateral, c->q_roll };
    const double rv[ZMP_NM] = {
        c->r_yaw_rate * c->r_yaw_rate, c->r_roll_rate * c->r_roll_rate,
        c->r_lat_accel * c->r_lat_accel, c->r_roll * c->r_roll };
    int iv = -1, ir = -1, ip = -1, iphi = -1;
    int rc;

    rc = zmp_model_build(v, ZMP_MODEL_ROLL, U, &mod);
    if (rc != ZMP_OK)
        return rc;
    for (int i = 0; i < nr; i++) {
        for (int j = 0; j < nr; j++)
            A[i * nr + j] = mod.A[ridx[i]][ridx[j]];
        for (int k = 0; k < ZMP_NU; k++)
            B[i * ZMP_NU + k] = mod.B[ridx[i]][k];
        if (ridx[i] == ZMP_X_V)
            iv = i;
        else if (ridx[i] == ZMP_X_R)
            ir = i;
        else if (ridx[i] == ZMP_X_PHIDOT)
            ip = i;
        else if (ridx[i] == ZMP_X_PHI)
            iphi = i;
    }
    if (iv < 0 || ir < 0 || ip < 0 || iphi < 0)
        return ZMP_E_INVAL;

    rc = zmp_la_vanloan(nr, ZMP_NU, A, B, c->dt, Ad, Bd);
    if (rc != ZMP_OK)
        return rc;

    /* W = G Qc G^T with G = [B_delta, M^-1 e_lateral, M^-1 e_roll]; the
     * disturbances are independent. */
    for (int i = 0; i < nr; i++) {
        G[i * NW + 0] = B[i * ZMP_NU + ZMP_U_DELTA];
        G[i * NW + 1] = gf[i];
        G[i * NW + 2] = gm[i];
    }
    for (int i = 0; i < nr; i++)
        for (int j = 0; j < nr; j++) {
            double s = 0.0;
            for (int k = 0; k < NW; k++)
                s += G[i * NW + k] * qc[k] * G[j * NW + k];
            W[i * nr + j] = s;
        }
    rc = discrete_noise(nr, A, W, c->dt, Ad2, Qd);
    if (rc != ZMP_OK)
        return rc;

    /* z = [r, phidot, a_y, phi]; a_y = Vdot + U r (Eq. 13) has the lateral
     * row of A x + B u, hence the feedthrough D. */
    memset(nd, 0, sizeof(*nd));
    nd->speed = U;
    C[ZMP_Z_YAW_RATE * nr + ir] = 1.0;
    C[ZMP_Z_ROLL_RATE * nr + ip] = 1.0;
    for (int j = 0; j < nr; j++)
        C[ZMP_Z_LAT_ACCEL * nr + j] = A[iv * nr + j];
    C[ZMP_Z_LAT_ACCEL * nr + ir] += U;
    C[ZMP_Z_ROLL * nr + iphi] = 1.0;
    for (int k = 0; k < ZMP_NU; k++)
        nd->d[ZMP_Z_LAT_ACCEL][k] = B[iv * ZMP_NU + k];

    for (int i = 0; i < nr; i++) {
        for (int j = 0; j < nr; j++) {
            nd->ad[i][j] = Ad[i * nr + j];
            nd->qd[i][j] = Qd[i * nr + j];
        }
        for (int k = 0; k < ZMP_NU; k++)
            nd->bd[i][k] = Bd[i * ZMP_NU + k];
    }
    for (int i = 0; i < ZMP_NM; i++)
        for (int j = 0; j < nr; j++)
            nd->c[i][j] = C[i * nr + j];

    /* Set 0 uses the first three rows of C, set 1 all four. */
    for (int s = 0; s < 2; s++) {
        const int m = s == 0 ? ZMP_NM - 1 : ZMP_NM;
        double *P = P0[s];

        rc = riccati(nr, m, Ad, Qd, C, rv, P, L, &nd->iterations[s]);
        if (rc != ZMP_OK)
            return rc;
        for (int i = 0; i < nr; i++) {
            for (int j = 0; j < m; j++)
                nd->l[s][i][j] = L[i * m + j];
            for (int j = 0; j < nr; j++)
                nd->p[s][i][j] = P[i * nr + j];
        }
    }
    return ZMP_OK;
}

int zmp_observer_build(const zmp_vehicle *v, const zmp_observer_config *c,
                       zmp_observer_gains *out)
{
    zmp_observer_gains g;
    int ridx[ZMP_NR_MAX], nr = 0;
    double gf[ZMP_NR], gm[ZMP_NR];
    double P0[2][ZMP_NR_MAX * ZMP_NR_MAX];
    zmp_error err;
    int rc;

    if (v == NULL || c == NULL || out == NULL || !config_valid(c))
        return ZMP_E_INVAL;
    rc = zmp_vehicle_validate(v, &err);
    if (rc != ZMP_OK)
        return rc;
    rc = zmp_model_reduced_index(ZMP_MODEL_ROLL, ridx, &nr);
    if (rc != ZMP_OK)
        return rc;
    if (nr != ZMP_NR)
        return ZMP_E_INVAL;
    rc = disturbance_columns(v, gf, gm);
    if (rc != ZMP_OK)
        return rc;

    memset(&g, 0, sizeof(g));
    g.cfg = *c;
    g.nr = nr;
    g.n = c->speeds.n;
    g.bytes = (size_t)g.n * sizeof(*g.node);
    g.node = malloc(g.bytes);
    if (g.node == NULL)
        return ZMP_E_NOMEM;

    /* Warm start: each node's Riccati begins at the previous node's P,
     * which is close; the first starts at zero (any P >= 0 converges). */
    memset(P0, 0, sizeof(P0));
    for (int i = 0; i < g.n; i++) {
        const double U = c->speeds.start + i * c->speeds.step;
        rc = build_node(v, c, ridx, nr, U, gf, gm, P0, &g.node[i]);
        if (rc != ZMP_OK) {
            zmp_observer_free(&g);
            return rc;
        }
    }
    *out = g;
    return ZMP_OK;
}

int zmp_observer_step(const zmp_observer_gains *g, zmp_observer *o, double U,
                      const double u[ZMP_NU], const double z[ZMP_NM],
                      int have_roll)
{
    const int set = have_roll ? 1 : 0;
    const int m = have_roll ? ZMP_NM : ZMP_NM - 1;
    double x[ZMP_NR_MAX], e[ZMP_NM] = { 0 };
    const zmp_observer_node *n0, *n1;
    double s, w, w0;
    int cell, nr, status = ZMP_OK;

    if (g == NULL || o == NULL || u == NULL || z == NULL || g->node == NULL ||
        g->n < 2)
        return ZMP_E_INVAL;
    if (!isfinite(U) || !isfinite(u[0]) || !isfinite(u[1]))
        return ZMP_E_INVAL;
    for (int i = 0; i < m; i++)
        if (!isfinite(z[i]))
            return ZMP_E_INVAL;

    s = (U - g->cfg.speeds.start) / g->cfg.speeds.step;
    if (s < -GRID_SLACK || s > (g->n - 1) + GRID_SLACK)
        status = ZMP_E_OUT_OF_TABLE;
    if (s < 0.0)
        s = 0.0;
    else if (s > g->n - 1)
        s = g->n - 1;
    cell = (int)s;
    if (cell > g->n - 2)
        cell = g->n - 2;
    w = s - cell;
    w0 = 1.0 - w;
    n0 = &g->node[cell];
    n1 = &g->node[cell + 1];
    nr = g->nr;

    if (o->initialised) {
        for (int i = 0; i < nr; i++) {
            double acc = 0.0;
            for (int j = 0; j < nr; j++)
                acc += (w0 * n0->ad[i][j] + w * n1->ad[i][j]) * o->x[j];
            for (int k = 0; k < ZMP_NU; k++)
                acc += (w0 * n0->bd[i][k] + w * n1->bd[i][k]) * o->u_prev[k];
            x[i] = acc;
        }
    } else {
        /* Start from what is measured directly, zero for the rest: the
         * selector rows of C are unit vectors, so C_sel^T z_sel puts each
         * measured state in place.  The correction below then fills in V
         * (and phi without roll) from a_y. */
        static const int direct[] = { ZMP_Z_YAW_RATE, ZMP_Z_ROLL_RATE,
                                      ZMP_Z_ROLL };
        for (int i = 0; i < nr; i++) {
            x[i] = 0.0;
            for (int k = 0; k < (have_roll ? 3 : 2); k++)
                x[i] += n0->c[direct[k]][i] * z[direct[k]];
        }
    }

    for (int i = 0; i < m; i++) {
        double pred = 0.0;
        for (int j = 0; j < nr; j++)
            pred += (w0 * n0->c[i][j] + w * n1->c[i][j]) * x[j];
        for (int k = 0; k < ZMP_NU; k++)
            pred += (w0 * n0->d[i][k] + w * n1->d[i][k]) * u[k];
        e[i] = z[i] - pred;
    }
    for (int i = 0; i < nr; i++) {
        double acc = x[i];
        for (int j = 0; j < m; j++)
            acc += (w0 * n0->l[set][i][j] + w * n1->l[set][i][j]) * e[j];
        x[i] = acc;
    }
    /* Finite inputs can still overflow a diverged caller-seeded state. */
    for (int i = 0; i < nr; i++)
        if (!isfinite(x[i]))
            return ZMP_E_INVAL;

    memcpy(o->x, x, sizeof(double) * (size_t)nr);
    memcpy(o->innov, e, sizeof(e));
    o->u_prev[0] = u[0];
    o->u_prev[1] = u[1];
    o->initialised = 1;
    return status;
}
