/*
 * zmp_input.c - the strict reader of a sampled input series, the CSV that
 * `zmp sim --input` plays (t_s,steer_rad,speed_mps,bank_rad, SI; written by
 * zmptools.script and by zmp-plant --trace; docs/scenarios.md).
 *
 * Strict because the series drives a safety analysis: one header, four
 * finite numbers a row, time from 0 on one sample grid, values in physical
 * ranges, and a row limit that refuses a runaway file before it is read.
 */
#define _POSIX_C_SOURCE 200809L
#include "zmp_cli.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *const columns[4] = { "t_s", "steer_rad", "speed_mps", "bank_rad" };

static int fail(char *err, size_t errlen, const char *origin, long line, const char *key,
                const char *fmt, ...)
{
    char what[160];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    if (line > 0)
        snprintf(err, errlen, "%s:%ld: %s: %s", origin, line, key, what);
    else
        snprintf(err, errlen, "%s: %s: %s", origin, key, what);
    return 2;
}

/* One field: a finite number that fills it exactly. */
static int field(const char *s, size_t len, double *out)
{
    char buf[64];
    if (len == 0 || len >= sizeof buf)
        return -1;
    memcpy(buf, s, len);
    buf[len] = '\0';
    char *end;
    errno = 0;
    const double v = strtod(buf, &end);
    if (end != buf + len || errno == ERANGE || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

/* Read one line into buf (without its end of line); 0 at end of file,
 * -1 for a line longer than the limit, else 1. */
static int read_line(FILE *f, char *buf, size_t size, size_t *len)
{
    size_t n = 0;
    int c;
    while ((c = fgetc(f)) != EOF && c != '\n') {
        if (n + 1 >= size) {
            while ((c = fgetc(f)) != EOF && c != '\n')
                ;
            return -1;
        }
        buf[n++] = (char)c;
    }
    if (c == EOF && n == 0)
        return 0;
    if (n > 0 && buf[n - 1] == '\r')
        n--;
    buf[n] = '\0';
    *len = n;
    return 1;
}

static int check_row(const double v[4], long k, double dt, double t_prev, const char *origin,
                     long line, char *err, size_t errlen)
{
    if (k > 0 && !(v[0] > t_prev))
        return fail(err, errlen, origin, line, columns[0],
                    "%.9g does not follow %.9g: time must increase", v[0], t_prev);
    if (k == 0 && fabs(v[0]) > CLI_INPUT_TIME_TOL)
        return fail(err, errlen, origin, line, columns[0], "%.9g: the series starts at 0", v[0]);
    if (k > 1 && fabs(v[0] - (double)k * dt) > CLI_INPUT_TIME_TOL + 1e-9 * v[0])
        return fail(err, errlen, origin, line, columns[0],
                    "%.9g is off the %.9g s sample grid (expected %.9g)", v[0], dt, (double)k * dt);
    if (fabs(v[1]) > CLI_INPUT_MAX_STEER)
        return fail(err, errlen, origin, line, columns[1],
                    "%.9g rad beyond +-%g rad of road-wheel angle", v[1], CLI_INPUT_MAX_STEER);
    if (!(v[2] >= ZMP_SPEED_MIN) || v[2] > CLI_INPUT_MAX_SPEED)
        return fail(err, errlen, origin, line, columns[2],
                    "%.9g m/s outside %g..%g m/s (the linear model needs motion)", v[2],
                    ZMP_SPEED_MIN, CLI_INPUT_MAX_SPEED);
    if (fabs(v[3]) > CLI_INPUT_MAX_BANK)
        return fail(err, errlen, origin, line, columns[3], "%.9g rad beyond +-%g rad of bank", v[3],
                    CLI_INPUT_MAX_BANK);
    return 0;
}

int cli_input_read_file(FILE *f, const char *origin, zmp_input **out, long *n_out, double *dt_out,
                        char *err, size_t errlen)
{
    char line[CLI_INPUT_MAX_LINE + 2];
    size_t len;
    long lineno = 1;
    int r = read_line(f, line, sizeof line, &len);
    if (r == 0)
        return fail(err, errlen, origin, 0, "header", "empty file");
    if (r < 0 || strcmp(line, "t_s,steer_rad,speed_mps,bank_rad") != 0)
        return fail(err, errlen, origin, 1, "header", "not 't_s,steer_rad,speed_mps,bank_rad'");
    zmp_input *in = NULL;
    long n = 0, cap = 0;
    double dt = 0.0, t_prev = 0.0;
    int rc = 0;
    while ((r = read_line(f, line, sizeof line, &len)) != 0) {
        lineno++;
        if (r < 0) {
            rc = fail(err, errlen, origin, lineno, "row", "longer than %d characters",
                      CLI_INPUT_MAX_LINE);
            break;
        }
        if (n >= CLI_INPUT_MAX_ROWS) {
            rc = fail(err, errlen, origin, lineno, "row", "more than %ld rows (CLI_INPUT_MAX_ROWS)",
                      (long)CLI_INPUT_MAX_ROWS);
            break;
        }
        double v[4];
        const char *p = line;
        int i;
        for (i = 0; i < 4; i++) {
            const char *e = strchr(p, ',');
            const size_t flen = e ? (size_t)(e - p) : strlen(p);
            if ((i < 3 && !e) || (i == 3 && e)) {
                rc = fail(err, errlen, origin, lineno, "row", "not 4 comma-separated fields");
                break;
            }
            if (field(p, flen, &v[i])) {
                rc = fail(err, errlen, origin, lineno, columns[i], "'%.*s' is not a finite number",
                          (int)(flen > 40 ? 40 : flen), p);
                break;
            }
            p = e ? e + 1 : p + flen;
        }
        if (rc)
            break;
        if (n == 1)
            dt = v[0];
        if (n == 1 && !(dt >= CLI_INPUT_MIN_DT && dt <= CLI_INPUT_MAX_DT)) {
            rc = fail(err, errlen, origin, lineno, columns[0],
                      "sample period %.9g s outside %g..%g s", dt, CLI_INPUT_MIN_DT,
                      CLI_INPUT_MAX_DT);
            break;
        }
        if ((rc = check_row(v, n, dt, t_prev, origin, lineno, err, errlen)))
            break;
        if (n == cap) {
            const long nc = cap ? 2 * cap : 1024;
            zmp_input *ni = realloc(in, (size_t)nc * sizeof *ni);
            if (!ni) {
                rc = fail(err, errlen, origin, lineno, "row", "out of memory");
                break;
            }
            in = ni;
            cap = nc;
        }
        in[n].steer = v[1];
        in[n].speed = v[2];
        in[n].bank = v[3];
        t_prev = v[0];
        n++;
    }
    if (!rc && ferror(f))
        rc = fail(err, errlen, origin, 0, "file", "read error");
    if (!rc && n < 2)
        rc = fail(err, errlen, origin, lineno, "row", "at least 2 samples are needed");
    if (rc) {
        free(in);
        return rc;
    }
    *out = in;
    *n_out = n;
    *dt_out = dt;
    return 0;
}

int cli_input_read(const char *path, zmp_input **out, long *n, double *dt, char *err, size_t errlen)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return fail(err, errlen, path, 0, "file", "%s", strerror(errno));
    struct stat st;
    /* A file larger than the row limit allows is refused unread. */
    if (fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode) &&
        (double)st.st_size > (double)(CLI_INPUT_MAX_ROWS + 1) * (CLI_INPUT_MAX_LINE + 1)) {
        fclose(f);
        return fail(err, errlen, path, 0, "file",
                    "%lld bytes: more than %ld rows of at most %d characters can hold",
                    (long long)st.st_size, (long)CLI_INPUT_MAX_ROWS, CLI_INPUT_MAX_LINE);
    }
    const int rc = cli_input_read_file(f, path, out, n, dt, err, errlen);
    fclose(f);
    return rc;
}
