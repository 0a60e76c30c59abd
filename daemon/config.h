/*
 * config.h - zmpd's settings: built-in defaults, then the INI files (each
 * --config in order, or ZMPD_CONFIG_DIR/zmpd.ini and zmpd-IFACE.ini when
 * present), then command-line options.  Format: daemon/README.md and
 * the commented example daemon/zmpd.ini.
 */
#ifndef ZMPD_CONFIG_H
#define ZMPD_CONFIG_H

#include <stddef.h>
#include "zmp.h"
#include "bus.h"
#include "trust.h"
#include "plausibility.h"
#include "auth.h"
#include "authority.h"

#ifndef ZMPD_PATH_MAX
#define ZMPD_PATH_MAX 512
#endif
/* The build sets both from its install directories (build/gen/paths.h). */
#ifndef ZMPD_DEFAULT_VEHICLE
#define ZMPD_DEFAULT_VEHICLE "/usr/local/share/zmp/vehicles/gmc2500-1989.ini"
#endif
#ifndef ZMPD_CONFIG_DIR
#define ZMPD_CONFIG_DIR "/usr/local/etc/zmp"
#endif
/* Time-to-lift is searched on this many preview intervals between 0 and
 * the horizon (linear interpolation inside one). */
/* Started as root, zmpd becomes this user once its socket is open. */
#ifndef ZMPD_DEFAULT_USER
#define ZMPD_DEFAULT_USER "nobody"
#endif
#ifndef ZMPD_TTL_STEPS_MAX
#define ZMPD_TTL_STEPS_MAX 100
#endif

struct zmpd_binding;

typedef struct zmpd_config {
    char interface[ZMPD_IFNAME_MAX];
    char vehicle[ZMPD_PATH_MAX];
    char binding[ZMPD_PATH_MAX];     /* binding file; "" = the built-in zmp.dbc one */
    const struct zmpd_binding *bind; /* loaded from it (zmpd_config_load_binding) */
    double horizon;                  /* preview T, s */
    int ttl_steps;                   /* preview intervals for TimeToLift */
    zmp_guard_config guard;          /* strategy, thresholds, duration, rest */
    zmp_mpc_config mpc;              /* [mpc]: the MPC's bound and weights (mpc, brake+steer);
                                        zmpd_mpc_config sets its horizon, period and limits */
    zmp_observer_config observer;    /* noise levels; dt = imu_period */
    zmp_model_kind model;
    zmp_grid speeds;   /* speed grid of tables and gains */
    double imu_period; /* s; the IMU cycle time of the DBC */
    int stale_cycles;  /* input stale after this many cycle times */
    int sample_clock;  /* 1: the guard counts IMU samples x imu_period
                          instead of reading receive timestamps */
    /* [trust]: re-qualification and fault rules (trust.h); stale_cycles
     * above is its staleness. */
    zmpd_trust_config trust;
    double fault_hold;       /* s: a fault lasts this long after its last evidence */
    double intrusion_hold;   /* s: DEGRADED this long after a masquerade frame */
    int masquerade;          /* 1: frames on zmpd's own ids are intrusions */
    zmpd_plaus_config plaus; /* [plausibility] */
    /* [limits]: authority of a correction, applied after the guard. */
    zmpd_authority steer_limits; /* rad, rad/s, s: SteerRequest */
    zmpd_authority brake_limits; /* N, N/s, s: BrakeForce */
    double max_decel;            /* m/s^2: bounds BrakeForce by the mass too */
    int log_level;
    char user[64];          /* the live daemon drops root to this user */
    int seccomp;            /* zmpd_seccomp_mode */
    zmpd_auth_config secoc; /* [secoc]: authenticated frames (auth.h) */
} zmpd_config;

void zmpd_config_default(zmpd_config *c);
/* Apply one setting; section "" or "zmpd" for the top-level keys.
 * 0 or -1 with a message in err. */
int zmpd_config_set(zmpd_config *c, const char *section, const char *key, const char *value,
                    char *err, size_t errlen);
/* Read an INI file over c (a regular file of at most ZMP_TEXT_FILE_MAX
 * bytes, lines as zmp_ini_parse reads them).  0, or -1 with "file:line:
 * ..." in err. */
int zmpd_config_load(const char *path, zmpd_config *c, char *err, size_t errlen);
/* Load cfg->binding (if set) into b and point cfg->bind at it.  0, or -1
 * with "file:line: key: what" in err. */
int zmpd_config_load_binding(zmpd_config *c, struct zmpd_binding *b, char *err, size_t errlen);
/* The same from text in memory; origin names it in messages. */
int zmpd_config_parse(const char *text, size_t len, const char *origin, zmpd_config *c, char *err,
                      size_t errlen);
/* Cross-checks after everything was applied. */
int zmpd_config_check(const zmpd_config *c, char *err, size_t errlen);

const char *zmpd_strategy_name(zmp_strategy s);
int zmpd_strategy_parse(const char *s); /* -1 if unknown */

#endif /* ZMPD_CONFIG_H */
