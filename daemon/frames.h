/*
 * frames.h - zmpd's glue to the bus: decoding of the input messages a
 * binding describes with their checksum, counter and range checks, input
 * supervision (stale detection), and encoding of the output messages
 * (dbc/zmp.dbc's layout, at the ids the binding gives).  Physical values
 * only leave this module; raw bus integers stay inside.
 */
#ifndef ZMPD_FRAMES_H
#define ZMPD_FRAMES_H

#include <stdint.h>
#include "binding.h"
#include "crc.h"

/* Payload room of a CAN FD frame (CANFD_MAX_DLEN). */
#define ZMPD_FRAME_DATA_MAX 64

/* A classical or CAN FD frame with its receive time, as every source
 * yields it.  Only data[0..len) is meaningful: sources and sinks copy len
 * bytes, never the whole room, so a classical frame costs what it did. */
typedef struct zmpd_frame {
    int64_t t_ns;  /* receive time, ns since the epoch (or the log's) */
    uint32_t id;   /* 11- or 29-bit id, or error class for error frames */
    uint8_t len;   /* 0..8 classical; 0..64 CAN FD (see zmpd_fd_len_ok) */
    uint8_t flags; /* ZMPD_FRAME_* */
    uint8_t data[ZMPD_FRAME_DATA_MAX];
} zmpd_frame;

#define ZMPD_FRAME_EFF 0x01u /* 29-bit id */
#define ZMPD_FRAME_RTR 0x02u /* remote request */
#define ZMPD_FRAME_ERR 0x04u /* error frame: id is the CAN_ERR_* class mask */
#define ZMPD_FRAME_FD 0x08u  /* CAN FD frame (FDF): len may exceed 8 */
#define ZMPD_FRAME_BRS 0x10u /* CAN FD bit rate switch (CANFD_BRS) */
#define ZMPD_FRAME_ESI 0x20u /* CAN FD error state indicator (CANFD_ESI) */
/* Sent by a process on this host (CAN_RAW's MSG_DONTROUTE): never from the
 * wire.  zmpd does not receive its own frames, so on one of its output ids
 * this is a forgery, and an error frame with it is not the controller's. */
#define ZMPD_FRAME_LOCAL 0x80u

/* Pipeline times are ns in [0, ZMPD_T_MAX_NS]: the live loop's
 * CLOCK_MONOTONIC, or a replayed log's timestamps (0 .. 4e9 s, checked when
 * a line is read).  Well inside int64_t, so sums of a time and any of the
 * daemon's intervals cannot overflow. */
#define ZMPD_T_MAX_NS (4000000000LL * 1000000000LL)

/* 1 when len is a length a CAN FD DLC can code: 0..8, 12, 16, 20, 24, 32,
 * 48, 64. */
static inline int zmpd_fd_len_ok(unsigned len)
{
    return len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 || len == 48 ||
           len == 64;
}

typedef struct zmpd_decoded {
    int msg; /* index of the message in the binding */
    int has_counter;
    unsigned counter;
    unsigned present;       /* bit per quantity this frame carried */
    double q[ZMPD_Q_COUNT]; /* SI, zmpd's signs (binding.h) */
} zmpd_decoded;

typedef enum zmpd_verdict {
    ZMPD_V_OK = 0,
    ZMPD_V_FOREIGN, /* not one of our inputs (or an error/remote frame) */
    ZMPD_V_BAD_LENGTH,
    ZMPD_V_BAD_CRC, /* the checksum the binding names does not match */
    ZMPD_V_OUT_OF_RANGE,
    ZMPD_V_COUNTER_JUMP, /* from the trust rules (trust.h) */
    ZMPD_V_UNUSED_BITS,  /* a bit outside every signal is set */
    ZMPD_V_COUNT
} zmpd_verdict;

const char *zmpd_verdict_name(zmpd_verdict v);

/* Stateless decode and check of one frame against a binding: length,
 * checksum, unused bits, then ranges.  No allocation, any input. */
zmpd_verdict zmpd_frame_decode(const zmpd_binding *b, const zmpd_frame *f, zmpd_decoded *out);

/* ---- supervision ------------------------------------------------------ */
/* Per bound message: its frames keep the quantities it carries fresh for
 * stale_cycles of its cycle time. */
typedef struct zmpd_supervisor {
    const zmpd_binding *b;
    int stale_cycles;
    int64_t timeout_ns[ZMPD_BIND_MAX_MSGS];
    int64_t last_ns[ZMPD_BIND_MAX_MSGS]; /* time of the last accepted frame */
    unsigned have;                       /* bit per message: accepted, not stale */
    zmpd_seq seq[ZMPD_BIND_MAX_MSGS];
} zmpd_supervisor;

void zmpd_supervisor_init(zmpd_supervisor *s, const zmpd_binding *b, int stale_cycles);
/* Counter rule for a decoded frame at time t; on ZMPD_V_OK the message is
 * fresh from t on. */
zmpd_verdict zmpd_supervise_frame(zmpd_supervisor *s, const zmpd_decoded *d, int64_t t_ns);
/* Mark messages stale whose last frame is older than their timeout at t;
 * returns the bit mask of messages that went stale now. */
unsigned zmpd_supervise_tick(zmpd_supervisor *s, int64_t t_ns);
/* Quantities carried by fresh messages. */
unsigned zmpd_supervisor_fresh(const zmpd_supervisor *s);
static inline int zmpd_supervisor_required_ok(const zmpd_supervisor *s)
{
    return (zmpd_supervisor_fresh(s) & ZMPD_Q_REQUIRED) == ZMPD_Q_REQUIRED;
}

/* ---- output messages -------------------------------------------------- */
typedef enum zmpd_state {
    ZMPD_STATE_OK = 0,
    ZMPD_STATE_WARNING = 1,
    ZMPD_STATE_INTERVENING = 2,
    ZMPD_STATE_DEGRADED = 3
} zmpd_state;

const char *zmpd_state_name(zmpd_state s);

typedef struct zmpd_status_msg {
    double yzmp_now, yzmp_preview; /* normalised; saturated to the DBC range */
    double horizon;                /* s */
    double time_to_lift;           /* s; < 0: none */
    zmpd_state state;
    unsigned imu_counter;
} zmpd_status_msg;

typedef struct zmpd_diag_msg {
    unsigned bad_length, bad_crc, counter_jumps, stale_inputs, out_of_range, bus_errors,
        overruns; /* saturated to the DBC range */
} zmpd_diag_msg;

/* Encoders fill a whole frame (id, length, data with Counter and Crc),
 * every value saturated to its DBC limits (zmp_dbc_limits.h).  A NaN is
 * never encoded: the status frame then says DEGRADED with no yZMP and no
 * time to lift, the correction frame hands steering back (Active = 0).
 * Both return 1 for such a frame, for the caller to count, else 0. */
int zmpd_encode_status(const zmpd_status_msg *m, unsigned counter, zmpd_outid id, zmpd_frame *f);
/* ZMP_STRATEGY_MPC of libzmp (frames.c stands alone for its fuzzer; monitor.c
 * checks that the two agree) */
#define ZMPD_STRATEGY_MPC 4
int zmpd_encode_correction(double steer_request, int active, int strategy, int fallback,
                           unsigned counter, zmpd_outid id, zmpd_frame *f);
void zmpd_encode_diag(const zmpd_diag_msg *m, unsigned counter, zmpd_outid id, zmpd_frame *f);

/* libzmp's ZMP_STRATEGY_BRAKE and _BRAKE_STEER (monitor.c checks them). */
#define ZMPD_STRATEGY_BRAKE 5
#define ZMPD_STRATEGY_BRAKE_STEER 6

/* ZMP_BRAKE_REQUEST: what zmpd asks of the brakes (dbc/zmp.dbc). */
typedef struct zmpd_brake_msg {
    double force; /* N, >= 0, on the braked wheel */
    double mz;    /* N m, sign of a positive yaw rate */
    double ax;    /* m/s^2, >= 0 */
    int side;     /* +1 left front wheel braked, -1 right front, 0 none */
    int active;
    int strategy; /* ZMPD_STRATEGY_BRAKE or _BRAKE_STEER */
} zmpd_brake_msg;

/* A NaN in force, mz or ax releases the brakes (Active = 0, no force) and
 * returns 1, like a correction's; an inactive request carries no force. */
int zmpd_encode_brake(const zmpd_brake_msg *m, unsigned counter, zmpd_outid id, zmpd_frame *f);

/* ZMP_DIAG2: the intrusion and fault side of the supervision.  It goes out
 * on the id after ZMP_DIAG's (0x6F1 with zmp.dbc). */
typedef struct zmpd_diag2_msg {
    unsigned intrusions;    /* frames on zmpd's output ids it did not send */
    unsigned forged_errors; /* error frames from a local process */
    unsigned limited;       /* corrections cut by an authority limit */
    unsigned implausible;   /* IMU samples failing a plausibility check */
    unsigned bad_time;      /* frames with a time outside the valid range */
    int fault_sequence, fault_rate, fault_plausibility, fault_intrusion; /* now */
    int braked;           /* a brake request was active since the last one */
    unsigned unqualified; /* bit per bound message: not trusted now */
} zmpd_diag2_msg;

zmpd_outid zmpd_diag2_id(zmpd_outid diag);

/* Every id zmpd sends on: the binding's [output] ids it gives, then
 * ZMP_DIAG2's.  Returns how many (at most ZMPD_OWN_IDS_MAX). */
#define ZMPD_OWN_IDS_MAX (ZMPD_OUT_COUNT + 1)
int zmpd_own_ids(const zmpd_binding *b, zmpd_outid ids[ZMPD_OWN_IDS_MAX]);
void zmpd_encode_diag2(const zmpd_diag2_msg *m, unsigned counter, zmpd_outid id, zmpd_frame *f);

#endif /* ZMPD_FRAMES_H */
