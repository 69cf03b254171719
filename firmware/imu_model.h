/* SPDX-License-Identifier: MIT */
/**
 * @file imu_model.h
 * @brief Register-level MPU-6050 model for the mock HAL, driven by a motion or by recorded rows.
 *
 * The model is a hal_mock_i2c_dev with a register hook plus the data-ready
 * line of a hal_mock_gpio.  Registers: WHO_AM_I (0x68), PWR_MGMT_1 (reset
 * value 0x40; DEVICE_RESET restores every register and stops sampling;
 * SLEEP stops sampling), SMPLRT_DIV, CONFIG (DLPF_CFG sets the 1 or 8 kHz
 * base rate), GYRO_CONFIG, ACCEL_CONFIG (full scales), INT_PIN_CFG
 * (INT_RD_CLEAR honoured), INT_ENABLE (DATA_RDY_EN drives the line),
 * INT_STATUS (DATA_RDY_INT, cleared on read, or on any read with
 * INT_RD_CLEAR), data 0x3B..0x48 (latched when a burst starts at 0x3A or
 * 0x3B, so one burst is always one sample).  Read-only registers ignore
 * writes.
 *
 * Timing: waking (SLEEP cleared) or changing the rate starts a sample
 * timeline t_k = t_0 + k * period (+ an optional deterministic jitter); the
 * data registers hold the latest sample with t_k <= now.  With DATA_RDY_EN
 * each sample makes a 50 us pulse on the line (rising edge at t_k); edges
 * are injected ahead of time (up to IMU_MODEL_HORIZON samples) whenever the
 * device is accessed or imu_model_pump is called.  Edges can be dropped (a
 * missed interrupt: the data still change).
 *
 * Readings: motion mode: gyro = omega + bias + noise (rad/s, sensor frame);
 * accelerometer = (1 + e) (R(q)^T (a_world - g_world) / g0 + zero_g) + noise (g)
 * (e and zero_g from imu_model_set_acc_errors, none by default), world z up,
 * g_world = (0, 0, -g0), g0 = 9.80665 m/s^2; noise Gaussian from a seeded
 * hash of (seed, sample, channel), so re-reading a sample gives the same
 * bytes.  Replay mode: sample k is row k (gyro rad/s, acc g) at the row's
 * own timestamp (relative to the first row), bias and noise added as set.
 * Values are quantised to the configured full scale (round, saturate at the
 * int16 range).  Host-side (double, libm); no heap.
 */
#ifndef FIRMWARE_IMU_MODEL_H
#define FIRMWARE_IMU_MODEL_H

#include <stddef.h>
#include <stdint.h>

#include "hal_mock.h"

#ifdef __cplusplus
extern "C" {
#endif

#define IMU_MODEL_G0      9.80665 /* standard gravity, m/s^2 */
#define IMU_MODEL_HORIZON 24u     /* samples whose edges are queued ahead */
#define IMU_MODEL_TEMP_C  25.0    /* temperature reported, degrees C */

/** The motion at one instant. */
typedef struct {
    double q[4];         /* sensor relative to world (cardan.h convention), unit */
    double omega[3];     /* angular velocity, sensor frame, rad/s */
    double acc_world[3]; /* linear acceleration of the sensor, world frame, m/s^2 */
} imu_model_truth;

/** A motion: fills *out for time t_s (virtual clock, seconds). */
typedef void (*imu_model_motion)(void *user, double t_s, imu_model_truth *out);

/** A recorded row for replay. */
typedef struct {
    uint64_t t_us;  /* its timestamp, microseconds (any origin, increasing) */
    double gyro[3]; /* rad/s */
    double acc[3];  /* g */
} imu_model_row;

/** Model state (caller-owned). */
typedef struct {
    hal_mock_i2c_dev dev;
    hal_mock_gpio *gpio;
    hal_mock_clock *clock;
    uint32_t line;
    imu_model_motion motion;
    void *motion_user;
    const imu_model_row *rows;
    size_t nrows;
    double gyro_bias[3];  /* rad/s */
    double gyro_noise;    /* rad/s, standard deviation */
    double acc_noise;     /* g, standard deviation */
    double acc_zero_g[3]; /* g, zero-g offset of each axis */
    double acc_sens_err;  /* relative sensitivity error: acc = (1 + e) (true + zero-g) */
    uint64_t seed;
    uint32_t jitter_us;  /* edges and samples move by up to +-jitter_us */
    uint64_t drop_first; /* first sample whose edge is dropped */
    uint64_t drop_count; /* number of dropped edges from drop_first */
    uint8_t running;     /* 1 while sampling */
    uint64_t t0_us;      /* time of sample 0 */
    uint64_t next_edge;  /* next sample whose edge is to be injected */
    uint64_t cleared;    /* 1 + the sample whose DATA_RDY was cleared (0: none) */
    uint32_t edges;      /* edges injected */
    uint32_t dropped;    /* edges dropped */
    uint32_t latches;    /* data latches (bursts) */
    uint64_t latched;    /* 1 + sample in the data registers (0: none) */
} imu_model;

/**
 * Initialises the model at addr7 on the mock bus i2c, with its data-ready
 * output on line of gpio, on clock; registers at their reset values, no
 * motion (at rest, level: identity orientation), no errors.
 * Returns HAL_OK, HAL_ERR_ARG, or hal_mock_i2c_add's codes.
 */
hal_status imu_model_init(imu_model *m, hal_mock_i2c *i2c, hal_mock_gpio *gpio, uint32_t line,
                          hal_mock_clock *clock, uint8_t addr7);
/** Drives the model by a motion (NULL: at rest, identity).  Leaves replay mode. */
void imu_model_set_motion(imu_model *m, imu_model_motion motion, void *user);
/** Replays n rows (kept by the caller) instead of a motion; sampling ends after the last. */
void imu_model_set_replay(imu_model *m, const imu_model_row *rows, size_t n);
/** Sets the gyro bias (rad/s, 3 values or NULL for none), noise levels and the noise seed. */
void imu_model_set_errors(imu_model *m, const double gyro_bias[3], double gyro_noise,
                          double acc_noise, uint64_t seed);
/** Accelerometer errors: zero-g offsets (g, 3 values or NULL for none) and the relative
 * sensitivity error (e.g. 0.03 for +3 %); the reading is (1 + sens_err) (true + zero_g). */
void imu_model_set_acc_errors(imu_model *m, const double zero_g[3], double sens_err);
/** Jitter of the sample instants: uniform within +-us (less than half a period). */
void imu_model_set_jitter(imu_model *m, uint32_t us);
/** Drops the edges of samples first .. first + count - 1 (counting from the timeline start). */
void imu_model_drop_edges(imu_model *m, uint64_t first, uint64_t count);
/** Queues the edges due up to IMU_MODEL_HORIZON samples ahead of now. */
void imu_model_pump(imu_model *m);
/** Nominal sample period of the current configuration, microseconds (not rounded). */
double imu_model_period_us(const imu_model *m);
/** Time of sample k of the current timeline, microseconds. */
uint64_t imu_model_sample_time(const imu_model *m, uint64_t k);

#ifdef __cplusplus
}
#endif

#endif /* FIRMWARE_IMU_MODEL_H */
