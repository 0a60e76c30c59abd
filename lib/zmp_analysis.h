/*
 * zmp_analysis.h - steering profiles, the intervention guard, the state
 * observer, simulation and the minimum-preview search (paper section 4).
 * Included by zmp.h; not meant to be included alone.
 */
#ifndef ZMP_ANALYSIS_H
#define ZMP_ANALYSIS_H

#ifdef __cplusplus
extern "C" {
#endif

/* ---- steering profiles (road-wheel angle, rad) ------------------------- */
typedef enum zmp_profile_kind {
    ZMP_PROFILE_NONE = 0,       /* zero steering */
    ZMP_PROFILE_EVASIVE = 1,    /* Eq. (26): half-cosine ramp to A, then hold */
    ZMP_PROFILE_FISHHOOK = 2,   /* NHTSA fishhook, fixed dwell */
    ZMP_PROFILE_SINE_DWELL = 3  /* FMVSS 126 sine with dwell */
} zmp_profile_kind;

typedef struct zmp_profile {
    zmp_profile_kind kind;
    double amplitude;   /* A, rad (sign gives the direction) */
    double frequency;   /* f, Hz: Eq. 26 ramp lasts 1/(2f); sine-dwell sine */
    double offset;      /* added to the whole profile (trim steering), rad */
    double start;       /* the profile starts at this time, s */
    /* fishhook: ramp rate (rad/s of road-wheel angle), dwell at A, hold at
     * -A, then a ramp back to zero at the same rate */
    double rate;        /* default 720 deg/s at the handwheel / ratio 17 */
    double dwell;       /* fishhook: 0.25 s; sine-dwell: 0.5 s */
    double hold;        /* fishhook: 3 s at -A */
} zmp_profile;

/* Defaults for a kind: the paper's (-8.5 deg, 0.55 Hz) for the evasive
 * input, NHTSA/FMVSS timing for the others. */
void zmp_profile_default(zmp_profile *p, zmp_profile_kind kind);
/* Driver steering at time t. */
double zmp_profile_eval(const zmp_profile *p, double t);
/* Time after which the profile stays constant. */
double zmp_profile_end(const zmp_profile *p);

/* Half-cosine blend from `from` at t0 to `to` at t0 + duration: the shape of
 * Eqs. (27) and (28). */
double zmp_halfcos(double from, double to, double t0, double duration, double t);

/* ---- the intervention guard (used by the simulation and by zmpd) -------- */
typedef enum zmp_strategy {
    ZMP_STRATEGY_NONE = 0,    /* monitor only: warn, never correct */
    ZMP_STRATEGY_RETURN = 1,  /* correction #1, Eq. (27) */
    ZMP_STRATEGY_COUNTER = 2, /* correction #2, Eq. (28a/b) */
    ZMP_STRATEGY_COUNTER_ONLY = 3 /* Eq. (28a) without (28b): the paper's Fig. 12(b) */
} zmp_strategy;

typedef enum zmp_guard_state {
    ZMP_GUARD_DRIVER = 0,      /* driver steers; watching previewed yZMP */
    ZMP_GUARD_RETURNING = 1,   /* half-cosine to rest (Eq. 27 or 28b) */
    ZMP_GUARD_COUNTERING = 2,  /* half-cosine to -A, then hold (Eq. 28a) */
    ZMP_GUARD_HOLD = 3         /* latched at rest after a correction */
} zmp_guard_state;

typedef struct zmp_guard_config {
    zmp_strategy strategy;
    double threshold;     /* |previewed normalised yZMP| that triggers, 1.0 */
    double warn;          /* |previewed| that raises a warning, < threshold */
    double duration;      /* of each half-cosine, s: 1/(2f) in the paper */
    double counter_amplitude; /* |A| of Eq. 28a: target is -sign(steer*)*|A| */
    double rest;          /* steering the corrections return to (0 or trim) */
    int latch;            /* 1: hold rest after the last correction (paper's
                             open-loop analysis); 0: hand back to the driver */
} zmp_guard_config;

typedef struct zmp_guard {
    zmp_guard_config cfg;
    zmp_guard_state state;
    double t0;            /* start of the current half-cosine */
    double from, to;      /* its end points */
    int side;             /* sign of the previewed yZMP that triggered */
    int corrections;      /* half-cosines started so far */
    double t_trigger;     /* t* of the first trigger, -1 if none */
} zmp_guard;

typedef struct zmp_guard_out {
    int active;           /* 1 while the guard overrides the driver */
    int warning;          /* 1 when |previewed| >= warn */
    int triggered;        /* 1 on the sample a correction starts */
    zmp_guard_state state;
} zmp_guard_out;

void zmp_guard_config_default(zmp_guard_config *c);
int zmp_guard_init(zmp_guard *g, const zmp_guard_config *c);
/* The steering the guard puts on the road wheels at time t, given what the
 * driver asks for: the driver's value in DRIVER, the correction otherwise.
 * Pure: call it as often as needed (the daemon asks for t + one period). */
double zmp_guard_command(const zmp_guard *g, double t, double driver_steer);
/* One sample's decision at time t from the previewed normalised yZMP and the
 * steering in effect at t (the start value of a correction triggered now).
 * A correction decided here shapes zmp_guard_command() from t on. */
int zmp_guard_step(zmp_guard *g, double t, double yzmp_preview_norm,
                   double steer_now, zmp_guard_out *out);
/* Drop any correction and return to DRIVER (e.g. on degraded inputs). */
void zmp_guard_reset(zmp_guard *g);

/* ---- steady-state Kalman observer on the reduced model ------------------ */
/* Measurements: yaw rate, roll rate, lateral acceleration a_Gy (Eq. 13) and,
 * when present, roll angle.  Gains per speed from the discrete Riccati
 * equation at the IMU period, interpolated linearly in speed (the gains and
 * the discrete model vary smoothly in U; docs/observer.md gives the error).
 * Model, noise units and tuning: docs/observer.md. */
#define ZMP_NM 4   /* r, phidot, a_y, phi */
enum { ZMP_Z_YAW_RATE = 0, ZMP_Z_ROLL_RATE, ZMP_Z_LAT_ACCEL, ZMP_Z_ROLL };

#ifndef ZMP_OBSERVER_MAX_ITER
#define ZMP_OBSERVER_MAX_ITER 10000  /* Riccati iterations before NOCONV: the
                                        slowest mode at 100 Hz needs < 3000 */
#endif

typedef struct zmp_observer_config {
    double dt;                 /* IMU period, s (default 0.01) */
    zmp_grid speeds;           /* same grid as the preview table, 5:45:0.5 */
    /* Process noise, continuous white-noise PSDs (= 2 sigma^2 tau for a
     * disturbance of std sigma and correlation time tau): */
    double q_steer;            /* road-wheel angle error, rad^2 s */
    double q_lateral;          /* lateral force at the CG, N^2 s */
    double q_roll;             /* roll moment on the sprung mass, (N m)^2 s */
    /* Measurement noise, std dev of one sample: */
    double r_yaw_rate;         /* rad/s */
    double r_roll_rate;        /* rad/s */
    double r_lat_accel;        /* m/s^2 */
    double r_roll;             /* rad */
} zmp_observer_config;

/* Everything the filter uses at one speed node, reduced state order
 * [V r phidot phi] (nr of ZMP_NR_MAX used). */
typedef struct zmp_observer_node {
    double speed;                          /* U, m/s */
    double ad[ZMP_NR_MAX][ZMP_NR_MAX];     /* x+ = ad x + bd u (ZOH, dt) */
    double bd[ZMP_NR_MAX][ZMP_NU];
    double qd[ZMP_NR_MAX][ZMP_NR_MAX];     /* discrete process noise (Van Loan) */
    double c[ZMP_NM][ZMP_NR_MAX];          /* z = c x + d u */
    double d[ZMP_NM][ZMP_NU];
    /* [0]: 3 measurements (column ZMP_Z_ROLL is zero), [1]: 4 */
    double l[2][ZMP_NR_MAX][ZMP_NM];       /* steady-state gain */
    double p[2][ZMP_NR_MAX][ZMP_NR_MAX];   /* a-priori error covariance */
    int iterations[2];                     /* Riccati iterations it took */
} zmp_observer_node;

typedef struct zmp_observer_gains {
    zmp_observer_config cfg;
    int nr;                    /* 4: the ZMP_MODEL_ROLL reduced state */
    int n;                     /* speed nodes = cfg.speeds.n */
    zmp_observer_node *node;   /* n nodes, one allocation */
    size_t bytes;              /* memory held */
} zmp_observer_gains;

typedef struct zmp_observer {
    double x[ZMP_NR_MAX];      /* reduced state estimate x(k|k) */
    double u_prev[ZMP_NU];     /* last sample's input, for the next predict */
    double innov[ZMP_NM];      /* last innovation z - C x(k|k-1) - D u
                                  (phi entry 0 without roll), for plausibility */
    int initialised;           /* 0: the next step starts from the measurement;
                                  a caller may seed x (and u_prev) and set 1 */
} zmp_observer;

/* Defaults: 100 Hz, 5:45:0.5 m/s and the noise of docs/observer.md. */
void zmp_observer_config_default(zmp_observer_config *c);
/* ALLOCATES once: discrete model, Q_d and the two steady-state gains at
 * every speed node.  ZMP_E_INVAL for a bad config (dt, grid, noise not
 * positive and finite), ZMP_E_NOCONV if a Riccati iteration does not settle,
 * or a zmp_model_build()/linalg error; *out is untouched on error. */
int zmp_observer_build(const zmp_vehicle *v, const zmp_observer_config *c,
                       zmp_observer_gains *out);
/* Frees and zeroes; safe on a zeroed, half-built or already freed struct. */
void zmp_observer_free(zmp_observer_gains *g);
void zmp_observer_reset(zmp_observer *o);
/* One IMU sample, one period dt after the previous call: predict with the
 * previous sample's input, x = Ad x + Bd u_prev, then correct with this
 * sample, x += L (z - C x - D u).  have_roll selects the 4-measurement gain;
 * without it z[ZMP_Z_ROLL] is ignored (may be NaN).  z = [r, phidot, a_y,
 * phi], u = [delta, phi_t].  No allocation, no exp.
 * Returns ZMP_E_INVAL (state untouched) for NULL or non-finite U, u or used
 * z.  A speed outside the grid is clamped to its nearest end: the update IS
 * done with that node and ZMP_E_OUT_OF_TABLE is returned as a warning. */
int zmp_observer_step(const zmp_observer_gains *g, zmp_observer *o, double U,
                      const double u[ZMP_NU], const double z[ZMP_NM],
                      int have_roll);

/* ---- simulation --------------------------------------------------------- */
#ifndef ZMP_SIM_MAX_SAMPLES
#define ZMP_SIM_MAX_SAMPLES 65536   /* 65 s at 1 ms: the slowest manoeuvre of
                                       the paper needs under 20 s */
#endif
#ifndef ZMP_SIM_MAX_PREVIEWS
#define ZMP_SIM_MAX_PREVIEWS 256    /* 0..2.55 s in 0.01 s */
#endif

typedef enum zmp_initial {
    ZMP_INITIAL_ZERO = 0,   /* zero state: the paper's numbers */
    ZMP_INITIAL_TRIM = 1    /* straight-line trim on the bank */
} zmp_initial;

typedef struct zmp_scenario {
    zmp_model_kind kind;
    double speed;        /* U, m/s: 26.8 */
    double bank;         /* phi_t, rad: 8 deg */
    double dt;           /* 1 ms */
    double duration;     /* s; 0 = long enough for the manoeuvre (2/f + 3 s) */
    zmp_initial initial;
} zmp_scenario;

typedef enum zmp_maneuver {
    ZMP_MANEUVER_NONE = 0,     /* driver profile only, no correction */
    ZMP_MANEUVER_RETURN = 1,   /* Eq. 26 + correction #1 */
    ZMP_MANEUVER_COUNTER = 2   /* Eq. 26 + correction #2 */
} zmp_maneuver;

typedef struct zmp_sim_sample {
    double t, steer, yzmp_now, yzmp_preview;   /* normalised yZMP */
    zmp_guard_state state;
    int active;
    const double *x;                            /* full state, nx values */
} zmp_sim_sample;

typedef int (*zmp_sim_sink)(void *ctx, const zmp_sim_sample *s);

typedef struct zmp_sim_config {
    zmp_scenario scn;
    zmp_profile driver;       /* the driver's input (offset set by trim) */
    zmp_strategy strategy;    /* NONE: driver only */
    double preview;           /* T, s */
    double threshold;         /* trigger on |previewed| >= this, 1.0 */
    double correction_duration; /* 0: 1/(2f) of the driver profile */
} zmp_sim_config;

typedef struct zmp_sim_summary {
    double peak_now;          /* max |normalised current yZMP| */
    double peak_pos, peak_neg;/* largest and smallest normalised yZMP */
    double t_peak;
    double t_trigger;         /* -1 if the guard never triggered */
    double t_lift;            /* first |yzmp_now| >= 1, -1 if none */
    int samples;
} zmp_sim_summary;

void zmp_scenario_default(zmp_scenario *s);
void zmp_sim_config_default(zmp_sim_config *c);
/* Simulate; the sink (may be NULL) sees every sample.  A sink returning
 * non-zero stops the run with that value. */
int zmp_simulate(const zmp_vehicle *v, const zmp_sim_config *c,
                 zmp_sim_sink sink, void *ctx, zmp_sim_summary *out);

/* ---- minimum-preview search ---------------------------------------------- */
typedef enum zmp_search_status {
    ZMP_SEARCH_FOUND = 0,
    ZMP_SEARCH_NO_ROLLOVER = 1,     /* uncorrected peak below 1 */
    ZMP_SEARCH_NOT_PREVENTABLE = 2  /* no preview up to max suffices */
} zmp_search_status;

typedef enum zmp_search_method {
    ZMP_SEARCH_LINEAR = 0,          /* the paper's scan upward from 0 */
    ZMP_SEARCH_BISECT = 1           /* galloping + bisection on the same lattice */
} zmp_search_method;

typedef struct zmp_search_config {
    zmp_maneuver maneuver;          /* RETURN or COUNTER */
    double accept;                  /* peak below this counts as prevented, 0.98 */
    double threshold;               /* trigger level, 1.0 */
    double preview_step;            /* 0.01 s */
    double preview_max;             /* 1.5 s */
    zmp_search_method method;
} zmp_search_config;

typedef struct zmp_search_result {
    zmp_search_status status;
    double min_preview;             /* s; -1 unless FOUND */
    double peak_uncorrected;
    double peak_at_min_preview;     /* -1 unless FOUND */
    int simulations;                /* corrected runs it took */
} zmp_search_result;

/* Everything a scenario shares across cells: discrete model and preview rows
 * for every preview on the lattice.  Large; allocate it once per thread. */
typedef struct zmp_search_ctx {
    zmp_vehicle vehicle;
    zmp_scenario scn;
    zmp_search_config cfg;
    int nr, nprev;
    double half_track, h_bank;
    double ad[ZMP_NR_MAX][ZMP_NR_MAX], bd[ZMP_NR_MAX][ZMP_NU];
    double rows[ZMP_SIM_MAX_PREVIEWS][ZMP_ROW_LEN];  /* normalised */
    double x0[ZMP_NR_MAX], trim_delta;
    /* the driver-only run of the current cell */
    int n;
    double xs[ZMP_SIM_MAX_SAMPLES][ZMP_NR_MAX];
    double steer[ZMP_SIM_MAX_SAMPLES];
    double ynow[ZMP_SIM_MAX_SAMPLES];
    double prefix_peak[ZMP_SIM_MAX_SAMPLES];
} zmp_search_ctx;

void zmp_search_config_default(zmp_search_config *c);
int zmp_search_init(zmp_search_ctx *ctx, const zmp_vehicle *v,
                    const zmp_scenario *s, const zmp_search_config *c);
/* One (amplitude rad, frequency Hz) cell. */
int zmp_search_cell(zmp_search_ctx *ctx, double amplitude, double frequency,
                    zmp_search_result *out);
/* Peak |normalised current yZMP| of the corrected run at each preview on
 * the lattice (Fig. 5); n_out previews from 0. */
int zmp_search_peaks(zmp_search_ctx *ctx, double amplitude, double frequency,
                     double *peaks, int n_out);

#ifdef __cplusplus
}
#endif

#endif /* ZMP_ANALYSIS_H */
