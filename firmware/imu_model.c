/* SPDX-License-Identifier: MIT */
/**
 * @file imu_model.c
 * @brief MPU-6050 register model on the mock I2C bus with its data-ready line (see imu_model.h).
 */
#include <math.h>
#include <string.h>

#include "imu_model.h"
#include "imu_regs.h"

static const double gyro_lsb_dps[4] = {131.0, 65.5, 32.8, 16.4};      /* PS, section 6.1 */
static const double acc_lsb_g[4] = {16384.0, 8192.0, 4096.0, 2048.0}; /* PS, section 6.2 */

static void regs_reset(imu_model *m)
{
    memset(m->dev.regs, 0, sizeof(m->dev.regs));
    m->dev.regs[MPU6050_REG_PWR_MGMT_1] = MPU6050_PWR1_RESET_VALUE;
    m->dev.regs[MPU6050_REG_WHO_AM_I] = MPU6050_WHO_AM_I;
    m->running = 0;
    m->latched = 0;
    m->cleared = 0;
}

double imu_model_period_us(const imu_model *m)
{
    double base = (m->dev.regs[MPU6050_REG_CONFIG] & MPU6050_CONFIG_DLPF_MASK) == 0u ||
                          (m->dev.regs[MPU6050_REG_CONFIG] & MPU6050_CONFIG_DLPF_MASK) == 7u
                      ? 8000.0
                      : 1000.0;
    return 1e6 * (1.0 + (double)m->dev.regs[MPU6050_REG_SMPLRT_DIV]) / base;
}

/* splitmix64: the hash behind the noise and the jitter. */
static uint64_t mix(uint64_t x)
{
    x += 0x9E3779B97F4A7C15u;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9u;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBu;
    return x ^ (x >> 31);
}

/* Uniform in (0, 1) from (seed, k, ch). */
static double uniform(uint64_t seed, uint64_t k, uint32_t ch)
{
    uint64_t h = mix(seed ^ mix(k * 64u + ch));
    return ((double)(h >> 11) + 0.5) / 9007199254740992.0;
}

static double gauss(uint64_t seed, uint64_t k, uint32_t ch)
{
    double u1 = uniform(seed, k, 2u * ch);
    double u2 = uniform(seed, k, 2u * ch + 1u);
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

uint64_t imu_model_sample_time(const imu_model *m, uint64_t k)
{
    double t;
    if (m->rows != NULL) {
        return k < m->nrows ? m->t0_us + (m->rows[k].t_us - m->rows[0].t_us) : UINT64_MAX;
    }
    t = (double)m->t0_us + (double)k * imu_model_period_us(m);
    if (m->jitter_us > 0u) {
        t += (2.0 * uniform(m->seed, k, 63u) - 1.0) * (double)m->jitter_us;
    }
    return (uint64_t)llround(t);
}

/* 1 + the latest sample with t_k <= now (0: none yet). */
static uint64_t latest(const imu_model *m)
{
    uint64_t now = m->clock->now_us;
    uint64_t k;
    if (!m->running || now < m->t0_us) {
        return 0;
    }
    if (m->rows != NULL) {
        /* rows are few enough per call: step from the last known one */
        k = m->latched > 0u ? m->latched - 1u : 0u;
        if (imu_model_sample_time(m, k) > now) {
            k = 0;
        }
        if (imu_model_sample_time(m, 0) > now) {
            return 0;
        }
        while (k + 1u < m->nrows && imu_model_sample_time(m, k + 1u) <= now) {
            k++;
        }
        return k + 1u;
    }
    k = (uint64_t)((double)(now - m->t0_us) / imu_model_period_us(m));
    while (k > 0u && imu_model_sample_time(m, k) > now) {
        k--;
    }
    while (imu_model_sample_time(m, k + 1u) <= now) {
        k++;
    }
    return imu_model_sample_time(m, k) <= now ? k + 1u : 0u;
}

/* Removes the queued transitions of our line (after a reset or a rate change). */
static void purge_edges(imu_model *m)
{
    size_t i = 0;
    hal_mock_gpio *g = m->gpio;
    while (i < g->nqueue) {
        if (g->queue[i].line == m->line && g->queue[i].t_us > m->clock->now_us) {
            memmove(&g->queue[i], &g->queue[i + 1], (g->nqueue - i - 1u) * sizeof(g->queue[0]));
            g->nqueue--;
        } else {
            i++;
        }
    }
}

static void start_timeline(imu_model *m)
{
    purge_edges(m);
    m->running = 1;
    m->t0_us = m->clock->now_us + (uint64_t)llround(imu_model_period_us(m));
    m->next_edge = 0;
    m->latched = 0;
    m->cleared = 0;
}

void imu_model_pump(imu_model *m)
{
    uint64_t horizon;
    if (m == NULL || !m->running ||
        (m->dev.regs[MPU6050_REG_INT_ENABLE] & MPU6050_INT_DATA_RDY) == 0u) {
        return;
    }
    horizon = m->clock->now_us + (uint64_t)(IMU_MODEL_HORIZON * imu_model_period_us(m));
    for (;;) {
        uint64_t t = imu_model_sample_time(m, m->next_edge);
        if (t == UINT64_MAX || t > horizon || m->gpio->nqueue + 2u > HAL_MOCK_GPIO_QUEUE) {
            return;
        }
        if (m->next_edge >= m->drop_first && m->next_edge - m->drop_first < m->drop_count) {
            m->dropped++;
        } else if (hal_mock_gpio_inject_edge(m->gpio, m->line, HAL_EDGE_RISING, t) == HAL_OK &&
                   hal_mock_gpio_inject_edge(m->gpio, m->line, HAL_EDGE_FALLING,
                                             t + MPU6050_INT_PULSE_US) == HAL_OK) {
            m->edges++;
        }
        m->next_edge++;
    }
}

static void put16(uint8_t *p, double v)
{
    long r = lround(v);
    if (r > 32767) {
        r = 32767;
    } else if (r < -32768) {
        r = -32768;
    }
    p[0] = (uint8_t)(((unsigned long)r >> 8) & 0xFFu);
    p[1] = (uint8_t)((unsigned long)r & 0xFFu);
}

/* Fills the data registers with sample k. */
static void latch(imu_model *m, uint64_t k)
{
    double gyro[3];
    double acc[3];
    unsigned fs = (m->dev.regs[MPU6050_REG_GYRO_CONFIG] & MPU6050_FS_SEL_MASK) >> 3;
    unsigned afs = (m->dev.regs[MPU6050_REG_ACCEL_CONFIG] & MPU6050_AFS_SEL_MASK) >> 3;
    uint8_t *r = &m->dev.regs[MPU6050_REG_ACCEL_XOUT_H];
    int i;
    if (m->rows != NULL) {
        for (i = 0; i < 3; i++) {
            gyro[i] = m->rows[k].gyro[i];
            acc[i] = m->rows[k].acc[i];
        }
    } else {
        imu_model_truth tr = {{1.0, 0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
        const double *q = tr.q;
        double f[3];
        if (m->motion != NULL) {
            m->motion(m->motion_user, (double)imu_model_sample_time(m, k) * 1e-6, &tr);
        }
        /* specific force in the world, m/s^2: a - g, g = (0, 0, -g0) */
        f[0] = tr.acc_world[0];
        f[1] = tr.acc_world[1];
        f[2] = tr.acc_world[2] + IMU_MODEL_G0;
        /* sensor frame: R(q)^T f, columns of R(q) dotted with f */
        acc[0] = (1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3])) * f[0] +
                 2.0 * (q[1] * q[2] + q[0] * q[3]) * f[1] +
                 2.0 * (q[1] * q[3] - q[0] * q[2]) * f[2];
        acc[1] = 2.0 * (q[1] * q[2] - q[0] * q[3]) * f[0] +
                 (1.0 - 2.0 * (q[1] * q[1] + q[3] * q[3])) * f[1] +
                 2.0 * (q[2] * q[3] + q[0] * q[1]) * f[2];
        acc[2] = 2.0 * (q[1] * q[3] + q[0] * q[2]) * f[0] +
                 2.0 * (q[2] * q[3] - q[0] * q[1]) * f[1] +
                 (1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2])) * f[2];
        for (i = 0; i < 3; i++) {
            gyro[i] = tr.omega[i];
            acc[i] /= IMU_MODEL_G0;
        }
    }
    for (i = 0; i < 3; i++) {
        gyro[i] += m->gyro_bias[i];
        if (m->gyro_noise > 0.0) {
            gyro[i] += m->gyro_noise * gauss(m->seed, k, (uint32_t)i);
        }
        acc[i] = (1.0 + m->acc_sens_err) * (acc[i] + m->acc_zero_g[i]);
        if (m->acc_noise > 0.0) {
            acc[i] += m->acc_noise * gauss(m->seed, k, 3u + (uint32_t)i);
        }
        put16(&r[2 * i], acc[i] * acc_lsb_g[afs]);
        put16(&r[8 + 2 * i], gyro[i] * 57.29577951308232 * gyro_lsb_dps[fs]);
    }
    put16(&r[6], (IMU_MODEL_TEMP_C - 36.53) * 340.0);
    m->latched = k + 1u;
    m->latches++;
}

static hal_status hook(void *user, hal_mock_i2c_dev *dev, hal_mock_i2c_dir dir, uint8_t reg,
                       uint8_t *value, uint32_t *stretch_us)
{
    imu_model *m = (imu_model *)user;
    (void)dev;
    (void)stretch_us;
    if (dir == HAL_MOCK_I2C_WRITE) {
        switch (reg) {
        case MPU6050_REG_PWR_MGMT_1:
            if ((*value & MPU6050_PWR1_DEVICE_RESET) != 0u) {
                regs_reset(m);
                purge_edges(m);
                *value = MPU6050_PWR1_RESET_VALUE;
            } else if ((*value & MPU6050_PWR1_SLEEP) != 0u) {
                m->running = 0;
                purge_edges(m);
            } else if (!m->running) {
                m->dev.regs[reg] = *value;
                start_timeline(m);
            }
            break;
        case MPU6050_REG_SMPLRT_DIV:
        case MPU6050_REG_CONFIG:
            if (m->running) {
                m->dev.regs[reg] = *value;
                start_timeline(m);
            }
            break;
        case MPU6050_REG_INT_STATUS:
        case MPU6050_REG_WHO_AM_I:
            *value = m->dev.regs[reg]; /* read only */
            break;
        default:
            if (reg >= MPU6050_REG_ACCEL_XOUT_H && reg <= MPU6050_REG_GYRO_ZOUT_L) {
                *value = m->dev.regs[reg];
            }
            break;
        }
        m->dev.regs[reg] = *value;
        imu_model_pump(m);
        return HAL_OK;
    }
    if (reg == MPU6050_REG_INT_STATUS || reg == MPU6050_REG_ACCEL_XOUT_H) {
        uint64_t k1 = latest(m);
        if (k1 > 0u && k1 != m->latched) {
            latch(m, k1 - 1u);
        }
        if (reg == MPU6050_REG_INT_STATUS) {
            *value = (k1 > 0u && k1 > m->cleared) ? MPU6050_INT_DATA_RDY : 0u;
            m->cleared = k1;
        } else {
            *value = m->dev.regs[reg];
        }
    }
    if ((m->dev.regs[MPU6050_REG_INT_PIN_CFG] & MPU6050_INT_PIN_CFG_RD_CLEAR) != 0u &&
        reg != MPU6050_REG_INT_STATUS) {
        m->cleared = latest(m);
    }
    imu_model_pump(m);
    return HAL_OK;
}

hal_status imu_model_init(imu_model *m, hal_mock_i2c *i2c, hal_mock_gpio *gpio, uint32_t line,
                          hal_mock_clock *clock, uint8_t addr7)
{
    hal_status st;
    if (m == NULL || i2c == NULL || gpio == NULL || clock == NULL || line >= gpio->nlines) {
        return HAL_ERR_ARG;
    }
    memset(m, 0, sizeof(*m));
    st = hal_mock_i2c_dev_init(&m->dev, addr7);
    if (st != HAL_OK) {
        return st;
    }
    m->gpio = gpio;
    m->clock = clock;
    m->line = line;
    m->seed = 1;
    regs_reset(m);
    hal_mock_i2c_dev_set_hook(&m->dev, hook, m);
    return hal_mock_i2c_add(i2c, &m->dev);
}

void imu_model_set_motion(imu_model *m, imu_model_motion motion, void *user)
{
    if (m != NULL) {
        m->motion = motion;
        m->motion_user = user;
        m->rows = NULL;
        m->nrows = 0;
    }
}

void imu_model_set_replay(imu_model *m, const imu_model_row *rows, size_t n)
{
    if (m != NULL) {
        m->rows = n > 0u ? rows : NULL;
        m->nrows = rows != NULL ? n : 0u;
        m->motion = NULL;
    }
}

void imu_model_set_errors(imu_model *m, const double gyro_bias[3], double gyro_noise,
                          double acc_noise, uint64_t seed)
{
    int i;
    if (m == NULL) {
        return;
    }
    for (i = 0; i < 3; i++) {
        m->gyro_bias[i] = gyro_bias != NULL ? gyro_bias[i] : 0.0;
    }
    m->gyro_noise = gyro_noise;
    m->acc_noise = acc_noise;
    m->seed = seed;
}

void imu_model_set_jitter(imu_model *m, uint32_t us)
{
    if (m != NULL) {
        m->jitter_us = us;
    }
}

void imu_model_drop_edges(imu_model *m, uint64_t first, uint64_t count)
{
    if (m != NULL) {
        m->drop_first = first;
        m->drop_count = count;
    }
}

void imu_model_set_acc_errors(imu_model *m, const double zero_g[3], double sens_err)
{
    int i;
    if (m == NULL) {
        return;
    }
    for (i = 0; i < 3; i++) {
        m->acc_zero_g[i] = zero_g != NULL ? zero_g[i] : 0.0;
    }
    m->acc_sens_err = sens_err;
}
