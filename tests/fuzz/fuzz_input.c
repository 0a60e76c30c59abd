/*
 * fuzz_input.c - libFuzzer target for the sampled-series reader of
 * `zmp sim --input` and the varying-speed simulation behind it (correction
 * #1, then brake+steer): any bytes give a series the simulation accepts or
 * a "file:line: column: what" refusal, never a crash, a leak or undefined
 * behaviour.
 */
#define _POSIX_C_SOURCE 200809L
#include "zmp_cli.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static zmp_vehicle v;
    static int have;
    if (!have) {
        zmp_error e;
        if (zmp_vehicle_load(ZMP_SRCDIR "/vehicles/gmc2500-1989.ini", &v, &e) != ZMP_OK)
            __builtin_trap();
        have = 1;
    }
    if (size == 0)
        return 0;
    FILE *f = fmemopen((void *)data, size, "r");
    if (!f)
        return 0;
    zmp_input *in = NULL;
    long n = 0;
    double dt = 0.0;
    char err[512] = "";
    const int rc = cli_input_read_file(f, "fuzz.csv", &in, &n, &dt, err, sizeof err);
    fclose(f);
    if (rc != 0) {
        if (strncmp(err, "fuzz.csv", 8) != 0)
            __builtin_trap(); /* every refusal names the file */
        return 0;
    }
    zmp_series_config c;
    zmp_series_config_default(&c);
    c.dt = dt;
    zmp_sim_summary s;
    /* what the reader accepts the simulation must take */
    if (zmp_simulate_series(&v, &c, in, n > 400 ? 400 : n, NULL, NULL, &s) != ZMP_OK)
        __builtin_trap();
    /* and brake+steer's, the MPC deciding with the brake at the series'
     * speeds (a shorter run: each sample may solve a QP) */
    c.guard.strategy = ZMP_STRATEGY_BRAKE_STEER;
    if (zmp_simulate_series(&v, &c, in, n > 200 ? 200 : n, NULL, NULL, &s) != ZMP_OK)
        __builtin_trap();
    free(in);
    return 0;
}
