/*
 * zmp_analysis.h - libzmp's analysis API: steering profiles, the
 * intervention guard and the MPC strategy, the state observer, the model
 * stepped at a varying speed, simulation and the minimum-preview search
 * (paper section 4).  Self-contained: it builds on the model API of
 * zmp_core.h, which it includes; zmp.h includes both.
 */
#ifndef ZMP_ANALYSIS_H
#define ZMP_ANALYSIS_H

#include "zmp_core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- steering profiles (road-wheel angle, rad) ------------------------- */
typedef enum zmp_profile_kind {
    ZMP_PROFILE_NONE = 0,      /* zero steering */
    ZMP_PROFILE_EVASIVE = 1,   /* Eq. (26): half-cosine ramp to A, then hold */
    ZMP_PROFILE_FISHHOOK = 2,  /* NHTSA fishhook, fixed dwell */
    ZMP_PROFILE_SINE_DWELL = 3 /* FMVSS 126 sine with dwell */
} zmp_profile_kind;

typedef struct zmp_profile {
    zmp_profile_kind kind;
    double amplitude; /* A, rad (sign gives the direction) */
    double frequency; /* f, Hz: Eq. 26 ramp lasts 1/(2f); sine-dwell sine */
    double offset;    /* added to the whole profile (trim steering), rad */
    double start;     /* the profile starts at this time, s */
    /* fishhook: ramp rate (rad/s of road-wheel angle), dwell at A, hold at
     * -A, then a ramp back to zero at the same rate */
    double rate;  /* default 720 deg/s at the handwheel / ratio 17 */
    double dwell; /* fishhook: 0.25 s; sine-dwell: 0.5 s */
    double hold;  /* fishhook: 3 s at -A */
} zmp_profile;

/* Defaults for a kind: the paper's (-8.5 deg, 0.55 Hz) for the evasive
 * input, NHTSA/FMVSS timing for the others. */
ZMP_API void zmp_profile_default(zmp_profile *p, zmp_profile_kind kind);
/* Driver steering at time t. */
ZMP_API double zmp_profile_eval(const zmp_profile *p, double t);
/* Time after which the profile stays constant. */
ZMP_API double zmp_profile_end(const zmp_profile *p);

/* Half-cosine blend from `from` at t0 to `to` at t0 + duration: the shape of
 * Eqs. (27) and (28). */
ZMP_API double zmp_halfcos(double from, double to, double t0, double duration, double t);

/* ---- the intervention guard (used by the simulation and by zmpd) -------- */
typedef enum zmp_strategy {
    ZMP_STRATEGY_NONE = 0,         /* monitor only: warn, never correct */
    ZMP_STRATEGY_RETURN = 1,       /* correction #1, Eq. (27) */
    ZMP_STRATEGY_COUNTER = 2,      /* correction #2, Eq. (28a/b) */
    ZMP_STRATEGY_COUNTER_ONLY = 3, /* Eq. (28a) without (28b): the paper's Fig. 12(b) */
    ZMP_STRATEGY_MPC = 4, /* the least intrusive steering: QP over a horizon (docs/mpc.md) */
    /* Differential braking of the outer front wheel, as production roll
     * stability control does it (docs/braking.md): triggered like #1 by the
     * previewed yZMP, the force built up at the actuator's time constant to
     * its limit, held while |previewed| >= warn, released after. */
    ZMP_STRATEGY_BRAKE = 5,
    /* The MPC with the signed brake force of one front wheel as a second
     * decision variable per step (docs/braking.md, "brake+steer"): steering
     * and braking from one QP, through zmp_guard_step_input. */
    ZMP_STRATEGY_BRAKE_STEER = 6
} zmp_strategy;

/* The one table of strategy names ("none", "return", "counter",
 * "counter-only", "mpc", "brake", "brake+steer") for every command line and
 * configuration file.  zmp_strategy_name gives "?" for an unknown value;
 * zmp_strategy_parse gives ZMP_E_INVAL (and leaves *out) for an unknown name. */
ZMP_API const char *zmp_strategy_name(zmp_strategy s);
ZMP_API int zmp_strategy_parse(const char *name, zmp_strategy *out);

typedef enum zmp_guard_state {
    ZMP_GUARD_DRIVER = 0,       /* driver steers; watching previewed yZMP */
    ZMP_GUARD_RETURNING = 1,    /* half-cosine to rest (Eq. 27 or 28b) */
    ZMP_GUARD_COUNTERING = 2,   /* half-cosine to -A, then hold (Eq. 28a) */
    ZMP_GUARD_HOLD = 3,         /* latched at rest after a correction */
    ZMP_GUARD_MPC = 4,          /* the MPC's steering replaces the driver's */
    ZMP_GUARD_BRAKING = 5,      /* brake: the request builds up or is held; the driver steers */
    ZMP_GUARD_BRAKE_RELEASE = 6 /* brake: the request decays at the actuator's rate */
} zmp_guard_state;

/* ---- the MPC strategy: the least intrusive correction -------------------- */
/* At each solve, over a horizon of N steps of the discrete reduced model at
 * the current speed, with the bank and (as the paper does) the driver's
 * steering held:
 *   min  sum_k (d_k - d_driver)^2 + rho [(d_0 - d_now)^2 + sum_k (d_k - d_{k-1})^2]
 *   s.t. |normalised yZMP_k| <= y_max (k = 0..horizon), |d_k| <= max_angle,
 *        |d_0 - d_now| <= max_rate * period, |d_k - d_{k-1}| <= max_rate * dt.
 * Solved by an OSQP solver generated at build time (lib/mpc_codegen.py,
 * embedded mode 2, no allocation), warm-started from the previous solve.
 * When the driver's steering held over the horizon already keeps every
 * |yZMP_k| <= y_max no QP is solved and the driver steers.  docs/mpc.md. */
#ifndef ZMP_MPC_N
/* steps of the generated solver; lib.mk passes the same number to the
 * generator */
#define ZMP_MPC_N 40
#endif
#ifndef ZMP_MPC_SLOTS
#define ZMP_MPC_SLOTS 4 /* generated solvers: MPCs alive at once (threads) */
#endif
/* zmp_mpc_config_default's rho_brake: weight of (kN of brake force)^2
 * against (deg of steering deviation)^2 (docs/braking.md: measured). */
#define ZMP_MPC_RHO_BRAKE 1.0

typedef struct zmp_mpc_config {
    double dt;        /* prediction step, s (0.02: N steps = 0.8 s) */
    int horizon;      /* constrained steps, 1..ZMP_MPC_N (horizon*dt = preview) */
    double y_max;     /* bound on |normalised yZMP| (0.9) */
    double rho;       /* weight of the steering rate term (1) */
    double max_angle; /* road-wheel angle the actuator reaches, rad (35 deg) */
    double max_rate;  /* road-wheel rate, rad/s (0.74: NHTSA's 720 deg/s / 17) */
    double period;    /* s between solves (0.01, zmpd's IMU period) */
    int max_iter;     /* ADMM iterations per solve (4000) */
    /* brake+steer (brake = 1): the signed brake force f of one front wheel
     * is a second decision variable per step, f > 0 braking the wheel at
     * y = +T_r/2 (side +1), f < 0 the one at -T_r/2, its yaw moment
     * f T_r/2 (zmp_brake_request's convention).  The QP then adds
     *   rho_brake sum_k f_k^2 (f in kN) to the cost, and
     *   |f_k| <= cap, |f_0 - f_now| <= brake_rate period,
     *   |f_k - f_{k-1}| <= brake_rate dt to the constraints;
     * the speed is held over the horizon (re-seen at the next decision). */
    int brake;              /* 0 (default): steering alone, strategy mpc */
    double rho_brake;       /* weight of (force in kN)^2 against (steering
                               deviation in deg)^2; the default is measured
                               (docs/braking.md) */
    double brake_force_max; /* N, > 0 when brake: the largest |f| (callers
                               fill it, e.g. zmp_brake_force_cap); default 0 */
    double brake_rate;      /* N/s, > 0 when brake: the actuator's build-up
                               rate (rule: brake_force_max / brake_tau, the
                               first-order pump's initial slope); default 0 */
} zmp_mpc_config;

typedef enum zmp_mpc_status {
    ZMP_MPC_DRIVER = 0,       /* the driver's input is safe: no QP solved */
    ZMP_MPC_SOLVED = 1,       /* the QP's first steering */
    ZMP_MPC_INFEASIBLE = 2,   /* no steering within limits keeps yZMP <= y_max:
                                 full-authority steer toward the safe side */
    ZMP_MPC_NOT_CONVERGED = 3 /* max_iter reached: the same fallback */
} zmp_mpc_status;

typedef struct zmp_mpc_result {
    double delta; /* road-wheel angle to command, rad */
    zmp_mpc_status status;
    int iterations;            /* ADMM iterations of this solve (0: none) */
    double y_driver;           /* largest |yZMP_k| with the driver's input held */
    double y_plan;             /* largest |yZMP_k| of the plan (the fallback's: held) */
    double prim_res, dual_res; /* OSQP's residuals of the KKT conditions (0: no QP) */
    double force;              /* N, signed as zmp_mpc_config's f: the brake force
                                  to command (0 without brake, and when DRIVER) */
} zmp_mpc_result;

typedef struct zmp_mpc {
    zmp_mpc_config cfg;
    int slot;     /* generated solver owned, -1 none */
    int nr;       /* reduced state size of the model */
    double speed; /* speed of the model in the solver, NaN before */
    double ad[ZMP_NR_MAX][ZMP_NR_MAX], bd[ZMP_NR_MAX][ZMP_NU];
    double c[ZMP_NR_MAX], d, e; /* yZMP_k = c x_k + d delta + e phi_t (normalised) */
    double gain[ZMP_MPC_N + 1]; /* yZMP_k per rad of steering held from x = 0 */
    long solves, infeasible, not_converged;
    long iterations; /* summed over solves */
    /* brake = 1: the moment model's reduced ZOH column (per N m), its
     * normalised current-yZMP weight (per N m), the arm T_r/2 (m) from
     * force to moment, and yZMP_k per N of force held from x = 0 */
    double bd_mz[ZMP_NR_MAX], e_mz, arm;
    double gain_mz[ZMP_MPC_N + 1];
} zmp_mpc;

/* brake = 0, rho_brake = the measured default, brake_force_max = brake_rate
 * = 0 (a brake config needs them filled). */
ZMP_API void zmp_mpc_config_default(zmp_mpc_config *c);
/* Claims one of the ZMP_MPC_SLOTS generated solvers of its family (the
 * steering one, or with cfg.brake the two-input one; ZMP_E_BUSY when all
 * are taken; threads may each hold one).  ZMP_E_INVAL for a bad config. */
ZMP_API int zmp_mpc_init(zmp_mpc *m, const zmp_mpc_config *c);
/* Gives the solver back; safe on a released struct and on one whose
 * zmp_mpc_init failed (for any reason).  Memory merely zeroed names slot 0,
 * perhaps another MPC's: set slot = -1 before releasing such a struct. */
ZMP_API void zmp_mpc_release(zmp_mpc *m);
/* The model at speed U: reduced discrete model at cfg.dt, the normalised
 * current-yZMP row (ZMP_ROW_LEN, as zmp_table_row_at gives it) and the bank
 * term h_sr / (T_r/2).  Writes the solver's matrices and refactors (no
 * allocation); call again when the speed changes.  Steering-only configs:
 * a brake config gives ZMP_E_INVAL (zmp_mpc_set_model_mz). */
ZMP_API int zmp_mpc_set_model(zmp_mpc *m, double U, int nr,
                              double ad[ZMP_NR_MAX][ZMP_NR_MAX], /* read only (C11 has no */
                              double bd[ZMP_NR_MAX][ZMP_NU],     /* const 2-D parameters) */
                              const double row[ZMP_ROW_LEN], double h_bank_norm);
/* brake = 1: the model as zmp_mpc_set_model plus the yaw-moment model's
 * reduced ZOH column bd_mz (per N m), its normalised current-yZMP weight
 * row_mz (per N m: c_acc * xdot responds at once) and the arm T_r/2 (m)
 * from the signed force to its moment.  A steering-only config gives
 * ZMP_E_INVAL. */
ZMP_API int zmp_mpc_set_model_mz(zmp_mpc *m, double U, int nr,
                                 double ad[ZMP_NR_MAX][ZMP_NR_MAX], /* read only */
                                 double bd[ZMP_NR_MAX][ZMP_NU],     /* read only */
                                 const double row[ZMP_ROW_LEN], double h_bank_norm,
                                 const double bd_mz[ZMP_NR_MAX], double row_mz, double arm);
/* The same built from a vehicle at speed U (model, exact ZOH at cfg.dt,
 * rows of Eq. 14; with cfg.brake the moment model too): for simulations
 * and tests, not the real-time path (it takes a matrix exponential). */
ZMP_API int zmp_mpc_set_vehicle(zmp_mpc *m, const zmp_vehicle *v, zmp_model_kind kind, double U);
/* The same from a table with one horizon (0 s) and the discrete model at
 * cfg.dt; the solver is refactored only when U moved more than speed_tol
 * from the last model's speed.  ZMP_E_OUT_OF_TABLE beyond the grid.
 * Steering-only configs (brake: zmp_mpc_set_speed_mz). */
ZMP_API int zmp_mpc_set_speed(zmp_mpc *m, const zmp_table *t, double U, double speed_tol);
/* brake = 1, the real-time path: t the bank table as zmp_mpc_set_speed's,
 * tmz the same grid, kind and dt built with zmp_table_config.yaw_moment = 1.
 * No matrix exponential, no allocation. */
ZMP_API int zmp_mpc_set_speed_mz(zmp_mpc *m, const zmp_table *t, const zmp_table *tmz, double U,
                                 double speed_tol);
/* One decision from the reduced state xr, the bank, the steering in effect
 * and the driver's.  overriding: the previous decision was not DRIVER (the
 * hand-back then respects the rate limit).  No allocation.  On a brake
 * config it is zmp_mpc_step_brake with force_now = cap = 0. */
ZMP_API int zmp_mpc_step(zmp_mpc *m, const double *xr, double bank, double delta_now,
                         double delta_driver, int overriding, zmp_mpc_result *out);
/* One decision with the brake (brake = 1; a steering-only config gives
 * ZMP_E_INVAL).  force_now: the signed force in effect (N); cap: the
 * largest |f| allowed this decision, 0 <= cap <= cfg.brake_force_max (the
 * guard lowers it to 0 after brake_duration, zmpd to its [limits]).  A cap
 * below |force_now| ramps down at brake_rate: the bound on |f_k| is
 * max(cap, |force_now| - brake_rate (period + k dt)).
 * DRIVER (steering = the driver's, force 0) only when the driver's steering
 * with no brake, held over the horizon, keeps the bound and the hand-back
 * respects both rates (|delta_driver - delta_now| <= max_rate period when
 * overriding, |force_now| <= brake_rate period).  Infeasible or not
 * converged: full steering rate AND full brake build-up toward the sides
 * that lower the worst predicted |yZMP|, within the angle and the cap.
 * out->delta and out->force are clipped to the actuator's angle, rates and
 * the cap (ADMM meets its bounds only to its tolerance). */
ZMP_API int zmp_mpc_step_brake(zmp_mpc *m, const double *xr, double bank, double delta_now,
                               double delta_driver, double force_now, double cap, int overriding,
                               zmp_mpc_result *out);
/* The last QP's whole plan, steering per step in rad (n <= ZMP_MPC_N). */
ZMP_API int zmp_mpc_plan(const zmp_mpc *m, double *plan, int n);
/* The last QP's brake plan, signed N per step (n <= ZMP_MPC_N; brake = 1). */
ZMP_API int zmp_mpc_plan_brake(const zmp_mpc *m, double *plan, int n);

typedef struct zmp_guard_config {
    zmp_strategy strategy;
    double threshold;         /* |previewed normalised yZMP| that triggers, 1.0 */
    double warn;              /* |previewed| that raises a warning, < threshold */
    double duration;          /* of each half-cosine, s: 1/(2f) in the paper */
    double counter_amplitude; /* |A| of Eq. 28a: target is -sign(steer*)*|A| */
    double rest;              /* steering the corrections return to (0 or trim) */
    int latch;                /* 1: hold rest after the last correction (paper's
                                 open-loop analysis); 0: hand back to the driver.
                                 The brake strategy ignores it */
    /* The brake actuator (STRATEGY_BRAKE): */
    double brake_force_max; /* N on the braked wheel; 0 (the default): the
                               vehicle's cap, ZMP_BRAKE_MU x its static front
                               wheel load m g b / (2 (a + b)) */
    double brake_tau;       /* s, first-order pressure build-up and release
                               (an ESC pump: 0.12) */
    double brake_duration;  /* s, longest continuous brake request (3); after
                               it the request is released and not re-applied
                               until |previewed| < warn */
} zmp_guard_config;

#ifndef ZMP_BRAKE_MU
#define ZMP_BRAKE_MU 0.9 /* road friction behind the default brake force cap */
#endif
/* A released request ends (exactly zero) after this many time constants:
 * e^-5, under 1 % of the force it released from. */
#define ZMP_BRAKE_RELEASE_TAUS 5.0
/* The brake force cap of a vehicle: ZMP_BRAKE_MU x the static load of one
 * front wheel, m g b / (2 (a + b)) (8.1 kN for the GMC 2500): the one
 * formula behind brake_force_max = 0.  ZMP_E_INVAL for NULL or a vehicle
 * that gives no positive finite cap. */
ZMP_API int zmp_brake_force_cap(const zmp_vehicle *v, double *out);

typedef struct zmp_guard {
    zmp_guard_config cfg;
    zmp_guard_state state;
    double t0;        /* start of the current half-cosine */
    double from, to;  /* its end points */
    int side;         /* sign of the previewed yZMP that triggered */
    int corrections;  /* half-cosines started so far (MPC: take-overs) */
    double t_trigger; /* t* of the first trigger, -1 if none */
    zmp_mpc *mpc;     /* STRATEGY_MPC: the caller's, zmp_guard_attach_mpc */
    double mpc_delta; /* the MPC's last steering, held between solves */
    double t_solve;   /* time of the last MPC decision, -1 before */
    zmp_mpc_result mpc_last;
    /* STRATEGY_BRAKE: the request as a fraction of the force limit,
     * level(t) = 1 + (level0 - 1) e^{-(t - t0)/tau} while BRAKING and
     * level_rel e^{-(t - t_rel)/tau} while released; side is the braked wheel */
    double brake_start;                  /* start of the continuous request (duration) */
    double brake_level0;                 /* level at t0 (a re-application starts there) */
    double brake_t_rel, brake_level_rel; /* release instant and level */
    int brake_blocked;                   /* duration spent: no re-application until
                                            |previewed| < warn */
    /* STRATEGY_BRAKE_STEER: the MPC's last signed force (N), held between
     * decisions, and when this override first braked (-1: not yet) */
    double mpc_force;
    double mpc_brake_t0;
} zmp_guard;

typedef struct zmp_guard_out {
    int active;    /* 1 while the guard overrides the driver */
    int warning;   /* 1 when |previewed| >= warn */
    int triggered; /* 1 on the sample a correction starts */
    zmp_guard_state state;
    int infeasible; /* MPC: the last decision fell back (no safe steering
                       within the limits, or no convergence) */
} zmp_guard_out;

/* What a state-aware strategy (MPC) sees each sample; the others use only
 * yp and steer_now. */
typedef struct zmp_guard_input {
    double yp;        /* previewed normalised yZMP */
    double steer_now; /* steering in effect at t */
    double driver;    /* the driver's steering at t */
    const double *xr; /* reduced state estimate (nr values) */
    double bank;      /* terrain bank, rad */
    double brake_now; /* N, signed as zmp_mpc_config's f: the brake force in
                         effect at t (BRAKE_STEER; 0 for the others) */
} zmp_guard_input;

ZMP_API void zmp_guard_config_default(zmp_guard_config *c);
/* ZMP_E_INVAL for a bad config (brake_force_max, brake_tau and
 * brake_duration are checked for BRAKE and BRAKE_STEER alike). */
ZMP_API int zmp_guard_init(zmp_guard *g, const zmp_guard_config *c);
/* The steering the guard puts on the road wheels at time t, given what the
 * driver asks for: the driver's value in DRIVER, the correction otherwise.
 * Pure: call it as often as needed (the daemon asks for t + one period). */
ZMP_API double zmp_guard_command(const zmp_guard *g, double t, double driver_steer);
/* One sample's decision at time t from the previewed normalised yZMP and the
 * steering in effect at t (the start value of a correction triggered now).
 * A correction decided here shapes zmp_guard_command() from t on. */
ZMP_API int zmp_guard_step(zmp_guard *g, double t, double yzmp_preview_norm, double steer_now,
                           zmp_guard_out *out);
/* What the guard asks of the brakes at time t (all zero when it does not
 * brake). */
typedef struct zmp_brake_request {
    double force; /* N, >= 0: longitudinal brake force on the braked wheel */
    int side;     /* the braked front wheel's side of the model's lateral axis:
                     +1 the wheel at y = +T_r/2, -1 at -T_r/2, 0 none.  On
                     zmp's bus (dbc/zmp.dbc, ISO 8855: steering and yaw rate
                     positive left) +1 is the LEFT front wheel; read in SAE
                     J670 axes (y right) it is the right one */
    double mz;    /* N m about the vertical axis, the sign of a positive yaw
                     rate r: side * force * T_r / 2 (the wheel at y = side
                     T_r/2 pulled back by force turns the vehicle towards it) */
    double ax;    /* m/s^2, >= 0: the deceleration this force gives the
                     vehicle, force / m */
} zmp_brake_request;

/* Like zmp_guard_command for the steering: the brake request in effect at t
 * (after the actuator's first-order build-up), given the vehicle (track,
 * mass, and the force cap when cfg.brake_force_max is 0).  Pure.
 * The braked wheel is the outer front wheel of the turn that the previewed
 * yZMP announces: a positive previewed yZMP (the ZMP towards +y, in a turn
 * towards -y, r < 0) brakes the front wheel at +y (side +1, mz > 0), a
 * negative one the wheel at -y (side -1, mz < 0); mz then opposes the yaw
 * rate.  The signs of side and mz never disagree.
 * STRATEGY_BRAKE_STEER: the attached MPC's last signed force f, held
 * between its decisions (no shaping: the MPC plans within the actuator's
 * rate): force = |f|, side = sign f, mz = f T_r/2, ax = |f|/m; zero while
 * the guard is in DRIVER.
 * ZMP_E_INVAL for NULL arguments or a non-finite t. */
ZMP_API int zmp_guard_brake(const zmp_guard *g, const zmp_vehicle *v, double t,
                            zmp_brake_request *out);

/* Drop any correction and return to DRIVER (e.g. on degraded inputs). */
ZMP_API void zmp_guard_reset(zmp_guard *g);
/* STRATEGY_MPC with an MPC of cfg.brake = 0, STRATEGY_BRAKE_STEER with one
 * of cfg.brake = 1 (ZMP_E_INVAL otherwise): the MPC (initialised, its model
 * set) the guard asks; the caller keeps it alive and its model current. */
ZMP_API int zmp_guard_attach_mpc(zmp_guard *g, zmp_mpc *m);
/* zmp_guard_step with the whole sample: every strategy goes through it.
 * MPC decides every cfg.period of the attached MPC (and holds its steering
 * in between); the others are zmp_guard_step(t, in->yp, in->steer_now).
 * BRAKE_STEER decides as MPC with zmp_mpc_step_brake from in->brake_now:
 * state ZMP_GUARD_MPC while it overrides (steering, braking or both), cap
 * = the MPC's brake_force_max until this override has braked for
 * cfg.brake_duration, then 0 (the force ramps down at the MPC's
 * brake_rate) until the override ends; out.infeasible as for MPC. */
ZMP_API int zmp_guard_step_input(zmp_guard *g, double t, const zmp_guard_input *in,
                                 zmp_guard_out *out);

/* ---- steady-state Kalman observer on the reduced model ------------------ */
/* Measurements: yaw rate, roll rate, the lateral accelerometer's specific
 * force and roll angle, any observable subset of them (the sensors a
 * vehicle has).  Gains per speed and per sensor set from the discrete
 * Riccati equation at the IMU period, interpolated linearly in speed (the
 * gains and the discrete model vary smoothly in U; docs/observer.md gives
 * the error).  Model, noise units, sensor sets and tuning: docs/observer.md. */
#define ZMP_NM 4 /* r, phidot, f_y, phi */
enum { ZMP_Z_YAW_RATE = 0, ZMP_Z_ROLL_RATE, ZMP_Z_LAT_ACCEL, ZMP_Z_ROLL };

/* A sensor set: bit ZMP_Z_i stands for measurement i.  The yaw rate and the
 * lateral accelerometer of an ESC cluster, (b) with a roll-rate gyro, (c)
 * with a roll angle as well:
 *   ZMP_SENSE_YAW_RATE | ZMP_SENSE_LAT_ACCEL               (a)
 *   ... | ZMP_SENSE_ROLL_RATE                              (b)
 *   ... | ZMP_SENSE_ROLL_RATE | ZMP_SENSE_ROLL_ANGLE = ALL  (c) */
#define ZMP_SENSE_YAW_RATE (1u << ZMP_Z_YAW_RATE)
#define ZMP_SENSE_ROLL_RATE (1u << ZMP_Z_ROLL_RATE)
#define ZMP_SENSE_LAT_ACCEL (1u << ZMP_Z_LAT_ACCEL)
#define ZMP_SENSE_ROLL_ANGLE (1u << ZMP_Z_ROLL)
#define ZMP_SENSE_ALL 0xFu
#define ZMP_SENSE_SETS 16 /* every subset, indexed by its mask */

#ifndef ZMP_OBSERVER_MAX_ITER
/* Riccati doubling steps before NOCONV (9-15 settle it; a diverging one
 * overflows long before) */
#define ZMP_OBSERVER_MAX_ITER 10000
#endif
/* A set observes the state when, at every speed node, no combination of
 * the states keeps more than this fraction of the variance it would have
 * with no sensor at all (over ZMP_OBSERVER_HORIZON_STEPS samples of the
 * process noise): docs/observer.md, "sensor sets". */
#define ZMP_OBSERVER_MAX_RETAINED 0.9
#define ZMP_OBSERVER_HORIZON_STEPS 512

typedef struct zmp_observer_config {
    double dt;       /* IMU period, s (default 0.01) */
    zmp_grid speeds; /* same grid as the preview table, 5:45:0.5 */
    /* Process noise, continuous white-noise PSDs (= 2 sigma^2 tau for a
     * disturbance of std sigma and correlation time tau): */
    double q_steer;   /* road-wheel angle error, rad^2 s */
    double q_lateral; /* lateral force at the CG, N^2 s */
    double q_roll;    /* roll moment on the sprung mass, (N m)^2 s */
    /* Measurement noise, std dev of one sample: */
    double r_yaw_rate;  /* rad/s */
    double r_roll_rate; /* rad/s */
    double r_lat_accel; /* m/s^2 */
    double r_roll;      /* rad */
    /* The sensors the vehicle has (ZMP_SENSE_*, default ALL).  Gains are
     * built for this set and every observable subset of it, so that a
     * sample may go without a sensor that went stale. */
    unsigned sensors;
    /* Where the accelerometer sits on the sprung mass: accel_x ahead of the
     * CG, accel_z above the roll axis, m (default 0, 0: on the roll axis
     * under the CG, where a floor-mounted ESC cluster roughly is).  It
     * reads a_Gy + accel_x rdot + accel_z phiddot - g (phi + phi_t). */
    double accel_x;
    double accel_z;
} zmp_observer_config;

/* Everything the filter uses at one speed node, reduced state order
 * [V r phidot phi] (nr of ZMP_NR_MAX used).  Per sensor set s (indexed by
 * its mask), L's columns follow ZMP_Z_* and are zero for sensors not in s. */
typedef struct zmp_observer_node {
    double speed;                      /* U, m/s */
    double ad[ZMP_NR_MAX][ZMP_NR_MAX]; /* x+ = ad x + bd u (ZOH, dt) */
    double bd[ZMP_NR_MAX][ZMP_NU];
    double qd[ZMP_NR_MAX][ZMP_NR_MAX]; /* discrete process noise (Van Loan) */
    double c[ZMP_NM][ZMP_NR_MAX];      /* z = c x + d u */
    double d[ZMP_NM][ZMP_NU];
    double l[ZMP_SENSE_SETS][ZMP_NR_MAX][ZMP_NM];     /* steady-state gain */
    double p[ZMP_SENSE_SETS][ZMP_NR_MAX][ZMP_NR_MAX]; /* a-priori error covariance */
    /* Largest fraction of its no-sensor variance that a state combination
     * keeps with set s (1: some combination is not observed at all). */
    double retained[ZMP_SENSE_SETS];
    int iterations[ZMP_SENSE_SETS]; /* Riccati iterations it took */
} zmp_observer_node;

typedef struct zmp_observer_gains {
    zmp_observer_config cfg;
    int nr;                             /* 4: the ZMP_MODEL_ROLL reduced state */
    int n;                              /* speed nodes = cfg.speeds.n */
    unsigned usable;                    /* bit s: gains for sensor set s were built */
    unsigned char best[ZMP_SENSE_SETS]; /* zmp_observer_select per present set */
    zmp_observer_node *node;            /* n nodes, one allocation */
    size_t bytes;                       /* memory held */
} zmp_observer_gains;

typedef struct zmp_observer {
    double x[ZMP_NR_MAX];  /* reduced state estimate x(k|k) */
    double u_prev[ZMP_NU]; /* last sample's input, for the next predict */
    double innov[ZMP_NM];  /* last innovation z - C x(k|k-1) - D u
                              (0 for sensors not in the sample) */
    int initialised;       /* 0: the next step starts from the measurement;
                              a caller may seed x (and u_prev) and set 1 */
} zmp_observer;

/* Defaults: 100 Hz, 5:45:0.5 m/s, all four sensors, the accelerometer on
 * the roll axis, and the noise of docs/observer.md. */
ZMP_API void zmp_observer_config_default(zmp_observer_config *c);
/* ALLOCATES once: discrete model, Q_d and the steady-state gains of
 * cfg.sensors and of each observable subset at every speed node.
 * ZMP_E_INVAL for a bad config (dt, grid, noise not positive and finite,
 * sensors outside ZMP_SENSE_ALL, mount not finite or not on the body),
 * ZMP_E_UNOBSERVABLE if cfg.sensors (0 included) does not observe the state,
 * ZMP_E_NOCONV if a Riccati iteration does not settle, or a
 * zmp_model_build()/linalg error; *out is untouched on error. */
ZMP_API int zmp_observer_build(const zmp_vehicle *v, const zmp_observer_config *c,
                               zmp_observer_gains *out);
/* Frees and zeroes; safe on a zeroed, half-built or already freed struct. */
ZMP_API void zmp_observer_free(zmp_observer_gains *g);
ZMP_API void zmp_observer_reset(zmp_observer *o);
/* 1 if the gains hold sensor set `sensors`, else 0. */
ZMP_API int zmp_observer_usable(const zmp_observer_gains *g, unsigned sensors);
/* The usable subset of `present` with the most sensors (ties: the one that
 * leaves the least unobserved variance at the middle node), 0 if none.
 * Worked out by the build: a table look-up, for every sample. */
ZMP_API unsigned zmp_observer_select(const zmp_observer_gains *g, unsigned present);
/* One IMU sample, one period dt after the previous call: predict with the
 * previous sample's input, x = Ad x + Bd u_prev, then correct with the
 * measurements of this sample, x += L_s (z - C x - D u) over the sensors in
 * s = `sensors`; z[i] for a sensor not in s is never read (may be NaN).
 * z = [r, phidot, f_y, phi], u = [delta, phi_t].  No allocation, no exp.
 * Returns ZMP_E_INVAL (state untouched) for NULL or non-finite U, u or used
 * z, ZMP_E_UNOBSERVABLE (state untouched) when the gains have no set s.
 * A speed outside the grid is clamped to its nearest end: the update IS
 * done with that node and ZMP_E_OUT_OF_TABLE is returned as a warning. */
ZMP_API int zmp_observer_step(const zmp_observer_gains *g, zmp_observer *o, double U,
                              const double u[ZMP_NU], const double z[ZMP_NM], unsigned sensors);

/* What the sensors read, as rows over the full state of model m (any kind):
 * z = C x + D u, z = [r, phidot, f_y, phi].  f_y is the specific force of
 * an accelerometer fixed to the sprung mass at (accel_x, accel_z) as in
 * zmp_observer_config, linearised: a_Gy + accel_x rdot + accel_z phiddot
 * - g (phi + phi_t).  phi is the roll angle relative to the road.  The
 * observer's output equation and the simulated sensors of the tools. */
ZMP_API int zmp_sensor_rows(const zmp_model *m, double accel_x, double accel_z,
                            double C[ZMP_NM][ZMP_NX_MAX], double D[ZMP_NM][ZMP_NU]);

/* ---- the model stepped at a varying speed -------------------------------- */
/* The discrete model (exact ZOH at dt) and the current and previewed yZMP
 * rows at the speed of the moment, for the simulation and the plant.  Exact
 * models are built once per node of a speed grid anchored at the first
 * speed (U0 + k * ZMP_SPEED_STEP), as the speed crosses them, and blended
 * linearly in between: no exp per sample, and a run at constant speed uses
 * the exact model at U0 alone, bit for bit what it always did.
 * Accuracy: tests/unit/test_speed.c brakes 27 -> 12 m/s against a model
 * rebuilt exactly at every sample (docs/scenarios.md gives the figure). */
#ifndef ZMP_SPEED_STEP
/* m/s between exact nodes: the blend's error falls as the square of it */
#define ZMP_SPEED_STEP 0.1
#endif
#ifndef ZMP_SPEED_MIN
/* m/s: below it the 1/U terms of the linear model blow up; a script stops
 * above it */
#define ZMP_SPEED_MIN 1.0
#endif

#ifndef ZMP_SPEED_CACHE
/* exact nodes kept: the blend's two and one on each side, for speed noise
 * across a node */
#define ZMP_SPEED_CACHE 4
#endif

typedef struct zmp_speed_node {
    double speed; /* m/s */
    double ad[ZMP_NX_MAX][ZMP_NX_MAX], bd[ZMP_NX_MAX][ZMP_NU];
    zmp_rows now, prev; /* T = 0 and T = preview */
    /* With the yaw moment (zmp_stepper_add_yaw_moment): its ZOH column and
     * its weights in the current and previewed rows (zmp_model_yaw_moment) */
    double bd_mz[ZMP_NX_MAX];
    double ku_mz_now, ku_mz_prev;
} zmp_speed_node;

typedef struct zmp_stepper {
    zmp_vehicle vehicle;
    zmp_model_kind kind;
    int nx;
    double dt, preview, base, step, half_track;
    zmp_speed_node node[ZMP_SPEED_CACHE]; /* cached exact nodes */
    long k[ZMP_SPEED_CACHE];              /* their grid index; LONG_MIN = empty */
    double speed;                         /* current speed */
    zmp_speed_node cur;                   /* the model in use at that speed */
    int builds;                           /* exact nodes built so far */
    int yaw_moment;                       /* 1: nodes carry the yaw moment's columns */
} zmp_stepper;

/* The exact model at speed U0 for period dt and the preview horizon.
 * ZMP_E_INVAL for a bad argument, or a zmp_model_build()/linalg error. */
ZMP_API int zmp_stepper_init(zmp_stepper *s, const zmp_vehicle *v, zmp_model_kind kind, double dt,
                             double preview, double U0);
/* Move to speed U (>= ZMP_SPEED_MIN, finite): builds at most the two nodes
 * around U the first time they are needed.  State untouched on error. */
ZMP_API int zmp_stepper_set_speed(zmp_stepper *s, double U);
/* Normalised current and previewed yZMP at full state x, input u. */
ZMP_API void zmp_stepper_yzmp(const zmp_stepper *s, const double *x, const double u[ZMP_NU],
                              double *now, double *preview);
/* x+ = Ad x + Bd u over one period at the current speed (xn may not alias x). */
ZMP_API void zmp_stepper_step(const zmp_stepper *s, const double *x, const double u[ZMP_NU],
                              double *xn);
/* Braking (docs/braking.md): the yaw moment of differential braking as a
 * third input, added by superposition (the moment model shares A and the
 * steering column).  Every node built from now on also carries the moment's
 * columns (one more ZOH and two more preview rows per node); the nodes
 * cached so far are rebuilt.  The speed itself falls through
 * zmp_stepper_set_speed.  Without it the stepper is what it always was. */
ZMP_API int zmp_stepper_add_yaw_moment(zmp_stepper *s);
/* zmp_stepper_yzmp and zmp_stepper_step with the yaw moment mz (N m, sign
 * of a positive r) held over the period as well; need
 * zmp_stepper_add_yaw_moment. */
ZMP_API void zmp_stepper_yzmp_mz(const zmp_stepper *s, const double *x, const double u[ZMP_NU],
                                 double mz, double *now, double *preview);
ZMP_API void zmp_stepper_step_mz(const zmp_stepper *s, const double *x, const double u[ZMP_NU],
                                 double mz, double *xn);

/* ---- simulation --------------------------------------------------------- */
#ifndef ZMP_SIM_MAX_SAMPLES
/* 65 s at 1 ms: the slowest manoeuvre of the paper needs under 20 s */
#define ZMP_SIM_MAX_SAMPLES 65536
#endif
#ifndef ZMP_SIM_MAX_PREVIEWS
#define ZMP_SIM_MAX_PREVIEWS 256 /* 0..2.55 s in 0.01 s */
#endif

typedef enum zmp_initial {
    ZMP_INITIAL_ZERO = 0, /* zero state: the paper's numbers */
    ZMP_INITIAL_TRIM = 1  /* straight-line trim on the bank */
} zmp_initial;

typedef struct zmp_scenario {
    zmp_model_kind kind;
    double speed;    /* U, m/s: 26.8 */
    double bank;     /* phi_t, rad: 8 deg */
    double dt;       /* 1 ms */
    double duration; /* s; 0 = long enough for the manoeuvre (2/f + 3 s) */
    zmp_initial initial;
} zmp_scenario;

typedef struct zmp_sim_sample {
    double t, steer, yzmp_now, yzmp_preview; /* normalised yZMP */
    zmp_guard_state state;
    int active;
    const double *x;    /* full state, nx values */
    double speed;       /* m/s, the model's speed at t (falls while braking) */
    double brake_force; /* N, the brake request in effect (brake, brake+steer:
                           its magnitude; the wheel is brake_side) */
    int brake_side;     /* the braked front wheel, zmp_brake_request.side (0 none) */
} zmp_sim_sample;

typedef int (*zmp_sim_sink)(void *ctx, const zmp_sim_sample *s);

typedef struct zmp_sim_config {
    zmp_scenario scn;
    zmp_profile driver;         /* the driver's input (offset set by trim) */
    zmp_strategy strategy;      /* NONE: driver only */
    double preview;             /* T, s */
    double threshold;           /* trigger on |previewed| >= this, 1.0 */
    double correction_duration; /* 0: 1/(2f) of the driver profile */
    /* STRATEGY_MPC and BRAKE_STEER: its config (NULL: zmp_mpc_config_default
     * with the horizon nearest to `preview`, at least one step).  BRAKE_STEER
     * runs it with brake = 1, and a brake_force_max or brake_rate left 0
     * becomes brake_force_max below (0 there: zmp_brake_force_cap) and that
     * force over brake_tau. */
    const zmp_mpc_config *mpc;
    /* STRATEGY_MPC and BRAKE_STEER: 1 holds the driver's steering at its
     * value before each take-over as the MPC's target, as zmpd must (its
     * STEERING input is the MPC's own angle while it overrides); 0 uses the
     * live profile. */
    int mpc_hold_driver;
    /* STRATEGY_BRAKE and BRAKE_STEER: the actuator, as in zmp_guard_config
     * (defaults from zmp_guard_config_default) */
    double brake_force_max, brake_tau, brake_duration;
} zmp_sim_config;

typedef struct zmp_sim_summary {
    double peak_now;           /* max |normalised current yZMP| */
    double peak_pos, peak_neg; /* largest and smallest normalised yZMP */
    double t_peak;
    double t_trigger; /* -1 if the guard never triggered */
    double t_lift;    /* first |yzmp_now| >= 1, -1 if none */
    int samples;
    /* intrusiveness: the steering on the road wheels against the driver's */
    double dev_rms;    /* RMS of (steer - driver) over the run, rad */
    double dev_peak;   /* largest |steer - driver|, rad */
    double t_override; /* time the guard's steering was in effect, s */
    int mpc_solves;    /* QPs solved (STRATEGY_MPC, BRAKE_STEER) */
    int mpc_fallbacks; /* decisions that fell back (infeasible, no convergence) */
    int mpc_iter_max;  /* most ADMM iterations of one solve */
    /* STRATEGY_BRAKE and BRAKE_STEER (0 otherwise): */
    double speed_lost; /* m/s lost to braking by the end of the run: U0 - U(t_end)
                          on a profile run, below the series' own speeds on one */
    double brake_peak; /* largest brake force (its magnitude, either wheel), N */
    double t_brake;    /* time with a brake request in effect, s */
} zmp_sim_summary;

ZMP_API void zmp_scenario_default(zmp_scenario *s);
ZMP_API void zmp_sim_config_default(zmp_sim_config *c);
/* Simulate; the sink (may be NULL) sees every sample.  A sink returning
 * non-zero stops the run with that value. */
ZMP_API int zmp_simulate(const zmp_vehicle *v, const zmp_sim_config *c, zmp_sim_sink sink,
                         void *ctx, zmp_sim_summary *out);

/* One sample of a sampled input series (zmp sim --input, the scripts of
 * docs/scenarios.md): the driver's road-wheel angle, the speed and the
 * terrain bank, held over the sample period. */
typedef struct zmp_input {
    double steer; /* rad */
    double speed; /* m/s, >= ZMP_SPEED_MIN */
    double bank;  /* rad */
} zmp_input;

typedef struct zmp_series_config {
    zmp_model_kind kind;
    double dt;                 /* the series' sample period, s */
    zmp_initial initial;       /* TRIM: at the first sample's speed and bank */
    double preview;            /* T, s */
    zmp_guard_config guard;    /* with TRIM, rest is set to the trim steering */
    const zmp_mpc_config *mpc; /* strategies mpc and brake+steer: NULL for the
                                  defaults with horizon = preview (brake+steer:
                                  its brake filled from guard as zmp_sim_config
                                  says); its model follows the speed */
    int mpc_hold_driver;       /* mpc and brake+steer: as zmp_sim_config's (0) */
} zmp_series_config;

/* Roll model, 10 ms, zero state, T = 0.33 s, the paper's correction #1
 * guard (latched, 1/(2 x 0.55 Hz) half-cosines, #2 mirrors the steering). */
ZMP_API void zmp_series_config_default(zmp_series_config *c);
/* Simulate n samples of driver input in[] with the guard in the loop; the
 * model follows each sample's speed (zmp_stepper).  ZMP_E_INVAL for a bad
 * config or a non-finite or too-slow sample (summary untouched),
 * ZMP_E_TOO_LONG above 1e8 samples. */
ZMP_API int zmp_simulate_series(const zmp_vehicle *v, const zmp_series_config *c,
                                const zmp_input *in, long n, zmp_sim_sink sink, void *ctx,
                                zmp_sim_summary *out);

/* ---- minimum-preview search ---------------------------------------------- */
typedef enum zmp_search_status {
    ZMP_SEARCH_FOUND = 0,
    ZMP_SEARCH_NO_ROLLOVER = 1,    /* uncorrected peak below 1 */
    ZMP_SEARCH_NOT_PREVENTABLE = 2 /* no preview up to max suffices */
} zmp_search_status;

typedef enum zmp_search_method {
    ZMP_SEARCH_LINEAR = 0, /* the paper's scan upward from 0 */
    ZMP_SEARCH_BISECT = 1  /* galloping + bisection on the same lattice;
                              Eq. 26 cells only, the others scan */
} zmp_search_method;

typedef struct zmp_search_config {
    zmp_strategy strategy; /* the correction: RETURN (#1) or COUNTER (#2) */
    double accept;         /* peak below this counts as prevented, 0.98 */
    double threshold;      /* trigger level, 1.0 */
    double preview_step;   /* 0.01 s */
    double preview_max;    /* 1.5 s */
    zmp_search_method method;
    /* The driver's input of every cell: EVASIVE (Eq. 26, the paper's grid),
     * FISHHOOK or SINE_DWELL with their NHTSA / FMVSS 126 timing.  The
     * cell's frequency is the sine's for SINE_DWELL; for FISHHOOK it only
     * sets the correction's length, as in zmp_simulate. */
    zmp_profile_kind profile;
    double correction_duration; /* s; 0: 1/(2f) of the cell, as zmp_simulate */
} zmp_search_config;

typedef struct zmp_search_result {
    zmp_search_status status;
    double min_preview; /* s; -1 unless FOUND */
    double peak_uncorrected;
    double peak_at_min_preview; /* -1 unless FOUND */
    int simulations;            /* corrected runs it took */
} zmp_search_result;

/* Everything a scenario shares across cells: the discrete model, the preview
 * rows of every preview on the lattice and the driver-only run of the
 * current cell.  Opaque and large (zmp_search_size(), about 4.7 MB with the
 * default limits): zmp_search_init builds it in caller memory of that many
 * bytes, aligned as malloc aligns; one per thread. */
typedef struct zmp_search_ctx zmp_search_ctx;

/* Bytes a zmp_search_ctx needs. */
ZMP_API size_t zmp_search_size(void);

ZMP_API void zmp_search_config_default(zmp_search_config *c);
ZMP_API int zmp_search_init(zmp_search_ctx *ctx, const zmp_vehicle *v, const zmp_scenario *s,
                            const zmp_search_config *c);
/* Previews on the initialised context's lattice (0, step, ... max). */
ZMP_API int zmp_search_previews(const zmp_search_ctx *ctx, int *n);
/* One (amplitude rad, frequency Hz) cell of the configured profile kind
 * (zmp_profile_default of cfg.profile with A and f set). */
ZMP_API int zmp_search_cell(zmp_search_ctx *ctx, double amplitude, double frequency,
                            zmp_search_result *out);
/* The same for any driver profile (offset and start are the caller's; the
 * trim steering of an INITIAL_TRIM scenario is added to the offset). */
ZMP_API int zmp_search_cell_profile(zmp_search_ctx *ctx, const zmp_profile *driver,
                                    zmp_search_result *out);
/* The paper's question asked of the MPC strategy: the fewest horizon steps
 * (of base->dt, 1..ZMP_MPC_N) for which the MPC keeps the peak |current
 * yZMP| below `accept`; min_preview is that horizon in s.  Full
 * simulations (zmp_simulate), a failing one stopped at the acceptance
 * level; the scan is upward like the paper's.  base->brake = 1 asks it of
 * brake+steer (the brake actuator zmp_sim_config_default's). */
ZMP_API int zmp_search_mpc_cell(const zmp_vehicle *v, const zmp_scenario *s,
                                const zmp_profile *driver, const zmp_mpc_config *base,
                                double accept, zmp_search_result *out);
/* The same question for a whole simulation config: strategy MPC or
 * BRAKE_STEER, base->mpc (not NULL) the MPC whose horizon is scanned,
 * everything else (scenario, driver, the brake actuator and duration,
 * mpc_hold_driver) as base says.  *at_min (may be NULL) gets the summary of
 * the run at the minimum horizon (intrusiveness, speed lost, braking),
 * zeroed unless FOUND. */
ZMP_API int zmp_search_horizon_cell(const zmp_vehicle *v, const zmp_sim_config *base, double accept,
                                    zmp_search_result *out, zmp_sim_summary *at_min);
/* The paper's question asked of braking: the smallest preview (0, step, ...
 * max of sc) for which strategy brake, with the actuator, scenario, driver
 * and threshold of base, keeps the peak |current yZMP| below sc->accept.
 * Full simulations (zmp_simulate: the speed falls with the deceleration),
 * a failing one stopped at the acceptance level; the scan is upward.
 * *at_min (may be NULL) gets the summary of the run at the minimum preview
 * (its speed_lost), zeroed unless FOUND. */
ZMP_API int zmp_search_brake_cell(const zmp_vehicle *v, const zmp_sim_config *base,
                                  const zmp_search_config *sc, zmp_search_result *out,
                                  zmp_sim_summary *at_min);
/* Peak |normalised current yZMP| of the corrected run at each preview on
 * the lattice (Fig. 5); n_out previews from 0. */
ZMP_API int zmp_search_peaks(zmp_search_ctx *ctx, double amplitude, double frequency, double *peaks,
                             int n_out);

/* The minimum preview of a sampled input series (a script): the model at
 * each sample's speed, the guard c->guard (its strategy, threshold and
 * corrections; c->preview is what is searched; not the MPC nor brake+steer,
 * whose horizon zmp_search_horizon_cell searches).  From sc only accept,
 * preview_step and preview_max are used; the scan is linear whatever
 * sc->method says (the peak is not monotonic in the preview on a general
 * script).  ZMP_E_INVAL for a bad argument or sample (as
 * zmp_simulate_series), ZMP_E_TOO_LONG for too many previews. */
ZMP_API int zmp_search_series(const zmp_vehicle *v, const zmp_series_config *c, const zmp_input *in,
                              long n, const zmp_search_config *sc, zmp_search_result *out);
/* Peak |normalised current yZMP| of the series run with previews
 * 0, step, ..., (n_out - 1) step; peaks untouched on error. */
ZMP_API int zmp_search_series_peaks(const zmp_vehicle *v, const zmp_series_config *c,
                                    const zmp_input *in, long n, double preview_step, double *peaks,
                                    int n_out);

#ifdef __cplusplus
}
#endif

#endif /* ZMP_ANALYSIS_H */
