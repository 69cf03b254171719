/* SPDX-License-Identifier: MIT */
/**
 * @file bench_floor.c
 * @brief The fewest instructions found for a float extraction at the library's accuracy.
 *
 * make bench-target counts this beside cardan_angles_from_quat_f: the same
 * half-angle method (cardan_impl.inc) cut to what one sequence needs, with
 * nothing that the issue-2 accuracy (6e-7 rad) does not need.  Kept out of
 * the library: it checks no argument, takes no other set, knows one
 * sequence and lets the compiler fuse multiply-adds (built with
 * -ffp-contract=fast).  The atan2 is the library's reduction (octant, then
 * |u| <= tan(pi/8)) with a degree-3 polynomial in u^2 (Chebyshev
 * interpolation, truncation 2.9e-8 rad; one degree less gives 9.0e-7,
 * beyond the budget) and a one-word quadrant head (no head + tail pi);
 * sin theta' from one square root of n1 n2 (the library takes two).
 * bench_cardan.c prints its largest errors, and the library's, from a
 * double evaluation of the same formulas.
 */
#include "bench_floor.h"

#include <math.h>

#include "cardan.h"

#define FLOOR_PI 3.14159265f

/* head (Q pi + S b pi/4) and S for idx = big | swap << 1 | (x < 0) << 2 */
static const float floor_quad[8][2] = {
    {0.0f, 1.0f},          {0.785398163f, 1.0f}, {1.570796327f, -1.0f}, {0.785398163f, -1.0f},
    {3.141592654f, -1.0f}, {2.35619449f, -1.0f}, {1.570796327f, 1.0f},  {2.35619449f, 1.0f}};

/* atan(u) for |u| <= tan(pi/8) */
static inline float floor_atan(float u)
{
    const float v = u * u;
    float p = 0x1.5cffd6p-4f;
    p = p * v - 0x1.1f36e6p-3f;
    p = p * v + 0x1.996baap-3f;
    p = p * v - 0x1.555536p-2f;
    return u + (u * v) * p;
}

/* atan2(y, x) in [-pi, pi] for finite y, x, not both 0 */
static inline float floor_atan2(float y, float x)
{
    const float ax = fabsf(x);
    const float ay = fabsf(y);
    const unsigned swap = ay > ax;
    const float num = swap ? ax : ay;
    const float den = swap ? ay : ax;
    const unsigned big = num > 0.41421356f * den;
    const float u = (big ? num - den : num) / (big ? num + den : den);
    const unsigned idx = big | swap << 1 | (unsigned)(x < 0.0f) << 2;
    const float r = floor_quad[idx][0] + floor_quad[idx][1] * floor_atan(u);
    return y < 0.0f ? -r : r;
}

int bench_floor_zyx(const float q[4], float out[4], uint8_t *lock)
{
    /* ZYX is Cardanian and odd: the pairs of q (1 + e_y) */
    const float a0 = q[0] - q[2];
    const float a1 = q[3] + q[1];
    const float b0 = q[2] + q[0];
    const float b1 = q[3] - q[1];
    const float n1 = a0 * a0 + a1 * a1;
    const float n2 = b0 * b0 + b1 * b1;
    const float n = n1 + n2;
    if (!(n >= 0x1p-40f && n <= 0x1p40f)) {
        return -1;
    }
    const float sin2 = 2.0f * sqrtf(n1 * n2);
    const float theta = floor_atan2(n2 - n1, sin2);
    float phi;
    float psi;
    float combo;
    if (sin2 <= CARDAN_LOCK_THRESHOLD_F * n) {
        const int lower = n2 <= n1;
        combo = lower ? floor_atan2(2.0f * a0 * a1, a0 * a0 - a1 * a1)
                      : floor_atan2(2.0f * b0 * b1, b0 * b0 - b1 * b1);
        phi = combo;
        psi = 0.0f;
        *lock = (uint8_t)(lower ? CARDAN_LOCK_SUM : CARDAN_LOCK_DIFF);
    } else {
        const float p00 = a0 * b0;
        const float p11 = a1 * b1;
        const float p01 = a0 * b1;
        const float p10 = a1 * b0;
        phi = floor_atan2(p01 + p10, p00 - p11);
        psi = floor_atan2(p10 - p01, p00 + p11);
        if (sin2 < 0.125f * n) {
            /* near the lock the combination directly, as the library does */
            combo = n2 <= n1 ? floor_atan2(2.0f * a0 * a1, a0 * a0 - a1 * a1)
                             : floor_atan2(2.0f * b0 * b1, b0 * b0 - b1 * b1);
        } else {
            combo = n2 <= n1 ? phi + psi : phi - psi;
            if (combo > FLOOR_PI) {
                combo -= 2.0f * FLOOR_PI;
            } else if (combo <= -FLOOR_PI) {
                combo += 2.0f * FLOOR_PI;
            }
        }
        *lock = (uint8_t)CARDAN_LOCK_NONE;
    }
    out[0] = phi;
    out[1] = theta;
    out[2] = psi;
    out[3] = combo;
    return 0;
}
