/* SPDX-License-Identifier: MIT */
/**
 * @file cardan_fixed.c
 * @brief Integer-only implementation of cardan_fixed.h (table atan2, Q30 matrices, BAM32 angles).
 *
 * Portability rules followed throughout (the results must be bit-identical
 * on the host and on the target):
 * - right shifts only of non-negative values; floor shifts of signed values
 *   go through asr32()/asr64(), which are exact for every input and compile
 *   to one arithmetic shift on common compilers;
 * - angle wrap-around in uint32_t, converted back with bam_from_u32() (no
 *   implementation-defined unsigned-to-signed conversion);
 * - products of 32-bit operands (Cortex-M0 has only a 32 x 32 -> 32
 *   multiply) are bounded to fit 32 bits or formed modulo 2^32 on purpose
 *   (in uint32_t, read back with bam_from_u32(), as the deviation sums);
 *   elsewhere operands are widened to int64_t/uint64_t first; every
 *   intermediate is bounded (the bounds are noted where they matter).
 */
#include <limits.h>
#include <stddef.h>
#include <stdint.h>

#include "cardan_fixed.h"
#include "cardan_fixed_internal.h"
#include "cardan_internal.h"

/*
 * Code shape per target; every variant computes the same values (the
 * results are bit-identical, checked by make test-target).  On Arm cores
 * (in order, cheap branches) branches are shorter than masks; elsewhere
 * masks avoid mispredicted branches.  CLZ where the compiler has it and the
 * core an instruction for it (not Thumb-1, i.e. not Cortex-M0).
 */
#if defined(__arm__) || defined(__thumb__)
#define CARDAN_FIXED_BRANCHY 1
#else
#define CARDAN_FIXED_BRANCHY 0
#endif
#if defined(__thumb__) && !defined(__thumb2__)
#define CARDAN_FIXED_THUMB1 1
#else
#define CARDAN_FIXED_THUMB1 0
#endif
/* Keeps a helper out of line (code shape only; the values are the same either way). */
#if CARDAN_FIXED_THUMB1 && defined(__GNUC__)
#define CARDAN_FIXED_NOINLINE __attribute__((noinline))
#else
#define CARDAN_FIXED_NOINLINE
#endif
/* Inlines the quaternion core into both entry points: one call level less on every target
 * (code shape only). */
#if defined(__GNUC__)
#define CARDAN_FIXED_QINLINE __attribute__((always_inline)) inline
#else
#define CARDAN_FIXED_QINLINE
#endif
/* A 32 x 32 -> 64 multiply (and accumulate) in one instruction: every core but Thumb-1 ones. */
#if !CARDAN_FIXED_THUMB1
#define CARDAN_FIXED_MUL64 1
#else
#define CARDAN_FIXED_MUL64 0
#endif
#if !CARDAN_FIXED_THUMB1 && defined(__GNUC__) && UINT_MAX == 0xFFFFFFFFu
#define CARDAN_FIXED_CLZ 1
#else
#define CARDAN_FIXED_CLZ 0
#endif

/* ---- integer helpers ---- */

/* floor(x / 2^n) for 0 <= n < 32 (~x of a negative x is non-negative). */
static int32_t asr32(int32_t x, unsigned n)
{
    return x >= 0 ? x >> n : ~(~x >> n);
}

/* floor(x / 2^n) for 0 <= n < 64. */
static int64_t asr64(int64_t x, unsigned n)
{
    return x >= 0 ? x >> n : ~(~x >> n);
}

/* x / 2^n rounded to nearest, halves upward, for 1 <= n < 63 and |x| < 2^62. */
static int64_t rshr64(int64_t x, unsigned n)
{
    return asr64(x + ((int64_t)1 << (n - 1)), n);
}

/* The int32_t with the same bits as u (u - 2^32 for u >= 2^31). */
static int32_t bam_from_u32(uint32_t u)
{
    if (u <= 0x7FFFFFFFu) {
        return (int32_t)u;
    }
    return (int32_t)(u - 0x80000000u) - 0x7FFFFFFF - 1;
}

/* Number of significant bits of v (0 for v = 0). */
static unsigned bitlen64(uint64_t v)
{
    unsigned n = 0;
    if (v >= ((uint64_t)1 << 32)) {
        v >>= 32;
        n += 32;
    }
    if (v >= ((uint64_t)1 << 16)) {
        v >>= 16;
        n += 16;
    }
    if (v >= ((uint64_t)1 << 8)) {
        v >>= 8;
        n += 8;
    }
    if (v >= ((uint64_t)1 << 4)) {
        v >>= 4;
        n += 4;
    }
    if (v >= ((uint64_t)1 << 2)) {
        v >>= 2;
        n += 2;
    }
    if (v >= ((uint64_t)1 << 1)) {
        v >>= 1;
        n += 1;
    }
    return n + (unsigned)v;
}

static uint64_t abs64(int64_t v)
{
    return v < 0 ? (uint64_t)0 - (uint64_t)v : (uint64_t)v;
}

/* ---- reciprocals and atan2 ---- */

/* Sign flags of the atan2 functions (NEG_X is shifted down to 1 where it is used as a mask). */
#define NEG_Y 1u
#define NEG_X 2u

/* -v (modulo 2^32) if neg, else v: a branch on Arm, a mask elsewhere. */
static uint32_t neg_if(uint32_t v, int neg)
{
#if CARDAN_FIXED_BRANCHY
    return neg ? (uint32_t)0 - v : v;
#else
    const uint32_t m = (uint32_t)0 - (uint32_t)(neg != 0);
    return (v ^ m) - m;
#endif
}

/*
 * The BAM32 angle of the vector whose first-octant angle is a: pi/2 - a if
 * the components were swapped (sw), then pi - a if x < 0 (NEG_X in sg), then
 * -a if y < 0 (NEG_Y).
 */
static uint32_t octant_out(uint32_t a, int sw, unsigned sg)
{
#if CARDAN_FIXED_BRANCHY
    if (sw) {
        a = 0x40000000u - a;
    }
    if (sg & NEG_X) {
        a = 0x80000000u - a;
    }
    if (sg & NEG_Y) {
        a = (uint32_t)(0u - a);
    }
    return a;
#else
    /* c - a = (a ^ m) - m + (c & m) with m all ones when the condition holds */
    const uint32_t mw = (uint32_t)0 - (uint32_t)(sw != 0);
    const uint32_t mx = (uint32_t)0 - ((sg & NEG_X) >> 1);
    const uint32_t my = (uint32_t)0 - (uint32_t)(sg & NEG_Y);
    a = (a ^ mw) - mw + (0x40000000u & mw);
    a = (a ^ mx) - mx + (0x80000000u & mx);
    return (a ^ my) - my;
#endif
}

/*
 * 1/X in turn units for X in [2^30, 2^31): rc ~ 2^56 / (2 pi X) in [2^22.3, 2^23.4).
 * Seed R from the table, e8 = (2^46 - X R) / 2^8 = 2^38 eps exactly but for the
 * floor (X in 16-bit halves; |eps| < 1/513); rc is R 2^10 / (2 pi) times
 * 1 + eps + eps^2 (second-order Newton: relative error below 1e-8, plus 1.2e-7
 * from rounding to 23 bits).  A function of its own: fewer live values in the
 * caller, which Thumb-1 code (8 low registers) pays for in moves and spills.
 */
CARDAN_FIXED_NOINLINE static uint32_t recip_turn(uint32_t xn)
{
    const uint32_t r16 = recip_tab[(xn >> 22) & 0xFFu];
    const int32_t e1 = 0x40000000 - (int32_t)((xn >> 16) * r16);
    const int32_t e8 = e1 * 256 - (int32_t)(((xn & 0xFFFFu) * r16) >> 8);
    const int32_t f0 = asr32(e8, 14); /* eps 2^24, |f0| < 2^15 */
    const int32_t f = f0 + (int32_t)((uint32_t)(f0 * f0) >> 24);
    /* R 2^10 / (2 pi) = R 2^34 / (2 pi) / 2^24, 2^34 / (2 pi) = 2734261102 = 41721 2^16 + 33646 */
    const int32_t rc0 = (int32_t)((r16 * 41721u + ((r16 * 33646u) >> 16) + 0x80u) >> 8);
    return (uint32_t)(rc0 + asr32((rc0 >> 8) * f + 0x8000, 16));
}

/*
 * The table index of an octant vector: k = round(32 num / den) for den in
 * [2^29, 2^30), num <= den.  R = recip_tab[.] ~ 2^45 / den within 1/513, so
 * (num / 2^14) R < 2^31.01 and 32 num / den is within 0.07 before rounding;
 * at most 32.
 */
static uint32_t table_k(uint32_t num, uint32_t den)
{
    const uint32_t k = ((((num >> 14) * recip_tab[(den >> 21) & 0xFFu]) >> 25) + 1u) >> 1;
    return k > 32u ? 32u : k;
}

/*
 * The cubic term of the residual series, q^3 c / 2^62 in 2^-34 turn for q
 * in 2^-34 turn (|q| below 2^29): u = q^2 / 2^36, w = q^3 / 2^46, times c /
 * 2^16 (c = 2^8 (2 pi)^2 / 3 = 3369 for r^3 / 3, 2^8 (2 pi)^2 / 6 = 1684 for
 * sin^3 / 6).
 */
static uint32_t cube_term(uint32_t q, uint32_t c)
{
    const uint32_t qs = q >> 10;
    const uint32_t u = (qs * qs) >> 16;
    return (((qs * u) >> 14) * c) >> 16;
}

/*
 * The octant angle in BAM32 units [0, 2^29] from the table angle of k and
 * the residual res (2^-34 turn, the sign of y): z = atan(k/32) + -res is in
 * [0, 2^31 + a few units] (atan_tab[k] > |res| for k >= 1, y >= 0 for k =
 * 0; k <= 31 only for t below 31.57/32), rounded, the few units above pi/4
 * (k = 32) clamped.
 */
static uint32_t octant_bam(uint32_t k, uint32_t res, int32_t y)
{
    const uint32_t z = atan_tab[k] + neg_if(res, y < 0);
    const uint32_t a = (z + 2u) >> 2;
    return a > 0x20000000u ? 0x20000000u : a;
}

/*
 * Angle of the vector (den, num), 0 <= num <= den, den > 0, in BAM32 units
 * in [0, 2^29] (0 .. pi/4), without division and with 32-bit products only:
 * - den is normalised to [2^29, 2^30) (num with it, no bits lost but for
 *   den >= 2^30, where the shift drops at most 2 low bits);
 * - k = round(32 num / den), from the reciprocal table (|32 num / den - k|
 *   <= 0.57), picks the table angle atan(k / 32); the pseudo-rotation by
 *   (32, -k) leaves y = 32 num - k den (exact: |y| < 2^30, so its value
 *   modulo 2^32 is) and x = (32 den + k num) / 32 (within 1 LSB);
 * - the residual angle a = atan(r), r = y / (32 x), |r| <= 0.0178, is
 *   r - r^3/3 (the r^5 term is below 4e-10 rad), with 1/x from the table
 *   and a second-order Newton step (relative error below 1e-8, plus 1.2e-7
 *   from rounding the reciprocal to 23 bits: 2e-9 rad at the largest r).
 * *mag, if not NULL, gets sqrt(num^2 + den^2) in the input's units,
 * rounded: x 32 / |(32, k)| times 1 + r^2 / 2 (the r^4 term is a relative
 * 1.3e-8).
 */
static uint32_t atan_octant(uint32_t num, uint32_t den, uint32_t *mag)
{
    if (num == 0u || num == den) {
        if (mag != NULL) {
            /* den, or den * sqrt(2) (3037000500 = sqrt(2) 2^31, rounded) */
            *mag = num == 0u ? den : (uint32_t)(((uint64_t)den * 3037000500u + 0x40000000u) >> 31);
        }
        return num == 0u ? 0u : 0x20000000u;
    }
    unsigned up = 0;   /* left shift applied */
    unsigned down = 0; /* right shift applied */
#if CARDAN_FIXED_CLZ
    {
        /* the same shifts as the branches below, without mispredicted branches */
        const unsigned lz = (unsigned)__builtin_clz(den);
        up = lz > 2u ? lz - 2u : 0u;
        down = lz < 2u ? 2u - lz : 0u;
        den = (den << up) >> down;
        num = (num << up) >> down;
    }
#else
    if (den >= 0x40000000u) {
        down = den >= 0x80000000u ? 2u : 1u;
        den >>= down;
        num >>= down;
    } else {
        if (den < (1u << 14)) {
            den <<= 16;
            num <<= 16;
            up += 16;
        }
        if (den < (1u << 22)) {
            den <<= 8;
            num <<= 8;
            up += 8;
        }
        if (den < (1u << 26)) {
            den <<= 4;
            num <<= 4;
            up += 4;
        }
        if (den < (1u << 28)) {
            den <<= 2;
            num <<= 2;
            up += 2;
        }
        if (den < (1u << 29)) {
            den <<= 1;
            num <<= 1;
            up += 1;
        }
    }
#endif
    /* den in [2^29, 2^30), num <= den */
    const uint32_t k = table_k(num, den);
    const int32_t y = bam_from_u32((num << 5) - k * den);
    const uint32_t x = den + k * (num >> 5) + ((k * (num & 31u)) >> 5); /* [2^29, 2^31) */
    /* X = x normalised to [2^30, 2^31): r = y 2^xs / (32 X) */
    const unsigned xs = x < 0x40000000u ? 1u : 0u;
    const uint32_t xn = x << xs;
    const uint32_t rc = recip_turn(xn);
    /* |r| in 2^-34 turn: qa = |y| 2^xs rc / 2^27 (|y| < 2^29.2, rc < 2^23.4) in 16-bit
     * and 12-bit parts (yl rl / 2^27 below 1 unit is dropped) */
    const uint32_t ya = y < 0 ? (uint32_t)0 - (uint32_t)y : (uint32_t)y;
    const uint32_t yh = ya >> 16;
    const uint32_t yl = ya & 0xFFFFu;
    const uint32_t rh = rc >> 12;
    const uint32_t rl = rc & 0xFFFu;
    const unsigned qsh = 15u - xs;
    const uint32_t qa =
        ((yh * rh) << (1u + xs)) + ((yh * rl * 16u + yl * rh + (1u << (qsh - 1u))) >> qsh);
    /* r^3/3 in 2^-34 turn = qa^3 (2 pi)^2 / 3 / 2^68: u = qa^2 / 2^36, w = qa^3 / 2^46,
     * 3369 = 2^8 (2 pi)^2 / 3 */
    const uint32_t u = ((qa >> 10) * (qa >> 10)) >> 16; /* for the length below */
    const uint32_t a = octant_bam(k, qa - cube_term(qa, 3369u), y);
    if (mag != NULL) {
        /* |(num, den)| 2^xs = X 32 / |(32, k)| (1 + r^2 / 2): X g / 2^31 in 16-bit halves,
         * then r^2 / 2 = u (2 pi)^2 / 2^33, 5053 = 2^8 (2 pi)^2 / 2^5 / 2 */
        const uint32_t g = inv_len_tab[k];
        const uint32_t gh = g >> 16;
        const uint32_t gl = g & 0xFFFFu;
        const uint32_t wh = xn >> 16;
        const uint32_t wl = xn & 0xFFFFu;
        const uint32_t mid = ((wh * gl) >> 1) + ((wl * gh) >> 1) + ((wl * gl) >> 17);
        const uint32_t m0 = 2u * wh * gh + ((mid + 0x2000u) >> 14);
        const uint32_t m = m0 + (((((m0 >> 16) * u) >> 12) * 5053u) >> 12);
        /* back to the input's units: m 2^down / 2^(up + xs), rounded (halves upward) */
        const unsigned rs = up + xs;
#if CARDAN_FIXED_BRANCHY
        if (rs > down) {
            const unsigned sh = rs - down;
            *mag = (m + (1u << (sh - 1u))) >> sh;
        } else {
            const uint64_t mm = (uint64_t)m << (down - rs);
            *mag = mm > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)mm;
        }
#else
        const uint64_t mm = ((((uint64_t)m << down) << 1) + ((uint64_t)1 << rs)) >> (rs + 1u);
        *mag = mm > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)mm;
#endif
    }
    return a;
}
/*
 * atan2(y, x) in BAM32 (as uint32_t, 2^31 = +pi) of y = (sg & NEG_Y ? -1 : 1) ay
 * and x = (sg & NEG_X ? -1 : 1) ax, ay, ax < 2^32 (NEG_Y must be clear for
 * ay = 0: there is no -0); atan2(0, 0) = 0, atan2(0, x < 0) = +pi.  *mag, if not NULL, gets
 * sqrt(x^2 + y^2) as in atan_octant.
 */
static uint32_t atan2_abs(uint32_t ay, uint32_t ax, unsigned sg, uint32_t *mag)
{
    if (ax == 0u && ay == 0u) {
        if (mag != NULL) {
            *mag = 0u;
        }
        return 0u;
    }
#if CARDAN_FIXED_BRANCHY
    /* two calls: shorter on Thumb than selecting the arguments */
    if (ay > ax) {
        return octant_out(atan_octant(ax, ay, mag), 1, sg);
    }
    return octant_out(atan_octant(ay, ax, mag), 0, sg);
#else
    const int sw = ay > ax;
    return octant_out(atan_octant(sw ? ax : ay, sw ? ay : ax, mag), sw, sg);
#endif
}

/*
 * As atan2_abs (no length output) for a vector of length 2^30 (a row of the
 * prepared matrix, |ay^2 + ax^2 - 2^60| below 2^-23 of it), without any
 * reciprocal: after the table rotation by atan(k / 32), the pseudo-rotated y =
 * 32 num - k den is |(32, k)| 2^30 sin(rho) exactly, so sin(rho) is y times
 * the table constant, and rho = sin(rho) + sin(rho)^3 / 6 (|rho| <= 0.0178,
 * the next term is below 2e-10 rad; a length off by 1.2e-7 moves rho by
 * 2e-9 rad at most).
 */
static uint32_t atan2_unit(uint32_t ay, uint32_t ax, unsigned sg)
{
    const int sw = ay > ax;
    uint32_t num = sw ? ax : ay;
    uint32_t den = sw ? ay : ax;
    /* den in [2^29.5, 2^30]: at most one halving, to [2^29, 2^30); the length is 2^(30 - d) */
    const unsigned d = den >= 0x40000000u ? 1u : 0u;
    den >>= d;
    num >>= d;
    const uint32_t k = table_k(num, den);
    const int32_t y = bam_from_u32((num << 5) - k * den);
    /* sin(rho) in 2^-34 turn = |y| 2^d g / 2^35 (|y| < 2^29.2, g < 2^31.4) in 16-bit halves,
     * within 2 units (the floors of the high product and the dropped yl gl) */
    const uint32_t ya = y < 0 ? (uint32_t)0 - (uint32_t)y : (uint32_t)y;
    const uint32_t g = sin_turn_tab[k];
    const uint32_t yh = ya >> 16;
    const uint32_t yl = ya & 0xFFFFu;
    const uint32_t t2 = yh * (g & 0xFFFFu) + yl * (g >> 16); /* < 2^31.9 */
    const uint32_t sa = (((yh * (g >> 16)) >> 3) + ((t2 + (1u << 18)) >> 19)) << d;
    /* sin^3 / 6 in 2^-34 turn, as the cube in atan_octant: 1684 = 2^8 (2 pi)^2 / 6 */
    return octant_out(octant_bam(k, sa + cube_term(sa, 1684u), y), sw, sg);
}

/*
 * As atan2_unit for a vector of known length L in [2^28, 2^31) (Q30 units),
 * given as rc = recip_turn(L 2^ls) with ls = (sg >> 2) & 3 the shift that
 * brings L to [2^30, 2^31): sin(rho) = y / (|(32, k)| L), with y and L
 * scaled alike, is y g / 2^32 times rc (two 32-bit high products in 16-bit
 * parts, within 3 units of 2^-34 turn), and rho = sin(rho) + sin(rho)^3 / 6.
 * The length must hold to a relative 1e-6 (the vector's smaller component
 * is then at least 2^27.4, which the normalisation below relies on); an
 * error d in it moves rho by at most 0.018 d.
 */
static uint32_t atan2_len(uint32_t ay, uint32_t ax, unsigned sg, uint32_t rc)
{
    const int sw = ay > ax;
    uint32_t num = sw ? ax : ay;
    uint32_t den = sw ? ay : ax;
    /* den in [L / sqrt(2), L] within [2^27.4, 2^31): to [2^29, 2^30); f = 2 + ls - up + down,
     * in [0, 5] */
    unsigned f = ((sg >> 2) & 3u) + 2u;
    if (den >= 0x40000000u) {
        den >>= 1;
        num >>= 1;
        f += 1u;
    } else if (den < 0x10000000u) {
        den <<= 2;
        num <<= 2;
        f -= 2u;
    } else if (den < 0x20000000u) {
        den <<= 1;
        num <<= 1;
        f -= 1u;
    }
    const uint32_t k = table_k(num, den);
    const int32_t y = bam_from_u32((num << 5) - k * den);
    const uint32_t ya = y < 0 ? (uint32_t)0 - (uint32_t)y : (uint32_t)y;
    /* p = |y| g / 2^32 < 2^28.2 (g = inv_len_tab[k] <= 2^31) */
    const uint32_t g = inv_len_tab[k];
    const uint32_t yh = ya >> 16;
    const uint32_t yl = ya & 0xFFFFu;
    const uint32_t p = yh * (g >> 16) + ((yh * (g & 0xFFFFu) + yl * (g >> 16)) >> 16);
    /* sin(rho) in 2^-34 turn = p rc 2^(f - 2) / 2^26 (rc < 2^23.4): ph rh 2^f + mid / 2^(16 - f) */
    const uint32_t ph = p >> 16;
    const uint32_t pl = p & 0xFFFFu;
    const uint32_t rh = rc >> 12;
    const uint32_t rl = rc & 0xFFFu;
    const unsigned msh = 16u - f;
    const uint32_t mid = ph * rl * 16u + pl * rh + (1u << (msh - 1u));
    const uint32_t sa = ((ph * rh) << f) + (mid >> msh);
    return octant_out(octant_bam(k, sa + cube_term(sa, 1684u), y), sw, sg);
}

/* recip_turn of a length L in [2^28, 2^31) and the shift ls (as sg bits, << 2) it takes. */
static uint32_t len_recip(uint32_t len, unsigned *ls)
{
    unsigned sh = 0u;
    if (len < 0x20000000u) {
        sh = 2u;
    } else if (len < 0x40000000u) {
        sh = 1u;
    }
    *ls = sh << 2;
    return recip_turn(len << sh);
}

/* |v| of an int32_t as uint32_t (exact for INT32_MIN too). */
static uint32_t abs32u(int32_t v)
{
#if CARDAN_FIXED_BRANCHY
    return v < 0 ? (uint32_t)0 - (uint32_t)v : (uint32_t)v;
#else
    /* hosts: without a branch (the signs of deviations and components are coin tosses, and
     * GCC keeps the select as a branch); m is all ones for negative v */
    const uint32_t u = (uint32_t)v;
    const uint32_t m = 0u - (u >> 31);
    return (u ^ m) - m;
#endif
}

/*
 * |u + v| for int32_t u, v, and NEG_Y in *sg when u + v < 0: the sum modulo
 * 2^32 is exact in magnitude (|u + v| < 2^32), its sign is that of
 * floor((u + v) / 2) = floor(u / 2) + floor(v / 2) + (u & v & 1), exact in int32_t.
 */
static uint32_t abs_sum(int32_t u, int32_t v, unsigned *sg)
{
    const uint32_t w = (uint32_t)u + (uint32_t)v;
    if (asr32(u, 1) + asr32(v, 1) + (u & v & 1) < 0) {
        *sg = NEG_Y;
        return (uint32_t)0 - w;
    }
    *sg = 0u;
    return w;
}

/* ---- matrix checks ---- */

static int64_t dot3(const int32_t *a, const int32_t *b)
{
    return (int64_t)a[0] * b[0] + (int64_t)a[1] * b[1] + (int64_t)a[2] * b[2];
}

/*
 * |hq + mid / 2^14| for a high part hq (Q30 LSB, modulo 2^32) and a middle part
 * mid (2^-14 LSB): the sum modulo 2^32, read as int32_t, is exact when the
 * true value is below 2^31 in magnitude; the true values stay below 3.23e9
 * (3 products of |a| <= 32801), and one beyond 2^31 reads as at least
 * 2^32 - 3.23e9 > 1.06e9, far beyond the tolerance either way.
 */
static uint32_t dev_abs(uint32_t hq, int32_t mid)
{
    return abs32u(bam_from_u32(hq + (uint32_t)asr32(mid, 14)));
}

/*
 * Largest deviation of t from a rotation in Q30 LSB: |r1|^2 - 1, |r2|^2 - 1,
 * r1.r2, r1 x r2 - r3 (r = rows), each within 8 LSB (7.5e-9), with 32-bit
 * products only (UINT32_MAX when an element exceeds ELEM_MAX; any value
 * above the tolerance means beyond it).  t = a 2^15 + b
 * with |a| <= 32801 for |t| <= ELEM_MAX and b in [-2^14, 2^14) (the low 15
 * bits of t, sign-extended), taken as 2 h, h = floor(b / 2) (at most 1 LSB
 * per middle product): t u = a a' 2^30
 * + (a h' + h a') 2^16 + O(2^28).  The high parts a a' are Q30 LSB, their
 * sums formed modulo 2^32 (see dev_abs); the middle parts are in 2^-14 LSB
 * and their sums fit int32 (|a h| < 2^28, at most 6 terms).
 */
static uint32_t rotation_deviation(const int32_t t[9])
{
    int32_t a[9];
    int32_t h[9];
    /* unrolled: the element check |t| <= ELEM_MAX (as one unsigned compare) and the split */
#define SPLIT(i)                                                                                   \
    do {                                                                                           \
        const int32_t t_ = t[i];                                                                   \
        if ((uint32_t)t_ + (uint32_t)ELEM_MAX > 2u * (uint32_t)ELEM_MAX) {                         \
            return UINT32_MAX;                                                                     \
        }                                                                                          \
        a[i] = asr32(t_ + 0x4000, 15);                                                             \
        h[i] = asr32(bam_from_u32((uint32_t)t_ << 17), 18);                                        \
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
#define PR(i, j)  ((uint32_t)(a[i] * a[j]))
#define MID(i, j) (a[i] * h[j] + h[i] * a[j])
#define DEV_TAKE(hq, mid)                                                                          \
    do {                                                                                           \
        const uint32_t d_ = dev_abs((hq), (mid));                                                  \
        m = d_ > m ? d_ : m;                                                                       \
    } while (0)
    const uint32_t one = (uint32_t)1 << 30;
    uint32_t m = 0u;
    DEV_TAKE(PR(0, 0) + PR(1, 1) + PR(2, 2) - one, 2 * (a[0] * h[0] + a[1] * h[1] + a[2] * h[2]));
    DEV_TAKE(PR(3, 3) + PR(4, 4) + PR(5, 5) - one, 2 * (a[3] * h[3] + a[4] * h[4] + a[5] * h[5]));
    DEV_TAKE(PR(0, 3) + PR(1, 4) + PR(2, 5), MID(0, 3) + MID(1, 4) + MID(2, 5));
    /* cross products minus r3 (in full) */
    DEV_TAKE(PR(1, 5) - PR(2, 4) - (uint32_t)t[6], MID(1, 5) - MID(2, 4));
    DEV_TAKE(PR(2, 3) - PR(0, 5) - (uint32_t)t[7], MID(2, 3) - MID(0, 5));
    DEV_TAKE(PR(0, 4) - PR(1, 3) - (uint32_t)t[8], MID(0, 4) - MID(1, 3));
#undef DEV_TAKE
#undef PR
#undef MID
    return m;
}

/*
 * 1 when rotation_deviation(t) <= DEV_SKIP follows from the exact
 * deviations (64-bit products), else 0 (rotation_deviation decides).  Each of
 * its six values V is within 7.76 LSB of the exact deviation D it stands
 * for: in t t' = a a' 2^30 + (a b' + b a') 2^15 + b b' with b = 2 h + beta
 * (beta 0 or 1), the dropped terms (a beta' + beta a') / 2^15 and b b' / 2^30
 * are below 2.0021 + 0.25 LSB per product (|a| <= 32801, |b| <= 2^14), at
 * most 3 products, and the floor of the middle sum takes less than 1 LSB.
 * So every |D| <= 8 LSB gives every |V| < 15.8, i.e. at most 15 (and no
 * wrap-around of V modulo 2^32).  It also keeps the elements within
 * ELEM_MAX: rows 1 and 2 within 2^30 + 4 by their norms, row 3 within 2^30 +
 * 16 by the cross product.  The sums are formed modulo 2^64: the norms are
 * exact for any input (each square below 2^62), and once they pass, the
 * other sums are exact too.  For cores with a 64-bit multiply: 18 of them
 * instead of 48 32-bit ones and the split.
 */
static int deviation_small(const int32_t t[9])
{
#define P(i, j) ((uint64_t)((int64_t)t[i] * t[j]))
#define R3(i)   ((uint64_t)((int64_t)t[i] * ((int64_t)1 << 30)))
    /* in Q60: one = 2^60, 8 LSB = 2^33; |d| <= 2^33 as one unsigned compare */
    const uint64_t one = (uint64_t)1 << 60;
    const uint64_t lim = (uint64_t)1 << 33;
    const uint64_t d0 = P(0, 0) + P(1, 1) + P(2, 2) - one;
    const uint64_t d1 = P(3, 3) + P(4, 4) + P(5, 5) - one;
    const uint64_t d2 = P(0, 3) + P(1, 4) + P(2, 5);
    const uint64_t d3 = P(1, 5) - P(2, 4) - R3(6);
    const uint64_t d4 = P(2, 3) - P(0, 5) - R3(7);
    const uint64_t d5 = P(0, 4) - P(1, 3) - R3(8);
#undef P
#undef R3
    return (d0 + lim <= 2u * lim) & (d1 + lim <= 2u * lim) & (d2 + lim <= 2u * lim) &
           (d3 + lim <= 2u * lim) & (d4 + lim <= 2u * lim) & (d5 + lim <= 2u * lim);
}

/*
 * Checks t and returns in *use the matrix to take angles from: t itself when
 * its deviation is at most DEV_SKIP, else its orthogonal polar factor by
 * Newton-Schulz steps X <- X + (I - X X^T) X / 2 in Q30 (quadratic: a
 * deviation of 1e-3 falls to the Q30 rounding level in 3 steps), in buf.
 */
static cardan_status prepare_matrix(const int32_t t[9], int32_t buf[9], const int32_t **use)
{
    if (t == NULL) {
        return CARDAN_ERR_ARG;
    }
#if CARDAN_FIXED_MUL64
    if (deviation_small(t)) {
        *use = t;
        return CARDAN_OK;
    }
#endif
    /* elements beyond ELEM_MAX give UINT32_MAX too */
    uint32_t dev = rotation_deviation(t);
    if (dev > (uint32_t)CARDAN_ROT_TOL_Q) {
        return CARDAN_ERR_NOT_ROTATION;
    }
    if (dev <= DEV_SKIP) {
        *use = t;
        return CARDAN_OK;
    }
    for (int i = 0; i < 9; i++) {
        buf[i] = t[i];
    }
    for (int it = 0; it < 4 && dev > DEV_DONE; it++) {
        int32_t h[9];
        for (int r = 0; r < 3; r++) {
            for (int c = 0; c < 3; c++) {
                const int64_t id = r == c ? (int64_t)1 << 60 : 0;
                h[3 * r + c] = (int32_t)rshr64(id - dot3(buf + 3 * r, buf + 3 * c), 30);
            }
        }
        int32_t nx[9];
        for (int r = 0; r < 3; r++) {
            for (int c = 0; c < 3; c++) {
                const int64_t s = (int64_t)h[3 * r] * buf[c] + (int64_t)h[3 * r + 1] * buf[3 + c] +
                                  (int64_t)h[3 * r + 2] * buf[6 + c];
                nx[3 * r + c] = (int32_t)(buf[3 * r + c] + rshr64(s, 31));
            }
        }
        for (int i = 0; i < 9; i++) {
            buf[i] = nx[i];
        }
        dev = rotation_deviation(buf);
    }
    *use = buf;
    return CARDAN_OK;
}

/* ---- extraction ---- */

static int seq_ok(cardan_seq seq)
{
    return (unsigned)seq < (unsigned)CARDAN_SEQ_COUNT;
}

/* Stores the canonical set (BAM32 as uint32_t) and, when alt is not NULL, the other set. */
static void put_angles_q(int euler, uint32_t phi, uint32_t theta, uint32_t psi, uint32_t combo,
                         cardan_lock lock, cardan_angles_q *out, cardan_angles_q *alt)
{
    out->phi = bam_from_u32(phi);
    out->theta = bam_from_u32(theta);
    out->psi = bam_from_u32(psi);
    out->combo = bam_from_u32(combo);
    out->lock = lock;
    out->alt = 0;
    if (alt != NULL) {
        alt->phi = bam_from_u32((uint32_t)(phi + 0x80000000u));
        alt->psi = bam_from_u32((uint32_t)(psi + 0x80000000u));
        alt->theta = bam_from_u32(euler ? (uint32_t)(0u - theta) : (uint32_t)(0x80000000u - theta));
        alt->combo = out->combo;
        alt->lock = lock;
        alt->alt = 1;
    }
}

/*
 * Angles of a prepared rotation m: the algorithm of cardan_impl.inc in
 * integers.  Base XYZ: theta = atan2(t31, |(t32, t33)|), combo from the
 * well-conditioned pair (t23 + s t12, t22 - s t13) = (1 + |sin theta|) (sin,
 * cos) of phi + s psi (s = sigma, the nearest lock); base XYX: theta =
 * atan2(|(t12, t13)|, t11), combo from (t23 - s t32, t22 + s t33).  phi
 * comes from (-t32, t33) (XYX: (t12, -t13)), whose length gives small =
 * |cos theta| (|sin theta|); theta from its unit-length row (atan2_unit).
 * Far from the lock (small >= 0.25, see FAST_MAX) psi comes from (-t21, t11)
 * (XYX: (t21, t31)), a vector of length small (atan2_len with one
 * reciprocal of small), and combo = phi + s psi; nearer the lock combo comes
 * from its pair and psi = s (combo - phi).  Either way the combination holds
 * exactly.  Parity as in the float code: odd Cardanian sequences negate the
 * y arguments, odd Eulerian ones the x arguments of phi and psi (and both
 * the y of combo).
 */
static void extract_q(const cardan_seq_info *si, const int32_t *m, cardan_angles_q *out,
                      cardan_angles_q *alt)
{
    const int odd = si->parity < 0;
    uint32_t small;
    uint32_t phi;
    uint32_t theta;
    uint32_t combo;
    uint32_t psi;
    int sigma;
#if !CARDAN_FIXED_BRANCHY
    unsigned neg; /* sigma < 0 */
#endif
    unsigned sy;
    unsigned sx;
    uint32_t ay;
    uint32_t ax;
    int fast;
    if (!si->euler) {
        const int32_t s = CARDAN_M(si, m, 2, 0);
        const int32_t a = CARDAN_M(si, m, 2, 1);
        const int32_t b = CARDAN_M(si, m, 2, 2);
        /* nearest lock; at theta = 0 exactly the lower one (theta = -pi/2) */
#if CARDAN_FIXED_BRANCHY
        sigma = s > 0 ? 1 : (s < 0 ? -1 : (odd ? 1 : -1));
#else
        /* hosts, without branches (the sign of s is a coin toss) */
        neg = (unsigned)(s < 0) | ((unsigned)(s == 0) & (unsigned)!odd);
        sigma = 1 - 2 * (int)neg;
#endif
        /* phi = atan2(odd ? a : -a, b), and its length small = |cos theta| */
        sy = (odd ? a < 0 : a > 0) ? NEG_Y : 0u;
        phi = atan2_abs(abs32u(a), abs32u(b), sy | (b < 0 ? NEG_X : 0u), &small);
        /* theta = atan2(odd ? -s : s, small) */
        theta = atan2_unit(abs32u(s), small, (odd ? s > 0 : s < 0) ? NEG_Y : 0u);
        fast = abs32u(s) <= FAST_MAX;
        if (fast) {
            /* psi = atan2(odd ? t21 : -t21, t11), a vector of length small */
            const int32_t y = CARDAN_M(si, m, 1, 0);
            const int32_t x = CARDAN_M(si, m, 0, 0);
            unsigned ls;
            const uint32_t rc = len_recip(small, &ls);
            sy = (odd ? y < 0 : y > 0) ? NEG_Y : 0u;
            psi = atan2_len(abs32u(y), abs32u(x), sy | (x < 0 ? NEG_X : 0u) | ls, rc);
            combo = 0u;
        } else {
            const int32_t m01 = CARDAN_M(si, m, 0, 1);
            const int32_t m02 = CARDAN_M(si, m, 0, 2);
            /* (cy, cx) = (t12 + sigma t01, t11 - sigma t02); combo = atan2(odd ? -cy : cy, cx) */
            ay = abs_sum(CARDAN_M(si, m, 1, 2), sigma > 0 ? m01 : -m01, &sy);
            ax = abs_sum(CARDAN_M(si, m, 1, 1), sigma > 0 ? -m02 : m02, &sx);
            if (odd && ay != 0u) {
                sy ^= NEG_Y;
            }
            combo = atan2_abs(ay, ax, sy | (sx << 1), NULL);
            psi = 0u;
        }
    } else {
        const int32_t c = CARDAN_M(si, m, 0, 0);
        const int32_t a = CARDAN_M(si, m, 0, 1);
        const int32_t b = CARDAN_M(si, m, 0, 2);
        /* nearest lock; at theta = pi/2 exactly the lower one (theta = 0) */
#if CARDAN_FIXED_BRANCHY
        sigma = c >= 0 ? 1 : -1;
#else
        neg = (unsigned)(c < 0);
        sigma = 1 - 2 * (int)neg;
#endif
        /* phi = atan2(a, odd ? b : -b), and its length small = |sin theta| */
        sx = (odd ? b < 0 : b > 0) ? NEG_X : 0u;
        phi = atan2_abs(abs32u(a), abs32u(b), (a < 0 ? NEG_Y : 0u) | sx, &small);
        theta = atan2_unit(small, abs32u(c), c < 0 ? NEG_X : 0u);
        fast = abs32u(c) <= FAST_MAX;
        if (fast) {
            /* psi = atan2(t21, odd ? -t31 : t31), a vector of length small */
            const int32_t y = CARDAN_M(si, m, 1, 0);
            const int32_t x = CARDAN_M(si, m, 2, 0);
            unsigned ls;
            const uint32_t rc = len_recip(small, &ls);
            sx = (odd ? x > 0 : x < 0) ? NEG_X : 0u;
            psi = atan2_len(abs32u(y), abs32u(x), (y < 0 ? NEG_Y : 0u) | sx | ls, rc);
            combo = 0u;
        } else {
            const int32_t m21 = CARDAN_M(si, m, 2, 1);
            const int32_t m22 = CARDAN_M(si, m, 2, 2);
            /* (cy, cx) = (t12 - sigma t21, t11 + sigma t22); combo = atan2(odd ? -cy : cy, cx) */
            ay = abs_sum(CARDAN_M(si, m, 1, 2), sigma > 0 ? -m21 : m21, &sy);
            ax = abs_sum(CARDAN_M(si, m, 1, 1), sigma > 0 ? m22 : -m22, &sx);
            if (odd && ay != 0u) {
                sy ^= NEG_Y;
            }
            combo = atan2_abs(ay, ax, sy | (sx << 1), NULL);
            psi = 0u;
        }
    }
    cardan_lock lock = CARDAN_LOCK_NONE;
#if CARDAN_FIXED_BRANCHY
    if (fast) {
        /* far from the lock: psi directly, the combination from phi and psi */
        combo = sigma > 0 ? (uint32_t)(phi + psi) : (uint32_t)(phi - psi);
    } else if (small <= (uint32_t)CARDAN_LOCK_THRESHOLD_Q) {
        lock = sigma > 0 ? CARDAN_LOCK_SUM : CARDAN_LOCK_DIFF;
        psi = 0u;
        phi = combo;
    } else {
        const uint32_t d = (uint32_t)(combo - phi);
        psi = sigma > 0 ? d : (uint32_t)(0u - d);
    }
#else
    /* hosts, without branches on sigma (a coin toss): sigma x = (x ^ nm) - nm modulo 2^32,
     * nm all ones for sigma < 0 */
    const uint32_t nm = 0u - (uint32_t)neg;
    if (fast) {
        combo = phi + ((psi ^ nm) - nm);
    } else if (small <= (uint32_t)CARDAN_LOCK_THRESHOLD_Q) {
        lock = neg ? CARDAN_LOCK_DIFF : CARDAN_LOCK_SUM;
        psi = 0u;
        phi = combo;
    } else {
        const uint32_t d = (uint32_t)(combo - phi);
        psi = (d ^ nm) - nm;
    }
#endif
    put_angles_q(si->euler, phi, theta, psi, combo, lock, out, alt);
}

cardan_status cardan_angles_from_matrix_q30(cardan_seq seq, const int32_t t[9],
                                            cardan_angles_q *out, cardan_angles_q *alt)
{
    if (!seq_ok(seq) || out == NULL) {
        return CARDAN_ERR_ARG;
    }
    int32_t buf[9];
    const int32_t *m = NULL;
    const cardan_status st = prepare_matrix(t, buf, &m);
    if (st != CARDAN_OK) {
        return st;
    }
    extract_q(&cardan_seq_table[seq], m, out, alt);
    return CARDAN_OK;
}

cardan_status cardan_angles_from_matrices_q30(cardan_seq seq, size_t n, const int32_t *t,
                                              cardan_angles_q *out, cardan_angles_q *alt,
                                              cardan_status *st)
{
    if (!seq_ok(seq) || (n > 0 && (t == NULL || out == NULL))) {
        return CARDAN_ERR_ARG;
    }
#if defined(CARDAN_FIXED_AVX2)
    if (__builtin_cpu_supports("avx2")) {
        return cardan_angles_from_matrices_q30_avx2(seq, n, t, out, alt, st);
    }
#endif
    return cardan_angles_from_matrices_q30_loop(seq, n, t, out, alt, st);
}

cardan_status cardan_angles_from_matrices_q30_loop(cardan_seq seq, size_t n, const int32_t *t,
                                                   cardan_angles_q *out, cardan_angles_q *alt,
                                                   cardan_status *st)
{
    cardan_status first = CARDAN_OK;
    for (size_t i = 0; i < n; i++) {
        const cardan_status s =
            cardan_angles_from_matrix_q30(seq, t + 9 * i, out + i, alt != NULL ? alt + i : NULL);
        if (st != NULL) {
            st[i] = s;
        }
        first = first == CARDAN_OK ? s : first;
    }
    return first;
}

/* ---- quaternions ---- */

/* 2^62 / n for n in [2^31, 2^32), within 2 units, by Newton steps (no division). */
static uint32_t recip62(uint32_t n)
{
    /* seed 2^47 / n from the table (n / 2 in [2^30, 2^31)), relative error below 1/513 */
    int64_t r = (int64_t)recip_tab[(n >> 23) & 0xFFu] << 15;
    for (int it = 0; it < 3; it++) {
        /* |e| < 2^54 (relative error below 1/513), so every product fits */
        const int64_t e = ((int64_t)1 << 62) - (int64_t)n * r;
        r += asr64(r * asr64(e, 31), 31);
    }
    return (uint32_t)r;
}

/* Reduces q (any int32 scale) to |q[i]| < 2^30 by a common floor shift. */
static void quat_reduce32(const int32_t in[4], int32_t q[4])
{
    uint32_t mx = 0u;
    for (int i = 0; i < 4; i++) {
        const uint32_t a = (uint32_t)abs64(in[i]);
        mx = a > mx ? a : mx;
    }
    const unsigned sh = mx >= 0x80000000u ? 2u : (mx >= 0x40000000u ? 1u : 0u);
    for (int i = 0; i < 4; i++) {
        q[i] = asr32(in[i], sh);
    }
}

/* Reduces an int64 quaternion (|v[i]| < 2^62) to |q[i]| < 2^30 by a common floor shift. */
static void quat_reduce64(const int64_t v[4], int32_t q[4])
{
    uint64_t mx = 0u;
    for (int i = 0; i < 4; i++) {
        const uint64_t a = abs64(v[i]);
        mx = a > mx ? a : mx;
    }
    const unsigned bl = bitlen64(mx);
    const unsigned sh = bl > 30u ? bl - 30u : 0u;
    for (int i = 0; i < 4; i++) {
        q[i] = (int32_t)asr64(v[i], sh);
    }
}

/*
 * T of q with |q[i]| < 2^30, not all zero: t = P * 2^30 / |q|^2 with the
 * exact integer polynomials P (|P| <= |q|^2 < 2^62), both scaled so that
 * |q|^2 lies in [2^31, 2^32), times the reciprocal.  Elements within 2 LSB.
 */
static void quat_matrix(const int32_t q[4], int32_t t[9])
{
    const int64_t w = q[0];
    const int64_t x = q[1];
    const int64_t y = q[2];
    const int64_t z = q[3];
    const int64_t ww = w * w;
    const int64_t xx = x * x;
    const int64_t yy = y * y;
    const int64_t zz = z * z;
    int64_t p[9];
    /* R(q) (active) = transpose(T); T written directly. */
    p[0] = ww + xx - yy - zz;
    p[1] = 2 * (x * y + w * z);
    p[2] = 2 * (x * z - w * y);
    p[3] = 2 * (x * y - w * z);
    p[4] = ww - xx + yy - zz;
    p[5] = 2 * (y * z + w * x);
    p[6] = 2 * (x * z + w * y);
    p[7] = 2 * (y * z - w * x);
    p[8] = ww - xx - yy + zz;
    const uint64_t n2 = (uint64_t)(ww + xx + yy + zz);
    const unsigned bl = bitlen64(n2);
    uint32_t n;
    if (bl > 32u) {
        const unsigned k = bl - 32u;
        n = (uint32_t)(n2 >> k);
        for (int i = 0; i < 9; i++) {
            p[i] = asr64(p[i], k);
        }
    } else {
        const unsigned k = 32u - bl;
        n = (uint32_t)(n2 << k);
        for (int i = 0; i < 9; i++) {
            p[i] = p[i] * ((int64_t)1 << k);
        }
    }
    /* |p| <= n + 1 after the common shift, r <= 2^31: |p| r < 2^64 */
    const uint64_t r = recip62(n);
    for (int i = 0; i < 9; i++) {
        const uint64_t a = (abs64(p[i]) * r + 0x80000000u) >> 32;
        const int32_t v = (int32_t)a;
        t[i] = p[i] < 0 ? -v : v;
    }
}

static int quat32_zero(const int32_t q[4])
{
    return q[0] == 0 && q[1] == 0 && q[2] == 0 && q[3] == 0;
}

cardan_status cardan_matrix_from_quat_q30(const int32_t q[4], int32_t t[9])
{
    if (q == NULL || t == NULL) {
        return CARDAN_ERR_ARG;
    }
    if (quat32_zero(q)) {
        return CARDAN_ERR_DEGENERATE;
    }
    int32_t r[4];
    quat_reduce32(q, r);
    quat_matrix(r, t);
    return CARDAN_OK;
}

cardan_status cardan_matrix_from_quat_q14(const int16_t q[4], int32_t t[9])
{
    if (q == NULL || t == NULL) {
        return CARDAN_ERR_ARG;
    }
    const int32_t w[4] = {q[0], q[1], q[2], q[3]};
    if (quat32_zero(w)) {
        return CARDAN_ERR_DEGENERATE;
    }
    quat_matrix(w, t);
    return CARDAN_OK;
}

/* conj(a) * b for |a[i]|, |b[i]| < 2^30 (every sum below 2^62). */
static void quat_conj_mul(const int32_t a[4], const int32_t b[4], int64_t r[4])
{
    const int64_t aw = a[0];
    const int64_t ax = -(int64_t)a[1];
    const int64_t ay = -(int64_t)a[2];
    const int64_t az = -(int64_t)a[3];
    r[0] = aw * b[0] - ax * b[1] - ay * b[2] - az * b[3];
    r[1] = aw * b[1] + ax * b[0] + ay * b[3] - az * b[2];
    r[2] = aw * b[2] - ax * b[3] + ay * b[0] + az * b[1];
    r[3] = aw * b[3] + ax * b[2] - ay * b[1] + az * b[0];
}

static cardan_status joint_quat(cardan_seq seq, const int32_t p[4], const int32_t d[4],
                                cardan_angles_q *out, cardan_angles_q *alt)
{
    if (quat32_zero(p) || quat32_zero(d)) {
        return CARDAN_ERR_DEGENERATE;
    }
    int32_t pr[4];
    int32_t dr[4];
    quat_reduce32(p, pr);
    quat_reduce32(d, dr);
    int64_t q64[4];
    quat_conj_mul(pr, dr, q64);
    int32_t q[4];
    quat_reduce64(q64, q);
    /* straight from the joint quaternion: no matrix, no rotation check */
    return cardan_angles_from_quat_q30(seq, q, out, alt);
}

cardan_status cardan_joint_angles_quat_q30(cardan_seq seq, const int32_t q_p[4],
                                           const int32_t q_d[4], cardan_angles_q *out,
                                           cardan_angles_q *alt)
{
    if (!seq_ok(seq) || out == NULL || q_p == NULL || q_d == NULL) {
        return CARDAN_ERR_ARG;
    }
    return joint_quat(seq, q_p, q_d, out, alt);
}

cardan_status cardan_joint_angles_quat_q14(cardan_seq seq, const int16_t q_p[4],
                                           const int16_t q_d[4], cardan_angles_q *out,
                                           cardan_angles_q *alt)
{
    if (!seq_ok(seq) || out == NULL || q_p == NULL || q_d == NULL) {
        return CARDAN_ERR_ARG;
    }
    const int32_t p[4] = {q_p[0], q_p[1], q_p[2], q_p[3]};
    const int32_t d[4] = {q_d[0], q_d[1], q_d[2], q_d[3]};
    return joint_quat(seq, p, d, out, alt);
}

/* ---- angles directly from a quaternion ---- */

/*
 * Lock threshold on the computed theta' (see cardan_angles_from_quat_q14):
 * asin(CARDAN_LOCK_THRESHOLD_Q / 2^30) in BAM32, rounded, as THR 2^31 / (pi
 * 2^30) (683565276 = 2^31 / pi, rounded; the asin term x^3 / 6 is a relative
 * 1.6e-10): 20861 for the default threshold.
 */
#define QUAT_LOCK_BAM                                                                              \
    ((uint32_t)(((uint64_t)CARDAN_LOCK_THRESHOLD_Q * 683565276u + ((uint64_t)1 << 29)) >> 30))

/*
 * Largest difference of the two rounded lengths of quat_angles (each within
 * 160 units, see quat_octant; the larger one in [2^30, 2^31.5)) that may hide
 * the other order of the exact lengths: 1024 units, three times the bound.
 */
#define QUAT_TIE_BAND 1024u

/*
 * Left shift that brings m in [1, 2^31) to [2^30, 2^31) (the branches of
 * atan_octant's normalisation, or one CLZ).
 */
CARDAN_FIXED_QINLINE static unsigned norm_shift31(uint32_t m)
{
#if CARDAN_FIXED_CLZ
    return (unsigned)__builtin_clz(m) - 1u;
#else
    unsigned s = 0u;
    if (m < (1u << 15)) {
        m <<= 16;
        s += 16u;
    }
    if (m < (1u << 23)) {
        m <<= 8;
        s += 8u;
    }
    if (m < (1u << 27)) {
        m <<= 4;
        s += 4u;
    }
    if (m < (1u << 29)) {
        m <<= 2;
        s += 2u;
    }
    if (m < (1u << 30)) {
        s += 1u;
    }
    return s;
#endif
}

/*
 * Tables of the quaternion path's atan2 (quat_octant), 128 steps per octant.
 * qatan_tab[k] = atan(k / 128) in 2^-34 turn (2^31 is pi/4), k = 0..128, rounded from a
 * 50-digit reference.  516 bytes.
 */
static const uint32_t qatan_tab[129] = {
    0u,          21360980u,   42719353u,   64072514u,   85417861u,   106752799u,  128074739u,
    149381103u,  170669324u,  191936848u,  213181134u,  234399662u,  255589927u,  276749445u,
    297875755u,  318966419u,  340019024u,  361031184u,  382000541u,  402924766u,  423801562u,
    444628666u,  465403846u,  486124908u,  506789690u,  527396072u,  547941971u,  568425342u,
    588844181u,  609196528u,  629480462u,  649694107u,  669835629u,  689903241u,  709895197u,
    729809800u,  749645397u,  769400383u,  789073198u,  808662330u,  828166314u,  847583732u,
    866913213u,  886153436u,  905303124u,  924361050u,  943326033u,  962196942u,  980972688u,
    999652234u,  1018234587u, 1036718800u, 1055103973u, 1073389250u, 1091573821u, 1109656922u,
    1127637829u, 1145515865u, 1163290394u, 1180960825u, 1198526605u, 1215987225u, 1233342215u,
    1250591144u, 1267733622u, 1284769297u, 1301697852u, 1318519010u, 1335232527u, 1351838198u,
    1368335849u, 1384725342u, 1401006571u, 1417179461u, 1433243970u, 1449200086u, 1465047826u,
    1480787238u, 1496418395u, 1511941399u, 1527356380u, 1542663490u, 1557862909u, 1572954839u,
    1587939507u, 1602817163u, 1617588076u, 1632252539u, 1646810863u, 1661263380u, 1675610441u,
    1689852415u, 1703989687u, 1718022660u, 1731951753u, 1745777400u, 1759500051u, 1773120168u,
    1786638228u, 1800054720u, 1813370146u, 1826585019u, 1839699863u, 1852715214u, 1865631615u,
    1878449622u, 1891169797u, 1903792712u, 1916318946u, 1928749085u, 1941083724u, 1953323463u,
    1965468907u, 1977520669u, 1989479364u, 2001345616u, 2013120049u, 2024803294u, 2036395985u,
    2047898757u, 2059312252u, 2070637110u, 2081873977u, 2093023498u, 2104086323u, 2115063099u,
    2125954478u, 2136761110u, 2147483648u};

/* qlen_tab[k] = 2^31 * 128 / |(128, k)|, k = 0..128, rounded: the length lost by the
 * pseudo-rotation (128, -k).  516 bytes. */
static const uint32_t qlen_tab[129] = {
    2147483648u, 2147418115u, 2147221552u, 2146894067u, 2146435839u, 2145847121u, 2145128233u,
    2144279569u, 2143301592u, 2142194834u, 2140959896u, 2139597446u, 2138108220u, 2136493017u,
    2134752703u, 2132888206u, 2130900515u, 2128790680u, 2126559810u, 2124209072u, 2121739687u,
    2119152929u, 2116450127u, 2113632659u, 2110701950u, 2107659472u, 2104506744u, 2101245324u,
    2097876813u, 2094402849u, 2090825106u, 2087145295u, 2083365155u, 2079486459u, 2075511006u,
    2071440621u, 2067277153u, 2063022472u, 2058678470u, 2054247053u, 2049730145u, 2045129684u,
    2040447617u, 2035685903u, 2030846508u, 2025931403u, 2020942565u, 2015881970u, 2010751598u,
    2005553425u, 2000289427u, 1994961572u, 1989571825u, 1984122142u, 1978614470u, 1973050746u,
    1967432896u, 1961762832u, 1956042452u, 1950273639u, 1944458259u, 1938598161u, 1932695176u,
    1926751115u, 1920767767u, 1914746902u, 1908690268u, 1902599589u, 1896476567u, 1890322878u,
    1884140175u, 1877930087u, 1871694214u, 1865434133u, 1859151393u, 1852847518u, 1846524002u,
    1840182315u, 1833823896u, 1827450160u, 1821062491u, 1814662248u, 1808250758u, 1801829323u,
    1795399217u, 1788961685u, 1782517943u, 1776069180u, 1769616557u, 1763161209u, 1756704241u,
    1750246732u, 1743789732u, 1737334266u, 1730881333u, 1724431902u, 1717986918u, 1711547302u,
    1705113945u, 1698687716u, 1692269457u, 1685859987u, 1679460098u, 1673070562u, 1666692124u,
    1660325507u, 1653971410u, 1647630510u, 1641303463u, 1634990902u, 1628693438u, 1622411663u,
    1616146146u, 1609897437u, 1603666066u, 1597452544u, 1591257362u, 1585080992u, 1578923890u,
    1572786492u, 1566669216u, 1560572466u, 1554496625u, 1548442064u, 1542409134u, 1536398173u,
    1530409503u, 1524443431u, 1518500250u};

/*
 * qrc_tab[i], for the reciprocal seed R = recip_tab[i] (2^46 / X for X in the i-th
 * interval of [2^30, 2^31)): the high half T = round(4 R / (2 pi)), the seed of
 * 2^48 / (2 pi X), and the low half s + 2^15, s = round(2^30 (4 R / (2 pi T) - 1)), the
 * rounding of T relative to R (|s| <= 24305, T in [20881, 41640]), so that
 * 2^48 / (2 pi X) = T (1 + eps + s / 2^30) to first order, eps = 1 - X R / 2^46.  1 KiB.
 */
static const uint32_t qrc_tab[256] = {
    2728952480u, 2718343380u, 2707846525u, 2697422249u, 2687070633u, 2676791760u, 2666568912u,
    2656474754u, 2646436458u, 2636470904u, 2626578177u, 2616758358u, 2606994345u, 2597303278u,
    2587723581u, 2578216793u, 2568727414u, 2559349223u, 2550026493u, 2540738905u, 2531562322u,
    2522441126u, 2513393033u, 2504418123u, 2495498528u, 2486596901u, 2477805787u, 2469087931u,
    2460388272u, 2451743836u, 2443209584u, 2434748664u, 2426251164u, 2417863739u, 2409586169u,
    2401327117u, 2393086774u, 2384956178u, 2376825553u, 2368823295u, 2360785261u, 2352892346u,
    2344982815u, 2337163442u, 2329382396u, 2321655990u, 2313984115u, 2306366661u, 2298788082u,
    2291244482u, 2283774791u, 2276359412u, 2268963714u, 2261622309u, 2254354959u, 2247121877u,
    2239928639u, 2232789585u, 2225704607u, 2218673594u, 2211662718u, 2204672171u, 2197769180u,
    2190886501u, 2184024325u, 2177216060u, 2170461596u, 2163781528u, 2157134402u, 2150475121u,
    2143902319u, 2137350359u, 2130819433u, 2124374554u, 2117950693u, 2111548039u, 2105231004u,
    2098881806u, 2092607380u, 2086386336u, 2080197027u, 2073997540u, 2067882886u, 2061789843u,
    2055749908u, 2049731766u, 2043766715u, 2037801656u, 2031858638u, 2025999457u, 2020131597u,
    2014347355u, 2008563015u, 2002800944u, 1997114067u, 1991404778u, 1985770664u, 1980136562u,
    1974555057u, 1968996242u, 1963490006u, 1957983763u, 1952529953u, 1947099071u, 1941720604u,
    1936342112u, 1930986795u, 1925683838u, 1920380911u, 1915130198u, 1909931590u, 1904704274u,
    1899529118u, 1894406012u, 1889306556u, 1884207167u, 1879159773u, 1874112373u, 1869116822u,
    1864145223u, 1859173674u, 1854253918u, 1849385847u, 1844490295u, 1839646482u, 1834829883u,
    1830010510u, 1825269805u, 1820502102u, 1815785939u, 1811069788u, 1806405029u, 1801765074u,
    1797151565u, 1792511644u, 1787974259u, 1783385598u, 1778873276u, 1774361003u, 1769848780u,
    1765387657u, 1760977525u, 1756541822u, 1752157165u, 1747797813u, 1743413117u, 1739105046u,
    1734771236u, 1730463273u, 1726230889u, 1721973647u, 1717742498u, 1713535958u, 1709355567u,
    1705199512u, 1701069660u, 1696939803u, 1692836404u, 1688756995u, 1684653742u, 1680624597u,
    1676622022u, 1672595959u, 1668593437u, 1664641067u, 1660715577u, 1656763078u, 1652864691u,
    1648939296u, 1645063924u, 1641238467u, 1637390336u, 1633564751u, 1629766539u, 1625968340u,
    1622197772u, 1618449401u, 1614728715u, 1611029952u, 1607309302u, 1603638311u, 1599967316u,
    1596296316u, 1592674792u, 1589081382u, 1585459767u, 1581894714u, 1578322406u, 1574778396u,
    1571213614u, 1567718883u, 1564224057u, 1560708687u, 1557242538u, 1553776422u, 1550359380u,
    1546942297u, 1543525173u, 1540137096u, 1536768852u, 1533380849u, 1530041757u, 1526702678u,
    1523363615u, 1520073278u, 1516782883u, 1513473389u, 1510231580u, 1506970800u, 1503710090u,
    1500497942u, 1497285791u, 1494073636u, 1490909861u, 1487746009u, 1484612257u, 1481430280u,
    1478314600u, 1475229139u, 1472095489u, 1469010020u, 1465955088u, 1462869639u, 1459832187u,
    1456777409u, 1453770683u, 1450733109u, 1447774259u, 1444767531u, 1441808636u, 1438833073u,
    1435874198u, 1432915283u, 1430003983u, 1427076342u, 1424196371u, 1421268871u, 1418404889u,
    1415556546u, 1412676634u, 1409844135u, 1407011577u, 1404163541u, 1401378256u, 1398577619u,
    1395777053u, 1392991574u, 1390238189u, 1387484800u, 1384731408u, 1382010429u, 1379304090u,
    1376597676u, 1373876868u, 1371170401u, 1368496593u};

/*
 * Octant angle for the quaternion path: the angle of (den, num), 0 <= num <= den, 0 < den
 * < 2^32, in BAM32 units [0, 2^29], and (mag not NULL) its length in the input's units
 * (for lengths below 2^32), with 32-bit products only and no division:
 * - den to [2^30, 2^31) (num alike; den >= 2^31 drops num's lowest bit);
 * - k = round(128 t), t = num / den, from the seed R (|128 t - k| <= 0.504 + t / 4), the
 *   table angle atan(k / 128), and the pseudo-rotation by (128, -k): y = 128 num - k den
 *   (exact, |y| < 0.76 den) and x = den + k num / 128 (the floor of k (num / 64) / 2: less
 *   than 64 units low, a relative 6e-8);
 * - the residual atan(r) = r, r = y / (128 x) = (t - k / 128) / (1 + t k / 128), |r| <=
 *   0.00417 (the dropped r^3 / 3 is at most 2.4e-8 rad): 1 / (2 pi x) = T (1 + eps + s)
 *   as in qrc_tab, one first-order Newton term (the dropped eps^2 <= 3.8e-6 is at most
 *   1.6e-8 rad, of the other sign), |y| T in 16-bit parts; within 2.6e-8 rad with the
 *   roundings (measured 2.48e-8 over 1.2e8 vectors and a scan of the worst residuals);
 * - the length x 128 / |(128, k)| (1 + r^2 / 2) (the r^4 term is a relative 4e-11), in
 *   16-bit parts, back in the input's units (rounded): within 70 units of the normalised
 *   x (relative 7e-8), i.e. within 160 units of the input's for lengths in [2^30, 2^32)
 *   (measured: relative 3.4e-8, 106 units).
 */
CARDAN_FIXED_NOINLINE static uint32_t quat_octant(uint32_t num, uint32_t den, uint32_t *mag)
{
    unsigned up = 0u;   /* left shift applied */
    unsigned down = 0u; /* right shift applied */
#if CARDAN_FIXED_CLZ && !CARDAN_FIXED_BRANCHY
    {
        /* hosts: the same shifts as the branches below, without mispredicted branches (den >
         * 0); on Arm the branches count fewer instructions for most inputs */
        const unsigned lz = (unsigned)__builtin_clz(den);
        up = lz > 1u ? lz - 1u : 0u;
        down = lz == 0u ? 1u : 0u;
        den = (den << up) >> down;
        num = (num << up) >> down;
    }
#else
    if (den >= 0x80000000u) {
        den >>= 1;
        num >>= 1;
        down = 1u;
    } else if (den < 0x40000000u) {
        if (den < 0x20000000u) {
            if (den < (1u << 14)) {
                den <<= 16;
                num <<= 16;
                up += 16u;
            }
            if (den < (1u << 22)) {
                den <<= 8;
                num <<= 8;
                up += 8u;
            }
            if (den < (1u << 26)) {
                den <<= 4;
                num <<= 4;
                up += 4u;
            }
            if (den < (1u << 28)) {
                den <<= 2;
                num <<= 2;
                up += 2u;
            }
            if (den < (1u << 29)) {
                den <<= 1;
                num <<= 1;
                up += 1u;
            }
        }
        den <<= 1;
        num <<= 1;
        up += 1u;
    }
#endif
    /* den in [2^30, 2^31), num <= den; (num / 2^15) R < 2^31.01 */
    /* k <= 128: for each seed index the largest num >> 15 (num = den) gives at most 128
     * (test_fixed checks all 256 indices) */
    const uint32_t k = ((((num >> 15) * recip_tab[(den >> 22) & 0xFFu]) >> 23) + 1u) >> 1;
    const int32_t y = bam_from_u32((num << 7) - k * den);
    const uint32_t x = den + ((k * (num >> 6)) >> 1); /* [2^30, 2^32) */
    const unsigned xs = x >= 0x80000000u ? 1u : 0u;
    const uint32_t xn = x >> xs; /* [2^30, 2^31) */
    const uint32_t i = (xn >> 22) & 0xFFu;
    const uint32_t rs = recip_tab[i];
    const uint32_t tw = qrc_tab[i];
    /* e = 2^30 (eps + s), |e| < 2^21.1: X R / 2^16 in 16-bit parts (below 1 unit) */
    const int32_t e = bam_from_u32((0x40000000u - 0x8000u + (tw & 0xFFFFu)) - (xn >> 16) * rs -
                                   (((xn & 0xFFFFu) * rs) >> 16));
    /* |r| in 2^-34 turn = |y| T (1 + e / 2^30) / 2^(21 + xs): p = |y| T / 2^16 < 2^30 */
    const uint32_t t = tw >> 16;
    const uint32_t ya = y < 0 ? (uint32_t)0 - (uint32_t)y : (uint32_t)y;
    const uint32_t p = (ya >> 16) * t + (((ya & 0xFFFFu) * t) >> 16);
    const int32_t corr = asr32((int32_t)(p >> 12) * asr32(e, 9), 9);
    const uint32_t qa = (p + (uint32_t)corr + (16u << xs)) >> (5u + xs); /* < 2^24 */
    const uint32_t z = qatan_tab[k] + (y < 0 ? (uint32_t)0 - qa : qa);
    const uint32_t a0 = (z + 2u) >> 2;
    const uint32_t a = a0 > 0x20000000u ? 0x20000000u : a0; /* defensive: never above pi/4 */
    if (mag != NULL) {
        /* m0 = X g / 2^31 (X = xn, g = qlen_tab[k]) in 16-bit parts (within 3 units), then
         * times 1 + r^2 / 2: u = qa^2 / 2^18, r^2 / 2 = u 2 pi^2 / 2^50, 5053 = 2^8 2 pi^2 */
        const uint32_t g = qlen_tab[k];
        const uint32_t gh = g >> 16;
        const uint32_t xh = xn >> 16;
        const uint32_t m0 =
            2u * xh * gh + ((xh * (g & 0xFFFFu) + (xn & 0xFFFFu) * gh) >> 15); /* < 2^31 */
        const uint32_t u = (qa >> 9) * (qa >> 9);
        const uint32_t m = m0 + (((((m0 >> 16) * (u >> 15)) >> 12) * 5053u) >> 15);
        /* the length is m 2^(xs + down - up) */
        const unsigned ls = xs + down;
#if CARDAN_FIXED_BRANCHY
        if (ls >= up) {
            *mag = m << (ls - up);
        } else {
            const unsigned sh = up - ls;
            *mag = (m + (1u << (sh - 1u))) >> sh;
        }
#else
        /* hosts, without a branch: a rounded right shift by r or a left shift by l (one of
         * them 0; (1 << 0) >> 1 = 0 adds nothing) */
        const unsigned gm = 0u - (unsigned)(ls >= up); /* all ones when ls >= up */
        const unsigned l = (ls - up) & gm;
        const unsigned r = (up - ls) & ~gm;
        *mag = ((m + ((1u << r) >> 1)) >> r) << l;
#endif
    }
    return a;
}

uint32_t cardan_fixed_test_deviation(const int32_t t[9], int *small)
{
    *small = deviation_small(t);
    return rotation_deviation(t);
}

uint32_t cardan_fixed_test_octant(uint32_t num, uint32_t den, uint32_t *mag)
{
    /* the kernel's own contract (0 < den, num <= den), which its callers keep, checked for
     * the test hook (outside it the table index could pass 128) */
    if (den == 0u || num > den) {
        *mag = 0u;
        return 0u;
    }
    return quat_octant(num, den, mag);
}

void cardan_fixed_test_tables(const uint32_t **qatan, const uint32_t **qlen, const uint32_t **qrc,
                              const uint16_t **recip)
{
    *qatan = qatan_tab;
    *qlen = qlen_tab;
    *qrc = qrc_tab;
    *recip = recip_tab;
}

/*
 * atan2(y, x) in BAM32 of int32_t components (|y|, |x| < 2^31) and its length in *len
 * (quat_octant; 0 and length 0 for the zero vector).
 */
CARDAN_FIXED_NOINLINE static uint32_t quat_atan(int32_t y, int32_t x, uint32_t *len)
{
    const uint32_t ay = abs32u(y);
    const uint32_t ax = abs32u(x);
    const unsigned sg = (y < 0 ? NEG_Y : 0u) | (x < 0 ? NEG_X : 0u);
    if ((ay | ax) == 0u) {
        *len = 0u;
        return 0u;
    }
#if CARDAN_FIXED_BRANCHY
    if (ay > ax) {
        return octant_out(quat_octant(ax, ay, len), 1, sg);
    }
    return octant_out(quat_octant(ay, ax, len), 0, sg);
#else
    /* a select, not a branch: which component is larger is a coin toss */
    const int sw = ay > ax;
    return octant_out(quat_octant(sw ? ax : ay, sw ? ay : ax, len), sw, sg);
#endif
}

/*
 * Angles from v = (w', x'_i, x'_j, e x'_k), the Eulerian form of the
 * quaternion (see cardan_angles_from_quat_q14) with e x'_k in place of
 * x'_k, every |v[m]| below 2^31 and not all zero: h+ = atan2(x'_i, w') and
 * h- = atan2(e x'_k, x'_j) with the lengths H1 = |(w', x'_i)|, H2 = |(x'_j,
 * x'_k)| of the two vectors, theta' = 2 atan2(H2, H1) in [0, pi], phi = h+
 * + h-, psi' = h+ - h- (modulo 2 pi, exact in BAM32); Cardanian: theta =
 * theta' - pi/2, psi = -e psi'.  The nearest lock is theta' = 0 for H2 <= H1
 * (combination 2 h+ = phi' + psi'), else theta' = pi (2 h- = phi' - psi').
 * Negating every component adds pi to h+ and h- (exactly): the same angles
 * for q and -q.  All three atan2 are quat_octant's (the matrix path keeps
 * atan_octant and its relatives).
 */
CARDAN_FIXED_QINLINE static void quat_angles(const cardan_seq_info *si, const int32_t v[4],
                                             cardan_angles_q *out, cardan_angles_q *alt)
{
    uint32_t len1;
    uint32_t len2;
    const uint32_t hp = quat_atan(v[1], v[0], &len1);
    const uint32_t hm = quat_atan(v[3], v[2], &len2);
    /* theta' / 2 = atan2(H2, H1) in [0, pi/2], BAM32 [0, 2^30] (H1, H2 not both 0) */
    int upper = len2 > len1;
#if CARDAN_FIXED_BRANCHY
    const uint32_t half =
        upper ? 0x40000000u - quat_octant(len1, len2, NULL) : quat_octant(len2, len1, NULL);
#else
    /* selects (upper is a coin toss): um all ones when upper, (x ^ um) - um = upper ? -x : x */
    const uint32_t um = 0u - (uint32_t)upper;
    const uint32_t ho = quat_octant(upper ? len1 : len2, upper ? len2 : len1, NULL);
    const uint32_t half = ((ho ^ um) - um) + (um & 0x40000000u);
#endif
#if CARDAN_FIXED_BRANCHY
    const uint32_t gap = upper ? len2 - len1 : len1 - len2;
#else
    const uint32_t gap = ((len1 - len2) ^ um) - um;
#endif
    if (gap <= QUAT_TIE_BAND) {
        /* near theta' = pi/2 the rounded lengths may be in either order: the exact squares
         * decide (each below 2^62), a tie giving the lower lock as in the matrix path */
        const uint64_t s1 =
            (uint64_t)abs32u(v[0]) * abs32u(v[0]) + (uint64_t)abs32u(v[1]) * abs32u(v[1]);
        const uint64_t s2 =
            (uint64_t)abs32u(v[2]) * abs32u(v[2]) + (uint64_t)abs32u(v[3]) * abs32u(v[3]);
        upper = s2 > s1;
    }
    const uint32_t tp = half << 1; /* theta' in [0, 2^31] */
    uint32_t phi = hp + hm;
    uint32_t psi = hp - hm;
    const uint32_t combo = (upper ? hm : hp) << 1;
    uint32_t theta = tp;
    int sum = !upper;
    if (!si->euler) {
        const int odd = si->parity < 0;
        theta = tp - 0x40000000u;
        psi = odd ? psi : (uint32_t)(0u - psi);
        /* phi' + psi' = phi - e psi, phi' - psi' = phi + e psi */
        sum = upper != odd;
    }
    cardan_lock lock = CARDAN_LOCK_NONE;
    if (tp - (QUAT_LOCK_BAM + 1u) >= 0x80000000u - 2u * QUAT_LOCK_BAM - 1u) {
        /* tp <= QUAT_LOCK_BAM or tp >= 2^31 - QUAT_LOCK_BAM (tp <= 2^31) */
        lock = sum ? CARDAN_LOCK_SUM : CARDAN_LOCK_DIFF;
        psi = 0u;
        phi = combo;
    }
    put_angles_q(si->euler, phi, theta, psi, combo, lock, out, alt);
}

cardan_status cardan_angles_from_quat_q14(cardan_seq seq, const int16_t q[4], cardan_angles_q *out,
                                          cardan_angles_q *alt)
{
    if (!seq_ok(seq) || q == NULL || out == NULL) {
        return CARDAN_ERR_ARG;
    }
    const cardan_seq_info *si = &cardan_seq_table[seq];
    const int32_t w = q[0];
    const int32_t xi = q[1 + si->p[0]];
    const int32_t xj = q[1 + si->p[1]];
    const int32_t exk = si->parity < 0 ? -(int32_t)q[1 + si->p[2]] : q[1 + si->p[2]];
    int32_t v[4];
    if (si->euler) {
        v[0] = w;
        v[1] = xi;
        v[2] = xj;
        v[3] = exk;
    } else {
        /* q (1 + e_j), |v| <= 2^16 */
        v[0] = w - xj;
        v[1] = xi - exk;
        v[2] = xj + w;
        v[3] = exk + xi;
    }
    /* exact left shifts, the largest magnitude to [2^30, 2^31): |v| < 2^16 (Eulerian: <= 2^15)
     * to at most 2^30 first, then one or two bits more for a unit quaternion (largest magnitude
     * at least 2^13), more for smaller ones */
    const unsigned base = si->euler ? 15u : 14u;
    const uint32_t mx = (abs32u(v[0]) | abs32u(v[1]) | abs32u(v[2]) | abs32u(v[3])) << base;
    unsigned sh = base;
#if CARDAN_FIXED_CLZ && !CARDAN_FIXED_BRANCHY
    /* hosts: one CLZ, no branch on the magnitude (mx < 2^31) */
    if (mx == 0u) {
        return CARDAN_ERR_DEGENERATE;
    }
    sh += norm_shift31(mx);
#else
    if (mx < 0x40000000u) {
        if (mx >= 0x20000000u) {
            sh += 1u;
        } else if (mx >= 0x10000000u) {
            sh += 2u;
        } else if (mx == 0u) {
            return CARDAN_ERR_DEGENERATE;
        } else {
            sh += norm_shift31(mx);
        }
    }
#endif
    v[0] = bam_from_u32((uint32_t)v[0] << sh);
    v[1] = bam_from_u32((uint32_t)v[1] << sh);
    v[2] = bam_from_u32((uint32_t)v[2] << sh);
    v[3] = bam_from_u32((uint32_t)v[3] << sh);
    quat_angles(si, v, out, alt);
    return CARDAN_OK;
}

/*
 * The Q30 entry's Eulerian form when some |component| is at least 2^30 (components of
 * exactly +-1, or not a unit quaternion): out of line, so that the usual path runs straight.
 */
CARDAN_FIXED_NOINLINE static void quat_q30_wide(const cardan_seq_info *si, int32_t w, int32_t xi,
                                                int32_t xj, int32_t xk, int32_t r[4])
{
    /* in 64 bits, |v| <= 2^32: the same left shift when |v| < 2^31, else a right shift by
     * one or two bits, which truncates every magnitude alike (q and -q stay symmetric) */
    const int64_t ek = si->parity < 0 ? -(int64_t)xk : xk;
    int64_t v[4];
    if (si->euler) {
        v[0] = w;
        v[1] = xi;
        v[2] = xj;
        v[3] = ek;
    } else {
        v[0] = (int64_t)w - xj;
        v[1] = (int64_t)xi - ek;
        v[2] = (int64_t)xj + w;
        v[3] = ek + xi;
    }
    const uint64_t mx = abs64(v[0]) | abs64(v[1]) | abs64(v[2]) | abs64(v[3]);
    const unsigned bl = bitlen64(mx); /* >= 31: some |component| is at least 2^30 */
    for (unsigned m = 0; m < 4u; m++) {
        const uint64_t u = abs64(v[m]);
        const int32_t a = (int32_t)(bl > 31u ? u >> (bl - 31u) : u << (31u - bl));
        r[m] = v[m] < 0 ? -a : a;
    }
}

/* cardan_angles_from_quat_q30 for one sequence (arguments checked). */
CARDAN_FIXED_NOINLINE static cardan_status quat_q30(const cardan_seq_info *si, const int32_t q[4],
                                                    cardan_angles_q *out, cardan_angles_q *alt)
{
    const int32_t w = q[0];
    const int32_t xi = q[1 + si->p[0]];
    const int32_t xj = q[1 + si->p[1]];
    const int32_t xk = q[1 + si->p[2]];
    int32_t r[4];
    if ((abs32u(w) | abs32u(xi) | abs32u(xj) | abs32u(xk)) < 0x40000000u) {
        /* every |component| below 2^30 (unit quaternions but for components of exactly +-1):
         * the sums fit in int32_t, |v| < 2^31, and the largest magnitude goes to [2^30, 2^31)
         * by an exact left shift as for Q14 */
        const int32_t exk = si->parity < 0 ? -xk : xk;
        if (si->euler) {
            r[0] = w;
            r[1] = xi;
            r[2] = xj;
            r[3] = exk;
        } else {
            r[0] = w - xj;
            r[1] = xi - exk;
            r[2] = xj + w;
            r[3] = exk + xi;
        }
        const uint32_t mx = abs32u(r[0]) | abs32u(r[1]) | abs32u(r[2]) | abs32u(r[3]);
        unsigned sh = 0u;
#if CARDAN_FIXED_CLZ && !CARDAN_FIXED_BRANCHY
        /* hosts: one CLZ, no branch on the magnitude (mx < 2^31) */
        if (mx == 0u) {
            return CARDAN_ERR_DEGENERATE;
        }
        sh = norm_shift31(mx);
#else
        if (mx < 0x40000000u) {
            if (mx >= 0x20000000u) {
                sh = 1u;
            } else if (mx >= 0x10000000u) {
                sh = 2u;
            } else if (mx == 0u) {
                return CARDAN_ERR_DEGENERATE;
            } else {
                sh = norm_shift31(mx);
            }
        }
#endif
        r[0] = bam_from_u32((uint32_t)r[0] << sh);
        r[1] = bam_from_u32((uint32_t)r[1] << sh);
        r[2] = bam_from_u32((uint32_t)r[2] << sh);
        r[3] = bam_from_u32((uint32_t)r[3] << sh);
    } else {
        quat_q30_wide(si, w, xi, xj, xk, r);
    }
    quat_angles(si, r, out, alt);
    return CARDAN_OK;
}

cardan_status cardan_angles_from_quat_q30(cardan_seq seq, const int32_t q[4], cardan_angles_q *out,
                                          cardan_angles_q *alt)
{
    if (!seq_ok(seq) || q == NULL || out == NULL) {
        return CARDAN_ERR_ARG;
    }
    return quat_q30(&cardan_seq_table[seq], q, out, alt);
}

/* ---- joints from matrices ---- */

cardan_status cardan_joint_matrix_q30(const int32_t t_pg[9], const int32_t t_dg[9], int32_t t_dp[9])
{
    if (t_dp == NULL) {
        return CARDAN_ERR_ARG;
    }
    int32_t bp[9];
    int32_t bd[9];
    const int32_t *p = NULL;
    const int32_t *d = NULL;
    cardan_status st = prepare_matrix(t_pg, bp, &p);
    if (st != CARDAN_OK) {
        return st;
    }
    st = prepare_matrix(t_dg, bd, &d);
    if (st != CARDAN_OK) {
        return st;
    }
    /* element (r, c) = row r of D . row c of P */
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) {
            t_dp[3 * r + c] = (int32_t)rshr64(dot3(d + 3 * r, p + 3 * c), 30);
        }
    }
    return CARDAN_OK;
}

cardan_status cardan_joint_angles_q30(cardan_seq seq, const int32_t t_pg[9], const int32_t t_dg[9],
                                      cardan_angles_q *out, cardan_angles_q *alt)
{
    if (!seq_ok(seq) || out == NULL) {
        return CARDAN_ERR_ARG;
    }
    int32_t j[9];
    const cardan_status st = cardan_joint_matrix_q30(t_pg, t_dg, j);
    if (st != CARDAN_OK) {
        return st;
    }
    return cardan_angles_from_matrix_q30(seq, j, out, alt);
}

/* ---- tracker ---- */

/* Limit of the unwrapped angles (2^30 turns); beyond it the tracker restarts. */
#define TRACK_LIMIT ((int64_t)1 << 62)

cardan_status cardan_tracker_init_q(cardan_tracker_q *tr, cardan_seq seq)
{
    if (tr == NULL || !seq_ok(seq)) {
        return CARDAN_ERR_ARG;
    }
    tr->seq = seq;
    tr->started = 0;
    tr->phi = 0;
    tr->theta = 0;
    tr->psi = 0;
    return CARDAN_OK;
}

void cardan_tracker_reset_q(cardan_tracker_q *tr)
{
    if (tr != NULL) {
        tr->started = 0;
    }
}

cardan_status cardan_tracker_rebase_q(cardan_tracker_q *tr)
{
    if (tr == NULL) {
        return CARDAN_ERR_ARG;
    }
    if (tr->started) {
        /* the same angles modulo 2^32 (exact), -pi as +pi */
        int64_t *const v[3] = {&tr->phi, &tr->theta, &tr->psi};
        for (int i = 0; i < 3; i++) {
            const int64_t w = bam_from_u32((uint32_t)(uint64_t)*v[i]);
            *v[i] = w == INT32_MIN ? (int64_t)1 << 31 : w;
        }
    }
    return CARDAN_OK;
}

/* The value congruent to the BAM32 angle a (modulo 2^32) nearest ref (ties: below ref). */
static int64_t unwrap_near(uint32_t a, int64_t ref)
{
    const uint32_t low = (uint32_t)(uint64_t)ref;
    return ref + bam_from_u32((uint32_t)(a - low));
}

static uint64_t sq32(int64_t d)
{
    const uint64_t a = abs64(d); /* |d| <= 2^31 */
    return a * a;
}

static void track(cardan_tracker_q *tr, const cardan_angles_q *a, cardan_angles_q64 *out)
{
    const cardan_seq_info *si = &cardan_seq_table[tr->seq];
    const uint32_t phi = (uint32_t)a->phi;
    const uint32_t theta = (uint32_t)a->theta;
    const uint32_t psi = (uint32_t)a->psi;
    if (tr->started &&
        (abs64(tr->phi) >= (uint64_t)TRACK_LIMIT || abs64(tr->theta) >= (uint64_t)TRACK_LIMIT ||
         abs64(tr->psi) >= (uint64_t)TRACK_LIMIT)) {
        tr->started = 0;
    }
    if (!tr->started) {
        out->phi = a->phi;
        out->theta = a->theta;
        out->psi = a->psi;
        out->alt = 0;
    } else if (a->lock != CARDAN_LOCK_NONE) {
        /* only theta and the combination are known: keep psi, the rest to phi */
        const uint32_t p = (uint32_t)(uint64_t)tr->psi;
        const uint32_t rest = a->lock == CARDAN_LOCK_SUM ? (uint32_t)((uint32_t)a->combo - p)
                                                         : (uint32_t)((uint32_t)a->combo + p);
        out->theta = unwrap_near(theta, tr->theta);
        out->psi = tr->psi;
        out->phi = unwrap_near(rest, tr->phi);
        out->alt = 0;
    } else {
        const uint32_t bphi = (uint32_t)(phi + 0x80000000u);
        const uint32_t bpsi = (uint32_t)(psi + 0x80000000u);
        const uint32_t bth = si->euler ? (uint32_t)(0u - theta) : (uint32_t)(0x80000000u - theta);
        const int64_t a0 = unwrap_near(phi, tr->phi);
        const int64_t a1 = unwrap_near(theta, tr->theta);
        const int64_t a2 = unwrap_near(psi, tr->psi);
        const int64_t b0 = unwrap_near(bphi, tr->phi);
        const int64_t b1 = unwrap_near(bth, tr->theta);
        const int64_t b2 = unwrap_near(bpsi, tr->psi);
        /* each square <= 2^62: the sums fit in uint64_t */
        const uint64_t da = sq32(a0 - tr->phi) + sq32(a1 - tr->theta) + sq32(a2 - tr->psi);
        const uint64_t db = sq32(b0 - tr->phi) + sq32(b1 - tr->theta) + sq32(b2 - tr->psi);
        const int use_b = db < da;
        out->phi = use_b ? b0 : a0;
        out->theta = use_b ? b1 : a1;
        out->psi = use_b ? b2 : a2;
        out->alt = (uint8_t)use_b;
    }
    out->combo = a->combo;
    out->lock = a->lock;
    tr->phi = out->phi;
    tr->theta = out->theta;
    tr->psi = out->psi;
    tr->started = 1;
}

cardan_status cardan_tracker_update_q(cardan_tracker_q *tr, const int32_t t[9],
                                      cardan_angles_q64 *out)
{
    if (tr == NULL || out == NULL || !seq_ok(tr->seq)) {
        return CARDAN_ERR_ARG;
    }
    cardan_angles_q canon;
    const cardan_status st = cardan_angles_from_matrix_q30(tr->seq, t, &canon, NULL);
    if (st != CARDAN_OK) {
        return st;
    }
    track(tr, &canon, out);
    return CARDAN_OK;
}

cardan_status cardan_tracker_update_angles_q(cardan_tracker_q *tr, const cardan_angles_q *canon,
                                             cardan_angles_q64 *out)
{
    if (tr == NULL || out == NULL || canon == NULL || !seq_ok(tr->seq)) {
        return CARDAN_ERR_ARG;
    }
    if (canon->lock != CARDAN_LOCK_NONE && canon->lock != CARDAN_LOCK_SUM &&
        canon->lock != CARDAN_LOCK_DIFF) {
        return CARDAN_ERR_ARG;
    }
    track(tr, canon, out);
    return CARDAN_OK;
}

/* ---- conversions ---- */

int16_t cardan_bam_to_cdeg(int32_t bam)
{
    /* 36000 / 2^32 = 1125 / 2^27; |bam * 1125| < 2^42 */
    const int64_t p = (int64_t)bam * 1125;
    const uint64_t r = (abs64(p) + ((uint64_t)1 << 26)) >> 27; /* <= 18000 */
    int32_t v = p < 0 ? -(int32_t)r : (int32_t)r;
    if (v == -18000) {
        v = 18000;
    }
    return (int16_t)v;
}

int32_t cardan_bam64_to_cdeg32(int64_t bam)
{
    const uint64_t a = abs64(bam);
    if (a >= ((uint64_t)1 << 48)) {
        return bam < 0 ? INT32_MIN : INT32_MAX;
    }
    const uint64_t r = (a * 1125u + ((uint64_t)1 << 26)) >> 27; /* < 2^32 */
    if (bam < 0) {
        return r > 0x80000000u ? INT32_MIN : (int32_t)(0 - (int64_t)r);
    }
    return r > 0x7FFFFFFFu ? INT32_MAX : (int32_t)r;
}

int32_t cardan_bam_from_cdeg(int16_t cdeg)
{
    /* bam = cdeg * 2^32 / 36000 = cdeg * 2^27 / 1125; 1125 is odd, so no ties */
    const uint64_t p = abs64(cdeg) << 27;
    const uint64_t q = (p + 562u) / 1125u;
    const uint32_t u = (uint32_t)q;
    return bam_from_u32(cdeg < 0 ? (uint32_t)(0u - u) : u);
}

int16_t cardan_bam_to_bam16(int32_t bam)
{
    const uint32_t u = (uint32_t)((uint32_t)bam + 0x8000u) >> 16;
    return (int16_t)(u <= 0x7FFFu ? (int32_t)u : (int32_t)u - 65536);
}

cardan_status cardan_quat_q14_from_q30(const int32_t q30[4], int16_t q14[4])
{
    if (q30 == NULL || q14 == NULL) {
        return CARDAN_ERR_ARG;
    }
    for (int i = 0; i < 4; i++) {
        const uint64_t a = (abs64(q30[i]) + 0x8000u) >> 16;
        int32_t v;
        if (q30[i] < 0) {
            v = a > 32768u ? -32768 : -(int32_t)a;
        } else {
            v = a > 32767u ? 32767 : (int32_t)a;
        }
        q14[i] = (int16_t)v;
    }
    return CARDAN_OK;
}
