/* SPDX-License-Identifier: MIT */
/**
 * @file test_node_imu.c
 * @brief The node in raw-IMU mode end to end on the mock HAL: the MPU-6050 register model
 *        driven by a known motion, the driver and the fusion as a node source
 *        (firmware/node_source_imu.h), the node loop, and the ANGLES and QUAT frames decoded
 *        from the captured CAN traffic and compared with the motion.
 *
 * Reference: the motion is analytic (a pure tilt, rest, a rotation at a constant rate about a
 * tilted sensor axis, rest), evaluated here in double at each sample's data-ready time; the
 * published angles are turned back into a quaternion by composing the elementary rotations
 * of CONVENTIONS.md here (q = q_x(phi) q_y(theta) q_z(psi) for XYZ), not by the library.
 *
 * Bound: the pipeline test of test_imu.c (same model, bias 0.004/-0.006/0.002 rad/s, noise
 * 0.002, jitter 300 us, 30 deg/s rotations) holds the fused inclination below 1 degree; the bus
 * adds the Q14 rounding of the quaternion (2^-13 rad = 0.007 degree) and the 0.01-degree
 * angle fields (0.005 degree each), hence INCL_BOUND = 1.0 + 0.03 degree.  The start is a pure
 * tilt, which the filter's shortest-arc start recovers with the right heading, so the full
 * orientation is also held, within FULL_BOUND (heading drifts with the residual gyro bias:
 * 3.5e-4 rad/s after the 32-sample start average, 0.2 degree over the run).
 *
 * Timestamps: each published sample's time is compared with the model's time of the sample
 * latched by the burst (the data it carries).  The model queues its edges when it is accessed;
 * the loop also pumps it before every step, as a real chip's edges go on while the bus fails.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "canp.h"
#include "hal/hal.h"
#include "hal_fault.h"
#include "hal_mock.h"
#include "imu.h"
#include "imu_model.h"
#include "node.h"
#include "node_source_imu.h"
#include "test_quat.h"
#include "testlib.h"

#define PI         3.14159265358979323846
#define RAD2DEG    (180.0 / PI)
#define LINE       3u
#define NODE_ID    21u
#define T0_US      1000000u
#define MAX_LOG    8000u
#define INCL_BOUND ((1.0 + 0.03) / RAD2DEG)
#define FULL_BOUND (1.5 / RAD2DEG)

/* ---- motion: tilt, rest, rotation about a tilted sensor axis, rest ---- */

typedef struct {
    double q0[4];   /* the initial pose: a pure tilt */
    double axis[3]; /* unit, sensor frame */
    double rate;    /* rad/s */
    double t_start; /* s */
    double dur;     /* s */
} motion;

static void motion_truth(const motion *m, double t, imu_model_truth *out)
{
    double s = t - m->t_start;
    double dq[4];
    int i;
    s = s < 0 ? 0 : (s > m->dur ? m->dur : s);
    dq[0] = cos(m->rate * s / 2);
    for (i = 0; i < 3; i++) {
        dq[i + 1] = sin(m->rate * s / 2) * m->axis[i];
        out->omega[i] = (t >= m->t_start && t < m->t_start + m->dur) ? m->rate * m->axis[i] : 0.0;
        out->acc_world[i] = 0.0;
    }
    test_quat_mul(m->q0, dq, out->q); /* body-frame rotation: v_G = q0 dq v_S dq* q0* */
}

static void motion_cb(void *user, double t_s, imu_model_truth *out)
{
    motion_truth((const motion *)user, t_s, out);
}

/* Up direction (world +z) in the sensor frame: R(q)^T e_z. */
static void up_of(const double q[4], double v[3])
{
    v[0] = 2.0 * (q[1] * q[3] - q[0] * q[2]);
    v[1] = 2.0 * (q[2] * q[3] + q[0] * q[1]);
    v[2] = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]);
}

/* Angle between two vectors (any norm), rad. */
static double angle_between(const double a[3], const double b[3])
{
    double c[3];
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
    return atan2(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]),
                 a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

/* Inclination error: angle between the two up directions, rad. */
static double incl_err(const double qa[4], const double qb[4])
{
    double a[3], b[3];
    up_of(qa, a);
    up_of(qb, b);
    return angle_between(a, b);
}

/* Rotation angle between two unit quaternions, rad (sign-free). */
static double quat_angle(const double a[4], const double b[4])
{
    const double d = fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
    return 2.0 * acos(d > 1.0 ? 1.0 : d);
}

/* q of XYZ angles (CONVENTIONS.md: T = R_z(psi) R_y(theta) R_x(phi), q = q_x q_y q_z). */
static void q_from_xyz(double phi, double theta, double psi, double q[4])
{
    const double qx[4] = {cos(phi / 2), sin(phi / 2), 0, 0};
    const double qy[4] = {cos(theta / 2), 0, sin(theta / 2), 0};
    const double qz[4] = {cos(psi / 2), 0, 0, sin(psi / 2)};
    test_quat_mul(qx, qy, q);
    test_quat_mul(q, qz, q);
}

/* ---- fixture ---- */

typedef struct {
    hal_mock_clock clk;
    hal_mock_i2c bus;
    hal_mock_gpio gpio;
    hal_mock_can can;
    hal_clock hclk;
    hal_i2c hi2c;
    hal_gpio hgpio;
    hal_can hcan;
    imu_model model;
    motion mot;
    node_imu src;
    node_hw hw;
    node n;
    hal_can_frame log[MAX_LOG];
    uint64_t log_t[MAX_LOG]; /* the published sample's timestamp behind each frame */
    size_t nlog;
    /* timestamp census, filled while running */
    uint16_t last_sample;
    uint32_t samples, stamp_ok, stamp_bad;
    uint64_t prev_t;
    int64_t dt_min, dt_max; /* spacing of consecutive valid samples (same timeline), us */
    uint64_t prev_t0;
} fixture;

static fixture fx_storage; /* large: static */

static void fx_setup(fixture *f, uint8_t fixed)
{
    node_imu_config ic;
    static const double bias[3] = {0.004, -0.006, 0.002};
    const double tilt = 35.0 / RAD2DEG;
    const double ax[3] = {0.3, -0.5, 0.8};
    const double na = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
    memset(f, 0, sizeof(*f));
    CHECK(hal_mock_clock_init(&f->clk, T0_US, &f->hclk) == HAL_OK, "clock");
    CHECK(hal_mock_i2c_init(&f->bus, &f->clk, &f->hi2c) == HAL_OK, "bus");
    CHECK(hal_mock_gpio_init(&f->gpio, &f->clk, 8, &f->hgpio) == HAL_OK, "gpio");
    CHECK(hal_mock_can_init(&f->can, &f->clk, 1, &f->hcan) == HAL_OK, "can");
    CHECK(imu_model_init(&f->model, &f->bus, &f->gpio, LINE, &f->clk, 0x68) == HAL_OK, "model");
    /* a pure tilt about a horizontal axis (cos 30, sin 30, 0): no heading component */
    f->mot.q0[0] = cos(tilt / 2);
    f->mot.q0[1] = sin(tilt / 2) * cos(30.0 / RAD2DEG);
    f->mot.q0[2] = sin(tilt / 2) * sin(30.0 / RAD2DEG);
    f->mot.q0[3] = 0.0;
    for (int i = 0; i < 3; i++) {
        f->mot.axis[i] = ax[i] / na;
    }
    f->mot.rate = 30.0 / RAD2DEG;
    f->mot.t_start = T0_US * 1e-6 + 2.0;
    f->mot.dur = 4.0; /* 120 degrees */
    imu_model_set_motion(&f->model, motion_cb, &f->mot);
    imu_model_set_errors(&f->model, bias, 0.002, 0.002, 11);
    imu_model_set_jitter(&f->model, 300);
    node_imu_config_default(&ic);
    ic.imu.drdy_line = LINE;
    ic.imu.gyro_fs = IMU_GYRO_500;
    ic.imu.acc_fs = IMU_ACC_4G;
    ic.fixed = fixed;
    CHECK(node_imu_setup(&f->src, &ic, &f->hi2c, &f->hgpio, &f->hclk, &f->hw.src[0]) == HAL_OK,
          "source");
    f->hw.clock = f->hclk;
    f->hw.can = f->hcan;
    f->hw.has_drdy = 0; /* the driver waits for the edges itself (see node_source_imu.h) */
    f->hw.nsrc = 1;
    f->last_sample = CANP_SAMPLE_NONE;
    f->dt_min = INT64_MAX;
    f->dt_max = INT64_MIN;
}

/* After each step: frames to the log, and the new sample's timestamp against the model. */
static void fx_collect(fixture *f)
{
    const node_output *o = node_get_output(&f->n);
    for (size_t i = 0; i < f->can.ntx && f->nlog < MAX_LOG; i++) {
        f->log[f->nlog] = f->can.tx[i];
        f->log_t[f->nlog] = o->t_us;
        f->nlog++;
    }
    CHECK(f->can.tx_total == f->can.ntx && f->nlog < MAX_LOG, "capture overflow");
    hal_mock_can_tx_clear(&f->can);
    if (o->sample != f->last_sample) {
        f->last_sample = o->sample;
        f->samples++;
        if (o->valid) {
            /* the sample read is the one latched by the burst; its edge is its time */
            const uint64_t te = f->model.latched > 0u
                                    ? imu_model_sample_time(&f->model, f->model.latched - 1u)
                                    : 0u;
            if (te == o->t_us) {
                f->stamp_ok++;
            } else {
                f->stamp_bad++;
            }
            if (f->prev_t != 0u && f->prev_t0 == f->model.t0_us) {
                const int64_t dt = (int64_t)(o->t_us - f->prev_t);
                f->dt_min = dt < f->dt_min ? dt : f->dt_min;
                f->dt_max = dt > f->dt_max ? dt : f->dt_max;
            }
            f->prev_t = o->t_us;
            f->prev_t0 = f->model.t0_us;
        } else {
            f->prev_t = 0; /* spacing across an invalid sample is not one period */
        }
    }
}

static void fx_run_until(fixture *f, uint64_t t_end)
{
    uint32_t spins = 0;
    while (f->clk.now_us < t_end) {
        /* the chip's edges happen in real time, also while nobody talks to it (the model
         * queues them on access otherwise: a long silence would flood the mock's queue) */
        imu_model_pump(&f->model);
        const uint64_t next = node_step(&f->n, f->clk.now_us);
        fx_collect(f);
        if (next <= f->clk.now_us) {
            if (++spins > 1000u) {
                CHECK(0, "no progress at %llu us", (unsigned long long)f->clk.now_us);
                return;
            }
            continue;
        }
        spins = 0;
        hal_clock_wait_until_us(&f->hclk, next < t_end ? next : t_end);
    }
}

static int decode_log(const hal_can_frame *hf, canp_msg *m)
{
    canp_frame cf;
    memset(&cf, 0, sizeof(cf));
    cf.id = hf->id;
    cf.len = hf->len;
    memcpy(cf.data, hf->data, cf.len);
    return canp_decode(&cf, m) == CANP_OK && m->node_id == NODE_ID;
}

typedef struct {
    uint32_t valid, invalid, invalid_na, leading_invalid;
    uint32_t quat_valid, quat_invalid;
    double incl_max, incl_sum2, full_max, quat_incl_max; /* rad */
    uint32_t fault_status;
    uint8_t last_calib; /* of the last STATUS page 0 */
    uint64_t first_valid_us, last_invalid_us;
} census;

/* Decodes the ANGLES and QUAT frames with log index in [from, to) and compares them. */
static void check_frames(const fixture *f, size_t from, size_t to, census *c)
{
    int seen_valid = 0;
    memset(c, 0, sizeof(*c));
    for (size_t i = from; i < to && i < f->nlog; i++) {
        canp_msg m;
        imu_model_truth tr;
        double q[4];
        if (!decode_log(&f->log[i], &m)) {
            continue;
        }
        motion_truth(&f->mot, (double)f->log_t[i] * 1e-6, &tr);
        if (m.kind == CANP_KIND_STATUS && m.u.status.page == 0) {
            c->fault_status += m.u.status.state == CANP_STATE_FAULT;
            c->last_calib = m.u.status.calib[0];
        } else if (m.kind == CANP_KIND_ANGLES) {
            const canp_angles *a = &m.u.angles;
            if (a->invalid) {
                c->invalid++;
                c->leading_invalid += !seen_valid;
                c->invalid_na += a->phi_cdeg == CANP_CDEG_NA && a->theta_cdeg == CANP_CDEG_NA &&
                                 a->psi_cdeg == CANP_CDEG_NA;
                c->last_invalid_us = f->log[i].timestamp_us;
                continue;
            }
            if (!seen_valid) {
                c->first_valid_us = f->log[i].timestamp_us;
            }
            seen_valid = 1;
            c->valid++;
            q_from_xyz((double)a->phi_cdeg * PI / 18000.0, (double)a->theta_cdeg * PI / 18000.0,
                       (double)a->psi_cdeg * PI / 18000.0, q);
            const double e = incl_err(q, tr.q);
            const double ef = quat_angle(q, tr.q);
            c->incl_max = e > c->incl_max ? e : c->incl_max;
            c->incl_sum2 += e * e;
            c->full_max = ef > c->full_max ? ef : c->full_max;
        } else if (m.kind == CANP_KIND_QUAT) {
            if (m.u.quat.invalid) {
                c->quat_invalid++;
                continue;
            }
            c->quat_valid++;
            for (int k = 0; k < 4; k++) {
                q[k] = m.u.quat.q[k];
            }
            const double e = incl_err(q, tr.q);
            c->quat_incl_max = e > c->quat_incl_max ? e : c->quat_incl_max;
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

/*
 * 10 s: start (the init's 130 ms, the filter's 32-sample average), 2 s rest, 4 s rotation,
 * rest; at 6.5 s ten data-ready edges are dropped (STALE, then missed samples); at 7.5 s the
 * sensor stops acknowledging for 100 ms (a NACK burst: FAILED polls, a failing re-init, the
 * retry 250 ms later succeeds); the stream must come back without a node restart.
 */
static void run_imu(uint8_t fixed)
{
    fixture *f = &fx_storage;
    node_config cfg;
    census c;
    const char *name = fixed ? "Q24 filter, fixed path" : "float filter, float path";
    fx_setup(f, fixed);
    node_config_default(&cfg, NODE_ID);
    cfg.rate_hz = f->hw.src[0].max_rate_hz;
    cfg.path = fixed ? NODE_PATH_FIXED : NODE_PATH_FLOAT;
    CHECK(cfg.rate_hz == 200u, "source rate %u Hz", cfg.rate_hz);
    CHECK(node_init(&f->n, &f->hw, &cfg, f->clk.now_us) == NODE_OK, "node_init");
    fx_collect(f);

    const double period = imu_model_period_us(&f->model);
    const uint64_t t_drop = T0_US + 6500000u;
    const uint64_t k_drop = (uint64_t)((double)(t_drop - f->model.t0_us) / period);
    imu_model_drop_edges(&f->model, k_drop, 10);
    const uint64_t t_nack = T0_US + 7500000u, t_back = t_nack + 100000u;
    fx_run_until(f, t_drop - 100000u);
    const uint32_t missed_start = f->src.dev.missed;
    fx_run_until(f, t_nack);
    const uint32_t missed_before = f->src.dev.missed - missed_start;
    const uint32_t inits_before = f->src.inits;
    hal_mock_i2c_detach(&f->model.dev);
    fx_run_until(f, t_back);
    hal_mock_i2c_attach(&f->model.dev);
    fx_run_until(f, T0_US + 10000000u);

    /* start: invalid until the filter's start average is done, then valid */
    check_frames(f, 0, log_index_at(f, t_drop), &c);
    test_figure("start", "%s: %u leading invalid samples, first valid at %.3f s", name,
                c.leading_invalid, (double)(c.first_valid_us - T0_US) * 1e-6);
    CHECK(c.leading_invalid >= 31u && c.leading_invalid <= 34u,
          "leading invalid %u (32-sample start)", c.leading_invalid);
    CHECK(c.invalid == c.leading_invalid, "invalid samples after the start: %u",
          c.invalid - c.leading_invalid);
    CHECK(c.valid > 1150u, "valid samples before the faults: %u", c.valid);
    test_figure("accuracy",
                "%s: %u valid, inclination RMS %.3f worst %.3f deg (QUAT %.3f), "
                "full orientation worst %.3f deg",
                name, c.valid, sqrt(c.incl_sum2 / c.valid) * RAD2DEG, c.incl_max * RAD2DEG,
                c.quat_incl_max * RAD2DEG, c.full_max * RAD2DEG);
    CHECK(c.incl_max < INCL_BOUND, "inclination %.3f deg", c.incl_max * RAD2DEG);
    CHECK(c.quat_incl_max < INCL_BOUND, "QUAT inclination %.3f deg", c.quat_incl_max * RAD2DEG);
    CHECK(c.full_max < FULL_BOUND, "full orientation %.3f deg", c.full_max * RAD2DEG);
    CHECK(c.quat_valid == c.valid && c.quat_invalid == c.invalid, "QUAT %u/%u vs ANGLES %u/%u",
          c.quat_valid, c.quat_invalid, c.valid, c.invalid);

    /* dropped edges: STALE (invalid, fields N/A), ten missed samples, no re-init */
    check_frames(f, log_index_at(f, t_drop - 100000u), log_index_at(f, t_nack), &c);
    test_figure("dropped edges",
                "%s: 10 edges dropped: %u invalid samples, %u missed counted (%u in the first "
                "6.4 s, during the start)",
                name, c.invalid, missed_before, missed_start);
    CHECK(missed_start <= 2u, "missed samples before the drop: %u", missed_start);
    CHECK(c.invalid >= 1u && c.invalid <= 10u && c.invalid_na == c.invalid,
          "invalid while edges are missing: %u (%u N/A)", c.invalid, c.invalid_na);
    CHECK(missed_before == 10u, "missed samples %u", missed_before);
    CHECK(inits_before == 1u, "inits before the NACK burst %u", inits_before);
    CHECK(c.incl_max < INCL_BOUND, "inclination around the gap %.3f deg", c.incl_max * RAD2DEG);

    /* NACK burst: invalid, FAULT, re-initialised, valid again, no restart */
    check_frames(f, log_index_at(f, t_nack), f->nlog, &c);
    const double rec = (double)(c.first_valid_us - t_back) * 1e-6;
    test_figure("NACK burst",
                "%s: 100 ms without ACK: %u invalid samples (%.3f s), FAULT status %u, "
                "inits %u, first valid sample %.3f s after the sensor came back",
                name, c.leading_invalid, (double)(c.first_valid_us - t_nack) * 1e-6, c.fault_status,
                f->src.inits, rec);
    CHECK(c.leading_invalid >= 3u && c.invalid_na == c.invalid && c.invalid == c.leading_invalid,
          "invalid during the burst %u (%u N/A, %u in all)", c.leading_invalid, c.invalid_na,
          c.invalid);
    CHECK(c.fault_status >= 1u, "FAULT status during the burst");
    CHECK(f->src.inits >= 3u, "re-initialised: %u inits", f->src.inits);
    /* after the sensor is back: the next init attempt (at most NODE_REINIT_PERIOD_US), the
     * init's datasheet waits (100 + 30 ms) and the first sample (1.5 periods), 10 ms margin */
    CHECK(c.first_valid_us > t_back &&
              c.first_valid_us <= t_back + NODE_REINIT_PERIOD_US + 130000u + 10000u,
          "recovery %.3f s after the sensor is back", rec);
    CHECK(c.valid > 350u, "valid after the burst %u", c.valid);
    /* started at rest: gyro bias known (sys 3, gyr 3, acc 3, mag 0) */
    CHECK(c.last_calib == 0xFCu, "calibration byte 0x%02X", c.last_calib);
    CHECK(c.incl_max < INCL_BOUND, "inclination after the burst %.3f deg", c.incl_max * RAD2DEG);
    CHECK(node_get_restarts(&f->n) == 0u && node_get_state(&f->n) == CANP_STATE_RUN,
          "no restart, RUN");

    /* timestamps are the data-ready edges of the samples read */
    test_figure("timestamps",
                "%s: %u samples, %u stamped with their edge, %u not; spacing "
                "%lld..%lld us (period %.0f, jitter 300)",
                name, f->samples, f->stamp_ok, f->stamp_bad, (long long)f->dt_min,
                (long long)f->dt_max, period);
    CHECK(f->stamp_bad == 0u && f->stamp_ok > 1500u, "timestamps %u ok %u bad", f->stamp_ok,
          f->stamp_bad);
    CHECK(f->dt_min >= 5000 - 600 && f->dt_max <= 5000 + 600, "spacing %lld..%lld us",
          (long long)f->dt_min, (long long)f->dt_max);
}

static void test_node_imu_float(void)
{
    run_imu(0);
}

static void test_node_imu_fixed(void)
{
    run_imu(1);
}

/*
 * An MPU-6050 whose accelerometer is at a corner of its datasheet tolerances (PS-MPU-6000A
 * 6.2: zero-g -50, +50, +80 mg, sensitivity +3 %: |a| = 1.138 g in the start pose) and whose
 * gyro is off by 5, -5, 3 deg/s, through the whole node: start at rest tilted, the rotation,
 * rest in another orientation.  In both rests the published inclination is where the
 * accelerometer itself puts the vertical (the angle between the true up and up + zero_g,
 * computed here) within 0.3 deg, and the gyro bias is learned (calibration byte 0xFC), on the
 * float and the fixed path.  With the rest taken at 1 g +- 0.05 the start was not still, and
 * the first rest was 12.1 deg off.
 */
/* The accelerometer's own inclination error in the pose q: angle(u, u + zero_g), u the true up
 * direction in the sensor frame (the sensitivity error does not turn it). */
static double acc_implied(const double q[4], const double zero_g[3])
{
    double u[3];
    double v[3];
    up_of(q, u);
    for (int i = 0; i < 3; i++) {
        v[i] = u[i] + zero_g[i];
    }
    return angle_between(u, v);
}

static void run_accel_tolerance(uint8_t fixed)
{
    fixture *f = &fx_storage;
    node_config cfg;
    census c;
    imu_model_truth tr;
    static const double bias[3] = {0.0872664626, -0.0872664626, 0.0523598776};
    static const double zero_g[3] = {-0.05, 0.05, 0.08};
    const char *name = fixed ? "fixed" : "float";
    fx_setup(f, fixed);
    imu_model_set_errors(&f->model, bias, 0.002, 0.002, 11);
    imu_model_set_acc_errors(&f->model, zero_g, 0.03);
    node_config_default(&cfg, NODE_ID);
    cfg.rate_hz = f->hw.src[0].max_rate_hz;
    cfg.path = fixed ? NODE_PATH_FIXED : NODE_PATH_FLOAT;
    CHECK(node_init(&f->n, &f->hw, &cfg, f->clk.now_us) == NODE_OK, "node_init");
    fx_collect(f);
    /* the first rest, 1 s after the start until the rotation at T0 + 2 s */
    const uint64_t t_rest0 = T0_US + 1000000u;
    const uint64_t t_rot = T0_US + 2000000u;
    /* the rotation ends at T0 + 6 s; then the re-centring of g_ref if |a| moved (5 s steady),
     * the rest time and the convergence */
    const uint64_t t_check = T0_US + 15000000u;
    fx_run_until(f, t_check + 1000000u);
    check_frames(f, log_index_at(f, t_rest0), log_index_at(f, t_rot), &c);
    motion_truth(&f->mot, (double)t_rest0 * 1e-6, &tr);
    double implied = acc_implied(tr.q, zero_g);
    test_figure("accelerometer at its datasheet tolerances",
                "%s path, first rest: inclination worst %.3f deg, the accelerometer's own %.3f",
                name, c.incl_max * RAD2DEG, implied * RAD2DEG);
    CHECK(c.valid > 150u && c.invalid == 0u, "first rest: valid %u invalid %u", c.valid, c.invalid);
    CHECK(fabs(c.incl_max - implied) < 0.3 / RAD2DEG,
          "first rest: inclination %.3f deg, accelerometer %.3f", c.incl_max * RAD2DEG,
          implied * RAD2DEG);
    check_frames(f, log_index_at(f, t_check), f->nlog, &c);
    motion_truth(&f->mot, (double)t_check * 1e-6, &tr);
    implied = acc_implied(tr.q, zero_g);
    test_figure("accelerometer at its datasheet tolerances",
                "%s path, last second: inclination worst %.3f deg, the accelerometer's own "
                "%.3f deg, calibration 0x%02X",
                name, c.incl_max * RAD2DEG, implied * RAD2DEG, c.last_calib);
    CHECK(c.valid > 150u && c.invalid == 0u, "end: valid %u invalid %u", c.valid, c.invalid);
    CHECK(c.last_calib == 0xFCu, "gyro bias learned: calibration 0x%02X", c.last_calib);
    CHECK(fabs(c.incl_max - implied) < 0.3 / RAD2DEG,
          "end: inclination %.3f deg, accelerometer %.3f", c.incl_max * RAD2DEG, implied * RAD2DEG);
}

static void test_node_imu_accel_tolerance(void)
{
    run_accel_tolerance(0);
    run_accel_tolerance(1);
}

/*
 * The node's clock and the IMU's oscillator differ (here the node runs at 199 Hz against the
 * IMU's 200 Hz, 0.5 %): the phase between the node's grid and the edges slides through zero,
 * and when two edges are queued at a poll the newest is used (the burst reads the newest
 * data), the older one counted missed.  Every published sample stays valid and stamped with
 * the edge of the data it carries.
 */
static void test_node_imu_clock_mismatch(void)
{
    fixture *f = &fx_storage;
    node_config cfg;
    census c;
    fx_setup(f, 0);
    node_config_default(&cfg, NODE_ID);
    cfg.rate_hz = 199;
    CHECK(node_init(&f->n, &f->hw, &cfg, f->clk.now_us) == NODE_OK, "node_init");
    fx_collect(f);
    const uint64_t t_check = T0_US + 500000u;
    fx_run_until(f, t_check);
    const uint32_t missed0 = f->src.dev.missed;
    fx_run_until(f, T0_US + 6000000u);
    check_frames(f, log_index_at(f, t_check), f->nlog, &c);
    const uint32_t missed = f->src.dev.missed - missed0;
    test_figure("clock mismatch",
                "199 Hz node, 200 Hz IMU, 5.5 s: %u valid, %u invalid, %u edges missed "
                "(expected 5.5 * 1 = 5.5), stamps %u ok %u not, inclination worst %.3f deg",
                c.valid, c.invalid, missed, f->stamp_ok, f->stamp_bad, c.incl_max * RAD2DEG);
    CHECK(c.invalid == 0u && c.valid >= 1090u, "%u valid %u invalid", c.valid, c.invalid);
    CHECK(missed >= 4u && missed <= 7u, "missed %u", missed);
    CHECK(f->stamp_bad == 0u, "%u samples not stamped with their edge", f->stamp_bad);
    CHECK(c.incl_max < INCL_BOUND, "inclination %.3f deg", c.incl_max * RAD2DEG);
}

/* A failing data-ready line (each of the two GPIO calls of a poll in turn): that sample is invalid
 * (FAILED, one sensor error), the stream goes on without a re-initialisation. */
static void test_node_imu_gpio_faults(void)
{
    fixture *f = &fx_storage;
    node_imu_config ic;
    node_config cfg;
    hal_fault flt;
    hal_fault_gpio wg;
    hal_gpio g;
    census c;
    fx_setup(f, 0);
    hal_fault_init(&flt);
    CHECK(hal_fault_wrap_gpio(&wg, &f->hgpio, &flt, &g) == HAL_OK, "wrap");
    node_imu_config_default(&ic);
    ic.imu.drdy_line = LINE;
    ic.imu.gyro_fs = IMU_GYRO_500;
    ic.imu.acc_fs = IMU_ACC_4G;
    CHECK(node_imu_setup(&f->src, &ic, &f->hi2c, &g, &f->hclk, &f->hw.src[0]) == HAL_OK, "source");
    node_config_default(&cfg, NODE_ID);
    cfg.rate_hz = 200;
    CHECK(node_init(&f->n, &f->hw, &cfg, f->clk.now_us) == NODE_OK, "node_init");
    fx_collect(f);
    fx_run_until(f, T0_US + 1000000u);
    for (uint32_t d = 0; d < 2u; d++) { /* a poll's GPIO calls: the wait, the drain */
        const uint64_t t = f->clk.now_us;
        uint16_t errs0 = 0, errs1 = 0;
        node_get_counters(&f->n, &errs0, NULL, NULL);
        const uint32_t inj = flt.injected;
        hal_fault_arm(&flt, d, 1, HAL_ERR_IO);
        fx_run_until(f, t + 100000u);
        node_get_counters(&f->n, &errs1, NULL, NULL);
        check_frames(f, log_index_at(f, t), f->nlog, &c);
        CHECK(flt.injected == inj + 1u, "fault %u injected", d);
        /* the first wait fails: FAILED; a failing drain call only ends the drain */
        CHECK(d == 0u ? (c.invalid == 1u && errs1 == errs0 + 1u) : c.invalid == 0u,
              "GPIO fault at call %u: %u invalid, %u sensor errors", d, c.invalid,
              (unsigned)(errs1 - errs0));
        CHECK(c.valid >= 18u && c.incl_max < INCL_BOUND, "stream goes on: %u valid", c.valid);
    }
    CHECK(f->src.inits == 1u && node_get_state(&f->n) == CANP_STATE_RUN, "inits %u", f->src.inits);
}

/* Setup arguments; a sensor absent at boot: FAULT, then found by the node's retries. */
static void test_node_imu_setup_and_absent_sensor(void)
{
    fixture *f = &fx_storage;
    node_imu_config ic;
    node_source s;
    node_config cfg;
    census c;
    fx_setup(f, 0);
    node_imu_config_default(&ic);
    CHECK(node_imu_setup(NULL, &ic, &f->hi2c, &f->hgpio, &f->hclk, &s) == HAL_ERR_ARG &&
              node_imu_setup(&f->src, NULL, &f->hi2c, &f->hgpio, &f->hclk, &s) == HAL_ERR_ARG &&
              node_imu_setup(&f->src, &ic, NULL, &f->hgpio, &f->hclk, &s) == HAL_ERR_ARG &&
              node_imu_setup(&f->src, &ic, &f->hi2c, NULL, &f->hclk, &s) == HAL_ERR_ARG &&
              node_imu_setup(&f->src, &ic, &f->hi2c, &f->hgpio, NULL, &s) == HAL_ERR_ARG &&
              node_imu_setup(&f->src, &ic, &f->hi2c, &f->hgpio, &f->hclk, NULL) == HAL_ERR_ARG,
          "NULL arguments");
    ic.fixed = 2;
    CHECK(node_imu_setup(&f->src, &ic, &f->hi2c, &f->hgpio, &f->hclk, &s) == HAL_ERR_ARG,
          "fixed 2");
    node_imu_config_default(&ic);
    ic.fus_f.init_samples = 0;
    CHECK(node_imu_setup(&f->src, &ic, &f->hi2c, &f->hgpio, &f->hclk, &s) == HAL_ERR_ARG,
          "bad float fusion configuration");
    node_imu_config_default(&ic);
    ic.fixed = 1;
    ic.fus_q.kp = -1;
    CHECK(node_imu_setup(&f->src, &ic, &f->hi2c, &f->hgpio, &f->hclk, &s) == HAL_ERR_ARG,
          "bad Q24 fusion configuration");
    node_imu_config_default(&ic);
    ic.imu.max_failures = 0;
    CHECK(node_imu_setup(&f->src, &ic, &f->hi2c, &f->hgpio, &f->hclk, &s) == HAL_ERR_ARG,
          "bad driver configuration");
    node_imu_config_default(&ic);
    ic.imu.dlpf_cfg = 0; /* 8 kHz / (1 + 4) = 1.6 kHz: offered at the node's 1000 Hz */
    CHECK(node_imu_setup(&f->src, &ic, &f->hi2c, &f->hgpio, &f->hclk, &s) == HAL_OK &&
              s.max_rate_hz == 1000u,
          "1.6 kHz IMU: max rate %u", s.max_rate_hz);

    fx_setup(f, 0);
    hal_mock_i2c_detach(&f->model.dev);
    node_config_default(&cfg, NODE_ID);
    cfg.rate_hz = 200;
    CHECK(node_init(&f->n, &f->hw, &cfg, f->clk.now_us) == NODE_OK, "node_init");
    fx_collect(f);
    CHECK(node_get_state(&f->n) == CANP_STATE_FAULT, "FAULT with the sensor absent");
    fx_run_until(f, T0_US + 600000u);
    hal_mock_i2c_attach(&f->model.dev);
    fx_run_until(f, T0_US + 2000000u);
    check_frames(f, log_index_at(f, T0_US + 600000u), f->nlog, &c);
    CHECK(c.valid > 150u && c.incl_max < INCL_BOUND,
          "after the sensor appeared: %u valid, %.3f deg", c.valid, c.incl_max * RAD2DEG);
    CHECK(f->src.inits >= 3u && node_get_state(&f->n) == CANP_STATE_RUN, "inits %u, state %u",
          f->src.inits, node_get_state(&f->n));
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {
        TEST(test_node_imu_float),           TEST(test_node_imu_fixed),
        TEST(test_node_imu_accel_tolerance), TEST(test_node_imu_clock_mismatch),
        TEST(test_node_imu_gpio_faults),     TEST(test_node_imu_setup_and_absent_sensor),
    };
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
