/*
 * bus.h - where zmpd's frames come from and go to: a CAN_RAW socket or a
 * candump -L log ("(sec.usec) iface ID#DATA", CAN FD "ID##FDATA").  Both sides are a source
 * (yields timestamped frames) and a sink (takes frames), so the pipeline
 * has one code path for live and offline runs.
 */
#ifndef ZMPD_BUS_H
#define ZMPD_BUS_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include "frames.h"

#ifndef ZMPD_IFNAME_MAX
#define ZMPD_IFNAME_MAX 16 /* IFNAMSIZ */
#endif
/* A candump -L line is under 60 characters for a classical frame, under
 * 180 for a 64-byte CAN FD frame; longer lines (garbage) are bad lines. */
#ifndef ZMPD_LOG_LINE_MAX
#define ZMPD_LOG_LINE_MAX 256
#endif
/* Read-ahead of the log source; big enough that read() costs nothing per
 * frame, small enough for the RSS goal. */
#ifndef ZMPD_LOG_BUF
#define ZMPD_LOG_BUF 65536
#endif
/* Socket buffers: a CAN frame costs the kernel about 1 KiB of buffer
 * accounting, so 1 MiB holds ~1000 frames, 0.1 s of a saturated bus. */
#ifndef ZMPD_CAN_RCVBUF
#define ZMPD_CAN_RCVBUF (1 << 20)
#endif
#ifndef ZMPD_CAN_SNDBUF
#define ZMPD_CAN_SNDBUF (256 << 10)
#endif
/* Frames taken from the kernel per recvmmsg(): one system call for a burst
 * instead of one per frame, which is what a busy (or emulated) machine
 * pays most for. */
#ifndef ZMPD_CAN_RX_BATCH
#define ZMPD_CAN_RX_BATCH 32
#endif
#ifndef ZMPD_CAN_MAX_FILTERS
#define ZMPD_CAN_MAX_FILTERS 24 /* >= the inputs and zmpd's own ids (app.c) */
#endif
/* A received frame's time is the receive batch's CLOCK_MONOTONIC minus the
 * frame's age by its kernel (CLOCK_REALTIME) stamp, the age bounded to
 * [0, this]: a wall-clock step cannot move a frame's time further. */
#ifndef ZMPD_CAN_AGE_MAX_NS
#define ZMPD_CAN_AGE_MAX_NS 1000000000LL
#endif
/* zmpd_can_open(): the interface exists but is not a CAN interface. */
#define ZMPD_ENOTCAN EMEDIUMTYPE

/* ---- sources and sinks ------------------------------------------------ */
/* read: 1 = a frame, 0 = nothing now (would block), -1 = end of input,
 * < -1 = -errno of a failure of the source (socket gone, ...). */
typedef struct zmpd_source {
    int (*read)(void *ctx, zmpd_frame *f);
    void *ctx;
} zmpd_source;

/* write: 0 or -errno (-ENOBUFS: dropped, the caller counts an overrun). */
typedef struct zmpd_sink {
    int (*write)(void *ctx, const zmpd_frame *f);
    void *ctx;
} zmpd_sink;

/* ---- CAN_RAW socket ---------------------------------------------------- */
typedef struct zmpd_can {
    int fd; /* -1 when closed */
    char ifname[ZMPD_IFNAME_MAX];
    uint32_t ids[ZMPD_CAN_MAX_FILTERS]; /* can_filter id and mask, flags included */
    uint32_t masks[ZMPD_CAN_MAX_FILTERS];
    int n_ids;
    int need_fd;        /* refuse an interface that cannot carry
                           CAN FD (secured frames): -EMSGSIZE */
    uint32_t ovfl_last; /* last SO_RXQ_OVFL value seen */
    uint64_t drops;     /* kernel drops since open, cumulative */
    uint64_t rx_frames, tx_frames;
    /* Receive batch: frames read ahead, handed out one at a time.  The
     * kernel structures live in bus.c; this is their room. */
    int rx_n, rx_i;
    int rx_drained; /* the last batch was short: the queue was
                       empty, so the next read needs no syscall */
    /* Clocks (replaceable by tests): CLOCK_MONOTONIC and CLOCK_REALTIME ns. */
    int64_t (*clock_mono)(void);
    int64_t (*clock_real)(void);
    int64_t rx_mono, rx_off, rx_off_prev; /* at the batch: mono now, real - mono */
    int have_off;
    int64_t rx_last; /* last frame time handed out: never goes back */
    _Alignas(16) unsigned char rx_space[ZMPD_CAN_RX_BATCH * 224];
} zmpd_can;

/* Set up (no socket yet): interface name and the input frames to filter
 * on, as Linux can_filter id/mask pairs (CAN_EFF_FLAG in both for a 29-bit
 * id; see zmpd_binding_filters). */
int zmpd_can_init(zmpd_can *c, const char *ifname, const uint32_t *ids, const uint32_t *masks,
                  int n_ids);
/* Open, filter, enable error frames, CAN FD frames, timestamps and drop
 * counts, bind.
 * 0 or -errno (-ENODEV: no such interface, -ENETDOWN: it is down,
 * -ZMPD_ENOTCAN: not a CAN interface). */
int zmpd_can_open(zmpd_can *c);
void zmpd_can_close(zmpd_can *c);
/* A frame's t_ns is CLOCK_MONOTONIC (see ZMPD_CAN_AGE_MAX_NS). */
int zmpd_can_read(void *c, zmpd_frame *f);
int64_t zmpd_clock_monotonic(void);
int64_t zmpd_clock_realtime(void);
int zmpd_can_write(void *c, const zmpd_frame *f);
/* Kernel drops since the last call (from SO_RXQ_OVFL). */
uint32_t zmpd_can_take_drops(zmpd_can *c);

/* ---- candump -L log ----------------------------------------------------- */
typedef enum zmpd_parse {
    ZMPD_PARSE_FRAME = 0, /* *f is a frame: classical (maybe an error
                             frame) or CAN FD with a DLC-coded length */
    ZMPD_PARSE_SKIP = 1,  /* blank line or comment: not an error */
    ZMPD_PARSE_ERROR = -1 /* not a candump -L line */
} zmpd_parse;

/* Parse one line (no NUL needed; a trailing newline is allowed).  ifname
 * gets the interface token if not NULL (ZMPD_IFNAME_MAX bytes).  *f is
 * written in place, also on error (then it means nothing). */
zmpd_parse zmpd_log_parse_line(const char *line, size_t len, zmpd_frame *f, char *ifname);
/* Format a frame as a candump -L line with newline into out (at least
 * ZMPD_LOG_LINE_MAX bytes), "ID##F..." for CAN FD; returns the length. */
size_t zmpd_log_format(const zmpd_frame *f, const char *ifname, char *out);

/* Replayed times: a line more than this before the latest accepted time is
 * a bad line (a log that goes back further is not one recording); less
 * counts as that latest time. */
#ifndef ZMPD_LOG_BACK_MAX_NS
#define ZMPD_LOG_BACK_MAX_NS 1000000000LL
#endif

typedef struct zmpd_logsrc {
    int fd;
    unsigned long lineno, bad_lines, bad_time, frames;
    unsigned long first_bad; /* line number of the first bad line */
    int err;                 /* errno of a failed read(), 0 if none */
    size_t head, tail;
    int eof;
    int skipping;   /* inside an over-long line: drop to its end */
    int64_t last_t; /* latest accepted time, -1 before */
    char buf[ZMPD_LOG_BUF];
} zmpd_logsrc;

/* fd stays the caller's.  Bad lines (not candump -L, over-long, a time
 * going back more than ZMPD_LOG_BACK_MAX_NS) are counted in bad_lines and
 * skipped; a read error ends the input with err set. */
void zmpd_logsrc_init(zmpd_logsrc *s, int fd);
int zmpd_logsrc_read(void *s, zmpd_frame *f);

typedef struct zmpd_logsink {
    FILE *fp;
    char ifname[ZMPD_IFNAME_MAX];
    unsigned long frames;
} zmpd_logsink;

void zmpd_logsink_init(zmpd_logsink *s, FILE *fp, const char *ifname);
int zmpd_logsink_write(void *s, const zmpd_frame *f);

#endif /* ZMPD_BUS_H */
