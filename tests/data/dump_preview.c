/*
 * dump_preview.c - print A_p and B_p of the roll and tire-lag models over a
 * (U, T) grid for tests/data/expm_accuracy.py, which measures them against a
 * 50-digit reference (and scipy's expm beside it).
 * Line: kind U T Ap (row-major) Bp (row-major).
 */
#include "zmp.h"

#include <stdio.h>

int main(int argc, char **argv)
{
    zmp_vehicle v;
    zmp_error e;
    if (argc < 2 || zmp_vehicle_load(argv[1], &v, &e) != ZMP_OK) {
        fprintf(stderr, "usage: dump_preview VEHICLE.ini (%s)\n", argc < 2 ? "" : e.message);
        return 2;
    }
    for (int kind = ZMP_MODEL_ROLL; kind <= ZMP_MODEL_ROLL_LAG; kind++) {
        for (int iu = 0; iu <= 8; iu++) {
            for (int it = 0; it <= 8; it++) {
                const double U = 5.0 + 5.0 * iu, T = 0.25 * it;
                zmp_model m;
                double Ap[ZMP_NX_MAX][ZMP_NX_MAX], Bp[ZMP_NX_MAX][ZMP_NU];
                if (zmp_model_build(&v, (zmp_model_kind)kind, U, &m) ||
                    zmp_preview_matrices(&m, T, ZMP_BP_EXACT, Ap, Bp))
                    return 1;
                printf("%d %g %g", kind, U, T);
                for (int i = 0; i < m.nx; i++)
                    for (int j = 0; j < m.nx; j++)
                        printf(" %.17g", Ap[i][j]);
                for (int i = 0; i < m.nx; i++)
                    for (int j = 0; j < ZMP_NU; j++)
                        printf(" %.17g", Bp[i][j]);
                printf("\n");
            }
        }
    }
    return 0;
}
