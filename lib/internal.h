/*
 * internal.h - what the library's modules share and do not export.
 */
#ifndef ZMP_INTERNAL_H
#define ZMP_INTERNAL_H

#include "linalg.h"

/* Strict C11 has no M_PI. */
#define ZMP_PI 3.14159265358979323846

/* Preview rows (Eq. 25) from already computed A_p, B_p. */
int zmp_preview_rows_from(const zmp_model *m,
                          const double Ap[ZMP_NX_MAX][ZMP_NX_MAX],
                          const double Bp[ZMP_NX_MAX][ZMP_NU], zmp_rows *out);

/* Length of each correction half-cosine: the configured one, else 1/(2f)
 * of the driver's profile (Eqs. 27-28 run at the driver's frequency). */
double zmp_correction_duration(const zmp_profile *p, double configured);
/* Simulated time of a scenario: its duration, else long enough for the
 * profile, two corrections and settling. */
double zmp_run_duration(const zmp_scenario *s, const zmp_profile *p,
                        double correction);
/* The guard of the paper's open-loop analysis, one definition for
 * zmp_simulate and the search so the two cannot drift apart: trigger and
 * warn at the threshold, half-cosines of `correction` s, counter-steer to
 * the driver's |amplitude|, return to `rest`, then hold it (latch). */
void zmp_paper_guard(zmp_strategy strategy, double threshold, double amplitude,
                     double correction, double rest, zmp_guard_config *gc);
/* Initial full state and steering offset of a scenario (zero or trim). */
int zmp_scenario_initial(const zmp_model *m, const zmp_scenario *s,
                         double x0[ZMP_NX_MAX], double *delta0);

/* The interior block of A on the reduced state (nr x nr, row-major) and
 * the index list and size behind it; the rigid model keeps only [V r]. */
int zmp_model_interior(const zmp_model *m, int idx[ZMP_NR_MAX], int *nr,
                       double A[ZMP_NR_MAX * ZMP_NR_MAX]);

/* Hermite basis at s in [0, 1] of a cell of width du: weights of the left
 * value, left slope, right value, right slope. */
static inline void zmp_hermite(double s, double du, double w[4])
{
    const double s2 = s * s, s3 = s2 * s;
    w[0] = 2.0 * s3 - 3.0 * s2 + 1.0;
    w[1] = (s3 - 2.0 * s2 + s) * du;
    w[2] = -2.0 * s3 + 3.0 * s2;
    w[3] = (s3 - s2) * du;
}

#endif
