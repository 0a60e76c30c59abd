/*
 * auth.c - zmpd's use of the secured-frame profile: [secoc] settings, keys
 * and freshness of a run, verify on entry, sign on exit.
 */
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "auth.h"
#include "crypto.h"

static const char *const mode_names[] = { "off", "outputs", "inputs+outputs" };

const char *zmpd_auth_mode_name(zmpd_auth_mode m)
{
    return (unsigned)m < 3 ? mode_names[m] : "?";
}

void zmpd_auth_config_default(zmpd_auth_config *c)
{
    memset(c, 0, sizeof *c);
    c->mode = ZMPD_AUTH_OFF;
    c->output_key = 1;
    c->input_key = 2;
    zmpd_secoc_profile_default(&c->profile);
    c->reserve = ZMPD_SECOC_RESERVE_DEFAULT;
    snprintf(c->inputs, sizeof c->inputs, "all");
}

static int unum(const char *v, uint64_t lo, uint64_t hi, uint64_t *out)
{
    char *end;
    errno = 0;
    if (*v == '-' || *v == '+')
        return -1;
    unsigned long long x = strtoull(v, &end, 0);
    while (*end == ' ' || *end == '\t')
        end++;
    if (end == v || *end || errno || x < lo || x > hi)
        return -1;
    *out = x;
    return 0;
}

/* "all", or message names of b separated by commas (IMU, STEERING, ...):
 * bit per message index; -1 with the unknown name in err. */
static int parse_inputs(const char *v, const zmpd_binding *b, unsigned *out, char *err,
                        size_t errlen)
{
    if (strcmp(v, "all") == 0) {
        *out = (1u << b->n_msg) - 1;
        return 0;
    }
    unsigned m = 0;
    const char *p = v;
    while (*p) {
        while (*p == ' ' || *p == ',')
            p++;
        if (!*p)
            break;
        size_t n = strcspn(p, " ,");
        int found = -1;
        for (int i = 0; i < b->n_msg; i++)
            if (strlen(b->msg[i].name) == n && strncmp(b->msg[i].name, p, n) == 0)
                found = i;
        if (found < 0) {
            snprintf(err, errlen, "secoc: inputs: '%.*s' is not a message of the binding '%s'",
                     (int)n, p, b->name);
            return -1;
        }
        m |= 1u << found;
        p += n;
    }
    if (!m) {
        snprintf(err, errlen, "secoc: inputs: no message named");
        return -1;
    }
    *out = m;
    return 0;
}

static int path_set(char *dst, const char *key, const char *v, char *err, size_t errlen)
{
    if (!*v || strlen(v) >= ZMPD_SECOC_PATH_MAX) {
        snprintf(err, errlen, "%s: empty or longer than %d characters", key,
                 ZMPD_SECOC_PATH_MAX - 1);
        return -1;
    }
    snprintf(dst, ZMPD_SECOC_PATH_MAX, "%s", v);
    return 0;
}

int zmpd_auth_config_set(zmpd_auth_config *c, const char *key, const char *value, char *err,
                         size_t errlen)
{
    uint64_t x;
    if (strcmp(key, "mode") == 0) {
        for (int i = 0; i < 3; i++)
            if (strcmp(value, mode_names[i]) == 0) {
                c->mode = (zmpd_auth_mode)i;
                return 0;
            }
        snprintf(err, errlen, "mode: '%s' is not off, outputs or inputs+outputs", value);
        return -1;
    }
    if (strcmp(key, "key_file") == 0)
        return path_set(c->key_file, key, value, err, errlen);
    if (strcmp(key, "freshness_file") == 0)
        return path_set(c->freshness_file, key, value, err, errlen);
    if (strcmp(key, "output_key") == 0 || strcmp(key, "input_key") == 0) {
        if (unum(value, 0, 65535, &x) < 0) {
            snprintf(err, errlen, "%s: '%s' is not a key id 0 to 65535", key, value);
            return -1;
        }
        *(key[0] == 'o' ? &c->output_key : &c->input_key) = (unsigned)x;
        return 0;
    }
    if (strcmp(key, "freshness_bytes") == 0 || strcmp(key, "mac_bytes") == 0) {
        if (unum(value, 1, 16, &x) < 0) {
            snprintf(err, errlen, "%s: '%s' is not a byte count", key, value);
            return -1;
        }
        if (key[0] == 'f') {
            /* The window follows the freshness length unless set after it. */
            c->profile.fv_len = (unsigned)x;
            c->profile.window = x <= 8 ? UINT64_C(1) << (8 * x - 1) : 0;
        } else {
            c->profile.mac_len = (unsigned)x;
        }
        return 0;
    }
    if (strcmp(key, "window") == 0) {
        if (unum(value, 1, UINT64_C(1) << 32, &x) < 0) {
            snprintf(err, errlen, "window: '%s' is not a frame count 1 to 2^32", value);
            return -1;
        }
        c->profile.window = x;
        return 0;
    }
    if (strcmp(key, "reserve") == 0) {
        if (unum(value, 1, UINT64_C(1) << 32, &x) < 0) {
            snprintf(err, errlen, "reserve: '%s' is not a frame count 1 to 2^32", value);
            return -1;
        }
        c->reserve = x;
        return 0;
    }
    if (strcmp(key, "inputs") == 0) {
        if (!*value || strlen(value) >= sizeof c->inputs) {
            snprintf(err, errlen, "inputs: 'all' or message names, under %zu characters",
                     sizeof c->inputs);
            return -1;
        }
        snprintf(c->inputs, sizeof c->inputs, "%s", value);
        return 0;
    }
    snprintf(err, errlen, "unknown key '%s' in section [secoc]", key);
    return -1;
}

int zmpd_auth_config_check(const zmpd_auth_config *c, char *err, size_t errlen)
{
    if (c->mode == ZMPD_AUTH_OFF)
        return 0;
    char why[200];
    if (zmpd_secoc_profile_check(&c->profile, why, sizeof why) < 0) {
        snprintf(err, errlen, "secoc: %s", why);
        return -1;
    }
    if (!c->key_file[0]) {
        snprintf(err, errlen, "secoc: mode = %s needs key_file", zmpd_auth_mode_name(c->mode));
        return -1;
    }
    if (c->mode == ZMPD_AUTH_ALL && c->input_key == c->output_key) {
        /* One key both ways would let a frame of one direction pass for the
         * other's where ids could ever coincide; keys are cheap. */
        snprintf(err, errlen, "secoc: input_key and output_key are both %u: use two keys",
                 c->input_key);
        return -1;
    }
    return 0;
}

/* ---- a run --------------------------------------------------------------------- */
static int key_setup(zmpd_secoc_key *k, const zmpd_secoc_keyfile *kf, unsigned id, const char *role,
                     const char *file, char *err, size_t errlen)
{
    int i = zmpd_secoc_keys_find(kf, id);
    if (i < 0) {
        snprintf(err, errlen, "%s: no key %u (the %s key)", file, id, role);
        return -1;
    }
    if (zmpd_secoc_key_init(k, kf->key[i]) < 0) {
        if (zmpd_crypto_load() != 0)
            snprintf(err, errlen, "authenticated frames need libcrypto: %s", zmpd_crypto_error());
        else
            snprintf(err, errlen,
                     "libcrypto: cannot set up AES-128-CMAC for the %s key "
                     "(or it disagrees with EVP_MAC's CMAC)",
                     role);
        return -1;
    }
    return 0;
}

int zmpd_auth_open(zmpd_auth *a, const zmpd_auth_config *c, const zmpd_binding *b, int live,
                   unsigned owner_uid, char *err, size_t errlen)
{
    memset(a, 0, sizeof *a);
    a->mode = c->mode;
    a->bind = b;
    if (c->mode == ZMPD_AUTH_OFF)
        return 0;
    if (zmpd_auth_config_check(c, err, errlen) < 0)
        return -1;
    if (live && !c->freshness_file[0]) {
        snprintf(err, errlen,
                 "secoc: mode = %s needs freshness_file on a live bus (an "
                 "old frame must not pass after a restart)",
                 zmpd_auth_mode_name(c->mode));
        return -1;
    }
    a->profile = c->profile;
    a->inputs = 0;
    if (c->mode == ZMPD_AUTH_ALL && parse_inputs(c->inputs, b, &a->inputs, err, errlen) < 0)
        return -1;

    static zmpd_secoc_keyfile kf;
    if (zmpd_secoc_keys_load(c->key_file, owner_uid, &kf, err, errlen) < 0)
        return -1;
    int rc = key_setup(&a->tx, &kf, c->output_key, "output", c->key_file, err, errlen);
    if (rc == 0 && a->inputs)
        rc = key_setup(&a->rx, &kf, c->input_key, "input", c->key_file, err, errlen);
    zmpd_secoc_keys_wipe(&kf);
    if (rc < 0) {
        zmpd_auth_close(a);
        return -1;
    }

    uint32_t ids[ZMPD_AUTH_OUTPUTS_N + ZMPD_BIND_MAX_MSGS];
    zmpd_secoc_dir dirs[ZMPD_AUTH_OUTPUTS_N + ZMPD_BIND_MAX_MSGS];
    int n = 0;
    _Static_assert(ZMPD_AUTH_OUTPUTS_N == ZMPD_OWN_IDS_MAX, "a channel per own id");
    a->n_out = zmpd_own_ids(b, a->out_ids);
    for (int i = 0; i < a->n_out; i++) {
        ids[n] = a->out_ids[i].id;
        dirs[n++] = ZMPD_SECOC_TX;
    }
    for (int i = 0; i < b->n_msg; i++)
        if (a->inputs & (1u << i)) {
            ids[n] = b->msg[i].id;
            dirs[n++] = ZMPD_SECOC_RX;
        }
    if (zmpd_secoc_store_open(&a->store, c->freshness_file, c->reserve, ids, dirs, n, err, errlen) <
        0) {
        zmpd_auth_close(a);
        return -1;
    }
    for (int i = 0; i < a->n_out; i++)
        a->out_chan[i] = zmpd_secoc_store_chan(&a->store, ZMPD_SECOC_TX, a->out_ids[i].id);
    for (int i = 0; i < b->n_msg; i++)
        if (a->inputs & (1u << i))
            a->in_chan[i] = zmpd_secoc_store_chan(&a->store, ZMPD_SECOC_RX, b->msg[i].id);
    return 0;
}

void zmpd_auth_close(zmpd_auth *a)
{
    zmpd_secoc_key_free(&a->tx);
    zmpd_secoc_key_free(&a->rx);
    a->mode = ZMPD_AUTH_OFF;
}

zmpd_auth_rx zmpd_auth_input(zmpd_auth *a, const zmpd_frame *f, zmpd_frame *plain,
                             zmpd_secoc_verdict *why)
{
    if (!a->inputs || (f->flags & ZMPD_FRAME_ERR))
        return ZMPD_AUTH_PASS;
    /* The bound message this frame is, by the decoder's own matching (an
     * FD frame matches as its id does): 29-bit and J1939 ids too. */
    const int mi = zmpd_binding_find(a->bind, f->id, f->flags & ZMPD_FRAME_EFF);
    if (mi < 0 || !(a->inputs & (1u << mi)) || !a->in_chan[mi])
        return ZMPD_AUTH_PASS;
    zmpd_secoc_chan *c = a->in_chan[mi];
    uint64_t fv;
    zmpd_secoc_verdict v = zmpd_secoc_verify(&a->rx, &a->profile, f, c->fv, &fv, plain->data);
    if (v == ZMPD_SECOC_OK && zmpd_secoc_accept_rx(&a->store, c, fv) != 0) {
        /* Accepting without the bound on disk would let this frame pass
         * again after a restart. */
        a->persist_failed++;
        v = ZMPD_SECOC_NO_STORE;
    }
    if (v != ZMPD_SECOC_OK) {
        a->rejected[v]++;
        *why = v;
        return ZMPD_AUTH_DROP;
    }
    a->verified++;
    plain->t_ns = f->t_ns;
    plain->id = f->id;
    plain->len = ZMPD_SECOC_PAYLOAD;
    plain->flags = f->flags & ZMPD_FRAME_EFF;
    return ZMPD_AUTH_VERIFIED;
}

int zmpd_auth_output(zmpd_auth *a, zmpd_frame *f)
{
    if (a->mode == ZMPD_AUTH_OFF)
        return 0;
    zmpd_secoc_chan *c = NULL;
    int eff = 0;
    for (int i = 0; i < a->n_out; i++)
        if (a->out_ids[i].id == f->id) {
            c = a->out_chan[i];
            eff = a->out_ids[i].ext != 0;
        }
    uint64_t fv;
    if (!c || f->len != ZMPD_SECOC_PAYLOAD) {
        a->sign_failed++;
        return -1;
    }
    if (zmpd_secoc_next_tx(&a->store, c, &fv) != 0) {
        a->persist_failed++;
        a->sign_failed++;
        return -1;
    }
    if (zmpd_secoc_sign(&a->tx, &a->profile, f->id, eff, f->data, fv, f) != 0) {
        a->sign_failed++;
        return -1;
    }
    a->signed_frames++;
    return 0;
}
