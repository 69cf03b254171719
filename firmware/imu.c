/* SPDX-License-Identifier: MIT */
/**
 * @file imu.c
 * @brief MPU-6050 driver over the HAL (I2C write-then-read, GPIO edge wait) and the per-edge
 * pipeline.
 */
#include <string.h>

#include "imu.h"
#include "imu_regs.h"

/* Sensitivities (PS, sections 6.1 and 6.2): gyro LSB per deg/s x10, acc LSB per g. */
static const uint16_t gyro_lsb_x10[4] = {1310u, 655u, 328u, 164u};
static const uint16_t acc_lsb[4] = {16384u, 8192u, 4096u, 2048u};
/* round(pi / 180 / (LSB per deg/s) * 2^40): raw gyro to rad/s in Q24 after a >> 16. */
static const int64_t gyro_q40[4] = {146489298, 292978596, 585063966, 1170127931};

void imu_config_default(imu_config *cfg)
{
    if (cfg == NULL) {
        return;
    }
    cfg->addr7 = MPU6050_ADDR_AD0_LOW;
    cfg->drdy_line = 0;
    cfg->gyro_fs = IMU_GYRO_2000;
    cfg->acc_fs = IMU_ACC_8G;
    cfg->dlpf_cfg = 3;   /* 44 Hz accel, 42 Hz gyro (RM, Register 26) */
    cfg->smplrt_div = 4; /* 1 kHz / 5 = 200 Hz (RM, Register 25) */
    cfg->i2c_timeout_us = 10000;
    cfg->max_failures = 3;
}

static int config_valid(const imu_config *cfg)
{
    return cfg != NULL && cfg->addr7 <= HAL_I2C_ADDR_MAX && cfg->drdy_line <= HAL_GPIO_MAX_LINE &&
           (unsigned)cfg->gyro_fs <= (unsigned)IMU_GYRO_2000 &&
           (unsigned)cfg->acc_fs <= (unsigned)IMU_ACC_16G && cfg->dlpf_cfg <= 6u &&
           cfg->max_failures >= 1u && cfg->i2c_timeout_us > 0u;
}

uint32_t imu_period_us(const imu_config *cfg)
{
    uint32_t rate_hz;
    if (!config_valid(cfg)) {
        return 0;
    }
    rate_hz = cfg->dlpf_cfg == 0u ? 8000u : 1000u; /* RM, Register 25 */
    return (1000000u * (1u + (uint32_t)cfg->smplrt_div) + rate_hz / 2u) / rate_hz;
}

static imu_status hal_fail(imu_dev *dev, hal_status st, imu_status code)
{
    dev->last_hal = st;
    return code;
}

static imu_status write_regs(imu_dev *dev, uint8_t reg, const uint8_t *v, size_t n)
{
    uint8_t buf[8];
    hal_status st;
    buf[0] = reg;
    memcpy(&buf[1], v, n);
    st = hal_i2c_write(&dev->i2c, dev->cfg.addr7, buf, n + 1u, dev->cfg.i2c_timeout_us);
    return st == HAL_OK ? IMU_OK : hal_fail(dev, st, IMU_ERR_I2C);
}

static imu_status write_reg(imu_dev *dev, uint8_t reg, uint8_t v)
{
    return write_regs(dev, reg, &v, 1u);
}

static imu_status read_regs(imu_dev *dev, uint8_t reg, uint8_t *v, size_t n)
{
    hal_status st =
        hal_i2c_write_read(&dev->i2c, dev->cfg.addr7, &reg, 1u, v, n, dev->cfg.i2c_timeout_us);
    return st == HAL_OK ? IMU_OK : hal_fail(dev, st, IMU_ERR_I2C);
}

static imu_status sleep_us(imu_dev *dev, uint32_t us)
{
    hal_status st = hal_clock_sleep_us(&dev->clock, us);
    return st == HAL_OK ? IMU_OK : hal_fail(dev, st, IMU_ERR_CLOCK);
}

/* The register sequence of the file comment of imu.h. */
static imu_status configure(imu_dev *dev)
{
    const imu_config *c = &dev->cfg;
    const uint8_t rate[4] = {c->smplrt_div, c->dlpf_cfg,
                             (uint8_t)((unsigned)c->gyro_fs << MPU6050_FS_SEL_SHIFT),
                             (uint8_t)((unsigned)c->acc_fs << MPU6050_AFS_SEL_SHIFT)};
    const uint8_t intr[2] = {0x00u, MPU6050_INT_DATA_RDY}; /* INT_PIN_CFG, INT_ENABLE */
    uint8_t back[4];
    uint8_t who = 0;
    imu_status s;

    dev->ready = 0;
    dev->have_last = 0;
    if ((s = read_regs(dev, MPU6050_REG_WHO_AM_I, &who, 1u)) != IMU_OK) {
        return s;
    }
    if (who != MPU6050_WHO_AM_I) {
        return IMU_ERR_WHO_AM_I;
    }
    if ((s = write_reg(dev, MPU6050_REG_PWR_MGMT_1, MPU6050_PWR1_DEVICE_RESET)) != IMU_OK ||
        (s = sleep_us(dev, MPU6050_RESET_WAIT_US)) != IMU_OK ||
        (s = write_reg(dev, MPU6050_REG_PWR_MGMT_1, MPU6050_PWR1_CLKSEL_PLL_X)) != IMU_OK ||
        (s = write_regs(dev, MPU6050_REG_SMPLRT_DIV, rate, 4u)) != IMU_OK ||
        (s = write_regs(dev, MPU6050_REG_INT_PIN_CFG, intr, 2u)) != IMU_OK) {
        return s;
    }
    if ((s = read_regs(dev, MPU6050_REG_SMPLRT_DIV, back, 4u)) != IMU_OK) {
        return s;
    }
    if (memcmp(back, rate, 4u) != 0) {
        return IMU_ERR_VERIFY;
    }
    if ((s = read_regs(dev, MPU6050_REG_INT_PIN_CFG, back, 2u)) != IMU_OK) {
        return s;
    }
    if (memcmp(back, intr, 2u) != 0) {
        return IMU_ERR_VERIFY;
    }
    if ((s = read_regs(dev, MPU6050_REG_PWR_MGMT_1, back, 1u)) != IMU_OK) {
        return s;
    }
    if (back[0] != MPU6050_PWR1_CLKSEL_PLL_X) {
        return IMU_ERR_VERIFY;
    }
    if ((s = sleep_us(dev, MPU6050_STARTUP_US)) != IMU_OK) {
        return s;
    }
    dev->fails = 0;
    dev->ready = 1;
    return IMU_OK;
}

imu_status imu_init(imu_dev *dev, const hal_i2c *i2c, const hal_gpio *gpio, const hal_clock *clock,
                    const imu_config *cfg)
{
    hal_status st;
    if (dev == NULL || i2c == NULL || gpio == NULL || clock == NULL || !config_valid(cfg)) {
        return IMU_ERR_ARG;
    }
    memset(dev, 0, sizeof(*dev));
    dev->i2c = *i2c;
    dev->gpio = *gpio;
    dev->clock = *clock;
    dev->cfg = *cfg;
    dev->period_us = imu_period_us(cfg);
    st = hal_gpio_request_input(&dev->gpio, cfg->drdy_line, HAL_EDGE_RISING);
    if (st != HAL_OK) {
        return hal_fail(dev, st, IMU_ERR_GPIO);
    }
    dev->line_requested = 1;
    return configure(dev);
}

static int16_t be16(const uint8_t *p)
{
    return (int16_t)(uint16_t)(((unsigned)p[0] << 8) | p[1]);
}

/* Counts a failure; the caller returns s. */
static imu_status failed(imu_dev *dev, imu_status s)
{
    dev->errors++;
    if (dev->fails < UINT8_MAX) {
        dev->fails++;
    }
    return s;
}

imu_status imu_read(imu_dev *dev, uint32_t timeout_us, imu_sample *out)
{
    hal_gpio_event ev;
    hal_gpio_event next;
    uint8_t buf[1u + MPU6050_DATA_LEN];
    uint64_t now;
    uint32_t drained = 0;
    uint32_t missed = 0;
    hal_status st;
    imu_status s;
    int i;

    if (dev == NULL || out == NULL) {
        return IMU_ERR_ARG;
    }
    if (!dev->line_requested) {
        return IMU_ERR_STATE;
    }
    if (!dev->ready || dev->fails >= dev->cfg.max_failures) {
        if (!dev->ready && dev->reinits == 0u) {
            return IMU_ERR_STATE; /* never initialised successfully */
        }
        dev->reinits++;
        if (configure(dev) != IMU_OK) {
            return failed(dev, IMU_ERR_REINIT);
        }
    }
    st = hal_gpio_wait_edge(&dev->gpio, dev->cfg.drdy_line, HAL_EDGE_RISING, timeout_us, &ev);
    if (st == HAL_ERR_TIMEOUT) {
        dev->last_hal = st;
        return failed(dev, IMU_ERR_NO_EDGE);
    }
    if (st != HAL_OK) {
        return failed(dev, hal_fail(dev, st, IMU_ERR_GPIO));
    }
    /* Fell behind: newer edges already queued mean this one's data are gone. */
    for (;;) {
        st = hal_clock_now_us(&dev->clock, &now);
        if (st != HAL_OK) {
            return failed(dev, hal_fail(dev, st, IMU_ERR_CLOCK));
        }
        if (now < ev.timestamp_us + dev->period_us) {
            break;
        }
        st = hal_gpio_wait_edge(&dev->gpio, dev->cfg.drdy_line, HAL_EDGE_RISING, 0u, &next);
        if (st == HAL_ERR_TIMEOUT) {
            break; /* ev is the latest edge */
        }
        if (st != HAL_OK) {
            return failed(dev, hal_fail(dev, st, IMU_ERR_GPIO));
        }
        ev = next;
        drained++;
    }
    s = read_regs(dev, MPU6050_REG_INT_STATUS, buf, sizeof(buf));
    if (s != IMU_OK) {
        return failed(dev, s);
    }
    if ((buf[0] & MPU6050_INT_DATA_RDY) == 0u) {
        return failed(dev, IMU_ERR_STALE);
    }
    if (dev->have_last && ev.timestamp_us > dev->last_t_us) {
        uint64_t gap = ev.timestamp_us - dev->last_t_us;
        if (2u * gap > 3u * (uint64_t)dev->period_us) {
            uint64_t k = (gap + dev->period_us / 2u) / dev->period_us;
            missed = k > 1u ? (uint32_t)(k - 1u) : 0u;
        }
    }
    /* the first sample after (re)init: edges drained from the start-up wait are not a loss */
    out->t_us = ev.timestamp_us;
    for (i = 0; i < 3; i++) {
        out->acc[i] = be16(&buf[1 + 2 * i]);
        out->gyro[i] = be16(&buf[9 + 2 * i]);
    }
    out->temp = be16(&buf[7]);
    out->missed = missed;
    dev->missed += missed;
    dev->samples++;
    dev->last_t_us = ev.timestamp_us;
    dev->have_last = 1;
    dev->fails = 0;
    return IMU_OK;
}

imu_status imu_sample_to_float(const imu_dev *dev, const imu_sample *s, float gyro[3], float acc[3])
{
    float gk;
    float ak;
    int i;
    if (dev == NULL || s == NULL || gyro == NULL || acc == NULL) {
        return IMU_ERR_ARG;
    }
    gk = 3.14159265358979f / 180.0f * 10.0f / (float)gyro_lsb_x10[dev->cfg.gyro_fs];
    ak = 1.0f / (float)acc_lsb[dev->cfg.acc_fs];
    for (i = 0; i < 3; i++) {
        gyro[i] = (float)s->gyro[i] * gk;
        acc[i] = (float)s->acc[i] * ak;
    }
    return IMU_OK;
}

imu_status imu_sample_to_q24(const imu_dev *dev, const imu_sample *s, int32_t gyro[3],
                             int32_t acc[3])
{
    int64_t k;
    int32_t shift;
    int i;
    if (dev == NULL || s == NULL || gyro == NULL || acc == NULL) {
        return IMU_ERR_ARG;
    }
    k = gyro_q40[dev->cfg.gyro_fs];
    shift = 10 + (int32_t)dev->cfg.acc_fs; /* 2^24 / (16384 >> afs) = 2^(10 + afs) */
    for (i = 0; i < 3; i++) {
        int64_t p = (int64_t)s->gyro[i] * k;
        int64_t h = (int64_t)1 << 15;
        gyro[i] = p >= 0 ? (int32_t)((p + h) >> 16) : (int32_t)(-((-p + h) >> 16));
        acc[i] = (int32_t)s->acc[i] * ((int32_t)1 << shift);
    }
    return IMU_OK;
}

int32_t imu_temp_mdeg(const imu_sample *s)
{
    int32_t t;
    if (s == NULL) {
        return 0;
    }
    /* raw / 340 degC in millidegrees, rounded: raw * 1000 / 340 = raw * 50 / 17. */
    t = (int32_t)s->temp * 50;
    t = t >= 0 ? (t + 8) / 17 : -((-t + 8) / 17);
    return t + MPU6050_TEMP_OFFSET_MC;
}

/*
 * One pipeline step (read, fusion, matrix, angles), written once and
 * instantiated for the float path and the Q24/Q30 fixed-point path.
 * (NAME and the types are declarators: they cannot be parenthesised.)
 */
/* NOLINTBEGIN(bugprone-macro-parentheses) */
#define IMU_PIPELINE_STEP(NAME, FUS_T, OUT_T, ELEM, TO_UNITS, FUS_UPDATE, FUS_QUAT, MAT_FROM_QUAT, \
                          ANGLES_FROM_MAT)                                                         \
    int NAME(imu_dev *dev, FUS_T *fus, cardan_seq seq, uint32_t timeout_us, OUT_T *out)            \
    {                                                                                              \
        ELEM g[3];                                                                                 \
        ELEM a[3];                                                                                 \
        fusion_status fs;                                                                          \
        imu_status s;                                                                              \
        if (dev == NULL || fus == NULL || out == NULL) {                                           \
            return IMU_ERR_ARG;                                                                    \
        }                                                                                          \
        s = imu_read(dev, timeout_us, &out->raw);                                                  \
        if (s != IMU_OK) {                                                                         \
            return s;                                                                              \
        }                                                                                          \
        (void)TO_UNITS(dev, &out->raw, g, a);                                                      \
        fs = FUS_UPDATE(fus, out->raw.t_us, g, a);                                                 \
        if (fs == FUSION_PENDING) {                                                                \
            return (int)FUSION_PENDING;                                                            \
        }                                                                                          \
        if (fs != FUSION_OK || FUS_QUAT(fus, out->q) != FUSION_OK) {                               \
            return IMU_ERR_FUSION;                                                                 \
        }                                                                                          \
        if (MAT_FROM_QUAT(out->q, out->t) != CARDAN_OK ||                                          \
            ANGLES_FROM_MAT(seq, out->t, &out->ang, NULL) != CARDAN_OK) {                          \
            return IMU_ERR_ANGLES;                                                                 \
        }                                                                                          \
        return IMU_OK;                                                                             \
    }
/* NOLINTEND(bugprone-macro-parentheses) */

IMU_PIPELINE_STEP(imu_pipeline_step_f, fusion_f, imu_output_f, float, imu_sample_to_float,
                  fusion_update_f, fusion_quat_f, cardan_matrix_from_quat_f,
                  cardan_angles_from_matrix_f)
IMU_PIPELINE_STEP(imu_pipeline_step_q, fusion_q, imu_output_q, int32_t, imu_sample_to_q24,
                  fusion_update_q, fusion_quat_q, cardan_matrix_from_quat_q30,
                  cardan_angles_from_matrix_q30)
#undef IMU_PIPELINE_STEP
