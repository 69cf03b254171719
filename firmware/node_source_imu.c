/* SPDX-License-Identifier: MIT */
/**
 * @file node_source_imu.c
 * @brief The MPU-6050 driver with on-node fusion as a node orientation source (see
 *        node_source_imu.h).
 */
#include "node_source_imu.h"

#include <stddef.h>
#include <string.h>

#define NODE_IMU_RATE_MAX_HZ 1000u /* NODE_RATE_MAX_HZ of node.h (not included: no dependency) */

/* Q24 to Q14, round half away from zero (no right shift of negative numbers). */
static int16_t q24_to_q14(int32_t v)
{
    const int64_t a = v < 0 ? -(int64_t)v : (int64_t)v;
    int64_t r = (a + (1 << 9)) / (1 << 10);
    if (r > 32767) {
        r = 32767;
    }
    return (int16_t)(v < 0 ? -r : r);
}

/* Float (unit range) to Q14, round half away from zero; non-finite gives 0 (rejected by the
 * node as implausible). */
static int16_t f_to_q14(float v)
{
    const float x = v * 16384.0f;
    const float ax = x < 0.0f ? -x : x;
    int32_t r;
    if (!(ax < 32767.0f)) {
        return (int16_t)(ax >= 32767.0f ? (x < 0.0f ? -32767 : 32767) : 0);
    }
    r = (int32_t)(ax + 0.5f);
    return (int16_t)(x < 0.0f ? -r : r);
}

static void fusion_start(node_imu *s)
{
    if (s->cfg.fixed) {
        (void)fusion_init_q(&s->fq, &s->cfg.fus_q); /* validated by node_imu_setup */
    } else {
        (void)fusion_init_f(&s->ff, &s->cfg.fus_f);
    }
    s->fusion_started = 1;
    s->bias_known = 0;
}

static int fusion_ready(const node_imu *s)
{
    return s->cfg.fixed ? s->fq.ready != 0u : s->ff.ready != 0u;
}

/* ---- the driver's view of the data-ready line ----
 * Forwards everything to the real line, except that the first wait_edge after poll has
 * drained the queue returns the newest edge poll found (see node_source_imu.h). */

static hal_status shim_request(void *ctx, uint32_t line, const hal_gpio_config *cfg)
{
    const node_imu *s = ctx;
    return s->gpio.ops->request(s->gpio.ctx, line, cfg);
}

static hal_status shim_release(void *ctx, uint32_t line)
{
    const node_imu *s = ctx;
    return s->gpio.ops->release(s->gpio.ctx, line);
}

static hal_status shim_set(void *ctx, uint32_t line, uint8_t level)
{
    const node_imu *s = ctx;
    return s->gpio.ops->set(s->gpio.ctx, line, level);
}

static hal_status shim_get(void *ctx, uint32_t line, uint8_t *level)
{
    const node_imu *s = ctx;
    return s->gpio.ops->get(s->gpio.ctx, line, level);
}

static hal_status shim_wait_edge(void *ctx, uint32_t line, hal_gpio_edge which, uint32_t timeout_us,
                                 hal_gpio_event *ev)
{
    node_imu *s = ctx;
    if (s->edge_held && line == s->cfg.imu.drdy_line) {
        s->edge_held = 0;
        *ev = s->edge;
        return HAL_OK;
    }
    return s->gpio.ops->wait_edge(s->gpio.ctx, line, which, timeout_us, ev);
}

static const struct hal_gpio_ops shim_ops = {shim_request, shim_release, shim_set, shim_get,
                                             shim_wait_edge};

static node_src_result imu_src_init(void *ctx)
{
    node_imu *s = ctx;
    s->inits++;
    if (s->dev.line_requested) {
        (void)hal_gpio_release(&s->gpio, s->cfg.imu.drdy_line); /* imu_init requests it again */
        s->dev.line_requested = 0;
    }
    if (!s->fusion_started || !fusion_ready(s)) {
        fusion_start(s); /* a running filter is kept: bias and heading survive the outage */
    }
    s->edge_held = 0;
    return imu_init(&s->dev, &s->i2c, &s->shim, &s->clock, &s->cfg.imu) == IMU_OK ? NODE_SRC_FRESH
                                                                                  : NODE_SRC_FAILED;
}

static node_src_result imu_src_poll(void *ctx, node_sample *out)
{
    node_imu *s = ctx;
    imu_sample smp;
    fusion_status fs;
    hal_gpio_event ev;
    hal_gpio_event next;
    hal_status hs;
    imu_status st;
    int i;
    if (!s->dev.line_requested) {
        return NODE_SRC_FAILED; /* not initialised */
    }
    /* the next edge (or one queued), then the newest queued: the burst reads the newest data */
    hs = hal_gpio_wait_edge(&s->gpio, s->cfg.imu.drdy_line, HAL_EDGE_RISING, s->timeout_us, &ev);
    if (hs == HAL_ERR_TIMEOUT) {
        s->no_edge++;
        return NODE_SRC_STALE;
    }
    if (hs != HAL_OK) {
        return NODE_SRC_FAILED;
    }
    while (hal_gpio_wait_edge(&s->gpio, s->cfg.imu.drdy_line, HAL_EDGE_RISING, 0u, &next) ==
           HAL_OK) {
        ev = next;
    }
    s->edge = ev;
    s->edge_held = 1;
    st = imu_read(&s->dev, 0u, &smp);
    s->edge_held = 0;
    if (st == IMU_ERR_NO_EDGE || st == IMU_ERR_STALE) {
        return NODE_SRC_STALE;
    }
    if (st != IMU_OK) {
        return NODE_SRC_FAILED;
    }
    if (s->cfg.fixed) {
        int32_t g[3];
        int32_t a[3];
        int32_t q[4];
        (void)imu_sample_to_q24(&s->dev, &smp, g, a);
        fs = fusion_update_q(&s->fq, smp.t_us, g, a);
        if (fs == FUSION_OK && fusion_quat_q(&s->fq, q) == FUSION_OK) {
            for (i = 0; i < 4; i++) {
                out->q14[i] = q24_to_q14(q[i]);
            }
        }
        if (s->fq.at_rest || (fs == FUSION_OK && s->fq.init_gyro_max < s->fq.cfg.rest_gyro)) {
            s->bias_known = 1;
        }
    } else {
        float g[3];
        float a[3];
        float q[4];
        (void)imu_sample_to_float(&s->dev, &smp, g, a);
        fs = fusion_update_f(&s->ff, smp.t_us, g, a);
        if (fs == FUSION_OK && fusion_quat_f(&s->ff, q) == FUSION_OK) {
            for (i = 0; i < 4; i++) {
                out->q14[i] = f_to_q14(q[i]);
            }
        }
        if (s->ff.at_rest || (fs == FUSION_OK && s->ff.init_gyro_max < s->ff.cfg.rest_gyro)) {
            s->bias_known = 1;
        }
    }
    if (fs == FUSION_PENDING) {
        return NODE_SRC_NOT_READY;
    }
    if (fs != FUSION_OK) {
        s->fusion_rejects++;
        return NODE_SRC_FAILED;
    }
    out->t_us = smp.t_us;
    out->has_time = 1;
    out->calib = (uint8_t)(s->bias_known ? 0xFCu : 0x0Cu); /* sys gyr acc mag: 3 3 3 0 / 0 0 3 0 */
    return NODE_SRC_FRESH;
}

static const struct node_source_ops imu_src_ops = {imu_src_init, imu_src_poll};

void node_imu_config_default(node_imu_config *cfg)
{
    if (cfg == NULL) {
        return;
    }
    memset(cfg, 0, sizeof(*cfg));
    imu_config_default(&cfg->imu);
    cfg->imu.max_failures = 255u;
    cfg->fixed = 0;
    fusion_config_default_f(&cfg->fus_f);
    fusion_config_default_q(&cfg->fus_q);
}

hal_status node_imu_setup(node_imu *s, const node_imu_config *cfg, const hal_i2c *i2c,
                          const hal_gpio *gpio, const hal_clock *clock, node_source *out)
{
    uint32_t period;
    uint32_t rate;
    if (s == NULL || cfg == NULL || i2c == NULL || gpio == NULL || clock == NULL || out == NULL ||
        cfg->fixed > 1u) {
        return HAL_ERR_ARG;
    }
    period = imu_period_us(&cfg->imu);
    if (period == 0u) {
        return HAL_ERR_ARG;
    }
    memset(s, 0, sizeof(*s));
    s->cfg = *cfg;
    if ((cfg->fixed ? fusion_init_q(&s->fq, &cfg->fus_q) : fusion_init_f(&s->ff, &cfg->fus_f)) !=
        FUSION_OK) {
        return HAL_ERR_ARG;
    }
    s->i2c = *i2c;
    s->gpio = *gpio;
    s->shim.ops = &shim_ops;
    s->shim.ctx = s;
    s->clock = *clock;
    s->timeout_us = period + period / 2u;
    rate = 1000000u / period; /* not above the IMU's rate: one edge per poll */
    if (rate > NODE_IMU_RATE_MAX_HZ) {
        rate = NODE_IMU_RATE_MAX_HZ;
    }
    if (rate < 1u) {
        rate = 1u;
    }
    out->ops = &imu_src_ops;
    out->ctx = s;
    out->max_rate_hz = (uint16_t)rate;
    return HAL_OK;
}
