/*
 * bench_secoc.c - cost of authenticated frames: ns per secured-frame
 * signature and per verification (AES-128-CMAC through libcrypto, the
 * profile's defaults), medians of 21 batches; and the in-memory pipeline
 * with inputs and outputs authenticated against the same run classical.
 */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "auth.h"
#include "monitor.h"
#include "zmpd_fixture.h"
#include "secoc.h"
#include "sim_frames.h"

#define BATCH 20000
#define BATCHES 21
#define MAXIN (1 << 19)

static zmpd_frame in[MAXIN], secured[MAXIN];
static int n_in;

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int drop(void *ctx, const zmpd_frame *f)
{
    (*(unsigned long *)ctx) += f->data[0];
    return 0;
}

static double pipeline_ns(const zmpd_config *cfg, const zmpd_tables *tables,
                          const zmpd_frame *frames, zmpd_auth *auth)
{
    static zmpd_monitor mon;
    unsigned long sum = 0;
    zmpd_sink sink = { drop, &sum };
    double best = 1e9;
    char err[300];
    for (int rep = 0; rep < 3; rep++) {
        zmpd_monitor_init(&mon, cfg, tables, sink);
        if (auth) {
            zmpd_auth_close(auth);
            if (zmpd_auth_open(auth, &cfg->secoc, zmpd_binding_default(), 0, 0, err, sizeof err) !=
                0) {
                fprintf(stderr, "bench_secoc: %s\n", err);
                exit(1);
            }
            mon.auth = auth;
        }
        double a = now_s();
        for (int i = 0; i < n_in; i++)
            zmpd_monitor_frame(&mon, &frames[i]);
        double s = now_s() - a;
        if (s < best)
            best = s;
        if (auth && mon.total.auth_fail) {
            fprintf(stderr, "bench_secoc: %llu frames failed to verify\n",
                    (unsigned long long)mon.total.auth_fail);
            exit(1);
        }
    }
    return best * 1e9 / n_in;
}

int main(int argc, char **argv)
{
    const char *vehicle = argc > 1 ? argv[1] : "vehicles/gmc2500-1989.ini";
    const char *keyfile = argc > 2 ? argv[2] : NULL;
    zmpd_log_set_level(ZMPD_LOG_ERR);
    static const uint8_t key[16] = { 0xc0, 0xff, 0xee, 0,    0x11, 0x22, 0x33, 0x44,
                                     0x55, 0x66, 0x77, 0x88, 0x99, 0xaa, 0xbb, 0xcc };
    zmpd_secoc_key k;
    zmpd_secoc_profile p;
    zmpd_secoc_profile_default(&p);
    if (zmpd_secoc_key_init(&k, key) != 0)
        return 1;
    zmpd_frame f, g;
    memset(&f, 0, sizeof f);
    f.id = 0x0c0;
    f.len = 8;
    static zmpd_frame signed_batch[BATCH];
    double sign_ns[BATCHES], verify_ns[BATCHES];
    uint64_t fv = 1, last = 0, ok = 0;
    for (int b = 0; b < BATCHES; b++) {
        double a = now_s();
        for (int i = 0; i < BATCH; i++) {
            f.data[2] = (uint8_t)i;
            zmpd_secoc_sign(&k, &p, f.id, 0, f.data, fv++, &signed_batch[i]);
        }
        sign_ns[b] = (now_s() - a) * 1e9 / BATCH;
        a = now_s();
        for (int i = 0; i < BATCH; i++) {
            uint8_t pl[8];
            uint64_t got;
            ok += zmpd_secoc_verify(&k, &p, &signed_batch[i], last, &got, pl) == ZMPD_SECOC_OK;
            last = got;
        }
        verify_ns[b] = (now_s() - a) * 1e9 / BATCH;
    }
    (void)g;
    qsort(sign_ns, BATCHES, sizeof sign_ns[0], cmp);
    qsort(verify_ns, BATCHES, sizeof verify_ns[0], cmp);
    printf("secoc: AES-128-CMAC, 16-byte secured frame (2 freshness, 6 MAC bytes): "
           "sign %.0f ns, verify %.0f ns per frame (medians of %d x %d; %llu of %d verified)\n",
           sign_ns[BATCHES / 2], verify_ns[BATCHES / 2], BATCHES, BATCH, (unsigned long long)ok,
           BATCHES * BATCH);
    if (ok != (uint64_t)BATCHES * BATCH)
        return 1;

    if (!keyfile)
        return 0;
    static zmpd_config cfg;
    zmpd_config_default(&cfg);
    static zmpd_tables tables;
    if (zfix_tables(&cfg, vehicle, &tables, "bench_secoc") != 0)
        return 1;
    zsim_config sc;
    zsim_config_default(&sc);
    sc.repeat = 150;
    zsim_store st = { in, 0, MAXIN };
    zsim_frames(&tables.vehicle, &sc, zsim_store_frame, &st);
    n_in = st.n;
    /* Inputs signed with key 2 of the key file as the bench's zmpd.ini has it. */
    char err[600];
    zmpd_secoc_keyfile kf;
    if (zmpd_secoc_keys_load(keyfile, 0, &kf, err, sizeof err) != 0 ||
        zmpd_secoc_keys_find(&kf, 2) < 0) {
        fprintf(stderr, "bench_secoc: %s\n", err);
        return 1;
    }
    zmpd_secoc_key ik;
    zmpd_secoc_key_init(&ik, kf.key[zmpd_secoc_keys_find(&kf, 2)]);
    zmpd_secoc_keys_wipe(&kf);
    static uint64_t fvs[0x800];
    for (int i = 0; i < n_in; i++)
        zmpd_secoc_sign(&ik, &p, in[i].id, 0, in[i].data, ++fvs[in[i].id], &secured[i]),
            secured[i].t_ns = in[i].t_ns;
    const double plain = pipeline_ns(&cfg, &tables, in, NULL);
    zmpd_config_set(&cfg, "secoc", "mode", "inputs+outputs", err, sizeof err);
    zmpd_config_set(&cfg, "secoc", "key_file", keyfile, err, sizeof err);
    static zmpd_auth auth;
    const double authd = pipeline_ns(&cfg, &tables, secured, &auth);
    printf("secoc: pipeline in memory, %d frames: %.0f ns/frame classical, %.0f ns/frame "
           "with inputs verified and outputs signed\n",
           n_in, plain, authd);
    zmpd_auth_close(&auth);
    zmpd_tables_free(&tables);
    zmpd_secoc_key_free(&ik);
    zmpd_secoc_key_free(&k);
    return 0;
}
