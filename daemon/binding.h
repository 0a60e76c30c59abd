/*
 * binding.h - which frame carries which input: the binding file
 * (docs/binding.md) loaded at run time, and the generic, table-driven
 * decoding of any bit layout it describes (Intel or Motorola, signed or
 * not, up to 64 bits, standard or extended ids, J1939 PGNs, multiplexed
 * signals, optional counter and checksum).  The zmp.dbc layout is one
 * binding among others (bindings/zmp.bind.ini), compiled in as the default.
 */
#ifndef ZMPD_BINDING_H
#define ZMPD_BINDING_H

#include <stddef.h>
#include <stdint.h>

/* Sized for a vehicle: the inputs of zmpd come in a handful of frames. */
#ifndef ZMPD_BIND_MAX_MSGS
#define ZMPD_BIND_MAX_MSGS 12 /* bound messages */
#endif
#ifndef ZMPD_BIND_MAX_INPUTS
#define ZMPD_BIND_MAX_INPUTS 7 /* bound signals per message */
#endif
#define ZMPD_BIND_NAME_MAX 48
#define ZMPD_BIND_FILE_MAX 65536 /* bytes of a binding file */

/* The quantities zmpd estimates from (SI units, zmpd's signs: those of
 * dbc/zmp.dbc, positive left / counter-clockwise seen from above). */
typedef enum zmpd_quantity {
    ZMPD_Q_STEER = 0,  /* road-wheel angle, rad (steering wheel / ratio) */
    ZMPD_Q_SPEED,      /* m/s */
    ZMPD_Q_YAW_RATE,   /* rad/s */
    ZMPD_Q_LAT_ACCEL,  /* m/s^2 */
    ZMPD_Q_ROLL_RATE,  /* rad/s */
    ZMPD_Q_ROLL_ANGLE, /* rad */
    ZMPD_Q_BANK,       /* rad */
    ZMPD_Q_COUNT
} zmpd_quantity;

#define ZMPD_QBIT(q) (1u << (q))
/* Without these zmpd is DEGRADED: the observer's smallest sensor set (a),
 * yaw rate and lateral acceleration, with steering and speed as inputs.
 * Roll rate and roll angle are used while fresh (sets b, c). */
#define ZMPD_Q_REQUIRED                                                                            \
    (ZMPD_QBIT(ZMPD_Q_STEER) | ZMPD_QBIT(ZMPD_Q_SPEED) | ZMPD_QBIT(ZMPD_Q_YAW_RATE) |              \
     ZMPD_QBIT(ZMPD_Q_LAT_ACCEL))

const char *zmpd_quantity_name(zmpd_quantity q);

/* A bit field in DBC terms: start bit as the DBC numbers it (Intel: the
 * LSB; Motorola: the MSB, in the byte-wise sawtooth numbering). */
typedef struct zmpd_field {
    uint8_t start, length; /* length 1..64 */
    uint8_t motorola, is_signed;
    uint8_t shift; /* precomputed: right shift of the 64-bit word */
    uint64_t mask; /* length ones */
} zmpd_field;

typedef enum zmpd_checksum_kind {
    ZMPD_CSUM_NONE = 0,
    ZMPD_CSUM_ZMP_CRC8, /* CRC-8 SAE J1850 over id low, id high and
                           every other payload byte (dbc/zmp.dbc) */
    ZMPD_CSUM_TOYOTA    /* (id low + id high + length + bytes) & 0xFF */
} zmpd_checksum_kind;

typedef struct zmpd_binput {
    zmpd_field f;
    uint8_t quantity; /* zmpd_quantity */
    uint8_t wheel;    /* steering_wheel_angle: divided by the ratio */
    uint8_t invert;
    int16_t mux_value;            /* -1: not multiplexed */
    double factor, offset, scale; /* si = (raw * factor + offset) * scale */
    double raw_min, raw_max;      /* accepted raw range (from the DBC's min|max) */
    char signal[ZMPD_BIND_NAME_MAX];
} zmpd_binput;

typedef struct zmpd_bmsg {
    char name[ZMPD_BIND_NAME_MAX];
    uint32_t id;         /* the id matched (J1939: PGN << 8 | SA) */
    uint32_t match_mask; /* bits of the id that must equal id */
    uint8_t ext, j1939, length;
    uint8_t strict_unused; /* a set bit outside every signal drops the frame */
    uint8_t used[8];       /* bits used by some signal of the DBC message */
    int64_t cycle_ns;
    int has_counter;
    zmpd_field counter;
    unsigned counter_mod;
    zmpd_checksum_kind checksum_kind;
    zmpd_field checksum;
    int has_mux;
    zmpd_field mux;
    int n_in;
    zmpd_binput in[ZMPD_BIND_MAX_INPUTS];
    unsigned quantities; /* bit per quantity this message carries */
} zmpd_bmsg;

typedef struct zmpd_outid {
    uint32_t id;
    uint8_t ext;
} zmpd_outid;

/* [output]: every id is required but the brake request's (strategies brake
 * and brake+steer need it; zmpd_config_check says so). */
enum { ZMPD_OUT_STATUS = 0, ZMPD_OUT_CORRECTION, ZMPD_OUT_DIAG, ZMPD_OUT_BRAKE, ZMPD_OUT_COUNT };
#define ZMPD_OUT_REQUIRED ((1u << ZMPD_OUT_BRAKE) - 1u)

typedef struct zmpd_binding {
    char name[ZMPD_BIND_NAME_MAX];
    char dbc[256];         /* the vehicle's DBC (for the tools) */
    double steering_ratio; /* road-wheel = steering wheel / ratio */
    int n_msg;
    zmpd_bmsg msg[ZMPD_BIND_MAX_MSGS];
    int sample;              /* message whose arrival runs one sample */
    unsigned quantities;     /* bound quantities */
    int q_msg[ZMPD_Q_COUNT]; /* message carrying each quantity, -1 none */
    zmpd_outid out[ZMPD_OUT_COUNT];
    unsigned out_set; /* bit per output the file gives */
} zmpd_binding;

/* Load and validate a binding file.  0, or -1 with "file:line: key: what"
 * in err. */
int zmpd_binding_load(const char *path, zmpd_binding *b, char *err, size_t errlen);
/* The same from text in memory; name is the file name used in messages. */
int zmpd_binding_parse(const char *text, size_t len, const char *name, zmpd_binding *b, char *err,
                       size_t errlen);
/* The compiled-in default: bindings/zmp.bind.ini (the zmp.dbc layout). */
const zmpd_binding *zmpd_binding_default(void);

/* Index of the bound message a frame is, or -1.  flags: ZMPD_FRAME_*. */
int zmpd_binding_find(const zmpd_binding *b, uint32_t id, unsigned flags);

/* Raw value of a field from 8 payload bytes (bytes past the frame's
 * length read as 0): unsigned, or sign-extended when signed. */
uint64_t zmpd_field_raw(const zmpd_field *f, const uint8_t data[8]);
/* The payload as the two 64-bit words fields are cut from: little endian
 * (Intel fields) and big endian (Motorola), loaded once per frame. */
typedef struct zmpd_words {
    uint64_t le, be;
} zmpd_words;
zmpd_words zmpd_words_of(const uint8_t data[8]);
static inline uint64_t zmpd_field_cut(const zmpd_field *f, zmpd_words w)
{
    return ((f->motorola ? w.be : w.le) >> f->shift) & f->mask;
}
int64_t zmpd_field_signed(const zmpd_field *f, uint64_t raw);
/* The raw value as a double, signed or not. */
double zmpd_field_value(const zmpd_field *f, const uint8_t data[8]);
double zmpd_field_double(const zmpd_field *f, uint64_t raw);
/* Fill shift and mask; 0, or -1 when the field does not fit nbytes. */
int zmpd_field_setup(zmpd_field *f, unsigned nbytes);

/* Socket filters of the bound messages (id with CAN_EFF_FLAG, mask), at
 * most max; returns the count. */
int zmpd_binding_filters(const zmpd_binding *b, uint32_t *ids, uint32_t *masks, int max);

#endif /* ZMPD_BINDING_H */
