/*
 * tables.c - what zmpd builds from a vehicle file at start-up and on SIGHUP:
 * the preview table over its speeds and horizons, the observer's gains, the
 * MPC's model table and, for the brake strategies, the yaw moment's tables;
 * the only place in zmpd that allocates.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "tables.h"

/* The accelerometer feels a yaw moment at once, through the derivatives
 * it reads (zmp_sensor_rows: Vdot + accel_x rdot + accel_z phiddot); the
 * moment's column M^-1 e_yaw does not depend on the speed.  The gyros
 * read states only. */
static int imu_moment(const zmp_vehicle *v, const zmpd_config *c, double out[ZMP_NM])
{
    zmp_model b, mm;
    int rc = zmp_model_build(v, c->model, c->speeds.start, &b);
    if (rc == ZMP_OK)
        rc = zmp_model_yaw_moment(v, &b, &mm);
    if (rc != ZMP_OK)
        return rc;
    const int in = ZMP_U_BANK; /* the moment model's second input is M_z */
    out[ZMP_Z_YAW_RATE] = out[ZMP_Z_ROLL_RATE] = out[ZMP_Z_ROLL] = 0.0;
    out[ZMP_Z_LAT_ACCEL] = mm.B[ZMP_X_V][in] + c->observer.accel_x * mm.B[ZMP_X_R][in] +
                           c->observer.accel_z * mm.B[ZMP_X_PHIDOT][in];
    return ZMP_OK;
}

int zmpd_tables_build(zmpd_tables *m, const zmpd_config *c, char *err, size_t errlen)
{
    memset(m, 0, sizeof *m);
    zmp_error e;
    int rc = zmp_vehicle_load(c->vehicle, &m->vehicle, &e);
    if (rc != ZMP_OK) {
        snprintf(err, errlen, "%s", e.message[0] ? e.message : zmp_strerror(rc));
        return -1;
    }
    zmp_table_config tc;
    zmp_table_config_default(&tc);
    tc.kind = c->model;
    tc.speeds = c->speeds;
    tc.dt = 0.0;
    tc.horizons.start = 0.0;
    if (c->horizon > 0.0) {
        tc.horizons.n = c->ttl_steps + 1;
        tc.horizons.step = c->horizon / c->ttl_steps;
    } else {
        tc.horizons.n = 1;
        tc.horizons.step = 0.0;
    }
    rc = zmp_table_build(&m->vehicle, &tc, &m->table);
    if (rc != ZMP_OK) {
        snprintf(err, errlen, "%s: preview table: %s", c->vehicle, zmp_strerror(rc));
        zmpd_tables_free(m);
        return -1;
    }
    zmp_observer_config oc = c->observer;
    oc.dt = c->imu_period;
    oc.speeds = c->speeds;
    rc = zmp_observer_build(&m->vehicle, &oc, &m->gains);
    if (rc != ZMP_OK) {
        snprintf(err, errlen, "%s: observer gains: %s", c->vehicle, zmp_strerror(rc));
        zmpd_tables_free(m);
        return -1;
    }
    if (m->gains.nr != m->table.nr) {
        snprintf(err, errlen,
                 "the observer estimates %d states, the tables need %d "
                 "(use model = roll)",
                 m->gains.nr, m->table.nr);
        zmpd_tables_free(m);
        return -1;
    }
    const zmp_strategy s = c->guard.strategy;
    const int brake = s == ZMP_STRATEGY_BRAKE || s == ZMP_STRATEGY_BRAKE_STEER;
    if (brake) {
        /* The brake request's yaw moment, held over the preview as the
         * simulation holds it: the same grid and horizons, the moment model's
         * rows (its part, added to the bank table's by superposition). */
        zmp_table_config mz = tc;
        mz.yaw_moment = 1;
        mz.dt = c->imu_period; /* the observer's step of its response */
        if ((rc = zmp_table_build(&m->vehicle, &mz, &m->mz_table)) != ZMP_OK ||
            (rc = imu_moment(&m->vehicle, c, m->imu_mz)) != ZMP_OK) {
            snprintf(err, errlen, "%s: yaw-moment table: %s", c->vehicle, zmp_strerror(rc));
            zmpd_tables_free(m);
            return -1;
        }
    }
    if (s == ZMP_STRATEGY_MPC || s == ZMP_STRATEGY_BRAKE_STEER) {
        /* The MPC's model: horizon 0 (yZMP now) and the discrete model at
         * its prediction step, interpolated in speed like the rows; with the
         * brake, the moment's on the same grid. */
        zmp_mpc_config mc;
        if ((rc = zmpd_mpc_config(c, &m->vehicle, &mc)) != ZMP_OK) {
            snprintf(err, errlen, "%s: MPC: %s", c->vehicle, zmp_strerror(rc));
            zmpd_tables_free(m);
            return -1;
        }
        zmp_table_config mt = tc;
        mt.horizons.n = 1;
        mt.horizons.step = 0.0;
        mt.dt = mc.dt;
        if ((rc = zmp_table_build(&m->vehicle, &mt, &m->mpc_table)) != ZMP_OK) {
            snprintf(err, errlen, "%s: MPC model table: %s", c->vehicle, zmp_strerror(rc));
            zmpd_tables_free(m);
            return -1;
        }
        mt.yaw_moment = 1;
        if (brake && (rc = zmp_table_build(&m->vehicle, &mt, &m->mpc_mz_table)) != ZMP_OK) {
            snprintf(err, errlen, "%s: MPC yaw-moment table: %s", c->vehicle, zmp_strerror(rc));
            zmpd_tables_free(m);
            return -1;
        }
    }
    m->n_h = tc.horizons.n;
    m->h_step = tc.horizons.step;
    m->built = 1;
    return 0;
}

int zmpd_mpc_config(const zmpd_config *c, const zmp_vehicle *v, zmp_mpc_config *mc)
{
    *mc = c->mpc; /* [mpc]: the bound, the weights, the iterations */
    /* zmpd's horizon H, in the MPC's steps; one decision per IMU sample */
    const long h = lround(c->horizon / mc->dt);
    mc->horizon = h < 1 ? 1 : (h > ZMP_MPC_N ? ZMP_MPC_N : (int)h);
    mc->period = c->imu_period;
    /* Plan within the authority of [limits], not beyond it to be cut after:
     * a cut plan is no longer the one that keeps yZMP within its bound. */
    mc->max_angle = fmin(mc->max_angle, c->steer_limits.max);
    mc->max_rate = fmin(mc->max_rate, c->steer_limits.rate);
    if (c->guard.strategy != ZMP_STRATEGY_BRAKE_STEER)
        return ZMP_OK;
    /* brake+steer: the brake actuator of [guard] as the simulation's (its
     * force, else the vehicle's cap, reached at the rate of one time
     * constant), its force and rate lowered to [limits] as the steering's
     * are: BrakeForce <= max_brake_force and max_decel x the mass. */
    double f = c->guard.brake_force_max;
    int rc = ZMP_OK;
    if (!(f > 0.0) && (rc = zmp_brake_force_cap(v, &f)) != ZMP_OK)
        return rc;
    if (!(c->guard.brake_tau > 0.0))
        return ZMP_E_INVAL;
    mc->brake = 1;
    mc->brake_rate = fmin(f / c->guard.brake_tau, c->brake_limits.rate);
    mc->brake_force_max = fmin(fmin(f, c->brake_limits.max), c->max_decel * v->m);
    return ZMP_OK;
}

void zmpd_tables_free(zmpd_tables *m)
{
    zmp_table_free(&m->table);
    zmp_table_free(&m->mpc_table);
    zmp_table_free(&m->mz_table);
    zmp_table_free(&m->mpc_mz_table);
    zmp_observer_free(&m->gains);
    m->built = 0;
}

size_t zmpd_tables_bytes(const zmpd_tables *m)
{
    return m->table.bytes + m->mpc_table.bytes + m->mz_table.bytes + m->mpc_mz_table.bytes;
}
