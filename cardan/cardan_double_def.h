/* SPDX-License-Identifier: MIT */
/**
 * @file cardan_double_def.h
 * @brief The macros that instantiate cardan_impl.inc in double (SSE2 and AVX2 objects).
 *
 * Included by cardan_double.c and cardan_double_avx2.c, which add FN (the
 * public names) and SIMD_LANES (2 doubles in a 16-byte SSE2/NEON vector, 4 in
 * a 32-byte AVX2 vector).  Not installed.
 */
#ifndef CARDAN_CARDAN_DOUBLE_DEF_H
#define CARDAN_CARDAN_DOUBLE_DEF_H

#include <stdint.h>

#include "cardan.h"

#define R              double
#define R_BYTES        8
#define ANGLES         cardan_angles
#define TRACKER        cardan_tracker
#define K(x)           x
#define SQRT           sqrt
#define SIN            sin
#define COS            cos
#define ABS            fabs
#define EPS            0x1p-53
#define TINY           0x1p-1022 /* smallest normal */
#define LOCK_THR       CARDAN_LOCK_THRESHOLD
#define ROT_TOL        CARDAN_ROT_TOL
#define MARKER_SIN_MIN CARDAN_MARKER_SIN_MIN
#define QUAT_N_MIN     0x1p-300
#define QUAT_N_MAX     0x1p300
/* atan(u) = u + u^3 P(u^2) on |u| <= tan(pi/8): P by Chebyshev interpolation
 * in long double, degree 10 in v = u^2 (truncation 2e-18 rad), rounded to double. */
/* clang-format off */
#define ATAN_POLY(X) /* the coefficients of P, highest degree first */ \
    X(-0x1.39f15e3b4bc5ap-6) X(0x1.41443edb217a2p-5) X(-0x1.a08d22cf80245p-5) \
    X(0x1.dfe368e859a73p-5) X(-0x1.10fa4317de29p-4) X(0x1.3b125e381cbecp-4) \
    X(-0x1.745d0ae0ffe0ap-4) X(0x1.c71c7182ac3c7p-4) X(-0x1.249249242f708p-3) \
    X(0x1.999999999923fp-3) X(-0x1.5555555555554p-2)
/* clang-format on */
#define COPYSIGN copysign
#define SINT     int64_t

#endif /* CARDAN_CARDAN_DOUBLE_DEF_H */
