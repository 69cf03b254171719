/* SPDX-License-Identifier: MIT */
/**
 * @file cardan_float_avx2.c
 * @brief cardan_angles_from_matrices_f for x86-64 CPUs with AVX2 (eight lanes per 32-byte vector).
 *
 * Compiled with -mavx2 (not -mfma: -ffp-contract=off keeps every operation
 * rounded as in cardan_float.c, so each lane has the bits of
 * cardan_angles_from_matrix_f).  Only the many-matrix entry
 * (CARDAN_MATRICES_ONLY), as cardan_angles_from_matrices_avx2_f, reached
 * through cardan_angles_from_matrices_f's dispatch (cardan_internal.h); the
 * matrices its lanes leave go to cardan_angles_from_matrix_f.
 */
#include "cardan_float_def.h"
#include "cardan_internal.h"

#define FN(name)             name##_avx2_f
#define SIMD_LANES           8 /* R lanes in a 32-byte vector */
#define CARDAN_MATRICES_ONLY 1
#define CARDAN_MATRICES_ONE  cardan_angles_from_matrix_f

#include "cardan_impl.inc"
