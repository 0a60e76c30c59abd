/*
 * frames.c - decode, check and supervise input frames by the binding's
 * table; encode outputs.  The output layout lives in the code cantools
 * generates from dbc/zmp.dbc at build time (zmp_dbc.h), and every output's
 * limits in dbc/gen_limits.py's zmp_dbc_limits.h; the inputs' layouts and
 * raw ranges are the binding's table.  This file adds what a DBC cannot
 * say: the Counter/Crc rule, range checks on raw values, and staleness.
 */
#include <math.h>
#include <stddef.h>
#include "frames.h"
#include "zmp_dbc.h"
#include "zmp_dbc_limits.h"

_Static_assert(ZMP_DBC_ZMP_STATUS_LENGTH == 8 && ZMP_DBC_ZMP_CORRECTION_LENGTH == 8 &&
                   ZMP_DBC_ZMP_BRAKE_REQUEST_LENGTH == 8 && ZMP_DBC_ZMP_DIAG_LENGTH == 8 &&
                   ZMP_DBC_ZMP_DIAG2_LENGTH == 8,
               "the contract says every frame is 8 bytes");
_Static_assert(ZMP_DBC_ZMP_DIAG2_FRAME_ID == ZMP_DBC_ZMP_DIAG_FRAME_ID + 1,
               "ZMP_DIAG2 follows ZMP_DIAG");
_Static_assert(ZMPD_BIND_MAX_MSGS <= 32, "message bits fit an unsigned");

const char *zmpd_verdict_name(zmpd_verdict v)
{
    static const char *const names[ZMPD_V_COUNT] = {
        "ok", "foreign", "bad length", "bad CRC", "out of range", "counter jump", "unused bits set"
    };
    return (unsigned)v < ZMPD_V_COUNT ? names[v] : "?";
}

const char *zmpd_state_name(zmpd_state s)
{
    static const char *const names[] = { "OK", "WARNING", "INTERVENING", "DEGRADED" };
    return (unsigned)s < 4 ? names[s] : "?";
}

static int checksum_ok(const zmpd_bmsg *m, uint32_t id, const zmpd_frame *f)
{
    const unsigned at = m->checksum.start / 8u;
    const unsigned have = f->data[at];
    switch (m->checksum_kind) {
    case ZMPD_CSUM_ZMP_CRC8: return zmpd_crc8_skip(id, f->data, m->length, at) == have;
    case ZMPD_CSUM_TOYOTA: {
        /* opendbc's toyota_checksum: id bytes, length, the other bytes. */
        unsigned s = m->length;
        for (uint32_t a = id; a; a >>= 8)
            s += a & 0xFFu;
        for (unsigned i = 0; i < m->length; i++)
            if (i != at)
                s += f->data[i];
        return (s & 0xFFu) == have;
    }
    default: return 1;
    }
}

zmpd_verdict zmpd_frame_decode(const zmpd_binding *b, const zmpd_frame *f, zmpd_decoded *out)
{
    if (f->flags & (ZMPD_FRAME_ERR | ZMPD_FRAME_RTR))
        return ZMPD_V_FOREIGN;
    int mi = zmpd_binding_find(b, f->id, f->flags);
    if (mi < 0)
        return ZMPD_V_FOREIGN;
    const zmpd_bmsg *m = &b->msg[mi];
    /* Bound messages are classical frames of their DBC length; a CAN FD
     * frame on a bound id (an unsigned bench sees one when the sender
     * signs) is not that message. */
    if (f->len != m->length || (f->flags & ZMPD_FRAME_FD))
        return ZMPD_V_BAD_LENGTH;
    if (!checksum_ok(m, f->id, f))
        return ZMPD_V_BAD_CRC;
    /* Where the bus sends unused bits as 0, a frame that is not laid out
     * like the message is not that message, whatever its checksum says. */
    if (m->strict_unused) {
        uint8_t stray = 0;
        for (unsigned i = 0; i < m->length; i++)
            stray |= (uint8_t)(f->data[i] & ~m->used[i]);
        if (stray)
            return ZMPD_V_UNUSED_BITS;
    }
    /* Bytes past the length read as 0 whatever the source left there. */
    uint8_t data[8] = { 0 };
    for (unsigned i = 0; i < m->length; i++)
        data[i] = f->data[i];
    const zmpd_words w = zmpd_words_of(data);

    zmpd_decoded d;
    d.msg = mi;
    d.has_counter = m->has_counter;
    d.counter = m->has_counter ? (unsigned)zmpd_field_cut(&m->counter, w) : 0;
    d.present = 0;
    const long mux = m->has_mux ? (long)zmpd_field_cut(&m->mux, w) : -1;
    for (int i = 0; i < m->n_in; i++) {
        const zmpd_binput *in = &m->in[i];
        if (in->mux_value >= 0 && in->mux_value != mux)
            continue;
        const double raw = zmpd_field_double(&in->f, zmpd_field_cut(&in->f, w));
        if (!(raw >= in->raw_min && raw <= in->raw_max))
            return ZMPD_V_OUT_OF_RANGE;
        /* raw * factor + offset is cantools' own decode; the rest is exact
         * for the zmp.dbc layout (scale 1, no ratio). */
        double v = (raw * in->factor + in->offset) * in->scale;
        if (in->invert)
            v = -v;
        if (in->wheel)
            v /= b->steering_ratio;
        d.q[in->quantity] = v;
        d.present |= ZMPD_QBIT(in->quantity);
    }
    *out = d;
    return ZMPD_V_OK;
}

void zmpd_supervisor_init(zmpd_supervisor *s, const zmpd_binding *b, int stale_cycles)
{
    if (stale_cycles < 1)
        stale_cycles = 1;
    s->b = b;
    s->stale_cycles = stale_cycles;
    s->have = 0;
    for (int i = 0; i < ZMPD_BIND_MAX_MSGS; i++) {
        s->timeout_ns[i] = i < b->n_msg ? (int64_t)stale_cycles * b->msg[i].cycle_ns : 0;
        s->last_ns[i] = 0;
        zmpd_seq_reset(&s->seq[i]);
    }
}

zmpd_verdict zmpd_supervise_frame(zmpd_supervisor *s, const zmpd_decoded *d, int64_t t_ns)
{
    if (d->msg < 0 || d->msg >= s->b->n_msg)
        return ZMPD_V_FOREIGN;
    const unsigned i = (unsigned)d->msg;
    if (d->has_counter &&
        zmpd_seq_check_mod(&s->seq[i], d->counter, s->b->msg[i].counter_mod) == ZMPD_SEQ_JUMP)
        return ZMPD_V_COUNTER_JUMP;
    s->last_ns[i] = t_ns;
    s->have |= 1u << i;
    return ZMPD_V_OK;
}

unsigned zmpd_supervise_tick(zmpd_supervisor *s, int64_t t_ns)
{
    unsigned went = 0;
    for (unsigned i = 0; i < (unsigned)s->b->n_msg; i++) {
        if ((s->have & (1u << i)) && t_ns - s->last_ns[i] > s->timeout_ns[i]) {
            s->have &= ~(1u << i);
            /* A sender that comes back after a gap starts a new sequence. */
            zmpd_seq_reset(&s->seq[i]);
            went |= 1u << i;
        }
    }
    return went;
}

unsigned zmpd_supervisor_fresh(const zmpd_supervisor *s)
{
    unsigned q = 0;
    for (int i = 0; i < s->b->n_msg; i++)
        if (s->have & (1u << i))
            q |= s->b->msg[i].quantities;
    return q;
}

/* Saturate to a signal's physical range before encoding: cantools' encoders
 * wrap silently outside it.  The callers keep NaN away (a comparison with
 * NaN is false, so it would pass through to the encoder). */
static double sat(double x, double lo, double hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}
#define SAT(x, msg_sig) sat((x), ZMP_DBC_##msg_sig##_MIN, ZMP_DBC_##msg_sig##_MAX)

static unsigned satu(unsigned x, unsigned hi)
{
    return x > hi ? hi : x;
}

static void frame_init(zmpd_frame *f, zmpd_outid id)
{
    f->t_ns = 0;
    f->id = id.id;
    f->len = 8;
    f->flags = id.ext ? ZMPD_FRAME_EFF : 0;
}

int zmpd_encode_status(const zmpd_status_msg *m, unsigned counter, zmpd_outid id, zmpd_frame *f)
{
    zmpd_status_msg v = *m;
    const int bad =
        (isnan(v.yzmp_now) || isnan(v.yzmp_preview) || isnan(v.horizon) || isnan(v.time_to_lift))
            ? 1
            : 0;
    if (bad) {
        /* The estimate is broken: say so, with no yZMP and no time to
         * lift, as a DEGRADED status does. */
        v.yzmp_now = v.yzmp_preview = 0.0;
        v.time_to_lift = -1.0;
        v.state = ZMPD_STATE_DEGRADED;
        if (isnan(v.horizon))
            v.horizon = 0.0;
    }
    struct zmp_dbc_zmp_status_t s = { 0 };
    s.imu_counter_echo = (uint8_t)(v.imu_counter & ZMP_DBC_ZMP_STATUS_IMU_COUNTER_ECHO_MAX);
    s.yzmp_now = zmp_dbc_zmp_status_yzmp_now_encode(SAT(v.yzmp_now, ZMP_STATUS_YZMP_NOW));
    s.yzmp_preview =
        zmp_dbc_zmp_status_yzmp_preview_encode(SAT(v.yzmp_preview, ZMP_STATUS_YZMP_PREVIEW));
    s.preview_horizon =
        zmp_dbc_zmp_status_preview_horizon_encode(SAT(v.horizon, ZMP_STATUS_PREVIEW_HORIZON));
    s.state = (uint8_t)((unsigned)v.state & ZMP_DBC_ZMP_STATUS_STATE_MAX);
    if (v.time_to_lift < 0.0)
        s.time_to_lift = ZMP_DBC_ZMP_STATUS_TIME_TO_LIFT_NONE_CHOICE;
    else
        s.time_to_lift =
            zmp_dbc_zmp_status_time_to_lift_encode(SAT(v.time_to_lift, ZMP_STATUS_TIME_TO_LIFT));
    frame_init(f, id);
    (void)zmp_dbc_zmp_status_pack(f->data, &s, sizeof f->data);
    zmpd_e2e_protect(f->id, f->data, counter);
    return bad;
}

int zmpd_encode_correction(double steer_request, int active, int strategy, int fallback,
                           unsigned counter, zmpd_outid id, zmpd_frame *f)
{
    /* No request is made of a number that is not one: the frame hands
     * steering back instead. */
    const int bad = isnan(steer_request) ? 1 : 0;
    struct zmp_dbc_zmp_correction_t c = { 0 };
    c.steer_request = zmp_dbc_zmp_correction_steer_request_encode(
        bad ? 0.0 : SAT(steer_request, ZMP_CORRECTION_STEER_REQUEST));
    c.active = active && !bad ? 1u : 0u;
    /* on the bus MPC is 3 (the DBC's maximum): the 2-bit signal has no room
     * for the library's 4, and the library's 3 (counter-only) is no bus value;
     * brake+steer's steering is the MPC's */
    _Static_assert(ZMP_DBC_ZMP_CORRECTION_STRATEGY_MAX == 3, "ZMP_CORRECTION.Strategy: 0..3");
    c.strategy =
        (uint8_t)(strategy == ZMPD_STRATEGY_MPC || strategy == ZMPD_STRATEGY_BRAKE_STEER ? 3
                  : strategy >= 0 && strategy <= 2                                       ? strategy
                                                                                         : 0);
    c.fallback = fallback && c.active ? 1u : 0u;
    frame_init(f, id);
    (void)zmp_dbc_zmp_correction_pack(f->data, &c, sizeof f->data);
    zmpd_e2e_protect(f->id, f->data, counter);
    return bad;
}

int zmpd_encode_brake(const zmpd_brake_msg *m, unsigned counter, zmpd_outid id, zmpd_frame *f)
{
    const int bad = isnan(m->force) || isnan(m->mz) || isnan(m->ax) ? 1 : 0;
    const int on = m->active && !bad;
    struct zmp_dbc_zmp_brake_request_t b = { 0 };
    b.active = on ? 1u : 0u;
    _Static_assert(ZMP_DBC_ZMP_BRAKE_REQUEST_STRATEGY_MAX == 2, "ZMP_BRAKE_REQUEST.Strategy: 0..2");
    b.strategy = (uint8_t)(m->strategy == ZMPD_STRATEGY_BRAKE         ? 1
                           : m->strategy == ZMPD_STRATEGY_BRAKE_STEER ? 2
                                                                      : 0);
    if (on) {
        b.yaw_moment_request = zmp_dbc_zmp_brake_request_yaw_moment_request_encode(
            SAT(m->mz, ZMP_BRAKE_REQUEST_YAW_MOMENT_REQUEST));
        b.brake_force = zmp_dbc_zmp_brake_request_brake_force_encode(
            SAT(m->force, ZMP_BRAKE_REQUEST_BRAKE_FORCE));
        b.decel_request = zmp_dbc_zmp_brake_request_decel_request_encode(
            SAT(m->ax, ZMP_BRAKE_REQUEST_DECEL_REQUEST));
        b.wheel = m->side > 0 ? 1u : (m->side < 0 ? 2u : 0u);
    }
    frame_init(f, id);
    (void)zmp_dbc_zmp_brake_request_pack(f->data, &b, sizeof f->data);
    zmpd_e2e_protect(f->id, f->data, counter);
    return bad;
}

void zmpd_encode_diag(const zmpd_diag_msg *m, unsigned counter, zmpd_outid id, zmpd_frame *f)
{
    struct zmp_dbc_zmp_diag_t d = { 0 };
    d.bad_length = (uint8_t)satu(m->bad_length, ZMP_DBC_ZMP_DIAG_BAD_LENGTH_MAX);
    d.bad_crc = (uint8_t)satu(m->bad_crc, ZMP_DBC_ZMP_DIAG_BAD_CRC_MAX);
    d.counter_jumps = (uint8_t)satu(m->counter_jumps, ZMP_DBC_ZMP_DIAG_COUNTER_JUMPS_MAX);
    d.stale_inputs = (uint8_t)satu(m->stale_inputs, ZMP_DBC_ZMP_DIAG_STALE_INPUTS_MAX);
    d.out_of_range = (uint8_t)satu(m->out_of_range, ZMP_DBC_ZMP_DIAG_OUT_OF_RANGE_MAX);
    d.bus_errors = (uint8_t)satu(m->bus_errors, ZMP_DBC_ZMP_DIAG_BUS_ERRORS_MAX);
    d.overruns = (uint8_t)satu(m->overruns, ZMP_DBC_ZMP_DIAG_OVERRUNS_MAX);
    frame_init(f, id);
    (void)zmp_dbc_zmp_diag_pack(f->data, &d, sizeof f->data);
    zmpd_e2e_protect(f->id, f->data, counter);
}

zmpd_outid zmpd_diag2_id(zmpd_outid diag)
{
    zmpd_outid o = diag;
    o.id = diag.id + 1;
    return o;
}

int zmpd_own_ids(const zmpd_binding *b, zmpd_outid ids[ZMPD_OWN_IDS_MAX])
{
    int n = 0;
    for (int i = 0; i < ZMPD_OUT_COUNT; i++)
        if (b->out_set & (1u << i))
            ids[n++] = b->out[i];
    ids[n++] = zmpd_diag2_id(b->out[ZMPD_OUT_DIAG]);
    return n;
}

void zmpd_encode_diag2(const zmpd_diag2_msg *m, unsigned counter, zmpd_outid id, zmpd_frame *f)
{
    struct zmp_dbc_zmp_diag2_t d = { 0 };
    d.limited = (uint8_t)satu(m->limited, ZMP_DBC_ZMP_DIAG2_LIMITED_MAX);
    d.intrusions = (uint8_t)satu(m->intrusions, ZMP_DBC_ZMP_DIAG2_INTRUSIONS_MAX);
    d.forged_errors = (uint8_t)satu(m->forged_errors, ZMP_DBC_ZMP_DIAG2_FORGED_ERRORS_MAX);
    d.fault_sequence = m->fault_sequence ? 1u : 0u;
    d.fault_rate = m->fault_rate ? 1u : 0u;
    d.fault_plausibility = m->fault_plausibility ? 1u : 0u;
    d.fault_intrusion = m->fault_intrusion ? 1u : 0u;
    d.braked = m->braked ? 1u : 0u;
    d.unqualified = (uint8_t)(m->unqualified & ZMP_DBC_ZMP_DIAG2_UNQUALIFIED_MAX);
    d.implausible = (uint8_t)satu(m->implausible, ZMP_DBC_ZMP_DIAG2_IMPLAUSIBLE_MAX);
    d.bad_time = (uint8_t)satu(m->bad_time, ZMP_DBC_ZMP_DIAG2_BAD_TIME_MAX);
    frame_init(f, id);
    (void)zmp_dbc_zmp_diag2_pack(f->data, &d, sizeof f->data);
    zmpd_e2e_protect(f->id, f->data, counter);
}
