/*
 * test_table.c - per-speed tables: exact at the nodes, within the stated
 * bound between them along the paper's manoeuvres, built in caller memory
 * and with tire lag, the discrete model they carry, and the configs they
 * refuse.  The C generated from a table is tested in
 * tests/codegen/test_codegen.c.
 */
#include "testutil.h"

#include <string.h>

START_TEST(exact_at_nodes)
{
    const zmp_vehicle v = gmc();
    zmp_table_config cfg;
    zmp_table_config_default(&cfg);
    zmp_table t;
    ck_assert_int_eq(zmp_table_build(&v, &cfg, &t), ZMP_OK);
    ck_assert_uint_eq(t.bytes, zmp_table_size(&cfg));
    ck_assert_uint_eq(t.bytes, 81u * 151u * 16u * sizeof(double));
    const double xr[4] = { 0.4, -0.1, 0.05, 0.03 }, u[2] = { -0.1, 0.14 };
    for (int s = 0; s < 81; s += 20) {
        const double U = 5.0 + 0.5 * s;
        zmp_model m;
        zmp_model_build(&v, ZMP_MODEL_ROLL, U, &m);
        for (int h = 0; h < 151; h += 30) {
            zmp_rows r;
            zmp_preview_rows(&m, 0.01 * h, ZMP_BP_EXACT, &r);
            const double x[6] = { 0, xr[0], xr[1], xr[2], xr[3], 0 };
            double y;
            ck_assert_int_eq(zmp_table_eval(&t, U, h, xr, u, &y), ZMP_OK);
            ck_assert_double_eq_tol(y, zmp_rows_eval(&r, x, u) / m.half_track, 1e-11);
        }
    }
    double y;
    ck_assert_int_eq(zmp_table_eval(&t, 4.9, 0, xr, u, &y), ZMP_E_OUT_OF_TABLE);
    ck_assert_int_eq(zmp_table_eval(&t, 45.1, 0, xr, u, &y), ZMP_E_OUT_OF_TABLE);
    ck_assert_int_eq(zmp_table_eval(&t, 45.0, 0, xr, u, &y), ZMP_OK);
    ck_assert_int_eq(zmp_table_eval(&t, 20.0, 151, xr, u, &y), ZMP_E_INVAL);
    int ih;
    ck_assert_int_eq(zmp_table_horizon_index(&t, 0.33, &ih), ZMP_OK);
    ck_assert_int_eq(ih, 33);
    zmp_table_free(&t);
    zmp_table_free(&t); /* tolerates a freed table */
}
END_TEST

/* States along a manoeuvre at one speed, every 10 ms. */
typedef struct collect {
    int n;
    double x[2000][4];
    double u[2000][2];
    double bank;
} collect;

static int grab(void *ctx, const zmp_sim_sample *s)
{
    collect *c = ctx;
    if (c->n < 2000 && (long)(s->t * 1000.0 + 0.5) % 10 == 0) {
        const double *x = s->x;
        c->x[c->n][0] = x[ZMP_X_V];
        c->x[c->n][1] = x[ZMP_X_R];
        c->x[c->n][2] = x[ZMP_X_PHIDOT];
        c->x[c->n][3] = x[ZMP_X_PHI];
        c->u[c->n][0] = s->steer;
        c->u[c->n][1] = c->bank;
        c->n++;
    }
    return 0;
}

/* Issue 2's goal: worst interpolation error <= 1e-4 in normalised yZMP at
 * mid-grid speeds, over the whole horizon range, for states along the
 * paper's manoeuvres (its smallest and largest amplitudes, corrected). */
START_TEST(interpolation_error_bound)
{
    const zmp_vehicle v = gmc();
    zmp_table_config cfg;
    zmp_table_config_default(&cfg);
    zmp_table t;
    ck_assert_int_eq(zmp_table_build(&v, &cfg, &t), ZMP_OK);
    static collect c;
    double worst = 0.0, worst_U = 0.0;
    int worst_h = 0;
    for (int s = 0; s < 80; s += 3) {
        const double U = 5.25 + 0.5 * s;
        zmp_model m;
        zmp_model_build(&v, ZMP_MODEL_ROLL, U, &m);
        zmp_rows rows[151];
        for (int h = 0; h < 151; h++)
            zmp_preview_rows(&m, 0.01 * h, ZMP_BP_EXACT, &rows[h]);
        static const double cases[3][2] = { { -8.5, 0.55 }, { -23.0, 0.16 }, { -24.0, 1.2 } };
        for (int k = 0; k < 3; k++) {
            zmp_sim_config sc;
            zmp_sim_config_default(&sc);
            sc.scn.speed = U;
            sc.driver.amplitude = cases[k][0] * DEG;
            sc.driver.frequency = cases[k][1];
            sc.preview = 0.5;
            c.n = 0;
            c.bank = sc.scn.bank;
            ck_assert_int_eq(zmp_simulate(&v, &sc, grab, &c, NULL), ZMP_OK);
            for (int i = 0; i < c.n; i++) {
                const double x[6] = { 0, c.x[i][0], c.x[i][1], c.x[i][2], c.x[i][3], 0 };
                for (int h = 0; h < 151; h += 5) {
                    double y;
                    zmp_table_eval(&t, U, h, c.x[i], c.u[i], &y);
                    const double e = fabs(y - zmp_rows_eval(&rows[h], x, c.u[i]) / m.half_track);
                    if (e > worst) {
                        worst = e;
                        worst_U = U;
                        worst_h = h;
                    }
                }
            }
        }
    }
    ck_assert_msg(worst <= 1e-4, "worst interpolation error %.3g at U = %.2f, T = %.2f", worst,
                  worst_U, 0.01 * worst_h);
    zmp_table_free(&t);
}
END_TEST

START_TEST(caller_memory_and_lag_table)
{
    const zmp_vehicle v = gmc();
    zmp_table_config cfg;
    zmp_table_config_default(&cfg);
    cfg.kind = ZMP_MODEL_ROLL_LAG;
    cfg.speeds.n = 11;
    cfg.speeds.step = 4.0;
    cfg.horizons.n = 11;
    cfg.horizons.step = 0.1;
    cfg.dt = 0.01;
    const size_t need = zmp_table_size(&cfg);
    void *mem = malloc(need);
    zmp_table t;
    ck_assert_int_eq(zmp_table_build_into(&v, &cfg, mem, need - 1, &t), ZMP_E_INVAL);
    ck_assert_int_eq(zmp_table_build_into(&v, &cfg, mem, need, &t), ZMP_OK);
    ck_assert_int_eq(t.nr, 6);
    ck_assert_int_eq(t.owns, 0);
    /* the discrete model at a node equals the exact ZOH of the model */
    zmp_speed_pos pos;
    ck_assert_int_eq(zmp_table_locate(&t, 21.0, &pos), ZMP_OK);
    double ad[6][6], bd[6][2];
    ck_assert_int_eq(zmp_table_disc_at(&t, &pos, ad, bd), ZMP_OK);
    zmp_model m;
    zmp_model_build(&v, ZMP_MODEL_ROLL_LAG, 21.0, &m);
    double Ad[8][8], Bd[8][2];
    zmp_discretize(&m, 0.01, Ad, Bd);
    int idx[6], nr;
    zmp_model_reduced_index(ZMP_MODEL_ROLL_LAG, idx, &nr);
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++)
            ck_assert_double_eq_tol(ad[i][j], Ad[idx[i]][idx[j]],
                                    1e-9 * (1 + fabs(Ad[idx[i]][idx[j]])));
        ck_assert_double_eq_tol(bd[i][0], Bd[idx[i]][0], 1e-9 * (1 + fabs(Bd[idx[i]][0])));
    }
    /* built in the caller's memory: the same numbers as an owned table */
    zmp_table own;
    ck_assert_int_eq(zmp_table_build(&v, &cfg, &own), ZMP_OK);
    ck_assert_int_eq(own.owns, 1);
    ck_assert_int_eq(memcmp(own.rows, t.rows, need), 0);
    zmp_table_free(&own);
    zmp_table_free(&t); /* not ours to free: a no-op */
    free(mem);
    ck_assert_uint_eq(zmp_struct_size("zmp_table"), sizeof(zmp_table));
    ck_assert_uint_eq(zmp_struct_size("zmp_sim_config"), sizeof(zmp_sim_config));
    ck_assert_uint_eq(zmp_struct_size("nonsense"), 0);
}
END_TEST

START_TEST(yaw_moment_table)
{
    /* yaw_moment = 1: the rows and the discrete model of the moment model
     * (zmp_model_yaw_moment), h_bank 0; its steering part is the bank
     * table's, and the flag's default leaves a table as it was */
    const zmp_vehicle v = gmc();
    zmp_table_config cfg;
    zmp_table_config_default(&cfg);
    ck_assert_int_eq(cfg.yaw_moment, 0);
    cfg.speeds.start = 20.0;
    cfg.speeds.n = 5;
    cfg.speeds.step = 1.0;
    cfg.horizons.n = 5;
    cfg.horizons.step = 0.1;
    cfg.dt = 0.02;
    zmp_table tb, tm;
    ck_assert_int_eq(zmp_table_build(&v, &cfg, &tb), ZMP_OK);
    cfg.yaw_moment = 1;
    ck_assert_int_eq(zmp_table_build(&v, &cfg, &tm), ZMP_OK);
    ck_assert_double_eq(tm.h_bank, 0.0);
    ck_assert(tb.h_bank > 0.0);
    ck_assert_uint_eq(tm.bytes, tb.bytes);
    zmp_model m, mm;
    zmp_model_build(&v, ZMP_MODEL_ROLL, 22.0, &m);
    zmp_model_yaw_moment(&v, &m, &mm);
    zmp_speed_pos pos;
    ck_assert_int_eq(zmp_table_locate(&tm, 22.0, &pos), ZMP_OK);
    const double xr[4] = { 0.4, -0.1, 0.05, 0.03 }, u[2] = { -0.1, 5e3 };
    const double x[6] = { 0, xr[0], xr[1], xr[2], xr[3], 0 };
    for (int h = 0; h < 5; h++) {
        zmp_rows r;
        zmp_preview_rows(&mm, 0.1 * h, ZMP_BP_EXACT, &r);
        double y;
        ck_assert_int_eq(zmp_table_eval(&tm, 22.0, h, xr, u, &y), ZMP_OK);
        ck_assert_double_eq_tol(y, zmp_rows_eval(&r, x, u) / m.half_track, 1e-9);
        double rb[ZMP_ROW_LEN], rm[ZMP_ROW_LEN];
        zmp_table_row_at(&tb, &pos, h, rb);
        zmp_table_row_at(&tm, &pos, h, rm);
        for (int i = 0; i <= ZMP_NR_MAX; i++) /* the states' and the steering's */
            ck_assert_double_eq(rm[i], rb[i]);
        ck_assert_double_eq_tol(rm[ZMP_NR_MAX + 1], r.ku[1] / m.half_track,
                                1e-12 * fabs(r.ku[1] / m.half_track));
    }
    double ad[ZMP_NR_MAX][ZMP_NR_MAX], bd[ZMP_NR_MAX][ZMP_NU], Ad[8][8], Bd[8][2];
    ck_assert_int_eq(zmp_table_disc_at(&tm, &pos, ad, bd), ZMP_OK);
    zmp_discretize(&mm, 0.02, Ad, Bd);
    const int idx[4] = { ZMP_X_V, ZMP_X_R, ZMP_X_PHIDOT, ZMP_X_PHI };
    for (int i = 0; i < 4; i++)
        ck_assert_double_eq_tol(bd[i][1], Bd[idx[i]][1], 1e-9 * fabs(Bd[idx[i]][1]) + 1e-15);
    cfg.yaw_moment = 2;
    ck_assert_uint_eq(zmp_table_size(&cfg), 0);
    zmp_table_free(&tb);
    zmp_table_free(&tm);
}
END_TEST

START_TEST(bad_config)
{
    const zmp_vehicle v = gmc();
    zmp_table_config cfg;
    zmp_table_config_default(&cfg);
    cfg.speeds.n = 1;
    zmp_table t;
    ck_assert_int_eq(zmp_table_build(&v, &cfg, &t), ZMP_E_INVAL);
    zmp_table_config_default(&cfg);
    cfg.speeds.start = 0.0; /* the model has 1/U terms */
    ck_assert_int_eq(zmp_table_build(&v, &cfg, &t), ZMP_E_INVAL);
    ck_assert_uint_eq(zmp_table_size(&cfg), 0);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("table");
    TCase *c = tcase_create("core");
    tcase_set_timeout(c, 60);
    tcase_add_test(c, exact_at_nodes);
    tcase_add_test(c, interpolation_error_bound);
    tcase_add_test(c, caller_memory_and_lag_table);
    tcase_add_test(c, yaw_moment_table);
    tcase_add_test(c, bad_config);
    suite_add_tcase(s, c);
    return run_suite(s);
}
