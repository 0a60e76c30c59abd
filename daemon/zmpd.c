/*
 * zmpd.c - the zmp rollover monitor daemon: options and start-up.
 */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "app.h"
#include "binding.h"
#include "log.h"
#include "sandbox.h"
#include "zmp.h"

static void usage(FILE *fp)
{
    fprintf(fp,
            "Usage: zmpd [options]\n"
            "       zmpd --replay FILE [-o FILE] [options]\n"
            "\n"
            "Watch a CAN bus for rollover risk: estimate the roll state from the\n"
            "steering, speed, yaw rate, lateral acceleration and roll frames the binding\n"
            "names (default: dbc/zmp.dbc's IMU, STEERING, VEHICLE_SPEED), preview the\n"
            "lateral zero-moment point, and send ZMP_STATUS after every sample message\n"
            "(IMU), ZMP_CORRECTION while correcting, and ZMP_DIAG every second.\n"
            "\n"
            "Options:\n"
            "  -i, --interface IFACE  CAN interface (default vcan0)\n"
            "  -u, --user USER        started as root, run as USER once the socket is open\n"
            "                         (default " ZMPD_DEFAULT_USER ")\n"
            "  -m, --vehicle FILE     vehicle INI file (default %s)\n"
            "  -c, --config FILE      daemon INI file, zmpd.ini(5); repeatable, later files\n"
            "                         override earlier ones, options override all.  Without\n"
            "                         -c: %s/zmpd.ini, then\n"
            "                         %s/zmpd-IFACE.ini for -i IFACE, if present\n"
            "  -b, --binding FILE     which frames carry the inputs (docs/binding.md; make\n"
            "                         one with zmp-bind); default: the zmp.dbc layout\n"
            "  -H, --horizon S        preview horizon in seconds, 0..2.55 (default 0.4)\n"
            "  -s, --strategy NAME    return (correction #1), counter (#2), mpc (the least\n"
            "                         intrusive steering, docs/mpc.md), brake (the outer\n"
            "                         front wheel), brake+steer (the MPC steering and\n"
            "                         braking, docs/braking.md) or none\n"
            "  -l, --log-level LEVEL  err, warning, notice, info (default) or debug\n"
            "  -v, --verbose          same as --log-level debug\n"
            "  -r, --replay FILE      offline: read a candump -L log (- for stdin), write\n"
            "                         the output frames as a candump -L log\n"
            "  -o, --output FILE      replay output (default stdout)\n"
            "      --stats            log the counters at the end of a replay\n"
            "  -h, --help             this help\n"
            "      --version          version\n"
            "\n"
            "Signals: SIGHUP reloads the vehicle file, SIGUSR1 logs the counters,\n"
            "SIGINT/SIGTERM exit (status 128 + signal).\n"
            "\n"
            "Examples:\n"
            "  zmpd -i can0 --vehicle /etc/zmp/truck.ini --horizon 0.4\n"
            "  zmpd -i vcan0 --strategy counter --config /etc/zmp/zmpd.ini\n"
            "  zmpd --replay maneuver.log -o zmpd-out.log --stats\n"
            "  zmpd --binding vehicle.bind.ini -i can0 --vehicle truck.ini\n"
            "  zmpd --binding vehicle.bind.ini --replay drive.log\n"
            "  candump -L vcan0 | zmpd --replay - | grep ' 180#'\n",
            ZMPD_DEFAULT_VEHICLE, ZMPD_CONFIG_DIR, ZMPD_CONFIG_DIR);
}

#define ZMPD_MAX_CONFIGS 8

/* The files to read when no -c was given: the system-wide one, then the one
 * for this interface (the zmpd@IFACE unit), each only if it exists.  One
 * that exists but cannot be read is an error later, not skipped. */
static int search_configs(const char *iface, char found[2][ZMPD_PATH_MAX], const char **config)
{
    int n = 0;
    snprintf(found[0], ZMPD_PATH_MAX, "%s/zmpd.ini", ZMPD_CONFIG_DIR);
    if (access(found[0], F_OK) == 0)
        config[n++] = found[0];
    if (iface && *iface && !strchr(iface, '/') && strcmp(iface, "..") != 0 &&
        (size_t)snprintf(found[1], ZMPD_PATH_MAX, "%s/zmpd-%s.ini", ZMPD_CONFIG_DIR, iface) <
            ZMPD_PATH_MAX &&
        access(found[1], F_OK) == 0)
        config[n++] = found[1];
    return n;
}

/* "a.ini, b.ini" or what was used instead, for the start log line. */
static void describe_configs(const char *const *config, int n, int searched, char *out, size_t len)
{
    size_t at = 0;
    out[0] = '\0';
    if (n == 0) {
        snprintf(out, len, "built-in defaults (no %s/zmpd.ini)", ZMPD_CONFIG_DIR);
        return;
    }
    for (int i = 0; i < n && at < len; i++)
        at += (size_t)snprintf(out + at, len - at, "%s%s", i ? ", " : "", config[i]);
    if (searched && at < len)
        snprintf(out + at, len - at, " (found in %s)", ZMPD_CONFIG_DIR);
}

enum { OPT_VERSION = 1000, OPT_STATS };

int main(int argc, char **argv)
{
    static const struct option longopts[] = { { "interface", required_argument, NULL, 'i' },
                                              { "user", required_argument, NULL, 'u' },
                                              { "vehicle", required_argument, NULL, 'm' },
                                              { "config", required_argument, NULL, 'c' },
                                              { "binding", required_argument, NULL, 'b' },
                                              { "horizon", required_argument, NULL, 'H' },
                                              { "strategy", required_argument, NULL, 's' },
                                              { "log-level", required_argument, NULL, 'l' },
                                              { "verbose", no_argument, NULL, 'v' },
                                              { "replay", required_argument, NULL, 'r' },
                                              { "output", required_argument, NULL, 'o' },
                                              { "stats", no_argument, NULL, OPT_STATS },
                                              { "help", no_argument, NULL, 'h' },
                                              { "version", no_argument, NULL, OPT_VERSION },
                                              { NULL, 0, NULL, 0 } };
    /* Options are kept as given and applied after the config file, so the
     * command line wins whatever the order.  One slot per argv word: no
     * option can be dropped for want of room (static: still reachable on
     * the early returns below, which the leak checker would flag). */
    static const char **opt_key, **opt_val;
    opt_key = calloc((size_t)argc + 1, sizeof *opt_key);
    opt_val = calloc((size_t)argc + 1, sizeof *opt_val);
    int n_opt = 0;
    if (!opt_key || !opt_val) {
        fprintf(stderr, "zmpd: out of memory\n");
        return 1;
    }
    const char *config[ZMPD_MAX_CONFIGS];
    int n_config = 0;
    const char *iface = NULL, *replay = NULL, *output = NULL;
    int stats = 0, c;

    while ((c = getopt_long(argc, argv, "i:u:m:c:b:H:s:l:vr:o:h", longopts, NULL)) != -1) {
        const char *key = NULL;
        switch (c) {
        case 'i':
            key = "interface";
            iface = optarg;
            break;
        case 'u': key = "user"; break;
        case 'm': key = "vehicle"; break;
        case 'b': key = "binding"; break;
        case 'H': key = "horizon"; break;
        case 's': key = "strategy"; break;
        case 'l': key = "log_level"; break;
        case 'v':
            key = "log_level";
            optarg = (char *)"debug";
            break;
        case 'c':
            if (n_config == ZMPD_MAX_CONFIGS) {
                fprintf(stderr, "zmpd: more than %d --config files\n", ZMPD_MAX_CONFIGS);
                return 2;
            }
            config[n_config++] = optarg;
            break;
        case 'r': replay = optarg; break;
        case 'o': output = optarg; break;
        case OPT_STATS: stats = 1; break;
        case 'h': usage(stdout); return 0;
        case OPT_VERSION: printf("zmpd %s\n", ZMP_VERSION); return 0;
        default: usage(stderr); return 2;
        }
        if (key) {
            opt_key[n_opt] = key;
            opt_val[n_opt++] = optarg;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "zmpd: unexpected argument '%s'\n", argv[optind]);
        usage(stderr);
        return 2;
    }
    if (output && !replay) {
        fprintf(stderr, "zmpd: --output needs --replay\n");
        return 2;
    }

    zmpd_log_use_prefix(getenv("JOURNAL_STREAM") != NULL);
    static zmpd_config cfg;
    char err[600];
    zmpd_config_default(&cfg);
    static char found[2][ZMPD_PATH_MAX];
    const int searched = n_config == 0;
    if (searched)
        n_config = search_configs(iface, found, config);
    for (int i = 0; i < n_config; i++) {
        if (zmpd_config_load(config[i], &cfg, err, sizeof err) < 0) {
            fprintf(stderr, "zmpd: %s\n", err);
            return 2;
        }
    }
    char config_used[2 * ZMPD_PATH_MAX + 64];
    describe_configs(config, n_config, searched, config_used, sizeof config_used);
    for (int i = 0; i < n_opt; i++) {
        if (zmpd_config_set(&cfg, "zmpd", opt_key[i], opt_val[i], err, sizeof err) < 0) {
            fprintf(stderr, "zmpd: %s\n", err);
            return 2;
        }
    }
    free(opt_key);
    free(opt_val);
    opt_key = opt_val = NULL;
    if (zmpd_config_check(&cfg, err, sizeof err) < 0) {
        fprintf(stderr, "zmpd: %s\n", err);
        return 2;
    }
    static zmpd_binding binding;
    if (zmpd_config_load_binding(&cfg, &binding, err, sizeof err) < 0) {
        fprintf(stderr, "zmpd: %s\n", err);
        return 2;
    }
    zmpd_log_set_level((zmpd_log_level)cfg.log_level);

    if (replay) {
        zmpd_log(ZMPD_LOG_INFO, "config: %s", config_used);
        if (zmpd_replay(&cfg, replay, output, stats, err, sizeof err) < 0) {
            zmpd_log(ZMPD_LOG_ERR, "%s", err);
            return 1;
        }
        return 0;
    }

    static zmpd_app app;
    if (zmpd_app_init(&app, &cfg, err, sizeof err) < 0) {
        zmpd_log(ZMPD_LOG_ERR, "%s", err);
        return 1;
    }
    zmpd_log(ZMPD_LOG_NOTICE,
             "zmpd %s: vehicle '%s', horizon %.3f s, strategy %s, "
             "tables %zu bytes, config %s",
             ZMP_VERSION, app.tables[0].vehicle.name, cfg.horizon,
             zmpd_strategy_name(cfg.guard.strategy), zmpd_tables_bytes(&app.tables[0]),
             config_used);
    if (zmpd_app_setup(&app, err, sizeof err) < 0) {
        zmpd_log(ZMPD_LOG_ERR, "%s", err);
        zmpd_app_free(&app);
        return 1;
    }
    /* The socket is open and configured (SO_RCVBUFFORCE needed root): from
     * here on nothing needs a privilege, and a later re-open does not. */
    if (zmpd_drop_privileges(cfg.user, err, sizeof err) < 0) {
        zmpd_log(ZMPD_LOG_ERR, "%s", err);
        zmpd_app_free(&app);
        return 1;
    }
    const unsigned uid = (unsigned)getuid();
    if (zmpd_seccomp_install((zmpd_seccomp_mode)cfg.seccomp, err, sizeof err) < 0) {
        zmpd_log(ZMPD_LOG_ERR, "%s", err);
        zmpd_app_free(&app);
        return 1;
    }
    zmpd_log(ZMPD_LOG_INFO, "running as uid %u, no capabilities, seccomp %s", uid,
             cfg.seccomp == ZMPD_SECCOMP_KILL    ? "kill"
             : cfg.seccomp == ZMPD_SECCOMP_ERRNO ? "errno"
                                                 : "off");
    int rc = zmpd_app_run(&app);
    zmpd_monitor_log_stats(&app.mon);
    zmpd_app_free(&app);
    return rc;
}
