/*
 * vehicle.c - vehicle parameters: INI loading (inih), validation with
 * file:line messages, and the static figures derived from them.
 */
#include "internal.h"

#include <ini.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SECTION "vehicle"

/* One row per key of the [vehicle] section.  Every field is a double in
 * zmp_vehicle, found by offset, so the table is the whole format. */
typedef struct key_spec {
    const char *name;
    size_t offset;
    int required;
    double def;
    const char *unit;
} key_spec;

#define F(field) offsetof(zmp_vehicle, field)
static const key_spec keys[] = {
    { "m",       F(m),       1, 0.0,  "kg" },
    { "m_s",     F(m_s),     1, 0.0,  "kg" },
    { "a",       F(a),       1, 0.0,  "m" },
    { "b",       F(b),       1, 0.0,  "m" },
    { "h",       F(h),       1, 0.0,  "m" },
    { "h_sr",    F(h_sr),    1, 0.0,  "m" },
    { "T_r",     F(t_r),     1, 0.0,  "m" },
    { "I_xx",    F(i_xx),    1, 0.0,  "kg m^2" },
    { "I_yy",    F(i_yy),    1, 0.0,  "kg m^2" },
    { "I_zz",    F(i_zz),    1, 0.0,  "kg m^2" },
    { "I_xz",    F(i_xz),    1, 0.0,  "kg m^2" },
    { "I_yz",    F(i_yz),    0, 0.0,  "kg m^2" },
    { "C_zf",    F(c_f),     1, 0.0,  "N/rad" },
    { "C_zr",    F(c_r),     1, 0.0,  "N/rad" },
    { "K_phi",   F(k_phi),   1, 0.0,  "N m/rad" },
    { "D_phi",   F(d_phi),   1, 0.0,  "N m s/rad" },
    { "g",       F(g),       1, 0.0,  "m/s^2" },
    { "sigma_f", F(sigma_f), 1, 0.0,  "m" },
    { "sigma_r", F(sigma_r), 1, 0.0,  "m" },
};
#undef F
#define NKEYS (sizeof keys / sizeof keys[0])
/* Wheelbase L of Table 1 is optional and must agree with a + b. */
#define KEY_L NKEYS
#define KEY_NAME (NKEYS + 1)

typedef struct parse_ctx {
    const char *origin;
    zmp_vehicle v;
    int line[NKEYS + 2];      /* where each key was set, 0 = absent */
    double wheelbase;
    int current_line;         /* counted by the reader, see read_line() */
    zmp_error err;            /* first error only */
    int failed;
} parse_ctx;

static double *field(zmp_vehicle *v, size_t i)
{
    return (double *)((char *)v + keys[i].offset);
}

static void vset_error(zmp_error *e, int status, const char *origin, int line,
                       const char *key, const char *fmt, va_list ap)
{
    if (!e)
        return;
    char what[256];
    vsnprintf(what, sizeof what, fmt, ap);
    e->status = status;
    e->line = line;
    snprintf(e->file, sizeof e->file, "%s", origin ? origin : "<vehicle>");
    snprintf(e->key, sizeof e->key, "%s", key ? key : "");
    if (line > 0 && key && *key)
        snprintf(e->message, sizeof e->message, "%s:%d: %s: %s", e->file, line, key, what);
    else if (line > 0)
        snprintf(e->message, sizeof e->message, "%s:%d: %s", e->file, line, what);
    else if (key && *key)
        snprintf(e->message, sizeof e->message, "%s: %s: %s", e->file, key, what);
    else
        snprintf(e->message, sizeof e->message, "%s: %s", e->file, what);
}

static void set_error(zmp_error *e, int status, const char *origin, int line,
                      const char *key, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vset_error(e, status, origin, line, key, fmt, ap);
    va_end(ap);
}

/* The first error of a parse wins: later ones are its consequences. */
static void fail(parse_ctx *c, int status, const char *key, const char *fmt, ...)
{
    if (c->failed)
        return;
    c->failed = status;
    va_list ap;
    va_start(ap, fmt);
    vset_error(&c->err, status, c->origin, c->current_line, key, fmt, ap);
    va_end(ap);
}

static int parse_number(const char *s, double *out)
{
    char *end;
    errno = 0;
    const double d = strtod(s, &end);
    if (end == s || errno == ERANGE || !isfinite(d))
        return 0;
    while (*end == ' ' || *end == '\t')
        end++;
    if (*end != '\0')
        return 0;
    *out = d;
    return 1;
}

static int handler(void *user, const char *section, const char *name,
                   const char *value)
{
    parse_ctx *c = user;
    if (c->failed)
        return 0;
    if (strcmp(section, SECTION) != 0) {
        fail(c, ZMP_E_UNKNOWN_KEY, name, "unknown section [%s] (only [" SECTION "] is defined)",
             section);
        return 0;
    }
    if (strcmp(name, "name") == 0) {
        if (c->line[KEY_NAME]) {
            fail(c, ZMP_E_DUPLICATE_KEY, name, "given twice (first on line %d)", c->line[KEY_NAME]);
            return 0;
        }
        snprintf(c->v.name, sizeof c->v.name, "%s", value);
        c->line[KEY_NAME] = c->current_line;
        return 1;
    }
    size_t i;
    int *seen;
    double *dst;
    if (strcmp(name, "L") == 0) {
        i = KEY_L;
        dst = &c->wheelbase;
    } else {
        for (i = 0; i < NKEYS; i++)
            if (strcmp(name, keys[i].name) == 0)
                break;
        if (i == NKEYS) {
            fail(c, ZMP_E_UNKNOWN_KEY, name, "unknown key");
            return 0;
        }
        dst = field(&c->v, i);
    }
    seen = &c->line[i];
    if (*seen) {
        fail(c, ZMP_E_DUPLICATE_KEY, name, "given twice (first on line %d)", *seen);
        return 0;
    }
    if (!parse_number(value, dst)) {
        fail(c, ZMP_E_NOT_NUMBER, name, "'%s' is not a finite number", value);
        return 0;
    }
    *seen = c->current_line;
    return 1;
}

/* inih's reader callback: lets us count lines so the handler knows where
 * it is (the Debian build of inih has no INI_HANDLER_LINENO). */
typedef struct text_src {
    const char *p, *end;
    parse_ctx *ctx;
} text_src;

static char *read_line(char *buf, int size, void *stream)
{
    text_src *s = stream;
    if (s->p >= s->end || size < 2)
        return NULL;
    int n = 0;
    while (s->p < s->end && n < size - 1) {
        char ch = *s->p++;
        buf[n++] = ch;
        if (ch == '\n')
            break;
    }
    buf[n] = '\0';
    s->ctx->current_line++;
    return buf;
}

static int line_of(const int *ln, const char *name);

static int check(const parse_ctx *c, int line_of_key, zmp_error *err,
                 int status, const char *key, const char *fmt, double a,
                 double b)
{
    set_error(err, status, c->origin, line_of_key, key, fmt, a, b);
    return status;
}

/* Range and consistency rules; lines come from the parse when there was
 * one (zmp_vehicle_validate passes none). */
static int validate(const zmp_vehicle *v, const parse_ctx *c, zmp_error *err)
{
    parse_ctx none;
    if (!c) {
        memset(&none, 0, sizeof none);
        none.origin = "<vehicle>";
        c = &none;
    }
    for (size_t i = 0; i < NKEYS; i++) {
        const double x = *(const double *)((const char *)v + keys[i].offset);
        if (!isfinite(x))
            return check(c, c->line[i], err, ZMP_E_NOT_NUMBER, keys[i].name,
                         "%g is not a finite number", x, 0);
    }
    struct { const char *k; double x, lo, hi; int lo_open; } r[] = {
        { "m", v->m, 0, 1e6, 1 },           { "m_s", v->m_s, 0, 1e6, 1 },
        { "a", v->a, 0, 20, 1 },            { "b", v->b, 0, 20, 1 },
        { "h", v->h, 0, 10, 1 },            { "h_sr", v->h_sr, 0, 10, 1 },
        { "T_r", v->t_r, 0, 10, 1 },        { "I_xx", v->i_xx, 0, 1e8, 1 },
        { "I_yy", v->i_yy, 0, 1e8, 1 },     { "I_zz", v->i_zz, 0, 1e8, 1 },
        { "K_phi", v->k_phi, 0, 1e9, 1 },   { "D_phi", v->d_phi, 0, 1e8, 0 },
        { "g", v->g, 0, 30, 1 },            { "sigma_f", v->sigma_f, 0, 10, 1 },
        { "sigma_r", v->sigma_r, 0, 10, 1 },
    };
    for (size_t i = 0; i < sizeof r / sizeof r[0]; i++) {
        size_t ki = 0;
        while (ki < NKEYS && strcmp(keys[ki].name, r[i].k) != 0)
            ki++;
        const int bad = r[i].lo_open ? !(r[i].x > r[i].lo) : !(r[i].x >= r[i].lo);
        if (bad || r[i].x > r[i].hi)
            return check(c, c->line[ki], err, ZMP_E_RANGE, r[i].k,
                         r[i].lo_open ? "%g is out of range (must be > %g)"
                                      : "%g is out of range (must be >= %g)",
                         r[i].x, r[i].lo);
    }
    /* line lookups by name for the rules below */
    int ln[NKEYS];
    for (size_t i = 0; i < NKEYS; i++)
        ln[i] = c->line[i];
#define L_(name) line_of(ln, name)
    if (v->c_f > 0.0 || v->c_r > 0.0) {
        const int front = v->c_f > 0.0;
        return check(c, L_(front ? "C_zf" : "C_zr"), err, ZMP_E_SIGN,
                     front ? "C_zf" : "C_zr",
                     "%g has the wrong sign: cornering stiffness is negative in the "
                     "paper's convention (F_y = C alpha), e.g. %g",
                     front ? v->c_f : v->c_r, -(front ? v->c_f : v->c_r));
    }
    if (v->c_f == 0.0 || v->c_r == 0.0)
        return check(c, L_(v->c_f == 0.0 ? "C_zf" : "C_zr"), err, ZMP_E_RANGE,
                     v->c_f == 0.0 ? "C_zf" : "C_zr",
                     "%g is out of range (must be < %g)", 0.0, 0.0);
    if (v->c_f < -1e8 || v->c_r < -1e8)
        return check(c, L_(v->c_f < -1e8 ? "C_zf" : "C_zr"), err, ZMP_E_RANGE,
                     v->c_f < -1e8 ? "C_zf" : "C_zr",
                     "%g is out of range (must be > %g)", fmin(v->c_f, v->c_r), -1e8);
    if (v->m_s > v->m)
        return check(c, L_("m_s"), err, ZMP_E_INCONSISTENT, "m_s",
                     "sprung mass %g exceeds the total mass m = %g", v->m_s, v->m);
    if (v->h_sr > v->h)
        return check(c, L_("h_sr"), err, ZMP_E_INCONSISTENT, "h_sr",
                     "%g puts the roll centre below the ground (h_sr must not exceed h = %g)",
                     v->h_sr, v->h);
    if (v->i_xz * v->i_xz >= v->i_xx * v->i_zz)
        return check(c, L_("I_xz"), err, ZMP_E_INCONSISTENT, "I_xz",
                     "|%g| makes the inertia tensor indefinite (needs I_xz^2 < I_xx I_zz = %g)",
                     v->i_xz, v->i_xx * v->i_zz);
    if (v->k_phi <= v->m_s * v->h_sr * v->g)
        return check(c, L_("K_phi"), err, ZMP_E_INCONSISTENT, "K_phi",
                     "%g cannot hold the sprung mass upright (needs K_phi > m_s h_sr g = %g)",
                     v->k_phi, v->m_s * v->h_sr * v->g);
    if (c->line[KEY_L] && fabs(c->wheelbase - (v->a + v->b)) > 1e-3)
        return check(c, c->line[KEY_L], err, ZMP_E_INCONSISTENT, "L",
                     "wheelbase %g disagrees with a + b = %g", c->wheelbase, v->a + v->b);
#undef L_
    return ZMP_OK;
}

static int line_of(const int *ln, const char *name)
{
    for (size_t i = 0; i < NKEYS; i++)
        if (strcmp(keys[i].name, name) == 0)
            return ln[i];
    return 0;
}

int zmp_vehicle_validate(const zmp_vehicle *v, zmp_error *err)
{
    if (!v)
        return ZMP_E_INVAL;
    return validate(v, NULL, err);
}

int zmp_vehicle_parse(const char *text, size_t len, const char *origin,
                      zmp_vehicle *out, zmp_error *err)
{
    if (!text || !out)
        return ZMP_E_INVAL;
    parse_ctx *c = calloc(1, sizeof *c);
    if (!c)
        return ZMP_E_NOMEM;
    c->origin = origin ? origin : "<vehicle>";
    for (size_t i = 0; i < NKEYS; i++)
        *field(&c->v, i) = keys[i].def;

    text_src src = { text, text + len, c };
    const int rc = ini_parse_stream(read_line, &src, handler, c);
    int status = ZMP_OK;
    if (c->failed) {
        status = c->failed;
        if (err)
            *err = c->err;
    } else if (rc != 0) {
        /* A line inih could not read as "key = value" or "[section]". */
        c->current_line = rc > 0 ? rc : 0;
        fail(c, ZMP_E_SYNTAX, NULL, "syntax error (expected 'key = value' or '[section]')");
        status = ZMP_E_SYNTAX;
        if (err)
            *err = c->err;
    } else {
        for (size_t i = 0; i < NKEYS; i++) {
            if (keys[i].required && !c->line[i]) {
                set_error(err, ZMP_E_MISSING_KEY, c->origin, 0, keys[i].name,
                          "missing required key in [" SECTION "] (%s)", keys[i].unit);
                status = ZMP_E_MISSING_KEY;
                break;
            }
        }
        if (status == ZMP_OK)
            status = validate(&c->v, c, err);
    }
    if (status == ZMP_OK)
        *out = c->v;
    free(c);
    return status;
}

int zmp_vehicle_load(const char *path, zmp_vehicle *out, zmp_error *err)
{
    if (!path || !out)
        return ZMP_E_INVAL;
    FILE *f = fopen(path, "rb");
    if (!f) {
        set_error(err, ZMP_E_IO, path, 0, NULL, "cannot open: %s", strerror(errno));
        return ZMP_E_IO;
    }
    /* Vehicle files are a few hundred bytes; 64 KiB is a generous bound
     * that keeps a wrong path (say, a log file) from being slurped. */
    enum { MAX_FILE = 64 * 1024 };
    char *buf = malloc(MAX_FILE + 1);
    if (!buf) {
        fclose(f);
        return ZMP_E_NOMEM;
    }
    size_t n = fread(buf, 1, MAX_FILE + 1, f);
    const int bad = ferror(f);
    fclose(f);
    if (bad || n > MAX_FILE) {
        set_error(err, ZMP_E_IO, path, 0, NULL,
                  bad ? "read error" : "larger than 64 KiB: not a vehicle file");
        free(buf);
        return ZMP_E_IO;
    }
    int rc = zmp_vehicle_parse(buf, n, path, out, err);
    free(buf);
    return rc;
}

double zmp_vehicle_ssf(const zmp_vehicle *v)
{
    return v->t_r / (2.0 * v->h);
}

int zmp_vehicle_understeer(const zmp_vehicle *v, double *k_us, double *v_crit)
{
    if (!v || !k_us || !v_crit)
        return ZMP_E_INVAL;
    const double L = v->a + v->b;
    const double cf = -v->c_f, cr = -v->c_r;   /* positive stiffnesses */
    /* Steady-state cornering: delta = L/R + K_us a_y, with
     * K_us = m/L (b/C_f - a/C_r). */
    const double k = v->m / L * (v->b / cf - v->a / cr);
    *k_us = k;
    *v_crit = k < 0.0 ? sqrt(-L / k) : 0.0;
    return ZMP_OK;
}
