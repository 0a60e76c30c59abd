/*
 * bench_pipeline.c - cost of zmpd's pipeline alone (no parsing, no
 * output I/O): simulated frames from memory through the monitor into a
 * sink that drops them.  Goal (DESIGN.md): <= 1 us per frame.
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

static int drop(void *ctx, const zmpd_frame *f)
{
    (*(unsigned long *)ctx) += f->data[0];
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
    return 0;
}
