/*
 * zmp_sweep_cmd.c - `zmp sweep`: the minimum preview over amplitude x
 * frequency x speed grids, the cells shared among threads on every core.
 */
#define _GNU_SOURCE
#include "zmp_scenario_opts.h"

#include <getopt.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

/* ---- sweep -------------------------------------------------------------- */
#define SWEEP_MAX_JOBS 256

static void sweep_help(FILE *f)
{
    fprintf(
        f, "usage: zmp sweep --vehicle FILE --maneuver 1|2|fishhook|sine-dwell --amplitude LIST\n"
           "                 [--frequency LIST] [--speed LIST] [--jobs N] [--format csv|json]\n"
           "                 [--method linear|bisect] [--max-preview S] [--correction-duration S]\n"
           "                 [...]\n"
           "\n"
           "Minimum preview (section 4): for each cell, the smallest preview on a 0.01 s\n"
           "lattice for which the corrected manoeuvre keeps |normalised current yZMP|\n"
           "below 0.98.  Maneuver 1 and 2: the evasive input of Eq. (26) with correction\n"
           "#1 or #2; fishhook (NHTSA: ramp at 720 deg/s of handwheel over a 17:1 ratio,\n"
           "0.25 s dwell, 3 s counter-steer) and sine-dwell (FMVSS 126: 0.7 Hz, 0.5 s dwell)\n"
           "with correction #1, over their amplitude x speed grids.  Amplitudes are\n"
           "road-wheel degrees.  LIST is A:B:STEP (inclusive) or a,b,c.  Status per cell: found,\n"
           "no_rollover (the uncorrected manoeuvre never reaches 1) or not_preventable\n"
           "(no preview up to --max-preview suffices).  At most 4096 values per LIST\n"
           "and 1000000 cells in all.\n"
           "CSV columns: maneuver,speed_mps,bank_deg,amplitude_deg,frequency_hz,\n"
           "             min_preview_s,status,peak_uncorrected,peak_at_min_preview\n"
           "\n"
           "  --frequency LIST   Hz; required for 1 and 2; sine-dwell: the sine (default 0.7);\n"
           "                     fishhook: only the correction's length 1/(2f) (default 0.55)\n"
           "  --speed LIST       speeds, m/s (default 26.8)\n"
           "  --correction-duration S  length of each correction (default 1/(2f))\n"
           "  --jobs N           threads, 1..256 (default: every core)\n"
           "  --method M         linear: the paper's scan (default); bisect: same lattice\n"
           "                     (maneuvers 1 and 2; the standard tests always scan)\n"
           "  --max-preview S    largest preview tried (default 1.5)\n");
    /* Two strings: C11 promises 4095 characters to a literal. */
    fprintf(f, MPC_HELP
            "                     the cell's value is then the fewest MPC horizon steps\n"
            "                     (0.02 s each, up to 0.8 s) that keep the peak below 0.98,\n"
            "                     in s; the maneuver column reads e.g. 1:mpc.  With\n"
            "                     --strategy brake the cell's value is the smallest preview\n"
            "                     for braking (a linear scan of full simulations at the\n"
            "                     falling speed), the maneuver column reads 1:brake and a\n"
            "                     last column speed_lost_mps gives U0 - U(t_end) at it.\n"
            "                     With --strategy brake+steer the value is the fewest\n"
            "                     horizon steps as for mpc (the maneuver column 1:brake+steer)\n"
            "                     and the run at that horizon adds speed_lost_mps,\n"
            "                     brake_peak_n (the largest force on either wheel) and\n"
            "                     t_brake_s (the time braking)\n" COMMON_HELP "\n"
            "examples:\n"
            "  zmp sweep --vehicle vehicles/gmc2500-1989.ini --maneuver 1 --amplitude -8.5 \\\n"
            "            --frequency 0.55\n"
            "  zmp sweep --vehicle vehicles/gmc2500-1989.ini --maneuver 1 \\\n"
            "            --amplitude -24:-2:1 --frequency 0.15:1.2:0.025 > fig8.csv\n"
            "  # the preview a truck needs to pass the fishhook at 50 mph\n"
            "  zmp sweep --vehicle vehicles/gmc2500-1989.ini --maneuver fishhook --speed 22.35 \\\n"
            "            --amplitude=-12:-2:1\n"
            "  # the MPC's horizon with and without the brake, on a slice of the paper's grid\n"
            "  zmp sweep --vehicle vehicles/gmc2500-1989.ini --maneuver 1 --amplitude=-12:-4:4 \\\n"
            "            --frequency 0.35:0.75:0.2 --dt 0.01 --strategy brake+steer\n");
}

typedef struct sweep_job {
    const zmp_vehicle *v;
    const cli_scen_opts *so;
    zmp_search_config sc;
    const zmp_mpc_config *mpc;     /* --strategy mpc, brake+steer: the MPC horizon search */
    const zmp_guard_config *brake; /* the brake actuator (brake, brake+steer) */
    zmp_strategy strategy;         /* MPC, BRAKE, BRAKE_STEER or NONE (the maneuver's) */
    int hold;                      /* --mpc-driver held */
    zmp_sim_summary *at;           /* brake, brake+steer: the run at the minimum */
    const cli_list *amps, *freqs, *speeds;
    zmp_search_result *res;
    int *err;
    long total;
    atomic_long next;
    atomic_long done;
} sweep_job;

static void *sweep_worker(void *arg)
{
    sweep_job *j = arg;
    /* A worker without its context still takes cells, as failures: the
     * sweep then reports them and its progress reaches the end. */
    zmp_search_ctx *ctx = malloc(zmp_search_size());
    zmp_scenario s;
    int speed_ready = -1;
    const long per_speed = (long)j->amps->n * j->freqs->n;
    for (;;) {
        const long i = atomic_fetch_add(&j->next, 1);
        if (i >= j->total)
            break;
        const int si = (int)(i / per_speed);
        const int ai = (int)(i % per_speed / j->freqs->n);
        const int fi = (int)(i % j->freqs->n);
        int rc = ctx ? ZMP_OK : ZMP_E_NOMEM;
        if (rc == ZMP_OK && si != speed_ready) {
            cli_scen_build("sweep", j->so, j->speeds->v[si], &s);
            rc = zmp_search_init(ctx, j->v, &s, &j->sc);
            speed_ready = rc == ZMP_OK ? si : -1;
        }
        if (rc == ZMP_OK && j->strategy != ZMP_STRATEGY_NONE) {
            zmp_sim_config c;
            cli_alt_sim_config(&s, &j->sc, j->amps->v[ai], j->freqs->v[fi], j->strategy, j->mpc,
                               j->brake, &c);
            c.mpc_hold_driver = j->hold;
            if (j->strategy == ZMP_STRATEGY_BRAKE)
                rc = zmp_search_brake_cell(j->v, &c, &j->sc, &j->res[i], &j->at[i]);
            else
                rc = zmp_search_horizon_cell(j->v, &c, j->sc.accept, &j->res[i], &j->at[i]);
        } else if (rc == ZMP_OK) {
            rc = zmp_search_cell(ctx, j->amps->v[ai] * CLI_DEG, j->freqs->v[fi], &j->res[i]);
        }
        j->err[i] = rc;
        atomic_fetch_add(&j->done, 1);
    }
    free(ctx);
    return NULL;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* The cells in order, CSV or JSON; 1 if any cell failed (named on stderr). */
static int sweep_write(const sweep_job *j, const char *man, double bank_deg, int json)
{
    int failed = 0;
    const int bs = j->strategy == ZMP_STRATEGY_BRAKE_STEER, brakes = cli_brakes(j->strategy);
    const char *tag = j->strategy == ZMP_STRATEGY_NONE ? "" : zmp_strategy_name(j->strategy);
    if (json)
        printf("[\n");
    else
        printf("maneuver,speed_mps,bank_deg,amplitude_deg,frequency_hz,min_preview_s,status,"
               "peak_uncorrected,peak_at_min_preview%s%s\n",
               brakes ? ",speed_lost_mps" : "", bs ? ",brake_peak_n,t_brake_s" : "");
    for (long i = 0; i < j->total; i++) {
        const long per_speed = (long)j->amps->n * j->freqs->n;
        const double U = j->speeds->v[i / per_speed];
        const double A = j->amps->v[i % per_speed / j->freqs->n], F = j->freqs->v[i % j->freqs->n];
        if (j->err[i]) {
            fprintf(stderr, "zmp sweep: cell (%g m/s, %g deg, %g Hz): %s\n", U, A, F,
                    zmp_strerror(j->err[i]));
            failed = 1;
            continue;
        }
        const zmp_search_result *res = &j->res[i];
        const int found = res->status == ZMP_SEARCH_FOUND;
        if (json) {
            printf("  {\"maneuver\": \"%s%s%s\", \"speed_mps\": %.10g, \"bank_deg\": %.10g, "
                   "\"amplitude_deg\": %.10g, \"frequency_hz\": %.10g, ",
                   man, *tag ? ":" : "", tag, U, bank_deg, A, F);
            if (found)
                printf("\"min_preview_s\": %.2f, ", res->min_preview);
            else
                printf("\"min_preview_s\": null, ");
            printf("\"status\": \"%s\", \"peak_uncorrected\": %.6f, ",
                   cli_search_status_name(res->status), res->peak_uncorrected);
            if (found)
                printf("\"peak_at_min_preview\": %.6f", res->peak_at_min_preview);
            else
                printf("\"peak_at_min_preview\": null");
            if (brakes && found)
                printf(", \"speed_lost_mps\": %.6f", j->at[i].speed_lost);
            else if (brakes)
                printf(", \"speed_lost_mps\": null");
            if (bs && found)
                printf(", \"brake_peak_n\": %.3f, \"t_brake_s\": %.3f", j->at[i].brake_peak,
                       j->at[i].t_brake);
            else if (bs)
                printf(", \"brake_peak_n\": null, \"t_brake_s\": null");
            printf("}");
            printf("%s\n", i + 1 < j->total ? "," : "");
        } else {
            printf("%s%s%s,%.10g,%.10g,%.10g,%.10g,", man, *tag ? ":" : "", tag, U, bank_deg, A, F);
            if (found)
                printf("%.2f", res->min_preview);
            printf(",%s,%.6f,", cli_search_status_name(res->status), res->peak_uncorrected);
            if (found)
                printf("%.6f", res->peak_at_min_preview);
            if (brakes)
                printf(found ? ",%.6f" : ",", j->at[i].speed_lost);
            if (bs && found)
                printf(",%.3f,%.3f", j->at[i].brake_peak, j->at[i].t_brake);
            else if (bs)
                printf(",,");
            printf("\n");
        }
    }
    if (json)
        printf("]\n");
    return failed;
}

int cmd_sweep(int argc, char **argv)
{
    static const struct option opts[] = { COMMON_OPTS,
                                          MANEUVER_OPTS,
                                          { "jobs", required_argument, 0, OPT_JOBS },
                                          { "format", required_argument, 0, OPT_FORMAT },
                                          { "method", required_argument, 0, OPT_METHOD },
                                          { "max-preview", required_argument, 0, OPT_MAXPREV },
                                          { "correction-duration", required_argument, 0,
                                            OPT_CORRDUR },
                                          MPC_OPTS,
                                          { 0, 0, 0, 0 } };
    cli_scen_opts so;
    cli_scen_defaults(&so);
    const char *man = NULL, *format = "csv", *amp_s = NULL, *freq_s = NULL, *speed_s = NULL;
    const long cores = sysconf(_SC_NPROCESSORS_ONLN);
    int jobs = cores < 1 ? 1 : cores > SWEEP_MAX_JOBS ? SWEEP_MAX_JOBS : (int)cores;
    zmp_strategy alt = ZMP_STRATEGY_NONE; /* --strategy mpc, brake or brake+steer */
    int o, r, hold = 0;
    zmp_search_config sc;
    zmp_search_config_default(&sc);
    zmp_mpc_config mc;
    zmp_mpc_config_default(&mc);
    zmp_guard_config bc; /* the brake actuator */
    zmp_guard_config_default(&bc);
    optind = 1;
    while ((o = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        if (o == OPT_SPEED) {
            speed_s = optarg;
            continue;
        }
        if ((r = cli_scen_opt("sweep", o, &so)) == 2 ||
            (!r && (r = cli_mpc_opt("sweep", o, &alt, &mc, &bc, &hold)) == 2))
            return 2;
        if (r)
            continue;
        switch (o) {
        case OPT_MANEUVER: man = optarg; break;
        case OPT_AMPLITUDE: amp_s = optarg; break;
        case OPT_FREQUENCY: freq_s = optarg; break;
        case OPT_JOBS:
            if (cli_int_in("sweep", "--jobs", optarg, 1, SWEEP_MAX_JOBS, &jobs))
                return 2;
            break;
        case OPT_CORRDUR:
            if (cli_number("sweep", "--correction-duration", optarg, &sc.correction_duration))
                return 2;
            if (!(sc.correction_duration >= 0.0))
                return cli_usage_error("sweep", "--correction-duration must be >= 0");
            break;
        case OPT_FORMAT: format = optarg; break;
        case OPT_METHOD:
            if (!strcmp(optarg, "linear"))
                sc.method = ZMP_SEARCH_LINEAR;
            else if (!strcmp(optarg, "bisect"))
                sc.method = ZMP_SEARCH_BISECT;
            else
                return cli_usage_error("sweep", "--method is linear or bisect");
            break;
        case 'h': sweep_help(stdout); return 0;
        default: return cli_usage_error("sweep", "bad option");
        }
    }
    if (cli_search_maneuver("sweep", man, &sc) || cli_brake_check("sweep", alt, &mc, &bc, hold))
        return 2;
    const int use_mpc = alt == ZMP_STRATEGY_MPC || alt == ZMP_STRATEGY_BRAKE_STEER;
    if (!freq_s)
        freq_s = cli_default_frequency(&sc);
    if (!amp_s || !freq_s)
        return cli_usage_error("sweep", "--amplitude and --frequency are required");
    sc.preview_max = so.max_preview;
    const int json = !strcmp(format, "json");
    if (!json && strcmp(format, "csv"))
        return cli_usage_error("sweep", "--format is csv or json");
    static cli_list amps, freqs, speeds;
    if (cli_list_parse("sweep", "--amplitude", amp_s, &amps) ||
        cli_list_parse("sweep", "--frequency", freq_s, &freqs) ||
        cli_list_parse("sweep", "--speed", speed_s ? speed_s : "26.8", &speeds))
        return 2;
    const long cells = (long)amps.n * freqs.n * speeds.n;
    if (cells > CLI_MAX_CELLS)
        return cli_usage_error("sweep",
                               "%ld cells (--amplitude x --frequency x --speed), more "
                               "than %d",
                               cells, CLI_MAX_CELLS);
    for (int i = 0; i < freqs.n; i++)
        if (!(freqs.v[i] > 0.0))
            return cli_usage_error("sweep", "--frequency values must be positive");
    for (int i = 0; i < speeds.n; i++)
        if (!(speeds.v[i] > 0.0))
            return cli_usage_error("sweep", "--speed values must be positive");
    zmp_vehicle v;
    if (cli_vehicle("sweep", so.vehicle, &v))
        return 1;
    zmp_scenario probe;
    if (cli_scen_build("sweep", &so, speeds.v[0], &probe))
        return 2;

    sweep_job j;
    memset(&j, 0, sizeof j);
    j.v = &v;
    j.so = &so;
    j.sc = sc;
    j.mpc = use_mpc ? &mc : NULL;
    j.brake = &bc;
    j.strategy = alt;
    j.hold = hold;
    j.amps = &amps;
    j.freqs = &freqs;
    j.speeds = &speeds;
    j.total = (long)amps.n * freqs.n * speeds.n;
    j.res = calloc((size_t)j.total, sizeof *j.res);
    j.err = calloc((size_t)j.total, sizeof *j.err);
    j.at = calloc((size_t)j.total, sizeof *j.at);
    if (!j.res || !j.err || !j.at) {
        free(j.res);
        free(j.err);
        free(j.at);
        return cli_error("sweep", "out of memory");
    }
    atomic_init(&j.next, 0);
    atomic_init(&j.done, 0);
    if (jobs > j.total)
        jobs = (int)j.total;
    if (use_mpc && jobs > ZMP_MPC_SLOTS)
        jobs = ZMP_MPC_SLOTS; /* one generated solver per thread */
    pthread_t th[SWEEP_MAX_JOBS];
    const double t0 = now_s();
    int started = 0;
    for (int i = 0; i < jobs; i++)
        if (pthread_create(&th[started], NULL, sweep_worker, &j) == 0)
            started++;
    if (started == 0)
        sweep_worker(&j);
    const int tty = isatty(2);
    while (tty && atomic_load(&j.done) < j.total) {
        const long d = atomic_load(&j.done);
        const int w = 40, fill = (int)(w * d / j.total);
        fprintf(stderr, "\r[%.*s%*s] %ld/%ld cells", fill,
                "########################################", w - fill, "", d, j.total);
        struct timespec ts = { 0, 100000000 };
        nanosleep(&ts, NULL);
    }
    for (int i = 0; i < started; i++)
        pthread_join(th[i], NULL);
    const double wall = now_s() - t0;
    if (tty)
        fprintf(stderr, "\r%*s\r", 70, "");

    const int failed = sweep_write(&j, man, so.bank_deg, json);
    fprintf(stderr, "zmp sweep: %ld cells in %.3f s on %d threads (%.0f cells/s)\n", j.total, wall,
            started ? started : 1, j.total / wall);
    free(j.res);
    free(j.err);
    free(j.at);
    return failed;
}
