/*
 * observer_eval.c - what each sensor set costs: the observer on the paper's
 * manoeuvre with data-sheet noise and bias (`report`), and normal driving
 * that must not warn (`false-alarms`).  The numbers of docs/observer.md.
 *
 * The truth is the linear roll model stepped exactly (ZOH) at 1 ms with the
 * steering evaluated every step; every 10 ms its sensors are read through
 * zmp_sensor_rows (the accelerometer's specific force) with seeded Gaussian
 * noise and a constant bias, and one observer step runs.  yZMP now and
 * previewed T ahead come from the preview rows of Eq. (25) on the estimate
 * and on the true state; the guard decision is the paper's: INTERVENING
 * when |previewed| >= 1, WARNING when >= 0.8 (zmp_guard_config_default).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "zmp.h"
#include "rng.h"

#define DEG (3.14159265358979323846 / 180.0)
#define PI 3.14159265358979323846
#define TRUTH_DT 0.001
#define IMU_EVERY 10
#define IMU_DT (TRUTH_DT * IMU_EVERY)
#define WARMUP 5.0 /* s of straight driving before a manoeuvre */

/* ---- sensors: noise and bias per measurement ------------------------- */
typedef struct grade {
    const char *name;
    double sigma[ZMP_NM]; /* 1 sigma per 10 ms sample */
    double bias[ZMP_NM];  /* magnitude of a constant offset */
} grade;

/* Bosch SMI700 product information sheet (combined ESP inertial sensor):
 * noise 0.1 deg/s and 6 mg rms at its 11-77 Hz output filter, so per
 * sample at 100 Hz; offset variation over temperature and lifetime
 * +-3 deg/s and +-50 mg.  Short-term accelerometer drift 20 mg (Bosch SMI7
 * family, eeNews Automotive 2014).  The gyro offsets an ESC leaves after
 * its standstill and straight-driving compensation are not on a data
 * sheet: 0.3 deg/s is our assumption, as are the roll-rate gyro (taken as
 * the same class as the yaw-rate one) and a fused roll angle of 0.1 deg
 * noise and 0.5 deg bias. */
static const grade GRADE_SMI700 = {
    "SMI700-class",
    { 0.1 * DEG, 0.1 * DEG, 0.006 * 9.80665, 0.1 * DEG },
    { 0.3 * DEG, 0.3 * DEG, 0.020 * 9.80665, 0.5 * DEG },
};
/* The safety-class limits (ESP/airbag clusters, eeNews 2014): noise
 * 0.4 deg/s and 15 mg rms; the data-sheet lifetime offsets uncompensated. */
static const grade GRADE_LIMIT = {
    "safety-class limit",
    { 0.4 * DEG, 0.4 * DEG, 0.015 * 9.80665, 0.2 * DEG },
    { 3.0 * DEG, 3.0 * DEG, 0.050 * 9.80665, 1.0 * DEG },
};

typedef struct sensing {
    const char *name;
    unsigned set;
    int bank_known; /* 0: the bank is not bound, the observer gets 0 */
} sensing;

#define SET_A (ZMP_SENSE_YAW_RATE | ZMP_SENSE_LAT_ACCEL)
#define SET_B (SET_A | ZMP_SENSE_ROLL_RATE)
#define SET_C ZMP_SENSE_ALL
static const sensing SENSINGS[] = {
    { "(c) r, p, f_y, phi", SET_C, 1 },
    { "(b) r, p, f_y", SET_B, 1 },
    { "(a) r, f_y", SET_A, 1 },
    { "(a) r, f_y, bank not bound", SET_A, 0 },
};
#define N_SENSINGS (int)(sizeof SENSINGS / sizeof SENSINGS[0])

/* ---- driving: steering as a function of time ------------------------- */
typedef enum shape { SH_EVASIVE, SH_LANE, SH_CURVE, SH_SLALOM } shape;

typedef struct drive {
    const char *name;
    shape kind;
    double speed, bank; /* m/s, rad */
    double level;       /* evasive: amplitude rad; others: peak a_Gy m/s^2 */
    double time;        /* lane change / curve entry / slalom period, s */
    double hold;        /* curve: s at the peak; slalom: cycles */
    double sign;        /* +1 toward +y, -1 */
    double duration;    /* of the manoeuvre, s */
} drive;

/* The steering per m/s^2 of steady a_Gy at speed U on a flat road (the
 * model is linear, so a target acceleration profile becomes steering). */
static double steer_per_accel(const zmp_model *m)
{
    double x[ZMP_NX_MAX];
    const double u[ZMP_NU] = { 1.0, 0.0 };
    if (zmp_model_steady(m, u, x) != ZMP_OK)
        return NAN;
    double ay = m->B[ZMP_X_V][0] + m->speed * x[ZMP_X_R];
    for (int j = 0; j < m->nx; j++)
        ay += m->A[ZMP_X_V][j] * x[j];
    return 1.0 / ay;
}

/* Driver steering on top of the trim, rad, at time t from the start. */
static double drive_steer(const drive *d, double k_steer, double t)
{
    double a = 0.0;
    switch (d->kind) {
    case SH_EVASIVE: {
        zmp_profile p;
        zmp_profile_default(&p, ZMP_PROFILE_EVASIVE);
        p.amplitude = d->level;
        return zmp_profile_eval(&p, t);
    }
    case SH_LANE:
        /* y = W (s - sin(2 pi s)/(2 pi)), s = t/T: a one-period sine of
         * lateral acceleration, peak `level`. */
        if (t > 0.0 && t < d->time)
            a = d->level * sin(2.0 * PI * t / d->time);
        break;
    case SH_CURVE: {
        /* Clothoid in, constant radius, clothoid out (half-cosines). */
        const double t1 = d->time, t2 = t1 + d->hold, t3 = t2 + d->time;
        if (t <= 0.0 || t >= t3)
            a = 0.0;
        else if (t < t1)
            a = zmp_halfcos(0.0, d->level, 0.0, t1, t);
        else if (t < t2)
            a = d->level;
        else
            a = zmp_halfcos(d->level, 0.0, t2, d->time, t);
        break;
    }
    case SH_SLALOM:
        if (t > 0.0 && t < d->hold * d->time)
            a = d->level * sin(2.0 * PI * t / d->time);
        break;
    }
    return d->sign * a * k_steer;
}

/* ---- one run ------------------------------------------------------------ */
typedef struct run_out {
    double rms_now, rms_prev, peak_now, peak_prev; /* estimate - truth */
    double t_warn, t_trig;                         /* first estimated WARNING / INTERVENING */
    double t_warn_true, t_trig_true;
    int warns, trigs;           /* rising edges, estimate */
    int warns_true, trigs_true; /* rising edges, true state */
    double peak_true_now;       /* max |true yZMP now| */
    double peak_true_prev;      /* max |true previewed yZMP| */
    double peak_est_prev;       /* max |estimated previewed yZMP| */
    double mean_now, mean_prev; /* mean signed error */
    double seconds;             /* driven (manoeuvre + warm-up) */
} run_out;

typedef struct run_in {
    const zmp_vehicle *v;     /* the filter's and the preview's model */
    const zmp_vehicle *truth; /* the vehicle driven (NULL: v) */
    const zmp_observer_gains *g;
    const sensing *sn;
    const grade *gr;          /* NULL: noise-free */
    double bias_sign[ZMP_NM]; /* multiplies gr->bias; 0 = no bias */
    double noise;             /* scales gr->sigma */
    uint64_t seed;
    const drive *d;
    int trim;                    /* 1: start in trim after WARMUP s */
    double preview;              /* T, s */
    double stats_from, stats_to; /* window of the error statistics */
} run_in;

static void full(const double *xr, double *x)
{
    static const int idx[ZMP_NR] = { ZMP_X_V, ZMP_X_R, ZMP_X_PHIDOT, ZMP_X_PHI };
    memset(x, 0, sizeof(double) * ZMP_NX_MAX);
    for (int i = 0; i < ZMP_NR; i++)
        x[idx[i]] = xr[i];
}

static int run(const run_in *in, run_out *out)
{
    const drive *d = in->d;
    zmp_model m, mt;
    zmp_rows rn, rp, rtn, rtp;
    double Ad[ZMP_NX_MAX][ZMP_NX_MAX], Bd[ZMP_NX_MAX][ZMP_NU];
    double C[ZMP_NM][ZMP_NX_MAX], D[ZMP_NM][ZMP_NU];
    double x[ZMP_NX_MAX] = { 0 }, xn[ZMP_NX_MAX], xe[ZMP_NX_MAX];
    double delta0 = 0.0, se_now = 0.0, se_prev = 0.0;
    int n_stats = 0, warn_e = 0, trig_e = 0, warn_t = 0, trig_t = 0;
    zmp_observer o;
    zmp_guard_config gc;
    rng r = { in->seed, 0, 0.0 };
    int rc;

    zmp_guard_config_default(&gc);
    /* The truth's own rows give what really happens; the estimate is
     * judged by the nominal model's, as zmpd does. */
    if ((rc = zmp_model_build(in->v, ZMP_MODEL_ROLL, d->speed, &m)) != ZMP_OK ||
        (rc = zmp_model_build(in->truth ? in->truth : in->v, ZMP_MODEL_ROLL, d->speed, &mt)) !=
            ZMP_OK ||
        (rc = zmp_discretize(&mt, TRUTH_DT, Ad, Bd)) != ZMP_OK ||
        (rc = zmp_sensor_rows(&mt, in->g->cfg.accel_x, in->g->cfg.accel_z, C, D)) != ZMP_OK ||
        (rc = zmp_preview_rows(&m, 0.0, ZMP_BP_EXACT, &rn)) != ZMP_OK ||
        (rc = zmp_preview_rows(&m, in->preview, ZMP_BP_EXACT, &rp)) != ZMP_OK ||
        (rc = zmp_preview_rows(&mt, 0.0, ZMP_BP_EXACT, &rtn)) != ZMP_OK ||
        (rc = zmp_preview_rows(&mt, in->preview, ZMP_BP_EXACT, &rtp)) != ZMP_OK)
        return rc;
    if (in->trim && (rc = zmp_model_trim(&mt, d->bank, x, &delta0)) != ZMP_OK)
        return rc;
    const double k_steer = steer_per_accel(&mt);
    const double t0 = in->trim ? -WARMUP : 0.0;
    const long steps = lround((d->duration - t0) / TRUTH_DT);

    memset(out, 0, sizeof(*out));
    out->t_warn = out->t_trig = out->t_warn_true = out->t_trig_true = -1.0;
    zmp_observer_reset(&o);
    for (long k = 0; k <= steps; k++) {
        const double t = t0 + k * TRUTH_DT;
        const double steer = delta0 + drive_steer(d, k_steer, t);
        const double u[ZMP_NU] = { steer, d->bank };
        if (k % IMU_EVERY == 0) {
            const double uo[ZMP_NU] = { steer, in->sn->bank_known ? d->bank : 0.0 };
            double z[ZMP_NM];
            for (int i = 0; i < ZMP_NM; i++) {
                z[i] = D[i][0] * u[0] + D[i][1] * u[1];
                for (int j = 0; j < mt.nx; j++)
                    z[i] += C[i][j] * x[j];
                if (in->gr) {
                    z[i] += in->bias_sign[i] * in->gr->bias[i];
                    z[i] += in->noise * in->gr->sigma[i] * rng_gauss(&r);
                }
            }
            rc = zmp_observer_step(in->g, &o, d->speed, uo, z, in->sn->set);
            if (rc != ZMP_OK)
                return rc;
            full(o.x, xe);
            const double ht = m.half_track;
            const double y_now = zmp_rows_eval(&rn, xe, uo) / ht;
            const double y_prev = zmp_rows_eval(&rp, xe, uo) / ht;
            const double yt_now = zmp_rows_eval(&rtn, x, u) / ht;
            const double yt_prev = zmp_rows_eval(&rtp, x, u) / ht;
            const int we = fabs(y_prev) >= gc.warn, te = fabs(y_prev) >= gc.threshold;
            const int wt = fabs(yt_prev) >= gc.warn, tt = fabs(yt_prev) >= gc.threshold;
            out->warns += we && !warn_e;
            out->trigs += te && !trig_e;
            out->warns_true += wt && !warn_t;
            out->trigs_true += tt && !trig_t;
            warn_e = we;
            trig_e = te;
            warn_t = wt;
            trig_t = tt;
            if (t >= 0.0) {
                if (we && out->t_warn < 0.0)
                    out->t_warn = t;
                if (te && out->t_trig < 0.0)
                    out->t_trig = t;
                if (wt && out->t_warn_true < 0.0)
                    out->t_warn_true = t;
                if (tt && out->t_trig_true < 0.0)
                    out->t_trig_true = t;
            }
            if (t >= in->stats_from - 1e-9 && t <= in->stats_to + 1e-9) {
                const double en = y_now - yt_now, ep = y_prev - yt_prev;
                se_now += en * en;
                se_prev += ep * ep;
                out->mean_now += en;
                out->mean_prev += ep;
                out->peak_true_prev = fmax(out->peak_true_prev, fabs(yt_prev));
                out->peak_est_prev = fmax(out->peak_est_prev, fabs(y_prev));
                out->peak_now = fmax(out->peak_now, fabs(en));
                out->peak_prev = fmax(out->peak_prev, fabs(ep));
                out->peak_true_now = fmax(out->peak_true_now, fabs(yt_now));
                n_stats++;
            }
        }
        for (int i = 0; i < mt.nx; i++) {
            double a = Bd[i][0] * u[0] + Bd[i][1] * u[1];
            for (int j = 0; j < mt.nx; j++)
                a += Ad[i][j] * x[j];
            xn[i] = a;
        }
        memcpy(x, xn, sizeof(x));
    }
    if (n_stats) {
        out->mean_now /= n_stats;
        out->mean_prev /= n_stats;
    }
    out->rms_now = n_stats ? sqrt(se_now / n_stats) : 0.0;
    out->rms_prev = n_stats ? sqrt(se_prev / n_stats) : 0.0;
    out->seconds = d->duration - t0;
    return ZMP_OK;
}

/* ---- the observer for a sensing and a grade ----------------------------- */
static int build(const zmp_vehicle *v, const sensing *sn, const grade *gr, zmp_observer_gains *g)
{
    zmp_observer_config c;
    zmp_observer_config_default(&c);
    c.sensors = sn->set;
    /* A filter tuned to its sensors: R from the noise it is fed.  A fused
     * roll angle's bias is five times its noise: trusting the noise alone
     * lets the bias through, so its R is the total error. */
    if (gr) {
        c.r_yaw_rate = gr->sigma[ZMP_Z_YAW_RATE];
        c.r_roll_rate = gr->sigma[ZMP_Z_ROLL_RATE];
        c.r_lat_accel = gr->sigma[ZMP_Z_LAT_ACCEL];
        c.r_roll = hypot(gr->sigma[ZMP_Z_ROLL], gr->bias[ZMP_Z_ROLL]);
    }
    return zmp_observer_build(v, &c, g);
}

static int die(const char *what, int rc)
{
    fprintf(stderr, "observer-eval: %s: %s\n", what, zmp_strerror(rc));
    return 1;
}

/* ---- report: the paper's manoeuvre -------------------------------------- */
static const drive PAPER = { "Eq. 26, -8.5 deg, 0.55 Hz, 26.8 m/s, 8 deg bank",
                             SH_EVASIVE,
                             26.8,
                             8.0 * DEG,
                             -8.5 * DEG,
                             0,
                             0,
                             1,
                             3.0 };

/* Bias signs: combo -1 = none, else bit i of combo = + for sensor i. */
static void set_bias(run_in *in, int combo)
{
    for (int i = 0; i < ZMP_NM; i++)
        in->bias_sign[i] = combo < 0 || !(in->sn->set & (1u << i)) ? 0.0
                           : (combo & (1 << i))                    ? 1.0
                                                                   : -1.0;
}

/* Every sign combination over the set's sensors once (combo -1 first). */
static int next_combo(const run_in *in, int combo)
{
    for (combo++; combo < (1 << ZMP_NM); combo++)
        if ((combo & ~(int)in->sn->set) == 0)
            return combo;
    return -2;
}

static int report(const zmp_vehicle *v, int seeds)
{
    const grade *grades[2] = { &GRADE_SMI700, &GRADE_LIMIT };
    run_out ro;
    int rc;

    printf("# Observer per sensor set on the paper's manoeuvre\n\n");
    printf("%s; preview T = 0.4 s; truth: linear roll model at 1 ms, "
           "sensors at 10 ms.\n\n",
           PAPER.name);

    /* Trigger instants: the e2e start (zero state, observer from the first
     * sample) and a realistic one (trim on the bank after 5 s). */
    for (int trim = 0; trim < 2; trim++) {
        zmp_observer_gains g0;
        run_in in;
        double t_ref = -1.0;

        printf("## INTERVENING instant, %s\n\n",
               trim ? "start in trim on the bank after 5 s of straight driving"
                    : "start from the zero state (as the e2e tests and zmp sim)");
        printf("| sensors | noise-free | %s: noise, %d seeds | + bias, every sign combination | "
               "%s: noise + bias |\n|---|---|---|---|---|\n",
               grades[0]->name, seeds, grades[1]->name);
        for (int s = 0; s < N_SENSINGS; s++) {
            memset(&in, 0, sizeof in);
            in.v = v;
            in.sn = &SENSINGS[s];
            in.d = &PAPER;
            in.trim = trim;
            in.preview = 0.4;
            in.stats_from = 0.0;
            in.stats_to = 3.0;
            if ((rc = build(v, in.sn, NULL, &g0)) != ZMP_OK)
                return die("build", rc);
            in.g = &g0;
            if ((rc = run(&in, &ro)) != ZMP_OK)
                return die("run", rc);
            zmp_observer_free(&g0);
            if (s == 0) {
                t_ref = ro.t_trig;
                printf("| true state | %.2f s | | | |\n", ro.t_trig_true);
            }
            printf("| %s | %.2f s (%+.0f ms) |", in.sn->name, ro.t_trig, 1e3 * (ro.t_trig - t_ref));
            for (int gi = 0; gi < 2; gi++) {
                zmp_observer_gains g;
                double lo = 1e9, hi = -1e9, blo = 1e9, bhi = -1e9;
                if ((rc = build(v, in.sn, grades[gi], &g)) != ZMP_OK)
                    return die("build", rc);
                in.g = &g;
                in.gr = grades[gi];
                for (int cb = gi == 1 ? next_combo(&in, -1) : -1; cb != -2;
                     cb = next_combo(&in, cb))
                    for (int seed = 1; seed <= seeds; seed++) {
                        set_bias(&in, cb);
                        in.noise = 1.0;
                        in.seed = (uint64_t)seed;
                        if ((rc = run(&in, &ro)) != ZMP_OK)
                            return die("run", rc);
                        const double dt = ro.t_trig < 0 ? 9.99 : ro.t_trig - t_ref;
                        if (cb < 0) {
                            lo = fmin(lo, dt);
                            hi = fmax(hi, dt);
                        } else {
                            blo = fmin(blo, dt);
                            bhi = fmax(bhi, dt);
                        }
                    }
                if (gi == 0)
                    printf(" %+.0f .. %+.0f ms | %+.0f .. %+.0f ms |", 1e3 * lo, 1e3 * hi,
                           1e3 * blo, 1e3 * bhi);
                else
                    printf(" %+.0f .. %+.0f ms |", 1e3 * blo, 1e3 * bhi);
                in.gr = NULL;
                zmp_observer_free(&g);
            }
            printf("\n");
        }
        printf("\nTimes relative to set (c) noise-free (%.2f s); one sample is 10 ms.\n\n", t_ref);
    }

    /* Estimation error of yZMP now and previewed, manoeuvre from trim. */
    for (int gi = 0; gi < 2; gi++) {
        printf("## yZMP estimation error, %s sensors, t = 0-3 s of the manoeuvre "
               "(start in trim)\n\n",
               grades[gi]->name);
        printf("| sensors | noise: RMS now | peak now | RMS T=0.4 | peak T=0.4 | "
               "noise + bias (worst signs): RMS now | peak now | RMS T=0.4 | peak T=0.4 |\n"
               "|---|---|---|---|---|---|---|---|---|\n");
        for (int s = 0; s < N_SENSINGS; s++) {
            zmp_observer_gains g;
            run_in in;
            double a[4] = { 0 }, b[4] = { 0 };
            memset(&in, 0, sizeof in);
            in.v = v;
            in.sn = &SENSINGS[s];
            in.gr = grades[gi];
            in.d = &PAPER;
            in.trim = 1;
            in.preview = 0.4;
            in.stats_from = 0.0;
            in.stats_to = 3.0;
            in.noise = 1.0;
            if ((rc = build(v, in.sn, in.gr, &g)) != ZMP_OK)
                return die("build", rc);
            in.g = &g;
            for (int cb = -1; cb != -2; cb = next_combo(&in, cb))
                for (int seed = 1; seed <= seeds; seed++) {
                    double *w = cb < 0 ? a : b;
                    set_bias(&in, cb);
                    in.seed = (uint64_t)seed;
                    if ((rc = run(&in, &ro)) != ZMP_OK)
                        return die("run", rc);
                    w[0] = fmax(w[0], ro.rms_now);
                    w[1] = fmax(w[1], ro.peak_now);
                    w[2] = fmax(w[2], ro.rms_prev);
                    w[3] = fmax(w[3], ro.peak_prev);
                }
            printf("| %s | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f |\n", in.sn->name,
                   a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]);
            zmp_observer_free(&g);
        }
        printf("\nNormalised yZMP (1 = wheel lift); worst of %d seeds; the true "
               "peak is above 2.\n\n",
               seeds);
    }

    /* Model error: the vehicle differs from the file the filter and the
     * preview use (suspension, load, tires). */
    printf("## INTERVENING instant under model error (start in trim, %s sensors, "
           "noise + bias, %d seeds, every sign combination)\n\n",
           grades[0]->name, seeds);
    printf("| truth | true state, truth's own preview | nominal preview on the true state |");
    for (int s = 0; s < N_SENSINGS; s++)
        printf(" %s |", SENSINGS[s].name);
    printf("\n|---|---|---|");
    for (int s = 0; s < N_SENSINGS; s++)
        printf("---|");
    printf("\n");
    for (int e = 0; e < 4; e++) {
        static const char *const what[4] = { "K_phi -20 %", "K_phi +20 %", "C_f, C_r -20 %",
                                             "h_sr +10 % (higher load)" };
        zmp_vehicle t = *v;
        run_in in;
        if (e == 0)
            t.k_phi *= 0.8;
        else if (e == 1)
            t.k_phi *= 1.2;
        else if (e == 2) {
            t.c_f *= 0.8;
            t.c_r *= 0.8;
        } else {
            t.h_sr *= 1.1;
        }
        memset(&in, 0, sizeof in);
        in.v = v;
        in.truth = &t;
        in.d = &PAPER;
        in.trim = 1;
        in.preview = 0.4;
        in.stats_from = 0.0;
        in.stats_to = 3.0;
        printf("| %s |", what[e]);
        for (int s = 0; s < N_SENSINGS; s++) {
            zmp_observer_gains g;
            double lo = 1e9, hi = -1e9;
            in.sn = &SENSINGS[s];
            in.gr = grades[0];
            in.noise = 1.0;
            if ((rc = build(v, in.sn, in.gr, &g)) != ZMP_OK)
                return die("build", rc);
            in.g = &g;
            for (int cb = next_combo(&in, -1); cb != -2; cb = next_combo(&in, cb))
                for (int seed = 1; seed <= seeds; seed++) {
                    set_bias(&in, cb);
                    in.seed = (uint64_t)seed;
                    if ((rc = run(&in, &ro)) != ZMP_OK)
                        return die("run", rc);
                    lo = fmin(lo, ro.t_trig);
                    hi = fmax(hi, ro.t_trig);
                }
            if (s == 0) {
                /* The same run with a perfect state: the nominal preview
                 * on the true state. */
                zmp_observer_gains gp;
                run_in pin = in;
                pin.gr = NULL;
                pin.sn = &SENSINGS[0];
                if ((rc = build(v, pin.sn, NULL, &gp)) != ZMP_OK)
                    return die("build", rc);
                pin.g = &gp;
                if ((rc = run(&pin, &ro)) != ZMP_OK)
                    return die("run", rc);
                printf(" %.2f s | %.2f s |", ro.t_trig_true, ro.t_trig);
                zmp_observer_free(&gp);
            }
            printf(" %.2f .. %.2f s |", lo, hi);
            zmp_observer_free(&g);
        }
        printf("\n");
    }
    printf("\nNominal: %.2f s for the true state and every set (table above). The "
           "\"nominal preview\" column is set (c) noise-free: the estimate is near "
           "the true state, so it shows the preview's own model error.\n\n",
           0.47);

    /* What a bias in each sensor does: straight in trim on the bank, noise
     * off, one sensor's bias on, the steady error it leaves. */
    printf("## Steady yZMP error per sensor bias (straight on the 8 deg bank, "
           "26.8 m/s, no noise)\n\n");
    printf("| sensors | yaw rate +1 deg/s | roll rate +1 deg/s | f_y +0.1 m/s^2 | "
           "roll angle +1 deg |\n|---|---|---|---|---|\n");
    for (int s = 0; s < N_SENSINGS; s++) {
        static const double unit[ZMP_NM] = { 1.0 * DEG, 1.0 * DEG, 0.1, 1.0 * DEG };
        grade one = { "unit", { 0 }, { 0 } };
        zmp_observer_gains g;
        drive straight = PAPER;
        run_in in;
        memset(&in, 0, sizeof in);
        straight.level = 0.0;
        straight.duration = 10.0;
        in.v = v;
        in.sn = &SENSINGS[s];
        in.d = &straight;
        in.trim = 1;
        in.preview = 0.4;
        in.stats_from = 9.0;
        in.stats_to = 10.0;
        if ((rc = build(v, in.sn, NULL, &g)) != ZMP_OK)
            return die("build", rc);
        in.g = &g;
        run_out base;
        if ((rc = run(&in, &base)) != ZMP_OK)
            return die("run", rc);
        printf("| %s |", in.sn->name);
        for (int i = 0; i < ZMP_NM; i++) {
            if (!(in.sn->set & (1u << i))) {
                printf(" - |");
                continue;
            }
            memset(&one, 0, sizeof one);
            one.bias[i] = unit[i];
            in.gr = &one;
            memset(in.bias_sign, 0, sizeof in.bias_sign);
            in.bias_sign[i] = 1.0;
            if ((rc = run(&in, &ro)) != ZMP_OK)
                return die("run", rc);
            printf(" %+.4f now, %+.4f T=0.4 |", ro.mean_now - base.mean_now,
                   ro.mean_prev - base.mean_prev);
        }
        printf("\n");
        zmp_observer_free(&g);
    }
    printf("\nSigned steady error of the normalised yZMP estimate that the bias adds "
           "(the model is linear: it scales with the bias; a positive yZMP is the "
           "downhill side here).\n");
    return 0;
}

/* ---- false alarms: normal driving ----------------------------------------- */
static const drive NORMAL[] = {
    { "lane change 3.5 m in 4 s, 26.8 m/s", SH_LANE, 26.8, 0.0, 2 * PI * 3.5 / 16.0, 4.0, 0, 1,
      8.0 },
    { "lane change 3.5 m in 2.5 s, 26.8 m/s", SH_LANE, 26.8, 0.0, 2 * PI * 3.5 / 6.25, 2.5, 0, -1,
      8.0 },
    { "lane change 3.5 m in 3 s, 35 m/s", SH_LANE, 35.0, 0.0, 2 * PI * 3.5 / 9.0, 3.0, 0, 1, 8.0 },
    { "highway curve 0.3 g, 30 m/s", SH_CURVE, 30.0, 0.0, 0.3 * 9.80665, 3.0, 8.0, 1, 16.0 },
    { "highway curve 0.4 g, 26.8 m/s", SH_CURVE, 26.8, 0.0, 0.4 * 9.80665, 3.0, 8.0, -1, 16.0 },
    { "8 deg banked curve 0.4 g, 26.8 m/s", SH_CURVE, 26.8, 8.0 * DEG, 0.4 * 9.80665, 3.0, 8.0, 1,
      16.0 },
    { "8 deg banked curve 0.25 g, 20 m/s", SH_CURVE, 20.0, 8.0 * DEG, 0.25 * 9.80665, 3.0, 8.0, 1,
      16.0 },
    { "8 deg crossfall, curve against it 0.3 g", SH_CURVE, 26.8, 8.0 * DEG, 0.3 * 9.80665, 3.0, 6.0,
      -1, 14.0 },
    { "slalom 0.5 Hz, 0.45 g peak, 20 m/s", SH_SLALOM, 20.0, 0.0, 0.45 * 9.80665, 2.0, 5, 1, 12.0 },
    { "slalom 0.5 Hz, 0.6 g peak, 26.8 m/s", SH_SLALOM, 26.8, 0.0, 0.6 * 9.80665, 2.0, 4, 1, 10.0 },
    { "slalom 1 Hz, 0.5 g peak, 26.8 m/s", SH_SLALOM, 26.8, 0.0, 0.5 * 9.80665, 1.0, 6, -1, 8.0 },
};
#define N_NORMAL (int)(sizeof NORMAL / sizeof NORMAL[0])

static int false_alarms(const zmp_vehicle *v, double hours, int check)
{
    const grade *grades[2] = { &GRADE_SMI700, &GRADE_LIMIT };
    double man_s = 0.0;
    int rc, fail = 0;

    for (int k = 0; k < N_NORMAL; k++)
        man_s += NORMAL[k].duration + WARMUP;
    const int reps = (int)ceil(hours * 3600.0 / man_s);

    printf("# False alarms in normal driving\n\n");
    printf("Each manoeuvre starts in trim after %.0f s of straight driving; "
           "%d repetitions of the %d manoeuvres (%.2f h per sensor set and grade), a new "
           "seed and a random bias sign per sensor each time.\n\n",
           WARMUP, reps, N_NORMAL, reps * man_s / 3600.0);
    printf("| manoeuvre | true peak yZMP now | true peak previewed | true WARNING | "
           "true INTERVENING |\n|---|---|---|---|---|\n");
    for (int k = 0; k < N_NORMAL; k++) {
        zmp_observer_gains g;
        run_in in;
        run_out ro;
        memset(&in, 0, sizeof in);
        in.v = v;
        in.sn = &SENSINGS[0];
        in.d = &NORMAL[k];
        in.trim = 1;
        in.preview = 0.4;
        in.stats_from = 0.0;
        in.stats_to = NORMAL[k].duration;
        if ((rc = build(v, in.sn, NULL, &g)) != ZMP_OK)
            return die("build", rc);
        in.g = &g;
        if ((rc = run(&in, &ro)) != ZMP_OK)
            return die("run", rc);
        printf("| %s | %.2f | %.2f | %d | %d |\n", NORMAL[k].name, ro.peak_true_now,
               ro.peak_true_prev, ro.warns_true, ro.trigs_true);
        zmp_observer_free(&g);
    }
    for (int gi = 0; gi < 2; gi++) {
        const grade *gr = grades[gi];
        printf("\n%s sensors:\n\n| sensors | hours | WARNING | INTERVENING | WARNING / h | "
               "INTERVENING / h | largest estimated previewed yZMP | largest error, "
               "previewed |\n|---|---|---|---|---|---|---|---|\n",
               gr->name);
        for (int s = 0; s < N_SENSINGS; s++) {
            zmp_observer_gains g;
            long warns = 0, trigs = 0;
            double secs = 0.0, worst = 0.0, top = 0.0;
            rng signs = { 0xF00Du + (uint64_t)s + 100u * (uint64_t)gi, 0, 0.0 };
            if ((rc = build(v, &SENSINGS[s], gr, &g)) != ZMP_OK)
                return die("build", rc);
            for (int rep = 0; rep < reps; rep++)
                for (int k = 0; k < N_NORMAL; k++) {
                    run_in in;
                    run_out ro;
                    memset(&in, 0, sizeof in);
                    in.v = v;
                    in.g = &g;
                    in.sn = &SENSINGS[s];
                    in.gr = gr;
                    for (int i = 0; i < ZMP_NM; i++)
                        in.bias_sign[i] = (rng_next(&signs) & 1u) ? 1.0 : -1.0;
                    in.noise = 1.0;
                    in.seed = 1000003u * (uint64_t)(rep + 1) + (uint64_t)k;
                    in.d = &NORMAL[k];
                    in.trim = 1;
                    in.preview = 0.4;
                    in.stats_from = -WARMUP;
                    in.stats_to = NORMAL[k].duration;
                    if ((rc = run(&in, &ro)) != ZMP_OK)
                        return die("run", rc);
                    warns += ro.warns;
                    trigs += ro.trigs;
                    secs += ro.seconds;
                    worst = fmax(worst, ro.peak_prev);
                    top = fmax(top, ro.peak_est_prev);
                }
            printf("| %s | %.2f | %ld | %ld | %.1f | %.1f | %.3f | %.3f |\n", SENSINGS[s].name,
                   secs / 3600.0, warns, trigs, warns / (secs / 3600.0), trigs / (secs / 3600.0),
                   top, worst);
            /* The goal: no INTERVENING with data-sheet sensors where the
             * bank is bound. */
            if (check && gi == 0 && SENSINGS[s].bank_known && trigs > 0)
                fail = 1;
            zmp_observer_free(&g);
        }
    }
    printf("\nWARNING: previewed |yZMP| >= 0.8; INTERVENING: >= 1 (T = 0.4 s); "
           "counted as rising edges.\n");
    if (fail)
        fprintf(stderr, "observer-eval: INTERVENING in normal driving\n");
    return fail;
}

/* ---- sets: what each sensor set observes ---------------------------------- */
/* Slowest decay rate of the error dynamics (I - L C) A_d at a node, 1/s:
 * Gelfand's formula on 2^16 samples, renormalised at each squaring. */
static double slowest_rate(const zmp_observer_node *nd, unsigned set, int nr, double dt)
{
    double M[ZMP_NR_MAX][ZMP_NR_MAX], T[ZMP_NR_MAX][ZMP_NR_MAX], lnc = 0.0;
    for (int i = 0; i < nr; i++)
        for (int j = 0; j < nr; j++) {
            double a = nd->ad[i][j];
            for (int k = 0; k < ZMP_NM; k++)
                for (int q = 0; q < nr; q++)
                    a -= nd->l[set][i][k] * nd->c[k][q] * nd->ad[q][j];
            M[i][j] = a;
        }
    for (int it = 0; it < 16; it++) {
        double nrm = 0.0;
        for (int i = 0; i < nr; i++)
            for (int j = 0; j < nr; j++) {
                double a = 0.0;
                for (int q = 0; q < nr; q++)
                    a += M[i][q] * M[q][j];
                T[i][j] = a;
                nrm = fmax(nrm, fabs(a));
            }
        if (!(nrm > 0.0))
            return -INFINITY;
        for (int i = 0; i < nr; i++)
            for (int j = 0; j < nr; j++)
                M[i][j] = T[i][j] / nrm;
        lnc = 2.0 * lnc + log(nrm);
    }
    return lnc / 65536.0 / dt;
}

static void set_name(unsigned s, char *buf, size_t n)
{
    static const char *const nm[ZMP_NM] = { "r", "p", "f_y", "phi" };
    buf[0] = 0;
    for (int i = 0; i < ZMP_NM; i++)
        if (s & (1u << i)) {
            size_t l = strlen(buf);
            snprintf(buf + l, n - l, "%s%s", l ? ", " : "", nm[i]);
        }
}

static int sets(const zmp_vehicle *v)
{
    static const double speeds[4] = { 5.0, 10.0, 26.8, 45.0 };
    zmp_observer_config c;
    zmp_observer_gains g, gn[4];
    int rc;

    zmp_observer_config_default(&c);
    if ((rc = zmp_observer_build(v, &c, &g)) != ZMP_OK)
        return die("build", rc);
    /* Nodes exactly at the quoted speeds. */
    for (int k = 0; k < 4; k++) {
        zmp_observer_config ck = c;
        ck.speeds.start = speeds[k];
        ck.speeds.n = 2;
        if ((rc = zmp_observer_build(v, &ck, &gn[k])) != ZMP_OK)
            return die("build", rc);
    }
    printf("# Sensor sets (%s, default noise)\n\n", v->name);
    printf("| sensors | kept variance, worst over %g-%g m/s | built | slowest error "
           "pole at 5 / 10 / 26.8 / 45 m/s, 1/s | sqrt(P+) V, r, p, phi at 26.8 m/s |\n"
           "|---|---|---|---|---|\n",
           c.speeds.start, c.speeds.start + (c.speeds.n - 1) * c.speeds.step);
    for (unsigned s = ZMP_SENSE_SETS - 1; s >= 1; s--) {
        char name[40];
        double worst = 0.0;
        /* The build stops judging a set at its first failing node. */
        for (int i = 0; i < g.n; i++)
            worst = fmax(worst, g.node[i].retained[s]);
        set_name(s, name, sizeof name);
        printf("| %s | %.3f | %s |", name, worst, zmp_observer_usable(&g, s) ? "yes" : "no");
        if (zmp_observer_usable(&g, s)) {
            for (int k = 0; k < 4; k++)
                printf("%s%.2f", k ? " / " : " ", slowest_rate(&gn[k].node[0], s, g.nr, c.dt));
            const zmp_observer_node *nd = &gn[2].node[0];
            printf(" |");
            for (int i = 0; i < g.nr; i++) {
                double pp = nd->p[s][i][i];
                for (int k = 0; k < ZMP_NM; k++)
                    for (int q = 0; q < g.nr; q++)
                        pp -= nd->l[s][i][k] * nd->c[k][q] * nd->p[s][q][i];
                printf("%s%.5f", i ? ", " : " ", sqrt(pp));
            }
            printf(" |\n");
        } else {
            printf(" | |\n");
        }
    }
    printf("\nKept variance: the largest share of its no-sensor variance (%d samples "
           "of process noise) that a combination of states keeps; a set above %.2f "
           "at any node is refused (ZMP_E_UNOBSERVABLE); a refused set's figure is "
           "the one at the node where it failed.\n",
           ZMP_OBSERVER_HORIZON_STEPS, ZMP_OBSERVER_MAX_RETAINED);
    zmp_observer_free(&g);
    for (int k = 0; k < 4; k++)
        zmp_observer_free(&gn[k]);
    return 0;
}

static void usage(FILE *f)
{
    fprintf(f, "usage: observer-eval sets [--vehicle FILE]\n"
               "       observer-eval report [--seeds N] [--vehicle FILE]\n"
               "       observer-eval false-alarms [--hours H] [--check] [--vehicle FILE]\n"
               "The observer per sensor set with data-sheet noise and bias "
               "(docs/observer.md).\n");
}

int main(int argc, char **argv)
{
    const char *vfile = "vehicles/gmc2500-1989.ini";
    int seeds = 5, check = 0;
    double hours = 1.0;
    zmp_vehicle v;
    zmp_error err;

    if (argc < 2 || strcmp(argv[1], "--help") == 0) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    for (int i = 2; i < argc; i++) {
        char *end = NULL;
        if (strcmp(argv[i], "--seeds") == 0 && i + 1 < argc) {
            long n = strtol(argv[++i], &end, 10);
            if (*end || n < 1 || n > 1000) {
                fprintf(stderr, "observer-eval: --seeds: want 1..1000\n");
                return 2;
            }
            seeds = (int)n;
        } else if (strcmp(argv[i], "--hours") == 0 && i + 1 < argc) {
            hours = strtod(argv[++i], &end);
            if (*end || !(hours > 0.0 && hours <= 1000.0)) {
                fprintf(stderr, "observer-eval: --hours: want a number in (0, 1000]\n");
                return 2;
            }
        } else if (strcmp(argv[i], "--vehicle") == 0 && i + 1 < argc) {
            vfile = argv[++i];
        } else if (strcmp(argv[i], "--check") == 0) {
            check = 1;
        } else {
            usage(stderr);
            return 2;
        }
    }
    if (zmp_vehicle_load(vfile, &v, &err) != ZMP_OK) {
        fprintf(stderr, "observer-eval: %s\n", err.message);
        return 2;
    }
    if (strcmp(argv[1], "sets") == 0)
        return sets(&v);
    if (strcmp(argv[1], "report") == 0)
        return report(&v, seeds);
    if (strcmp(argv[1], "false-alarms") == 0)
        return false_alarms(&v, hours, check);
    usage(stderr);
    return 2;
}
