/*
 * zmp_core.h - libzmp's model API: errors, vehicle files, the linear models,
 * preview rows, the per-speed tables and their C export (the real-time path
 * and what a target embedding tables needs).  Self-contained; zmp.h includes
 * it with the analysis API (zmp_analysis.h), which builds on it.
 *
 * libzmp implements Stankiewicz, Brown & Brennan, "Preview Horizon Analysis for
 * Vehicle Rollover Prevention Using the Zero-Moment Point", ASME JDSMC 137
 * (2015): the linear 3-DOF roll model with terrain bank as an input, the
 * current and previewed yZMP, and the minimum-preview analysis.
 *
 * Conventions
 *  - Every function returns ZMP_OK (0) or a positive zmp_status; results go
 *    through out-parameters, which are left untouched on error unless the
 *    prototype says otherwise.  zmp_strerror() names every code.
 *  - The caller owns every struct.  Only the functions marked ALLOCATES
 *    call malloc, and none of them is on the real-time path.
 *  - SI units, radians.  SAE body axes as in the paper: a positive steering
 *    angle gives positive yaw rate and lateral acceleration toward +y,
 *    and a positive roll (or bank) leans toward +y.  zmp.dbc reads +y as
 *    left; a real IMU's roll is then negated (docs/binding.md).  Cornering
 *    stiffnesses are negative (the paper's convention: F_y = C * alpha with
 *    alpha = (V + a r)/U - delta).
 *  - Full state x = [y V r phidot phi psi] (Eq. 3), plus [F_yf F_yr] with tire
 *    lag.  Input u = [delta phi_t]: road-wheel angle and terrain bank.
 *  - yZMP depends only on the interior states [V r phidot phi] (+ tire forces
 *    with lag): lateral position y and heading psi never reach it.  The
 *    real-time path (tables, observer) works on that reduced state.
 */
#ifndef ZMP_CORE_H
#define ZMP_CORE_H

#include <stddef.h>
#include <stdio.h> /* FILE, for zmp_codegen_c */

#ifdef __cplusplus
extern "C" {
#endif

#define ZMP_VERSION "0.1.0"

/* Marks the library's API: libzmp is built with -fvisibility=hidden, so
 * what is declared with ZMP_API in the installed headers is all that
 * libzmp.so exports (tests/install/exports.sh checks both ways). */
#if defined(__GNUC__) && __GNUC__ >= 4
#define ZMP_API __attribute__((visibility("default")))
#else
#define ZMP_API
#endif

/* ---- sizes, fixed by the model --------------------------------------- */
#define ZMP_NX 6     /* full state of the roll model (Eq. 3) */
#define ZMP_NX_LAG 8 /* full state with first-order tire lag */
#define ZMP_NX_MAX 8
#define ZMP_NU 2     /* [delta, phi_t] */
#define ZMP_NR 4     /* reduced interior state [V r phidot phi] */
#define ZMP_NR_LAG 6 /* reduced with tire lag [V r phidot phi Fyf Fyr] */
#define ZMP_NR_MAX 6

/* Index of each state in the full vector. */
enum { ZMP_X_Y = 0, ZMP_X_V, ZMP_X_R, ZMP_X_PHIDOT, ZMP_X_PHI, ZMP_X_PSI, ZMP_X_FYF, ZMP_X_FYR };
enum { ZMP_U_DELTA = 0, ZMP_U_BANK = 1 };

/* ---- errors ----------------------------------------------------------- */
typedef enum zmp_status {
    ZMP_OK = 0,
    ZMP_E_INVAL = 1,     /* bad argument (NULL, NaN, wrong size) */
    ZMP_E_IO,            /* file cannot be opened or read */
    ZMP_E_SYNTAX,        /* INI syntax error */
    ZMP_E_MISSING_KEY,   /* a required vehicle key is absent */
    ZMP_E_UNKNOWN_KEY,   /* a key or section the format does not define */
    ZMP_E_DUPLICATE_KEY, /* a key given twice */
    ZMP_E_NOT_NUMBER,    /* value is not a finite number */
    ZMP_E_RANGE,         /* value outside its physical range */
    ZMP_E_INCONSISTENT,  /* values contradict each other (m_s > m, ...) */
    ZMP_E_SIGN,          /* cornering stiffness not negative */
    ZMP_E_SINGULAR,      /* a matrix that must be inverted is singular */
    ZMP_E_NOCONV,        /* an iteration did not converge */
    ZMP_E_NOMEM,         /* allocation failed (ALLOCATES functions only) */
    ZMP_E_OUT_OF_TABLE,  /* speed or horizon outside a table's grid */
    ZMP_E_TOO_LONG,      /* more samples or steps than a bound: a search's
                            ZMP_SIM_MAX_SAMPLES or ZMP_SIM_MAX_PREVIEWS, a
                            simulation's 1e8 samples, the Euler sum's 1e7 steps */
    ZMP_E_UNOBSERVABLE,  /* the sensor set cannot observe the state */
    ZMP_E_BUSY,          /* every generated MPC solver is in use (ZMP_MPC_SLOTS) */
    ZMP_STATUS_COUNT
} zmp_status;

ZMP_API const char *zmp_strerror(int status);

/* sizeof of a public struct by its name ("zmp_vehicle", "zmp_sim_config",
 * ...), 0 for an unknown name: lets a binding in another language check
 * that its mirror of the layout is right before it passes one in. */
ZMP_API size_t zmp_struct_size(const char *name);

/* Where and why a vehicle file was rejected.  line is 0 when the error
 * concerns the file as a whole (e.g. a missing key). */
typedef struct zmp_error {
    int status;
    int line;
    char file[256];
    char key[32];
    char message[640]; /* "file:line: key: what is wrong", ready to print */
} zmp_error;

/* ---- INI text files: vehicle files and zmpd.ini ------------------------ */
/* Our text files are a few kilobytes; the bound keeps a wrong path (a log,
 * /dev/zero) from being read at all. */
#define ZMP_TEXT_FILE_MAX (64 * 1024)

/* Fill *e (if not NULL) with "origin:line: key: what"; line 0 and key NULL
 * or "" leave their part out. */
ZMP_API void zmp_error_set(zmp_error *e, int status, const char *origin, int line, const char *key,
                           const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 6, 7)))
#endif
    ;
/* ALLOCATES *text (NUL-terminated, free() it): the whole of a regular file
 * of at most max bytes.  ZMP_E_IO, with the file named in *err, for a
 * directory, device, pipe, a larger file or a read error. */
ZMP_API int zmp_file_read(const char *path, size_t max, char **text, size_t *len, zmp_error *err);
/* Called for each key: return 0 to go on, or a zmp_status to stop (the
 * handler reports its own error). */
typedef int (*zmp_ini_handler)(void *user, int line, const char *section, const char *key,
                               const char *value);
/* INI text through inih, a whole line at a time: a ';' or '#' at the start
 * of a line or after a blank starts a comment; a line longer than inih's
 * buffer once its comment is cut is refused, never split.  Returns ZMP_OK,
 * the handler's status, or ZMP_E_SYNTAX with "origin:line: ..." in *err. */
ZMP_API int zmp_ini_parse(const char *text, size_t len, const char *origin, zmp_ini_handler handler,
                          void *user, zmp_error *err);

/* ---- vehicle parameters (Tables 1 and 2) ------------------------------ */
typedef struct zmp_vehicle {
    char name[64];
    double m;                            /* total mass, kg */
    double m_s;                          /* sprung mass, kg */
    double a;                            /* CG to front axle, m */
    double b;                            /* CG to rear axle, m */
    double h;                            /* CG height, m */
    double h_sr;                         /* sprung-mass CG height above the roll centre, m */
    double t_r;                          /* track width, m */
    double i_xx, i_yy, i_zz, i_xz, i_yz; /* inertias, kg m^2 (i_yz optional, 0) */
    double c_f, c_r;                     /* cornering stiffness front/rear axle, N/rad, < 0 */
    double k_phi;                        /* roll stiffness, N m/rad */
    double d_phi;                        /* roll damping, N m s/rad */
    double g;                            /* gravity, m/s^2 */
    double sigma_f, sigma_r;             /* tire relaxation lengths, m */
} zmp_vehicle;

/* ALLOCATES (the file's text, freed before it returns; ZMP_E_NOMEM when
 * that fails): load and validate an INI vehicle file (format:
 * vehicles/README.md).  On error fills *err (if not NULL) with the file,
 * line and key. */
ZMP_API int zmp_vehicle_load(const char *path, zmp_vehicle *out, zmp_error *err);
/* The same from text in memory, without allocating; origin names it in
 * messages. */
ZMP_API int zmp_vehicle_parse(const char *text, size_t len, const char *origin, zmp_vehicle *out,
                              zmp_error *err);
/* Range and consistency checks alone (used by the loaders). */
ZMP_API int zmp_vehicle_validate(const zmp_vehicle *v, zmp_error *err);
/* Static stability factor T_r / (2 h) (Eq. 31). */
ZMP_API double zmp_vehicle_ssf(const zmp_vehicle *v);
/* Understeer gradient K_us = m/L (b/C_f' - a/C_r') in rad/(m/s^2) with
 * C' = -C > 0; positive = understeer.  *v_crit is the critical speed when
 * oversteering, 0 otherwise. */
ZMP_API int zmp_vehicle_understeer(const zmp_vehicle *v, double *k_us, double *v_crit);

/* ---- linear models ----------------------------------------------------- */
typedef enum zmp_model_kind {
    ZMP_MODEL_ROLL = 0,     /* 3-DOF roll model, Eqs. (3)-(11) */
    ZMP_MODEL_ROLL_LAG = 1, /* same with first-order tire lag, tau = sigma/U */
    ZMP_MODEL_RIGID = 2     /* 2-DOF bicycle model (Fig. 1a), x = [y V r 0 0 psi] */
} zmp_model_kind;

/* xdot = A x + B u; yZMP = c_acc.xdot + c_pos.x + d_pos.u (Eq. 14 / Eq. 1
 * linearised for the rigid model), all for one speed U. */
typedef struct zmp_model {
    zmp_model_kind kind;
    int nx;       /* 6 or 8 */
    double speed; /* longitudinal speed U, m/s (u is the input [delta phi_t]) */
    double A[ZMP_NX_MAX][ZMP_NX_MAX];
    double B[ZMP_NX_MAX][ZMP_NU];
    double c_acc[ZMP_NX_MAX]; /* weights on xdot */
    double c_pos[ZMP_NX_MAX]; /* weights on x */
    double d_pos[ZMP_NU];     /* weights on u (h_sr on the bank) */
    double half_track;        /* T_r / 2: normalises yZMP */
    double g;                 /* gravity, m/s^2: the sensors' output */
} zmp_model;

ZMP_API int zmp_model_build(const zmp_vehicle *v, zmp_model_kind kind, double U, zmp_model *out);
/* Braking (docs/braking.md): the same model with its second input the yaw
 * moment of differential braking, N m about the vertical axis (sign of a
 * positive r), in place of the bank; the steering input stays.  Everything
 * built from a model (discretisation, preview rows, tables) then gives the
 * yaw moment's part, added to the bank model's by superposition. */
ZMP_API int zmp_model_yaw_moment(const zmp_vehicle *v, const zmp_model *m, zmp_model *out);
/* Reduced state index list of a model: idx[i] is the full-state index of
 * reduced state i; *nr is 4 or 6. */
ZMP_API int zmp_model_reduced_index(zmp_model_kind kind, int idx[ZMP_NR_MAX], int *nr);

/* Eigenvalues of A (modes): two zeros for lateral position and heading,
 * then the interior modes.  *n is nx (6, 8; 4 for the rigid model). */
ZMP_API int zmp_model_eigenvalues(const zmp_model *m, double re[ZMP_NX_MAX], double im[ZMP_NX_MAX],
                                  int *n);

/* Steady state at constant input u (interior states; y and psi are free):
 * x_ss full-size with y = psi = 0. */
ZMP_API int zmp_model_steady(const zmp_model *m, const double u[ZMP_NU], double x_ss[ZMP_NX_MAX]);

/* Straight-line trim on a bank (zero yaw rate, zero roll rate): the steering
 * that holds the heading and the state it settles in.  x_out is full-size. */
ZMP_API int zmp_model_trim(const zmp_model *m, double bank, double x_out[ZMP_NX_MAX],
                           double *delta_out);

/* ---- matrix exponential and preview ------------------------------------ */
typedef enum zmp_bp_method {
    ZMP_BP_EXACT = 0,    /* Van Loan block exponential, exact integral */
    ZMP_BP_SERIES = 1,   /* truncated series of Eq. (19) */
    ZMP_BP_EULER_SUM = 2 /* discretised sum of Eq. (30), tau = 1 ms */
} zmp_bp_method;

/* A_p = e^{A T}, B_p = int_0^T e^{A s} ds B for a model.  ZMP_E_INVAL for
 * an unknown method, ZMP_E_TOO_LONG for ZMP_BP_EULER_SUM past 1e7 steps of
 * tau (T >= 1e4 s). */
ZMP_API int zmp_preview_matrices(const zmp_model *m, double T, zmp_bp_method method,
                                 double Ap[ZMP_NX_MAX][ZMP_NX_MAX], double Bp[ZMP_NX_MAX][ZMP_NU]);

/* Output rows of yZMP previewed T ahead (Eq. 25; T = 0 gives Eq. 14):
 *   yZMP(t+T) = kx.x + ku.u + h_bank*phi_t      (metres)
 * kx spans the full state (zero on y and psi); ku excludes the constant
 * h_sr*phi_t term, kept apart in h_bank. */
typedef struct zmp_rows {
    int nx;
    double kx[ZMP_NX_MAX];
    double ku[ZMP_NU];
    double h_bank;
} zmp_rows;

ZMP_API int zmp_preview_rows(const zmp_model *m, double T, zmp_bp_method method, zmp_rows *out);
/* yZMP in metres from rows, full state x and input u. */
ZMP_API double zmp_rows_eval(const zmp_rows *r, const double *x, const double u[ZMP_NU]);

/* Current yZMP from the full state and input (Eq. 14), metres. */
ZMP_API int zmp_yzmp_now(const zmp_model *m, const double *x, const double u[ZMP_NU], double *yzmp);

/* Nonlinear yZMP of Eq. (1), the reference the linear forms approximate.
 * roll is the absolute roll angle phi_r of Eq. (1) (model roll + bank). */
typedef struct zmp_kinematics {
    double roll, roll_acc;    /* phi_r, phi_r'' */
    double pitch, pitch_rate; /* theta, theta' */
    double yaw_rate, yaw_acc; /* r, r' */
    double a_gy, a_gz;        /* body-fixed accelerations of the CG */
    double bank;              /* phi_t */
} zmp_kinematics;
ZMP_API int zmp_yzmp_nonlinear(const zmp_vehicle *v, const zmp_kinematics *k, double *yzmp);

/* Frequency response from steering to current (T = 0) or previewed yZMP,
 * normalised by T_r/2: magnitude (linear) and phase (rad), n frequencies. */
ZMP_API int zmp_bode(const zmp_model *m, double T, const double *freq_hz, size_t n, double *mag,
                     double *phase_rad);

/* ---- per-speed tables ---------------------------------------------------- */
/* Everything the real-time path needs at a speed, on a grid of speeds and
 * horizons, interpolated in speed by cubic Hermite with exact slopes. */
#ifndef ZMP_TABLE_MAX_SPEEDS
#define ZMP_TABLE_MAX_SPEEDS 1024
#endif
#ifndef ZMP_TABLE_MAX_HORIZONS
#define ZMP_TABLE_MAX_HORIZONS 1024
#endif

typedef struct zmp_grid {
    double start, step; /* first value and spacing */
    int n;              /* number of points (>= 2 for speeds) */
} zmp_grid;

typedef struct zmp_table_config {
    zmp_model_kind kind;
    zmp_grid speeds;   /* default 5:45:0.5 m/s */
    zmp_grid horizons; /* default 0:1.5:0.01 s */
    double dt;         /* sample period of the discrete model, s; 0 = none */
    /* 1: the second input is the yaw moment M_z (N m) of differential
     * braking, the model of zmp_model_yaw_moment, instead of the bank; the
     * table's h_bank is then 0.  Its rows, disc and eval give the moment's
     * part (input 1 = M_z), added to a bank table's by superposition (the
     * steering's part is the bank table's).  0 (the default): as before,
     * bit for bit.  docs/braking.md. */
    int yaw_moment;
} zmp_table_config;

/* One horizon's preview row at one speed node: value and d/dU, over the
 * reduced state then the two inputs. */
#define ZMP_ROW_LEN (ZMP_NR_MAX + ZMP_NU)

typedef struct zmp_table {
    zmp_table_config cfg;
    int nr;               /* reduced state size, 4 or 6 */
    int ridx[ZMP_NR_MAX]; /* reduced -> full state index */
    /* Normalised yZMP per radian of bank, outside the rows: 2 h_sr / T_r,
     * or 2 h / T_r for the rigid model (whose roll centre is the ground). */
    double h_bank;
    double inv_half_track; /* 2 / T_r */
    double inv_du;         /* 1 / speed step */
    /* rows[(horizon * n_speeds + speed) * 2 * ZMP_ROW_LEN]: value, slope */
    double *rows;
    /* discrete model per speed (reduced): ad[nr][nr], bd[nr][2] + slopes */
    double *disc;
    size_t bytes; /* memory held by the table */
    int owns;     /* 1: built by zmp_table_build, freed by zmp_table_free */
} zmp_table;

ZMP_API void zmp_table_config_default(zmp_table_config *cfg);
/* ALLOCATES: builds the whole table once.  Free with zmp_table_free(). */
ZMP_API int zmp_table_build(const zmp_vehicle *v, const zmp_table_config *cfg, zmp_table *out);
/* Bytes zmp_table_build_into() needs for a config. */
ZMP_API size_t zmp_table_size(const zmp_table_config *cfg);
/* The same in caller-provided memory of at least zmp_table_size() bytes. */
ZMP_API int zmp_table_build_into(const zmp_vehicle *v, const zmp_table_config *cfg, void *mem,
                                 size_t mem_bytes, zmp_table *out);
/* Frees what zmp_table_build allocated; leaves caller memory alone. */
ZMP_API void zmp_table_free(zmp_table *t);

/* Previewed yZMP normalised by T_r/2 at speed U for horizon index ih, from
 * the reduced state xr (nr values) and u.  No allocation, no exp.
 * Speeds outside the grid give ZMP_E_OUT_OF_TABLE. */
ZMP_API int zmp_table_eval(const zmp_table *t, double U, int ih, const double *xr,
                           const double u[ZMP_NU], double *yzmp_norm);

/* Position in the speed grid, found once and reused for several look-ups
 * at the same speed (the observer and two horizons per sample). */
typedef struct zmp_speed_pos {
    int cell;
    double w[4]; /* Hermite weights: v0, s0, v1, s1 (slopes scaled) */
} zmp_speed_pos;
ZMP_API int zmp_table_locate(const zmp_table *t, double U, zmp_speed_pos *pos);
ZMP_API double zmp_table_eval_at(const zmp_table *t, const zmp_speed_pos *pos, int ih,
                                 const double *xr, const double u[ZMP_NU]);
/* Interpolated row of horizon ih at a located speed: ZMP_ROW_LEN values. */
ZMP_API void zmp_table_row_at(const zmp_table *t, const zmp_speed_pos *pos, int ih,
                              double row[ZMP_ROW_LEN]);
/* Interpolated discrete model at a located speed (requires cfg.dt > 0). */
ZMP_API int zmp_table_disc_at(const zmp_table *t, const zmp_speed_pos *pos,
                              double ad[ZMP_NR_MAX][ZMP_NR_MAX], double bd[ZMP_NR_MAX][ZMP_NU]);
/* Index of the horizon closest to T, or ZMP_E_OUT_OF_TABLE. */
ZMP_API int zmp_table_horizon_index(const zmp_table *t, double T, int *ih);

/* Exact discrete model (zero-order hold) of a model at period dt, full size. */
ZMP_API int zmp_discretize(const zmp_model *m, double dt, double Ad[ZMP_NX_MAX][ZMP_NX_MAX],
                           double Bd[ZMP_NX_MAX][ZMP_NU]);

/* ---- embedded tables ----------------------------------------------------- */
/* Write a standalone .c/.h pair of const arrays for a table (prefix names
 * the symbols and the header guard).  The generated code needs no libm and
 * no allocation. */
ZMP_API int zmp_codegen_c(const zmp_table *t, const zmp_vehicle *v, const char *prefix, FILE *c_out,
                          FILE *h_out, const char *header_name);

#ifdef __cplusplus
}
#endif

#endif /* ZMP_CORE_H */
