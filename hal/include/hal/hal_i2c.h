/* SPDX-License-Identifier: MIT */
/**
 * @file hal_i2c.h
 * @brief I2C master: write, read and write-then-read (repeated start) per 7-bit address.
 *
 * Backend contract: supply one operation, `transfer`, that addresses the
 * device once for writing (wr_len > 0) and/or once for reading (rd_len > 0);
 * when both are present the read follows the write with a repeated start and
 * no stop in between; when both lengths are 0 the transfer is an address-only
 * probe.  The wrappers below have already checked the arguments (address
 * 0..0x7F, lengths 0..HAL_I2C_MAX_LEN, buffers non-NULL where a length is
 * non-zero), so a backend does not repeat those checks.  It must return:
 * HAL_OK; HAL_ERR_NACK_ADDR when the address is not acknowledged;
 * HAL_ERR_NACK_DATA when a written byte is not acknowledged;
 * HAL_ERR_TIMEOUT when the transfer (clock stretching included) exceeds
 * timeout_us; HAL_ERR_BUS on a bus error or lost arbitration;
 * HAL_ERR_UNSUPPORTED when the adapter cannot perform this shape of transfer;
 * HAL_ERR_NO_DEVICE when the adapter is gone; HAL_ERR_IO otherwise.  After a
 * failure the read buffer's content is unspecified.
 */
#ifndef HAL_INCLUDE_HAL_HAL_I2C_H
#define HAL_INCLUDE_HAL_HAL_I2C_H

#include <stddef.h>
#include <stdint.h>

#include "hal/hal_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Largest write part and largest read part of one transfer, bytes. */
#define HAL_I2C_MAX_LEN 256u
/** Largest 7-bit address. */
#define HAL_I2C_ADDR_MAX 0x7Fu

/** Operations an I2C backend supplies (see the file comment). */
struct hal_i2c_ops {
    hal_status (*transfer)(void *ctx, uint8_t addr7, const uint8_t *wr, size_t wr_len, uint8_t *rd,
                           size_t rd_len, uint32_t timeout_us);
};

/** An I2C bus instance: the backend's ops table and its context (caller-owned). */
typedef struct hal_i2c {
    const struct hal_i2c_ops *ops;
    void *ctx;
} hal_i2c;

/** Checks the arguments common to every transfer and runs it (internal to the wrappers). */
static inline hal_status hal_i2c_xfer_(const hal_i2c *bus, uint8_t addr7, const uint8_t *wr,
                                       size_t wr_len, uint8_t *rd, size_t rd_len,
                                       uint32_t timeout_us)
{
    if (bus == NULL || bus->ops == NULL || bus->ops->transfer == NULL || addr7 > HAL_I2C_ADDR_MAX ||
        wr_len > HAL_I2C_MAX_LEN || rd_len > HAL_I2C_MAX_LEN || (wr_len > 0 && wr == NULL) ||
        (rd_len > 0 && rd == NULL)) {
        return HAL_ERR_ARG;
    }
    return bus->ops->transfer(bus->ctx, addr7, wr, wr_len, rd, rd_len, timeout_us);
}

/**
 * Writes len (1..HAL_I2C_MAX_LEN) bytes to addr7 within timeout_us.  For a
 * register device data[0] is the register address.  Returns HAL_OK,
 * HAL_ERR_ARG, or a transfer error (see the file comment).
 */
static inline hal_status hal_i2c_write(const hal_i2c *bus, uint8_t addr7, const uint8_t *data,
                                       size_t len, uint32_t timeout_us)
{
    return len == 0 ? HAL_ERR_ARG : hal_i2c_xfer_(bus, addr7, data, len, NULL, 0, timeout_us);
}

/**
 * Reads len (1..HAL_I2C_MAX_LEN) bytes from addr7 within timeout_us.
 * Returns HAL_OK, HAL_ERR_ARG, or a transfer error (see the file comment).
 */
static inline hal_status hal_i2c_read(const hal_i2c *bus, uint8_t addr7, uint8_t *data, size_t len,
                                      uint32_t timeout_us)
{
    return len == 0 ? HAL_ERR_ARG : hal_i2c_xfer_(bus, addr7, NULL, 0, data, len, timeout_us);
}

/**
 * Writes wr_len bytes, then (repeated start) reads rd_len bytes, both
 * 1..HAL_I2C_MAX_LEN, within timeout_us in total: the register read of a
 * sensor is `hal_i2c_write_read(bus, addr, &reg, 1, buf, n, timeout)`.
 * Returns HAL_OK, HAL_ERR_ARG, or a transfer error (see the file comment).
 */
static inline hal_status hal_i2c_write_read(const hal_i2c *bus, uint8_t addr7, const uint8_t *wr,
                                            size_t wr_len, uint8_t *rd, size_t rd_len,
                                            uint32_t timeout_us)
{
    if (wr_len == 0 || rd_len == 0) {
        return HAL_ERR_ARG;
    }
    return hal_i2c_xfer_(bus, addr7, wr, wr_len, rd, rd_len, timeout_us);
}

/**
 * Addresses addr7 without data (is a device there?).  Returns HAL_OK when it
 * acknowledges, HAL_ERR_NACK_ADDR when not, HAL_ERR_ARG, or another transfer error.
 */
static inline hal_status hal_i2c_probe(const hal_i2c *bus, uint8_t addr7, uint32_t timeout_us)
{
    return hal_i2c_xfer_(bus, addr7, NULL, 0, NULL, 0, timeout_us);
}

#ifdef __cplusplus
}
#endif

#endif /* HAL_INCLUDE_HAL_HAL_I2C_H */
