/* SPDX-License-Identifier: MIT */
/**
 * @file bno055_model.c
 * @brief Register-level BNO055 model on the mock I2C bus (see bno055_model.h).
 */
#include <string.h>

#include "bno055_model.h"

#define MS 1000u

/* Register defaults after a power-on reset (4.2 register map, 4.3.x reset values). */
static void por(bno055_model *m, uint64_t t_us, uint32_t boot_us)
{
    uint8_t *r = m->dev.regs;
    memset(r, 0, sizeof(m->dev.regs));
    r[BNO055_REG_CHIP_ID] = BNO055_CHIP_ID_VALUE;
    r[BNO055_REG_ACC_ID] = 0xFBu;
    r[BNO055_REG_MAG_ID] = 0x32u;
    r[BNO055_REG_GYR_ID] = 0x0Fu;
    r[BNO055_REG_SW_REV_ID_LSB] = 0x11u;
    r[BNO055_REG_SW_REV_ID_MSB] = 0x03u;
    r[BNO055_REG_BL_REV_ID] = 0x15u;
    r[BNO055_REG_PAGE_ID] = BNO055_PAGE_0;
    r[BNO055_REG_UNIT_SEL] = 0x80u;
    r[BNO055_REG_OPR_MODE] = BNO055_OPR_MODE_CONFIG;
    r[BNO055_REG_PWR_MODE] = BNO055_PWR_MODE_NORMAL;
    r[BNO055_REG_AXIS_MAP_CONFIG] = BNO055_AXIS_MAP_CONFIG_DEFAULT;
    r[BNO055_REG_AXIS_MAP_SIGN] = BNO055_AXIS_MAP_SIGN_DEFAULT;
    m->mode = BNO055_OPR_MODE_CONFIG;
    m->pending = 0;
    m->ready_at_us = t_us + boot_us;
    m->snap_valid = 0;
    m->stuck_valid = 0;
    m->resets++;
    m->last_reset_us = t_us;
}

static int is_fusion(uint8_t mode)
{
    return mode >= BNO055_OPR_MODE_IMU && mode <= BNO055_OPR_MODE_NDOF;
}

/* Fusion output period (Table 3-14), us. */
static uint32_t period_us(uint8_t mode)
{
    switch (mode) {
    case BNO055_OPR_MODE_COMPASS:
        return 1000000u / BNO055_FUSION_ODR_COMPASS_HZ;
    case BNO055_OPR_MODE_M4G:
        return 1000000u / BNO055_FUSION_ODR_M4G_HZ;
    case BNO055_OPR_MODE_IMU: /* NOLINT(bugprone-branch-clone): datasheet rates */
        return 1000000u / BNO055_FUSION_ODR_IMU_HZ;
    case BNO055_OPR_MODE_NDOF_FMC_OFF:
        return 1000000u / BNO055_FUSION_ODR_NDOF_FMC_OFF_HZ;
    default:
        return 1000000u / BNO055_FUSION_ODR_NDOF_HZ;
    }
}

/* Processes what happened on nRESET since the last access (the mock GPIO's output log). */
static void scan_reset_line(bno055_model *m, uint64_t now)
{
    const hal_mock_gpio *g = m->gpio;
    size_t i;
    if (g == NULL) {
        return;
    }
    if (g->nlog < m->gpio_seen) {
        m->gpio_seen = 0; /* the log was cleared */
    }
    for (i = m->gpio_seen; i < g->nlog; i++) {
        const hal_mock_gpio_output *e = &g->log[i];
        if (e->line != m->reset_line) {
            continue;
        }
        if (e->level == 0 && !m->line_low) {
            m->line_low = 1;
            m->low_since_us = e->t_us;
        } else if (e->level != 0 && m->line_low) {
            m->line_low = 0;
            if (e->t_us - m->low_since_us >= 1u) {
                por(m, e->t_us, BNO055_POR_TIME_MS * MS);
                m->gpio_resets++;
            }
        }
    }
    m->gpio_seen = g->nlog;
    if (g->nlog == HAL_MOCK_GPIO_LOG && g->log_total > g->nlog && m->reset_line < g->nlines) {
        /* the log is full: fall back to the line's present level */
        uint8_t lvl = g->lines[m->reset_line].level;
        if (lvl == 0 && !m->line_low) {
            m->line_low = 1;
            m->low_since_us = now;
        } else if (lvl != 0 && m->line_low) {
            m->line_low = 0;
            por(m, now, BNO055_POR_TIME_MS * MS);
            m->gpio_resets++;
        }
    }
}

/* Brings the state up to time now. */
static void update(bno055_model *m, uint64_t now)
{
    scan_reset_line(m, now);
    if (m->vanish_armed && now >= m->vanish_until_us) {
        m->vanish_armed = 0;
        por(m, m->vanish_until_us, 0); /* back, freshly booted */
    }
    if (m->pending && now >= m->pending_at_us) {
        m->pending = 0;
        m->mode = m->pending_mode;
        m->dev.regs[BNO055_REG_OPR_MODE] = m->mode;
        m->fusion_start_us = m->pending_at_us;
        m->stuck_valid = 0;
        m->mode_switches++;
    }
}

static int absent(const bno055_model *m, uint64_t now)
{
    return now < m->ready_at_us || m->line_low ||
           (m->vanish_armed && now >= m->vanish_from_us && now < m->vanish_until_us);
}

/* Round to nearest (ties away from zero) of v * 2^14, saturated to int16. */
static int16_t quantise(double v)
{
    double s = v * (double)BNO055_QUA_ONE_LSB;
    long r;
    if (s >= 32767.0) {
        return 32767;
    }
    if (s <= -32768.0) {
        return -32768;
    }
    r = (long)s; /* truncated toward zero; s - r is exact */
    if (s - (double)r >= 0.5) {
        r++;
    } else if (s - (double)r <= -0.5) {
        r--;
    }
    if (r > 32767) {
        r = 32767;
    }
    return (int16_t)r;
}

static void sample_bytes(bno055_model *m, uint64_t t_k, uint8_t out[BNO055_QUA_DATA_LEN])
{
    double q[4] = {1.0, 0.0, 0.0, 0.0};
    size_t i;
    if (m->motion != NULL) {
        m->motion(m->motion_user, t_k, q);
    }
    for (i = 0; i < 4; i++) {
        uint16_t u = (uint16_t)quantise(q[i]);
        out[2 * i] = (uint8_t)(u & 0xFFu);
        out[2 * i + 1] = (uint8_t)(u >> 8);
    }
}

static void snapshot(bno055_model *m, uint64_t now)
{
    uint64_t start = m->fusion_start_us + m->warmup_us;
    uint32_t per = period_us(m->mode);
    uint64_t t_k;
    memset(m->snap, 0, sizeof(m->snap));
    m->snap_valid = 1;
    m->snap_has_sample = 0;
    if (!is_fusion(m->mode) || now < start || (now >= m->zero_from_us && now < m->zero_until_us)) {
        return; /* CONFIG, non-fusion, warm-up or injected: zero output */
    }
    t_k = start + (now - start) / per * per;
    if (m->stuck) {
        if (!m->stuck_valid) {
            sample_bytes(m, t_k, m->stuck_bytes);
            m->stuck_sample_us = t_k;
            m->stuck_valid = 1;
        }
        memcpy(m->snap, m->stuck_bytes, sizeof(m->snap));
        m->snap_sample_us = m->stuck_sample_us;
    } else {
        sample_bytes(m, t_k, m->snap);
        m->snap_sample_us = t_k;
    }
    m->snap_has_sample = 1;
}

static uint8_t sys_status(const bno055_model *m, uint64_t now)
{
    if (m->sys_err != 0u) {
        return BNO055_SYS_STATUS_ERROR;
    }
    if (m->mode == BNO055_OPR_MODE_CONFIG) {
        return BNO055_SYS_STATUS_IDLE;
    }
    if (!is_fusion(m->mode) || m->stuck == 2u) {
        return BNO055_SYS_STATUS_RUNNING_NO_FUSION;
    }
    return now < m->fusion_start_us + m->warmup_us ? BNO055_SYS_STATUS_INIT_SYSTEM
                                                   : BNO055_SYS_STATUS_FUSION_RUNNING;
}

static uint8_t read_reg(bno055_model *m, uint8_t reg, uint64_t now)
{
    if (m->dev.regs[BNO055_REG_PAGE_ID] != BNO055_PAGE_0 && reg != BNO055_REG_PAGE_ID) {
        return 0; /* page 1 is not modelled */
    }
    if (reg >= BNO055_REG_QUA_DATA_W_LSB && reg <= BNO055_REG_QUA_DATA_Z_MSB) {
        if (!m->snap_valid) {
            snapshot(m, now);
        }
        return m->snap[reg - BNO055_REG_QUA_DATA_W_LSB];
    }
    switch (reg) {
    case BNO055_REG_CALIB_STAT:
        return m->calib_stat;
    case BNO055_REG_SYS_STATUS:
        return sys_status(m, now);
    case BNO055_REG_SYS_ERR:
        return m->sys_err;
    case BNO055_REG_OPR_MODE:
        return m->mode;
    default:
        return m->dev.regs[reg];
    }
}

/* Decides what a written byte does; *value becomes what is stored in regs[reg]. */
static void write_reg(bno055_model *m, uint8_t reg, uint8_t *value, uint64_t now)
{
    const int config = m->mode == BNO055_OPR_MODE_CONFIG && !m->pending;
    const uint8_t old = m->dev.regs[reg];
    if (reg == BNO055_REG_PAGE_ID) {
        if (*value > BNO055_PAGE_1) {
            *value = old;
            m->writes_ignored++;
        }
        return;
    }
    *value = m->dev.regs[BNO055_REG_PAGE_ID] == BNO055_PAGE_0 ? *value : old;
    if (m->dev.regs[BNO055_REG_PAGE_ID] != BNO055_PAGE_0) {
        m->writes_ignored++; /* page 1 is not modelled */
        return;
    }
    if (reg == BNO055_REG_OPR_MODE) {
        uint8_t mode = (uint8_t)(*value & BNO055_OPR_MODE_MSK);
        uint8_t from = m->pending ? m->pending_mode : m->mode;
        *value = old; /* reads the effective mode until the switch is done */
        if (mode > BNO055_OPR_MODE_NDOF) {
            m->writes_ignored++;
            return;
        }
        if (mode == from && !m->pending) {
            return;
        }
        m->pending = 1;
        m->pending_mode = mode;
        if (mode == BNO055_OPR_MODE_CONFIG) {
            m->pending_at_us = now + BNO055_SWITCH_TO_CONFIG_MS * MS;
        } else if (m->mode == BNO055_OPR_MODE_CONFIG) {
            m->pending_at_us = now + BNO055_SWITCH_FROM_CONFIG_MS * MS;
        } else {
            m->pending_at_us =
                now + (BNO055_SWITCH_TO_CONFIG_MS + BNO055_SWITCH_FROM_CONFIG_MS) * MS;
        }
        return;
    }
    if (reg <= BNO055_REG_SYS_ERR || reg == 0x3Cu || !config) {
        *value = old; /* read-only, reserved, or not in CONFIG mode (3.3.1) */
        m->writes_ignored++;
        return;
    }
    if (reg == BNO055_REG_SYS_TRIGGER) {
        if (*value & BNO055_SYS_TRIGGER_RST_SYS_MSK) {
            por(m, now, BNO055_POR_TIME_MS * MS);
            m->sw_resets++;
            *value = 0;
            return;
        }
        *value &= BNO055_SYS_TRIGGER_CLK_SEL_MSK; /* the other bits clear themselves */
    }
}

static hal_status hook(void *user, hal_mock_i2c_dev *dev, hal_mock_i2c_dir dir, uint8_t reg,
                       uint8_t *value, uint32_t *stretch_us)
{
    bno055_model *m = (bno055_model *)user;
    uint64_t now = m->clock->now_us;
    (void)dev;
    update(m, now);
    if (m->bus->transfers != m->last_transfer) {
        /* first data byte of a new transaction */
        m->last_transfer = m->bus->transfers;
        m->snap_valid = 0;
        if (absent(m, now)) {
            m->nacked++;
            return HAL_ERR_NACK_ADDR;
        }
        if (m->nack_count > 0u) {
            m->nack_count--;
            m->nacked++;
            return m->nack_code;
        }
        if (m->pending) {
            m->switch_accesses++;
        }
        *stretch_us = m->stretch_us;
        if (dir == HAL_MOCK_I2C_READ && reg >= BNO055_REG_QUA_DATA_W_LSB &&
            reg <= BNO055_REG_QUA_DATA_Z_MSB) {
            m->quat_reads++;
        }
    } else if (absent(m, now)) {
        return HAL_ERR_NACK_DATA; /* reset in the middle of a transaction */
    }
    if (dir == HAL_MOCK_I2C_READ) {
        *value = read_reg(m, reg, now);
    } else {
        write_reg(m, reg, value, now);
    }
    return HAL_OK;
}

hal_status bno055_model_init(bno055_model *m, hal_mock_i2c *bus, uint8_t addr7,
                             bno055_model_motion motion, void *user)
{
    hal_status st;
    if (m == NULL || bus == NULL || bus->clock == NULL) {
        return HAL_ERR_ARG;
    }
    memset(m, 0, sizeof(*m));
    st = hal_mock_i2c_dev_init(&m->dev, addr7);
    if (st != HAL_OK) {
        return st;
    }
    m->bus = bus;
    m->clock = bus->clock;
    m->motion = motion;
    m->motion_user = user;
    m->stretch_us = 500;
    m->warmup_us = 20000;
    m->calib_stat = 0xFFu;
    m->nack_code = HAL_ERR_NACK_ADDR;
    m->last_transfer = bus->transfers;
    por(m, m->clock->now_us, BNO055_STARTUP_TIME_MS * MS);
    hal_mock_i2c_dev_set_hook(&m->dev, hook, m);
    return hal_mock_i2c_add(bus, &m->dev);
}

hal_status bno055_model_attach_reset(bno055_model *m, hal_mock_gpio *gpio, uint32_t line)
{
    if (m == NULL || gpio == NULL || line >= gpio->nlines) {
        return HAL_ERR_ARG;
    }
    m->gpio = gpio;
    m->reset_line = line;
    m->gpio_seen = gpio->nlog;
    m->line_low = 0;
    return HAL_OK;
}

void bno055_model_power_on(bno055_model *m)
{
    if (m != NULL) {
        por(m, m->clock->now_us, BNO055_POR_TIME_MS * MS);
    }
}

void bno055_model_fail_nack(bno055_model *m, uint32_t n, hal_status code)
{
    if (m != NULL) {
        m->nack_count = n;
        m->nack_code = code == HAL_ERR_NACK_DATA ? HAL_ERR_NACK_DATA : HAL_ERR_NACK_ADDR;
    }
}

void bno055_model_vanish(bno055_model *m, uint64_t from_us, uint64_t until_us)
{
    if (m != NULL && until_us > from_us) {
        m->vanish_from_us = from_us;
        m->vanish_until_us = until_us;
        m->vanish_armed = 1;
    }
}

void bno055_model_set_stuck(bno055_model *m, uint8_t on)
{
    if (m != NULL) {
        m->stuck = on > 2u ? 2u : on;
        m->stuck_valid = 0;
    }
}

void bno055_model_set_sys_err(bno055_model *m, uint8_t err)
{
    if (m != NULL) {
        m->sys_err = err;
    }
}

void bno055_model_zero_window(bno055_model *m, uint64_t from_us, uint64_t until_us)
{
    if (m != NULL) {
        m->zero_from_us = from_us;
        m->zero_until_us = until_us;
    }
}

uint8_t bno055_model_mode(bno055_model *m)
{
    if (m == NULL) {
        return BNO055_OPR_MODE_CONFIG;
    }
    update(m, m->clock->now_us);
    return m->mode;
}
