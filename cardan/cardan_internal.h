/* SPDX-License-Identifier: MIT */
/**
 * @file cardan_internal.h
 * @brief Sequence table shared by the double, float and fixed-point paths (not installed).
 *
 * Every sequence (I, J, K) or (I, J, I) is the base sequence XYZ (Cardanian)
 * or XYX (Eulerian) with its axes relabelled by p = (i, j, k) (k: the third,
 * unused axis for Eulerian sequences) and its angles multiplied by the
 * parity e of the permutation (i, j, k):
 *     T_seq(phi, theta, psi)[p[m]][p[n]] = T_base(e phi, e theta, e psi)[m][n].
 * (A relabelling by an odd permutation is a reflection, which reverses the
 * sense of every rotation.)  The extractors read the base formulas through p.
 */
#ifndef CARDAN_CARDAN_INTERNAL_H
#define CARDAN_CARDAN_INTERNAL_H

#include <stdint.h>

#include "cardan.h"

typedef struct {
    uint8_t p[3];  /* axis indices (i, j, k) */
    int8_t parity; /* +1 for a cyclic (i, j, k), -1 otherwise */
    uint8_t euler; /* 1 for the Eulerian sequences */
    char name[4];
    uint8_t idx[9]; /* idx[3 m + n] = 3 p[m] + p[n]: where base entry (m, n) lies in T */
} cardan_seq_info;

extern const cardan_seq_info cardan_seq_table[CARDAN_SEQ_COUNT];

/* The initialiser of cardan_seq_table (cardan_seq.c), also for translation
 * units that want the entries as compile-time constants. */
#define CARDAN_SEQ_IDX(i, j, k)                                                                    \
    {                                                                                              \
        3 * (i) + (i), 3 * (i) + (j), 3 * (i) + (k), 3 * (j) + (i), 3 * (j) + (j), 3 * (j) + (k),  \
            3 * (k) + (i), 3 * (k) + (j), 3 * (k) + (k)                                            \
    }
#define CARDAN_SEQ_ENTRY(i, j, k, parity, euler, name)                                             \
    {                                                                                              \
        {i, j, k}, parity, euler, name, CARDAN_SEQ_IDX(i, j, k)                                    \
    }
#define CARDAN_SEQ_TABLE_INIT                                                                      \
    {                                                                                              \
        CARDAN_SEQ_ENTRY(0, 1, 2, 1, 0, "XYZ"), CARDAN_SEQ_ENTRY(0, 2, 1, -1, 0, "XZY"),           \
            CARDAN_SEQ_ENTRY(1, 0, 2, -1, 0, "YXZ"), CARDAN_SEQ_ENTRY(1, 2, 0, 1, 0, "YZX"),       \
            CARDAN_SEQ_ENTRY(2, 0, 1, 1, 0, "ZXY"), CARDAN_SEQ_ENTRY(2, 1, 0, -1, 0, "ZYX"),       \
            CARDAN_SEQ_ENTRY(0, 1, 2, 1, 1, "XYX"), CARDAN_SEQ_ENTRY(0, 2, 1, -1, 1, "XZX"),       \
            CARDAN_SEQ_ENTRY(1, 0, 2, -1, 1, "YXY"), CARDAN_SEQ_ENTRY(1, 2, 0, 1, 1, "YZY"),       \
            CARDAN_SEQ_ENTRY(2, 0, 1, 1, 1, "ZXZ"), CARDAN_SEQ_ENTRY(2, 1, 0, -1, 1, "ZYZ"),       \
    }

/*
 * The two double extractions behind cardan_angles_from_matrix on x86-64
 * (cardan_double.c with CARDAN_AVX2_DISPATCH): SSE2, two lanes, and AVX2,
 * four lanes (cardan_double_avx2.c; call it only when the CPU has AVX2).
 * Same arguments, results and bits as cardan_angles_from_matrix.
 */
cardan_status cardan_angles_from_matrix_sse2(cardan_seq seq, const double t[9], cardan_angles *out,
                                             cardan_angles *alt);
cardan_status cardan_angles_from_matrix_avx2(cardan_seq seq, const double t[9], cardan_angles *out,
                                             cardan_angles *alt);
/* The same pair for cardan_angles_from_matrices. */
cardan_status cardan_angles_from_matrices_sse2(cardan_seq seq, size_t n, const double *t,
                                               cardan_angles *out, cardan_angles *alt,
                                               cardan_status *st);
cardan_status cardan_angles_from_matrices_avx2(cardan_seq seq, size_t n, const double *t,
                                               cardan_angles *out, cardan_angles *alt,
                                               cardan_status *st);
/* The float pair behind cardan_angles_from_matrices_f on x86-64 (cardan_float.c
 * with CARDAN_AVX2_MATRICES): SSE2, four lanes, and AVX2, eight (cardan_float_avx2.c). */
cardan_status cardan_angles_from_matrices_sse2_f(cardan_seq seq, size_t n, const float *t,
                                                 cardan_angles_f *out, cardan_angles_f *alt,
                                                 cardan_status *st);
cardan_status cardan_angles_from_matrices_avx2_f(cardan_seq seq, size_t n, const float *t,
                                                 cardan_angles_f *out, cardan_angles_f *alt,
                                                 cardan_status *st);
/* The same pair for cardan_angles_from_quat. */
cardan_status cardan_angles_from_quat_sse2(cardan_seq seq, const double q[4], cardan_angles *out,
                                           cardan_angles *alt);
cardan_status cardan_angles_from_quat_avx2(cardan_seq seq, const double q[4], cardan_angles *out,
                                           cardan_angles *alt);

/*
 * Test access to the fixed-point quaternion path's atan2 (cardan_fixed.c), for
 * host_tests/test_fixed.c: the kernel, the angle of (den, num) for 0 <= num <=
 * den, 0 < den < 2^32, in BAM32 [0, 2^29] and its length in *mag (not NULL);
 * 0 and 0 outside that domain; and its tables (129, 129, 256 and 256 entries).
 */
uint32_t cardan_fixed_test_octant(uint32_t num, uint32_t den, uint32_t *mag);
void cardan_fixed_test_tables(const uint32_t **qatan, const uint32_t **qlen, const uint32_t **qrc,
                              const uint16_t **recip);
/* The matrix check's deviation of t in Q30 LSB (UINT32_MAX for an element beyond the
 * tolerance) and in *small the 64-bit shortcut's verdict (1: the deviation is at most 16). */
uint32_t cardan_fixed_test_deviation(const int32_t t[9], int *small);

/** Entry of the base matrix: element (m, n) of T relabelled for info. */
#define CARDAN_M(info, t, m, n) ((t)[(info)->idx[3 * (m) + (n)]])

#endif /* CARDAN_CARDAN_INTERNAL_H */
