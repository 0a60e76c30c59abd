/*
 * tables.h - the tables, gains and vehicle zmpd builds from its config and
 * vehicle file (ALLOCATES), which the per-frame pipeline only reads.
 */
#ifndef ZMPD_TABLES_H
#define ZMPD_TABLES_H

#include <stddef.h>
#include "config.h"
#include "zmp.h"

/* What a vehicle file turns into at start-up and on SIGHUP. */
typedef struct zmpd_tables {
    zmp_vehicle vehicle;
    zmp_table table; /* horizons 0, H/n, ..., H */
    zmp_observer_gains gains;
    zmp_table mpc_table;    /* mpc, brake+steer: discrete model at the MPC's step */
    zmp_table mz_table;     /* brake, brake+steer: the yaw moment's part of table,
                               its discrete model at the IMU period */
    double imu_mz[ZMP_NM];  /* what the sensors read at once per N m of it */
    zmp_table mpc_mz_table; /* brake+steer: the moment's part of mpc_table */
    int n_h;                /* number of horizons in the table */
    double h_step;          /* s; 0 when H = 0 */
    int built;
} zmpd_tables;

/* ALLOCATES.  On failure the model is left empty (free-able) and err,
 * when not NULL, says why. */
int zmpd_tables_build(zmpd_tables *m, const zmpd_config *c, char *err, size_t errlen);
void zmpd_tables_free(zmpd_tables *m);
/* Bytes its tables hold (the preview's, the MPC's and the moment's). */
size_t zmpd_tables_bytes(const zmpd_tables *m);
/* The MPC's settings from zmpd's: horizon H in its steps, one decision per
 * IMU period, the steering's (and brake+steer's brake) limits lowered to
 * [limits]; v for brake+steer's force cap.  ZMP_OK or a zmp_status. */
int zmpd_mpc_config(const zmpd_config *c, const zmp_vehicle *v, zmp_mpc_config *mc);

#endif
