/*
 * zmp_sim_cmd.c - `zmp sim`: one manoeuvre or one input series, per
 * sample or summarised, its minimum preview or its peaks.
 */
#define _GNU_SOURCE
#include "zmp_scenario_opts.h"

#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- sim -------------------------------------------------------------- */

static void sim_help(FILE *f)
{
    fprintf(f, "usage: zmp sim --vehicle FILE --maneuver none|1|2|fishhook|sine-dwell\n"
               "               [--amplitude DEG] [--frequency HZ] [--preview S] [--no-correction]\n"
               "               [--correction-duration S] [--every N] [--format csv|summary] [...]\n"
               "       zmp sim --vehicle FILE --input SERIES.csv [--strategy S] [--preview S]\n"
               "               [--correction-duration S] [--counter-amplitude DEG] [--latch 0|1]\n"
               "               [--format csv|summary|min-preview|peaks] [--max-preview S]\n"
               "\n"
               "Simulate one manoeuvre on the linear model (exact zero-order hold) with the\n"
               "guard in the loop.  Maneuver 1 and 2: the driver's evasive input of Eq. (26)\n"
               "with correction #1 (Eq. 27) or #2 (Eq. 28); fishhook and sine-dwell: the NHTSA\n"
               "and FMVSS 126 inputs with correction #1; none: no steering at all.\n"
               "CSV columns: t_s,steer_rad,yzmp_now,yzmp_preview,state (yZMP normalised by\n"
               "T_r/2; state DRIVER, RETURNING, COUNTERING or HOLD; MPC, BRAKING...); with\n"
               "brake and brake+steer also speed_mps,brake_force_n,brake_side (the force's\n"
               "magnitude; side +1 the front wheel at +y of the model, the left one on zmp's\n"
               "bus, -1 the other, 0 none).  A summary goes to stderr.\n"
               "\n"
               "  --amplitude DEG    road-wheel amplitude A (default -8.5: toward the slope)\n"
               "  --frequency HZ     steering frequency f (default 0.55; sine-dwell 0.7)\n"
               "  --preview S        preview horizon T (default 0.33)\n"
               "  --no-correction    driver only (the paper's Fig. 6b)\n"
               "  --no-second-correction  maneuver 2 without Eq. (28b) (the paper's Fig. 12b)\n"
               "  --correction-duration S  length of each correction (default 1/(2f))\n"
               "  --every N          print every Nth sample (default 1)\n" MPC_HELP
               "                     (its horizon is --preview, in steps of 0.02 s)\n"
               "\n");
    /* Two strings: C11 promises 4095 characters to a literal. */
    fprintf(
        f,
        "  --input FILE       play a sampled series instead of a manoeuvre: CSV header\n"
        "                     t_s,steer_rad,speed_mps,bank_rad, SI, from t = 0 at one\n"
        "                     period (zmptools.script, zmp-plant --trace; docs/scenarios.md).\n"
        "                     The model follows the speed; the period is the file's.\n"
        "  --strategy S       with --input also return (default), counter, counter-only, none\n"
        "  --counter-amplitude DEG  with --input: |A| of correction #2 (default 0: mirror\n"
        "                     the steering at the trigger, as zmpd)\n"
        "  --latch 0|1        with --input: 1 holds rest after the corrections (default,\n"
        "                     the paper's analysis); 0 hands back to the driver (zmpd's)\n"
        "                     --correction-duration defaults to 1/(2 x 0.55 Hz) there\n"
        "  --format min-preview  with --input: the smallest preview on the 0.01 s lattice\n"
        "                     that keeps |yZMP| below 0.98 with the model at each\n"
        "                     sample's speed (section 4 asked of the series); CSV\n"
        "                     min_preview_s,status,peak_uncorrected,peak_at_min_preview,\n"
        "                     simulations.  A driver model's steering plays open loop.\n"
        "  --format peaks     with --input: preview_s,peak_now for every preview on the\n"
        "                     lattice (the paper's Fig. 5 for the series)\n"
        "  --max-preview S    the lattice's end for min-preview and peaks (default "
        "1.5)\n" COMMON_HELP "\n"
        "examples:\n"
        "  zmp sim --vehicle vehicles/gmc2500-1989.ini --maneuver 1 --amplitude -8.5 \\\n"
        "          --frequency 0.55 --preview 0.33 > fig6a.csv\n"
        "  zmp sim --vehicle vehicles/gmc2500-1989.ini --maneuver 1 --no-correction > fig6b.csv\n"
        "  zmp sim --vehicle vehicles/gmc2500-1989.ini --maneuver 1 --strategy brake+steer \\\n"
        "          --preview 0.2 --dt 0.01 --format summary\n"
        "  zmp-script scenarios/braking-lane-change.toml -o brake.csv\n"
        "  zmp sim --vehicle vehicles/gmc2500-1989.ini --input brake.csv --preview 0.4 \\\n"
        "          --latch 0 --correction-duration 0.5 --format summary\n"
        "  zmp sim --vehicle vehicles/gmc2500-1989.ini --input brake.csv --latch 0 \\\n"
        "          --correction-duration 0.5 --format min-preview\n");
}

typedef struct sim_out {
    FILE *f;
    int every;
    long k;
    int brake; /* strategies brake and brake+steer: the speed and the brake too */
} sim_out;

static int sim_sink(void *ctx, const zmp_sim_sample *s)
{
    sim_out *o = ctx;
    if (!o->f || o->k++ % o->every != 0)
        return 0;
    fprintf(o->f, "%.6f,%.9g,%.9g,%.9g,%s", s->t, s->steer, s->yzmp_now, s->yzmp_preview,
            cli_guard_state_name(s->state));
    if (o->brake)
        fprintf(o->f, ",%.9g,%.9g,%d", s->speed, s->brake_force, s->brake_side);
    fprintf(o->f, "\n");
    return 0;
}

static void sim_header(const sim_out *o)
{
    if (o->f)
        fprintf(o->f, "t_s,steer_rad,yzmp_now,yzmp_preview,state%s\n",
                o->brake ? ",speed_mps,brake_force_n,brake_side" : "");
}

/* The library's one table of names; with --input only the steering
 * strategies that need no state (mpc, brake and brake+steer are the
 * alternative strategies of cli_mpc_opt). */
static int parse_strategy(const char *s, zmp_strategy *out)
{
    zmp_strategy st;
    if (zmp_strategy_parse(s, &st) != ZMP_OK || st > ZMP_STRATEGY_COUNTER_ONLY)
        return -1;
    *out = st;
    return 0;
}

static void sim_summary_print(FILE *sf, const zmp_sim_summary *s, zmp_strategy strategy)
{
    fprintf(sf, "peak |yZMP| %.4f at t = %.3f s (max %+.4f, min %+.4f); ", s->peak_now, s->t_peak,
            s->peak_pos, s->peak_neg);
    if (s->t_trigger >= 0.0)
        fprintf(sf, "correction triggered at t = %.3f s; ", s->t_trigger);
    else
        fprintf(sf, "no correction; ");
    if (s->t_lift >= 0.0)
        fprintf(sf, "wheel lift at t = %.3f s\n", s->t_lift);
    else
        fprintf(sf, "no wheel lift\n");
    fprintf(sf, "steering against the driver's: RMS %.4f deg, peak %.4f deg, %.3f s overridden",
            s->dev_rms / CLI_DEG, s->dev_peak / CLI_DEG, s->t_override);
    if (strategy == ZMP_STRATEGY_MPC || strategy == ZMP_STRATEGY_BRAKE_STEER)
        fprintf(sf, "; MPC: %d QPs, %d fallbacks, at most %d iterations", s->mpc_solves,
                s->mpc_fallbacks, s->mpc_iter_max);
    if (strategy == ZMP_STRATEGY_BRAKE || strategy == ZMP_STRATEGY_BRAKE_STEER)
        fprintf(sf, "; braking %.3f s, peak force %.0f N, speed lost %.3f m/s", s->t_brake,
                s->brake_peak, s->speed_lost);
    fprintf(sf, "\n");
}

/* The options of a series run that a manoeuvre run does not take. */
typedef struct series_opts {
    const char *path;
    zmp_strategy strategy;
    double counter_amp_deg;
    int latch;
} series_opts;

/* What a series run prints. */
typedef enum series_format { FMT_CSV, FMT_SUMMARY, FMT_MIN_PREVIEW, FMT_PEAKS } series_format;

/* The minimum-preview search over the series, or its peak per preview. */
static int series_search(const zmp_vehicle *v, const zmp_series_config *c, const zmp_input *in,
                         long n, double max_preview, series_format fmt)
{
    zmp_search_config sc;
    zmp_search_config_default(&sc);
    sc.preview_max = max_preview;
    if (fmt == FMT_PEAKS) {
        double peaks[ZMP_SIM_MAX_PREVIEWS];
        const int np = (int)lround(max_preview / sc.preview_step) + 1;
        const int rc = zmp_search_series_peaks(v, c, in, n, sc.preview_step, peaks, np);
        if (rc)
            return cli_error("sim", "%s", zmp_strerror(rc));
        printf("preview_s,peak_now\n");
        for (int p = 0; p < np; p++)
            printf("%.2f,%.6f\n", p * sc.preview_step, peaks[p]);
        return 0;
    }
    zmp_search_result r;
    const int rc = zmp_search_series(v, c, in, n, &sc, &r);
    if (rc)
        return cli_error("sim", "%s", zmp_strerror(rc));
    printf("min_preview_s,status,peak_uncorrected,peak_at_min_preview,simulations\n");
    if (r.status == ZMP_SEARCH_FOUND)
        printf("%.2f", r.min_preview);
    printf(",%s,%.6f,", cli_search_status_name(r.status), r.peak_uncorrected);
    if (r.status == ZMP_SEARCH_FOUND)
        printf("%.6f", r.peak_at_min_preview);
    printf(",%d\n", r.simulations);
    return 0;
}

/* alt: MPC (mc), BRAKE (brake's actuator) or BRAKE_STEER (both), NONE for
 * io's strategy */
static int sim_series(const cli_scen_opts *so, const series_opts *io, double preview, double corr,
                      double dt_opt, series_format fmt, int every, zmp_strategy alt,
                      const zmp_mpc_config *mc, int hold_driver, const zmp_guard_config *brake)
{
    zmp_series_config c;
    zmp_series_config_default(&c);
    c.kind = cli_model_kind(so->lag, so->rigid);
    c.initial = so->initial;
    c.preview = preview;
    c.guard.strategy = io->strategy;
    c.guard.counter_amplitude = io->counter_amp_deg * CLI_DEG;
    if (corr > 0.0)
        c.guard.duration = corr;
    c.guard.latch = io->latch;
    if (alt != ZMP_STRATEGY_NONE && io->strategy != ZMP_STRATEGY_NONE) {
        c.guard.strategy = alt;
        if (alt != ZMP_STRATEGY_BRAKE) {
            c.mpc = mc;
            c.mpc_hold_driver = hold_driver;
        }
        if (alt == ZMP_STRATEGY_BRAKE) /* its hysteresis */
            c.guard.warn = brake->warn / brake->threshold * c.guard.threshold;
        if (alt != ZMP_STRATEGY_MPC) {
            c.guard.brake_force_max = brake->brake_force_max;
            c.guard.brake_tau = brake->brake_tau;
            c.guard.brake_duration = brake->brake_duration;
        }
    }
    zmp_vehicle v;
    if (cli_vehicle("sim", so->vehicle, &v))
        return 1;
    char err[512];
    zmp_input *in = NULL;
    long n = 0;
    if (cli_input_read(io->path, &in, &n, &c.dt, err, sizeof err)) {
        fprintf(stderr, "zmp sim: %s\n", err);
        return 2;
    }
    if (dt_opt > 0.0 && fabs(dt_opt - c.dt) > CLI_INPUT_TIME_TOL) {
        free(in);
        return cli_usage_error("sim", "--dt %g differs from the series' period %g s", dt_opt, c.dt);
    }
    if (fmt == FMT_MIN_PREVIEW || fmt == FMT_PEAKS) {
        const int rc = series_search(&v, &c, in, n, so->max_preview, fmt);
        free(in);
        return rc;
    }
    const int csv = fmt == FMT_CSV;
    sim_out out = { csv ? stdout : NULL, every, 0, cli_brakes(c.guard.strategy) };
    sim_header(&out);
    zmp_sim_summary s;
    const int rc = zmp_simulate_series(&v, &c, in, n, sim_sink, &out, &s);
    free(in);
    if (rc)
        return cli_error("sim", "%s", zmp_strerror(rc));
    sim_summary_print(csv ? stderr : stdout, &s, c.guard.strategy);
    return 0;
}

int cmd_sim(int argc, char **argv)
{
    static const struct option opts[] = {
        COMMON_OPTS,
        MANEUVER_OPTS,
        { "preview", required_argument, 0, OPT_PREVIEW },
        { "no-correction", no_argument, 0, OPT_NOCORR },
        { "no-second-correction", no_argument, 0, OPT_NOSECOND },
        { "correction-duration", required_argument, 0, OPT_CORRDUR },
        { "every", required_argument, 0, OPT_EVERY },
        { "format", required_argument, 0, OPT_FORMAT },
        MPC_OPTS,
        { "input", required_argument, 0, OPT_INPUT },
        { "counter-amplitude", required_argument, 0, OPT_COUNTER_AMP },
        { "latch", required_argument, 0, OPT_LATCH },
        { "max-preview", required_argument, 0, OPT_MAXPREV },
        { 0, 0, 0, 0 }
    };
    cli_scen_opts so;
    cli_scen_defaults(&so);
    series_opts io = { NULL, ZMP_STRATEGY_RETURN, 0.0, 1 };
    int manoeuvre_opt = 0, series_opt = 0, dt_given = 0;
    const char *man = NULL, *format = "csv";
    double amp = NAN, freq = NAN, preview = 0.33, corr = 0.0;
    int nocorr = 0, nosecond = 0, every = 1, hold_driver = 0, o, r;
    zmp_strategy alt = ZMP_STRATEGY_NONE; /* --strategy mpc, brake or brake+steer */
    zmp_mpc_config mc;
    zmp_mpc_config_default(&mc);
    zmp_guard_config bc; /* the brake actuator */
    zmp_guard_config_default(&bc);
    optind = 1;
    while ((o = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        manoeuvre_opt |= o == OPT_SPEED || o == OPT_BANK || o == OPT_DURATION ||
                         o == OPT_AMPLITUDE || o == OPT_FREQUENCY || o == OPT_NOSECOND;
        series_opt |= o == OPT_MAXPREV;
        dt_given |= o == OPT_DT;
        if ((r = cli_scen_opt("sim", o, &so)) == 2 ||
            (!r && o != OPT_STRATEGY &&
             (r = cli_mpc_opt("sim", o, &alt, &mc, &bc, &hold_driver)) == 2))
            return 2;
        if (r)
            continue;
        switch (o) {
        case OPT_INPUT: io.path = optarg; break;
        case OPT_STRATEGY: {
            zmp_strategy st;
            if (zmp_strategy_parse(optarg, &st) == ZMP_OK && cli_alt_strategy(st)) {
                if (cli_mpc_opt("sim", o, &alt, &mc, &bc, &hold_driver) == 2)
                    return 2;
                break;
            }
            series_opt = 1;
            if (parse_strategy(optarg, &io.strategy))
                return cli_usage_error("sim", "--strategy is mpc, brake or brake+steer, or with "
                                              "--input none, return, counter or counter-only");
            break;
        }
        case OPT_COUNTER_AMP:
            series_opt = 1;
            if (cli_number("sim", "--counter-amplitude", optarg, &io.counter_amp_deg))
                return 2;
            if (!(io.counter_amp_deg >= 0.0 && io.counter_amp_deg <= 45.0))
                return cli_usage_error("sim", "--counter-amplitude is 0..45 degrees");
            break;
        case OPT_LATCH:
            series_opt = 1;
            if (cli_int("sim", "--latch", optarg, &io.latch) || (io.latch != 0 && io.latch != 1))
                return cli_usage_error("sim", "--latch is 0 or 1");
            break;
        case OPT_MANEUVER: man = optarg; break;
        case OPT_AMPLITUDE:
            if (cli_number("sim", "--amplitude", optarg, &amp))
                return 2;
            break;
        case OPT_FREQUENCY:
            if (cli_number("sim", "--frequency", optarg, &freq))
                return 2;
            break;
        case OPT_PREVIEW:
            if (cli_number("sim", "--preview", optarg, &preview))
                return 2;
            break;
        case OPT_CORRDUR:
            if (cli_number("sim", "--correction-duration", optarg, &corr))
                return 2;
            break;
        case OPT_EVERY:
            if (cli_int_in("sim", "--every", optarg, 1, 1000000, &every))
                return 2;
            break;
        case OPT_NOCORR: nocorr = 1; break;
        case OPT_NOSECOND: nosecond = 1; break;
        case OPT_FORMAT: format = optarg; break;
        case 'h': sim_help(stdout); return 0;
        default: return cli_usage_error("sim", "bad option");
        }
    }
    /* brake+steer is the MPC and the brake actuator at once */
    const int use_mpc = alt == ZMP_STRATEGY_MPC || alt == ZMP_STRATEGY_BRAKE_STEER;
    if (cli_brake_check("sim", alt, &mc, &bc, hold_driver))
        return 2;
    if (io.path) {
        if (man || manoeuvre_opt)
            return cli_usage_error("sim", "--input takes its steering, speed and bank from "
                                          "the file: no --maneuver, --amplitude, --frequency, "
                                          "--speed, --bank, --duration or --no-second-correction");
        if (nocorr)
            io.strategy = ZMP_STRATEGY_NONE;
        if (!(preview >= 0.0) || corr < 0.0)
            return cli_usage_error("sim", "--preview and --correction-duration must be >= 0");
        static const char *const fmts[] = { "csv", "summary", "min-preview", "peaks" };
        int fmt = -1;
        for (int i = 0; i < 4; i++)
            if (!strcmp(format, fmts[i]))
                fmt = i;
        if (fmt < 0)
            return cli_usage_error("sim", "--format is csv, summary, min-preview or peaks");
        if (use_mpc && fmt >= FMT_MIN_PREVIEW)
            return cli_usage_error("sim",
                                   "--format %s searches the preview of corrections "
                                   "#1 and #2; the MPC's horizon: zmp sweep --strategy %s",
                                   format, zmp_strategy_name(alt));
        zmp_scenario lattice_check; /* --max-preview's range, as sweep and peaks */
        if (cli_scen_build("sim", &so, 1.0, &lattice_check))
            return 2;
        if (use_mpc && cli_mpc_horizon("sim", preview, &mc))
            return 2;
        return sim_series(&so, &io, preview, corr, dt_given ? so.dt : 0.0, (series_format)fmt,
                          every, alt, &mc, hold_driver, &bc);
    }
    if (series_opt)
        return cli_usage_error("sim", "--strategy, --counter-amplitude, --latch and "
                                      "--max-preview need --input");
    if (!man)
        return cli_usage_error("sim", "--maneuver is required (or --input FILE)");
    zmp_sim_config c;
    zmp_sim_config_default(&c);
    if (cli_scen_build("sim", &so, so.speed, &c.scn))
        return 2;
    zmp_profile_kind pk;
    c.strategy = ZMP_STRATEGY_RETURN;
    if (!strcmp(man, "none")) {
        pk = ZMP_PROFILE_NONE;
        c.strategy = ZMP_STRATEGY_NONE;
    } else if (!strcmp(man, "1")) {
        pk = ZMP_PROFILE_EVASIVE;
    } else if (!strcmp(man, "2")) {
        pk = ZMP_PROFILE_EVASIVE;
        c.strategy = ZMP_STRATEGY_COUNTER;
    } else if (!strcmp(man, "fishhook")) {
        pk = ZMP_PROFILE_FISHHOOK;
    } else if (!strcmp(man, "sine-dwell")) {
        pk = ZMP_PROFILE_SINE_DWELL;
    } else {
        return cli_usage_error("sim", "--maneuver is none, 1, 2, fishhook or sine-dwell");
    }
    zmp_profile_default(&c.driver, pk);
    if (!isnan(amp))
        c.driver.amplitude = amp * CLI_DEG;
    if (!isnan(freq)) {
        if (!(freq > 0.0))
            return cli_usage_error("sim", "--frequency must be positive");
        c.driver.frequency = freq;
    }
    if (nosecond) {
        if (c.strategy != ZMP_STRATEGY_COUNTER)
            return cli_usage_error("sim", "--no-second-correction needs --maneuver 2");
        c.strategy = ZMP_STRATEGY_COUNTER_ONLY;
    }
    if (nocorr)
        c.strategy = ZMP_STRATEGY_NONE;
    if (!(preview >= 0.0))
        return cli_usage_error("sim", "--preview must be >= 0");
    c.preview = preview;
    c.correction_duration = corr;
    if (use_mpc && !nocorr) {
        if (cli_mpc_horizon("sim", preview, &mc))
            return 2;
        c.mpc = &mc;
        c.mpc_hold_driver = hold_driver;
    }
    if (alt != ZMP_STRATEGY_NONE && !nocorr) {
        c.strategy = alt;
        c.brake_force_max = bc.brake_force_max;
        c.brake_tau = bc.brake_tau;
        c.brake_duration = bc.brake_duration;
    }
    const int csv = !strcmp(format, "csv");
    if (!csv && strcmp(format, "summary"))
        return cli_usage_error("sim", "--format is csv or summary");
    zmp_vehicle v;
    if (cli_vehicle("sim", so.vehicle, &v))
        return 1;
    sim_out out = { csv ? stdout : NULL, every, 0, cli_brakes(c.strategy) };
    sim_header(&out);
    zmp_sim_summary s;
    int rc = zmp_simulate(&v, &c, sim_sink, &out, &s);
    if (rc)
        return cli_error("sim", "%s", zmp_strerror(rc));
    sim_summary_print(csv ? stderr : stdout, &s, c.strategy);
    return 0;
}
