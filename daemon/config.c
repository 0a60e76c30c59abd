/*
 * config.c - defaults, INI (inih) and option values for zmpd.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "binding.h"
#include "config.h"
#include "log.h"
#include "sandbox.h"

void zmpd_config_default(zmpd_config *c)
{
    memset(c, 0, sizeof *c);
    snprintf(c->interface, sizeof c->interface, "%s", "vcan0");
    snprintf(c->vehicle, sizeof c->vehicle, "%s", ZMPD_DEFAULT_VEHICLE);
    c->horizon = 0.4; /* the paper's Fig. 5 case needs 0.33 s */
    c->ttl_steps = 20;
    zmp_guard_config_default(&c->guard);
    zmp_mpc_config_default(&c->mpc);
    zmp_observer_config_default(&c->observer);
    c->model = ZMP_MODEL_ROLL;
    c->speeds = c->observer.speeds;
    c->imu_period = 0.01;
    c->observer.dt = c->imu_period;
    c->stale_cycles = 3;
    zmpd_trust_config_default(&c->trust);
    c->fault_hold = 2.0;
    c->intrusion_hold = 2.0;
    c->masquerade = 1;
    zmpd_plaus_config_default(&c->plaus);
    /* Above anything the paper's corrections ask for (its largest manoeuvre
     * steers 24 deg = 0.42 rad; correction #2 swings up to twice that in one
     * half-cosine of 0.909 s: 1.45 rad/s), so they pass unchanged. */
    c->steer_limits = (zmpd_authority){ .max = 0.5, .rate = 2.0, .duration = 10.0 };
    /* Above what the guard's brake asks of a heavy vehicle (the truck's
     * outer front wheel holds mu F_z = 8.1 kN, built up in 0.12 s: under
     * 70 kN/s), so its numbers pass unchanged; set a vehicle's own. */
    c->brake_limits = (zmpd_authority){ .max = 20000.0, .rate = 200000.0, .duration = 10.0 };
    c->max_decel = 10.0;
    c->log_level = ZMPD_LOG_INFO;
    zmpd_auth_config_default(&c->secoc);
    snprintf(c->user, sizeof c->user, "%s", ZMPD_DEFAULT_USER);
    c->seccomp = ZMPD_SECCOMP_ERRNO;
}

int zmpd_seccomp_parse(const char *s)
{
    static const char *const names[] = { "off", "errno", "kill" };
    for (int i = 0; i < 3; i++)
        if (strcmp(s, names[i]) == 0)
            return i;
    return -1;
}

/* The library's one table of names; counter-only (Fig. 12b) is an analysis
 * case, not something to run on a truck. */
const char *zmpd_strategy_name(zmp_strategy s)
{
    return s == ZMP_STRATEGY_COUNTER_ONLY ? "?" : zmp_strategy_name(s);
}

int zmpd_strategy_parse(const char *s)
{
    zmp_strategy st;
    if (zmp_strategy_parse(s, &st) != ZMP_OK || st == ZMP_STRATEGY_COUNTER_ONLY)
        return -1;
    return (int)st;
}

static int num(const char *v, double *out)
{
    char *end;
    errno = 0;
    double d = strtod(v, &end);
    while (*end == ' ' || *end == '\t')
        end++;
    if (end == v || *end != '\0' || errno == ERANGE || !isfinite(d))
        return -1;
    *out = d;
    return 0;
}

static int inum(const char *v, int *out)
{
    double d;
    if (num(v, &d) < 0 || d != floor(d) || fabs(d) > 1e9)
        return -1;
    *out = (int)d;
    return 0;
}

typedef struct dkey {
    const char *section, *key;
    size_t off;
    double lo, hi;
} dkey;

#define OFF(f) offsetof(zmpd_config, f)
/* Integer settings with their ranges. */
static const struct ikey {
    const char *section, *key;
    size_t off;
    int lo, hi;
} ikeys[] = {
    { "trust", "qualify_frames", OFF(trust.qualify_frames), 2, 100 },
    { "trust", "jump_window", OFF(trust.jump_window), 4, 64 },
    { "trust", "jump_limit", OFF(trust.jump_limit), 1, 64 },
    { "trust", "masquerade", OFF(masquerade), 0, 1 },
    { "plausibility", "enabled", OFF(plaus.enabled), 0, 1 },
    { "plausibility", "samples", OFF(plaus.samples), 1, 1000 },
    { "plausibility", "gravity", OFF(plaus.gravity), 0, 1 },
    { "mpc", "max_iter", OFF(mpc.max_iter), 1, 100000 },
};
static const dkey dkeys[] = {
    { "zmpd", "horizon", OFF(horizon), 0.0, 2.55 },
    { "zmpd", "imu_period", OFF(imu_period), 1e-4, 1.0 },
    { "guard", "threshold", OFF(guard.threshold), 0.1, 4.0 },
    { "guard", "warn", OFF(guard.warn), 0.0, 4.0 },
    { "guard", "duration", OFF(guard.duration), 0.01, 10.0 },
    { "guard", "counter_amplitude", OFF(guard.counter_amplitude), 0.0, 0.8 },
    { "guard", "rest", OFF(guard.rest), -0.8, 0.8 },
    { "guard", "brake_force_max", OFF(guard.brake_force_max), 0.0, 60000.0 },
    { "guard", "brake_tau", OFF(guard.brake_tau), 0.01, 2.0 },
    { "guard", "brake_duration", OFF(guard.brake_duration), 0.01, 60.0 },
    { "mpc", "y_max", OFF(mpc.y_max), 0.1, 1.0 },
    { "mpc", "rho", OFF(mpc.rho), 0.0, 1e4 },
    { "mpc", "rho_brake", OFF(mpc.rho_brake), 1e-6, 1e5 }, /* the MPC wants < 1e6 */
    { "observer", "q_steer", OFF(observer.q_steer), 0.0, 1e12 },
    { "observer", "q_lateral", OFF(observer.q_lateral), 0.0, 1e15 },
    { "observer", "q_roll", OFF(observer.q_roll), 0.0, 1e15 },
    { "observer", "r_yaw_rate", OFF(observer.r_yaw_rate), 1e-9, 10.0 },
    { "observer", "r_roll_rate", OFF(observer.r_roll_rate), 1e-9, 10.0 },
    { "observer", "r_lat_accel", OFF(observer.r_lat_accel), 1e-9, 100.0 },
    { "observer", "r_roll", OFF(observer.r_roll), 1e-9, 10.0 },
    { "observer", "accel_x", OFF(observer.accel_x), -10.0, 10.0 },
    { "observer", "accel_z", OFF(observer.accel_z), -5.0, 5.0 },
    { "tables", "speed_min", OFF(speeds.start), 0.5, 80.0 },
    { "trust", "rate_factor", OFF(trust.rate_factor), 0.0, 0.95 },
    { "plausibility", "yaw_abs", OFF(plaus.yaw_abs), 0.001, 3.0 },
    { "plausibility", "lat_abs", OFF(plaus.lat_abs), 0.01, 30.0 },
    { "plausibility", "rel", OFF(plaus.rel), 0.0, 5.0 },
    { "plausibility", "slip_abs", OFF(plaus.slip_abs), 0.01, 30.0 },
    { "plausibility", "slip", OFF(plaus.slip), 0.0, 1.5 },
    { "plausibility", "slip_tau", OFF(plaus.slip_tau), 0.1, 100.0 },
    { "plausibility", "leak_tau", OFF(plaus.leak_tau), 0.1, 100.0 },
    { "limits", "max_angle", OFF(steer_limits.max), 0.001, 0.8 },
    { "limits", "max_rate", OFF(steer_limits.rate), 0.001, 100.0 },
    { "limits", "max_duration", OFF(steer_limits.duration), 0.01, 3600.0 },
    { "limits", "max_brake_force", OFF(brake_limits.max), 1.0, 60000.0 },
    { "limits", "max_brake_rate", OFF(brake_limits.rate), 1.0, 1e7 },
    { "limits", "max_brake_duration", OFF(brake_limits.duration), 0.01, 3600.0 },
    { "limits", "max_decel", OFF(max_decel), 0.01, 15.0 },
    { "trust", "fault_hold", OFF(fault_hold), 0.1, 60.0 },
    { "trust", "intrusion_hold", OFF(intrusion_hold), 0.1, 60.0 },
    { "tables", "speed_step", OFF(speeds.step), 0.01, 20.0 },
};

int zmpd_config_set(zmpd_config *c, const char *section, const char *key, const char *value,
                    char *err, size_t errlen)
{
    if (!section || !*section)
        section = "zmpd";
    for (size_t i = 0; i < sizeof dkeys / sizeof dkeys[0]; i++) {
        if (strcmp(section, dkeys[i].section) || strcmp(key, dkeys[i].key))
            continue;
        double d;
        if (num(value, &d) < 0) {
            snprintf(err, errlen, "%s: not a number: '%s'", key, value);
            return -1;
        }
        if (d < dkeys[i].lo || d > dkeys[i].hi) {
            snprintf(err, errlen, "%s: %g outside [%g, %g]", key, d, dkeys[i].lo, dkeys[i].hi);
            return -1;
        }
        memcpy((char *)c + dkeys[i].off, &d, sizeof d);
        if (strcmp(key, "imu_period") == 0)
            c->observer.dt = d;
        return 0;
    }
    int iv;
    for (size_t i = 0; i < sizeof ikeys / sizeof ikeys[0]; i++) {
        if (strcmp(section, ikeys[i].section) || strcmp(key, ikeys[i].key))
            continue;
        if (inum(value, &iv) < 0 || iv < ikeys[i].lo || iv > ikeys[i].hi) {
            snprintf(err, errlen, "%s: '%s' is not an integer in [%d, %d]", key, value, ikeys[i].lo,
                     ikeys[i].hi);
            return -1;
        }
        memcpy((char *)c + ikeys[i].off, &iv, sizeof iv);
        return 0;
    }
    if (strcmp(section, "zmpd") == 0) {
        if (strcmp(key, "interface") == 0) {
            if (!*value || strlen(value) >= sizeof c->interface) {
                snprintf(err, errlen, "interface: bad name '%s'", value);
                return -1;
            }
            snprintf(c->interface, sizeof c->interface, "%s", value);
            return 0;
        }
        if (strcmp(key, "vehicle") == 0) {
            if (!*value || strlen(value) >= sizeof c->vehicle) {
                snprintf(err, errlen, "vehicle: bad path");
                return -1;
            }
            snprintf(c->vehicle, sizeof c->vehicle, "%s", value);
            return 0;
        }
        if (strcmp(key, "binding") == 0) {
            if (!*value || strlen(value) >= sizeof c->binding) {
                snprintf(err, errlen, "binding: bad path");
                return -1;
            }
            snprintf(c->binding, sizeof c->binding, "%s", value);
            return 0;
        }
        if (strcmp(key, "strategy") == 0) {
            int s = zmpd_strategy_parse(value);
            if (s < 0) {
                snprintf(err, errlen,
                         "strategy: '%s' is not return, counter, mpc, brake, brake+steer or none",
                         value);
                return -1;
            }
            c->guard.strategy = (zmp_strategy)s;
            return 0;
        }
        if (strcmp(key, "log_level") == 0) {
            int l = zmpd_log_level_parse(value);
            if (l < 0) {
                snprintf(err, errlen, "log_level: '%s' is not err, warning, notice, info or debug",
                         value);
                return -1;
            }
            c->log_level = l;
            return 0;
        }
        if (strcmp(key, "user") == 0) {
            if (!*value || strlen(value) >= sizeof c->user) {
                snprintf(err, errlen, "user: bad name '%s'", value);
                return -1;
            }
            snprintf(c->user, sizeof c->user, "%s", value);
            return 0;
        }
        if (strcmp(key, "seccomp") == 0) {
            int m = zmpd_seccomp_parse(value);
            if (m < 0) {
                snprintf(err, errlen, "seccomp: '%s' is not errno, kill or off", value);
                return -1;
            }
            c->seccomp = m;
            return 0;
        }
        if (strcmp(key, "stale_cycles") == 0) {
            if (inum(value, &iv) < 0 || iv < 1 || iv > 100) {
                snprintf(err, errlen, "stale_cycles: '%s' is not an integer in [1, 100]", value);
                return -1;
            }
            c->stale_cycles = iv;
            return 0;
        }
        if (strcmp(key, "ttl_steps") == 0) {
            if (inum(value, &iv) < 0 || iv < 1 || iv > ZMPD_TTL_STEPS_MAX) {
                snprintf(err, errlen, "ttl_steps: '%s' is not an integer in [1, %d]", value,
                         ZMPD_TTL_STEPS_MAX);
                return -1;
            }
            c->ttl_steps = iv;
            return 0;
        }
    } else if (strcmp(section, "guard") == 0) {
        if (strcmp(key, "clock") == 0) {
            if (strcmp(value, "frames") == 0)
                c->sample_clock = 0;
            else if (strcmp(value, "samples") == 0)
                c->sample_clock = 1;
            else {
                snprintf(err, errlen, "clock: '%s' is not frames or samples", value);
                return -1;
            }
            return 0;
        }
        if (strcmp(key, "latch") == 0) {
            if (inum(value, &iv) < 0 || (iv != 0 && iv != 1)) {
                snprintf(err, errlen, "latch: '%s' is not 0 or 1", value);
                return -1;
            }
            c->guard.latch = iv;
            return 0;
        }
    } else if (strcmp(section, "secoc") == 0) {
        return zmpd_auth_config_set(&c->secoc, key, value, err, errlen);
    } else if (strcmp(section, "tables") == 0) {
        if (strcmp(key, "speeds") == 0) {
            if (inum(value, &iv) < 0 || iv < 2 || iv > ZMP_TABLE_MAX_SPEEDS) {
                snprintf(err, errlen, "speeds: '%s' is not an integer in [2, %d]", value,
                         ZMP_TABLE_MAX_SPEEDS);
                return -1;
            }
            c->speeds.n = iv;
            return 0;
        }
        if (strcmp(key, "model") == 0) {
            if (strcmp(value, "roll") == 0)
                c->model = ZMP_MODEL_ROLL;
            else if (strcmp(value, "roll_lag") == 0)
                c->model = ZMP_MODEL_ROLL_LAG;
            else {
                snprintf(err, errlen, "model: '%s' is not roll or roll_lag", value);
                return -1;
            }
            return 0;
        }
    }
    snprintf(err, errlen, "unknown key '%s' in section [%s]", key, section);
    return -1;
}

typedef struct ini_ctx {
    zmpd_config *c;
    int line;
    char why[256];
} ini_ctx;

static int on_key(void *user, int line, const char *section, const char *key, const char *value)
{
    ini_ctx *x = user;
    x->line = line;
    return zmpd_config_set(x->c, section, key, value, x->why, sizeof x->why) < 0 ? ZMP_E_RANGE
                                                                                 : ZMP_OK;
}

int zmpd_config_parse(const char *text, size_t len, const char *origin, zmpd_config *c, char *err,
                      size_t errlen)
{
    ini_ctx x = { c, 0, "" };
    zmp_error e;
    memset(&e, 0, sizeof e);
    const int rc = zmp_ini_parse(text, len, origin, on_key, &x, &e);
    if (rc == ZMP_E_RANGE) {
        snprintf(err, errlen, "%s:%d: %s", origin, x.line, x.why);
        return -1;
    }
    if (rc != ZMP_OK) {
        snprintf(err, errlen, "%s", e.message[0] ? e.message : zmp_strerror(rc));
        return -1;
    }
    return 0;
}

int zmpd_config_load(const char *path, zmpd_config *c, char *err, size_t errlen)
{
    char *text;
    size_t len;
    zmp_error e;
    memset(&e, 0, sizeof e);
    if (zmp_file_read(path, ZMP_TEXT_FILE_MAX, &text, &len, &e) != ZMP_OK) {
        snprintf(err, errlen, "%s", e.message[0] ? e.message : path);
        return -1;
    }
    const int rc = zmpd_config_parse(text, len, path, c, err, errlen);
    free(text);
    return rc;
}

int zmpd_config_load_binding(zmpd_config *c, zmpd_binding *b, char *err, size_t errlen)
{
    if (!c->binding[0]) {
        c->bind = NULL;
        return 0;
    }
    if (zmpd_binding_load(c->binding, b, err, errlen) < 0)
        return -1;
    const int brake =
        c->guard.strategy == ZMP_STRATEGY_BRAKE || c->guard.strategy == ZMP_STRATEGY_BRAKE_STEER;
    if (brake && !(b->out_set & (1u << ZMPD_OUT_BRAKE))) {
        snprintf(err, errlen, "%s: [output]: brake: missing (strategy %s sends ZMP_BRAKE_REQUEST)",
                 c->binding, zmpd_strategy_name(c->guard.strategy));
        return -1;
    }
    c->bind = b;
    return 0;
}

int zmpd_config_check(const zmpd_config *c, char *err, size_t errlen)
{
    if (c->guard.warn > c->guard.threshold) {
        snprintf(err, errlen, "guard: warn %g above threshold %g", c->guard.warn,
                 c->guard.threshold);
        return -1;
    }
    if (c->trust.jump_limit > c->trust.jump_window) {
        snprintf(err, errlen, "trust: jump_limit %d above jump_window %d", c->trust.jump_limit,
                 c->trust.jump_window);
        return -1;
    }
    if (c->speeds.start + c->speeds.step * (c->speeds.n - 1) > 80.0 + 1e-9) {
        snprintf(err, errlen, "tables: speed grid ends above 80 m/s, the bus range");
        return -1;
    }
    if (zmpd_auth_config_check(&c->secoc, err, errlen) < 0)
        return -1;
    /* A strategy this libzmp's guard cannot run (brake+steer before its
     * two-input MPC) is a configuration error, not a start-up failure. */
    zmp_guard g;
    if (zmp_guard_init(&g, &c->guard) != ZMP_OK) {
        snprintf(err, errlen, "strategy %s: not available in this libzmp's guard",
                 zmpd_strategy_name(c->guard.strategy));
        return -1;
    }
    return 0;
}
