/* SPDX-License-Identifier: MIT */
/**
 * @file test_node.c
 * @brief Tests of the node loop (firmware/node.h) on the mock HAL, with a scripted test source
 *        and with the BNO055 driver on its register model: whole-loop accuracy from decoded CAN
 *        frames, timing, every command, tare persistence, malformed commands, sensor and CAN
 *        faults.
 *
 * The test source samples a motion (a function of time giving the true orientation as a unit
 * quaternion, built here from axis rotations in double, independently of the node) and rounds
 * it to Q14 as the BNO055 does.  The published frames are captured from the mock CAN,
 * decoded with canp_decode and unwrapped as a consumer does (canp_cdeg_unwrap); they are
 * compared with the true angles from cardan's double API and its double tracker.
 *
 * Error bound (per sample, derived in the report and in node.h): Q14 rounding turns a frame
 * by at most 2^-13 rad; each published angle is rounded to 0.01 degree (0.005 degree =
 * 8.73e-5 rad); the float path adds < 1e-5 rad.  Hence: rotation between the published and
 * the true orientation <= k * 2^-13 + 3 * 8.73e-5 + 2e-5 rad (k = number of Q14 quaternions
 * involved: 1 segment, 2 joint, doubled with a tare); theta within k * 2^-13 + 8.73e-5 +
 * 2e-5; phi and psi within (k * 2^-13 + 2e-5) / c + 8.73e-5 where c = |cos theta|
 * (Cardanian) or |sin theta| (Eulerian), checked where c >= 0.05.
 *
 * Built with -DNODE_FIXED_ONLY against the fixed-only node (test_node_fixed): every case runs
 * on the fixed path; a run that asks for the float path checks that node_init refuses it, and
 * test_fixed_only_refuses_float_path checks the SET_MODE refusal, its count and the loading of
 * a float build's stored record.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "bno055.h"
#include "bno055_model.h"
#include "cardan.h"
#include "canp.h"
#include "hal/hal.h"
#include "hal_fault.h"
#include "hal_mock.h"
#include "node.h"
#include "node_source_bno055.h"
#include "test_quat.h"
#include "testlib.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define Q14_ROT   (1.0 / 8192.0)         /* 2^-13 rad per Q14 quaternion */
#define OUT_Q     (0.005 * M_PI / 180.0) /* 0.005 degree */
#define FLOAT_EPS 2e-5                   /* float path margin */
#define MAX_LOG   12000u

#ifdef NODE_FIXED_ONLY
#define NODE_HAS_FLOAT 0
#else
#define NODE_HAS_FLOAT 1
#endif
/* the factory path of the build under test */
#define PATH_FACTORY (NODE_HAS_FLOAT ? NODE_PATH_FLOAT : NODE_PATH_FIXED)

/* ---- motions ---- */

typedef void (*motion_fn)(const void *arg, double t, double q[4]);

static void qconj(const double a[4], double r[4])
{
    r[0] = a[0];
    r[1] = -a[1];
    r[2] = -a[2];
    r[3] = -a[3];
}

/* Active rotation by a about axis (0 x, 1 y, 2 z): with CONVENTIONS.md, the passive
 * elementary matrix R_axis(a) is transpose(R(q)) of this q. */
static void qaxis(int axis, double a, double q[4])
{
    q[0] = cos(a / 2);
    q[1] = q[2] = q[3] = 0.0;
    q[1 + axis] = sin(a / 2);
}

/* q of the sequence's angles: T = R3(psi) R2(theta) R1(phi) -> q = q1(phi) q2(theta) q3(psi). */
static void q_from_seq_angles(cardan_seq seq, double phi, double theta, double psi, double q[4])
{
    double a[4], b[4], c[4];
    qaxis(cardan_seq_axis(seq, 0), phi, a);
    qaxis(cardan_seq_axis(seq, 1), theta, b);
    qaxis(cardan_seq_axis(seq, 2), psi, c);
    test_quat_mul(a, b, q);
    test_quat_mul(q, c, q);
}

/* A motion through the gimbal lock of seq: theta sweeps across the lock (Cardanian +90,
 * Eulerian 0) and back while phi and psi move, plus `turns` full turns of phi. */
typedef struct {
    cardan_seq seq;
    double turns; /* full turns of phi over the duration */
    double dur;   /* s */
    double offset;
} gimbal_motion;

static void motion_gimbal(const void *arg, double t, double q[4])
{
    const gimbal_motion *m = arg;
    const double lock = cardan_seq_is_euler(m->seq) ? 0.0 : M_PI / 2;
    const double phi = 0.4 * sin(1.1 * t + m->offset) + 2.0 * M_PI * m->turns * t / m->dur;
    /* theta = lock exactly at t = dur / 4 and 3 dur / 4 (sample instants for dur = 4 s) */
    const double theta = lock - 0.7 * cos(2.0 * M_PI * t / m->dur);
    const double psi = 0.3 * t - 0.5 + m->offset;
    q_from_seq_angles(m->seq, phi, theta, psi, q);
}

/* A general tumble (all axes). */
static void motion_tumble(const void *arg, double t, double q[4])
{
    const double *off = arg;
    double a[4], b[4], c[4];
    qaxis(2, 0.9 * t + off[0], a);
    qaxis(1, 0.7 * sin(1.3 * t) + off[1], b);
    qaxis(0, 0.5 * t + 0.3 + off[2], c);
    test_quat_mul(a, b, q);
    test_quat_mul(q, c, q);
}

/* A fixed pose. */
static void motion_static(const void *arg, double t, double q[4])
{
    const double *p = arg;
    (void)t;
    memcpy(q, p, 4 * sizeof(double));
}

/* ---- the test source ---- */

typedef struct {
    hal_mock_clock *clk;
    motion_fn motion;
    const void *arg;
    /* scripted behaviour, absolute virtual times (us) */
    uint64_t absent_until;            /* init and poll fail before this */
    uint64_t fail_from, fail_until;   /* poll fails (NACK) in [from, until) */
    uint64_t stale_from, stale_until; /* poll gives STALE */
    uint64_t zero_from, zero_until;   /* poll gives a zero quaternion (bad data) */
    uint64_t reset_at;                /* the sensor resets: NOT_READY until re-inited */
    uint8_t reset_pending;
    uint8_t calib;
    uint32_t inits, polls;
} test_src;

static uint64_t now_of(const test_src *s)
{
    return s->clk->now_us;
}

static node_src_result src_init(void *ctx)
{
    test_src *s = ctx;
    s->inits++;
    if (now_of(s) < s->absent_until) {
        return NODE_SRC_FAILED;
    }
    s->reset_pending = 0;
    if (s->reset_at != 0 && now_of(s) >= s->reset_at) {
        s->reset_at = 0; /* the reset happened and init recovered it */
    }
    return NODE_SRC_FRESH;
}

static int16_t q14_round(double v)
{
    double r = v * 16384.0;
    r = r < 0 ? -floor(-r + 0.5) : floor(r + 0.5);
    return (int16_t)r;
}

static node_src_result src_poll(void *ctx, node_sample *out)
{
    test_src *s = ctx;
    const uint64_t t = now_of(s);
    double q[4];
    s->polls++;
    if (t < s->absent_until || (t >= s->fail_from && t < s->fail_until)) {
        return NODE_SRC_FAILED;
    }
    if (s->reset_at != 0 && t >= s->reset_at) {
        return NODE_SRC_NOT_READY; /* back in CONFIG mode after a reset until init */
    }
    if (t >= s->stale_from && t < s->stale_until) {
        return NODE_SRC_STALE;
    }
    if (t >= s->zero_from && t < s->zero_until) {
        memset(out->q14, 0, sizeof(out->q14));
    } else {
        s->motion(s->arg, (double)t * 1e-6, q);
        for (int i = 0; i < 4; i++) {
            out->q14[i] = q14_round(q[i]);
        }
    }
    out->t_us = t;
    out->calib = s->calib;
    out->has_time = 0;
    return NODE_SRC_FRESH;
}

static const struct node_source_ops test_src_ops = {src_init, src_poll};

/* ---- fixture ---- */

typedef struct {
    hal_mock_clock clk;
    hal_mock_can can;
    hal_mock_storage sto;
    hal_clock hclk;
    hal_can hcan;
    hal_storage hsto;
    test_src src[2];
    node_hw hw;
    node n;
    hal_can_frame log[MAX_LOG];
    size_t nlog;
    uint32_t lost_capture;
} fixture;

static fixture fx_storage; /* large: static, one at a time */

static double q_identity[4] = {1, 0, 0, 0};

static void fx_setup(fixture *f, uint8_t nsrc, const node_config *cfg)
{
    memset(f, 0, sizeof(*f));
    hal_mock_clock_init(&f->clk, 1000000u, &f->hclk);
    hal_mock_can_init(&f->can, &f->clk, 1, &f->hcan);
    hal_mock_storage_init(&f->sto, &f->hsto);
    for (int i = 0; i < 2; i++) {
        f->src[i].clk = &f->clk;
        f->src[i].motion = motion_static;
        f->src[i].arg = q_identity;
        f->src[i].fail_from = f->src[i].fail_until = 0;
        f->src[i].calib = (uint8_t)(0xFF - i);
    }
    f->hw.clock = f->hclk;
    f->hw.can = f->hcan;
    f->hw.has_storage = 1;
    f->hw.storage = f->hsto;
    f->hw.nsrc = nsrc;
    for (int i = 0; i < 2; i++) {
        f->hw.src[i].ops = &test_src_ops;
        f->hw.src[i].ctx = &f->src[i];
        f->hw.src[i].max_rate_hz = 400;
    }
    (void)cfg;
}

static void fx_collect(fixture *f)
{
    for (size_t i = 0; i < f->can.ntx; i++) {
        if (f->nlog < MAX_LOG) {
            f->log[f->nlog++] = f->can.tx[i];
        } else {
            f->lost_capture++;
        }
    }
    if (f->can.tx_total > f->can.ntx) {
        f->lost_capture += (uint32_t)(f->can.tx_total - f->can.ntx);
    }
    hal_mock_can_tx_clear(&f->can);
}

static int fx_start(fixture *f, const node_config *cfg)
{
    node_status st = node_init(&f->n, &f->hw, cfg, f->clk.now_us);
    fx_collect(f);
    return st == NODE_OK;
}

/* Runs the loop as the daemon does until virtual time t_end (us). */
static void fx_run_until(fixture *f, uint64_t t_end)
{
    uint32_t spins = 0;
    while (f->clk.now_us < t_end) {
        uint64_t next = node_step(&f->n, f->clk.now_us);
        fx_collect(f);
        if (next <= f->clk.now_us) {
            if (++spins > 1000u) {
                CHECK(0, "node_step makes no progress at %llu us",
                      (unsigned long long)f->clk.now_us);
                return;
            }
            continue;
        }
        spins = 0;
        hal_clock_wait_until_us(&f->hclk, next < t_end ? next : t_end);
    }
}

static void fx_run_for(fixture *f, uint64_t us)
{
    fx_run_until(f, f->clk.now_us + us);
}

static void cmd_frame(hal_can_frame *hf, uint8_t node_id, const uint8_t b[8])
{
    memset(hf, 0, sizeof(*hf));
    hf->id = CANP_FC_CMD + node_id;
    hf->len = 8;
    memcpy(hf->data, b, 8);
}

/* Injects a command now, runs one step, returns the decoded ACK (1) or 0 if none. */
static int fx_command(fixture *f, const hal_can_frame *cmd, canp_ack *ack)
{
    size_t from = f->nlog;
    CHECK(hal_mock_can_inject(&f->can, cmd, f->clk.now_us) == HAL_OK, "inject");
    (void)node_step(&f->n, f->clk.now_us);
    fx_collect(f);
    for (size_t i = from; i < f->nlog; i++) {
        canp_frame cf;
        canp_msg m;
        memset(&cf, 0, sizeof(cf));
        cf.id = f->log[i].id;
        cf.len = f->log[i].len;
        memcpy(cf.data, f->log[i].data, cf.len);
        if (canp_decode(&cf, &m) == CANP_OK && m.kind == CANP_KIND_ACK) {
            *ack = m.u.ack;
            return 1;
        }
    }
    return 0;
}

static int fx_cmd_bytes(fixture *f, uint8_t b0, uint8_t b1, uint8_t b2, uint8_t b3, uint8_t b4,
                        uint8_t b5, canp_ack *ack)
{
    const uint8_t b[8] = {b0, b1, b2, b3, b4, b5, 0, 0};
    hal_can_frame hf;
    cmd_frame(&hf, f->n.cfg.node_id, b);
    return fx_command(f, &hf, ack);
}

static int decode_log(const hal_can_frame *hf, canp_msg *m)
{
    canp_frame cf;
    memset(&cf, 0, sizeof(cf));
    cf.id = hf->id;
    cf.len = hf->len;
    cf.flags = (uint8_t)((hf->flags & HAL_CAN_FLAG_FD) ? CANP_FRAME_FD : 0u);
    memcpy(cf.data, hf->data, cf.len);
    return canp_decode(&cf, m) == CANP_OK;
}

/* Latest STATUS page `page` in the log from index `from`; 1 if found. */
static int last_status(const fixture *f, size_t from, uint8_t page, canp_status_msg *out)
{
    int found = 0;
    memset(out, 0, sizeof(*out));
    for (size_t i = from; i < f->nlog; i++) {
        canp_msg m;
        if (decode_log(&f->log[i], &m) && m.kind == CANP_KIND_STATUS && m.u.status.page == page) {
            *out = m.u.status;
            found = 1;
        }
    }
    return found;
}

/* ---- the reference ---- */

static void ref_matrix(const double q[4], double t[9])
{
    CHECK(cardan_matrix_from_quat(q, t) == CARDAN_OK, "ref matrix");
}

/* Rotation angle between two passive matrices: 2 asin(|A - B|_F / (2 sqrt 2)). */
static double rot_dist(const double a[9], const double b[9])
{
    double s = 0;
    for (int i = 0; i < 9; i++) {
        s += (a[i] - b[i]) * (a[i] - b[i]);
    }
    double x = sqrt(s) / (2.0 * sqrt(2.0));
    return 2.0 * asin(x > 1 ? 1 : x);
}

static double cdeg_rad(int32_t c)
{
    return (double)c * M_PI / 18000.0;
}

typedef struct {
    double max_rot, max_theta, max_pp; /* measured maxima, rad */
    double bound_rot, bound_theta;     /* bounds used, rad */
    uint32_t samples, pp_checked, locks;
} loop_stats;

/*
 * Whole-loop check over the captured log: every data frame of kind `kind` (ANGLES or JOINT)
 * after index `from` is decoded, unwrapped and compared with the true orientation true_q(t)
 * (t = the frame's send time, which is the sample time on the virtual clock).
 */
typedef void (*true_fn)(const fixture *f, double t, double q[4]);

static void check_loop(const fixture *f, size_t from, canp_kind kind, cardan_seq seq, true_fn tq,
                       int k, loop_stats *st)
{
    cardan_tracker tr;
    int32_t cont[3] = {0, 0, 0};
    int first = 1;
    const double bq = k * Q14_ROT + FLOAT_EPS;
    st->bound_rot = bq + 3 * OUT_Q;
    st->bound_theta = bq + OUT_Q;
    cardan_tracker_init(&tr, seq);
    for (size_t i = from; i < f->nlog; i++) {
        canp_msg m;
        if (!decode_log(&f->log[i], &m) || m.kind != kind) {
            continue;
        }
        const canp_angles *a = &m.u.angles;
        CHECK(!a->invalid, "sample at %llu invalid", (unsigned long long)f->log[i].timestamp_us);
        if (a->invalid) {
            continue;
        }
        double q[4], t_true[9], t_pub[9];
        tq(f, (double)(double)f->log[i].timestamp_us * 1e-6, q);
        ref_matrix(q, t_true);
        cardan_angles ref;
        CHECK(cardan_tracker_update(&tr, t_true, &ref) == CARDAN_OK, "ref tracker");
        const int16_t w[3] = {(int16_t)a->phi_cdeg, (int16_t)a->theta_cdeg, (int16_t)a->psi_cdeg};
        for (int j = 0; j < 3; j++) {
            cont[j] = first ? w[j] : canp_cdeg_unwrap(cont[j], w[j]);
        }
        if (first) {
            /* start the consumer on the reference's branch (mod 360) */
            const double r[3] = {ref.phi, ref.theta, ref.psi};
            for (int j = 0; j < 3; j++) {
                cont[j] = canp_cdeg_unwrap((int32_t)lround(r[j] * 18000.0 / M_PI), w[j]);
            }
        }
        first = 0;
        st->samples++;
        if (a->lock != 0) {
            st->locks++;
        }
        /* the rotation from the published angles */
        CHECK(cardan_matrix_from_angles(seq, cdeg_rad(w[0]), cdeg_rad(w[1]), cdeg_rad(w[2]),
                                        t_pub) == CARDAN_OK,
              "matrix from published angles");
        const double dr = rot_dist(t_pub, t_true);
        if (dr > st->max_rot) {
            st->max_rot = dr;
        }
        CHECK(dr <= st->bound_rot, "t=%.3f rotation error %.3g > %.3g rad",
              (double)(double)f->log[i].timestamp_us * 1e-6, dr, st->bound_rot);
        const double dth = fabs(cdeg_rad(cont[1]) - ref.theta);
        if (dth > st->max_theta) {
            st->max_theta = dth;
        }
        CHECK(dth <= st->bound_theta, "t=%.3f theta %.5f vs %.5f",
              (double)f->log[i].timestamp_us * 1e-6, cdeg_rad(cont[1]), ref.theta);
        const double c = cardan_seq_is_euler(seq) ? fabs(sin(ref.theta)) : fabs(cos(ref.theta));
        if (c >= 0.05) {
            const double bpp = bq / c + OUT_Q;
            const double dphi = fabs(cdeg_rad(cont[0]) - ref.phi);
            const double dpsi = fabs(cdeg_rad(cont[2]) - ref.psi);
            st->pp_checked++;
            if (dphi * c > st->max_pp) {
                st->max_pp = dphi * c;
            }
            if (dpsi * c > st->max_pp) {
                st->max_pp = dpsi * c;
            }
            CHECK(dphi <= bpp && dpsi <= bpp,
                  "t=%.3f %s phi %.5f vs %.5f, psi %.5f vs %.5f (c %.3f, bound %.3g)",
                  (double)f->log[i].timestamp_us * 1e-6, cardan_seq_name(seq), cdeg_rad(cont[0]),
                  ref.phi, cdeg_rad(cont[2]), ref.psi, c, bpp);
        }
    }
}

/* ---- whole-loop tests ---- */

static gimbal_motion gm[2];
static double tumble_off[3] = {0.2, -0.1, 0.4};

static void true_seg(const fixture *f, double t, double q[4])
{
    f->src[0].motion(f->src[0].arg, t, q);
}

static void true_joint(const fixture *f, double t, double q[4])
{
    double p[4], d[4], pc[4];
    f->src[0].motion(f->src[0].arg, t, p);
    f->src[1].motion(f->src[1].arg, t, d);
    qconj(p, pc);
    test_quat_mul(pc, d, q); /* q_D/P = conj(q_P) q_D */
}

/* distal = proximal * joint motion: the joint angles follow the gimbal motion */
static void motion_distal(const void *arg, double t, double q[4])
{
    const gimbal_motion *m = arg;
    double p[4], j[4];
    motion_tumble(tumble_off, t, p);
    motion_gimbal(m, t, j);
    test_quat_mul(p, j, q);
}

static void run_segment(cardan_seq seq, uint8_t path, double turns, const char *what)
{
    fixture *f = &fx_storage;
    node_config cfg;
    fx_setup(f, 1, NULL);
    gm[0].seq = seq;
    gm[0].turns = turns;
    gm[0].dur = 4.0;
    gm[0].offset = 0.1;
    f->src[0].motion = motion_gimbal;
    f->src[0].arg = &gm[0];
    node_config_default(&cfg, 5);
    cfg.seq = (uint8_t)seq;
    cfg.path = path;
    /* the motion's time starts at the clock's origin; run 4 s from t = 0 */
    f->clk.now_us = 0;
    if (!NODE_HAS_FLOAT && path == NODE_PATH_FLOAT) {
        CHECK(!fx_start(f, &cfg), "fixed-only build: node_init accepts the float path");
        return;
    }
    CHECK(fx_start(f, &cfg), "node_init");
    fx_run_until(f, 4000000u);
    loop_stats st;
    memset(&st, 0, sizeof(st));
    check_loop(f, 0, CANP_KIND_ANGLES, seq, true_seg, 1, &st);
    CHECK(st.samples == 400u, "%u samples, want 400", st.samples);
    CHECK(st.pp_checked > 300u, "phi/psi checked on %u samples", st.pp_checked);
    CHECK(f->lost_capture == 0, "capture overflow");
    test_figure(what,
                "%s %s: rotation err max %.3g rad (bound %.3g), theta %.3g (bound %.3g), "
                "c*phi/psi %.3g, %u samples, %u locked",
                cardan_seq_name(seq), path ? "fixed" : "float", st.max_rot, st.bound_rot,
                st.max_theta, st.bound_theta, st.max_pp, st.samples, st.locks);
}

static const cardan_seq loop_seqs[] = {CARDAN_XYZ, CARDAN_ZYX, CARDAN_YXZ, CARDAN_ZXZ, CARDAN_XYX};

static void test_segment_angles_equal_true_angles_through_gimbal_lock(void)
{
    for (size_t i = 0; i < TEST_COUNT(loop_seqs); i++) {
        run_segment(loop_seqs[i], NODE_PATH_FLOAT, 0.0, "segment gimbal");
        run_segment(loop_seqs[i], NODE_PATH_FIXED, 0.0, "segment gimbal");
    }
}

static void test_segment_multi_turn_is_continuous(void)
{
    /* three full turns of phi in 4 s while theta crosses the lock twice */
    run_segment(CARDAN_XYZ, NODE_PATH_FLOAT, 3.0, "segment multi-turn");
    run_segment(CARDAN_XYZ, NODE_PATH_FIXED, 3.0, "segment multi-turn");
    run_segment(CARDAN_ZXZ, NODE_PATH_FIXED, -3.0, "segment multi-turn");
}

/* psi spinning at SPIN_TURNS_PER_S (0.4 turn per 100 Hz sample), phi and theta nodding. */
#define SPIN_TURNS_PER_S 40.0
static void motion_spin(const void *arg, double t, double q[4])
{
    (void)arg;
    q_from_seq_angles(CARDAN_XYZ, 0.3 * sin(t), 0.2 + 0.1 * cos(0.7 * t),
                      2.0 * M_PI * fmod(SPIN_TURNS_PER_S * t, 1.0), q);
}

/*
 * Runs the node for dur_s on motion_spin and checks every published sample's rotation
 * against the truth (a check that does not care about whole turns) chunk by chunk, so
 * that the capture never overflows: the frames carry angles modulo a turn, so the node
 * must not lose precision (float) or saturate (fixed: int32 centidegrees end at 59,652
 * turns) however many turns the tracker has seen.
 */
static void run_spin(uint8_t path, double dur_s)
{
    fixture *f = &fx_storage;
    node_config cfg;
    fx_setup(f, 1, NULL);
    f->src[0].motion = motion_spin;
    f->src[0].arg = NULL;
    node_config_default(&cfg, 5);
    cfg.path = path;
    cfg.outputs = CANP_OUT_ANGLES;
    f->clk.now_us = 0;
    CHECK(fx_start(f, &cfg), "node_init");
    const double bound = Q14_ROT + FLOAT_EPS + 3 * OUT_Q;
    double worst = 0;
    uint32_t n = 0, bad = 0;
    const uint64_t end_us = (uint64_t)(dur_s * 1e6);
    for (uint64_t t = 1000000u; t <= end_us; t += 1000000u) {
        f->nlog = 0;
        fx_run_until(f, t);
        for (size_t i = 0; i < f->nlog; i++) {
            canp_msg m;
            if (!decode_log(&f->log[i], &m) || m.kind != CANP_KIND_ANGLES) {
                continue;
            }
            const canp_angles *a = &m.u.angles;
            double q[4], t_true[9], t_pub[9];
            motion_spin(NULL, (double)f->log[i].timestamp_us * 1e-6, q);
            ref_matrix(q, t_true);
            if (a->invalid || cardan_matrix_from_angles(
                                  CARDAN_XYZ, cdeg_rad(a->phi_cdeg), cdeg_rad(a->theta_cdeg),
                                  cdeg_rad(a->psi_cdeg), t_pub) != CARDAN_OK) {
                bad++;
                continue;
            }
            const double dr = rot_dist(t_pub, t_true);
            worst = dr > worst ? dr : worst;
            bad += dr > bound;
            n++;
        }
    }
    CHECK(f->lost_capture == 0, "capture overflow");
    CHECK(n >= (uint32_t)(dur_s * 100.0) - 100u && bad == 0,
          "%s: %u samples, %u invalid or beyond %.3g rad (worst %.3g)", path ? "fixed" : "float", n,
          bad, bound, worst);
    test_figure("segment many turns",
                "%s: %.0f turns of psi (%u samples): rotation error max %.3g rad (bound %.3g)",
                path ? "fixed" : "float", SPIN_TURNS_PER_S * dur_s, n, worst, bound);
}

static void test_segment_many_turns_keep_precision(void)
{
    if (NODE_HAS_FLOAT) {
        run_spin(NODE_PATH_FLOAT, 60.0); /* 2,400 turns: a float history loses 0.1 deg by 1,400 */
    }
    run_spin(NODE_PATH_FIXED, 1600.0); /* 64,000 turns: beyond int32 centidegrees */
}

static void run_joint(cardan_seq seq, uint8_t path, double turns)
{
    fixture *f = &fx_storage;
    node_config cfg;
    fx_setup(f, 2, NULL);
    gm[1].seq = seq;
    gm[1].turns = turns;
    gm[1].dur = 4.0;
    gm[1].offset = -0.2;
    f->src[0].motion = motion_tumble;
    f->src[0].arg = tumble_off;
    f->src[1].motion = motion_distal;
    f->src[1].arg = &gm[1];
    node_config_default(&cfg, 9);
    cfg.seq = (uint8_t)seq;
    cfg.path = path;
    cfg.mode = NODE_MODE_JOINT;
    cfg.outputs = node_default_outputs(NODE_MODE_JOINT);
    f->clk.now_us = 0;
    if (!NODE_HAS_FLOAT && path == NODE_PATH_FLOAT) {
        CHECK(!fx_start(f, &cfg), "fixed-only build: node_init accepts the float path");
        return;
    }
    CHECK(fx_start(f, &cfg), "node_init");
    fx_run_until(f, 4000000u);
    loop_stats sj, ss;
    memset(&sj, 0, sizeof(sj));
    memset(&ss, 0, sizeof(ss));
    check_loop(f, 0, CANP_KIND_JOINT, seq, true_joint, 2, &sj);
    check_loop(f, 0, CANP_KIND_ANGLES, seq, true_seg, 1, &ss);
    /* STATUS page 0 carries both sensors' CALIB_STAT (the sources give 0xFF and 0xFE) */
    canp_status_msg st0;
    CHECK(last_status(f, 0, 0, &st0) && st0.calib[0] == 0xFFu && st0.calib[1] == 0xFEu,
          "page 0 calib %02x %02x", st0.calib[0], st0.calib[1]);
    CHECK(sj.samples == 400u && ss.samples == 400u, "%u joint, %u segment samples", sj.samples,
          ss.samples);
    CHECK(f->lost_capture == 0, "capture overflow");
    test_figure("joint gimbal",
                "%s %s: rotation err max %.3g rad (bound %.3g), theta %.3g "
                "(bound %.3g), %u samples, %u locked",
                cardan_seq_name(seq), path ? "fixed" : "float", sj.max_rot, sj.bound_rot,
                sj.max_theta, sj.bound_theta, sj.samples, sj.locks);
}

static void test_joint_angles_equal_true_angles(void)
{
    for (size_t i = 0; i < TEST_COUNT(loop_seqs); i++) {
        run_joint(loop_seqs[i], NODE_PATH_FLOAT, 0.0);
        run_joint(loop_seqs[i], NODE_PATH_FIXED, 0.0);
    }
    run_joint(CARDAN_ZYX, NODE_PATH_FIXED, 2.0);
    run_joint(CARDAN_ZYX, NODE_PATH_FLOAT, -2.0);
}

/* The quaternion frame against the true orientation: Q14 (2^-13) + smallest-three (1.06e-4). */
static void test_quat_frames_equal_true_orientation(void)
{
    fixture *f = &fx_storage;
    node_config cfg;
    for (uint8_t path = NODE_HAS_FLOAT ? 0 : 1; path < 2; path++) {
        fx_setup(f, 1, NULL);
        f->src[0].motion = motion_tumble;
        f->src[0].arg = tumble_off;
        node_config_default(&cfg, 3);
        cfg.path = path;
        f->clk.now_us = 0;
        CHECK(fx_start(f, &cfg), "init");
        fx_run_until(f, 2000000u);
        double worst = 0;
        uint32_t n = 0;
        for (size_t i = 0; i < f->nlog; i++) {
            canp_msg m;
            if (!decode_log(&f->log[i], &m) || m.kind != CANP_KIND_QUAT) {
                continue;
            }
            double q[4], dq[4], tq[9], tp[9];
            true_seg(f, (double)(double)f->log[i].timestamp_us * 1e-6, q);
            for (int j = 0; j < 4; j++) {
                dq[j] = m.u.quat.q[j];
            }
            ref_matrix(q, tq);
            ref_matrix(dq, tp);
            double d = rot_dist(tq, tp);
            worst = d > worst ? d : worst;
            n++;
        }
        CHECK(n == 200u, "%u QUAT frames", n);
        CHECK(worst <= Q14_ROT + 1.06e-4 + FLOAT_EPS, "QUAT error %.3g rad", worst);
        test_figure("quat", "%s: max %.3g rad (bound %.3g)", path ? "fixed" : "float", worst,
                    Q14_ROT + 1.06e-4 + FLOAT_EPS);
    }
}

/* Sample times on the virtual clock: exactly start + k / rate, STATUS every 100 ms. */
static void test_timing_absolute_deadlines_no_drift(void)
{
    fixture *f = &fx_storage;
    node_config cfg;
    const uint16_t rates[] = {200, 100, 30, 1};
    for (size_t r = 0; r < TEST_COUNT(rates); r++) {
        fx_setup(f, 1, NULL);
        node_config_default(&cfg, 1);
        cfg.rate_hz = rates[r];
        const uint64_t t0 = f->clk.now_us;
        CHECK(fx_start(f, &cfg), "init");
        const uint64_t dur = rates[r] >= 30 ? 10000000u : 20000000u;
        fx_run_until(f, t0 + dur);
        const uint64_t period = (1000000u + rates[r] / 2u) / rates[r];
        uint32_t k = 0, bad = 0, st_n = 0, st_bad = 0;
        uint64_t last_status = 0;
        uint16_t expect_sample = 0;
        for (size_t i = 0; i < f->nlog; i++) {
            canp_msg m;
            if (!decode_log(&f->log[i], &m)) {
                continue;
            }
            if (m.kind == CANP_KIND_ANGLES) {
                bad += f->log[i].timestamp_us != t0 + k * period;
                bad += m.u.angles.alive != canp_alive_of_sample(expect_sample);
                expect_sample = canp_sample_next(expect_sample);
                k++;
            } else if (m.kind == CANP_KIND_STATUS && f->log[i].timestamp_us > t0) {
                if (last_status != 0 && f->log[i].timestamp_us - last_status != 100000u) {
                    st_bad++;
                }
                last_status = f->log[i].timestamp_us;
                st_n++;
            }
        }
        CHECK(k == dur / period + (dur % period != 0), "rate %u: %u samples", rates[r], k);
        CHECK(bad == 0, "rate %u: %u samples off the grid", rates[r], bad);
        CHECK(st_bad == 0 && st_n == dur / 100000u - 1u, "rate %u: %u status frames, %u off period",
              rates[r], st_n, st_bad);
        test_figure("timing",
                    "%u Hz: %u samples in %.0f s of virtual time, all at t0 + k*%llu us "
                    "(0 us drift); %u STATUS at 100 ms",
                    rates[r], k, (double)dur * 1e-6, (unsigned long long)period, st_n);
    }
}

/* A step that runs late takes the sample at once and keeps the grid. */
static void test_timing_late_step_keeps_grid(void)
{
    fixture *f = &fx_storage;
    node_config cfg;
    fx_setup(f, 1, NULL);
    node_config_default(&cfg, 1);
    const uint64_t t0 = f->clk.now_us;
    CHECK(fx_start(f, &cfg), "init");
    (void)node_step(&f->n, t0); /* sample 0 at t0 */
    hal_mock_clock_advance(&f->clk, 13000);
    uint64_t next = node_step(&f->n, f->clk.now_us); /* late for t0 + 10 ms */
    CHECK(next == t0 + 20000u, "next %llu, want t0 + 20000", (unsigned long long)(next - t0));
    hal_mock_clock_advance(&f->clk, 40000); /* now t0 + 53 ms: 3 deadlines missed */
    next = node_step(&f->n, f->clk.now_us);
    CHECK(next == t0 + 60000u, "next %llu, want t0 + 60000", (unsigned long long)(next - t0));
    CHECK(f->n.samples_total == 3u, "%u samples", f->n.samples_total);
}

/* ---- commands ---- */

static void start_default(fixture *f, uint8_t nsrc, uint8_t node_id)
{
    node_config cfg;
    fx_setup(f, nsrc, NULL);
    node_config_default(&cfg, node_id);
    CHECK(fx_start(f, &cfg), "init");
    fx_run_for(f, 50000);
}

static void test_command_identify_and_get_config(void)
{
    fixture *f = &fx_storage;
    canp_ack a;
    start_default(f, 2, 7);
    CHECK(fx_cmd_bytes(f, CANP_CMD_IDENTIFY, 0x5A, 0, 0, 0, 0, &a), "no ACK");
    CHECK(a.code == CANP_CMD_IDENTIFY && a.token == 0x5A && a.result == CANP_RES_OK, "ack %u %u %u",
          a.code, a.token, a.result);
    CHECK(a.protocol == 1 && a.fw_major == NODE_FW_MAJOR && a.fw_minor == NODE_FW_MINOR &&
              a.fw_patch == NODE_FW_PATCH,
          "versions %u %u.%u.%u", a.protocol, a.fw_major, a.fw_minor, a.fw_patch);
    CHECK(a.caps == (CANP_CAP_JOINT | CANP_CAP_FIXED), "caps 0x%x", a.caps);
    CHECK(fx_cmd_bytes(f, CANP_CMD_GET_CONFIG, 0x11, 0, 0, 0, 0, &a), "no ACK");
    CHECK(a.result == CANP_RES_OK && a.seq == 0 && a.mode == 0 && a.path == PATH_FACTORY &&
              a.tare == 0 && a.rate_hz == 100 && a.outputs == (CANP_OUT_ANGLES | CANP_OUT_QUAT),
          "config seq %u mode %u path %u tare %u rate %u out %u", a.seq, a.mode, a.path, a.tare,
          a.rate_hz, a.outputs);
    /* broadcast: answered with the node's own ACK id */
    const uint8_t b[8] = {CANP_CMD_IDENTIFY, 3, 0, 0, 0, 0, 0, 0};
    hal_can_frame hf;
    cmd_frame(&hf, 0, b);
    size_t from = f->nlog;
    CHECK(fx_command(f, &hf, &a) && a.token == 3, "broadcast IDENTIFY not answered");
    int acks = 0;
    for (size_t i = from; i < f->nlog; i++) {
        acks += f->log[i].id == CANP_FC_ACK + 7u;
    }
    CHECK(acks == 1, "%d ACKs on 0x587", acks);
}

static void test_command_set_seq_rate_mode_output(void)
{
    fixture *f = &fx_storage;
    canp_ack a;
    canp_status_msg s;
    start_default(f, 2, 4);
    size_t from = f->nlog;
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_SEQ, 1, CARDAN_ZXZ, 0, 0, 0, &a) && a.result == CANP_RES_OK,
          "SET_SEQ");
    CHECK(last_status(f, from, 0, &s) && s.seq == CARDAN_ZXZ, "page 0 after SET_SEQ: seq %u",
          s.seq);
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_SEQ, 1, 12, 0, 0, 0, &a) && a.result == CANP_RES_BAD_ARG,
          "SET_SEQ 12: %u", a.result);
    /* SET_RATE 200: samples 5 ms apart from the command on */
    from = f->nlog;
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_RATE, 2, 200, 0, 0, 0, &a) && a.result == CANP_RES_OK,
          "SET_RATE 200");
    fx_run_for(f, 100000);
    uint32_t n = 0;
    uint64_t prev = 0, bad = 0;
    for (size_t i = from; i < f->nlog; i++) {
        if (f->log[i].id == CANP_FC_ANGLES + 4u) {
            if (n > 0 && f->log[i].timestamp_us - prev != 5000u) {
                bad++;
            }
            prev = f->log[i].timestamp_us;
            n++;
        }
    }
    CHECK(n == 20 && bad == 0, "200 Hz: %u frames in 100 ms, %llu off", n, (unsigned long long)bad);
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_RATE, 2, 0x91, 0x01, 0, 0, &a) &&
              a.result == CANP_RES_NOT_SUPPORTED && node_get_config(&f->n)->rate_hz == 200,
          "SET_RATE 401 (source max 400): result %u", a.result);
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_RATE, 2, 0xF4, 0x01, 0, 0, &a) &&
              a.result == CANP_RES_NOT_SUPPORTED,
          "SET_RATE 500 (source max 400): %u", a.result);
    /* SET_MODE joint + fixed: JOINT frames appear, page 0 says so */
    from = f->nlog;
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_MODE, 3, 1, 1, 0, 0, &a) && a.result == CANP_RES_OK,
          "SET_MODE joint fixed");
    fx_run_for(f, 50000);
    CHECK(last_status(f, from, 0, &s) && s.mode == 1 && s.path == 1 && s.outputs == CANP_OUT_ALL,
          "page 0: mode %u path %u out %u", s.mode, s.path, s.outputs);
    n = 0;
    for (size_t i = from; i < f->nlog; i++) {
        n += f->log[i].id == CANP_FC_JOINT + 4u;
    }
    CHECK(n >= 9, "%u JOINT frames in 50 ms at 200 Hz", n);
    /* SET_OUTPUT: only QUAT */
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_OUTPUT, 4, CANP_OUT_QUAT, 0, 0, 0, &a) &&
              a.result == CANP_RES_OK,
          "SET_OUTPUT");
    from = f->nlog;
    fx_run_for(f, 50000);
    uint32_t other = 0;
    n = 0;
    for (size_t i = from; i < f->nlog; i++) {
        n += f->log[i].id == CANP_FC_QUAT + 4u;
        other += f->log[i].id == CANP_FC_ANGLES + 4u || f->log[i].id == CANP_FC_JOINT + 4u;
    }
    CHECK(n >= 9 && other == 0, "QUAT only: %u QUAT, %u others", n, other);
    /* back to segment: JOINT not allowed in segment mode */
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_MODE, 5, 0, PATH_FACTORY, 0, 0, &a) &&
              a.result == CANP_RES_OK,
          "SET_MODE segment");
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_OUTPUT, 6, CANP_OUT_JOINT, 0, 0, 0, &a) &&
              a.result == CANP_RES_NOT_SUPPORTED,
          "JOINT output in segment mode: %u", a.result);
    uint16_t bad_cmds = 1;
    node_get_counters(&f->n, NULL, NULL, &bad_cmds);
    CHECK(bad_cmds == 1, "valid-but-refused commands are not malformed (1 BAD_ARG): %u", bad_cmds);
}

static void test_command_joint_needs_two_sensors(void)
{
    fixture *f = &fx_storage;
    canp_ack a;
    start_default(f, 1, 2);
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_MODE, 1, 1, PATH_FACTORY, 0, 0, &a) &&
              a.result == CANP_RES_NOT_SUPPORTED,
          "joint with one sensor: %u", a.result);
    CHECK(fx_cmd_bytes(f, CANP_CMD_IDENTIFY, 1, 0, 0, 0, 0, &a) && a.caps == CANP_CAP_FIXED,
          "caps 0x%x", a.caps);
}

/* Angles of the latest ANGLES frame after index from. */
static int last_angles(const fixture *f, size_t from, canp_angles *out)
{
    int found = 0;
    memset(out, 0, sizeof(*out));
    for (size_t i = from; i < f->nlog; i++) {
        canp_msg m;
        if (decode_log(&f->log[i], &m) && m.kind == CANP_KIND_ANGLES) {
            *out = m.u.angles;
            found = 1;
        }
    }
    return found;
}

static double pose_a[4], pose_b[4];

static void test_tare_zeroes_angles_and_survives_reboot(void)
{
    fixture *f = &fx_storage;
    canp_ack a;
    canp_angles an;
    canp_status_msg s;
    q_from_seq_angles(CARDAN_XYZ, 0.3, -0.5, 1.2, pose_a);
    start_default(f, 1, 6);
    f->src[0].arg = pose_a;
    fx_run_for(f, 30000);
    CHECK(last_angles(f, 0, &an) && abs(an.phi_cdeg - 1719) <= 1 && abs(an.theta_cdeg + 2865) <= 1,
          "before tare: %d %d %d", (int)an.phi_cdeg, (int)an.theta_cdeg, (int)an.psi_cdeg);
    CHECK(fx_cmd_bytes(f, CANP_CMD_TARE, 9, 0, 0, 0, 0, &a) && a.result == CANP_RES_OK, "TARE");
    size_t from = f->nlog;
    fx_run_for(f, 30000);
    CHECK(last_angles(f, from, &an) && an.phi_cdeg == 0 && an.theta_cdeg == 0 && an.psi_cdeg == 0,
          "at the tare pose: %d %d %d", (int)an.phi_cdeg, (int)an.theta_cdeg, (int)an.psi_cdeg);
    /* a rotation about global Z by 30 degrees from the tare pose reads psi = 30 (XYZ) */
    double rz[4];
    qaxis(2, 30.0 * M_PI / 180.0, rz);
    test_quat_mul(rz, pose_a, pose_b);
    f->src[0].arg = pose_b;
    from = f->nlog;
    fx_run_for(f, 30000);
    CHECK(last_angles(f, from, &an) && abs(an.phi_cdeg) <= 2 && abs(an.theta_cdeg) <= 2 &&
              abs(an.psi_cdeg - 3000) <= 2,
          "30 deg about global Z from the tare pose: %d %d %d", (int)an.phi_cdeg,
          (int)an.theta_cdeg, (int)an.psi_cdeg);
    CHECK(last_status(f, 0, 0, &s) && s.tare == 1, "page 0 tare bit");
    /* STORE with the signature; a wrong signature is BAD_ARG */
    CHECK(fx_cmd_bytes(f, CANP_CMD_STORE, 1, 0x73, 0x61, 0x76, 0x64, &a) &&
              a.result == CANP_RES_BAD_ARG,
          "STORE bad signature: %u", a.result);
    const uint32_t w0 = f->sto.writes;
    CHECK(fx_cmd_bytes(f, CANP_CMD_STORE, 1, 0x73, 0x61, 0x76, 0x65, &a) &&
              a.result == CANP_RES_OK && f->sto.writes == w0 + 1,
          "STORE: %u, writes %u", a.result, f->sto.writes);
    /* reboot: a new node instance on the same storage, sensor at pose_b */
    hal_mock_storage sto = f->sto;
    node_config cfg;
    fx_setup(f, 1, NULL);
    f->sto = sto;
    f->src[0].arg = pose_b;
    node_config_default(&cfg, 6);
    CHECK(fx_start(f, &cfg), "init after reboot");
    fx_run_for(f, 30000);
    CHECK(last_angles(f, 0, &an) && abs(an.psi_cdeg - 3000) <= 2 && abs(an.phi_cdeg) <= 2,
          "after reboot: %d %d %d", (int)an.phi_cdeg, (int)an.theta_cdeg, (int)an.psi_cdeg);
    CHECK(last_status(f, 0, 0, &s) && s.tare == 1, "tare restored");
    /* clear the tare: raw angles again */
    CHECK(fx_cmd_bytes(f, CANP_CMD_TARE, 2, 1, 0, 0, 0, &a) && a.result == CANP_RES_OK, "clear");
    from = f->nlog;
    fx_run_for(f, 30000);
    cardan_angles ra;
    double t[9];
    ref_matrix(pose_b, t);
    cardan_angles_from_matrix(CARDAN_XYZ, t, &ra, NULL);
    CHECK(last_angles(f, from, &an) && abs(an.psi_cdeg - (int)lround(ra.psi * 18000 / M_PI)) <= 2,
          "cleared: psi %d vs %.2f", (int)an.psi_cdeg, ra.psi * 18000 / M_PI);
    /* a corrupt record: the node boots in factory state */
    CHECK(hal_mock_storage_corrupt(&f->sto, NODE_STORAGE_KEY, 14, 0x40) == HAL_OK, "corrupt");
    sto = f->sto;
    fx_setup(f, 1, NULL);
    f->sto = sto;
    CHECK(fx_start(f, &cfg), "init on a corrupt record");
    fx_run_for(f, 30000);
    CHECK(last_status(f, 0, 0, &s) && s.tare == 0, "corrupt record: no tare");
}

static void test_tare_joint_mode_zeroes_joint_angles(void)
{
    fixture *f = &fx_storage;
    canp_ack a;
    double pa[4], pd[4];
    node_config cfg;
    q_from_seq_angles(CARDAN_ZYX, 1.0, 0.2, -0.3, pa);
    q_from_seq_angles(CARDAN_XYZ, -0.4, 0.9, 2.0, pd);
    fx_setup(f, 2, NULL);
    f->src[0].arg = pa;
    f->src[1].arg = pd;
    node_config_default(&cfg, 8);
    cfg.mode = NODE_MODE_JOINT;
    cfg.outputs = CANP_OUT_JOINT;
    CHECK(fx_start(f, &cfg), "init");
    fx_run_for(f, 30000);
    CHECK(fx_cmd_bytes(f, CANP_CMD_TARE, 1, 0, 0, 0, 0, &a) && a.result == CANP_RES_OK, "TARE");
    size_t from = f->nlog;
    fx_run_for(f, 30000);
    canp_msg m;
    int found = 0;
    for (size_t i = from; i < f->nlog; i++) {
        if (decode_log(&f->log[i], &m) && m.kind == CANP_KIND_JOINT) {
            found = 1;
            CHECK(m.u.angles.phi_cdeg == 0 && m.u.angles.theta_cdeg == 0 &&
                      m.u.angles.psi_cdeg == 0 && !m.u.angles.invalid,
                  "joint after tare %d %d %d", (int)m.u.angles.phi_cdeg, (int)m.u.angles.theta_cdeg,
                  (int)m.u.angles.psi_cdeg);
        }
    }
    CHECK(found, "no JOINT frames");
    /* TARE while a sensor fails: NOT_READY */
    f->src[1].fail_from = f->clk.now_us;
    f->src[1].fail_until = f->clk.now_us + 1000000u;
    fx_run_for(f, 20000);
    CHECK(fx_cmd_bytes(f, CANP_CMD_TARE, 1, 0, 0, 0, 0, &a) && a.result == CANP_RES_NOT_READY,
          "TARE with a failing sensor: %u", a.result);
}

static void test_command_reset_kinds(void)
{
    fixture *f = &fx_storage;
    canp_ack a;
    canp_status_msg s;
    start_default(f, 1, 10);
    /* a malformed command to have a counter to clear */
    CHECK(fx_cmd_bytes(f, 0x42, 1, 0, 0, 0, 0, &a) && a.result == CANP_RES_UNKNOWN, "unknown");
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_SEQ, 1, CARDAN_YZY, 0, 0, 0, &a), "SET_SEQ");
    /* RESET counters */
    CHECK(fx_cmd_bytes(f, CANP_CMD_RESET, 2, 2, 0, 0, 0, &a) && a.result == CANP_RES_OK,
          "RESET counters");
    uint16_t bc = 9;
    node_get_counters(&f->n, NULL, NULL, &bc);
    CHECK(bc == 0, "bad commands after RESET counters: %u", bc);
    /* RESET defaults: XYZ again */
    CHECK(fx_cmd_bytes(f, CANP_CMD_RESET, 3, 1, 0, 0, 0, &a) && a.result == CANP_RES_OK &&
              node_get_config(&f->n)->seq == CARDAN_XYZ,
          "RESET defaults: seq %u", node_get_config(&f->n)->seq);
    CHECK(node_get_config(&f->n)->rate_hz == 100u, "RESET defaults: %u Hz",
          node_get_config(&f->n)->rate_hz);
    /* RESET node: ACK, then BOOT status, sample counter restarts */
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_SEQ, 1, CARDAN_ZYX, 0, 0, 0, &a), "SET_SEQ");
    size_t from = f->nlog;
    CHECK(fx_cmd_bytes(f, CANP_CMD_RESET, 4, 0, 0, 0, 0, &a) && a.result == CANP_RES_OK,
          "RESET node");
    int boot = 0;
    for (size_t i = from; i < f->nlog; i++) {
        canp_msg m;
        if (decode_log(&f->log[i], &m) && m.kind == CANP_KIND_STATUS && m.u.status.page == 0 &&
            m.u.status.state == CANP_STATE_BOOT) {
            boot = 1;
        }
    }
    CHECK(boot, "no BOOT status after RESET node");
    CHECK(node_get_restarts(&f->n) == 1 && node_get_config(&f->n)->seq == CARDAN_XYZ,
          "restarts %u, seq %u (boot configuration)", node_get_restarts(&f->n),
          node_get_config(&f->n)->seq);
    fx_run_for(f, 50000);
    CHECK(last_status(f, from, 0, &s) && s.state == CANP_STATE_RUN, "RUN after restart");
    CHECK(fx_cmd_bytes(f, CANP_CMD_RESET, 4, 3, 0, 0, 0, &a) && a.result == CANP_RES_BAD_ARG,
          "RESET 3: %u", a.result);
}

/* A sensor that goes to 50 Hz: RESET defaults gives the default configuration at the rate the
 * sensor allows (as SET_RATE would), and a STORE of it is used at the next boot. */
static void test_reset_defaults_respects_sensor_rate(void)
{
    fixture *f = &fx_storage;
    node_config cfg;
    canp_ack a;
    fx_setup(f, 1, NULL);
    f->hw.src[0].max_rate_hz = 50;
    node_config_default(&cfg, 12);
    cfg.rate_hz = 50;
    cfg.seq = (uint8_t)CARDAN_ZYX;
    CHECK(fx_start(f, &cfg), "init");
    fx_run_for(f, 50000);
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_RATE, 1, 100, 0, 0, 0, &a) &&
              a.result == CANP_RES_NOT_SUPPORTED,
          "SET_RATE 100 on a 50 Hz sensor: %u", a.result);
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_SEQ, 2, CARDAN_YXZ, 0, 0, 0, &a) && a.result == CANP_RES_OK,
          "SET_SEQ");
    CHECK(fx_cmd_bytes(f, CANP_CMD_RESET, 3, 1, 0, 0, 0, &a) && a.result == CANP_RES_OK,
          "RESET defaults");
    CHECK(node_get_config(&f->n)->rate_hz == 50u && node_get_config(&f->n)->seq == CARDAN_XYZ,
          "after RESET defaults: %u Hz, seq %u", node_get_config(&f->n)->rate_hz,
          node_get_config(&f->n)->seq);
    CHECK(fx_cmd_bytes(f, CANP_CMD_STORE, 4, 0x73, 0x61, 0x76, 0x65, &a) && a.result == CANP_RES_OK,
          "STORE: %u", a.result);
    CHECK(fx_cmd_bytes(f, CANP_CMD_RESET, 5, 0, 0, 0, 0, &a) && a.result == CANP_RES_OK,
          "RESET node");
    CHECK(node_get_config(&f->n)->rate_hz == 50u && node_get_config(&f->n)->seq == CARDAN_XYZ,
          "after reboot: %u Hz, seq %u (the stored record, not the boot configuration)",
          node_get_config(&f->n)->rate_hz, node_get_config(&f->n)->seq);
}

static void test_store_without_storage_and_failing_storage(void)
{
    fixture *f = &fx_storage;
    canp_ack a;
    node_config cfg;
    fx_setup(f, 1, NULL);
    f->hw.has_storage = 0;
    node_config_default(&cfg, 11);
    CHECK(fx_start(f, &cfg), "init");
    CHECK(fx_cmd_bytes(f, CANP_CMD_STORE, 1, 0x73, 0x61, 0x76, 0x65, &a) &&
              a.result == CANP_RES_STORAGE,
          "STORE without storage: %u", a.result);
    /* every storage operation fails (fault injector around the mock) */
    hal_fault fl;
    hal_fault_storage fw;
    hal_storage wrapped;
    fx_setup(f, 1, NULL);
    hal_fault_init(&fl);
    hal_fault_wrap_storage(&fw, &f->hsto, &fl, &wrapped);
    hal_fault_arm(&fl, 0, UINT32_MAX, HAL_ERR_IO);
    f->hw.storage = wrapped;
    CHECK(fx_start(f, &cfg), "init with failing storage");
    fx_run_for(f, 30000);
    CHECK(node_get_state(&f->n) == CANP_STATE_RUN, "runs without readable storage");
    CHECK(fx_cmd_bytes(f, CANP_CMD_STORE, 1, 0x73, 0x61, 0x76, 0x65, &a) &&
              a.result == CANP_RES_STORAGE,
          "STORE on failing storage: %u", a.result);
    /* a torn write is reported and the node boots without the half record */
    fx_setup(f, 1, NULL);
    CHECK(fx_start(f, &cfg), "init");
    hal_mock_storage_tear_next_write(&f->sto, 10);
    CHECK(fx_cmd_bytes(f, CANP_CMD_STORE, 1, 0x73, 0x61, 0x76, 0x65, &a) &&
              a.result == CANP_RES_STORAGE,
          "torn STORE: %u", a.result);
}

static void test_stored_configuration_restored_at_boot(void)
{
    fixture *f = &fx_storage;
    canp_ack a;
    node_config cfg;
    start_default(f, 2, 12);
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_SEQ, 1, CARDAN_YXY, 0, 0, 0, &a), "seq");
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_RATE, 1, 50, 0, 0, 0, &a), "rate");
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_MODE, 1, 1, 1, 0, 0, &a), "mode");
    CHECK(fx_cmd_bytes(f, CANP_CMD_STORE, 1, 0x73, 0x61, 0x76, 0x65, &a) && a.result == CANP_RES_OK,
          "STORE");
    hal_mock_storage sto = f->sto;
    node_config_default(&cfg, 12);
    CHECK(node_load_config(&f->hsto, &cfg) == NODE_OK && cfg.seq == CARDAN_YXY &&
              cfg.rate_hz == 50 && cfg.mode == 1 && cfg.path == 1,
          "node_load_config: seq %u rate %u mode %u path %u", cfg.seq, cfg.rate_hz, cfg.mode,
          cfg.path);
    /* reboot with two sensors: the stored configuration wins over the boot defaults */
    fx_setup(f, 2, NULL);
    f->sto = sto;
    node_config_default(&cfg, 12);
    CHECK(fx_start(f, &cfg), "reboot");
    const node_config *c = node_get_config(&f->n);
    CHECK(c->seq == CARDAN_YXY && c->rate_hz == 50 && c->mode == 1 && c->path == 1 &&
              c->node_id == 12,
          "restored: seq %u rate %u mode %u path %u id %u", c->seq, c->rate_hz, c->mode, c->path,
          c->node_id);
    /* reboot with one sensor: the stored joint configuration does not fit, defaults */
    fx_setup(f, 1, NULL);
    f->sto = sto;
    CHECK(fx_start(f, &cfg), "reboot, one sensor");
    CHECK(node_get_config(&f->n)->mode == 0 && node_get_config(&f->n)->seq == 0,
          "one sensor: mode %u", node_get_config(&f->n)->mode);
    hal_mock_storage empty;
    hal_storage he;
    hal_mock_storage_init(&empty, &he);
    CHECK(node_load_config(&he, &cfg) == NODE_ERR_NOT_FOUND, "empty storage");
    CHECK(node_load_config(NULL, &cfg) == NODE_ERR_ARG, "NULL storage");
    /* records with a value out of range are corrupt (each field on its own; the record of a
     * valid configuration first, from the storage written above) */
    uint8_t good[NODE_RECORD_LEN];
    size_t len = 0;
    CHECK(hal_storage_read(&f->hsto, NODE_STORAGE_KEY, good, sizeof(good), &len) == HAL_OK &&
              len == NODE_RECORD_LEN,
          "stored record");
    static const struct {
        uint8_t at, value;
        const char *what;
    } bad[] = {{0, 99, "version"},   {1, 12, "seq 12"},      {1, 200, "seq 200"},
               {2, 0, "rate 0"},     {3, 0x10, "rate 4146"}, {4, 2, "mode 2"},
               {6, 0x80, "outputs"}, {7, 2, "tare byte 2"}};
    for (size_t k = 0; k < TEST_COUNT(bad); k++) {
        uint8_t rec[NODE_RECORD_LEN];
        memcpy(rec, good, sizeof(rec));
        rec[bad[k].at] = bad[k].value;
        if (bad[k].at == 2) {
            rec[3] = 0; /* rate 0 */
        }
        CHECK(hal_storage_write(&f->hsto, NODE_STORAGE_KEY, rec, sizeof(rec)) == HAL_OK, "write");
        node_config_default(&cfg, 12);
        CHECK(node_load_config(&f->hsto, &cfg) == NODE_ERR_CORRUPT, "record with %s accepted",
              bad[k].what);
    }
}

static void test_malformed_commands_counted_never_stop_the_node(void)
{
    fixture *f = &fx_storage;
    canp_ack a;
    canp_status_msg s;
    start_default(f, 1, 13);
    hal_can_frame hf;
    const uint8_t ok8[8] = {CANP_CMD_IDENTIFY, 1, 0, 0, 0, 0, 0, 0};
    uint32_t expect = 0;
    /* short frame */
    cmd_frame(&hf, 13, ok8);
    hf.len = 5;
    CHECK(fx_command(f, &hf, &a) && a.result == CANP_RES_BAD_LENGTH && a.code == CANP_CMD_IDENTIFY,
          "DLC 5: %u", a.result);
    expect++;
    /* empty frame: code 0 */
    hf.len = 0;
    CHECK(fx_command(f, &hf, &a) && a.result == CANP_RES_BAD_LENGTH && a.code == 0,
          "DLC 0: %u code %u", a.result, a.code);
    expect++;
    /* remote frame */
    cmd_frame(&hf, 13, ok8);
    hf.flags = HAL_CAN_FLAG_RTR;
    hf.len = 8;
    memset(hf.data, 0, 8);
    CHECK(fx_command(f, &hf, &a) && a.result == CANP_RES_BAD_FORMAT, "RTR: %u", a.result);
    expect++;
    /* unknown code, bad argument, reserved byte not zero */
    CHECK(fx_cmd_bytes(f, 0x77, 2, 0, 0, 0, 0, &a) && a.result == CANP_RES_UNKNOWN, "unknown");
    expect++;
    CHECK(fx_cmd_bytes(f, CANP_CMD_TARE, 2, 7, 0, 0, 0, &a) && a.result == CANP_RES_BAD_ARG,
          "TARE 7");
    expect++;
    CHECK(fx_cmd_bytes(f, CANP_CMD_IDENTIFY, 2, 0, 0, 1, 0, &a) && a.result == CANP_RES_BAD_ARG,
          "reserved byte");
    expect++;
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_RATE, 2, 0, 0, 0, 0, &a) && a.result == CANP_RES_BAD_ARG,
          "rate 0");
    expect++;
    /* a flood of 200 garbage commands: each answered and counted, data keeps flowing */
    size_t from = f->nlog;
    for (int i = 0; i < 200; i++) {
        const uint8_t g[8] = {
            (uint8_t)(0xA0 + i % 16), (uint8_t)i, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
        cmd_frame(&hf, 13, g);
        CHECK(hal_mock_can_inject(&f->can, &hf, f->clk.now_us + (uint64_t)(i % 32) * 500u) ==
                  HAL_OK,
              "inject %d", i);
        expect++;
        if (i % 32 == 31) {
            fx_run_for(f, 16000);
        }
    }
    fx_run_for(f, 300000);
    /* not for us, not protocol: ignored, not counted */
    const uint8_t other[8] = {CANP_CMD_IDENTIFY, 1, 0, 0, 0, 0, 0, 0};
    cmd_frame(&hf, 14, other);
    CHECK(!fx_command(f, &hf, &a), "a command for node 14 was answered");
    hf.id = 0x123;
    CHECK(!fx_command(f, &hf, &a), "a foreign frame was answered");
    hf.id = CANP_FC_CMD + 13;
    hf.flags = HAL_CAN_FLAG_EXT;
    CHECK(!fx_command(f, &hf, &a), "an extended frame was answered");
    fx_run_for(f, 300000);
    CHECK(last_status(f, from, 2, &s) && s.bad_commands == expect,
          "STATUS page 2 BadCommands %u, want %u", s.bad_commands, expect);
    uint32_t data = 0, acks = 0;
    for (size_t i = from; i < f->nlog; i++) {
        data += f->log[i].id == CANP_FC_ANGLES + 13u;
        acks += f->log[i].id == CANP_FC_ACK + 13u;
    }
    CHECK(data >= 60 && acks == 200, "data frames %u, ACKs %u during the flood", data, acks);
    CHECK(node_get_state(&f->n) == CANP_STATE_RUN && node_get_restarts(&f->n) == 0, "node state %u",
          node_get_state(&f->n));
}

/* ---- faults ---- */

typedef struct {
    uint32_t valid, invalid, invalid_ok; /* invalid_ok: invalid with all fields -32768 */
    uint32_t fault_status, run_status;
} frame_census;

static void census(const fixture *f, size_t from, size_t to, uint8_t node_id, frame_census *c)
{
    memset(c, 0, sizeof(*c));
    for (size_t i = from; i < to && i < f->nlog; i++) {
        canp_msg m;
        if (!decode_log(&f->log[i], &m) || m.node_id != node_id) {
            continue;
        }
        if (m.kind == CANP_KIND_ANGLES) {
            if (m.u.angles.invalid) {
                c->invalid++;
                c->invalid_ok += m.u.angles.phi_cdeg == CANP_CDEG_NA &&
                                 m.u.angles.theta_cdeg == CANP_CDEG_NA &&
                                 m.u.angles.psi_cdeg == CANP_CDEG_NA;
            } else {
                c->valid++;
            }
        } else if (m.kind == CANP_KIND_STATUS && m.u.status.page == 0) {
            c->fault_status += m.u.status.state == CANP_STATE_FAULT;
            c->run_status += m.u.status.state == CANP_STATE_RUN;
        }
    }
}

static size_t log_index_at(const fixture *f, uint64_t t)
{
    size_t i = 0;
    while (i < f->nlog && f->log[i].timestamp_us < t) {
        i++;
    }
    return i;
}

/* A source that delivers a quaternion far from unit norm (|q|^2 outside [0.5, 2]: a corrupted
 * read): published invalid, counted as bad data; just inside the band it is used. */
static void test_fault_off_norm_quaternion(void)
{
    static const double bad[4] = {0.6, 0.0, 0.0, 0.0};   /* |q|^2 0.36 */
    static const double ok[4] = {0.8, 0.0, 0.6, 0.0};    /* |q|^2 1.00 */
    static const double edge[4] = {0.75, 0.0, 0.0, 0.0}; /* |q|^2 0.5625, inside the band */
    const double *const qs[3] = {bad, ok, edge};
    for (int k = 0; k < 3; k++) {
        fixture *f = &fx_storage;
        node_config cfg;
        frame_census c;
        uint16_t se = 0;
        fx_setup(f, 1, NULL);
        f->src[0].motion = motion_static;
        f->src[0].arg = qs[k];
        node_config_default(&cfg, 13);
        CHECK(fx_start(f, &cfg), "init");
        fx_run_for(f, 500000u);
        census(f, 0, f->nlog, 13, &c);
        node_get_counters(&f->n, &se, NULL, NULL);
        if (k == 0) {
            CHECK(c.valid == 0 && c.invalid >= 49 && c.invalid == c.invalid_ok && se >= 49,
                  "|q|^2 0.36: %u valid, %u invalid, sensor errors %u", c.valid, c.invalid, se);
        } else {
            CHECK(c.valid >= 49 && c.invalid == 0 && se == 0,
                  "|q|^2 %.2f: %u valid, %u invalid, sensor errors %u",
                  qs[k][0] * qs[k][0] + qs[k][2] * qs[k][2], c.valid, c.invalid, se);
        }
    }
}

static void test_fault_sensor_nacks_mid_stream(void)
{
    fixture *f = &fx_storage;
    frame_census c;
    canp_status_msg s;
    start_default(f, 1, 20);
    const uint64_t t1 = f->clk.now_us + 100000u, t2 = t1 + 500000u;
    f->src[0].fail_from = t1;
    f->src[0].fail_until = t2;
    fx_run_until(f, t2 + 500000u);
    census(f, log_index_at(f, t1), log_index_at(f, t2), 20, &c);
    CHECK(c.valid == 0 && c.invalid == 50 && c.invalid_ok == 50,
          "while failing: %u valid, %u invalid (%u with N/A fields)", c.valid, c.invalid,
          c.invalid_ok);
    CHECK(c.fault_status >= 1, "no FAULT status while failing");
    census(f, log_index_at(f, t2 + 10000u), f->nlog, 20, &c);
    CHECK(c.invalid == 0 && c.valid >= 45 && c.run_status >= 1,
          "after recovery: %u valid, %u invalid, RUN %u", c.valid, c.invalid, c.run_status);
    CHECK(f->src[0].inits > 1, "the source was re-initialised (%u inits)", f->src[0].inits);
    CHECK(last_status(f, 0, 2, &s) && s.sensor_errors >= 3, "SensorErrors %u", s.sensor_errors);
    CHECK(node_get_restarts(&f->n) == 0, "no restart");
    /* quaternion frames are invalid too during the fault */
    uint32_t qi = 0;
    for (size_t i = log_index_at(f, t1); i < log_index_at(f, t2); i++) {
        canp_msg m;
        qi += decode_log(&f->log[i], &m) && m.kind == CANP_KIND_QUAT && m.u.quat.invalid;
    }
    CHECK(qi == 50, "%u invalid QUAT frames", qi);
}

static void test_fault_sensor_reset_and_stuck(void)
{
    fixture *f = &fx_storage;
    frame_census c;
    start_default(f, 1, 21);
    const uint64_t t1 = f->clk.now_us + 100000u;
    f->src[0].reset_at = t1; /* NOT_READY from now on until the node re-inits it */
    fx_run_until(f, t1 + NODE_FRESH_TIMEOUT_US + 1500000u);
    const size_t i1 = log_index_at(f, t1);
    census(f, i1, log_index_at(f, t1 + NODE_FRESH_TIMEOUT_US), 21, &c);
    CHECK(c.valid == 0 && c.invalid >= 49, "after the reset: %u valid, %u invalid", c.valid,
          c.invalid);
    census(f, log_index_at(f, t1 + NODE_FRESH_TIMEOUT_US + 20000u), f->nlog, 21, &c);
    CHECK(c.valid >= 140 && c.invalid == 0, "after re-init: %u valid, %u invalid", c.valid,
          c.invalid);
    /* STALE data and a zero quaternion are never published as fresh */
    const uint64_t t2 = f->clk.now_us + 50000u;
    f->src[0].stale_from = t2;
    f->src[0].stale_until = t2 + 100000u;
    f->src[0].zero_from = t2 + 200000u;
    f->src[0].zero_until = t2 + 250000u;
    fx_run_until(f, t2 + 600000u);
    census(f, log_index_at(f, t2), log_index_at(f, t2 + 100000u), 21, &c);
    CHECK(c.valid == 0 && c.invalid == 10, "stale: %u valid %u invalid", c.valid, c.invalid);
    census(f, log_index_at(f, t2 + 200000u), log_index_at(f, t2 + 250000u), 21, &c);
    CHECK(c.valid == 0 && c.invalid == 5, "zero q: %u valid %u invalid", c.valid, c.invalid);
    census(f, log_index_at(f, t2 + 300000u), f->nlog, 21, &c);
    CHECK(c.valid >= 29 && c.invalid == 0, "after: %u valid %u invalid", c.valid, c.invalid);
}

static void test_fault_sensor_absent_at_boot(void)
{
    fixture *f = &fx_storage;
    node_config cfg;
    frame_census c;
    fx_setup(f, 1, NULL);
    const uint64_t t0 = f->clk.now_us;
    f->src[0].absent_until = t0 + 1000000u;
    node_config_default(&cfg, 22);
    CHECK(fx_start(f, &cfg), "init with an absent sensor");
    CHECK(node_get_state(&f->n) == CANP_STATE_FAULT, "state %u", node_get_state(&f->n));
    fx_run_until(f, t0 + 2000000u);
    census(f, 0, log_index_at(f, t0 + 1000000u), 22, &c);
    CHECK(c.valid == 0 && c.invalid == 100 && c.fault_status >= 1,
          "absent: %u valid %u invalid, FAULT %u", c.valid, c.invalid, c.fault_status);
    CHECK(f->src[0].inits >= 4 && f->src[0].inits <= 6, "%u init attempts in 1 s (every 250 ms)",
          f->src[0].inits);
    census(f, log_index_at(f, t0 + 1250001u), f->nlog, 22, &c);
    CHECK(c.valid >= 70 && c.invalid == 0 && c.run_status >= 1, "present: %u valid %u invalid",
          c.valid, c.invalid);
    /* joint mode with the distal sensor absent: ANGLES valid, JOINT invalid, FAULT */
    fx_setup(f, 2, NULL);
    f->src[1].absent_until = UINT64_MAX;
    node_config_default(&cfg, 23);
    cfg.mode = NODE_MODE_JOINT;
    cfg.outputs = CANP_OUT_ALL;
    CHECK(fx_start(f, &cfg), "init joint");
    fx_run_for(f, 200000);
    uint32_t jv = 0, ji = 0;
    for (size_t i = 0; i < f->nlog; i++) {
        canp_msg m;
        if (decode_log(&f->log[i], &m) && m.kind == CANP_KIND_JOINT) {
            ji += m.u.angles.invalid;
            jv += !m.u.angles.invalid;
        }
    }
    census(f, 0, f->nlog, 23, &c);
    CHECK(jv == 0 && ji == 20 && c.valid == 20 && node_get_state(&f->n) == CANP_STATE_FAULT,
          "distal absent: JOINT %u valid %u invalid, ANGLES %u valid, state %u", jv, ji, c.valid,
          node_get_state(&f->n));
}

static void test_fault_can_tx_full(void)
{
    fixture *f = &fx_storage;
    canp_status_msg s;
    start_default(f, 1, 24);
    const size_t from = f->nlog;
    fx_run_for(f, 100000);
    /* the next 20 sends fail: the ANGLES frames of 10 samples among them */
    hal_mock_can_fail_tx_full(&f->can, 20);
    fx_run_for(f, 1000000);
    CHECK(last_status(f, from, 2, &s) && s.tx_errors == 20, "TxErrors %u, want 20", s.tx_errors);
    /* the consumer sees the gap as lost frames through the alive counter */
    canp_rx_node rx;
    canp_rx_init(&rx, 24);
    uint32_t lost = 0, ok = 0;
    for (size_t i = from; i < f->nlog; i++) {
        if (f->log[i].id != CANP_FC_ANGLES + 24u) {
            continue;
        }
        canp_frame cf;
        uint8_t l = 0;
        memset(&cf, 0, sizeof(cf));
        cf.id = f->log[i].id;
        cf.len = 8;
        memcpy(cf.data, f->log[i].data, 8);
        canp_rx_result r = canp_rx_check(&rx, &cf, &l);
        lost += l;
        ok += r == CANP_RX_OK || r == CANP_RX_FIRST;
    }
    CHECK(lost == 10 && ok >= 90, "consumer: %u lost, %u ok", lost, ok);
    CHECK(node_get_state(&f->n) == CANP_STATE_RUN, "state %u", node_get_state(&f->n));
}

static void test_fault_can_bus_off_and_recovery(void)
{
    fixture *f = &fx_storage;
    canp_status_msg s;
    start_default(f, 1, 25);
    f->can.recovery_us = 1000;
    hal_mock_can_fail_recover(&f->can, 3);
    hal_mock_can_set_state(&f->can, HAL_CAN_BUS_OFF, 256, 0);
    const uint64_t t1 = f->clk.now_us;
    const size_t from = f->nlog;
    fx_run_for(f, 1000000);
    CHECK(f->can.recoveries == 1, "%u recoveries", f->can.recoveries);
    /* first data frame after the bus-off */
    uint64_t back = 0;
    for (size_t i = from; i < f->nlog; i++) {
        if (f->log[i].id == CANP_FC_ANGLES + 25u) {
            back = f->log[i].timestamp_us;
            break;
        }
    }
    CHECK(back > t1 && back - t1 <= 4u * NODE_BUSOFF_RETRY_US + 20000u,
          "data resumed %lld us after bus-off", (long long)(back - t1));
    CHECK(last_status(f, from, 2, &s) && s.tx_errors > 0, "TxErrors %u", s.tx_errors);
    uint32_t data = 0;
    for (size_t i = from; i < f->nlog; i++) {
        data += f->log[i].id == CANP_FC_ANGLES + 25u;
    }
    CHECK(data >= 60, "%u data frames after recovery", data);
    test_figure("bus-off", "data resumed %.1f ms after bus-off with 3 failed recoveries",
                (double)(back - t1) * 1e-3);
}

static void test_fd_frames_and_api_errors(void)
{
    fixture *f = &fx_storage;
    node_config cfg;
    fx_setup(f, 1, NULL);
    node_config_default(&cfg, 30);
    cfg.fd = 1;
    CHECK(fx_start(f, &cfg), "init fd");
    fx_run_for(f, 30000);
    uint32_t fd = 0, data = 0;
    for (size_t i = 0; i < f->nlog; i++) {
        canp_msg m;
        if (decode_log(&f->log[i], &m) && m.kind == CANP_KIND_ANGLES) {
            data++;
            fd += (f->log[i].flags & HAL_CAN_FLAG_FD) != 0;
        }
    }
    CHECK(data == 3 && fd == 3, "%u FD of %u data frames", fd, data);
    /* argument checks */
    node_config bad = cfg;
    bad.node_id = 0;
    CHECK(node_init(&f->n, &f->hw, &bad, 0) == NODE_ERR_ARG, "node id 0");
    bad = cfg;
    bad.rate_hz = 1001;
    CHECK(node_init(&f->n, &f->hw, &bad, 0) == NODE_ERR_ARG, "rate 1001");
    bad = cfg;
    bad.mode = NODE_MODE_JOINT;
    CHECK(node_init(&f->n, &f->hw, &bad, 0) == NODE_ERR_ARG, "joint with one source");
    bad = cfg;
    bad.seq = 12;
    CHECK(node_init(&f->n, &f->hw, &bad, 0) == NODE_ERR_ARG, "seq 12");
    CHECK(node_init(NULL, &f->hw, &cfg, 0) == NODE_ERR_ARG, "NULL node");
    node_hw hw = f->hw;
    hw.nsrc = 0;
    CHECK(node_init(&f->n, &hw, &cfg, 0) == NODE_ERR_ARG, "no source");
    CHECK(node_config_check(NULL, 1, 100) == NODE_ERR_ARG, "NULL cfg");
    CHECK(node_get_output(NULL) == NULL && node_get_config(NULL) == NULL, "NULL getters");
}

/* Data-ready pacing: samples at the edges, stamped with the edge times; no edge -> invalid. */
static void test_drdy_edges_pace_and_stamp_samples(void)
{
    fixture *f = &fx_storage;
    node_config cfg;
    hal_mock_gpio g;
    hal_gpio hg;
    fx_setup(f, 1, NULL);
    hal_mock_gpio_init(&g, &f->clk, 4, &hg);
    f->hw.has_drdy = 1;
    f->hw.drdy = hg;
    f->hw.drdy_line = 2;
    node_config_default(&cfg, 31);
    const uint64_t t0 = f->clk.now_us;
    /* edges every 9000 us (a sensor slightly faster than the 100 Hz setting), 20 edges */
    for (int i = 1; i <= 20; i++) {
        hal_mock_gpio_inject_edge(&g, 2, HAL_EDGE_RISING, t0 + (uint64_t)i * 9000u);
        hal_mock_gpio_inject_edge(&g, 2, HAL_EDGE_FALLING, t0 + (uint64_t)i * 9000u + 100u);
    }
    CHECK(fx_start(f, &cfg), "init drdy");
    fx_run_until(f, t0 + 180000u + 1u);
    uint32_t n = 0, bad = 0;
    canp_status_msg s;
    for (size_t i = 0; i < f->nlog; i++) {
        canp_msg m;
        if (decode_log(&f->log[i], &m) && m.kind == CANP_KIND_ANGLES) {
            n++;
            bad += m.u.angles.invalid || f->log[i].timestamp_us != t0 + n * 9000u;
        }
    }
    CHECK(n == 20 && bad == 0, "%u samples at the edges, %u off", n, bad);
    CHECK(last_status(f, 0, 1, &s), "page 1");
    /* page 1 pairs the latest sample's counter with its edge time (protocol.md 5): the
     * consumer's time reference */
    {
        size_t j = f->nlog;
        uint32_t before = 0;
        uint64_t t_last = 0;
        uint8_t alive_last = 0xFF;
        canp_msg m;
        while (j > 0 && !(decode_log(&f->log[j - 1], &m) && m.kind == CANP_KIND_STATUS &&
                          m.u.status.page == 1)) {
            j--;
        }
        for (size_t i = 0; i + 1 < j; i++) {
            if (decode_log(&f->log[i], &m) && m.kind == CANP_KIND_ANGLES) {
                before++;
                t_last = f->log[i].timestamp_us;
                alive_last = m.u.angles.alive;
            }
        }
        CHECK(j > 0 && before > 0 && s.sample == before - 1u && s.time_us == (uint32_t)t_last &&
                  canp_alive_of_sample(s.sample) == alive_last,
              "page 1: sample %u time %lu, want %u at %llu", s.sample, (unsigned long)s.time_us,
              before - 1u, (unsigned long long)t_last);
    }
    /* edges stop: after 3 periods an invalid sample, every 3 periods */
    fx_run_for(f, 100000);
    frame_census c;
    census(f, log_index_at(f, t0 + 180001u), log_index_at(f, t0 + 280001u), 31, &c);
    CHECK(c.valid == 0 && c.invalid == 3, "without edges: %u valid %u invalid", c.valid, c.invalid);
    /* the sensor still answers, but without edges that is no sample: FAULT, not RUN */
    CHECK(last_status(f, log_index_at(f, t0 + 180001u), 0, &s) && s.state == CANP_STATE_FAULT,
          "state without edges: %u", s.state);
    /* no edge for NODE_FRESH_TIMEOUT_US: the sensor is initialised again (it may have lost
     * its data-ready configuration) */
    const uint32_t inits = f->src[0].inits;
    fx_run_for(f, NODE_FRESH_TIMEOUT_US + 100000u);
    CHECK(f->src[0].inits > inits, "no re-init without edges: %u inits", f->src[0].inits);
    /* edges again: valid samples and RUN */
    const uint64_t t1 = f->clk.now_us;
    for (int i = 1; i <= 10; i++) {
        hal_mock_gpio_inject_edge(&g, 2, HAL_EDGE_RISING, t1 + (uint64_t)i * 10000u);
    }
    const size_t from = f->nlog;
    fx_run_for(f, 100000u);
    int run_seen = 0;
    uint32_t valid = 0;
    for (size_t i = from; i < f->nlog; i++) {
        canp_msg m;
        if (!decode_log(&f->log[i], &m) || f->log[i].timestamp_us > t1 + 100000u) {
            continue;
        }
        valid += m.kind == CANP_KIND_ANGLES && !m.u.angles.invalid;
        run_seen |= m.kind == CANP_KIND_STATUS && m.u.status.page == 0 &&
                    m.u.status.state == CANP_STATE_RUN;
    }
    CHECK(valid == 10u && run_seen, "edges back: %u valid samples, RUN %d", valid, run_seen);
}

/* ---- the whole loop with the BNO055 driver and its register model ---- */

/* A motion for the model: one of the motions above with its argument. */
typedef struct {
    motion_fn fn;
    const void *arg;
} model_motion;

static void model_motion_cb(void *user, uint64_t t_us, double q[4])
{
    const model_motion *mm = user;
    mm->fn(mm->arg, (double)t_us * 1e-6, q);
}

typedef struct {
    hal_mock_clock clk;
    hal_mock_i2c bus;
    hal_mock_can can;
    hal_mock_storage sto;
    hal_clock hclk;
    hal_i2c hi2c;
    hal_can hcan;
    hal_storage hsto;
    bno055_model m[2];
    model_motion mm[2];
    node_bno055 bs[2];
    node_hw hw;
    node n;
    hal_can_frame log[MAX_LOG];
    uint64_t tk[MAX_LOG][2]; /* the model samples (motion times) behind each captured frame */
    size_t nlog;
    uint32_t steps;
} bfixture;

static bfixture bfx_storage;

static void bfx_setup(bfixture *b, uint8_t nsrc, motion_fn m0, const void *a0, motion_fn m1,
                      const void *a1)
{
    memset(b, 0, sizeof(*b));
    hal_mock_clock_init(&b->clk, 0, &b->hclk);
    hal_mock_i2c_init(&b->bus, &b->clk, &b->hi2c);
    hal_mock_can_init(&b->can, &b->clk, 1, &b->hcan);
    hal_mock_storage_init(&b->sto, &b->hsto);
    b->mm[0].fn = m0;
    b->mm[0].arg = a0;
    b->mm[1].fn = m1;
    b->mm[1].arg = a1;
    b->hw.clock = b->hclk;
    b->hw.can = b->hcan;
    b->hw.has_storage = 1;
    b->hw.storage = b->hsto;
    b->hw.nsrc = nsrc;
    for (uint8_t i = 0; i < nsrc; i++) {
        bno055_config bc = bno055_config_default;
        bc.addr7 = (uint8_t)(0x28 + i);
        CHECK(bno055_model_init(&b->m[i], &b->bus, bc.addr7, model_motion_cb, &b->mm[i]) == HAL_OK,
              "model %u", i);
        CHECK(node_bno055_setup(&b->bs[i], &bc, &b->hi2c, NULL, &b->hclk, &b->hw.src[i]) == HAL_OK,
              "source %u", i);
    }
}

static void bfx_collect(bfixture *b)
{
    for (size_t i = 0; i < b->can.ntx && b->nlog < MAX_LOG; i++) {
        b->log[b->nlog] = b->can.tx[i];
        for (int j = 0; j < 2; j++) {
            b->tk[b->nlog][j] = b->m[j].snap_has_sample ? b->m[j].snap_sample_us : UINT64_MAX;
        }
        b->nlog++;
    }
    CHECK(b->can.tx_total == b->can.ntx, "capture overflow");
    hal_mock_can_tx_clear(&b->can);
}

static void bfx_run_until(bfixture *b, uint64_t t_end)
{
    uint32_t spins = 0;
    while (b->clk.now_us < t_end) {
        uint64_t next = node_step(&b->n, b->clk.now_us);
        b->steps++;
        bfx_collect(b);
        if (next <= b->clk.now_us) {
            if (++spins > 1000u) {
                CHECK(0, "no progress");
                return;
            }
            continue;
        }
        spins = 0;
        hal_clock_wait_until_us(&b->hclk, next < t_end ? next : t_end);
    }
}

typedef struct {
    double max_rot, max_theta, min_c;
    uint32_t valid, invalid, leading_invalid, locks;
} bloop_stats;

/* As check_loop, against the model's sample times; invalid frames before the first valid one
 * (boot, fusion warm-up) are counted apart. */
static void bcheck_loop(const bfixture *b, canp_kind kind, cardan_seq seq, int joint,
                        bloop_stats *st)
{
    cardan_tracker tr;
    int32_t cont[3] = {0, 0, 0};
    int started = 0;
    const double bq = (joint ? 2 : 1) * Q14_ROT + FLOAT_EPS;
    const double bound_rot = bq + 3 * OUT_Q, bound_theta = bq + OUT_Q;
    memset(st, 0, sizeof(*st));
    st->min_c = 1.0;
    cardan_tracker_init(&tr, seq);
    for (size_t i = 0; i < b->nlog; i++) {
        canp_msg m;
        if (!decode_log(&b->log[i], &m) || m.kind != kind) {
            continue;
        }
        const canp_angles *a = &m.u.angles;
        if (a->invalid) {
            if (started) {
                st->invalid++;
            } else {
                st->leading_invalid++;
            }
            continue;
        }
        double q[4], t_true[9], t_pub[9];
        CHECK(b->tk[i][0] != UINT64_MAX && (!joint || b->tk[i][1] != UINT64_MAX),
              "no model sample behind a valid frame");
        if (joint) {
            double p[4], d[4], pc[4];
            b->mm[0].fn(b->mm[0].arg, (double)b->tk[i][0] * 1e-6, p);
            b->mm[1].fn(b->mm[1].arg, (double)b->tk[i][1] * 1e-6, d);
            qconj(p, pc);
            test_quat_mul(pc, d, q);
        } else {
            b->mm[0].fn(b->mm[0].arg, (double)b->tk[i][0] * 1e-6, q);
        }
        ref_matrix(q, t_true);
        cardan_angles ref;
        CHECK(cardan_tracker_update(&tr, t_true, &ref) == CARDAN_OK, "ref tracker");
        const int16_t w[3] = {(int16_t)a->phi_cdeg, (int16_t)a->theta_cdeg, (int16_t)a->psi_cdeg};
        const double r[3] = {ref.phi, ref.theta, ref.psi};
        for (int j = 0; j < 3; j++) {
            cont[j] = started ? canp_cdeg_unwrap(cont[j], w[j])
                              : canp_cdeg_unwrap((int32_t)lround(r[j] * 18000.0 / M_PI), w[j]);
        }
        started = 1;
        st->valid++;
        st->locks += a->lock != 0;
        CHECK(cardan_matrix_from_angles(seq, cdeg_rad(w[0]), cdeg_rad(w[1]), cdeg_rad(w[2]),
                                        t_pub) == CARDAN_OK,
              "matrix");
        const double dr = rot_dist(t_pub, t_true);
        st->max_rot = dr > st->max_rot ? dr : st->max_rot;
        CHECK(dr <= bound_rot, "t=%.3f rotation error %.3g > %.3g", (double)b->tk[i][0] * 1e-6, dr,
              bound_rot);
        const double dth = fabs(cdeg_rad(cont[1]) - ref.theta);
        st->max_theta = dth > st->max_theta ? dth : st->max_theta;
        CHECK(dth <= bound_theta, "t=%.3f theta %.5f vs %.5f", (double)b->tk[i][0] * 1e-6,
              cdeg_rad(cont[1]), ref.theta);
        const double c = cardan_seq_is_euler(seq) ? fabs(sin(ref.theta)) : fabs(cos(ref.theta));
        st->min_c = c < st->min_c ? c : st->min_c;
        if (c >= 0.05) {
            const double bpp = bq / c + OUT_Q;
            CHECK(fabs(cdeg_rad(cont[0]) - ref.phi) <= bpp &&
                      fabs(cdeg_rad(cont[2]) - ref.psi) <= bpp,
                  "t=%.3f phi %.5f vs %.5f psi %.5f vs %.5f", (double)b->tk[i][0] * 1e-6,
                  cdeg_rad(cont[0]), ref.phi, cdeg_rad(cont[2]), ref.psi);
        }
    }
}

static gimbal_motion bgm[2];

static void run_bno055(cardan_seq seq, uint8_t path, uint8_t joint, double turns)
{
    bfixture *b = &bfx_storage;
    node_config cfg;
    bgm[0].seq = seq;
    bgm[0].turns = turns;
    bgm[0].dur = 4.0;
    bgm[0].offset = 0.1;
    if (joint) {
        bfx_setup(b, 2, motion_tumble, tumble_off, motion_distal, &bgm[0]);
    } else {
        bfx_setup(b, 1, motion_gimbal, &bgm[0], NULL, NULL);
    }
    node_config_default(&cfg, 40);
    cfg.seq = (uint8_t)seq;
    cfg.path = path;
    if (joint) {
        cfg.mode = NODE_MODE_JOINT;
        cfg.outputs = CANP_OUT_ALL;
    }
    if (!NODE_HAS_FLOAT && path == NODE_PATH_FLOAT) {
        CHECK(node_init(&b->n, &b->hw, &cfg, 0) == NODE_ERR_ARG,
              "fixed-only build: node_init accepts the float path");
        return;
    }
    CHECK(node_init(&b->n, &b->hw, &cfg, 0) == NODE_OK, "node_init");
    const uint64_t t_ready = b->clk.now_us;
    bfx_collect(b);
    bfx_run_until(b, 5000000u);
    bloop_stats st;
    bcheck_loop(b, joint ? CANP_KIND_JOINT : CANP_KIND_ANGLES, seq, joint, &st);
    CHECK(st.invalid == 0, "%u invalid frames after the first valid one", st.invalid);
    /* init blocks for the chip's boot (about 1.1 s per sensor): the rest of 5 s is sampled */
    CHECK(st.valid >= (joint ? 300u : 380u), "%u valid samples", st.valid);
    CHECK(st.min_c < 0.02, "closest approach to the lock: c = %.3g", st.min_c);
    CHECK(st.leading_invalid <= 3, "%u invalid samples at start (fusion warm-up)",
          st.leading_invalid);
    test_figure(joint ? "bno055 joint" : "bno055 segment",
                "%s %s%s: rotation err max %.3g rad (bound %.3g), theta %.3g; %u valid, %u at "
                "start invalid (init took %.0f ms of virtual time), closest to lock c = %.2g",
                cardan_seq_name(seq), path ? "fixed" : "float", turns != 0.0 ? " multi-turn" : "",
                st.max_rot, (joint ? 2 : 1) * Q14_ROT + FLOAT_EPS + 3 * OUT_Q, st.max_theta,
                st.valid, st.leading_invalid, (double)t_ready * 1e-3, st.min_c);
}

static void test_bno055_segment_whole_loop(void)
{
    for (size_t i = 0; i < TEST_COUNT(loop_seqs); i++) {
        run_bno055(loop_seqs[i], (uint8_t)(i % 2), 0, 0.0);
    }
    run_bno055(CARDAN_XYZ, NODE_PATH_FLOAT, 0, 3.0);
    run_bno055(CARDAN_ZXZ, NODE_PATH_FIXED, 0, -3.0);
}

static void test_bno055_joint_whole_loop(void)
{
    run_bno055(CARDAN_XYZ, NODE_PATH_FLOAT, 1, 0.0);
    run_bno055(CARDAN_ZYX, NODE_PATH_FIXED, 1, 2.0);
    run_bno055(CARDAN_ZXZ, NODE_PATH_FLOAT, 1, 0.0);
}

/* Virtual time one sample takes on the bus (clock stretching 500 us per transaction). */
static void test_bno055_loop_timing(void)
{
    bfixture *b = &bfx_storage;
    node_config cfg;
    bfx_setup(b, 1, motion_tumble, tumble_off, NULL, NULL);
    node_config_default(&cfg, 41);
    cfg.rate_hz = 200;
    CHECK(node_init(&b->n, &b->hw, &cfg, 0) == NODE_OK, "init");
    bfx_collect(b);
    uint64_t busy = 0, worst = 0, t_first = 0;
    uint32_t samples = 0, off = 0;
    const uint64_t t_end = b->clk.now_us + 2000000u;
    while (b->clk.now_us < t_end) {
        const uint64_t t = b->clk.now_us;
        const uint32_t before = b->n.samples_total;
        uint64_t next = node_step(&b->n, t);
        bfx_collect(b);
        if (b->n.samples_total != before) {
            const uint64_t d = b->clk.now_us - t;
            if (samples == 0) {
                t_first = t;
            }
            off += t != t_first + (uint64_t)samples * 5000u; /* the sample started on the grid */
            busy += d;
            worst = d > worst ? d : worst;
            samples++;
        }
        hal_clock_wait_until_us(&b->hclk, next > b->clk.now_us ? next : b->clk.now_us + 1);
    }
    CHECK(samples == 400 && off == 0, "%u samples, %u started off the 5 ms grid", samples, off);
    /* the chip's fusion output comes every 10 ms: at 200 Hz every other read repeats the
     * previous quaternion, which is published as invalid (never stale data as fresh) */
    uint32_t v = 0, iv = 0;
    for (size_t i = 0; i < b->nlog; i++) {
        canp_msg m;
        if (decode_log(&b->log[i], &m) && m.kind == CANP_KIND_ANGLES) {
            v += !m.u.angles.invalid;
            iv += m.u.angles.invalid;
        }
    }
    CHECK(v >= 195 && v <= 201 && v + iv == 400, "200 Hz: %u valid, %u invalid", v, iv);
    test_figure("bno055 200 Hz",
                "%u valid and %u invalid (repeated) samples of 400: the "
                "chip's 100 Hz fusion output limits fresh data to 100 Hz",
                v, iv);
    CHECK(worst < 5000u, "a sample takes %llu us of bus time", (unsigned long long)worst);
    test_figure("bno055 loop timing",
                "200 Hz: %u samples, each started exactly on the 5000 us grid; bus time per "
                "sample mean %.0f us, max %llu us (500 us clock stretching per transaction)",
                samples, (double)busy / samples, (unsigned long long)worst);
}

static void bno055_census(const bfixture *b, uint64_t from, uint64_t to, uint32_t *valid,
                          uint32_t *invalid)
{
    *valid = *invalid = 0;
    for (size_t i = 0; i < b->nlog; i++) {
        canp_msg m;
        if (b->log[i].timestamp_us < from || b->log[i].timestamp_us >= to ||
            !decode_log(&b->log[i], &m) || m.kind != CANP_KIND_ANGLES) {
            continue;
        }
        if (m.u.angles.invalid) {
            (*invalid)++;
        } else {
            (*valid)++;
        }
    }
}

static int last_status_b(const bfixture *b, uint8_t page, canp_status_msg *out)
{
    int found = 0;
    memset(out, 0, sizeof(*out));
    for (size_t i = 0; i < b->nlog; i++) {
        canp_msg m;
        if (decode_log(&b->log[i], &m) && m.kind == CANP_KIND_STATUS && m.u.status.page == page) {
            *out = m.u.status;
            found = 1;
        }
    }
    return found;
}

static void test_bno055_faults(void)
{
    bfixture *b = &bfx_storage;
    node_config cfg;
    uint32_t v, iv;
    canp_status_msg s;
    /* absent at boot for 3 s */
    bfx_setup(b, 1, motion_tumble, tumble_off, NULL, NULL);
    bno055_model_vanish(&b->m[0], 0, 3000000u);
    node_config_default(&cfg, 42);
    CHECK(node_init(&b->n, &b->hw, &cfg, 0) == NODE_OK, "init with an absent sensor");
    CHECK(node_get_state(&b->n) == CANP_STATE_FAULT, "state %u", node_get_state(&b->n));
    bfx_collect(b);
    bfx_run_until(b, 8000000u);
    bno055_census(b, 0, 3000000u, &v, &iv);
    CHECK(v == 0, "absent: %u valid frames", v);
    bno055_census(b, 5000000u, 8000000u, &v, &iv);
    CHECK(v >= 290 && iv == 0, "after it appeared: %u valid %u invalid", v, iv);
    CHECK(node_get_state(&b->n) == CANP_STATE_RUN, "state %u", node_get_state(&b->n));
    uint64_t first = 0;
    for (size_t i = 0; i < b->nlog && first == 0; i++) {
        canp_msg m;
        if (decode_log(&b->log[i], &m) && m.kind == CANP_KIND_ANGLES && !m.u.angles.invalid) {
            first = b->log[i].timestamp_us;
        }
    }
    test_figure("bno055 absent at boot",
                "chip appears at 3.00 s (boots 650 ms), first valid sample at %.3f s",
                (double)first * 1e-6);

    /* NACKs mid-stream, then a reset of the chip, then a frozen output */
    bfx_setup(b, 1, motion_tumble, tumble_off, NULL, NULL);
    CHECK(node_init(&b->n, &b->hw, &cfg, 0) == NODE_OK, "init");
    bfx_collect(b);
    bfx_run_until(b, 2000000u);
    bno055_model_fail_nack(&b->m[0], 40, HAL_ERR_NACK_ADDR);
    bfx_run_until(b, 5000000u);
    /* the driver retries 3 polls, then re-initialises (one init step per poll) */
    bno055_census(b, 2000000u, 2500000u, &v, &iv);
    CHECK(v == 0 && iv >= 3, "NACKs: %u valid %u invalid", v, iv);
    bno055_census(b, 4000000u, 5000000u, &v, &iv);
    CHECK(v >= 99 && iv == 0, "after the NACKs: %u valid %u invalid", v, iv);
    CHECK(last_status_b(b, 2, &s) && s.sensor_errors >= 3, "SensorErrors %u", s.sensor_errors);
    bno055_model_power_on(&b->m[0]); /* the chip resets: CONFIG mode, zero output */
    bfx_run_until(b, 9000000u);
    bno055_census(b, 5000000u, 5600000u, &v, &iv);
    CHECK(v == 0 && iv >= 1, "after the reset: %u valid %u invalid", v, iv);
    bno055_census(b, 8000000u, 9000000u, &v, &iv);
    CHECK(v >= 99 && iv == 0, "recovered from the reset: %u valid %u invalid", v, iv);
    CHECK(b->bs[0].dev.counters.reinit_ok >= 1, "driver re-inits %u",
          b->bs[0].dev.counters.reinit_ok);
    /* frozen output with the fusion stopped: invalid */
    bno055_model_set_stuck(&b->m[0], 2);
    bfx_run_until(b, 9500000u);
    bno055_census(b, 9020000u, 9500000u, &v, &iv);
    CHECK(v == 0 && iv >= 45, "frozen output: %u valid %u invalid", v, iv);
    bno055_model_set_stuck(&b->m[0], 0);
    bfx_run_until(b, 13000000u);
    bno055_census(b, 12000000u, 13000000u, &v, &iv);
    CHECK(v >= 99 && iv == 0, "after the freeze: %u valid %u invalid", v, iv);
    /* at rest for 20 s (the fusion holds its output, status fine): valid throughout but for
     * the two output periods it takes to tell rest from a poll faster than the output, and
     * no re-initialisation (each would reset the chip and lose its calibration) */
    const uint32_t reinits = b->bs[0].dev.counters.reinits;
    bno055_model_set_stuck(&b->m[0], 1);
    bfx_run_until(b, 33000000u);
    bno055_census(b, 13000000u, 33000000u, &v, &iv);
    CHECK(v >= 1997 && iv <= 3, "at rest: %u valid %u invalid", v, iv);
    CHECK(b->bs[0].dev.counters.reinits == reinits && b->bs[0].dev.counters.still >= 1990,
          "at rest: %u re-inits, %u still samples", b->bs[0].dev.counters.reinits - reinits,
          b->bs[0].dev.counters.still);
    bno055_model_set_stuck(&b->m[0], 0);
    CHECK(node_get_restarts(&b->n) == 0, "no node restart");
}

/* Runs the node to t_end, injecting an IDENTIFY command every cmd_every_us (0: none) and
 * recording when the driver of source 0 was last seen running / recovering. */
typedef struct {
    uint64_t t_recovering; /* first step after t_from with the driver not RUNNING */
    uint64_t t_running;    /* first step after that with the driver RUNNING again */
    uint32_t cmds;         /* commands injected */
    uint8_t token;
    uint64_t cmd_t[128];
    uint8_t cmd_tok[128];
} brecovery;

static void bfx_run_recovery(bfixture *b, uint64_t t_end, uint64_t cmd_from, uint64_t cmd_every_us,
                             brecovery *r)
{
    uint64_t next_cmd = cmd_from;
    uint32_t spins = 0;
    while (b->clk.now_us < t_end) {
        /* one command pending at a time, arriving between the node's steps (off its grid) */
        if (cmd_every_us != 0u && r->cmds < 128u && next_cmd < t_end &&
            (r->cmds == 0 || b->clk.now_us >= r->cmd_t[r->cmds - 1u])) {
            const uint8_t d[8] = {CANP_CMD_IDENTIFY, r->token, 0, 0, 0, 0, 0, 0};
            hal_can_frame hf;
            if (next_cmd <= b->clk.now_us) {
                next_cmd = b->clk.now_us + 1u;
            }
            memset(&hf, 0, sizeof(hf));
            hf.id = CANP_FC_CMD + b->n.cfg.node_id;
            hf.len = 8;
            memcpy(hf.data, d, 8);
            CHECK(hal_mock_can_inject(&b->can, &hf, next_cmd) == HAL_OK, "inject");
            r->cmd_t[r->cmds] = next_cmd;
            r->cmd_tok[r->cmds] = r->token++;
            r->cmds++;
            next_cmd += cmd_every_us;
        }
        uint64_t next = node_step(&b->n, b->clk.now_us);
        b->steps++;
        bfx_collect(b);
        if (r->t_recovering == 0 && b->bs[0].dev.state != BNO055_STATE_RUNNING) {
            r->t_recovering = b->clk.now_us;
        } else if (r->t_recovering != 0 && r->t_running == 0 &&
                   b->bs[0].dev.state == BNO055_STATE_RUNNING) {
            r->t_running = b->clk.now_us;
        }
        if (next <= b->clk.now_us) {
            if (++spins > 1000u) {
                CHECK(0, "no progress");
                return;
            }
            continue;
        }
        spins = 0;
        hal_clock_wait_until_us(&b->hclk, next < t_end ? next : t_end);
    }
}

/* Longest gap between STATUS frames sent in [from, to), microseconds. */
static uint64_t status_gap(const bfixture *b, uint64_t from, uint64_t to)
{
    uint64_t last = 0, gap = 0;
    for (size_t i = 0; i < b->nlog; i++) {
        canp_msg m;
        const uint64_t t = b->log[i].timestamp_us;
        if (t >= from && t < to && decode_log(&b->log[i], &m) && m.kind == CANP_KIND_STATUS) {
            gap = last != 0 && t - last > gap ? t - last : gap;
            last = t;
        }
    }
    return gap;
}

/* Checks the frames of [from, to): STATUS every 100 ms, page 0 flags FAULT until the first
 * valid sample, no valid sample before the driver ran again, every command ACKed within one
 * loop period.  Returns the figures. */
static void bcheck_recovery(const bfixture *b, const brecovery *r, uint64_t from, uint64_t to,
                            const char *what)
{
    uint64_t last_status = 0, max_gap = 0, first_valid = 0, max_ack = 0;
    uint32_t status_n = 0, fault_pages = 0, acks = 0, valid_early = 0;
    const uint64_t period = 10000u; /* 100 Hz default rate */
    for (size_t i = 0; i < b->nlog; i++) {
        canp_msg m;
        const uint64_t t = b->log[i].timestamp_us;
        if (t < from || t >= to || !decode_log(&b->log[i], &m)) {
            continue;
        }
        if (m.kind == CANP_KIND_STATUS) {
            if (last_status != 0 && t - last_status > max_gap) {
                max_gap = t - last_status;
            }
            last_status = t;
            status_n++;
            if (m.u.status.page == 0 && t > r->t_recovering &&
                (first_valid == 0 || t < first_valid)) {
                CHECK(m.u.status.state == CANP_STATE_FAULT, "%s: t=%.3f state %u during recovery",
                      what, (double)t * 1e-6, m.u.status.state);
                fault_pages++;
            }
        } else if (m.kind == CANP_KIND_ANGLES && !m.u.angles.invalid && t > r->t_recovering) {
            if (t < r->t_running) {
                valid_early++;
            } else if (first_valid == 0) {
                first_valid = t;
            }
        } else if (m.kind == CANP_KIND_ACK) {
            for (uint32_t k = 0; k < r->cmds; k++) {
                if (r->cmd_tok[k] == m.u.ack.token && t >= r->cmd_t[k]) {
                    CHECK(m.u.ack.result == CANP_RES_OK, "%s: ACK result %u", what, m.u.ack.result);
                    max_ack = t - r->cmd_t[k] > max_ack ? t - r->cmd_t[k] : max_ack;
                    acks++;
                    break;
                }
            }
        }
    }
    CHECK(r->t_recovering != 0 && r->t_running > r->t_recovering, "%s: recovery seen", what);
    CHECK(status_n >= (to - from) / NODE_STATUS_PERIOD_US - 1u, "%s: %u STATUS frames", what,
          status_n);
    /* the STATUS deadline is kept on its 100 ms grid; a frame goes out after the sample's bus
     * transfers of that step (at most 2 x 500 us clock stretching in the model) */
    CHECK(max_gap <= NODE_STATUS_PERIOD_US + 1000u, "%s: STATUS gap %.1f ms", what,
          (double)max_gap / 1000.0);
    CHECK(fault_pages >= 2, "%s: %u page-0 STATUS frames flag the fault", what, fault_pages);
    CHECK(valid_early == 0, "%s: %u valid frames before the sensor was back", what, valid_early);
    CHECK(first_valid != 0, "%s: data resumed", what);
    CHECK(r->cmds >= 10 && acks == r->cmds, "%s: %u ACKs for %u commands", what, acks, r->cmds);
    CHECK(max_ack <= period, "%s: ACK latency %.1f ms", what, (double)max_ack / 1000.0);
    test_figure(what,
                "driver recovering %.3f..%.3f s (%u probes failed, %u init attempts); longest "
                "STATUS gap %.1f ms (%.1f ms in the second before the fault); %u commands, "
                "ACK latency max %.1f ms; first valid sample %.1f ms after the driver ran again, "
                "%.1f ms after the fault was seen, %.1f ms after it began",
                (double)r->t_recovering * 1e-6, (double)r->t_running * 1e-6,
                b->bs[0].dev.counters.probes_failed, b->bs[0].dev.counters.reinits,
                (double)max_gap / 1000.0, (double)status_gap(b, from - 1000000u, from) / 1000.0,
                r->cmds, (double)max_ack / 1000.0, (double)(first_valid - r->t_running) / 1000.0,
                (double)(first_valid - r->t_recovering) / 1000.0,
                (double)(first_valid - from) / 1000.0);
}

/* A re-initialisation (after NACKs, after a chip reset) does not stop the node's schedule. */
static void test_bno055_reinit_keeps_schedule(void)
{
    bfixture *b = &bfx_storage;
    node_config cfg;
    brecovery r;
    node_config_default(&cfg, 42);

    /* NACKs: 3 failed polls, recovery probes once per second, then the init sequence */
    bfx_setup(b, 1, motion_tumble, tumble_off, NULL, NULL);
    CHECK(node_init(&b->n, &b->hw, &cfg, 0) == NODE_OK, "init");
    bfx_collect(b);
    bfx_run_until(b, 2000000u);
    memset(&r, 0, sizeof(r));
    bno055_model_fail_nack(&b->m[0], 40, HAL_ERR_NACK_ADDR);
    bfx_run_recovery(b, 5000000u, 2003000u, 37000u, &r);
    CHECK(b->bs[0].dev.counters.reinit_ok == 1, "one re-init, %u", b->bs[0].dev.counters.reinit_ok);
    bcheck_recovery(b, &r, 2000000u, 5000000u, "bno055 re-init after NACKs");

    /* a chip reset (650 ms of NACK, then CONFIG mode and zero output) */
    bfx_setup(b, 1, motion_tumble, tumble_off, NULL, NULL);
    CHECK(node_init(&b->n, &b->hw, &cfg, 0) == NODE_OK, "init");
    bfx_collect(b);
    bfx_run_until(b, 2000000u);
    memset(&r, 0, sizeof(r));
    bno055_model_power_on(&b->m[0]);
    bfx_run_recovery(b, 5000000u, 2003000u, 37000u, &r);
    CHECK(b->bs[0].dev.counters.reinit_ok == 1, "one re-init, %u", b->bs[0].dev.counters.reinit_ok);
    bcheck_recovery(b, &r, 2000000u, 5000000u, "bno055 re-init after a chip reset");
}

/* SET_MODE with the float path: the fixed-only build refuses it (NOT_SUPPORTED, counted in
 * bad_commands, configuration unchanged); the full build takes it.  Both load a record stored
 * with the float path (the fixed-only build with its fixed path). */
static void test_fixed_only_refuses_float_path(void)
{
    fixture *f = &fx_storage;
    canp_ack a = {0};
    canp_status_msg s;
    node_config cfg;
    uint16_t bad = 0xFFFF;
    start_default(f, 2, 21);
    /* NOLINTNEXTLINE(clang-analyzer-deadcode.DeadStores): read below the NODE_HAS_FLOAT return */
    size_t from = f->nlog;
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_MODE, 0x31, 1, NODE_PATH_FLOAT, 0, 0, &a), "no ACK");
    node_get_counters(&f->n, NULL, NULL, &bad);
    if (NODE_HAS_FLOAT) {
        CHECK(a.result == CANP_RES_OK && node_get_config(&f->n)->mode == NODE_MODE_JOINT &&
                  bad == 0,
              "full build: SET_MODE joint float: result %u mode %u bad %u", a.result,
              node_get_config(&f->n)->mode, bad);
        return;
    }
    CHECK(a.code == CANP_CMD_SET_MODE && a.token == 0x31 && a.result == CANP_RES_NOT_SUPPORTED,
          "SET_MODE joint float: code %u token %u result %u", a.code, a.token, a.result);
    CHECK(bad == 1, "refusal counted: bad_commands %u", bad);
    CHECK(node_get_config(&f->n)->mode == NODE_MODE_SEGMENT &&
              node_get_config(&f->n)->path == NODE_PATH_FIXED,
          "configuration unchanged: mode %u path %u", node_get_config(&f->n)->mode,
          node_get_config(&f->n)->path);
    CHECK(last_status(f, from, 0, &s) == 0, "no page 0 for a refused command");
    fx_run_for(f, 400000); /* pages 1, 2, 0, 1 ... */
    CHECK(last_status(f, from, 2, &s) && s.bad_commands == 1, "page 2 bad_commands %u",
          s.bad_commands);
    CHECK(fx_cmd_bytes(f, CANP_CMD_GET_CONFIG, 2, 0, 0, 0, 0, &a) && a.path == NODE_PATH_FIXED &&
              a.mode == NODE_MODE_SEGMENT,
          "GET_CONFIG path %u mode %u", a.path, a.mode);
    CHECK(fx_cmd_bytes(f, CANP_CMD_SET_MODE, 0x32, 1, NODE_PATH_FIXED, 0, 0, &a) &&
              a.result == CANP_RES_OK && node_get_config(&f->n)->mode == NODE_MODE_JOINT,
          "SET_MODE joint fixed: result %u", a.result);
    node_config_default(&cfg, 21);
    CHECK(cfg.path == NODE_PATH_FIXED, "factory path %u", cfg.path);
    cfg.path = NODE_PATH_FLOAT;
    CHECK(node_config_check(&cfg, 2, 400) == NODE_ERR_ARG, "node_config_check takes float");
    /* a record as a float build stores it (layout of node.c): seq ZYX, 50 Hz, segment, float */
    uint8_t rec[NODE_RECORD_LEN];
    memset(rec, 0, sizeof(rec));
    rec[0] = 1;
    rec[1] = (uint8_t)CARDAN_ZYX;
    rec[2] = 50;
    rec[4] = NODE_MODE_SEGMENT;
    rec[5] = NODE_PATH_FLOAT;
    rec[6] = CANP_OUT_ANGLES;
    CHECK(hal_storage_write(&f->hsto, NODE_STORAGE_KEY, rec, sizeof(rec)) == HAL_OK, "write");
    node_config_default(&cfg, 21);
    CHECK(node_load_config(&f->hsto, &cfg) == NODE_OK && cfg.path == NODE_PATH_FIXED &&
              cfg.seq == CARDAN_ZYX && cfg.rate_hz == 50 && cfg.outputs == CANP_OUT_ANGLES,
          "float record loaded: path %u seq %u rate %u out %u", cfg.path, cfg.seq, cfg.rate_hz,
          cfg.outputs);
    rec[5] = 2;
    CHECK(hal_storage_write(&f->hsto, NODE_STORAGE_KEY, rec, sizeof(rec)) == HAL_OK, "write");
    CHECK(node_load_config(&f->hsto, &cfg) == NODE_ERR_CORRUPT, "path 2 accepted");
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {
        TEST(test_segment_angles_equal_true_angles_through_gimbal_lock),
        TEST(test_segment_multi_turn_is_continuous),
        TEST(test_segment_many_turns_keep_precision),
        TEST(test_joint_angles_equal_true_angles),
        TEST(test_quat_frames_equal_true_orientation),
        TEST(test_timing_absolute_deadlines_no_drift),
        TEST(test_timing_late_step_keeps_grid),
        TEST(test_command_identify_and_get_config),
        TEST(test_command_set_seq_rate_mode_output),
        TEST(test_command_joint_needs_two_sensors),
        TEST(test_tare_zeroes_angles_and_survives_reboot),
        TEST(test_tare_joint_mode_zeroes_joint_angles),
        TEST(test_command_reset_kinds),
        TEST(test_reset_defaults_respects_sensor_rate),
        TEST(test_store_without_storage_and_failing_storage),
        TEST(test_stored_configuration_restored_at_boot),
        TEST(test_malformed_commands_counted_never_stop_the_node),
        TEST(test_fault_off_norm_quaternion),
        TEST(test_fault_sensor_nacks_mid_stream),
        TEST(test_fault_sensor_reset_and_stuck),
        TEST(test_fault_sensor_absent_at_boot),
        TEST(test_fault_can_tx_full),
        TEST(test_fault_can_bus_off_and_recovery),
        TEST(test_fd_frames_and_api_errors),
        TEST(test_drdy_edges_pace_and_stamp_samples),
        TEST(test_bno055_segment_whole_loop),
        TEST(test_bno055_joint_whole_loop),
        TEST(test_bno055_loop_timing),
        TEST(test_bno055_faults),
        TEST(test_bno055_reinit_keeps_schedule),
        TEST(test_fixed_only_refuses_float_path),
    };
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
