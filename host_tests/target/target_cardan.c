/* SPDX-License-Identifier: MIT */
/**
 * @file target_cardan.c
 * @brief The cardan library on the target CPUs: self-checks and an output dump compared with the
 * host.
 *
 * One C99 program, no heap, built three times: for the Cortex-M4F (float
 * and fixed point, QEMU -M mps2-an386), for the Cortex-M0 (fixed point
 * only, -DTARGET_CARDAN_FIXED_ONLY, QEMU -M microbit) and for the host.  It
 * prints through target.h (semihosting on the target) two kinds of lines:
 * - "ok <name>" / "FAIL <name>": checks against independent references
 *   (analytic angles, exact lock matrices, error codes), closed by the
 *   project's line "N passed, N failed, N skipped";
 * - the dump: "Q ..." lines (fixed-point outputs, hex) that must be
 *   bit-identical to the host's, and "F ..." lines (float outputs) whose
 *   "a:" (canonical angle, compared modulo 2 pi) and "f:" (other float)
 *   tokens are IEEE bit patterns in hex, compared within a bound by
 *   host_tests/target/target_compare.c; all other tokens must match exactly.
 * Inputs come from a seeded xorshift32 generator and integer arithmetic (the
 * float inputs are integers scaled by powers of two, exact in float), so the
 * host and every target see the same bits.
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "cardan.h"
#include "cardan_fixed.h"
#include "target.h"
#include "target_check.h"

#define N_QUAT  200  /* random Q14 and Q30 quaternions (x 12 sequences each) */
#define N_QLOCK 96   /* quaternions at exact locks and midpoints (x 12 sequences each) */
#define N_NOISY 100  /* perturbed matrices within the tolerance (Newton-Schulz path) */
#define N_BAD   24   /* matrices beyond the tolerance (error path) */
#define N_EDGE  200  /* rotations moved by 1..12 LSB (about the deviation shortcut) */
#define N_EPS   8    /* near-lock offsets per lock matrix */
#define N_WALK  400  /* tracker samples per sequence */
#define N_JOINT 100  /* joint angle pairs */
#define N_CONV  2000 /* integer conversions */

/* ---- output ---- */

static uint32_t dump_hash = 2166136261u; /* FNV-1a over the Q lines */

static void hash_str(const char *s)
{
    while (*s != '\0') {
        dump_hash ^= (uint8_t)*s++;
        dump_hash *= 16777619u;
    }
}

static void hash_hex(uint64_t v, int digits)
{
    static const char hex[] = "0123456789abcdef";
    for (int i = digits - 1; i >= 0; i--) {
        const char c[2] = {hex[(v >> (4 * i)) & 0xfu], '\0'};
        hash_str(c);
    }
}

/* A Q line is printed and hashed token by token. */
static void q_begin(const char *tag, int idx)
{
    target_print_str("Q ");
    target_print_str(tag);
    target_print_str(" ");
    target_print_dec(idx);
    hash_str(tag);
    hash_hex((uint32_t)idx, 8);
}

static void q_hex(uint64_t v, int digits)
{
    target_print_str(" ");
    target_print_hex(v, digits);
    hash_hex(v, digits);
}

static void q_i32(int32_t v)
{
    q_hex((uint32_t)v, 8);
}

static void q_end(void)
{
    target_print_str("\n");
    hash_str("\n");
}

/* ---- deterministic inputs ---- */

static uint32_t rng_state = 0x9E3779B9u;

static uint32_t rng_next(void)
{
    uint32_t x = rng_state;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    rng_state = x;
    return x;
}

/* Uniform integer in [-m, m] (m < 2^31). */
static int32_t rng_range(uint32_t m)
{
    return (int32_t)(rng_next() % (2u * m + 1u)) - (int32_t)m;
}

static void rand_q14(int16_t q[4])
{
    do {
        for (int i = 0; i < 4; i++) {
            q[i] = (int16_t)rng_range(16384u);
        }
    } while (q[0] == 0 && q[1] == 0 && q[2] == 0 && q[3] == 0);
}

static void rand_q30(int32_t q[4])
{
    do {
        for (int i = 0; i < 4; i++) {
            q[i] = rng_range(1u << 30);
        }
    } while (q[0] == 0 && q[1] == 0 && q[2] == 0 && q[3] == 0);
}

/*
 * The 24 proper rotations with entries in {0, +1, -1} (signed permutation
 * matrices with determinant +1), scaled by `one`: every sequence meets its
 * gimbal lock exactly in some of them.  k in 0..23.
 */
static void perm_matrix(int k, int32_t one, int32_t m[9])
{
    static const uint8_t perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                        {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    static const int8_t perm_sign[6] = {1, -1, -1, 1, 1, -1};
    const int p = k / 4;
    const int s = k % 4; /* signs of rows 0 and 1; row 2 makes det = +1 */
    int32_t sg[3];
    sg[0] = (s & 1) ? -1 : 1;
    sg[1] = (s & 2) ? -1 : 1;
    sg[2] = sg[0] * sg[1] * perm_sign[p];
    for (int i = 0; i < 9; i++) {
        m[i] = 0;
    }
    for (int r = 0; r < 3; r++) {
        m[3 * r + perms[p][r]] = sg[r] * one;
    }
}

/* ---- fixed point: dump ---- */

static void dump_angles_q(const char *tag, int idx, int seq, cardan_status st,
                          const cardan_angles_q *o, const cardan_angles_q *a)
{
    q_begin(tag, idx);
    q_hex((uint32_t)seq, 2);
    q_i32((int32_t)st);
    if (st == CARDAN_OK) {
        q_i32(o->phi);
        q_i32(o->theta);
        q_i32(o->psi);
        q_i32(o->combo);
        q_hex((uint32_t)o->lock, 1);
        q_i32(a->phi);
        q_i32(a->theta);
        q_i32(a->psi);
        q_i32(a->combo);
        q_hex((uint32_t)a->lock, 1);
    }
    q_end();
}

static void dump_matrix_q(const char *tag, int idx, cardan_status st, const int32_t *t)
{
    q_begin(tag, idx);
    q_i32((int32_t)st);
    if (st == CARDAN_OK) {
        for (int i = 0; i < 9; i++) {
            q_i32(t[i]);
        }
    }
    q_end();
}

/* Extraction of t for every sequence. */
static void extract_all_q(const char *tag, int idx, const int32_t t[9])
{
    for (int s = 0; s < (int)CARDAN_SEQ_COUNT; s++) {
        cardan_angles_q o;
        cardan_angles_q a;
        memset(&o, 0, sizeof o);
        memset(&a, 0, sizeof a);
        const cardan_status st = cardan_angles_from_matrix_q30((cardan_seq)s, t, &o, &a);
        dump_angles_q(tag, idx, s, st, &o, &a);
    }
}

/* The quaternion path (cardan_angles_from_quat_q14 / _q30) for every sequence. */
static void quat_all_q(const char *tag, int idx, const int16_t *q14, const int32_t *q30)
{
    for (int s = 0; s < (int)CARDAN_SEQ_COUNT; s++) {
        cardan_angles_q o;
        cardan_angles_q a;
        memset(&o, 0, sizeof o);
        memset(&a, 0, sizeof a);
        const cardan_status st = q14 != NULL
                                     ? cardan_angles_from_quat_q14((cardan_seq)s, q14, &o, &a)
                                     : cardan_angles_from_quat_q30((cardan_seq)s, q30, &o, &a);
        dump_angles_q(tag, idx, s, st, &o, &a);
    }
}

/* Small rotation about axis `axis` (Q30 quaternion (1, e), any scale) composed with m. */
static cardan_status compose_small_q(const int32_t m[9], int axis, int32_t e, int32_t out[9])
{
    int32_t q[4] = {CARDAN_Q30_ONE, 0, 0, 0};
    int32_t r[9];
    q[1 + axis] = e;
    const cardan_status st = cardan_matrix_from_quat_q30(q, r);
    if (st != CARDAN_OK) {
        return st;
    }
    return cardan_joint_matrix_q30(r, m, out); /* m * transpose(r) */
}

/*
 * q <- q * dq (Hamilton product, dq in Q30), truncated by 2^30, then
 * rescaled by a power of two so that max |q_i| stays in [2^27, 2^29): the
 * walk never overflows and its direction is all that matters.
 */
static void walk_step(int32_t q[4], const int32_t dq[4])
{
    const int64_t one = (int64_t)1 << 30;
    int64_t r[4];
    r[0] = ((int64_t)q[0] * dq[0] - (int64_t)q[1] * dq[1] - (int64_t)q[2] * dq[2] -
            (int64_t)q[3] * dq[3]) /
           one;
    r[1] = ((int64_t)q[0] * dq[1] + (int64_t)q[1] * dq[0] + (int64_t)q[2] * dq[3] -
            (int64_t)q[3] * dq[2]) /
           one;
    r[2] = ((int64_t)q[0] * dq[2] - (int64_t)q[1] * dq[3] + (int64_t)q[2] * dq[0] +
            (int64_t)q[3] * dq[1]) /
           one;
    r[3] = ((int64_t)q[0] * dq[3] + (int64_t)q[1] * dq[2] - (int64_t)q[2] * dq[1] +
            (int64_t)q[3] * dq[0]) /
           one;
    int64_t mx = 0;
    for (int i = 0; i < 4; i++) {
        const int64_t a = r[i] < 0 ? -r[i] : r[i];
        mx = a > mx ? a : mx;
    }
    for (int i = 0; i < 4; i++) {
        if (mx >= ((int64_t)1 << 29)) {
            r[i] /= 2;
        } else if (mx < ((int64_t)1 << 27)) {
            r[i] *= 2;
        }
        q[i] = (int32_t)r[i];
    }
}

static void dump_fixed(void)
{
    int32_t t[9];
    /* random Q14 quaternions: matrix and all extractions */
    for (int i = 0; i < N_QUAT; i++) {
        int16_t q[4];
        rand_q14(q);
        const cardan_status st = cardan_matrix_from_quat_q14(q, t);
        dump_matrix_q("mq14", i, st, t);
        if (st == CARDAN_OK) {
            extract_all_q("aq14", i, t);
        }
        quat_all_q("qq14", i, q, NULL);
    }
    /* random Q30 quaternions */
    for (int i = 0; i < N_QUAT; i++) {
        int32_t q[4];
        int16_t q14[4];
        rand_q30(q);
        const cardan_status st = cardan_matrix_from_quat_q30(q, t);
        dump_matrix_q("mq30", i, st, t);
        if (st == CARDAN_OK) {
            extract_all_q("aq30", i, t);
        }
        quat_all_q("qq30", i, NULL, q);
        const cardan_status s14 = cardan_quat_q14_from_q30(q, q14);
        q_begin("q14of30", i);
        q_i32((int32_t)s14);
        for (int k = 0; k < 4; k++) {
            q_hex((uint16_t)q14[k], 4);
        }
        q_end();
    }
    /* perturbed rotations within the tolerance, and beyond it */
    for (int i = 0; i < N_NOISY + N_BAD; i++) {
        int16_t q[4];
        rand_q14(q);
        (void)cardan_matrix_from_quat_q14(q, t);
        const uint32_t amp = i < N_NOISY ? (1u << (8 + i % 12)) : (1u << 22);
        for (int k = 0; k < 9; k++) {
            t[k] += rng_range(amp);
        }
        extract_all_q("anoisy", i, t);
    }
    /* rotations with every element moved by up to 1..12 LSB: deviations on both sides of the
     * 8 LSB of the 64-bit shortcut (M4F and hosts, not the M0) and of DEV_SKIP */
    for (int i = 0; i < N_EDGE; i++) {
        int16_t q[4];
        rand_q14(q);
        (void)cardan_matrix_from_quat_q14(q, t);
        for (int k = 0; k < 9; k++) {
            t[k] += rng_range(1u + (uint32_t)i % 12u);
        }
        extract_all_q("aedge", i, t);
    }
    /* exact gimbal locks and near-lock matrices */
    for (int k = 0; k < 24; k++) {
        perm_matrix(k, CARDAN_Q30_ONE, t);
        extract_all_q("alock", k, t);
        for (int e = 0; e < N_EPS; e++) {
            int32_t m[9];
            /* offsets 2^(6+2e)/2^30: 6e-8 .. 1e-3 rad, across the Q30 lock threshold */
            const int32_t eps = (int32_t)1 << (6 + 2 * e);
            const cardan_status st = compose_small_q(t, (k + e) % 3, (e & 1) ? -eps : eps, m);
            if (st == CARDAN_OK) {
                extract_all_q("anear", 8 * k + e, m);
            } else {
                dump_matrix_q("anear_err", 8 * k + e, st, m);
            }
        }
    }
    /* tracker along a random walk that passes near the locks */
    for (int s = 0; s < 3; s++) {
        static const cardan_seq seqs[3] = {CARDAN_XYZ, CARDAN_ZYX, CARDAN_ZXZ};
        cardan_tracker_q tr;
        (void)cardan_tracker_init_q(&tr, seqs[s]);
        int32_t q[4] = {(int32_t)1 << 28, 0, 0, 0}; /* any scale: kept within 2^27..2^29 */
        for (int i = 0; i < N_WALK; i++) {
            int32_t dq[4] = {CARDAN_Q30_ONE, rng_range(1u << 25), rng_range(1u << 25),
                             rng_range(1u << 25)};
            dq[1 + s] += (int32_t)1 << 26; /* drift about one axis: several turns */
            walk_step(q, dq);
            (void)cardan_matrix_from_quat_q30(q, t);
            cardan_angles_q64 o;
            memset(&o, 0, sizeof o);
            const cardan_status st = cardan_tracker_update_q(&tr, t, &o);
            q_begin("track", 1000 * s + i);
            q_i32((int32_t)st);
            q_hex((uint64_t)o.phi, 16);
            q_hex((uint64_t)o.theta, 16);
            q_hex((uint64_t)o.psi, 16);
            q_i32(o.combo);
            q_hex((uint32_t)o.lock, 1);
            q_hex(o.alt, 1);
            q_hex((uint64_t)cardan_bam64_to_cdeg32(o.phi), 8);
            q_end();
        }
    }
    /* joint angles from pairs of Q14 quaternions */
    for (int i = 0; i < N_JOINT; i++) {
        int16_t qp[4];
        int16_t qd[4];
        rand_q14(qp);
        rand_q14(qd);
        const cardan_seq seq = (cardan_seq)(i % (int)CARDAN_SEQ_COUNT);
        cardan_angles_q o;
        cardan_angles_q a;
        memset(&o, 0, sizeof o);
        memset(&a, 0, sizeof a);
        const cardan_status st = cardan_joint_angles_quat_q14(seq, qp, qd, &o, &a);
        dump_angles_q("joint", i, (int)seq, st, &o, &a);
    }
    /* the quaternion path at exact locks and midpoints: two components of a random Q14 / Q30
     * quaternion set to zero or to copies of the others, and small, extreme and zero ones */
    for (int i = 0; i < N_QLOCK; i++) {
        int16_t q[4];
        int32_t r[4];
        rand_q14(q);
        rand_q30(r);
        const int a = i % 4;
        const int b = (a + 1 + (i / 4) % 3) % 4;
        if (i % 3 == 0) {
            q[a] = 0;
            q[b] = 0;
            r[a] = 0;
            r[b] = 0;
        } else {
            q[a] = (int16_t)((i % 3 == 1) ? q[b] : -q[b]); /* |q[b]| <= 16384 */
            r[a] = (i % 3 == 1) ? r[b] : -r[b];
        }
        if (i % 16 == 15) {
            for (int k = 0; k < 4; k++) {
                q[k] = (int16_t)((q[k] & 1) ? 1 : -32768);
                r[k] = (r[k] & 1) ? 3 : INT32_MIN;
            }
        }
        quat_all_q("qlock14", i, q, NULL);
        quat_all_q("qlock30", i, NULL, r);
    }
    {
        const int16_t z14[4] = {0, 0, 0, 0};
        const int32_t z30[4] = {0, 0, 0, 0};
        quat_all_q("qzero14", 0, z14, NULL);
        quat_all_q("qzero30", 0, NULL, z30);
    }
    /* integer conversions */
    for (int i = 0; i < N_CONV; i++) {
        const int32_t bam = (int32_t)rng_next();
        const int16_t cd = (int16_t)rng_range(18000u);
        const int64_t big = (int64_t)bam * (int64_t)(i - N_CONV / 2);
        q_begin("conv", i);
        q_hex((uint16_t)cardan_bam_to_cdeg(bam), 4);
        q_hex((uint16_t)cardan_bam_to_bam16(bam), 4);
        q_i32(cardan_bam_from_cdeg(cd));
        q_i32(cardan_bam64_to_cdeg32(big));
        q_end();
    }
}

/* ---- fixed point: checks against independent references ---- */

static int32_t iabs32(int32_t v)
{
    return v < 0 ? -v : v;
}

static void checks_fixed(void)
{
    int32_t t[9] = {CARDAN_Q30_ONE, 0, 0, 0, CARDAN_Q30_ONE, 0, 0, 0, CARDAN_Q30_ONE};
    cardan_angles_q o;
    cardan_angles_q a;
    int ok = 1;
    for (int s = 0; s < (int)CARDAN_SEQ_COUNT; s++) {
        const cardan_status st = cardan_angles_from_matrix_q30((cardan_seq)s, t, &o, &a);
        const int euler = cardan_seq_is_euler((cardan_seq)s);
        /* identity: all zero (Cardanian); Eulerian: theta = 0 is the lock */
        ok &= st == CARDAN_OK && o.theta == 0 &&
              (euler ? o.lock != CARDAN_LOCK_NONE
                     : (o.phi == 0 && o.psi == 0 && o.lock == CARDAN_LOCK_NONE));
    }
    target_check(ok, "fixed_identity_all_sequences");

    /* T = R_X(phi) with cos = 3/5, sin = 4/5: phi = atan2(4, 3) = 633866811 BAM */
    const int32_t c = 644245094; /* round(0.6 * 2^30) */
    const int32_t s = 858993459; /* round(0.8 * 2^30) */
    const int32_t rx[9] = {CARDAN_Q30_ONE, 0, 0, 0, c, s, 0, -s, c};
    cardan_status st = cardan_angles_from_matrix_q30(CARDAN_XYZ, rx, &o, &a);
    target_check(st == CARDAN_OK && iabs32(o.phi - 633866811) <= 16 && iabs32(o.theta) <= 16 &&
                     iabs32(o.psi) <= 16 && o.lock == CARDAN_LOCK_NONE,
                 "fixed_xyz_phi_atan2_4_3");

    /* T = R_Y(+90 deg) = [[0,0,-1],[0,1,0],[1,0,0]]: XYZ lock, theta = +pi/2 exactly */
    const int32_t ry[9] = {0, 0, -CARDAN_Q30_ONE, 0, CARDAN_Q30_ONE, 0, CARDAN_Q30_ONE, 0, 0};
    st = cardan_angles_from_matrix_q30(CARDAN_XYZ, ry, &o, &a);
    target_check(st == CARDAN_OK && o.theta == CARDAN_BAM_HALF_PI && o.lock == CARDAN_LOCK_SUM &&
                     o.psi == 0 && o.phi == o.combo && o.combo == 0,
                 "fixed_xyz_lock_theta_half_pi");

    /* quaternion (2, 1, 0, 0) (any scale) is the same R_X: cos = 3/5, sin = 4/5 */
    const int16_t q[4] = {2 * 4096, 4096, 0, 0};
    int32_t m[9];
    st = cardan_matrix_from_quat_q14(q, m);
    ok = st == CARDAN_OK;
    for (int i = 0; i < 9 && ok; i++) {
        ok = iabs32(m[i] - rx[i]) <= 2;
    }
    target_check(ok, "fixed_quat_2_1_0_0_is_rx");

    /* error paths */
    const int32_t big = CARDAN_Q30_ONE + CARDAN_Q30_ONE / 2; /* 1.5 I: not a rotation */
    const int32_t scaled[9] = {big, 0, 0, 0, big, 0, 0, 0, big};
    const int16_t zero[4] = {0, 0, 0, 0};
    target_check(cardan_angles_from_matrix_q30(CARDAN_XYZ, NULL, &o, NULL) == CARDAN_ERR_ARG &&
                     cardan_angles_from_matrix_q30(CARDAN_SEQ_COUNT, rx, &o, NULL) ==
                         CARDAN_ERR_ARG &&
                     cardan_angles_from_matrix_q30(CARDAN_XYZ, scaled, &o, NULL) ==
                         CARDAN_ERR_NOT_ROTATION &&
                     cardan_matrix_from_quat_q14(zero, m) == CARDAN_ERR_DEGENERATE,
                 "fixed_error_codes");

    /* CAN units: exact right angles */
    target_check(cardan_bam_to_cdeg(CARDAN_BAM_HALF_PI) == 9000 &&
                     cardan_bam_to_cdeg(-CARDAN_BAM_HALF_PI) == -9000 &&
                     cardan_bam_to_cdeg(INT32_MIN) == 18000 && cardan_bam_to_cdeg(0) == 0,
                 "fixed_bam_to_cdeg_right_angles");
}

#ifndef TARGET_CARDAN_FIXED_ONLY

/* ---- float: dump ---- */

static uint32_t f_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

static void f_begin(const char *tag, int idx)
{
    target_print_str("F ");
    target_print_str(tag);
    target_print_str(" ");
    target_print_dec(idx);
}

static void f_int(int64_t v)
{
    target_print_str(" ");
    target_print_dec(v);
}

/* kind 'a': canonical angle (compared modulo 2 pi), 'f': any other float */
static void f_val(char kind, float v)
{
    const char p[4] = {' ', kind, ':', '\0'};
    target_print_str(p);
    target_print_hex(f_bits(v), 8);
}

static void f_end(void)
{
    target_print_str("\n");
}

static void dump_angles_f(const char *tag, int idx, int seq, cardan_status st,
                          const cardan_angles_f *o, const cardan_angles_f *a)
{
    f_begin(tag, idx);
    f_int(seq);
    f_int(st);
    if (st == CARDAN_OK) {
        f_int(o->lock);
        f_val('a', o->phi);
        f_val('a', o->theta);
        f_val('a', o->psi);
        f_val('a', o->combo);
        f_val('a', a->phi);
        f_val('a', a->theta);
        f_val('a', a->psi);
    }
    f_end();
}

static void rand_quat_f(float q[4])
{
    do {
        for (int i = 0; i < 4; i++) {
            q[i] = (float)rng_range(1u << 15) * 0x1p-15f; /* exact */
        }
    } while (q[0] == 0.0f && q[1] == 0.0f && q[2] == 0.0f && q[3] == 0.0f);
}

static void extract_all_f(const char *tag, int idx, const float t[9])
{
    for (int s = 0; s < (int)CARDAN_SEQ_COUNT; s++) {
        cardan_angles_f o;
        cardan_angles_f a;
        memset(&o, 0, sizeof o);
        memset(&a, 0, sizeof a);
        const cardan_status st = cardan_angles_from_matrix_f((cardan_seq)s, t, &o, &a);
        dump_angles_f(tag, idx, s, st, &o, &a);
    }
}

static void dump_matrix_f(const char *tag, int idx, cardan_status st, const float *t, int n)
{
    f_begin(tag, idx);
    f_int(st);
    if (st == CARDAN_OK) {
        for (int i = 0; i < n; i++) {
            f_val('f', t[i]);
        }
    }
    f_end();
}

static void dump_float(void)
{
    float t[9];
    for (int i = 0; i < N_QUAT; i++) {
        float q[4];
        float back[4];
        rand_quat_f(q);
        cardan_status st = cardan_matrix_from_quat_f(q, t);
        dump_matrix_f("mquat", i, st, t, 9);
        if (st != CARDAN_OK) {
            continue;
        }
        extract_all_f("afloat", i, t);
        st = cardan_quat_from_matrix_f(t, back);
        dump_matrix_f("quatback", i, st, back, 4);
    }
    /* matrices from angles (sinf/cosf of the C library: newlib on the target) */
    for (int i = 0; i < N_QUAT; i++) {
        const float phi = (float)rng_range(1u << 20) * 0x1p-18f; /* within +-4 rad */
        const float theta = (float)rng_range(1u << 20) * 0x1p-19f;
        const float psi = (float)rng_range(1u << 20) * 0x1p-18f;
        const cardan_status st = cardan_matrix_from_angles_f(
            (cardan_seq)(i % (int)CARDAN_SEQ_COUNT), phi, theta, psi, t);
        dump_matrix_f("mangles", i, st, t, 9);
    }
    /* exact and near locks */
    for (int k = 0; k < 24; k++) {
        int32_t m[9];
        perm_matrix(k, 1, m);
        for (int i = 0; i < 9; i++) {
            t[i] = (float)m[i];
        }
        extract_all_f("flock", k, t);
        for (int e = 0; e < N_EPS; e++) {
            /* offsets 2^-(4+2e): 6e-2 .. 1.5e-5 rad, across the float lock threshold */
            float dq[4] = {1.0f, 0.0f, 0.0f, 0.0f};
            float r[9];
            float near[9];
            dq[1 + (k + e) % 3] = (e & 1) ? -0x1p-4f : 0x1p-4f;
            for (int j = 0; j < e; j++) {
                dq[1 + (k + e) % 3] *= 0.25f;
            }
            (void)cardan_matrix_from_quat_f(dq, r);
            const cardan_status st = cardan_joint_matrix_f(r, t, near);
            if (st == CARDAN_OK) {
                extract_all_f("fnear", 8 * k + e, near);
            } else {
                dump_matrix_f("fnear_err", 8 * k + e, st, near, 0);
            }
        }
    }
    /* tracker along a float random walk */
    for (int s = 0; s < 3; s++) {
        static const cardan_seq seqs[3] = {CARDAN_XYZ, CARDAN_ZYX, CARDAN_ZXZ};
        cardan_tracker_f tr;
        (void)cardan_tracker_init_f(&tr, seqs[s]);
        float q[4] = {1.0f, 0.0f, 0.0f, 0.0f};
        for (int i = 0; i < N_WALK; i++) {
            float dq[4] = {1.0f, (float)rng_range(1u << 10) * 0x1p-15f,
                           (float)rng_range(1u << 10) * 0x1p-15f,
                           (float)rng_range(1u << 10) * 0x1p-15f};
            dq[1 + s] += 0x1p-4f;
            (void)cardan_quat_multiply_f(q, dq, q);
            (void)cardan_quat_normalize_f(q);
            (void)cardan_matrix_from_quat_f(q, t);
            cardan_angles_f o;
            memset(&o, 0, sizeof o);
            const cardan_status st = cardan_tracker_update_f(&tr, t, &o);
            f_begin("ftrack", 1000 * s + i);
            f_int(st);
            f_int(o.lock);
            f_int(o.alt);
            f_val('f', o.phi);
            f_val('f', o.theta);
            f_val('f', o.psi);
            f_end();
        }
    }
    /* joint angles from quaternion pairs */
    for (int i = 0; i < N_JOINT; i++) {
        float qp[4];
        float qd[4];
        rand_quat_f(qp);
        rand_quat_f(qd);
        const cardan_seq seq = (cardan_seq)(i % (int)CARDAN_SEQ_COUNT);
        cardan_angles_f o;
        cardan_angles_f a;
        memset(&o, 0, sizeof o);
        memset(&a, 0, sizeof a);
        const cardan_status st = cardan_joint_angles_quat_f(seq, qp, qd, &o, &a);
        dump_angles_f("fjoint", i, (int)seq, st, &o, &a);
    }
}

/* ---- float: checks against independent references ---- */

static float fabs_f(float v)
{
    return v < 0.0f ? -v : v;
}

static void checks_float(void)
{
    /* T = R_X(phi), cos = 3/5, sin = 4/5: phi = atan2(4, 3) = 0.927295218 rad */
    const float rx[9] = {1.0f, 0.0f, 0.0f, 0.0f, 0.6f, 0.8f, 0.0f, -0.8f, 0.6f};
    cardan_angles_f o;
    cardan_angles_f a;
    cardan_status st = cardan_angles_from_matrix_f(CARDAN_XYZ, rx, &o, &a);
    target_check(st == CARDAN_OK && fabs_f(o.phi - 0.927295218f) <= 1e-6f &&
                     fabs_f(o.theta) <= 1e-6f && fabs_f(o.psi) <= 1e-6f &&
                     o.lock == CARDAN_LOCK_NONE,
                 "float_xyz_phi_atan2_4_3");

    const float ry[9] = {0.0f, 0.0f, -1.0f, 0.0f, 1.0f, 0.0f, 1.0f, 0.0f, 0.0f};
    st = cardan_angles_from_matrix_f(CARDAN_XYZ, ry, &o, &a);
    target_check(st == CARDAN_OK && fabs_f(o.theta - 1.57079633f) <= 1e-6f &&
                     o.lock == CARDAN_LOCK_SUM && o.psi == 0.0f,
                 "float_xyz_lock_theta_half_pi");

    /* angles -> matrix -> angles, away from the lock */
    float t[9];
    int ok = 1;
    for (int s = 0; s < (int)CARDAN_SEQ_COUNT; s++) {
        const int euler = cardan_seq_is_euler((cardan_seq)s);
        const float th = euler ? 1.1f : 0.4f;
        ok &= cardan_matrix_from_angles_f((cardan_seq)s, 0.3f, th, -2.5f, t) == CARDAN_OK;
        ok &= cardan_angles_from_matrix_f((cardan_seq)s, t, &o, NULL) == CARDAN_OK;
        ok &= fabs_f(o.phi - 0.3f) <= 2e-6f && fabs_f(o.theta - th) <= 2e-6f &&
              fabs_f(o.psi + 2.5f) <= 2e-6f;
    }
    target_check(ok, "float_roundtrip_all_sequences");

    float nan_t[9] = {1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f};
    volatile float zero = 0.0f;
    nan_t[4] = zero / zero;
    const float zq[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    target_check(cardan_angles_from_matrix_f(CARDAN_XYZ, nan_t, &o, NULL) == CARDAN_ERR_NONFINITE &&
                     cardan_angles_from_matrix_f(CARDAN_XYZ, NULL, &o, NULL) == CARDAN_ERR_ARG &&
                     cardan_matrix_from_quat_f(zq, t) == CARDAN_ERR_DEGENERATE,
                 "float_error_codes");
}

#endif /* TARGET_CARDAN_FIXED_ONLY */

int main(void);

int main(void)
{
    checks_fixed();
    dump_fixed();
#ifndef TARGET_CARDAN_FIXED_ONLY
    checks_float();
    dump_float();
#endif
    /* the hash is printed, not hashed */
    target_print_str("Q hash 0 ");
    target_print_hex(dump_hash, 8);
    target_print_str("\n");
    return target_check_finish();
}
