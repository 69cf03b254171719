/* SPDX-License-Identifier: MIT */
/**
 * @file cardan_fixed.h
 * @brief Orientation angles in fixed point: integer only, for MCUs without an FPU.
 *
 * Same convention and semantics as cardan.h (passive matrices, row-major,
 * canonical set, other set, lock flag with the determined combination,
 * tracker), in integer arithmetic only: no float or double, no libm, no
 * division in the extraction, tables of at most 1 KiB each (the Cortex-M0
 * build is checked by `make test`).  Results are bit-identical on every C99 target:
 * no right shift of a negative number, no signed overflow, no assumption on
 * the width of int (only on int32_t/int64_t being two's complement, which
 * C99 requires of the exact-width types).
 *
 * Formats:
 * - Matrix elements and Q30 quaternions: int32_t, 1.0 = 2^30 (CARDAN_Q30_ONE).
 * - Q14 quaternions: int16_t, 1.0 = 2^14 (the BNO055's unit).
 * - Angles, BAM32: int32_t binary angle, 2^32 per turn, 1 LSB = 2 pi / 2^32
 *   rad = 1.46e-9 rad; two's-complement wrap-around is arithmetic modulo
 *   2 pi; INT32_MIN stands for +pi, so every int32_t is a canonical angle in
 *   (-pi, pi].  theta uses the same unit: Cardanian theta lies in
 *   [-2^30, 2^30], Eulerian theta in [0, 2^31) or INT32_MIN (= pi).
 *
 * Accuracy (against a long-double reference on the same quantised input,
 * tested by host_tests/test_fixed.c on 10^6 random rotations, a grid, the
 * near-lock families, matrices off orthonormal by up to 8e-4 and the shared
 * vectors): theta within 3e-8 rad everywhere (theta and the combination
 * measured within 8.8e-9 on rounded rotations); phi and psi within 3e-8 rad +
 * 2e-9 rad / c, with c = |cos theta| (Cardanian) or |sin theta| (Eulerian),
 * i.e. within 2.3e-7 rad for c >= 1e-2 (measured 3.7e-8 on rounded rotations,
 * 8.5e-8 on the matrices that needed orthonormalising; the error times c
 * stays below 7e-10 rad near the lock); the combination within 3e-8 rad for c
 * < 0.25, where it is taken from its own well-conditioned vector, and within
 * the sum of the phi and psi bounds, 2 (3e-8 + 2e-9 / c) <= 7.6e-8 rad, for c
 * >= 0.25, where it is phi + psi or phi - psi (measured 3.2e-8 on the
 * orthonormalised matrices, 9e-9 on rounded rotations). The bound,
 * 8.7e-6 rad (0.0005 degree), is met with a wide margin.
 *
 * Method (no division, 32-bit products only): every atan2 reduces its
 * vector to the first octant, rotates it by a table angle atan(k/32) (k from
 * a 256-entry reciprocal table) and adds the residual angle, |r| <= 0.018:
 * - phi (and, near the lock, the combination): r - r^3/3 with r = y/x from
 *   the reciprocal table and a second-order Newton step; errs by at most
 *   5.6e-9 rad (3.8 BAM32 LSB, measured over 2e7 random vectors), its length
 *   output, c, by a relative 2e-8;
 * - theta, from a unit-length row: the residual's sine is y times a table
 *   constant, no reciprocal at all (3.3e-9 rad, lengths off by 1e-7);
 * - psi for c >= 0.25, from a vector of length c: the sine with one
 *   reciprocal of c (7.4e-9 rad).
 * Tables: 908 bytes.  See cardan_matrix_from_quat_q14 for the Q14 input bound.
 *
 * Quaternion path (cardan_angles_from_quat_q14/_q30): no matrix and no
 * rotation check (every non-zero quaternion is a rotation).  A Cardanian
 * sequence (i, j, k) is turned into the Eulerian (i, j, i) problem by q (1 +
 * e_j), a quarter turn about j (theta' = theta + pi/2, psi' = -e psi, e the
 * parity); of the Eulerian form (w', x'_i, x'_j, x'_k), scaled exactly to 31
 * bits, h+ = atan2(x'_i, w') = (phi + psi') / 2, h- = atan2(e x'_k, x'_j) =
 * (phi - psi') / 2 and theta' / 2 = atan2(|(x'_j, x'_k)|, |(w', x'_i)|), the
 * two lengths being the first two atan2's length outputs; phi = h+ + h-,
 * psi' = h+ - h- and the combination 2 h+ (lower lock) or 2 h- (upper lock),
 * all exact in BAM32.  Its atan2 (cheaper than the matrix path's, for the
 * Cortex-M0): tables of 128 steps per octant (atan(k/128), 128/|(128, k)|,
 * and a reciprocal seed of 2 pi x with its rounding: 516 + 516 + 1024 bytes,
 * beside the shared 512-byte reciprocal table), the residual |r| <= 0.0042
 * taken as r (r^3/3 dropped) with one first-order Newton term: within 2.6e-8
 * rad (measured 2.5e-8), lengths within a relative 7e-8 (measured 3.4e-8);
 * test_fixed checks the kernel against these bounds and every table entry
 * against its formula.
 * Accuracy against the long-double reference of the same quaternion
 * (host_tests/test_fixed.c: 10^6 random Q14 and Q30 quaternions of five
 * scales each, near-lock families, exact locks and midpoints): theta within
 * 2e-7 rad everywhere (twice an atan2 error plus the lengths' ratio, 2 (2.6e-8
 * + 7e-8); measured 5.0e-8) and the combination within 1.5e-7 (twice an
 * atan2 error; measured 4.6e-8); phi and psi within 1e-7 rad
 * for Q14 inputs (scaled exactly; measured 3.8e-8) and within 1e-7 rad + 3e-9
 * rad / c for Q30 inputs, whose Cardanian sums above 2^31 lose up to two low
 * bits (< 1 unit of the scaled components, at most 2.6e-9 rad / c; measured
 * 5.6e-8 at c >= 1e-2, 4.9e-10 rad / c nearer the lock).  Cost (make
 * bench-target, QEMU instruction counts on seeded Q14 quaternions, XYZ / ZYX
 * / ZXZ): Cortex-M0 633 / 625 / 606 (the matrix path: 1,046 / 1,049 /
 * 1,045), Cortex-M4F 433 / 429 / 416 (613 / 612 / 603); on the M0, 407 of
 * them are the three atan2.  The Q30 entry on the same quaternions times
 * 2^16 (the node's call): M0 652 / 643 / 630, M4F 438 / 435 / 425
 * (components of +-1.0 or beyond take a 64-bit path).  Results are
 * bit-identical on host and targets (make test-target).
 */
#ifndef CARDAN_CARDAN_FIXED_H
#define CARDAN_CARDAN_FIXED_H

#include <stdint.h>

#include "cardan.h"

#ifdef __cplusplus
extern "C" {
#endif

/** 1.0 in Q30 (matrix elements, Q30 quaternions). */
#define CARDAN_Q30_ONE ((int32_t)1 << 30)
/** 1.0 in Q14 (BNO055 quaternions). */
#define CARDAN_Q14_ONE ((int16_t)(1 << 14))
/** pi/2 in BAM32; -pi/2 is its negative and +pi is INT32_MIN. */
#define CARDAN_BAM_HALF_PI ((int32_t)1 << 30)

/**
 * Gimbal lock threshold in Q30: the lock is reported when |cos theta|
 * (Cardanian) or |sin theta| (Eulerian), taken from the matrix, is at most
 * 2^15 / 2^30 = 3.05e-5 (theta within 3.05e-5 rad of the lock).  There phi
 * and psi alone would carry about 2^-31 / 2^-15 = 1.5e-5 rad of input
 * quantisation error; theta and the combination stay within 3e-8 rad.
 */
#define CARDAN_LOCK_THRESHOLD_Q 32768

/**
 * Rotation tolerance in Q30 (1073742 = 1.0e-3): a matrix element beyond
 * 1 + tol, or a deviation beyond tol in |r1|^2 - 1, |r2|^2 - 1, r1.r2 or
 * r1 x r2 - r3 (r = rows), is CARDAN_ERR_NOT_ROTATION.  Within it, a matrix
 * whose deviation exceeds 16 LSB (1.5e-8) is replaced by its nearest
 * rotation (Newton-Schulz in Q30) before the angles are taken; rounded
 * rotations and the matrices of cardan_matrix_from_quat_q14/q30 stay below
 * 6 LSB and are used as they are.  The deviation is computed in 32-bit
 * products, within 8 LSB of the exact one (the thresholds apply to it).
 * Cores with a 64-bit multiply (hosts, Cortex-M4F) first compute the exact
 * deviation; within 8 LSB the 32-bit one is at most 16, so the matrix is
 * used as it is without it (the same outcome, fewer instructions).
 */
#define CARDAN_ROT_TOL_Q 1073742

/** Angles of one orientation, BAM32 (see above); members as cardan_angles. */
typedef struct {
    int32_t phi;      /* first rotation, BAM32 in (-pi, pi] */
    int32_t theta;    /* second rotation, BAM32 */
    int32_t psi;      /* third rotation, BAM32 in (-pi, pi] */
    int32_t combo;    /* phi + psi (SUM) or phi - psi (DIFF) of the nearest lock, BAM32 */
    cardan_lock lock; /* CARDAN_LOCK_NONE, or which combination alone is determined */
    uint8_t alt;      /* 1 for the other solution set (alt output, tracker) */
} cardan_angles_q;

/**
 * Unwrapped angles (tracker output) in BAM32 units held in int64_t, so that
 * multi-turn values (a triple somersault: 6 pi = 3 * 2^32) are representable.
 */
typedef struct {
    int64_t phi;      /* BAM32 units, unwrapped */
    int64_t theta;    /* BAM32 units, unwrapped */
    int64_t psi;      /* BAM32 units, unwrapped */
    int32_t combo;    /* canonical combination, BAM32 in (-pi, pi] */
    cardan_lock lock; /* lock flag of this sample */
    uint8_t alt;      /* 1 when the other solution set was picked */
} cardan_angles_q64;

/**
 * Fixed-point tracker (caller-owned; all members private).  Semantics of
 * cardan_tracker: nearest solution set, unwrapping, at the lock the previous
 * psi is kept and the rest goes to phi.  Unwrapped angles are valid up to
 * 2^30 turns; beyond that the tracker restarts from the canonical set.
 */
typedef struct {
    cardan_seq seq;
    uint8_t started;
    int64_t phi, theta, psi; /* BAM32 units, unwrapped, of the last sample */
} cardan_tracker_q;

/* ---- angles from a matrix ---- */

/**
 * Canonical angles (BAM32) of the Q30 rotation matrix t (row-major) into *out
 * and, when alt is not NULL, the other set into *alt.  At the lock (see
 * CARDAN_LOCK_THRESHOLD_Q) out->lock says which combination is determined,
 * theta and combo keep their full accuracy and the split is psi = 0,
 * phi = combo (alt: the other set of that split).  Everywhere
 * phi + psi (SUM) or phi - psi (DIFF) equals combo exactly (modulo 2^32).
 * Errors: CARDAN_ERR_ARG (NULL, bad seq), CARDAN_ERR_NOT_ROTATION (see
 * CARDAN_ROT_TOL_Q); on error *out and *alt are untouched.
 */
cardan_status cardan_angles_from_matrix_q30(cardan_seq seq, const int32_t t[9],
                                            cardan_angles_q *out, cardan_angles_q *alt);

/**
 * cardan_angles_from_matrix_q30 for n matrices: t holds 9 n entries (matrix i
 * at t + 9 i), out[i] (and alt[i] when alt is not NULL) its angles, bit for
 * bit those of the single call, and st[i] (when st is not NULL) its status.
 * Returns CARDAN_ERR_ARG for an invalid seq or NULL t or out (n > 0), else
 * the error of the first matrix that failed, or CARDAN_OK; a failed matrix
 * leaves out[i] and alt[i] untouched and the rest go on.  On x86-64 CPUs with
 * AVX2 24 matrices at a time in vector lanes (for host simulation of
 * recorded series; they use float conversions and a division, which may set
 * the inexact flag, and run only under round to nearest with inexact
 * masked, else the loop); elsewhere a loop over the single call.  t must not
 * overlap out, alt or st.
 */
cardan_status cardan_angles_from_matrices_q30(cardan_seq seq, size_t n, const int32_t *t,
                                              cardan_angles_q *out, cardan_angles_q *alt,
                                              cardan_status *st);

/* ---- quaternions ---- */

/**
 * Q30 matrix T of the quaternion q = (w, x, y, z) (Hamilton, scalar first,
 * R(q) = transpose(T), as cardan_matrix_from_quat), Q14 (int16_t, 1.0 =
 * 2^14).  q need not be unit: it is normalised exactly in integers (any
 * scale; elements within 2 LSB of the exact ones).  Input bound: rounding a
 * unit quaternion to Q14 (|error| <= 2^-15 per component) turns the frame by
 * at most 2^-13 = 1.22e-4 rad, so against the unquantised orientation theta
 * errs by at most 1.22e-4 rad, the combination by sqrt(2) * 1.22e-4 =
 * 1.73e-4 rad and phi, psi by 1.22e-4 rad / c (c as above), plus the
 * extractor's error; twice that for joint angles from two Q14 quaternions.
 * Errors: CARDAN_ERR_ARG (NULL), CARDAN_ERR_DEGENERATE (zero q).
 */
cardan_status cardan_matrix_from_quat_q14(const int16_t q[4], int32_t t[9]);

/** As cardan_matrix_from_quat_q14 for a Q30 quaternion (int32_t, 1.0 = 2^30, any scale;
 * elements within 2 LSB while every |q[i]| < 2^30, within 5 LSB beyond, where q is first
 * shifted down by 1 or 2 bits). */
cardan_status cardan_matrix_from_quat_q30(const int32_t q[4], int32_t t[9]);

/**
 * Canonical angles (BAM32) of the Q14 quaternion q = (w, x, y, z) (Hamilton,
 * scalar first, as cardan_matrix_from_quat_q14; any non-zero scale, q and -q
 * give the same bits) into *out, the other set into *alt (if not NULL),
 * directly, without the matrix: the semantics of cardan_angles_from_matrix_q30
 * on cardan_matrix_from_quat_q14(q) (lock flag, combo, psi = 0 and phi =
 * combo at the lock).  Lock rule: the computed theta' (Eulerian theta, or
 * Cardanian theta + pi/2) within asin(CARDAN_LOCK_THRESHOLD_Q / 2^30) =
 * 20861 BAM32 (3.0518e-5 rad) of 0 or pi, inclusive (the flag agrees with
 * the matrix path's but within 2e-8 of the threshold); the nearest lock, whose
 * combination combo is, is theta' = 0 when |(w', x'_i)| >= |(x'_j, x'_k)|
 * (exactly), else pi.  Accuracy: see "Quaternion path" above.  Errors:
 * CARDAN_ERR_ARG (NULL q or out, bad seq), CARDAN_ERR_DEGENERATE (zero q); on
 * error *out and *alt are untouched.
 */
cardan_status cardan_angles_from_quat_q14(cardan_seq seq, const int16_t q[4], cardan_angles_q *out,
                                          cardan_angles_q *alt);

/** As cardan_angles_from_quat_q14 for a Q30 quaternion (int32_t, 1.0 = 2^30, any non-zero scale).
 * When a component is +-2^30 or beyond, the Eulerian form is shifted down to 31 bits first, and
 * the nearest lock is decided exactly on that shifted form (within 3e-9 rad of theta' = pi/2
 * it may differ from the unshifted one's). */
cardan_status cardan_angles_from_quat_q30(cardan_seq seq, const int32_t q[4], cardan_angles_q *out,
                                          cardan_angles_q *alt);

/* ---- joints ---- */

/**
 * T_D/P = T_D/G * transpose(T_P/G) in Q30 (both inputs checked and, if need
 * be, orthonormalised as in cardan_angles_from_matrix_q30).  t_dp must not
 * alias the inputs.  Errors: CARDAN_ERR_ARG, CARDAN_ERR_NOT_ROTATION.
 */
cardan_status cardan_joint_matrix_q30(const int32_t t_pg[9], const int32_t t_dg[9],
                                      int32_t t_dp[9]);

/** Joint angles of D relative to P from two Q30 matrices (see cardan_angles_from_matrix_q30). */
cardan_status cardan_joint_angles_q30(cardan_seq seq, const int32_t t_pg[9], const int32_t t_dg[9],
                                      cardan_angles_q *out, cardan_angles_q *alt);

/**
 * Joint angles from the two segments' Q14 quaternions in the global frame
 * (q_dp = conj(q_p) * q_d, exact in integers, reduced to 30 bits, then
 * cardan_angles_from_quat_q30).  Errors: CARDAN_ERR_ARG, CARDAN_ERR_DEGENERATE
 * (a zero quaternion).
 */
cardan_status cardan_joint_angles_quat_q14(cardan_seq seq, const int16_t q_p[4],
                                           const int16_t q_d[4], cardan_angles_q *out,
                                           cardan_angles_q *alt);

/** As cardan_joint_angles_quat_q14 for Q30 quaternions (int32_t, any scale). */
cardan_status cardan_joint_angles_quat_q30(cardan_seq seq, const int32_t q_p[4],
                                           const int32_t q_d[4], cardan_angles_q *out,
                                           cardan_angles_q *alt);

/* ---- tracker ---- */

/** Starts a fixed-point tracker for seq with no history.  CARDAN_ERR_ARG for NULL or a bad seq. */
cardan_status cardan_tracker_init_q(cardan_tracker_q *tr, cardan_seq seq);

/** Forgets the history: the next sample gives the canonical set again.  NULL is ignored. */
void cardan_tracker_reset_q(cardan_tracker_q *tr);

/**
 * Moves the history by whole turns (exact multiples of 2^32) into (-pi, pi]: later
 * outputs continue from there, shifted by the same turns (as cardan_tracker_rebase).  Keeps
 * a long-running caller's outputs far from the 2^30-turn restart and from the int32_t range
 * of cardan_bam64_to_cdeg32.  No-op without history.  CARDAN_ERR_ARG for NULL.
 */
cardan_status cardan_tracker_rebase_q(cardan_tracker_q *tr);

/**
 * Feeds one Q30 matrix and writes continuous angles (BAM32 units in int64_t,
 * unwrapped) into *out; out->alt says which set was picked, out->lock the
 * lock flag.  On error (codes as cardan_angles_from_matrix_q30) the history
 * is kept and *out untouched.
 */
cardan_status cardan_tracker_update_q(cardan_tracker_q *tr, const int32_t t[9],
                                      cardan_angles_q64 *out);

/**
 * Feeds one already-extracted canonical sample (as cardan_angles_from_matrix_q30
 * or the joint functions give it).  CARDAN_ERR_ARG for NULL or a bad lock value.
 */
cardan_status cardan_tracker_update_angles_q(cardan_tracker_q *tr, const cardan_angles_q *canon,
                                             cardan_angles_q64 *out);

/* ---- integer conversions (CAN units) ---- */

/**
 * BAM32 to 0.01 degree, correctly rounded (bam * 36000 / 2^32 = bam * 1125 /
 * 2^27 in exact integers), halves away from zero; the result is in
 * [-17999, 18000]: +pi (INT32_MIN) and anything that rounds to -18000 give
 * +18000.  Exact: 0, +-90 and 180 degrees map to 0, +-9000 and 18000.
 */
int16_t cardan_bam_to_cdeg(int32_t bam);

/**
 * Unwrapped BAM32 units (tracker output) to 0.01 degree in int32_t, rounded
 * as cardan_bam_to_cdeg (no wrapping: 6 pi gives 108000), saturated to
 * INT32_MIN..INT32_MAX beyond +-21.47e6 degrees.
 */
int32_t cardan_bam64_to_cdeg32(int64_t bam);

/**
 * 0.01 degree to BAM32: the nearest BAM32 value (no ties occur), wrapped
 * modulo 360 degrees (+-18000 give INT32_MIN = +pi).  For every c in
 * [-17999, 18000], cardan_bam_to_cdeg(cardan_bam_from_cdeg(c)) == c.
 * Uses one 64-bit division: for receivers, not for the extraction path.
 */
int32_t cardan_bam_from_cdeg(int16_t cdeg);

/**
 * BAM32 to BAM16 (2^16 per turn, INT16_MIN = +pi): nearest, halves upward,
 * wrapped (values within 2^15 LSB below +pi round to +pi).
 */
int16_t cardan_bam_to_bam16(int32_t bam);

/**
 * Q30 quaternion to Q14 (e.g. to publish it on CAN): each component
 * rounded to nearest (halves away from zero) and saturated to int16_t.
 * No normalisation.  CARDAN_ERR_ARG for NULL.
 */
cardan_status cardan_quat_q14_from_q30(const int32_t q30[4], int16_t q14[4]);

#ifdef __cplusplus
}
#endif

#endif /* CARDAN_CARDAN_FIXED_H */
