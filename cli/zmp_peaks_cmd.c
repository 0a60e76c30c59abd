/*
 * zmp_peaks_cmd.c - `zmp peaks`: the peak current yZMP of the corrected run
 * at every preview (the paper's Figs. 5 and 11).
 */
#define _GNU_SOURCE
#include "zmp_scenario_opts.h"

#include <getopt.h>
#include <math.h>
#include <stdlib.h>

/* ---- peaks -------------------------------------------------------------- */

static void peaks_help(FILE *f)
{
    fprintf(f,
            "usage: zmp peaks --vehicle FILE --maneuver 1|2|fishhook|sine-dwell --amplitude DEG\n"
            "                 [--frequency HZ]\n"
            "                 [--max-preview S] [...]\n"
            "\n"
            "Peak |normalised current yZMP| of the corrected run at every preview on the\n"
            "0.01 s lattice (the paper's Figs. 5 and 11).  CSV: preview_s,peak_now\n"
            "With --strategy the maneuver's correction is replaced, and each row is a full\n"
            "simulation: brake at every preview on the lattice; mpc and brake+steer at every\n"
            "horizon (steps of 0.02 s, up to --max-preview and 0.8 s), CSV horizon_s,peak_now.\n"
            "\n" MPC_HELP COMMON_HELP "\n"
            "example:\n"
            "  zmp peaks --vehicle vehicles/gmc2500-1989.ini --maneuver 1 --amplitude -8.5 \\\n"
            "            --frequency 0.55 --max-preview 0.6\n"
            "  zmp peaks --vehicle vehicles/gmc2500-1989.ini --maneuver 1 --amplitude -8.5 \\\n"
            "            --frequency 0.55 --strategy brake+steer --mpc-max-rate 5 --dt 0.01\n");
}

/* --strategy alt: the peak of a full simulation at each preview (brake) or
 * horizon (mpc, brake+steer) up to max_preview, printed only when all ran. */
static int peaks_simulated(const zmp_vehicle *v, const zmp_scenario *s, const zmp_search_config *sc,
                           double amp, double freq, zmp_strategy alt, zmp_mpc_config *mc,
                           const zmp_guard_config *gc, int hold, double max_preview)
{
    zmp_sim_config c;
    cli_alt_sim_config(s, sc, amp, freq, alt, mc, gc, &c);
    c.mpc_hold_driver = hold;
    const int by_horizon = alt != ZMP_STRATEGY_BRAKE;
    const double step = by_horizon ? mc->dt : sc->preview_step;
    const int first = by_horizon ? 1 : 0;
    int last = (int)floor(max_preview / step + 1e-9);
    if (by_horizon && last > ZMP_MPC_N)
        last = ZMP_MPC_N;
    double peaks[ZMP_SIM_MAX_PREVIEWS];
    for (int i = first; i <= last; i++) {
        if (by_horizon)
            mc->horizon = i;
        else
            c.preview = i * step;
        zmp_sim_summary r;
        const int rc = zmp_simulate(v, &c, NULL, NULL, &r);
        if (rc)
            return cli_error("peaks", "%s", zmp_strerror(rc));
        peaks[i] = r.peak_now;
    }
    printf("%s,peak_now\n", by_horizon ? "horizon_s" : "preview_s");
    for (int i = first; i <= last; i++)
        printf("%.2f,%.6f\n", i * step, peaks[i]);
    return 0;
}

int cmd_peaks(int argc, char **argv)
{
    static const struct option opts[] = { COMMON_OPTS,
                                          MANEUVER_OPTS,
                                          { "max-preview", required_argument, 0, OPT_MAXPREV },
                                          MPC_OPTS,
                                          { 0, 0, 0, 0 } };
    cli_scen_opts so;
    cli_scen_defaults(&so);
    so.max_preview = 1.0;
    const char *man = NULL;
    double amp = -8.5, freq = NAN;
    int o, r, hold = 0;
    zmp_strategy alt = ZMP_STRATEGY_NONE; /* --strategy mpc, brake or brake+steer */
    zmp_mpc_config mc;
    zmp_mpc_config_default(&mc);
    zmp_guard_config bc; /* the brake actuator */
    zmp_guard_config_default(&bc);
    optind = 1;
    while ((o = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        if ((r = cli_scen_opt("peaks", o, &so)) == 2 ||
            (!r && (r = cli_mpc_opt("peaks", o, &alt, &mc, &bc, &hold)) == 2))
            return 2;
        if (r)
            continue;
        switch (o) {
        case OPT_MANEUVER: man = optarg; break;
        case OPT_AMPLITUDE:
            if (cli_number("peaks", "--amplitude", optarg, &amp))
                return 2;
            break;
        case OPT_FREQUENCY:
            if (cli_number("peaks", "--frequency", optarg, &freq))
                return 2;
            break;
        case 'h': peaks_help(stdout); return 0;
        default: return cli_usage_error("peaks", "bad option");
        }
    }
    zmp_search_config sc;
    zmp_search_config_default(&sc);
    if (cli_search_maneuver("peaks", man, &sc) || cli_brake_check("peaks", alt, &mc, &bc, hold))
        return 2;
    if (isnan(freq))
        freq = cli_default_frequency(&sc) ? atof(cli_default_frequency(&sc)) : 0.55;
    if (!(freq > 0.0))
        return cli_usage_error("peaks", "--frequency must be positive");
    zmp_vehicle v;
    if (cli_vehicle("peaks", so.vehicle, &v))
        return 1;
    zmp_scenario s;
    if (cli_scen_build("peaks", &so, so.speed, &s))
        return 2;
    sc.preview_max = so.max_preview;
    if (alt != ZMP_STRATEGY_NONE)
        return peaks_simulated(&v, &s, &sc, amp, freq, alt, &mc, &bc, hold, so.max_preview);
    zmp_search_ctx *ctx = malloc(zmp_search_size());
    if (!ctx)
        return cli_error("peaks", "out of memory");
    int rc = zmp_search_init(ctx, &v, &s, &sc), np = 0;
    double peaks[ZMP_SIM_MAX_PREVIEWS];
    if (rc == ZMP_OK && (rc = zmp_search_previews(ctx, &np)) == ZMP_OK)
        rc = zmp_search_peaks(ctx, amp * CLI_DEG, freq, peaks, np);
    if (rc) {
        free(ctx);
        return cli_error("peaks", "%s", zmp_strerror(rc));
    }
    printf("preview_s,peak_now\n");
    for (int p = 0; p < np; p++)
        printf("%.2f,%.6f\n", p * sc.preview_step, peaks[p]);
    free(ctx);
    return 0;
}
