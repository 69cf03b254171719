/* SPDX-License-Identifier: MIT */
/**
 * @file fusion_impl.inc
 * @brief The one implementation of fusion.h, instantiated by fusion_float.c and fusion_fixed.c.
 *
 * The including file defines the scalar type and its arithmetic:
 *   FX            scalar type (float, or int32_t Q24)
 *   FN(name)      public name with its suffix (_f, _q)
 *   ST, CFG       state and configuration types
 *   C(x)          constant from a double literal (folded at compile time)
 *   MUL(a, b)     product (fixed: rounded to nearest)
 *   DIVN(a, n)    a / n for an integer n >= 1 (fixed: truncated)
 *   ABS(a)        |a|
 *   NORM3(v, u)   |v| of a 3-vector; u = v / |v| when |v| > 0 (returns 0, u untouched, else)
 *   NORM4(q)      normalises a 4-vector in place (non-zero by construction)
 *   DT_S(us)      seconds of an interval of us microseconds (us <= 100000)
 *   DT_HALF_S(us) half of it, rounded once (no bias from halving a rounded value)
 * Sums and differences are written with + and -.  Every intermediate stays
 * below 128 in magnitude (the Q24 range), so the fixed version cannot
 * overflow: |gyro| <= 60 and |acc| <= 32 (input checks), |bias| <=
 * FUSION_BIAS_MAX (clamped; the running mean of the gyro, not clamped, is
 * below 60 as the gyro is), so |gyro - bias| <= 60.7,
 * |gyro - mean| <= 120, |acc - mean| <= 64; the correction adds
 * kp |e| <= 10 * 1.01 (kp <= 10 by the configuration check, e a cross
 * product of two unit vectors), so |w| <= 71; squares are formed only of
 * values below 1 (rest thresholds, checked componentwise first) or of
 * |h| = |w| dt / 2 <= 3.6 (dt <= 0.1 s), |h|^2 <= 39.  g_ref is an |a|, the
 * norm of a running mean of a, or a convex combination of such (its follow
 * moves it by a fraction <= 0.01 of anorm - g_ref), so 0 <= g_ref <= 32 sqrt(3)
 * = 55.5, as |a| and the mean's norm are.
 */

/* Default gains and thresholds, tuned on the BROAD fast-rotation trial
 * (host_tests/test_fusion.c prints the table).  Units in fusion.h. */
#define FUSION_DEF_KP         0.1
#define FUSION_DEF_KP_REST    3.0
#define FUSION_DEF_K_BIAS     0.5
#define FUSION_DEF_REST_GYRO  0.05
#define FUSION_DEF_REST_ACC   0.05
#define FUSION_DEF_REST_NORM  0.25
#define FUSION_DEF_ACC_REJECT 0.1
#define FUSION_DEF_REST_US    500000u
#define FUSION_DEF_MAX_DT_US  100000u
#define FUSION_DEF_INIT       32u
#define FUSION_MAX_DT_LIMIT   100000u /* keeps |w dt / 2|^2 within range */
#define FUSION_REST_RATE      10.0    /* 1/s: running means for rest, time constant 0.1 s */
#define FUSION_REST_LONG      10u     /* rest against a known bias: rest_time times this */
#define FUSION_GREF_RATE      0.1     /* 1/s: g_ref follows |a| at rest, time constant 10 s */
#define FUSION_FAR_NEW        20u     /* re-centring with no bias known: rest_time times this */
#define FUSION_FAR_OLD        40u     /* ... with a known bias the gyro is not still against */

void FN(fusion_config_default)(CFG *cfg)
{
    if (cfg == NULL) {
        return;
    }
    cfg->kp = C(FUSION_DEF_KP);
    cfg->kp_rest = C(FUSION_DEF_KP_REST);
    cfg->k_bias = C(FUSION_DEF_K_BIAS);
    cfg->rest_gyro = C(FUSION_DEF_REST_GYRO);
    cfg->rest_acc = C(FUSION_DEF_REST_ACC);
    cfg->rest_norm = C(FUSION_DEF_REST_NORM);
    cfg->acc_reject = C(FUSION_DEF_ACC_REJECT);
    cfg->rest_time_us = FUSION_DEF_REST_US;
    cfg->max_dt_us = FUSION_DEF_MAX_DT_US;
    cfg->init_samples = FUSION_DEF_INIT;
}

/* A gain or threshold is valid in [0, lim] (NaN fails every comparison). */
static int FN(in_range)(FX x, FX lim)
{
    return x >= C(0.0) && x <= lim;
}

fusion_status FN(fusion_init)(ST *f, const CFG *cfg)
{
    if (f == NULL || cfg == NULL || cfg->init_samples < 1u || cfg->init_samples > FUSION_INIT_MAX ||
        cfg->max_dt_us < 1u || cfg->max_dt_us > FUSION_MAX_DT_LIMIT ||
        !FN(in_range)(cfg->kp, C(10.0)) || !FN(in_range)(cfg->kp_rest, C(10.0)) ||
        !FN(in_range)(cfg->k_bias, C(10.0)) || !FN(in_range)(cfg->rest_gyro, C(1.0)) ||
        !FN(in_range)(cfg->rest_acc, C(1.0)) || !FN(in_range)(cfg->rest_norm, C(1.0)) ||
        !FN(in_range)(cfg->acc_reject, C(4.0))) {
        return FUSION_ERR_ARG;
    }
    memset(f, 0, sizeof(*f));
    f->cfg = *cfg;
    f->q[0] = C(1.0);
    return FUSION_OK;
}

/* Shortest rotation taking the unit vector u (sensor frame) onto +z:
 * q = normalise(1 + u.z, u x z) = normalise(1 + u2, u1, -u0, 0); for u
 * pointing down, a half turn about x. */
static void FN(quat_from_up)(const FX u[3], FX q[4])
{
    FX w = C(1.0) + u[2];
    if (w < C(1e-6)) {
        q[0] = C(0.0);
        q[1] = C(1.0);
        q[2] = C(0.0);
        q[3] = C(0.0);
        return;
    }
    q[0] = w;
    q[1] = u[1];
    q[2] = C(0.0) - u[0];
    q[3] = C(0.0);
    NORM4(q);
}

/* Start-up: running means and ranges of acc and gyro; the last sample sets q
 * and, if the sensor was still, the bias (the criterion is in fusion.h). */
static fusion_status FN(start)(ST *f, uint64_t t_us, const FX gyro[3], const FX acc[3])
{
    uint32_t n1 = f->n + 1u;
    FX u[3];
    FX anorm;
    FX spread = C(0.0);
    int acc_still;
    int still;
    int i;
    for (i = 0; i < 3; i++) {
        f->init_acc[i] = f->init_acc[i] + DIVN(acc[i] - f->init_acc[i], n1);
        f->init_gyro[i] = f->init_gyro[i] + DIVN(gyro[i] - f->init_gyro[i], n1);
        if (n1 == 1u || gyro[i] < f->init_gyro_lo[i]) {
            f->init_gyro_lo[i] = gyro[i];
        }
        if (n1 == 1u || gyro[i] > f->init_gyro_hi[i]) {
            f->init_gyro_hi[i] = gyro[i];
        }
        if (n1 == 1u || acc[i] < f->init_acc_lo[i]) {
            f->init_acc_lo[i] = acc[i];
        }
        if (n1 == 1u || acc[i] > f->init_acc_hi[i]) {
            f->init_acc_hi[i] = acc[i];
        }
    }
    f->n = n1;
    f->t_prev_us = t_us;
    if (n1 < f->cfg.init_samples) {
        return FUSION_PENDING;
    }
    anorm = NORM3(f->init_acc, u);
    if (anorm <= C(0.0)) {
        u[0] = C(0.0);
        u[1] = C(0.0);
        u[2] = C(1.0);
    }
    acc_still = ABS(anorm - C(1.0)) < f->cfg.rest_norm;
    still = 1;
    for (i = 0; i < 3; i++) {
        FX d = f->init_gyro_hi[i] - f->init_gyro_lo[i];
        spread = d > spread ? d : spread;
        if (!(f->init_acc_hi[i] - f->init_acc_lo[i] < f->cfg.rest_acc)) {
            acc_still = 0;
        }
        if (ABS(f->init_gyro[i]) > C(FUSION_BIAS_MAX)) {
            still = 0;
        }
        f->gyro_mean[i] = f->init_gyro[i];
        f->acc_mean[i] = f->init_acc[i];
    }
    still = still && acc_still;
    FN(quat_from_up)(u, f->q);
    /* a steady accelerometer measured gravity, whatever the gyro did */
    f->g_ref = acc_still ? anorm : C(1.0);
    if (still && spread < f->cfg.rest_gyro) {
        for (i = 0; i < 3; i++) {
            f->bias[i] = f->init_gyro[i];
        }
        f->bias_ok = 1;
        f->init_gyro_max = spread;
    } else {
        f->init_gyro_max = spread > f->cfg.rest_gyro ? spread : f->cfg.rest_gyro;
    }
    f->ready = 1;
    return FUSION_OK;
}

/* t + dt_us, saturated. */
static uint32_t FN(add_us)(uint32_t t, uint64_t dt_us)
{
    uint64_t r = (uint64_t)t + dt_us;
    return r > UINT32_MAX ? UINT32_MAX : (uint32_t)r;
}

/* b limited to +-FUSION_BIAS_MAX. */
static FX FN(clamp_bias)(FX b)
{
    if (b > C(FUSION_BIAS_MAX)) {
        return C(FUSION_BIAS_MAX);
    }
    if (b < C(0.0) - C(FUSION_BIAS_MAX)) {
        return C(0.0) - C(FUSION_BIAS_MAX);
    }
    return b;
}

/* The gyro's running mean becomes the bias (clamped); w = gyro - bias again. */
static void FN(take_mean_bias)(ST *f, const FX gyro[3], FX w[3])
{
    int i;
    for (i = 0; i < 3; i++) {
        f->bias[i] = FN(clamp_bias)(f->gyro_mean[i]);
        w[i] = gyro[i] - f->bias[i];
    }
    f->bias_ok = 1;
}

fusion_status FN(fusion_update)(ST *f, uint64_t t_us, const FX gyro[3], const FX acc[3])
{
    FX an[3] = {C(0.0), C(0.0), C(0.0)};
    FX w[3];
    FX dg[3];
    FX anorm;
    FX dt;
    FX kp;
    uint64_t dt_us;
    uint64_t long_us;
    FX um[3];
    FX mnorm;
    int acc_ok;
    int near;
    int far;
    int still;
    int steady;
    int i;
    if (f == NULL || gyro == NULL || acc == NULL) {
        return FUSION_ERR_ARG;
    }
    for (i = 0; i < 3; i++) {
        if (!(gyro[i] >= C(0.0) - C(FUSION_GYRO_MAX) && gyro[i] <= C(FUSION_GYRO_MAX)) ||
            !(acc[i] >= C(0.0) - C(FUSION_ACC_MAX) && acc[i] <= C(FUSION_ACC_MAX))) {
            return FUSION_ERR_INPUT;
        }
    }
    if (f->n > 0u && t_us <= f->t_prev_us) {
        return FUSION_ERR_TIME;
    }
    if (!f->ready) {
        return FN(start)(f, t_us, gyro, acc);
    }
    dt_us = t_us - f->t_prev_us;
    f->t_prev_us = t_us;
    if (f->n < UINT32_MAX) {
        f->n++;
    }
    if (dt_us > f->cfg.max_dt_us) {
        f->gaps++;
        dt_us = 0;
    }
    dt = DT_S((uint32_t)dt_us);
    anorm = NORM3(acc, an);
    long_us = (uint64_t)f->cfg.rest_time_us * FUSION_REST_LONG;

    /* Rest needs |a| near g_ref (gravity as this accelerometer measures it)
     * and the running mean a plausible gravity, and the gyro either still
     * against a known bias (|gyro - bias| < rest_gyro, for rest_time: reacts
     * at once when a motion stops, and a slow steady turn is not rest) or
     * steady (deviation from its running mean below rest_gyro at a mean rate
     * that can be an offset, |mean| <= FUSION_BIAS_MAX, with each
     * accelerometer component within rest_acc of its running mean) for
     * rest_time without a known bias, FUSION_REST_LONG times longer with one
     * (an offset far from the estimate, or a steady turn).  Still: the bias
     * follows the gyro; steady only: the running mean becomes the bias.
     * Componentwise tests first, so that the squares stay small. */
    still = f->bias_ok;
    steady = 1;
    for (i = 0; i < 3; i++) {
        w[i] = gyro[i] - f->bias[i];
        dg[i] = gyro[i] - f->gyro_mean[i];
        if (!(ABS(w[i]) < f->cfg.rest_gyro)) {
            still = 0;
        }
        if (!(ABS(dg[i]) < f->cfg.rest_gyro) || !(ABS(acc[i] - f->acc_mean[i]) < f->cfg.rest_acc) ||
            ABS(f->gyro_mean[i]) > C(FUSION_BIAS_MAX)) {
            steady = 0;
        }
    }
    /* gravity plausible: the running mean's norm (steadier than one sample)
     * within rest_norm of 1 g; near: this sample's |a| within rest_acc of
     * g_ref, the gravity this accelerometer measured at rest, or, when g_ref
     * is further from 1 g than that, of 1 g (an orientation where its errors
     * cancel) */
    mnorm = NORM3(f->acc_mean, um);
    acc_ok = ABS(mnorm - C(1.0)) < f->cfg.rest_norm;
    near = acc_ok &&
           (ABS(anorm - f->g_ref) < f->cfg.rest_acc ||
            (!(ABS(f->g_ref - C(1.0)) < f->cfg.rest_acc) && ABS(anorm - C(1.0)) < f->cfg.rest_acc));
    still = still && MUL(w[0], w[0]) + MUL(w[1], w[1]) + MUL(w[2], w[2]) <
                         MUL(f->cfg.rest_gyro, f->cfg.rest_gyro);
    steady = steady && MUL(dg[0], dg[0]) + MUL(dg[1], dg[1]) + MUL(dg[2], dg[2]) <
                           MUL(f->cfg.rest_gyro, f->cfg.rest_gyro);
    /* Re-centring: steady with the mean a plausible gravity but its norm not
     * within rest_acc / 2 of g_ref (a sensor whose accelerometer
     * errors give another |a| in this orientation) for FUSION_REST_LONG rest
     * times with the gyro still against a known bias: the mean's norm becomes
     * g_ref, and rest can follow.  Half the tolerance, so that |a| at the edge
     * of near, where noise makes near come and go, is re-centred too.  With no
     * bias known, for FUSION_FAR_NEW rest times; with a known bias that the
     * gyro is not still against, for FUSION_FAR_OLD: then the running mean of
     * the gyro becomes the bias as well (an offset that changed while the
     * sensor was turned; else no rest could ever be found again).  A steady
     * turn's centripetal acceleration lasting that long is taken for gravity
     * and its rate for an offset. */
    far = steady && acc_ok && !(ABS(mnorm - f->g_ref) < MUL(C(0.5), f->cfg.rest_acc));
    f->far_us = far ? FN(add_us)(f->far_us, dt_us) : 0u;
    if (f->bias_ok && still && (uint64_t)f->far_us >= long_us) {
        f->g_ref = mnorm;
        f->far_us = 0u;
    } else if ((uint64_t)f->far_us >=
               (uint64_t)f->cfg.rest_time_us * (f->bias_ok ? FUSION_FAR_OLD : FUSION_FAR_NEW)) {
        f->g_ref = mnorm;
        FN(take_mean_bias)(f, gyro, w);
        f->far_us = 0u;
    }
    still = still && near;
    steady = steady && near;
    f->rest_us = still ? FN(add_us)(f->rest_us, dt_us) : 0u;
    f->steady_us = steady && !still ? FN(add_us)(f->steady_us, dt_us) : 0u;
    if (f->rest_us >= f->cfg.rest_time_us) {
        FX kdt = MUL(f->cfg.k_bias, dt);
        for (i = 0; i < 3; i++) {
            f->bias[i] = FN(clamp_bias)(f->bias[i] + MUL(kdt, gyro[i] - f->bias[i]));
            w[i] = gyro[i] - f->bias[i];
        }
        f->at_rest = 1;
    } else if (f->steady_us >= f->cfg.rest_time_us &&
               (!f->bias_ok || (uint64_t)f->steady_us >= long_us)) {
        FN(take_mean_bias)(f, gyro, w);
        f->rest_us = f->steady_us; /* still from now on: the rest goes on */
        f->at_rest = 1;
    } else {
        f->at_rest = 0;
    }
    {
        FX alpha = MUL(C(FUSION_REST_RATE), dt);
        for (i = 0; i < 3; i++) {
            f->gyro_mean[i] = f->gyro_mean[i] + MUL(alpha, gyro[i] - f->gyro_mean[i]);
            f->acc_mean[i] = f->acc_mean[i] + MUL(alpha, acc[i] - f->acc_mean[i]);
        }
        if (f->at_rest) {
            /* at rest |a| is gravity as this sensor measures it; followed slowly
             * (time constant 10 s: a drift with temperature), so that an
             * acceleration building up while the gyro is still is not */
            f->g_ref = f->g_ref + MUL(MUL(C(FUSION_GREF_RATE), dt), anorm - f->g_ref);
        }
    }

    /* Mahony correction: e = a/|a| x v, v = R(q)^T e_z. */
    kp = f->at_rest ? f->cfg.kp_rest : f->cfg.kp;
    if (anorm > C(0.0) &&
        (ABS(anorm - f->g_ref) <= f->cfg.acc_reject || ABS(anorm - C(1.0)) <= f->cfg.acc_reject)) {
        const FX *q = f->q;
        FX v[3];
        FX e[3];
        v[0] = MUL(C(2.0), MUL(q[1], q[3]) - MUL(q[0], q[2]));
        v[1] = MUL(C(2.0), MUL(q[2], q[3]) + MUL(q[0], q[1]));
        v[2] = C(1.0) - MUL(C(2.0), MUL(q[1], q[1]) + MUL(q[2], q[2]));
        e[0] = MUL(an[1], v[2]) - MUL(an[2], v[1]);
        e[1] = MUL(an[2], v[0]) - MUL(an[0], v[2]);
        e[2] = MUL(an[0], v[1]) - MUL(an[1], v[0]);
        for (i = 0; i < 3; i++) {
            w[i] = w[i] + MUL(kp, e[i]);
        }
    }

    /* Integration: q = q (x) (1 - |h|^2/2, h (1 - |h|^2/6)), h = w dt / 2. */
    if (dt > C(0.0)) {
        FX hdt = DT_HALF_S((uint32_t)dt_us);
        FX h[3];
        FX hh;
        FX c;
        FX s;
        FX d[4];
        FX p[4];
        const FX *q = f->q;
        for (i = 0; i < 3; i++) {
            h[i] = MUL(w[i], hdt);
        }
        hh = MUL(h[0], h[0]) + MUL(h[1], h[1]) + MUL(h[2], h[2]);
        c = C(1.0) - MUL(hh, C(0.5));
        s = C(1.0) - MUL(hh, C(1.0 / 6.0));
        d[0] = c;
        d[1] = MUL(s, h[0]);
        d[2] = MUL(s, h[1]);
        d[3] = MUL(s, h[2]);
        p[0] = MUL(q[0], d[0]) - MUL(q[1], d[1]) - MUL(q[2], d[2]) - MUL(q[3], d[3]);
        p[1] = MUL(q[0], d[1]) + MUL(q[1], d[0]) + MUL(q[2], d[3]) - MUL(q[3], d[2]);
        p[2] = MUL(q[0], d[2]) - MUL(q[1], d[3]) + MUL(q[2], d[0]) + MUL(q[3], d[1]);
        p[3] = MUL(q[0], d[3]) + MUL(q[1], d[2]) - MUL(q[2], d[1]) + MUL(q[3], d[0]);
        NORM4(p);
        for (i = 0; i < 4; i++) {
            f->q[i] = p[i];
        }
    }
    return FUSION_OK;
}

fusion_status FN(fusion_quat)(const ST *f, FX q[4])
{
    int i;
    if (f == NULL || q == NULL) {
        return FUSION_ERR_ARG;
    }
    if (!f->ready) {
        return FUSION_PENDING;
    }
    for (i = 0; i < 4; i++) {
        q[i] = f->q[i];
    }
    return FUSION_OK;
}
