/*
 * bench_pipeline.c - cost of zmpd's pipeline alone (no parsing, no
 * output I/O): simulated frames from memory through the monitor into a
 * sink that drops them.  Goal (DESIGN.md): <= 1 us per frame.  Then mpc
 * and brake+steer, whose MPC solves a QP per IMU sample while it
 * intervenes, each sample timed alone.
 */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "monitor.h"
#include "zmpd_fixture.h"
#include "sim_frames.h"

#define MAXIN (1 << 20)
static zmpd_frame in[MAXIN];

static int by_value(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double us(const struct timespec *a, const struct timespec *b)
{
    return (double)(b->tv_sec - a->tv_sec) * 1e6 + (double)(b->tv_nsec - a->tv_nsec) * 1e-3;
}

static int drop(void *ctx, const zmpd_frame *f)
{
    (*(unsigned long *)ctx) += f->data[0];
    return 0;
}

/* Each IMU sample of the first n frames timed alone with strategy s. */
static int time_mpc(const char *vehicle, zmp_strategy s, int n, zmpd_sink sink)
{
    static zmpd_config c;
    zmpd_config_default(&c);
    c.guard.strategy = s;
    static zmpd_tables tb;
    static zmpd_monitor mon;
    if (zfix_tables(&c, vehicle, &tb, "bench_pipeline") != 0 ||
        zmpd_monitor_init(&mon, &c, &tb, sink) != 0)
        return -1;
    static double t_us[MAXIN], cpu_us[MAXIN];
    int k = 0, it_max = 0;
    for (int i = 0; i < n; i++) {
        struct timespec a, b, ca, cb;
        clock_gettime(CLOCK_MONOTONIC, &a);
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ca);
        zmpd_monitor_frame(&mon, &in[i]);
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cb);
        clock_gettime(CLOCK_MONOTONIC, &b);
        if (in[i].id == 0x100) {
            if (mon.guard.mpc_last.iterations > it_max)
                it_max = mon.guard.mpc_last.iterations;
            cpu_us[k] = us(&ca, &cb);
            t_us[k++] = us(&a, &b);
        }
    }
    const long qps = mon.mpc.solves, infeasible = mon.mpc.infeasible;
    const long not_converged = mon.mpc.not_converged;
    const double iters = qps ? (double)mon.mpc.iterations / (double)qps : 0.0;
    zmpd_monitor_free(&mon);
    zmpd_tables_free(&tb);
    qsort(t_us, (size_t)k, sizeof t_us[0], by_value);
    qsort(cpu_us, (size_t)k, sizeof cpu_us[0], by_value);
    const int p99 = (int)(0.99 * (k - 1));
    printf("zmpd pipeline, %s, open loop: %d IMU samples, %ld QPs (ADMM iterations %.0f on "
           "average, %d at most; %ld infeasible, %ld not converged), per IMU sample: wall "
           "median %.1f / p99 %.1f / max %.1f us, thread CPU median %.1f / p99 %.1f / max %.1f "
           "us\n",
           zmp_strategy_name(s), k, qps, iters, it_max, infeasible, not_converged, t_us[k / 2],
           t_us[p99], t_us[k - 1], cpu_us[k / 2], cpu_us[p99], cpu_us[k - 1]);
    return 0;
}

int main(int argc, char **argv)
{
    const char *vehicle = argc > 1 ? argv[1] : "vehicles/gmc2500-1989.ini";
    zmpd_log_set_level(ZMPD_LOG_ERR);
    static zmpd_config cfg;
    zmpd_config_default(&cfg);
    static zmpd_tables tables;
    if (zfix_tables(&cfg, vehicle, &tables, "bench_pipeline") != 0)
        return 1;
    zsim_config sc;
    zsim_config_default(&sc);
    sc.repeat = 300;
    zsim_store st = { in, 0, MAXIN };
    zsim_frames(&tables.vehicle, &sc, zsim_store_frame, &st);
    const int n_in = st.n;
    int n_imu = 0;
    for (int i = 0; i < n_in; i++)
        n_imu += in[i].id == 0x100;

    unsigned long sum = 0;
    zmpd_sink sink = { drop, &sum };
    static zmpd_monitor mon;
    double best = 1e9;
    for (int rep = 0; rep < 3; rep++) {
        zmpd_monitor_init(&mon, &cfg, &tables, sink);
        struct timespec a, b;
        clock_gettime(CLOCK_MONOTONIC, &a);
        for (int i = 0; i < n_in; i++)
            zmpd_monitor_frame(&mon, &in[i]);
        clock_gettime(CLOCK_MONOTONIC, &b);
        double s = (double)(b.tv_sec - a.tv_sec) + (double)(b.tv_nsec - a.tv_nsec) * 1e-9;
        if (s < best)
            best = s;
    }
    printf("zmpd pipeline: %d frames (%d IMU) in %.3f s: %.0f ns/frame, %.0f ns per IMU "
           "sample with its frames (goal <= 1000 ns/frame) [%lu]\n",
           n_in, n_imu, best, best * 1e9 / n_in, best * 1e9 / n_imu, sum % 10);
    zmpd_tables_free(&tables);

    /* mpc and brake+steer on the first 20 manoeuvres: the frames never
     * answer the correction (open loop), so the MPC intervenes through most
     * of each, in states no correction recovers: the worst case, infeasible
     * QPs and long solves included.  bench_mpc times the closed loop. */
    static const zmp_strategy each[] = { ZMP_STRATEGY_MPC, ZMP_STRATEGY_BRAKE_STEER };
    for (int e = 0; e < 2; e++)
        if (time_mpc(vehicle, each[e], n_in / 15, sink) != 0)
            return 1;
    return 0;
}
