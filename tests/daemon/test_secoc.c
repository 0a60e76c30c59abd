/*
 * test_secoc.c - authenticated frames: AES-128-CMAC against RFC 4493, the
 * shared C/Python vectors (tests/data/secoc_vectors.txt), truncation,
 * freshness rebuilt across the truncation wrap, window, replay, wrong id
 * and wrong key, no allocation per frame, the key file's refusals, the
 * freshness file across restarts, and the whole pipeline signed both ways.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <cmocka.h>
#include <openssl/crypto.h>

#include "auth.h"
#include "monitor.h"
#include "out_frames.h"
#include "secoc.h"
#include "sim_frames.h"

#define VECTORS ZMP_SRCDIR "/tests/data/secoc_vectors.txt"
#define VEHICLE ZMP_SRCDIR "/vehicles/gmc2500-1989.ini"
#define N(a) (sizeof(a) / sizeof((a)[0]))

/* libcrypto's allocations, counted: nothing per frame after setup. */
static long crypto_allocs;
static void *count_malloc(size_t n, const char *file, int line)
{
    (void)file;
    (void)line;
    crypto_allocs++;
    return malloc(n);
}
static void *count_realloc(void *p, size_t n, const char *file, int line)
{
    (void)file;
    (void)line;
    crypto_allocs++;
    return realloc(p, n);
}
static void count_free(void *p, const char *file, int line)
{
    (void)file;
    (void)line;
    free(p);
}

static char tmpdir[] = "/tmp/zmpd-secoc-XXXXXX";

static const uint8_t KEY[16] = { 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15 };
static const uint8_t OTHER[16] = { 0xf0, 0xe1, 0xd2, 0xc3, 0xb4, 0xa5, 0x96, 0x87,
                                   0x78, 0x69, 0x5a, 0x4b, 0x3c, 0x2d, 0x1e, 0x0f };

static size_t unhex(const char *s, uint8_t *out, size_t max)
{
    if (strcmp(s, "-") == 0)
        return 0;
    size_t n = strlen(s) / 2;
    assert_true(strlen(s) % 2 == 0 && n <= max);
    for (size_t i = 0; i < n; i++) {
        unsigned v;
        assert_int_equal(sscanf(s + 2 * i, "%2x", &v), 1);
        out[i] = (uint8_t)v;
    }
    return n;
}

/* ---- the shared vectors ------------------------------------------------------ */
static void test_vectors(void **state)
{
    (void)state;
    FILE *fp = fopen(VECTORS, "r");
    assert_non_null(fp);
    char line[1024];
    int n_cmac = 0, n_sign = 0, n_verify = 0;
    int seen[ZMPD_SECOC_V_COUNT] = { 0 };
    while (fgets(line, sizeof line, fp)) {
        char kind[16], a[600], b[600], c[600], d[600], e[600];
        unsigned id, fvl, macl;
        unsigned long long x, y;
        uint8_t key[16], msg[300], want[80];
        zmpd_secoc_key k;
        if (line[0] == '#')
            continue;
        assert_int_equal(sscanf(line, "%15s", kind), 1);
        if (strcmp(kind, "cmac") == 0) {
            assert_int_equal(sscanf(line, "%*s %599s %599s %599s", a, b, c), 3);
            assert_int_equal(unhex(a, key, 16), 16);
            size_t n = unhex(b, msg, sizeof msg);
            assert_int_equal(unhex(c, want, 16), 16);
            assert_int_equal(zmpd_secoc_key_init(&k, key), 0);
            uint8_t mac[16];
            assert_int_equal(zmpd_secoc_cmac(&k, msg, n, mac), 0);
            assert_memory_equal(mac, want, 16);
            zmpd_secoc_key_free(&k);
            n_cmac++;
        } else if (strcmp(kind, "sign") == 0) {
            assert_int_equal(
                sscanf(line, "%*s %599s %x %u %u %llu %599s %599s", a, &id, &fvl, &macl, &x, b, c),
                7);
            unhex(a, key, 16);
            assert_int_equal(unhex(b, msg, 8), 8);
            size_t n = unhex(c, want, sizeof want);
            zmpd_secoc_profile p = { fvl, macl, 1 };
            assert_int_equal(zmpd_secoc_profile_check(&p, a, sizeof a), 0);
            assert_int_equal(n, zmpd_secoc_frame_len(&p));
            assert_int_equal(zmpd_secoc_key_init(&k, key), 0);
            zmpd_frame f;
            memset(&f, 0, sizeof f);
            assert_int_equal(zmpd_secoc_sign(&k, &p, id, 0, msg, x, &f), 0);
            assert_int_equal(f.len, n);
            assert_int_equal(f.flags, ZMPD_FRAME_FD);
            assert_int_equal(f.id, id);
            assert_memory_equal(f.data, want, n);
            /* The payload is untouched: the classical layout is kept. */
            assert_memory_equal(f.data, msg, 8);
            zmpd_secoc_key_free(&k);
            n_sign++;
        } else if (strcmp(kind, "verify") == 0) {
            assert_int_equal(sscanf(line, "%*s %599s %x %u %u %llu %llu %599s %599s %599s", a, &id,
                                    &fvl, &macl, &x, &y, b, d, e),
                             9);
            unhex(a, key, 16);
            zmpd_frame f;
            memset(&f, 0, sizeof f);
            f.id = id;
            f.len = (uint8_t)unhex(b, f.data, 64);
            f.flags = f.len > 8 ? ZMPD_FRAME_FD : 0;
            zmpd_secoc_profile p = { fvl, macl, x };
            assert_int_equal(zmpd_secoc_key_init(&k, key), 0);
            uint64_t fv = 0;
            uint8_t payload[8];
            zmpd_secoc_verdict v = zmpd_secoc_verify(&k, &p, &f, y, &fv, payload);
            static const char *const tok[] = { "ok", "not_secured", "stale", "bad_mac" };
            assert_true((unsigned)v < N(tok));
            if (strcmp(tok[v], d) != 0)
                fail_msg("%s: got %s", line, tok[v]);
            seen[v]++;
            if (v == ZMPD_SECOC_OK) {
                assert_int_equal(fv, strtoull(e, NULL, 10));
                assert_memory_equal(payload, f.data, 8);
            }
            zmpd_secoc_key_free(&k);
            n_verify++;
        }
    }
    fclose(fp);
    assert_int_equal(n_cmac, 4); /* RFC 4493, section 4: all four examples */
    assert_true(n_sign >= 20 && n_verify >= 40);
    for (int v = 0; v <= ZMPD_SECOC_BAD_MAC; v++)
        assert_true(seen[v] > 0);
}

/* The per-frame CMAC against libcrypto's EVP_MAC CMAC: every length from
 * 0 to 80 bytes (0..5 blocks, complete and partial), random keys. */
static void test_cmac_matches_evp_mac(void **state)
{
    (void)state;
    uint32_t rnd = 12345;
    for (int trial = 0; trial < 400; trial++) {
        uint8_t key[16], msg[80], a[16], b[16];
        for (int i = 0; i < 16; i++)
            key[i] = (uint8_t)((rnd = rnd * 1103515245u + 12345u) >> 16);
        for (int i = 0; i < 80; i++)
            msg[i] = (uint8_t)((rnd = rnd * 1103515245u + 12345u) >> 16);
        const size_t len = (size_t)(trial % 81);
        zmpd_secoc_key k;
        assert_int_equal(zmpd_secoc_key_init(&k, key), 0);
        assert_int_equal(zmpd_secoc_cmac(&k, msg, len, a), 0);
        assert_int_equal(zmpd_secoc_cmac_evp(key, msg, len, b), 0);
        assert_memory_equal(a, b, 16);
        zmpd_secoc_key_free(&k);
    }
}

/* ---- the profile, exercised -------------------------------------------------- */
static void test_fv_rebuild_wrap(void **state)
{
    (void)state;
    assert_int_equal(zmpd_secoc_fv_rebuild(0xfffe, 0xffff, 2), 0xffff);
    assert_int_equal(zmpd_secoc_fv_rebuild(0xfffe, 0x0001, 2), 0x10001);
    assert_int_equal(zmpd_secoc_fv_rebuild(0xffff, 0xffff, 2), 0x1ffff); /* same: next period */
    assert_int_equal(zmpd_secoc_fv_rebuild(0x12345ffff, 0x0000, 2), 0x123460000);
    assert_int_equal(zmpd_secoc_fv_rebuild(0x2ff, 0x00, 1), 0x300);
    assert_int_equal(zmpd_secoc_fv_rebuild(0, 0, 4), UINT64_C(1) << 32);
    /* Every step 1 .. 2^16 is rebuilt exactly, wherever last is. */
    const uint64_t lasts[] = { 0, 1, 0xfffe, 0xffff, 0x10000, 0xabcdef12345 };
    for (size_t i = 0; i < N(lasts); i++)
        for (uint64_t step = 1; step <= 0x10000; step += 97)
            assert_int_equal(zmpd_secoc_fv_rebuild(lasts[i], (lasts[i] + step) & 0xffff, 2),
                             lasts[i] + step);
}

static zmpd_frame payload_frame(uint32_t id, unsigned counter)
{
    zmpd_frame f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = 8;
    f.data[2] = 0x34;
    f.data[3] = 0x12;
    zmpd_e2e_protect(id, f.data, counter);
    return f;
}

static void test_sequence_replay_window_id_key(void **state)
{
    (void)state;
    zmpd_secoc_key k, wrong;
    assert_int_equal(zmpd_secoc_key_init(&k, KEY), 0);
    assert_int_equal(zmpd_secoc_key_init(&wrong, OTHER), 0);
    zmpd_secoc_profile p;
    zmpd_secoc_profile_default(&p);
    assert_int_equal(zmpd_secoc_frame_len(&p), 16);
    static zmpd_frame sent[70000];
    /* Across two truncation wraps, in order: every frame accepted once. */
    uint64_t last = 1000;
    for (unsigned i = 0; i < N(sent); i++) {
        zmpd_frame f = payload_frame(0x0c0, i);
        assert_int_equal(zmpd_secoc_sign(&k, &p, 0x0c0, 0, f.data, 1001 + i, &sent[i]), 0);
        uint64_t fv;
        uint8_t pl[8];
        assert_int_equal(zmpd_secoc_verify(&k, &p, &sent[i], last, &fv, pl), ZMPD_SECOC_OK);
        assert_int_equal(fv, 1001 + i);
        assert_memory_equal(pl, f.data, 8);
        last = fv;
    }
    /* Replays of every one of them: refused (stale within half the
     * truncation period, bad MAC beyond it). */
    int stale = 0, bad = 0;
    for (unsigned i = 0; i < N(sent); i++) {
        uint64_t fv = 0;
        uint8_t pl[8];
        zmpd_secoc_verdict v = zmpd_secoc_verify(&k, &p, &sent[i], last, &fv, pl);
        assert_true(v == ZMPD_SECOC_STALE || v == ZMPD_SECOC_BAD_MAC);
        stale += v == ZMPD_SECOC_STALE;
        bad += v == ZMPD_SECOC_BAD_MAC;
    }
    assert_true(stale > 0 && bad > 0);
    assert_int_equal(stale + bad, (int)N(sent));
    /* The same with a window of the whole truncation period: all bad MAC,
     * because the MAC covers the full freshness. */
    zmpd_secoc_profile wide = p;
    wide.window = 1u << 16;
    uint64_t fv;
    uint8_t pl[8];
    assert_int_equal(zmpd_secoc_verify(&k, &wide, &sent[N(sent) - 1], last, &fv, pl),
                     ZMPD_SECOC_BAD_MAC);
    /* Window: lost frames within it are fine, beyond it refused. */
    zmpd_frame f = payload_frame(0x0c0, 1), g;
    zmpd_secoc_profile narrow = p;
    narrow.window = 10;
    zmpd_secoc_sign(&k, &narrow, 0x0c0, 0, f.data, 110, &g);
    assert_int_equal(zmpd_secoc_verify(&k, &narrow, &g, 100, &fv, pl), ZMPD_SECOC_OK);
    assert_int_equal(zmpd_secoc_verify(&k, &narrow, &g, 99, &fv, pl), ZMPD_SECOC_STALE);
    /* Another id, another key, a bit flipped anywhere: bad MAC. */
    zmpd_secoc_sign(&k, &p, 0x0c0, 0, f.data, 5000, &g);
    zmpd_frame h = g;
    h.id = 0x180;
    assert_int_equal(zmpd_secoc_verify(&k, &p, &h, 4999, &fv, pl), ZMPD_SECOC_BAD_MAC);
    h = g;
    h.flags |= ZMPD_FRAME_EFF;
    assert_int_equal(zmpd_secoc_verify(&k, &p, &h, 4999, &fv, pl), ZMPD_SECOC_BAD_MAC);
    assert_int_equal(zmpd_secoc_verify(&wrong, &p, &g, 4999, &fv, pl), ZMPD_SECOC_BAD_MAC);
    for (unsigned bit = 0; bit < 8 * 16; bit++) {
        if (bit >= 64 && bit < 80)
            continue; /* freshness bits: a different (stale or bad) value */
        h = g;
        h.data[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        assert_int_equal(zmpd_secoc_verify(&k, &p, &h, 4999, &fv, pl), ZMPD_SECOC_BAD_MAC);
    }
    /* Not secured: classical, short, long. */
    h = g;
    h.flags = 0;
    assert_int_equal(zmpd_secoc_verify(&k, &p, &h, 4999, &fv, pl), ZMPD_SECOC_NOT_SECURED);
    h = g;
    h.len = 12;
    assert_int_equal(zmpd_secoc_verify(&k, &p, &h, 4999, &fv, pl), ZMPD_SECOC_NOT_SECURED);
    zmpd_secoc_key_free(&k);
    zmpd_secoc_key_free(&wrong);
}

static void test_no_allocation_per_frame(void **state)
{
    (void)state;
    zmpd_secoc_key k;
    assert_int_equal(zmpd_secoc_key_init(&k, KEY), 0);
    zmpd_secoc_profile p;
    zmpd_secoc_profile_default(&p);
    zmpd_frame f = payload_frame(0x100, 0), g;
    uint64_t fv;
    uint8_t pl[8];
    /* The first use may fetch lazily; count from the second. */
    zmpd_secoc_sign(&k, &p, 0x100, 0, f.data, 1, &g);
    zmpd_secoc_verify(&k, &p, &g, 0, &fv, pl);
    const long before = crypto_allocs;
    for (uint64_t i = 2; i < 2002; i++) {
        assert_int_equal(zmpd_secoc_sign(&k, &p, 0x100, 0, f.data, i, &g), 0);
        assert_int_equal(zmpd_secoc_verify(&k, &p, &g, i - 1, &fv, pl), ZMPD_SECOC_OK);
    }
    assert_int_equal(crypto_allocs, before);
    /* The counter works: a new context does allocate. */
    zmpd_secoc_key k2;
    assert_int_equal(zmpd_secoc_key_init(&k2, KEY), 0);
    assert_true(crypto_allocs > before);
    zmpd_secoc_key_free(&k2);
    zmpd_secoc_key_free(&k);
}

static void test_profile_check(void **state)
{
    (void)state;
    char err[200];
    zmpd_secoc_profile ok[] = {
        { 2, 6, 1 }, { 3, 5, 1u << 23 }, { 4, 8, 1u << 31 }, { 1, 7, 256 }, { 4, 4, 1 }
    };
    for (size_t i = 0; i < N(ok); i++)
        assert_int_equal(zmpd_secoc_profile_check(&ok[i], err, sizeof err), 0);
    zmpd_secoc_profile bad[] = { { 0, 8, 1 }, { 5, 7, 1 }, { 2, 3, 1 },    { 2, 9, 1 },
                                 { 2, 5, 1 }, { 2, 6, 0 }, { 2, 6, 65537 } };
    for (size_t i = 0; i < N(bad); i++)
        assert_int_equal(zmpd_secoc_profile_check(&bad[i], err, sizeof err), -1);
}

/* ---- key file ------------------------------------------------------------------ */
static const char *write_file(const char *name, const char *text, mode_t mode)
{
    static char path[256];
    snprintf(path, sizeof path, "%s/%s", tmpdir, name);
    unlink(path);
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, text, strlen(text)), (ssize_t)strlen(text));
    assert_int_equal(fchmod(fd, mode), 0);
    close(fd);
    return path;
}

#define HEXKEY1 "000102030405060708090a0b0c0d0e0f"
#define HEXKEY2 "F0E1D2C3B4A5968778695A4B3C2D1E0F"

static void test_key_file(void **state)
{
    (void)state;
    zmpd_secoc_keyfile kf;
    char err[400];
    const char *text = "# keys\n1 " HEXKEY1 "\n\n  2\t" HEXKEY2 "   # input key\n";
    const char *p = write_file("keys", text, 0600);
    assert_int_equal(zmpd_secoc_keys_load(p, 0, &kf, err, sizeof err), 0);
    assert_int_equal(kf.n, 2);
    assert_int_equal(zmpd_secoc_keys_find(&kf, 2), 1);
    assert_memory_equal(kf.key[0], KEY, 16);
    assert_memory_equal(kf.key[1], OTHER, 16);
    assert_int_equal(zmpd_secoc_keys_find(&kf, 3), -1);
    zmpd_secoc_keys_wipe(&kf);
    static const uint8_t zero[sizeof kf.key] = { 0 };
    assert_memory_equal(kf.key, zero, sizeof kf.key);

    /* Group or world bits: refused, the message names file and mode. */
    const mode_t modes[] = { 0640, 0644, 0604, 0620, 0602, 0660 };
    for (size_t i = 0; i < N(modes); i++) {
        p = write_file("keys", text, modes[i]);
        assert_int_equal(zmpd_secoc_keys_load(p, 0, &kf, err, sizeof err), -1);
        char want[32];
        snprintf(want, sizeof want, "mode %04o", (unsigned)modes[i]);
        assert_non_null(strstr(err, want));
        assert_non_null(strstr(err, p));
        assert_null(strstr(err, HEXKEY1));
    }
    /* Owned by someone else: refused unless that is the daemon's user. */
    p = write_file("keys", text, 0600);
    if (geteuid() == 0 && chown(p, 4321, 4321) == 0) {
        assert_int_equal(zmpd_secoc_keys_load(p, 1234, &kf, err, sizeof err), -1);
        assert_non_null(strstr(err, "uid 4321"));
        assert_int_equal(zmpd_secoc_keys_load(p, 4321, &kf, err, sizeof err), 0);
        zmpd_secoc_keys_wipe(&kf);
    }
    /* Bad lines: file:line: what, never the key or the line. */
    struct {
        const char *text, *want;
    } bad[] = {
        { "1 " HEXKEY1 "\n1 " HEXKEY2 "\n", ":2: key 1: defined twice" },
        { "1 000102030405060708090a0b0c0d0e0\n", ":1: key 1: not 32 hex digits" },
        { "1 000102030405060708090a0b0c0d0e0fff\n", ":1: key 1: not 32 hex digits" },
        { "1 000102030405060708090a0b0c0d0eXf\n", ":1: key 1: not 32 hex digits" },
        { "# only\n\nx " HEXKEY1 "\n", ":3: key id" },
        { "70000 " HEXKEY1 "\n", ":1: key id" },
        { "# nothing\n", "no keys" },
    };
    for (size_t i = 0; i < N(bad); i++) {
        p = write_file("keys", bad[i].text, 0600);
        assert_int_equal(zmpd_secoc_keys_load(p, 0, &kf, err, sizeof err), -1);
        if (!strstr(err, bad[i].want))
            fail_msg("'%s': %s", bad[i].want, err);
        assert_null(strstr(err, "0102030405"));
        assert_null(strstr(err, "C3B4A5"));
    }
    assert_int_equal(zmpd_secoc_keys_load("/nonexistent/keys", 0, &kf, err, sizeof err), -1);
    assert_non_null(strstr(err, "/nonexistent/keys"));
    assert_int_equal(zmpd_secoc_keys_load(tmpdir, 0, &kf, err, sizeof err), -1);
}

/* ---- freshness file ----------------------------------------------------------------- */
static void test_freshness_across_restarts(void **state)
{
    (void)state;
    char path[256], err[300];
    snprintf(path, sizeof path, "%s/freshness", tmpdir);
    unlink(path);
    const uint32_t ids[] = { 0x0c0, 0x100 };
    const zmpd_secoc_dir dirs[] = { ZMPD_SECOC_TX, ZMPD_SECOC_RX };
    static zmpd_secoc_store st;
    assert_int_equal(zmpd_secoc_store_open(&st, path, 16, ids, dirs, 2, err, sizeof err), 0);
    zmpd_secoc_chan *tx = zmpd_secoc_store_chan(&st, ZMPD_SECOC_TX, 0x0c0);
    zmpd_secoc_chan *rx = zmpd_secoc_store_chan(&st, ZMPD_SECOC_RX, 0x100);
    assert_non_null(tx);
    assert_non_null(rx);
    assert_null(zmpd_secoc_store_chan(&st, ZMPD_SECOC_RX, 0x0c0));
    uint64_t fv, first = 0, sent_max = 0;
    const uint64_t w0 = st.writes;
    for (int i = 0; i < 100; i++) {
        assert_int_equal(zmpd_secoc_next_tx(&st, tx, &fv), 0);
        if (i == 0)
            first = fv;
        assert_true(fv > sent_max || i == 0);
        sent_max = fv;
    }
    assert_int_equal(first, 16); /* 0 + the reserve */
    /* One write per reserve of 16 values, not one per frame. */
    assert_true(st.writes - w0 >= 100 / 16 && st.writes - w0 <= 100 / 16 + 1);
    uint64_t accepted = 0;
    for (uint64_t v = 5; v < 300; v += 7) {
        assert_int_equal(zmpd_secoc_accept_rx(&st, rx, v), 0);
        accepted = v;
    }
    /* Restart: TX starts above everything sent, RX refuses all it accepted. */
    static zmpd_secoc_store st2;
    assert_int_equal(zmpd_secoc_store_open(&st2, path, 16, ids, dirs, 2, err, sizeof err), 0);
    tx = zmpd_secoc_store_chan(&st2, ZMPD_SECOC_TX, 0x0c0);
    rx = zmpd_secoc_store_chan(&st2, ZMPD_SECOC_RX, 0x100);
    assert_int_equal(zmpd_secoc_next_tx(&st2, tx, &fv), 0);
    assert_true(fv > sent_max);
    assert_true(fv <= sent_max + 3 * 16);
    assert_true(rx->fv >= accepted);
    assert_true(rx->fv <= accepted + 16);
    /* A frame accepted before the restart fails to verify now. */
    zmpd_secoc_key k;
    assert_int_equal(zmpd_secoc_key_init(&k, KEY), 0);
    zmpd_secoc_profile p;
    zmpd_secoc_profile_default(&p);
    zmpd_frame f = payload_frame(0x100, 3), g;
    zmpd_secoc_sign(&k, &p, 0x100, 0, f.data, accepted, &g);
    uint8_t pl[8];
    assert_true(zmpd_secoc_verify(&k, &p, &g, rx->fv, &fv, pl) != ZMPD_SECOC_OK);
    zmpd_secoc_key_free(&k);
    /* A channel not asked for now is kept in the file. */
    const uint32_t only[] = { 0x0c0 };
    const zmpd_secoc_dir only_dir[] = { ZMPD_SECOC_TX };
    assert_int_equal(zmpd_secoc_store_open(&st2, path, 16, only, only_dir, 1, err, sizeof err), 0);
    assert_non_null(zmpd_secoc_store_chan(&st2, ZMPD_SECOC_RX, 0x100));

    /* Bad files: file:line. */
    struct {
        const char *text, *want;
    } bad[] = {
        { "tx 0C0 12\nzz 100 3\n", ":2: not" },
        { "tx 0C0\n", ":1: not" },
        { "rx 100 4611686018427387904\n", ":1: freshness" },
        { "tx 0C0 12 13\n", ":1: not" },
    };
    for (size_t i = 0; i < N(bad); i++) {
        const char *q = write_file("badfresh", bad[i].text, 0600);
        assert_int_equal(zmpd_secoc_store_open(&st2, q, 16, ids, dirs, 2, err, sizeof err), -1);
        if (!strstr(err, bad[i].want))
            fail_msg("'%s': %s", bad[i].want, err);
    }
    /* Unwritable: refused at open, and a TX value past the bound is not
     * handed out. */
    assert_int_equal(
        zmpd_secoc_store_open(&st2, "/nonexistent/dir/f", 16, ids, dirs, 2, err, sizeof err), -1);
    assert_int_equal(zmpd_secoc_store_open(&st2, path, 16, ids, dirs, 2, err, sizeof err), 0);
    snprintf(st2.path, sizeof st2.path, "/nonexistent/dir/f");
    tx = zmpd_secoc_store_chan(&st2, ZMPD_SECOC_TX, 0x0c0);
    int failed = 0;
    for (int i = 0; i < 40; i++)
        failed += zmpd_secoc_next_tx(&st2, tx, &fv) != 0;
    assert_true(failed > 0);
    assert_true(tx->fv <= tx->bound);
}

/* ---- the pipeline, signed both ways ------------------------------------------------ */
#define MAXIN 8192
static zmpd_frame sim_in[MAXIN];
static int n_in;

static capture plain_out, signed_out;

static void run_pipeline(zmpd_config *c, const zmpd_frame *in, int n, capture *out)
{
    static zmpd_tables tables;
    static zmpd_monitor mon;
    static zmpd_auth auth;
    char err[400];
    if (zmpd_tables_build(&tables, c, err, sizeof err) != 0)
        fail_msg("%s", err);
    out->n = 0;
    zmpd_sink sink = { capture_write, out };
    assert_int_equal(zmpd_monitor_init(&mon, c, &tables, sink), 0);
    if (zmpd_auth_open(&auth, &c->secoc, zmpd_binding_default(), 0, 0, err, sizeof err) != 0)
        fail_msg("%s", err);
    if (auth.mode != ZMPD_AUTH_OFF)
        mon.auth = &auth;
    for (int i = 0; i < n; i++)
        zmpd_monitor_frame(&mon, &in[i]);
    assert_int_equal(mon.total.auth_fail, 0);
    zmpd_auth_close(&auth);
    zmpd_monitor_free(&mon); /* brake+steer's MPC gives its solver back */
    zmpd_tables_free(&tables);
}

static void test_pipeline_signed(void **state)
{
    (void)state;
    zmp_vehicle v;
    zmp_error e;
    assert_int_equal(zmp_vehicle_load(VEHICLE, &v, &e), ZMP_OK);
    zsim_config sim;
    zsim_config_default(&sim);
    zsim_store st = { sim_in, 0, MAXIN };
    assert_int_equal(zsim_frames(&v, &sim, zsim_store_frame, &st), 0);
    n_in = st.n;

    /* correction #1, and brake+steer: both its requests signed too */
    static const zmp_strategy each[] = { ZMP_STRATEGY_RETURN, ZMP_STRATEGY_BRAKE_STEER };
    static zmpd_config c;
    const char *keys = write_file("pipe.keys", "1 " HEXKEY1 "\n2 " HEXKEY2 "\n", 0600);
    char err[300];
    zmpd_secoc_key in_key, out_key;
    assert_int_equal(zmpd_secoc_key_init(&in_key, OTHER), 0);
    assert_int_equal(zmpd_secoc_key_init(&out_key, KEY), 0);
    for (int k = 0; k < 2; k++) {
        zmpd_config_default(&c);
        snprintf(c.vehicle, sizeof c.vehicle, "%s", VEHICLE);
        c.guard.strategy = each[k];
        run_pipeline(&c, sim_in, n_in, &plain_out);

        /* The vehicle signs its inputs with key 2, zmpd its outputs with 1. */
        assert_int_equal(zmpd_config_set(&c, "secoc", "mode", "inputs+outputs", err, sizeof err),
                         0);
        assert_int_equal(zmpd_config_set(&c, "secoc", "key_file", keys, err, sizeof err), 0);
        assert_int_equal(zmpd_config_check(&c, err, sizeof err), 0);
        static zmpd_frame secured[MAXIN];
        uint64_t fv[0x800] = { 0 };
        for (int i = 0; i < n_in; i++) {
            secured[i] = sim_in[i];
            assert_int_equal(zmpd_secoc_sign(&in_key, &c.secoc.profile, sim_in[i].id, 0,
                                             sim_in[i].data, ++fv[sim_in[i].id], &secured[i]),
                             0);
        }
        run_pipeline(&c, secured, n_in, &signed_out);

        /* Same answers, each now secured and authentic under the output key. */
        assert_true(plain_out.n > 100);
        assert_int_equal(signed_out.n, plain_out.n);
        uint64_t last[0x800];
        for (int i = 0; i < 0x800; i++)
            last[i] = 0;
        int corrections = 0, brakes = 0;
        for (int i = 0; i < plain_out.n; i++) {
            const zmpd_frame *s = &signed_out.f[i];
            assert_int_equal(s->id, plain_out.f[i].id);
            assert_int_equal(s->flags, ZMPD_FRAME_FD);
            assert_int_equal(s->len, 16);
            uint64_t got;
            uint8_t pl[8];
            assert_int_equal(
                zmpd_secoc_verify(&out_key, &c.secoc.profile, s, last[s->id], &got, pl),
                ZMPD_SECOC_OK);
            last[s->id] = got;
            assert_memory_equal(pl, plain_out.f[i].data, 8);
            corrections += s->id == ZMP_DBC_VEHICLE_ZMP_CORRECTION_FRAME_ID;
            brakes += s->id == ZMP_DBC_VEHICLE_ZMP_BRAKE_REQUEST_FRAME_ID;
        }
        assert_true(corrections > 0);
        assert_true(each[k] == ZMP_STRATEGY_BRAKE_STEER ? brakes == corrections : brakes == 0);
    }

    /* The plain inputs, or inputs signed with the output key, are all
     * dropped when inputs must be signed: no status, no correction. */
    static zmpd_tables tables;
    static zmpd_monitor mon;
    static zmpd_auth auth;
    assert_int_equal(zmpd_tables_build(&tables, &c, err, sizeof err), 0);
    capture *out = &plain_out;
    out->n = 0;
    zmpd_sink sink = { capture_write, out };
    assert_int_equal(zmpd_monitor_init(&mon, &c, &tables, sink), 0);
    assert_int_equal(zmpd_auth_open(&auth, &c.secoc, zmpd_binding_default(), 0, 0, err, sizeof err),
                     0);
    mon.auth = &auth;
    for (int i = 0; i < n_in; i++) {
        zmpd_frame f = sim_in[i];
        if (i % 2) {
            zmpd_frame g;
            zmpd_secoc_sign(&out_key, &c.secoc.profile, f.id, 0, f.data, 1 + (uint64_t)i, &g);
            f = g;
            f.t_ns = sim_in[i].t_ns;
        }
        zmpd_monitor_frame(&mon, &f);
    }
    assert_int_equal(mon.total.auth_fail, (uint64_t)n_in);
    assert_int_equal(mon.total.imu, 0);
    assert_int_equal(mon.total.correction_out, 0);
    assert_int_equal(auth.rejected[ZMPD_SECOC_NOT_SECURED] + auth.rejected[ZMPD_SECOC_BAD_MAC],
                     (uint64_t)n_in);
    zmpd_auth_close(&auth);
    zmpd_monitor_free(&mon);
    zmpd_tables_free(&tables);
    zmpd_secoc_key_free(&in_key);
    zmpd_secoc_key_free(&out_key);
}

static void test_config(void **state)
{
    (void)state;
    static zmpd_config c;
    zmpd_config_default(&c);
    char err[300];
    assert_int_equal(c.secoc.mode, ZMPD_AUTH_OFF);
    assert_int_equal(zmpd_config_check(&c, err, sizeof err), 0);
    assert_int_equal(zmpd_config_set(&c, "secoc", "mode", "outputs", err, sizeof err), 0);
    assert_int_equal(zmpd_config_check(&c, err, sizeof err), -1); /* no key file */
    assert_non_null(strstr(err, "key_file"));
    assert_int_equal(zmpd_config_set(&c, "secoc", "key_file", "/k", err, sizeof err), 0);
    assert_int_equal(zmpd_config_check(&c, err, sizeof err), 0);
    assert_int_equal(zmpd_config_set(&c, "secoc", "freshness_bytes", "3", err, sizeof err), 0);
    assert_int_equal(zmpd_config_check(&c, err, sizeof err), -1); /* 8+3+6 = 17 */
    assert_int_equal(zmpd_config_set(&c, "secoc", "mac_bytes", "5", err, sizeof err), 0);
    assert_int_equal(zmpd_config_check(&c, err, sizeof err), 0);
    assert_int_equal(c.secoc.profile.window, 1u << 23);
    assert_int_equal(zmpd_config_set(&c, "secoc", "inputs", "IMU, STEERING", err, sizeof err), 0);
    assert_string_equal(c.secoc.inputs, "IMU, STEERING");
    const char *bad[][2] = {
        { "mode", "on" },   { "output_key", "-1" }, { "input_key", "65536" }, { "window", "0" },
        { "reserve", "x" }, { "inputs", "" },       { "key_file", "" },       { "colour", "red" },
    };
    for (size_t i = 0; i < N(bad); i++)
        if (zmpd_config_set(&c, "secoc", bad[i][0], bad[i][1], err, sizeof err) != -1)
            fail_msg("accepted %s = %s", bad[i][0], bad[i][1]);
    assert_int_equal(zmpd_config_set(&c, "secoc", "mode", "inputs+outputs", err, sizeof err), 0);
    assert_int_equal(zmpd_config_set(&c, "secoc", "input_key", "1", err, sizeof err), 0);
    assert_int_equal(zmpd_config_check(&c, err, sizeof err), -1); /* one key both ways */
    /* Live without a freshness file: refused. */
    zmpd_auth a;
    assert_int_equal(zmpd_config_set(&c, "secoc", "input_key", "2", err, sizeof err), 0);
    assert_int_equal(zmpd_auth_open(&a, &c.secoc, zmpd_binding_default(), 1, 0, err, sizeof err),
                     -1);
    assert_non_null(strstr(err, "freshness_file"));
    /* A message the binding does not have: refused at open, named. */
    assert_int_equal(zmpd_config_set(&c, "secoc", "inputs", "IMU, BRAKES", err, sizeof err), 0);
    assert_int_equal(zmpd_auth_open(&a, &c.secoc, zmpd_binding_default(), 0, 0, err, sizeof err),
                     -1);
    assert_non_null(strstr(err, "BRAKES"));
}

static int group_setup(void **state)
{
    (void)state;
    zmpd_log_set_level(ZMPD_LOG_ERR);
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int group_teardown(void **state)
{
    (void)state;
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    return system(cmd) == 0 ? 0 : -1;
}

int main(void)
{
    /* Before libcrypto allocates anything. */
    if (!CRYPTO_set_mem_functions(count_malloc, count_realloc, count_free))
        return 1;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vectors),
        cmocka_unit_test(test_cmac_matches_evp_mac),
        cmocka_unit_test(test_fv_rebuild_wrap),
        cmocka_unit_test(test_sequence_replay_window_id_key),
        cmocka_unit_test(test_no_allocation_per_frame),
        cmocka_unit_test(test_profile_check),
        cmocka_unit_test(test_key_file),
        cmocka_unit_test(test_freshness_across_restarts),
        cmocka_unit_test(test_config),
        cmocka_unit_test(test_pipeline_signed),
    };
    return cmocka_run_group_tests(tests, group_setup, group_teardown);
}
