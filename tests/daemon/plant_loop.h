/*
 * plant_loop.h - zmpd's monitor in closed loop with libzmp's model, in one
 * process: each IMU period the vehicle's frames go in (sim_frames.h's
 * encoders), and the ZMP_CORRECTION and ZMP_BRAKE_REQUEST zmpd answers
 * with are applied from the next period on, as tests/e2e's lockstep plant
 * applies them over vcan (zmptools/plant.py: the braked wheel's force as
 * the yaw moment at half the track, the speed falling by force / mass).
 */
#ifndef ZMPD_PLANT_LOOP_H
#define ZMPD_PLANT_LOOP_H

#include "monitor.h"
#include "out_frames.h"
#include "sim_frames.h"

typedef struct zloop_result {
    double peak;        /* largest |yZMP now| of the vehicle */
    double t_peak;      /* s */
    double speed_lost;  /* m/s, by the last sample */
    double brake_peak;  /* N, the largest force applied */
    double t_brake;     /* s with a force applied */
    double dev_peak;    /* rad, the largest |applied steering - driver's| */
    int corrections;    /* samples with zmpd's steering applied */
    int brake_releases; /* ZMP_BRAKE_REQUEST frames with Active = 0 */
    double t_trigger;   /* first INTERVENING status, s; -1: none */
} zloop_result;

/* Runs c's manoeuvre (Eq. 26 from zmp_simulate's start) for c->duration
 * against a monitor initialised here from cfg and tables (free it with
 * zmpd_monitor_free); every frame zmpd sends is also appended to log when
 * it is not NULL.  0, or -1 when the monitor or the model cannot be set up. */
int zloop_run(zmpd_monitor *mon, const zmpd_config *cfg, const zmpd_tables *tables,
              const zsim_config *c, capture *log, zloop_result *out);

#endif
