/* SPDX-License-Identifier: MIT */
/**
 * @file cardan_float.c
 * @brief cardan.h in float (suffix _f): instantiates cardan_impl.inc (four lanes per 16-byte
 * vector).
 *
 * On x86-64 builds with GCC or Clang (CARDAN_AVX2_MATRICES, set by
 * cardan/cardan.mk) cardan_angles_from_matrices_f runs the AVX2 object
 * (cardan_float_avx2.c, eight lanes) on CPUs that have AVX2 and this one
 * elsewhere; both give the same bits (host_tests/test_cardan.c checks it).
 */
#include "cardan_float_def.h"
#include "cardan_internal.h"

#define FN(name)   name##_f
#define SIMD_LANES 4 /* R lanes in a 16-byte vector */

#include "cardan_impl.inc"
