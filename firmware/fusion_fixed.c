/* SPDX-License-Identifier: MIT */
/**
 * @file fusion_fixed.c
 * @brief fusion.h in Q24 fixed point (suffix _q): instantiates fusion_impl.inc with integers only.
 *
 * Format: int32_t, 1.0 = 2^24 (range +-128, resolution 6.0e-8).  Products
 * are formed in int64_t and rounded to nearest (halves away from zero)
 * without shifting negative numbers; norms use an exact integer square root
 * of the int64_t sum of squares and one int64_t division per component.
 * No float, no double at run time, no libm: the Cortex-M0 build is checked
 * by `make test` (firmware/imu.mk).  Results are the same on every C99
 * target (no implementation-defined shift, no signed overflow).
 */
#include <stdint.h>
#include <string.h>

#include "fusion.h"
#include "fw_int.h"

#define Q     24
#define Q_ONE ((int64_t)1 << Q)

/* a * b in Q24, rounded to nearest. */
static int32_t mul_q(int32_t a, int32_t b)
{
    int64_t p = (int64_t)a * (int64_t)b;
    int64_t h = (int64_t)1 << (Q - 1);
    if (p >= 0) {
        return (int32_t)((p + h) >> Q);
    }
    return (int32_t)(-((-p + h) >> Q));
}

/* |v| (Q24) and v / |v|; components below 2^30 in magnitude (sum of squares < 2^62). */
static int32_t norm3_q(const int32_t v[3], int32_t u[3])
{
    uint64_t s = (uint64_t)((int64_t)v[0] * v[0]) + (uint64_t)((int64_t)v[1] * v[1]) +
                 (uint64_t)((int64_t)v[2] * v[2]);
    int64_t n = (int64_t)fw_isqrt_u64(s);
    if (n <= 0) {
        return 0;
    }
    u[0] = fw_div_round((int64_t)v[0] * Q_ONE, n);
    u[1] = fw_div_round((int64_t)v[1] * Q_ONE, n);
    u[2] = fw_div_round((int64_t)v[2] * Q_ONE, n);
    return (int32_t)n;
}

/* Normalises q in place: components below 2^31 in magnitude (below 128 in Q24), so the sum of
 * squares stays below 2^64 and q Q_ONE below 2^55. */
static void norm4_q(int32_t q[4])
{
    uint64_t s = 0;
    int64_t n;
    int i;
    for (i = 0; i < 4; i++) {
        s += (uint64_t)((int64_t)q[i] * q[i]);
    }
    n = (int64_t)fw_isqrt_u64(s);
    if (n <= 0) {
        return;
    }
    for (i = 0; i < 4; i++) {
        q[i] = fw_div_round((int64_t)q[i] * Q_ONE, n);
    }
}

/* Seconds in Q24 of us microseconds (us <= 100000): us * 2^24 / 10^6, as a
 * multiplication by round(2^56 / 10^6) = 72057594038 and a rounded shift by 32
 * (relative error 1e-12). */
static int32_t dt_q(uint32_t us)
{
    uint64_t p = (uint64_t)us * 72057594038u;
    return (int32_t)((p + ((uint64_t)1 << 31)) >> 32);
}

/* Half of dt_q(us), rounded once: us * round(2^55 / 10^6) = 36028797019, shifted by 32. */
static int32_t half_dt_q(uint32_t us)
{
    uint64_t p = (uint64_t)us * 36028797019u;
    return (int32_t)((p + ((uint64_t)1 << 31)) >> 32);
}

static int32_t abs_q(int32_t a)
{
    return a < 0 ? -a : a;
}

#define FX            int32_t
#define FN(name)      name##_q
#define ST            fusion_q
#define CFG           fusion_config_q
#define C(x)          FUSION_Q24(x)
#define MUL(a, b)     mul_q((a), (b))
#define DIVN(a, n)    ((int32_t)((a) / (int32_t)(n)))
#define ABS(a)        abs_q(a)
#define NORM3(v, u)   norm3_q((v), (u))
#define NORM4(q)      norm4_q(q)
#define DT_S(us)      dt_q(us)
#define DT_HALF_S(us) half_dt_q(us)

#include "fusion_impl.inc"
