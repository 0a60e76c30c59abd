/*
 * zmp_scenario_opts.c - parsing and checking the options sim, sweep and
 * peaks share (zmp_scenario_opts.h).
 */
#define _GNU_SOURCE
#include "zmp_scenario_opts.h"

#include <getopt.h>
#include <math.h>
#include <string.h>

void cli_scen_defaults(cli_scen_opts *s)
{
    memset(s, 0, sizeof *s);
    s->speed = 26.8;
    s->bank_deg = 8.0;
    s->dt = 1e-3;
    s->max_preview = 1.5;
}

/* Returns 1 if handled, 0 if not a common option, 2 on error. */
int cli_scen_opt(const char *cmd, int o, cli_scen_opts *s)
{
    switch (o) {
    case OPT_VEHICLE: s->vehicle = optarg; return 1;
    case OPT_SPEED: return cli_number(cmd, "--speed", optarg, &s->speed) ? 2 : 1;
    case OPT_BANK: return cli_number(cmd, "--bank", optarg, &s->bank_deg) ? 2 : 1;
    case OPT_DT: return cli_number(cmd, "--dt", optarg, &s->dt) ? 2 : 1;
    case OPT_DURATION: return cli_number(cmd, "--duration", optarg, &s->duration) ? 2 : 1;
    case OPT_MAXPREV: return cli_number(cmd, "--max-preview", optarg, &s->max_preview) ? 2 : 1;
    case OPT_LAG: s->lag = 1; return 1;
    case OPT_RIGID: s->rigid = 1; return 1;
    case OPT_INITIAL:
        if (!strcmp(optarg, "zero"))
            s->initial = ZMP_INITIAL_ZERO;
        else if (!strcmp(optarg, "trim"))
            s->initial = ZMP_INITIAL_TRIM;
        else
            return cli_usage_error(cmd, "--initial is zero or trim");
        return 1;
    }
    return 0;
}

int cli_scen_build(const char *cmd, const cli_scen_opts *o, double speed, zmp_scenario *s)
{
    zmp_scenario_default(s);
    s->kind = cli_model_kind(o->lag, o->rigid);
    s->speed = speed;
    s->bank = o->bank_deg * CLI_DEG;
    s->dt = o->dt;
    s->duration = o->duration;
    s->initial = o->initial;
    if (!(speed > 0.0))
        return cli_usage_error(cmd, "--speed must be positive, got %g", speed);
    if (!(o->dt > 0.0))
        return cli_usage_error(cmd, "--dt must be positive, got %g", o->dt);
    if (o->duration < 0.0)
        return cli_usage_error(cmd, "--duration must be >= 0, got %g", o->duration);
    /* The search keeps one row per 0.01 s of preview (ZMP_SIM_MAX_PREVIEWS). */
    if (!(o->max_preview >= 0.0 && o->max_preview <= 0.01 * (ZMP_SIM_MAX_PREVIEWS - 1)))
        return cli_usage_error(cmd, "--max-preview: %g outside [0, %.2f] s", o->max_preview,
                               0.01 * (ZMP_SIM_MAX_PREVIEWS - 1));
    return 0;
}

int cli_alt_strategy(zmp_strategy s)
{
    return s == ZMP_STRATEGY_MPC || s == ZMP_STRATEGY_BRAKE || s == ZMP_STRATEGY_BRAKE_STEER;
}

int cli_brakes(zmp_strategy s)
{
    return s == ZMP_STRATEGY_BRAKE || s == ZMP_STRATEGY_BRAKE_STEER;
}

/* Returns 1 if handled, 0 if not a strategy option, 2 on error. */
int cli_mpc_opt(const char *cmd, int o, zmp_strategy *alt, zmp_mpc_config *mc, zmp_guard_config *gc,
                int *hold)
{
    switch (o) {
    case OPT_MPCDRIVER:
        if (strcmp(optarg, "live") && strcmp(optarg, "held"))
            return cli_usage_error(cmd, "--mpc-driver is live or held");
        *hold = !strcmp(optarg, "held");
        return 1;
    case OPT_STRATEGY:
        if (zmp_strategy_parse(optarg, alt) != ZMP_OK || !cli_alt_strategy(*alt))
            return cli_usage_error(cmd, "--strategy is mpc, brake or brake+steer (the maneuver "
                                        "sets the others)");
        mc->brake = *alt == ZMP_STRATEGY_BRAKE_STEER;
        return 1;
    case OPT_YMAX:
        if (cli_number(cmd, "--y-max", optarg, &mc->y_max))
            return 2;
        return mc->y_max > 0.0 && mc->y_max < 10.0
                   ? 1
                   : cli_usage_error(cmd, "--y-max must be in (0, 10)");
    case OPT_RHO:
        if (cli_number(cmd, "--mpc-rho", optarg, &mc->rho))
            return 2;
        return mc->rho >= 0.0 && mc->rho < 1e6 ? 1 : cli_usage_error(cmd, "--mpc-rho must be >= 0");
    case OPT_MPC_MAX_ANGLE:
        if (cli_number(cmd, "--mpc-max-angle", optarg, &mc->max_angle))
            return 2;
        mc->max_angle *= CLI_DEG;
        return mc->max_angle > 0.0 && mc->max_angle <= 90.0 * CLI_DEG
                   ? 1
                   : cli_usage_error(cmd, "--mpc-max-angle is in (0, 90] degrees");
    case OPT_MPC_MAX_RATE:
        if (cli_number(cmd, "--mpc-max-rate", optarg, &mc->max_rate))
            return 2;
        mc->max_rate *= CLI_DEG;
        return mc->max_rate > 0.0 && mc->max_rate <= 5000.0 * CLI_DEG
                   ? 1
                   : cli_usage_error(cmd, "--mpc-max-rate is in (0, 5000] degrees/s");
    case OPT_RHO_BRAKE:
        if (cli_number(cmd, "--rho-brake", optarg, &mc->rho_brake))
            return 2;
        return mc->rho_brake > 0.0 && mc->rho_brake < 1e6 /* zmp_mpc_init's range */
                   ? 1
                   : cli_usage_error(cmd, "--rho-brake is in (0, 1e6)");
    case OPT_BRAKE_FORCE:
        if (cli_number(cmd, "--brake-force", optarg, &gc->brake_force_max))
            return 2;
        return gc->brake_force_max >= 0.0 && gc->brake_force_max <= 1e6
                   ? 1
                   : cli_usage_error(cmd, "--brake-force is 0..1e6 N");
    case OPT_BRAKE_TAU:
        if (cli_number(cmd, "--brake-tau", optarg, &gc->brake_tau))
            return 2;
        return gc->brake_tau > 0.0 && gc->brake_tau <= 10.0
                   ? 1
                   : cli_usage_error(cmd, "--brake-tau is in (0, 10] s");
    case OPT_BRAKE_DURATION:
        if (cli_number(cmd, "--brake-duration", optarg, &gc->brake_duration))
            return 2;
        return gc->brake_duration > 0.0 && gc->brake_duration <= 3600.0
                   ? 1
                   : cli_usage_error(cmd, "--brake-duration is in (0, 3600] s");
    }
    return 0;
}

int cli_brake_check(const char *cmd, zmp_strategy alt, const zmp_mpc_config *mc,
                    const zmp_guard_config *gc, int hold)
{
    zmp_guard_config d;
    zmp_guard_config_default(&d);
    zmp_mpc_config md;
    zmp_mpc_config_default(&md);
    if (alt != ZMP_STRATEGY_BRAKE && alt != ZMP_STRATEGY_BRAKE_STEER &&
        (gc->brake_force_max != d.brake_force_max || gc->brake_tau != d.brake_tau ||
         gc->brake_duration != d.brake_duration))
        return cli_usage_error(cmd, "--brake-force, --brake-tau and --brake-duration need "
                                    "--strategy brake or brake+steer");
    if (alt != ZMP_STRATEGY_BRAKE_STEER && mc->rho_brake != md.rho_brake)
        return cli_usage_error(cmd, "--rho-brake needs --strategy brake+steer");
    if (hold && alt != ZMP_STRATEGY_MPC && alt != ZMP_STRATEGY_BRAKE_STEER)
        return cli_usage_error(cmd, "--mpc-driver needs --strategy mpc or brake+steer");
    return 0;
}

/* The MPC's horizon in steps for a preview (or horizon) of T seconds. */
int cli_mpc_horizon(const char *cmd, double T, zmp_mpc_config *mc)
{
    const long h = lround(T / mc->dt);
    if (h < 1 || h > ZMP_MPC_N)
        return cli_usage_error(cmd, "the MPC horizon is %g to %g s (steps of %g s)", mc->dt,
                               ZMP_MPC_N * mc->dt, mc->dt);
    mc->horizon = (int)h;
    return 0;
}

void cli_alt_sim_config(const zmp_scenario *s, const zmp_search_config *sc, double amplitude_deg,
                        double frequency, zmp_strategy alt, const zmp_mpc_config *mc,
                        const zmp_guard_config *gc, zmp_sim_config *c)
{
    zmp_sim_config_default(c);
    c->scn = *s;
    zmp_profile_default(&c->driver, sc->profile);
    c->driver.amplitude = amplitude_deg * CLI_DEG;
    c->driver.frequency = frequency;
    c->strategy = alt;
    c->threshold = sc->threshold;
    c->correction_duration = sc->correction_duration;
    c->mpc = alt == ZMP_STRATEGY_BRAKE ? NULL : mc;
    c->brake_force_max = gc->brake_force_max;
    c->brake_tau = gc->brake_tau;
    c->brake_duration = gc->brake_duration;
}

/* Sweep and peaks: 1 and 2 are Eq. 26 with correction #1 or #2; the two
 * standard tests run with correction #1, as in zmp sim. */
int cli_search_maneuver(const char *cmd, const char *man, zmp_search_config *sc)
{
    static const struct {
        const char *name;
        zmp_strategy m;
        zmp_profile_kind p;
    } k[] = { { "1", ZMP_STRATEGY_RETURN, ZMP_PROFILE_EVASIVE },
              { "2", ZMP_STRATEGY_COUNTER, ZMP_PROFILE_EVASIVE },
              { "fishhook", ZMP_STRATEGY_RETURN, ZMP_PROFILE_FISHHOOK },
              { "sine-dwell", ZMP_STRATEGY_RETURN, ZMP_PROFILE_SINE_DWELL } };
    for (size_t i = 0; man && i < sizeof k / sizeof k[0]; i++)
        if (!strcmp(man, k[i].name)) {
            sc->strategy = k[i].m;
            sc->profile = k[i].p;
            return 0;
        }
    return cli_usage_error(cmd, "--maneuver 1, 2, fishhook or sine-dwell is required");
}

/* The profile's own frequency when none is given (fishhook: only the
 * correction's length 1/(2f); sine-dwell: FMVSS 126's 0.7 Hz). */
const char *cli_default_frequency(const zmp_search_config *sc)
{
    switch (sc->profile) {
    case ZMP_PROFILE_FISHHOOK: return "0.55";
    case ZMP_PROFILE_SINE_DWELL: return "0.7";
    default: return NULL;
    }
}

const char *cli_search_status_name(zmp_search_status s)
{
    switch (s) {
    case ZMP_SEARCH_FOUND: return "found";
    case ZMP_SEARCH_NO_ROLLOVER: return "no_rollover";
    case ZMP_SEARCH_NOT_PREVENTABLE: return "not_preventable";
    }
    return "?";
}
