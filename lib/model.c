/*
 * model.c - the linear vehicle models at one longitudinal speed:
 * the 3-DOF roll model of Eqs. (3)-(11), its tire-lag variant and the 2-DOF
 * rigid (bicycle) model, each with its linear yZMP output.
 */
#include "internal.h"

#include <math.h>
#include <string.h>

void zmp_model_mass(const zmp_vehicle *v, zmp_model_kind kind, double M[4 * 4])
{
    const double ms = v->m_s, h = v->h_sr;
    const int rigid = kind == ZMP_MODEL_RIGID;
    memset(M, 0, sizeof(double) * 4 * 4);
    /* Eq. (5) */
    M[0 * 4 + 0] = v->m;
    M[0 * 4 + 2] = rigid ? 0.0 : ms * h;
    M[1 * 4 + 0] = rigid ? 0.0 : ms * h;
    M[1 * 4 + 1] = rigid ? 0.0 : -v->i_xz;
    M[1 * 4 + 2] = rigid ? 1.0 : v->i_xx + ms * h * h;
    M[2 * 4 + 1] = v->i_zz;
    M[2 * 4 + 2] = rigid ? 0.0 : -v->i_xz;
    M[3 * 4 + 3] = 1.0;
}

/* Interior (mechanical) equations M qdot + N q = F u, q = [V r phidot phi]
 * (+ [Fyf Fyr] with lag, which enter N), solved for qdot. */
static int interior(const zmp_vehicle *v, zmp_model_kind kind, double U, double Ai[4][6],
                    double Bi[4][2])
{
    const double m = v->m, ms = v->m_s, a = v->a, b = v->b, h = v->h_sr;
    const double Cf = v->c_f, Cr = v->c_r, g = v->g;
    const int lag = kind == ZMP_MODEL_ROLL_LAG;
    const int rigid = kind == ZMP_MODEL_RIGID;
    const int nq = lag ? 6 : 4;

    double M[4 * 4], N[4 * 6] = { 0 }, F[4 * 2] = { 0 };
    zmp_model_mass(v, kind, M);

    /* Eq. (6); with lag the tire forces are states and replace the
     * slip-angle terms. */
    if (lag) {
        N[0 * 6 + 1] = m * U;
        N[0 * 6 + 4] = -1.0;
        N[0 * 6 + 5] = -1.0;
        N[2 * 6 + 4] = -a;
        N[2 * 6 + 5] = b;
    } else {
        N[0 * 6 + 0] = (-Cf - Cr) / U;
        N[0 * 6 + 1] = m * U + (b * Cr - a * Cf) / U;
        N[2 * 6 + 0] = (b * Cr - a * Cf) / U;
        N[2 * 6 + 1] = (-a * a * Cf - b * b * Cr) / U;
        F[0 * 2 + 0] = -Cf;
        F[2 * 2 + 0] = -a * Cf;
    }
    if (!rigid) {
        N[1 * 6 + 1] = ms * h * U;
        N[1 * 6 + 2] = v->d_phi;
        N[1 * 6 + 3] = v->k_phi - ms * h * g;
        N[3 * 6 + 2] = -1.0;
        F[1 * 2 + 1] = ms * h * g;
    }
    /* Eq. (7): the bank pushes the whole mass sideways */
    F[0 * 2 + 1] = m * g;

    /* A_int = -M^-1 N, B_int = M^-1 F (Eqs. 8, 9), one solve for both. */
    double W[4 * 4], R[4 * 8];
    memcpy(W, M, sizeof W);
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < nq; j++)
            R[i * 8 + j] = -N[i * 6 + j];
        for (int j = nq; j < 6; j++)
            R[i * 8 + j] = 0.0;
        R[i * 8 + 6] = F[i * 2 + 0];
        R[i * 8 + 7] = F[i * 2 + 1];
    }
    int rc = zmp_la_solve(4, W, R, 8);
    if (rc != ZMP_OK)
        return rc;
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < 6; j++)
            Ai[i][j] = R[i * 8 + j];
        Bi[i][0] = R[i * 8 + 6];
        Bi[i][1] = R[i * 8 + 7];
    }
    if (rigid) {
        /* No roll: the placeholder roll rows stay identically zero. */
        for (int j = 0; j < 6; j++)
            Ai[2][j] = Ai[3][j] = 0.0;
        Bi[2][0] = Bi[2][1] = Bi[3][0] = Bi[3][1] = 0.0;
    }
    return ZMP_OK;
}

int zmp_model_build(const zmp_vehicle *v, zmp_model_kind kind, double U, zmp_model *out)
{
    if (!v || !out || !(U > 0.0) || !isfinite(U))
        return ZMP_E_INVAL;
    if (kind != ZMP_MODEL_ROLL && kind != ZMP_MODEL_ROLL_LAG && kind != ZMP_MODEL_RIGID)
        return ZMP_E_INVAL;
    if (kind == ZMP_MODEL_ROLL_LAG && !(v->sigma_f > 0.0 && v->sigma_r > 0.0))
        return ZMP_E_INVAL;

    double Ai[4][6], Bi[4][2];
    int rc = interior(v, kind, U, Ai, Bi);
    if (rc != ZMP_OK)
        return rc;

    zmp_model m;
    memset(&m, 0, sizeof m);
    m.kind = kind;
    m.nx = kind == ZMP_MODEL_ROLL_LAG ? ZMP_NX_LAG : ZMP_NX;
    m.speed = U;
    m.half_track = 0.5 * v->t_r;
    m.g = v->g;

    /* Eq. (10): interior block in rows/cols 1..4, ydot = V + U psi,
     * psidot = r.  With lag, the force states follow at 6 and 7. */
    static const int q2x[6] = { ZMP_X_V, ZMP_X_R, ZMP_X_PHIDOT, ZMP_X_PHI, ZMP_X_FYF, ZMP_X_FYR };
    const int nq = kind == ZMP_MODEL_ROLL_LAG ? 6 : 4;
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < nq; j++)
            m.A[q2x[i]][q2x[j]] = Ai[i][j];
        m.B[q2x[i]][0] = Bi[i][0];
        m.B[q2x[i]][1] = Bi[i][1];
    }
    m.A[ZMP_X_Y][ZMP_X_V] = 1.0;
    m.A[ZMP_X_Y][ZMP_X_PSI] = U;
    m.A[ZMP_X_PSI][ZMP_X_R] = 1.0;
    if (kind == ZMP_MODEL_ROLL_LAG) {
        /* sigma/U dF/dt + F = C alpha, alpha_f = (V + a r)/U - delta */
        const double kf = U / v->sigma_f, kr = U / v->sigma_r;
        m.A[ZMP_X_FYF][ZMP_X_V] = kf * v->c_f / U;
        m.A[ZMP_X_FYF][ZMP_X_R] = kf * v->c_f * v->a / U;
        m.A[ZMP_X_FYF][ZMP_X_FYF] = -kf;
        m.B[ZMP_X_FYF][0] = -kf * v->c_f;
        m.A[ZMP_X_FYR][ZMP_X_V] = kr * v->c_r / U;
        m.A[ZMP_X_FYR][ZMP_X_R] = -kr * v->c_r * v->b / U;
        m.A[ZMP_X_FYR][ZMP_X_FYR] = -kr;
    }

    if (kind == ZMP_MODEL_RIGID) {
        /* Eq. (1) with the body rigid on the terrain (roll = bank) and
         * small angles: yZMP = h phi_t - h/g a_Gy + I_xz/(m g) rdot. */
        const double h = v->h, g = v->g;
        m.c_acc[ZMP_X_V] = -h / g;
        m.c_acc[ZMP_X_R] = v->i_xz / (v->m * g);
        m.c_pos[ZMP_X_R] = -h * U / g;
        m.d_pos[ZMP_U_BANK] = h;
    } else {
        /* Eq. (14) */
        const double h = v->h_sr, g = v->g;
        m.c_acc[ZMP_X_V] = -h / g;
        m.c_acc[ZMP_X_PHIDOT] = -v->i_xx / (v->m * g);
        m.c_pos[ZMP_X_R] = -h * U / g;
        m.c_pos[ZMP_X_PHI] = h;
        m.d_pos[ZMP_U_BANK] = h;
    }
    *out = m;
    return ZMP_OK;
}

/* The yaw moment enters the yaw row of Eq. (5)'s M qdot + N q = F u as one
 * more column of F, [0 0 1 0]': its interior column is M^-1 e_yaw.  The
 * steering column stays; the bank column is replaced, with its h_sr weight
 * on yZMP (the moment has none: it moves yZMP only through the states and,
 * via c_acc, their derivatives). */
int zmp_model_yaw_moment(const zmp_vehicle *v, const zmp_model *m, zmp_model *out)
{
    if (!v || !m || !out || !(m->speed > 0.0))
        return ZMP_E_INVAL;
    const int rigid = m->kind == ZMP_MODEL_RIGID;
    double M[4 * 4], e[4] = { 0, 0, 1.0, 0 };
    zmp_model_mass(v, m->kind, M);
    const int rc = zmp_la_solve(4, M, e, 1);
    if (rc != ZMP_OK)
        return rc;
    if (rigid)
        e[2] = e[3] = 0.0;
    static const int q2x[4] = { ZMP_X_V, ZMP_X_R, ZMP_X_PHIDOT, ZMP_X_PHI };
    zmp_model o = *m;
    for (int i = 0; i < ZMP_NX_MAX; i++)
        o.B[i][ZMP_U_BANK] = 0.0;
    for (int i = 0; i < 4; i++)
        o.B[q2x[i]][ZMP_U_BANK] = e[i];
    o.d_pos[ZMP_U_BANK] = 0.0;
    *out = o;
    return ZMP_OK;
}

int zmp_model_reduced_index(zmp_model_kind kind, int idx[ZMP_NR_MAX], int *nr)
{
    if (!idx || !nr)
        return ZMP_E_INVAL;
    static const int base[ZMP_NR_MAX] = { ZMP_X_V,   ZMP_X_R,   ZMP_X_PHIDOT,
                                          ZMP_X_PHI, ZMP_X_FYF, ZMP_X_FYR };
    switch (kind) {
    case ZMP_MODEL_ROLL:
    case ZMP_MODEL_RIGID: *nr = ZMP_NR; break;
    case ZMP_MODEL_ROLL_LAG: *nr = ZMP_NR_LAG; break;
    default: return ZMP_E_INVAL;
    }
    memcpy(idx, base, sizeof base);
    return ZMP_OK;
}

int zmp_model_trim(const zmp_model *m, double bank, double x_out[ZMP_NX_MAX], double *delta_out)
{
    if (!m || !x_out || !delta_out || !isfinite(bank))
        return ZMP_E_INVAL;
    /* Steady state with r = phidot = 0: the derivatives of V, r, phidot
     * (and the tire forces) vanish.  Unknowns: V, delta, phi (roll models),
     * Fyf and Fyr (lag).  Square by construction. */
    int eq[5], unk[5], n = 0;
    const int roll = m->kind != ZMP_MODEL_RIGID;
    eq[n] = ZMP_X_V;
    unk[n++] = ZMP_X_V;
    eq[n] = ZMP_X_R;
    unk[n++] = -1; /* delta */
    if (roll) {
        eq[n] = ZMP_X_PHIDOT;
        unk[n++] = ZMP_X_PHI;
    }
    if (m->kind == ZMP_MODEL_ROLL_LAG) {
        eq[n] = ZMP_X_FYF;
        unk[n++] = ZMP_X_FYF;
        eq[n] = ZMP_X_FYR;
        unk[n++] = ZMP_X_FYR;
    }
    double M[5 * 5], rhs[5];
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++)
            M[i * n + j] = unk[j] < 0 ? m->B[eq[i]][ZMP_U_DELTA] : m->A[eq[i]][unk[j]];
        rhs[i] = -m->B[eq[i]][ZMP_U_BANK] * bank;
    }
    int rc = zmp_la_solve(n, M, rhs, 1);
    if (rc != ZMP_OK)
        return rc;
    memset(x_out, 0, sizeof(double) * ZMP_NX_MAX);
    for (int j = 0; j < n; j++) {
        if (unk[j] < 0)
            *delta_out = rhs[j];
        else
            x_out[unk[j]] = rhs[j];
    }
    return ZMP_OK;
}

int zmp_model_reduce(const zmp_model *m, const double (*A)[ZMP_NX_MAX], const double (*B)[ZMP_NU],
                     zmp_reduced *out)
{
    zmp_reduced r;
    memset(&r, 0, sizeof r);
    int rc = zmp_model_reduced_index(m->kind, r.idx, &r.nr);
    if (rc != ZMP_OK)
        return rc;
    if (!A)
        A = m->A;
    if (!B)
        B = m->B;
    for (int i = 0; i < r.nr; i++) {
        for (int j = 0; j < r.nr; j++)
            r.a[i][j] = A[r.idx[i]][r.idx[j]];
        for (int k = 0; k < ZMP_NU; k++)
            r.b[i][k] = B[r.idx[i]][k];
    }
    r.h_bank = m->d_pos[ZMP_U_BANK] / m->half_track;
    *out = r;
    return ZMP_OK;
}

void zmp_reduced_pack(const zmp_reduced *r, double *a, double *b)
{
    const int nr = r->nr;
    for (int i = 0; i < nr; i++) {
        for (int j = 0; j < nr; j++)
            a[i * nr + j] = r->a[i][j];
        for (int k = 0; b && k < ZMP_NU; k++)
            b[i * ZMP_NU + k] = r->b[i][k];
    }
}

void zmp_reduced_gather(const zmp_reduced *r, const double *x, double *xr)
{
    for (int i = 0; i < r->nr; i++)
        xr[i] = x[r->idx[i]];
}

void zmp_reduced_row(const zmp_reduced *r, const zmp_rows *k, double row[ZMP_ROW_LEN])
{
    memset(row, 0, sizeof(double) * ZMP_ROW_LEN);
    zmp_reduced_gather(r, k->kx, row);
    row[ZMP_NR_MAX + 0] = k->ku[0];
    row[ZMP_NR_MAX + 1] = k->ku[1];
}

int zmp_model_interior(const zmp_model *m, int idx[ZMP_NR_MAX], int *nr,
                       double A[ZMP_NR_MAX * ZMP_NR_MAX])
{
    zmp_reduced r;
    int rc = zmp_model_reduce(m, NULL, NULL, &r);
    if (rc != ZMP_OK)
        return rc;
    if (m->kind == ZMP_MODEL_RIGID)
        r.nr = 2; /* the placeholder roll states are not dynamics */
    zmp_reduced_pack(&r, A, NULL);
    memcpy(idx, r.idx, sizeof r.idx);
    *nr = r.nr;
    return ZMP_OK;
}

int zmp_model_steady(const zmp_model *m, const double u[ZMP_NU], double x_ss[ZMP_NX_MAX])
{
    if (!m || !u || !x_ss || !isfinite(u[0]) || !isfinite(u[1]))
        return ZMP_E_INVAL;
    /* A_r x = -B_r u on the interior block, which is invertible whenever
     * the vehicle is stable at this speed. */
    int idx[ZMP_NR_MAX], nr;
    double A[ZMP_NR_MAX * ZMP_NR_MAX], b[ZMP_NR_MAX];
    int rc = zmp_model_interior(m, idx, &nr, A);
    if (rc != ZMP_OK)
        return rc;
    for (int i = 0; i < nr; i++)
        b[i] = -(m->B[idx[i]][0] * u[0] + m->B[idx[i]][1] * u[1]);
    if ((rc = zmp_la_solve(nr, A, b, 1)) != ZMP_OK)
        return rc;
    memset(x_ss, 0, sizeof(double) * ZMP_NX_MAX);
    for (int i = 0; i < nr; i++)
        x_ss[idx[i]] = b[i];
    return ZMP_OK;
}

int zmp_sensor_rows(const zmp_model *m, double accel_x, double accel_z,
                    double C[ZMP_NM][ZMP_NX_MAX], double D[ZMP_NM][ZMP_NU])
{
    if (!m || !C || !D || !isfinite(accel_x) || !isfinite(accel_z) ||
        !(m->nx > 0 && m->nx <= ZMP_NX_MAX) || !isfinite(m->g))
        return ZMP_E_INVAL;
    memset(C, 0, sizeof(double) * ZMP_NM * ZMP_NX_MAX);
    memset(D, 0, sizeof(double) * ZMP_NM * ZMP_NU);
    C[ZMP_Z_YAW_RATE][ZMP_X_R] = 1.0;
    C[ZMP_Z_ROLL_RATE][ZMP_X_PHIDOT] = 1.0;
    C[ZMP_Z_ROLL][ZMP_X_PHI] = 1.0;
    /* The accelerometer reads acceleration minus gravity along its own y
     * axis.  Its acceleration: a_Gy = Vdot + U r (Eq. 13) of the roll axis
     * point, plus rdot and phiddot on the lever arms.  Gravity: the road
     * plane tilts it by phi_t and the body by phi, the same sense in which
     * Eq. 7 lets m g phi_t push the vehicle and m_s h g (phi + phi_t) roll
     * it, so a vehicle at rest on a bank reads -g phi_t: its tires push it
     * uphill. */
    for (int j = 0; j < m->nx; j++)
        C[ZMP_Z_LAT_ACCEL][j] =
            m->A[ZMP_X_V][j] + accel_x * m->A[ZMP_X_R][j] + accel_z * m->A[ZMP_X_PHIDOT][j];
    for (int k = 0; k < ZMP_NU; k++)
        D[ZMP_Z_LAT_ACCEL][k] =
            m->B[ZMP_X_V][k] + accel_x * m->B[ZMP_X_R][k] + accel_z * m->B[ZMP_X_PHIDOT][k];
    C[ZMP_Z_LAT_ACCEL][ZMP_X_R] += m->speed;
    if (m->kind != ZMP_MODEL_RIGID)
        C[ZMP_Z_LAT_ACCEL][ZMP_X_PHI] -= m->g;
    D[ZMP_Z_LAT_ACCEL][ZMP_U_BANK] -= m->g;
    return ZMP_OK;
}
