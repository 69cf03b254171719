/* SPDX-License-Identifier: MIT */
/**
 * @file cardan_float_def.h
 * @brief The macros that instantiate cardan_impl.inc in float (SSE2 and AVX2 objects).
 *
 * Included by cardan_float.c and cardan_float_avx2.c, which add FN (the
 * public names) and SIMD_LANES (4 floats in a 16-byte SSE2/NEON vector, 8 in
 * a 32-byte AVX2 vector).  Single precision only: every literal is a float
 * literal, every libm call a float one; built with -fno-math-errno, sqrtf is
 * an instruction.  Not installed.
 */
#ifndef CARDAN_CARDAN_FLOAT_DEF_H
#define CARDAN_CARDAN_FLOAT_DEF_H

#include <stdint.h>

#include "cardan.h"

#define R              float
#define R_BYTES        4
#define ANGLES         cardan_angles_f
#define TRACKER        cardan_tracker_f
#define K(x)           x##f
#define SQRT           sqrtf
#define SIN            sinf
#define COS            cosf
#define ABS            fabsf
#define EPS            0x1p-24f
#define TINY           0x1p-126f /* smallest normal */
#define LOCK_THR       CARDAN_LOCK_THRESHOLD_F
#define ROT_TOL        CARDAN_ROT_TOL_F
#define MARKER_SIN_MIN CARDAN_MARKER_SIN_MIN_F
#define QUAT_N_MIN     0x1p-40f
#define QUAT_N_MAX     0x1p40f
/* atan(u) = u + u^3 P(u^2) on |u| <= tan(pi/8): P by Chebyshev interpolation
 * in long double, degree 3 in v = u^2 (truncation 2.9e-8 rad), rounded to float. */
/* clang-format off */
#define ATAN_POLY(X) /* the coefficients of P, highest degree first */ \
    X(0x1.5cffd6p-4f) X(-0x1.1f36e6p-3f) X(0x1.996baap-3f) X(-0x1.555536p-2f)
/* clang-format on */
#define COPYSIGN copysignf
#define SINT     int32_t

#endif /* CARDAN_CARDAN_FLOAT_DEF_H */
