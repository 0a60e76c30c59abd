/*
 * monitor.c - the pipeline every frame goes through, live or replayed.
 *
 * On each valid frame of the binding's sample message (IMU on zmp.dbc):
 * one observer step at the current speed, the
 * reduced state into the preview table at horizons 0..H (yZMP now, time to
 * lift, yZMP previewed H ahead), the shared guard of lib/guard.c, then
 * ZMP_CORRECTION (while a correction runs, and once more to release it) and
 * ZMP_STATUS, in that order, so that a peer waiting for the status already
 * holds the correction of the same sample.
 */
#include <errno.h>
#include <math.h>
#include <string.h>
#include "monitor.h"

_Static_assert(ZMPD_STRATEGY_MPC == ZMP_STRATEGY_MPC && ZMPD_STRATEGY_BRAKE == ZMP_STRATEGY_BRAKE &&
                   ZMPD_STRATEGY_BRAKE_STEER == ZMP_STRATEGY_BRAKE_STEER,
               "frames.h's copies of libzmp's strategies");

#define NS 1000000000LL
/* Past this gap (a log pause, a clock step) the timers restart from now
 * instead of replaying every missed period. */
#define MAX_TIMER_LAG_NS (2 * NS)

/* ---- output ------------------------------------------------------------ */
static int emit(zmpd_monitor *m, zmpd_frame *f, int64_t t)
{
    f->t_ns = t;
    if (m->auth && zmpd_auth_output(m->auth, f) != 0) {
        /* No reserved freshness (the file cannot be written): an unsigned
         * frame would be refused anyway; say so instead. */
        m->total.tx_fail++;
        m->interval.overruns++;
        zmpd_log_limited(&m->rl[ZMPD_RL_TX], t, ZMPD_LOG_ERR,
                         "cannot sign frame %03X: freshness file not writable", (unsigned)f->id);
        return -EIO;
    }
    int r = m->sink.write(m->sink.ctx, f);
    if (r == 0)
        return 0;
    m->total.tx_fail++;
    /* A full transmit queue loses a frame: an overrun.  Without a link the
     * loss is already counted, as a link loss. */
    if (r == -ENOBUFS || r == -EIO) {
        m->interval.overruns++;
        zmpd_log_limited(&m->rl[ZMPD_RL_TX], t, ZMPD_LOG_WARNING, "cannot send frame %03X: %s",
                         (unsigned)f->id, strerror(-r));
    }
    return r;
}

/* An output the estimate made NaN: sent as no value (frames.h), counted. */
static void bad_output(zmpd_monitor *m, int64_t t, const char *what, const char *sent_as)
{
    m->total.bad_out++;
    zmpd_log_limited(&m->rl[ZMPD_RL_TX], t, ZMPD_LOG_WARNING, "%s is not a number: sent as %s",
                     what, sent_as);
}

static void send_status(zmpd_monitor *m, const zmpd_status_msg *st, int64_t t)
{
    zmpd_frame f;
    if (zmpd_encode_status(st, m->ctr_status, m->bind->out[ZMPD_OUT_STATUS], &f))
        bad_output(m, t, "status", "DEGRADED");
    m->ctr_status = (m->ctr_status + 1) % ZMPD_E2E_COUNTER_MOD;
    m->last = *st;
    m->total.status_out++;
    emit(m, &f, t);
}

static void send_correction(zmpd_monitor *m, double steer, int active, int64_t t)
{
    zmpd_frame f;
    if (zmpd_encode_correction(steer, active, (int)m->cfg->guard.strategy,
                               active && m->corr_fallback, m->ctr_corr,
                               m->bind->out[ZMPD_OUT_CORRECTION], &f))
        bad_output(m, t, "steering request", "a hand-back");
    m->ctr_corr = (m->ctr_corr + 1) % ZMPD_E2E_COUNTER_MOD;
    m->corr_active = active;
    m->total.correction_out++;
    emit(m, &f, t);
}

/* What each strategy drives: brake only brakes, brake+steer both; mpc and
 * brake+steer decide with the MPC (from the state). */
static int steers(const zmpd_monitor *m)
{
    return m->cfg->guard.strategy != ZMP_STRATEGY_BRAKE;
}

static int brakes(const zmpd_monitor *m)
{
    return m->cfg->guard.strategy == ZMP_STRATEGY_BRAKE ||
           m->cfg->guard.strategy == ZMP_STRATEGY_BRAKE_STEER;
}

static int by_mpc(const zmpd_monitor *m)
{
    return m->cfg->guard.strategy == ZMP_STRATEGY_MPC ||
           m->cfg->guard.strategy == ZMP_STRATEGY_BRAKE_STEER;
}

static void send_brake(zmpd_monitor *m, const zmp_brake_request *r, int active, int64_t t)
{
    /* The wheel from the moment's sign: a front wheel pulled back turns the
     * vehicle towards its own side, so a positive (counter-clockwise) moment
     * is the left wheel's; the frame's Wheel and YawMomentRequest cannot
     * disagree. */
    const int side = r->mz > 0.0 ? 1 : (r->mz < 0.0 ? -1 : 0);
    /* a request decayed to zero keeps naming its wheel */
    m->brake_side = active ? (side ? side : m->brake_side) : 0;
    const zmpd_brake_msg b = { .force = r->force,
                               .mz = r->mz,
                               .ax = r->ax,
                               .side = m->brake_side,
                               .active = active,
                               .strategy = (int)m->cfg->guard.strategy };
    zmpd_frame f;
    if (zmpd_encode_brake(&b, m->ctr_brake, m->bind->out[ZMPD_OUT_BRAKE], &f))
        bad_output(m, t, "brake request", "a release");
    m->ctr_brake = (m->ctr_brake + 1) % ZMPD_E2E_COUNTER_MOD;
    m->brake_active = active;
    /* what the wheel holds until the next request: the preview's moment,
     * and the signed force brake+steer's MPC plans from */
    const int holds = active && isfinite(r->mz) && isfinite(r->force) && r->force > 0.0;
    m->brake_mz = holds ? r->mz : 0.0;
    m->brake_force = holds ? m->brake_side * r->force : 0.0;
    /* brake+steer's request while it only steers holds 0 N: not braked */
    if (holds)
        m->interval2.braked = 1;
    m->total.brake_out++;
    emit(m, &f, t);
}

static void release_brakes(zmpd_monitor *m, int64_t t)
{
    const zmp_brake_request none = { 0.0, 0, 0.0, 0.0 };
    send_brake(m, &none, 0, t);
}

static void set_state(zmpd_monitor *m, zmpd_state s, int64_t t, const char *why)
{
    if (s == m->state)
        return;
    zmpd_log_level lvl = (s == ZMPD_STATE_DEGRADED || m->state == ZMPD_STATE_DEGRADED)
                             ? ZMPD_LOG_NOTICE
                             : ZMPD_LOG_INFO;
    zmpd_log_limited(&m->rl[ZMPD_RL_STATE], t, lvl, "state %s -> %s%s%s", zmpd_state_name(m->state),
                     zmpd_state_name(s), why ? ": " : "", why ? why : "");
    m->state = s;
}

/* No correction now: hand steering and the brakes back at once. */
static void hand_back(zmpd_monitor *m, int64_t t, const char *why)
{
    zmp_guard_reset(&m->guard);
    if (m->corr_active)
        send_correction(m, m->q[ZMPD_Q_STEER], 0, t);
    if (m->brake_active)
        release_brakes(m, t);
    set_state(m, ZMPD_STATE_DEGRADED, t, why);
}

/* No estimate to trust: forget it, and hand steering back at once. */
static void degrade(zmpd_monitor *m, int64_t t, const char *why)
{
    zmp_observer_reset(&m->obs);
    memset(m->xm, 0, sizeof m->xm); /* the estimate starts over, whole */
    m->mz_now = 0.0;
    zmpd_plaus_reset(&m->plaus);
    m->implausible_run = 0;
    hand_back(m, t, why);
}

static zmpd_status_msg degraded_status(const zmpd_monitor *m)
{
    zmpd_status_msg st = { .yzmp_now = 0.0,
                           .yzmp_preview = 0.0,
                           .horizon = m->cfg->horizon,
                           .time_to_lift = -1.0,
                           .state = ZMPD_STATE_DEGRADED,
                           .imu_counter = m->imu_counter };
    return st;
}

unsigned zmpd_monitor_faults(const zmpd_monitor *m)
{
    unsigned f = zmpd_trust_faults(&m->trust);
    if (m->intrusion_until_ns)
        f |= ZMPD_FAULT_INTRUSION;
    if (m->plaus_until_ns)
        f |= ZMPD_FAULT_PLAUSIBILITY;
    return f;
}

/* Why zmpd cannot act now: the first fault, else the first required
 * message (the sample message first) that is absent or re-qualifying. */
static const char *missing_inputs(const zmpd_monitor *m)
{
    static char why[ZMPD_BIND_NAME_MAX + 32];
    const unsigned f = zmpd_monitor_faults(m);
    if (f)
        return zmpd_fault_name(f);
    const zmpd_binding *b = m->bind;
    int mi = b->sample;
    if (m->trust.have & (1u << mi)) {
        unsigned lost = ZMPD_Q_REQUIRED & ~zmpd_trust_quantities(&m->trust, m->trust.have);
        mi = lost ? b->q_msg[__builtin_ctz(lost)] : mi;
    }
    snprintf(why, sizeof why, "%s %s", (m->trust.fresh & (1u << mi)) ? "re-qualifying" : "no valid",
             b->msg[mi].name);
    return why;
}

static void log_faults(zmpd_monitor *m, int64_t t);

/* Authority in angle and rate, after the guard ([limits], authority.c); t is
 * the guard's. */
static double limit_request(zmpd_monitor *m, double req, double t)
{
    const zmpd_config *c = m->cfg;
    int first;
    const double r = zmpd_limiter_apply(&m->steer_lim, &c->steer_limits, req, t, c->imu_period,
                                        m->corr_active, m->q[ZMPD_Q_STEER], &first);
    if (first) {
        m->total.limited++;
        m->interval2.limited++;
        zmpd_log(ZMPD_LOG_WARNING,
                 "correction limited: request %.4f rad, sent %.4f "
                 "(max_angle %.3f rad, max_rate %.3f rad/s)",
                 req, r, c->steer_limits.max, c->steer_limits.rate);
    }
    return r;
}

/* The same authority for the brake request, in BrakeForce (the yaw moment
 * and deceleration scale with it); its amplitude is also bounded by
 * max_decel x the vehicle's mass.  brake+steer's force is signed (its MPC
 * may move it from one front wheel to the other): its rate is the signed
 * force's, through zero, and the wheel follows the sign of what is sent. */
static void limit_brake(zmpd_monitor *m, zmp_brake_request *r, double t)
{
    const zmpd_config *c = m->cfg;
    const zmp_vehicle *v = &m->tables->vehicle;
    zmpd_authority a = c->brake_limits;
    a.max = fmin(a.max, c->max_decel * v->m);
    const int signed_force = c->guard.strategy == ZMP_STRATEGY_BRAKE_STEER;
    const double req = signed_force ? r->side * r->force : r->force;
    int first;
    double f =
        zmpd_limiter_apply(&m->brake_lim, &a, req, t, c->imu_period, m->brake_active, 0.0, &first);
    if (!signed_force && f < 0.0)
        f = 0.0;
    if (first) {
        m->total.limited++;
        m->interval2.limited++;
        zmpd_log(ZMPD_LOG_WARNING,
                 "brake request limited: %.0f N, sent %.0f N (max_brake_force %.0f N, "
                 "max_brake_rate %.0f N/s)",
                 req, f, a.max, a.rate);
    }
    if (signed_force && isfinite(f)) {
        *r = (zmp_brake_request){ fabs(f), f > 0.0 ? 1 : (f < 0.0 ? -1 : 0), f * 0.5 * v->t_r,
                                  fabs(f) / v->m };
    } else if (f != r->force) {
        const double k = r->force > 0.0 ? f / r->force : 0.0;
        r->mz *= k;
        r->ax *= k;
        r->force = f;
    }
}

/* ---- the IMU sample ------------------------------------------------------ */
/* An IMU sample zmpd cannot assess is still answered, as DEGRADED. */
static void degraded_sample(zmpd_monitor *m, int64_t t, const char *why)
{
    m->total.degraded_imu++;
    degrade(m, t, why);
    zmpd_status_msg st = degraded_status(m);
    send_status(m, &st, t);
}

/* Every input fresh and no fault, one re-qualifying after a counter jump:
 * no correction and DEGRADED, but the estimate (built from trusted samples
 * only) is kept, so a lost frame does not cost the observer's history. */
static int only_requalifying(const zmpd_monitor *m)
{
    return (m->trust.fresh & m->required_msgs) == m->required_msgs && !zmpd_monitor_faults(m);
}

static void requalifying_sample(zmpd_monitor *m, int64_t t, const char *why)
{
    if (!only_requalifying(m)) {
        degraded_sample(m, t, why);
        return;
    }
    m->total.degraded_imu++;
    hand_back(m, t, why);
    zmpd_status_msg st = degraded_status(m);
    send_status(m, &st, t);
}

/* The normalised yZMP that the brake request in effect adds at horizon ih
 * (its moment held over the preview); 0 while no brake is applied. */
static double held_moment(const zmpd_monitor *m, const zmp_speed_pos *pos, int ih)
{
    static const double zero[ZMP_NR_MAX];
    if (m->brake_mz == 0.0 || !m->tables->mz_table.rows)
        return 0.0;
    const double u[ZMP_NU] = { 0.0, m->brake_mz };
    return zmp_table_eval_at(&m->tables->mz_table, pos, ih, zero, u);
}

/* The brake's yaw moment is an input the observer's model does not have.
 * Its response is known exactly, so it is stepped beside the observer and
 * superposed on the estimate (the model is linear): the filter is given the
 * measurements less what the moment did, and keeps seeing the vehicle it
 * models.  xm advances with the moment in effect over the last period; zo =
 * z - C xm - what the moment in effect now gives the sensors at once.  C is
 * the observer's, interpolated in speed as it interpolates its own. */
static void moment_response(zmpd_monitor *m, const zmp_speed_pos *pos, double U,
                            const double z[ZMP_NM], double zo[ZMP_NM])
{
    const zmpd_tables *md = m->tables;
    const int nr = md->table.nr;
    const double mz_prev = m->mz_now;
    m->mz_now = m->brake_mz;
    memcpy(zo, z, sizeof(double) * ZMP_NM);
    double left = 0.0;
    for (int i = 0; i < nr; i++)
        left = fmax(left, fabs(m->xm[i]));
    if (!md->mz_table.disc || (mz_prev == 0.0 && m->mz_now == 0.0 && left < 1e-12)) {
        memset(m->xm, 0, sizeof m->xm); /* nothing (left) of a moment */
        return;
    }
    double ad[ZMP_NR_MAX][ZMP_NR_MAX], bd[ZMP_NR_MAX][ZMP_NU], xn[ZMP_NR_MAX];
    (void)zmp_table_disc_at(&md->mz_table, pos, ad, bd); /* the table has dt > 0 */
    for (int i = 0; i < nr; i++) {
        xn[i] = bd[i][ZMP_U_BANK] * mz_prev;
        for (int j = 0; j < nr; j++)
            xn[i] += ad[i][j] * m->xm[j];
    }
    memcpy(m->xm, xn, sizeof(double) * (size_t)nr);
    const zmp_observer_gains *g = &md->gains;
    const double s = (U - g->cfg.speeds.start) / g->cfg.speeds.step;
    const int k = s <= 0.0 ? 0 : (s >= g->n - 1 ? g->n - 2 : (int)s);
    const double w = fmin(fmax(s - k, 0.0), 1.0);
    const zmp_observer_node *a = &g->node[k], *b = a + 1;
    for (int j = 0; j < ZMP_NM; j++) {
        double y = md->imu_mz[j] * m->mz_now;
        for (int i = 0; i < nr; i++)
            y += ((1.0 - w) * a->c[j][i] + w * b->c[j][i]) * m->xm[i];
        zo[j] -= y;
    }
}

static void on_sample(zmpd_monitor *m, const zmpd_decoded *d, int64_t t_ns)
{
    const zmpd_tables *md = m->tables;
    m->total.imu++;
    m->imu_samples++;
    /* Without a counter of its own the sample is echoed by its number. */
    m->imu_counter = d->has_counter ? d->counter : (unsigned)((m->imu_samples - 1) & 0x0fu);
    if (!zmpd_trust_required_ok(&m->trust) || zmpd_monitor_faults(m)) {
        requalifying_sample(m, t_ns, missing_inputs(m));
        return;
    }
    /* Only qualified messages' quantities are used. */
    const unsigned fresh = zmpd_trust_quantities(&m->trust, m->trust.have);
    const double *q = m->q;
    const int have_roll = (fresh & ZMPD_QBIT(ZMPD_Q_ROLL_ANGLE)) != 0;
    const double bank = (fresh & ZMPD_QBIT(ZMPD_Q_BANK)) ? q[ZMPD_Q_BANK] : 0.0;
    const double steer = q[ZMPD_Q_STEER], speed = q[ZMPD_Q_SPEED];
    const double u[ZMP_NU] = { steer, bank };
    const double z[ZMP_NM] = { q[ZMPD_Q_YAW_RATE], q[ZMPD_Q_ROLL_RATE], q[ZMPD_Q_LAT_ACCEL],
                               have_roll ? q[ZMPD_Q_ROLL_ANGLE] : 0.0 };
    /* The sensors of this sample: the bound ones whose frames are trusted
     * (yaw rate and lateral acceleration are required). */
    const unsigned present = ZMP_SENSE_YAW_RATE | ZMP_SENSE_LAT_ACCEL |
                             ((fresh & ZMPD_QBIT(ZMPD_Q_ROLL_RATE)) ? ZMP_SENSE_ROLL_RATE : 0u) |
                             (have_roll ? ZMP_SENSE_ROLL_ANGLE : 0u);
    const unsigned sensors = zmp_observer_select(&md->gains, present);
    if (sensors == 0) {
        degraded_sample(m, t_ns, "the sensors present cannot observe the state");
        return;
    }
    zmp_speed_pos pos;
    double zo[ZMP_NM];
    const int located = zmp_table_locate(&md->table, speed, &pos) == ZMP_OK;
    if (located)
        moment_response(m, &pos, speed, z, zo);
    if (!located || zmp_observer_step(&md->gains, &m->obs, speed, u, zo, sensors) != ZMP_OK) {
        degraded_sample(m, t_ns, "speed outside the tables");
        return;
    }
    for (int i = 0; i < md->table.nr; i++)
        m->x_est[i] = m->obs.x[i] + m->xm[i];

    /* Previewed yZMP on the horizon lattice: the first point at or beyond
     * |1| gives the time to lift, interpolated inside its interval.  The
     * brake request in effect is held over the preview as every input is
     * (zmp_simulate's braked run does the same): its moment's part comes
     * from the moment table, located on the same speed grid. */
    const double *xr = m->x_est;
    double y_now = zmp_table_eval_at(&md->table, &pos, 0, xr, u) + held_moment(m, &pos, 0);
    double y_prev = y_now, ttl = fabs(y_now) >= 1.0 ? 0.0 : -1.0;
    double a_prev = fabs(y_now);
    for (int ih = 1; ih < md->n_h; ih++) {
        y_prev = zmp_table_eval_at(&md->table, &pos, ih, xr, u) + held_moment(m, &pos, ih);
        double a = fabs(y_prev);
        if (ttl < 0.0 && a >= 1.0)
            ttl = md->h_step * ((ih - 1) + (1.0 - a_prev) / (a - a_prev));
        a_prev = a;
    }

    /* Inputs against each other and the model: an implausible sample
     * starts no correction; a run of them is a fault (DEGRADED). */
    const int implausible =
        zmpd_plaus_step(&m->plaus, &md->gains, speed, u, zo, m->obs.x, m->cfg->imu_period);
    if (implausible) {
        m->total.implausible++;
        m->interval2.implausible++;
        if (++m->implausible_run >= m->plaus.cfg.samples) {
            const int was = m->plaus_until_ns != 0;
            m->plaus_until_ns = t_ns + m->trust.cfg.fault_hold_ns;
            if (!was) {
                zmpd_log(ZMPD_LOG_WARNING,
                         "implausible inputs for %d samples: yaw rate "
                         "%+.3f rad/s off the model (allowed %.3f), lateral acceleration "
                         "%+.2f m/s^2 off (allowed %.2f), lateral velocity from a_y - U r "
                         "%+.2f m/s (allowed %.2f)",
                         m->implausible_run, m->plaus.e_yaw, m->plaus.tol_yaw, m->plaus.e_lat,
                         m->plaus.tol_lat, m->plaus.e_kin, m->plaus.tol_kin);
                log_faults(m, t_ns);
                degraded_sample(m, t_ns, "implausible inputs");
                return;
            }
        }
    } else {
        m->implausible_run = 0;
    }

    /* The guard's time: the frames' receive times (a vehicle), or the IMU
     * sample count (a lockstep bench, where a tick may be late on the wall
     * clock but the plant's time is the sample count). */
    const double t = m->cfg->sample_clock ? (double)(m->imu_samples - 1) * m->cfg->imu_period
                                          : (double)(t_ns - m->t0_ns) * 1e-9;
    const int was_active = m->guard.state != ZMP_GUARD_DRIVER;
    /* No new correction from an implausible sample, nor (after a
     * plausibility fault) before the model check has run for a while, nor
     * after one was ended by its duration limit until the preview has come
     * down. */
    if (m->limit_block && fabs(y_prev) < m->cfg->guard.warn)
        m->limit_block = 0;
    const int blocked = !was_active && (implausible || m->limit_block ||
                                        (m->plaus_rewarm && !zmpd_plaus_warm(&m->plaus)));
    const double y_guard = blocked ? 0.0 : y_prev;
    if (m->plaus_rewarm && zmpd_plaus_warm(&m->plaus))
        m->plaus_rewarm = 0;
    zmp_guard_out out;
    /* The MPC's model follows the speed; refactored only past 0.05 m/s
     * (brake+steer's with the moment's model from its own table). */
    const int mpc = by_mpc(m);
    const int speed_rc =
        !mpc ? ZMP_OK
        : m->mpc.cfg.brake
            ? zmp_mpc_set_speed_mz(&m->mpc, &md->mpc_table, &md->mpc_mz_table, speed, 0.05)
            : zmp_mpc_set_speed(&m->mpc, &md->mpc_table, speed, 0.05);
    if (speed_rc != ZMP_OK) {
        /* no table: a reload changed the strategy, which needs a restart */
        degraded_sample(m, t_ns,
                        md->mpc_table.disc ? "speed outside the MPC's table"
                                           : "no MPC model (restart zmpd)");
        return;
    }
    /* STEERING carries the angle on the road wheels, the MPC's own while it
     * overrides: the driver's is then unknown, and is held at its last value
     * before the take-over (as the paper holds inputs over the horizon). */
    if (m->guard.state != ZMP_GUARD_MPC)
        m->driver_held = steer;
    const zmp_guard_input gin = { .yp = y_guard,
                                  .steer_now = zmp_guard_command(&m->guard, t, steer),
                                  .driver = m->driver_held,
                                  .xr = xr,
                                  .bank = bank,
                                  .brake_now = m->brake_force };
    int grc;
    if (mpc && blocked) {
        /* The MPC decides from the state, not from the preview: a blocked
         * sample must not reach it, or it would take over anyway. */
        memset(&out, 0, sizeof out);
        out.state = ZMP_GUARD_DRIVER;
        grc = isfinite(y_prev) ? ZMP_OK : ZMP_E_INVAL;
    } else {
        grc = zmp_guard_step_input(&m->guard, t, &gin, &out);
    }
    if (grc != ZMP_OK) {
        /* Non-finite numbers from the estimate: do not act on them. */
        degraded_sample(m, t_ns, "estimate not finite");
        return;
    }
    if (blocked)
        out.warning = fabs(y_prev) >= m->cfg->guard.warn;
    if (out.triggered) {
        m->total.triggers++;
        /* A trigger while a request is still Active continues it, as the
         * actuator sees it: its rate from what was sent, its duration from
         * its start (counter's Eq. 28b return while countering; a brake
         * re-applied during its release, BRAKE_RELEASE -> BRAKING). */
        if (!m->corr_active)
            zmpd_limiter_start(&m->steer_lim, t, steer);
        if (!m->brake_active)
            zmpd_limiter_start(&m->brake_lim, t, 0.0);
        zmpd_log(ZMPD_LOG_INFO, "correction %s started at t=%.3f s: previewed yZMP %.3f",
                 zmpd_strategy_name(m->cfg->guard.strategy), t, y_prev);
    }
    if (out.infeasible) {
        m->total.mpc_fallbacks++;
        zmpd_log_limited(&m->rl[ZMPD_RL_STATE], t_ns, ZMPD_LOG_WARNING,
                         "MPC: no %s within the limits keeps yZMP below %.2f; "
                         "full-authority fallback",
                         m->mpc.cfg.brake ? "steering and braking" : "steering", m->mpc.cfg.y_max);
    }
    const int steering = steers(m), braking = brakes(m);
    const int steer_over =
        steering && zmpd_limiter_expired(&m->steer_lim, &m->cfg->steer_limits, t);
    const int brake_over = braking && zmpd_limiter_expired(&m->brake_lim, &m->cfg->brake_limits, t);
    if (out.active && (steer_over || brake_over)) {
        /* Authority in time: hand back, however the guard sees it. */
        zmp_guard_reset(&m->guard);
        out.active = 0;
        m->limit_block = 1;
        m->total.limited++;
        m->interval2.limited++;
        zmpd_log(ZMPD_LOG_WARNING, "%s ended by the duration limit (%.2f s): %s handed back",
                 steer_over ? "correction" : "brake request",
                 steer_over ? m->cfg->steer_limits.duration : m->cfg->brake_limits.duration,
                 braking && steering ? "steering and brakes"
                 : steering          ? "steering"
                                     : "brakes");
    }
    if (out.active && steering) {
        double req = zmp_guard_command(&m->guard, t + m->cfg->imu_period, steer);
        m->corr_fallback = out.infeasible;
        send_correction(m, limit_request(m, req, t), 1, t_ns);
    } else if (m->corr_active) {
        send_correction(m, steer, 0, t_ns);
    }
    if (out.active && braking) {
        /* what the brakes hold one IMU period on, as the steering request */
        zmp_brake_request br;
        if (zmp_guard_brake(&m->guard, &md->vehicle, t + m->cfg->imu_period, &br) != ZMP_OK)
            br = (zmp_brake_request){ NAN, 0, NAN, NAN };
        limit_brake(m, &br, t);
        send_brake(m, &br, 1, t_ns);
    } else if (m->brake_active) {
        release_brakes(m, t_ns);
    }
    zmpd_state s = out.active    ? ZMPD_STATE_INTERVENING
                   : out.warning ? ZMPD_STATE_WARNING
                                 : ZMPD_STATE_OK;
    set_state(m, s, t_ns, NULL);
    zmpd_status_msg st = { .yzmp_now = y_now,
                           .yzmp_preview = y_prev,
                           .horizon = m->cfg->horizon,
                           .time_to_lift = ttl,
                           .state = s,
                           .imu_counter = m->imu_counter };
    send_status(m, &st, t_ns);
}

/* ---- frames ------------------------------------------------------------- */
static void log_faults(zmpd_monitor *m, int64_t t)
{
    const unsigned f = zmpd_monitor_faults(m);
    const unsigned started = f & ~m->faults_seen, ended = m->faults_seen & ~f;
    for (unsigned b = 1; b <= ZMPD_FAULT_INTRUSION; b <<= 1) {
        if (started & b) {
            m->total.faults++;
            zmpd_log(ZMPD_LOG_WARNING, "fault: %s; DEGRADED, no correction", zmpd_fault_name(b));
        } else if (ended & b) {
            zmpd_log(ZMPD_LOG_NOTICE,
                     "fault over: %s (no evidence for the hold time); "
                     "inputs must qualify again",
                     zmpd_fault_name(b));
        }
    }
    m->faults_seen = f;
    if (started)
        degrade(m, t, zmpd_fault_name(started));
}

/* zmpd's own ids (the binding's outputs and ZMP_DIAG2). */
static int is_own_id(const zmpd_monitor *m, const zmpd_frame *f)
{
    const int ext = (f->flags & ZMPD_FRAME_EFF) != 0;
    zmpd_outid own[ZMPD_OWN_IDS_MAX];
    const int n = zmpd_own_ids(m->bind, own);
    for (int i = 0; i < n; i++)
        if (own[i].id == f->id && own[i].ext == ext)
            return 1;
    return 0;
}

/* A frame zmpd did not send on one of its ids, or an error frame a local
 * process made: someone is impersonating zmpd or the controller. */
static void intrusion(zmpd_monitor *m, const zmpd_frame *f, int forged_error)
{
    const int64_t t = m->now_ns;
    if (forged_error) {
        m->total.forged_errors++;
        m->interval2.forged_errors++;
        zmpd_log_limited(&m->rl[ZMPD_RL_IDS], t, ZMPD_LOG_WARNING,
                         "forged error frame (class 0x%03X) from a local process: "
                         "not a bus error",
                         (unsigned)f->id);
    } else {
        m->total.intrusions++;
        m->interval2.intrusions++;
        zmpd_log_limited(&m->rl[ZMPD_RL_IDS], t, ZMPD_LOG_WARNING,
                         "frame %03X on zmpd's own id, not sent by zmpd: masquerade",
                         (unsigned)f->id);
    }
    m->intrusion_until_ns = t + m->intrusion_hold_ns;
    log_faults(m, t);
}

static void bus_error(zmpd_monitor *m, const zmpd_frame *f)
{
    if (f->flags & ZMPD_FRAME_LOCAL) {
        intrusion(m, f, 1);
        return;
    }
    m->total.bus_errors++;
    m->interval.bus_errors++;
    if (f->id & 0x40u) { /* CAN_ERR_BUSOFF */
        m->total.bus_off++;
        zmpd_log_limited(&m->rl[ZMPD_RL_BUS], f->t_ns, ZMPD_LOG_WARNING,
                         "bus off (error class 0x%03X)", (unsigned)f->id);
    } else {
        zmpd_log_limited(&m->rl[ZMPD_RL_BUS], f->t_ns, ZMPD_LOG_WARNING,
                         "CAN error frame, class 0x%03X, data %02X %02X %02X %02X", (unsigned)f->id,
                         f->data[1], f->data[2], f->data[3], f->data[4]);
    }
}

static void count_bad(zmpd_monitor *m, zmpd_verdict v, const zmpd_frame *f)
{
    switch (v) {
    case ZMPD_V_BAD_LENGTH:
        m->total.bad_length++;
        m->interval.bad_length++;
        break;
    case ZMPD_V_BAD_CRC:
        m->total.bad_crc++;
        m->interval.bad_crc++;
        break;
    case ZMPD_V_OUT_OF_RANGE:
    case ZMPD_V_UNUSED_BITS:
        m->total.out_of_range++;
        m->interval.out_of_range++;
        break;
    case ZMPD_V_COUNTER_JUMP:
        m->total.counter_jumps++;
        m->interval.counter_jumps++;
        break;
    default: m->total.foreign++; return;
    }
    zmpd_log_limited(&m->rl[ZMPD_RL_FRAME], f->t_ns, ZMPD_LOG_WARNING, "dropped frame %03X: %s",
                     (unsigned)f->id, zmpd_verdict_name(v));
}

/* Time outside the valid range, or more than a second before the
 * pipeline's: never let it near the clocks. */
static int time_ok(zmpd_monitor *m, int64_t t)
{
    if (t >= 0 && t <= ZMPD_T_MAX_NS && (!m->have_time || t >= m->now_ns - ZMPD_LOG_BACK_MAX_NS))
        return 1;
    m->total.bad_time++;
    m->interval2.bad_time++;
    if (m->have_time)
        zmpd_log_limited(&m->rl[ZMPD_RL_TIME], m->now_ns, ZMPD_LOG_WARNING,
                         "frame with an invalid time dropped");
    return 0;
}

void zmpd_monitor_frame(zmpd_monitor *m, const zmpd_frame *in)
{
    if (!time_ok(m, in->t_ns))
        return;
    zmpd_frame fr = *in;
    const zmpd_frame *f = &fr;
    zmpd_monitor_advance(m, fr.t_ns);
    fr.t_ns = m->now_ns;
    m->total.frames++;
    if (f->flags & ZMPD_FRAME_ERR) {
        bus_error(m, f);
        return;
    }
    if (m->cfg->masquerade && !(f->flags & ZMPD_FRAME_RTR) && is_own_id(m, f)) {
        intrusion(m, f, 0);
        return;
    }
    zmpd_frame plain;
    if (m->auth) {
        zmpd_secoc_verdict why = ZMPD_SECOC_OK;
        zmpd_auth_rx r = zmpd_auth_input(m->auth, f, &plain, &why);
        if (r == ZMPD_AUTH_DROP) {
            /* Dropped and counted, never repaired: an integrity failure,
             * reported with the CRC failures in ZMP_DIAG. */
            m->total.auth_fail++;
            m->interval.bad_crc++;
            zmpd_log_limited(&m->rl[ZMPD_RL_FRAME], f->t_ns, ZMPD_LOG_WARNING,
                             "dropped frame %03X: %s", (unsigned)f->id,
                             zmpd_secoc_verdict_name(why));
            return;
        }
        if (r == ZMPD_AUTH_VERIFIED)
            f = &plain;
    }
    zmpd_decoded d;
    zmpd_verdict v = zmpd_frame_decode(m->bind, f, &d);
    if (v != ZMPD_V_OK) {
        count_bad(m, v, f);
        return;
    }
    /* Frames that pass as the sender's (garbage does not) count towards
     * the id's rate. */
    if (zmpd_trust_seen(&m->trust, d.msg, f->t_ns))
        log_faults(m, f->t_ns);
    const unsigned was_have = m->trust.have;
    unsigned started;
    const zmpd_trust_verdict tv =
        zmpd_trust_sample(&m->trust, d.msg, d.has_counter, d.counter, f->t_ns, &started);
    if (started)
        log_faults(m, f->t_ns);
    if (tv == ZMPD_TRUST_JUMP) {
        count_bad(m, ZMPD_V_COUNTER_JUMP, f);
        /* A required input just lost its trust: hand back now, not at the
         * next IMU sample. */
        if ((was_have & ~m->trust.have & m->required_msgs) && !started)
            hand_back(m, f->t_ns, missing_inputs(m));
        return;
    }
    if (tv == ZMPD_TRUST_QUALIFYING) {
        m->total.qualifying++;
        /* Its values are not used, but a sample is still answered. */
        if (d.msg == m->bind->sample) {
            m->total.imu++;
            m->imu_samples++;
            m->imu_counter = d.has_counter ? d.counter : (unsigned)((m->imu_samples - 1) & 0x0fu);
            requalifying_sample(m, f->t_ns, missing_inputs(m));
        }
        return;
    }
    for (unsigned p = d.present; p; p &= p - 1) {
        const int q = __builtin_ctz(p);
        m->q[q] = d.q[q];
    }
    if (d.msg == m->bind->sample)
        on_sample(m, &d, f->t_ns);
}

/* ---- timers ----------------------------------------------------------- */
/* Three kinds of timed events, all on the pipeline's clock (frame times):
 * an input's staleness deadline (exact: its last frame + stale_cycles cycle
 * times), the DEGRADED status sent every IMU period while the IMU is
 * missing, and ZMP_DIAG every second.  The live loop arms its timer for
 * zmpd_monitor_next_event(); a replay runs the same events between frames. */
static int64_t next_deadline(const zmpd_monitor *m)
{
    int64_t t = zmpd_trust_next_event(&m->trust);
    if (m->intrusion_until_ns && m->intrusion_until_ns < t)
        t = m->intrusion_until_ns;
    if (m->plaus_until_ns && m->plaus_until_ns < t)
        t = m->plaus_until_ns;
    return t;
}

static int imu_missing(const zmpd_monitor *m)
{
    return !(m->trust.fresh & (1u << m->bind->sample));
}

int64_t zmpd_monitor_next_event(const zmpd_monitor *m)
{
    if (!m->have_time)
        return INT64_MAX;
    int64_t t = m->next_diag_ns;
    int64_t d = next_deadline(m);
    if (d < t)
        t = d;
    if (imu_missing(m) && m->next_tick_ns < t)
        t = m->next_tick_ns;
    return t;
}

static void missing_status(zmpd_monitor *m, int64_t t)
{
    /* Without IMU frames there is no sample to answer: report DEGRADED at
     * the IMU rate so that peers still see a status. */
    degrade(m, t, missing_inputs(m));
    zmpd_status_msg st = degraded_status(m);
    send_status(m, &st, t);
    m->next_tick_ns = t + m->period_ns;
}

static void supervise(zmpd_monitor *m, int64_t t)
{
    unsigned went = zmpd_trust_tick(&m->trust, t);
    if (m->intrusion_until_ns && t >= m->intrusion_until_ns)
        m->intrusion_until_ns = 0;
    if (m->plaus_until_ns && t >= m->plaus_until_ns)
        m->plaus_until_ns = 0, m->plaus_rewarm = 1;
    log_faults(m, t);
    for (int i = 0; i < m->bind->n_msg; i++) {
        if (!(went & (1u << i)))
            continue;
        m->total.stale++;
        m->interval.stale_inputs++;
        zmpd_log_limited(&m->rl[ZMPD_RL_FRAME], t, ZMPD_LOG_WARNING,
                         "input %s stale: no valid frame for %d cycle times", m->bind->msg[i].name,
                         m->trust.cfg.stale_cycles);
    }
    if (went & (1u << m->bind->sample))
        missing_status(m, t); /* at once, then every period */
    else if (went & m->required_msgs)
        degrade(m, t, missing_inputs(m));
}

static void send_diag(zmpd_monitor *m, int64_t t)
{
    zmpd_frame f;
    zmpd_encode_diag(&m->interval, m->ctr_diag, m->bind->out[ZMPD_OUT_DIAG], &f);
    m->ctr_diag = (m->ctr_diag + 1) % ZMPD_E2E_COUNTER_MOD;
    m->total.diag_out++;
    /* Counts that could not be sent (link down) go out with the next one. */
    if (emit(m, &f, t) == 0)
        memset(&m->interval, 0, sizeof m->interval);

    const unsigned faults = zmpd_monitor_faults(m);
    zmpd_diag2_msg d2 = m->interval2;
    d2.fault_sequence = (faults & ZMPD_FAULT_SEQUENCE) != 0;
    d2.fault_rate = (faults & ZMPD_FAULT_RATE) != 0;
    d2.fault_plausibility = (faults & ZMPD_FAULT_PLAUSIBILITY) != 0;
    d2.fault_intrusion = (faults & ZMPD_FAULT_INTRUSION) != 0;
    d2.braked = d2.braked || m->brake_force != 0.0;
    d2.unqualified = ~m->trust.have & ((1u << m->bind->n_msg) - 1);
    zmpd_encode_diag2(&d2, m->ctr_diag2, zmpd_diag2_id(m->bind->out[ZMPD_OUT_DIAG]), &f);
    m->ctr_diag2 = (m->ctr_diag2 + 1) % ZMPD_E2E_COUNTER_MOD;
    if (emit(m, &f, t) == 0)
        memset(&m->interval2, 0, sizeof m->interval2);
}

/* Pipeline time: the first call sets the origin; it never goes back (a
 * replayed log that steps back a little counts as standing still) and a
 * time out of range is ignored. */
void zmpd_monitor_advance(zmpd_monitor *m, int64_t now)
{
    if (now < 0 || now > ZMPD_T_MAX_NS)
        return;
    if (!m->have_time) {
        m->have_time = 1;
        m->now_ns = now;
        m->t0_ns = now;
        m->next_tick_ns = now + m->period_ns;
        m->next_diag_ns = now + NS;
        return;
    }
    if (now < m->now_ns)
        now = m->now_ns;
    m->now_ns = now;
    if (now - m->next_tick_ns > MAX_TIMER_LAG_NS)
        m->next_tick_ns = now;
    if (now - m->next_diag_ns > MAX_TIMER_LAG_NS)
        m->next_diag_ns = now;
    for (;;) {
        const int64_t t = zmpd_monitor_next_event(m);
        if (t > now)
            break;
        /* Far behind (a pause in a log, a stopped process): run the event
         * now rather than every missed period since. */
        const int64_t at = now - t > MAX_TIMER_LAG_NS ? now : t;
        if (t == next_deadline(m)) {
            supervise(m, at);
        } else if (t == m->next_diag_ns) {
            send_diag(m, at);
            m->next_diag_ns = at + NS;
        } else {
            missing_status(m, at);
        }
    }
}

void zmpd_monitor_kernel_drops(zmpd_monitor *m, int64_t now, uint32_t n)
{
    if (n == 0)
        return;
    m->total.kernel_drops += n;
    m->interval.overruns += n;
    zmpd_log_limited(&m->rl[ZMPD_RL_BUS], now, ZMPD_LOG_WARNING,
                     "kernel dropped %u received frames (receive queue full)", n);
}

void zmpd_monitor_link_lost(zmpd_monitor *m, int err)
{
    m->total.link_losses++;
    m->interval.bus_errors++;
    zmpd_log(ZMPD_LOG_WARNING, "interface %s lost: %s; retrying every second", m->cfg->interface,
             strerror(err < 0 ? -err : err));
}

int zmpd_monitor_init(zmpd_monitor *m, const zmpd_config *c, const zmpd_tables *tables,
                      zmpd_sink sink)
{
    memset(m, 0, sizeof *m);
    m->cfg = c;
    m->sink = sink;
    m->period_ns = (int64_t)llround(c->imu_period * 1e9);
    if (m->period_ns <= 0)
        return -1;
    zmpd_trust_config tc = c->trust;
    tc.stale_cycles = c->stale_cycles;
    tc.fault_hold_ns = (int64_t)llround(c->fault_hold * 1e9);
    /* On a lockstep bench frames come as fast as zmpd answers: their rate
     * on the wall clock says nothing there. */
    if (c->sample_clock)
        tc.rate_factor = 0.0;
    m->bind = c->bind ? c->bind : zmpd_binding_default();
    for (int q = 0; q < ZMPD_Q_COUNT; q++)
        if ((ZMPD_Q_REQUIRED & ZMPD_QBIT(q)) && m->bind->q_msg[q] >= 0)
            m->required_msgs |= 1u << m->bind->q_msg[q];
    /* The sample message runs at the configured period (the observer's),
     * which may differ from the DBC's nominal cycle. */
    zmpd_trust_init(&m->trust, &tc, m->bind, m->period_ns);
    m->intrusion_hold_ns = (int64_t)llround(c->intrusion_hold * 1e9);
    zmpd_plaus_init(&m->plaus, &c->plaus, tables->vehicle.g);
    for (int i = 0; i < ZMPD_RL_COUNT; i++)
        zmpd_ratelimit_init(&m->rl[i], NS);
    zmpd_ratelimit_init(&m->rl[ZMPD_RL_STATE], NS / 10);
    /* A sample message without a counter is echoed by its number from 0:
     * the DEGRADED statuses before the first sample echo 15, so a peer
     * never takes one of them for the answer to its first sample. */
    if (!m->bind->msg[m->bind->sample].has_counter)
        m->imu_counter = 0x0fu;
    m->state = ZMPD_STATE_DEGRADED; /* until the first valid inputs */
    m->last = degraded_status(m);
    if (zmp_guard_init(&m->guard, &c->guard) != ZMP_OK)
        return -1;
    /* a braked preview without its moment would be the unbraked one */
    if (brakes(m) && !tables->mz_table.rows)
        return -1;
    m->mpc.slot = -1;
    if (by_mpc(m)) {
        zmp_mpc_config mc;
        if (zmpd_mpc_config(c, &tables->vehicle, &mc) != ZMP_OK ||
            (mc.brake && !tables->mpc_mz_table.disc) || zmp_mpc_init(&m->mpc, &mc) != ZMP_OK ||
            zmp_guard_attach_mpc(&m->guard, &m->mpc) != ZMP_OK) {
            zmp_mpc_release(&m->mpc);
            return -1;
        }
    }
    zmpd_monitor_set_tables(m, tables);
    return 0;
}

void zmpd_monitor_free(zmpd_monitor *m)
{
    /* only an attached MPC holds a slot (a zeroed monitor holds none) */
    if (m->guard.mpc)
        zmp_mpc_release(&m->mpc);
    m->guard.mpc = NULL;
}

void zmpd_monitor_set_tables(zmpd_monitor *m, const zmpd_tables *tables)
{
    /* The estimate carries over when the new model has the same states
     * (the same physical quantities): a reload is not a restart.  The
     * caller swaps only between corrections, so the guard has none. */
    if (!m->tables || m->tables->gains.nr != tables->gains.nr) {
        zmp_observer_reset(&m->obs);
        memset(m->xm, 0, sizeof m->xm);
    }
    m->tables = tables;
    m->plaus.g = tables->vehicle.g;
    zmp_guard_reset(&m->guard);
    /* The MPC's model is the old vehicle's at its speed: take the new one's
     * at the next sample, not only once the speed has moved. */
    m->mpc.speed = NAN;
    /* brake+steer's force cap and rate are the vehicle's (its front wheel's
     * load, max_decel x its mass): the MPC reads them at each decision.
     * tables were built with this config and vehicle, so it cannot fail. */
    zmp_mpc_config mc;
    if (m->guard.mpc && m->mpc.cfg.brake &&
        zmpd_mpc_config(m->cfg, &tables->vehicle, &mc) == ZMP_OK) {
        m->mpc.cfg.brake_force_max = mc.brake_force_max;
        m->mpc.cfg.brake_rate = mc.brake_rate;
    }
}

void zmpd_monitor_log_stats(const zmpd_monitor *m)
{
    const zmpd_counts *c = &m->total;
    zmpd_log(ZMPD_LOG_NOTICE,
             "stats: state=%s frames=%llu imu=%llu foreign=%llu bad_length=%llu "
             "bad_crc=%llu counter_jumps=%llu out_of_range=%llu stale=%llu "
             "bus_errors=%llu bus_off=%llu link_losses=%llu kernel_drops=%llu "
             "tx_fail=%llu status=%llu correction=%llu brake=%llu diag=%llu degraded_imu=%llu "
             "triggers=%llu mpc_fallbacks=%llu intrusions=%llu forged_errors=%llu bad_time=%llu "
             "faults=%llu qualifying=%llu limited=%llu implausible=%llu "
             "auth_fail=%llu bad_out=%llu yzmp_now=%.3f yzmp_preview=%.3f",
             zmpd_state_name(m->state), (unsigned long long)c->frames, (unsigned long long)c->imu,
             (unsigned long long)c->foreign, (unsigned long long)c->bad_length,
             (unsigned long long)c->bad_crc, (unsigned long long)c->counter_jumps,
             (unsigned long long)c->out_of_range, (unsigned long long)c->stale,
             (unsigned long long)c->bus_errors, (unsigned long long)c->bus_off,
             (unsigned long long)c->link_losses, (unsigned long long)c->kernel_drops,
             (unsigned long long)c->tx_fail, (unsigned long long)c->status_out,
             (unsigned long long)c->correction_out, (unsigned long long)c->brake_out,
             (unsigned long long)c->diag_out, (unsigned long long)c->degraded_imu,
             (unsigned long long)c->triggers, (unsigned long long)c->mpc_fallbacks,
             (unsigned long long)c->intrusions, (unsigned long long)c->forged_errors,
             (unsigned long long)c->bad_time, (unsigned long long)c->faults,
             (unsigned long long)c->qualifying, (unsigned long long)c->limited,
             (unsigned long long)c->implausible, (unsigned long long)c->auth_fail,
             (unsigned long long)c->bad_out, m->last.yzmp_now, m->last.yzmp_preview);
    if (m->auth) {
        const zmpd_auth *a = m->auth;
        zmpd_log(ZMPD_LOG_NOTICE,
                 "secoc: mode=%s signed=%llu sign_failed=%llu verified=%llu "
                 "not_secured=%llu stale=%llu bad_mac=%llu persist_failed=%llu "
                 "freshness_writes=%llu",
                 zmpd_auth_mode_name(a->mode), (unsigned long long)a->signed_frames,
                 (unsigned long long)a->sign_failed, (unsigned long long)a->verified,
                 (unsigned long long)a->rejected[ZMPD_SECOC_NOT_SECURED],
                 (unsigned long long)a->rejected[ZMPD_SECOC_STALE],
                 (unsigned long long)a->rejected[ZMPD_SECOC_BAD_MAC],
                 (unsigned long long)a->persist_failed, (unsigned long long)a->store.writes);
    }
}
