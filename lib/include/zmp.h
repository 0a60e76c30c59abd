/*
 * zmp.h - lateral zero-moment-point (yZMP) rollover prediction with preview:
 * the header a program includes for all of libzmp's API.
 *
 *   zmp_core.h      errors, vehicle files, the linear models, preview rows,
 *                   per-speed tables and their C export (conventions, units
 *                   and the state vector are described there)
 *   zmp_analysis.h  steering profiles, the guard and the MPC strategy, the
 *                   observer, the varying-speed stepper, simulation and the
 *                   minimum-preview search
 *
 * Each of the two is self-contained and may be included alone; every
 * function either declares is marked ZMP_API and exported by libzmp.so,
 * and nothing else is.  Build with `pkg-config --cflags --libs zmp`.
 */
#ifndef ZMP_H
#define ZMP_H

#include "zmp_core.h"
#include "zmp_analysis.h"

#endif /* ZMP_H */
