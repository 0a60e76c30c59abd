/*
 * test_model.c - model matrices, matrix exponential, Van Loan and the
 * paper's two approximations against the independent numpy/scipy values
 * of tests/data/reference.h.
 */
#include "testutil.h"
#include "internal.h"
#include "reference.h"

#include <string.h>

START_TEST(roll_model_matches_reference)
{
    const zmp_vehicle v = gmc();
    for (int s = 0; s < 4; s++) {
        zmp_model m;
        ck_assert_int_eq(zmp_model_build(&v, ZMP_MODEL_ROLL, zmp_ref_roll_speeds[s], &m), ZMP_OK);
        double A[36], B[12];
        flat(6, 6, ZMP_NX_MAX, &m.A[0][0], A);
        flat(6, 2, ZMP_NU, &m.B[0][0], B);
        ck_assert_double_le(rel_err(A, &zmp_ref_roll_A[s][0][0], 36), ZMP_REF_TOL_MODEL);
        ck_assert_double_le(rel_err(B, &zmp_ref_roll_B[s][0][0], 12), ZMP_REF_TOL_MODEL);
    }
}
END_TEST

/* The yaw moment's column against Eq. (5)'s mass matrix assembled here from
 * the vehicle's numbers: a unit moment from rest accelerates the body so that
 * M qdot = [0 0 1 0]'; the steering column and the state matrix are the
 * model's; a positive moment turns the vehicle with positive r. */
START_TEST(yaw_moment_column_solves_eq5)
{
    const zmp_vehicle v = gmc();
    zmp_model m, b;
    ck_assert_int_eq(zmp_model_build(&v, ZMP_MODEL_ROLL, 26.8, &m), ZMP_OK);
    ck_assert_int_eq(zmp_model_yaw_moment(&v, &m, &b), ZMP_OK);
    const double Vd = b.B[ZMP_X_V][1], rd = b.B[ZMP_X_R][1], pdd = b.B[ZMP_X_PHIDOT][1];
    const double msh = v.m_s * v.h_sr, tol = 1e-9 / v.i_zz;
    ck_assert_double_eq_tol(v.m * Vd + msh * pdd, 0.0, tol * v.m);
    ck_assert_double_eq_tol(msh * Vd - v.i_xz * rd + (v.i_xx + msh * v.h_sr) * pdd, 0.0,
                            tol * v.i_xx);
    ck_assert_double_eq_tol(v.i_zz * rd - v.i_xz * pdd, 1.0, 1e-9);
    ck_assert(b.B[ZMP_X_PHI][1] == 0.0 && b.B[ZMP_X_Y][1] == 0.0 && b.d_pos[1] == 0.0);
    for (int i = 0; i < ZMP_NX_MAX; i++) {
        ck_assert(b.B[i][0] == m.B[i][0]);
        for (int j = 0; j < ZMP_NX_MAX; j++)
            ck_assert(b.A[i][j] == m.A[i][j]);
    }
    double xs[ZMP_NX_MAX];
    const double u[ZMP_NU] = { 0.0, 1000.0 };
    ck_assert_int_eq(zmp_model_steady(&b, u, xs), ZMP_OK);
    ck_assert_double_gt(xs[ZMP_X_R], 0.0);
    /* rigid: no roll, r' = M_z / I_zz */
    ck_assert_int_eq(zmp_model_build(&v, ZMP_MODEL_RIGID, 26.8, &m), ZMP_OK);
    ck_assert_int_eq(zmp_model_yaw_moment(&v, &m, &b), ZMP_OK);
    ck_assert_double_eq_tol(b.B[ZMP_X_R][1], 1.0 / v.i_zz, 1e-12);
    ck_assert(b.B[ZMP_X_V][1] == 0.0 && b.B[ZMP_X_PHIDOT][1] == 0.0);
    ck_assert_int_eq(zmp_model_yaw_moment(NULL, &m, &b), ZMP_E_INVAL);
}
END_TEST

START_TEST(lag_model_matches_reference)
{
    const zmp_vehicle v = gmc();
    for (int s = 0; s < 2; s++) {
        zmp_model m;
        ck_assert_int_eq(zmp_model_build(&v, ZMP_MODEL_ROLL_LAG, zmp_ref_lag_speeds[s], &m),
                         ZMP_OK);
        ck_assert_int_eq(m.nx, 8);
        double A[64], B[16];
        flat(8, 8, ZMP_NX_MAX, &m.A[0][0], A);
        flat(8, 2, ZMP_NU, &m.B[0][0], B);
        ck_assert_double_le(rel_err(A, &zmp_ref_lag_A[s][0][0], 64), ZMP_REF_TOL_MODEL);
        ck_assert_double_le(rel_err(B, &zmp_ref_lag_B[s][0][0], 16), ZMP_REF_TOL_MODEL);
    }
}
END_TEST

START_TEST(eigenvalues_of_the_truck)
{
    const zmp_vehicle v = gmc();
    zmp_model m;
    zmp_model_build(&v, ZMP_MODEL_ROLL, 26.8, &m);
    double re[8], im[8];
    int n;
    ck_assert_int_eq(zmp_model_eigenvalues(&m, re, im, &n), ZMP_OK);
    ck_assert_int_eq(n, 6);
    for (int k = 0; k < 2; k++) {
        int hit = 0;
        for (int i = 0; i < n; i++)
            if (fabs(re[i] - zmp_ref_roll_eig_u26_8_re[k]) < 1e-9 &&
                fabs(fabs(im[i]) - zmp_ref_roll_eig_u26_8_im[k]) < 1e-9)
                hit++;
        ck_assert_int_eq(hit, 2); /* both members of the pair */
    }
}
END_TEST

/* expm relative error <= 1e-12 on the model matrices over T in [0, 2],
 * U in [5, 45] (the goal of issue 2), through the exact preview matrices. */
START_TEST(exact_preview_matrices_match_reference)
{
    const zmp_vehicle v = gmc();
    for (int c = 0; c < 4; c++) {
        zmp_model m;
        zmp_model_build(&v, ZMP_MODEL_ROLL, zmp_ref_roll_preview_cases[c][0], &m);
        double Ap[8][8], Bp[8][2], a[36], b[12];
        ck_assert_int_eq(
            zmp_preview_matrices(&m, zmp_ref_roll_preview_cases[c][1], ZMP_BP_EXACT, Ap, Bp),
            ZMP_OK);
        flat(6, 6, 8, &Ap[0][0], a);
        flat(6, 2, 2, &Bp[0][0], b);
        ck_assert_double_le(rel_err(a, &zmp_ref_roll_Ap[c][0][0], 36), ZMP_REF_TOL_MODEL);
        ck_assert_double_le(rel_err(b, &zmp_ref_roll_Bp[c][0][0], 12), ZMP_REF_TOL_MODEL);
    }
    for (int c = 0; c < 2; c++) {
        zmp_model m;
        zmp_model_build(&v, ZMP_MODEL_ROLL_LAG, zmp_ref_lag_preview_cases[c][0], &m);
        double Ap[8][8], Bp[8][2];
        zmp_preview_matrices(&m, zmp_ref_lag_preview_cases[c][1], ZMP_BP_EXACT, Ap, Bp);
        ck_assert_double_le(rel_err(&Ap[0][0], &zmp_ref_lag_Ap[c][0][0], 64),
                            ZMP_REF_TOL_LAG_PREVIEW);
        ck_assert_double_le(rel_err(&Bp[0][0], &zmp_ref_lag_Bp[c][0][0], 16),
                            ZMP_REF_TOL_LAG_PREVIEW);
    }
}
END_TEST

START_TEST(expm_identities)
{
    /* e^0 = I; e^{diag} = diag(e^d); e^{A} e^{-A} = I for a model matrix
     * over half a second (longer spans make e^{-A} too ill-conditioned for
     * the product to say anything about expm itself). */
    double Z[16] = { 0 }, E[16];
    ck_assert_int_eq(zmp_la_expm(4, Z, E), ZMP_OK);
    for (int i = 0; i < 16; i++)
        ck_assert_double_eq_tol(E[i], i % 5 == 0 ? 1.0 : 0.0, 1e-16);
    double D[9] = { -3.0, 0, 0, 0, 0.5, 0, 0, 0, 7.0 };
    zmp_la_expm(3, D, E);
    ck_assert_double_le(fabs(E[0] - exp(-3.0)) / exp(-3.0), 1e-15);
    ck_assert_double_le(fabs(E[4] - exp(0.5)) / exp(0.5), 1e-15);
    ck_assert_double_le(fabs(E[8] - exp(7.0)) / exp(7.0), 1e-14);
    const zmp_vehicle v = gmc();
    zmp_model m;
    zmp_model_build(&v, ZMP_MODEL_ROLL, 10.0, &m);
    double A[36], nA[36], E1[36], E2[36], P[36];
    flat(6, 6, 8, &m.A[0][0], A);
    for (int i = 0; i < 36; i++) {
        A[i] *= 0.5;
        nA[i] = -A[i];
    }
    zmp_la_expm(6, A, E1);
    zmp_la_expm(6, nA, E2);
    zmp_la_matmul(6, 6, 6, E1, E2, P);
    for (int i = 0; i < 36; i++)
        ck_assert_double_eq_tol(P[i], i % 7 == 0 ? 1.0 : 0.0, 1e-12);
}
END_TEST

START_TEST(discrete_model_matches_reference)
{
    const zmp_vehicle v = gmc();
    zmp_model m;
    zmp_model_build(&v, ZMP_MODEL_ROLL, zmp_ref_disc_speed, &m);
    double Ad[8][8], Bd[8][2], a[36], b[12];
    zmp_discretize(&m, 1e-3, Ad, Bd);
    flat(6, 6, 8, &Ad[0][0], a);
    flat(6, 2, 2, &Bd[0][0], b);
    ck_assert_double_le(rel_err(a, &zmp_ref_disc_Ad_1ms[0][0], 36), ZMP_REF_TOL_MODEL);
    ck_assert_double_le(rel_err(b, &zmp_ref_disc_Bd_1ms[0][0], 12), ZMP_REF_TOL_MODEL);
    zmp_discretize(&m, 1e-2, Ad, Bd);
    flat(6, 6, 8, &Ad[0][0], a);
    flat(6, 2, 2, &Bd[0][0], b);
    ck_assert_double_le(rel_err(a, &zmp_ref_disc_Ad_10ms[0][0], 36), ZMP_REF_TOL_MODEL);
    ck_assert_double_le(rel_err(b, &zmp_ref_disc_Bd_10ms[0][0], 12), ZMP_REF_TOL_MODEL);
}
END_TEST

/* The paper's approximations of B_p: they agree with the exact integral for
 * small T, and the series breaks down for large T and for tire lag. */
START_TEST(series_and_euler_sum)
{
    const zmp_vehicle v = gmc();
    zmp_model m;
    zmp_model_build(&v, ZMP_MODEL_ROLL, 26.8, &m);
    double Ap[8][8], Bx[8][2], Bs[8][2], Be[8][2], x[12], s[12], e[12];
    for (int c = 0; c < 2; c++) {
        const double T = zmp_ref_method_cases[c][1];
        zmp_preview_matrices(&m, T, ZMP_BP_EXACT, Ap, Bx);
        zmp_preview_matrices(&m, T, ZMP_BP_SERIES, Ap, Bs);
        zmp_preview_matrices(&m, T, ZMP_BP_EULER_SUM, Ap, Be);
        flat(6, 2, 2, &Bx[0][0], x);
        flat(6, 2, 2, &Bs[0][0], s);
        flat(6, 2, 2, &Be[0][0], e);
        /* our implementations of the approximations agree with numpy's */
        ck_assert_double_le(rel_err(s, &zmp_ref_roll_bp_series[c][0][0], 12), ZMP_REF_TOL_METHOD);
        ck_assert_double_le(rel_err(e, &zmp_ref_roll_bp_euler[c][0][0], 12), ZMP_REF_TOL_METHOD);
        if (c == 0) {
            ck_assert_double_le(rel_err(s, x, 12), 1e-12); /* series fine at 0.1 s */
            ck_assert_double_le(rel_err(e, x, 12), 2e-2);  /* Euler: O(tau) error */
        } else {
            ck_assert_double_ge(rel_err(s, x, 12), 0.5); /* series broken at 1.5 s */
            ck_assert_double_le(rel_err(e, x, 12), 5e-3);
        }
    }
    zmp_model ml;
    zmp_model_build(&v, ZMP_MODEL_ROLL_LAG, 26.8, &ml);
    zmp_preview_matrices(&ml, 0.5, ZMP_BP_EXACT, Ap, Bx);
    zmp_preview_matrices(&ml, 0.5, ZMP_BP_SERIES, Ap, Bs);
    zmp_preview_matrices(&ml, 0.5, ZMP_BP_EULER_SUM, Ap, Be);
    ck_assert_double_ge(rel_err(&Bs[0][0], &Bx[0][0], 16), 1e3); /* diverges with lag */
    ck_assert_double_le(rel_err(&Be[0][0], &Bx[0][0], 16), 5e-3);
    ck_assert_double_le(rel_err(&Be[0][0], &zmp_ref_lag_bp_euler[0][0], 16), ZMP_REF_TOL_METHOD);
}
END_TEST

START_TEST(lag_reduces_to_roll_model)
{
    /* With tiny relaxation lengths the tire forces follow the slip angles
     * at once: yZMP rows of the two models agree. */
    zmp_vehicle v = gmc();
    v.sigma_f = v.sigma_r = 1e-4;
    zmp_model mr, ml;
    zmp_model_build(&v, ZMP_MODEL_ROLL, 26.8, &mr);
    zmp_model_build(&v, ZMP_MODEL_ROLL_LAG, 26.8, &ml);
    zmp_rows rr, rl;
    zmp_preview_rows(&mr, 0.3, ZMP_BP_EXACT, &rr);
    zmp_preview_rows(&ml, 0.3, ZMP_BP_EXACT, &rl);
    /* the lag model's yZMP for the roll model's state with forces at
     * their quasi-static values */
    const double x[8] = { 0, 0.5, 0.1, 0.05, 0.02, 0 };
    double xl[8];
    memcpy(xl, x, sizeof xl);
    const double delta = -0.1;
    xl[6] = v.c_f * ((x[1] + v.a * x[2]) / 26.8 - delta);
    xl[7] = v.c_r * ((x[1] - v.b * x[2]) / 26.8);
    const double u[2] = { delta, 0.1 };
    ck_assert_double_eq_tol(zmp_rows_eval(&rl, xl, u), zmp_rows_eval(&rr, x, u), 2e-3);
}
END_TEST

START_TEST(preview_rows_match_reference)
{
    const zmp_vehicle v = gmc();
    for (int c = 0; c < 4; c++) {
        zmp_model m;
        zmp_model_build(&v, ZMP_MODEL_ROLL, zmp_ref_rows_cases[c][0], &m);
        zmp_rows r;
        ck_assert_int_eq(zmp_preview_rows(&m, zmp_ref_rows_cases[c][1], ZMP_BP_EXACT, &r), ZMP_OK);
        ck_assert_double_le(rel_err(r.kx, zmp_ref_rows_kx[c], 6), ZMP_REF_TOL_MODEL);
        ck_assert_double_le(rel_err(r.ku, zmp_ref_rows_ku[c], 2), ZMP_REF_TOL_MODEL);
        ck_assert_double_eq_tol(r.h_bank, zmp_ref_rows_h_bank, 1e-15);
        /* yZMP never depends on lateral position or heading */
        ck_assert_double_eq(r.kx[ZMP_X_Y], 0.0);
        ck_assert_double_eq_tol(r.kx[ZMP_X_PSI], 0.0, 1e-15);
    }
    zmp_model ml;
    zmp_model_build(&v, ZMP_MODEL_ROLL_LAG, zmp_ref_lag_rows_case[0], &ml);
    zmp_rows r;
    zmp_preview_rows(&ml, zmp_ref_lag_rows_case[1], ZMP_BP_EXACT, &r);
    ck_assert_double_le(rel_err(r.kx, zmp_ref_lag_rows_kx, 8), ZMP_REF_TOL_LAG_PREVIEW);
    ck_assert_double_le(rel_err(r.ku, zmp_ref_lag_rows_ku, 2), ZMP_REF_TOL_LAG_PREVIEW);
}
END_TEST

START_TEST(current_yzmp_is_eq14)
{
    const zmp_vehicle v = gmc();
    zmp_model m;
    zmp_model_build(&v, ZMP_MODEL_ROLL, 26.8, &m);
    const double x[6] = { 1.0, 0.3, -0.05, 0.02, 0.01, 0.1 };
    const double u[2] = { -0.05, 0.14 };
    /* Eq. (14) written out: c (A x + B u) + h_sr (phi_t + phi - U r / g) */
    double xd[6];
    for (int i = 0; i < 6; i++) {
        xd[i] = m.B[i][0] * u[0] + m.B[i][1] * u[1];
        for (int j = 0; j < 6; j++)
            xd[i] += m.A[i][j] * x[j];
    }
    const double want = -v.h_sr / v.g * xd[1] - v.i_xx / (v.m * v.g) * xd[3] +
                        v.h_sr * (u[1] + x[4] - 26.8 * x[2] / v.g);
    double got;
    zmp_yzmp_now(&m, x, u, &got);
    ck_assert_double_eq_tol(got, want, 1e-13);
    zmp_rows r0;
    zmp_preview_rows(&m, 0.0, ZMP_BP_EXACT, &r0);
    ck_assert_double_eq_tol(zmp_rows_eval(&r0, x, u), want, 1e-13);
}
END_TEST

START_TEST(nonlinear_yzmp_linearises_to_eq2)
{
    /* Small angles: Eq. (1) with h -> h_sr and no I_xz term is Eq. (2). */
    zmp_vehicle v = gmc();
    v.h = v.h_sr;
    v.i_xz = 0.0;
    zmp_kinematics k = { 0 };
    k.bank = 1e-4;
    k.roll = 2e-4;
    k.roll_acc = 1e-3;
    k.a_gy = 1e-3;
    double y;
    ck_assert_int_eq(zmp_yzmp_nonlinear(&v, &k, &y), ZMP_OK);
    const double eq2 = -v.i_xx / (v.m * v.g) * k.roll_acc + v.h_sr * k.roll - v.h_sr / v.g * k.a_gy;
    ck_assert_double_eq_tol(y, eq2, 1e-8);
    /* a steady 0.5 g turn on a flat road: nonlinear and linear close */
    k.roll = 0.05;
    k.bank = 0.0;
    k.roll_acc = 0.0;
    k.a_gy = -0.5 * v.g;
    zmp_yzmp_nonlinear(&v, &k, &y);
    const double lin = v.h_sr * k.roll - v.h_sr / v.g * k.a_gy;
    ck_assert_double_eq_tol(y, lin, 0.05 * fabs(lin));
}
END_TEST

START_TEST(rigid_and_roll_models_in_a_steady_turn)
{
    /* Both models share the lateral/yaw dynamics, so a steady turn has
     * the same yaw rate; their yZMP differ by the height each uses (the
     * rigid model's h in Eq. 1, the roll model's h_sr in Eq. 14) and by
     * the roll the rigid model lacks. */
    const zmp_vehicle v = gmc();
    zmp_model mr, mg;
    zmp_model_build(&v, ZMP_MODEL_ROLL, 26.8, &mr);
    zmp_model_build(&v, ZMP_MODEL_RIGID, 26.8, &mg);
    const double u[2] = { 0.02, 0.0 };
    double xr[8], xg[8], yr, yg;
    ck_assert_int_eq(zmp_model_steady(&mr, u, xr), ZMP_OK);
    ck_assert_int_eq(zmp_model_steady(&mg, u, xg), ZMP_OK);
    zmp_yzmp_now(&mr, xr, u, &yr);
    zmp_yzmp_now(&mg, xg, u, &yg);
    ck_assert_double_eq_tol(xr[ZMP_X_R], xg[ZMP_X_R], 0.05 * fabs(xg[ZMP_X_R]));
    const double ay = 26.8 * xg[ZMP_X_R];
    ck_assert_double_eq_tol(yg, -v.h * ay / v.g, 1e-12);
    const double ayr = 26.8 * xr[ZMP_X_R];
    ck_assert_double_eq_tol(yr, v.h_sr * (xr[ZMP_X_PHI] - ayr / v.g), 1e-12);
    ck_assert(yr * yg > 0.0);
}
END_TEST

START_TEST(trim_holds_heading_on_the_bank)
{
    const zmp_vehicle v = gmc();
    for (int kind = 0; kind < 3; kind++) {
        zmp_model m;
        zmp_model_build(&v, (zmp_model_kind)kind, 26.8, &m);
        double x[8], d;
        ck_assert_int_eq(zmp_model_trim(&m, 8 * DEG, x, &d), ZMP_OK);
        /* xdot = 0 for every interior state, and r = 0 */
        ck_assert_double_eq(x[ZMP_X_R], 0.0);
        for (int i = 1; i < m.nx; i++) {
            if (i == ZMP_X_PSI)
                continue;
            double xd = m.B[i][0] * d + m.B[i][1] * 8 * DEG;
            for (int j = 0; j < m.nx; j++)
                xd += m.A[i][j] * x[j];
            ck_assert_double_eq_tol(xd, 0.0, 1e-9);
        }
    }
    /* the figure: trim on 8 deg puts normalised yZMP near 0.16 */
    zmp_model m;
    zmp_model_build(&v, ZMP_MODEL_ROLL, 26.8, &m);
    double x[8], d, y;
    zmp_model_trim(&m, 8 * DEG, x, &d);
    const double u[2] = { d, 8 * DEG };
    zmp_yzmp_now(&m, x, u, &y);
    ck_assert_double_eq_tol(y / m.half_track, 0.16, 0.01);
}
END_TEST

START_TEST(bode_current_vs_preview)
{
    const zmp_vehicle v = gmc();
    zmp_model m;
    zmp_model_build(&v, ZMP_MODEL_ROLL, 26.8, &m);
    double f[3] = { 0.01, 1.0, 3.0 }, mn[3], pn[3], mp[3], pp[3];
    ck_assert_int_eq(zmp_bode(&m, 0.0, f, 3, mn, pn), ZMP_OK);
    ck_assert_int_eq(zmp_bode(&m, 0.33, f, 3, mp, pp), ZMP_OK);
    /* same DC gain (section 4.1), and the steady-state gain it should be */
    ck_assert_double_eq_tol(mn[0], mp[0], 0.02 * mn[0]);
    double x[8], y;
    const double u[2] = { 1.0, 0.0 };
    zmp_model_steady(&m, u, x);
    zmp_yzmp_now(&m, x, u, &y);
    ck_assert_double_eq_tol(mn[0], fabs(y) / m.half_track, 0.01 * mn[0]);
    /* at higher frequencies the previewed response is above the current */
    ck_assert_double_gt(mp[2], mn[2]);
}
END_TEST

/* zmp.h: out-parameters are left untouched on error.  Each call below is
 * refused after the work it could have written had begun. */
START_TEST(refusals_leave_outputs_untouched)
{
    const zmp_vehicle v = gmc();
    zmp_model m;
    zmp_model_build(&v, ZMP_MODEL_ROLL, 26.8, &m);
    double Ap[ZMP_NX_MAX][ZMP_NX_MAX], Bp[ZMP_NX_MAX][ZMP_NU];
    double Ap0[ZMP_NX_MAX][ZMP_NX_MAX], Bp0[ZMP_NX_MAX][ZMP_NU];
    memset(Ap, 0x5a, sizeof Ap);
    memset(Bp, 0x5a, sizeof Bp);
    memcpy(Ap0, Ap, sizeof Ap);
    memcpy(Bp0, Bp, sizeof Bp);
    ck_assert_int_eq(zmp_preview_matrices(&m, 0.5, (zmp_bp_method)7, Ap, Bp), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_preview_matrices(&m, 2e4, ZMP_BP_EULER_SUM, Ap, Bp), ZMP_E_TOO_LONG);
    ck_assert_mem_eq(Ap, Ap0, sizeof Ap);
    ck_assert_mem_eq(Bp, Bp0, sizeof Bp);

    const double bad[][3] = { { 1.0, 2.0, -1.0 }, { 1.0, 2.0, NAN }, { 1.0, 2.0, INFINITY } };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        double mag[3] = { -7, -7, -7 }, ph[3] = { -7, -7, -7 };
        ck_assert_int_eq(zmp_bode(&m, 0.3, bad[i], 3, mag, ph), ZMP_E_INVAL);
        for (int k = 0; k < 3; k++)
            ck_assert(mag[k] == -7 && ph[k] == -7);
    }
}
END_TEST

START_TEST(bad_arguments)
{
    const zmp_vehicle v = gmc();
    zmp_model m;
    ck_assert_int_eq(zmp_model_build(&v, ZMP_MODEL_ROLL, 0.0, &m), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_model_build(&v, ZMP_MODEL_ROLL, NAN, &m), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_model_build(NULL, ZMP_MODEL_ROLL, 10, &m), ZMP_E_INVAL);
    zmp_model_build(&v, ZMP_MODEL_ROLL, 10, &m);
    zmp_rows r;
    ck_assert_int_eq(zmp_preview_rows(&m, -1.0, ZMP_BP_EXACT, &r), ZMP_E_INVAL);
    double S[4] = { 1, 2, 2, 4 }, b[2] = { 1, 1 };
    ck_assert_int_eq(zmp_la_solve(2, S, b, 1), ZMP_E_SINGULAR);
    ck_assert_str_eq(zmp_strerror(ZMP_E_SIGN), "cornering stiffness has the wrong sign");
    ck_assert_str_eq(zmp_strerror(9999), "unknown error");
}
END_TEST

/* The reduced model is the interior block: lateral position and heading
 * feed nothing, so stepping the reduced ZOH model is stepping the full one
 * and dropping y and psi; the bank term is d_pos over the half-track; the
 * mass matrix is the one the model solved with (M B = F on the bank). */
START_TEST(reduced_model_is_the_interior_block)
{
    const zmp_vehicle v = gmc();
    const zmp_model_kind kinds[3] = { ZMP_MODEL_ROLL, ZMP_MODEL_ROLL_LAG, ZMP_MODEL_RIGID };
    for (int k = 0; k < 3; k++) {
        zmp_model m;
        zmp_reduced r;
        double Ad[ZMP_NX_MAX][ZMP_NX_MAX], Bd[ZMP_NX_MAX][ZMP_NU];
        ck_assert_int_eq(zmp_model_build(&v, kinds[k], 20.0, &m), ZMP_OK);
        ck_assert_int_eq(zmp_discretize(&m, 0.01, Ad, Bd), ZMP_OK);
        ck_assert_int_eq(
            zmp_model_reduce(&m, (const double(*)[ZMP_NX_MAX])Ad, (const double(*)[ZMP_NU])Bd, &r),
            ZMP_OK);
        ck_assert_int_eq(r.nr, kinds[k] == ZMP_MODEL_ROLL_LAG ? ZMP_NR_LAG : ZMP_NR);
        const double h = kinds[k] == ZMP_MODEL_RIGID ? v.h : v.h_sr;
        ck_assert_double_eq_tol(r.h_bank, 2.0 * h / v.t_r, 1e-15);
        double x[ZMP_NX_MAX] = { 0.3, 0.5, 0.1, -0.02, 0.04, 0.2, 300.0, -200.0 };
        const double u[ZMP_NU] = { 0.05, 0.1 };
        double xr[ZMP_NR_MAX], xn[ZMP_NX_MAX], xrn[ZMP_NR_MAX];
        zmp_reduced_gather(&r, x, xr);
        for (int i = 0; i < m.nx; i++) {
            xn[i] = Bd[i][0] * u[0] + Bd[i][1] * u[1];
            for (int j = 0; j < m.nx; j++)
                xn[i] += Ad[i][j] * x[j];
        }
        for (int i = 0; i < r.nr; i++) {
            xrn[i] = r.b[i][0] * u[0] + r.b[i][1] * u[1];
            for (int j = 0; j < r.nr; j++)
                xrn[i] += r.a[i][j] * xr[j];
            ck_assert_double_eq_tol(xrn[i], xn[r.idx[i]], 1e-12 * (1.0 + fabs(xn[r.idx[i]])));
        }
        zmp_rows rows;
        double row[ZMP_ROW_LEN];
        ck_assert_int_eq(zmp_preview_rows(&m, 0.3, ZMP_BP_EXACT, &rows), ZMP_OK);
        zmp_reduced_row(&r, &rows, row);
        double y_full = rows.ku[0] * u[0] + rows.ku[1] * u[1],
               y_red = row[ZMP_NR_MAX] * u[0] + row[ZMP_NR_MAX + 1] * u[1];
        for (int j = 0; j < m.nx; j++)
            y_full += rows.kx[j] * x[j];
        for (int i = 0; i < r.nr; i++)
            y_red += row[i] * xr[i];
        for (int i = r.nr; i < ZMP_NR_MAX; i++)
            ck_assert_double_eq(row[i], 0.0);
        /* kx is zero on y and psi: nothing is lost by the reduction */
        ck_assert_double_eq_tol(y_red, y_full, 1e-12);
    }
    zmp_model m;
    double M[16];
    ck_assert_int_eq(zmp_model_build(&v, ZMP_MODEL_ROLL, 20.0, &m), ZMP_OK);
    zmp_model_mass(&v, ZMP_MODEL_ROLL, M);
    static const int q[4] = { ZMP_X_V, ZMP_X_R, ZMP_X_PHIDOT, ZMP_X_PHI };
    const double F[4] = { v.m * v.g, v.m_s * v.h_sr * v.g, 0.0, 0.0 };
    for (int i = 0; i < 4; i++) {
        double s = 0.0;
        for (int j = 0; j < 4; j++)
            s += M[i * 4 + j] * m.B[q[j]][ZMP_U_BANK];
        ck_assert_double_eq_tol(s, F[i], 1e-9 * v.m * v.g);
    }
}
END_TEST

int main(void)
{
    Suite *s = suite_create("model");
    TCase *core = tcase_create("core");
    tcase_add_test(core, roll_model_matches_reference);
    tcase_add_test(core, lag_model_matches_reference);
    tcase_add_test(core, eigenvalues_of_the_truck);
    tcase_add_test(core, current_yzmp_is_eq14);
    tcase_add_test(core, trim_holds_heading_on_the_bank);
    tcase_add_test(core, rigid_and_roll_models_in_a_steady_turn);
    tcase_add_test(core, nonlinear_yzmp_linearises_to_eq2);
    tcase_add_test(core, bode_current_vs_preview);
    tcase_add_test(core, bad_arguments);
    tcase_add_test(core, refusals_leave_outputs_untouched);
    suite_add_tcase(s, core);
    TCase *pre = tcase_create("preview");
    tcase_add_test(pre, exact_preview_matrices_match_reference);
    tcase_add_test(pre, expm_identities);
    tcase_add_test(pre, discrete_model_matches_reference);
    tcase_add_test(pre, series_and_euler_sum);
    tcase_add_test(pre, lag_reduces_to_roll_model);
    tcase_add_test(pre, preview_rows_match_reference);
    tcase_add_test(pre, yaw_moment_column_solves_eq5);
    tcase_add_test(pre, reduced_model_is_the_interior_block);
    suite_add_tcase(s, pre);
    return run_suite(s);
}
