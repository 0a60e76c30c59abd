/*
 * app.c - zmpd's event loop (candump's skeleton: epoll, signalfd, timerfd,
 * kernel timestamps) and its offline replay.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/resource.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <linux/can.h>
#include <time.h>
#include <unistd.h>
#include "app.h"
#include "binding.h"
#include "log.h"

_Static_assert(ZMPD_CAN_MAX_FILTERS >= ZMPD_BIND_MAX_MSGS + ZMPD_OWN_IDS_MAX,
               "a filter per bound message, and zmpd's own ids");

enum { EV_CAN = 1, EV_SIG, EV_TICK, EV_RETRY, EV_RELOAD };

static int sink_can(void *ctx, const zmpd_frame *f)
{
    return zmpd_can_write(ctx, f);
}

/* Keys and freshness (before any privilege is dropped: the key file is
 * root's), then the monitor's hooks.  0 or -1 with err. */
static int auth_setup(zmpd_auth *au, zmpd_monitor *m, const zmpd_config *c, int live, char *err,
                      size_t errlen)
{
    if (zmpd_auth_open(au, &c->secoc, m->bind, live, (unsigned)geteuid(), err, errlen) < 0)
        return -1;
    if (au->mode == ZMPD_AUTH_OFF)
        return 0;
    m->auth = au;
    const zmpd_auth_config *s = &c->secoc;
    zmpd_log(ZMPD_LOG_INFO,
             "authenticated frames: %s, AES-128-CMAC %u bits, freshness "
             "%u bits sent, window %llu, output key %u%s%s, freshness file %s",
             zmpd_auth_mode_name(au->mode), 8 * s->profile.mac_len, 8 * s->profile.fv_len,
             (unsigned long long)s->profile.window, s->output_key, au->inputs ? ", input key " : "",
             au->inputs ? "set" : "",
             s->freshness_file[0] ? s->freshness_file : "none (in memory)");
    return 0;
}

int zmpd_app_init(zmpd_app *a, const zmpd_config *c, char *err, size_t errlen)
{
    memset(a, 0, sizeof *a);
    a->epfd = a->sigfd = a->tick_fd = a->retry_fd = a->reload_fd = -1;
    a->tick_armed_ns = INT64_MAX;
    a->cfg = *c;
    a->clock = zmpd_clock_monotonic;
    const zmpd_binding *bind = a->cfg.bind ? a->cfg.bind : zmpd_binding_default();
    uint32_t ids[ZMPD_CAN_MAX_FILTERS], masks[ZMPD_CAN_MAX_FILTERS];
    int n = zmpd_binding_filters(bind, ids, masks, ZMPD_CAN_MAX_FILTERS);
    /* And zmpd's own ids: the kernel never hands a socket its own frames,
     * so anything received on those is someone else's. */
    zmpd_outid own[ZMPD_OWN_IDS_MAX];
    const int n_own = zmpd_own_ids(bind, own);
    for (int i = 0; a->cfg.masquerade && i < n_own && n >= 0 && n < ZMPD_CAN_MAX_FILTERS; i++) {
        const zmpd_outid o = own[i];
        ids[n] = o.ext ? (o.id | CAN_EFF_FLAG) : o.id;
        masks[n++] = (o.ext ? CAN_EFF_MASK : CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    if (zmpd_can_init(&a->can, a->cfg.interface, ids, masks, n) < 0) {
        snprintf(err, errlen, "bad interface name '%s'", a->cfg.interface);
        return -1;
    }
    if (zmpd_tables_build(&a->tables[0], &a->cfg, err, errlen) < 0)
        return -1;
    zmpd_sink sink = { sink_can, &a->can };
    if (zmpd_monitor_init(&a->mon, &a->cfg, &a->tables[0], sink) < 0) {
        snprintf(err, errlen, "bad guard or timing settings");
        zmpd_tables_free(&a->tables[0]);
        return -1;
    }
    a->reload_fd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (a->reload_fd < 0) {
        snprintf(err, errlen, "eventfd: %s", strerror(errno));
        zmpd_tables_free(&a->tables[0]);
        return -1;
    }
    if (auth_setup(&a->auth, &a->mon, &a->cfg, 1, err, errlen) < 0) {
        zmpd_tables_free(&a->tables[0]);
        return -1;
    }
    a->can.need_fd = a->auth.mode != ZMPD_AUTH_OFF;
    a->running = 1;
    return 0;
}

static int ep_add(zmpd_app *a, int fd, uint32_t tag)
{
    struct epoll_event ev = { .events = EPOLLIN, .data.u32 = tag };
    return epoll_ctl(a->epfd, EPOLL_CTL_ADD, fd, &ev);
}

static void arm(int fd, int64_t first_ns, int64_t period_ns)
{
    struct itimerspec its = {
        .it_value = { (time_t)(first_ns / 1000000000), (long)(first_ns % 1000000000) },
        .it_interval = { (time_t)(period_ns / 1000000000), (long)(period_ns % 1000000000) },
    };
    timerfd_settime(fd, 0, &its, NULL);
}

/* The supervision timer fires at the pipeline's next timed event, on the
 * pipeline's clock (CLOCK_MONOTONIC: a wall-clock step moves nothing), so
 * a lost input is seen at its exact deadline.  Deadlines only move later while frames
 * arrive, so the timer is reset only when the next event comes before the
 * one it holds: a timer that fires early finds nothing due and is rearmed
 * then, one syscall per supervision period instead of one per frame. */
static void rearm_tick(zmpd_app *a, int force)
{
    int64_t t = zmpd_monitor_next_event(&a->mon);
    if (!force && a->tick_armed_ns != INT64_MAX && t >= a->tick_armed_ns)
        return;
    a->tick_armed_ns = t;
    struct itimerspec its;
    memset(&its, 0, sizeof its);
    if (t != INT64_MAX) {
        if (t <= 0)
            t = 1;
        its.it_value.tv_sec = (time_t)(t / 1000000000);
        its.it_value.tv_nsec = (long)(t % 1000000000);
    }
    timerfd_settime(a->tick_fd, TFD_TIMER_ABSTIME, &its, NULL);
}

static void try_open(zmpd_app *a)
{
    int r = zmpd_can_open(&a->can);
    if (r == 0 && ep_add(a, a->can.fd, EV_CAN) < 0) {
        r = -errno;
        zmpd_can_close(&a->can);
    }
    if (r == 0) {
        a->link_up = 1;
        a->last_open_err = 0;
        arm(a->retry_fd, 0, 0);
        zmpd_log(ZMPD_LOG_NOTICE, "listening on %s", a->cfg.interface);
        return;
    }
    if (r != a->last_open_err && r == -ZMPD_ENOTCAN)
        zmpd_log(ZMPD_LOG_ERR,
                 "%s is not a CAN interface (use can0, vcan0, ...); "
                 "retrying every second",
                 a->cfg.interface);
    else if (r != a->last_open_err && r == -EMSGSIZE && a->can.need_fd)
        zmpd_log(ZMPD_LOG_WARNING,
                 "cannot use %s: it carries no CAN FD frames (MTU "
                 "below 72), which authenticated frames need (ip link set %s mtu 72); "
                 "retrying every second",
                 a->cfg.interface, a->cfg.interface);
    else if (r != a->last_open_err)
        zmpd_log(ZMPD_LOG_WARNING, "cannot open %s: %s; retrying every second", a->cfg.interface,
                 strerror(-r));
    a->last_open_err = r;
    arm(a->retry_fd, 1000000000, 1000000000);
}

int zmpd_app_setup(zmpd_app *a, char *err, size_t errlen)
{
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGHUP);
    sigaddset(&set, SIGUSR1);
    if (sigprocmask(SIG_BLOCK, &set, NULL) < 0) {
        snprintf(err, errlen, "sigprocmask: %s", strerror(errno));
        return -1;
    }
    signal(SIGPIPE, SIG_IGN);
    a->epfd = epoll_create1(EPOLL_CLOEXEC);
    a->sigfd = signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC);
    a->tick_fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
    a->retry_fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
    if (a->epfd < 0 || a->sigfd < 0 || a->tick_fd < 0 || a->retry_fd < 0 ||
        ep_add(a, a->sigfd, EV_SIG) < 0 || ep_add(a, a->tick_fd, EV_TICK) < 0 ||
        ep_add(a, a->retry_fd, EV_RETRY) < 0 || ep_add(a, a->reload_fd, EV_RELOAD) < 0) {
        snprintf(err, errlen, "event loop set-up: %s", strerror(errno));
        return -1;
    }
    zmpd_monitor_advance(&a->mon, a->clock());
    rearm_tick(a, 1);
    try_open(a);
    return 0;
}

static void link_lost(zmpd_app *a, int err)
{
    if (a->can.fd >= 0)
        epoll_ctl(a->epfd, EPOLL_CTL_DEL, a->can.fd, NULL);
    zmpd_can_close(&a->can);
    a->link_up = 0;
    a->last_open_err = 0;
    zmpd_monitor_link_lost(&a->mon, err);
    arm(a->retry_fd, 1000000000, 1000000000);
}

int zmpd_pump(zmpd_source src, zmpd_monitor *m, int max)
{
    zmpd_frame f;
    int r = 0;
    for (int n = 0; max == 0 || n < max; n++) {
        r = src.read(src.ctx, &f);
        if (r != 1)
            break;
        zmpd_monitor_frame(m, &f);
    }
    return r;
}

void zmpd_app_on_can(zmpd_app *a)
{
    if (!a->link_up)
        return;
    zmpd_source src = { zmpd_can_read, &a->can };
    int r = zmpd_pump(src, &a->mon, ZMPD_RX_BATCH);
    /* The clock only when there is something to log: it is a system call
     * where the clocksource has no vDSO (VMs), and this runs per wakeup. */
    const uint32_t drops = zmpd_can_take_drops(&a->can);
    if (drops)
        zmpd_monitor_kernel_drops(&a->mon, a->clock(), drops);
    if (r < 0)
        link_lost(a, r < -1 ? r : -ENODEV);
    zmpd_app_try_swap(a);
    rearm_tick(a, 0);
}

static void drain(int fd)
{
    uint64_t n;
    while (read(fd, &n, sizeof n) == (ssize_t)sizeof n)
        ;
}

void zmpd_app_on_tick(zmpd_app *a)
{
    drain(a->tick_fd);
    zmpd_monitor_advance(&a->mon, a->clock());
    zmpd_app_try_swap(a);
    rearm_tick(a, 1);
}

void zmpd_app_on_retry(zmpd_app *a)
{
    drain(a->retry_fd);
    if (!a->link_up)
        try_open(a);
}

/* Off the loop: the build allocates and takes long (tables, Riccati). */
static void *reload_main(void *arg)
{
    zmpd_app *a = arg;
    zmpd_tables *m = &a->tables[1 - a->cur];
    a->reload_rc = zmpd_tables_build(m, &a->cfg, a->reload_err, sizeof a->reload_err);
    uint64_t one = 1;
    while (write(a->reload_fd, &one, sizeof one) < 0 && errno == EINTR)
        ;
    return NULL;
}

int zmpd_app_reload(zmpd_app *a)
{
    if (a->reload == ZMPD_RELOAD_BUILDING) {
        a->reload_again = 1; /* the file may have changed again */
        return 0;
    }
    if (a->reload == ZMPD_RELOAD_READY) {
        /* A built model waits for the end of a correction: rebuild it. */
        zmpd_tables_free(&a->tables[1 - a->cur]);
        a->reload = ZMPD_RELOAD_IDLE;
    }
    zmpd_log(ZMPD_LOG_NOTICE, "reloading %s", a->cfg.vehicle);
    a->reload = ZMPD_RELOAD_BUILDING;
    int e = pthread_create(&a->reload_thread, NULL, reload_main, a);
    if (e != 0) {
        a->reload = ZMPD_RELOAD_IDLE;
        zmpd_log(ZMPD_LOG_ERR,
                 "reload failed, keeping the previous vehicle: "
                 "cannot start a thread: %s",
                 strerror(e));
        return -1;
    }
    return 0;
}

int zmpd_app_try_swap(zmpd_app *a)
{
    if (a->reload != ZMPD_RELOAD_READY || a->mon.guard.state != ZMP_GUARD_DRIVER)
        return 0;
    const int next = 1 - a->cur;
    zmpd_monitor_set_tables(&a->mon, &a->tables[next]);
    zmpd_tables_free(&a->tables[a->cur]);
    a->cur = next;
    a->reload = ZMPD_RELOAD_IDLE;
    zmpd_log(ZMPD_LOG_NOTICE, "vehicle '%s' loaded: tables %zu bytes, gains %zu bytes",
             a->tables[next].vehicle.name, zmpd_tables_bytes(&a->tables[next]),
             a->tables[next].gains.bytes);
    return 1;
}

void zmpd_app_on_reload(zmpd_app *a)
{
    uint64_t n;
    if (read(a->reload_fd, &n, sizeof n) != (ssize_t)sizeof n || a->reload != ZMPD_RELOAD_BUILDING)
        return;
    pthread_join(a->reload_thread, NULL);
    if (a->reload_rc < 0) {
        a->reload = ZMPD_RELOAD_IDLE;
        zmpd_log(ZMPD_LOG_ERR, "reload failed, keeping the previous vehicle: %s", a->reload_err);
    } else {
        a->reload = ZMPD_RELOAD_READY;
        if (!zmpd_app_try_swap(a))
            zmpd_log(ZMPD_LOG_NOTICE, "vehicle rebuilt; swapped in when the running "
                                      "correction ends");
    }
    if (a->reload_again) {
        a->reload_again = 0;
        zmpd_app_reload(a);
    }
}

void zmpd_app_on_signal(zmpd_app *a, int signo)
{
    switch (signo) {
    case SIGINT:
    case SIGTERM:
        zmpd_log(ZMPD_LOG_NOTICE, "signal %d: exiting", signo);
        a->running = 0;
        a->exit_code = 128 + signo;
        break;
    case SIGHUP: zmpd_app_reload(a); break;
    case SIGUSR1: zmpd_monitor_log_stats(&a->mon); break;
    default: break;
    }
}

static void on_sigfd(zmpd_app *a)
{
    struct signalfd_siginfo si;
    while (read(a->sigfd, &si, sizeof si) == (ssize_t)sizeof si)
        zmpd_app_on_signal(a, (int)si.ssi_signo);
}

int zmpd_app_run(zmpd_app *a)
{
    struct epoll_event ev[8];
    while (a->running) {
        int n = epoll_wait(a->epfd, ev, 8, -1);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            zmpd_log(ZMPD_LOG_ERR, "epoll_wait: %s", strerror(errno));
            return 1;
        }
        /* Frames first: a timer tick must not call an input stale whose
         * frames are waiting in the socket. */
        for (int i = 0; i < n; i++)
            if (ev[i].data.u32 == EV_CAN)
                zmpd_app_on_can(a);
        for (int i = 0; i < n; i++) {
            switch (ev[i].data.u32) {
            case EV_SIG: on_sigfd(a); break;
            case EV_TICK: zmpd_app_on_tick(a); break;
            case EV_RETRY: zmpd_app_on_retry(a); break;
            case EV_RELOAD: zmpd_app_on_reload(a); break;
            default: break;
            }
        }
    }
    return a->exit_code;
}

void zmpd_app_free(zmpd_app *a)
{
    if (a->reload == ZMPD_RELOAD_BUILDING) {
        pthread_join(a->reload_thread, NULL);
        a->reload = ZMPD_RELOAD_IDLE;
    }
    zmpd_can_close(&a->can);
    int *fds[] = { &a->epfd, &a->sigfd, &a->tick_fd, &a->retry_fd, &a->reload_fd };
    for (size_t i = 0; i < sizeof fds / sizeof fds[0]; i++) {
        if (*fds[i] >= 0)
            close(*fds[i]);
        *fds[i] = -1;
    }
    zmpd_monitor_free(&a->mon);
    zmpd_tables_free(&a->tables[0]);
    zmpd_tables_free(&a->tables[1]);
    zmpd_auth_close(&a->auth);
}

/* ---- offline -------------------------------------------------------------- */
/* Static: the replay needs no allocation beyond the model, and the log
 * buffers are too big for a small stack. */
static zmpd_logsrc replay_src;
static char replay_outbuf[1 << 16];

int zmpd_replay(const zmpd_config *c, const char *in, const char *out, int stats, char *err,
                size_t errlen)
{
    int fd = 0;
    if (strcmp(in, "-") != 0) {
        fd = open(in, O_RDONLY | O_CLOEXEC);
        if (fd < 0) {
            snprintf(err, errlen, "%s: %s", in, strerror(errno));
            return -1;
        }
    }
    FILE *fp = stdout;
    if (out && strcmp(out, "-") != 0) {
        fp = fopen(out, "w");
        if (!fp) {
            snprintf(err, errlen, "%s: %s", out, strerror(errno));
            if (fd > 0)
                close(fd);
            return -1;
        }
    }
    setvbuf(fp, replay_outbuf, _IOFBF, sizeof replay_outbuf);

    static zmpd_tables tables;
    static zmpd_monitor mon;
    static zmpd_logsink sink;
    static zmpd_auth auth;
    int rc = -1;
    if (zmpd_tables_build(&tables, c, err, errlen) < 0)
        goto done;
    zmpd_logsink_init(&sink, fp, c->interface);
    zmpd_sink s = { zmpd_logsink_write, &sink };
    if (zmpd_monitor_init(&mon, c, &tables, s) < 0) {
        snprintf(err, errlen, "bad guard or timing settings");
        goto done;
    }
    if (auth_setup(&auth, &mon, c, 0, err, errlen) < 0)
        goto done;
    zmpd_logsrc_init(&replay_src, fd);
    zmpd_source src = { zmpd_logsrc_read, &replay_src };
    zmpd_pump(src, &mon, 0);
    if (replay_src.bad_lines)
        zmpd_log(ZMPD_LOG_WARNING,
                 "%s: %lu of %lu lines are not candump -L frames "
                 "(first: line %lu; %lu with a time going back more than %lld s)",
                 in, replay_src.bad_lines, replay_src.lineno, replay_src.first_bad,
                 replay_src.bad_time, (long long)(ZMPD_LOG_BACK_MAX_NS / 1000000000));
    if (stats) {
        zmpd_monitor_log_stats(&mon);
        struct rusage ru;
        if (getrusage(RUSAGE_SELF, &ru) == 0)
            zmpd_log(ZMPD_LOG_NOTICE, "peak RSS %ld KiB, tables %zu bytes, gains %zu bytes",
                     ru.ru_maxrss, zmpd_tables_bytes(&tables), tables.gains.bytes);
    }
    rc = 0;
    if (replay_src.err) {
        snprintf(err, errlen, "%s: cannot read: %s", strcmp(in, "-") ? in : "stdin",
                 strerror(replay_src.err));
        rc = -1;
    } else if (replay_src.frames == 0) {
        snprintf(err, errlen, "%s: no candump -L frame in %lu lines",
                 strcmp(in, "-") ? in : "stdin", replay_src.lineno);
        rc = -1;
    }
    if (fflush(fp) != 0 && rc == 0) {
        snprintf(err, errlen, "%s: %s", out ? out : "stdout", strerror(errno));
        rc = -1;
    }
done:
    zmpd_monitor_free(&mon);
    zmpd_auth_close(&auth);
    zmpd_tables_free(&tables);
    if (fp != stdout)
        fclose(fp);
    if (fd > 0)
        close(fd);
    return rc;
}
