/* SPDX-License-Identifier: MIT */
/**
 * @file fusion.h
 * @brief Gyro + accelerometer orientation filter (Mahony family) in float and in Q24 fixed point.
 *
 * One design, two instantiations of fusion_impl.inc: `_f` (float, for FPU
 * cores) and `_q` (int32_t Q24, 1.0 = 2^24, integer only, for Cortex-M0).
 * The fixed version follows the float one operation by operation; only the
 * arithmetic primitives differ (see fusion_float.c, fusion_fixed.c).
 *
 * Frames: world z up (gravity is -z), sensor frame of the IMU axes.  The
 * output q = (w, x, y, z) (Hamilton, scalar first) is the sensor relative to
 * the world in the convention of cardan.h: v_world = q v_sensor q*, so
 * R(q) = transpose(T_sensor/world) and cardan_matrix_from_quat(_f/_q30)
 * gives T.  Heading is unobservable without a magnetometer: it starts at the
 * shortest-arc alignment of the first gravity estimate and drifts with the
 * gyro; roll and pitch (the inclination) are held by the accelerometer.
 *
 * Algorithm, per sample (timestamps from the data-ready edges):
 * 1. first sample: timestamp kept, accelerometer and gyro averaged (and
 *    their ranges kept) over the first init_samples samples; then q is the
 *    shortest rotation taking the mean specific force onto +z.  If the
 *    accelerometer was steady (every component's spread max - min below
 *    rest_acc, the mean |a| within rest_norm of 1 g), the mean |a| becomes
 *    the gravity reference g_ref (else g_ref = 1 g); if the gyro was still
 *    too (every component's spread below rest_gyro, every mean within
 *    FUSION_BIAS_MAX), the mean gyro becomes the bias, whatever its size up
 *    to that limit.  Until then update returns FUSION_PENDING.
 * 2. dt = t - t_prev from the timestamps (jitter and missed samples give
 *    longer dt, integrated as they are); dt above max_dt_us is a gap: dt is
 *    taken as 0 for that step (counted in gaps), so neither the gyro nor the
 *    accelerometer correction moves q (the correction acts through the
 *    integration); the next step corrects as usual.
 * 3. Rest.  g_ref is gravity as this accelerometer measures it at rest:
 *    zero-g offsets and sensitivity errors move it from 1 g, for an
 *    MPU-6050 within its datasheet tolerances from 0.866 to 1.140 g (initial
 *    tolerances) or 0.78 to 1.23 g (with their change over 0..70 deg C).
 *    Rest needs |a| within rest_acc of g_ref (or of 1 g, when g_ref is
 *    further from 1 g than that: an orientation where the errors cancel)
 *    and the running mean of a (time constant 0.1 s) within rest_norm of 1 g
 *    in norm, and the gyro "still", |gyro - bias| < rest_gyro (a bias is
 *    known), or "steady", its deviation from its running mean (time constant
 *    0.1 s) below rest_gyro at a mean rate within FUSION_BIAS_MAX with each
 *    accelerometer component within rest_acc of its running mean.  At rest
 *    (at_rest) after still for rest_time_us: the bias follows the gyro with
 *    rate k_bias (first-order low-pass, time constant 1/k_bias), g_ref
 *    follows |a| with time constant 10 s (a drift with temperature; an
 *    acceleration that builds up while the gyro is still ends the rest
 *    before g_ref can follow it).  At rest after steady but not still for
 *    rest_time_us with no bias known, or for 10 rest_time_us (5 s by
 *    default) with one: the running mean becomes the bias (a large offset
 *    learned after a moving start, or a bias that changed).  A steady turn
 *    about the vertical below FUSION_BIAS_MAX lasting that long, with |a|
 *    near g_ref or 1 g, is indistinguishable from an offset without a
 *    magnetometer and is taken for one.  At rest the correction gain is
 *    kp_rest instead of kp.  The bias is limited to +-FUSION_BIAS_MAX per
 *    component.  Re-centring, when the gyro and the accelerometer are steady
 *    with the running mean within rest_norm of 1 g but its norm not within
 *    rest_acc / 2 of g_ref (the sensor was turned into an orientation where
 *    its accelerometer errors give another |a|, or started moving): after 10
 *    rest_time_us (5 s) with the gyro still against a known bias, that norm
 *    becomes g_ref and rest can follow; after 20 rest_time_us (10 s) with no
 *    bias known, or 40 (20 s) with a known bias the gyro is not still
 *    against (an offset that changed while the sensor was turned, which
 *    could otherwise never be at rest again), it becomes g_ref and the
 *    gyro's running mean the bias.  So a constant linear acceleration (up to
 *    0.75 g with rest_norm 0.25 g) lasting 5 s with a still gyro (a vehicle,
 *    a lift) is taken for gravity, and a steady turn with its centripetal
 *    acceleration lasting 10 s with no bias known, or 20 s with one, is taken
 *    for gravity and an offset; the next rest (1 g is near again) relearns
 *    the bias 5 s after it.  A g_ref taken at a start in an accelerating
 *    vehicle stays until such a re-centring.
 * 4. correction (Mahony): e = a/|a| x v, v = R(q)^T e_z the estimated up
 *    direction in the sensor frame; w = gyro - bias + kp e, the correction
 *    skipped when |a| is further than acc_reject from both g_ref and 1 g
 *    (linear acceleration, impacts).  There is no integral term: the bias is learned at rest only,
 *    and a bias not yet known tilts the estimate by asin(|bias| / kp) in
 *    motion until the first rest.
 * 5. integration: q = q (x) dq, dq = (1 - |h|^2/2, h (1 - |h|^2/6)),
 *    h = w dt / 2 (second-order expansion of exp(h)), then normalisation.
 *
 * Fixed point against float: the Q24 version follows the same steps with
 * products rounded to nearest; on the BROAD trial the two inclinations stay
 * within 0.002 deg of each other (tested bound 0.01 deg), and pure gyro
 * integration over 400 steps errs by at most 6.2e-5 rad in either.
 *
 * Gains (units): kp, kp_rest in 1/s (rad/s of correction per unit of
 * sin(error angle)); k_bias in 1/s; rest_gyro in rad/s; rest_acc, rest_norm,
 * acc_reject in g (fraction of standard gravity); times in microseconds.
 *
 * Pure computation: no I/O, no heap, no global state.
 */
#ifndef FIRMWARE_FUSION_H
#define FIRMWARE_FUSION_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Status codes: 0 success, positive informational, negative errors. */
typedef enum {
    FUSION_OK = 0,        /* sample used, output valid */
    FUSION_PENDING = 1,   /* sample used for the initial average, no output yet */
    FUSION_ERR_ARG = -1,  /* NULL pointer or invalid configuration */
    FUSION_ERR_TIME = -2, /* timestamp not later than the previous one: sample rejected */
    FUSION_ERR_INPUT = -3 /* non-finite or out-of-range gyro/accelerometer value: rejected */
} fusion_status;

/** Q24: 1.0 in the fixed-point format of the _q variant. */
#define FUSION_Q24_ONE ((int32_t)1 << 24)
/** Converts a constant to Q24 at compile time (for configuration literals). */
#define FUSION_Q24(x) ((int32_t)((x)*16777216.0 + ((x) >= 0 ? 0.5 : -0.5)))
/** Largest |gyro| component accepted, rad/s (2000 deg/s = 34.9 rad/s, with margin). */
#define FUSION_GYRO_MAX 60
/** Largest |gyro bias| component estimated, rad/s (40.1 deg/s): the MPU-6050's
 * initial zero-rate tolerance of +-20 deg/s plus its +-20 deg/s over temperature. */
#define FUSION_BIAS_MAX 0.7
/** Largest |acc| component accepted, g. */
#define FUSION_ACC_MAX 32
/** Largest init_samples. */
#define FUSION_INIT_MAX 1024u

/** Configuration, float.  See the file comment for meanings and units. */
typedef struct {
    float kp;              /* 1/s, correction gain in motion */
    float kp_rest;         /* 1/s, correction gain at rest */
    float k_bias;          /* 1/s, bias follow rate at rest */
    float rest_gyro;       /* rad/s, rest: |gyro - bias| or gyro - running mean below this */
    float rest_acc;        /* g, rest: acc - running mean (each component) and
                              | |a| - g_ref | below this */
    float rest_norm;       /* g, rest and start-up: the mean |a| within this of 1 g
                              (the accelerometer's own errors) */
    float acc_reject;      /* g, no correction when |a| is further than this from g_ref and
                              from 1 g */
    uint32_t rest_time_us; /* rest must last this long before it is used */
    uint32_t max_dt_us;    /* longer intervals are gaps (not integrated) */
    uint32_t init_samples; /* 1..FUSION_INIT_MAX samples averaged at start */
} fusion_config_f;

/** Configuration, Q24 (members as fusion_config_f, reals in Q24). */
typedef struct {
    int32_t kp;
    int32_t kp_rest;
    int32_t k_bias;
    int32_t rest_gyro;
    int32_t rest_acc;
    int32_t rest_norm;
    int32_t acc_reject;
    uint32_t rest_time_us;
    uint32_t max_dt_us;
    uint32_t init_samples;
} fusion_config_q;

/** Filter state, float (caller-owned; read q, bias and the counters, write nothing). */
typedef struct {
    fusion_config_f cfg;
    float q[4];            /* sensor relative to world, unit, (w, x, y, z) */
    float bias[3];         /* rad/s, gyro bias estimate */
    float init_acc[3];     /* running mean during the start */
    float init_gyro[3];    /* running mean during the start */
    float init_acc_lo[3];  /* smallest value during the start */
    float init_acc_hi[3];  /* largest value during the start */
    float init_gyro_lo[3]; /* smallest value during the start */
    float init_gyro_hi[3]; /* largest value during the start */
    float init_gyro_max;   /* rad/s, start-up gyro spread, raised to rest_gyro when the
                              start was not still otherwise: below rest_gyro iff the
                              start-up mean became the bias */
    float gyro_mean[3];    /* rad/s, running mean (time constant 0.1 s) for rest */
    float acc_mean[3];     /* g, running mean (time constant 0.1 s) for rest */
    float g_ref;           /* g, |a| of gravity as this accelerometer measures it (step 3) */
    uint64_t t_prev_us;    /* timestamp of the last accepted sample */
    uint32_t n;            /* samples accepted */
    uint32_t rest_us;      /* time the sensor has been still against the bias */
    uint32_t steady_us;    /* time the sensor has been steady but not still */
    uint32_t far_us;       /* time steady with the mean |a| plausible but away from g_ref */
    uint32_t gaps;         /* intervals above max_dt_us */
    uint8_t at_rest;       /* 1 while rest is detected */
    uint8_t bias_ok;       /* 1 once bias holds an estimate (start-up or rest) */
    uint8_t ready;         /* 1 once q is valid */
} fusion_f;

/** Filter state, Q24 (members as fusion_f, reals in Q24). */
typedef struct {
    fusion_config_q cfg;
    int32_t q[4];
    int32_t bias[3];
    int32_t init_acc[3];
    int32_t init_gyro[3];
    int32_t init_acc_lo[3];
    int32_t init_acc_hi[3];
    int32_t init_gyro_lo[3];
    int32_t init_gyro_hi[3];
    int32_t init_gyro_max;
    int32_t gyro_mean[3];
    int32_t acc_mean[3];
    int32_t g_ref;
    uint64_t t_prev_us;
    uint32_t n;
    uint32_t rest_us;
    uint32_t steady_us;
    uint32_t far_us;
    uint32_t gaps;
    uint8_t at_rest;
    uint8_t bias_ok;
    uint8_t ready;
} fusion_q;

/**
 * Fills *cfg with the defaults: kp 0.1/s, kp_rest 3/s, k_bias 0.5/s,
 * rest_gyro 0.05 rad/s, rest_acc 0.05 g, rest_norm 0.25 g, acc_reject 0.1 g,
 * rest_time 0.5 s, max_dt 0.1 s, init_samples 32.  Chosen on the BROAD
 * fast-rotation trial (inclination error after the initial rest, float and
 * Q24 alike: RMS 1.59 deg, worst 4.59 deg; gyro integration alone: RMS
 * 1.74, worst 4.35; kp 1/s: RMS 3.3, worst 10.1), see
 * host_tests/test_fusion.c; rest_norm covers an MPU-6050 within its
 * datasheet's zero-g and sensitivity tolerances over 0..70 deg C.
 */
void fusion_config_default_f(fusion_config_f *cfg);
/** Q24 default gains: the float defaults rounded to Q24. */
void fusion_config_default_q(fusion_config_q *cfg);

/**
 * Starts a filter with cfg (copied).  FUSION_OK, or FUSION_ERR_ARG (NULL,
 * init_samples outside 1..FUSION_INIT_MAX, max_dt_us outside 1..100000,
 * kp or kp_rest outside 0..10, k_bias outside 0..10, rest_gyro, rest_acc or
 * rest_norm outside 0..1, acc_reject outside 0..4, or NaN).  These limits, the input
 * limits and the bias limit FUSION_BIAS_MAX keep every Q24 intermediate below
 * 128 in magnitude (bounds in fusion_impl.inc).
 */
fusion_status fusion_init_f(fusion_f *f, const fusion_config_f *cfg);
/** Q24 variant of fusion_init_f. */
fusion_status fusion_init_q(fusion_q *f, const fusion_config_q *cfg);

/**
 * Feeds one sample: t_us its timestamp (microseconds, increasing), gyro in
 * rad/s (|.| <= FUSION_GYRO_MAX), acc the specific force in g
 * (|.| <= FUSION_ACC_MAX), both in the sensor frame.  Returns FUSION_OK,
 * FUSION_PENDING (start-up average), FUSION_ERR_ARG, FUSION_ERR_TIME,
 * FUSION_ERR_INPUT (state unchanged on errors).
 */
fusion_status fusion_update_f(fusion_f *f, uint64_t t_us, const float gyro[3], const float acc[3]);
/** Q24 variant of fusion_update_f (gyro in Q24 rad/s, acc in Q24 g). */
fusion_status fusion_update_q(fusion_q *f, uint64_t t_us, const int32_t gyro[3],
                              const int32_t acc[3]);

/** Copies the quaternion (w, x, y, z) to q.  FUSION_OK, FUSION_PENDING (not yet valid), or
 * FUSION_ERR_ARG. */
fusion_status fusion_quat_f(const fusion_f *f, float q[4]);
/** Q24 variant of fusion_quat_f (Q24 components). */
fusion_status fusion_quat_q(const fusion_q *f, int32_t q[4]);

#ifdef __cplusplus
}
#endif

#endif /* FIRMWARE_FUSION_H */
