/*
 * binding.c - the binding file: a small INI reader that keeps line
 * numbers for every message, the validation of what it describes, and the
 * bit-field arithmetic of the generic decoder.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "binding.h"
#include "frames.h"

/* ---- names ----------------------------------------------------------------- */
typedef struct qname {
    const char *name;
    zmpd_quantity q;
    int wheel;
} qname;

/* Input names, then COVESA VSS (Vehicle Signal Specification 4.x) leaves
 * for the same quantities. */
static const qname qnames[] = {
    { "road_wheel_angle", ZMPD_Q_STEER, 0 },
    { "steering_wheel_angle", ZMPD_Q_STEER, 1 },
    { "speed", ZMPD_Q_SPEED, 0 },
    { "yaw_rate", ZMPD_Q_YAW_RATE, 0 },
    { "lat_accel", ZMPD_Q_LAT_ACCEL, 0 },
    { "roll_rate", ZMPD_Q_ROLL_RATE, 0 },
    { "roll_angle", ZMPD_Q_ROLL_ANGLE, 0 },
    { "bank", ZMPD_Q_BANK, 0 },
    { "Vehicle.Chassis.SteeringWheel.Angle", ZMPD_Q_STEER, 1 },
    { "Vehicle.Speed", ZMPD_Q_SPEED, 0 },
    { "Vehicle.AngularVelocity.Yaw", ZMPD_Q_YAW_RATE, 0 },
    { "Vehicle.Acceleration.Lateral", ZMPD_Q_LAT_ACCEL, 0 },
    { "Vehicle.AngularVelocity.Roll", ZMPD_Q_ROLL_RATE, 0 },
};
#define N_QNAMES (sizeof qnames / sizeof qnames[0])

const char *zmpd_quantity_name(zmpd_quantity q)
{
    static const char *const names[ZMPD_Q_COUNT] = { "steering",  "speed",     "yaw_rate",
                                                     "lat_accel", "roll_rate", "roll_angle",
                                                     "bank" };
    return (unsigned)q < ZMPD_Q_COUNT ? names[q] : "?";
}

/* ---- bit fields ----------------------------------------------------------- */
int zmpd_field_setup(zmpd_field *f, unsigned nbytes)
{
    if (f->length < 1 || f->length > 64 || f->start > 63 || nbytes < 1 || nbytes > 8)
        return -1;
    const unsigned nbits = 8u * nbytes;
    unsigned lsb; /* position of the LSB in the 64-bit word */
    if (!f->motorola) {
        /* Little-endian word: DBC bit n is word bit n. */
        if ((unsigned)f->start + f->length > nbits)
            return -1;
        lsb = f->start;
    } else {
        /* Big-endian word of 8 bytes: the MSB of byte 0 is word bit 63.
         * DBC numbers Motorola start bits as byte * 8 + bit in byte, MSB
         * first; msb is its distance from word bit 63. */
        unsigned msb = (f->start / 8u) * 8u + (7u - f->start % 8u);
        if (msb + f->length > nbits)
            return -1;
        lsb = 64u - (msb + f->length);
    }
    f->shift = (uint8_t)lsb;
    f->mask = f->length == 64 ? UINT64_MAX : ((UINT64_C(1) << f->length) - 1u);
    return 0;
}

zmpd_words zmpd_words_of(const uint8_t d[8])
{
    zmpd_words w = { 0, 0 };
    for (int i = 0; i < 8; i++) {
        w.be = (w.be << 8) | d[i];
        w.le |= (uint64_t)d[i] << (8 * i);
    }
    return w;
}

uint64_t zmpd_field_raw(const zmpd_field *f, const uint8_t d[8])
{
    return zmpd_field_cut(f, zmpd_words_of(d));
}

int64_t zmpd_field_signed(const zmpd_field *f, uint64_t raw)
{
    const uint64_t sign = UINT64_C(1) << (f->length - 1);
    if (!f->is_signed)
        return raw > (uint64_t)INT64_MAX ? INT64_MAX : (int64_t)raw;
    if (!(raw & sign))
        return (int64_t)raw;
    /* Two's complement without an implementation-defined conversion:
     * -(magnitude - 1) - 1. */
    return -(int64_t)(~raw & (f->mask >> 1)) - 1;
}

double zmpd_field_double(const zmpd_field *f, uint64_t raw)
{
    if (f->is_signed)
        return (double)zmpd_field_signed(f, raw);
    return (double)raw;
}

double zmpd_field_value(const zmpd_field *f, const uint8_t data[8])
{
    return zmpd_field_double(f, zmpd_field_raw(f, data));
}

/* ---- matching ------------------------------------------------------------ */
int zmpd_binding_find(const zmpd_binding *b, uint32_t id, unsigned flags)
{
    const uint8_t ext = (flags & ZMPD_FRAME_EFF) ? 1 : 0;
    for (int i = 0; i < b->n_msg; i++) {
        const zmpd_bmsg *m = &b->msg[i];
        if (m->ext == ext && ((id ^ m->id) & m->match_mask) == 0)
            return i;
    }
    return -1;
}

int zmpd_binding_filters(const zmpd_binding *b, uint32_t *ids, uint32_t *masks, int max)
{
    /* Linux can_filter flag bits, kept here so that this file needs no
     * socket headers. */
    const uint32_t eff = 0x80000000u, rtr = 0x40000000u;
    int n = 0;
    for (int i = 0; i < b->n_msg && n < max; i++, n++) {
        ids[n] = b->msg[i].id | (b->msg[i].ext ? eff : 0);
        masks[n] = b->msg[i].match_mask | eff | rtr;
    }
    return n;
}

/* ---- the INI reader ------------------------------------------------------- */
#define LINE_MAX_LEN 512

typedef struct parser {
    const char *file;
    char *err;
    size_t errlen;
    zmpd_binding *b;
    int line;
    /* The section being read. */
    enum { S_NONE, S_BINDING, S_OUTPUT, S_MESSAGE, S_INPUT } kind;
    int sec_line;
    unsigned seen; /* keys given in this section (bits) */
    zmpd_bmsg *m;  /* S_MESSAGE */
    int m_line[ZMPD_BIND_MAX_MSGS];
    unsigned m_seen[ZMPD_BIND_MAX_MSGS];
    /* Inputs wait for the end of the file: their message may come later. */
    struct pin {
        zmpd_binput in;
        char msg[ZMPD_BIND_NAME_MAX];
        int line, msg_line;
        unsigned seen;
        char section[64];
    } pin[ZMPD_Q_COUNT + 1];
    int n_pin;
    char sample[ZMPD_BIND_NAME_MAX];
    int sample_line, ratio_line;
    int out_line[ZMPD_OUT_COUNT];
} parser;

static int perr(parser *p, int line, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

static int perr(parser *p, int line, const char *key, const char *fmt, ...)
{
    char what[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    if (key)
        snprintf(p->err, p->errlen, "%s:%d: %s: %s", p->file, line, key, what);
    else
        snprintf(p->err, p->errlen, "%s:%d: %s", p->file, line, what);
    return -1;
}

static int parse_num(const char *v, double *out)
{
    char *end;
    errno = 0;
    double d = strtod(v, &end);
    if (end == v || *end || errno == ERANGE || !isfinite(d))
        return -1;
    *out = d;
    return 0;
}

static int parse_int(const char *v, long long lo, long long hi, long long *out)
{
    char *end;
    errno = 0;
    long long x = strtoll(v, &end, 0);
    if (end == v || *end || errno == ERANGE || x < lo || x > hi)
        return -1;
    *out = x;
    return 0;
}

/* An id: extended when above 0x7FF or written with eight hex digits
 * (candump's way of printing a 29-bit id). */
static int parse_id(const char *v, uint32_t *id, uint8_t *ext)
{
    long long x;
    if (parse_int(v, 0, 0x1FFFFFFF, &x) < 0)
        return -1;
    *id = (uint32_t)x;
    size_t digits = (v[0] == '0' && (v[1] == 'x' || v[1] == 'X')) ? strlen(v + 2) : 0;
    *ext = (x > 0x7FF || digits == 8) ? 1 : 0;
    return 0;
}

/* Field keys come as PREFIX start_bit, length, byte_order, signed. */
enum { FK_START = 0, FK_LENGTH, FK_ORDER, FK_SIGNED, FK_COUNT };
static const char *const fkeys[FK_COUNT] = { "start_bit", "length", "byte_order", "signed" };

/* 1 when key is PREFIX + one of fkeys and was applied, 0 when it is not a
 * field key, -1 on error. */
static int field_key(parser *p, zmpd_field *f, const char *prefix, const char *key, const char *val,
                     unsigned *seen, unsigned bit0)
{
    size_t pl = strlen(prefix);
    if (strncmp(key, prefix, pl) != 0)
        return 0;
    const char *k = key + pl;
    long long x;
    for (int i = 0; i < FK_COUNT; i++) {
        if (strcmp(k, fkeys[i]) != 0)
            continue;
        if (*seen & (1u << (bit0 + (unsigned)i)))
            return perr(p, p->line, key, "given twice in this section");
        *seen |= 1u << (bit0 + (unsigned)i);
        switch (i) {
        case FK_START:
            if (parse_int(val, 0, 63, &x) < 0)
                return perr(p, p->line, key, "'%s' is not a bit number 0..63", val);
            f->start = (uint8_t)x;
            return 1;
        case FK_LENGTH:
            if (parse_int(val, 1, 64, &x) < 0)
                return perr(p, p->line, key, "'%s' is not a length of 1..64 bits", val);
            f->length = (uint8_t)x;
            return 1;
        case FK_ORDER:
            if (strcmp(val, "intel") == 0 || strcmp(val, "little_endian") == 0)
                f->motorola = 0;
            else if (strcmp(val, "motorola") == 0 || strcmp(val, "big_endian") == 0)
                f->motorola = 1;
            else
                return perr(p, p->line, key, "'%s' is not intel or motorola", val);
            return 1;
        default:
            if (strcmp(val, "0") && strcmp(val, "1"))
                return perr(p, p->line, key, "'%s' is not 0 or 1", val);
            f->is_signed = val[0] == '1';
            return 1;
        }
    }
    return 0;
}

/* Key bits of a message section after the three field groups (0..11). */
enum { MK_ID = 12, MK_PGN, MK_SA, MK_LENGTH, MK_CYCLE, MK_MOD, MK_CKIND, MK_USED, MK_UNUSED };

static int message_key(parser *p, const char *key, const char *val)
{
    zmpd_bmsg *m = p->m;
    int r;
    if ((r = field_key(p, &m->counter, "counter_", key, val, &p->seen, 0)) != 0)
        return r < 0 ? -1 : 0;
    if ((r = field_key(p, &m->checksum, "checksum_", key, val, &p->seen, 4)) != 0)
        return r < 0 ? -1 : 0;
    if ((r = field_key(p, &m->mux, "mux_", key, val, &p->seen, 8)) != 0)
        return r < 0 ? -1 : 0;
    static const char *const keys[] = { "id",
                                        "pgn",
                                        "source_address",
                                        "length",
                                        "cycle_ms",
                                        "counter_modulus",
                                        "checksum_kind",
                                        "used_bits",
                                        "unused_bits" };
    int k = -1;
    for (int i = 0; i < (int)(sizeof keys / sizeof keys[0]); i++)
        if (strcmp(key, keys[i]) == 0)
            k = MK_ID + i;
    if (k < 0)
        return perr(p, p->line, key, "unknown key in [message %s]", m->name);
    if (p->seen & (1u << k))
        return perr(p, p->line, key, "given twice in this section");
    p->seen |= 1u << k;
    long long x;
    switch (k) {
    case MK_ID:
        if (parse_id(val, &m->id, &m->ext) < 0)
            return perr(p, p->line, key, "'%s' is not a CAN id (0..0x1FFFFFFF)", val);
        return 0;
    case MK_PGN:
        if (parse_int(val, 0, 0x3FFFF, &x) < 0)
            return perr(p, p->line, key, "'%s' is not a J1939 PGN (0..262143)", val);
        m->j1939 = 1;
        m->id = (uint32_t)x << 8;
        return 0;
    case MK_SA:
        if (parse_int(val, 0, 253, &x) < 0)
            return perr(p, p->line, key, "'%s' is not a J1939 source address (0..253)", val);
        m->id = (m->id & ~0xFFu) | (uint32_t)x;
        m->match_mask = 0xFFu; /* marks the filter; completed at the end */
        return 0;
    case MK_LENGTH:
        if (parse_int(val, 1, 8, &x) < 0)
            return perr(p, p->line, key, "'%s' is not a frame length of 1..8 bytes", val);
        m->length = (uint8_t)x;
        return 0;
    case MK_CYCLE:
        if (parse_int(val, 1, 60000, &x) < 0)
            return perr(p, p->line, key, "'%s' is not a cycle time of 1..60000 ms", val);
        m->cycle_ns = (int64_t)x * 1000000;
        return 0;
    case MK_MOD:
        if (parse_int(val, 2, 65536, &x) < 0)
            return perr(p, p->line, key, "'%s' is not a modulus of 2..65536", val);
        m->counter_mod = (unsigned)x;
        return 0;
    case MK_CKIND:
        if (strcmp(val, "zmp_crc8") == 0)
            m->checksum_kind = ZMPD_CSUM_ZMP_CRC8;
        else if (strcmp(val, "toyota") == 0)
            m->checksum_kind = ZMPD_CSUM_TOYOTA;
        else
            return perr(p, p->line, key,
                        "'%s' is not zmp_crc8 or toyota (others are "
                        "not supported: leave the checksum out)",
                        val);
        return 0;
    case MK_USED: {
        if (strlen(val) != 16)
            return perr(p, p->line, key, "'%s' is not 16 hex digits (8 bytes)", val);
        for (int i = 0; i < 8; i++) {
            char hx[3] = { val[2 * i], val[2 * i + 1], 0 };
            char *end;
            unsigned long v = strtoul(hx, &end, 16);
            if (*end || !hx[0] || hx[0] == '+' || hx[0] == '-' || hx[1] == '+' || hx[1] == '-')
                return perr(p, p->line, key, "'%s' is not 16 hex digits (8 bytes)", val);
            m->used[i] = (uint8_t)v;
        }
        return 0;
    }
    default:
        if (strcmp(val, "zero") == 0)
            m->strict_unused = 1;
        else if (strcmp(val, "ignore") == 0)
            m->strict_unused = 0;
        else
            return perr(p, p->line, key, "'%s' is not zero or ignore", val);
        return 0;
    }
}

enum {
    IK_MESSAGE = 4,
    IK_SIGNAL,
    IK_FACTOR,
    IK_OFFSET,
    IK_MIN,
    IK_MAX,
    IK_UNIT,
    IK_SCALE,
    IK_INVERT,
    IK_MUX
};

static int input_key(parser *p, struct pin *in, const char *key, const char *val)
{
    int r = field_key(p, &in->in.f, "", key, val, &in->seen, 0);
    if (r)
        return r < 0 ? -1 : 0;
    static const char *const keys[] = { "message", "signal", "factor", "offset", "minimum",
                                        "maximum", "unit",   "scale",  "invert", "mux_value" };
    int k = -1;
    for (int i = 0; i < (int)(sizeof keys / sizeof keys[0]); i++)
        if (strcmp(key, keys[i]) == 0)
            k = IK_MESSAGE + i;
    if (k < 0)
        return perr(p, p->line, key, "unknown key in [%s]", in->section);
    if (in->seen & (1u << k))
        return perr(p, p->line, key, "given twice in this section");
    in->seen |= 1u << k;
    double d;
    long long x;
    switch (k) {
    case IK_MESSAGE:
    case IK_SIGNAL: {
        char *dst = k == IK_MESSAGE ? in->msg : in->in.signal;
        if (!*val || strlen(val) >= ZMPD_BIND_NAME_MAX)
            return perr(p, p->line, key, "needs a name of 1..%d characters",
                        ZMPD_BIND_NAME_MAX - 1);
        memcpy(dst, val, strlen(val) + 1);
        if (k == IK_MESSAGE)
            in->msg_line = p->line;
        return 0;
    }
    case IK_UNIT: return 0; /* the DBC's unit, for the reader; scale says what it is */
    case IK_INVERT:
        if (strcmp(val, "0") && strcmp(val, "1"))
            return perr(p, p->line, key, "'%s' is not 0 or 1", val);
        in->in.invert = val[0] == '1';
        return 0;
    case IK_MUX:
        if (parse_int(val, 0, 32767, &x) < 0)
            return perr(p, p->line, key, "'%s' is not a multiplexer value 0..32767", val);
        in->in.mux_value = (int16_t)x;
        return 0;
    default:
        if (parse_num(val, &d) < 0)
            return perr(p, p->line, key, "'%s' is not a finite number", val);
        if ((k == IK_FACTOR || k == IK_SCALE) && (d == 0.0 || fabs(d) > 1e12 || fabs(d) < 1e-12))
            return perr(p, p->line, key, "%g: must be non-zero, 1e-12..1e12 in magnitude", d);
        if (k == IK_FACTOR)
            in->in.factor = d;
        else if (k == IK_OFFSET)
            in->in.offset = d;
        else if (k == IK_MIN)
            in->in.raw_min = d; /* physical until the end */
        else if (k == IK_MAX)
            in->in.raw_max = d;
        else
            in->in.scale = d;
        return 0;
    }
}

enum { BK_NAME = 0, BK_DBC, BK_SAMPLE, BK_RATIO };

static int binding_key(parser *p, const char *key, const char *val)
{
    static const char *const keys[] = { "name", "dbc", "sample_on", "steering_ratio" };
    int k = -1;
    for (int i = 0; i < 4; i++)
        if (strcmp(key, keys[i]) == 0)
            k = i;
    if (k < 0)
        return perr(p, p->line, key, "unknown key in [binding]");
    if (p->seen & (1u << k))
        return perr(p, p->line, key, "given twice in this section");
    p->seen |= 1u << k;
    zmpd_binding *b = p->b;
    switch (k) {
    case BK_NAME:
        if (strlen(val) >= sizeof b->name)
            return perr(p, p->line, key, "longer than %zu characters", sizeof b->name - 1);
        memcpy(b->name, val, strlen(val) + 1);
        return 0;
    case BK_DBC:
        if (strlen(val) >= sizeof b->dbc)
            return perr(p, p->line, key, "longer than %zu characters", sizeof b->dbc - 1);
        memcpy(b->dbc, val, strlen(val) + 1);
        return 0;
    case BK_SAMPLE:
        if (!*val || strlen(val) >= sizeof p->sample)
            return perr(p, p->line, key, "needs a message name");
        memcpy(p->sample, val, strlen(val) + 1);
        p->sample_line = p->line;
        return 0;
    default: {
        double d;
        if (parse_num(val, &d) < 0 || d < 1.0 || d > 100.0)
            return perr(p, p->line, key, "'%s' is not a ratio in [1, 100]", val);
        b->steering_ratio = d;
        p->ratio_line = p->line;
        return 0;
    }
    }
}

static const char *const out_names[ZMPD_OUT_COUNT] = { "status", "correction", "diag", "brake" };

static int output_key(parser *p, const char *key, const char *val)
{
    for (int i = 0; i < ZMPD_OUT_COUNT; i++) {
        if (strcmp(key, out_names[i]) != 0)
            continue;
        if (p->seen & (1u << i))
            return perr(p, p->line, key, "given twice in this section");
        p->seen |= 1u << i;
        if (parse_id(val, &p->b->out[i].id, &p->b->out[i].ext) < 0)
            return perr(p, p->line, key, "'%s' is not a CAN id (0..0x1FFFFFFF)", val);
        p->out_line[i] = p->line;
        p->b->out_set |= 1u << i;
        return 0;
    }
    return perr(p, p->line, key, "unknown key in [output] (status, correction, diag, brake)");
}

static int lookup_input(const char *name, const qname **out)
{
    for (size_t i = 0; i < N_QNAMES; i++)
        if (strcmp(name, qnames[i].name) == 0) {
            *out = &qnames[i];
            return 0;
        }
    return -1;
}

/* Close the section being read (message sections are checked here). */
static int end_section(parser *p)
{
    /* Inputs are checked at the end: their message may come later. */
    if (p->kind == S_MESSAGE)
        p->m_seen[p->b->n_msg - 1] = p->seen;
    p->kind = S_NONE;
    p->seen = 0;
    return 0;
}

static int begin_section(parser *p, const char *name)
{
    end_section(p);
    p->sec_line = p->line;
    zmpd_binding *b = p->b;
    if (strcmp(name, "binding") == 0) {
        p->kind = S_BINDING;
        return 0;
    }
    if (strcmp(name, "output") == 0) {
        p->kind = S_OUTPUT;
        return 0;
    }
    if (strncmp(name, "message ", 8) == 0) {
        const char *mn = name + 8;
        while (*mn == ' ')
            mn++;
        if (!*mn || strlen(mn) >= ZMPD_BIND_NAME_MAX)
            return perr(p, p->line, NULL, "[%s]: a message needs a name of 1..%d characters", name,
                        ZMPD_BIND_NAME_MAX - 1);
        for (int i = 0; i < b->n_msg; i++)
            if (strcmp(b->msg[i].name, mn) == 0)
                return perr(p, p->line, NULL, "[%s]: message given twice (first at line %d)", name,
                            p->m_line[i]);
        if (b->n_msg >= ZMPD_BIND_MAX_MSGS)
            return perr(p, p->line, NULL, "[%s]: more than %d messages", name, ZMPD_BIND_MAX_MSGS);
        zmpd_bmsg *m = &b->msg[b->n_msg];
        memset(m, 0, sizeof *m);
        memcpy(m->name, mn, strlen(mn) + 1);
        memset(m->used, 0xff, sizeof m->used);
        p->m_line[b->n_msg] = p->line;
        b->n_msg++;
        p->m = m;
        p->kind = S_MESSAGE;
        return 0;
    }
    if (strncmp(name, "input ", 6) == 0) {
        const char *in = name + 6;
        while (*in == ' ')
            in++;
        const qname *q;
        if (lookup_input(in, &q) < 0)
            return perr(p, p->line, NULL,
                        "[%s]: unknown input (road_wheel_angle, "
                        "steering_wheel_angle, speed, yaw_rate, lat_accel, roll_rate, "
                        "roll_angle, bank, or their VSS names)",
                        name);
        for (int i = 0; i < p->n_pin; i++)
            if (p->pin[i].in.quantity == q->q)
                return perr(p, p->line, NULL, "[%s]: %s is already bound at line %d", name,
                            zmpd_quantity_name(q->q), p->pin[i].line);
        struct pin *pi = &p->pin[p->n_pin++];
        memset(pi, 0, sizeof *pi);
        pi->in.quantity = (uint8_t)q->q;
        pi->in.wheel = (uint8_t)q->wheel;
        pi->in.mux_value = -1;
        pi->in.scale = 1.0;
        pi->in.raw_min = -INFINITY;
        pi->in.raw_max = INFINITY;
        pi->line = p->line;
        snprintf(pi->section, sizeof pi->section, "%s", name);
        p->kind = S_INPUT;
        return 0;
    }
    return perr(p, p->line, NULL,
                "[%s]: unknown section (binding, output, message NAME, "
                "input NAME)",
                name);
}

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    char *e = s + strlen(s);
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r' || e[-1] == '\n'))
        *--e = '\0';
    return s;
}

static int parse_line(parser *p, char *s)
{
    s = trim(s);
    if (!*s || *s == ';' || *s == '#')
        return 0;
    /* An inline comment starts with ; or # after white space. */
    for (char *c = s + 1; *c; c++)
        if ((*c == ';' || *c == '#') && (c[-1] == ' ' || c[-1] == '\t')) {
            *c = '\0';
            s = trim(s);
            break;
        }
    if (*s == '[') {
        char *e = strchr(s, ']');
        if (!e || e[1])
            return perr(p, p->line, NULL, "a section header is [NAME]");
        *e = '\0';
        return begin_section(p, trim(s + 1));
    }
    char *eq = strchr(s, '=');
    if (!eq)
        return perr(p, p->line, NULL, "expected KEY = VALUE or [SECTION]");
    *eq = '\0';
    char *key = trim(s), *val = trim(eq + 1);
    if (!*key)
        return perr(p, p->line, NULL, "a key is missing before '='");
    switch (p->kind) {
    case S_BINDING: return binding_key(p, key, val);
    case S_OUTPUT: return output_key(p, key, val);
    case S_MESSAGE: return message_key(p, key, val);
    case S_INPUT: return input_key(p, &p->pin[p->n_pin - 1], key, val);
    default: return perr(p, p->line, key, "outside any section");
    }
}

/* ---- checks of the whole ---------------------------------------------------- */
typedef struct span {
    const char *what;
    const zmpd_field *f;
    int mux; /* -1: always present */
} span;

static uint64_t field_bits(const zmpd_field *f)
{
    /* Word bits of a field (the word of zmpd_field_raw, per byte order);
     * compared only within one byte order, so put Motorola fields into
     * Intel numbering to compare across. */
    uint64_t in_word = f->mask << f->shift;
    if (!f->motorola)
        return in_word;
    /* Big-endian word bit 63 is byte 0 bit 7 = Intel bit 7. */
    uint64_t out = 0;
    for (int w = 0; w < 64; w++)
        if (in_word & (UINT64_C(1) << w)) {
            int byte = 7 - w / 8, bit = w % 8;
            out |= UINT64_C(1) << (byte * 8 + bit);
        }
    return out;
}

static int check_field(parser *p, int line, const char *what, zmpd_field *f, unsigned nbytes)
{
    if (zmpd_field_setup(f, nbytes) < 0)
        return perr(p, line, what, "start bit %u, %u bits (%s) does not fit a %u-byte frame",
                    f->start, f->length, f->motorola ? "motorola" : "intel", nbytes);
    return 0;
}

static int message_check(parser *p, int i)
{
    zmpd_bmsg *m = &p->b->msg[i];
    const int line = p->m_line[i];
    const unsigned seen = p->m_seen[i];
    char sec[ZMPD_BIND_NAME_MAX + 16];
    snprintf(sec, sizeof sec, "[message %s]", m->name);
    if (!!(seen & (1u << MK_ID)) + !!(seen & (1u << MK_PGN)) != 1)
        return perr(p, line, sec, "give exactly one of id and pgn");
    if ((seen & (1u << MK_SA)) && !m->j1939)
        return perr(p, line, sec, "source_address needs pgn");
    if (!(seen & (1u << MK_LENGTH)))
        return perr(p, line, sec, "length: missing");
    if (!(seen & (1u << MK_CYCLE)))
        return perr(p, line, sec, "cycle_ms: missing (staleness is judged from it)");
    if (m->j1939) {
        const uint32_t pf = (m->id >> 16) & 0xFFu;
        /* PDU1 (PF < 240): the PS byte is a destination address, not part
         * of the PGN; the priority bits never are. */
        uint32_t pgn_mask = pf < 240 ? 0x03FF0000u : 0x03FFFF00u;
        if (pf < 240 && (m->id & 0xFF00u))
            return perr(p, line, sec, "pgn: a PDU1 PGN (PF < 240) has a zero PS byte");
        m->match_mask = pgn_mask | (m->match_mask ? 0xFFu : 0u);
        m->ext = 1;
    } else {
        m->match_mask = m->ext ? 0x1FFFFFFFu : 0x7FFu;
    }
    const unsigned cgroup = 0xFu, kgroup = 0xF0u, xgroup = 0xF00u;
    int has_c = (seen & cgroup) != 0, has_k = (seen & kgroup) != 0, has_x = (seen & xgroup) != 0;
    if (has_c) {
        if ((seen & 0x3u) != 0x3u)
            return perr(p, line, sec, "counter_start_bit and counter_length go together");
        if (m->counter.is_signed || m->counter.length > 16)
            return perr(p, line, sec, "counter: unsigned, at most 16 bits");
        if (check_field(p, line, "counter", &m->counter, m->length) < 0)
            return -1;
        unsigned full = 1u << m->counter.length;
        if (!m->counter_mod)
            m->counter_mod = full;
        if (m->counter_mod > full)
            return perr(p, line, "counter_modulus", "%u exceeds the %u values of %u bits",
                        m->counter_mod, full, m->counter.length);
        m->has_counter = 1;
    } else if (seen & (1u << MK_MOD)) {
        return perr(p, line, "counter_modulus", "needs counter_start_bit and counter_length");
    }
    if (has_k) {
        if ((seen & 0x30u) != 0x30u || !(seen & (1u << MK_CKIND)))
            return perr(p, line, sec,
                        "checksum_start_bit, checksum_length and checksum_kind "
                        "go together");
        if (check_field(p, line, "checksum", &m->checksum, m->length) < 0)
            return -1;
        const zmpd_field *k = &m->checksum;
        int aligned = k->length == 8 && k->start % 8 == (k->motorola ? 7 : 0) && !k->is_signed;
        if (!aligned)
            return perr(p, line, "checksum_kind",
                        "this kind needs an unsigned 8-bit checksum "
                        "on one byte");
    } else if (seen & (1u << MK_CKIND)) {
        return perr(p, line, "checksum_kind", "needs checksum_start_bit and checksum_length");
    }
    if (has_x) {
        if ((seen & 0x300u) != 0x300u)
            return perr(p, line, sec, "mux_start_bit and mux_length go together");
        if (m->mux.is_signed || m->mux.length > 15)
            return perr(p, line, sec, "mux: unsigned, at most 15 bits");
        if (check_field(p, line, "mux", &m->mux, m->length) < 0)
            return -1;
        m->has_mux = 1;
    }
    if (m->strict_unused && !(seen & (1u << MK_USED)))
        return perr(p, line, "unused_bits", "zero needs used_bits");
    return 0;
}

static int input_check(parser *p, struct pin *pi)
{
    zmpd_binding *b = p->b;
    const char *sec = pi->section;
    if (!(pi->seen & (1u << IK_MESSAGE)))
        return perr(p, pi->line, sec, "message: missing");
    int mi = -1;
    for (int i = 0; i < b->n_msg; i++)
        if (strcmp(b->msg[i].name, pi->msg) == 0)
            mi = i;
    if (mi < 0)
        return perr(p, pi->msg_line, "message", "no [message %s] in this file", pi->msg);
    if ((pi->seen & 0x3u) != 0x3u)
        return perr(p, pi->line, sec, "start_bit and length: missing");
    if (!(pi->seen & (1u << IK_FACTOR)))
        pi->in.factor = 1.0;
    zmpd_bmsg *m = &b->msg[mi];
    if (check_field(p, pi->line, sec, &pi->in.f, m->length) < 0)
        return -1;
    if (pi->in.mux_value >= 0) {
        if (!m->has_mux)
            return perr(p, pi->line, "mux_value", "[message %s] has no mux_start_bit", m->name);
        if ((uint64_t)pi->in.mux_value > m->mux.mask)
            return perr(p, pi->line, "mux_value", "%d does not fit the %u-bit multiplexer",
                        pi->in.mux_value, m->mux.length);
    }
    if (pi->in.wheel && !p->ratio_line)
        return perr(p, pi->line, sec, "steering_wheel_angle needs steering_ratio in [binding]");
    /* Physical DBC limits to raw limits, as cantools' is_in_range does:
     * the raw values whose physical value lies inside [minimum, maximum]. */
    const double lo = pi->in.raw_min, hi = pi->in.raw_max;
    if (lo > hi)
        return perr(p, pi->line, sec, "minimum %g above maximum %g", lo, hi);
    double r0 = -INFINITY, r1 = INFINITY;
    if (isfinite(lo)) {
        double r = (lo - pi->in.offset) / pi->in.factor;
        r0 = fabs(r - nearbyint(r)) < 1e-6 * fmax(1.0, fabs(r)) ? nearbyint(r) : r;
    }
    if (isfinite(hi)) {
        double r = (hi - pi->in.offset) / pi->in.factor;
        r1 = fabs(r - nearbyint(r)) < 1e-6 * fmax(1.0, fabs(r)) ? nearbyint(r) : r;
    }
    if (pi->in.factor < 0) {
        double t = r0;
        r0 = r1 == INFINITY ? -INFINITY : r1;
        r1 = t == -INFINITY ? INFINITY : t;
    }
    pi->in.raw_min = ceil(r0);
    pi->in.raw_max = floor(r1);
    if (m->n_in >= ZMPD_BIND_MAX_INPUTS)
        return perr(p, pi->line, sec, "more than %d inputs in [message %s]", ZMPD_BIND_MAX_INPUTS,
                    m->name);
    m->in[m->n_in++] = pi->in;
    m->quantities |= ZMPD_QBIT(pi->in.quantity);
    b->quantities |= ZMPD_QBIT(pi->in.quantity);
    b->q_msg[pi->in.quantity] = mi;
    return 0;
}

/* Fields of one message must not share a bit (multiplexed signals of
 * different values may). */
static int overlap_check(parser *p, int mi)
{
    const zmpd_bmsg *m = &p->b->msg[mi];
    span s[ZMPD_BIND_MAX_INPUTS + 3];
    int n = 0;
    if (m->has_counter)
        s[n++] = (span){ "counter", &m->counter, -1 };
    if (m->checksum_kind != ZMPD_CSUM_NONE)
        s[n++] = (span){ "checksum", &m->checksum, -1 };
    if (m->has_mux)
        s[n++] = (span){ "mux", &m->mux, -1 };
    for (int i = 0; i < m->n_in; i++)
        s[n++] = (span){ m->in[i].signal[0] ? m->in[i].signal
                                            : zmpd_quantity_name((zmpd_quantity)m->in[i].quantity),
                         &m->in[i].f, m->in[i].mux_value };
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) {
            if (s[i].mux >= 0 && s[j].mux >= 0 && s[i].mux != s[j].mux)
                continue;
            if (field_bits(s[i].f) & field_bits(s[j].f))
                return perr(p, p->m_line[mi], s[j].what, "overlaps %s in [message %s]", s[i].what,
                            m->name);
        }
    return 0;
}

static int finish(parser *p)
{
    zmpd_binding *b = p->b;
    for (int q = 0; q < ZMPD_Q_COUNT; q++)
        b->q_msg[q] = -1;
    for (int i = 0; i < b->n_msg; i++)
        if (message_check(p, i) < 0)
            return -1;
    for (int i = 0; i < p->n_pin; i++)
        if (input_check(p, &p->pin[i]) < 0)
            return -1;
    for (int i = 0; i < b->n_msg; i++) {
        if (overlap_check(p, i) < 0)
            return -1;
        if (b->msg[i].n_in == 0)
            return perr(p, p->m_line[i], b->msg[i].name, "no [input] uses this message");
        for (int j = 0; j < i; j++)
            if (b->msg[j].ext == b->msg[i].ext &&
                ((b->msg[j].id ^ b->msg[i].id) & b->msg[j].match_mask & b->msg[i].match_mask) == 0)
                return perr(p, p->m_line[i], b->msg[i].name,
                            "matches the same frames as "
                            "[message %s] (line %d)",
                            b->msg[j].name, p->m_line[j]);
    }
    const unsigned missing = ZMPD_Q_REQUIRED & ~b->quantities;
    if (missing) {
        int q = __builtin_ctz(missing);
        return perr(p, p->line, NULL,
                    "no [input %s]: zmpd needs steering (road_wheel_angle "
                    "or steering_wheel_angle), speed, yaw_rate and lat_accel",
                    q == ZMPD_Q_STEER ? "road_wheel_angle" : zmpd_quantity_name((zmpd_quantity)q));
    }
    if (p->ratio_line) {
        /* a ratio without a wheel angle is harmless but surely a mistake */
        int wheel = 0;
        for (int i = 0; i < p->n_pin; i++)
            wheel |= p->pin[i].in.wheel;
        if (!wheel)
            return perr(p, p->ratio_line, "steering_ratio", "only with steering_wheel_angle");
    }
    if (!p->ratio_line)
        b->steering_ratio = 1.0;
    if (p->sample[0]) {
        b->sample = -1;
        for (int i = 0; i < b->n_msg; i++)
            if (strcmp(b->msg[i].name, p->sample) == 0)
                b->sample = i;
        if (b->sample < 0)
            return perr(p, p->sample_line, "sample_on", "no [message %s] in this file", p->sample);
    } else {
        b->sample = b->q_msg[ZMPD_Q_YAW_RATE];
    }
    for (int i = 0; i < ZMPD_OUT_COUNT; i++) {
        if (!p->out_line[i]) {
            if (ZMPD_OUT_REQUIRED & (1u << i))
                return perr(p, p->line, NULL, "[output]: %s: missing", out_names[i]);
            continue;
        }
        for (int j = 0; j < i; j++)
            if (p->out_line[j] && b->out[j].id == b->out[i].id && b->out[j].ext == b->out[i].ext)
                return perr(p, p->out_line[i], out_names[i], "same id as %s", out_names[j]);
        if (i != ZMPD_OUT_DIAG && b->out[i].id == b->out[ZMPD_OUT_DIAG].id + 1 &&
            b->out[i].ext == b->out[ZMPD_OUT_DIAG].ext)
            return perr(p, p->out_line[i], out_names[i], "same id as ZMP_DIAG2 (diag + 1)");
        int mi = zmpd_binding_find(b, b->out[i].id, b->out[i].ext ? ZMPD_FRAME_EFF : 0);
        if (mi >= 0)
            return perr(p, p->out_line[i], out_names[i], "0x%X is an input: [message %s]",
                        (unsigned)b->out[i].id, b->msg[mi].name);
    }
    return 0;
}

int zmpd_binding_parse(const char *text, size_t len, const char *name, zmpd_binding *b, char *err,
                       size_t errlen)
{
    static parser p; /* big (pending inputs): not on a small stack */
    memset(&p, 0, sizeof p);
    memset(b, 0, sizeof *b);
    p.file = name;
    p.err = err;
    p.errlen = errlen;
    p.b = b;
    const char *s = text, *end = text + len;
    char line[LINE_MAX_LEN];
    while (s < end) {
        const char *nl = memchr(s, '\n', (size_t)(end - s));
        size_t n = (size_t)((nl ? nl : end) - s);
        p.line++;
        if (n >= sizeof line)
            return perr(&p, p.line, NULL, "line longer than %d characters", LINE_MAX_LEN - 1);
        if (memchr(s, '\0', n))
            return perr(&p, p.line, NULL, "a NUL byte: not a text file");
        memcpy(line, s, n);
        line[n] = '\0';
        if (parse_line(&p, line) < 0)
            return -1;
        s += n + (nl ? 1 : 0);
    }
    end_section(&p);
    if (b->n_msg == 0)
        return perr(&p, p.line, NULL, "no [message NAME] section");
    return finish(&p);
}

int zmpd_binding_load(const char *path, zmpd_binding *b, char *err, size_t errlen)
{
    static char buf[ZMPD_BIND_FILE_MAX + 1];
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    size_t len = 0;
    for (;;) {
        ssize_t n = read(fd, buf + len, sizeof buf - len);
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0) {
            snprintf(err, errlen, "%s: %s", path, strerror(errno));
            close(fd);
            return -1;
        }
        if (n == 0)
            break;
        len += (size_t)n;
        if (len == sizeof buf) {
            snprintf(err, errlen, "%s: larger than %d bytes: not a binding file", path,
                     ZMPD_BIND_FILE_MAX);
            close(fd);
            return -1;
        }
    }
    close(fd);
    return zmpd_binding_parse(buf, len, path, b, err, errlen);
}

/* bindings/zmp.bind.ini, embedded at build time (zmp_bind_default.c). */
extern const char zmpd_default_binding_text[];
extern const size_t zmpd_default_binding_len;

const zmpd_binding *zmpd_binding_default(void)
{
    static zmpd_binding b;
    static int done;
    if (!done) {
        char err[256];
        /* The committed file is checked by the tests; a build with a broken
         * one must not run at all. */
        if (zmpd_binding_parse(zmpd_default_binding_text, zmpd_default_binding_len,
                               "bindings/zmp.bind.ini", &b, err, sizeof err) < 0) {
            fprintf(stderr, "zmpd: built-in binding: %s\n", err);
            abort();
        }
        done = 1;
    }
    return &b;
}
