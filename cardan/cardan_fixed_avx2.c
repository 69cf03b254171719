/* SPDX-License-Identifier: MIT */
/**
 * @file cardan_fixed_avx2.c
 * @brief cardan_angles_from_matrices_q30 for x86-64 CPUs with AVX2: 24 matrices per block.
 *
 * Compiled with -mavx2 and reached through cardan_angles_from_matrices_q30's
 * run-time dispatch.  Each lane computes what cardan_fixed.c computes for one
 * matrix, operation for operation: the 32-bit products there are products
 * modulo 2^32 (vpmulld), their shifts are logical (unsigned) or floor
 * (signed: asr32 = vpsrad), the 33-entry tables (cardan_fixed_internal.h)
 * are read by permutes within registers, the 256-entry reciprocal table is
 * computed (recip_seed: a float division, equal to every entry), and where
 * cardan_fixed.c branches on a value the lanes select.  So every lane has the bits of
 * cardan_angles_from_matrix_q30 (host_tests/test_fixed.c compares them).
 *
 * The lanes take a matrix whose deviation from a rotation is at most
 * DEV_SKIP (used as it is), far from the lock (psi from its own vector) or
 * near it (the combination from its pair, the lock flag), unless phi's
 * vector or (near the lock) the combination's pair lies on an octant edge (a
 * zero component, or both equal), where atan_octant returns early.  Any other matrix (an error, a
 * Newton-Schulz step, an octant edge) goes to cardan_angles_from_matrix_q30.
 * The octant edges are those of phi's vector and, near the lock, of the
 * combination's pair (theta's and psi's atan2 have none).
 *
 * A block is three groups of eight lanes worked side by side (see vx).  The
 * last 8..23 matrices of a call are padded to a block with identity
 * matrices, whose lanes are computed and dropped; fewer than eight take the
 * single call.
 */
#include <immintrin.h>
#include <stddef.h>
#include <stdint.h>

#include "cardan_fixed.h"
#include "cardan_fixed_internal.h"
#include "cardan_internal.h"

/*
 * The lanes: three groups of eight uint32_t (or int32_t) lanes, one matrix
 * per lane; masks are all ones or all zeros.  Every operation below is
 * applied to each group, one after the other: three independent dependency
 * chains, which the core overlaps (one group alone waits on the latency of
 * its chain: phi's atan2, then its length, then psi's reciprocal and atan2).
 * Per matrix on the x86-64 (Zen 4) this was measured on, 16 lanes took
 * about 0.8 of the time of 8, and 24 about 0.94 of 16; 32 were slower (spills).
 */
#define NGROUPS 3                 /* groups per block; the initialisers below list each one */
#define GROUP   8                 /* lanes per AVX2 register */
#define LANES   (NGROUPS * GROUP) /* matrices per block */

typedef struct {
    __m256i g[NGROUPS];
} vx;

#define AI static inline __attribute__((always_inline))
/* op(a), op(a, b), op(a, b, c) for each group */
#define VX1(op, a)                                                                                 \
    {                                                                                              \
        {                                                                                          \
            op((a).g[0]), op((a).g[1]), op((a).g[2])                                               \
        }                                                                                          \
    }
#define VX2(op, a, b)                                                                              \
    {                                                                                              \
        {                                                                                          \
            op((a).g[0], (b).g[0]), op((a).g[1], (b).g[1]), op((a).g[2], (b).g[2])                 \
        }                                                                                          \
    }
#define VX3(op, a, b, c)                                                                           \
    {                                                                                              \
        {                                                                                          \
            op((a).g[0], (b).g[0], (c).g[0]), op((a).g[1], (b).g[1], (c).g[1]),                    \
                op((a).g[2], (b).g[2], (c).g[2])                                                   \
        }                                                                                          \
    }

/* The results are stored as one 16-byte record per matrix: phi, theta, psi and combo must be
 * the first four members of cardan_angles_q, contiguous (an array of -1 entries otherwise). */
typedef char cardan_angles_q_record_layout[(offsetof(cardan_angles_q, phi) == 0 &&
                                            offsetof(cardan_angles_q, theta) == 4 &&
                                            offsetof(cardan_angles_q, psi) == 8 &&
                                            offsetof(cardan_angles_q, combo) == 12)
                                               ? 1
                                               : -1];

/* c in every lane (a vector literal: no conversion of c to int) */
AI vx k32(uint32_t c)
{
    const __m256i v = (__m256i)(__v8su){c, c, c, c, c, c, c, c};
    const vx r = {{v, v, v}};
    return r;
}
AI vx zero_(void)
{
    const vx r = {{_mm256_setzero_si256(), _mm256_setzero_si256(), _mm256_setzero_si256()}};
    return r;
}
AI vx add(vx a, vx b)
{
    const vx r = VX2(_mm256_add_epi32, a, b);
    return r;
}
AI vx sub(vx a, vx b)
{
    const vx r = VX2(_mm256_sub_epi32, a, b);
    return r;
}
/* a b modulo 2^32 (the low half of the product, of signed or unsigned lanes alike) */
AI vx mul(vx a, vx b)
{
    const vx r = VX2(_mm256_mullo_epi32, a, b);
    return r;
}
AI vx and_(vx a, vx b)
{
    const vx r = VX2(_mm256_and_si256, a, b);
    return r;
}
AI vx or_(vx a, vx b)
{
    const vx r = VX2(_mm256_or_si256, a, b);
    return r;
}
/* ~a & b */
AI vx andnot_(vx a, vx b)
{
    const vx r = VX2(_mm256_andnot_si256, a, b);
    return r;
}
AI vx xor_(vx a, vx b)
{
    const vx r = VX2(_mm256_xor_si256, a, b);
    return r;
}
/* ~a */
AI vx not_(vx a)
{
    return xor_(a, k32(0xFFFFFFFFu));
}
/* m ? a : b, lane by lane (m all ones or all zeros) */
AI vx sel(vx m, vx a, vx b)
{
    const vx r = VX3(_mm256_blendv_epi8, b, a, m);
    return r;
}
/* signed a > b, a < b, a == b */
AI vx gt(vx a, vx b)
{
    const vx r = VX2(_mm256_cmpgt_epi32, a, b);
    return r;
}
AI vx lt(vx a, vx b)
{
    return gt(b, a);
}
AI vx eq(vx a, vx b)
{
    const vx r = VX2(_mm256_cmpeq_epi32, a, b);
    return r;
}
/* unsigned and signed minimum and maximum */
AI vx min_u(vx a, vx b)
{
    const vx r = VX2(_mm256_min_epu32, a, b);
    return r;
}
AI vx max_u(vx a, vx b)
{
    const vx r = VX2(_mm256_max_epu32, a, b);
    return r;
}
AI vx min_s(vx a, vx b)
{
    const vx r = VX2(_mm256_min_epi32, a, b);
    return r;
}
AI vx max_s(vx a, vx b)
{
    const vx r = VX2(_mm256_max_epi32, a, b);
    return r;
}
/* unsigned a > b */
AI vx gt_u(vx a, vx b)
{
    const vx s = k32(0x80000000u);
    return gt(xor_(a, s), xor_(b, s));
}
/* unsigned a <= c (c a constant) */
AI vx le_uc(vx a, uint32_t c)
{
    return eq(min_u(a, k32(c)), a);
}
/* shifts: by a constant n (logical, left, floor) and by lanes n (logical, left) */
AI vx SRL(vx a, int n)
{
    const vx r = {
        {_mm256_srli_epi32(a.g[0], n), _mm256_srli_epi32(a.g[1], n), _mm256_srli_epi32(a.g[2], n)}};
    return r;
}
AI vx SLL(vx a, int n)
{
    const vx r = {
        {_mm256_slli_epi32(a.g[0], n), _mm256_slli_epi32(a.g[1], n), _mm256_slli_epi32(a.g[2], n)}};
    return r;
}
AI vx SRA(vx a, int n)
{
    const vx r = {
        {_mm256_srai_epi32(a.g[0], n), _mm256_srai_epi32(a.g[1], n), _mm256_srai_epi32(a.g[2], n)}};
    return r;
}
AI vx SRLV(vx a, vx n)
{
    const vx r = VX2(_mm256_srlv_epi32, a, n);
    return r;
}
AI vx SLLV(vx a, vx n)
{
    const vx r = VX2(_mm256_sllv_epi32, a, n);
    return r;
}
/* min(a >> n, c) for the shift counts of the normalisations (0..c) */
AI vx shr_min(vx a, int n, uint32_t c)
{
    return min_u(SRL(a, n), k32(c));
}
/* 1 in the lanes of mask m, else 0 */
AI vx one_if(vx m)
{
    return SRL(m, 31);
}
/* |v| as uint32_t (abs32u: 2^31 for INT32_MIN) */
AI vx abs_u(vx v)
{
    const vx r = VX1(_mm256_abs_epi32, v);
    return r;
}
/* -v (modulo 2^32) in the lanes of m (neg_if) */
AI vx neg_if(vx v, vx m)
{
    return sub(xor_(v, m), m);
}
/* the lanes of mask m as bits (lane l: bit l) */
AI unsigned lanes_of(vx m)
{
    return (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(m.g[0])) << (0 * GROUP) |
           (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(m.g[1])) << (1 * GROUP) |
           (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(m.g[2])) << (2 * GROUP);
}
/* floor(log2(v)) + 127 as the exponent field of (float)v (v as int32_t, rounded to nearest) */
AI vx float_exp(vx v)
{
    const vx r = {{_mm256_srli_epi32(_mm256_castps_si256(_mm256_cvtepi32_ps(v.g[0])), 23),
                   _mm256_srli_epi32(_mm256_castps_si256(_mm256_cvtepi32_ps(v.g[1])), 23),
                   _mm256_srli_epi32(_mm256_castps_si256(_mm256_cvtepi32_ps(v.g[2])), 23)}};
    return r;
}
/*
 * recip_tab[k] for k in 0..255 without a gather (a gather of eight is the
 * slowest operation of the block): 2^24 / (256.5 + k) of exact operands,
 * rounded to float by vdivps (correctly, IEEE 754), then to the nearest
 * integer, ties to even.  Under round to nearest (the entry point checks
 * MXCSR) that is a fixed function of k, and it equals every entry of the
 * table (test_fixed checks all 256), though not by a margin everywhere: for
 * k = 136 the exact quotient is 42744.49936, its float 42744.5, and the tie
 * goes to the table's 42744.
 */
AI __m256i recip_seed_g(__m256i k)
{
    const __m256 q = _mm256_div_ps(_mm256_set1_ps(16777216.0f),
                                   _mm256_add_ps(_mm256_cvtepi32_ps(k), _mm256_set1_ps(256.5f)));
    return _mm256_cvtps_epi32(q);
}
AI vx recip_seed(vx k)
{
    const vx r = {{recip_seed_g(k.g[0]), recip_seed_g(k.g[1]), recip_seed_g(k.g[2])}};
    return r;
}
/* tab[k] of a 33-entry table for k in 0..31 (32 is the caller's), by permutes within
 * registers (no gather): part i holds tab[8 i .. 8 i + 7] */
AI __m256i tab33_g(const __m256i part[4], __m256i k)
{
    const __m256 b3 = _mm256_castsi256_ps(_mm256_slli_epi32(k, 28)); /* bit 3 of k as the sign */
    const __m256 b4 = _mm256_castsi256_ps(_mm256_slli_epi32(k, 27)); /* bit 4 */
    const __m256 lo =
        _mm256_blendv_ps(_mm256_castsi256_ps(_mm256_permutevar8x32_epi32(part[0], k)),
                         _mm256_castsi256_ps(_mm256_permutevar8x32_epi32(part[1], k)), b3);
    const __m256 hi =
        _mm256_blendv_ps(_mm256_castsi256_ps(_mm256_permutevar8x32_epi32(part[2], k)),
                         _mm256_castsi256_ps(_mm256_permutevar8x32_epi32(part[3], k)), b3);
    return _mm256_castps_si256(_mm256_blendv_ps(lo, hi, b4));
}
/* tab[k] of a 33-entry table for k in 0..32 */
AI vx tab33(const uint32_t *tab, vx k)
{
    __m256i part[4];
    for (int i = 0; i < 4; i++) {
        part[i] = _mm256_loadu_si256((const __m256i *)(const void *)(tab + 8 * i));
    }
    const vx v = {{tab33_g(part, k.g[0]), tab33_g(part, k.g[1]), tab33_g(part, k.g[2])}};
    return sel(eq(k, k32(32u)), k32(tab[32]), v);
}

/* table_k: k = round(32 num / den) from the reciprocal table, at most 32 */
AI vx table_k(vx num, vx den)
{
    const vx r = recip_seed(and_(SRL(den, 21), k32(0xFFu)));
    const vx k = SRL(add(SRL(mul(SRL(num, 14), r), 25), k32(1u)), 1);
    return min_u(k, k32(32u));
}

/* recip_turn: 1/X in turn units for X in [2^30, 2^31) */
AI vx recip_turn(vx xn)
{
    const vx r16 = recip_seed(and_(SRL(xn, 22), k32(0xFFu)));
    const vx e1 = sub(k32(0x40000000u), mul(SRL(xn, 16), r16));
    const vx e8 = sub(SLL(e1, 8), SRL(mul(and_(xn, k32(0xFFFFu)), r16), 8));
    const vx f0 = SRA(e8, 14);
    const vx f = add(f0, SRL(mul(f0, f0), 24));
    const vx rc0 =
        SRL(add(add(mul(r16, k32(41721u)), SRL(mul(r16, k32(33646u)), 16)), k32(0x80u)), 8);
    return add(rc0, SRA(add(mul(SRA(rc0, 8), f), k32(0x8000u)), 16));
}

/* cube_term: q^3 c / 2^62 in 2^-34 turn */
AI vx cube_term(vx q, uint32_t c)
{
    const vx qs = SRL(q, 10);
    const vx u = SRL(mul(qs, qs), 16);
    return SRL(mul(SRL(mul(qs, u), 14), k32(c)), 16);
}

/* octant_bam: atan(k / 32) + -res rounded to BAM32, at most 2^29 (yneg: y < 0) */
AI vx octant_bam(vx k, vx res, vx yneg)
{
    const vx z = add(tab33(atan_tab, k), neg_if(res, yneg));
    return min_u(SRL(add(z, k32(2u)), 2), k32(0x20000000u));
}

/* octant_out: pi/2 - a if swapped, then pi - a if x < 0, then -a if y < 0 */
AI vx octant_out(vx a, vx sw, vx xneg, vx yneg)
{
    a = add(sub(xor_(a, sw), sw), and_(k32(0x40000000u), sw));
    a = add(sub(xor_(a, xneg), xneg), and_(k32(0x80000000u), xneg));
    return sub(xor_(a, yneg), yneg);
}

/* y = 32 num - k den (exact modulo 2^32) */
AI vx pseudo_y(vx num, vx den, vx k)
{
    return sub(SLL(num, 5), mul(k, den));
}

/*
 * atan2_abs for ay, ax not both 0, with its length in *mag if mag is not
 * NULL: atan_octant's normalisation of den to [2^29, 2^30) (its bit length
 * from the float conversion, one too many corrected).  *bad gets the lanes
 * where atan_octant takes its early exit (num 0, which includes a zero
 * vector, or num = den) and, with mag, those whose length would not fit 32
 * bits before its final shift (never for the rows of a rotation).
 */
AI vx atan2_oct(vx ay, vx ax, vx yneg, vx xneg, vx *mag, vx *bad)
{
    vx num = min_u(ay, ax);
    vx den = max_u(ay, ax);
    const vx sw = not_(eq(den, ax)); /* ay > ax */
    const vx zero = zero_();
    *bad = or_(*bad, or_(eq(num, zero), eq(num, den)));
    /* e = floor(log2(den)): the exponent of (float)den (den < 2^31), at most 30, less one
     * where the conversion rounded up to the next power of two; 31 for den >= 2^31 */
    const vx big = lt(den, zero);
    vx e = sub(float_exp(den), k32(127u));
    e = min_s(e, k32(30u));                /* den below 2^31 rounded up to 2^31 */
    e = add(e, gt(SLLV(k32(1u), e), den)); /* mask -1 where 2^e > den (both below 2^31) */
    e = sel(big, k32(31u), e);
    /* lz = 31 - e: up = lz - 2 if positive, down = 2 - lz if positive */
    const vx up = max_s(sub(k32(29u), e), zero);
    const vx down = max_s(sub(e, k32(29u)), zero);
    den = SRLV(SLLV(den, up), down);
    num = SRLV(SLLV(num, up), down);
    const vx k = table_k(num, den);
    const vx y = pseudo_y(num, den, k);
    const vx x = add(add(den, mul(k, SRL(num, 5))), SRL(mul(k, and_(num, k32(31u))), 5));
    const vx xs = one_if(lt(x, k32(0x40000000u)));
    const vx xn = SLLV(x, xs);
    const vx rc = recip_turn(xn);
    const vx ya = abs_u(y);
    const vx yh = SRL(ya, 16);
    const vx yl = and_(ya, k32(0xFFFFu));
    const vx rh = SRL(rc, 12);
    const vx rl = and_(rc, k32(0xFFFu));
    const vx qsh = sub(k32(15u), xs);
    const vx qa = add(
        SLLV(mul(yh, rh), add(k32(1u), xs)),
        SRLV(add(add(SLL(mul(yh, rl), 4), mul(yl, rh)), SLLV(k32(1u), sub(qsh, k32(1u)))), qsh));
    const vx a = octant_bam(k, sub(qa, cube_term(qa, 3369u)), lt(y, zero));
    if (mag != NULL) {
        /* the length, as atan_octant */
        const vx qs = SRL(qa, 10);
        const vx u = SRL(mul(qs, qs), 16);
        const vx g = tab33(inv_len_tab, k);
        const vx gh = SRL(g, 16);
        const vx gl = and_(g, k32(0xFFFFu));
        const vx wh = SRL(xn, 16);
        const vx wl = and_(xn, k32(0xFFFFu));
        const vx mid = add(add(SRL(mul(wh, gl), 1), SRL(mul(wl, gh), 1)), SRL(mul(wl, gl), 17));
        const vx m0 = add(SLL(mul(wh, gh), 1), SRL(add(mid, k32(0x2000u)), 14));
        const vx m = add(m0, SRL(mul(SRL(mul(SRL(m0, 16), u), 12), k32(5053u)), 12));
        /* (((m << down) << 1) + 2^rs) >> (rs + 1), rs = up + xs, in 32 bits: down is 0
         * or (with up = 0) 1; m << down and the rounding addition must not wrap.  For the
         * rows of a matrix that passed the deviation test these never fire (the row's length
         * is near 2^30); they keep a lane from giving a wrong length if that ever changes */
        const vx rs = add(up, xs);
        const vx t1 = SLLV(m, down);
        const vx sum = add(t1, SRL(SLLV(k32(1u), rs), 1));
        *bad = or_(*bad, or_(gt(down, k32(1u)), and_(gt(down, zero), lt(m, zero))));
        *bad = or_(*bad, gt_u(t1, sum));
        *mag = SRLV(sum, rs);
    }
    return octant_out(a, sw, xneg, yneg);
}

/* atan2_unit: a vector of length 2^30 (a row of the prepared matrix) */
AI vx atan2_unit(vx ay, vx ax, vx yneg, vx xneg)
{
    vx num = min_u(ay, ax);
    vx den = max_u(ay, ax);
    const vx sw = not_(eq(den, ax));   /* ay > ax */
    const vx d = shr_min(den, 30, 1u); /* den >= 2^30 */
    den = SRLV(den, d);
    num = SRLV(num, d);
    const vx k = table_k(num, den);
    const vx y = pseudo_y(num, den, k);
    const vx ya = abs_u(y);
    const vx g = tab33(sin_turn_tab, k);
    const vx gh = SRL(g, 16);
    const vx gl = and_(g, k32(0xFFFFu));
    const vx yh = SRL(ya, 16);
    const vx yl = and_(ya, k32(0xFFFFu));
    const vx t2 = add(mul(yh, gl), mul(yl, gh));
    const vx sa = SLLV(add(SRL(mul(yh, gh), 3), SRL(add(t2, k32(1u << 18)), 19)), d);
    const vx a = octant_bam(k, add(sa, cube_term(sa, 1684u)), lt(y, zero_()));
    return octant_out(a, sw, xneg, yneg);
}

/* len_recip: recip_turn of L in [2^28, 2^31) and its shift ls */
AI vx len_recip(vx len, vx *ls)
{
    /* 2 below 2^29, 1 below 2^30, else 0 */
    const vx sh = sub(k32(2u), shr_min(len, 29, 2u));
    *ls = sh;
    return recip_turn(SLLV(len, sh));
}

/* atan2_len: a vector of known length (rc, ls from len_recip) */
AI vx atan2_len(vx ay, vx ax, vx yneg, vx xneg, vx ls, vx rc)
{
    vx num = min_u(ay, ax);
    vx den = max_u(ay, ax);
    const vx sw = not_(eq(den, ax)); /* ay > ax */
    /* den >= 2^30: halved (f + 1); below 2^28: times 4 (f - 2); below 2^29: doubled (f - 1) */
    const vx right = shr_min(den, 30, 1u);
    const vx left = sub(k32(2u), shr_min(den, 28, 2u));
    den = SLLV(SRLV(den, right), left);
    num = SLLV(SRLV(num, right), left);
    const vx f = sub(add(add(ls, k32(2u)), right), left);
    const vx k = table_k(num, den);
    const vx y = pseudo_y(num, den, k);
    const vx ya = abs_u(y);
    const vx g = tab33(inv_len_tab, k);
    const vx gh = SRL(g, 16);
    const vx gl = and_(g, k32(0xFFFFu));
    const vx yh = SRL(ya, 16);
    const vx yl = and_(ya, k32(0xFFFFu));
    const vx p = add(mul(yh, gh), SRL(add(mul(yh, gl), mul(yl, gh)), 16));
    const vx ph = SRL(p, 16);
    const vx pl = and_(p, k32(0xFFFFu));
    const vx rh = SRL(rc, 12);
    const vx rl = and_(rc, k32(0xFFFu));
    const vx msh = sub(k32(16u), f);
    const vx mid = add(add(SLL(mul(ph, rl), 4), mul(pl, rh)), SLLV(k32(1u), sub(msh, k32(1u))));
    const vx sa = add(SLLV(mul(ph, rh), f), SRLV(mid, msh));
    const vx a = octant_bam(k, add(sa, cube_term(sa, 1684u)), lt(y, zero_()));
    return octant_out(a, sw, xneg, yneg);
}

/* |hq + floor(mid / 2^14)| (dev_abs) */
AI vx dev_abs(vx hq, vx mid)
{
    return abs_u(add(hq, SRA(mid, 14)));
}

/*
 * rotation_deviation of the 24 matrices (e[i]: element i of each); *bad
 * gets the lanes with an element beyond ELEM_MAX.
 */
AI vx rotation_deviation(const vx e[9], vx *bad)
{
    vx a[9];
    vx h[9];
    /* |t| <= ELEM_MAX for all nine (|INT32_MIN| = 2^31 as unsigned) */
#define UMAX(i, j) max_u(abs_u(e[i]), abs_u(e[j]))
    const vx mx =
        max_u(max_u(max_u(UMAX(0, 1), UMAX(2, 3)), max_u(UMAX(4, 5), UMAX(6, 7))), abs_u(e[8]));
#undef UMAX
    *bad = or_(*bad, not_(le_uc(mx, (uint32_t)ELEM_MAX)));
    /* the split t = a 2^15 + 2 h (as rotation_deviation) */
#define SPLIT(i)                                                                                   \
    do {                                                                                           \
        a[i] = SRA(add(e[i], k32(0x4000u)), 15);                                                   \
        h[i] = SRA(SLL(e[i], 17), 18);                                                             \
    } while (0)
    SPLIT(0);
    SPLIT(1);
    SPLIT(2);
    SPLIT(3);
    SPLIT(4);
    SPLIT(5);
    SPLIT(6);
    SPLIT(7);
    SPLIT(8);
#undef SPLIT
#define PR(i, j)  mul(a[i], a[j])
#define MID(i, j) add(mul(a[i], h[j]), mul(h[i], a[j]))
    const vx one = k32(1u << 30);
    vx m;
    m = dev_abs(sub(add(add(PR(0, 0), PR(1, 1)), PR(2, 2)), one),
                SLL(add(add(mul(a[0], h[0]), mul(a[1], h[1])), mul(a[2], h[2])), 1));
    m = max_u(m, dev_abs(sub(add(add(PR(3, 3), PR(4, 4)), PR(5, 5)), one),
                         SLL(add(add(mul(a[3], h[3]), mul(a[4], h[4])), mul(a[5], h[5])), 1)));
    m = max_u(m, dev_abs(add(add(PR(0, 3), PR(1, 4)), PR(2, 5)),
                         add(add(MID(0, 3), MID(1, 4)), MID(2, 5))));
    m = max_u(m, dev_abs(sub(sub(PR(1, 5), PR(2, 4)), e[6]), sub(MID(1, 5), MID(2, 4))));
    m = max_u(m, dev_abs(sub(sub(PR(2, 3), PR(0, 5)), e[7]), sub(MID(2, 3), MID(0, 5))));
    m = max_u(m, dev_abs(sub(sub(PR(0, 4), PR(1, 3)), e[8]), sub(MID(0, 4), MID(1, 3))));
#undef PR
#undef MID
    return m;
}

/*
 * e[i].g[g] = entry i of the eight matrices at t (9 entries each), group g:
 * entries 0..7 by an 8 x 8 transpose of eight unaligned rows, entry 8 by a
 * gather.
 */
static inline __attribute__((always_inline)) void load8(const int32_t *t, vx e[9], int g)
{
#define ROW(l) _mm256_loadu_si256((const __m256i *)(const void *)(t + 9 * (l)))
    const __m256i r0 = ROW(0);
    const __m256i r1 = ROW(1);
    const __m256i r2 = ROW(2);
    const __m256i r3 = ROW(3);
    const __m256i r4 = ROW(4);
    const __m256i r5 = ROW(5);
    const __m256i r6 = ROW(6);
    const __m256i r7 = ROW(7);
#undef ROW
    /* pairs of rows interleaved by 32 bits: p0 = 0 0' 1 1' | 4 4' 5 5', p1 = 2 2' 3 3' | 6 6' 7 7'
     */
    const __m256i p0 = _mm256_unpacklo_epi32(r0, r1);
    const __m256i p1 = _mm256_unpackhi_epi32(r0, r1);
    const __m256i p2 = _mm256_unpacklo_epi32(r2, r3);
    const __m256i p3 = _mm256_unpackhi_epi32(r2, r3);
    const __m256i p4 = _mm256_unpacklo_epi32(r4, r5);
    const __m256i p5 = _mm256_unpackhi_epi32(r4, r5);
    const __m256i p6 = _mm256_unpacklo_epi32(r6, r7);
    const __m256i p7 = _mm256_unpackhi_epi32(r6, r7);
    /* then by 64 bits: entry j of four rows in the low half, entry j + 4 in the high half */
    const __m256i q0 = _mm256_unpacklo_epi64(p0, p2);
    const __m256i q1 = _mm256_unpackhi_epi64(p0, p2);
    const __m256i q2 = _mm256_unpacklo_epi64(p1, p3);
    const __m256i q3 = _mm256_unpackhi_epi64(p1, p3);
    const __m256i q4 = _mm256_unpacklo_epi64(p4, p6);
    const __m256i q5 = _mm256_unpackhi_epi64(p4, p6);
    const __m256i q6 = _mm256_unpacklo_epi64(p5, p7);
    const __m256i q7 = _mm256_unpackhi_epi64(p5, p7);
    /* and the 128-bit halves of rows 0..3 and 4..7 joined */
    e[0].g[g] = _mm256_permute2x128_si256(q0, q4, 0x20);
    e[1].g[g] = _mm256_permute2x128_si256(q1, q5, 0x20);
    e[2].g[g] = _mm256_permute2x128_si256(q2, q6, 0x20);
    e[3].g[g] = _mm256_permute2x128_si256(q3, q7, 0x20);
    e[4].g[g] = _mm256_permute2x128_si256(q0, q4, 0x31);
    e[5].g[g] = _mm256_permute2x128_si256(q1, q5, 0x31);
    e[6].g[g] = _mm256_permute2x128_si256(q2, q6, 0x31);
    e[7].g[g] = _mm256_permute2x128_si256(q3, q7, 0x31);
    const __m256i idx9 = _mm256_setr_epi32(0, 9, 18, 27, 36, 45, 54, 63);
    e[8].g[g] = _mm256_i32gather_epi32((const int *)(const void *)(t + 8), idx9, 4);
}

/* e[i] = entry i of the 24 matrices at t, a group of eight each */
static inline __attribute__((always_inline)) void load_block(const int32_t *t, vx e[9])
{
    /* one call per group, written out (as a loop GCC keeps it a loop) */
    load8(t, e, 0);
    load8(t + 9 * GROUP, e, 1);
    load8(t + 18 * GROUP, e, 2);
}

/* abs_sum: |u + v| (the sum modulo 2^32) and, in *neg, the lanes where u + v < 0 */
AI vx abs_sum(vx u, vx v, vx *neg)
{
    const vx w = add(u, v);
    *neg = lt(add(add(SRA(u, 1), SRA(v, 1)), and_(and_(u, v), k32(1u))), zero_());
    return neg_if(w, *neg);
}

/* the bits of lanes 0 .. n - 1 (n at most LANES, below 32) */
typedef char cardan_lanes_fit_a_mask[LANES < 32 ? 1 : -1];
static inline __attribute__((always_inline)) unsigned lane_mask(size_t n)
{
    return (1u << n) - 1u;
}

/* (a, b, c, d) of lane l of one group as one 128-bit record rec[l]: a 4 x 8 transpose */
static inline __attribute__((always_inline)) void records8(__m256i a, __m256i b, __m256i c,
                                                           __m256i d, __m128i rec[GROUP])
{
    const __m256i ab0 = _mm256_unpacklo_epi32(a, b); /* lanes 0 1 | 4 5 */
    const __m256i ab1 = _mm256_unpackhi_epi32(a, b); /* lanes 2 3 | 6 7 */
    const __m256i cd0 = _mm256_unpacklo_epi32(c, d);
    const __m256i cd1 = _mm256_unpackhi_epi32(c, d);
    const __m256i w0 = _mm256_unpacklo_epi64(ab0, cd0); /* lane 0 | lane 4 */
    const __m256i w1 = _mm256_unpackhi_epi64(ab0, cd0); /* lane 1 | lane 5 */
    const __m256i w2 = _mm256_unpacklo_epi64(ab1, cd1); /* lane 2 | lane 6 */
    const __m256i w3 = _mm256_unpackhi_epi64(ab1, cd1); /* lane 3 | lane 7 */
    rec[0] = _mm256_castsi256_si128(w0);
    rec[1] = _mm256_castsi256_si128(w1);
    rec[2] = _mm256_castsi256_si128(w2);
    rec[3] = _mm256_castsi256_si128(w3);
    rec[4] = _mm256_extracti128_si256(w0, 1);
    rec[5] = _mm256_extracti128_si256(w1, 1);
    rec[6] = _mm256_extracti128_si256(w2, 1);
    rec[7] = _mm256_extracti128_si256(w3, 1);
}

/* (a, b, c, d) of lane l as one 128-bit record rec[l], for each group */
static inline __attribute__((always_inline)) void records(vx a, vx b, vx c, vx d,
                                                          __m128i rec[LANES])
{
    for (int g = 0; g < NGROUPS; g++) {
        records8(a.g[g], b.g[g], c.g[g], d.g[g], rec + GROUP * g);
    }
}

/*
 * The 24 matrices at t (9 entries each) for sequence si: extract_q's
 * angles into out[0..23] (and alt) in the lanes it can do; returns those
 * lanes as bits (lane l: bit l).  The others are left to the caller.
 */
static unsigned block(const cardan_seq_info *si, const int32_t *t, cardan_angles_q *out,
                      cardan_angles_q *alt)
{
    vx e[9];
    load_block(t, e);
    const vx zero = zero_();
    vx bad = zero;
    const vx dev = rotation_deviation(e, &bad);
    bad = or_(bad, not_(le_uc(dev, DEV_SKIP)));
#define M(r, c) e[si->idx[3 * (r) + (c)]]
    const int odd = si->parity < 0;
    const int euler = si->euler != 0;
    /* Cardanian: s, a, b = t31, t32, t33 (base entries (2, 0..2)); Eulerian: c, a, b = t11,
     * t12, t13 */
    const vx s = M(euler ? 0 : 2, 0);
    const vx a = M(euler ? 0 : 2, 1);
    const vx b = M(euler ? 0 : 2, 2);
    /* sigma > 0: the nearest lock's combination is the sum */
    const vx sum =
        euler ? or_(gt(s, zero), eq(s, zero)) : (odd ? or_(gt(s, zero), eq(s, zero)) : gt(s, zero));
    vx small;
    vx phi;
    vx theta;
    if (!euler) {
        phi = atan2_oct(abs_u(a), abs_u(b), odd ? lt(a, zero) : gt(a, zero), lt(b, zero), &small,
                        &bad);
        theta = atan2_unit(abs_u(s), small, odd ? gt(s, zero) : lt(s, zero), zero);
    } else {
        phi = atan2_oct(abs_u(a), abs_u(b), lt(a, zero), odd ? lt(b, zero) : gt(b, zero), &small,
                        &bad);
        theta = atan2_unit(small, abs_u(s), zero, lt(s, zero));
    }
    const vx fast = le_uc(abs_u(s), FAST_MAX);
    /* far from the lock: psi from its vector (t21, t11) or (t21, t31), of length small */
    const vx py = M(1, 0);
    const vx px = euler ? M(2, 0) : M(0, 0);
    vx ls;
    const vx rc = len_recip(small, &ls);
    const vx pyneg = euler ? lt(py, zero) : (odd ? lt(py, zero) : gt(py, zero));
    const vx pxneg = euler ? (odd ? gt(px, zero) : lt(px, zero)) : lt(px, zero);
    const vx psi_far = atan2_len(abs_u(py), abs_u(px), pyneg, pxneg, ls, rc);
    vx combo = sel(sum, add(phi, psi_far), sub(phi, psi_far));
    vx phi_o = phi;
    vx psi_o = psi_far;
    vx lock = zero;
    if (lanes_of(not_(or_(fast, bad))) != 0u) {
        /* near the lock (in some lane): the combination from its well-conditioned pair,
         * Cardanian (t12 + sigma t01, t11 - sigma t02), Eulerian (t12 - sigma t21, t11 +
         * sigma t22) */
        const vx m1 = euler ? M(2, 1) : M(0, 1);
        const vx m2 = euler ? M(2, 2) : M(0, 2);
        const vx neg1 = euler ? sum : not_(sum); /* the lanes of -m1 */
        const vx neg2 = euler ? not_(sum) : sum; /* the lanes of -m2 */
        vx sy;
        vx sx;
        const vx cy = abs_sum(M(1, 2), neg_if(m1, neg1), &sy);
        const vx cx = abs_sum(M(1, 1), neg_if(m2, neg2), &sx);
        if (odd) {
            /* extract_q flips only for cy != 0; cy = 0 is num = 0 below, an octant edge that
             * the single call takes, so the flip needs no such test here */
            sy = not_(sy);
        }
        vx edge = zero;
        const vx cmb = atan2_oct(cy, cx, sy, sx, NULL, &edge);
        bad = or_(bad, andnot_(fast, edge));
        const vx at = andnot_(fast, le_uc(small, (uint32_t)CARDAN_LOCK_THRESHOLD_Q));
        combo = sel(fast, combo, cmb);
        phi_o = sel(at, cmb, phi);
        const vx d = sub(cmb, phi);
        psi_o = sel(fast, psi_far, sel(at, zero, neg_if(d, not_(sum))));
        lock = and_(at, sel(sum, k32((uint32_t)CARDAN_LOCK_SUM), k32((uint32_t)CARDAN_LOCK_DIFF)));
    }
#undef M
    const unsigned done = ~lanes_of(bad) & lane_mask(LANES);
    __m128i rec[LANES];
    records(phi_o, theta, psi_o, combo, rec);
    int32_t lk[LANES];
    for (int g = 0; g < NGROUPS; g++) {
        _mm256_storeu_si256((__m256i *)(void *)(lk + GROUP * g), lock.g[g]);
    }
    for (int l = 0; l < LANES; l++) {
        if (!(done & (1u << l))) {
            continue;
        }
        /* phi, theta, psi and combo are the first four members, in this order */
        _mm_storeu_si128((__m128i *)(void *)&out[l], rec[l]);
        out[l].lock = (cardan_lock)lk[l];
        out[l].alt = 0;
    }
    if (alt != NULL) {
        /* put_angles_q's other set: phi and psi + pi, theta -theta (Eulerian) or pi - theta */
        const vx hp = k32(0x80000000u);
        records(add(phi_o, hp), sub(euler ? zero : hp, theta), add(psi_o, hp), combo, rec);
        for (int l = 0; l < LANES; l++) {
            if (!(done & (1u << l))) {
                continue;
            }
            _mm_storeu_si128((__m128i *)(void *)&alt[l], rec[l]);
            alt[l].lock = (cardan_lock)lk[l];
            alt[l].alt = 1;
        }
    }
    return done;
}

/* *d = *s member by member (the padding bytes of *d stay as the caller left them, as the single
 * call and the full blocks leave them) */
static void copy_angles(cardan_angles_q *d, const cardan_angles_q *s)
{
    d->phi = s->phi;
    d->theta = s->theta;
    d->psi = s->psi;
    d->combo = s->combo;
    d->lock = s->lock;
    d->alt = s->alt;
}

cardan_status cardan_angles_from_matrices_q30_avx2(cardan_seq seq, size_t n, const int32_t *t,
                                                   cardan_angles_q *out, cardan_angles_q *alt,
                                                   cardan_status *st)
{
    /* the lanes' float steps (recip_seed, float_exp) want MXCSR's round to nearest (RC = 0)
     * and the inexact exception masked (PM); otherwise the loop over the single call */
    const unsigned csr = _mm_getcsr();
    if ((csr & 0x6000u) != 0u || (csr & 0x1000u) == 0u) {
        return cardan_angles_from_matrices_q30_loop(seq, n, t, out, alt, st);
    }
    const cardan_seq_info *si = &cardan_seq_table[seq];
    cardan_status first = CARDAN_OK;
    /* not entered for n = 0, where t and out may be NULL */
    for (size_t i = 0; i < n; i += LANES) {
        const size_t cnt = n - i < LANES ? n - i : LANES;
        const int32_t *ti = t + 9 * i;
        cardan_angles_q *oi = out + i;
        cardan_angles_q *ai = alt != NULL ? alt + i : NULL;
        unsigned done;
        if (cnt == LANES) {
            done = block(si, ti, oi, ai);
        } else if (cnt < GROUP) {
            /* fewer than eight left: single calls are faster than a padded block */
            done = 0u;
        } else {
            /* the last 8..23 matrices, padded to a block with identity matrices */
            int32_t tp[9 * LANES];
            cardan_angles_q op[LANES];
            cardan_angles_q ap[LANES];
            for (size_t k = 0; k < 9 * LANES; k++) {
                tp[k] = k < 9 * cnt ? ti[k] : (k % 9 % 4 == 0 ? CARDAN_Q30_ONE : 0);
            }
            done = block(si, tp, op, ai != NULL ? ap : NULL) & lane_mask(cnt);
            for (size_t l = 0; l < cnt; l++) {
                if (done & (1u << l)) {
                    copy_angles(&oi[l], &op[l]);
                    if (ai != NULL) {
                        copy_angles(&ai[l], &ap[l]);
                    }
                }
            }
        }
        if (done == lane_mask(cnt)) {
            /* every matrix done by the lanes: all OK, first unchanged */
            if (st != NULL) {
                for (size_t l = 0; l < cnt; l++) {
                    st[i + l] = CARDAN_OK;
                }
            }
            continue;
        }
        for (size_t l = 0; l < cnt; l++) {
            cardan_status s = CARDAN_OK;
            if (!(done & (1u << l))) {
                /* the single call: the nearest rotation, an octant edge, or the error */
                s = cardan_angles_from_matrix_q30(seq, ti + 9 * l, oi + l,
                                                  ai != NULL ? ai + l : NULL);
            }
            if (st != NULL) {
                st[i + l] = s;
            }
            first = first == CARDAN_OK ? s : first;
        }
    }
    return first;
}

void cardan_fixed_avx2_test_seeds(uint32_t seed[256])
{
    for (uint32_t k = 0; k < 256u; k += 8u) {
        const __m256i idx =
            _mm256_add_epi32(_mm256_set1_epi32((int)k), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
        _mm256_storeu_si256((__m256i *)(void *)(seed + k), recip_seed_g(idx));
    }
}
