/* SPDX-License-Identifier: MIT */
/**
 * @file test_bno055.c
 * @brief BNO055 driver against the register model on the mock HAL: init order and datasheet
 * delays, resets, modes, quaternion accuracy (Q14 bound), every fault path, fault injector.
 *
 * References are independent of the code under test: datasheet facts (register
 * addresses and values, Table 3-6 and Table 0-2 times), hand-computed
 * quantisations, long double arithmetic, and the angles of the true
 * orientation through cardan_angles_from_matrix.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "bno055.h"
#include "bno055_model.h"
#include "cardan.h"
#include "hal_fault.h"
#include "hal_mock.h"
#include "mcu_board.h"
#include "testlib.h"

#define T0_US     1000000u /* virtual clock start */
#define RESET_PIN 3u
#define MS        1000u

/* ---- I2C tracer: records every transfer with its virtual start and end time ---- */

#define TRACE_MAX 2048u

typedef struct trace_entry {
    uint64_t t0, t1;
    uint8_t wr[4];
    size_t wr_len;
    size_t rd_len;
    uint8_t rd[16];
    hal_status st;
} trace_entry;

typedef struct tracer {
    hal_i2c inner;
    hal_mock_clock *clock;
    trace_entry e[TRACE_MAX];
    size_t n;
    size_t stall_from; /* transfers from this one on time out (a hung chip or bus), SIZE_MAX:
                          never */
} tracer;

static hal_status tr_transfer(void *ctx, uint8_t addr7, const uint8_t *wr, size_t wr_len,
                              uint8_t *rd, size_t rd_len, uint32_t timeout_us)
{
    tracer *t = (tracer *)ctx;
    uint64_t t0 = t->clock->now_us;
    hal_status st;
    if (t->n >= t->stall_from) {
        /* the clock held low beyond the timeout: nothing transferred, the timeout spent */
        hal_mock_clock_advance(t->clock, timeout_us);
        st = HAL_ERR_TIMEOUT;
    } else {
        st = t->inner.ops->transfer(t->inner.ctx, addr7, wr, wr_len, rd, rd_len, timeout_us);
    }
    if (t->n < TRACE_MAX) {
        trace_entry *e = &t->e[t->n++];
        e->t0 = t0;
        e->t1 = t->clock->now_us;
        e->wr_len = wr_len;
        memcpy(e->wr, wr, wr_len < 4 ? wr_len : 4);
        e->rd_len = rd_len;
        if (st == HAL_OK && rd_len > 0) {
            memcpy(e->rd, rd, rd_len < 16 ? rd_len : 16);
        }
        e->st = st;
    }
    return st;
}

static const struct hal_i2c_ops tr_ops = {tr_transfer};

/* ---- fixture ---- */

typedef struct fixture {
    hal_mock_clock clk;
    hal_clock clock;
    hal_mock_i2c bus;
    hal_i2c mock_i2c;
    hal_mock_gpio gpio_m;
    hal_gpio gpio;
    tracer tr;
    hal_i2c i2c; /* the tracer in front of the mock bus */
    bno055_model model;
    bno055_dev dev;
    bno055_config cfg;
} fixture;

/* The fixture is large: one static instance, set up afresh by each case. */
static fixture fx;

static void setup(int with_gpio, bno055_model_motion motion, void *user)
{
    fixture *f = &fx;
    memset(f, 0, sizeof(*f));
    CHECK(hal_mock_clock_init(&f->clk, T0_US, &f->clock) == HAL_OK, "clock");
    CHECK(hal_mock_i2c_init(&f->bus, &f->clk, &f->mock_i2c) == HAL_OK, "bus");
    CHECK(hal_mock_gpio_init(&f->gpio_m, &f->clk, 8, &f->gpio) == HAL_OK, "gpio");
    CHECK(bno055_model_init(&f->model, &f->bus, 0x28, motion, user) == HAL_OK, "model");
    f->tr.inner = f->mock_i2c;
    f->tr.clock = &f->clk;
    f->tr.stall_from = SIZE_MAX;
    f->i2c.ops = &tr_ops;
    f->i2c.ctx = &f->tr;
    f->cfg = bno055_config_default;
    if (with_gpio) {
        CHECK(bno055_model_attach_reset(&f->model, &f->gpio_m, RESET_PIN) == HAL_OK, "attach");
        f->cfg.use_reset_line = 1;
        f->cfg.reset_line = RESET_PIN;
    }
}

static bno055_status init_dev(void)
{
    return bno055_init(&fx.dev, &fx.cfg, &fx.i2c, &fx.gpio, &fx.clock);
}

/* Advances the clock to t and polls once. */
static bno055_poll_result poll_at(uint64_t t, bno055_sample *s)
{
    if (t > fx.clk.now_us) {
        hal_mock_clock_advance(&fx.clk, t - fx.clk.now_us);
    }
    return bno055_poll(&fx.dev, s);
}

/* Polls every step_us until a fresh sample or max polls; returns the number of polls or -1. */
static int poll_until_fresh(uint32_t step_us, int max, bno055_sample *s)
{
    int i;
    for (i = 1; i <= max; i++) {
        if (poll_at(fx.clk.now_us + step_us, s) == BNO055_POLL_FRESH) {
            return i;
        }
    }
    return -1;
}

/* ---- motions (the true orientation, independent of the model) ---- */

/* Tumbling: rotation angle 2.3 rad/s about an axis that wanders; unit by construction. */
static void motion_tumble(void *user, uint64_t t_us, double q[4])
{
    double t = (double)t_us * 1e-6;
    double ax = sin(0.7 * t), ay = cos(0.4 * t), az = 0.5 + 0.3 * sin(1.1 * t);
    double n = sqrt(ax * ax + ay * ay + az * az);
    double a = 2.3 * t;
    (void)user;
    q[0] = cos(a / 2);
    q[1] = sin(a / 2) * ax / n;
    q[2] = sin(a / 2) * ay / n;
    q[3] = sin(a / 2) * az / n;
}

/* XYZ angles as functions of time: theta within +-75 degrees, phi and psi turning. */
static void angles_xyz(double t, double *phi, double *theta, double *psi)
{
    *phi = 1.9 * t - 3.0;
    *theta = 1.309 * sin(0.83 * t);
    *psi = -2.7 * t + 0.4 * sin(3.1 * t);
}

static void motion_angles(void *user, uint64_t t_us, double q[4])
{
    double t = (double)t_us * 1e-6, phi, theta, psi, m[9];
    (void)user;
    angles_xyz(t, &phi, &theta, &psi);
    cardan_matrix_from_angles(CARDAN_XYZ, phi, theta, psi, m);
    cardan_quat_from_matrix(m, q);
}

/* A constant quaternion given by the user. */
static void motion_const(void *user, uint64_t t_us, double q[4])
{
    const double *c = (const double *)user;
    (void)t_us;
    memcpy(q, c, 4 * sizeof(double));
}

/* ---- helpers ---- */

static int is_write(const trace_entry *e, uint8_t reg, uint8_t val)
{
    return e->wr_len == 2 && e->rd_len == 0 && e->wr[0] == reg && e->wr[1] == val;
}

static int is_read(const trace_entry *e, uint8_t reg, size_t n)
{
    return e->wr_len == 1 && e->rd_len == n && e->wr[0] == reg;
}

/* Index of the first successful trace entry at or after from matching a predicate kind. */
static long find_write(size_t from, uint8_t reg, uint8_t val)
{
    size_t i;
    for (i = from; i < fx.tr.n; i++) {
        if (fx.tr.e[i].st == HAL_OK && is_write(&fx.tr.e[i], reg, val)) {
            return (long)i;
        }
    }
    return -1;
}

/* a reduced to [-pi, pi] (remainder is exact). */
static double wrap_pi(double a)
{
    return remainder(a, 2 * M_PI);
}

/* ---- tests ---- */

/* The SYS_TRIGGER path, register by register, with the datasheet delays between the steps. */
static void test_init_sequence_sys_trigger(void)
{
    /* The expected successful transactions after the boot polls (datasheet order of the
     * driver's documented sequence): register, value or length. */
    struct step {
        int write;
        uint8_t reg;
        uint8_t val_or_len;
    };
    static const struct step expect[] = {
        {0, 0x00, 1},    /* CHIP_ID answers 0xA0 */
        {1, 0x07, 0x00}, /* PAGE_ID = 0 */
        {1, 0x3D, 0x00}, /* OPR_MODE = CONFIG */
        {1, 0x3F, 0x20}, /* SYS_TRIGGER = RST_SYS */
        {0, 0x00, 1},    /* CHIP_ID after the POR time */
        {1, 0x07, 0x00}, /* PAGE_ID = 0 */
        {0, 0x3D, 1},    /* OPR_MODE reads CONFIG */
        {1, 0x3E, 0x00}, /* PWR_MODE = normal */
        {1, 0x3B, 0x00}, /* UNIT_SEL */
        {1, 0x41, 0x24}, /* AXIS_MAP_CONFIG */
        {1, 0x42, 0x00}, /* AXIS_MAP_SIGN */
        {0, 0x3B, 8},    /* read back 0x3B..0x42 */
        {1, 0x3D, 0x0C}, /* OPR_MODE = NDOF */
        {0, 0x35, 9},    /* CALIB_STAT..OPR_MODE */
    };
    size_t i, k = 0, first_ok = 0;
    size_t idx[sizeof(expect) / sizeof(expect[0])];
    uint32_t nacked_polls = 0;
    bno055_status st;

    setup(0, motion_tumble, NULL);
    st = init_dev();
    CHECK(st == BNO055_OK, "init: %s", bno055_status_str(st));
    /* boot polls while the chip is in its start-up time (Table 0-2: 400 ms) */
    for (i = 0; i < fx.tr.n && fx.tr.e[i].st != HAL_OK; i++) {
        CHECK(is_read(&fx.tr.e[i], 0x00, 1), "poll %zu reads CHIP_ID", i);
        CHECK(fx.tr.e[i].st == HAL_ERR_NACK_ADDR, "booting chip NACKs its address");
        nacked_polls++;
    }
    first_ok = i;
    CHECK(nacked_polls >= 39 && nacked_polls <= 41, "about 400 ms / 10 ms polls, got %u",
          (unsigned)nacked_polls);
    CHECK(fx.tr.e[first_ok].t0 - T0_US >= BNO055_STARTUP_TIME_MS * MS, "answers after TSup");
    for (i = first_ok; i < fx.tr.n; i++) {
        const trace_entry *e = &fx.tr.e[i];
        if (e->st != HAL_OK) {
            continue; /* NACKed polls while the chip boots after the reset */
        }
        CHECK(k < sizeof(expect) / sizeof(expect[0]), "extra transaction at %zu", i);
        if (k >= sizeof(expect) / sizeof(expect[0])) {
            break;
        }
        if (expect[k].write) {
            CHECK(is_write(e, expect[k].reg, expect[k].val_or_len),
                  "step %zu: write 0x%02X = 0x%02X, got reg 0x%02X len %zu/%zu", k, expect[k].reg,
                  expect[k].val_or_len, e->wr[0], e->wr_len, e->rd_len);
        } else {
            CHECK(is_read(e, expect[k].reg, expect[k].val_or_len),
                  "step %zu: read 0x%02X x%u, got reg 0x%02X len %zu/%zu", k, expect[k].reg,
                  expect[k].val_or_len, e->wr[0], e->wr_len, e->rd_len);
        }
        idx[k++] = i;
    }
    CHECK(k == sizeof(expect) / sizeof(expect[0]), "all %zu steps seen, got %zu",
          sizeof(expect) / sizeof(expect[0]), k);
    if (k != sizeof(expect) / sizeof(expect[0])) {
        return;
    }
    CHECK(fx.tr.e[idx[0]].rd[0] == 0xA0 && fx.tr.e[idx[4]].rd[0] == 0xA0, "CHIP_ID 0xA0");
    /* Table 3-6: 19 ms after OPR_MODE = CONFIG before the next write */
    CHECK(fx.tr.e[idx[3]].t0 - fx.tr.e[idx[2]].t1 >= BNO055_SWITCH_TO_CONFIG_MS * MS,
          "19 ms into CONFIG: waited %llu us",
          (unsigned long long)(fx.tr.e[idx[3]].t0 - fx.tr.e[idx[2]].t1));
    /* Table 0-2: 650 ms from the reset to the first access */
    CHECK(fx.tr.e[idx[3] + 1].t0 - fx.tr.e[idx[3]].t1 >= BNO055_POR_TIME_MS * MS,
          "650 ms after RST_SYS: waited %llu us",
          (unsigned long long)(fx.tr.e[idx[3] + 1].t0 - fx.tr.e[idx[3]].t1));
    /* Table 3-6: 7 ms after OPR_MODE = NDOF */
    CHECK(fx.tr.e[idx[13]].t0 - fx.tr.e[idx[12]].t1 >= BNO055_SWITCH_FROM_CONFIG_MS * MS,
          "7 ms out of CONFIG: waited %llu us",
          (unsigned long long)(fx.tr.e[idx[13]].t0 - fx.tr.e[idx[12]].t1));
    /* Table 4-8: 2 us idle after every write */
    for (i = 0; i + 1 < k; i++) {
        if (expect[i].write) {
            CHECK(fx.tr.e[idx[i] + 1].t0 - fx.tr.e[idx[i]].t1 >= BNO055_IDLE_WACC_NM_US,
                  "write idle time after step %zu", i);
        }
    }
    CHECK(fx.model.sw_resets == 1 && fx.model.gpio_resets == 0, "one SYS_TRIGGER reset");
    CHECK(fx.model.writes_ignored == 0, "no write ignored (%u)", (unsigned)fx.model.writes_ignored);
    CHECK(fx.model.switch_accesses == 0, "no access during a mode switch (%u)",
          (unsigned)fx.model.switch_accesses);
    CHECK(bno055_model_mode(&fx.model) == BNO055_OPR_MODE_NDOF, "model in NDOF");
    CHECK(fx.dev.state == BNO055_STATE_RUNNING, "running");
    CHECK(fx.dev.init_duration_us >= (BNO055_STARTUP_TIME_MS + BNO055_SWITCH_TO_CONFIG_MS +
                                      BNO055_POR_TIME_MS + BNO055_SWITCH_FROM_CONFIG_MS) *
                                         MS,
          "init at least the datasheet times");
    test_figure("init time, SYS_TRIGGER reset, chip booting (virtual clock)", "%.1f ms",
                (double)fx.dev.init_duration_us / 1000.0);
}

/* The reset line: a low pulse, then 650 ms, and no SYS_TRIGGER write. */
static void test_init_gpio_reset(void)
{
    size_t i;
    uint64_t t_low = 0, t_high = 0;
    int lows = 0, highs = 0;
    bno055_status st;

    setup(1, motion_tumble, NULL);
    st = init_dev();
    CHECK(st == BNO055_OK, "init: %s", bno055_status_str(st));
    for (i = 0; i < fx.gpio_m.nlog; i++) {
        const hal_mock_gpio_output *o = &fx.gpio_m.log[i];
        CHECK(o->line == RESET_PIN, "only the reset line is driven");
        if (i == 0) {
            CHECK(o->level == 1, "requested high (not in reset)");
        } else if (o->level == 0) {
            t_low = o->t_us;
            lows++;
        } else {
            t_high = o->t_us;
            highs++;
        }
    }
    CHECK(lows == 1 && highs == 1, "one low pulse (%d, %d)", lows, highs);
    CHECK(t_high > t_low && (t_high - t_low) * 1000u >= BNO055_RESET_PULSE_MIN_NS,
          "pulse of at least 20 ns: %llu us", (unsigned long long)(t_high - t_low));
    CHECK(fx.tr.n > 0 && fx.tr.e[0].t0 >= t_high + BNO055_POR_TIME_MS * MS,
          "first I2C access 650 ms after the rising edge");
    CHECK(fx.tr.n > 0 && fx.tr.e[0].st == HAL_OK, "chip answers at once after TPOR");
    CHECK(find_write(0, 0x3F, 0x20) < 0, "no SYS_TRIGGER reset");
    CHECK(fx.model.gpio_resets == 1 && fx.model.sw_resets == 0, "reset by the line");
    CHECK(bno055_model_mode(&fx.model) == BNO055_OPR_MODE_NDOF, "model in NDOF");
    test_figure("init time, reset line (virtual clock)", "%.1f ms",
                (double)fx.dev.init_duration_us / 1000.0);

    /* re-initialisation uses the line again (already requested: no second request) */
    st = bno055_reinit(&fx.dev);
    CHECK(st == BNO055_OK, "reinit: %s", bno055_status_str(st));
    CHECK(fx.model.gpio_resets == 2, "second reset by the line");
}

/* A too-short pulse (0 us on the virtual clock) does not reset the model (3.2: 20 ns). */
static void test_model_reset_pulse_width(void)
{
    setup(1, NULL, NULL);
    hal_mock_clock_advance(&fx.clk, 1000 * MS);
    CHECK(hal_gpio_request_output(&fx.gpio, RESET_PIN, 1) == HAL_OK, "request");
    CHECK(hal_gpio_set(&fx.gpio, RESET_PIN, 0) == HAL_OK &&
              hal_gpio_set(&fx.gpio, RESET_PIN, 1) == HAL_OK,
          "zero-width pulse");
    CHECK(bno055_model_mode(&fx.model) == BNO055_OPR_MODE_CONFIG && fx.model.gpio_resets == 0,
          "no reset from a zero-width pulse");
    CHECK(hal_gpio_set(&fx.gpio, RESET_PIN, 0) == HAL_OK, "low");
    hal_mock_clock_advance(&fx.clk, 1);
    {
        uint8_t reg = 0, id = 0;
        CHECK(hal_i2c_write_read(&fx.mock_i2c, 0x28, &reg, 1, &id, 1, 10000) == HAL_ERR_NACK_ADDR,
              "held in reset while low");
    }
    CHECK(hal_gpio_set(&fx.gpio, RESET_PIN, 1) == HAL_OK, "high");
    CHECK(bno055_model_mode(&fx.model) == BNO055_OPR_MODE_CONFIG && fx.model.gpio_resets == 1,
          "1 us pulse resets");
}

/* Boot retry: absent for a while (bounded polls fail with a clear code), then found later. */
static void test_absent_at_boot_then_appears(void)
{
    bno055_sample s;
    bno055_status st;
    uint32_t polls = 0;
    size_t i;
    int n;

    setup(0, motion_tumble, NULL);
    fx.cfg.boot_polls = 5;
    bno055_model_vanish(&fx.model, 0, T0_US + 3000 * MS);
    st = init_dev();
    CHECK(st == BNO055_ERR_I2C_NACK_ADDR, "init fails: %s", bno055_status_str(st));
    CHECK(fx.dev.last_hal == HAL_ERR_NACK_ADDR, "HAL code kept");
    for (i = 0; i < fx.tr.n; i++) {
        polls += is_read(&fx.tr.e[i], 0x00, 1) ? 1u : 0u;
    }
    CHECK(polls == 5 && fx.tr.n == 5, "exactly boot_polls CHIP_ID reads (%u of %zu)",
          (unsigned)polls, fx.tr.n);
    CHECK(fx.dev.state == BNO055_STATE_RECOVERING, "recovering");
    /* polls before the re-init interval do not touch the bus */
    CHECK(poll_at(fx.clk.now_us + 100 * MS, &s) == BNO055_POLL_FAILED, "failed while absent");
    CHECK(fx.tr.n == 5, "no re-init before reinit_interval_us");
    {
        uint64_t t = fx.clk.now_us + 1000 * MS;
        CHECK(poll_at(t, &s) == BNO055_POLL_FAILED, "still absent");
        CHECK(fx.tr.n == 6 && fx.clk.now_us - t <= fx.cfg.i2c_timeout_us,
              "a recovery attempt on an absent chip is one CHIP_ID read (%zu transfers, %llu us)",
              fx.tr.n, (unsigned long long)(fx.clk.now_us - t));
        CHECK(fx.dev.counters.probes_failed == 1 && fx.dev.counters.reinits == 0, "probe only");
    }
    n = poll_until_fresh(100 * MS, 100, &s);
    CHECK(n > 0, "recovers when the chip appears");
    CHECK(fx.dev.state == BNO055_STATE_RUNNING, "running again");
    CHECK(fx.dev.counters.reinit_ok == 1, "one successful re-init (%u attempts)",
          (unsigned)fx.dev.counters.reinits);
    CHECK(fx.clk.now_us >= T0_US + 3000 * MS, "not before the chip came back");
}

/* A chip with a wrong id: BNO055_ERR_CHIP_ID after the bounded polls. */
static void test_wrong_chip_id(void)
{
    hal_mock_i2c_dev other;
    bno055_status st;
    setup(0, NULL, NULL);
    CHECK(hal_mock_i2c_dev_init(&other, 0x29) == HAL_OK, "dev");
    other.regs[0] = 0x42;
    CHECK(hal_mock_i2c_add(&fx.bus, &other) == HAL_OK, "add");
    fx.cfg.addr7 = 0x29;
    fx.cfg.boot_polls = 3;
    st = init_dev();
    CHECK(st == BNO055_ERR_CHIP_ID, "wrong id: %s", bno055_status_str(st));
    CHECK(fx.tr.n == 3, "three polls (%zu)", fx.tr.n);
}

/* Mode switching through the driver and the model's Table 3-6 timing. */
static void test_mode_switching(void)
{
    uint8_t b[2], reg = BNO055_REG_OPR_MODE, v = 0xFF;
    uint64_t t;
    bno055_status st;
    bno055_sample s;

    setup(0, motion_tumble, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    t = fx.clk.now_us;
    st = bno055_set_mode(&fx.dev, BNO055_OPR_MODE_IMU);
    CHECK(st == BNO055_OK, "to IMU: %s", bno055_status_str(st));
    CHECK(bno055_model_mode(&fx.model) == BNO055_OPR_MODE_IMU, "model in IMU");
    CHECK(fx.clk.now_us - t >= (BNO055_SWITCH_TO_CONFIG_MS + BNO055_SWITCH_FROM_CONFIG_MS) * MS,
          "via CONFIG: 19 + 7 ms");
    CHECK(fx.dev.cfg.mode == BNO055_OPR_MODE_IMU, "fusion mode adopted");
    CHECK(poll_until_fresh(5 * MS, 50, &s) > 0, "samples in IMU mode");
    CHECK(fx.model.switch_accesses == 0, "no access during a switch");
    st = bno055_set_mode(&fx.dev, BNO055_OPR_MODE_CONFIG);
    CHECK(st == BNO055_OK && bno055_model_mode(&fx.model) == BNO055_OPR_MODE_CONFIG, "to CONFIG");
    CHECK(bno055_set_mode(&fx.dev, 0x0D) == BNO055_ERR_ARG, "0x0D is not a mode");

    /* the model: a write to OPR_MODE takes effect 7 ms later, not earlier */
    b[0] = BNO055_REG_OPR_MODE;
    b[1] = BNO055_OPR_MODE_NDOF;
    fx.model.stretch_us = 0;
    CHECK(hal_i2c_write(&fx.mock_i2c, 0x28, b, 2, 10000) == HAL_OK, "write OPR_MODE");
    t = fx.clk.now_us;
    hal_mock_clock_advance(&fx.clk, BNO055_SWITCH_FROM_CONFIG_MS * MS - 1);
    CHECK(hal_i2c_write_read(&fx.mock_i2c, 0x28, &reg, 1, &v, 1, 10000) == HAL_OK && v == 0,
          "still CONFIG 1 us before 7 ms (0x%02X)", v);
    /* outside CONFIG writes other than OPR_MODE/PAGE_ID are ignored (3.3.1) */
    hal_mock_clock_advance(&fx.clk, t + BNO055_SWITCH_FROM_CONFIG_MS * MS - fx.clk.now_us);
    CHECK(hal_i2c_write_read(&fx.mock_i2c, 0x28, &reg, 1, &v, 1, 10000) == HAL_OK && v == 0x0C,
          "NDOF at 7 ms (0x%02X)", v);
    b[0] = BNO055_REG_UNIT_SEL;
    b[1] = 0x07;
    CHECK(hal_i2c_write(&fx.mock_i2c, 0x28, b, 2, 10000) == HAL_OK, "write UNIT_SEL in NDOF");
    CHECK(fx.model.dev.regs[BNO055_REG_UNIT_SEL] == 0x00, "ignored outside CONFIG");
    /* and 19 ms back to CONFIG */
    b[0] = BNO055_REG_OPR_MODE;
    b[1] = BNO055_OPR_MODE_CONFIG;
    CHECK(hal_i2c_write(&fx.mock_i2c, 0x28, b, 2, 10000) == HAL_OK, "write CONFIG");
    hal_mock_clock_advance(&fx.clk, BNO055_SWITCH_TO_CONFIG_MS * MS - 1);
    CHECK(bno055_model_mode(&fx.model) == BNO055_OPR_MODE_NDOF, "NDOF 1 us before 19 ms");
    hal_mock_clock_advance(&fx.clk, 1);
    CHECK(bno055_model_mode(&fx.model) == BNO055_OPR_MODE_CONFIG, "CONFIG at 19 ms");
}

/* Quaternions equal the true orientation within the Q14 bound; angles through cardan. */
static void test_quaternion_accuracy(void)
{
    /* Derived bound: each component is rounded to nearest, |e_i| <= 2^-15, so |e| <= 2^-14
     * and the normalised reading is turned from the truth by at most
     * delta = 2 asin(2^-14 / (1 - 2^-14)) = 1.2209e-4 rad.  Angles (XYZ): theta is the
     * asin of an entry of a unit row rotated by <= delta, so |d theta| <= delta; phi and
     * psi err by at most sqrt(2) delta / cos(theta) (first order). */
    const long double comp_bound = 1.0L / 32768.0L;
    const double delta = 2.0 * asin(0x1p-14 / (1.0 - 0x1p-14));
    long double max_comp = 0;
    double max_rot = 0, max_theta = 0, max_pp = 0;
    uint32_t fresh = 0;
    uint64_t t, t_end;
    bno055_sample s;

    setup(0, motion_angles, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    for (t = fx.clk.now_us, t_end = t + 20000 * MS; t < t_end;) {
        bno055_poll_result r;
        t += 3 * MS + 371; /* not a multiple of the output period */
        r = poll_at(t, &s);
        CHECK(r != BNO055_POLL_FAILED, "no failure on a healthy bus");
        if (r == BNO055_POLL_FRESH) {
            double tq[4], rq[4], m_true[9], m_read[9], dot = 0, n = 0, c;
            double tk = (double)fx.model.snap_sample_us * 1e-6, phi, theta, psi;
            cardan_angles a_true, a_read;
            int i;
            CHECK(fx.model.snap_has_sample, "the model served a sample");
            motion_angles(NULL, fx.model.snap_sample_us, tq);
            bno055_quat_to_double(s.q, rq);
            for (i = 0; i < 4; i++) {
                long double e = fabsl((long double)s.q[i] / 16384.0L - (long double)tq[i]);
                if (e > max_comp) {
                    max_comp = e;
                }
                CHECK(e <= comp_bound, "component %d off by %Lg > 2^-15", i, e);
                dot += rq[i] * tq[i];
                n += rq[i] * rq[i];
            }
            {
                double rot = 2.0 * acos(fmin(1.0, fabs(dot) / sqrt(n)));
                max_rot = fmax(max_rot, rot);
                CHECK(rot <= delta * (1 + 1e-9) + 1e-12, "rotation error %g > %g", rot, delta);
            }
            angles_xyz(tk, &phi, &theta, &psi);
            CHECK(cardan_matrix_from_quat(tq, m_true) == CARDAN_OK, "true matrix");
            CHECK(cardan_matrix_from_quat(rq, m_read) == CARDAN_OK, "read matrix");
            CHECK(cardan_angles_from_matrix(CARDAN_XYZ, m_true, &a_true, NULL) == CARDAN_OK &&
                      cardan_angles_from_matrix(CARDAN_XYZ, m_read, &a_read, NULL) == CARDAN_OK,
                  "angles");
            /* the true angles are the motion's (mod 2 pi): checks the chain itself */
            CHECK(fabs(wrap_pi(a_true.phi - phi)) < 1e-9 && fabs(a_true.theta - theta) < 1e-9 &&
                      fabs(wrap_pi(a_true.psi - psi)) < 1e-9,
                  "true angles reproduce the motion: %g %g %g vs %g %g %g", a_true.phi,
                  a_true.theta, a_true.psi, phi, theta, psi);
            c = cos(a_true.theta);
            max_theta = fmax(max_theta, fabs(a_read.theta - a_true.theta));
            max_pp = fmax(max_pp, fmax(fabs(wrap_pi(a_read.phi - a_true.phi)),
                                       fabs(wrap_pi(a_read.psi - a_true.psi))) *
                                      c);
            CHECK(fabs(a_read.theta - a_true.theta) <= delta * 1.001 + 1e-12, "theta error %g",
                  fabs(a_read.theta - a_true.theta));
            CHECK(fabs(wrap_pi(a_read.phi - a_true.phi)) <= sqrt(2.0) * delta * 1.001 / c &&
                      fabs(wrap_pi(a_read.psi - a_true.psi)) <= sqrt(2.0) * delta * 1.001 / c,
                  "phi/psi error beyond sqrt(2) delta / cos(theta)");
            fresh++;
        }
    }
    CHECK(fresh >= 1990 && fresh <= 2000, "20 s at 100 Hz: %u fresh samples", (unsigned)fresh);
    test_figure("Q14 component error", "max %.3Le (bound 2^-15 = %.3e), %u samples", max_comp,
                1.0 / 32768.0, (unsigned)fresh);
    test_figure("Q14 rotation error", "max %.3e rad (bound %.4e rad = %.4f deg)", max_rot, delta,
                delta * 180.0 / M_PI);
    test_figure("XYZ angle error from Q14",
                "theta max %.3e rad (bound %.3e); phi,psi max %.3e "
                "rad x cos(theta) (bound sqrt(2) x %.3e)",
                max_theta, delta, max_pp, delta);
}

/* Through the gimbal lock (theta crosses +-90 degrees): the rotation error and theta keep
 * their bounds (theta is the latitude of the first row: it moves no more than the row). */
static void motion_lock(void *user, uint64_t t_us, double q[4])
{
    double t = (double)t_us * 1e-6, m[9];
    (void)user;
    cardan_matrix_from_angles(CARDAN_XYZ, 0.8 * t, 1.75 * sin(0.9 * t), -0.6 * t, m);
    cardan_quat_from_matrix(m, q);
}

static void test_gimbal_lock_passage(void)
{
    const double delta = 2.0 * asin(0x1p-14 / (1.0 - 0x1p-14));
    double max_rot = 0, max_theta = 0, max_true_theta = 0;
    uint32_t locked = 0, fresh = 0;
    uint64_t t, t_end;
    bno055_sample s;

    setup(0, motion_lock, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    for (t = fx.clk.now_us, t_end = t + 10000 * MS; t < t_end;) {
        t += 2 * MS + 777;
        if (poll_at(t, &s) == BNO055_POLL_FRESH) {
            double tq[4], rq[4], mt[9], mr[9], dot = 0, n = 0, rot;
            cardan_angles at, ar;
            int i;
            motion_lock(NULL, fx.model.snap_sample_us, tq);
            bno055_quat_to_double(s.q, rq);
            for (i = 0; i < 4; i++) {
                dot += rq[i] * tq[i];
                n += rq[i] * rq[i];
            }
            rot = 2.0 * acos(fmin(1.0, fabs(dot) / sqrt(n)));
            max_rot = fmax(max_rot, rot);
            CHECK(rot <= delta * (1 + 1e-9) + 1e-12, "rotation error %g", rot);
            cardan_matrix_from_quat(tq, mt);
            cardan_matrix_from_quat(rq, mr);
            CHECK(cardan_angles_from_matrix(CARDAN_XYZ, mt, &at, NULL) == CARDAN_OK &&
                      cardan_angles_from_matrix(CARDAN_XYZ, mr, &ar, NULL) == CARDAN_OK,
                  "angles");
            max_theta = fmax(max_theta, fabs(ar.theta - at.theta));
            max_true_theta = fmax(max_true_theta, fabs(at.theta));
            CHECK(fabs(ar.theta - at.theta) <= delta * 1.001 + 1e-12, "theta error %g",
                  fabs(ar.theta - at.theta));
            locked += (fabs(at.theta) > M_PI / 2 - 0.02) ? 1u : 0u;
            fresh++;
        }
    }
    CHECK(max_true_theta > M_PI / 2 - 1e-3, "the motion reaches the lock (%g)", max_true_theta);
    CHECK(locked > 0 && fresh > 900, "samples near the lock: %u of %u", (unsigned)locked,
          (unsigned)fresh);
    test_figure("through the gimbal lock",
                "rotation error max %.3e rad, theta error max %.3e rad "
                "(bound %.3e), %u samples within 0.02 rad of the lock",
                max_rot, max_theta, delta, (unsigned)locked);
}

/* The model's write rules (3.3.1), page 1, and a vanish window ending in a fresh boot. */
static void test_model_write_rules(void)
{
    uint8_t b[2], reg, v = 0;
    setup(0, NULL, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    fx.model.stretch_us = 0;
    /* SYS_TRIGGER RST_SYS outside CONFIG: ignored (only OPR_MODE is writable there) */
    b[0] = BNO055_REG_SYS_TRIGGER;
    b[1] = BNO055_SYS_TRIGGER_RST_SYS_MSK;
    CHECK(hal_i2c_write(&fx.mock_i2c, 0x28, b, 2, 10000) == HAL_OK, "write RST_SYS in NDOF");
    CHECK(fx.model.sw_resets == 1 && bno055_model_mode(&fx.model) == BNO055_OPR_MODE_NDOF,
          "no reset outside CONFIG");
    /* read-only CHIP_ID */
    b[0] = BNO055_REG_CHIP_ID;
    b[1] = 0x55;
    CHECK(hal_i2c_write(&fx.mock_i2c, 0x28, b, 2, 10000) == HAL_OK, "write CHIP_ID");
    reg = BNO055_REG_CHIP_ID;
    CHECK(hal_i2c_write_read(&fx.mock_i2c, 0x28, &reg, 1, &v, 1, 10000) == HAL_OK && v == 0xA0,
          "CHIP_ID still 0xA0");
    /* page 1 reads are not page 0 registers */
    b[0] = BNO055_REG_PAGE_ID;
    b[1] = BNO055_PAGE_1;
    CHECK(hal_i2c_write(&fx.mock_i2c, 0x28, b, 2, 10000) == HAL_OK, "PAGE_ID 1");
    CHECK(hal_i2c_write_read(&fx.mock_i2c, 0x28, &reg, 1, &v, 1, 10000) == HAL_OK && v == 0,
          "page 1 is not page 0");
    b[1] = BNO055_PAGE_0;
    CHECK(hal_i2c_write(&fx.mock_i2c, 0x28, b, 2, 10000) == HAL_OK, "PAGE_ID 0");
    /* an injected NACK refuses whole transactions */
    bno055_model_fail_nack(&fx.model, 1, HAL_ERR_NACK_ADDR);
    CHECK(hal_i2c_write_read(&fx.mock_i2c, 0x28, &reg, 1, &v, 1, 10000) == HAL_ERR_NACK_ADDR,
          "NACKed");
    CHECK(hal_i2c_write_read(&fx.mock_i2c, 0x28, &reg, 1, &v, 1, 10000) == HAL_OK, "then ok");
    /* vanish, then back in CONFIG with default registers */
    bno055_model_vanish(&fx.model, fx.clk.now_us, fx.clk.now_us + 50 * MS);
    CHECK(hal_i2c_write_read(&fx.mock_i2c, 0x28, &reg, 1, &v, 1, 10000) == HAL_ERR_NACK_ADDR,
          "absent");
    hal_mock_clock_advance(&fx.clk, 50 * MS);
    reg = BNO055_REG_OPR_MODE;
    CHECK(hal_i2c_write_read(&fx.mock_i2c, 0x28, &reg, 1, &v, 1, 10000) == HAL_OK && v == 0,
          "back in CONFIG (0x%02X)", v);
    reg = BNO055_REG_SYS_STATUS;
    CHECK(hal_i2c_write_read(&fx.mock_i2c, 0x28, &reg, 1, &v, 1, 10000) == HAL_OK && v == 0,
          "SYS_STATUS idle in CONFIG");
    CHECK(fx.model.writes_ignored == 2, "two writes ignored (%u)",
          (unsigned)fx.model.writes_ignored);
}

/* The model's quantisation against hand-computed integers, and the consistent snapshot. */
static void test_model_quantisation_and_snapshot(void)
{
    /* values chosen at and around ties: v * 2^14 = 0.5, -0.5, 1.4999, -2.5, 16384 */
    double c[4] = {1.0, 0.5 / 16384.0, -2.5 / 16384.0, 1.4999 / 16384.0};
    const int16_t want[4] = {16384, 1, -3, 1};
    uint8_t reg = BNO055_REG_QUA_DATA_W_LSB, b[8] = {0};
    int i;

    setup(0, motion_const, c);
    CHECK(init_dev() == BNO055_OK, "init");
    hal_mock_clock_advance(&fx.clk, 100 * MS);
    CHECK(hal_i2c_write_read(&fx.mock_i2c, 0x28, &reg, 1, b, 8, 10000) == HAL_OK, "burst");
    for (i = 0; i < 4; i++) {
        int16_t v = (int16_t)(uint16_t)(b[2 * i] | (b[2 * i + 1] << 8));
        CHECK(v == want[i], "component %d: %d, want %d", i, v, want[i]);
    }
    /* negative values are two's complement little-endian: -3 = 0xFFFD */
    CHECK(b[4] == 0xFD && b[5] == 0xFF, "LSB first");

    /* snapshot: a burst that starts 200 us before a sample boundary and stretches 500 us
     * over it returns one sample, the one before the boundary */
    setup(0, motion_tumble, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    {
        uint64_t start = fx.model.fusion_start_us + fx.model.warmup_us;
        uint64_t tb = start + 5u * 10000u; /* the boundary of samples 4 and 5 */
        double tq[4];
        CHECK(fx.clk.now_us < tb - 200u, "before the boundary");
        hal_mock_clock_advance(&fx.clk, tb - 200 - fx.clk.now_us);
        fx.model.stretch_us = 0;
        CHECK(hal_i2c_write_read(&fx.mock_i2c, 0x28, &reg, 1, b, 2, 10000) == HAL_OK, "w only");
        /* now one burst with a 500 us stretch on its first byte */
        fx.model.stretch_us = 500;
        CHECK(hal_i2c_write_read(&fx.mock_i2c, 0x28, &reg, 1, b, 8, 10000) == HAL_OK, "burst");
        CHECK(fx.clk.now_us > tb, "the burst crossed the boundary");
        motion_tumble(NULL, tb - 10000u, tq);
        for (i = 0; i < 4; i++) {
            int16_t v = (int16_t)(uint16_t)(b[2 * i] | (b[2 * i + 1] << 8));
            long double e = fabsl((long double)v / 16384.0L - (long double)tq[i]);
            CHECK(e <= 1.0L / 32768.0L, "component %d from the earlier sample (%Lg)", i, e);
        }
    }
}

/* 100 Hz output (Table 3-14): polling at 1 kHz gives 100 fresh samples a second. */
static void test_output_rate(void)
{
    struct {
        uint8_t mode;
        uint32_t hz;
    } modes[] = {{BNO055_OPR_MODE_NDOF, 100},
                 {BNO055_OPR_MODE_IMU, 100},
                 {BNO055_OPR_MODE_M4G, 50},
                 {BNO055_OPR_MODE_COMPASS, 20}};
    size_t m;
    for (m = 0; m < sizeof(modes) / sizeof(modes[0]); m++) {
        uint32_t fresh = 0, i;
        uint64_t last_t = 0, min_dt = UINT64_MAX, t_end;
        bno055_sample s;
        setup(0, motion_tumble, NULL);
        fx.cfg.mode = modes[m].mode;
        CHECK(init_dev() == BNO055_OK, "init");
        poll_until_fresh(1 * MS, 100, &s);
        last_t = fx.model.snap_sample_us;
        for (i = 0, t_end = fx.clk.now_us + 1000 * MS; fx.clk.now_us < t_end; i++) {
            if (poll_at(fx.clk.now_us + 1 * MS, &s) == BNO055_POLL_FRESH) {
                fresh++;
                if (fx.model.snap_sample_us - last_t < min_dt) {
                    min_dt = fx.model.snap_sample_us - last_t;
                }
                last_t = fx.model.snap_sample_us;
            }
        }
        CHECK(fresh + 1 >= modes[m].hz && fresh <= modes[m].hz + 1,
              "mode 0x%02X: %u fresh samples in 1 s, want %u", modes[m].mode, (unsigned)fresh,
              (unsigned)modes[m].hz);
        CHECK(min_dt == 1000000u / modes[m].hz, "sample spacing %llu us",
              (unsigned long long)min_dt);
        CHECK(fx.dev.counters.repeated > 0, "faster polling repeats samples: not fresh");
    }
}

/* NACK mid-stream: retried, then re-initialised; output never stale. */
static void test_nack_midstream(void)
{
    bno055_sample s;
    bno055_poll_result r;
    uint32_t reinit0;
    int i;

    setup(0, motion_tumble, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    CHECK(poll_until_fresh(10 * MS, 20, &s) > 0, "fresh");
    bno055_model_fail_nack(&fx.model, 2, HAL_ERR_NACK_DATA);
    for (i = 0; i < 2; i++) {
        r = poll_at(fx.clk.now_us + 10 * MS, &s);
        CHECK(r == BNO055_POLL_FAILED, "poll %d failed", i);
        CHECK(fx.dev.last_error == BNO055_ERR_I2C_NACK_DATA, "NACK_DATA: %s",
              bno055_status_str(fx.dev.last_error));
    }
    CHECK(poll_until_fresh(10 * MS, 3, &s) > 0, "fresh again without re-init");
    CHECK(fx.dev.counters.reinits == 0, "within read_retries: no re-init");

    /* a scripted bus error in the middle of the burst */
    CHECK(hal_mock_i2c_fail(&fx.bus, 0, HAL_ERR_BUS, 4) == HAL_OK, "script");
    r = poll_at(fx.clk.now_us + 10 * MS, &s);
    CHECK(r == BNO055_POLL_FAILED && fx.dev.last_error == BNO055_ERR_I2C_BUS, "bus error");
    CHECK(poll_until_fresh(10 * MS, 3, &s) > 0, "fresh after the bus error");

    /* more than read_retries in a row: re-initialisation */
    reinit0 = fx.dev.counters.reinits;
    bno055_model_fail_nack(&fx.model, fx.cfg.read_retries + 1u, HAL_ERR_NACK_ADDR);
    for (i = 0; i <= fx.cfg.read_retries; i++) {
        r = poll_at(fx.clk.now_us + 10 * MS, &s);
        CHECK(r == BNO055_POLL_FAILED, "failed %d", i);
    }
    CHECK(fx.dev.state == BNO055_STATE_RECOVERING, "recovering after the retries");
    CHECK(poll_until_fresh(10 * MS, 200, &s) > 0, "recovers");
    CHECK(fx.dev.counters.reinits == reinit0 + 1 && fx.dev.counters.reinit_ok >= 1,
          "re-initialised once");
}

/* Clock stretching beyond the I2C timeout: BNO055_ERR_I2C_TIMEOUT, bounded time, recovery. */
static void test_timeout_stretch(void)
{
    bno055_sample s;
    uint64_t t;
    bno055_status st;

    setup(0, motion_tumble, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    CHECK(poll_until_fresh(10 * MS, 20, &s) > 0, "fresh");
    fx.model.stretch_us = 2 * fx.cfg.i2c_timeout_us;
    t = fx.clk.now_us + 10 * MS;
    CHECK(poll_at(t, &s) == BNO055_POLL_FAILED, "failed");
    CHECK(fx.dev.last_error == BNO055_ERR_I2C_TIMEOUT && fx.dev.last_hal == HAL_ERR_TIMEOUT,
          "timeout: %s", bno055_status_str(fx.dev.last_error));
    CHECK(fx.clk.now_us - t == fx.cfg.i2c_timeout_us, "one poll costs one timeout: %llu us",
          (unsigned long long)(fx.clk.now_us - t));
    fx.model.stretch_us = 500;
    CHECK(poll_until_fresh(10 * MS, 200, &s) > 0, "recovers");

    /* init itself against a stretching chip fails with the timeout code */
    setup(0, motion_tumble, NULL);
    fx.model.stretch_us = 20 * MS;
    fx.cfg.boot_polls = 60;
    st = init_dev();
    CHECK(st == BNO055_ERR_I2C_TIMEOUT, "init: %s", bno055_status_str(st));
}

/*
 * The MCU images start the watchdog (MCU_WATCHDOG_US) before the node's first init, which
 * blocks: it must end before the watchdog fires whatever the chip does, or a hung sensor
 * would reset the node forever and no STATUS would ever report it.  Exhaustively: the chip
 * stops answering (every transfer times out) from each transfer of a successful init on; the
 * init ends with the timeout error each time.  With the reset line (the images'
 * configuration) the worst case is the power-on reset time (650 ms, Table 0-2) plus boot_polls
 * timed-out CHIP_ID polls (50 x (10 + 10) ms); without it (the Linux daemon's default, which
 * has no watchdog) the SYS_TRIGGER reset's waits come on top, over 2 s: printed, not bound.
 */
static void test_blocking_init_within_watchdog(void)
{
    for (int line = 1; line >= 0; line--) {
        setup(line, motion_tumble, NULL);
        uint64_t t0 = fx.clk.now_us;
        CHECK(init_dev() == BNO055_OK, "reset line %d: init", line);
        const size_t n_ok = fx.tr.n;
        uint64_t worst = fx.clk.now_us - t0;
        const uint64_t ok_us = worst;
        size_t worst_k = n_ok;
        for (size_t k = 0; k < n_ok; k++) {
            setup(line, motion_tumble, NULL);
            fx.tr.stall_from = k;
            t0 = fx.clk.now_us;
            const bno055_status st = init_dev();
            const uint64_t el = fx.clk.now_us - t0;
            CHECK(st == BNO055_ERR_I2C_TIMEOUT, "reset line %d, stall from transfer %zu: %s", line,
                  k, bno055_status_str(st));
            if (el > worst) {
                worst = el;
                worst_k = k;
            }
        }
        CHECK(worst >= (650u + 50u * 10u) * MS,
              "reset line %d: worst case %llu us implausibly short", line,
              (unsigned long long)worst);
        if (line) {
            /* the board's bring-up before node_init takes a few ms: keep 100 ms of margin */
            CHECK(worst + 100u * MS < MCU_WATCHDOG_US,
                  "the images' first init can block %llu us (stall from transfer %zu), the "
                  "watchdog fires after %u us",
                  (unsigned long long)worst, worst_k, (unsigned)MCU_WATCHDOG_US);
        }
        test_figure(line ? "first init, reset line (the MCU images; watchdog 2000 ms)"
                         : "first init, SYS_TRIGGER reset (Linux default, no watchdog)",
                    "%.1f ms when the chip answers, at most %.1f ms when it stops answering at "
                    "any of its %zu transfers",
                    (double)ok_us / 1000.0, (double)worst / 1000.0, n_ok);
    }
}

/* The sensor resets mid-stream: detected (NACK, then CONFIG mode) and re-initialised. */
static void test_sensor_reset_midstream(void)
{
    bno055_sample s;
    uint32_t resets0;

    /* a power-on reset: 650 ms of NACK, then CONFIG */
    setup(0, motion_tumble, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    CHECK(poll_until_fresh(10 * MS, 20, &s) > 0, "fresh");
    bno055_model_power_on(&fx.model);
    CHECK(poll_at(fx.clk.now_us + 10 * MS, &s) == BNO055_POLL_FAILED, "failed after reset");
    CHECK(poll_until_fresh(10 * MS, 500, &s) > 0, "recovers");
    CHECK(fx.dev.counters.reinit_ok >= 1, "re-initialised");
    CHECK(bno055_model_mode(&fx.model) == BNO055_OPR_MODE_NDOF, "NDOF again");

    /* a reset the driver does not see as NACKs: the chip is back in CONFIG at once */
    setup(0, motion_tumble, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    CHECK(poll_until_fresh(10 * MS, 20, &s) > 0, "fresh");
    resets0 = fx.dev.counters.resets_detected;
    bno055_model_vanish(&fx.model, fx.clk.now_us + 1 * MS, fx.clk.now_us + 2 * MS);
    CHECK(poll_at(fx.clk.now_us + 10 * MS, &s) == BNO055_POLL_FAILED, "zero quaternion + CONFIG");
    CHECK(fx.dev.counters.resets_detected == resets0 + 1, "reset detected from OPR_MODE");
    CHECK(fx.dev.counters.zero_samples >= 1, "the zero quaternion was not fresh");
    CHECK(fx.dev.state == BNO055_STATE_RECOVERING, "recovering");
    CHECK(poll_until_fresh(10 * MS, 200, &s) > 0, "recovers");
    CHECK(bno055_model_mode(&fx.model) == BNO055_OPR_MODE_NDOF, "NDOF again");
}

/* Unchanged output.  At rest (the fusion holds its output, SYS_STATUS fusion running): not
 * fresh for two output periods (polls may be faster than the output), then the same
 * orientation fresh at every poll, stamped with the read time.  With the fusion stopped
 * (SYS_STATUS running without fusion): never fresh.  stuck_reinit_us re-initialises either. */
static void test_stuck_quaternion(void)
{
    bno055_sample s, first;
    uint32_t fresh0, i, fresh_while_stuck = 0, not_ready = 0;
    const uint64_t period = bno055_mode_period_us(BNO055_OPR_MODE_NDOF);

    setup(0, motion_tumble, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    CHECK(poll_until_fresh(10 * MS, 20, &s) > 0, "fresh");
    bno055_model_set_stuck(&fx.model, 1);
    poll_at(fx.clk.now_us + 10 * MS, &s); /* the held sample may be new once */
    const uint64_t t_hold = fx.clk.now_us;
    int same = 1, stamped = 1;
    uint64_t t_prev = 0;
    for (i = 0; i < 100; i++) {
        bno055_poll_result r = poll_at(fx.clk.now_us + 10 * MS, &s);
        if (r == BNO055_POLL_FRESH) {
            if (fresh_while_stuck == 0) {
                first = s;
            }
            same &= memcmp(s.q, first.q, sizeof(s.q)) == 0;
            stamped &= s.t_us > t_prev && s.t_us <= fx.clk.now_us;
            t_prev = s.t_us;
            fresh_while_stuck++;
        } else {
            CHECK(r == BNO055_POLL_NOT_READY && fx.clk.now_us - t_hold <= 2 * period + 10 * MS,
                  "at rest: %d at %llu us", (int)r, (unsigned long long)(fx.clk.now_us - t_hold));
            not_ready++;
        }
    }
    CHECK(not_ready <= 2 && fresh_while_stuck >= 98 && fx.dev.counters.still >= 98,
          "at rest: %u not ready, %u fresh, still %u", not_ready, fresh_while_stuck,
          fx.dev.counters.still);
    CHECK(same && stamped, "at rest: the held orientation, read-time stamps");
    CHECK(fx.dev.state == BNO055_STATE_RUNNING, "no re-init at rest");
    bno055_model_set_stuck(&fx.model, 0);
    CHECK(poll_until_fresh(10 * MS, 3, &s) > 0, "fresh when it moves again");

    /* the boundary, polled at 5 ms (200 Hz, twice the output rate): the repeats up to two
     * output periods (20 ms) after the last change are not fresh, the first one after is */
    {
        uint64_t t_change = 0;
        uint32_t nr = 0;
        bno055_model_set_stuck(&fx.model, 1);
        for (i = 0; i < 40; i++) {
            const uint32_t rep = fx.dev.counters.repeated;
            const bno055_poll_result r = poll_at(fx.clk.now_us + 5 * MS, &s);
            if (fx.dev.counters.repeated == rep) {
                t_change = fx.clk.now_us; /* this read changed: the hold starts here */
                nr = 0;
            } else if (r == BNO055_POLL_NOT_READY) {
                nr++;
            } else {
                break;
            }
        }
        /* (times after each poll: the reads' bus time moves them by a few 100 us) */
        CHECK(nr >= 3 && fx.clk.now_us - t_change > 20 * MS && fx.clk.now_us - t_change <= 26 * MS,
              "at rest, 200 Hz: %u repeats not fresh, fresh %llu us after the last change", nr,
              (unsigned long long)(fx.clk.now_us - t_change));
        bno055_model_set_stuck(&fx.model, 0);
        CHECK(poll_until_fresh(10 * MS, 3, &s) > 0, "fresh when it moves again");
    }

    /* the fusion stopped: never fresh */
    bno055_model_set_stuck(&fx.model, 2);
    poll_at(fx.clk.now_us + 10 * MS, &s);
    fresh0 = fx.dev.counters.fresh;
    fresh_while_stuck = 0;
    for (i = 0; i < 100; i++) {
        bno055_poll_result r = poll_at(fx.clk.now_us + 10 * MS, &s);
        CHECK(r == BNO055_POLL_NOT_READY, "fusion stopped: not ready (%d)", (int)r);
        fresh_while_stuck += r == BNO055_POLL_FRESH ? 1u : 0u;
    }
    CHECK(fresh_while_stuck == 0 && fx.dev.counters.fresh == fresh0, "never fresh, fusion stopped");
    CHECK(fx.dev.counters.repeated >= 100, "repeats counted");
    bno055_model_set_stuck(&fx.model, 0);
    CHECK(poll_until_fresh(10 * MS, 3, &s) > 0, "fresh when it moves again");

    /* with stuck_reinit_us the driver re-initialises a frozen chip, at rest or not */
    for (uint8_t mode = 1; mode <= 2; mode++) {
        setup(0, motion_tumble, NULL);
        fx.cfg.stuck_reinit_us = 200 * MS;
        CHECK(init_dev() == BNO055_OK, "init");
        CHECK(poll_until_fresh(10 * MS, 20, &s) > 0, "fresh");
        bno055_model_set_stuck(&fx.model, mode);
        for (i = 0; i < 40 && fx.dev.state == BNO055_STATE_RUNNING; i++) {
            poll_at(fx.clk.now_us + 10 * MS, &s);
        }
        CHECK(fx.dev.state == BNO055_STATE_RECOVERING, "re-init scheduled after 200 ms stuck");
        CHECK(i >= 20, "not before 200 ms (%u polls)", (unsigned)i);
        bno055_model_set_stuck(&fx.model, 0);
        CHECK(poll_until_fresh(10 * MS, 200, &s) > 0, "recovers");
    }
}

/* An all-zero quaternion window: not fresh; fresh again afterwards. */
static void test_zero_quaternion(void)
{
    bno055_sample s;
    uint32_t i;
    uint64_t from;

    setup(0, motion_tumble, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    /* right after init the fusion warms up: zero quaternions, not fresh */
    CHECK(poll_at(fx.clk.now_us + 1 * MS, &s) == BNO055_POLL_NOT_READY, "warm-up: not ready");
    CHECK(fx.dev.counters.zero_samples == 1, "zero counted");
    CHECK(poll_until_fresh(10 * MS, 20, &s) > 0, "fresh");
    from = fx.clk.now_us + 5 * MS;
    bno055_model_zero_window(&fx.model, from, from + 100 * MS);
    for (i = 0; i < 10; i++) {
        bno055_poll_result r = poll_at(from + i * 10 * MS + 1 * MS, &s);
        CHECK(r == BNO055_POLL_NOT_READY, "zero window: not ready (%d)", (int)r);
    }
    CHECK(fx.dev.counters.zero_samples >= 11, "zeros counted");
    CHECK(fx.dev.state == BNO055_STATE_RUNNING, "a healthy chip is not re-initialised");
    CHECK(poll_until_fresh(10 * MS, 3, &s) > 0, "fresh after the window");
}

/* A quaternion far from unit norm (|q|^2 off 1 by more than 1/8: a corrupted read, not a
 * fusion output): never fresh, counted; in a band of +-1/16 it is fresh. */
static double norm_scale;
static void motion_scaled(void *user, uint64_t t_us, double q[4])
{
    motion_tumble(user, t_us, q);
    for (int i = 0; i < 4; i++) {
        q[i] *= norm_scale;
    }
}

static void test_off_norm_quaternion(void)
{
    static const struct {
        double n2; /* |q|^2 */
        int fresh;
    } cases[] = {{0.5, 0}, {0.86, 0}, {0.94, 1}, {1.06, 1}, {1.15, 0}, {1.5, 0}};
    for (size_t k = 0; k < sizeof(cases) / sizeof(cases[0]); k++) {
        bno055_sample s;
        norm_scale = sqrt(cases[k].n2);
        setup(0, motion_scaled, NULL);
        CHECK(init_dev() == BNO055_OK, "init");
        uint32_t fresh = 0;
        for (int i = 0; i < 30; i++) {
            fresh += poll_at(fx.clk.now_us + 10 * MS, &s) == BNO055_POLL_FRESH;
        }
        if (cases[k].fresh) {
            CHECK(fresh >= 25 && fx.dev.counters.bad_norm == 0, "|q|^2 %.2f: %u fresh, bad %u",
                  cases[k].n2, fresh, fx.dev.counters.bad_norm);
        } else {
            CHECK(fresh == 0 && fx.dev.counters.bad_norm >= 25, "|q|^2 %.2f: %u fresh, bad %u",
                  cases[k].n2, fresh, fx.dev.counters.bad_norm);
        }
    }
}

/* SYS_ERR set: decoded, output failed, re-initialisation until it clears. */
static void test_sys_err(void)
{
    bno055_sample s;
    bno055_info info;
    uint32_t i;

    setup(0, motion_tumble, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    CHECK(poll_until_fresh(10 * MS, 20, &s) > 0, "fresh");
    bno055_model_set_sys_err(&fx.model, BNO055_SYS_ERR_FUSION_CONFIG);
    CHECK(bno055_read_info(&fx.dev, &info) == BNO055_OK, "read info");
    CHECK(info.sys_status == 1 && info.sys_err == 9, "SYS_STATUS 1, SYS_ERR 9 (%u, %u)",
          info.sys_status, info.sys_err);
    CHECK(strcmp(bno055_sys_err_str(info.sys_err), "fusion algorithm configuration error") == 0,
          "decoded: %s", bno055_sys_err_str(info.sys_err));
    CHECK(strcmp(bno055_sys_status_str(info.sys_status), "system error") == 0, "status name");
    for (i = 0; i < fx.cfg.status_period && fx.dev.state == BNO055_STATE_RUNNING; i++) {
        poll_at(fx.clk.now_us + 10 * MS, &s);
    }
    CHECK(fx.dev.state == BNO055_STATE_RECOVERING, "detected within one status period");
    CHECK(fx.dev.last_error == BNO055_ERR_SYS_ERROR, "%s", bno055_status_str(fx.dev.last_error));
    CHECK(fx.dev.counters.sys_errors == 1, "counted");
    CHECK(bno055_reinit(&fx.dev) == BNO055_ERR_SYS_ERROR, "re-init reports it while set");
    bno055_model_set_sys_err(&fx.model, 0);
    CHECK(poll_until_fresh(10 * MS, 300, &s) > 0, "recovers when cleared");
}

/* CALIB_STAT decoding (4.3.54: SYS 7:6, GYR 5:4, ACC 3:2, MAG 1:0). */
static void test_calibration_status(void)
{
    bno055_calib c = bno055_calib_decode(0xE4); /* 11 10 01 00 */
    bno055_sample s;
    CHECK(c.sys == 3 && c.gyro == 2 && c.accel == 1 && c.mag == 0, "decode 0xE4");
    c = bno055_calib_decode(0x1B); /* 00 01 10 11 */
    CHECK(c.sys == 0 && c.gyro == 1 && c.accel == 2 && c.mag == 3, "decode 0x1B");
    setup(0, motion_tumble, NULL);
    fx.model.calib_stat = 0x6C; /* 01 10 11 00 */
    CHECK(init_dev() == BNO055_OK, "init");
    CHECK(fx.dev.info.calib.sys == 1 && fx.dev.info.calib.gyro == 2 &&
              fx.dev.info.calib.accel == 3 && fx.dev.info.calib.mag == 0,
          "read at init");
    CHECK(poll_until_fresh(10 * MS, 20, &s) > 0 && s.calib.gyro == 2, "in the sample");
}

/* The countdown injector fails every HAL call of init in turn (I2C, GPIO, clock). */
static void run_injector(int with_gpio, uint32_t repeat, uint32_t *calls_out, uint32_t *errs)
{
    uint32_t delay;
    *errs = 0;
    for (delay = 0; delay < 100000u; delay++) {
        hal_fault f;
        hal_fault_i2c wi;
        hal_fault_gpio wg;
        hal_fault_clock wc;
        hal_i2c i2c;
        hal_gpio gpio;
        hal_clock clock;
        bno055_status st;
        uint64_t t0;
        setup(with_gpio, motion_tumble, NULL);
        hal_fault_init(&f);
        hal_fault_arm(&f, delay, repeat, HAL_ERR_IO);
        hal_fault_wrap_i2c(&wi, &fx.i2c, &f, &i2c);
        hal_fault_wrap_gpio(&wg, &fx.gpio, &f, &gpio);
        hal_fault_wrap_clock(&wc, &fx.clock, &f, &clock);
        t0 = fx.clk.now_us;
        st = bno055_init(&fx.dev, &fx.cfg, &i2c, &gpio, &clock);
        CHECK(fx.clk.now_us - t0 < 3000u * MS, "delay %u: bounded time", (unsigned)delay);
        if (f.injected == 0) {
            CHECK(st == BNO055_OK, "no injection: init succeeds (%s)", bno055_status_str(st));
            *calls_out = f.calls;
            return;
        }
        if (repeat == UINT32_MAX) {
            CHECK(st != BNO055_OK, "delay %u: an injected failure is reported", (unsigned)delay);
            CHECK(st == BNO055_ERR_I2C_IO || st == BNO055_ERR_GPIO || st == BNO055_ERR_CLOCK,
                  "delay %u: the interface's code, got %s", (unsigned)delay, bno055_status_str(st));
            CHECK(fx.dev.last_hal == HAL_ERR_IO, "HAL code kept");
            CHECK(fx.dev.state == BNO055_STATE_RECOVERING, "recovering");
        } else if (st == BNO055_OK) {
            /* the single failure was absorbed by a retry: then the chip really is configured */
            CHECK(bno055_model_mode(&fx.model) == BNO055_OPR_MODE_NDOF &&
                      fx.model.dev.regs[BNO055_REG_AXIS_MAP_CONFIG] == 0x24 &&
                      fx.model.dev.regs[BNO055_REG_UNIT_SEL] == 0x00,
                  "delay %u: success only with the chip configured", (unsigned)delay);
        } else {
            (*errs)++;
        }
    }
    CHECK(0, "init never completed without injection");
}

static void test_fault_injector_init(void)
{
    uint32_t calls = 0, errs = 0;
    run_injector(0, UINT32_MAX, &calls, &errs);
    test_figure("HAL calls of init, SYS_TRIGGER path (each failed in turn)", "%u", (unsigned)calls);
    run_injector(1, UINT32_MAX, &calls, &errs);
    test_figure("HAL calls of init, reset line path (each failed in turn)", "%u", (unsigned)calls);
    run_injector(0, 1, &calls, &errs);
    test_figure("single failures not absorbed by a retry (SYS_TRIGGER path)", "%u of %u",
                (unsigned)errs, (unsigned)calls);
    run_injector(1, 1, &calls, &errs);
}

/* Poll under the injector: every failure is FAILED, never FRESH with stale data. */
static void test_fault_injector_poll(void)
{
    uint32_t delay, fresh_ok = 0;
    for (delay = 0; delay < 4; delay++) {
        hal_fault f;
        hal_fault_i2c wi;
        hal_i2c i2c;
        bno055_sample s;
        int i;
        setup(0, motion_tumble, NULL);
        hal_fault_init(&f);
        hal_fault_wrap_i2c(&wi, &fx.i2c, &f, &i2c);
        CHECK(bno055_init(&fx.dev, &fx.cfg, &i2c, NULL, &fx.clock) == BNO055_OK, "init");
        CHECK(poll_until_fresh(10 * MS, 20, &s) > 0, "fresh");
        hal_fault_arm(&f, delay, 1, HAL_ERR_IO);
        for (i = 0; i < 5; i++) {
            uint32_t inj = f.injected;
            bno055_poll_result r = poll_at(fx.clk.now_us + 10 * MS, &s);
            if (f.injected != inj) {
                CHECK(r == BNO055_POLL_FAILED, "delay %u poll %d: injected -> failed",
                      (unsigned)delay, i);
            } else if (r == BNO055_POLL_FRESH) {
                fresh_ok++;
            }
        }
    }
    CHECK(fresh_ok > 0, "fresh samples around the failures");
}

/* A plain register-map chip (no model) with one misbehaving register, for the verify paths. */
typedef struct bad_chip {
    uint8_t ignore_reg; /* writes to this register are dropped */
} bad_chip;

static hal_status bad_hook(void *user, hal_mock_i2c_dev *dev, hal_mock_i2c_dir dir, uint8_t reg,
                           uint8_t *value, uint32_t *stretch_us)
{
    const bad_chip *b = (const bad_chip *)user;
    (void)stretch_us;
    if (dir == HAL_MOCK_I2C_WRITE && reg == b->ignore_reg) {
        *value = dev->regs[reg];
    }
    return HAL_OK;
}

static bno055_status init_bad_chip(uint8_t ignore_reg, hal_mock_i2c_dev *d, bad_chip *b)
{
    CHECK(hal_mock_i2c_dev_init(d, 0x29) == HAL_OK, "dev");
    d->regs[BNO055_REG_CHIP_ID] = BNO055_CHIP_ID_VALUE;
    d->regs[BNO055_REG_AXIS_MAP_CONFIG] = 0x24;
    b->ignore_reg = ignore_reg;
    hal_mock_i2c_dev_set_hook(d, bad_hook, b);
    CHECK(hal_mock_i2c_add(&fx.bus, d) == HAL_OK, "add");
    fx.cfg.addr7 = 0x29;
    return init_dev();
}

/* Configuration that does not read back: BNO055_ERR_VERIFY; a mode that does not: _MODE. */
static void test_verify_and_mode_errors(void)
{
    hal_mock_i2c_dev d;
    bad_chip b;
    bno055_status st;

    setup(0, NULL, NULL);
    fx.cfg.unit_sel = 0x01;
    st = init_bad_chip(BNO055_REG_UNIT_SEL, &d, &b);
    CHECK(st == BNO055_ERR_VERIFY, "UNIT_SEL not taken: %s", bno055_status_str(st));
    CHECK(fx.dev.state == BNO055_STATE_RECOVERING, "recovering");

    setup(0, NULL, NULL);
    fx.cfg.axis_map_sign = 0x04;
    st = init_bad_chip(BNO055_REG_AXIS_MAP_SIGN, &d, &b);
    CHECK(st == BNO055_ERR_VERIFY, "AXIS_MAP_SIGN not taken: %s", bno055_status_str(st));

    setup(0, NULL, NULL);
    st = init_bad_chip(BNO055_REG_OPR_MODE, &d, &b);
    CHECK(st == BNO055_ERR_MODE, "OPR_MODE stays CONFIG: %s", bno055_status_str(st));

    /* the plain map takes everything: init succeeds (the paths above are the hook's doing) */
    setup(0, NULL, NULL);
    st = init_bad_chip(0xFF, &d, &b);
    CHECK(st == BNO055_OK, "plain map: %s", bno055_status_str(st));
    CHECK(d.regs[BNO055_REG_OPR_MODE] == BNO055_OPR_MODE_NDOF &&
              d.regs[BNO055_REG_PWR_MODE] == BNO055_PWR_MODE_NORMAL &&
              d.regs[BNO055_REG_PAGE_ID] == 0 && d.regs[BNO055_REG_SYS_TRIGGER] == 0x20,
          "registers written");
}

/* ext_crystal: SYS_TRIGGER CLK_SEL written in CONFIG mode (4.3.63). */
static void test_external_crystal(void)
{
    long i;
    setup(0, motion_tumble, NULL);
    fx.cfg.ext_crystal = 1;
    CHECK(init_dev() == BNO055_OK, "init");
    i = find_write(0, BNO055_REG_SYS_TRIGGER, BNO055_SYS_TRIGGER_CLK_SEL_MSK);
    CHECK(i >= 0, "CLK_SEL written");
    CHECK(fx.model.dev.regs[BNO055_REG_SYS_TRIGGER] == 0x80, "taken in CONFIG mode");
    CHECK(fx.model.writes_ignored == 0, "nothing ignored");
}

/* Every HAL I2C error reaches the caller as its own driver code (and the HAL code is kept). */
static void test_hal_error_mapping(void)
{
    static const struct {
        hal_status hal;
        bno055_status drv;
    } map[] = {
        {HAL_ERR_NACK_ADDR, BNO055_ERR_I2C_NACK_ADDR},
        {HAL_ERR_NACK_DATA, BNO055_ERR_I2C_NACK_DATA},
        {HAL_ERR_TIMEOUT, BNO055_ERR_I2C_TIMEOUT},
        {HAL_ERR_BUS, BNO055_ERR_I2C_BUS},
        {HAL_ERR_NO_DEVICE, BNO055_ERR_I2C_NO_DEVICE},
        {HAL_ERR_IO, BNO055_ERR_I2C_IO},
        {HAL_ERR_UNSUPPORTED, BNO055_ERR_I2C_UNSUPPORTED},
        {HAL_ERR_FULL, BNO055_ERR_I2C_OTHER},
    };
    size_t i, j;
    bno055_sample s;
    setup(0, motion_tumble, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    for (i = 0; i < sizeof(map) / sizeof(map[0]); i++) {
        int16_t q[4];
        CHECK(poll_until_fresh(10 * MS, 3, &s) > 0, "fresh before %zu", i);
        CHECK(hal_mock_i2c_fail(&fx.bus, 0, map[i].hal, 1) == HAL_OK, "script");
        CHECK(bno055_read_quat(&fx.dev, q) == map[i].drv, "%s -> %s, got %s",
              hal_status_str(map[i].hal), bno055_status_str(map[i].drv),
              bno055_status_str(fx.dev.last_error));
        CHECK(fx.dev.last_hal == map[i].hal, "HAL code kept");
        for (j = 0; j < i; j++) {
            CHECK(map[j].drv != map[i].drv || map[i].drv == BNO055_ERR_I2C_OTHER, "distinct codes");
        }
    }
}

/* Init of a chip that is already running (past its start-up time): the datasheet waits only. */
static void test_init_time_chip_running(void)
{
    bno055_status st;
    setup(0, motion_tumble, NULL);
    hal_mock_clock_advance(&fx.clk, 1000 * MS);
    st = init_dev();
    CHECK(st == BNO055_OK, "init: %s", bno055_status_str(st));
    CHECK(fx.dev.init_duration_us >=
              (BNO055_SWITCH_TO_CONFIG_MS + BNO055_POR_TIME_MS + BNO055_SWITCH_FROM_CONFIG_MS) * MS,
          "19 + 650 + 7 ms at least");
    test_figure("init time, SYS_TRIGGER reset, chip running (virtual clock)",
                "%.1f ms (19 + 650 + 7 ms of datasheet waits, %zu transfers of 500 us stretch)",
                (double)fx.dev.init_duration_us / 1000.0, fx.tr.n);
}

static void test_arguments_and_names(void)
{
    bno055_config c = bno055_config_default;
    bno055_sample s;
    int16_t q[4];
    bno055_info info;
    float qf[4];
    const int16_t qi[4] = {16384, -8192, 1, -16384};
    setup(0, NULL, NULL);
    CHECK(bno055_init(NULL, &c, &fx.i2c, NULL, &fx.clock) == BNO055_ERR_ARG, "NULL dev");
    CHECK(bno055_init(&fx.dev, NULL, &fx.i2c, NULL, &fx.clock) == BNO055_ERR_ARG, "NULL cfg");
    CHECK(bno055_init(&fx.dev, &c, NULL, NULL, &fx.clock) == BNO055_ERR_ARG, "NULL i2c");
    CHECK(bno055_init(&fx.dev, &c, &fx.i2c, NULL, NULL) == BNO055_ERR_ARG, "NULL clock");
    c.mode = BNO055_OPR_MODE_AMG;
    CHECK(bno055_init(&fx.dev, &c, &fx.i2c, NULL, &fx.clock) == BNO055_ERR_ARG, "non-fusion");
    c = bno055_config_default;
    c.use_reset_line = 1;
    CHECK(bno055_init(&fx.dev, &c, &fx.i2c, NULL, &fx.clock) == BNO055_ERR_ARG, "line, no gpio");
    c = bno055_config_default;
    c.boot_polls = 0;
    CHECK(bno055_init(&fx.dev, &c, &fx.i2c, NULL, &fx.clock) == BNO055_ERR_ARG, "0 polls");
    CHECK(fx.tr.n == 0, "no I/O on bad arguments");
    CHECK(fx.dev.state == BNO055_STATE_UNBOUND, "unbound");
    CHECK(bno055_poll(&fx.dev, &s) == BNO055_POLL_FAILED && fx.dev.last_error == BNO055_ERR_STATE,
          "poll unbound");
    CHECK(bno055_poll(NULL, &s) == BNO055_POLL_FAILED, "poll NULL");
    CHECK(bno055_read_quat(&fx.dev, q) == BNO055_ERR_STATE, "read unbound");
    CHECK(bno055_read_info(&fx.dev, &info) == BNO055_ERR_STATE, "info unbound");
    CHECK(bno055_reinit(&fx.dev) == BNO055_ERR_STATE, "reinit unbound");
    CHECK(bno055_set_mode(&fx.dev, 0x0C) == BNO055_ERR_STATE, "mode unbound");
    CHECK(bno055_read_quat(NULL, q) == BNO055_ERR_ARG && bno055_reinit(NULL) == BNO055_ERR_ARG,
          "NULL");
    bno055_quat_to_float(qi, qf);
    CHECK(qf[0] == 1.0f && qf[1] == -0.5f && qf[2] == 0x1p-14f && qf[3] == -1.0f, "to float");
    CHECK(strcmp(bno055_status_str(BNO055_ERR_I2C_TIMEOUT), "BNO055_ERR_I2C_TIMEOUT") == 0 &&
              strcmp(bno055_status_str((bno055_status)-99), "BNO055_ERR_?") == 0,
          "status names");
    CHECK(strcmp(bno055_sys_status_str(5), "fusion running") == 0 &&
              strcmp(bno055_sys_status_str(7), "unknown") == 0 &&
              strcmp(bno055_sys_err_str(0), "no error") == 0 &&
              strcmp(bno055_sys_err_str(10), "sensor configuration error") == 0 &&
              strcmp(bno055_sys_err_str(11), "unknown") == 0,
          "SYS_STATUS / SYS_ERR names");
    CHECK(bno055_mode_period_us(BNO055_OPR_MODE_NDOF) == 10000 &&
              bno055_mode_period_us(BNO055_OPR_MODE_COMPASS) == 50000 &&
              bno055_mode_period_us(BNO055_OPR_MODE_M4G) == 20000 &&
              bno055_mode_period_us(BNO055_OPR_MODE_CONFIG) == 0,
          "Table 3-14 periods");
}

/* Datasheet facts of the register map header (independent literal values). */
static void test_register_facts(void)
{
    CHECK(BNO055_REG_CHIP_ID == 0x00 && BNO055_CHIP_ID_VALUE == 0xA0, "CHIP_ID");
    CHECK(BNO055_REG_PAGE_ID == 0x07, "PAGE_ID");
    CHECK(BNO055_REG_QUA_DATA_W_LSB == 0x20 && BNO055_REG_QUA_DATA_Z_MSB == 0x27, "QUA_Data");
    CHECK(BNO055_REG_CALIB_STAT == 0x35 && BNO055_REG_SYS_STATUS == 0x39 &&
              BNO055_REG_SYS_ERR == 0x3A && BNO055_REG_UNIT_SEL == 0x3B &&
              BNO055_REG_OPR_MODE == 0x3D && BNO055_REG_PWR_MODE == 0x3E &&
              BNO055_REG_SYS_TRIGGER == 0x3F,
          "status/config registers");
    CHECK(BNO055_OPR_MODE_CONFIG == 0x00 && BNO055_OPR_MODE_IMU == 0x08 &&
              BNO055_OPR_MODE_NDOF == 0x0C,
          "modes");
    CHECK(BNO055_SYS_TRIGGER_RST_SYS_MSK == 0x20 && BNO055_SYS_TRIGGER_RST_INT_MSK == 0x40 &&
              BNO055_SYS_TRIGGER_CLK_SEL_MSK == 0x80,
          "SYS_TRIGGER bits");
    CHECK(BNO055_SWITCH_FROM_CONFIG_MS == 7 && BNO055_SWITCH_TO_CONFIG_MS == 19 &&
              BNO055_POR_TIME_MS == 650,
          "delays");
    CHECK(BNO055_QUA_ONE_LSB == 16384, "2^14");
}

/* ---- the non-blocking init sequence (bno055_init_start / bno055_init_step) ---- */

typedef struct step_stats {
    uint32_t calls;      /* bno055_init_step calls that ran a step */
    uint32_t early_ok;   /* calls before the deadline that made no transfer */
    uint64_t max_call;   /* longest virtual time one call took, us */
    uint64_t max_xfer;   /* longest transfer, us */
    uint32_t multi_xfer; /* calls with more than one transfer */
    uint32_t slept;      /* calls that took longer than their transfer */
} step_stats;

/* Steps the sequence to its end: before each due step one call at due - 1 (must do nothing),
 * then the clock is advanced to the deadline and the step runs.  Returns the last result. */
static bno055_init_result step_to_end(step_stats *ss, uint32_t max_calls)
{
    bno055_init_result r = BNO055_INIT_IN_PROGRESS;
    memset(ss, 0, sizeof(*ss));
    while (r == BNO055_INIT_IN_PROGRESS && ss->calls < max_calls) {
        size_t n0;
        uint64_t t0, xfer = 0;
        if (fx.dev.init_due_us > fx.clk.now_us) {
            n0 = fx.tr.n;
            t0 = fx.clk.now_us;
            r = bno055_init_step(&fx.dev, fx.dev.init_due_us - 1u);
            if (r == BNO055_INIT_IN_PROGRESS && fx.tr.n == n0 && fx.clk.now_us == t0) {
                ss->early_ok++;
            }
            hal_mock_clock_advance(&fx.clk, fx.dev.init_due_us - fx.clk.now_us);
        }
        n0 = fx.tr.n;
        t0 = fx.clk.now_us;
        r = bno055_init_step(&fx.dev, fx.clk.now_us);
        ss->calls++;
        if (fx.tr.n > n0 + 1u) {
            ss->multi_xfer++;
        }
        if (fx.tr.n > n0) {
            xfer = fx.tr.e[fx.tr.n - 1].t1 - fx.tr.e[fx.tr.n - 1].t0;
        }
        ss->max_xfer = xfer > ss->max_xfer ? xfer : ss->max_xfer;
        if (fx.clk.now_us - t0 > xfer) {
            ss->slept++;
        }
        ss->max_call = fx.clk.now_us - t0 > ss->max_call ? fx.clk.now_us - t0 : ss->max_call;
    }
    return r;
}

/* Index of the first transfer from `from` writing val to reg (SIZE_MAX if none). */
static size_t sm_find_write(size_t from, uint8_t reg, uint8_t val)
{
    for (size_t i = from; i < fx.tr.n; i++) {
        if (fx.tr.e[i].st == HAL_OK && is_write(&fx.tr.e[i], reg, val)) {
            return i;
        }
    }
    return SIZE_MAX;
}

/* The state machine, SYS_TRIGGER path: datasheet order, one transfer per call, no sleeping,
 * every wait respected on the virtual clock, calls before a deadline do nothing. */
static void test_init_steps_sys_trigger(void)
{
    step_stats ss;
    bno055_init_result r;
    size_t i_cfg, i_rst, i_id, i_ndof;
    setup(0, motion_tumble, NULL);
    CHECK(bno055_init_start(NULL, 0) == BNO055_ERR_ARG, "start NULL");
    CHECK(bno055_init_step(NULL, 0) == BNO055_INIT_FAILED, "step NULL");
    CHECK(bno055_bind(&fx.dev, NULL, &fx.i2c, NULL, &fx.clock) == BNO055_ERR_ARG &&
              fx.dev.state == BNO055_STATE_UNBOUND,
          "bind NULL cfg");
    CHECK(bno055_init_start(&fx.dev, 0) == BNO055_ERR_STATE, "start unbound");
    CHECK(bno055_init_step(&fx.dev, 0) == BNO055_INIT_FAILED &&
              fx.dev.last_error == BNO055_ERR_STATE,
          "step unbound");
    CHECK(bno055_bind(&fx.dev, &fx.cfg, &fx.i2c, NULL, &fx.clock) == BNO055_OK, "bind");
    CHECK(fx.tr.n == 0 && fx.dev.state == BNO055_STATE_RECOVERING, "bind makes no I/O");
    CHECK(bno055_init_step(&fx.dev, fx.clk.now_us) == BNO055_INIT_FAILED &&
              fx.dev.last_error == BNO055_ERR_STATE,
          "step without a started sequence: _STATE");
    CHECK(bno055_init_start(&fx.dev, fx.clk.now_us) == BNO055_OK, "start");
    CHECK(fx.tr.n == 0 && fx.dev.init_active, "start makes no I/O");
    CHECK(bno055_set_mode(&fx.dev, BNO055_OPR_MODE_IMU) == BNO055_ERR_STATE && fx.tr.n == 0,
          "no mode switch while the sequence runs");
    r = step_to_end(&ss, 400);
    CHECK(r == BNO055_INIT_DONE, "done: %s", bno055_status_str(fx.dev.last_error));
    CHECK(fx.dev.state == BNO055_STATE_RUNNING && !fx.dev.init_active, "running");
    CHECK(bno055_model_mode(&fx.model) == BNO055_OPR_MODE_NDOF, "model in NDOF");
    CHECK(ss.multi_xfer == 0, "%u calls made more than one transfer", ss.multi_xfer);
    CHECK(ss.slept == 0, "%u calls waited beyond their transfer", ss.slept);
    CHECK(ss.max_call <= fx.cfg.i2c_timeout_us, "longest call %llu us",
          (unsigned long long)ss.max_call);
    CHECK(ss.early_ok >= 3, "calls before the deadline make no I/O (%u)", ss.early_ok);
    /* the datasheet waits, from the end of one transfer to the start of the next */
    i_cfg = sm_find_write(0, BNO055_REG_OPR_MODE, BNO055_OPR_MODE_CONFIG);
    i_rst = sm_find_write(0, BNO055_REG_SYS_TRIGGER, 0x20);
    i_ndof = sm_find_write(0, BNO055_REG_OPR_MODE, BNO055_OPR_MODE_NDOF);
    CHECK(i_cfg != SIZE_MAX && i_rst == i_cfg + 1 && i_ndof != SIZE_MAX && i_ndof + 1 < fx.tr.n,
          "CONFIG, RST_SYS, NDOF written in order");
    if (i_cfg != SIZE_MAX && i_rst == i_cfg + 1 && i_ndof != SIZE_MAX && i_ndof + 1 < fx.tr.n) {
        CHECK(fx.tr.e[i_rst].t0 - fx.tr.e[i_cfg].t1 >= 19 * MS, "19 ms into CONFIG (Table 3-6)");
        CHECK(fx.tr.e[i_rst + 1].t0 - fx.tr.e[i_rst].t1 >= 650 * MS,
              "650 ms power-on reset time before the next access (Table 0-2)");
        CHECK(fx.tr.e[i_ndof + 1].t0 - fx.tr.e[i_ndof].t1 >= 7 * MS,
              "7 ms from CONFIG to NDOF (Table 3-6)");
        CHECK(is_read(&fx.tr.e[i_ndof + 1], BNO055_REG_CALIB_STAT, 9), "status block last");
        for (i_id = i_rst + 1; i_id < fx.tr.n && fx.tr.e[i_id].st != HAL_OK; i_id++) {
            CHECK(is_read(&fx.tr.e[i_id], BNO055_REG_CHIP_ID, 1), "boot polls read CHIP_ID");
        }
    }
    for (size_t i = 0; i + 1 < fx.tr.n; i++) {
        if (fx.tr.e[i].rd_len == 0) {
            CHECK(fx.tr.e[i + 1].t0 - fx.tr.e[i].t1 >= BNO055_IDLE_WACC_NM_US,
                  "write idle time after transfer %zu", i);
        }
    }
    test_figure("init state machine, SYS_TRIGGER path",
                "%u steps, %zu transfers, longest call %llu us (longest transfer %llu us), "
                "sequence %.1f ms of virtual time",
                ss.calls, fx.tr.n, (unsigned long long)ss.max_call, (unsigned long long)ss.max_xfer,
                (double)fx.dev.init_duration_us / 1000.0);
    CHECK(bno055_init_step(&fx.dev, fx.clk.now_us) == BNO055_INIT_FAILED &&
              fx.dev.last_error == BNO055_ERR_STATE,
          "step after the end: _STATE");
}

/* Reset-line path: the pulse and the power-on reset time as deadlines, then configuration. */
static void test_init_steps_reset_line(void)
{
    step_stats ss;
    uint32_t resets0;
    uint64_t t_start;
    setup(1, motion_tumble, NULL);
    CHECK(bno055_bind(&fx.dev, &fx.cfg, &fx.i2c, &fx.gpio, &fx.clock) == BNO055_OK, "bind");
    resets0 = fx.model.resets;
    t_start = fx.clk.now_us;
    CHECK(bno055_init_start(&fx.dev, fx.clk.now_us) == BNO055_OK, "start");
    CHECK(step_to_end(&ss, 400) == BNO055_INIT_DONE, "done: %s",
          bno055_status_str(fx.dev.last_error));
    CHECK(fx.model.resets == resets0 + 1, "one reset pulse (%u)", fx.model.resets - resets0);
    CHECK(fx.tr.n > 0 && fx.tr.e[0].t0 - t_start >= fx.cfg.reset_pulse_us + 650 * MS,
          "first transfer after the pulse and the 650 ms (Table 0-2)");
    CHECK(is_read(&fx.tr.e[0], BNO055_REG_CHIP_ID, 1), "then CHIP_ID");
    CHECK(ss.multi_xfer == 0 && ss.slept == 0, "one transfer per call, no sleeping");
    CHECK(bno055_model_mode(&fx.model) == BNO055_OPR_MODE_NDOF, "NDOF");
}

/* The countdown injector fails each HAL call of the stepped sequence in turn: FAILED with the
 * interface's code, RECOVERING, next attempt reinit_interval_us later, never DONE. */
static void run_step_injector(int with_gpio, uint32_t *calls_out)
{
    uint32_t delay;
    for (delay = 0; delay < 100000u; delay++) {
        hal_fault f;
        hal_fault_i2c wi;
        hal_fault_gpio wg;
        hal_fault_clock wc;
        hal_i2c i2c;
        hal_gpio gpio;
        hal_clock clock;
        step_stats ss;
        bno055_init_result r;
        setup(with_gpio, motion_tumble, NULL);
        hal_fault_init(&f);
        hal_fault_wrap_i2c(&wi, &fx.i2c, &f, &i2c);
        hal_fault_wrap_gpio(&wg, &fx.gpio, &f, &gpio);
        hal_fault_wrap_clock(&wc, &fx.clock, &f, &clock);
        CHECK(bno055_bind(&fx.dev, &fx.cfg, &i2c, &gpio, &clock) == BNO055_OK, "bind");
        CHECK(bno055_init_start(&fx.dev, fx.clk.now_us) == BNO055_OK, "start");
        hal_fault_arm(&f, delay, UINT32_MAX, HAL_ERR_IO);
        r = step_to_end(&ss, 400);
        if (f.injected == 0) {
            CHECK(r == BNO055_INIT_DONE, "no injection: done (%s)",
                  bno055_status_str(fx.dev.last_error));
            *calls_out = f.calls;
            return;
        }
        CHECK(r == BNO055_INIT_FAILED, "delay %u: injected failure reported (%d)", (unsigned)delay,
              (int)r);
        CHECK(fx.dev.last_error == BNO055_ERR_I2C_IO || fx.dev.last_error == BNO055_ERR_GPIO ||
                  fx.dev.last_error == BNO055_ERR_CLOCK,
              "delay %u: the interface's code, got %s", (unsigned)delay,
              bno055_status_str(fx.dev.last_error));
        CHECK(fx.dev.last_hal == HAL_ERR_IO, "delay %u: HAL code kept", (unsigned)delay);
        CHECK(fx.dev.state == BNO055_STATE_RECOVERING && !fx.dev.init_active,
              "delay %u: recovering, sequence ended", (unsigned)delay);
        CHECK(ss.multi_xfer == 0 && ss.slept == 0, "delay %u: one transfer per call",
              (unsigned)delay);
    }
    CHECK(0, "the sequence never completed without injection");
}

static void test_init_steps_fault_at_every_step(void)
{
    uint32_t calls = 0;
    run_step_injector(0, &calls);
    test_figure("HAL calls of the stepped sequence, SYS_TRIGGER path (each failed in turn)", "%u",
                (unsigned)calls);
    run_step_injector(1, &calls);
    test_figure("HAL calls of the stepped sequence, reset line path (each failed in turn)", "%u",
                (unsigned)calls);
}

/* The chip vanishes in the middle of the configuration: FAILED with the NACK, then the
 * driver's own recovery (probe once per reinit_interval_us) brings it back through poll. */
static void test_init_steps_chip_vanishes(void)
{
    step_stats ss;
    bno055_sample s;
    uint32_t k;
    bno055_init_result r = BNO055_INIT_IN_PROGRESS;
    uint64_t t_fail;
    size_t n0;
    setup(0, motion_tumble, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    CHECK(poll_until_fresh(10 * MS, 20, &s) > 0, "fresh");
    CHECK(bno055_init_start(&fx.dev, fx.clk.now_us) == BNO055_OK, "restart");
    CHECK(fx.dev.counters.reinits == 1, "counted as a re-init attempt");
    /* run until the configuration writes start (UNIT_SEL written), then vanish */
    for (k = 0; k < 400 && sm_find_write(0, BNO055_REG_UNIT_SEL, fx.cfg.unit_sel) == SIZE_MAX;
         k++) {
        if (fx.dev.init_due_us > fx.clk.now_us) {
            hal_mock_clock_advance(&fx.clk, fx.dev.init_due_us - fx.clk.now_us);
        }
        r = bno055_init_step(&fx.dev, fx.clk.now_us);
    }
    CHECK(r == BNO055_INIT_IN_PROGRESS, "mid-sequence");
    bno055_model_vanish(&fx.model, fx.clk.now_us, fx.clk.now_us + 1500 * MS);
    r = step_to_end(&ss, 400);
    CHECK(r == BNO055_INIT_FAILED && fx.dev.last_error == BNO055_ERR_I2C_NACK_ADDR, "vanished: %s",
          bno055_status_str(fx.dev.last_error));
    CHECK(fx.dev.state == BNO055_STATE_RECOVERING, "recovering");
    t_fail = fx.clk.now_us;
    CHECK(fx.dev.next_reinit_us >= t_fail + fx.cfg.reinit_interval_us - fx.cfg.i2c_timeout_us,
          "next attempt reinit_interval_us later");
    n0 = fx.tr.n;
    CHECK(poll_at(t_fail + 500 * MS, &s) == BNO055_POLL_FAILED && fx.tr.n == n0,
          "no I/O before the next attempt");
    k = 0;
    while (poll_at(fx.clk.now_us + 10 * MS, &s) != BNO055_POLL_FRESH && k < 1000) {
        k++;
    }
    CHECK(k < 1000 && fx.dev.state == BNO055_STATE_RUNNING, "recovered through poll");
    CHECK(fx.clk.now_us >= t_fail + 1500 * MS, "not before the chip came back");
    CHECK(bno055_model_mode(&fx.model) == BNO055_OPR_MODE_NDOF, "NDOF again");
}

/* A chip reset detected by poll: the re-initialisation runs one step per poll, each poll at
 * most one transfer and no sleeping; the waits are kept between the polls. */
static void test_reinit_by_poll_never_blocks(void)
{
    bno055_sample s;
    uint32_t polls = 0, fresh_during = 0, max_xfers = 0;
    uint64_t max_call = 0, t_detect;
    size_t i_rst, i_ndof;
    setup(0, motion_tumble, NULL);
    CHECK(init_dev() == BNO055_OK, "init");
    CHECK(poll_until_fresh(10 * MS, 20, &s) > 0, "fresh");
    bno055_model_vanish(&fx.model, fx.clk.now_us + 1 * MS, fx.clk.now_us + 2 * MS);
    CHECK(poll_at(fx.clk.now_us + 10 * MS, &s) == BNO055_POLL_FAILED, "reset detected");
    CHECK(fx.dev.counters.resets_detected == 1 && fx.dev.state == BNO055_STATE_RECOVERING,
          "from OPR_MODE");
    t_detect = fx.clk.now_us;
    fx.tr.n = 0;
    for (;;) {
        size_t n0 = fx.tr.n;
        uint64_t t0;
        bno055_poll_result r;
        if (polls >= 2000u) {
            break;
        }
        hal_mock_clock_advance(&fx.clk, 1 * MS);
        t0 = fx.clk.now_us;
        r = bno055_poll(&fx.dev, &s);
        polls++;
        max_xfers = (uint32_t)(fx.tr.n - n0) > max_xfers ? (uint32_t)(fx.tr.n - n0) : max_xfers;
        max_call = fx.clk.now_us - t0 > max_call ? fx.clk.now_us - t0 : max_call;
        if (fx.dev.state == BNO055_STATE_RUNNING) {
            break;
        }
        fresh_during += r == BNO055_POLL_FRESH;
    }
    CHECK(fx.dev.state == BNO055_STATE_RUNNING && fx.dev.counters.reinit_ok == 1,
          "re-initialised after %u polls", polls);
    CHECK(fresh_during == 0, "%u fresh samples while re-initialising", fresh_during);
    CHECK(max_xfers == 1, "at most one transfer per poll (%u)", max_xfers);
    CHECK(max_call <= fx.cfg.i2c_timeout_us, "longest poll %llu us", (unsigned long long)max_call);
    i_rst = sm_find_write(0, BNO055_REG_SYS_TRIGGER, 0x20);
    i_ndof = sm_find_write(0, BNO055_REG_OPR_MODE, BNO055_OPR_MODE_NDOF);
    CHECK(i_rst != SIZE_MAX && i_rst + 1 < fx.tr.n &&
              fx.tr.e[i_rst + 1].t0 - fx.tr.e[i_rst].t1 >= 650 * MS,
          "650 ms after RST_SYS kept between polls");
    CHECK(i_ndof != SIZE_MAX && i_ndof + 1 < fx.tr.n &&
              fx.tr.e[i_ndof + 1].t0 - fx.tr.e[i_ndof].t1 >= 7 * MS,
          "7 ms after the mode write kept between polls");
    CHECK(poll_until_fresh(10 * MS, 20, &s) > 0, "fresh again");
    test_figure("re-init by poll after a chip reset (polls every 1 ms)",
                "%u polls, longest poll %llu us (one transfer), back after %.1f ms", polls,
                (unsigned long long)max_call, (double)(fx.clk.now_us - t_detect) / 1000.0);
}

static const test_case cases[] = {
    TEST(test_register_facts),
    TEST(test_init_sequence_sys_trigger),
    TEST(test_init_gpio_reset),
    TEST(test_model_reset_pulse_width),
    TEST(test_absent_at_boot_then_appears),
    TEST(test_wrong_chip_id),
    TEST(test_mode_switching),
    TEST(test_quaternion_accuracy),
    TEST(test_gimbal_lock_passage),
    TEST(test_model_quantisation_and_snapshot),
    TEST(test_model_write_rules),
    TEST(test_output_rate),
    TEST(test_nack_midstream),
    TEST(test_timeout_stretch),
    TEST(test_sensor_reset_midstream),
    TEST(test_stuck_quaternion),
    TEST(test_zero_quaternion),
    TEST(test_off_norm_quaternion),
    TEST(test_sys_err),
    TEST(test_calibration_status),
    TEST(test_fault_injector_init),
    TEST(test_fault_injector_poll),
    TEST(test_verify_and_mode_errors),
    TEST(test_external_crystal),
    TEST(test_hal_error_mapping),
    TEST(test_init_time_chip_running),
    TEST(test_arguments_and_names),
    TEST(test_init_steps_sys_trigger),
    TEST(test_init_steps_reset_line),
    TEST(test_init_steps_fault_at_every_step),
    TEST(test_init_steps_chip_vanishes),
    TEST(test_reinit_by_poll_never_blocks),
    TEST(test_blocking_init_within_watchdog),
};

int main(int argc, char **argv)
{
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
