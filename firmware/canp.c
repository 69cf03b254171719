/* SPDX-License-Identifier: MIT */
/**
 * @file canp.c
 * @brief CAN protocol of the cardan node: frame layouts of docs/protocol.md in code.
 */
#include "canp.h"
#include "fw_int.h"

#ifndef CANP_NO_FLOAT
#include <math.h>
#endif
#include <string.h>

#define CANP_ID_MASK_FC   0x780u
#define CANP_ID_MASK_NODE 0x07Fu
#define CANP_SEQ_COUNT    12u
#define CANP_QUAT_I32_MAX 0x40000000 /* |component| <= 2^30 for canp_encode_quat_i32 */
#define CANP_QUAT_RAW_MAX 23171      /* round(2^15 / sqrt(2)) + 1: the largest |raw| of a */
                                     /* component that is not the largest one */

/* ---- little helpers ---- */

static void put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)(v >> 8);
}

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
    p[2] = (uint8_t)((v >> 16) & 0xFFu);
    p[3] = (uint8_t)(v >> 24);
}

static uint16_t get_u16(const uint8_t *p)
{
    return (uint16_t)((uint16_t)p[0] | (uint16_t)((uint16_t)p[1] << 8));
}

static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void put_i16(uint8_t *p, int16_t v)
{
    /* two's complement bit pattern, defined by conversion to unsigned */
    put_u16(p, (uint16_t)v);
}

#ifndef CANP_NO_FLOAT
static int16_t get_i16(const uint8_t *p)
{
    uint16_t u = get_u16(p);
    /* portable two's complement decode without implementation-defined conversion */
    return (int16_t)(u >= 0x8000u ? (int32_t)u - 65536 : (int32_t)u);
}
#endif

static int node_ok(uint8_t node_id)
{
    return node_id >= CANP_NODE_ID_MIN && node_id <= CANP_NODE_ID_MAX;
}

static void frame_init(canp_frame *out, uint32_t id)
{
    memset(out, 0, sizeof(*out));
    out->id = id;
    out->flags = 0;
    out->len = CANP_DLC;
}

/* ---- identifiers ---- */

static const uint32_t fc_of_kind[CANP_KIND_COUNT] = {
    CANP_FC_ANGLES, CANP_FC_QUAT, CANP_FC_JOINT, CANP_FC_STATUS, CANP_FC_CMD, CANP_FC_ACK,
};

uint32_t canp_id(canp_kind kind, uint8_t node_id)
{
    if ((unsigned)kind >= (unsigned)CANP_KIND_COUNT) {
        return 0;
    }
    if (!node_ok(node_id) && !(kind == CANP_KIND_CMD && node_id == CANP_NODE_BROADCAST)) {
        return 0;
    }
    return fc_of_kind[kind] + node_id;
}

canp_status canp_id_parse(uint32_t id, uint8_t flags, canp_kind *kind, uint8_t *node_id)
{
    if (kind == NULL || node_id == NULL) {
        return CANP_ERR_ARG;
    }
    if ((flags & CANP_FRAME_EXT) != 0u || id > 0x7FFu) {
        return CANP_ERR_NOT_PROTOCOL;
    }
    uint32_t fc = id & CANP_ID_MASK_FC;
    uint8_t n = (uint8_t)(id & CANP_ID_MASK_NODE);
    for (int k = 0; k < (int)CANP_KIND_COUNT; k++) {
        if (fc_of_kind[k] == fc) {
            if (n == 0u && k != (int)CANP_KIND_CMD) {
                return CANP_ERR_NOT_PROTOCOL;
            }
            *kind = (canp_kind)k;
            *node_id = n;
            return CANP_OK;
        }
    }
    return CANP_ERR_NOT_PROTOCOL;
}

/* ---- E2E ---- */

/*
 * CRC-8 register update, polynomial x^8 + x^4 + x^3 + x^2 + 1 (0x1D), MSB
 * first, four bits at a time: crc8_nibble[n] is the register after shifting
 * n << 4 through four steps of the bitwise definition (test_canp checks every
 * start value and byte against that definition).  16 bytes of table, about a
 * fifth of the bitwise loop's instructions on a Cortex-M0.
 */
static const uint8_t crc8_nibble[16] = {0x00u, 0x1Du, 0x3Au, 0x27u, 0x74u, 0x69u, 0x4Eu, 0x53u,
                                        0xE8u, 0xF5u, 0xD2u, 0xCFu, 0x9Cu, 0x81u, 0xA6u, 0xBBu};

static uint8_t crc8_update(uint8_t crc, const uint8_t *data, size_t len)
{
    for (size_t i = 0; i < len; i++) {
        unsigned c = (unsigned)crc ^ data[i];
        c = ((c << 4) & 0xF0u) ^ crc8_nibble[c >> 4];
        c = ((c << 4) & 0xF0u) ^ crc8_nibble[c >> 4];
        crc = (uint8_t)c;
    }
    return crc;
}

uint8_t canp_crc8_j1850(const uint8_t *data, size_t len)
{
    if (data == NULL && len > 0u) {
        return 0;
    }
    return (uint8_t)(crc8_update(0xFFu, data, len) ^ 0xFFu);
}

/*
 * AUTOSAR E2E profile 1 computes CRC = Crc_CalculateCRC8(&id_lo, 1, 0xFF, FALSE), then
 * id_hi and the data with the previous result as start value, and finally CRC ^ 0xFF.  A
 * non-first Crc_CalculateCRC8 call starts from StartValue ^ 0xFF and ends with ^ 0xFF, so
 * the chain is one CRC-8 (0x1D) register starting at 0x00 with no final XOR.  Written out
 * as the chain of J1850 calls to keep the correspondence visible.
 */
static uint8_t j1850_chain(uint8_t start, const uint8_t *data, size_t len)
{
    return (uint8_t)(crc8_update((uint8_t)(start ^ 0xFFu), data, len) ^ 0xFFu);
}

uint8_t canp_e2e_crc(uint16_t data_id, const uint8_t *payload, size_t len)
{
    if (payload == NULL || len < 1u || len > 64u) {
        return 0;
    }
    const uint8_t lo = (uint8_t)(data_id & 0xFFu);
    const uint8_t hi = (uint8_t)(data_id >> 8);
    uint8_t crc = j1850_chain(0xFFu, &lo, 1);
    crc = j1850_chain(crc, &hi, 1);
    crc = j1850_chain(crc, payload + 1, len - 1u);
    return (uint8_t)(crc ^ 0xFFu);
}

uint16_t canp_data_id(uint32_t can_id)
{
    return (uint16_t)(can_id & 0x7FFu);
}

uint8_t canp_alive_next(uint8_t c)
{
    return (uint8_t)((c + 1u) % CANP_ALIVE_MOD);
}

uint16_t canp_sample_next(uint16_t s)
{
    if (s >= CANP_SAMPLE_MOD) {
        return 0;
    }
    return (uint16_t)((s + 1u) % CANP_SAMPLE_MOD);
}

uint8_t canp_alive_of_sample(uint16_t s)
{
    return (uint8_t)(s % CANP_ALIVE_MOD);
}

static void e2e_seal(canp_frame *f)
{
    f->data[0] = canp_e2e_crc(canp_data_id(f->id), f->data, CANP_DLC);
}

/* ---- angles on the wire ---- */

int16_t canp_cdeg_wrap(int32_t cdeg)
{
    int32_t r = cdeg % 36000; /* (-36000, 36000), C99 truncation */
    if (r > 18000) {
        r -= 36000;
    } else if (r <= -18000) {
        r += 36000;
    }
    return (int16_t)r;
}

int32_t canp_cdeg_unwrap(int32_t prev_cdeg, int16_t wire)
{
    int32_t d = (int32_t)canp_cdeg_wrap((int32_t)wire - (int32_t)canp_cdeg_wrap(prev_cdeg));
    return prev_cdeg + d;
}

#ifndef CANP_NO_FLOAT /* float input */
canp_status canp_cdeg_from_rad_f(float rad, int16_t *out)
{
    if (out == NULL) {
        return CANP_ERR_ARG;
    }
    /* rejects NaN too: every comparison with NaN is false */
    if (!(rad > -3.7e5f && rad < 3.7e5f)) {
        return CANP_ERR_ARG;
    }
    /* double: 18000/pi to 1e-16, product exact enough that rounding is that of the value */
    const double x = (double)rad * 5729.5779513082320876798154814105;
    const double ax = x < 0.0 ? -x : x;
    int64_t t = (int64_t)ax; /* truncation, |x| < 2.2e9 */
    if (ax - (double)t >= 0.5) {
        t++;
    }
    int64_t r = (x < 0.0 ? -t : t) % 36000;
    *out = canp_cdeg_wrap((int32_t)r);
    return CANP_OK;
}

#endif /* CANP_NO_FLOAT */

/* ---- encoders ---- */

static canp_status encode_angles_kind(const canp_angles *in, uint8_t node_id, canp_kind kind,
                                      canp_frame *out)
{
    if (in == NULL || out == NULL || !node_ok(node_id) || in->lock > 2u || in->alt > 1u ||
        in->invalid > 1u || in->alive >= CANP_ALIVE_MOD) {
        return CANP_ERR_ARG;
    }
    frame_init(out, canp_id(kind, node_id));
    out->data[1] = (uint8_t)(in->alive | (uint8_t)(in->lock << 4) | (uint8_t)(in->alt << 6) |
                             (uint8_t)(in->invalid << 7));
    if (in->invalid != 0u) {
        put_i16(out->data + 2, CANP_CDEG_NA);
        put_i16(out->data + 4, CANP_CDEG_NA);
        put_i16(out->data + 6, CANP_CDEG_NA);
    } else {
        put_i16(out->data + 2, canp_cdeg_wrap(in->phi_cdeg));
        put_i16(out->data + 4, canp_cdeg_wrap(in->theta_cdeg));
        put_i16(out->data + 6, canp_cdeg_wrap(in->psi_cdeg));
    }
    e2e_seal(out);
    return CANP_OK;
}

canp_status canp_encode_angles(const canp_angles *in, uint8_t node_id, canp_frame *out)
{
    return encode_angles_kind(in, node_id, CANP_KIND_ANGLES, out);
}

canp_status canp_encode_joint(const canp_angles *in, uint8_t node_id, canp_frame *out)
{
    return encode_angles_kind(in, node_id, CANP_KIND_JOINT, out);
}

#ifndef CANP_NO_FLOAT /* float encoder */
static int16_t q15_round(float c)
{
    /* c in [-0.7072, 0.7072]: |c * 2^15| < 23174, round half away from zero */
    float v = c * CANP_QUAT_SCALE;
    float a = v < 0.0f ? -v : v;
    int32_t t = (int32_t)a;
    if (a - (float)t >= 0.5f) {
        t++;
    }
    return (int16_t)(v < 0.0f ? -t : t);
}

canp_status canp_encode_quat(const canp_quat *in, uint8_t node_id, canp_frame *out)
{
    if (in == NULL || out == NULL || !node_ok(node_id) || in->invalid > 1u ||
        in->alive >= CANP_ALIVE_MOD) {
        return CANP_ERR_ARG;
    }
    int big = 0;
    float n2 = 0.0f;
    if (in->invalid == 0u) {
        float amax = -1.0f;
        for (int i = 0; i < 4; i++) {
            float c = in->q[i];
            if (!(c > -2.0e18f && c < 2.0e18f)) { /* NaN, infinite, or squares overflow */
                return CANP_ERR_ARG;
            }
            n2 += c * c;
            float a = c < 0.0f ? -c : c;
            if (a > amax) {
                amax = a;
                big = i;
            }
        }
        if (!(n2 > 1e-30f)) {
            return CANP_ERR_ARG;
        }
    }
    frame_init(out, canp_id(CANP_KIND_QUAT, node_id));
    out->data[1] =
        (uint8_t)(in->alive | (uint8_t)((unsigned)big << 4) | (uint8_t)(in->invalid << 6));
    if (in->invalid != 0u) {
        for (int k = 0; k < 3; k++) {
            put_i16(out->data + 2 + 2 * k, CANP_QUAT_NA);
        }
    } else {
        float inv = 1.0f / sqrtf(n2);
        if (in->q[big] < 0.0f) {
            inv = -inv; /* q and -q are one orientation: make the dropped component positive */
        }
        int k = 0;
        for (int i = 0; i < 4; i++) {
            if (i != big) {
                put_i16(out->data + 2 + 2 * k, q15_round(in->q[i] * inv));
                k++;
            }
        }
    }
    e2e_seal(out);
    return CANP_OK;
}

#endif /* CANP_NO_FLOAT */

/* hi:lo = a * b (64 x 64 -> 128 bits) from 32-bit halves (no __int128 on 32-bit targets). */
static void mul_u64_wide(uint64_t a, uint64_t b, uint64_t *hi, uint64_t *lo)
{
    const uint64_t a0 = a & 0xFFFFFFFFu, a1 = a >> 32;
    const uint64_t b0 = b & 0xFFFFFFFFu, b1 = b >> 32;
    const uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
    const uint64_t mid = (p00 >> 32) + (p01 & 0xFFFFFFFFu) + (p10 & 0xFFFFFFFFu);
    *lo = (mid << 32) | (p00 & 0xFFFFFFFFu);
    *hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
}

/* 1 when (2t - 1)^2 * n2 <= 2^32 * a2 exactly, i.e. t - 1/2 <= a * 2^15 / sqrt(n2) for
   a2 = a^2; t >= 1, (2t - 1)^2 < 2^32, n2 < 2^63, a2 < 2^61. */
static int q15_at_most(uint64_t t, uint64_t n2, uint64_t a2)
{
    const uint64_t d = 2u * t - 1u;
    uint64_t lh, ll;
    const uint64_t rh = a2 >> 32, rl = a2 << 32;
    mul_u64_wide(d * d, n2, &lh, &ll);
    return lh < rh || (lh == rh && ll <= rl);
}

/* Guard of the estimate in q15_exact: the fraction of X + 1/2 in 2^-46 units within which the
   rounding is settled exactly (2^-9, four times the estimate's error bound). */
#define Q15_GUARD ((uint64_t)1 << 37)

/* Scale of the reciprocal square root: k with n2 * 4^k in [2^60, 2^62], y = fw_rsqrt_q30 of
   its top 32 bits, so y ~ 2^46 / sqrt(n2 * 4^k / 2^30).  0 < n2 <= 2^62. */
static uint32_t q15_norm(uint64_t n2, uint32_t *y)
{
    const unsigned bl = fw_bitlen_u64(n2);
    const uint32_t k = bl >= 62u ? 0u : (62u - bl) >> 1;
    const uint64_t top = (n2 << (2u * k)) >> 30; /* [2^30, 2^32]; 2^32 only for n2 = 2^62 */
    *y = fw_rsqrt_q30(top > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)top);
    return k;
}

/* round(a * 2^15 / sqrt(n2)), halves up (a >= 0 here, so away from zero), exactly, for a^2
   <= n2 / 2 (a is not the largest component), with k and y from q15_norm.  X = a 2^k y / 2^46
   estimates x = a * 2^15 / sqrt(n2) (a 2^k < 2^31, so the product fits 64 bits) within
   x (2.1e-8 + 2^-31) < 5e-4 (x < 23171): t = floor(X + 1/2) is the exact rounding unless the
   fraction of X + 1/2 is within Q15_GUARD of an integer (about one component in 250); then
   the exact comparison of squares settles it, at most one step either way. */
static int32_t q15_exact(uint64_t a, uint64_t n2, uint32_t k, uint32_t y)
{
    const uint64_t h = (uint64_t)(uint32_t)(a << k) * y + ((uint64_t)1 << 45);
    uint64_t t = h >> 46;
    const uint64_t frac = h & (((uint64_t)1 << 46) - 1u);
    if (frac < Q15_GUARD || frac > ((uint64_t)1 << 46) - Q15_GUARD) {
        const uint64_t a2 = a * a;
        while (t > 0u && !q15_at_most(t, n2, a2)) {
            t--;
        }
        while (q15_at_most(t + 1u, n2, a2)) {
            t++;
        }
    }
    return (int32_t)t;
}

canp_status canp_encode_quat_i32(const int32_t q[4], uint8_t invalid, uint8_t alive,
                                 uint8_t node_id, canp_frame *out)
{
    if (out == NULL || (q == NULL && invalid == 0u) || !node_ok(node_id) || invalid > 1u ||
        alive >= CANP_ALIVE_MOD) {
        return CANP_ERR_ARG;
    }
    int big = 0;
    uint64_t n2 = 0;
    uint32_t mag[4] = {0, 0, 0, 0};
    uint32_t scale = 0;
    uint32_t r = 0;
    if (invalid == 0u) {
        for (int i = 0; i < 4; i++) {
            const int32_t c = q[i];
            if (c > CANP_QUAT_I32_MAX || c < -CANP_QUAT_I32_MAX) {
                return CANP_ERR_ARG;
            }
            mag[i] = (uint32_t)(c < 0 ? -c : c);
            n2 += (uint64_t)mag[i] * mag[i];
            if (mag[i] > mag[big]) {
                big = i; /* first of equal magnitudes, as canp_encode_quat */
            }
        }
        if (n2 == 0u) {
            return CANP_ERR_ARG;
        }
        scale = q15_norm(n2, &r);
    }
    frame_init(out, canp_id(CANP_KIND_QUAT, node_id));
    out->data[1] = (uint8_t)(alive | (uint8_t)((unsigned)big << 4) | (uint8_t)(invalid << 6));
    if (invalid != 0u) {
        for (int k = 0; k < 3; k++) {
            put_i16(out->data + 2 + 2 * k, CANP_QUAT_NA);
        }
    } else {
        const int flip = q[big] < 0; /* q and -q: make the dropped component positive */
        int k = 0;
        for (int i = 0; i < 4; i++) {
            if (i != big) {
                const int32_t v = q15_exact(mag[i], n2, scale, r);
                const int neg = (q[i] < 0) != flip;
                put_i16(out->data + 2 + 2 * k, (int16_t)(neg ? -v : v));
                k++;
            }
        }
    }
    e2e_seal(out);
    return CANP_OK;
}

canp_status canp_encode_quat_q14(const int16_t q14[4], uint8_t invalid, uint8_t alive,
                                 uint8_t node_id, canp_frame *out)
{
    int32_t q[4] = {0, 0, 0, 0};
    if (q14 != NULL) {
        for (int i = 0; i < 4; i++) {
            q[i] = q14[i];
        }
    }
    return canp_encode_quat_i32(q14 != NULL ? q : NULL, invalid, alive, node_id, out);
}

canp_status canp_encode_status(const canp_status_msg *in, uint8_t node_id, canp_frame *out)
{
    if (in == NULL || out == NULL || !node_ok(node_id) || in->page > 2u ||
        in->alive >= CANP_ALIVE_MOD) {
        return CANP_ERR_ARG;
    }
    if (in->page == 0u &&
        (in->state >= (uint8_t)CANP_STATE_COUNT || in->outputs > CANP_OUT_ALL ||
         in->seq >= CANP_SEQ_COUNT || in->mode > 1u || in->path > 1u || in->tare > 1u)) {
        return CANP_ERR_ARG;
    }
    frame_init(out, canp_id(CANP_KIND_STATUS, node_id));
    out->data[1] = (uint8_t)(in->alive | (uint8_t)(in->page << 4));
    switch (in->page) {
    case 0:
        out->data[2] = (uint8_t)(in->state | (uint8_t)(in->outputs << 4));
        out->data[3] = (uint8_t)(in->seq | (uint8_t)(in->mode << 4) | (uint8_t)(in->path << 5) |
                                 (uint8_t)(in->tare << 6));
        put_u16(out->data + 4, in->rate_hz);
        out->data[6] = in->calib[0];
        out->data[7] = in->calib[1];
        break;
    case 1:
        put_u16(out->data + 2, in->sample);
        put_u32(out->data + 4, in->time_us);
        break;
    default:
        put_u16(out->data + 2, in->sensor_errors);
        put_u16(out->data + 4, in->tx_errors);
        put_u16(out->data + 6, in->bad_commands);
        break;
    }
    e2e_seal(out);
    return CANP_OK;
}

/* Argument check and layout of one command, shared by encoder and parser. */
static canp_status cmd_args_ok(const canp_command *c)
{
    switch (c->code) {
    case CANP_CMD_TARE:
        return c->action <= 1u ? CANP_OK : CANP_ERR_CMD_ARG;
    case CANP_CMD_SET_SEQ:
        return c->seq < CANP_SEQ_COUNT ? CANP_OK : CANP_ERR_CMD_ARG;
    case CANP_CMD_SET_RATE:
        return (c->rate_hz >= CANP_RATE_MIN_HZ && c->rate_hz <= CANP_RATE_MAX_HZ)
                   ? CANP_OK
                   : CANP_ERR_CMD_ARG;
    case CANP_CMD_SET_MODE:
        return (c->mode <= 1u && c->path <= 1u) ? CANP_OK : CANP_ERR_CMD_ARG;
    case CANP_CMD_SET_OUTPUT:
        return c->outputs <= CANP_OUT_ALL ? CANP_OK : CANP_ERR_CMD_ARG;
    case CANP_CMD_RESET:
        return c->kind <= (uint8_t)CANP_RESET_COUNTERS ? CANP_OK : CANP_ERR_CMD_ARG;
    case CANP_CMD_STORE:
    case CANP_CMD_IDENTIFY:
    case CANP_CMD_GET_CONFIG:
        return CANP_OK;
    default:
        return CANP_ERR_CMD_UNKNOWN;
    }
}

canp_status canp_encode_command(const canp_command *in, uint8_t node_id, canp_frame *out)
{
    if (in == NULL || out == NULL || (!node_ok(node_id) && node_id != CANP_NODE_BROADCAST) ||
        cmd_args_ok(in) != CANP_OK) {
        return CANP_ERR_ARG;
    }
    frame_init(out, canp_id(CANP_KIND_CMD, node_id));
    uint8_t *d = out->data;
    d[0] = in->code;
    d[1] = in->token;
    switch (in->code) {
    case CANP_CMD_TARE:
        d[2] = in->action;
        break;
    case CANP_CMD_SET_SEQ:
        d[2] = in->seq;
        break;
    case CANP_CMD_SET_RATE:
        put_u16(d + 2, in->rate_hz);
        break;
    case CANP_CMD_SET_MODE:
        d[2] = in->mode;
        d[3] = in->path;
        break;
    case CANP_CMD_SET_OUTPUT:
        d[2] = in->outputs;
        break;
    case CANP_CMD_STORE:
        put_u32(d + 2, CANP_STORE_MAGIC);
        break;
    case CANP_CMD_RESET:
        d[2] = in->kind;
        break;
    default: /* IDENTIFY, GET_CONFIG: no arguments */
        break;
    }
    return CANP_OK;
}

canp_status canp_encode_ack(const canp_ack *in, uint8_t node_id, canp_frame *out)
{
    if (in == NULL || out == NULL || !node_ok(node_id) || in->result >= (uint8_t)CANP_RES_COUNT) {
        return CANP_ERR_ARG;
    }
    if (in->result == (uint8_t)CANP_RES_OK && in->code == (uint8_t)CANP_CMD_GET_CONFIG &&
        (in->seq >= CANP_SEQ_COUNT || in->mode > 1u || in->path > 1u || in->tare > 1u ||
         in->outputs > CANP_OUT_ALL)) {
        return CANP_ERR_ARG;
    }
    if (in->result == (uint8_t)CANP_RES_OK && in->code == (uint8_t)CANP_CMD_IDENTIFY &&
        in->caps > (CANP_CAP_JOINT | CANP_CAP_FIXED | CANP_CAP_FD)) {
        return CANP_ERR_ARG;
    }
    frame_init(out, canp_id(CANP_KIND_ACK, node_id));
    uint8_t *d = out->data;
    d[0] = in->code;
    d[1] = in->token;
    d[2] = in->result;
    if (in->result == (uint8_t)CANP_RES_OK && in->code == (uint8_t)CANP_CMD_IDENTIFY) {
        d[3] = in->protocol;
        d[4] = in->fw_major;
        d[5] = in->fw_minor;
        d[6] = in->fw_patch;
        d[7] = in->caps;
    } else if (in->result == (uint8_t)CANP_RES_OK && in->code == (uint8_t)CANP_CMD_GET_CONFIG) {
        d[3] = (uint8_t)(in->seq | (uint8_t)(in->mode << 4) | (uint8_t)(in->path << 5) |
                         (uint8_t)(in->tare << 6));
        put_u16(d + 4, in->rate_hz);
        d[6] = in->outputs;
    }
    return CANP_OK;
}

/* ---- decoders ---- */

static canp_status e2e_verify(const canp_frame *f)
{
    if (f->data[0] != canp_e2e_crc(canp_data_id(f->id), f->data, CANP_DLC)) {
        return CANP_ERR_CRC;
    }
    if ((f->data[1] & 0x0Fu) >= CANP_ALIVE_MOD) {
        return CANP_ERR_COUNTER;
    }
    return CANP_OK;
}

#ifndef CANP_NO_FLOAT /* decoders: QUAT gives float components */
static canp_status decode_angles(const uint8_t *d, canp_angles *a)
{
    memset(a, 0, sizeof(*a));
    a->alive = (uint8_t)(d[1] & 0x0Fu);
    a->lock = (uint8_t)((d[1] >> 4) & 0x03u);
    a->alt = (uint8_t)((d[1] >> 6) & 0x01u);
    a->invalid = (uint8_t)(d[1] >> 7);
    a->phi_cdeg = get_i16(d + 2);
    a->theta_cdeg = get_i16(d + 4);
    a->psi_cdeg = get_i16(d + 6);
    if (a->lock > 2u) {
        return CANP_ERR_FIELD;
    }
    if (a->invalid == 0u) {
        /* valid angles lie in (-18000, 18000] */
        if (a->phi_cdeg <= -18000 || a->theta_cdeg <= -18000 || a->psi_cdeg <= -18000 ||
            a->phi_cdeg > 18000 || a->theta_cdeg > 18000 || a->psi_cdeg > 18000) {
            return CANP_ERR_FIELD;
        }
    }
    return CANP_OK;
}

static canp_status decode_quat(const uint8_t *d, canp_quat *q)
{
    memset(q, 0, sizeof(*q));
    q->alive = (uint8_t)(d[1] & 0x0Fu);
    q->invalid = (uint8_t)((d[1] >> 6) & 0x01u);
    const int big = (int)((d[1] >> 4) & 0x03u);
    if (q->invalid != 0u) {
        return CANP_OK; /* q stays zero: not a measurement */
    }
    float sum = 0.0f;
    int k = 0;
    for (int i = 0; i < 4; i++) {
        if (i == big) {
            continue;
        }
        int16_t raw = get_i16(d + 2 + 2 * k);
        k++;
        if (raw > CANP_QUAT_RAW_MAX || raw < -CANP_QUAT_RAW_MAX) {
            return CANP_ERR_FIELD;
        }
        q->q[i] = (float)raw / CANP_QUAT_SCALE;
        sum += q->q[i] * q->q[i];
    }
    if (sum <= 1.0f) {
        q->q[big] = sqrtf(1.0f - sum); /* |q| = 1 to rounding */
    } else {
        /* never from the encoder (there sum <= 3/4 + 2^-14): keep a tampered frame on the
           unit sphere, dropped component zero */
        const float inv = 1.0f / sqrtf(sum);
        for (int i = 0; i < 4; i++) {
            q->q[i] *= inv;
        }
    }
    return CANP_OK;
}

static canp_status decode_status(const uint8_t *d, canp_status_msg *s)
{
    memset(s, 0, sizeof(*s));
    s->alive = (uint8_t)(d[1] & 0x0Fu);
    s->page = (uint8_t)(d[1] >> 4);
    switch (s->page) {
    case 0:
        s->state = (uint8_t)(d[2] & 0x0Fu);
        s->outputs = (uint8_t)((d[2] >> 4) & 0x07u);
        s->seq = (uint8_t)(d[3] & 0x0Fu);
        s->mode = (uint8_t)((d[3] >> 4) & 1u);
        s->path = (uint8_t)((d[3] >> 5) & 1u);
        s->tare = (uint8_t)((d[3] >> 6) & 1u);
        s->rate_hz = get_u16(d + 4);
        s->calib[0] = d[6];
        s->calib[1] = d[7];
        if (s->state >= (uint8_t)CANP_STATE_COUNT || s->seq >= CANP_SEQ_COUNT) {
            return CANP_ERR_FIELD;
        }
        return CANP_OK;
    case 1:
        s->sample = get_u16(d + 2);
        s->time_us = get_u32(d + 4);
        return CANP_OK;
    case 2:
        s->sensor_errors = get_u16(d + 2);
        s->tx_errors = get_u16(d + 4);
        s->bad_commands = get_u16(d + 6);
        return CANP_OK;
    default:
        return CANP_ERR_FIELD;
    }
}

/* Payload of a command frame of length 8 (identifier and format already checked). */
#endif /* CANP_NO_FLOAT */

static canp_status parse_cmd_payload(const uint8_t *d, canp_command *c)
{
    uint8_t used = 2; /* bytes 2.. that carry arguments; the rest must be zero */
    c->code = d[0];
    c->token = d[1];
    switch (d[0]) {
    case CANP_CMD_TARE:
        c->action = d[2];
        used = 3;
        break;
    case CANP_CMD_SET_SEQ:
        c->seq = d[2];
        used = 3;
        break;
    case CANP_CMD_SET_RATE:
        c->rate_hz = get_u16(d + 2);
        used = 4;
        break;
    case CANP_CMD_SET_MODE:
        c->mode = d[2];
        c->path = d[3];
        used = 4;
        break;
    case CANP_CMD_SET_OUTPUT:
        c->outputs = d[2];
        used = 3;
        break;
    case CANP_CMD_STORE:
        if (get_u32(d + 2) != CANP_STORE_MAGIC) {
            return CANP_ERR_CMD_ARG;
        }
        used = 6;
        break;
    case CANP_CMD_RESET:
        c->kind = d[2];
        used = 3;
        break;
    case CANP_CMD_IDENTIFY:
    case CANP_CMD_GET_CONFIG:
        break;
    default:
        return CANP_ERR_CMD_UNKNOWN;
    }
    for (uint8_t i = used; i < CANP_DLC; i++) {
        if (d[i] != 0u) {
            return CANP_ERR_CMD_ARG;
        }
    }
    return cmd_args_ok(c);
}

#ifndef CANP_NO_FLOAT /* decoders */
static canp_status decode_ack(const uint8_t *d, canp_ack *a)
{
    memset(a, 0, sizeof(*a));
    a->code = d[0];
    a->token = d[1];
    a->result = d[2];
    if (a->result >= (uint8_t)CANP_RES_COUNT) {
        return CANP_ERR_FIELD;
    }
    if (a->code == (uint8_t)CANP_CMD_IDENTIFY) {
        a->protocol = d[3];
        a->fw_major = d[4];
        a->fw_minor = d[5];
        a->fw_patch = d[6];
        a->caps = d[7];
    } else if (a->code == (uint8_t)CANP_CMD_GET_CONFIG) {
        a->seq = (uint8_t)(d[3] & 0x0Fu);
        a->mode = (uint8_t)((d[3] >> 4) & 1u);
        a->path = (uint8_t)((d[3] >> 5) & 1u);
        a->tare = (uint8_t)((d[3] >> 6) & 1u);
        a->rate_hz = get_u16(d + 4);
        a->outputs = d[6];
        if (a->result == (uint8_t)CANP_RES_OK && a->seq >= CANP_SEQ_COUNT) {
            return CANP_ERR_FIELD;
        }
    }
    return CANP_OK;
}

canp_status canp_decode(const canp_frame *f, canp_msg *out)
{
    if (f == NULL || out == NULL) {
        return CANP_ERR_ARG;
    }
    memset(out, 0, sizeof(*out));
    canp_kind kind;
    uint8_t node;
    canp_status st = canp_id_parse(f->id, f->flags, &kind, &node);
    if (st != CANP_OK) {
        return st;
    }
    out->kind = kind;
    out->node_id = node;
    if ((f->flags & CANP_FRAME_RTR) != 0u) {
        return CANP_ERR_FORMAT;
    }
    if (f->len != CANP_DLC) {
        return CANP_ERR_LENGTH;
    }
    switch (kind) {
    case CANP_KIND_ANGLES:
    case CANP_KIND_JOINT:
        st = e2e_verify(f);
        return st != CANP_OK ? st : decode_angles(f->data, &out->u.angles);
    case CANP_KIND_QUAT:
        st = e2e_verify(f);
        return st != CANP_OK ? st : decode_quat(f->data, &out->u.quat);
    case CANP_KIND_STATUS:
        st = e2e_verify(f);
        return st != CANP_OK ? st : decode_status(f->data, &out->u.status);
    case CANP_KIND_CMD:
        out->u.cmd.target = node;
        return parse_cmd_payload(f->data, &out->u.cmd);
    default:
        return decode_ack(f->data, &out->u.ack);
    }
}

#endif /* CANP_NO_FLOAT */

canp_status canp_parse_command(const canp_frame *f, uint8_t node_id, canp_command *out)
{
    if (f == NULL || out == NULL || !node_ok(node_id)) {
        return CANP_ERR_ARG;
    }
    memset(out, 0, sizeof(*out));
    canp_kind kind;
    uint8_t target;
    if (canp_id_parse(f->id, f->flags, &kind, &target) != CANP_OK || kind != CANP_KIND_CMD) {
        return CANP_ERR_NOT_PROTOCOL;
    }
    if (target != node_id && target != CANP_NODE_BROADCAST) {
        return CANP_ERR_OTHER_NODE;
    }
    out->target = target;
    /* what can be read is kept for the ACK, even when the frame is malformed */
    uint8_t n = f->len < 64u ? f->len : 64u;
    if ((f->flags & CANP_FRAME_RTR) == 0u) {
        out->code = n >= 1u ? f->data[0] : 0u;
        out->token = n >= 2u ? f->data[1] : 0u;
    }
    if ((f->flags & CANP_FRAME_RTR) != 0u) {
        return CANP_ERR_FORMAT;
    }
    if (f->len != CANP_DLC) {
        return CANP_ERR_LENGTH;
    }
    return parse_cmd_payload(f->data, out);
}

int canp_cmd_is_malformed(canp_status st)
{
    return st == CANP_ERR_FORMAT || st == CANP_ERR_LENGTH || st == CANP_ERR_CMD_UNKNOWN ||
           st == CANP_ERR_CMD_ARG;
}

canp_result canp_result_from_status(canp_status st)
{
    switch (st) {
    case CANP_OK:
        return CANP_RES_OK;
    case CANP_ERR_LENGTH:
        return CANP_RES_BAD_LENGTH;
    case CANP_ERR_CMD_UNKNOWN:
        return CANP_RES_UNKNOWN;
    case CANP_ERR_CMD_ARG:
        return CANP_RES_BAD_ARG;
    case CANP_ERR_FORMAT:
        return CANP_RES_BAD_FORMAT;
    default:
        return CANP_RES_INTERNAL;
    }
}

/* ---- receiver check ---- */

canp_status canp_rx_init(canp_rx_node *rx, uint8_t node_id)
{
    if (rx == NULL || !node_ok(node_id)) {
        return CANP_ERR_ARG;
    }
    memset(rx, 0, sizeof(*rx));
    rx->node_id = node_id;
    return CANP_OK;
}

canp_rx_result canp_rx_check(canp_rx_node *rx, const canp_frame *f, uint8_t *lost)
{
    if (lost != NULL) {
        *lost = 0;
    }
    if (rx == NULL || f == NULL) {
        return CANP_RX_NOT_PROTECTED;
    }
    canp_kind kind;
    uint8_t node;
    if (canp_id_parse(f->id, f->flags, &kind, &node) != CANP_OK || node != rx->node_id) {
        return CANP_RX_NOT_PROTECTED;
    }
    int slot;
    switch (kind) {
    case CANP_KIND_ANGLES:
        slot = 0;
        break;
    case CANP_KIND_QUAT:
        slot = 1;
        break;
    case CANP_KIND_JOINT:
        slot = 2;
        break;
    case CANP_KIND_STATUS:
        slot = 3;
        break;
    default:
        return CANP_RX_NOT_PROTECTED;
    }
    if ((f->flags & CANP_FRAME_RTR) != 0u || f->len != CANP_DLC || e2e_verify(f) != CANP_OK) {
        return CANP_RX_CORRUPT;
    }
    const uint8_t c = (uint8_t)(f->data[1] & 0x0Fu);
    if (slot == 3 && (f->data[1] >> 4) == 0u && (f->data[2] & 0x0Fu) == (uint8_t)CANP_STATE_BOOT) {
        /* the node (re)started: its counters start again, whatever they were */
        memset(rx->seen, 0, sizeof(rx->seen));
    }
    if (rx->seen[slot] == 0u) {
        rx->seen[slot] = 1;
        rx->counter[slot] = c;
        return CANP_RX_FIRST;
    }
    const uint8_t delta = (uint8_t)((c + CANP_ALIVE_MOD - rx->counter[slot]) % CANP_ALIVE_MOD);
    if (delta == 0u) {
        return CANP_RX_REPEATED;
    }
    rx->counter[slot] = c;
    if (delta == 1u) {
        return CANP_RX_OK;
    }
    if (lost != NULL) {
        *lost = (uint8_t)(delta - 1u);
    }
    return CANP_RX_LOST;
}
