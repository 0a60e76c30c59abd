/*
 * zmp.c - the analysis CLI: dispatch to subcommands and the helpers they
 * share.  Each subcommand parses its own options (getopt_long) and prints
 * its --help with worked examples.
 */
#define _GNU_SOURCE
#include "zmp_cli.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static void usage(FILE *f)
{
    fprintf(f,
            "zmp %s - rollover prediction with the previewed lateral zero-moment point\n"
            "\n"
            "usage: zmp <command> [options]   (zmp <command> --help for each)\n"
            "\n"
            "commands:\n"
            "  info    static figures of a vehicle: SSF, understeer, modes, yZMP margins\n"
            "  table   per-speed preview rows as CSV, or as const C arrays for a target\n"
            "  bode    frequency response from steering to current and previewed yZMP\n"
            "  sim     simulate a manoeuvre with the corrective guard in the loop\n"
            "  sweep   minimum preview over amplitude x frequency (x speed) grids\n"
            "  peaks   peak current yZMP against preview for one manoeuvre (Fig. 5)\n"
            "\n"
            "examples:\n"
            "  zmp info  --vehicle vehicles/gmc2500-1989.ini --speed 26.8\n"
            "  zmp sim   --vehicle vehicles/gmc2500-1989.ini --maneuver 1 --amplitude -8.5 \\\n"
            "            --frequency 0.55 --preview 0.33 > run.csv\n"
            "  zmp sweep --vehicle vehicles/gmc2500-1989.ini --maneuver 1 \\\n"
            "            --amplitude -24:-2:1 --frequency 0.15:1.2:0.025 > grid.csv\n",
            ZMP_VERSION);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    const char *c = argv[1];
    if (!strcmp(c, "-h") || !strcmp(c, "--help") || !strcmp(c, "help")) {
        usage(stdout);
        return 0;
    }
    if (!strcmp(c, "--version")) {
        printf("zmp %s\n", ZMP_VERSION);
        return 0;
    }
    static const struct {
        const char *name;
        int (*fn)(int, char **);
    } cmds[] = {
        { "info", cmd_info }, { "table", cmd_table }, { "bode", cmd_bode },
        { "sim", cmd_sim },   { "sweep", cmd_sweep }, { "peaks", cmd_peaks },
    };
    for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++)
        if (!strcmp(c, cmds[i].name))
            return cmds[i].fn(argc - 1, argv + 1);
    fprintf(stderr, "zmp: unknown command '%s'\n\n", c);
    usage(stderr);
    return 2;
}

static int verror(int code, const char *cmd, const char *fmt, va_list ap)
{
    fprintf(stderr, "zmp %s: ", cmd);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    return code;
}

int cli_usage_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    verror(2, cmd, fmt, ap);
    va_end(ap);
    fprintf(stderr, "try 'zmp %s --help'\n", cmd);
    return 2;
}

int cli_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int rc = verror(1, cmd, fmt, ap);
    va_end(ap);
    return rc;
}

int cli_number(const char *cmd, const char *opt, const char *s, double *out)
{
    char *end;
    errno = 0;
    double d = strtod(s, &end);
    if (end == s || *end != '\0' || errno == ERANGE || !isfinite(d))
        return cli_usage_error(cmd, "%s: '%s' is not a number", opt, s);
    *out = d;
    return 0;
}

int cli_int(const char *cmd, const char *opt, const char *s, int *out)
{
    return cli_int_in(cmd, opt, s, 0, 1000000, out);
}

int cli_int_in(const char *cmd, const char *opt, const char *s, int lo, int hi, int *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno == ERANGE || v < lo || v > hi)
        return cli_usage_error(cmd, "%s: '%s' is not an integer in [%d, %d]", opt, s, lo, hi);
    *out = (int)v;
    return 0;
}

int cli_list_parse(const char *cmd, const char *opt, const char *s, cli_list *out)
{
    char buf[512];
    if (strlen(s) >= sizeof buf)
        return cli_usage_error(cmd, "%s: list too long", opt);
    strcpy(buf, s);
    out->n = 0;
    char *colon = strchr(buf, ':');
    if (colon) {
        char *p2 = strchr(colon + 1, ':');
        if (!p2)
            return cli_usage_error(cmd, "%s: range is START:STOP:STEP, got '%s'", opt, s);
        *colon = *p2 = '\0';
        double a, b, st;
        if (cli_number(cmd, opt, buf, &a) || cli_number(cmd, opt, colon + 1, &b) ||
            cli_number(cmd, opt, p2 + 1, &st))
            return 2;
        if (!(st > 0.0))
            return cli_usage_error(cmd, "%s: STEP must be positive, got '%s'", opt, p2 + 1);
        /* b - a and the quotient can overflow although each is finite
         * (0:1e308:1e-300): bound the count as a double before any cast. */
        const double span = (b - a) / st;
        if (!isfinite(span) || span > CLI_MAX_LIST)
            return cli_usage_error(cmd, "%s: more than %d values in %s", opt, CLI_MAX_LIST, s);
        if (span < -1e-9)
            return cli_usage_error(cmd, "%s: STOP is below START in %s", opt, s);
        /* Inclusive of STOP despite rounding: 0.15:1.2:0.025 has 43 points. */
        const long n = (long)floor(span + 1e-6) + 1;
        if (n > CLI_MAX_LIST)
            return cli_usage_error(cmd, "%s: more than %d values in %s", opt, CLI_MAX_LIST, s);
        for (long i = 0; i < n; i++) {
            double v = a + (double)i * st;
            /* Print-friendly grid values: 0.15 + 2 * 0.025 is 0.2, not 0.19999. */
            v = round(v * 1e9) / 1e9;
            out->v[out->n++] = v;
        }
        return 0;
    }
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        if (out->n >= CLI_MAX_LIST)
            return cli_usage_error(cmd, "%s: more than %d values", opt, CLI_MAX_LIST);
        if (cli_number(cmd, opt, tok, &out->v[out->n]))
            return 2;
        out->n++;
    }
    if (out->n == 0)
        return cli_usage_error(cmd, "%s: empty list", opt);
    return 0;
}

int cli_out_open(const char *cmd, const char *path, cli_out *o)
{
    o->f = NULL;
    if (snprintf(o->path, sizeof o->path, "%s", path) >= (int)sizeof o->path ||
        snprintf(o->tmp, sizeof o->tmp, "%s.XXXXXX", path) >= (int)sizeof o->tmp)
        return cli_error(cmd, "%s: path too long", path);
    const int fd = mkstemp(o->tmp);
    if (fd < 0)
        return cli_error(cmd, "cannot write %s: %s", path, strerror(errno));
    /* mkstemp makes 0600; an output file is as readable as any other. */
    const mode_t mask = umask(0);
    umask(mask);
    if (fchmod(fd, 0666 & ~mask) < 0 || !(o->f = fdopen(fd, "w"))) {
        const int e = errno;
        close(fd);
        unlink(o->tmp);
        return cli_error(cmd, "cannot write %s: %s", path, strerror(e));
    }
    return 0;
}

void cli_out_abort(cli_out *o)
{
    if (o->f) {
        fclose(o->f);
        o->f = NULL;
        unlink(o->tmp);
    }
}

int cli_out_commit(const char *cmd, cli_out *o)
{
    const int bad = ferror(o->f) | fflush(o->f) | fsync(fileno(o->f));
    const int e = errno;
    if (fclose(o->f) != 0 || bad) {
        o->f = NULL;
        unlink(o->tmp);
        return cli_error(cmd, "writing %s failed: %s", o->path, strerror(bad ? e : errno));
    }
    o->f = NULL;
    if (rename(o->tmp, o->path) < 0) {
        const int re = errno;
        unlink(o->tmp);
        return cli_error(cmd, "cannot write %s: %s", o->path, strerror(re));
    }
    return 0;
}

int cli_c_identifier(const char *s)
{
    if (!isalpha((unsigned char)*s) || strlen(s) > 48)
        return 0;
    for (; *s; s++)
        if (!isalnum((unsigned char)*s) && *s != '_')
            return 0;
    return 1;
}

int cli_plain_file_name(const char *s)
{
    if (!*s || strlen(s) > 200)
        return 0;
    for (; *s; s++)
        if (!isalnum((unsigned char)*s) && !strchr("._-+", *s))
            return 0;
    return 1;
}

int cli_vehicle(const char *cmd, const char *path, zmp_vehicle *v)
{
    if (!path)
        return cli_usage_error(cmd, "--vehicle FILE is required");
    zmp_error e;
    memset(&e, 0, sizeof e);
    int rc = zmp_vehicle_load(path, v, &e);
    if (rc != ZMP_OK) {
        fprintf(stderr, "zmp %s: %s\n", cmd, e.message[0] ? e.message : zmp_strerror(rc));
        return 1;
    }
    return 0;
}

int cli_model_kind(int tire_lag, int rigid)
{
    return rigid ? ZMP_MODEL_RIGID : tire_lag ? ZMP_MODEL_ROLL_LAG : ZMP_MODEL_ROLL;
}

const char *cli_guard_state_name(zmp_guard_state s)
{
    switch (s) {
    case ZMP_GUARD_DRIVER: return "DRIVER";
    case ZMP_GUARD_RETURNING: return "RETURNING";
    case ZMP_GUARD_COUNTERING: return "COUNTERING";
    case ZMP_GUARD_HOLD: return "HOLD";
    case ZMP_GUARD_MPC: return "MPC";
    case ZMP_GUARD_BRAKING: return "BRAKING";
    case ZMP_GUARD_BRAKE_RELEASE: return "BRAKE_RELEASE";
    }
    return "?";
}
