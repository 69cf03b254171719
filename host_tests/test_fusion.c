/* SPDX-License-Identifier: MIT */
/**
 * @file test_fusion.c
 * @brief Tests of the fusion filter (float and Q24): analytic motions, errors, real data.
 *
 * Real data (read from ../shared/data, SKIP when absent):
 * - broad_07_fast_rotation_B_excerpt.csv: BROAD, the Berlin Robust
 *   Orientation Estimation Assessment Dataset, D. Laidig, M. Caruso,
 *   A. Cereatti, T. Seel, "BROAD - A Benchmark for Robust Inertial
 *   Orientation Estimation", Data 6(7):72, 2021,
 *   https://doi.org/10.3390/data6070072, data recorded by Kai Brands,
 *   licence CC BY 4.0; excerpt t = 22.0 - 54.0 s of trial 07 (see the data
 *   README for the changes).  The optical quaternion opt_q (sensor to ENU)
 *   is the truth for the inclination error.
 * - xio_fusion_sensor_data.csv: x-io Technologies Fusion example data, MIT
 *   licence, (c) 2021 x-io Technologies; no truth: continuity, finiteness,
 *   drift at rest.
 *
 * Inclination error: the angle between the estimated and the true up
 * direction in the sensor frame, R(q)^T e_z (heading-free), computed in
 * double from the quaternions.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fusion.h"
#include "test_quat.h"
#include "testlib.h"

#define PI      3.14159265358979323846
#define RAD2DEG (180.0 / PI)
#define Q24     16777216.0

/* ---- helpers ---- */

static void up_of(const double q[4], double v[3])
{
    v[0] = 2.0 * (q[1] * q[3] - q[0] * q[2]);
    v[1] = 2.0 * (q[2] * q[3] + q[0] * q[1]);
    v[2] = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]);
}

static double angle_between(const double a[3], const double b[3])
{
    double c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    return atan2(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]),
                 a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

/* Inclination error (rad) between two quaternions (any norm). */
static double incl_err(const double qa[4], const double qb[4])
{
    double va[3];
    double vb[3];
    up_of(qa, va);
    up_of(qb, vb);
    return angle_between(va, vb);
}

/* Rotation angle (rad) between two unit quaternions: 2 atan2(|vec(conj(a) b)|, |w|). */
static double quat_angle(const double a[4], const double b[4])
{
    double w = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    double x = a[0] * b[1] - a[1] * b[0] - a[2] * b[3] + a[3] * b[2];
    double y = a[0] * b[2] + a[1] * b[3] - a[2] * b[0] - a[3] * b[1];
    double z = a[0] * b[3] - a[1] * b[2] + a[2] * b[1] - a[3] * b[0];
    return 2.0 * atan2(sqrt(x * x + y * y + z * z), fabs(w));
}

/* Angle (rad) between the estimated up direction and a measured specific force. */
static double incl_to_acc(const double q[4], const double a[3])
{
    double v[3];
    up_of(q, v);
    return angle_between(v, a);
}

/* acc (g) measured at rest in orientation q: R(q)^T e_z. */
static void acc_at_rest(const double q[4], double a[3])
{
    up_of(q, a);
}

static void cfg_q_from_f(const fusion_config_f *c, fusion_config_q *q)
{
    q->kp = (int32_t)lrint(c->kp * Q24);
    q->kp_rest = (int32_t)lrint(c->kp_rest * Q24);
    q->k_bias = (int32_t)lrint(c->k_bias * Q24);
    q->rest_gyro = (int32_t)lrint(c->rest_gyro * Q24);
    q->rest_acc = (int32_t)lrint(c->rest_acc * Q24);
    q->rest_norm = (int32_t)lrint(c->rest_norm * Q24);
    q->acc_reject = (int32_t)lrint(c->acc_reject * Q24);
    q->rest_time_us = c->rest_time_us;
    q->max_dt_us = c->max_dt_us;
    q->init_samples = c->init_samples;
}

/* Both filters side by side. */
typedef struct {
    fusion_f f;
    fusion_q q;
    int st_f;
    int st_q;
} pair;

static void pair_init(pair *p, const fusion_config_f *c)
{
    fusion_config_q cq;
    cfg_q_from_f(c, &cq);
    CHECK(fusion_init_f(&p->f, c) == FUSION_OK, "init_f");
    CHECK(fusion_init_q(&p->q, &cq) == FUSION_OK, "init_q");
}

static void pair_update(pair *p, uint64_t t_us, const double g[3], const double a[3])
{
    float gf[3];
    float af[3];
    int32_t gq[3];
    int32_t aq[3];
    int i;
    for (i = 0; i < 3; i++) {
        gf[i] = (float)g[i];
        af[i] = (float)a[i];
        gq[i] = (int32_t)lrint(g[i] * Q24);
        aq[i] = (int32_t)lrint(a[i] * Q24);
    }
    p->st_f = fusion_update_f(&p->f, t_us, gf, af);
    p->st_q = fusion_update_q(&p->q, t_us, gq, aq);
}

/* One 200 Hz sample (sample k at 1 s + 5 ms k) into both filters; 1 when both took it. */
static int pair_step(pair *p, uint32_t k, const double g[3], const double a[3])
{
    pair_update(p, 1000000u + 5000u * (uint64_t)k, g, a);
    return p->st_f == FUSION_OK && p->st_q == FUSION_OK;
}

static void quat_f(const pair *p, double q[4])
{
    int i;
    for (i = 0; i < 4; i++) {
        q[i] = p->f.q[i];
    }
}

static void quat_q(const pair *p, double q[4])
{
    int i;
    for (i = 0; i < 4; i++) {
        q[i] = p->q.q[i] / Q24;
    }
}

/* The larger |g_ref - want| of the two filters, g. */
static double pair_gref_err(const pair *p, double want)
{
    return fmax(fabs(p->f.g_ref - want), fabs(p->q.g_ref / Q24 - want));
}

/* The angle of each filter's up from the direction a (the accelerometer's vertical), degrees. */
static void pair_up_err(const pair *p, const double a[3], double *df, double *dq)
{
    double qf[4];
    double qq[4];
    quat_f(p, qf);
    quat_q(p, qq);
    *df = incl_to_acc(qf, a) * RAD2DEG;
    *dq = incl_to_acc(qq, a) * RAD2DEG;
}

/* The largest |bias - want| of the two filters over the three components, rad/s. */
static double pair_bias_err(const pair *p, const double want[3])
{
    double e = 0.0;
    for (int j = 0; j < 3; j++) {
        e = fmax(e, fmax(fabs(p->f.bias[j] - want[j]), fabs(p->q.bias[j] / Q24 - want[j])));
    }
    return e;
}

/* ---- argument and state checks ---- */

static void test_config_errors(void)
{
    fusion_config_f c;
    fusion_config_q cq;
    fusion_f f;
    fusion_q q;
    fusion_config_default_f(&c);
    fusion_config_default_q(&cq);
    CHECK(fusion_init_f(NULL, &c) == FUSION_ERR_ARG, "NULL state");
    CHECK(fusion_init_f(&f, NULL) == FUSION_ERR_ARG, "NULL cfg");
    CHECK(fusion_init_q(NULL, &cq) == FUSION_ERR_ARG, "NULL state q");
    c.init_samples = 0;
    CHECK(fusion_init_f(&f, &c) == FUSION_ERR_ARG, "init_samples 0");
    c.init_samples = FUSION_INIT_MAX + 1u;
    CHECK(fusion_init_f(&f, &c) == FUSION_ERR_ARG, "init_samples too many");
    fusion_config_default_f(&c);
    c.kp = -1.0f;
    CHECK(fusion_init_f(&f, &c) == FUSION_ERR_ARG, "negative kp");
    c.kp = 10.5f;
    CHECK(fusion_init_f(&f, &c) == FUSION_ERR_ARG, "kp above 10");
    c.kp = NAN;
    CHECK(fusion_init_f(&f, &c) == FUSION_ERR_ARG, "NaN kp");
    fusion_config_default_f(&c);
    c.max_dt_us = 200000;
    CHECK(fusion_init_f(&f, &c) == FUSION_ERR_ARG, "max_dt above 100 ms");
    fusion_config_default_f(&c);
    c.rest_norm = 1.01f;
    CHECK(fusion_init_f(&f, &c) == FUSION_ERR_ARG, "rest_norm above 1");
    c.rest_norm = NAN;
    CHECK(fusion_init_f(&f, &c) == FUSION_ERR_ARG, "NaN rest_norm");
    c.rest_norm = 1.0f;
    CHECK(fusion_init_f(&f, &c) == FUSION_OK, "rest_norm 1");
    cq.rest_norm = -1;
    CHECK(fusion_init_q(&q, &cq) == FUSION_ERR_ARG, "negative rest_norm q");
    fusion_config_default_q(&cq);
    cq.k_bias = -1;
    CHECK(fusion_init_q(&q, &cq) == FUSION_ERR_ARG, "negative k_bias q");
    fusion_config_default_q(&cq);
    cq.max_dt_us = 0;
    CHECK(fusion_init_q(&q, &cq) == FUSION_ERR_ARG, "max_dt 0 q");
    /* the Q24 defaults are the float defaults rounded */
    fusion_config_default_f(&c);
    fusion_config_default_q(&cq);
    CHECK(cq.kp == (int32_t)lrint(c.kp * Q24) &&
              cq.acc_reject == (int32_t)lrint(c.acc_reject * Q24) &&
              cq.rest_norm == (int32_t)lrint(c.rest_norm * Q24) && c.rest_norm == 0.25f,
          "Q24 defaults");
    CHECK(FUSION_Q24(-0.25) == -4194304 && FUSION_Q24(1.0) == FUSION_Q24_ONE, "FUSION_Q24");
}

static void test_update_errors(void)
{
    fusion_config_f c;
    fusion_f f;
    fusion_q q;
    fusion_config_q cq;
    float g[3] = {0.0f, 0.0f, 0.0f};
    float a[3] = {0.0f, 0.0f, 1.0f};
    int32_t gq[3] = {0, 0, 0};
    int32_t aq[3] = {0, 0, FUSION_Q24_ONE};
    float qo[4];
    int32_t qq[4];
    uint32_t i;
    fusion_config_default_f(&c);
    fusion_config_default_q(&cq);
    CHECK(fusion_init_f(&f, &c) == FUSION_OK, "init");
    CHECK(fusion_init_q(&q, &cq) == FUSION_OK, "init q");
    CHECK(fusion_update_f(NULL, 1, g, a) == FUSION_ERR_ARG, "NULL");
    CHECK(fusion_update_f(&f, 1, NULL, a) == FUSION_ERR_ARG, "NULL gyro");
    CHECK(fusion_update_q(&q, 1, gq, NULL) == FUSION_ERR_ARG, "NULL acc q");
    CHECK(fusion_quat_f(&f, qo) == FUSION_PENDING, "no output before start");
    CHECK(fusion_quat_q(NULL, qq) == FUSION_ERR_ARG, "quat NULL");
    for (i = 0; i < c.init_samples; i++) {
        int want = i + 1u < c.init_samples ? FUSION_PENDING : FUSION_OK;
        CHECK(fusion_update_f(&f, 1000u + 5000u * i, g, a) == want, "start %u", i);
        CHECK(fusion_update_q(&q, 1000u + 5000u * i, gq, aq) == want, "start q %u", i);
    }
    CHECK(fusion_quat_f(&f, qo) == FUSION_OK, "output after start");
    {
        fusion_f before = f;
        fusion_q before_q = q;
        uint64_t t = f.t_prev_us;
        g[1] = NAN;
        CHECK(fusion_update_f(&f, t + 5000u, g, a) == FUSION_ERR_INPUT, "NaN gyro");
        g[1] = INFINITY;
        CHECK(fusion_update_f(&f, t + 5000u, g, a) == FUSION_ERR_INPUT, "inf gyro");
        g[1] = 0.0f;
        a[0] = 40.0f;
        CHECK(fusion_update_f(&f, t + 5000u, g, a) == FUSION_ERR_INPUT, "acc out of range");
        a[0] = 0.0f;
        gq[2] = 61 * FUSION_Q24_ONE;
        CHECK(fusion_update_q(&q, t + 5000u, gq, aq) == FUSION_ERR_INPUT, "gyro out of range q");
        gq[2] = 0;
        CHECK(fusion_update_f(&f, t, g, a) == FUSION_ERR_TIME, "same timestamp");
        CHECK(fusion_update_q(&q, t - 1u, gq, aq) == FUSION_ERR_TIME, "earlier timestamp q");
        CHECK(memcmp(before.q, f.q, sizeof(f.q)) == 0 &&
                  memcmp(before.bias, f.bias, sizeof(f.bias)) == 0 &&
                  before.t_prev_us == f.t_prev_us && before.n == f.n && before.rest_us == f.rest_us,
              "state unchanged by rejected samples");
        CHECK(memcmp(before_q.q, q.q, sizeof(q.q)) == 0 &&
                  memcmp(before_q.bias, q.bias, sizeof(q.bias)) == 0 &&
                  before_q.t_prev_us == q.t_prev_us && before_q.n == q.n,
              "state unchanged by rejected samples q");
    }
}

/* ---- analytic motions ---- */

/* Level start, then at rest in a set of tilts: the start gives the tilt exactly. */
static void test_initial_attitude(void)
{
    static const double tilts[][4] = {
        {1, 0, 0, 0},
        {0.9238795325112867, 0.3826834323650898, 0, 0}, /* 45 deg about x */
        {0.7071067811865476, 0, 0.7071067811865476, 0}, /* 90 deg about y */
        {0.5, 0.5, 0.5, 0.5},                           /* 120 deg about (1,1,1) */
        {0, 1, 0, 0},                                   /* upside down */
        {0.0087265354983739, 0.9999619230641713, 0, 0}, /* 179 deg about x */
        {0.8660254037844387, 0, 0.3535533905932738, -0.3535533905932738}, /* 60 deg, mixed */
    };
    fusion_config_f c;
    size_t k;
    fusion_config_default_f(&c);
    for (k = 0; k < sizeof(tilts) / sizeof(tilts[0]); k++) {
        pair p;
        double a[3];
        double g[3] = {0, 0, 0};
        double qf[4];
        double qq[4];
        uint32_t i;
        acc_at_rest(tilts[k], a);
        pair_init(&p, &c);
        for (i = 0; i < c.init_samples; i++) {
            pair_update(&p, 10000u + 5000u * i, g, a);
        }
        CHECK(p.st_f == FUSION_OK && p.st_q == FUSION_OK, "tilt %zu started", k);
        quat_f(&p, qf);
        quat_q(&p, qq);
        CHECK(incl_err(qf, tilts[k]) < 1e-5, "tilt %zu float: %g rad", k, incl_err(qf, tilts[k]));
        CHECK(incl_err(qq, tilts[k]) < 1e-5, "tilt %zu fixed: %g rad", k, incl_err(qq, tilts[k]));
    }
}

/* Pure gyro integration (kp = 0) of a constant rate with jittered and missing
 * samples against the closed form q(t) = q0 (x) exp(w t / 2). */
static void test_constant_rate_integration(void)
{
    static const double w[][3] = {{2.0, 0, 0}, {0, -3.0, 0}, {0, 0, 20.0}, {1.0, -2.0, 5.0}};
    fusion_config_f c;
    size_t k;
    fusion_config_default_f(&c);
    c.kp = 0.0f;
    c.kp_rest = 0.0f;
    c.init_samples = 1;
    for (k = 0; k < sizeof(w) / sizeof(w[0]); k++) {
        pair p;
        const double a[3] = {0, 0, 1};
        double n = sqrt(w[k][0] * w[k][0] + w[k][1] * w[k][1] + w[k][2] * w[k][2]);
        double worst_f = 0;
        double worst_q = 0;
        uint64_t t0 = 1000000;
        uint64_t t = t0;
        uint32_t i;
        unsigned seed = 12345u;
        pair_init(&p, &c);
        pair_update(&p, t, w[k], a);
        for (i = 0; i < 400; i++) {
            double truth[4];
            double qf[4];
            double qq[4];
            double ang;
            seed = seed * 1103515245u + 12345u;
            t += 5000u + (seed >> 16) % 401u - 200u; /* +-200 us jitter */
            if (i % 37u == 5u) {
                t += 10000u; /* two missed samples */
            }
            pair_update(&p, t, w[k], a);
            ang = n * (double)(t - t0) * 1e-6;
            truth[0] = cos(ang / 2);
            truth[1] = sin(ang / 2) * w[k][0] / n;
            truth[2] = sin(ang / 2) * w[k][1] / n;
            truth[3] = sin(ang / 2) * w[k][2] / n;
            quat_f(&p, qf);
            quat_q(&p, qq);
            if (quat_angle(qf, truth) > worst_f) {
                worst_f = quat_angle(qf, truth);
            }
            if (quat_angle(qq, truth) > worst_q) {
                worst_q = quat_angle(qq, truth);
            }
        }
        /* the second-order step errs by |h|^3/6 per step at most, h = |w| dt / 2 */
        CHECK(worst_f < 2e-4, "rate %zu float: %g rad", k, worst_f);
        CHECK(worst_q < 2e-4, "rate %zu fixed: %g rad", k, worst_q);
        test_figure("constant rate integration",
                    "|w| %.2f rad/s, 2 s: float %.2e rad, fixed %.2e rad", n, worst_f, worst_q);
    }
}

/* At rest with a gyro bias and noise: the bias estimate converges. */
static void test_bias_at_rest(void)
{
    const double bias[3] = {0.01, -0.02, 0.005};
    const double q0[4] = {0.9659258262890683, 0.2588190451025208, 0, 0}; /* 30 deg about x */
    fusion_config_f c;
    pair p;
    double a[3];
    uint64_t t = 0;
    uint32_t i;
    unsigned seed = 99u;
    int j;
    fusion_config_default_f(&c);
    acc_at_rest(q0, a);
    pair_init(&p, &c);
    for (i = 0; i < 200u * 20u; i++) {
        double g[3];
        double an[3];
        for (j = 0; j < 3; j++) {
            seed = seed * 1103515245u + 12345u;
            g[j] = bias[j] + 0.002 * (((double)((seed >> 8) & 0xFFFF) / 65535.0) - 0.5);
            an[j] = a[j];
        }
        t += 5000u;
        pair_update(&p, t, g, an);
    }
    for (j = 0; j < 3; j++) {
        CHECK(fabs(p.f.bias[j] - bias[j]) < 2e-4, "bias[%d] float %g want %g", j, p.f.bias[j],
              bias[j]);
        CHECK(fabs(p.q.bias[j] / Q24 - bias[j]) < 2e-4, "bias[%d] fixed %g", j, p.q.bias[j] / Q24);
    }
    CHECK(p.f.at_rest && p.q.at_rest, "rest detected");
    {
        double qf[4];
        quat_f(&p, qf);
        CHECK(incl_err(qf, q0) < 1e-3, "inclination held at rest: %g rad", incl_err(qf, q0));
    }
}

/* A timestamp gap beyond max_dt is not integrated and is counted. */
static void test_gap(void)
{
    fusion_config_f c;
    pair p;
    const double g[3] = {0, 0, 1.0};
    const double a[3] = {0, 0, 1};
    double q1[4];
    double q2[4];
    fusion_config_default_f(&c);
    c.init_samples = 1;
    c.kp = 0.0f;
    pair_init(&p, &c);
    pair_update(&p, 1000, g, a);
    pair_update(&p, 6000, g, a);
    quat_f(&p, q1);
    pair_update(&p, 6000u + c.max_dt_us + 1u, g, a);
    quat_f(&p, q2);
    CHECK(p.f.gaps == 1 && p.q.gaps == 1, "gap counted");
    CHECK(quat_angle(q1, q2) < 1e-7, "no rotation over a gap: %g", quat_angle(q1, q2));
    pair_update(&p, 6000u + c.max_dt_us + 10001u, g, a);
    quat_f(&p, q1);
    CHECK(fabs(quat_angle(q1, q2) - 0.01) < 1e-5, "integration resumes: %g", quat_angle(q1, q2));
}

/* A gap step (dt > max_dt) moves q neither by the gyro nor by the accelerometer
 * correction (fusion.h step 2): after a 0.2 s gap with the accelerometer tilted by
 * 5.7 deg (0.1 rad) q is unchanged; the next 5 ms step corrects it by kp dt sin(0.1)
 * towards the measurement (the correction's rotation angle within 1 %). */
static void test_gap_correction(void)
{
    fusion_config_f c;
    pair p;
    const double g[3] = {0, 0, 0};
    const double level[3] = {0, 0, 1};
    const double tilted[3] = {0, sin(0.1), cos(0.1)}; /* 0.1 rad about x */
    double q1[4];
    double q2[4];
    double qq1[4];
    double qq2[4];
    double want;
    uint32_t i;
    fusion_config_default_f(&c);
    c.kp = 2.0f;
    pair_init(&p, &c);
    for (i = 0; i < c.init_samples; i++) {
        pair_update(&p, 1000u + 5000u * i, g, level);
    }
    quat_f(&p, q1);
    quat_q(&p, qq1);
    pair_update(&p, 1000u + 5000u * (c.init_samples - 1u) + 200000u, g, tilted);
    quat_f(&p, q2);
    quat_q(&p, qq2);
    CHECK(p.st_f == FUSION_OK && p.st_q == FUSION_OK && p.f.gaps == 1 && p.q.gaps == 1,
          "gap step accepted and counted");
    CHECK(quat_angle(q1, q2) == 0.0 && quat_angle(qq1, qq2) == 0.0,
          "q unchanged by the gap step: float %g fixed %g rad", quat_angle(q1, q2),
          quat_angle(qq1, qq2));
    CHECK(!p.f.at_rest && !p.q.at_rest, "not at rest (rest time not reached)");
    pair_update(&p, 1000u + 5000u * (c.init_samples - 1u) + 205000u, g, tilted);
    quat_f(&p, q1);
    quat_q(&p, qq1);
    want = 2.0 * 0.005 * sin(0.1); /* kp dt |e| */
    CHECK(fabs(quat_angle(q1, q2) - want) < 0.01 * want &&
              fabs(quat_angle(qq1, qq2) - want) < 0.01 * want,
          "correction after the gap: float %g fixed %g rad, want %g", quat_angle(q1, q2),
          quat_angle(qq1, qq2), want);
    CHECK(incl_to_acc(q1, tilted) < 0.1 && incl_to_acc(qq1, tilted) < 0.1,
          "towards the measurement: float %g fixed %g rad", incl_to_acc(q1, tilted),
          incl_to_acc(qq1, tilted));
}

/* Tilt recovery: started level, then held at 40 deg: the correction converges. */
static void test_tilt_recovery(void)
{
    const double q0[4] = {0.9396926207859084, 0, 0.3420201433256687, 0}; /* 40 deg about y */
    fusion_config_f c;
    pair p;
    const double g[3] = {0, 0, 0};
    const double level[3] = {0, 0, 1};
    double a[3];
    double qf[4];
    double qq[4];
    uint64_t t = 0;
    uint32_t i;
    fusion_config_default_f(&c);
    acc_at_rest(q0, a);
    pair_init(&p, &c);
    for (i = 0; i < c.init_samples; i++) {
        t += 5000u;
        pair_update(&p, t, g, level);
    }
    for (i = 0; i < 200u * 5u; i++) { /* 5 s: rest gain after 0.5 s */
        t += 5000u;
        pair_update(&p, t, g, a);
    }
    quat_f(&p, qf);
    quat_q(&p, qq);
    CHECK(incl_err(qf, q0) < 0.2 / RAD2DEG, "float converged: %g deg", incl_err(qf, q0) * RAD2DEG);
    CHECK(incl_err(qq, q0) < 0.2 / RAD2DEG, "fixed converged: %g deg", incl_err(qq, q0) * RAD2DEG);
}

/* ---- large zero-rate offsets (MPU-6050: +-20 deg/s initial tolerance) ---- */

#define DEG2RAD (PI / 180.0)

/* Uniform noise in [-amp, amp] from a linear congruential generator. */
static double noise(unsigned *seed, double amp)
{
    *seed = *seed * 1103515245u + 12345u;
    return amp * (2.0 * ((double)((*seed >> 8) & 0xFFFF) / 65535.0) - 1.0);
}

/* Rotation angle about the vertical between two orientations (heading change, rad):
 * the angle of the rotation b a^-1 in the world frame projected on z, from the
 * quaternion (w, z) of b conj(a). */
static double heading_change(const double a[4], const double b[4])
{
    /* p = b (x) conj(a) */
    double w = b[0] * a[0] + b[1] * a[1] + b[2] * a[2] + b[3] * a[3];
    double z = -b[0] * a[3] + b[1] * a[2] - b[2] * a[1] + b[3] * a[0];
    return fabs(2.0 * atan2(z, w));
}

typedef struct {
    double incl_f, incl_q; /* worst inclination error after the settle time, deg */
    double yaw_f, yaw_q;   /* heading drift from the settle time to the end, deg/s */
    double bias_f, bias_q; /* worst bias component error at the end, rad/s */
    double end_f, end_q;   /* inclination error at the end, deg */
    double dir_f, dir_q;   /* angle of the estimated up to the direction of u + zero_g at the
                              end (the accelerometer's own vertical), deg */
    int rest_f, rest_q;    /* at_rest at the end */
    int ok;                /* every update returned FUSION_OK after the start */
} offset_result;

/* Orientation of the moving start: about x by 0.5 sin(2 pi t) rad (t < 1 s), then q0
 * reached by... the motion ends at angle 0, so the sensor rests at q0 afterwards. */
static void start_motion(double t, double q[4], double w[3])
{
    double ang = t < 1.0 ? 0.5 * sin(2.0 * PI * t) : 0.0;
    double rate = t < 1.0 ? 0.5 * 2.0 * PI * cos(2.0 * PI * t) : 0.0;
    q[0] = cos(ang / 2.0);
    q[1] = sin(ang / 2.0);
    q[2] = 0.0;
    q[3] = 0.0;
    w[0] = rate;
    w[1] = 0.0;
    w[2] = 0.0;
}

/* A sensor at rest in q0 (after a 1 s rocking about x when moving_start), gyro with a
 * constant zero-rate offset (rad/s) and +-0.002 rad/s noise, accelerometer with
 * +-0.002 g noise, 200 Hz for dur_s; errors measured from settle_s on. */
/* Accelerometer error of run_offset: a_measured = scale (a + zero_g), g; none by default. */
static double acc_zero_g[3];
static double acc_scale = 1.0;
static double acc_noise_amp = 0.002; /* g, uniform noise of run_offset's accelerometer */

static void run_offset(const double q0[4], const double off[3], int moving_start, double dur_s,
                       double settle_s, offset_result *r)
{
    fusion_config_f c;
    pair p;
    double qs_f[4] = {1, 0, 0, 0};
    double qs_q[4] = {1, 0, 0, 0};
    unsigned seed = 4242u;
    uint32_t n = (uint32_t)(dur_s * 200.0 + 0.5);
    uint32_t k;
    int j;
    memset(r, 0, sizeof(*r));
    r->ok = 1;
    fusion_config_default_f(&c);
    pair_init(&p, &c);
    for (k = 0; k < n; k++) {
        double t = k * 0.005;
        double qt[4] = {1, 0, 0, 0};
        double wb[3] = {0, 0, 0};
        double g[3];
        double a[3];
        if (moving_start) {
            double qm[4];
            start_motion(t, qm, wb);
            /* q0 (x) qm: the rocking is about the sensor's x axis */
            qt[0] = q0[0] * qm[0] - q0[1] * qm[1] - q0[2] * qm[2] - q0[3] * qm[3];
            qt[1] = q0[0] * qm[1] + q0[1] * qm[0] + q0[2] * qm[3] - q0[3] * qm[2];
            qt[2] = q0[0] * qm[2] - q0[1] * qm[3] + q0[2] * qm[0] + q0[3] * qm[1];
            qt[3] = q0[0] * qm[3] + q0[1] * qm[2] - q0[2] * qm[1] + q0[3] * qm[0];
        } else {
            memcpy(qt, q0, sizeof(qt));
        }
        acc_at_rest(qt, a);
        for (j = 0; j < 3; j++) {
            g[j] = wb[j] + off[j] + noise(&seed, 0.002);
            a[j] = acc_scale * (a[j] + acc_zero_g[j]) + noise(&seed, acc_noise_amp);
        }
        pair_step(&p, k, g, a);
        if (p.st_f == FUSION_PENDING && p.st_q == FUSION_PENDING) {
            continue;
        }
        if (p.st_f != FUSION_OK || p.st_q != FUSION_OK) {
            r->ok = 0;
            continue;
        }
        if (t >= settle_s) {
            double qf[4];
            double qq[4];
            double ef;
            double eq;
            quat_f(&p, qf);
            quat_q(&p, qq);
            if (r->incl_f == 0.0 && r->incl_q == 0.0 && qs_f[0] == 1.0 && qs_f[1] == 0.0) {
                memcpy(qs_f, qf, sizeof(qf));
                memcpy(qs_q, qq, sizeof(qq));
            }
            ef = incl_err(qf, qt) * RAD2DEG;
            eq = incl_err(qq, qt) * RAD2DEG;
            r->incl_f = ef > r->incl_f ? ef : r->incl_f;
            r->end_f = ef;
            r->end_q = eq;
            r->incl_q = eq > r->incl_q ? eq : r->incl_q;
            if (k + 1u == n) {
                double u[3];
                acc_at_rest(qt, u);
                for (j = 0; j < 3; j++) {
                    u[j] += acc_zero_g[j];
                }
                r->dir_f = incl_to_acc(qf, u) * RAD2DEG;
                r->dir_q = incl_to_acc(qq, u) * RAD2DEG;
                r->yaw_f = heading_change(qs_f, qf) * RAD2DEG / (t - settle_s);
                r->yaw_q = heading_change(qs_q, qq) * RAD2DEG / (t - settle_s);
            }
        }
    }
    for (j = 0; j < 3; j++) {
        double ef = fabs(p.f.bias[j] - off[j]);
        double eq = fabs(p.q.bias[j] / Q24 - off[j]);
        r->bias_f = ef > r->bias_f ? ef : r->bias_f;
        r->bias_q = eq > r->bias_q ? eq : r->bias_q;
    }
    r->rest_f = p.f.at_rest;
    r->rest_q = p.q.at_rest;
}

/* Still from power-on, and rocking during the start then still, with offsets of 10
 * and 20 deg/s on each axis and mixed ones up to the datasheet's 20 deg/s: the bias
 * is learned (at the start, or after the rest time), the inclination stays within
 * 1 deg after the settle time and the heading drifts less than 0.01 deg/s. */
static void test_large_offsets(void)
{
    static const double offs[][3] = {{10, 0, 0},    {0, 10, 0},  {0, 0, 10},      {20, 0, 0},
                                     {0, 20, 0},    {0, 0, 20},  {-20, -20, -20}, {20, -20, 20},
                                     {-10, 15, 20}, {-20, 0, 10}};
    static const double tilts[][4] = {
        {1, 0, 0, 0},
        {0.8660254037844387, 0, 0.3535533905932738, -0.3535533905932738}, /* 60 deg, mixed */
    };
    size_t k;
    size_t m;
    int moving;
    for (moving = 0; moving < 2; moving++) {
        for (m = 0; m < sizeof(tilts) / sizeof(tilts[0]); m++) {
            double worst_i = 0;
            double worst_y = 0;
            double worst_b = 0;
            for (k = 0; k < sizeof(offs) / sizeof(offs[0]); k++) {
                double off[3];
                offset_result r;
                int j;
                /* the settle time: the rest time after the start (0.16 s) or after the
                 * rocking (1 s), plus the correction's convergence */
                double settle = moving ? 4.0 : 1.0;
                for (j = 0; j < 3; j++) {
                    off[j] = offs[k][j] * DEG2RAD;
                }
                run_offset(tilts[m], off, moving, 30.0, settle, &r);
                CHECK(r.ok, "%s tilt %zu offset %zu: a sample rejected",
                      moving ? "moving" : "still", m, k);
                CHECK(r.rest_f && r.rest_q, "%s tilt %zu offset %zu: no rest (float %d fixed %d)",
                      moving ? "moving" : "still", m, k, r.rest_f, r.rest_q);
                CHECK(r.bias_f < 1e-3 && r.bias_q < 1e-3,
                      "%s tilt %zu offset %zu: bias error float %g fixed %g rad/s",
                      moving ? "moving" : "still", m, k, r.bias_f, r.bias_q);
                CHECK(r.incl_f < 1.0 && r.incl_q < 1.0,
                      "%s tilt %zu offset %zu: inclination float %g fixed %g deg",
                      moving ? "moving" : "still", m, k, r.incl_f, r.incl_q);
                CHECK(r.yaw_f < 0.01 && r.yaw_q < 0.01,
                      "%s tilt %zu offset %zu: heading drift float %g fixed %g deg/s",
                      moving ? "moving" : "still", m, k, r.yaw_f, r.yaw_q);
                worst_i = fmax(worst_i, fmax(r.incl_f, r.incl_q));
                worst_y = fmax(worst_y, fmax(r.yaw_f, r.yaw_q));
                worst_b = fmax(worst_b, fmax(r.bias_f, r.bias_q));
            }
            test_figure("large offsets",
                        "%s start, tilt %zu, 10 offsets of 10-20 deg/s, 30 s: worst inclination "
                        "%.3f deg after %s, heading drift %.4f deg/s, bias error %.1e rad/s",
                        moving ? "rocking" : "still", m, worst_i, moving ? "4 s" : "1 s", worst_y,
                        worst_b);
        }
    }
}

/* The orientation whose up direction in the sensor frame is the unit vector u: the shortest
 * rotation taking u onto +z. */
static void q_up(const double u[3], double q[4])
{
    const double n = sqrt(2.0 * (1.0 + u[2]));
    q[0] = n / 2.0;
    q[1] = u[1] / n;
    q[2] = -u[0] / n;
    q[3] = 0.0;
}

/* One accelerometer-error run (see test_accel_errors); returns 1 when every check held. */
static int accel_case(const double q0[4], const double zg[3], double scale, int moving,
                      const char *what, double *worst_dir, double *worst_settled)
{
    const double off[3] = {5 * DEG2RAD, -5 * DEG2RAD, 3 * DEG2RAD};
    double u[3];
    offset_result r;
    int ok;
    memcpy(acc_zero_g, zg, sizeof(acc_zero_g));
    acc_scale = scale;
    /* the accelerometer's own inclination error: angle(u, u + zero_g) */
    acc_at_rest(q0, u);
    double v[3] = {u[0] + zg[0], u[1] + zg[1], u[2] + zg[2]};
    const double implied = angle_between(u, v) * RAD2DEG;
    /* settled: 1 s after a still start; after a rocking start (no bias known) the 1 s
     * motion, then FUSION_FAR_NEW rest times (10 s) until |a| becomes the reference and the
     * gyro's mean the bias, the rest time and the convergence (3 s at kp_rest) */
    const double settle = moving ? 15.0 : 1.0;
    run_offset(q0, off, moving, 30.0, settle, &r);
    const int c_rest = r.ok && r.rest_f && r.rest_q;
    const int c_bias = r.bias_f < 1e-3 && r.bias_q < 1e-3;
    const int c_dir = r.dir_f < 0.3 && r.dir_q < 0.3;
    const int c_settled = r.incl_f < implied + 0.5 && r.incl_q < implied + 0.5;
    CHECK(c_rest, "%s: ok %d, rest float %d fixed %d", what, r.ok, r.rest_f, r.rest_q);
    CHECK(c_bias, "%s: bias error float %g fixed %g rad/s", what, r.bias_f, r.bias_q);
    CHECK(c_dir, "%s: estimated up %.3f (fixed %.3f) deg from the accelerometer's vertical", what,
          r.dir_f, r.dir_q);
    CHECK(c_settled,
          "%s: worst inclination after %.0f s float %.3f fixed %.3f deg, the accelerometer's %.3f",
          what, settle, r.incl_f, r.incl_q, implied);
    ok = c_rest && c_bias && c_dir && c_settled;
    *worst_dir = fmax(*worst_dir, fmax(r.dir_f, r.dir_q));
    *worst_settled = fmax(*worst_settled, fmax(r.incl_f, r.incl_q) - implied);
    return ok;
}

/*
 * An MPU-6050's accelerometer within its datasheet tolerances (PS-MPU-6000A 6.2: zero-g
 * initial calibration tolerance +-50 mg on x and y, +-80 mg on z; sensitivity +-3 %; noise
 * 400 ug/sqrt(Hz), about 3.3 mg rms at the 42 Hz filter, here +-6 mg uniform, 3.5 mg rms)
 * measures |a| from 0.866 to 1.140 g at rest, depending on the part and the orientation.  At
 * all 16 sign corners, x 0.97 and 1.03, in four orientations (level, 60 deg mixed, upside
 * down, and gravity along the zero-g offset, where |a| is largest), still and rocking starts,
 * gyro offsets of 5, -5, 3 deg/s: the sensor is found at rest, the gyro bias is learned, and
 * at the end the estimated up direction is the accelerometer's own (the direction of u +
 * zero_g, which no filter without an accelerometer calibration can tell from the vertical)
 * within 0.3 deg.  So also at the corners that 0-70 deg C add (zero-g +-35/+-60 mg more,
 * sensitivity 0.02 %/K more: |a| up to 1.23 g, within rest_norm 0.25).  Before the rest test
 * took the gravity the sensor measures at rest (g_ref) rather than 1 g, most of these found no
 * rest and the inclination went 66 to 172 deg wrong.
 */
static void test_accel_errors(void)
{
    static const double tilts[][4] = {
        {1, 0, 0, 0},
        {0.8660254037844387, 0, 0.3535533905932738, -0.3535533905932738}, /* 60 deg, mixed */
        {0, 1, 0, 0},                                                     /* upside down */
    };
    double worst_dir = 0.0;
    double worst_settled = 0.0;
    int cases = 0;
    int passed = 0;
    char what[96];
    const double amp = acc_noise_amp;
    acc_noise_amp = 0.006;
    for (int moving = 0; moving < 2; moving++) {
        for (int corner = 0; corner < 16; corner++) {
            const double zg[3] = {(corner & 1) ? 0.05 : -0.05, (corner & 2) ? 0.05 : -0.05,
                                  (corner & 4) ? 0.08 : -0.08};
            const double scale = (corner & 8) ? 1.03 : 0.97;
            for (int m = 0; m < 4; m++) {
                double q0[4];
                if (m == 3) {
                    /* gravity along the zero-g offset for the larger scale (|a| largest,
                     * 1.140 g), against it for the smaller (|a| smallest, 0.866 g) */
                    const double n = sqrt(zg[0] * zg[0] + zg[1] * zg[1] + zg[2] * zg[2]);
                    const double sgn = (corner & 8) ? 1.0 : -1.0;
                    const double ud[3] = {sgn * zg[0] / n, sgn * zg[1] / n, sgn * zg[2] / n};
                    q_up(ud, q0);
                } else {
                    memcpy(q0, tilts[m], sizeof(q0));
                }
                snprintf(what, sizeof(what), "%s corner %d orientation %d",
                         moving ? "rocking" : "still", corner, m);
                cases++;
                passed += accel_case(q0, zg, scale, moving, what, &worst_dir, &worst_settled);
            }
        }
    }
    /* 0-70 deg C: zero-g +-85/+-140 mg, sensitivity +-3.9 %, gravity along the offset */
    for (int sgn = -1; sgn <= 1; sgn += 2) {
        const double zg[3] = {0.085, -0.085, 0.14};
        const double n = sqrt(zg[0] * zg[0] + zg[1] * zg[1] + zg[2] * zg[2]);
        const double ud[3] = {sgn * zg[0] / n, sgn * zg[1] / n, sgn * zg[2] / n};
        double q0[4];
        q_up(ud, q0);
        snprintf(what, sizeof(what), "temperature corner, |a| %s", sgn > 0 ? "1.23" : "0.78");
        cases++;
        passed += accel_case(q0, zg, sgn > 0 ? 1.039 : 0.961, 1, what, &worst_dir, &worst_settled);
    }
    acc_zero_g[0] = acc_zero_g[1] = acc_zero_g[2] = 0.0;
    acc_scale = 1.0;
    acc_noise_amp = amp;
    test_figure("accelerometer at its datasheet tolerances",
                "%d of %d cases: rest and bias found; estimated up within %.3f deg of the "
                "accelerometer's own vertical at the end, inclination settled within %.3f deg "
                "above the accelerometer's own error",
                passed, cases, worst_dir, worst_settled);
}

/*
 * A vehicle's acceleration that builds up smoothly while the gyro is still (level, a still
 * start, then a forward acceleration ramped from 0 to A over r s, held, and ramped down): rest
 * must end once |a| is rest_acc away from the gravity measured at rest, so g_ref must not
 * follow the acceleration (it follows |a| at rest with a 10 s time constant; a fast follow took
 * 0.4 g for gravity at once).  Each lasts less than the 5 s after which a steady
 * acceleration is taken for gravity (test_linear_acc_rejection).  Checked on every sample: no rest
 * while | |a| - 1 | >= 0.06 g, g_ref within rest_acc (0.05 g) of 1 (an acceleration small enough to
 * be rest moves it by less), and rest again 1.5 s after the end.
 */
static void test_ramped_acceleration(void)
{
    /* A (g), ramp (s), hold (s): each away from g_ref by more than rest_acc / 2 for less than
     * 5 s in all */
    static const double cases[][3] = {
        {0.4, 0.2, 4.0}, {0.4, 0.5, 4.0}, {0.5, 2.0, 2.0}, {0.3, 5.0, 1.0}};
    const double bias[3] = {0.01, -0.02, 0.005};
    for (size_t c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
        const double amax = cases[c][0];
        const double ramp = cases[c][1];
        const double hold = cases[c][2];
        fusion_config_f cfg;
        pair p;
        int bad_rest = 0;
        double gref_dev = 0.0;
        int rest_after = 1;
        fusion_config_default_f(&cfg);
        pair_init(&p, &cfg);
        /* 2 s still, ramp up from 2 s, hold, ramp down, 3 s still */
        const double t_end = 2.0 + hold + 2.0 * ramp;
        for (uint32_t k = 0; k < (uint32_t)((t_end + 3.0) * 200.0); k++) {
            const double t = k / 200.0;
            double ax = 0.0;
            if (t >= 2.0 && t < 2.0 + ramp) {
                ax = amax * (t - 2.0) / ramp;
            } else if (t >= 2.0 + ramp && t < 2.0 + ramp + hold) {
                ax = amax;
            } else if (t >= 2.0 + ramp + hold && t < t_end) {
                ax = amax * (t_end - t) / ramp;
            }
            const double a[3] = {ax, 0, 1};
            if (!pair_step(&p, k, bias, a)) {
                continue;
            }
            if (fabs(sqrt(1.0 + ax * ax) - 1.0) >= 0.06 && (p.f.at_rest || p.q.at_rest)) {
                bad_rest++;
            }
            gref_dev = fmax(gref_dev, pair_gref_err(&p, 1.0));
            if (t >= t_end + 1.5 && !(p.f.at_rest && p.q.at_rest)) {
                rest_after = 0;
            }
        }
        test_figure(
            "ramped acceleration",
            "%.1f g, ramps of %.1f s: %d samples at rest beyond 0.06 g, g_ref within %.4f g "
            "of 1",
            amax, ramp, bad_rest, gref_dev);
        CHECK(bad_rest == 0, "%.1f g over %.1f s: %d samples taken for rest", amax, ramp, bad_rest);
        CHECK(gref_dev < 0.05, "%.1f g over %.1f s: g_ref moved %.4f g", amax, ramp, gref_dev);
        CHECK(rest_after, "%.1f g over %.1f s: no rest 1.5 s after the end", amax, ramp);
    }
}

/*
 * A steady turn with its centripetal acceleration (a motorway loop: 0.3 rad/s, 0.46 g toward
 * the centre, 15 s, then straight on): the turn rate is steady within FUSION_BIAS_MAX and the
 * accelerometer steady too, but the gyro is not still against the bias learned at the start,
 * so g_ref is not re-centred on the turn's |a| and the turn rate is not taken for a gyro
 * offset (it was, after 10 s, when the re-centring only asked for steadiness).
 */
static void test_steady_curve(void)
{
    const double bias[3] = {0.01, -0.02, 0.005};
    fusion_config_f cfg;
    pair p;
    double bias_err = 0.0;
    double gref_dev = 0.0;
    int rest_in_turn = 0;
    fusion_config_default_f(&cfg);
    pair_init(&p, &cfg);
    for (uint32_t k = 0; k < 200u * 27u; k++) {
        const double t = k / 200.0;
        const int turn = t >= 2.0 && t < 17.0;
        const double g[3] = {bias[0], bias[1], bias[2] + (turn ? 0.3 : 0.0)};
        const double a[3] = {turn ? 0.46 : 0.0, 0, 1};
        if (!pair_step(&p, k, g, a)) {
            continue;
        }
        rest_in_turn += turn && (p.f.at_rest || p.q.at_rest);
        bias_err = fmax(bias_err, pair_bias_err(&p, bias));
        gref_dev = fmax(gref_dev, pair_gref_err(&p, 1.0));
    }
    test_figure("steady curve 0.3 rad/s, 0.46 g, 15 s",
                "%d samples at rest in the turn, bias error at most %.2e rad/s, g_ref within "
                "%.4f g of 1",
                rest_in_turn, bias_err, gref_dev);
    CHECK(rest_in_turn == 0, "%d samples at rest in the turn", rest_in_turn);
    CHECK(bias_err < 1e-3, "bias error %g rad/s", bias_err);
    CHECK(gref_dev < 0.01, "g_ref moved %.4f g", gref_dev);
}

/*
 * g_ref follows a slow change of |a| at rest (the zero-g offset drifting with temperature:
 * +0.06 g on z over 60 s, level, at rest): within 0.015 g of |a| over the last 10 s (the
 * follow's lag is 10 s x 0.001 g/s = 0.01 g; without it only the 5 s re-centring would move
 * g_ref, lagging by up to 0.03 g), and rest holds throughout.
 */
static void test_gref_follows_drift(void)
{
    const double bias[3] = {0.01, -0.02, 0.005};
    fusion_config_f cfg;
    pair p;
    double dev = 0.0;
    int not_rest = 0;
    fusion_config_default_f(&cfg);
    pair_init(&p, &cfg);
    for (uint32_t k = 0; k < 200u * 62u; k++) {
        const double t = k / 200.0;
        const double drift = t < 2.0 ? 0.0 : 0.06 * (t - 2.0) / 60.0;
        const double a[3] = {0, 0, 1.0 + drift};
        if (!pair_step(&p, k, bias, a)) {
            continue;
        }
        if (t >= 1.0) {
            not_rest += !p.f.at_rest || !p.q.at_rest;
        }
        if (t >= 52.0) {
            dev = fmax(dev, pair_gref_err(&p, a[2]));
        }
    }
    test_figure("g_ref follows a drift of 0.06 g in 60 s",
                "within %.4f g over the last 10 s, %d samples not at rest", dev, not_rest);
    CHECK(dev < 0.015, "g_ref %.4f g from |a|", dev);
    CHECK(not_rest == 0, "%d samples not at rest", not_rest);
}

/*
 * At the datasheet corner where |a| is largest (zero-g 50, -50, 80 mg, x 1.03: 1.140 g with
 * gravity along the offset) with the datasheet's noise (3.3 mg rms, bell-shaped) at
 * 1 kHz: turned over from the opposite orientation (|a| 0.922 g, learned at the start), the
 * sensor is re-centred on its new |a| within 7 s and at rest from then on, and its up
 * direction is the accelerometer's own within 0.3 deg.  Also with rest_norm 0.15 g, where
 * |a| is 0.01 g inside it: plausibility is judged on the running mean, so single noisy samples
 * beyond rest_norm do not reset the 5 s count (judged on single samples they kept it from
 * ever completing).
 */
static void run_turned_over(float rest_norm)
{
    const double zg[3] = {0.05, -0.05, 0.08};
    const double n = sqrt(zg[0] * zg[0] + zg[1] * zg[1] + zg[2] * zg[2]);
    const double ud[3] = {zg[0] / n, zg[1] / n, zg[2] / n};
    const double bias[3] = {0.01, -0.02, 0.005};
    double q_down[4];
    double q_up_[4];
    double axis[3];
    fusion_config_f cfg;
    pair p;
    unsigned seed = 99u;
    double t_centred = -1.0;
    int not_rest = 0;
    const double ud_neg[3] = {-ud[0], -ud[1], -ud[2]};
    q_up(ud_neg, q_down);
    q_up(ud, q_up_);
    /* the turn: 1 s at a constant rate about a horizontal axis of q_down taking it to q_up
     * (sensor frame: axis perpendicular to ud, half a turn) */
    axis[0] = ud[1];
    axis[1] = -ud[0];
    axis[2] = 0.0;
    {
        const double an = sqrt(axis[0] * axis[0] + axis[1] * axis[1]);
        axis[0] /= an;
        axis[1] /= an;
    }
    fusion_config_default_f(&cfg);
    cfg.rest_norm = rest_norm;
    pair_init(&p, &cfg);
    for (uint32_t k = 0; k < 1000u * 30u; k++) {
        const double t = k / 1000.0;
        double qt[4];
        double w[3] = {0, 0, 0};
        if (t < 3.0) {
            memcpy(qt, q_down, sizeof(qt));
        } else if (t < 4.0) {
            const double ang = PI * (t - 3.0);
            const double dq[4] = {cos(ang / 2), sin(ang / 2) * axis[0], sin(ang / 2) * axis[1],
                                  0.0};
            test_quat_mul(q_down, dq, qt);
            for (int j = 0; j < 3; j++) {
                w[j] = PI * axis[j];
            }
        } else {
            const double dq[4] = {0.0, axis[0], axis[1], 0.0};
            test_quat_mul(q_down, dq, qt);
        }
        double u[3];
        double g[3];
        double a[3];
        acc_at_rest(qt, u);
        for (int j = 0; j < 3; j++) {
            g[j] = w[j] + bias[j] + noise(&seed, 0.002);
            /* 3.3 mg rms, bell-shaped: the sum of three uniforms of +-3.3 mg */
            a[j] = 1.03 * (u[j] + zg[j]) + noise(&seed, 0.0033) + noise(&seed, 0.0033) +
                   noise(&seed, 0.0033);
        }
        pair_update(&p, 1000000u + 1000u * (uint64_t)k, g, a);
        if (p.st_f != FUSION_OK || p.st_q != FUSION_OK) {
            continue;
        }
        if (t >= 4.0 && t_centred < 0.0 && pair_gref_err(&p, 1.03 * (1.0 + n)) < 0.01) {
            t_centred = t - 4.0;
        }
        if (t_centred >= 0.0 && t >= 4.0 + t_centred + 1.0) {
            not_rest += !p.f.at_rest || !p.q.at_rest;
        }
        if (k + 1u == 1000u * 30u) {
            const double v[3] = {u[0] + zg[0], u[1] + zg[1], u[2] + zg[2]};
            double df;
            double dq;
            pair_up_err(&p, v, &df, &dq);
            test_figure("turned over at the |a| corner, 1 kHz, datasheet noise",
                        "rest_norm %.2f g: re-centred %.2f s after the turn, %d samples not at "
                        "rest after, up %.3f deg (fixed %.3f) from the accelerometer's vertical",
                        (double)rest_norm, t_centred, not_rest, df, dq);
            CHECK(df < 0.3 && dq < 0.3, "up %.3f / %.3f deg from the accelerometer's", df, dq);
        }
    }
    CHECK(t_centred >= 0.0 && t_centred <= 7.0, "re-centred %.2f s after the turn", t_centred);
    CHECK(not_rest <= 1000, "%d samples not at rest after the re-centring", not_rest);
}

static void test_turned_over_noisy(void)
{
    run_turned_over(0.25f); /* the default */
    run_turned_over(0.15f); /* |a| 1.140 g 0.01 g inside rest_norm: the noise crosses it */
}

/*
 * A gyro offset that changes while the sensor is turned into an orientation where its
 * accelerometer reads another |a| (level, zero-g -0.1 / 0 / 0.08 g: |a| 1.085 g, learned at
 * the start; turned 90 deg about y in 2 s, up along +x: |a| 0.904 g; meanwhile the z offset
 * moves by 0.08 rad/s, beyond rest_gyro): neither still against the old bias nor near g_ref,
 * it would never be at rest again (it was not, with 50 deg of inclination error); after
 * FUSION_FAR_OLD rest times (20 s) steady the mean gyro becomes the bias and the mean |a|
 * g_ref.  Also with zero-g 0 / 0 / 0.08 g, where the turned sensor reads 1.003 g: 1 g is
 * near, and the steady path relearns the bias after 5 s.
 */
static void test_offset_and_orientation_change(void)
{
    static const double zgs[2][3] = {{-0.1, 0.0, 0.08}, {0.0, 0.0, 0.08}};
    static const double limit_s[2] = {22.0, 7.0};
    for (int c = 0; c < 2; c++) {
        const double *zg = zgs[c];
        const double b0[3] = {0.01, -0.02, 0.005};
        fusion_config_f cfg;
        pair p;
        unsigned seed = 7u;
        double t_rest = -1.0;
        double qt[4] = {1, 0, 0, 0};
        fusion_config_default_f(&cfg);
        pair_init(&p, &cfg);
        for (uint32_t k = 0; k < 200u * 64u; k++) {
            const double t = k / 200.0;
            /* turn about y by -90 deg from 2 s to 4 s (up along +x after it) */
            const double rate = t >= 2.0 && t < 4.0 ? -PI / 4.0 : 0.0;
            const double ang = t < 2.0 ? 0.0 : (t < 4.0 ? -PI / 4.0 * (t - 2.0) : -PI / 2.0);
            const double dz = t < 2.0 ? 0.0 : (t < 4.0 ? 0.04 * (t - 2.0) : 0.08);
            qt[0] = cos(ang / 2.0);
            qt[1] = 0.0;
            qt[2] = sin(ang / 2.0);
            qt[3] = 0.0;
            double u[3];
            double g[3];
            double a[3];
            acc_at_rest(qt, u);
            for (int j = 0; j < 3; j++) {
                g[j] = b0[j] + (j == 1 ? rate : 0.0) + (j == 2 ? dz : 0.0) + noise(&seed, 0.002);
                a[j] = u[j] + zg[j] + noise(&seed, 0.003);
            }
            pair_step(&p, k, g, a);
            if (t >= 4.0 && t_rest < 0.0 && p.f.at_rest && p.q.at_rest) {
                t_rest = t - 4.0;
            }
            if (k + 1u == 200u * 64u) {
                const double v[3] = {u[0] + zg[0], u[1] + zg[1], u[2] + zg[2]};
                double df;
                double dq;
                pair_up_err(&p, v, &df, &dq);
                const double eb = fmax(fabs(p.f.bias[2] - (b0[2] + 0.08)),
                                       fabs(p.q.bias[2] / Q24 - (b0[2] + 0.08)));
                test_figure("offset change while turned",
                            "|a| %.3f g after the turn: at rest %.2f s after it, z bias error "
                            "%.1e rad/s, up %.3f deg (fixed %.3f) from the accelerometer's at "
                            "60 s",
                            sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), t_rest, eb, df, dq);
                CHECK(df < 0.3 && dq < 0.3, "case %d: up %.3f / %.3f deg off", c, df, dq);
                CHECK(eb < 1e-3, "case %d: z bias error %g rad/s", c, eb);
            }
        }
        CHECK(t_rest >= 0.0 && t_rest <= limit_s[c], "case %d: rest %.2f s after the turn", c,
              t_rest);
    }
}

/*
 * After a moving start (no bias known), a steady turn with its centripetal acceleration
 * (0.3 rad/s, 0.4 g, 15 s, longer than FUSION_FAR_NEW's 10 s) is taken for gravity and its
 * rate for an offset (fusion.h step 3); standing still afterwards, 1 g is near again and the
 * steady path relearns the bias: at rest within 7 s of the end, the bias right.
 */
static void test_turn_after_moving_start(void)
{
    const double bias[3] = {0.01, -0.02, 0.005};
    fusion_config_f cfg;
    pair p;
    double t_rest = -1.0;
    fusion_config_default_f(&cfg);
    pair_init(&p, &cfg);
    for (uint32_t k = 0; k < 200u * 40u; k++) {
        const double t = k / 200.0;
        const int turn = t >= 1.0 && t < 16.0;
        const double wob = t < 1.0 ? 0.5 * sin(2.0 * PI * 2.0 * t) : 0.0;
        const double g[3] = {bias[0] + wob, bias[1], bias[2] + (turn ? 0.3 : 0.0)};
        const double a[3] = {0, turn ? 0.4 : 0.0, 1};
        pair_step(&p, k, g, a);
        if (t >= 16.0 && t_rest < 0.0 && p.f.at_rest && p.q.at_rest) {
            t_rest = t - 16.0;
        }
    }
    const double eb = pair_bias_err(&p, bias);
    test_figure("turn after a moving start", "at rest %.2f s after the turn, bias error %.1e rad/s",
                t_rest, eb);
    CHECK(t_rest >= 0.0 && t_rest <= 7.0, "rest %.2f s after the turn", t_rest);
    CHECK(eb < 1e-3, "bias error %g rad/s", eb);
}

/*
 * g_ref is not re-centred on what is not gravity: 8 s with the gyro still against a known
 * bias and (a) |a| 1.4 g steady, beyond rest_norm; (b) a constant 0.35 g forward with 0.1 g
 * of vertical vibration at 5 Hz (not steady).  g_ref stays at 1 g.
 */
static void test_no_recentring(void)
{
    const double bias[3] = {0.01, -0.02, 0.005};
    for (int c = 0; c < 2; c++) {
        fusion_config_f cfg;
        pair p;
        double dev = 0.0;
        fusion_config_default_f(&cfg);
        pair_init(&p, &cfg);
        for (uint32_t k = 0; k < 200u * 12u; k++) {
            const double t = k / 200.0;
            double a[3] = {0, 0, 1};
            if (t >= 2.0) {
                if (c == 0) {
                    a[2] = 1.4;
                } else {
                    a[0] = 0.35;
                    a[2] = 1.0 + 0.1 * sin(2.0 * PI * 5.0 * t);
                }
            }
            pair_step(&p, k, bias, a);
            if (p.st_f == FUSION_OK && p.st_q == FUSION_OK) {
                dev = fmax(dev, pair_gref_err(&p, 1.0));
            }
        }
        test_figure("no re-centring", "%s: g_ref within %.4f g of 1",
                    c == 0 ? "|a| 1.4 g" : "0.35 g with vibration", dev);
        CHECK(dev < 1e-3, "case %d: g_ref moved %.4f g", c, dev);
    }
}

/* The reviewer's case: level, at rest, 5 deg/s offset on x.  Before the rest
 * detection used the gyro's variation the bias was never learned and the roll
 * settled at asin(bias / kp): 31.7 deg at 10 s, 59 deg at 60 s. */
static void test_offset_5dps_regression(void)
{
    fusion_config_f c;
    pair p;
    const double g[3] = {5.0 * DEG2RAD, 0, 0};
    const double a[3] = {0, 0, 1};
    const double level[4] = {1, 0, 0, 0};
    uint32_t k;
    fusion_config_default_f(&c);
    pair_init(&p, &c);
    for (k = 1; k <= 200u * 60u; k++) {
        pair_update(&p, 5000u * (uint64_t)k, g, a);
        if (k == 200u * 10u || k == 200u * 60u) {
            double qf[4];
            double qq[4];
            quat_f(&p, qf);
            quat_q(&p, qq);
            /* roll of a level-started sensor is its inclination; the full rotation
             * angle also covers the heading */
            CHECK(quat_angle(qf, level) < 0.01 * DEG2RAD && quat_angle(qq, level) < 0.01 * DEG2RAD,
                  "%u s: float %g deg, fixed %g deg from level", k / 200u,
                  quat_angle(qf, level) * RAD2DEG, quat_angle(qq, level) * RAD2DEG);
            test_figure("5 deg/s offset on x, level, at rest",
                        "%u s: float %.2e deg, fixed %.2e deg", k / 200u,
                        quat_angle(qf, level) * RAD2DEG, quat_angle(qq, level) * RAD2DEG);
        }
    }
    CHECK(p.f.bias_ok && p.q.bias_ok && fabs(p.f.bias[0] - g[0]) < 1e-6 &&
              fabs(p.q.bias[0] / Q24 - g[0]) < 1e-6,
          "bias float %g fixed %g", (double)p.f.bias[0], p.q.bias[0] / Q24);
}

/* The start takes the mean gyro as the bias only when the sensor was still: gyro
 * spread below rest_gyro, accelerometer steady near 1 g, every mean component within
 * FUSION_BIAS_MAX. */
static void test_start_bias_criterion(void)
{
    /* case: gyro (constant + alternating), acc (constant + alternating), taken */
    static const struct {
        double g[3];
        double g_alt;
        double a[3];
        double a_alt;
        int taken;
        const char *what;
    } cases[] = {
        {{0.3, -0.3, 0.349}, 0.02, {0, 0, 1}, 0.0, 1, "20 deg/s, spread 0.04"},
        {{0.69, -0.69, 0.69}, 0.0, {0, 0, 1}, 0.0, 1, "0.69 rad/s"},
        {{0.0, 0.0, 0.71}, 0.0, {0, 0, 1}, 0.0, 0, "0.71 rad/s beyond FUSION_BIAS_MAX"},
        {{0.1, 0, 0}, 0.03, {0, 0, 1}, 0.0, 0, "spread 0.06 rad/s"},
        {{0.1, 0, 0}, 0.0, {0, 0, 1.26}, 0.0, 0, "1.26 g, beyond rest_norm"},
        {{0.1, 0, 0}, 0.0, {0, 0, 0.74}, 0.0, 0, "0.74 g, beyond rest_norm"},
        {{0.1, 0, 0}, 0.0, {0, 0, 1.24}, 0.0, 1, "1.24 g (accelerometer errors)"},
        {{0.1, 0, 0}, 0.03, {0, 0, 1.2}, 0.0, 0, "spread 0.06 rad/s at 1.2 g"},
        {{0.1, 0, 0}, 0.0, {0, 0.5, 0.866}, 0.03, 0, "acc spread 0.06 g"},
        {{0.1, 0, 0}, 0.0, {0, 0.5, 0.866}, 0.02, 1, "acc spread 0.04 g, tilted"},
    };
    fusion_config_f c;
    size_t k;
    fusion_config_default_f(&c);
    for (k = 0; k < sizeof(cases) / sizeof(cases[0]); k++) {
        pair p;
        uint32_t i;
        pair_init(&p, &c);
        for (i = 0; i < c.init_samples; i++) {
            double s = (i & 1u) ? 1.0 : -1.0;
            double g[3];
            double a[3];
            int j;
            for (j = 0; j < 3; j++) {
                g[j] = cases[k].g[j] + s * cases[k].g_alt;
                a[j] = cases[k].a[j] + (j == 1 ? s * cases[k].a_alt : 0.0);
            }
            pair_update(&p, 1000u + 5000u * i, g, a);
        }
        CHECK(p.st_f == FUSION_OK && p.st_q == FUSION_OK, "%s: started", cases[k].what);
        CHECK(p.f.bias_ok == cases[k].taken && p.q.bias_ok == cases[k].taken,
              "%s: bias taken float %d fixed %d, want %d", cases[k].what, p.f.bias_ok, p.q.bias_ok,
              cases[k].taken);
        CHECK((p.f.init_gyro_max < c.rest_gyro) == cases[k].taken &&
                  (p.q.init_gyro_max < FUSION_Q24(0.05)) == cases[k].taken,
              "%s: init_gyro_max float %g fixed %g", cases[k].what, (double)p.f.init_gyro_max,
              p.q.init_gyro_max / Q24);
        /* g_ref: the mean |a| when the accelerometer was steady within rest_norm of 1 g,
         * whatever the gyro did; else 1 g */
        {
            const double an = sqrt(cases[k].a[0] * cases[k].a[0] + cases[k].a[1] * cases[k].a[1] +
                                   cases[k].a[2] * cases[k].a[2]);
            const int acc_still = fabs(an - 1.0) < 0.25 && 2.0 * cases[k].a_alt < 0.05;
            const double want = acc_still ? an : 1.0;
            CHECK(pair_gref_err(&p, want) < 1e-5, "%s: g_ref float %g fixed %g, want %g",
                  cases[k].what, (double)p.f.g_ref, p.q.g_ref / Q24, want);
        }
        if (cases[k].taken) {
            CHECK(fabs(p.f.bias[2] - cases[k].g[2]) < 1e-6 &&
                      fabs(p.q.bias[2] / Q24 - cases[k].g[2]) < 1e-6,
                  "%s: bias z float %g fixed %g", cases[k].what, (double)p.f.bias[2],
                  p.q.bias[2] / Q24);
        } else {
            CHECK(p.f.bias[0] == 0.0f && p.q.bias[0] == 0, "%s: bias left at 0", cases[k].what);
        }
    }
}

/* A moving sensor is not taken for resting: with a 20 deg/s offset learned at the
 * start, (a) a rocking motion about y and (b) a steady 10 deg/s turn about the
 * vertical for 4 s (shorter than the FUSION_REST_LONG rest of 5 s that a steady rate
 * away from the known bias needs: a longer one is taken for an offset change, see
 * test_offset_change) leave at_rest 0 and the bias unchanged; rest returns 1 s after
 * the motion. */
static void test_motion_not_rest(void)
{
    const double off[3] = {0.349, -0.349, 0.2};
    fusion_config_f c;
    int kind;
    fusion_config_default_f(&c);
    for (kind = 0; kind < 2; kind++) {
        pair p;
        uint32_t k;
        int rest_seen = 0;
        double bias_moved = 0;
        double ang = 0;
        pair_init(&p, &c);
        for (k = 0; k < 200u * 6u; k++) {
            double t = k * 0.005;
            double g[3];
            double a[3] = {0, 0, 1};
            double w = 0;
            int j;
            if (t >= 1.0 && t < 5.0) {
                w = kind == 0 ? 1.0 * sin(2.0 * PI * 0.7 * (t - 1.0)) : 10.0 * DEG2RAD;
            }
            if (kind == 0) {
                double q[4];
                ang += w * 0.005;
                q[0] = cos(ang / 2);
                q[1] = 0;
                q[2] = sin(ang / 2);
                q[3] = 0;
                acc_at_rest(q, a); /* rocking about y: the accelerometer tilts */
                g[0] = off[0];
                g[1] = off[1] + w;
                g[2] = off[2];
            } else {
                g[0] = off[0];
                g[1] = off[1];
                g[2] = off[2] + w; /* about the vertical: the accelerometer stays */
            }
            pair_step(&p, k, g, a);
            if (t >= 1.05 && t < 5.0) { /* the first 50 ms turn slower than rest_gyro */
                rest_seen |= p.f.at_rest | p.q.at_rest;
                for (j = 0; j < 3; j++) {
                    bias_moved = fmax(bias_moved, fabs(p.f.bias[j] - off[j]));
                    bias_moved = fmax(bias_moved, fabs(p.q.bias[j] / Q24 - off[j]));
                }
            }
        }
        CHECK(!rest_seen, "%s: taken for rest", kind == 0 ? "rocking" : "steady turn");
        CHECK(bias_moved < 2e-3, "%s: bias moved by %g rad/s",
              kind == 0 ? "rocking" : "steady turn", bias_moved);
        CHECK(p.f.at_rest && p.q.at_rest, "%s: rest 1 s after the motion",
              kind == 0 ? "rocking" : "steady turn");
    }
}

/* A known bias that is wrong (the offset changed by 20 deg/s after a still start): the
 * sensor is steady but not still, so rest waits FUSION_REST_LONG rest times (5 s), then
 * the running mean becomes the bias and the inclination recovers. */
static void test_offset_change(void)
{
    const double off[3] = {0.2, -0.3, 0.349};
    const double q0[4] = {0.9659258262890683, 0.2588190451025208, 0, 0}; /* 30 deg about x */
    fusion_config_f c;
    pair p;
    double a[3];
    int early = 0;
    int late_ok = 1;
    uint32_t k;
    int j;
    fusion_config_default_f(&c);
    acc_at_rest(q0, a);
    pair_init(&p, &c);
    for (k = 0; k < 200u * 15u; k++) {
        double t = k * 0.005;
        double g[3] = {0, 0, 0};
        if (t >= 2.0) {
            memcpy(g, off, sizeof(g));
        }
        pair_step(&p, k, g, a);
        if (t >= 2.05 && t < 2.0 + 5.0) {
            early |= p.f.at_rest | p.q.at_rest;
        }
        if (t >= 7.3) { /* the running mean settles within 0.2 s, then 5 s */
            late_ok &= p.f.at_rest && p.q.at_rest;
        }
    }
    CHECK(!early, "rest before FUSION_REST_LONG rest times");
    CHECK(late_ok, "no rest after FUSION_REST_LONG rest times");
    for (j = 0; j < 3; j++) {
        CHECK(fabs(p.f.bias[j] - off[j]) < 1e-4 && fabs(p.q.bias[j] / Q24 - off[j]) < 1e-4,
              "bias[%d] float %g fixed %g want %g", j, (double)p.f.bias[j], p.q.bias[j] / Q24,
              off[j]);
    }
    {
        double qf[4];
        double qq[4];
        quat_f(&p, qf);
        quat_q(&p, qq);
        CHECK(incl_err(qf, q0) < 0.1 * DEG2RAD && incl_err(qq, q0) < 0.1 * DEG2RAD,
              "inclination at 15 s: float %g fixed %g deg", incl_err(qf, q0) * RAD2DEG,
              incl_err(qq, q0) * RAD2DEG);
    }
}

/* The bias stays within FUSION_BIAS_MAX, so no Q24 intermediate overflows (run under
 * UBSan by make test): kp = k_bias = 10, rest_gyro = 1, gyro ramped slowly from 0 to
 * 60 rad/s and on to -60 rad/s (beyond the sensor's 34.9 rad/s, accepted by the API),
 * then one sample at +60 rad/s with the accelerometer placed so that the correction
 * adds to x.  Before the clamp the bias followed the ramp to -59.9 rad/s and that
 * sample overflowed int32 in w + kp e (UBSan: signed integer overflow). */
static void test_bias_clamp_ramp(void)
{
    fusion_config_f c;
    pair p;
    const double a[3] = {0, 0, 1};
    double worst_f = 0;
    double worst_q = 0;
    double norm_err = 0;
    int bad = 0;
    uint32_t k;
    const uint32_t up = 200u * 60u;    /* 0 -> 60 rad/s in 60 s: 1 rad/s^2 */
    const uint32_t down = 200u * 120u; /* 60 -> -60 rad/s in 120 s */
    fusion_config_default_f(&c);
    c.kp = 10.0f;
    c.kp_rest = 10.0f;
    c.k_bias = 10.0f;
    c.rest_gyro = 1.0f;
    pair_init(&p, &c);
    for (k = 0; k <= up + down; k++) {
        double r = k <= up ? 60.0 * k / up : 60.0 - 120.0 * (k - up) / down;
        double g[3] = {r, -r, r};
        double qq[4];
        int j;
        double n2 = 0;
        pair_step(&p, k, g, a);
        if (p.st_f == FUSION_PENDING) {
            continue;
        }
        bad += p.st_f != FUSION_OK || p.st_q != FUSION_OK;
        quat_q(&p, qq);
        for (j = 0; j < 3; j++) {
            worst_f = fmax(worst_f, fabs((double)p.f.bias[j]));
            worst_q = fmax(worst_q, fabs(p.q.bias[j] / Q24));
        }
        for (j = 0; j < 4; j++) {
            n2 += qq[j] * qq[j];
        }
        norm_err = fmax(norm_err, fabs(sqrt(n2) - 1.0));
        if (!(p.f.q[0] == p.f.q[0])) {
            bad++;
        }
    }
    {
        /* an = v x d with d the unit vector of +x made orthogonal to the estimated up
         * direction v: then an x v = d, so e = +x direction */
        double qq[4];
        double v[3];
        double d[3] = {1, 0, 0};
        double an[3];
        double dn;
        const double g[3] = {60, -60, 60};
        int j;
        quat_q(&p, qq);
        up_of(qq, v);
        for (j = 0; j < 3; j++) {
            d[j] -= v[0] * v[j];
        }
        dn = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (j = 0; j < 3; j++) {
            d[j] /= dn;
        }
        an[0] = v[1] * d[2] - v[2] * d[1];
        an[1] = v[2] * d[0] - v[0] * d[2];
        an[2] = v[0] * d[1] - v[1] * d[0];
        pair_update(&p, 1000000u + 5000u * (uint64_t)(up + down + 1u), g, an);
        bad += p.st_f != FUSION_OK || p.st_q != FUSION_OK;
        quat_q(&p, qq);
        norm_err =
            fmax(norm_err,
                 fabs(sqrt(qq[0] * qq[0] + qq[1] * qq[1] + qq[2] * qq[2] + qq[3] * qq[3]) - 1.0));
    }
    test_figure("bias clamp ramp", "worst |bias| float %.6f fixed %.6f rad/s, |q| - 1 fixed %.1e",
                worst_f, worst_q, norm_err);
    CHECK(bad == 0, "%d samples rejected or NaN", bad);
    CHECK(worst_f <= FUSION_BIAS_MAX + 1e-6 && worst_q <= FUSION_BIAS_MAX + 1e-6,
          "bias beyond FUSION_BIAS_MAX: float %g fixed %g", worst_f, worst_q);
    CHECK(worst_f > 0.69 && worst_q > 0.69, "the ramp reached the clamp: float %g fixed %g",
          worst_f, worst_q);
    CHECK(norm_err < 1e-6, "fixed |q| off 1 by %g", norm_err);
}

/* ---- linear-acceleration rejection ---- */

/* Level and still for 2 s (a constant gyro offset, learned at the start, so the gyro
 * reads the bias throughout), then 1 s of forward linear acceleration ax (g) with no
 * rotation: the accelerometer reads (ax, 0, 1).  Returns the worst inclination from
 * level (deg) over the acceleration for float and fixed, and whether every update
 * after the start returned FUSION_OK and no rest was detected during it. */
/* Level at rest for 2 s (a gyro offset, learned at the start), then a constant forward
 * acceleration ax (g) for dur_s.  Returns whether every status was right, rest held before
 * the acceleration and none came during its first 5 s; the worst inclination during it and,
 * in *rest_s, when rest was first found after its onset (s, -1 for never). */
static int run_linear_acc(double ax, double dur_s, double *tilt_f, double *tilt_q, double *rest_s)
{
    const double bias[3] = {0.01, -0.02, 0.005};
    const double level[4] = {1, 0, 0, 0};
    const uint32_t n = 200u * 2u + (uint32_t)(dur_s * 200.0 + 0.5);
    fusion_config_f c;
    pair p;
    int ok = 1;
    uint32_t k;
    fusion_config_default_f(&c);
    pair_init(&p, &c);
    *tilt_f = 0;
    *tilt_q = 0;
    *rest_s = -1.0;
    for (k = 0; k < n; k++) {
        const double a_still[3] = {0, 0, 1};
        const double a_acc[3] = {ax, 0, 1};
        int accel = k >= 200u * 2u;
        pair_step(&p, k, bias, accel ? a_acc : a_still);
        if (k + 1u < c.init_samples) {
            ok &= p.st_f == FUSION_PENDING && p.st_q == FUSION_PENDING;
            continue;
        }
        ok &= p.st_f == FUSION_OK && p.st_q == FUSION_OK;
        if (k == 200u * 2u - 1u) {
            ok &= p.f.at_rest && p.q.at_rest && p.f.bias_ok && p.q.bias_ok;
        }
        if (accel) {
            const double t = (double)(k - 200u * 2u) / 200.0;
            double qf[4];
            double qq[4];
            ok &= p.f.at_rest == p.q.at_rest;
            if (p.f.at_rest && *rest_s < 0.0) {
                *rest_s = t;
            }
            if (t < 5.0) {
                ok &= !p.f.at_rest && !p.q.at_rest;
                quat_f(&p, qf);
                quat_q(&p, qq);
                *tilt_f = fmax(*tilt_f, incl_err(qf, level) * RAD2DEG);
                *tilt_q = fmax(*tilt_q, incl_err(qq, level) * RAD2DEG);
            }
        }
    }
    return ok;
}

/* fusion.h step 4: the correction is skipped when | |a| - g_ref | exceeds acc_reject
 * (0.1 g by default; g_ref is 1 g here).  0.5 g forward: |a| = 1.118 g, rejected, the
 * inclination stays level (below 0.01 deg; with the correction applied it would reach 2.45
 * deg).  The control, 0.4 g forward: |a| = 1.077 g, accepted (and beyond rest_acc of g_ref,
 * so not rest and the gain is kp): the error angle e to the measured direction then follows
 * de/dt = -kp sin(e), tan(e/2) = tan(e0/2) exp(-kp t), e0 = atan(0.4), and the inclination
 * after 1 s is e0 - e(1 s) = 2.031 deg, after 4.5 s 7.800 deg (held within 2 %).  Lasting
 * longer than FUSION_REST_LONG rest times (5 s) with a steady gyro, the acceleration is taken
 * for gravity (fusion.h step 3): rest then follows, 5 s after the mean settled plus the rest
 * time. */
static void test_linear_acc_rejection(void)
{
    fusion_config_f c;
    double tf;
    double tq;
    double rest;
    int ok;
    fusion_config_default_f(&c);
    ok = run_linear_acc(0.5, 1.0, &tf, &tq, &rest);
    test_figure("linear acceleration 0.5 g, 1 s (rejected)",
                "worst inclination float %.2e deg, fixed %.2e deg", tf, tq);
    CHECK(ok && rest < 0.0, "0.5 g: status, rest before or during the acceleration");
    CHECK(tf < 0.01 && tq < 0.01, "0.5 g: inclination float %g fixed %g deg (want < 0.01)", tf, tq);
    const double e0 = atan(0.4);
    const double durs[] = {1.0, 4.5};
    for (size_t i = 0; i < 2; i++) {
        ok = run_linear_acc(0.4, durs[i], &tf, &tq, &rest);
        const double want =
            (e0 - 2.0 * atan(tan(e0 / 2.0) * exp(-(double)c.kp * durs[i]))) * RAD2DEG;
        test_figure("linear acceleration 0.4 g (accepted)",
                    "%.1f s: worst inclination float %.4f deg, fixed %.4f deg, analytic %.4f deg",
                    durs[i], tf, tq, want);
        CHECK(ok && rest < 0.0, "0.4 g %.1f s: status, rest before or during the acceleration",
              durs[i]);
        CHECK(fabs(tf - want) < 0.02 * want && fabs(tq - want) < 0.02 * want,
              "0.4 g %.1f s: inclination float %g fixed %g deg, want %g", durs[i], tf, tq, want);
    }
    ok = run_linear_acc(0.4, 7.0, &tf, &tq, &rest);
    test_figure("linear acceleration 0.4 g, 7 s", "taken for gravity, rest %.3f s after the onset",
                rest);
    CHECK(ok && rest >= 5.0 && rest <= 6.0, "0.4 g 7 s: rest %.3f s after the onset", rest);
}

/* ---- real data ---- */

#define MAX_ROWS 14000
static double row_t[MAX_ROWS];
static double row_g[MAX_ROWS][3];
static double row_a[MAX_ROWS][3];
static double row_q[MAX_ROWS][4];
static int row_m[MAX_ROWS];
static int nrows;

/* Reads a CSV with a header: time column 0, gyro columns gc..gc+2 (times gscale to rad/s),
 * acc ac..ac+2 (times ascale to g), optional quaternion qc..qc+3, movement mc (-1: none). */
static int load_csv(const char *rel, int ncols, int gc, double gscale, int ac, double ascale,
                    int qc, int mc, char *why, size_t why_len)
{
    char path[512];
    char line[1024];
    FILE *fp = test_open_shared(rel, path, sizeof(path));
    nrows = 0;
    if (fp == NULL) {
        snprintf(why, why_len, "%s not found (set CARDAN_SHARED_DIR)", path);
        return 0;
    }
    if (fgets(line, sizeof(line), fp) == NULL) {
        fclose(fp);
        snprintf(why, why_len, "%s: empty", path);
        return 0;
    }
    while (nrows < MAX_ROWS && fgets(line, sizeof(line), fp) != NULL) {
        double v[24] = {0};
        char *p = line;
        int i;
        for (i = 0; i < ncols; i++) {
            char *end;
            v[i] = strtod(p, &end);
            if (end == p) {
                break;
            }
            p = end;
            if (*p == ',') {
                p++;
            }
        }
        if (i < ncols) {
            continue;
        }
        row_t[nrows] = v[0];
        for (i = 0; i < 3; i++) {
            row_g[nrows][i] = v[gc + i] * gscale;
            row_a[nrows][i] = v[ac + i] * ascale;
        }
        for (i = 0; i < 4 && qc >= 0; i++) {
            row_q[nrows][i] = v[qc + i];
        }
        row_m[nrows] = mc >= 0 ? (int)v[mc] : 0;
        nrows++;
    }
    fclose(fp);
    return nrows > 100;
}

typedef struct {
    double rms_f, max_f, rms_q, max_q; /* after the initial rest (t >= 26.5 s) */
    double rms_m, max_m;               /* float, movement == 1 only */
    double fq_max;                     /* float against fixed, inclination */
    int n;
} broad_result;

static void run_broad(const fusion_config_f *c, broad_result *r)
{
    pair p;
    double s_f = 0;
    double s_q = 0;
    double s_m = 0;
    int n_m = 0;
    int k;
    memset(r, 0, sizeof(*r));
    pair_init(&p, c);
    for (k = 0; k < nrows; k++) {
        double qf[4];
        double qq[4];
        double ef;
        double eq;
        pair_update(&p, (uint64_t)llround(row_t[k] * 1e6), row_g[k], row_a[k]);
        if (p.st_f != FUSION_OK || p.st_q != FUSION_OK) {
            continue;
        }
        quat_f(&p, qf);
        quat_q(&p, qq);
        ef = incl_err(qf, row_q[k]) * RAD2DEG;
        eq = incl_err(qq, row_q[k]) * RAD2DEG;
        if (!(ef == ef) || !(eq == eq)) {
            r->max_f = INFINITY;
            continue;
        }
        if (row_t[k] >= 26.5) {
            double d = incl_err(qf, qq) * RAD2DEG;
            s_f += ef * ef;
            s_q += eq * eq;
            r->max_f = ef > r->max_f ? ef : r->max_f;
            r->max_q = eq > r->max_q ? eq : r->max_q;
            r->fq_max = d > r->fq_max ? d : r->fq_max;
            r->n++;
        }
        if (row_m[k] == 1) {
            s_m += ef * ef;
            r->max_m = ef > r->max_m ? ef : r->max_m;
            n_m++;
        }
    }
    r->rms_f = r->n > 0 ? sqrt(s_f / r->n) : INFINITY;
    r->rms_q = r->n > 0 ? sqrt(s_q / r->n) : INFINITY;
    r->rms_m = n_m > 0 ? sqrt(s_m / n_m) : INFINITY;
}

/* BROAD trial 07 (fast rotation, up to 1400 deg/s).  Figures with the default
 * gains (measured): float RMS 1.60 deg, worst 4.59 deg; fixed the same within
 * 0.002 deg.  Held with a 1.3x margin; float and fixed within 0.01 deg. */
static void test_broad_fast_rotation(void)
{
    static const float table[][3] = {{0.0f, 3.0f, 0.1f}, {0.05f, 3.0f, 0.1f}, {0.1f, 3.0f, 0.05f},
                                     {0.1f, 3.0f, 0.1f}, {0.1f, 3.0f, 0.2f},  {0.2f, 3.0f, 0.1f},
                                     {0.5f, 3.0f, 0.1f}, {0.5f, 3.0f, 0.5f},  {1.0f, 3.0f, 0.5f},
                                     {2.0f, 3.0f, 0.5f}};
    char why[600];
    fusion_config_f c;
    broad_result r;
    size_t i;
    if (!load_csv("data/broad_07_fast_rotation_B_excerpt.csv", 18, 1, 1.0, 4, 1.0 / 9.80665, 10, 17,
                  why, sizeof(why))) {
        test_skip(why);
        return;
    }
    for (i = 0; i < sizeof(table) / sizeof(table[0]); i++) {
        fusion_config_default_f(&c);
        c.kp = table[i][0];
        c.kp_rest = table[i][1];
        c.acc_reject = table[i][2];
        run_broad(&c, &r);
        test_figure("BROAD gains",
                    "kp %.2f/s kp_rest %.1f/s acc_reject %.2f g: float RMS %.3f worst %.3f deg, "
                    "fixed RMS %.3f worst %.3f deg",
                    (double)c.kp, (double)c.kp_rest, (double)c.acc_reject, r.rms_f, r.max_f,
                    r.rms_q, r.max_q);
    }
    fusion_config_default_f(&c);
    run_broad(&c, &r);
    test_figure("BROAD default (t >= 26.5 s)",
                "%d samples: float RMS %.3f worst %.3f deg; fixed RMS %.3f worst %.3f deg; "
                "float-fixed worst %.4f deg",
                r.n, r.rms_f, r.max_f, r.rms_q, r.max_q, r.fq_max);
    test_figure("BROAD default (movement == 1)", "float RMS %.3f worst %.3f deg", r.rms_m, r.max_m);
    CHECK(r.n > 7000, "samples compared: %d", r.n);
    CHECK(r.rms_f < 1.3 * 1.60 && r.max_f < 1.3 * 4.59, "float: RMS %g worst %g", r.rms_f, r.max_f);
    CHECK(r.rms_q < 1.3 * 1.60 && r.max_q < 1.3 * 4.59, "fixed: RMS %g worst %g", r.rms_q, r.max_q);
    CHECK(r.rms_m < 1.3 * 1.60 && r.max_m < 1.3 * 4.59, "movement: RMS %g worst %g", r.rms_m,
          r.max_m);
    CHECK(r.fq_max < 0.01, "float and fixed agree: %g deg", r.fq_max);
}

/* x-io Fusion example data: finite, continuous, bounded drift at rest.  Rest
 * windows: |gyro| < 3 deg/s for at least 2 s; the drift is the inclination
 * change from 1 s into the window (after the rest gain has pulled the
 * estimate onto gravity) to its end. */
static void test_xio_sensor_data(void)
{
    char why[600];
    fusion_config_f c;
    pair p;
    double prev_f[4] = {1, 0, 0, 0};
    double prev_q[4] = {1, 0, 0, 0};
    double worst_jump = 0; /* step rotation beyond what the gyro explains, rad */
    double fq_max = 0;
    int started = 0;
    int bad = 0;
    int k;
    /* rest windows: |gyro| < 3 deg/s for at least 2 s */
    int win_start = -1;
    int windows = 0;
    double worst_drift = 0;
    int win_mark = -1;
    double worst_acc = 0;
    double win_q[4] = {1, 0, 0, 0};
    double win_end_q[4] = {1, 0, 0, 0};
    double win_acc[3] = {0, 0, 0};
    if (!load_csv("data/xio_fusion_sensor_data.csv", 10, 1, PI / 180.0, 4, 1.0, -1, -1, why,
                  sizeof(why))) {
        test_skip(why);
        return;
    }
    fusion_config_default_f(&c);
    pair_init(&p, &c);
    for (k = 0; k < nrows; k++) {
        double qf[4];
        double qq[4];
        double gn =
            sqrt(row_g[k][0] * row_g[k][0] + row_g[k][1] * row_g[k][1] + row_g[k][2] * row_g[k][2]);
        pair_update(&p, (uint64_t)llround(row_t[k] * 1e6) + 1000000u, row_g[k], row_a[k]);
        if (p.st_f == FUSION_PENDING) {
            continue;
        }
        if (p.st_f != FUSION_OK || p.st_q != FUSION_OK) {
            bad++;
            continue;
        }
        quat_f(&p, qf);
        quat_q(&p, qq);
        if (!(qf[0] == qf[0]) || !(qf[1] == qf[1]) || !(qf[2] == qf[2]) || !(qf[3] == qf[3])) {
            bad++;
            continue;
        }
        if (started) {
            double dt = row_t[k] - row_t[k - 1];
            /* gyro rotation plus the largest correction kp * dt (|e| <= 1), plus slack */
            double allowed = (gn + 0.2) * dt + (double)c.kp_rest * dt + 1e-4;
            double step = quat_angle(prev_f, qf) - allowed;
            double step_q = quat_angle(prev_q, qq) - allowed;
            worst_jump = step > worst_jump ? step : worst_jump;
            worst_jump = step_q > worst_jump ? step_q : worst_jump;
        }
        if (incl_err(qf, qq) > fq_max) {
            fq_max = incl_err(qf, qq);
        }
        memcpy(prev_f, qf, sizeof(qf));
        memcpy(prev_q, qq, sizeof(qq));
        started = 1;
        if (gn < 3.0 * PI / 180.0) {
            if (win_start < 0) {
                win_start = k;
                win_mark = -1;
            }
            if (win_mark < 0 && row_t[k] - row_t[win_start] >= 1.0) {
                win_mark = k; /* the rest gain has converged the filter by now */
                memcpy(win_q, qf, sizeof(qf));
                memset(win_acc, 0, sizeof(win_acc));
            }
            if (win_mark >= 0) {
                int j;
                for (j = 0; j < 3; j++) {
                    win_acc[j] += row_a[k][j];
                }
                memcpy(win_end_q, qf, sizeof(qf));
            }
        } else {
            if (win_mark >= 0 && row_t[k - 1] - row_t[win_start] >= 2.0) {
                double d = incl_err(win_q, win_end_q) * RAD2DEG;
                double e = incl_to_acc(win_end_q, win_acc) * RAD2DEG;
                windows++;
                worst_drift = d > worst_drift ? d : worst_drift;
                worst_acc = e > worst_acc ? e : worst_acc;
            }
            win_start = -1;
            win_mark = -1;
        }
    }
    if (win_mark >= 0 && row_t[nrows - 1] - row_t[win_start] >= 2.0) {
        double d = incl_err(win_q, win_end_q) * RAD2DEG;
        double e = incl_to_acc(win_end_q, win_acc) * RAD2DEG;
        windows++;
        worst_drift = d > worst_drift ? d : worst_drift;
        worst_acc = e > worst_acc ? e : worst_acc;
    }
    test_figure("x-io",
                "%d rows, rest windows >= 2 s: %d, worst inclination drift from 1 s into a window "
                "to its end %.3f deg, worst angle at a window's end to the mean accelerometer from "
                "1 s into it %.3f deg, "
                "worst unexplained step %.2e rad, float-fixed worst %.4f deg",
                nrows, windows, worst_drift, worst_acc, worst_jump, fq_max * RAD2DEG);
    CHECK(bad == 0, "%d samples rejected or NaN", bad);
    CHECK(worst_jump <= 0.0, "a step beyond the gyro: %g rad", worst_jump);
    CHECK(windows >= 1, "no rest window found");
    CHECK(worst_drift < 1.0, "inclination drift at rest %g deg", worst_drift);
    CHECK(worst_acc < 1.0, "inclination against the accelerometer at rest %g deg", worst_acc);
    CHECK(fq_max * RAD2DEG < 0.05, "float and fixed agree: %g deg", fq_max * RAD2DEG);
}

static const test_case cases[] = {
    TEST(test_config_errors),
    TEST(test_update_errors),
    TEST(test_initial_attitude),
    TEST(test_constant_rate_integration),
    TEST(test_bias_at_rest),
    TEST(test_gap),
    TEST(test_gap_correction),
    TEST(test_tilt_recovery),
    TEST(test_large_offsets),
    TEST(test_accel_errors),
    TEST(test_ramped_acceleration),
    TEST(test_steady_curve),
    TEST(test_gref_follows_drift),
    TEST(test_turned_over_noisy),
    TEST(test_offset_and_orientation_change),
    TEST(test_turn_after_moving_start),
    TEST(test_no_recentring),
    TEST(test_offset_5dps_regression),
    TEST(test_start_bias_criterion),
    TEST(test_motion_not_rest),
    TEST(test_offset_change),
    TEST(test_bias_clamp_ramp),
    TEST(test_linear_acc_rejection),
    TEST(test_broad_fast_rotation),
    TEST(test_xio_sensor_data),
};

int main(int argc, char **argv)
{
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
