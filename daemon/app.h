/*
 * app.h - zmpd as a process: the live epoll loop over the CAN socket, its
 * signals (signalfd) and timers (timerfd), vehicle reload, and the offline
 * replay of a candump -L log.  Both feed frames to the same monitor.
 */
#ifndef ZMPD_APP_H
#define ZMPD_APP_H

#include <pthread.h>
#include <stdint.h>
#include "bus.h"
#include "config.h"
#include "monitor.h"

/* Frames handled per wake-up before timers get their turn. */
#ifndef ZMPD_RX_BATCH
#define ZMPD_RX_BATCH 256
#endif

/* SIGHUP: the model is built on a thread, the loop keeps serving frames,
 * and the new model is swapped in when no correction runs. */
typedef enum zmpd_reload_state {
    ZMPD_RELOAD_IDLE = 0,
    ZMPD_RELOAD_BUILDING, /* the thread owns tables[1 - cur] */
    ZMPD_RELOAD_READY     /* built: waiting for the end of a correction */
} zmpd_reload_state;

typedef struct zmpd_app {
    zmpd_config cfg;
    zmpd_tables tables[2]; /* current and the one SIGHUP builds */
    int cur;
    zmpd_reload_state reload;
    int reload_again; /* SIGHUP while building: build once more */
    int reload_fd;    /* eventfd: the thread is done */
    int reload_rc;    /* the thread's result */
    char reload_err[512];
    pthread_t reload_thread;
    zmpd_monitor mon;
    zmpd_auth auth; /* [secoc]: keys and freshness of this run */
    zmpd_can can;
    int epfd, sigfd, tick_fd, retry_fd;
    int64_t tick_armed_ns; /* deadline the supervision timer holds, INT64_MAX: none */
    int running, exit_code;
    int link_up;            /* socket open and bound */
    int last_open_err;      /* to log a failing retry once */
    int64_t (*clock)(void); /* the pipeline's clock, CLOCK_MONOTONIC ns */
} zmpd_app;

/* Build the model, the monitor and the (closed) socket.  0 or -1 with err. */
int zmpd_app_init(zmpd_app *a, const zmpd_config *c, char *err, size_t errlen);
/* epoll, signalfd (blocks SIGINT, SIGTERM, SIGHUP, SIGUSR1), timerfds, and
 * a first attempt to open the interface (else retry every second). */
int zmpd_app_setup(zmpd_app *a, char *err, size_t errlen);
/* The loop; returns the exit status (128 + signal after SIGINT/SIGTERM). */
int zmpd_app_run(zmpd_app *a);
void zmpd_app_free(zmpd_app *a);

/* The loop's handlers, callable on their own (tests). */
void zmpd_app_on_can(zmpd_app *a);
void zmpd_app_on_tick(zmpd_app *a);
void zmpd_app_on_retry(zmpd_app *a);
void zmpd_app_on_signal(zmpd_app *a, int signo);
/* SIGHUP: start rebuilding tables and gains from the vehicle file on a
 * thread (the old model stays on failure).  0, or -1 if the thread could
 * not start. */
int zmpd_app_reload(zmpd_app *a);
/* The reload thread is done (its eventfd is readable): take its result,
 * and swap the model in if no correction runs (else after it ends). */
void zmpd_app_on_reload(zmpd_app *a);
/* Swap in a built model if one waits and no correction runs; 1 if swapped. */
int zmpd_app_try_swap(zmpd_app *a);

/* Pull frames from a source into a monitor, at most max (0: no limit).
 * Returns the source's last read result (see zmpd_source). */
int zmpd_pump(zmpd_source src, zmpd_monitor *m, int max);

/* Offline: in ("-" = stdin) through the pipeline to out (NULL or "-" =
 * stdout) as a candump -L log.  0, or -1 with err. */
int zmpd_replay(const zmpd_config *c, const char *in, const char *out, int stats, char *err,
                size_t errlen);

#endif /* ZMPD_APP_H */
