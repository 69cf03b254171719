/* SPDX-License-Identifier: MIT */
/**
 * @file test_mcu_i2c.c
 * @brief The STM32 I2C master driver against a simulated I2C block (ISR flags set like the
 *        hardware on each register poll), a register-file slave with injected NACKs, lost
 *        arbitration, bus errors and stalls, and a slave stuck holding SDA for the bus clear.
 */
#include <stdint.h>
#include <string.h>

#include "mcu_sim_clock.h"
#include "testlib.h"

#include "hal/hal_i2c.h"
#include "mcu_i2c.h"
#include "mcu_regs.h"

#define SCL_PIN  8u
#define SDA_PIN  9u
#define AF_I2C   4u
#define SENTINEL 0x100u /* TXDR holds 8 bits: the simulation marks "consumed" with bit 8 */

typedef enum { ST_IDLE, ST_TX, ST_RX, ST_WAIT_RESTART } sim_state;

typedef struct {
    uint32_t i2c[I2C_NREGS];
    uint32_t gpio[GPIO_NREGS];
    /* slave */
    uint8_t addr;
    int present;
    int nack_addr_read;    /* NACK the address of reads only */
    long nack_data_at;     /* written byte index of the transfer NACKed; -1 none */
    long arlo_at, berr_at; /* written byte index at which arbitration is lost / bus error */
    int stall;             /* slave stretches SCL for ever after the START */
    long hw_timeout_polls; /* polls of a started transfer until ISR.TIMEOUT; -1 never */
    uint8_t mem[512];
    uint32_t ptr;
    int ptr_set;
    long tx_index; /* bytes written in the current transfer */
    /* block state */
    sim_state st;
    uint32_t left;
    int rx_presented;
    int starts, restarts, stops;
    /* bus clear */
    int sda_stuck;     /* slave holds SDA low */
    int release_after; /* ... until it has seen this many SCL rising edges (0: never) */
    int scl_held;      /* SCL shorted low */
    int pulses, stop_conditions;
    int scl, sda;
    /* clock */
    mcu_sim_clock clock; /* now_us steps 1 us a read */
    long polls;
} sim;

static sim S;

static void end_stop(sim *s)
{
    s->i2c[I2C_ISR] |= I2C_ISR_STOPF;
    s->i2c[I2C_ISR] &= ~I2C_ISR_BUSY;
    s->st = ST_IDLE;
    s->stops++;
}

static void chunk_end(sim *s)
{
    uint32_t cr2 = s->i2c[I2C_CR2];
    if (cr2 & I2C_CR2_RELOAD) {
        s->i2c[I2C_ISR] |= I2C_ISR_TCR;
        s->i2c[I2C_CR2] &= ~(255u << I2C_CR2_NBYTES_POS); /* marker: the driver reloads */
    } else if (cr2 & I2C_CR2_AUTOEND) {
        end_stop(s);
    } else {
        s->i2c[I2C_ISR] |= I2C_ISR_TC;
        s->st = ST_WAIT_RESTART;
    }
}

static void present(sim *s)
{
    s->i2c[I2C_RXDR] = s->mem[s->ptr % sizeof s->mem];
    s->ptr++;
    s->i2c[I2C_ISR] |= I2C_ISR_RXNE;
    s->rx_presented = 1;
}

static void lost(sim *s, uint32_t flag)
{
    s->i2c[I2C_ISR] |= flag;
    s->i2c[I2C_ISR] &= ~I2C_ISR_BUSY;
    s->st = ST_IDLE;
}

static int pin_mode(const sim *s, uint32_t pin)
{
    return (int)((s->gpio[GPIO_MODER] >> (2u * pin)) & 3u);
}

/* Open-drain pins as GPIO or under the block (which releases the lines when idle). */
static void lines(sim *s)
{
    uint32_t *g = s->gpio;
    if (g[GPIO_BSRR] != 0u) {
        g[GPIO_ODR] |= g[GPIO_BSRR] & 0xFFFFu;
        g[GPIO_ODR] &= ~(g[GPIO_BSRR] >> 16);
        g[GPIO_BSRR] = 0;
    }
    int scl_out =
        pin_mode(s, SCL_PIN) == (int)GPIO_MODE_OUTPUT ? (int)((g[GPIO_ODR] >> SCL_PIN) & 1u) : 1;
    int sda_out =
        pin_mode(s, SDA_PIN) == (int)GPIO_MODE_OUTPUT ? (int)((g[GPIO_ODR] >> SDA_PIN) & 1u) : 1;
    int scl = scl_out && !s->scl_held;
    if (!s->scl && scl) {
        s->pulses++;
        if (s->sda_stuck && s->release_after > 0 && s->pulses >= s->release_after) {
            s->sda_stuck = 0;
        }
    }
    int sda = sda_out && !s->sda_stuck;
    if (scl && s->scl && !s->sda && sda) {
        s->stop_conditions++;
    }
    s->scl = scl;
    s->sda = sda;
    g[GPIO_IDR] = ((uint32_t)scl << SCL_PIN) | ((uint32_t)sda << SDA_PIN);
}

static void hook(void *arg)
{
    sim *s = arg;
    uint32_t *r = s->i2c;
    s->polls++;
    lines(s);
    if (r[I2C_ICR] != 0u) {
        r[I2C_ISR] &= ~r[I2C_ICR];
        r[I2C_ICR] = 0;
    }
    if (!(r[I2C_CR1] & I2C_CR1_PE)) {
        r[I2C_ISR] = I2C_ISR_TXE; /* software reset: state machine and flags cleared */
        s->st = ST_IDLE;
        return;
    }
    if (s->sda_stuck || s->scl_held) {
        r[I2C_ISR] |= I2C_ISR_BUSY; /* the block sees a START-like low line */
    }
    if (s->hw_timeout_polls >= 0 && s->st != ST_IDLE && --s->hw_timeout_polls == 0) {
        r[I2C_ISR] |= I2C_ISR_TIMEOUT;
    }
    if (r[I2C_CR2] & I2C_CR2_START) {
        uint32_t cr2 = r[I2C_CR2];
        int rd = (cr2 & I2C_CR2_RD_WRN) != 0u;
        uint8_t a = (uint8_t)((cr2 >> 1) & 0x7Fu);
        r[I2C_CR2] &= ~I2C_CR2_START;
        r[I2C_ISR] &= ~(I2C_ISR_TC | I2C_ISR_TXIS | I2C_ISR_RXNE);
        if (s->st == ST_WAIT_RESTART) {
            s->restarts++;
        } else {
            s->starts++;
            s->tx_index = 0;
            s->ptr_set = 0;
        }
        r[I2C_ISR] |= I2C_ISR_BUSY;
        if (s->stall) {
            s->st = ST_TX; /* the slave holds SCL low: nothing more happens */
            return;
        }
        if (!s->present || a != s->addr || (rd && s->nack_addr_read)) {
            r[I2C_ISR] |= I2C_ISR_NACKF;
            end_stop(s);
            return;
        }
        s->st = rd ? ST_RX : ST_TX;
        s->left = (cr2 >> I2C_CR2_NBYTES_POS) & 255u;
        if (s->left == 0u) {
            chunk_end(s);
        } else if (rd) {
            present(s);
        } else {
            r[I2C_TXDR] = SENTINEL;
            r[I2C_ISR] |= I2C_ISR_TXIS;
        }
        return;
    }
    if (s->stall) {
        return;
    }
    if (r[I2C_CR2] & I2C_CR2_STOP) {
        r[I2C_CR2] &= ~I2C_CR2_STOP;
        end_stop(s);
        return;
    }
    if ((r[I2C_ISR] & I2C_ISR_TCR) && ((r[I2C_CR2] >> I2C_CR2_NBYTES_POS) & 255u) != 0u) {
        r[I2C_ISR] &= ~I2C_ISR_TCR;
        s->left = (r[I2C_CR2] >> I2C_CR2_NBYTES_POS) & 255u;
        if (s->st == ST_RX) {
            present(s);
        } else {
            r[I2C_TXDR] = SENTINEL;
            r[I2C_ISR] |= I2C_ISR_TXIS;
        }
        return;
    }
    if (s->st == ST_TX && (r[I2C_ISR] & I2C_ISR_TXIS) && r[I2C_TXDR] != SENTINEL) {
        uint8_t b = (uint8_t)r[I2C_TXDR];
        long idx = s->tx_index++;
        r[I2C_TXDR] = SENTINEL;
        r[I2C_ISR] &= ~I2C_ISR_TXIS;
        if (idx == s->arlo_at) {
            lost(s, I2C_ISR_ARLO);
            return;
        }
        if (idx == s->berr_at) {
            lost(s, I2C_ISR_BERR);
            return;
        }
        if (idx == s->nack_data_at) {
            r[I2C_ISR] |= I2C_ISR_NACKF;
            end_stop(s);
            return;
        }
        if (!s->ptr_set) {
            s->ptr = b;
            s->ptr_set = 1;
        } else {
            s->mem[s->ptr % sizeof s->mem] = b;
            s->ptr++;
        }
        if (--s->left > 0u) {
            r[I2C_ISR] |= I2C_ISR_TXIS;
        } else {
            chunk_end(s);
        }
        return;
    }
    if (s->st == ST_RX && s->rx_presented) {
        /* The driver read RXDR in the iteration that saw RXNE. */
        s->rx_presented = 0;
        r[I2C_ISR] &= ~I2C_ISR_RXNE;
        if (--s->left > 0u) {
            present(s);
        } else {
            chunk_end(s);
        }
    }
}

static mcu_i2c D;
static hal_i2c BUS;

static void setup(void)
{
    memset(&S, 0, sizeof S);
    S.addr = 0x28;
    S.present = 1;
    S.nack_data_at = -1;
    S.arlo_at = -1;
    S.berr_at = -1;
    S.hw_timeout_polls = -1;
    S.clock.step = 1;
    S.scl = 1;
    S.sda = 1;
    S.i2c[I2C_ISR] = I2C_ISR_TXE;
    S.gpio[GPIO_IDR] = (1u << SCL_PIN) | (1u << SDA_PIN);
    for (unsigned i = 0; i < sizeof S.mem; i++) {
        S.mem[i] = (uint8_t)(i * 7u + 3u);
    }
    mcu_i2c_config cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.i2c = S.i2c;
    cfg.scl_port = S.gpio;
    cfg.sda_port = S.gpio;
    cfg.scl_pin = SCL_PIN;
    cfg.sda_pin = SDA_PIN;
    cfg.af = AF_I2C;
    cfg.kernel_hz = 16000000u;
    cfg.bus_hz = 400000u;
    cfg.clock.ops = &mcu_sim_clock_ops;
    cfg.clock.ctx = &S.clock;
    cfg.hook = hook;
    cfg.arg = &S;
    CHECK(mcu_i2c_init(&D, &cfg, &BUS) == HAL_OK, "init");
}

/* ---- TIMINGR against UM10204 and the reference manual's formulas ------------------------ */

typedef struct {
    long double t_low, t_high, t_su, t_hd_max, t_r, t_f; /* seconds */
} mode_t_;

static int mode_of(uint32_t bus, mode_t_ *m)
{
    /* UM10204 rev 7, table 10 (characteristics of the SDA and SCL bus lines). */
    if (bus == 100000u) {
        *m = (mode_t_){4.7e-6L, 4.0e-6L, 250e-9L, 3.45e-6L, 1000e-9L, 300e-9L};
    } else if (bus == 400000u) {
        *m = (mode_t_){1.3e-6L, 0.6e-6L, 100e-9L, 0.9e-6L, 300e-9L, 300e-9L};
    } else if (bus == 1000000u) {
        *m = (mode_t_){0.5e-6L, 0.26e-6L, 50e-9L, 0.45e-6L, 120e-9L, 120e-9L};
    } else {
        return 0;
    }
    return 1;
}

/* Checks one TIMINGR: 0 when it meets every constraint; *f_est receives the SCL frequency with
 * the synchronisation delays at their minimum (tAF 50 ns + 2 kernel clocks per edge). */
static int timing_violations(uint32_t t, uint32_t fk, uint32_t bus, long double *f_est,
                             int strict_hold)
{
    mode_t_ m;
    if (!mode_of(bus, &m)) {
        return 99;
    }
    long double tk = 1.0L / fk;
    long double tp = ((t >> 28) + 1u) * tk;
    long double scll = ((t & 0xFFu) + 1u) * tp;
    long double sclh = (((t >> 8) & 0xFFu) + 1u) * tp;
    long double sdadel = ((t >> 16) & 0xFu) * tp;
    long double scldel = (((t >> 20) & 0xFu) + 1u) * tp;
    int bad = 0;
    bad += scll + 1e-15L < m.t_low;
    bad += sclh + 1e-15L < m.t_high;
    bad += scldel + 1e-15L < m.t_r + m.t_su;
    bad += sdadel + 1e-15L < m.t_f - 50e-9L - 3 * tk;
    if (strict_hold && m.t_hd_max - 260e-9L - 4 * tk >= 0) {
        bad += sdadel > m.t_hd_max - 260e-9L - 4 * tk + 1e-15L;
    }
    *f_est = 1.0L / (scll + sclh + 2 * (50e-9L + 2 * tk));
    return bad;
}

static void test_timing(void)
{
    static const uint32_t clocks[] = {4000000u,  8000000u,  16000000u, 24000000u,
                                      48000000u, 64000000u, 80000000u, 100000000u};
    static const uint32_t buses[] = {100000u, 400000u, 1000000u};
    for (unsigned i = 0; i < TEST_COUNT(clocks); i++) {
        for (unsigned j = 0; j < TEST_COUNT(buses); j++) {
            uint32_t t = 0;
            hal_status st = mcu_i2c_timing(clocks[i], buses[j], &t);
            /* Every mode from 16 MHz up; slower kernel clocks may be refused, never wrong. */
            if (clocks[i] < 16000000u && st == HAL_ERR_UNSUPPORTED) {
                test_figure("timingr_unsupported", "%u Hz kernel, %u Hz bus", clocks[i], buses[j]);
                continue;
            }
            CHECK(st == HAL_OK, "%u Hz / %u: %d", clocks[i], buses[j], st);
            long double f = 0;
            int bad = timing_violations(t, clocks[i], buses[j], &f, 1);
            CHECK(bad == 0, "%u Hz / %u: 0x%08X violates %d constraints", clocks[i], buses[j], t,
                  bad);
            CHECK(f <= buses[j] * 1.0000001L && f >= buses[j] * 0.8L, "%u Hz / %u: SCL %.0Lf Hz",
                  clocks[i], buses[j], f);
            if (clocks[i] == 16000000u) {
                test_figure("timingr_16MHz", "%u Hz: 0x%08X, SCL %.0Lf Hz (min sync)", buses[j], t,
                            f);
            }
        }
    }
    /* The checker accepts the reference manual's examples for a 16 MHz kernel clock (RM0440
     * table "Examples of timing settings for fI2CCLK = 16 MHz"): Sm PRESC 3, SCLL 0x13, SCLH
     * 0xF, SDADEL 2, SCLDEL 4.  (Its Fm example, SCLL 9 at PRESC 1, counts the
     * synchronisation delay into tLOW, 1.25 us + sync; the checker and the driver do not.) */
    long double f = 0;
    CHECK(timing_violations(0x30420F13u, 16000000u, 100000u, &f, 1) == 0, "RM Sm example");
    /* (The manual's examples reach their nominal rate only with the SCL rise time counted:
     * 107 kHz for the Sm example with zero rise time; the driver never exceeds the rate.)
     * The checker refuses settings that break a minimum by one step: */
    CHECK(timing_violations(0x30420F11u, 16000000u, 100000u, &f, 1) != 0, "SCLL one short");
    CHECK(timing_violations(0x30320F13u, 16000000u, 100000u, &f, 1) != 0, "SCLDEL one short");
    CHECK(timing_violations(0x30400F13u, 16000000u, 100000u, &f, 1) != 0, "SDADEL 0");
    uint32_t t = 0;
    CHECK(mcu_i2c_timing(16000000u, 300000u, &t) == HAL_ERR_ARG, "300 kHz");
    CHECK(mcu_i2c_timing(1000000u, 100000u, &t) == HAL_ERR_ARG, "1 MHz kernel");
    CHECK(mcu_i2c_timing(200000000u, 100000u, &t) == HAL_ERR_ARG, "200 MHz kernel");
    CHECK(mcu_i2c_timing(16000000u, 100000u, NULL) == HAL_ERR_ARG, "NULL");
}

static void test_init_registers(void)
{
    setup();
    uint32_t t = 0;
    CHECK(mcu_i2c_timing(16000000u, 400000u, &t) == HAL_OK, "timing");
    CHECK(S.i2c[I2C_TIMINGR] == t, "TIMINGR 0x%08X", S.i2c[I2C_TIMINGR]);
    CHECK(S.i2c[I2C_CR1] == I2C_CR1_PE, "CR1 0x%X", S.i2c[I2C_CR1]);
    /* 25 ms of SCL low at 16 MHz: (TIMEOUTA + 1) * 2048 / 16 MHz = 25 ms -> 194.3, rounded down. */
    CHECK(S.i2c[I2C_TIMEOUTR] == (I2C_TIMEOUTR_TIMOUTEN | 194u), "TIMEOUTR 0x%X",
          S.i2c[I2C_TIMEOUTR]);
    CHECK(pin_mode(&S, SCL_PIN) == 2 && pin_mode(&S, SDA_PIN) == 2, "pins AF");
    CHECK((S.gpio[GPIO_OTYPER] & ((1u << SCL_PIN) | (1u << SDA_PIN))) ==
              ((1u << SCL_PIN) | (1u << SDA_PIN)),
          "open drain");
    CHECK(S.gpio[GPIO_AFRH] == ((AF_I2C << 0) | (AF_I2C << 4)), "AFRH 0x%X", S.gpio[GPIO_AFRH]);
    mcu_i2c_config bad = D.cfg;
    hal_i2c out;
    mcu_i2c d2;
    bad.scl_pin = 16;
    CHECK(mcu_i2c_init(&d2, &bad, &out) == HAL_ERR_ARG, "pin 16");
    bad = D.cfg;
    bad.bus_hz = 123;
    CHECK(mcu_i2c_init(&d2, &bad, &out) == HAL_ERR_ARG, "bus rate");
    bad = D.cfg;
    bad.clock.ops = NULL;
    CHECK(mcu_i2c_init(&d2, &bad, &out) == HAL_ERR_ARG, "no clock");
    CHECK(mcu_i2c_init(NULL, &D.cfg, &out) == HAL_ERR_ARG, "NULL");
}

static void test_write(void)
{
    setup();
    const uint8_t msg[4] = {0x3D, 0x0C, 0x55, 0xAA};
    CHECK(hal_i2c_write(&BUS, 0x28, msg, 4, 1000) == HAL_OK, "write");
    CHECK(S.mem[0x3D] == 0x0C && S.mem[0x3E] == 0x55 && S.mem[0x3F] == 0xAA, "slave got it");
    CHECK(S.starts == 1 && S.restarts == 0 && S.stops == 1, "START %d RESTART %d STOP %d", S.starts,
          S.restarts, S.stops);
    hook(&S); /* the hardware clears on the ICR write */
    CHECK((S.i2c[I2C_ISR] & I2C_ISR_STOPF) == 0u, "STOPF cleared");
    CHECK(((S.i2c[I2C_CR2] >> I2C_CR2_NBYTES_POS) & 255u) == 4u, "NBYTES");
    CHECK((S.i2c[I2C_CR2] & I2C_CR2_AUTOEND) != 0u, "AUTOEND");
    CHECK(((S.i2c[I2C_CR2] >> 1) & 0x7Fu) == 0x28u && !(S.i2c[I2C_CR2] & I2C_CR2_RD_WRN),
          "SADD write");
}

static void test_write_read(void)
{
    setup();
    uint8_t reg = 0x20;
    uint8_t buf[8] = {0};
    CHECK(hal_i2c_write_read(&BUS, 0x28, &reg, 1, buf, 8, 1000) == HAL_OK, "write_read");
    int bad = 0;
    for (unsigned i = 0; i < 8; i++) {
        bad += buf[i] != (uint8_t)((0x20u + i) * 7u + 3u);
    }
    CHECK(bad == 0, "%d bytes wrong", bad);
    CHECK(S.starts == 1 && S.restarts == 1 && S.stops == 1, "START %d RESTART %d STOP %d", S.starts,
          S.restarts, S.stops);
    CHECK(S.i2c[I2C_CR2] & I2C_CR2_RD_WRN, "read direction");
    /* plain read continues at the slave's pointer */
    CHECK(hal_i2c_read(&BUS, 0x28, buf, 2, 1000) == HAL_OK, "read");
    CHECK(buf[0] == (uint8_t)(0x28u * 7u + 3u), "read 0x%02X", buf[0]);
}

static void test_long_transfers(void)
{
    setup();
    uint8_t wr[256], rd[256];
    wr[0] = 0x00;
    for (unsigned i = 1; i < 256; i++) {
        wr[i] = (uint8_t)(i ^ 0x5Au);
    }
    CHECK(hal_i2c_write(&BUS, 0x28, wr, 256, 100000) == HAL_OK, "256-byte write (RELOAD)");
    int bad = 0;
    for (unsigned i = 1; i < 256; i++) {
        bad += S.mem[i - 1] != wr[i];
    }
    CHECK(bad == 0, "%d bytes wrong", bad);
    uint8_t reg = 0;
    CHECK(hal_i2c_write_read(&BUS, 0x28, &reg, 1, rd, 256, 100000) == HAL_OK, "256-byte read");
    bad = 0;
    for (unsigned i = 0; i < 256; i++) {
        bad += rd[i] != S.mem[i];
    }
    CHECK(bad == 0, "%d bytes wrong", bad);
    /* 255 fits one NBYTES load */
    CHECK(hal_i2c_read(&BUS, 0x28, rd, 255, 100000) == HAL_OK, "255-byte read");
}

static void test_probe(void)
{
    setup();
    CHECK(hal_i2c_probe(&BUS, 0x28, 1000) == HAL_OK, "present");
    CHECK(((S.i2c[I2C_CR2] >> I2C_CR2_NBYTES_POS) & 255u) == 0u, "NBYTES 0");
    CHECK(hal_i2c_probe(&BUS, 0x29, 1000) == HAL_ERR_NACK_ADDR, "absent");
    CHECK(S.stops == 2, "STOP after each: %d", S.stops);
}

static void test_nack(void)
{
    setup();
    uint8_t msg[5] = {1, 2, 3, 4, 5};
    uint8_t buf[4];
    S.present = 0;
    CHECK(hal_i2c_write(&BUS, 0x28, msg, 5, 1000) == HAL_ERR_NACK_ADDR, "write addr");
    CHECK(hal_i2c_read(&BUS, 0x28, buf, 4, 1000) == HAL_ERR_NACK_ADDR, "read addr");
    CHECK(hal_i2c_write_read(&BUS, 0x28, msg, 1, buf, 4, 1000) == HAL_ERR_NACK_ADDR, "wr addr");
    S.present = 1;
    S.nack_addr_read = 1;
    CHECK(hal_i2c_write_read(&BUS, 0x28, msg, 1, buf, 4, 1000) == HAL_ERR_NACK_ADDR,
          "address of the read part");
    S.nack_addr_read = 0;
    for (long k = 0; k < 5; k++) {
        S.nack_data_at = k;
        int stops = S.stops;
        hal_status st = hal_i2c_write(&BUS, 0x28, msg, 5, 1000);
        CHECK(st == HAL_ERR_NACK_DATA, "byte %ld: %d", k, st);
        CHECK(S.stops == stops + 1, "STOP after the NACK of byte %ld", k);
        hook(&S);
        CHECK((S.i2c[I2C_ISR] & (I2C_ISR_NACKF | I2C_ISR_STOPF)) == 0u, "flags cleared");
    }
    S.nack_data_at = -1;
    CHECK(hal_i2c_write(&BUS, 0x28, msg, 5, 1000) == HAL_OK, "next transfer fine");
}

static void test_bus_errors(void)
{
    setup();
    uint8_t msg[3] = {1, 2, 3};
    for (long k = 0; k < 3; k++) {
        S.arlo_at = k;
        uint32_t resets = D.resets;
        CHECK(hal_i2c_write(&BUS, 0x28, msg, 3, 1000) == HAL_ERR_BUS, "ARLO at %ld", k);
        CHECK(D.resets == resets + 1u, "block reset");
        S.arlo_at = -1;
        S.berr_at = k;
        CHECK(hal_i2c_write(&BUS, 0x28, msg, 3, 1000) == HAL_ERR_BUS, "BERR at %ld", k);
        S.berr_at = -1;
    }
    CHECK((S.i2c[I2C_CR1] & I2C_CR1_PE) != 0u, "enabled again");
    CHECK(hal_i2c_write(&BUS, 0x28, msg, 3, 1000) == HAL_OK, "next transfer fine");
}

static void test_timeouts(void)
{
    setup();
    uint8_t buf[4];
    S.stall = 1;
    uint64_t t0 = S.clock.now;
    CHECK(hal_i2c_read(&BUS, 0x28, buf, 4, 500) == HAL_ERR_TIMEOUT, "stalled");
    uint64_t spent = S.clock.now - t0;
    CHECK(spent >= 500 && spent < 520, "gave up after %llu us", (unsigned long long)spent);
    CHECK((S.i2c[I2C_CR1] & I2C_CR1_PE) != 0u && D.resets == 1u, "reset after the timeout");
    S.stall = 0;
    CHECK(hal_i2c_read(&BUS, 0x28, buf, 4, 500) == HAL_OK, "next transfer fine");
    /* the hardware SCL-low timeout comes first */
    S.hw_timeout_polls = 5;
    t0 = S.clock.now;
    S.stall = 1;
    CHECK(hal_i2c_read(&BUS, 0x28, buf, 4, 100000) == HAL_ERR_TIMEOUT, "TIMEOUT flag");
    CHECK(S.clock.now - t0 < 100, "before the caller's deadline");
    S.stall = 0;
    S.hw_timeout_polls = -1;
    /* a failing clock is reported as it is */
    mcu_sim_clock_fail_after(&S.clock, 0);
    CHECK(hal_i2c_read(&BUS, 0x28, buf, 4, 1000) == HAL_ERR_IO, "clock at start");
    mcu_sim_clock_fail_after(&S.clock, 1);
    S.stall = 1;
    CHECK(hal_i2c_read(&BUS, 0x28, buf, 4, 1000) == HAL_ERR_IO, "clock mid-transfer");
}

static void test_bus_clear(void)
{
    for (int k = 1; k <= 9; k++) {
        setup();
        S.sda_stuck = 1;
        S.release_after = k;
        uint8_t buf[2];
        uint8_t reg = 0x10;
        hal_status st = hal_i2c_write_read(&BUS, 0x28, &reg, 1, buf, 2, 100000);
        CHECK(st == HAL_OK, "released after %d pulses: %d", k, st);
        CHECK(D.recoveries == 1u, "one bus clear");
        CHECK(S.pulses >= k && S.pulses <= 10, "%d pulses", S.pulses);
        CHECK(S.stop_conditions >= 1, "STOP sent");
        CHECK(pin_mode(&S, SCL_PIN) == 2 && pin_mode(&S, SDA_PIN) == 2, "pins back to AF");
        CHECK(S.gpio[GPIO_AFRH] == ((AF_I2C << 0) | (AF_I2C << 4)), "AF number kept");
    }
    setup();
    S.sda_stuck = 1;
    S.release_after = 0; /* never */
    uint8_t b = 0;
    CHECK(hal_i2c_read(&BUS, 0x28, &b, 1, 100000) == HAL_ERR_BUS, "SDA stuck for good");
    CHECK(S.starts == 0, "no START on a stuck bus");
    setup();
    S.scl_held = 1;
    CHECK(hal_i2c_read(&BUS, 0x28, &b, 1, 100000) == HAL_ERR_BUS, "SCL held low");
    CHECK(mcu_i2c_recover(NULL) == HAL_ERR_ARG, "NULL");
}

static void test_args(void)
{
    setup();
    uint8_t b[2] = {0, 0};
    CHECK(mcu_i2c_transfer(NULL, 0x28, b, 1, NULL, 0, 10) == HAL_ERR_ARG, "NULL dev");
    CHECK(mcu_i2c_transfer(&D, 0x80, b, 1, NULL, 0, 10) == HAL_ERR_ARG, "address");
    CHECK(mcu_i2c_transfer(&D, 0x28, NULL, 1, NULL, 0, 10) == HAL_ERR_ARG, "NULL wr");
    CHECK(mcu_i2c_transfer(&D, 0x28, NULL, 0, NULL, 1, 10) == HAL_ERR_ARG, "NULL rd");
    CHECK(mcu_i2c_transfer(&D, 0x28, b, 257, NULL, 0, 10) == HAL_ERR_ARG, "too long");
    CHECK(S.starts == 0, "nothing on the bus");
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {
        TEST(test_timing),     TEST(test_init_registers), TEST(test_write),
        TEST(test_write_read), TEST(test_long_transfers), TEST(test_probe),
        TEST(test_nack),       TEST(test_bus_errors),     TEST(test_timeouts),
        TEST(test_bus_clear),  TEST(test_args),
    };
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
