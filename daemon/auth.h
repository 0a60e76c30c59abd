/*
 * auth.h - authenticated frames in zmpd: the [secoc] settings, the keys
 * and freshness of one run, and the two hooks of the pipeline: verify a
 * frame where it enters, sign a frame where it leaves.  The profile itself
 * is secoc.h.
 */
#ifndef ZMPD_AUTH_H
#define ZMPD_AUTH_H

#include <stddef.h>
#include <stdint.h>
#include "binding.h"
#include "frames.h"
#include "secoc.h"

typedef enum zmpd_auth_mode {
    ZMPD_AUTH_OFF = 0,     /* classical frames both ways (benches) */
    ZMPD_AUTH_OUTPUTS = 1, /* zmpd signs its outputs */
    ZMPD_AUTH_ALL = 2      /* and accepts only signed inputs (those listed) */
} zmpd_auth_mode;

/* The binding's outputs (ZMP_STATUS, ZMP_CORRECTION, ZMP_DIAG, and
 * ZMP_BRAKE_REQUEST when it has one) and ZMP_DIAG2 (on ZMP_DIAG's id + 1). */
#define ZMPD_AUTH_OUTPUTS_N (ZMPD_OUT_COUNT + 1)
#define ZMPD_AUTH_INPUTS_MAX 200

typedef struct zmpd_auth_config {
    zmpd_auth_mode mode;
    char key_file[ZMPD_SECOC_PATH_MAX];
    char freshness_file[ZMPD_SECOC_PATH_MAX];
    unsigned output_key, input_key; /* key ids in the key file */
    zmpd_secoc_profile profile;
    uint64_t reserve; /* freshness values reserved per write */
    /* "all", or the names of the binding's messages that must be signed,
     * separated by commas; resolved against the binding at open. */
    char inputs[ZMPD_AUTH_INPUTS_MAX];
} zmpd_auth_config;

void zmpd_auth_config_default(zmpd_auth_config *c);
/* One key of the [secoc] section; 0 or -1 with why in err. */
int zmpd_auth_config_set(zmpd_auth_config *c, const char *key, const char *value, char *err,
                         size_t errlen);
int zmpd_auth_config_check(const zmpd_auth_config *c, char *err, size_t errlen);
const char *zmpd_auth_mode_name(zmpd_auth_mode m);

typedef struct zmpd_auth {
    zmpd_auth_mode mode;
    zmpd_secoc_profile profile;
    unsigned inputs; /* bit per binding message: signed */
    const zmpd_binding *bind;
    zmpd_secoc_key tx, rx;
    zmpd_secoc_store store;
    zmpd_outid out_ids[ZMPD_AUTH_OUTPUTS_N]; /* zmpd_own_ids */
    int n_out;
    zmpd_secoc_chan *out_chan[ZMPD_AUTH_OUTPUTS_N];
    zmpd_secoc_chan *in_chan[ZMPD_BIND_MAX_MSGS];
    uint64_t verified, signed_frames, sign_failed, persist_failed;
    uint64_t rejected[ZMPD_SECOC_V_COUNT];
} zmpd_auth;

/* ALLOCATES (the MAC contexts).  Loads the keys (owner: root or
 * owner_uid), opens the freshness file: required when live, optional
 * offline (then freshness starts over in memory).  The ids are b's (its
 * outputs, its messages).  0 or -1 with err. */
int zmpd_auth_open(zmpd_auth *a, const zmpd_auth_config *c, const zmpd_binding *b, int live,
                   unsigned owner_uid, char *err, size_t errlen);
void zmpd_auth_close(zmpd_auth *a);

typedef enum zmpd_auth_rx {
    ZMPD_AUTH_PASS = 0,     /* not an authenticated input: use the frame */
    ZMPD_AUTH_VERIFIED = 1, /* authentic: use the classical frame given */
    ZMPD_AUTH_DROP = 2      /* drop it; *why says why */
} zmpd_auth_rx;

/* Where a frame enters.  On VERIFIED, plain is the classical 8-byte frame
 * (time and id of f).  Never corrects a frame. */
zmpd_auth_rx zmpd_auth_input(zmpd_auth *a, const zmpd_frame *f, zmpd_frame *plain,
                             zmpd_secoc_verdict *why);
/* Where a frame leaves: f (a classical output) becomes its secured FD
 * frame.  0, or -1: send nothing (freshness could not be reserved). */
int zmpd_auth_output(zmpd_auth *a, zmpd_frame *f);

#endif /* ZMPD_AUTH_H */
