/* SPDX-License-Identifier: MIT */
/**
 * @file bno055.c
 * @brief BNO055 driver over the HAL: init sequence, quaternion burst reads, status, recovery.
 */
#include <string.h>

#include "bno055.h"

const bno055_config bno055_config_default = {
    BNO055_I2C_ADDR_COM3_LOW,       /* addr7 */
    BNO055_OPR_MODE_NDOF,           /* mode */
    0,                              /* use_reset_line */
    0,                              /* ext_crystal */
    0,                              /* reset_line */
    1000,                           /* reset_pulse_us: far above the 20 ns minimum (3.2) */
    10000,                          /* i2c_timeout_us */
    10000,                          /* boot_poll_us */
    50,                             /* boot_polls: 0.5 s of polling, above TSup = 400 ms */
    0x00,                           /* unit_sel: m/s^2, dps, degrees, Celsius, Windows */
    BNO055_AXIS_MAP_CONFIG_DEFAULT, /* axis_map_config */
    BNO055_AXIS_MAP_SIGN_DEFAULT,   /* axis_map_sign */
    3,                              /* read_retries */
    10,                             /* status_period */
    1000000,                        /* reinit_interval_us */
    0,                              /* stuck_reinit_us: off (a static sensor may repeat) */
};

/* Defined UNIT_SEL bits (4.3.60); the others are reserved. */
#define UNIT_SEL_DEFINED                                                                           \
    (BNO055_UNIT_SEL_ACC_MSK | BNO055_UNIT_SEL_GYR_MSK | BNO055_UNIT_SEL_EUL_MSK |                 \
     BNO055_UNIT_SEL_TEMP_MSK | BNO055_UNIT_SEL_ORI_MSK)
/* Status block: CALIB_STAT (0x35) .. OPR_MODE (0x3D). */
#define STATUS_LEN ((size_t)(BNO055_REG_OPR_MODE - BNO055_REG_CALIB_STAT + 1u))
/* Configuration block read back: UNIT_SEL (0x3B) .. AXIS_MAP_SIGN (0x42). */
#define CONFIG_LEN ((size_t)(BNO055_REG_AXIS_MAP_SIGN - BNO055_REG_UNIT_SEL + 1u))

static bno055_status map_i2c(hal_status st)
{
    switch (st) {
    case HAL_OK:
        return BNO055_OK;
    case HAL_ERR_NACK_ADDR:
        return BNO055_ERR_I2C_NACK_ADDR;
    case HAL_ERR_NACK_DATA:
        return BNO055_ERR_I2C_NACK_DATA;
    case HAL_ERR_TIMEOUT:
        return BNO055_ERR_I2C_TIMEOUT;
    case HAL_ERR_BUS:
        return BNO055_ERR_I2C_BUS;
    case HAL_ERR_NO_DEVICE:
        return BNO055_ERR_I2C_NO_DEVICE;
    case HAL_ERR_IO:
        return BNO055_ERR_I2C_IO;
    case HAL_ERR_UNSUPPORTED:
        return BNO055_ERR_I2C_UNSUPPORTED;
    default:
        return BNO055_ERR_I2C_OTHER;
    }
}

/* Records a failure and returns it. */
static bno055_status fail(bno055_dev *dev, bno055_status st, hal_status hal)
{
    dev->last_error = st;
    dev->last_hal = hal;
    return st;
}

static bno055_status i2c_result(bno055_dev *dev, hal_status st)
{
    return st == HAL_OK ? BNO055_OK : fail(dev, map_i2c(st), st);
}

static bno055_status sleep_us(bno055_dev *dev, uint32_t us)
{
    hal_status st = hal_clock_sleep_us(&dev->clock, us);
    return st == HAL_OK ? BNO055_OK : fail(dev, BNO055_ERR_CLOCK, st);
}

static bno055_status now_us(bno055_dev *dev, uint64_t *t)
{
    hal_status st = hal_clock_now_us(&dev->clock, t);
    return st == HAL_OK ? BNO055_OK : fail(dev, BNO055_ERR_CLOCK, st);
}

static bno055_status gpio_result(bno055_dev *dev, hal_status st)
{
    return st == HAL_OK ? BNO055_OK : fail(dev, BNO055_ERR_GPIO, st);
}

/* Reads n registers from reg in one write-then-read transaction. */
static bno055_status rd(bno055_dev *dev, uint8_t reg, uint8_t *buf, size_t n)
{
    return i2c_result(dev, hal_i2c_write_read(&dev->i2c, dev->cfg.addr7, &reg, 1, buf, n,
                                              dev->cfg.i2c_timeout_us));
}

/* Writes one register, then keeps the write idle time (Table 4-8, tIDLE_wacc_nm). */
static bno055_status wr(bno055_dev *dev, uint8_t reg, uint8_t val)
{
    uint8_t b[2];
    bno055_status st;
    b[0] = reg;
    b[1] = val;
    st = i2c_result(dev, hal_i2c_write(&dev->i2c, dev->cfg.addr7, b, 2, dev->cfg.i2c_timeout_us));
    if (st != BNO055_OK) {
        return st;
    }
    return sleep_us(dev, BNO055_IDLE_WACC_NM_US);
}

static void decode_info(const uint8_t b[STATUS_LEN], uint64_t t, bno055_info *info)
{
    info->calib_stat = b[0];
    info->calib = bno055_calib_decode(b[0]);
    info->st_result = b[BNO055_REG_ST_RESULT - BNO055_REG_CALIB_STAT];
    info->sys_status = b[BNO055_REG_SYS_STATUS - BNO055_REG_CALIB_STAT];
    info->sys_err = b[BNO055_REG_SYS_ERR - BNO055_REG_CALIB_STAT];
    info->opr_mode =
        (uint8_t)(b[BNO055_REG_OPR_MODE - BNO055_REG_CALIB_STAT] & BNO055_OPR_MODE_MSK);
    info->t_us = t;
}

static bno055_status read_info(bno055_dev *dev, bno055_info *info)
{
    uint8_t b[STATUS_LEN] = {0};
    uint64_t t = 0;
    bno055_status st = rd(dev, BNO055_REG_CALIB_STAT, b, sizeof(b));
    if (st == BNO055_OK) {
        st = now_us(dev, &t);
    }
    if (st != BNO055_OK) {
        return st;
    }
    decode_info(b, t, info);
    dev->info = *info;
    dev->have_info = 1;
    return BNO055_OK;
}

/* Switches to CONFIG (if needed) and then to mode, with the Table 3-6 waits. */
static bno055_status switch_mode(bno055_dev *dev, uint8_t mode)
{
    uint8_t cur = 0;
    bno055_status st = rd(dev, BNO055_REG_OPR_MODE, &cur, 1);
    if (st != BNO055_OK) {
        return st;
    }
    if ((cur & BNO055_OPR_MODE_MSK) != BNO055_OPR_MODE_CONFIG) {
        st = wr(dev, BNO055_REG_OPR_MODE, BNO055_OPR_MODE_CONFIG);
        if (st == BNO055_OK) {
            st = sleep_us(dev, BNO055_SWITCH_TO_CONFIG_MS * 1000u);
        }
        if (st != BNO055_OK) {
            return st;
        }
    }
    if (mode != BNO055_OPR_MODE_CONFIG) {
        st = wr(dev, BNO055_REG_OPR_MODE, mode);
        if (st == BNO055_OK) {
            st = sleep_us(dev, BNO055_SWITCH_FROM_CONFIG_MS * 1000u);
        }
        if (st != BNO055_OK) {
            return st;
        }
    }
    st = rd(dev, BNO055_REG_OPR_MODE, &cur, 1);
    if (st != BNO055_OK) {
        return st;
    }
    if ((cur & BNO055_OPR_MODE_MSK) != mode) {
        return fail(dev, BNO055_ERR_MODE, HAL_OK);
    }
    return BNO055_OK;
}

/* ---- non-blocking init sequence: one HAL transaction per step, waits become deadlines ---- */

/* Steps of the init sequence (file comment of bno055.h), in order. */
enum {
    STEP_LINE_LOW = 0,    /* [reset line] request the line, drive nRESET low */
    STEP_LINE_HIGH,       /* [reset line] after reset_pulse_us: nRESET high, then POR time */
    STEP_PRE_ID,          /* [SYS_TRIGGER] CHIP_ID until 0xA0 (the chip may still be in TSup) */
    STEP_PRE_PAGE,        /* [SYS_TRIGGER] PAGE_ID = 0 */
    STEP_PRE_CONFIG,      /* [SYS_TRIGGER] OPR_MODE = CONFIG, then 19 ms */
    STEP_RST_SYS,         /* [SYS_TRIGGER] SYS_TRIGGER = RST_SYS, then POR time */
    STEP_BOOT_ID,         /* CHIP_ID until 0xA0, boot_polls times at most */
    STEP_PAGE,            /* PAGE_ID = 0 */
    STEP_READ_MODE,       /* OPR_MODE read: CONFIG expected after a reset */
    STEP_TO_CONFIG,       /* OPR_MODE = CONFIG, then 19 ms (only when it did not read CONFIG) */
    STEP_PWR_MODE,        /* PWR_MODE = normal */
    STEP_CLK_SEL,         /* SYS_TRIGGER = CLK_SEL (only with ext_crystal) */
    STEP_UNIT_SEL,        /* UNIT_SEL */
    STEP_AXIS_MAP_CONFIG, /* AXIS_MAP_CONFIG */
    STEP_AXIS_MAP_SIGN,   /* AXIS_MAP_SIGN */
    STEP_READBACK,        /* read back 0x3B..0x42 and compare */
    STEP_FUSION_MODE,     /* OPR_MODE = the fusion mode, then 7 ms */
    STEP_FINAL_INFO       /* status block: the mode and no system error */
};

static void enter_recovering(bno055_dev *dev, uint64_t next_us)
{
    dev->state = BNO055_STATE_RECOVERING;
    dev->next_reinit_us = next_us;
    dev->consecutive_failures = 0;
}

/* Ends a failed sequence: recovering, the next attempt reinit_interval_us from now. */
static bno055_init_result step_failed(bno055_dev *dev)
{
    uint64_t t = 0;
    /* A failed clock read leaves t = 0: the next poll retries at once. */
    if (hal_clock_now_us(&dev->clock, &t) != HAL_OK) {
        t = 0;
    }
    dev->init_active = 0;
    enter_recovering(dev, t + dev->cfg.reinit_interval_us);
    return BNO055_INIT_FAILED;
}

/* Next step after wait_us counted from the clock reading taken now (after the transfer). */
static bno055_status step_wait(bno055_dev *dev, uint8_t next, uint32_t wait_us)
{
    uint64_t t = 0;
    bno055_status st = now_us(dev, &t);
    if (st == BNO055_OK) {
        dev->init_step = next;
        dev->init_clock_us = t;
        dev->init_due_us = t + wait_us;
    }
    return st;
}

/* One register write, then the next step after the write idle time (Table 4-8, tIDLE_wacc_nm)
 * plus extra_us. */
static bno055_status step_write(bno055_dev *dev, uint8_t reg, uint8_t val, uint8_t next,
                                uint32_t extra_us)
{
    uint8_t b[2];
    bno055_status st;
    b[0] = reg;
    b[1] = val;
    st = i2c_result(dev, hal_i2c_write(&dev->i2c, dev->cfg.addr7, b, 2, dev->cfg.i2c_timeout_us));
    if (st != BNO055_OK) {
        return st;
    }
    return step_wait(dev, next, BNO055_IDLE_WACC_NM_US + extra_us);
}

/* One CHIP_ID read of a boot poll: next on 0xA0, else again boot_poll_us later, at most
 * boot_polls reads in all. */
static bno055_status step_chip_id(bno055_dev *dev, uint64_t now, uint8_t next)
{
    uint8_t id = 0;
    bno055_status st = rd(dev, BNO055_REG_CHIP_ID, &id, 1);
    if (st == BNO055_OK) {
        if (id == BNO055_CHIP_ID_VALUE) {
            dev->init_step = next;
            dev->init_due_us = now;
            dev->init_polls = 0;
            return BNO055_OK;
        }
        st = fail(dev, BNO055_ERR_CHIP_ID, HAL_OK);
    }
    dev->init_polls++;
    if (dev->init_polls >= dev->cfg.boot_polls) {
        return st;
    }
    return step_wait(dev, dev->init_step, dev->cfg.boot_poll_us);
}

/* Compares the read-back configuration block 0x3B..0x42 with what was written. */
static int readback_ok(const bno055_config *c, const uint8_t b[CONFIG_LEN])
{
    return (b[0] & UNIT_SEL_DEFINED) == (c->unit_sel & UNIT_SEL_DEFINED) &&
           (b[BNO055_REG_OPR_MODE - BNO055_REG_UNIT_SEL] & BNO055_OPR_MODE_MSK) ==
               BNO055_OPR_MODE_CONFIG &&
           (b[BNO055_REG_PWR_MODE - BNO055_REG_UNIT_SEL] & BNO055_PWR_MODE_MSK) ==
               BNO055_PWR_MODE_NORMAL &&
           (b[BNO055_REG_AXIS_MAP_CONFIG - BNO055_REG_UNIT_SEL] & 0x3Fu) ==
               (c->axis_map_config & 0x3Fu) &&
           (b[BNO055_REG_AXIS_MAP_SIGN - BNO055_REG_UNIT_SEL] & 0x07u) ==
               (c->axis_map_sign & 0x07u);
}

/* Runs the current step (at most one I2C transfer, or the GPIO calls of one reset edge). */
static bno055_status run_step(bno055_dev *dev, uint64_t now, int *done)
{
    const bno055_config *c = &dev->cfg;
    uint8_t b[CONFIG_LEN] = {0};
    bno055_info info;
    bno055_status st;
    *done = 0;
    switch (dev->init_step) {
    case STEP_LINE_LOW:
        /* Reset through nRESET: active low, at least 20 ns (3.2). */
        if (!dev->gpio_requested) {
            st = gpio_result(dev, hal_gpio_request_output(&dev->gpio, c->reset_line, 1));
            if (st != BNO055_OK) {
                return st;
            }
            dev->gpio_requested = 1;
        }
        st = gpio_result(dev, hal_gpio_set(&dev->gpio, c->reset_line, 0));
        return st == BNO055_OK ? step_wait(dev, STEP_LINE_HIGH, c->reset_pulse_us) : st;
    case STEP_LINE_HIGH:
        st = gpio_result(dev, hal_gpio_set(&dev->gpio, c->reset_line, 1));
        return st == BNO055_OK ? step_wait(dev, STEP_BOOT_ID, BNO055_POR_TIME_MS * 1000u) : st;
    case STEP_PRE_ID:
        /* The chip may still be in its start-up time (Table 0-2, TSup): poll until it answers. */
        return step_chip_id(dev, now, STEP_PRE_PAGE);
    case STEP_PRE_PAGE:
        return step_write(dev, BNO055_REG_PAGE_ID, BNO055_PAGE_0, STEP_PRE_CONFIG, 0);
    case STEP_PRE_CONFIG:
        /* Writes other than OPR_MODE are only sure to be taken in CONFIG mode (3.3.1), so enter
         * CONFIG (Table 3-6: 19 ms) before setting RST_SYS (4.3.63). */
        return step_write(dev, BNO055_REG_OPR_MODE, BNO055_OPR_MODE_CONFIG, STEP_RST_SYS,
                          BNO055_SWITCH_TO_CONFIG_MS * 1000u);
    case STEP_RST_SYS:
        /* then the power-on reset time before the chip answers again */
        return step_write(dev, BNO055_REG_SYS_TRIGGER, BNO055_SYS_TRIGGER_RST_SYS_MSK, STEP_BOOT_ID,
                          BNO055_POR_TIME_MS * 1000u);
    case STEP_BOOT_ID:
        return step_chip_id(dev, now, STEP_PAGE);
    case STEP_PAGE:
        return step_write(dev, BNO055_REG_PAGE_ID, BNO055_PAGE_0, STEP_READ_MODE, 0);
    case STEP_READ_MODE:
        st = rd(dev, BNO055_REG_OPR_MODE, b, 1);
        if (st == BNO055_OK) {
            dev->init_step = (b[0] & BNO055_OPR_MODE_MSK) == BNO055_OPR_MODE_CONFIG
                                 ? (uint8_t)STEP_PWR_MODE
                                 : (uint8_t)STEP_TO_CONFIG;
            dev->init_due_us = now;
        }
        return st;
    case STEP_TO_CONFIG:
        return step_write(dev, BNO055_REG_OPR_MODE, BNO055_OPR_MODE_CONFIG, STEP_PWR_MODE,
                          BNO055_SWITCH_TO_CONFIG_MS * 1000u);
    case STEP_PWR_MODE:
        return step_write(dev, BNO055_REG_PWR_MODE, BNO055_PWR_MODE_NORMAL,
                          c->ext_crystal ? (uint8_t)STEP_CLK_SEL : (uint8_t)STEP_UNIT_SEL, 0);
    case STEP_CLK_SEL:
        return step_write(dev, BNO055_REG_SYS_TRIGGER, BNO055_SYS_TRIGGER_CLK_SEL_MSK,
                          STEP_UNIT_SEL, 0);
    case STEP_UNIT_SEL:
        return step_write(dev, BNO055_REG_UNIT_SEL, c->unit_sel, STEP_AXIS_MAP_CONFIG, 0);
    case STEP_AXIS_MAP_CONFIG:
        return step_write(dev, BNO055_REG_AXIS_MAP_CONFIG, c->axis_map_config, STEP_AXIS_MAP_SIGN,
                          0);
    case STEP_AXIS_MAP_SIGN:
        return step_write(dev, BNO055_REG_AXIS_MAP_SIGN, c->axis_map_sign, STEP_READBACK, 0);
    case STEP_READBACK:
        st = rd(dev, BNO055_REG_UNIT_SEL, b, sizeof(b));
        if (st != BNO055_OK) {
            return st;
        }
        if (!readback_ok(c, b)) {
            return fail(dev, BNO055_ERR_VERIFY, HAL_OK);
        }
        dev->init_step = STEP_FUSION_MODE;
        dev->init_due_us = now;
        return BNO055_OK;
    case STEP_FUSION_MODE:
        /* Table 3-6: 7 ms from CONFIG to any operation mode */
        return step_write(dev, BNO055_REG_OPR_MODE, c->mode, STEP_FINAL_INFO,
                          BNO055_SWITCH_FROM_CONFIG_MS * 1000u);
    case STEP_FINAL_INFO:
    default:
        st = read_info(dev, &info);
        if (st != BNO055_OK) {
            return st;
        }
        if (info.opr_mode != c->mode) {
            return fail(dev, BNO055_ERR_MODE, HAL_OK);
        }
        if (info.sys_status == BNO055_SYS_STATUS_ERROR) {
            return fail(dev, BNO055_ERR_SYS_ERROR, HAL_OK);
        }
        dev->state = BNO055_STATE_RUNNING;
        dev->init_active = 0;
        dev->init_duration_us = info.t_us - dev->init_t0_us;
        dev->have_last = 0;
        dev->still = 0;
        dev->last_change_us = info.t_us;
        dev->consecutive_failures = 0;
        dev->polls_since_status = 0;
        *done = 1;
        return BNO055_OK;
    }
}

/* Starts the sequence at now (no I/O): state RECOVERING until it completes. */
static void start_sequence(bno055_dev *dev, uint64_t now)
{
    dev->state = BNO055_STATE_RECOVERING;
    dev->consecutive_failures = 0;
    dev->init_active = 1;
    dev->init_step = dev->cfg.use_reset_line ? (uint8_t)STEP_LINE_LOW : (uint8_t)STEP_PRE_ID;
    dev->init_polls = 0;
    dev->init_due_us = now;
    dev->init_t0_us = now;
}

bno055_status bno055_init_start(bno055_dev *dev, uint64_t now)
{
    if (dev == NULL) {
        return BNO055_ERR_ARG;
    }
    if (dev->state == BNO055_STATE_UNBOUND) {
        return fail(dev, BNO055_ERR_STATE, HAL_OK);
    }
    dev->counters.reinits++;
    start_sequence(dev, now);
    return BNO055_OK;
}

bno055_init_result bno055_init_step(bno055_dev *dev, uint64_t now)
{
    int done = 0;
    if (dev == NULL) {
        return BNO055_INIT_FAILED;
    }
    if (dev->state == BNO055_STATE_UNBOUND || !dev->init_active) {
        fail(dev, BNO055_ERR_STATE, HAL_OK);
        return BNO055_INIT_FAILED;
    }
    if (now < dev->init_due_us) {
        return BNO055_INIT_IN_PROGRESS; /* a datasheet wait still runs: no I/O */
    }
    if (run_step(dev, now, &done) != BNO055_OK) {
        return step_failed(dev);
    }
    return done ? BNO055_INIT_DONE : BNO055_INIT_IN_PROGRESS;
}

/* The whole sequence in one call: the steps, with the waits slept on the HAL clock. */
static bno055_status do_init(bno055_dev *dev)
{
    uint64_t t = 0;
    bno055_init_result r;
    bno055_status st = now_us(dev, &t);
    if (st != BNO055_OK) {
        step_failed(dev);
        return st;
    }
    start_sequence(dev, t);
    for (;;) {
        r = bno055_init_step(dev, t);
        if (r == BNO055_INIT_DONE) {
            return BNO055_OK;
        }
        if (r == BNO055_INIT_FAILED) {
            return dev->last_error;
        }
        /* a step that set a later deadline read the clock after its transfer
         * (init_clock_us): sleep exactly from there to the deadline */
        if (dev->init_due_us > t) {
            st = sleep_us(dev, (uint32_t)(dev->init_due_us - dev->init_clock_us));
            if (st != BNO055_OK) {
                step_failed(dev);
                return st;
            }
            t = dev->init_due_us;
        }
    }
}

static int config_valid(const bno055_config *c)
{
    return c->addr7 <= HAL_I2C_ADDR_MAX && bno055_mode_is_fusion(c->mode) &&
           c->reset_pulse_us >= 1u && c->reset_pulse_us <= 1000000u && c->i2c_timeout_us >= 1u &&
           c->i2c_timeout_us <= 10000000u && c->boot_polls >= 1u && c->status_period >= 1u &&
           c->use_reset_line <= 1u && c->ext_crystal <= 1u && c->reset_line <= HAL_GPIO_MAX_LINE;
}

bno055_status bno055_bind(bno055_dev *dev, const bno055_config *cfg, const hal_i2c *i2c,
                          const hal_gpio *gpio, const hal_clock *clock)
{
    if (dev == NULL) {
        return BNO055_ERR_ARG;
    }
    memset(dev, 0, sizeof(*dev));
    dev->state = BNO055_STATE_UNBOUND;
    if (cfg == NULL || i2c == NULL || i2c->ops == NULL || clock == NULL || clock->ops == NULL ||
        !config_valid(cfg) || (cfg->use_reset_line && (gpio == NULL || gpio->ops == NULL))) {
        dev->last_error = BNO055_ERR_ARG;
        return BNO055_ERR_ARG;
    }
    dev->cfg = *cfg;
    dev->i2c = *i2c;
    dev->clock = *clock;
    if (gpio != NULL) {
        dev->gpio = *gpio;
        dev->has_gpio = 1;
    }
    dev->state = BNO055_STATE_RECOVERING; /* next_reinit_us = 0: the first poll starts init */
    return BNO055_OK;
}

bno055_status bno055_init(bno055_dev *dev, const bno055_config *cfg, const hal_i2c *i2c,
                          const hal_gpio *gpio, const hal_clock *clock)
{
    bno055_status st = bno055_bind(dev, cfg, i2c, gpio, clock);
    if (st != BNO055_OK) {
        return st;
    }
    return do_init(dev);
}

bno055_status bno055_reinit(bno055_dev *dev)
{
    if (dev == NULL) {
        return BNO055_ERR_ARG;
    }
    if (dev->state == BNO055_STATE_UNBOUND) {
        return fail(dev, BNO055_ERR_STATE, HAL_OK);
    }
    return do_init(dev);
}

bno055_status bno055_read_quat(bno055_dev *dev, int16_t q[4])
{
    uint8_t b[BNO055_QUA_DATA_LEN];
    bno055_status st;
    size_t i;
    if (dev == NULL || q == NULL) {
        return BNO055_ERR_ARG;
    }
    if (dev->state == BNO055_STATE_UNBOUND) {
        return fail(dev, BNO055_ERR_STATE, HAL_OK);
    }
    st = rd(dev, BNO055_REG_QUA_DATA_W_LSB, b, sizeof(b));
    if (st != BNO055_OK) {
        return st;
    }
    for (i = 0; i < 4; i++) {
        /* little-endian two's complement int16 (4.3.33-4.3.40) */
        uint16_t u = (uint16_t)((uint16_t)b[2 * i] | (uint16_t)((uint16_t)b[2 * i + 1] << 8));
        q[i] = (int16_t)(u >= 0x8000u ? (int32_t)u - 65536 : (int32_t)u);
    }
    return BNO055_OK;
}

bno055_status bno055_read_info(bno055_dev *dev, bno055_info *info)
{
    if (dev == NULL || info == NULL) {
        return BNO055_ERR_ARG;
    }
    if (dev->state == BNO055_STATE_UNBOUND) {
        return fail(dev, BNO055_ERR_STATE, HAL_OK);
    }
    return read_info(dev, info);
}

bno055_status bno055_set_mode(bno055_dev *dev, uint8_t mode)
{
    bno055_status st;
    if (dev == NULL || mode > BNO055_OPR_MODE_NDOF) {
        return BNO055_ERR_ARG;
    }
    if (dev->state == BNO055_STATE_UNBOUND || dev->init_active) {
        /* unbound, or the init sequence owns the mode writes until it ends */
        return fail(dev, BNO055_ERR_STATE, HAL_OK);
    }
    st = switch_mode(dev, mode);
    if (st == BNO055_OK && bno055_mode_is_fusion(mode)) {
        dev->cfg.mode = mode;
        dev->have_last = 0;
        dev->still = 0;
    }
    return st;
}

/* A failed poll: counts it and, past read_retries in a row, schedules a re-init now. */
static bno055_poll_result poll_failed(bno055_dev *dev, uint64_t now)
{
    dev->consecutive_failures++;
    if (dev->consecutive_failures > dev->cfg.read_retries) {
        enter_recovering(dev, now);
    }
    dev->counters.failed++;
    return BNO055_POLL_FAILED;
}

bno055_poll_result bno055_poll(bno055_dev *dev, bno055_sample *out)
{
    int16_t q[4];
    uint64_t now = 0;
    uint64_t n2;
    int need_status = 0;
    int repeated = 0;
    int long_repeat = 0;
    bno055_poll_result res = BNO055_POLL_FRESH;
    bno055_status st;
    size_t i;

    if (dev == NULL) {
        return BNO055_POLL_FAILED;
    }
    if (out == NULL) {
        dev->last_error = BNO055_ERR_ARG;
        return BNO055_POLL_FAILED;
    }
    memset(out, 0, sizeof(*out)); /* no stale quaternion left in a sample that is not fresh */
    out->seq = dev->seq;
    out->calib = dev->info.calib;
    if (dev->state == BNO055_STATE_UNBOUND) {
        fail(dev, BNO055_ERR_STATE, HAL_OK);
        return BNO055_POLL_FAILED;
    }
    if (now_us(dev, &now) != BNO055_OK) {
        dev->counters.failed++;
        return BNO055_POLL_FAILED;
    }
    if (dev->state == BNO055_STATE_RECOVERING) {
        if (dev->init_active) {
            /* one step of the running init sequence (at most one transfer), or nothing while
             * a datasheet wait runs */
            bno055_init_result ir = bno055_init_step(dev, now);
            if (ir != BNO055_INIT_DONE) {
                dev->counters.failed++;
                return BNO055_POLL_FAILED;
            }
            dev->counters.reinit_ok++;
            dev->counters.not_ready++;
            out->calib = dev->info.calib;
            return BNO055_POLL_NOT_READY;
        }
        if (now < dev->next_reinit_us) {
            dev->counters.failed++;
            return BNO055_POLL_FAILED;
        }
        if (!dev->cfg.use_reset_line) {
            /* One CHIP_ID read first: an absent chip costs one transfer, not the boot polls.
             * (With a reset line the sequence starts with the pulse: it may revive a hung
             * chip.) */
            uint8_t id = 0;
            bno055_status pst = rd(dev, BNO055_REG_CHIP_ID, &id, 1);
            if (pst == BNO055_OK && id != BNO055_CHIP_ID_VALUE) {
                fail(dev, BNO055_ERR_CHIP_ID, HAL_OK);
            }
            if (pst != BNO055_OK || id != BNO055_CHIP_ID_VALUE) {
                dev->counters.probes_failed++;
                dev->next_reinit_us = now + dev->cfg.reinit_interval_us;
                dev->counters.failed++;
                return BNO055_POLL_FAILED;
            }
        }
        /* the sequence runs in the following polls, one step each */
        dev->counters.reinits++;
        start_sequence(dev, now);
        dev->counters.failed++;
        return BNO055_POLL_FAILED;
    }

    st = bno055_read_quat(dev, q);
    if (st == BNO055_OK) {
        st = now_us(dev, &now);
    }
    if (st != BNO055_OK) {
        dev->counters.read_errors++;
        return poll_failed(dev, now);
    }
    n2 = 0;
    for (i = 0; i < 4; i++) {
        n2 += (uint64_t)((int64_t)q[i] * (int64_t)q[i]);
    }
    if (dev->have_last && memcmp(q, dev->last_q, sizeof(q)) == 0) {
        repeated = 1;
    }
    if (n2 == 0) {
        dev->counters.zero_samples++;
        res = BNO055_POLL_NOT_READY;
        need_status = 1;
    } else if (n2 + (1u << 25) < (1u << 28) || n2 > (1u << 28) + (1u << 25)) {
        /* |q|^2 off 1 by more than 1/8: not an output of the fusion */
        dev->counters.bad_norm++;
        res = BNO055_POLL_NOT_READY;
        need_status = 1;
    } else if (repeated) {
        dev->counters.repeated++;
        res = BNO055_POLL_NOT_READY;
        /* Polling faster than the output rate repeats samples; unchanged for longer than two
         * output periods, the sensor is still (the fusion holds its output at rest) or its
         * fusion has stopped: the status block tells them apart. */
        if (now - dev->last_change_us > 2u * (uint64_t)bno055_mode_period_us(dev->cfg.mode)) {
            long_repeat = 1;
            need_status = !dev->still;
        }
    }
    if (!repeated) {
        dev->last_change_us = now;
        dev->still = 0;
    }
    memcpy(dev->last_q, q, sizeof(q));
    dev->have_last = 1;

    dev->polls_since_status++;
    if (need_status || dev->polls_since_status >= dev->cfg.status_period) {
        bno055_info info;
        if (read_info(dev, &info) != BNO055_OK) {
            dev->counters.read_errors++;
            return poll_failed(dev, now);
        }
        dev->polls_since_status = 0;
        out->calib = info.calib;
        if (info.opr_mode != dev->cfg.mode) {
            /* the chip was reset (it comes up in CONFIG, 3.3.1) or changed mode */
            dev->counters.resets_detected++;
            fail(dev, BNO055_ERR_MODE, HAL_OK);
            enter_recovering(dev, now);
            dev->counters.failed++;
            return BNO055_POLL_FAILED;
        }
        if (info.sys_status == BNO055_SYS_STATUS_ERROR) {
            dev->counters.sys_errors++;
            fail(dev, BNO055_ERR_SYS_ERROR, HAL_OK);
            enter_recovering(dev, now);
            dev->counters.failed++;
            return BNO055_POLL_FAILED;
        }
        /* a long repeat with the fusion running: a still sensor (until the next change or a
         * status read that says otherwise) */
        dev->still = (uint8_t)(long_repeat && info.sys_status == BNO055_SYS_STATUS_FUSION_RUNNING);
    }
    if (repeated && dev->cfg.stuck_reinit_us != 0u &&
        now - dev->last_change_us >= dev->cfg.stuck_reinit_us) {
        enter_recovering(dev, now);
        dev->counters.failed++;
        return BNO055_POLL_FAILED;
    }
    dev->consecutive_failures = 0;
    if (long_repeat && dev->still) {
        dev->counters.still++; /* the same orientation, measured now */
        res = BNO055_POLL_FRESH;
    }
    if (res != BNO055_POLL_FRESH) {
        dev->counters.not_ready++;
        return res;
    }
    dev->seq++;
    dev->counters.fresh++;
    memcpy(out->q, q, sizeof(q));
    out->t_us = now;
    out->seq = dev->seq;
    return BNO055_POLL_FRESH;
}

bno055_calib bno055_calib_decode(uint8_t calib_stat)
{
    bno055_calib c;
    c.sys = (uint8_t)((calib_stat & BNO055_CALIB_STAT_SYS_MSK) >> BNO055_CALIB_STAT_SYS_POS);
    c.gyro = (uint8_t)((calib_stat & BNO055_CALIB_STAT_GYR_MSK) >> BNO055_CALIB_STAT_GYR_POS);
    c.accel = (uint8_t)((calib_stat & BNO055_CALIB_STAT_ACC_MSK) >> BNO055_CALIB_STAT_ACC_POS);
    c.mag = (uint8_t)((calib_stat & BNO055_CALIB_STAT_MAG_MSK) >> BNO055_CALIB_STAT_MAG_POS);
    return c;
}

#if !defined(BNO055_NO_FLOAT)
void bno055_quat_to_float(const int16_t q[4], float out[4])
{
    size_t i;
    for (i = 0; i < 4; i++) {
        out[i] = (float)q[i] * (1.0f / (float)BNO055_QUA_ONE_LSB);
    }
}

void bno055_quat_to_double(const int16_t q[4], double out[4])
{
    size_t i;
    for (i = 0; i < 4; i++) {
        out[i] = (double)q[i] * (1.0 / (double)BNO055_QUA_ONE_LSB);
    }
}
#endif

int bno055_mode_is_fusion(uint8_t mode)
{
    return mode >= BNO055_OPR_MODE_IMU && mode <= BNO055_OPR_MODE_NDOF;
}

uint32_t bno055_mode_period_us(uint8_t mode)
{
    switch (mode) {
    case BNO055_OPR_MODE_IMU:
        return 1000000u / BNO055_FUSION_ODR_IMU_HZ;
    case BNO055_OPR_MODE_COMPASS:
        return 1000000u / BNO055_FUSION_ODR_COMPASS_HZ;
    case BNO055_OPR_MODE_M4G:
        return 1000000u / BNO055_FUSION_ODR_M4G_HZ;
    case BNO055_OPR_MODE_NDOF_FMC_OFF: /* NOLINT(bugprone-branch-clone): the same rate as NDOF */
        return 1000000u / BNO055_FUSION_ODR_NDOF_FMC_OFF_HZ;
    case BNO055_OPR_MODE_NDOF:
        return 1000000u / BNO055_FUSION_ODR_NDOF_HZ;
    default:
        return 0;
    }
}

const char *bno055_status_str(bno055_status st)
{
    switch (st) {
    case BNO055_OK:
        return "BNO055_OK";
    case BNO055_ERR_ARG:
        return "BNO055_ERR_ARG";
    case BNO055_ERR_I2C_NACK_ADDR:
        return "BNO055_ERR_I2C_NACK_ADDR";
    case BNO055_ERR_I2C_NACK_DATA:
        return "BNO055_ERR_I2C_NACK_DATA";
    case BNO055_ERR_I2C_TIMEOUT:
        return "BNO055_ERR_I2C_TIMEOUT";
    case BNO055_ERR_I2C_BUS:
        return "BNO055_ERR_I2C_BUS";
    case BNO055_ERR_I2C_NO_DEVICE:
        return "BNO055_ERR_I2C_NO_DEVICE";
    case BNO055_ERR_I2C_IO:
        return "BNO055_ERR_I2C_IO";
    case BNO055_ERR_I2C_UNSUPPORTED:
        return "BNO055_ERR_I2C_UNSUPPORTED";
    case BNO055_ERR_I2C_OTHER:
        return "BNO055_ERR_I2C_OTHER";
    case BNO055_ERR_GPIO:
        return "BNO055_ERR_GPIO";
    case BNO055_ERR_CLOCK:
        return "BNO055_ERR_CLOCK";
    case BNO055_ERR_CHIP_ID:
        return "BNO055_ERR_CHIP_ID";
    case BNO055_ERR_VERIFY:
        return "BNO055_ERR_VERIFY";
    case BNO055_ERR_MODE:
        return "BNO055_ERR_MODE";
    case BNO055_ERR_SYS_ERROR:
        return "BNO055_ERR_SYS_ERROR";
    case BNO055_ERR_STATE:
        return "BNO055_ERR_STATE";
    }
    return "BNO055_ERR_?";
}

const char *bno055_sys_status_str(uint8_t sys_status)
{
    static const char *const names[] = {
        "idle",
        "system error",
        "initializing peripherals",
        "system initialization",
        "executing self test",
        "fusion running",
        "running without fusion",
    };
    return sys_status < sizeof(names) / sizeof(names[0]) ? names[sys_status] : "unknown";
}

const char *bno055_sys_err_str(uint8_t sys_err)
{
    static const char *const names[] = {
        "no error",
        "peripheral initialization error",
        "system initialization error",
        "self test result failed",
        "register map value out of range",
        "register map address out of range",
        "register map write error",
        "low power mode not available for the operation mode",
        "accelerometer power mode not available",
        "fusion algorithm configuration error",
        "sensor configuration error",
    };
    return sys_err < sizeof(names) / sizeof(names[0]) ? names[sys_err] : "unknown";
}
