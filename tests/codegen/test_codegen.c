/*
 * test_codegen.c - the C emitted by `zmp table --emit c` compiles on its
 * own (see tests/unit/unit.mk: no include path, -Werror, no libm) and gives
 * the library's look-up bit for bit.
 */
#include "gmc_tab.h"
#include "../unit/testutil.h"

START_TEST(generated_matches_library)
{
    const zmp_vehicle v = gmc();
    zmp_table_config cfg;
    zmp_table_config_default(&cfg);
    cfg.speeds.start = 10.0;
    cfg.speeds.step = 1.0;
    cfg.speeds.n = GMC_TAB_N_SPEEDS;
    cfg.horizons.step = 0.05;
    cfg.horizons.n = GMC_TAB_N_HORIZONS;
    zmp_table t;
    ck_assert_int_eq(zmp_table_build(&v, &cfg, &t), ZMP_OK);
    unsigned long long seed = 12345;
    for (int i = 0; i < 20000; i++) {
        seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
        const double U = 10.0 + (double)(seed >> 11) / 9007199254740992.0 * (GMC_TAB_N_SPEEDS - 1);
        const int ih = (int)((seed >> 7) % GMC_TAB_N_HORIZONS);
        const double xr[4] = { 0.3 * sin(i), 0.2 * cos(i), 0.1 * sin(3.0 * i), 0.05 * cos(5.0 * i) };
        const double u[2] = { 0.2 * sin(7.0 * i), 0.14 };
        double a, b;
        ck_assert_int_eq(zmp_table_eval(&t, U, ih, xr, u, &a), ZMP_OK);
        ck_assert_int_eq(gmc_tab_eval(U, ih, xr, u, &b), 0);
        ck_assert_double_eq(a, b);
    }
    double y;
    const double xr[4] = { 0 }, u[2] = { 0 };
    ck_assert_int_eq(gmc_tab_eval(9.0, 0, xr, u, &y), -1);
    ck_assert_int_eq(gmc_tab_eval(20.0, GMC_TAB_N_HORIZONS, xr, u, &y), -1);
    zmp_table_free(&t);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("codegen");
    TCase *c = tcase_create("core");
    tcase_add_test(c, generated_matches_library);
    suite_add_tcase(s, c);
    return run_suite(s);
}
