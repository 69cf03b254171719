/* SPDX-License-Identifier: MIT */
/**
 * @file hal_can.h
 * @brief CAN controller: classic and FD frames, acceptance filters, controller state, bus-off
 * recovery.
 *
 * Backend contract: supply `send`, `receive`, `set_filters`, `get_state` and
 * `recover`.  The wrappers have checked frames (hal_can_frame_valid) and
 * arguments.  `send` queues one frame for transmission, waiting up to
 * timeout_us for queue space: HAL_ERR_FULL when there is still none,
 * HAL_ERR_BUS_OFF while bus-off, HAL_ERR_UNSUPPORTED for an FD frame on a
 * classic controller.  `receive` returns the next frame that passes the
 * filters, waiting up to timeout_us (HAL_ERR_TIMEOUT), and stamps it with the
 * backend's clock.  After open every frame is accepted; `set_filters` with
 * n = 0 accepts none.  `get_state` reports the state and the error counters
 * where known.  `recover` asks a bus-off controller to restart.  Missing or
 * downed interfaces are HAL_ERR_NO_DEVICE, anything else HAL_ERR_IO.
 */
#ifndef HAL_INCLUDE_HAL_HAL_CAN_H
#define HAL_INCLUDE_HAL_HAL_CAN_H

#include <stddef.h>
#include <stdint.h>

#include "hal/hal_status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HAL_CAN_FLAG_EXT 0x01u /* 29-bit identifier (else 11-bit) */
#define HAL_CAN_FLAG_FD  0x02u /* CAN FD frame (up to 64 bytes) */
#define HAL_CAN_FLAG_BRS 0x04u /* FD only: bit-rate switch for the data phase */
#define HAL_CAN_FLAG_RTR 0x08u /* classic only: remote transmission request (no data) */
#define HAL_CAN_FLAG_ESI 0x10u /* FD, received only: the sender was error-passive */

#define HAL_CAN_STD_ID_MAX  0x7FFu      /* largest 11-bit identifier */
#define HAL_CAN_EXT_ID_MAX  0x1FFFFFFFu /* largest 29-bit identifier */
#define HAL_CAN_MAX_LEN     8u          /* classic data length, bytes */
#define HAL_CAN_FD_MAX_LEN  64u         /* FD data length, bytes */
#define HAL_CAN_MAX_FILTERS 16u         /* most filters set_filters accepts */

/** One CAN frame. */
typedef struct hal_can_frame {
    uint32_t id;   /* identifier: 0..0x7FF, or 0..0x1FFFFFFF with HAL_CAN_FLAG_EXT */
    uint8_t flags; /* HAL_CAN_FLAG_* */
    uint8_t
        len; /* data bytes: 0..8 classic (RTR: requested length), FD 0..8,12,16,20,24,32,48,64 */
    uint8_t data[HAL_CAN_FD_MAX_LEN]; /* payload, first len bytes valid */
    uint64_t timestamp_us; /* received: when the frame was read, HAL clock microseconds; ignored on
                              send */
} hal_can_frame;

/** Which identifier format a filter matches. */
typedef enum hal_can_filter_fmt {
    HAL_CAN_FILTER_STD = 0, /* 11-bit identifiers only */
    HAL_CAN_FILTER_EXT = 1, /* 29-bit identifiers only */
    HAL_CAN_FILTER_ANY = 2, /* both */
} hal_can_filter_fmt;

/** Acceptance filter: a frame passes when (frame.id & mask) == (id & mask) and its format matches.
 */
typedef struct hal_can_filter {
    uint32_t id;
    uint32_t mask;
    hal_can_filter_fmt fmt;
} hal_can_filter;

/** Controller state (ISO 11898-1 fault confinement). */
typedef enum hal_can_state {
    HAL_CAN_ERROR_ACTIVE = 0,  /* both error counters below 96 */
    HAL_CAN_ERROR_WARNING = 1, /* a counter at 96 or more */
    HAL_CAN_ERROR_PASSIVE = 2, /* a counter at 128 or more */
    HAL_CAN_BUS_OFF = 3,       /* transmit error counter above 255: no traffic until recovered */
} hal_can_state;

/** Controller state and counters. */
typedef struct hal_can_status {
    hal_can_state state;
    uint8_t counters_known; /* 1 when tx_errors and rx_errors are valid */
    uint16_t tx_errors;     /* transmit error counter (TEC) */
    uint16_t rx_errors;     /* receive error counter (REC) */
} hal_can_status;

/** Operations a CAN backend supplies (see the file comment). */
struct hal_can_ops {
    hal_status (*send)(void *ctx, const hal_can_frame *frame, uint32_t timeout_us);
    hal_status (*receive)(void *ctx, hal_can_frame *frame, uint32_t timeout_us);
    hal_status (*set_filters)(void *ctx, const hal_can_filter *filters, size_t n);
    hal_status (*get_state)(void *ctx, hal_can_status *status);
    hal_status (*recover)(void *ctx);
};

/** A CAN controller instance: the backend's ops table and its context (caller-owned). */
typedef struct hal_can {
    const struct hal_can_ops *ops;
    void *ctx;
} hal_can;

/** Returns 1 when len is a valid data length for a frame with these flags, else 0. */
static inline int hal_can_len_valid(uint8_t flags, uint8_t len)
{
    if ((flags & HAL_CAN_FLAG_FD) == 0u || len <= 8u) {
        return len <= 8u;
    }
    return len == 12u || len == 16u || len == 20u || len == 24u || len == 32u || len == 48u ||
           len == 64u;
}

/** Returns 1 when the frame is well formed for sending (id range, flags, length), else 0. */
static inline int hal_can_frame_valid(const hal_can_frame *f)
{
    uint32_t max;
    if (f == NULL || (f->flags & ~(HAL_CAN_FLAG_EXT | HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS |
                                   HAL_CAN_FLAG_RTR | HAL_CAN_FLAG_ESI)) != 0u) {
        return 0;
    }
    max = (f->flags & HAL_CAN_FLAG_EXT) != 0u ? HAL_CAN_EXT_ID_MAX : HAL_CAN_STD_ID_MAX;
    if (f->id > max) {
        return 0;
    }
    if ((f->flags & HAL_CAN_FLAG_FD) != 0u) {
        if ((f->flags & HAL_CAN_FLAG_RTR) != 0u) {
            return 0; /* FD has no remote frames */
        }
    } else if ((f->flags & (HAL_CAN_FLAG_BRS | HAL_CAN_FLAG_ESI)) != 0u) {
        return 0; /* BRS and ESI exist only in FD frames */
    }
    return hal_can_len_valid(f->flags, f->len);
}

/** Returns 1 when the frame passes the filter, else 0. */
static inline int hal_can_filter_match(const hal_can_filter *flt, const hal_can_frame *f)
{
    int ext = (f->flags & HAL_CAN_FLAG_EXT) != 0u;
    if ((flt->fmt == HAL_CAN_FILTER_STD && ext) || (flt->fmt == HAL_CAN_FILTER_EXT && !ext)) {
        return 0;
    }
    return ((f->id ^ flt->id) & flt->mask) == 0u;
}

/**
 * Queues a frame for transmission, waiting up to timeout_us for space.
 * Returns HAL_OK, HAL_ERR_ARG (malformed frame), HAL_ERR_FULL, HAL_ERR_BUS_OFF,
 * HAL_ERR_UNSUPPORTED (FD on a classic controller), HAL_ERR_NO_DEVICE, HAL_ERR_IO.
 */
static inline hal_status hal_can_send(const hal_can *can, const hal_can_frame *frame,
                                      uint32_t timeout_us)
{
    if (can == NULL || can->ops == NULL || frame == NULL || !hal_can_frame_valid(frame) ||
        (frame->flags & HAL_CAN_FLAG_ESI) != 0u) {
        return HAL_ERR_ARG;
    }
    return can->ops->send(can->ctx, frame, timeout_us);
}

/**
 * Receives the next frame passing the filters, waiting up to timeout_us.
 * Returns HAL_OK, HAL_ERR_ARG, HAL_ERR_TIMEOUT, HAL_ERR_BUS_OFF (mock),
 * HAL_ERR_NO_DEVICE, HAL_ERR_IO.
 */
static inline hal_status hal_can_receive(const hal_can *can, hal_can_frame *frame,
                                         uint32_t timeout_us)
{
    if (can == NULL || can->ops == NULL || frame == NULL) {
        return HAL_ERR_ARG;
    }
    return can->ops->receive(can->ctx, frame, timeout_us);
}

/**
 * Replaces the acceptance filters with n (0..HAL_CAN_MAX_FILTERS) filters; a
 * frame is received when it passes any of them, n = 0 receives nothing.
 * Returns HAL_OK, HAL_ERR_ARG (n too large, NULL with n > 0, bad fmt), HAL_ERR_IO.
 */
static inline hal_status hal_can_set_filters(const hal_can *can, const hal_can_filter *filters,
                                             size_t n)
{
    size_t i;
    if (can == NULL || can->ops == NULL || n > HAL_CAN_MAX_FILTERS || (n > 0 && filters == NULL)) {
        return HAL_ERR_ARG;
    }
    for (i = 0; i < n; i++) {
        if ((unsigned)filters[i].fmt > (unsigned)HAL_CAN_FILTER_ANY) {
            return HAL_ERR_ARG;
        }
    }
    return can->ops->set_filters(can->ctx, filters, n);
}

/** Reports the controller state and error counters.  Returns HAL_OK, HAL_ERR_ARG, HAL_ERR_IO. */
static inline hal_status hal_can_get_state(const hal_can *can, hal_can_status *status)
{
    if (can == NULL || can->ops == NULL || status == NULL) {
        return HAL_ERR_ARG;
    }
    return can->ops->get_state(can->ctx, status);
}

/**
 * Restarts a bus-off controller (no effect in other states).  Returns HAL_OK,
 * HAL_ERR_ARG, HAL_ERR_BUS_OFF (restart failed), HAL_ERR_UNSUPPORTED, HAL_ERR_IO.
 */
static inline hal_status hal_can_recover(const hal_can *can)
{
    if (can == NULL || can->ops == NULL) {
        return HAL_ERR_ARG;
    }
    return can->ops->recover(can->ctx);
}

#ifdef __cplusplus
}
#endif

#endif /* HAL_INCLUDE_HAL_HAL_CAN_H */
