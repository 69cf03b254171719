/* SPDX-License-Identifier: MIT */
/**
 * @file test_imu.c
 * @brief Tests of the MPU-6050 driver, its register model and the per-edge pipeline on the mock
 * HAL.
 *
 * References: datasheet facts (RM-MPU-6000A-00 rev. 4.2, PS-MPU-6000A-00
 * rev. 3.4) written out here, analytic motions, and the BROAD data (D.
 * Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD - A Benchmark for Robust
 * Inertial Orientation Estimation", Data 6(7):72, 2021,
 * https://doi.org/10.3390/data6070072, data recorded by Kai Brands, CC BY
 * 4.0; excerpt of trial 07) replayed through the model, read from
 * ../shared/data (SKIP when absent).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hal_fault.h"
#include "hal_mock.h"
#include "imu.h"
#include "imu_model.h"
#include "imu_regs.h"
#include "testlib.h"

#define PI      3.14159265358979323846
#define RAD2DEG (180.0 / PI)
#define LINE    3u
#define T0_US   1000000u

/* ---- fixture ---- */

typedef struct {
    hal_mock_clock clk;
    hal_mock_i2c bus;
    hal_mock_gpio gpio;
    hal_clock clock;
    hal_i2c i2c;
    hal_gpio g;
    imu_model model;
    imu_config cfg;
    imu_dev dev;
} fixture;

static void fixture_init(fixture *fx)
{
    memset(fx, 0, sizeof(*fx));
    CHECK(hal_mock_clock_init(&fx->clk, T0_US, &fx->clock) == HAL_OK, "clock");
    CHECK(hal_mock_i2c_init(&fx->bus, &fx->clk, &fx->i2c) == HAL_OK, "bus");
    CHECK(hal_mock_gpio_init(&fx->gpio, &fx->clk, 8, &fx->g) == HAL_OK, "gpio");
    CHECK(imu_model_init(&fx->model, &fx->bus, &fx->gpio, LINE, &fx->clk, 0x68) == HAL_OK, "model");
    imu_config_default(&fx->cfg);
    fx->cfg.drdy_line = LINE;
}

static imu_status fixture_start(fixture *fx)
{
    return imu_init(&fx->dev, &fx->i2c, &fx->g, &fx->clock, &fx->cfg);
}

/* ---- motions ---- */

typedef struct {
    double axis[3];
    double rate;    /* rad/s */
    double t_start; /* s */
    double dur;     /* s */
    double q0[4];   /* orientation before the rotation */
} rot_motion;

static void qmul(const double a[4], const double b[4], double r[4])
{
    r[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    r[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    r[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    r[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

/* q0, then a rotation about a sensor axis at a constant rate, then rest. */
static void rot_truth(const rot_motion *m, double t, imu_model_truth *out)
{
    double s = t - m->t_start;
    double ang;
    double dq[4];
    int i;
    if (s < 0) {
        s = 0;
    }
    if (s > m->dur) {
        s = m->dur;
    }
    ang = m->rate * s;
    dq[0] = cos(ang / 2);
    for (i = 0; i < 3; i++) {
        dq[i + 1] = sin(ang / 2) * m->axis[i];
        out->omega[i] = (t >= m->t_start && t < m->t_start + m->dur) ? m->rate * m->axis[i] : 0.0;
        out->acc_world[i] = 0.0;
    }
    qmul(m->q0, dq, out->q);
}

static void rot_cb(void *user, double t_s, imu_model_truth *out)
{
    rot_truth((const rot_motion *)user, t_s, out);
}

/* Gyro x ramps with time (0.5 rad/s per s): the data tell which sample they are. */
static void ramp_cb(void *user, double t_s, imu_model_truth *out)
{
    (void)user;
    memset(out, 0, sizeof(*out));
    out->q[0] = 1.0;
    out->omega[0] = 0.5 * (t_s - T0_US * 1e-6);
}

static void up_of(const double q[4], double v[3])
{
    v[0] = 2.0 * (q[1] * q[3] - q[0] * q[2]);
    v[1] = 2.0 * (q[2] * q[3] + q[0] * q[1]);
    v[2] = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]);
}

static double incl_err(const double qa[4], const double qb[4])
{
    double a[3];
    double b[3];
    double c[3];
    up_of(qa, a);
    up_of(qb, b);
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
    return atan2(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]),
                 a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

static double quat_angle(const double a[4], const double b[4])
{
    double w = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    double x = a[0] * b[1] - a[1] * b[0] - a[2] * b[3] + a[3] * b[2];
    double y = a[0] * b[2] + a[1] * b[3] - a[2] * b[0] - a[3] * b[1];
    double z = a[0] * b[3] - a[1] * b[2] + a[2] * b[1] - a[3] * b[0];
    return 2.0 * atan2(sqrt(x * x + y * y + z * z), fabs(w));
}

/* ---- datasheet facts ---- */

static void test_register_map_facts(void)
{
    /* RM-MPU-6000A-00 rev. 4.2, section 3 (register map) and the register sections */
    CHECK(MPU6050_REG_SMPLRT_DIV == 25 && MPU6050_REG_CONFIG == 26 &&
              MPU6050_REG_GYRO_CONFIG == 27 && MPU6050_REG_ACCEL_CONFIG == 28,
          "registers 25..28");
    CHECK(MPU6050_REG_INT_PIN_CFG == 55 && MPU6050_REG_INT_ENABLE == 56 &&
              MPU6050_REG_INT_STATUS == 58,
          "interrupt registers 55, 56, 58");
    CHECK(MPU6050_REG_ACCEL_XOUT_H == 59 && MPU6050_REG_TEMP_OUT_H == 65 &&
              MPU6050_REG_GYRO_XOUT_H == 67 && MPU6050_REG_GYRO_ZOUT_L == 72,
          "data registers 59..72");
    CHECK(MPU6050_DATA_LEN == 72 - 59 + 1, "14 data bytes");
    CHECK(MPU6050_REG_PWR_MGMT_1 == 107 && MPU6050_REG_WHO_AM_I == 117 &&
              MPU6050_REG_SIGNAL_PATH_RESET == 104,
          "registers 104, 107, 117");
    CHECK(MPU6050_WHO_AM_I == 0x68 && MPU6050_PWR1_RESET_VALUE == 0x40, "reset values");
    CHECK(MPU6050_PWR1_DEVICE_RESET == 1u << 7 && MPU6050_PWR1_SLEEP == 1u << 6 &&
              MPU6050_PWR1_CLKSEL_PLL_X == 1u,
          "PWR_MGMT_1 bits");
    CHECK(MPU6050_INT_DATA_RDY == 1u && MPU6050_INT_PIN_CFG_LATCH_EN == 1u << 5 &&
              MPU6050_INT_PIN_CFG_RD_CLEAR == 1u << 4 && MPU6050_INT_PIN_CFG_INT_LEVEL == 1u << 7,
          "interrupt bits");
    CHECK(MPU6050_FS_SEL_SHIFT == 3 && MPU6050_AFS_SEL_SHIFT == 3, "FS_SEL, AFS_SEL at [4:3]");
}

static void test_period(void)
{
    imu_config c;
    imu_config_default(&c);
    CHECK(imu_period_us(&c) == 5000u, "default 200 Hz: %u", imu_period_us(&c));
    c.dlpf_cfg = 0;
    c.smplrt_div = 7;
    CHECK(imu_period_us(&c) == 1000u, "8 kHz / 8");
    c.smplrt_div = 0;
    CHECK(imu_period_us(&c) == 125u, "8 kHz");
    c.dlpf_cfg = 6;
    c.smplrt_div = 255;
    CHECK(imu_period_us(&c) == 256000u, "1 kHz / 256");
    c.dlpf_cfg = 7;
    CHECK(imu_period_us(&c) == 0u, "DLPF_CFG 7 is reserved: invalid");
    CHECK(imu_period_us(NULL) == 0u, "NULL");
}

/* ---- init ---- */

static void test_init_configures_device(void)
{
    fixture fx;
    const uint8_t *r;
    fixture_init(&fx);
    fx.cfg.gyro_fs = IMU_GYRO_1000;
    fx.cfg.acc_fs = IMU_ACC_4G;
    fx.cfg.dlpf_cfg = 2;
    fx.cfg.smplrt_div = 9;
    CHECK(fixture_start(&fx) == IMU_OK, "init");
    r = fx.model.dev.regs;
    CHECK(r[0x19] == 9 && r[0x1A] == 2 && r[0x1B] == (2u << 3) && r[0x1C] == (1u << 3),
          "rate and ranges: %02x %02x %02x %02x", r[0x19], r[0x1A], r[0x1B], r[0x1C]);
    CHECK(r[0x37] == 0x00 && r[0x38] == 0x01 && r[0x6B] == 0x01, "interrupt and power");
    CHECK(fx.dev.period_us == 10000u, "period %u", fx.dev.period_us);
    CHECK(fx.clk.now_us - T0_US >= 130000u, "reset and start-up waits: %llu us",
          (unsigned long long)(fx.clk.now_us - T0_US));
    CHECK(fx.gpio.lines[LINE].requested && fx.gpio.lines[LINE].edges == HAL_EDGE_RISING,
          "line requested for rising edges");
    CHECK(fx.model.running, "sampling");
}

/* A device whose GYRO_CONFIG keeps bit 3 set (a stuck bit). */
static hal_status stuck_hook(void *user, hal_mock_i2c_dev *dev, hal_mock_i2c_dir dir, uint8_t reg,
                             uint8_t *value, uint32_t *stretch_us)
{
    (void)user;
    (void)dev;
    (void)stretch_us;
    if (dir == HAL_MOCK_I2C_WRITE && reg == MPU6050_REG_GYRO_CONFIG) {
        *value |= 0x08u;
    }
    return HAL_OK;
}

static void test_init_errors(void)
{
    fixture fx;
    hal_mock_i2c_dev other;
    imu_config bad;
    fixture_init(&fx);
    CHECK(imu_init(NULL, &fx.i2c, &fx.g, &fx.clock, &fx.cfg) == IMU_ERR_ARG, "NULL dev");
    CHECK(imu_init(&fx.dev, &fx.i2c, &fx.g, &fx.clock, NULL) == IMU_ERR_ARG, "NULL cfg");
    bad = fx.cfg;
    bad.dlpf_cfg = 7;
    CHECK(imu_init(&fx.dev, &fx.i2c, &fx.g, &fx.clock, &bad) == IMU_ERR_ARG, "DLPF 7");
    bad = fx.cfg;
    bad.max_failures = 0;
    CHECK(imu_init(&fx.dev, &fx.i2c, &fx.g, &fx.clock, &bad) == IMU_ERR_ARG, "max_failures 0");
    bad = fx.cfg;
    bad.gyro_fs = (imu_gyro_fs)4;
    CHECK(imu_init(&fx.dev, &fx.i2c, &fx.g, &fx.clock, &bad) == IMU_ERR_ARG, "gyro_fs 4");

    /* no device at the address */
    fixture_init(&fx);
    fx.cfg.addr7 = 0x69;
    CHECK(fixture_start(&fx) == IMU_ERR_I2C && fx.dev.last_hal == HAL_ERR_NACK_ADDR, "no device");
    {
        imu_sample s;
        CHECK(imu_read(&fx.dev, 10000, &s) == IMU_ERR_STATE, "read after a failed init");
    }

    /* another chip answers */
    fixture_init(&fx);
    CHECK(hal_mock_i2c_dev_init(&other, 0x69) == HAL_OK &&
              hal_mock_i2c_add(&fx.bus, &other) == HAL_OK,
          "other device");
    other.regs[MPU6050_REG_WHO_AM_I] = 0x70; /* an MPU-6500 */
    fx.cfg.addr7 = 0x69;
    CHECK(fixture_start(&fx) == IMU_ERR_WHO_AM_I, "WHO_AM_I 0x70");

    /* a register that does not take its value */
    fixture_init(&fx);
    other.regs[MPU6050_REG_WHO_AM_I] = 0x68;
    hal_mock_i2c_dev_set_hook(&other, stuck_hook, NULL);
    CHECK(hal_mock_i2c_add(&fx.bus, &other) == HAL_OK, "stuck device");
    fx.cfg.addr7 = 0x69;
    fx.cfg.gyro_fs = IMU_GYRO_250;
    CHECK(fixture_start(&fx) == IMU_ERR_VERIFY, "read-back mismatch");

    /* no edge detection on the line */
    fixture_init(&fx);
    CHECK(hal_mock_gpio_set_edge_capable(&fx.gpio, LINE, 0) == HAL_OK, "edge incapable");
    CHECK(fixture_start(&fx) == IMU_ERR_GPIO && fx.dev.last_hal == HAL_ERR_UNSUPPORTED,
          "line without edges");
}

/* Every HAL call of init fails once in turn: init reports the matching code. */
static void test_init_fault_injection(void)
{
    uint32_t delay;
    for (delay = 0; delay < 100u; delay++) {
        fixture fx;
        hal_fault f;
        hal_fault_i2c wi;
        hal_fault_gpio wg;
        hal_fault_clock wc;
        hal_i2c i2c;
        hal_gpio g;
        hal_clock clock;
        imu_status s;
        fixture_init(&fx);
        hal_fault_init(&f);
        hal_fault_arm(&f, delay, 1, HAL_ERR_IO);
        CHECK(hal_fault_wrap_i2c(&wi, &fx.i2c, &f, &i2c) == HAL_OK &&
                  hal_fault_wrap_gpio(&wg, &fx.g, &f, &g) == HAL_OK &&
                  hal_fault_wrap_clock(&wc, &fx.clock, &f, &clock) == HAL_OK,
              "wrap");
        s = imu_init(&fx.dev, &i2c, &g, &clock, &fx.cfg);
        if (f.injected == 0u) {
            CHECK(s == IMU_OK, "init without fault: %d", s);
            test_figure("init HAL calls", "%u", delay);
            break;
        }
        CHECK(s == IMU_ERR_I2C || s == IMU_ERR_GPIO || s == IMU_ERR_CLOCK,
              "fault at call %u: status %d", delay, s);
        CHECK(fx.dev.last_hal == HAL_ERR_IO, "fault at call %u: last_hal %d", delay,
              fx.dev.last_hal);
    }
    CHECK(delay < 100u, "init never completed");
}

/* ---- the model on its own (registers, timing, quantisation) ---- */

static uint8_t rd(fixture *fx, uint8_t reg)
{
    uint8_t v = 0xEE;
    CHECK(hal_i2c_write_read(&fx->i2c, 0x68, &reg, 1, &v, 1, 1000) == HAL_OK, "read %02x", reg);
    return v;
}

static void wr(fixture *fx, uint8_t reg, uint8_t v)
{
    uint8_t b[2] = {reg, v};
    CHECK(hal_i2c_write(&fx->i2c, 0x68, b, 2, 1000) == HAL_OK, "write %02x", reg);
}

/* Future rising edges of our line queued in the mock, in time order. */
static size_t rising_edges(const fixture *fx, uint64_t *t, size_t cap)
{
    size_t i;
    size_t n = 0;
    for (i = 0; i < fx->gpio.nqueue && n < cap; i++) {
        if (fx->gpio.queue[i].line == LINE && fx->gpio.queue[i].edge == HAL_EDGE_RISING &&
            fx->gpio.queue[i].t_us > fx->clk.now_us) {
            t[n++] = fx->gpio.queue[i].t_us;
        }
    }
    return n;
}

static void test_model_registers(void)
{
    fixture fx;
    uint64_t t[32];
    uint64_t t_wake;
    size_t n;
    size_t i;
    fixture_init(&fx);
    CHECK(rd(&fx, 0x75) == 0x68 && rd(&fx, 0x6B) == 0x40, "reset values");
    wr(&fx, 0x38, 0x01);
    imu_model_pump(&fx.model);
    CHECK(rising_edges(&fx, t, 32) == 0, "asleep: no edges");
    wr(&fx, 0x19, 9);
    wr(&fx, 0x1A, 1);
    t_wake = fx.clk.now_us;
    wr(&fx, 0x6B, 0x01);
    n = rising_edges(&fx, t, 32);
    CHECK(n == IMU_MODEL_HORIZON, "edges queued ahead: %zu", n);
    CHECK(n > 0 && t[0] == t_wake + 10000u, "first sample one period after waking");
    for (i = 1; i < n; i++) {
        CHECK(t[i] - t[i - 1] == 10000u, "1 kHz / 10: spacing %llu",
              (unsigned long long)(t[i] - t[i - 1]));
    }
    CHECK(fx.gpio.queue[1].edge == HAL_EDGE_FALLING && fx.gpio.queue[1].t_us == t[0] + 50u,
          "50 us pulse");
    CHECK(rd(&fx, 0x3A) == 0x00, "no sample yet: DATA_RDY clear");
    hal_mock_clock_advance(&fx.clk, 10000);
    CHECK(rd(&fx, 0x3A) == 0x01, "DATA_RDY after the first sample");
    CHECK(rd(&fx, 0x3A) == 0x00, "cleared on read");
    hal_mock_clock_advance(&fx.clk, 10000);
    CHECK(rd(&fx, 0x3B) == 0x00 && rd(&fx, 0x3A) == 0x01, "other reads do not clear");
    wr(&fx, 0x37, 0x10); /* INT_RD_CLEAR */
    hal_mock_clock_advance(&fx.clk, 10000);
    (void)rd(&fx, 0x3B);
    CHECK(rd(&fx, 0x3A) == 0x00, "INT_RD_CLEAR: any read clears");
    CHECK(rd(&fx, 0x40) == 0x00 && rd(&fx, 0x3F) == 0x40, "level at rest: acc z = 1 g = 0x4000");
    wr(&fx, 0x3F, 0x12);
    wr(&fx, 0x75, 0x00);
    CHECK(rd(&fx, 0x3F) == 0x40 && rd(&fx, 0x75) == 0x68, "read-only registers ignore writes");
    wr(&fx, 0x6B, 0x40);
    CHECK(rising_edges(&fx, t, 32) == 0 && !fx.model.running, "SLEEP stops the edges");
    wr(&fx, 0x6B, 0x01);
    CHECK(rising_edges(&fx, t, 32) > 0, "awake again");
    wr(&fx, 0x6B, 0x80);
    CHECK(rd(&fx, 0x6B) == 0x40 && rd(&fx, 0x19) == 0x00 && rd(&fx, 0x38) == 0x00,
          "DEVICE_RESET restores the registers");
    CHECK(rising_edges(&fx, t, 32) == 0, "and stops sampling");
}

static void spin_cb(void *user, double t_s, imu_model_truth *out)
{
    (void)t_s;
    memset(out, 0, sizeof(*out));
    out->q[0] = 1.0;
    out->omega[0] = *(const double *)user;
    out->omega[1] = -*(const double *)user;
    out->acc_world[2] = 30.0; /* 4.06 g of specific force upwards */
}

static void test_model_quantisation(void)
{
    fixture fx;
    double rate = 10.0; /* rad/s: beyond +-250 deg/s */
    uint8_t reg = 0x3B;
    uint8_t b[14] = {0};
    uint64_t t[32];
    size_t n;
    size_t i;
    int distinct = 0;
    fixture_init(&fx);
    imu_model_set_motion(&fx.model, spin_cb, &rate);
    imu_model_set_jitter(&fx.model, 300);
    wr(&fx, 0x1A, 3);
    wr(&fx, 0x19, 4);
    wr(&fx, 0x38, 0x01);
    wr(&fx, 0x6B, 0x01);
    hal_mock_clock_advance(&fx.clk, 20000);
    CHECK(hal_i2c_write_read(&fx.i2c, 0x68, &reg, 1, b, 14, 1000) == HAL_OK, "burst");
    CHECK(b[4] == 0x7F && b[5] == 0xFF, "acc z saturates at +32767 (2 g range)");
    CHECK(b[8] == 0x7F && b[9] == 0xFF && b[10] == 0x80 && b[11] == 0x00,
          "gyro saturates at +32767 and -32768");
    CHECK((int16_t)((b[6] << 8) | b[7]) == -3920, "temperature 25 degC");
    n = rising_edges(&fx, t, 32);
    for (i = 1; i < n; i++) {
        int64_t d = (int64_t)(t[i] - t[i - 1]);
        CHECK(d >= 5000 - 600 && d <= 5000 + 600, "jittered spacing %lld", (long long)d);
        distinct += d != 5000;
    }
    CHECK(distinct > 0, "jitter present");
}

/* ---- reading ---- */

static void test_read_tilted_at_rest(void)
{
    fixture fx;
    rot_motion m = {{1, 0, 0}, 0.0, 0.0, 0.0, {0.9238795325112867, 0.3826834323650898, 0, 0}};
    const double bias[3] = {0.01, -0.02, 0.003};
    imu_sample s;
    uint64_t t_prev = 0;
    int k;
    fixture_init(&fx);
    fx.cfg.gyro_fs = IMU_GYRO_250;
    fx.cfg.acc_fs = IMU_ACC_2G;
    imu_model_set_motion(&fx.model, rot_cb, &m);
    imu_model_set_errors(&fx.model, bias, 0.0, 0.0, 1);
    CHECK(fixture_start(&fx) == IMU_OK, "init");
    for (k = 0; k < 20; k++) {
        float g[3];
        float a[3];
        CHECK(imu_read(&fx.dev, 20000, &s) == IMU_OK, "read %d", k);
        CHECK(s.missed == 0u, "missed %u", s.missed);
        if (k > 0) {
            CHECK(s.t_us - t_prev == 5000u, "spacing %llu", (unsigned long long)(s.t_us - t_prev));
        }
        t_prev = s.t_us;
        /* 45 deg about x: up in the sensor frame is (0, sin 45, cos 45); 16384 LSB/g */
        CHECK(s.acc[0] == 0 && s.acc[1] == 11585 && s.acc[2] == 11585, "acc %d %d %d", s.acc[0],
              s.acc[1], s.acc[2]);
        /* bias in LSB: rad/s * 180/pi * 131 */
        CHECK(s.gyro[0] == 75 && s.gyro[1] == -150 && s.gyro[2] == 23, "gyro %d %d %d", s.gyro[0],
              s.gyro[1], s.gyro[2]);
        CHECK(abs(imu_temp_mdeg(&s) - 25000) <= 3, "temperature %d mdeg", imu_temp_mdeg(&s));
        CHECK(imu_sample_to_float(&fx.dev, &s, g, a) == IMU_OK, "to float");
        CHECK(fabs(a[1] - 0.70709228515625) < 1e-6 &&
                  fabs(g[1] - (-150.0 / 131.0 * PI / 180.0)) < 1e-6,
              "float units");
    }
    CHECK(fx.dev.samples == 20u && fx.dev.missed == 0u && fx.dev.errors == 0u, "counters");
}

static void test_conversions(void)
{
    static const int16_t raws[] = {-32768, -12345, -1, 0, 1, 7, 16384, 32767};
    static const double gyro_lsb[4] = {131.0, 65.5, 32.8, 16.4};
    imu_dev dev;
    size_t i;
    int fs;
    memset(&dev, 0, sizeof(dev));
    for (fs = 0; fs < 4; fs++) {
        dev.cfg.gyro_fs = (imu_gyro_fs)fs;
        dev.cfg.acc_fs = (imu_acc_fs)fs;
        for (i = 0; i < sizeof(raws) / sizeof(raws[0]); i++) {
            imu_sample s;
            int32_t gq[3];
            int32_t aq[3];
            float gf[3];
            float af[3];
            long double gref =
                (long double)raws[i] / gyro_lsb[fs] * 3.14159265358979323846L / 180.0L;
            long double aref = (long double)raws[i] / (16384.0L / (long double)(1 << fs));
            memset(&s, 0, sizeof(s));
            s.gyro[0] = raws[i];
            s.acc[2] = raws[i];
            CHECK(imu_sample_to_q24(&dev, &s, gq, aq) == IMU_OK, "q24");
            CHECK(imu_sample_to_float(&dev, &s, gf, af) == IMU_OK, "float");
            CHECK(fabsl((long double)gq[0] - gref * 16777216.0L) <=
                      0.5L + fabsl(gref) * 16777216.0L * 4e-9L,
                  "gyro q24 fs %d raw %d: %d vs %Lf", fs, raws[i], gq[0], gref * 16777216.0L);
            CHECK((long double)aq[2] == aref * 16777216.0L, "acc q24 exact fs %d raw %d", fs,
                  raws[i]);
            CHECK(fabsl((long double)gf[0] - gref) <= 1e-6L * fabsl(gref) + 1e-12L, "gyro float");
            CHECK(fabsl((long double)af[2] - aref) <= 1e-6L * fabsl(aref), "acc float");
        }
    }
    CHECK(imu_sample_to_q24(NULL, NULL, NULL, NULL) == IMU_ERR_ARG, "NULL");
    CHECK(imu_sample_to_float(&dev, NULL, NULL, NULL) == IMU_ERR_ARG, "NULL float");
    {
        imu_sample s;
        memset(&s, 0, sizeof(s));
        s.temp = -3920; /* (25 - 36.53) * 340 */
        /* -3920 / 340 + 36.53 = 25.000588 degC */
        CHECK(imu_temp_mdeg(&s) == 25001, "temp: %d", imu_temp_mdeg(&s));
        s.temp = 340;
        CHECK(imu_temp_mdeg(&s) == 37530, "temp +1 degC: %d", imu_temp_mdeg(&s));
    }
}

/* Index of the sample whose ramp data a read returned (gyro x = 0.5 rad/s/s * t). */
static double ramp_time_s(const imu_sample *s)
{
    return (double)s->gyro[0] / 131.0 * PI / 180.0 / 0.5;
}

static void test_missed_edges(void)
{
    fixture fx;
    imu_sample s;
    int k;
    fixture_init(&fx);
    fx.cfg.gyro_fs = IMU_GYRO_250;
    imu_model_set_motion(&fx.model, ramp_cb, NULL);
    imu_model_drop_edges(&fx.model, 10, 3);
    CHECK(fixture_start(&fx) == IMU_OK, "init");
    for (k = 0; k < 30; k++) {
        double t_data;
        double t_edge;
        CHECK(imu_read(&fx.dev, 50000, &s) == IMU_OK, "read %d", k);
        t_edge = (double)(s.t_us - T0_US) * 1e-6;
        t_data = ramp_time_s(&s);
        CHECK(fabs(t_data - t_edge) < 2e-4, "read %d: data of %.5f s at edge %.5f s", k, t_data,
              t_edge);
        if (s.missed != 0u) {
            CHECK(s.missed == 3u, "read %d: missed %u", k, s.missed);
            CHECK(fabs(t_edge - (double)(imu_model_sample_time(&fx.model, 13) - T0_US) * 1e-6) <
                      1e-6,
                  "the gap ends at sample 13");
        }
    }
    CHECK(fx.dev.missed == 3u && fx.model.dropped == 3u, "missed %u, dropped %u", fx.dev.missed,
          fx.model.dropped);
}

/* The reader falls behind by 3.4 periods: old edges are drained and counted. */
static void test_lagging_reader(void)
{
    fixture fx;
    imu_sample s;
    fixture_init(&fx);
    fx.cfg.gyro_fs = IMU_GYRO_250;
    imu_model_set_motion(&fx.model, ramp_cb, NULL);
    CHECK(fixture_start(&fx) == IMU_OK, "init");
    CHECK(imu_read(&fx.dev, 50000, &s) == IMU_OK && imu_read(&fx.dev, 50000, &s) == IMU_OK,
          "two reads");
    hal_mock_clock_advance(&fx.clk, 17000);
    CHECK(imu_read(&fx.dev, 50000, &s) == IMU_OK, "late read");
    CHECK(s.missed == 2u, "missed %u", s.missed);
    CHECK(fabs(ramp_time_s(&s) - (double)(s.t_us - T0_US) * 1e-6) < 2e-4,
          "data belong to the edge returned");
    CHECK(fx.clk.now_us - s.t_us < fx.dev.period_us, "latest edge taken");
}

/* An edge without new data (a glitch on the line) is IMU_ERR_STALE. */
static void test_stale_edge(void)
{
    fixture fx;
    imu_sample s;
    fixture_init(&fx);
    CHECK(fixture_start(&fx) == IMU_OK, "init");
    CHECK(imu_read(&fx.dev, 50000, &s) == IMU_OK, "read");
    CHECK(hal_mock_gpio_inject_edge(&fx.gpio, LINE, HAL_EDGE_RISING, fx.clk.now_us + 100u) ==
              HAL_OK,
          "glitch");
    CHECK(imu_read(&fx.dev, 50000, &s) == IMU_ERR_STALE, "stale");
    CHECK(imu_read(&fx.dev, 50000, &s) == IMU_OK, "next sample fine");
    CHECK(fx.dev.errors == 1u, "errors %u", fx.dev.errors);
}

static void test_no_edge(void)
{
    fixture fx;
    imu_sample s;
    fixture_init(&fx);
    imu_model_drop_edges(&fx.model, 0, 1000000);
    CHECK(fixture_start(&fx) == IMU_OK, "init");
    CHECK(imu_read(&fx.dev, 20000, &s) == IMU_ERR_NO_EDGE && fx.dev.last_hal == HAL_ERR_TIMEOUT,
          "timeout");
    CHECK(imu_read(NULL, 20000, &s) == IMU_ERR_ARG && imu_read(&fx.dev, 20000, NULL) == IMU_ERR_ARG,
          "NULL");
}

/* NACKs mid-stream: failures counted, re-init after max_failures, stream resumes. */
static void test_nack_recovery(void)
{
    fixture fx;
    imu_sample s;
    int k;
    int ok_after = 0;
    fixture_init(&fx);
    CHECK(fixture_start(&fx) == IMU_OK, "init");
    for (k = 0; k < 5; k++) {
        CHECK(imu_read(&fx.dev, 20000, &s) == IMU_OK, "read %d", k);
    }
    for (k = 0; k < 3; k++) {
        CHECK(hal_mock_i2c_fail(&fx.bus, (uint32_t)k, HAL_ERR_NACK_DATA, 1) == HAL_OK, "script");
    }
    for (k = 0; k < 3; k++) {
        CHECK(imu_read(&fx.dev, 20000, &s) == IMU_ERR_I2C && fx.dev.last_hal == HAL_ERR_NACK_DATA,
              "failing read %d", k);
    }
    CHECK(fx.dev.fails == 3u && fx.dev.reinits == 0u, "failures counted");
    CHECK(imu_read(&fx.dev, 20000, &s) == IMU_OK, "re-init and read");
    CHECK(fx.dev.reinits == 1u && fx.dev.fails == 0u, "reinits %u", fx.dev.reinits);
    for (k = 0; k < 10; k++) {
        ok_after += imu_read(&fx.dev, 20000, &s) == IMU_OK;
    }
    CHECK(ok_after == 10, "stream resumed: %d", ok_after);

    /* the device vanishes: the re-init fails until it comes back */
    hal_mock_i2c_detach(&fx.model.dev);
    for (k = 0; k < 3; k++) {
        CHECK(imu_read(&fx.dev, 20000, &s) == IMU_ERR_I2C, "read with the device gone %d", k);
    }
    CHECK(imu_read(&fx.dev, 20000, &s) == IMU_ERR_REINIT, "re-init fails");
    CHECK(imu_read(&fx.dev, 20000, &s) == IMU_ERR_REINIT, "re-init fails again");
    hal_mock_i2c_attach(&fx.model.dev);
    CHECK(imu_read(&fx.dev, 20000, &s) == IMU_OK, "back");
    CHECK(fx.dev.reinits == 4u, "reinits %u", fx.dev.reinits);
}

/* Every HAL call of imu_read fails once in turn: an error code, then recovery. */
static void test_read_fault_injection(void)
{
    uint32_t delay;
    for (delay = 0; delay < 40u; delay++) {
        fixture fx;
        hal_fault f;
        hal_fault_i2c wi;
        hal_fault_gpio wg;
        hal_fault_clock wc;
        hal_i2c i2c;
        hal_gpio g;
        hal_clock clock;
        imu_sample s;
        imu_status st;
        uint32_t before;
        fixture_init(&fx);
        hal_fault_init(&f);
        CHECK(hal_fault_wrap_i2c(&wi, &fx.i2c, &f, &i2c) == HAL_OK &&
                  hal_fault_wrap_gpio(&wg, &fx.g, &f, &g) == HAL_OK &&
                  hal_fault_wrap_clock(&wc, &fx.clock, &f, &clock) == HAL_OK,
              "wrap");
        CHECK(imu_init(&fx.dev, &i2c, &g, &clock, &fx.cfg) == IMU_OK, "init");
        before = f.calls;
        hal_fault_arm(&f, delay, 1, HAL_ERR_IO);
        f.calls = before;
        st = imu_read(&fx.dev, 20000, &s);
        if (f.injected == 0u) {
            CHECK(st == IMU_OK, "read without fault: %d", st);
            test_figure("read HAL calls", "%u", delay);
            break;
        }
        CHECK(st == IMU_ERR_I2C || st == IMU_ERR_GPIO || st == IMU_ERR_CLOCK,
              "fault at call %u: %d", delay, st);
        CHECK(imu_read(&fx.dev, 20000, &s) == IMU_OK, "recovers after fault at call %u", delay);
    }
    CHECK(delay < 40u, "read never completed");
}

/* ---- pipeline ---- */

typedef struct {
    double err_incl_max; /* rad */
    double err_full_end; /* rad, full rotation angle at the end */
    double phi_end;      /* rad, XYZ phi at the end (float) */
    double bias_err;     /* rad/s, worst component */
    int outputs;
} pipe_result;

/* Level rest 2 s, rotation about axis at rate for dur, rest 2 s; the model
 * has a gyro bias and noise; runs the float or the fixed pipeline. */
static void run_pipeline(const double axis[3], double rate, double dur, int fixed, pipe_result *r)
{
    fixture fx;
    rot_motion m;
    const double bias[3] = {0.004, -0.006, 0.002};
    fusion_f ff;
    fusion_q fq;
    fusion_config_f cf;
    fusion_config_q cq;
    double t_end;
    int i;
    memset(r, 0, sizeof(*r));
    memset(&m, 0, sizeof(m));
    for (i = 0; i < 3; i++) {
        m.axis[i] = axis[i];
    }
    m.rate = rate;
    m.t_start = T0_US * 1e-6 + 2.0;
    m.dur = dur;
    m.q0[0] = 1.0;
    fixture_init(&fx);
    fx.cfg.gyro_fs = IMU_GYRO_500;
    fx.cfg.acc_fs = IMU_ACC_4G;
    imu_model_set_motion(&fx.model, rot_cb, &m);
    imu_model_set_errors(&fx.model, bias, 0.002, 0.002, 7);
    imu_model_set_jitter(&fx.model, 300);
    fusion_config_default_f(&cf);
    fusion_config_default_q(&cq);
    CHECK(fusion_init_f(&ff, &cf) == FUSION_OK && fusion_init_q(&fq, &cq) == FUSION_OK, "fusion");
    CHECK(fixture_start(&fx) == IMU_OK, "init");
    t_end = m.t_start + dur + 2.0;
    for (;;) {
        imu_model_truth tr;
        double q[4];
        int st;
        double t;
        if (fixed) {
            imu_output_q o;
            st = imu_pipeline_step_q(&fx.dev, &fq, CARDAN_XYZ, 20000, &o);
            for (i = 0; i < 4; i++) {
                q[i] = o.q[i] / 16777216.0;
            }
            t = (double)o.raw.t_us * 1e-6;
            if (st == IMU_OK) {
                r->phi_end = (double)o.ang.phi * (PI / 2147483648.0);
            }
        } else {
            imu_output_f o;
            st = imu_pipeline_step_f(&fx.dev, &ff, CARDAN_XYZ, 20000, &o);
            for (i = 0; i < 4; i++) {
                q[i] = o.q[i];
            }
            t = (double)o.raw.t_us * 1e-6;
            if (st == IMU_OK) {
                r->phi_end = o.ang.phi;
            }
        }
        if (st == 1) {
            continue;
        }
        CHECK(st == IMU_OK, "pipeline step: %d", st);
        if (st != IMU_OK) {
            break;
        }
        rot_truth(&m, t, &tr);
        r->outputs++;
        if (incl_err(q, tr.q) > r->err_incl_max) {
            r->err_incl_max = incl_err(q, tr.q);
        }
        r->err_full_end = quat_angle(q, tr.q);
        if (t > t_end) {
            break;
        }
    }
    for (i = 0; i < 3; i++) {
        double b = fixed ? fq.bias[i] / 16777216.0 : (double)ff.bias[i];
        if (fabs(b - bias[i]) > r->bias_err) {
            r->bias_err = fabs(b - bias[i]);
        }
    }
}

static void test_pipeline_synthetic(void)
{
    static const double axes[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    int a;
    int fixed;
    for (fixed = 0; fixed < 2; fixed++) {
        for (a = 0; a < 3; a++) {
            pipe_result r;
            run_pipeline(axes[a], 30.0 / RAD2DEG, 3.0, fixed, &r); /* 90 deg in 3 s */
            test_figure("pipeline synthetic",
                        "%s axis %d: %d outputs, worst inclination %.3f deg, final error %.3f deg, "
                        "bias error %.2e rad/s",
                        fixed ? "fixed" : "float", a, r.outputs, r.err_incl_max * RAD2DEG,
                        r.err_full_end * RAD2DEG, r.bias_err);
            CHECK(r.outputs > 1300, "outputs %d", r.outputs);
            CHECK(r.err_incl_max < 1.0 / RAD2DEG, "inclination %g deg", r.err_incl_max * RAD2DEG);
            CHECK(r.err_full_end < 1.0 / RAD2DEG, "final orientation %g deg",
                  r.err_full_end * RAD2DEG);
            CHECK(r.bias_err < 5e-4, "bias error %g rad/s", r.bias_err);
            if (a == 0) {
                CHECK(fabs(r.phi_end - PI / 2) < 1.0 / RAD2DEG, "XYZ phi after 90 deg about x: %g",
                      r.phi_end * RAD2DEG);
            }
        }
    }
}

/* Dropped edges and a NACK burst inside the pipeline: reported, absorbed, recovered. */
static void test_pipeline_faults(void)
{
    fixture fx;
    rot_motion m = {{0, 0, 1}, 1.0, 1.2, 3.0, {1, 0, 0, 0}};
    fusion_f ff;
    fusion_config_f cf;
    imu_output_f o;
    uint32_t missed = 0;
    int errors = 0;
    int k;
    fixture_init(&fx);
    fx.cfg.gyro_fs = IMU_GYRO_500;
    imu_model_set_motion(&fx.model, rot_cb, &m);
    imu_model_drop_edges(&fx.model, 300, 4);
    fusion_config_default_f(&cf);
    CHECK(fusion_init_f(&ff, &cf) == FUSION_OK, "fusion");
    CHECK(fixture_start(&fx) == IMU_OK, "init");
    CHECK(imu_pipeline_step_f(NULL, &ff, CARDAN_XYZ, 1000, &o) == IMU_ERR_ARG, "NULL");
    for (k = 0; k < 700; k++) {
        int st;
        if (k == 450) {
            int j;
            for (j = 0; j < 3; j++) {
                CHECK(hal_mock_i2c_fail(&fx.bus, (uint32_t)j, HAL_ERR_NACK_DATA, 3) == HAL_OK,
                      "script");
            }
        }
        st = imu_pipeline_step_f(&fx.dev, &ff, CARDAN_ZYX, 50000, &o);
        if (st == IMU_OK) {
            missed += o.raw.missed;
        } else if (st != 1) {
            errors++;
            CHECK(st == IMU_ERR_I2C, "step %d: %d", k, st);
        }
    }
    CHECK(errors == 3, "errors %d", errors);
    CHECK(fx.dev.reinits == 1u, "reinits %u", fx.dev.reinits);
    /* the dropped edges; the three failed reads are errors and the re-init restarts the stream */
    CHECK(missed == 4u, "missed reported %u", missed);
    {
        imu_model_truth tr;
        double q[4] = {o.q[0], o.q[1], o.q[2], o.q[3]};
        rot_truth(&m, (double)o.raw.t_us * 1e-6, &tr);
        /* heading across the re-init gap is lost; the inclination is not */
        CHECK(incl_err(q, tr.q) < 0.5 / RAD2DEG, "inclination after faults %g deg",
              incl_err(q, tr.q) * RAD2DEG);
    }
    /* fusion rejects a time going backwards: IMU_ERR_FUSION */
    ff.t_prev_us = UINT64_MAX - 1u;
    CHECK(imu_pipeline_step_f(&fx.dev, &ff, CARDAN_ZYX, 20000, &o) == IMU_ERR_FUSION,
          "fusion error");
    CHECK(imu_pipeline_step_f(&fx.dev, &ff, (cardan_seq)99, 20000, &o) != IMU_OK, "bad sequence");
}

/* BROAD replayed through the model at its own timestamps, fixed pipeline. */
#define MAX_ROWS 10000
static imu_model_row rows[MAX_ROWS];
static double rows_q[MAX_ROWS][4];

static void test_pipeline_broad_replay(void)
{
    char path[512];
    char line[1024];
    char why[600];
    FILE *fp = test_open_shared("data/broad_07_fast_rotation_B_excerpt.csv", path, sizeof(path));
    fixture fx;
    fusion_q fq;
    fusion_config_q cq;
    size_t n = 0;
    size_t k;
    double s2 = 0;
    double worst = 0;
    int cnt = 0;
    if (fp == NULL) {
        snprintf(why, sizeof(why), "%s not found (set CARDAN_SHARED_DIR)", path);
        test_skip(why);
        return;
    }
    if (fgets(line, sizeof(line), fp) == NULL) {
        fclose(fp);
        test_skip("empty BROAD file");
        return;
    }
    while (n < MAX_ROWS && fgets(line, sizeof(line), fp) != NULL) {
        double v[18];
        char *p = line;
        int i;
        for (i = 0; i < 18; i++) {
            v[i] = strtod(p, &p);
            if (*p == ',') {
                p++;
            }
        }
        rows[n].t_us = (uint64_t)llround(v[0] * 1e6);
        for (i = 0; i < 3; i++) {
            rows[n].gyro[i] = v[1 + i];
            rows[n].acc[i] = v[4 + i] / 9.80665;
        }
        for (i = 0; i < 4; i++) {
            rows_q[n][i] = v[10 + i];
        }
        n++;
    }
    fclose(fp);
    fixture_init(&fx);
    fx.cfg.gyro_fs = IMU_GYRO_2000;
    fx.cfg.acc_fs = IMU_ACC_16G;
    fx.cfg.dlpf_cfg = 1;
    fx.cfg.smplrt_div = 2; /* nominal 333 Hz: the rows come every 3.5 ms */
    imu_model_set_replay(&fx.model, rows, n);
    fusion_config_default_q(&cq);
    CHECK(fusion_init_q(&fq, &cq) == FUSION_OK, "fusion");
    CHECK(fixture_start(&fx) == IMU_OK, "init");
    for (k = 0; k < n + 10u; k++) {
        imu_output_q o;
        int st = imu_pipeline_step_q(&fx.dev, &fq, CARDAN_ZYX, 100000, &o);
        if (st == IMU_ERR_NO_EDGE) {
            break; /* end of the recording */
        }
        if (st == 1) {
            continue;
        }
        CHECK(st == IMU_OK, "step %zu: %d", k, st);
        if (st == IMU_OK) {
            size_t row = (size_t)(fx.model.latched - 1u);
            double q[4] = {o.q[0] / 16777216.0, o.q[1] / 16777216.0, o.q[2] / 16777216.0,
                           o.q[3] / 16777216.0};
            double e = incl_err(q, rows_q[row]) * RAD2DEG;
            CHECK(o.raw.t_us - fx.model.t0_us == rows[row].t_us - rows[0].t_us,
                  "timestamp of row %zu", row);
            if (rows[row].t_us >= 26500000u) {
                s2 += e * e;
                worst = e > worst ? e : worst;
                cnt++;
            }
        }
    }
    test_figure("BROAD through model, driver and fixed pipeline",
                "%d samples after 26.5 s: RMS %.3f deg, worst %.3f deg, missed %u", cnt,
                cnt > 0 ? sqrt(s2 / cnt) : 0.0, worst, fx.dev.missed);
    CHECK(cnt > 7000, "samples %d", cnt);
    CHECK(cnt > 0 && sqrt(s2 / cnt) < 1.3 * 1.60 && worst<1.3 * 4.59, "RMS %g worst %g", cnt> 0
              ? sqrt(s2 / cnt)
              : 0.0,
          worst);
}

static const test_case cases[] = {
    TEST(test_register_map_facts),
    TEST(test_period),
    TEST(test_init_configures_device),
    TEST(test_init_errors),
    TEST(test_init_fault_injection),
    TEST(test_model_registers),
    TEST(test_model_quantisation),
    TEST(test_read_tilted_at_rest),
    TEST(test_conversions),
    TEST(test_missed_edges),
    TEST(test_lagging_reader),
    TEST(test_stale_edge),
    TEST(test_no_edge),
    TEST(test_nack_recovery),
    TEST(test_read_fault_injection),
    TEST(test_pipeline_synthetic),
    TEST(test_pipeline_faults),
    TEST(test_pipeline_broad_replay),
};

int main(int argc, char **argv)
{
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
