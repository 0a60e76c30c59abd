/*
 * zmp_scenario_opts.h - the options sim, sweep and peaks share: the
 * vehicle/scenario options, the MPC strategy's, the manoeuvre names of the
 * search, and their help text.
 */
#ifndef ZMP_SCENARIO_OPTS_H
#define ZMP_SCENARIO_OPTS_H

#include "zmp_cli.h"

enum {
    OPT_VEHICLE = 256,
    OPT_MANEUVER,
    OPT_AMPLITUDE,
    OPT_FREQUENCY,
    OPT_PREVIEW,
    OPT_SPEED,
    OPT_BANK,
    OPT_LAG,
    OPT_DT,
    OPT_DURATION,
    OPT_FORMAT,
    OPT_INITIAL,
    OPT_NOCORR,
    OPT_JOBS,
    OPT_MAXPREV,
    OPT_METHOD,
    OPT_CORRDUR,
    OPT_EVERY,
    OPT_RIGID,
    OPT_NOSECOND,
    OPT_INPUT,
    OPT_STRATEGY,
    OPT_COUNTER_AMP,
    OPT_LATCH,
    OPT_YMAX,
    OPT_HORIZON,
    OPT_RHO,
    OPT_MPCDRIVER,
    OPT_BRAKE_FORCE,
    OPT_BRAKE_TAU,
    OPT_BRAKE_DURATION,
    OPT_RHO_BRAKE,
    OPT_MPC_MAX_ANGLE,
    OPT_MPC_MAX_RATE
};

/* Options common to all three. */
typedef struct cli_scen_opts {
    const char *vehicle;
    double speed, bank_deg, dt, duration, max_preview;
    int lag, rigid;
    zmp_initial initial;
} cli_scen_opts;

void cli_scen_defaults(cli_scen_opts *s);
/* Returns 1 if handled, 0 if not a common option, 2 on error. */
int cli_scen_opt(const char *cmd, int o, cli_scen_opts *s);
/* The scenario at one speed, the options checked (2 with a message). */
int cli_scen_build(const char *cmd, const cli_scen_opts *o, double speed, zmp_scenario *s);

#define COMMON_OPTS                                                                                \
    { "vehicle", required_argument, 0, OPT_VEHICLE },                                              \
        { "speed", required_argument, 0, OPT_SPEED }, { "bank", required_argument, 0, OPT_BANK },  \
        { "tire-lag", no_argument, 0, OPT_LAG }, { "rigid", no_argument, 0, OPT_RIGID },           \
        { "dt", required_argument, 0, OPT_DT },                                                    \
        { "duration", required_argument, 0, OPT_DURATION },                                        \
        { "initial", required_argument, 0, OPT_INITIAL },                                          \
    {                                                                                              \
        "help", no_argument, 0, 'h'                                                                \
    }

/* The driver's manoeuvre of sim, sweep and peaks. */
#define MANEUVER_OPTS                                                                              \
    { "maneuver", required_argument, 0, OPT_MANEUVER },                                            \
        { "amplitude", required_argument, 0, OPT_AMPLITUDE },                                      \
    {                                                                                              \
        "frequency", required_argument, 0, OPT_FREQUENCY                                           \
    }

#define COMMON_HELP                                                                                \
    "  --vehicle FILE     vehicle INI file (required)\n"                                           \
    "  --speed U          longitudinal speed, m/s (default 26.8)\n"                                \
    "  --bank DEG         terrain bank, degrees (default 8)\n"                                     \
    "  --tire-lag         roll model with first-order tire lag\n"                                  \
    "  --rigid            2-DOF rigid model instead of the roll model\n"                           \
    "  --dt S             sample period (default 0.001)\n"                                         \
    "  --duration S       simulated time (default: manoeuvre + corrections + 3 s)\n"               \
    "  --initial zero|trim  zero state (paper) or straight-line trim on the bank\n"

/* ---- the MPC and brake strategies' options (sim and sweep) --------------- */
#define MPC_OPTS                                                                                   \
    { "strategy", required_argument, 0, OPT_STRATEGY },                                            \
        { "y-max", required_argument, 0, OPT_YMAX }, { "mpc-rho", required_argument, 0, OPT_RHO }, \
        { "brake-force", required_argument, 0, OPT_BRAKE_FORCE },                                  \
        { "brake-tau", required_argument, 0, OPT_BRAKE_TAU },                                      \
        { "brake-duration", required_argument, 0, OPT_BRAKE_DURATION },                            \
        { "rho-brake", required_argument, 0, OPT_RHO_BRAKE },                                      \
        { "mpc-driver", required_argument, 0, OPT_MPCDRIVER },                                     \
        { "mpc-max-angle", required_argument, 0, OPT_MPC_MAX_ANGLE },                              \
    {                                                                                              \
        "mpc-max-rate", required_argument, 0, OPT_MPC_MAX_RATE                                     \
    }

#define MPC_HELP                                                                                   \
    "  --strategy S       mpc: the least intrusive correction (a QP over the horizon,\n"           \
    "                     docs/mpc.md); brake: differential braking of the outer\n"                \
    "                     front wheel (docs/braking.md); brake+steer: the MPC with\n"              \
    "                     the brake force of one front wheel as a second decision\n"               \
    "                     variable; instead of the maneuver's correction\n"                        \
    "  --y-max Y          MPC, brake+steer: bound on |normalised yZMP| (default 0.9)\n"            \
    "  --mpc-rho R        MPC, brake+steer: weight of the steering rate (default 1)\n"             \
    "  --mpc-max-angle DEG  MPC, brake+steer: the steering actuator's road-wheel angle\n"          \
    "                     (default 35; zmpd: its [limits] max_angle, in rad)\n"                    \
    "  --mpc-max-rate DEG/S  MPC, brake+steer: its road-wheel rate (default 42.35, NHTSA's\n"      \
    "                     720 deg/s at the handwheel over 17:1; zmpd: max_rate, rad/s)\n"          \
    "  --mpc-driver live|held  MPC, brake+steer: its target is the driver's live\n"                \
    "                     steering (default), or held at its value before each\n"                  \
    "                     take-over, as zmpd holds it\n"                                           \
    "  --rho-brake W      brake+steer: weight of (brake force in kN)^2 against\n"                  \
    "                     (steering deviation in deg)^2 (default: the library's)\n"                \
    "  --brake-force N    brake, brake+steer: force limit on the braked wheel, N\n"                \
    "                     (default 0: the vehicle's 0.9 x static front wheel load)\n"              \
    "  --brake-tau S      brake: the actuator's build-up time constant (default 0.12);\n"          \
    "                     brake+steer: the force limit is reached at most in S (the\n"             \
    "                     rate limit force / S)\n"                                                 \
    "  --brake-duration S brake, brake+steer: longest braking of one intervention\n"               \
    "                     (default 3)\n"

/* 1 for the strategies --strategy names instead of the maneuver's
 * correction: mpc, brake, brake+steer. */
int cli_alt_strategy(zmp_strategy s);
/* 1 for the strategies that brake: brake, brake+steer. */
int cli_brakes(zmp_strategy s);
/* Returns 1 if handled, 0 if not a strategy option, 2 on error.  --strategy
 * sets *alt to MPC, BRAKE or BRAKE_STEER (mc->brake then 1); the brake
 * options go into gc's brake fields; --mpc-driver held sets *hold. */
int cli_mpc_opt(const char *cmd, int o, zmp_strategy *alt, zmp_mpc_config *mc, zmp_guard_config *gc,
                int *hold);
/* 2 with a message if brake options were given without a braking strategy,
 * --rho-brake without brake+steer, or --mpc-driver held without an MPC. */
int cli_brake_check(const char *cmd, zmp_strategy alt, const zmp_mpc_config *mc,
                    const zmp_guard_config *gc, int hold);
/* The MPC's horizon in steps for a preview (or horizon) of T seconds. */
int cli_mpc_horizon(const char *cmd, double T, zmp_mpc_config *mc);

/* The simulation of one cell (amplitude deg, frequency Hz) of a search
 * (sc: its profile, threshold and correction length) under an alternative
 * strategy alt, with mc (mpc, brake+steer; kept by pointer) and the brake
 * actuator of gc (brake, brake+steer). */
void cli_alt_sim_config(const zmp_scenario *s, const zmp_search_config *sc, double amplitude_deg,
                        double frequency, zmp_strategy alt, const zmp_mpc_config *mc,
                        const zmp_guard_config *gc, zmp_sim_config *c);

/* --maneuver of sweep and peaks: 1, 2, fishhook or sine-dwell. */
int cli_search_maneuver(const char *cmd, const char *man, zmp_search_config *sc);
/* The profile's own frequency when none is given, or NULL. */
const char *cli_default_frequency(const zmp_search_config *sc);
/* A search status as the CSV and JSON outputs spell it. */
const char *cli_search_status_name(zmp_search_status s);

#endif
