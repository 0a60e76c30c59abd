/*
 * test_zmpd.c - the live loop with its socket calls replaced at link time
 * (-Wl,--wrap=socket,bind,setsockopt,ioctl,if_nametoindex,recvmmsg,send):
 * opening and filtering, the frame path from recvmmsg to send, kernel drop
 * counts, interface loss and return, a missing CAN stack, SIGHUP reload,
 * SIGUSR1 and SIGTERM, and staleness seen from the timer.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <net/if.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <poll.h>
#include <stdio.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <termios.h>
#include <sys/eventfd.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if_arp.h>
#include <cmocka.h>

#include "app.h"
#include "sandbox.h"
#include "out_frames.h"
#include "sim_frames.h"

#define VEHICLE ZMP_SRCDIR "/vehicles/gmc2500-1989.ini"
#define MS 1000000LL

/* ---- the fake kernel ------------------------------------------------------ */
#define RXQ 16384
typedef struct rx_item {
    int err; /* non-zero: recvmsg fails with this errno */
    zmpd_frame f;
    uint32_t ovfl;        /* SO_RXQ_OVFL value carried */
    int64_t stamp_offset; /* the wall clock's offset when it arrived */
} rx_item;

static struct {
    int socket_errno; /* socket() fails with this */
    unsigned ifindex; /* 0: no such interface */
    int up;
    int not_can;                 /* the interface is not ARPHRD_CAN (lo, eth0) */
    int64_t step_ns, step_at_ns; /* the wall clock steps by step_ns at step_at_ns */
    int mtu;                     /* CAN_MTU: classical only; CANFD_MTU: FD too */
    int n_filters, err_filter, timestamps, rxq_ovfl, bound, fd_frames;
    int fd; /* the fake socket (an eventfd, so epoll takes it) */
    rx_item rx[RXQ];
    int rx_head, rx_tail;
    int send_errno;
    capture sent;
} k;

/* The monotonic clock; the wall clock is it plus k.real_offset, and the
 * kernel stamps frames on the wall clock as it was when they arrived. */
static int64_t fake_now;
static int64_t fake_clock(void)
{
    return fake_now;
}
static int64_t fake_real(void);

static void fake_reset(void)
{
    memset(&k, 0, sizeof k);
    k.ifindex = 7;
    k.up = 1;
    k.mtu = CAN_MTU;
    k.fd = -1;
}

int __wrap_socket(int domain, int type, int protocol);
int __wrap_socket(int domain, int type, int protocol)
{
    if (k.socket_errno) {
        errno = k.socket_errno;
        return -1;
    }
    assert_int_equal(domain, PF_CAN);
    assert_int_equal(type & 0xff, SOCK_RAW);
    assert_int_equal(protocol, CAN_RAW);
    k.fd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    return k.fd;
}

unsigned __wrap_if_nametoindex(const char *name);
unsigned __wrap_if_nametoindex(const char *name)
{
    assert_string_equal(name, "vcan0");
    return k.ifindex;
}

int __wrap_ioctl(int fd, unsigned long req, ...);
int __wrap_ioctl(int fd, unsigned long req, ...)
{
    va_list ap;
    va_start(ap, req);
    struct ifreq *ifr = va_arg(ap, struct ifreq *);
    va_end(ap);
    assert_int_equal(fd, k.fd);
    if (req == SIOCGIFHWADDR) {
        ifr->ifr_hwaddr.sa_family = k.not_can ? ARPHRD_LOOPBACK : ARPHRD_CAN;
        return 0;
    }
    if (req == SIOCGIFMTU) {
        ifr->ifr_mtu = k.mtu;
        return 0;
    }
    assert_true(req == SIOCGIFFLAGS);
    ifr->ifr_flags = k.up ? IFF_UP : 0;
    return 0;
}

int __wrap_setsockopt(int fd, int level, int name, const void *val, socklen_t len);
int __wrap_setsockopt(int fd, int level, int name, const void *val, socklen_t len)
{
    assert_int_equal(fd, k.fd);
    if (level == SOL_CAN_RAW && name == CAN_RAW_FILTER) {
        k.n_filters = (int)(len / sizeof(struct can_filter));
        const struct can_filter *fl = val;
        for (int i = 0; i < k.n_filters; i++)
            assert_true((fl[i].can_id >= 0x100 && fl[i].can_id <= 0x104) || fl[i].can_id == 0x0C0 ||
                        fl[i].can_id == 0x0C1 || fl[i].can_id == 0x180 || fl[i].can_id == 0x6F0 ||
                        fl[i].can_id == 0x6F1);
    } else if (level == SOL_CAN_RAW && name == CAN_RAW_ERR_FILTER) {
        k.err_filter = *(const can_err_mask_t *)val;
    } else if (level == SOL_CAN_RAW && name == CAN_RAW_FD_FRAMES) {
        k.fd_frames = *(const int *)val;
    } else if (level == SOL_SOCKET && name == SO_TIMESTAMPNS) {
        k.timestamps = 1;
    } else if (level == SOL_SOCKET && name == SO_RXQ_OVFL) {
        k.rxq_ovfl = 1;
    }
    return 0;
}

int __wrap_bind(int fd, const struct sockaddr *a, socklen_t len);
int __wrap_bind(int fd, const struct sockaddr *a, socklen_t len)
{
    assert_int_equal(fd, k.fd);
    assert_true(len == sizeof(struct sockaddr_can));
    assert_int_equal(((const struct sockaddr_can *)a)->can_ifindex, (int)k.ifindex);
    k.bound = 1;
    return 0;
}

/* One queued frame into one message, as the kernel fills it: a classical
 * frame as CAN_MTU bytes, an FD frame as CANFD_MTU. */
static ssize_t fill_msg(struct msghdr *msg, const rx_item *it)
{
    struct canfd_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = it->f.id;
    if (it->f.flags & ZMPD_FRAME_ERR)
        cf.can_id |= CAN_ERR_FLAG;
    msg->msg_flags = (it->f.flags & ZMPD_FRAME_LOCAL) ? MSG_DONTROUTE : 0;
    cf.len = it->f.len;
    const int fd = (it->f.flags & ZMPD_FRAME_FD) != 0;
    if (fd)
        cf.flags = (uint8_t)((it->f.flags >> 4) & (CANFD_BRS | CANFD_ESI));
    memcpy(cf.data, it->f.data, fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN);
    const size_t mtu = fd ? CANFD_MTU : CAN_MTU;
    assert_true(msg->msg_iov[0].iov_len >= mtu);
    memcpy(msg->msg_iov[0].iov_base, &cf, mtu);

    /* Control messages as the kernel writes them. */
    assert_true(msg->msg_controllen >=
                CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(uint32_t)));
    struct cmsghdr *cm = CMSG_FIRSTHDR(msg);
    cm->cmsg_level = SOL_SOCKET;
    cm->cmsg_type = SCM_TIMESTAMPNS;
    cm->cmsg_len = CMSG_LEN(sizeof(struct timespec));
    const int64_t rt = it->f.t_ns + it->stamp_offset;
    struct timespec ts = { (time_t)(rt / 1000000000), (long)(rt % 1000000000) };
    memcpy(CMSG_DATA(cm), &ts, sizeof ts);
    cm = CMSG_NXTHDR(msg, cm);
    cm->cmsg_level = SOL_SOCKET;
    cm->cmsg_type = SO_RXQ_OVFL;
    cm->cmsg_len = CMSG_LEN(sizeof(uint32_t));
    memcpy(CMSG_DATA(cm), &it->ovfl, sizeof it->ovfl);
    msg->msg_controllen = CMSG_SPACE(sizeof ts) + CMSG_SPACE(sizeof(uint32_t));
    return (ssize_t)mtu;
}

/* Frames up to the next queued error; the error itself when it is first,
 * like a socket whose sk_err is set behind some queued frames. */
int __wrap_recvmmsg(int fd, struct mmsghdr *vec, unsigned vlen, int flags,
                    struct timespec *timeout);
int __wrap_recvmmsg(int fd, struct mmsghdr *vec, unsigned vlen, int flags, struct timespec *timeout)
{
    (void)flags;
    assert_null(timeout);
    assert_int_equal(fd, k.fd);
    unsigned n = 0;
    while (n < vlen && k.rx_head != k.rx_tail) {
        const rx_item *it = &k.rx[k.rx_head];
        if (it->err) {
            if (n == 0) {
                k.rx_head++;
                errno = it->err;
                return -1;
            }
            break;
        }
        vec[n].msg_len = (unsigned)fill_msg(&vec[n].msg_hdr, it);
        /* The kernel reads a frame only after it arrived. */
        if (it->f.t_ns > fake_now)
            fake_now = it->f.t_ns;
        k.rx_head++;
        n++;
    }
    if (n == 0) {
        errno = EAGAIN;
        return -1;
    }
    return (int)n;
}

ssize_t __wrap_send(int fd, const void *buf, size_t len, int flags);
ssize_t __wrap_send(int fd, const void *buf, size_t len, int flags)
{
    (void)flags;
    assert_int_equal(fd, k.fd);
    if (k.send_errno) {
        errno = k.send_errno;
        return -1;
    }
    assert_true(len == CAN_MTU || len == CANFD_MTU);
    const struct canfd_frame *cf = buf;
    zmpd_frame f;
    memset(&f, 0, sizeof f);
    f.id = cf->can_id & CAN_SFF_MASK;
    f.len = cf->len;
    if (len == CANFD_MTU) {
        assert_true(cf->len <= CANFD_MAX_DLEN);
        f.flags = (uint8_t)(ZMPD_FRAME_FD | ((cf->flags & (CANFD_BRS | CANFD_ESI)) << 4));
    } else {
        assert_true(cf->len <= CAN_MAX_DLEN);
    }
    memcpy(f.data, cf->data, cf->len);
    f.t_ns = fake_now;
    capture_write(&k.sent, &f);
    return (ssize_t)len;
}

static int64_t real_offset(int64_t mono)
{
    return k.step_ns && mono >= k.step_at_ns ? k.step_ns : 0;
}

static int64_t fake_real(void)
{
    return fake_now + real_offset(fake_now);
}

static void rx_frame(const zmpd_frame *f, uint32_t ovfl)
{
    assert_true(k.rx_tail < RXQ);
    rx_item *it = &k.rx[k.rx_tail++];
    memset(it, 0, sizeof *it);
    it->f = *f;
    it->ovfl = ovfl;
    it->stamp_offset = real_offset(f->t_ns);
}

static void rx_error(int err)
{
    assert_true(k.rx_tail < RXQ);
    rx_item *it = &k.rx[k.rx_tail++];
    memset(it, 0, sizeof *it);
    it->err = err;
}

/* ---- fixture ----------------------------------------------------------------- */
#define MAXIN 8192
static zmpd_frame sim_in[MAXIN];
static int n_in;
static zsim_config sim;
static zmp_vehicle vehicle;
static zmpd_app app;

static int collect(void *ctx, const zmpd_frame *f)
{
    (void)ctx;
    if (n_in >= MAXIN)
        return 1;
    sim_in[n_in++] = *f;
    return 0;
}

static int group_setup(void **state)
{
    (void)state;
    zmpd_log_set_level(ZMPD_LOG_ERR);
    zmp_error e;
    if (zmp_vehicle_load(VEHICLE, &vehicle, &e) != ZMP_OK)
        return -1;
    zsim_config_default(&sim);
    return zsim_frames(&vehicle, &sim, collect, NULL) == 0 ? 0 : -1;
}

static void config(zmpd_config *c)
{
    zmpd_config_default(c);
    snprintf(c->vehicle, sizeof c->vehicle, "%s", VEHICLE);
    c->horizon = 0.4;
}

static int start(void)
{
    zmpd_config c;
    config(&c);
    char err[600];
    if (zmpd_app_init(&app, &c, err, sizeof err) != 0)
        fail_msg("%s", err);
    app.clock = fake_clock;
    app.can.clock_mono = fake_clock;
    app.can.clock_real = fake_real;
    fake_now = sim_in[0].t_ns;
    if (zmpd_app_setup(&app, err, sizeof err) != 0)
        fail_msg("%s", err);
    return 0;
}

static int setup(void **state)
{
    (void)state;
    fake_reset();
    return start();
}

static int setup_no_can(void **state)
{
    (void)state;
    fake_reset();
    k.socket_errno = EAFNOSUPPORT;
    return start();
}

static int teardown(void **state)
{
    (void)state;
    zmpd_app_free(&app);
    return 0;
}

/* Feed frames [from, to) through the socket, waking the loop's handler
 * as epoll would, the clock following the frames. */
static void feed(int from, int to)
{
    for (int i = from; i < to; i++)
        rx_frame(&sim_in[i], 0);
    while (k.rx_head != k.rx_tail && app.link_up) {
        fake_now = k.rx[k.rx_head].f.t_ns;
        zmpd_app_on_can(&app);
    }
}

static int count_sent(uint32_t id)
{
    int n = 0;
    for (int i = 0; i < k.sent.n; i++)
        n += k.sent.f[i].id == id;
    return n;
}

static int count_in(int from, int to, uint32_t id)
{
    int n = 0;
    for (int i = from; i < to; i++)
        n += sim_in[i].id == id;
    return n;
}

/* ---- tests ------------------------------------------------------------------- */
static void test_socket_setup(void **state)
{
    (void)state;
    assert_true(app.link_up);
    assert_int_equal(k.n_filters, 10); /* the inputs and zmpd's own ids */
    assert_int_equal(k.err_filter, CAN_ERR_MASK);
    assert_true(k.timestamps && k.rxq_ovfl && k.bound);
    assert_int_equal(k.fd_frames, 1);
}

/* Authenticated frames need an interface that carries CAN FD: a
 * classical-only one is refused at open, with its own reason. */
static void test_fd_interface_required(void **state)
{
    (void)state;
    zmpd_can c;
    const uint32_t ids[] = { 0x100 }, masks[] = { 0x7ff };
    assert_int_equal(zmpd_can_init(&c, "vcan0", ids, masks, 1), 0);
    c.need_fd = 1;
    assert_int_equal(zmpd_can_open(&c), -EMSGSIZE);
    assert_int_equal(c.fd, -1);
    k.mtu = CANFD_MTU;
    assert_int_equal(zmpd_can_open(&c), 0);
    zmpd_can_close(&c);
    c.need_fd = 0;
    k.mtu = CAN_MTU;
    assert_int_equal(zmpd_can_open(&c), 0); /* classical frames only: fine */
    zmpd_can_close(&c);
}

/* CAN FD frames both ways next to classical ones: the size the kernel
 * reports is the frame's kind, only len bytes are taken, the FD flags
 * survive, and a classical frame still goes out as CAN_MTU. */
static void test_fd_frames(void **state)
{
    (void)state;
    zmpd_frame fd;
    memset(&fd, 0, sizeof fd);
    fd.t_ns = fake_now;
    fd.id = 0x0c0;
    fd.len = 16;
    fd.flags = ZMPD_FRAME_FD | ZMPD_FRAME_BRS;
    for (int i = 0; i < 16; i++)
        fd.data[i] = (uint8_t)(0xa0 + i);
    zmpd_frame big = fd;
    big.len = 64;
    big.flags = ZMPD_FRAME_FD | ZMPD_FRAME_ESI;
    for (int i = 0; i < 64; i++)
        big.data[i] = (uint8_t)i;
    rx_frame(&fd, 0);
    rx_frame(&sim_in[0], 0);
    rx_frame(&big, 0);
    zmpd_frame g;
    memset(&g, 0x55, sizeof g);
    assert_int_equal(zmpd_can_read(&app.can, &g), 1);
    assert_int_equal(g.len, 16);
    assert_int_equal(g.flags, ZMPD_FRAME_FD | ZMPD_FRAME_BRS);
    assert_memory_equal(g.data, fd.data, 16);
    assert_int_equal(g.data[16], 0x55); /* nothing past len was written */
    assert_int_equal(zmpd_can_read(&app.can, &g), 1);
    assert_int_equal(g.flags, 0);
    assert_int_equal(g.len, sim_in[0].len);
    assert_memory_equal(g.data, sim_in[0].data, 8);
    assert_int_equal(zmpd_can_read(&app.can, &g), 1);
    assert_int_equal(g.len, 64);
    assert_int_equal(g.flags, ZMPD_FRAME_FD | ZMPD_FRAME_ESI);
    assert_memory_equal(g.data, big.data, 64);

    int n0 = k.sent.n;
    assert_int_equal(zmpd_can_write(&app.can, &big), 0);
    assert_int_equal(zmpd_can_write(&app.can, &sim_in[0]), 0);
    assert_int_equal(k.sent.n, n0 + 2);
    assert_int_equal(k.sent.f[n0].len, 64);
    assert_int_equal(k.sent.f[n0].flags, ZMPD_FRAME_FD | ZMPD_FRAME_ESI);
    assert_memory_equal(k.sent.f[n0].data, big.data, 64);
    assert_int_equal(k.sent.f[n0 + 1].flags, 0);
    assert_memory_equal(k.sent.f[n0 + 1].data, sim_in[0].data, 8);
}

/* recvmmsg -> decode -> observer -> guard -> send, with the kernel's
 * timestamps driving the pipeline's clock. */
static void test_frame_path(void **state)
{
    (void)state;
    feed(0, n_in);
    const int n_imu = count_in(0, n_in, 0x100);
    assert_int_equal(count_sent(ID_STATUS), n_imu);
    assert_true(count_sent(ID_CORR) > 0);
    /* k-th status answers the k-th IMU frame: find the first INTERVENING. */
    int k_status = 0;
    double t_int = -1.0;
    for (int i = 0; i < k.sent.n && t_int < 0.0; i++) {
        if (k.sent.f[i].id != ID_STATUS)
            continue;
        if (status_of(&k.sent.f[i]).state == ZMPD_STATE_INTERVENING) {
            for (int j = 0, m = 0; j < n_in; j++)
                if (sim_in[j].id == 0x100 && m++ == k_status) {
                    t_int = (double)(sim_in[j].t_ns - sim_in[0].t_ns) * 1e-9;
                    break;
                }
        }
        k_status++;
    }
    double t_sim;
    assert_int_equal(zsim_trigger_time(&vehicle, &sim, 0.4, &t_sim), 0);
    assert_true(fabs(t_int - t_sim) <= sim.dt + 1e-6);
    assert_int_equal(app.mon.total.kernel_drops, 0);
}

static void test_kernel_drops(void **state)
{
    (void)state;
    for (int i = 0; i < 300; i++)
        rx_frame(&sim_in[i], i < 100 ? 0 : i < 200 ? 5 : 12);
    while (k.rx_head != k.rx_tail) {
        fake_now = k.rx[k.rx_head].f.t_ns;
        zmpd_app_on_can(&app);
    }
    assert_int_equal(app.mon.total.kernel_drops, 12);
    feed(300, n_in);
    int found = 0;
    for (int i = 0; i < k.sent.n; i++)
        if (k.sent.f[i].id == ID_DIAG && diag_of(&k.sent.f[i]).overruns == 12)
            found = 1;
    assert_true(found);
}

/* ENETDOWN on the socket: closed, retried every second, resumed. */
static void test_interface_loss_and_return(void **state)
{
    (void)state;
    feed(0, 400);
    const int before = count_sent(ID_STATUS);
    assert_int_equal(before, count_in(0, 400, 0x100));
    rx_error(ENETDOWN);
    zmpd_app_on_can(&app);
    assert_false(app.link_up);
    assert_int_equal(app.mon.total.link_losses, 1);
    k.rx_head = k.rx_tail = 0;

    k.ifindex = 0; /* interface gone */
    zmpd_app_on_retry(&app);
    assert_false(app.link_up);
    k.ifindex = 9; /* back, but down */
    k.up = 0;
    zmpd_app_on_retry(&app);
    assert_false(app.link_up);
    k.up = 1;
    zmpd_app_on_retry(&app);
    assert_true(app.link_up);

    feed(400, n_in);
    assert_int_equal(count_sent(ID_STATUS) - before, count_in(400, n_in, 0x100));
}

/* No CAN in the kernel at start-up: keep retrying, never exit. */
static void test_no_can_stack(void **state)
{
    (void)state;
    assert_false(app.link_up);
    assert_true(app.running);
    zmpd_app_on_retry(&app);
    assert_false(app.link_up);
    k.socket_errno = 0;
    zmpd_app_on_retry(&app);
    assert_true(app.link_up);
    feed(0, 200);
    assert_int_equal(count_sent(ID_STATUS), count_in(0, 200, 0x100));
}

/* Wait for the reload thread and hand its result to the loop. */
static void reload_done(void)
{
    struct pollfd p = { .fd = app.reload_fd, .events = POLLIN };
    assert_int_equal(poll(&p, 1, 60000), 1);
    zmpd_app_on_reload(&app);
}

/* SIGHUP rebuilds the model off the loop and keeps the socket; a bad file
 * keeps the old model. */
static void test_sighup_reload(void **state)
{
    (void)state;
    feed(0, 100); /* before the first correction */
    const int fd = k.fd, cur = app.cur;
    const zmpd_tables *old = app.mon.tables;
    zmpd_app_on_signal(&app, SIGHUP);
    reload_done();
    assert_int_equal(app.cur, 1 - cur);
    assert_ptr_not_equal(app.mon.tables, old);
    assert_ptr_equal(app.mon.tables, &app.tables[app.cur]);
    assert_int_equal(app.can.fd, fd);
    assert_true(app.link_up);
    snprintf(app.cfg.vehicle, sizeof app.cfg.vehicle, "%s", "/nonexistent.ini");
    assert_int_equal(zmpd_app_reload(&app), 0);
    reload_done();
    assert_int_equal(app.cur, 1 - cur);
    assert_int_equal(app.reload, ZMPD_RELOAD_IDLE);
    const int before = count_sent(ID_STATUS);
    feed(100, n_in);
    assert_int_equal(count_sent(ID_STATUS) - before, count_in(100, n_in, 0x100));
    assert_true(count_sent(ID_CORR) > 0);
}

/* Defect 9: a SIGHUP in the middle of a correction neither blocks the
 * frames (the build runs on a thread) nor resets the guard: the new model
 * is swapped in after the correction, and every frame zmpd sends is the
 * one it sends without the reload. */
static void test_sighup_mid_correction(void **state)
{
    (void)state;
    static capture clean;
    feed(0, n_in);
    clean = k.sent;
    zmpd_app_free(&app);
    fake_reset();
    start();
    int at = 0; /* a few IMU frames into the first correction */
    for (int i = 0, imu = 0; i < n_in; i++)
        if (sim_in[i].id == 0x100 && imu++ == 55) {
            at = i;
            break;
        }
    feed(0, at);
    assert_int_equal(app.mon.guard.state != ZMP_GUARD_DRIVER, 1);
    const int cur = app.cur;
    zmpd_app_on_signal(&app, SIGHUP);
    feed(at, at + 12); /* frames answered while it builds */
    reload_done();
    assert_int_equal(app.reload, ZMPD_RELOAD_READY);
    assert_int_equal(app.cur, cur); /* not during the correction */
    feed(at + 12, n_in);
    assert_int_equal(k.sent.n, clean.n);
    for (int i = 0; i < clean.n; i++) {
        assert_int_equal(k.sent.f[i].id, clean.f[i].id);
        assert_memory_equal(k.sent.f[i].data, clean.f[i].data, 8);
    }
    /* The manoeuvre ends correcting (it keeps asking for one): the new
     * model waits until the guard hands back, here when the inputs stop. */
    assert_int_equal(app.cur, cur);
    fake_now += 1000 * MS;
    zmpd_app_on_tick(&app);
    assert_int_equal(app.cur, 1 - cur);
    assert_int_equal(app.reload, ZMPD_RELOAD_IDLE);
}

/* The supervision timer sees the IMU go: DEGRADED statuses from the timer. */
static void test_timer_stale(void **state)
{
    (void)state;
    feed(0, 300);
    int64_t last = sim_in[299].t_ns;
    const int before = k.sent.n;
    for (int i = 1; i <= 5; i++) {
        fake_now = last + i * 10 * MS;
        zmpd_app_on_tick(&app);
    }
    assert_true(k.sent.n > before);
    const zmpd_frame *f = &k.sent.f[k.sent.n - 1];
    assert_int_equal(f->id, ID_STATUS);
    assert_int_equal(status_of(f).state, ZMPD_STATE_DEGRADED);
    assert_true(app.mon.total.stale >= 2); /* IMU and STEERING */
}

static void test_send_enobufs(void **state)
{
    (void)state;
    k.send_errno = ENOBUFS;
    feed(0, 300);
    assert_true(app.mon.total.tx_fail > 0);
    assert_true(app.link_up);
    k.send_errno = 0;
    feed(300, n_in);
    assert_true(count_sent(ID_STATUS) > 0);
}

/* The real loop: epoll wakes on the socket and the signalfd; SIGTERM ends
 * it with 128 + 15 after the pending frames are handled. */
static void test_run_until_sigterm(void **state)
{
    (void)state;
    /* One batch (ZMPD_RX_BATCH): all of it is handled before the signal. */
    for (int i = 0; i < 250; i++)
        rx_frame(&sim_in[i], 0);
    fake_now = sim_in[249].t_ns;
    assert_int_equal(eventfd_write(k.fd, 1), 0); /* socket readable */
    zmpd_app_on_signal(&app, SIGUSR1);           /* stats: just a log line */
    assert_int_equal(raise(SIGTERM), 0);         /* blocked: goes to signalfd */
    assert_int_equal(zmpd_app_run(&app), 128 + SIGTERM);
    assert_int_equal(count_sent(ID_STATUS), count_in(0, 250, 0x100));
}

static void test_bus_errors(void **state)
{
    (void)state;
    feed(0, 100);
    zmpd_frame e;
    memset(&e, 0, sizeof e);
    e.flags = ZMPD_FRAME_ERR;
    e.id = 0x40; /* bus off */
    e.len = 8;
    e.t_ns = sim_in[99].t_ns + 1000;
    rx_frame(&e, 0);
    e.id = 0x04; /* controller problem */
    rx_frame(&e, 0);
    zmpd_app_on_can(&app);
    assert_int_equal(app.mon.total.bus_errors, 2);
    assert_int_equal(app.mon.total.bus_off, 1);
    assert_true(app.link_up);
}

/* Wall-clock steps of -30 s and +30 s in the middle of the correction,
 * between a frame's arrival and its read: the kernel stamps (realtime)
 * jump, zmpd's times (monotonic) do not, so every frame it sends is the
 * same as without the step. */
static void step_run(int64_t step_ns, int step_at)
{
    fake_reset();
    start();
    k.step_ns = step_ns;
    k.step_at_ns = sim_in[step_at].t_ns;
    for (int i = 0; i < n_in; i++)
        rx_frame(&sim_in[i], 0);
    while (k.rx_head != k.rx_tail && app.link_up) {
        if (fake_now < k.rx[k.rx_head].f.t_ns)
            fake_now = k.rx[k.rx_head].f.t_ns;
        zmpd_app_on_can(&app);
        /* the timer between bursts, as the loop would serve it */
        zmpd_app_on_tick(&app);
    }
}

static void test_wall_clock_steps(void **state)
{
    (void)state;
    static capture clean;
    zmpd_app_free(&app);
    step_run(0, 0);
    clean = k.sent;
    zmpd_app_free(&app);
    /* the first correction frame's input index */
    int at = 0;
    for (int i = 0, imu = 0; i < n_in; i++)
        if (sim_in[i].id == 0x100 && imu++ == 55) {
            at = i;
            break;
        }
    const int64_t steps[] = { -30 * 1000 * MS, 30 * 1000 * MS };
    for (int s = 0; s < 2; s++) {
        step_run(steps[s], at);
        int n_corr = 0;
        assert_int_equal(k.sent.n, clean.n);
        for (int i = 0; i < clean.n; i++) {
            assert_int_equal(k.sent.f[i].id, clean.f[i].id);
            assert_memory_equal(k.sent.f[i].data, clean.f[i].data, 8);
            n_corr += clean.f[i].id == ID_CORR;
        }
        assert_true(n_corr > 50);
        assert_int_equal(app.mon.total.stale, 0);
        if (s == 0)
            zmpd_app_free(&app);
    }
}

/* -i lo: the interface exists but carries no CAN. */
static void test_not_a_can_interface(void **state)
{
    (void)state;
    zmpd_app_free(&app);
    fake_reset();
    k.not_can = 1;
    start();
    assert_false(app.link_up);
    assert_int_equal(app.last_open_err, -ZMPD_ENOTCAN);
    k.not_can = 0;
    zmpd_app_on_retry(&app);
    assert_true(app.link_up);
}

/* A frame on zmpd's own ids from another process, and an error frame a
 * local process sent: intrusions, DEGRADED for the hold time, no bus-off. */
static void test_masquerade_and_forged_bus_off(void **state)
{
    (void)state;
    feed(0, 400);
    zmpd_frame e;
    memset(&e, 0, sizeof e);
    e.flags = ZMPD_FRAME_ERR | ZMPD_FRAME_LOCAL;
    e.id = 0x40; /* "bus off" */
    e.len = 8;
    e.t_ns = sim_in[399].t_ns + 1000;
    rx_frame(&e, 0);
    zmpd_frame c;
    zmpd_encode_correction(0.8, 1, 1, 0, 3, zmpd_binding_default()->out[ZMPD_OUT_CORRECTION], &c);
    c.flags = ZMPD_FRAME_LOCAL;
    c.t_ns = e.t_ns + 1000;
    rx_frame(&c, 0);
    zmpd_app_on_can(&app);
    assert_int_equal(app.mon.total.bus_off, 0);
    assert_int_equal(app.mon.total.bus_errors, 0);
    assert_int_equal(app.mon.total.forged_errors, 1);
    assert_int_equal(app.mon.total.intrusions, 1);
    assert_true(zmpd_monitor_faults(&app.mon) & ZMPD_FAULT_INTRUSION);
    const int before = k.sent.n;
    feed(400, 500);
    for (int i = before; i < k.sent.n; i++) {
        if (k.sent.f[i].id == ID_STATUS)
            assert_int_equal(status_of(&k.sent.f[i]).state, ZMPD_STATE_DEGRADED);
        if (k.sent.f[i].id == ID_CORR)
            assert_int_equal(corr_of(&k.sent.f[i]).active, 0);
    }
}

/* ---- least privilege ------------------------------------------------------- */
/* Run fn in a child; its exit status (or 128 + the signal that killed it). */
static int in_child(int (*fn)(void))
{
    fflush(NULL);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0)
        _exit(fn()); /* _exit: no sanitizer or cmocka exit work under the filter */
    int st = 0;
    assert_int_equal(waitpid(pid, &st, 0), pid);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

static int child_errno_mode(void)
{
    char err[256];
    if (zmpd_drop_privileges("nobody", err, sizeof err) < 0)
        return 10;
    if (getuid() == 0 || geteuid() == 0)
        return 11;
    if (prctl(PR_GET_NO_NEW_PRIVS, 0, 0, 0, 0) != 1)
        return 12;
    if (zmpd_seccomp_install(ZMPD_SECCOMP_ERRNO, err, sizeof err) < 0)
        return 10;
    /* outside the list: refused (raw syscalls: socket() is this test's fake) */
    errno = 0;
    if (syscall(SYS_socket, AF_INET, SOCK_DGRAM, 0) >= 0 || errno != EPERM)
        return 13;
    char *const argv[] = { (char *)"/bin/true", NULL };
    errno = 0;
    if (execve("/bin/true", argv, NULL) == 0 || errno != EPERM)
        return 14;
    errno = 0;
    if (syscall(SYS_ioctl, 2, TIOCSTI, "x") == 0 || errno != EPERM)
        return 15;
    /* on the list: what a reload and a retry need */
    long u = syscall(SYS_socket, AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (u < 0)
        return 16;
    close((int)u);
    FILE *fp = fopen(VEHICLE, "r");
    if (!fp)
        return 17;
    fclose(fp);
    return 0;
}

static int child_kill_mode(void)
{
    char err[256];
    if (zmpd_seccomp_install(ZMPD_SECCOMP_KILL, err, sizeof err) < 0)
        return 10;
    (void)syscall(SYS_socket, AF_INET, SOCK_DGRAM, 0);
    return 0; /* not reached: SIGSYS */
}

/* A forbidden call is refused (errno mode) or kills (kill mode); when
 * started as root the drop leaves uid 0 and every capability behind. */
static void test_sandbox_forbidden_calls(void **state)
{
    (void)state;
    assert_int_equal(in_child(child_errno_mode), 0);
    assert_int_equal(in_child(child_kill_mode), 128 + SIGSYS);
}

/* The loop under the kill-mode filter: frames in and out, timers, a SIGHUP
 * reload on its thread, signals; any call outside the list would kill it. */
static int child_loop(void)
{
    char err[256];
    /* The child's own loop (a signalfd in epoll wakes the process that
     * registered it), set up before the drop as zmpd does. */
    zmpd_app_free(&app);
    fake_reset();
    start();
    if (zmpd_drop_privileges("nobody", err, sizeof err) < 0 ||
        zmpd_seccomp_install(ZMPD_SECCOMP_KILL, err, sizeof err) < 0)
        return 10;
    feed(0, 300);
    zmpd_app_on_signal(&app, SIGHUP);
    feed(300, 320);
    /* as the loop would: the eventfd is read when the thread is done */
    for (int i = 0; app.reload == ZMPD_RELOAD_BUILDING; i++) {
        if (i > 60000)
            return 11;
        struct timespec ms = { 0, 1000000 };
        nanosleep(&ms, NULL);
        zmpd_app_on_reload(&app);
    }
    fake_now += 1000 * MS;
    zmpd_app_on_tick(&app); /* inputs stale: the swap happens */
    if (app.reload != ZMPD_RELOAD_IDLE)
        return 12;
    feed(320, n_in);
    zmpd_app_on_signal(&app, SIGUSR1);
    if (raise(SIGTERM) != 0 || zmpd_app_run(&app) != 128 + SIGTERM)
        return 13;
    return count_sent(ID_STATUS) > 300 ? 0 : 14;
}

static void test_loop_under_the_filter(void **state)
{
    (void)state;
    assert_int_equal(in_child(child_loop), 0);
}

#define T(f) cmocka_unit_test_setup_teardown(f, setup, teardown)

int main(void)
{
    const struct CMUnitTest tests[] = {
        T(test_socket_setup),
        T(test_fd_frames),
        T(test_fd_interface_required),
        T(test_frame_path),
        T(test_kernel_drops),
        T(test_interface_loss_and_return),
        cmocka_unit_test_setup_teardown(test_no_can_stack, setup_no_can, teardown),
        T(test_sighup_reload),
        T(test_sighup_mid_correction),
        T(test_timer_stale),
        T(test_send_enobufs),
        T(test_run_until_sigterm),
        T(test_bus_errors),
        T(test_wall_clock_steps),
        T(test_not_a_can_interface),
        T(test_masquerade_and_forged_bus_off),
        cmocka_unit_test(test_sandbox_forbidden_calls),
        T(test_loop_under_the_filter),
    };
    return cmocka_run_group_tests(tests, group_setup, NULL);
}
