/* SPDX-License-Identifier: MIT */
/**
 * @file cardan_impl.inc
 * @brief The one implementation of cardan.h, instantiated for double and float.
 *
 * Included by cardan_double.c and cardan_float.c after they define:
 *   R          the real type (double or float)
 *   FN(name)   the public name (name, or name##_f)
 *   ANGLES     cardan_angles or cardan_angles_f
 *   TRACKER    cardan_tracker or cardan_tracker_f
 *   K(x)       a literal of type R (x, or x##f)
 *   SQRT, SIN, COS   the libm functions of that type
 *   EPS        the unit roundoff of R (2^-53 or 2^-24)
 *   LOCK_THR, ROT_TOL, MARKER_SIN_MIN   the thresholds of cardan.h
 *   QUAT_N_MIN, QUAT_N_MAX  the range of |q|^2 that cardan_angles_from_quat
 *              takes as it is (squares far from underflow and overflow)
 *   ABS        fabs or fabsf
 *   COPYSIGN   copysign or copysignf (a builtin: bit operations, no call)
 *   SINT       the signed integer type of R's width (the SIMD lane masks)
 *   SIMD_LANES the number of R in a vector (4 floats or 2 doubles: 16 bytes;
 *              4 doubles or 8 floats: 32 bytes, AVX2); the vector kernel is used with
 *              GCC/Clang on SSE2 or NEON targets unless CARDAN_NO_SIMD is
 *              defined, else one scalar lane
 *   R_BYTES    sizeof(R), for the preprocessor
 *   CARDAN_AVX2_DISPATCH (double, x86-64) the entry cardan_angles_from_matrix
 *              runs cardan_angles_from_matrix_avx2 on CPUs with AVX2, else this
 *              object's cardan_angles_from_matrix_sse2 (the same for the
 *              quaternion and the many-matrix entries)
 *   CARDAN_AVX2_MATRICES (float, x86-64) the same for cardan_angles_from_matrices_f
 *              alone (FN(cardan_angles_from_matrices_avx2) / _sse2)
 *   CARDAN_MATRICES_ONLY, CARDAN_MATRICES_ONE  an object with only the
 *              many-matrix entry, whose leftover matrices go to the per-call
 *              function CARDAN_MATRICES_ONE of another object (cardan_float_avx2.c)
 *   ATAN_POLY(X)  the coefficients of P, X(c) each, highest degree first:
 *              atan(u) = u + u^3 P(u^2) for |u| <= tan(pi/8)
 */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "cardan_internal.h"

/* The hot path (check and extraction) is inlined into each entry point. */
#if defined(__GNUC__) || defined(__clang__)
#define HOT_INLINE inline __attribute__((always_inline))
#else
#define HOT_INLINE inline
#endif

/*
 * pi, pi/2 and 2 pi as a head (rounded to R) and a tail (the rest, rounded to
 * R).  The tails are computed from the double head and tail at compile time.
 */
#define PI_D_HI  0x1.921fb54442d18p+1
#define PI_D_LO  0x1.1a62633145c07p-53
#define PI_HI    ((R)PI_D_HI)
#define PI_LO    ((R)((PI_D_HI - (double)PI_HI) + PI_D_LO))
#define PI2_HI   ((R)(0.5 * PI_D_HI))
#define PI2_LO   ((R)(0.5 * ((PI_D_HI - (double)(R)PI_D_HI) + PI_D_LO)))
#define TWOPI_HI ((R)(2.0 * PI_D_HI))
#define TWOPI_LO ((R)(2.0 * ((PI_D_HI - (double)(R)PI_D_HI) + PI_D_LO)))

/* |a| with the sign of b (b = -0 counts as negative); a >= 0. */
static HOT_INLINE R copysign_r(R a, R b)
{
    return COPYSIGN(a, b);
}

/* The tail of pi rounded to R, from the double head and tail. */
#define PI_D_TAIL (PI_D_HI - (double)(R)PI_D_HI + PI_D_LO)

/*
 * The project's atan2, for finite y, x: num = min(|x|, |y|), den =
 * max(|x|, |y|); when num/den > tan(pi/8), atan(num/den) = pi/4 + atan(u)
 * with u = (num - den)/(num + den), else u = num/den: |u| <= tan(pi/8), one
 * division.  atan(u) = u + u^3 P(u^2) with P Chebyshev-interpolated in long
 * double (double: degree 10 in u^2, truncation 2.8e-18 rad; float: degree 3,
 * 2.9e-8 rad: below half an ulp of the results that matter).  The quadrant,
 * r = Q + S (b pi/4 + atan(u)) with Q in {0, pi/2, pi}, S = +-1, b in {0, 1},
 * is summed as head (the R-rounded parts of Q and pi/4) + tail (their tails,
 * then atan(u)) from a head+tail pi, so the result is within about 1 ulp
 * (host_tests/test_cardan.c measures it through the angles).  Results in
 * (-pi, pi] (-pi as +pi), never -0; atan2(0, 0) = 0.  Two evaluations of the
 * same formulas: on SIMD hosts four lanes without branches, P by Estrin's
 * scheme (short latency); on targets without SIMD one lane with selects, P by
 * Horner (fewest instructions).
 */
#define PI4_HI ((R)(0.25 * PI_D_HI))
#define PI4_LO ((R)(0.25 * PI_D_TAIL))

/*
 * The SIMD kernel works on a 16-byte GNU vector of R (4 floats or 2 doubles:
 * one SSE2/NEON register; 32 bytes, one AVX register, in the AVX2 objects);
 * masks are all-ones/all-zeros integers of R's width.
 * Without SIMD (or with CARDAN_NO_SIMD) the vector is one scalar.
 */
#if !defined(CARDAN_NO_SIMD) && (defined(__GNUC__) || defined(__clang__)) &&                       \
    (defined(__SSE2__) || defined(__ARM_NEON))
/* SIMD: a 16-byte vector (32 bytes with AVX); conditions are all-ones/all-zeros lane masks. */
typedef R vecr __attribute__((vector_size(SIMD_LANES * R_BYTES)));
typedef SINT vecm __attribute__((vector_size(SIMD_LANES * R_BYTES)));
#define V_N          SIMD_LANES
#define V_LANE(v, i) ((v)[i])
#if SIMD_LANES == 8
#define V_MAKE(f)                                                                                  \
    {                                                                                              \
        f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7)                                             \
    }
#elif SIMD_LANES == 4
#define V_MAKE(f)                                                                                  \
    {                                                                                              \
        f(0), f(1), f(2), f(3)                                                                     \
    }
#else
#define V_MAKE(f)                                                                                  \
    {                                                                                              \
        f(0), f(1)                                                                                 \
    }
#endif
#define V_SIGNBITS     ((vecm)V_C(-0.0))
#define V_ABS(x)       ((vecr)((vecm)(x) & ~V_SIGNBITS))
#define V_SEL(m, a, b) ((vecr)(((vecm)(a) & (m)) | ((vecm)(b) & ~(m))))
#define V_IF(m, a)     ((vecr)((vecm)(a) & (m)))              /* a where m, else 0 */
#define V_NEG_IF(m, a) ((vecr)((vecm)(a) ^ ((m)&V_SIGNBITS))) /* -a where m */
#define V_XOR(m1, m2)  ((m1) ^ (m2))
#define V_OR(a, b)     ((vecr)((vecm)(a) | (vecm)(b)))
#define V_ANDNOT(m, n) (~(m) & (n)) /* n and not m */
#define V_INIT(c)      V_INIT_(c)
#if SIMD_LANES == 8
#define V_INIT_(c)                                                                                 \
    {                                                                                              \
        (R)(c), (R)(c), (R)(c), (R)(c), (R)(c), (R)(c), (R)(c), (R)(c)                             \
    } /* initialiser of a constant vector */
#elif SIMD_LANES == 4
#define V_INIT_(c)                                                                                 \
    {                                                                                              \
        (R)(c), (R)(c), (R)(c), (R)(c)                                                             \
    }
#else
#define V_INIT_(c)                                                                                 \
    {                                                                                              \
        (R)(c), (R)(c)                                                                             \
    }
#endif
#define V_C(c) ((vecr)V_INIT(c)) /* a constant vector */
/* GCC builds every lane-uniform constant vector from a scalar load and a
 * shuffle; read through a pointer it cannot follow, the kernel's constants
 * become memory operands instead (one instruction less each). */
#define V_OPAQUE(p) __asm__("" : "+r"(p))
/* x86: min/max (no compare-and-select needed), square root and the mask's
 * sign bits by the instructions of the vector's shape */
#if defined(__AVX__) && SIMD_LANES * R_BYTES == 32 && R_BYTES == 8
#include <immintrin.h>
#define V_MT          __m256d
#define V_MIN_I       _mm256_min_pd
#define V_MAX_I       _mm256_max_pd
#define V_SQRT_I      _mm256_sqrt_pd
#define V_MASKBITS(m) _mm256_movemask_pd((__m256d)(m))
#elif defined(__AVX__) && SIMD_LANES * R_BYTES == 32
#include <immintrin.h>
#define V_MT          __m256
#define V_MIN_I       _mm256_min_ps
#define V_MAX_I       _mm256_max_ps
#define V_SQRT_I      _mm256_sqrt_ps
#define V_MASKBITS(m) _mm256_movemask_ps((__m256)(m))
#elif defined(__SSE2__) && SIMD_LANES == 4
#include <emmintrin.h>
#define V_MT          __m128
#define V_MIN_I       _mm_min_ps
#define V_MAX_I       _mm_max_ps
#define V_SQRT_I      _mm_sqrt_ps
#define V_MASKBITS(m) _mm_movemask_ps((__m128)(m))
#elif defined(__SSE2__)
#include <emmintrin.h>
#define V_MT          __m128d
#define V_MIN_I       _mm_min_pd
#define V_MAX_I       _mm_max_pd
#define V_SQRT_I      _mm_sqrt_pd
#define V_MASKBITS(m) _mm_movemask_pd((__m128d)(m))
#endif
/* V_ALL2(m), V_ALL3(m): lanes 0, 1 (and 2) of the mask m all set */
#if defined(V_MASKBITS)
#define V_ALL2(m) ((V_MASKBITS(m) & 3) == 3)
#define V_ALL3(m) ((V_MASKBITS(m) & 7) == 7)
#else
#define V_ALL2(m) ((m)[0] && (m)[1])
#define V_ALL3(m) ((m)[0] && (m)[1] && (m)[2])
#endif
#if defined(V_MT)
#define V_MIN(a, b) ((vecr)V_MIN_I((V_MT)(a), (V_MT)(b)))
#define V_MAX(a, b) ((vecr)V_MAX_I((V_MT)(a), (V_MT)(b)))
#else
#define V_MIN(a, b) V_SEL((a) < (b), a, b)
#define V_MAX(a, b) V_SEL((a) < (b), b, a)
#endif
#else
/* No SIMD (e.g. Cortex-M): one lane; the scalar kernel below uses plain
 * selects, so only the lane plumbing of atan2_4 and the constant table remain. */
typedef R vecr;
#define V_N          1
#define V_LANE(v, i) (v)
#define V_MAKE(f)    f(0)
#define V_INIT(c)    ((R)(c))
#endif

/* The kernel's constants, one (vector) each, and the coefficients of P. */
enum {
    KC_TAN_PI8,
    KC_TINY,
    KC_PI4_HI,
    KC_PI4_LO,
    KC_HALF,
    KC_ONE,
    KC_PI_HI,
    KC_PI_LO,
    KC_ROT_TOL, /* the rotation check */
    KC_EXACT,
    KC_POLY
};
#define KC_COEF(c)  V_INIT(c),
#define KC_COUNT(c) +1
enum { ATAN_POLY_LEN = 0 ATAN_POLY(KC_COUNT) };
static const vecr kernel_consts[] = {V_INIT(0.41421356237309504880), /* tan(pi/8) */
                                     V_INIT(TINY),
                                     V_INIT(PI4_HI),
                                     V_INIT(PI4_LO),
                                     V_INIT(0.5),
                                     V_INIT(1.0),
                                     V_INIT(PI_HI),
                                     V_INIT(PI_LO),
                                     V_INIT(ROT_TOL),
                                     V_INIT(K(8.0) * EPS),
                                     ATAN_POLY(KC_COEF)};
#undef KC_COEF
#undef KC_COUNT

#if V_N > 1
/* atan2(y, x) lane by lane (see above): SIMD, without branches. */
static HOT_INLINE vecr atan2_v(vecr y, vecr x)
{
    const vecr *kc = kernel_consts;
    V_OPAQUE(kc);
    const vecr ax = V_ABS(x);
    const vecr ay = V_ABS(y);
    const vecm swap_m = ay > ax;
    const vecr num = V_MIN(ax, ay);
    const vecr den = V_MAX(ax, ay);
    const vecm big_m = num > kc[KC_TAN_PI8] * den;
    const vecm xneg_m = x < V_C(0.0);
    /* big: u = (num - den)/(num + den), else num/den, both divided while
     * big is decided (two divisions in flight are cheaper than waiting);
     * den = 0 only with num = 0 (atan2(0, 0) = 0): the smallest normal keeps
     * u = 0 */
    const vecr u_small = num / V_MAX(den, kc[KC_TINY]);
    const vecr u_big = (num - den) / V_MAX(num + den, kc[KC_TINY]);
    const vecr u = V_SEL(big_m, u_big, u_small);
    const vecr v = u * u;
    /* P(v) by Estrin's scheme (pairs c_2i + c_2i+1 v, then pairs of those in
     * v^2, ...): depth log2 of the degree instead of the degree; the table
     * holds the coefficients highest first */
    vecr e[ATAN_POLY_LEN];
    vecr w = v;
#if defined(__GNUC__)
#pragma GCC unroll 16
#endif
    for (int i = 0; i < ATAN_POLY_LEN; i++) {
        e[i] = kc[KC_POLY + ATAN_POLY_LEN - 1 - i];
    }
#if defined(__GNUC__)
#pragma GCC unroll 8
#endif
    for (int len = ATAN_POLY_LEN; len > 1; len = (len + 1) / 2) {
#if defined(__GNUC__)
#pragma GCC unroll 8
#endif
        for (int i = 0; 2 * i + 1 < len; i++) {
            e[i] = e[2 * i] + e[2 * i + 1] * w;
        }
        if (len % 2 != 0) {
            e[len / 2] = e[len - 1];
        }
        w = w * w;
    }
    const vecr p = e[0];
    /* r = Y (Q + S (b pi/4 + atan(u))) with Q = pi/2 if swap, else pi if
     * x < 0, else 0; S = -1 when swap != xneg; Y = -1 when y < 0.  Summed as
     * head (Q and b pi/4 heads) + tail (their tails, then u, then u^3 P), the
     * signs applied to each term (exact), so the chain after P is short */
    const vecm yneg_m = y < V_C(0.0);
    const vecm sa = V_XOR(V_XOR(swap_m, xneg_m), yneg_m); /* sign of the atan terms */
    const vecr qf = V_OR(V_IF(swap_m, kc[KC_HALF]), V_IF(V_ANDNOT(swap_m, xneg_m), kc[KC_ONE]));
    const vecr head =
        V_NEG_IF(yneg_m, qf * kc[KC_PI_HI]) + V_NEG_IF(sa, V_IF(big_m, kc[KC_PI4_HI]));
    const vecr tail_c =
        V_NEG_IF(yneg_m, qf * kc[KC_PI_LO]) + V_NEG_IF(sa, V_IF(big_m, kc[KC_PI4_LO]));
    const vecr tail = (tail_c + V_NEG_IF(sa, u)) + V_NEG_IF(sa, (u * v) * p);
    const vecr r = head + tail;
    /* in [-PI_HI, PI_HI]: -PI_HI (y < 0 just below the negative x axis) as
     * +PI_HI, so the result is in (-pi, pi]; never -0 (r = 0 only for y = 0) */
    return V_NEG_IF(r <= -kc[KC_PI_HI], r);
}

#else
/*
 * atan2(y, x) on one lane (targets without SIMD, e.g. Cortex-M4F, whose
 * instructions are counted, not its latency): the same reduction and the
 * same polynomial by Horner; the quadrant head Q + S b pi/4 (hi and lo) and
 * the sign S of the atan term read from a table indexed by the three
 * decisions, so the result is one head + tail sum and few selects.  den +
 * TINY stands for max(den, TINY): equal for every den above 2^-100 (float;
 * 2^-1000 double), and den = 0 only with num = 0 (u = 0).  In (-pi, pi],
 * never -0; atan2(0, 0) = 0.
 */
/* Q and S b (in units of pi) for idx = big | swap << 1 | (x < 0) << 2 */
#define QUAD_Q(i)  ((i)&2 ? 0.5 : ((i)&4 ? 1.0 : 0.0))
#define QUAD_S(i)  (((i)&2) != 0 ? ((i)&4 ? 1.0 : -1.0) : ((i)&4 ? -1.0 : 1.0))
#define QUAD_SB(i) (QUAD_S(i) * ((i)&1 ? 0.25 : 0.0))
/* hi = Q pi + S b pi rounded; lo = the rest, (Q pi_hi - hi) and then + S b pi_hi both exact
 * (Sterbenz), plus the pi_lo terms */
#define QUAD_HI(i) ((R)(QUAD_Q(i) * PI_D_HI + QUAD_SB(i) * PI_D_HI))
#define QUAD_LO(i)                                                                                 \
    ((R)(((QUAD_Q(i) * PI_D_HI - (double)QUAD_HI(i)) + QUAD_SB(i) * PI_D_HI) +                     \
         (QUAD_Q(i) + QUAD_SB(i)) * PI_D_LO))
#define QUAD_SR(i) ((R)QUAD_S(i))
#define QUAD_ROW(i)                                                                                \
    {                                                                                              \
        QUAD_HI(i), QUAD_LO(i), QUAD_SR(i)                                                         \
    }
/* one row per idx: one address for the three reads */
static const R quad_tab[8][3] = {QUAD_ROW(0), QUAD_ROW(1), QUAD_ROW(2), QUAD_ROW(3),
                                 QUAD_ROW(4), QUAD_ROW(5), QUAD_ROW(6), QUAD_ROW(7)};

static HOT_INLINE R atan2_v(R y, R x)
{
    const R ax = ABS(x);
    const R ay = ABS(y);
    const int swap = ay > ax;
    const R num = swap ? ax : ay;
    const R den = swap ? ay : ax;
    const int big = num > (R)0.41421356237309504880 * den;
    const R u = (big ? num - den : num) / ((big ? num + den : den) + TINY);
    const R v = u * u;
    R p = kernel_consts[KC_POLY];
    for (int i = 1; i < ATAN_POLY_LEN; i++) {
        p = p * v + kernel_consts[KC_POLY + i];
    }
    const unsigned idx = (unsigned)big | ((unsigned)swap << 1) | ((unsigned)(x < K(0.0)) << 2);
    const R *const h = quad_tab[idx];
    const R r = h[0] + (h[1] + h[2] * (u + (u * v) * p));
    /* negated for y < 0 unless it rounded to PI_HI: (-pi, pi], never -0 */
    return (y < K(0.0) && r < PI_HI) ? -r : r;
}
#endif

/* out[l] = atan2(y[l], x[l]) for four lanes (V_N at a time). */
static HOT_INLINE void atan2_4(const R y[4], const R x[4], R out[4])
{
#if defined(__GNUC__)
#pragma GCC unroll 4
#endif
    for (int c = 0; c < 4; c += V_N) {
#define Y_LANE(l) y[c + (l)]
#define X_LANE(l) x[c + (l)]
        const vecr vy = V_MAKE(Y_LANE);
        const vecr vx = V_MAKE(X_LANE);
#undef Y_LANE
#undef X_LANE
        const vecr r = atan2_v(vy, vx);
        for (int l = 0; l < V_N; l++) {
            out[c + l] = V_LANE(r, l);
        }
    }
}

#define LANE_DECL(name, a, b, c, d) const R name[4] = {a, b, c, d}
#define LANE_PTR(name)              (name)

/* Wraps an angle in (-3 pi, 3 pi) into (-pi, pi] ([-M_PI, M_PI] with -M_PI as +M_PI). */
static R wrap_pi(R a)
{
    if (a > PI_HI) {
        a = (a - TWOPI_HI) - TWOPI_LO;
    } else if (a < -PI_HI) {
        a = (a + TWOPI_HI) + TWOPI_LO;
    }
    if (a > PI_HI || a <= -PI_HI) {
        a = PI_HI;
    }
    return a;
}

/* a + pi for a canonical angle, wrapped. */
static R add_pi(R a)
{
    return wrap_pi(a > K(0.0) ? (a - PI_HI) - PI_LO : (a + PI_HI) + PI_LO);
}

#if !defined(CARDAN_MATRICES_ONLY)
/* x moved by a whole number of turns to lie within pi of ref. */
static R unwrap_near(R x, R ref)
{
    const R d = (ref - x) / TWOPI_HI;
    if (!(ABS(d) < K(1e9))) {
        return x;
    }
    const long n = (long)(d + (d >= K(0.0) ? K(0.5) : K(-0.5)));
    const R rn = (R)n;
    return (x + rn * TWOPI_HI) + rn * TWOPI_LO;
}
#endif

static int seq_ok(cardan_seq seq)
{
    return (unsigned)seq < (unsigned)CARDAN_SEQ_COUNT;
}

static int all_finite(const R *v, int n)
{
    for (int i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

static R max_r(R a, R b)
{
    return a > b ? a : b;
}

/*
 * Largest deviation of t from a rotation: row norms, row orthogonality,
 * r1 x r2 = r3 (which also fixes det = +1).  NaN or infinite entries give
 * a NaN or infinite result (the sum below carries them past the max).
 */
static HOT_INLINE R rotation_deviation(const R t[9])
{
    const R d0 = t[0] * t[0] + t[1] * t[1] + t[2] * t[2] - K(1.0);
    const R d1 = t[3] * t[3] + t[4] * t[4] + t[5] * t[5] - K(1.0);
    const R d2 = t[0] * t[3] + t[1] * t[4] + t[2] * t[5];
    const R d3 = t[1] * t[5] - t[2] * t[4] - t[6];
    const R d4 = t[2] * t[3] - t[0] * t[5] - t[7];
    const R d5 = t[0] * t[4] - t[1] * t[3] - t[8];
    const R m =
        max_r(max_r(max_r(ABS(d0), ABS(d1)), max_r(ABS(d2), ABS(d3))), max_r(ABS(d4), ABS(d5)));
    return m + K(0.0) * (d0 + d1 + d2 + d3 + d4 + d5);
}

/*
 * Orthogonal polar factor of t (deviation at most ROT_TOL) into buf, by
 * Newton-Schulz steps X <- X + (I - X X^T) X / 2 (quadratic convergence;
 * at most 5 steps take a deviation of 1e-3 below eps).  Off the hot path.
 */
static void orthonormalize(const R t[9], R dev, R buf[9])
{
    R x[9];
    for (int i = 0; i < 9; i++) {
        x[i] = t[i];
    }
    for (int it = 0; it < 5 && dev > K(2.0) * EPS; it++) {
        /* h = I - X X^T (symmetric), X <- X + h X / 2, written out */
        const R h00 = K(1.0) - (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
        const R h11 = K(1.0) - (x[3] * x[3] + x[4] * x[4] + x[5] * x[5]);
        const R h22 = K(1.0) - (x[6] * x[6] + x[7] * x[7] + x[8] * x[8]);
        const R h01 = K(0.0) - (x[0] * x[3] + x[1] * x[4] + x[2] * x[5]);
        const R h02 = K(0.0) - (x[0] * x[6] + x[1] * x[7] + x[2] * x[8]);
        const R h12 = K(0.0) - (x[3] * x[6] + x[4] * x[7] + x[5] * x[8]);
        R nx[9];
        for (int c = 0; c < 3; c++) {
            nx[c] = x[c] + K(0.5) * (h00 * x[c] + h01 * x[3 + c] + h02 * x[6 + c]);
            nx[3 + c] = x[3 + c] + K(0.5) * (h01 * x[c] + h11 * x[3 + c] + h12 * x[6 + c]);
            nx[6 + c] = x[6 + c] + K(0.5) * (h02 * x[c] + h12 * x[3 + c] + h22 * x[6 + c]);
        }
        for (int i = 0; i < 9; i++) {
            x[i] = nx[i];
        }
        if (dev * dev <= K(0.25) * EPS) {
            /* the step leaves about 1.5 dev^2 <= 0.4 eps: rounding level, no
             * second step and no second check needed */
            break;
        }
        dev = rotation_deviation(x);
    }
    for (int i = 0; i < 9; i++) {
        buf[i] = x[i];
    }
}

/* Classes of an input matrix: a rotation to working precision, a rotation
 * within ROT_TOL (to be orthonormalised), or not a rotation (or not finite). */
enum { ROT_EXACT, ROT_NEAR, ROT_BAD };

#if V_N == 4
/*
 * The same six deviations as rotation_deviation, four lanes at a time: the
 * row norms and the row product as lane sums of (r0 r0, r1 r1, r0 r1)
 * (transposed, added in the scalar order), and r0 x r1 - r2.  A NaN fails
 * every comparison, so it lands in ROT_BAD.
 */
static HOT_INLINE int rotation_class(const R t[9])
{
    vecr r0;
    vecr r1;
    vecr r2s;
    memcpy(&r0, t, sizeof r0);       /* t0 t1 t2 (t3) */
    memcpy(&r1, t + 3, sizeof r1);   /* t3 t4 t5 (t6) */
    memcpy(&r2s, t + 5, sizeof r2s); /* (t5) t6 t7 t8: no read past t[8] */
    const vecr r2 = __builtin_shufflevector(r2s, r2s, 1, 2, 3, 0);
    const vecr p0 = r0 * r0;
    const vecr p1 = r1 * r1;
    const vecr p2 = r0 * r1;
    const vecr lo = __builtin_shufflevector(p0, p1, 0, 4, 1, 5); /* p0x p1x p0y p1y */
    const vecr hi = __builtin_shufflevector(p0, p1, 2, 6, 2, 6); /* p0z p1z */
    const vecr sx = __builtin_shufflevector(lo, p2, 0, 1, 4, 4);
    const vecr sy = __builtin_shufflevector(lo, p2, 2, 3, 5, 5);
    const vecr sz = __builtin_shufflevector(hi, p2, 0, 1, 6, 6);
    const vecr one = {K(1.0), K(1.0), K(0.0), K(0.0)};
    const vecr d012 = V_ABS(((sx + sy) + sz) - one);
    const vecr a_yzx = __builtin_shufflevector(r0, r0, 1, 2, 0, 3);
    const vecr a_zxy = __builtin_shufflevector(r0, r0, 2, 0, 1, 3);
    const vecr b_yzx = __builtin_shufflevector(r1, r1, 1, 2, 0, 3);
    const vecr b_zxy = __builtin_shufflevector(r1, r1, 2, 0, 1, 3);
    const vecr d345 = V_ABS((a_yzx * b_zxy - a_zxy * b_yzx) - r2);
    const vecr *kc = kernel_consts;
    V_OPAQUE(kc);
    const vecm ok = (d012 <= kc[KC_ROT_TOL]) & (d345 <= kc[KC_ROT_TOL]);
    if (!V_ALL3(ok)) {
        return ROT_BAD;
    }
    const vecm ex = V_MAX(d012, d345) <= kc[KC_EXACT];
    return V_ALL3(ex) ? ROT_EXACT : ROT_NEAR;
}
#elif V_N == 2
/*
 * The same six deviations as rotation_deviation, two lanes at a time:
 * (d0, d1) from the columns (t0, t3), (t1, t4), (t2, t5), d2 from their
 * products with the lanes swapped, d5 beside it, (d3, d4) from (t1, t2), (t5, t3),
 * (t2, t0), (t4, t5), (t6, t7); each sum in the scalar order.  A NaN fails
 * every comparison, so it lands in ROT_BAD.
 */
static HOT_INLINE int rotation_class(const R t[9])
{
    const vecr a = {t[0], t[3]};
    const vecr b = {t[1], t[4]};
    const vecr c = {t[2], t[5]};
    const vecr as = {t[3], t[0]};
    const vecr bs = {t[4], t[1]};
    const vecr cs = {t[5], t[2]};
    const vecr one = {K(1.0), K(1.0)};
    const vecr d01 = V_ABS(((a * a + b * b) + c * c) - one);
    /* d2 = t0 t3 + t1 t4 + t2 t5 (lane 0 of the swapped products) and d5 */
    const vecr d2v = (a * as + b * bs) + c * cs;
    const vecr d25r = {d2v[0], (t[0] * t[4] - t[1] * t[3]) - t[8]};
    const vecr d25 = V_ABS(d25r);
    const vecr x1 = {t[1], t[2]};
    const vecr y1 = {t[5], t[3]};
    const vecr x2 = {t[2], t[0]};
    const vecr y2 = {t[4], t[5]};
    const vecr r2 = {t[6], t[7]};
    const vecr d34 = V_ABS((x1 * y1 - x2 * y2) - r2);
    const vecr *kc = kernel_consts;
    V_OPAQUE(kc);
    const vecr tol = kc[KC_ROT_TOL];
    const vecm ok = (d01 <= tol) & (d25 <= tol) & (d34 <= tol);
    if (!V_ALL2(ok)) {
        return ROT_BAD;
    }
    const vecr e8 = kc[KC_EXACT];
    const vecm ex = (d01 <= e8) & (d25 <= e8) & (d34 <= e8);
    return V_ALL2(ex) ? ROT_EXACT : ROT_NEAR;
}
#else
static HOT_INLINE int rotation_class(const R t[9])
{
    const R dev = rotation_deviation(t);
    if (!(dev <= ROT_TOL)) {
        return ROT_BAD;
    }
    return dev <= K(8.0) * EPS ? ROT_EXACT : ROT_NEAR;
}
#endif

/*
 * Checks t (finite, a rotation within ROT_TOL) and returns in *use the matrix
 * to take angles from: t itself when it is orthonormal to working precision
 * (deviation <= 8 eps), else its nearest rotation, computed into buf.
 */
static HOT_INLINE cardan_status prepare_matrix(const R t[9], R buf[9], const R **use)
{
    if (t == NULL) {
        return CARDAN_ERR_ARG;
    }
    const int cls = rotation_class(t);
    if (cls == ROT_EXACT) {
        *use = t;
        return CARDAN_OK;
    }
    if (cls == ROT_BAD) {
        /* NaN and infinities fail here too; tell them apart only now */
        return all_finite(t, 9) ? CARDAN_ERR_NOT_ROTATION : CARDAN_ERR_NONFINITE;
    }
    orthonormalize(t, rotation_deviation(t), buf);
    *use = buf;
    return CARDAN_OK;
}

/* Stores the canonical set and, when alt is not NULL, the other set. */
static HOT_INLINE void put_angles(int euler, R phi, R theta, R psi, R combo, cardan_lock lock,
                                  ANGLES *out, ANGLES *alt)
{
    out->phi = phi;
    out->theta = theta;
    out->psi = psi;
    out->combo = combo;
    out->lock = lock;
    out->alt = 0;
    if (alt != NULL) {
        alt->phi = add_pi(phi);
        alt->psi = add_pi(psi);
        /* (-pi, pi]: theta = pi (Eulerian) or just below 0 (Cardanian) would give -pi; no -0 */
        if (euler) {
            alt->theta = wrap_pi(-theta) + K(0.0);
        } else if (theta >= K(0.0)) {
            alt->theta = wrap_pi((PI_HI - theta) + PI_LO);
        } else {
            alt->theta = wrap_pi((-PI_HI - theta) - PI_LO);
        }
        alt->combo = combo;
        alt->lock = lock;
        alt->alt = 1;
    }
}

/* The lock flag: none, or (locked) the combination the nearest lock determines, phi + psi
 * for sigma > 0 (extract()'s sign of that lock), else phi - psi. */
static HOT_INLINE cardan_lock lock_of(int locked, R sigma)
{
    if (!locked) {
        return CARDAN_LOCK_NONE;
    }
    return sigma > K(0.0) ? CARDAN_LOCK_SUM : CARDAN_LOCK_DIFF;
}

#if !defined(CARDAN_MATRICES_ONLY)
/* Angles of a prepared rotation m (no checks). */
static HOT_INLINE void extract(const cardan_seq_info *si, const R m[9], ANGLES *out, ANGLES *alt)
{
    const R e = (R)si->parity;
    /* Parity, applied by negating atan2 arguments (exact): Cardanian odd
     * sequences negate all angles; Eulerian odd ones take (pi - phi', theta',
     * pi - psi'), the canonical set of the negated angles. */
    const R fy = si->euler ? K(1.0) : e; /* y argument of phi, theta, psi */
    const R fx = si->euler ? e : K(1.0); /* x argument of phi, psi */
    R sigma;
    R small; /* |cos theta| (Cardanian) or |sin theta| (Eulerian) */
    /* atan2 arguments of theta, phi, psi and the combination (whose vector
     * has length 1 + |sin theta| or 1 + |cos theta|: well conditioned) */
    R ys[4];
    R xs[4];
    if (!si->euler) {
        /* base XYZ: t31 = s(th), t32 = -s(ph)c(th), t33 = c(ph)c(th), t21 = -c(th)s(ps), t11 =
         * c(th)c(ps) */
        const R s = CARDAN_M(si, m, 2, 0);
        const R a = CARDAN_M(si, m, 2, 1);
        const R b = CARDAN_M(si, m, 2, 2);
        small = SQRT(a * a + b * b);
        /* nearest lock; at theta = 0 exactly the lower one (theta = -pi/2) */
        sigma = copysign_r(K(1.0), s);
        if (s == K(0.0)) {
            sigma = -fy;
        }
        ys[0] = fy * s;
        xs[0] = small;
        ys[1] = -fy * a;
        xs[1] = b;
        ys[2] = -fy * CARDAN_M(si, m, 1, 0);
        xs[2] = CARDAN_M(si, m, 0, 0);
        ys[3] = e * (CARDAN_M(si, m, 1, 2) + sigma * CARDAN_M(si, m, 0, 1));
        xs[3] = CARDAN_M(si, m, 1, 1) - sigma * CARDAN_M(si, m, 0, 2);
    } else {
        /* base XYX: t11 = c(th), t12 = s(ph)s(th), t13 = -c(ph)s(th), t21 = s(th)s(ps), t31 =
         * s(th)c(ps) */
        const R c = CARDAN_M(si, m, 0, 0);
        const R a = CARDAN_M(si, m, 0, 1);
        const R b = CARDAN_M(si, m, 0, 2);
        small = SQRT(a * a + b * b);
        /* nearest lock; at theta = pi/2 exactly the lower one (theta = 0) */
        sigma = c >= K(0.0) ? K(1.0) : K(-1.0);
        ys[0] = small;
        xs[0] = c;
        ys[1] = a;
        xs[1] = -fx * b;
        ys[2] = CARDAN_M(si, m, 1, 0);
        xs[2] = fx * CARDAN_M(si, m, 2, 0);
        ys[3] = e * (CARDAN_M(si, m, 1, 2) - sigma * CARDAN_M(si, m, 2, 1));
        xs[3] = CARDAN_M(si, m, 1, 1) + sigma * CARDAN_M(si, m, 2, 2);
    }
    R r[4];
    atan2_4(ys, xs, r);
    const R theta = r[0];
    const R combo = r[3];
    cardan_lock lock = CARDAN_LOCK_NONE;
    R phi;
    R psi;
    if (small <= LOCK_THR) {
        lock = lock_of(1, sigma);
        psi = K(0.0);
        phi = combo;
    } else if (small >= K(0.125)) {
        /* far from the lock: both directly, each to about 1 ulp */
        phi = r[1];
        psi = r[2];
    } else {
        /* near the lock: psi directly (error ~ eps/small, as any method's),
         * phi from the combination so that the combination stays exact */
        psi = r[2];
        phi = wrap_pi(combo - sigma * psi) + K(0.0);
    }
    /* the kernel gives no -0; wrap_pi(combo - sigma psi) may (+ 0 there) */
    put_angles(si->euler, phi, theta, psi, combo, lock, out, alt);
}

#if defined(CARDAN_AVX2_DISPATCH)
/* This object's extraction under its own name; the public one dispatches. */
#define ANGLES_ENTRY cardan_angles_from_matrix_sse2
#else
#define ANGLES_ENTRY FN(cardan_angles_from_matrix)
#endif
cardan_status ANGLES_ENTRY(cardan_seq seq, const R t[9], ANGLES *out, ANGLES *alt)
{
    if (!seq_ok(seq) || out == NULL) {
        return CARDAN_ERR_ARG;
    }
    R buf[9];
    const R *m = NULL;
    const cardan_status st = prepare_matrix(t, buf, &m);
    if (st != CARDAN_OK) {
        return st;
    }
#if V_N > 1
    /* SIMD hosts: one copy of the extraction per sequence, with the axis
     * relabelling and parity as constants (no table reads, no sign products) */
    static const cardan_seq_info seq_const[CARDAN_SEQ_COUNT] = CARDAN_SEQ_TABLE_INIT;
    switch (seq) {
#define SEQ_CASE(s)                                                                                \
    case s:                                                                                        \
        extract(&seq_const[s], m, out, alt);                                                       \
        break
        SEQ_CASE(CARDAN_XYZ);
        SEQ_CASE(CARDAN_XZY);
        SEQ_CASE(CARDAN_YXZ);
        SEQ_CASE(CARDAN_YZX);
        SEQ_CASE(CARDAN_ZXY);
        SEQ_CASE(CARDAN_ZYX);
        SEQ_CASE(CARDAN_XYX);
        SEQ_CASE(CARDAN_XZX);
        SEQ_CASE(CARDAN_YXY);
        SEQ_CASE(CARDAN_YZY);
        SEQ_CASE(CARDAN_ZXZ);
        SEQ_CASE(CARDAN_ZYZ);
#undef SEQ_CASE
    default:
        return CARDAN_ERR_ARG;
    }
#else
    extract(&cardan_seq_table[seq], m, out, alt);
#endif
    return CARDAN_OK;
}
#undef ANGLES_ENTRY

#if defined(CARDAN_AVX2_DISPATCH)
cardan_status FN(cardan_angles_from_matrix)(cardan_seq seq, const R t[9], ANGLES *out, ANGLES *alt)
{
    /* the CPU's features as the compiler runtime read them at start-up */
    if (__builtin_cpu_supports("avx2")) {
        return cardan_angles_from_matrix_avx2(seq, t, out, alt);
    }
    return cardan_angles_from_matrix_sse2(seq, t, out, alt);
}
#endif

#endif /* !CARDAN_MATRICES_ONLY */

/* ---- many matrices ---- */

/* The lanes repeat the single call's scalar steps (its square root, its wrap) in vectors:
 * the same bits only where scalar arithmetic rounds to R as the vectors do (FLT_EVAL_METHOD
 * 0; not, e.g., x87 arithmetic beside SSE2 vectors), else the single call for every matrix. */
#if V_N > 1 && defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
#define MANY_LANES 1
#else
#define MANY_LANES 0
#endif

#if MANY_LANES
#if defined(V_MT)
#define V_SQRT(x) ((vecr)V_SQRT_I((V_MT)(x)))
#else
static HOT_INLINE vecr v_sqrt(vecr x)
{
    for (int l = 0; l < V_N; l++) {
        x[l] = SQRT(x[l]);
    }
    return x;
}
#define V_SQRT(x) v_sqrt(x)
#endif

/* wrap_pi lane by lane (the same operations, selected instead of branched). */
static HOT_INLINE vecr wrap_pi_v(vecr a)
{
    const vecr pi = V_C(PI_HI);
    const vecr down = (a - V_C(TWOPI_HI)) - V_C(TWOPI_LO);
    const vecr up = (a + V_C(TWOPI_HI)) + V_C(TWOPI_LO);
    a = V_SEL(a > pi, down, V_SEL(a < -pi, up, a));
    return V_SEL((a > pi) | (a <= -pi), pi, a);
}

/* The angle members phi, theta, psi, combo lie next to each other from the
 * start of ANGLES (the lane stores below write them as one 4 R block). */
typedef char
    angles_block_check[(offsetof(ANGLES, phi) == 0 && offsetof(ANGLES, theta) == sizeof(R) &&
                        offsetof(ANGLES, psi) == 2 * sizeof(R) &&
                        offsetof(ANGLES, combo) == 3 * sizeof(R))
                           ? 1
                           : -1];

/* lock (from the lock mask and sigma, as extract() decides it) and alt = 0 of each lane's
 * out[l]. */
static HOT_INLINE void store_locks(vecm lock_m, vecr sigma, ANGLES *out)
{
    for (int l = 0; l < V_N; l++) {
        out[l].lock = lock_of(lock_m[l] != 0, sigma[l]);
        out[l].alt = 0;
    }
}

#if defined(__AVX__) && V_N == 8 && R_BYTES == 4
/* m[k] lane l = t[9 l + k]: entries 0-3 and 4-7 of matrices l and l + 4 in
 * the two halves, transposed 4 x 4 in each; entry 8 lane by lane. */
static HOT_INLINE void transpose_half(const R *t, int k, vecr *m)
{
    /* written out: in a loop GCC keeps the four rows on the stack */
    const __m256 r0 = _mm256_loadu2_m128(t + 36 + k, t + k);
    const __m256 r1 = _mm256_loadu2_m128(t + 45 + k, t + 9 + k);
    const __m256 r2 = _mm256_loadu2_m128(t + 54 + k, t + 18 + k);
    const __m256 r3 = _mm256_loadu2_m128(t + 63 + k, t + 27 + k);
    const __m256 t0 = _mm256_unpacklo_ps(r0, r1); /* 00 10 01 11 */
    const __m256 t1 = _mm256_unpacklo_ps(r2, r3); /* 20 30 21 31 */
    const __m256 t2 = _mm256_unpackhi_ps(r0, r1); /* 02 12 03 13 */
    const __m256 t3 = _mm256_unpackhi_ps(r2, r3); /* 22 32 23 33 */
    m[0] = (vecr)_mm256_shuffle_ps(t0, t1, 0x44);
    m[1] = (vecr)_mm256_shuffle_ps(t0, t1, 0xEE);
    m[2] = (vecr)_mm256_shuffle_ps(t2, t3, 0x44);
    m[3] = (vecr)_mm256_shuffle_ps(t2, t3, 0xEE);
}

static HOT_INLINE void load_lanes(const R *t, vecr m[9])
{
    transpose_half(t, 0, m);
    transpose_half(t, 4, m + 4);
    const vecr m8 = {t[8], t[17], t[26], t[35], t[44], t[53], t[62], t[71]};
    m[8] = m8;
}

/* phi, theta, psi, combo of lane l into out[l] as one 16-byte block (the
 * inverse transpose), then lock (from the masks) and alt = 0. */
static HOT_INLINE void store_lanes(vecr phi, vecr theta, vecr psi, vecr combo, vecm lock_m,
                                   vecr sigma, ANGLES *out)
{
    const __m256 t0 = _mm256_unpacklo_ps((__m256)phi, (__m256)theta);
    const __m256 t1 = _mm256_unpacklo_ps((__m256)psi, (__m256)combo);
    const __m256 t2 = _mm256_unpackhi_ps((__m256)phi, (__m256)theta);
    const __m256 t3 = _mm256_unpackhi_ps((__m256)psi, (__m256)combo);
    const __m256 b[4] = {_mm256_shuffle_ps(t0, t1, 0x44), _mm256_shuffle_ps(t0, t1, 0xEE),
                         _mm256_shuffle_ps(t2, t3, 0x44), _mm256_shuffle_ps(t2, t3, 0xEE)};
    for (int l = 0; l < 4; l++) {
        _mm_storeu_ps((float *)(void *)&out[l], _mm256_castps256_ps128(b[l]));
        _mm_storeu_ps((float *)(void *)&out[l + 4], _mm256_extractf128_ps(b[l], 1));
    }
    store_locks(lock_m, sigma, out);
}
#elif defined(__AVX__) && V_N == 4 && R_BYTES == 8
/* The same for four doubles: entries 0-3 and 4-7 of the four matrices
 * transposed 4 x 4; entry 8 lane by lane. */
static HOT_INLINE void transpose4(__m256d r0, __m256d r1, __m256d r2, __m256d r3, vecr *m)
{
    const __m256d t0 = _mm256_unpacklo_pd(r0, r1); /* 00 10 02 12 */
    const __m256d t1 = _mm256_unpackhi_pd(r0, r1); /* 01 11 03 13 */
    const __m256d t2 = _mm256_unpacklo_pd(r2, r3); /* 20 30 22 32 */
    const __m256d t3 = _mm256_unpackhi_pd(r2, r3); /* 21 31 23 33 */
    m[0] = (vecr)_mm256_permute2f128_pd(t0, t2, 0x20);
    m[1] = (vecr)_mm256_permute2f128_pd(t1, t3, 0x20);
    m[2] = (vecr)_mm256_permute2f128_pd(t0, t2, 0x31);
    m[3] = (vecr)_mm256_permute2f128_pd(t1, t3, 0x31);
}

static HOT_INLINE void load_lanes(const R *t, vecr m[9])
{
    transpose4(_mm256_loadu_pd(t), _mm256_loadu_pd(t + 9), _mm256_loadu_pd(t + 18),
               _mm256_loadu_pd(t + 27), m);
    transpose4(_mm256_loadu_pd(t + 4), _mm256_loadu_pd(t + 13), _mm256_loadu_pd(t + 22),
               _mm256_loadu_pd(t + 31), m + 4);
    const vecr m8 = {t[8], t[17], t[26], t[35]};
    m[8] = m8;
}

static HOT_INLINE void store_lanes(vecr phi, vecr theta, vecr psi, vecr combo, vecm lock_m,
                                   vecr sigma, ANGLES *out)
{
    vecr b[4];
    transpose4((__m256d)phi, (__m256d)theta, (__m256d)psi, (__m256d)combo, b);
    for (int l = 0; l < 4; l++) {
        _mm256_storeu_pd((double *)(void *)&out[l], (__m256d)b[l]);
    }
    store_locks(lock_m, sigma, out);
}
#else
static HOT_INLINE void load_lanes(const R *t, vecr m[9])
{
    for (int k = 0; k < 9; k++) {
        for (int l = 0; l < V_N; l++) {
            m[k][l] = t[9 * l + k];
        }
    }
}

static HOT_INLINE void store_lanes(vecr phi, vecr theta, vecr psi, vecr combo, vecm lock_m,
                                   vecr sigma, ANGLES *out)
{
    for (int l = 0; l < V_N; l++) {
        out[l].phi = phi[l];
        out[l].theta = theta[l];
        out[l].psi = psi[l];
        out[l].combo = combo[l];
    }
    store_locks(lock_m, sigma, out);
}
#endif

/*
 * V_N matrices, one per lane (lane l: t + 9 l), through the per-call path's
 * operations: its rotation check (the deviations of rotation_deviation in
 * its order) and extract() for one sequence, lane by lane, so every lane has
 * the bits that cardan_angles_from_matrix gives.  Returns the lanes that
 * passed as exact rotations (bit l); the others are left to the per-call path.
 */
static HOT_INLINE unsigned extract_lanes(const cardan_seq_info *si, const R *t, ANGLES *out,
                                         ANGLES *alt)
{
    vecr m[9];
    load_lanes(t, m);
    const vecr *kc = kernel_consts;
    V_OPAQUE(kc);
    const vecr one = kc[KC_ONE];
    const vecr d0 = ((m[0] * m[0] + m[1] * m[1]) + m[2] * m[2]) - one;
    const vecr d1 = ((m[3] * m[3] + m[4] * m[4]) + m[5] * m[5]) - one;
    const vecr d2 = (m[0] * m[3] + m[1] * m[4]) + m[2] * m[5];
    const vecr d3 = (m[1] * m[5] - m[2] * m[4]) - m[6];
    const vecr d4 = (m[2] * m[3] - m[0] * m[5]) - m[7];
    const vecr d5 = (m[0] * m[4] - m[1] * m[3]) - m[8];
    /* exact lanes: every deviation within 8 eps (a NaN fails its comparison) */
    const vecr e8 = kc[KC_EXACT];
    const vecm ex = (V_ABS(d0) <= e8) & (V_ABS(d1) <= e8) & (V_ABS(d2) <= e8) & (V_ABS(d3) <= e8) &
                    (V_ABS(d4) <= e8) & (V_ABS(d5) <= e8);
#if defined(V_MASKBITS)
    const unsigned done = (unsigned)V_MASKBITS(ex);
#else
    unsigned done = 0;
    for (int l = 0; l < V_N; l++) {
        done |= ex[l] ? 1u << l : 0u;
    }
#endif
    if (done == 0) {
        return 0;
    }
#define MV(r, c) m[si->idx[3 * (r) + (c)]]
    const R e = (R)si->parity;
    const R fy = si->euler ? K(1.0) : e;
    const R fx = si->euler ? e : K(1.0);
    vecr sigma;
    vecr small;
    vecr ys[4];
    vecr xs[4];
    if (!si->euler) {
        const vecr s = MV(2, 0);
        const vecr a = MV(2, 1);
        const vecr b = MV(2, 2);
        small = V_SQRT(a * a + b * b);
        sigma = V_SEL(s == V_C(0.0), V_C(-fy), V_OR(one, (vecr)((vecm)s & V_SIGNBITS)));
        ys[0] = V_C(fy) * s;
        xs[0] = small;
        ys[1] = V_C(-fy) * a;
        xs[1] = b;
        ys[2] = V_C(-fy) * MV(1, 0);
        xs[2] = MV(0, 0);
        ys[3] = V_C(e) * (MV(1, 2) + sigma * MV(0, 1));
        xs[3] = MV(1, 1) - sigma * MV(0, 2);
    } else {
        const vecr c = MV(0, 0);
        const vecr a = MV(0, 1);
        const vecr b = MV(0, 2);
        small = V_SQRT(a * a + b * b);
        sigma = V_SEL(c >= V_C(0.0), one, -one);
        ys[0] = small;
        xs[0] = c;
        ys[1] = a;
        xs[1] = V_C(-fx) * b;
        ys[2] = MV(1, 0);
        xs[2] = V_C(fx) * MV(2, 0);
        ys[3] = V_C(e) * (MV(1, 2) - sigma * MV(2, 1));
        xs[3] = MV(1, 1) + sigma * MV(2, 2);
    }
#undef MV
    const vecr theta = atan2_v(ys[0], xs[0]);
    const vecr r1 = atan2_v(ys[1], xs[1]);
    const vecr r2 = atan2_v(ys[2], xs[2]);
    const vecr combo = atan2_v(ys[3], xs[3]);
    /* extract(): at the lock psi = 0 and phi = combo; far from it both
     * directly; near it phi from the combination */
    const vecm lock_m = small <= V_C(LOCK_THR);
    const vecm far_m = small >= V_C(0.125);
    const vecr near_phi = wrap_pi_v(combo - sigma * r2) + V_C(0.0);
    const vecr phi = V_SEL(lock_m, combo, V_SEL(far_m, r1, near_phi));
    const vecr psi = V_SEL(lock_m, V_C(0.0), r2);
    if (done == (1u << V_N) - 1 && alt == NULL) {
        store_lanes(phi, theta, psi, combo, lock_m, sigma, out);
        return done;
    }
    for (int l = 0; l < V_N; l++) {
        if (done & (1u << l)) {
            put_angles(si->euler, phi[l], theta[l], psi[l], combo[l],
                       lock_of(lock_m[l] != 0, sigma[l]), &out[l], alt != NULL ? &alt[l] : NULL);
        }
    }
    return done;
}
#endif

/* the per-call extraction for the matrices the lanes leave (this object's,
 * or, in a matrices-only object, the one it names), and the many-matrix
 * entry (under its _sse2 name in an object whose public entry dispatches) */
#if defined(CARDAN_MATRICES_ONLY)
#define ANGLES_ENTRY_1 CARDAN_MATRICES_ONE
#elif defined(CARDAN_AVX2_DISPATCH)
#define ANGLES_ENTRY_1 cardan_angles_from_matrix_sse2
#else
#define ANGLES_ENTRY_1 FN(cardan_angles_from_matrix)
#endif
/* Matrix k's status into st[k] (st may be NULL) and, if it is the first error, *first. */
static HOT_INLINE void note_status(cardan_status s, size_t k, cardan_status *st,
                                   cardan_status *first)
{
    if (st != NULL) {
        st[k] = s;
    }
    if (*first == CARDAN_OK) {
        *first = s;
    }
}

#if defined(CARDAN_AVX2_DISPATCH) || defined(CARDAN_AVX2_MATRICES)
#define MATRICES_ENTRY FN(cardan_angles_from_matrices_sse2)
#else
#define MATRICES_ENTRY FN(cardan_angles_from_matrices)
#endif
cardan_status MATRICES_ENTRY(cardan_seq seq, size_t n, const R *t, ANGLES *out, ANGLES *alt,
                             cardan_status *st)
{
    if (!seq_ok(seq) || (n > 0 && (t == NULL || out == NULL))) {
        return CARDAN_ERR_ARG;
    }
    cardan_status first = CARDAN_OK;
    size_t i = 0;
#if MANY_LANES
    static const cardan_seq_info seq_const[CARDAN_SEQ_COUNT] = CARDAN_SEQ_TABLE_INIT;
    for (; i + V_N <= n; i += V_N) {
        const R *ti = t + 9 * i;
        ANGLES *ai = alt != NULL ? alt + i : NULL;
        unsigned done;
        switch (seq) {
#define SEQ_CASE(s)                                                                                \
    case s:                                                                                        \
        done = extract_lanes(&seq_const[s], ti, out + i, ai);                                      \
        break
            SEQ_CASE(CARDAN_XYZ);
            SEQ_CASE(CARDAN_XZY);
            SEQ_CASE(CARDAN_YXZ);
            SEQ_CASE(CARDAN_YZX);
            SEQ_CASE(CARDAN_ZXY);
            SEQ_CASE(CARDAN_ZYX);
            SEQ_CASE(CARDAN_XYX);
            SEQ_CASE(CARDAN_XZX);
            SEQ_CASE(CARDAN_YXY);
            SEQ_CASE(CARDAN_YZY);
            SEQ_CASE(CARDAN_ZXZ);
            SEQ_CASE(CARDAN_ZYZ);
#undef SEQ_CASE
        default:
            done = 0;
            break;
        }
        for (size_t l = 0; l < V_N; l++) {
            cardan_status s = CARDAN_OK;
            if (!(done & (1u << l))) {
                /* not a rotation to working precision: the per-call path
                 * (nearest rotation, or the error) */
                s = ANGLES_ENTRY_1(seq, ti + 9 * l, out + i + l, ai != NULL ? ai + l : NULL);
            }
            note_status(s, i + l, st, &first);
        }
    }
#endif
    for (; i < n; i++) {
        const cardan_status s =
            ANGLES_ENTRY_1(seq, t + 9 * i, out + i, alt != NULL ? alt + i : NULL);
        note_status(s, i, st, &first);
    }
    return first;
}
#undef MATRICES_ENTRY
#undef ANGLES_ENTRY_1
#undef MANY_LANES

#if defined(CARDAN_AVX2_DISPATCH) || defined(CARDAN_AVX2_MATRICES)
cardan_status FN(cardan_angles_from_matrices)(cardan_seq seq, size_t n, const R *t, ANGLES *out,
                                              ANGLES *alt, cardan_status *st)
{
    if (__builtin_cpu_supports("avx2")) {
        return FN(cardan_angles_from_matrices_avx2)(seq, n, t, out, alt, st);
    }
    return FN(cardan_angles_from_matrices_sse2)(seq, n, t, out, alt, st);
}
#endif

#if !defined(CARDAN_MATRICES_ONLY)

cardan_status FN(cardan_matrix_from_angles)(cardan_seq seq, R phi, R theta, R psi, R t[9])
{
    if (!seq_ok(seq) || t == NULL) {
        return CARDAN_ERR_ARG;
    }
    if (!isfinite(phi) || !isfinite(theta) || !isfinite(psi)) {
        return CARDAN_ERR_NONFINITE;
    }
    const cardan_seq_info *si = &cardan_seq_table[seq];
    const R e = (R)si->parity;
    const R s1 = e * SIN(phi);
    const R c1 = COS(phi);
    const R s2 = e * SIN(theta);
    const R c2 = COS(theta);
    const R s3 = e * SIN(psi);
    const R c3 = COS(psi);
    R b[9];
    if (!si->euler) {
        /* seed [3]: T = Rz(psi) Ry(theta) Rx(phi), passive */
        b[0] = c2 * c3;
        b[1] = s1 * s2 * c3 + c1 * s3;
        b[2] = -c1 * s2 * c3 + s1 * s3;
        b[3] = -c2 * s3;
        b[4] = -s1 * s2 * s3 + c1 * c3;
        b[5] = c1 * s2 * s3 + s1 * c3;
        b[6] = s2;
        b[7] = -s1 * c2;
        b[8] = c1 * c2;
    } else {
        /* T = Rx(psi) Ry(theta) Rx(phi), passive */
        b[0] = c2;
        b[1] = s1 * s2;
        b[2] = -c1 * s2;
        b[3] = s2 * s3;
        b[4] = c1 * c3 - s1 * c2 * s3;
        b[5] = s1 * c3 + c1 * c2 * s3;
        b[6] = s2 * c3;
        b[7] = -c1 * s3 - s1 * c2 * c3;
        b[8] = -s1 * s3 + c1 * c2 * c3;
    }
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) {
            t[si->p[r] * 3 + si->p[c]] = b[3 * r + c];
        }
    }
    return CARDAN_OK;
}

/* ---- quaternions ---- */

cardan_status FN(cardan_quat_normalize)(R q[4])
{
    if (q == NULL) {
        return CARDAN_ERR_ARG;
    }
    if (!all_finite(q, 4)) {
        return CARDAN_ERR_NONFINITE;
    }
    R mx = K(0.0);
    for (int i = 0; i < 4; i++) {
        mx = ABS(q[i]) > mx ? ABS(q[i]) : mx;
    }
    if (!(mx > K(0.0))) {
        return CARDAN_ERR_DEGENERATE;
    }
    R s[4];
    R n2 = K(0.0);
    for (int i = 0; i < 4; i++) {
        s[i] = q[i] / mx;
        n2 += s[i] * s[i];
    }
    const R n = SQRT(n2);
    for (int i = 0; i < 4; i++) {
        q[i] = s[i] / n;
    }
    return CARDAN_OK;
}

cardan_status FN(cardan_quat_multiply)(const R a[4], const R b[4], R r[4])
{
    if (a == NULL || b == NULL || r == NULL) {
        return CARDAN_ERR_ARG;
    }
    const R w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    const R x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    const R y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    const R z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    r[0] = w;
    r[1] = x;
    r[2] = y;
    r[3] = z;
    return CARDAN_OK;
}

cardan_status FN(cardan_matrix_from_quat)(const R q[4], R t[9])
{
    if (q == NULL || t == NULL) {
        return CARDAN_ERR_ARG;
    }
    R u[4] = {q[0], q[1], q[2], q[3]};
    const cardan_status st = FN(cardan_quat_normalize)(u);
    if (st != CARDAN_OK) {
        return st;
    }
    const R w = u[0];
    const R x = u[1];
    const R y = u[2];
    const R z = u[3];
    /* R(q) (active) = transpose(T); T written directly. */
    t[0] = K(1.0) - K(2.0) * (y * y + z * z);
    t[1] = K(2.0) * (x * y + w * z);
    t[2] = K(2.0) * (x * z - w * y);
    t[3] = K(2.0) * (x * y - w * z);
    t[4] = K(1.0) - K(2.0) * (x * x + z * z);
    t[5] = K(2.0) * (y * z + w * x);
    t[6] = K(2.0) * (x * z + w * y);
    t[7] = K(2.0) * (y * z - w * x);
    t[8] = K(1.0) - K(2.0) * (x * x + y * y);
    return CARDAN_OK;
}

/*
 * Angles straight from a quaternion, by half angles.  The sequence (i, j, k)
 * with angles (phi, theta, psi) is q = q_i(phi) q_j(theta) q_k(psi), q_a(t)
 * = (cos t/2, sin t/2 e_a); x_a is the component of q along axis a and e the
 * parity (e_i x e_j = e e_k).  An Eulerian (i, j, i) q multiplies out to
 *     (w, x_i) = cos(theta/2) (cos h+, sin h+),  h+ = (phi + psi)/2,
 *     (x_j, e x_k) = sin(theta/2) (cos h-, sin h-),  h- = (phi - psi)/2,
 * so h+ and h- are the angles of those pairs (z1 and z2 below) and theta =
 * atan2(2 |z1| |z2|, |z1|^2 - |z2|^2) in [0, pi].  A Cardanian q times a quarter turn about j,
 * q (1 + e_j) = (w - x_j, x_i - e x_k, x_j + w, x_k + e x_i) (unnormalised,
 * components in i, j, k order), is the Eulerian (i, j, i) quaternion of
 * (phi, theta + pi/2, -e psi).  Every pair is homogeneous in q (no
 * normalisation), the sums are exact where they cancel (Sterbenz), and the
 * two lengths are those of the pairs: no cancellation anywhere.
 */
static HOT_INLINE void extract_quat(const cardan_seq_info *si, R n1, R n2, const R pairs[4],
                                    ANGLES *out, ANGLES *alt)
{
    /* z1 = a0 + i a1 = |z1| e^(i h+), z2 = b0 + i b1 = |z2| e^(i h-) */
    const R a0 = pairs[0];
    const R a1 = pairs[1];
    const R b0 = pairs[2];
    const R b1 = pairs[3];
    const int cardanian = !si->euler;
    const int odd = si->parity < 0;
    /* |sin theta'| = 2 |z1| |z2| / (|z1|^2 + |z2|^2): the matrix path's "small" */
    const R h1 = SQRT(n1);
    const R h2 = SQRT(n2);
    const R sin2 = K(2.0) * h1 * h2;
    const R n = n1 + n2;
    /* nearest lock: theta' <= pi/2 (the lower one at pi/2 exactly) determines
     * phi' + psi' = 2 h+ = arg z1^2, else phi' - psi' = 2 h- = arg z2^2; in
     * the sequence's angles phi' + psi' = phi - e psi for Cardanian ones */
    const int lower = n2 <= n1;
    const int sum = cardanian ? lower == odd : lower;
    /* (a select of values, not a branch: lower is a coin toss) */
    const R lw = lower ? K(1.0) : K(0.0);
    const R c0 = lw * a0 + (K(1.0) - lw) * b0;
    const R c1 = lw * a1 + (K(1.0) - lw) * b1;
    /* phi = h+ + h- = arg z1 z2; psi' = h+ - h- = arg z1 conj(z2), psi = psi'
     * or (Cardanian) -e psi': each one atan2 of products, to about 1 ulp like
     * the matrix path's (a sum of the two half angles would add their errors) */
    const R p00 = a0 * b0;
    const R p11 = a1 * b1;
    const R p01 = a0 * b1;
    const R p10 = a1 * b0;
    const R psi_y = (cardanian && !odd) ? p01 - p10 : p10 - p01;
    /* theta from sin theta' = 2 |z1| |z2| / n and cos theta' = (n1 - n2) / n;
     * for a Cardanian sequence theta = theta' - pi/2, so (sin, cos) theta =
     * (n2 - n1, 2 |z1| |z2|) / n: exact 0 at n1 = n2, no pi/2 to subtract */
    const R th_y = cardanian ? n2 - n1 : sin2;
    const R th_x = cardanian ? sin2 : n1 - n2;
    LANE_DECL(ys, p01 + p10, psi_y, th_y, K(2.0) * c0 * c1);
    LANE_DECL(xs, p00 - p11, p00 + p11, th_x, c0 * c0 - c1 * c1);
    cardan_lock lock = CARDAN_LOCK_NONE;
    R phi;
    R psi;
    R theta;
    R combo;
#if V_N > 1
    R r[4];
    atan2_4(LANE_PTR(ys), LANE_PTR(xs), r);
#define QUAT_ATAN(l) r[l]
#else
#define QUAT_ATAN(l) atan2_v(ys[l], xs[l])
#endif
    theta = QUAT_ATAN(2);
    if (sin2 <= LOCK_THR * n) {
        lock = sum ? CARDAN_LOCK_SUM : CARDAN_LOCK_DIFF;
        combo = QUAT_ATAN(3);
        psi = K(0.0);
        phi = combo;
    } else {
        /* phi and psi directly, also near the lock: z2's components are exact
         * where they cancel, so its angle is as good as z1's */
        phi = QUAT_ATAN(0);
        psi = QUAT_ATAN(1);
        /* the combination: near the lock directly (to 1 ulp), else from the two */
#if V_N > 1
        combo = r[3]; /* computed anyway (a lane of the same vectors) */
#else
        combo = sin2 < K(0.125) * n ? QUAT_ATAN(3) : wrap_pi(sum ? phi + psi : phi - psi) + K(0.0);
#endif
    }
#undef QUAT_ATAN
    put_angles(si->euler, phi, theta, psi, combo, lock, out, alt);
}

/* The two pairs (w', x'_i), (x'_j, e x'_k) of q (x then y of each) and their
 * squared lengths; returns |q'|^2. */
static HOT_INLINE R quat_pairs(const cardan_seq_info *si, const R q[4], R pairs[4], R *n1, R *n2)
{
    const R w = q[0];
    const R xi = q[1 + si->p[0]];
    const R xj = q[1 + si->p[1]];
    const R xk = si->parity < 0 ? -q[1 + si->p[2]] : q[1 + si->p[2]]; /* e x_k */
    if (si->euler) {
        pairs[0] = w;
        pairs[1] = xi;
        pairs[2] = xj;
        pairs[3] = xk;
    } else {
        pairs[0] = w - xj;
        pairs[1] = xi - xk;
        pairs[2] = xj + w;
        pairs[3] = xk + xi;
    }
    *n1 = pairs[0] * pairs[0] + pairs[1] * pairs[1];
    *n2 = pairs[2] * pairs[2] + pairs[3] * pairs[3];
    return *n1 + *n2;
}

/* u = q times a power of two (exact) with the largest |component| in [1, 2^12). */
static cardan_status quat_rescale(const R q[4], R u[4])
{
    if (!all_finite(q, 4)) {
        return CARDAN_ERR_NONFINITE;
    }
    R mx = K(0.0);
    for (int i = 0; i < 4; i++) {
        u[i] = q[i];
        mx = ABS(q[i]) > mx ? ABS(q[i]) : mx;
    }
    if (!(mx > K(0.0))) {
        return CARDAN_ERR_DEGENERATE;
    }
    while (mx >= K(4096.0)) {
        mx *= K(0x1p-12);
        for (int i = 0; i < 4; i++) {
            u[i] *= K(0x1p-12);
        }
    }
    while (mx < K(1.0)) {
        mx *= K(0x1p12);
        for (int i = 0; i < 4; i++) {
            u[i] *= K(0x1p12);
        }
    }
    return CARDAN_OK;
}

/* cardan_angles_from_quat for one sequence (q and out checked). */
static HOT_INLINE cardan_status angles_from_quat(const cardan_seq_info *si, const R q[4],
                                                 ANGLES *out, ANGLES *alt)
{
    R pairs[4];
    R n1;
    R n2;
    const R n = quat_pairs(si, q, pairs, &n1, &n2);
    /* squares far from underflow and overflow (NaN fails the test too), else
     * once more from q scaled by a power of two: |q'|^2 is then in [1, 2^27) */
    if (!(n >= QUAT_N_MIN && n <= QUAT_N_MAX)) {
        R u[4];
        const cardan_status st = quat_rescale(q, u);
        if (st != CARDAN_OK) {
            return st;
        }
        (void)quat_pairs(si, u, pairs, &n1, &n2);
    }
    extract_quat(si, n1, n2, pairs, out, alt);
    return CARDAN_OK;
}

#if defined(CARDAN_AVX2_DISPATCH)
/* This object's quaternion extraction under its own name; the public one dispatches. */
#define QUAT_ENTRY cardan_angles_from_quat_sse2
#else
#define QUAT_ENTRY FN(cardan_angles_from_quat)
#endif
cardan_status QUAT_ENTRY(cardan_seq seq, const R q[4], ANGLES *out, ANGLES *alt)
{
    if (!seq_ok(seq) || q == NULL || out == NULL) {
        return CARDAN_ERR_ARG;
    }
#if V_N > 1
    /* SIMD hosts: one copy per sequence, axes and parity as constants */
    static const cardan_seq_info seq_const[CARDAN_SEQ_COUNT] = CARDAN_SEQ_TABLE_INIT;
    switch (seq) {
#define SEQ_CASE(s)                                                                                \
    case s:                                                                                        \
        return angles_from_quat(&seq_const[s], q, out, alt)
        SEQ_CASE(CARDAN_XYZ);
        SEQ_CASE(CARDAN_XZY);
        SEQ_CASE(CARDAN_YXZ);
        SEQ_CASE(CARDAN_YZX);
        SEQ_CASE(CARDAN_ZXY);
        SEQ_CASE(CARDAN_ZYX);
        SEQ_CASE(CARDAN_XYX);
        SEQ_CASE(CARDAN_XZX);
        SEQ_CASE(CARDAN_YXY);
        SEQ_CASE(CARDAN_YZY);
        SEQ_CASE(CARDAN_ZXZ);
        SEQ_CASE(CARDAN_ZYZ);
#undef SEQ_CASE
    default:
        return CARDAN_ERR_ARG;
    }
#else
    return angles_from_quat(&cardan_seq_table[seq], q, out, alt);
#endif
}
#undef QUAT_ENTRY

#if defined(CARDAN_AVX2_DISPATCH)
cardan_status FN(cardan_angles_from_quat)(cardan_seq seq, const R q[4], ANGLES *out, ANGLES *alt)
{
    if (__builtin_cpu_supports("avx2")) {
        return cardan_angles_from_quat_avx2(seq, q, out, alt);
    }
    return cardan_angles_from_quat_sse2(seq, q, out, alt);
}
#endif

cardan_status FN(cardan_quat_from_matrix)(const R t[9], R q[4])
{
    if (q == NULL) {
        return CARDAN_ERR_ARG;
    }
    R buf[9];
    const R *m = NULL;
    const cardan_status st = prepare_matrix(t, buf, &m);
    if (st != CARDAN_OK) {
        return st;
    }
    /* Shepperd: start from the largest of 4w^2, 4x^2, 4y^2, 4z^2 (R = T^T). */
    const R tr = m[0] + m[4] + m[8];
    R v[4];
    if (tr >= m[0] && tr >= m[4] && tr >= m[8]) {
        const R f = SQRT(K(1.0) + tr) * K(2.0); /* 4w */
        v[0] = f * K(0.25);
        v[1] = (m[5] - m[7]) / f;
        v[2] = (m[6] - m[2]) / f;
        v[3] = (m[1] - m[3]) / f;
    } else if (m[0] >= m[4] && m[0] >= m[8]) {
        const R f = SQRT(K(1.0) + m[0] - m[4] - m[8]) * K(2.0); /* 4x */
        v[0] = (m[5] - m[7]) / f;
        v[1] = f * K(0.25);
        v[2] = (m[1] + m[3]) / f;
        v[3] = (m[2] + m[6]) / f;
    } else if (m[4] >= m[8]) {
        const R f = SQRT(K(1.0) - m[0] + m[4] - m[8]) * K(2.0); /* 4y */
        v[0] = (m[6] - m[2]) / f;
        v[1] = (m[1] + m[3]) / f;
        v[2] = f * K(0.25);
        v[3] = (m[5] + m[7]) / f;
    } else {
        const R f = SQRT(K(1.0) - m[0] - m[4] + m[8]) * K(2.0); /* 4z */
        v[0] = (m[1] - m[3]) / f;
        v[1] = (m[2] + m[6]) / f;
        v[2] = (m[5] + m[7]) / f;
        v[3] = f * K(0.25);
    }
    int neg = v[0] < K(0.0);
    if (v[0] == K(0.0)) {
        for (int i = 1; i < 4; i++) {
            if (v[i] != K(0.0)) {
                neg = v[i] < K(0.0);
                break;
            }
        }
    }
    for (int i = 0; i < 4; i++) {
        q[i] = neg ? -v[i] : v[i];
    }
    (void)FN(cardan_quat_normalize)(q);
    if (q[0] == K(0.0)) {
        q[0] = K(0.0); /* no -0 */
    }
    return CARDAN_OK;
}

/* ---- joints ---- */

cardan_status FN(cardan_joint_matrix)(const R t_pg[9], const R t_dg[9], R t_dp[9])
{
    if (t_dp == NULL) {
        return CARDAN_ERR_ARG;
    }
    R bp[9];
    R bd[9];
    const R *p = NULL;
    const R *d = NULL;
    cardan_status st = prepare_matrix(t_pg, bp, &p);
    if (st != CARDAN_OK) {
        return st;
    }
    st = prepare_matrix(t_dg, bd, &d);
    if (st != CARDAN_OK) {
        return st;
    }
    /* T_D/P = T_D/G * transpose(T_P/G): element (r, c) = row r of D . row c of P */
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) {
            t_dp[3 * r + c] =
                d[3 * r] * p[3 * c] + d[3 * r + 1] * p[3 * c + 1] + d[3 * r + 2] * p[3 * c + 2];
        }
    }
    return CARDAN_OK;
}

cardan_status FN(cardan_joint_angles)(cardan_seq seq, const R t_pg[9], const R t_dg[9], ANGLES *out,
                                      ANGLES *alt)
{
    if (!seq_ok(seq) || out == NULL) {
        return CARDAN_ERR_ARG;
    }
    R j[9];
    const cardan_status st = FN(cardan_joint_matrix)(t_pg, t_dg, j);
    if (st != CARDAN_OK) {
        return st;
    }
    return FN(cardan_angles_from_matrix)(seq, j, out, alt);
}

cardan_status FN(cardan_joint_angles_quat)(cardan_seq seq, const R q_p[4], const R q_d[4],
                                           ANGLES *out, ANGLES *alt)
{
    if (!seq_ok(seq) || out == NULL || q_p == NULL || q_d == NULL) {
        return CARDAN_ERR_ARG;
    }
    R p[4] = {q_p[0], q_p[1], q_p[2], q_p[3]};
    R d[4] = {q_d[0], q_d[1], q_d[2], q_d[3]};
    cardan_status st = FN(cardan_quat_normalize)(p);
    if (st != CARDAN_OK) {
        return st;
    }
    st = FN(cardan_quat_normalize)(d);
    if (st != CARDAN_OK) {
        return st;
    }
    p[1] = -p[1];
    p[2] = -p[2];
    p[3] = -p[3];
    R q[4];
    (void)FN(cardan_quat_multiply)(p, d, q);
    return FN(cardan_angles_from_quat)(seq, q, out, alt);
}

/* ---- markers ---- */

static void cross3(const R a[3], const R b[3], R c[3])
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

static R dot3(const R a[3], const R b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Scales v to unit length; returns its length before (0 if zero). */
static R unit3(R v[3])
{
    R mx = ABS(v[0]);
    mx = ABS(v[1]) > mx ? ABS(v[1]) : mx;
    mx = ABS(v[2]) > mx ? ABS(v[2]) : mx;
    if (!(mx > K(0.0))) {
        return K(0.0);
    }
    R s[3] = {v[0] / mx, v[1] / mx, v[2] / mx};
    const R n = SQRT(dot3(s, s));
    for (int i = 0; i < 3; i++) {
        v[i] = s[i] / n;
    }
    return n * mx;
}

cardan_status FN(cardan_frame_from_markers)(const R origin[3], const R axis_marker[3],
                                            const R plane_marker[3], cardan_axis primary,
                                            cardan_axis secondary, R t[9])
{
    if (origin == NULL || axis_marker == NULL || plane_marker == NULL || t == NULL ||
        (unsigned)primary > 2u || (unsigned)secondary > 2u || primary == secondary) {
        return CARDAN_ERR_ARG;
    }
    if (!all_finite(origin, 3) || !all_finite(axis_marker, 3) || !all_finite(plane_marker, 3)) {
        return CARDAN_ERR_NONFINITE;
    }
    R a[3];
    R b[3];
    for (int i = 0; i < 3; i++) {
        a[i] = axis_marker[i] - origin[i];
        b[i] = plane_marker[i] - origin[i];
    }
    if (!all_finite(a, 3) || !all_finite(b, 3)) {
        return CARDAN_ERR_NONFINITE;
    }
    if (unit3(a) == K(0.0) || unit3(b) == K(0.0)) {
        return CARDAN_ERR_DEGENERATE;
    }
    R n[3];
    cross3(a, b, n);
    if (!(SQRT(dot3(n, n)) > MARKER_SIN_MIN)) {
        return CARDAN_ERR_DEGENERATE;
    }
    /* secondary: b without its component along a (Gram-Schmidt), then unit */
    const R ab = dot3(a, b);
    R s[3] = {b[0] - ab * a[0], b[1] - ab * a[1], b[2] - ab * a[2]};
    (void)unit3(s);
    R third[3];
    cross3(a, s, third);
    const int pi = (int)primary;
    const int si = (int)secondary;
    const int ti = 3 - pi - si;
    /* right-handed: third = primary x secondary when (p, s, t) is cyclic */
    const R sign = ((si - pi + 3) % 3 == 1) ? K(1.0) : K(-1.0);
    for (int i = 0; i < 3; i++) {
        t[3 * pi + i] = a[i];
        t[3 * si + i] = s[i];
        t[3 * ti + i] = sign * third[i];
    }
    return CARDAN_OK;
}

/* ---- angular velocity ---- */

/* v rotated (actively) about coordinate axis ax by angle c, s = cos, sin. */
static void rot_axis(int ax, R c, R s, const R v[3], R o[3])
{
    const int i = (ax + 1) % 3;
    const int j = (ax + 2) % 3;
    o[ax] = v[ax];
    o[i] = c * v[i] - s * v[j];
    o[j] = s * v[i] + c * v[j];
}

/*
 * Columns a1, a2, a3 (in A) of omega_A = phi' a1 + theta' a2 + psi' a3:
 * a1 = u_I, a2 = Rot_I(phi) u_J, a3 = Rot_I(phi) Rot_J(theta) u_K (active).
 * Also T, to change frame.
 */
static cardan_status rate_axes(cardan_seq seq, const R ang[3], R a[3][3], R t[9])
{
    if (!seq_ok(seq) || ang == NULL) {
        return CARDAN_ERR_ARG;
    }
    if (!all_finite(ang, 3)) {
        return CARDAN_ERR_NONFINITE;
    }
    const int n0 = cardan_seq_axis(seq, 0);
    const int n1 = cardan_seq_axis(seq, 1);
    const int n2 = cardan_seq_axis(seq, 2);
    const R c1 = COS(ang[0]);
    const R s1 = SIN(ang[0]);
    const R c2 = COS(ang[1]);
    const R s2 = SIN(ang[1]);
    R u[3] = {K(0.0), K(0.0), K(0.0)};
    R tmp[3];
    u[n0] = K(1.0);
    for (int i = 0; i < 3; i++) {
        a[0][i] = u[i];
    }
    u[n0] = K(0.0);
    u[n1] = K(1.0);
    rot_axis(n0, c1, s1, u, a[1]);
    u[n1] = K(0.0);
    u[n2] = K(1.0);
    rot_axis(n1, c2, s2, u, tmp);
    rot_axis(n0, c1, s1, tmp, a[2]);
    return FN(cardan_matrix_from_angles)(seq, ang[0], ang[1], ang[2], t);
}

cardan_status FN(cardan_omega_from_rates)(cardan_seq seq, const R angles[3], const R rates[3],
                                          cardan_frame frame, R omega[3])
{
    if (rates == NULL || omega == NULL ||
        (frame != CARDAN_FRAME_BODY && frame != CARDAN_FRAME_REFERENCE)) {
        return CARDAN_ERR_ARG;
    }
    R a[3][3];
    R t[9];
    const cardan_status st = rate_axes(seq, angles, a, t);
    if (st != CARDAN_OK) {
        return st;
    }
    if (!all_finite(rates, 3)) {
        return CARDAN_ERR_NONFINITE;
    }
    R w[3];
    for (int i = 0; i < 3; i++) {
        w[i] = rates[0] * a[0][i] + rates[1] * a[1][i] + rates[2] * a[2][i];
    }
    for (int i = 0; i < 3; i++) {
        omega[i] = frame == CARDAN_FRAME_REFERENCE
                       ? w[i]
                       : t[3 * i] * w[0] + t[3 * i + 1] * w[1] + t[3 * i + 2] * w[2];
    }
    return CARDAN_OK;
}

cardan_status FN(cardan_rates_from_omega)(cardan_seq seq, const R angles[3], const R omega[3],
                                          cardan_frame frame, R rates[3])
{
    if (rates == NULL || omega == NULL ||
        (frame != CARDAN_FRAME_BODY && frame != CARDAN_FRAME_REFERENCE)) {
        return CARDAN_ERR_ARG;
    }
    R a[3][3];
    R t[9];
    const cardan_status st = rate_axes(seq, angles, a, t);
    if (st != CARDAN_OK) {
        return st;
    }
    if (!all_finite(omega, 3)) {
        return CARDAN_ERR_NONFINITE;
    }
    R w[3];
    for (int i = 0; i < 3; i++) {
        /* reference components: omega_A = T^T omega_B */
        w[i] = frame == CARDAN_FRAME_REFERENCE
                   ? omega[i]
                   : t[i] * omega[0] + t[3 + i] * omega[1] + t[6 + i] * omega[2];
    }
    R c12[3];
    R c20[3];
    R c01[3];
    cross3(a[1], a[2], c12);
    cross3(a[2], a[0], c20);
    cross3(a[0], a[1], c01);
    const R det = dot3(a[0], c12); /* +-cos theta or +-sin theta */
    if (!(ABS(det) > LOCK_THR)) {
        return CARDAN_ERR_SINGULAR;
    }
    rates[0] = dot3(w, c12) / det;
    rates[1] = dot3(w, c20) / det;
    rates[2] = dot3(w, c01) / det;
    return CARDAN_OK;
}

/* ---- tracker ---- */

cardan_status FN(cardan_tracker_init)(TRACKER *tr, cardan_seq seq)
{
    if (tr == NULL || !seq_ok(seq)) {
        return CARDAN_ERR_ARG;
    }
    tr->seq = seq;
    tr->started = 0;
    tr->phi = K(0.0);
    tr->theta = K(0.0);
    tr->psi = K(0.0);
    return CARDAN_OK;
}

void FN(cardan_tracker_reset)(TRACKER *tr)
{
    if (tr != NULL) {
        tr->started = 0;
    }
}

/* *x moved by whole turns into (-pi, pi] (most samples need nothing); 0 beyond 1e9 turns,
 * where unwrap_near cannot move it. */
static int rebase_one(R *x)
{
    if (*x > -PI_HI && *x <= PI_HI) {
        return 1;
    }
    if (!(ABS(*x) < K(1e9) * TWOPI_HI)) {
        return 0;
    }
    *x = wrap_pi(unwrap_near(*x, K(0.0)));
    return 1;
}

cardan_status FN(cardan_tracker_rebase)(TRACKER *tr)
{
    if (tr == NULL) {
        return CARDAN_ERR_ARG;
    }
    /* no usable history left beyond 1e9 turns: restart (bitwise &: every angle is seen) */
    if (tr->started && !(rebase_one(&tr->phi) & rebase_one(&tr->theta) & rebase_one(&tr->psi))) {
        tr->started = 0;
    }
    return CARDAN_OK;
}

/* Squared distance of set s, unwrapped, to the tracker's last sample; s unwrapped in place. */
static R set_distance(const TRACKER *tr, ANGLES *s)
{
    s->phi = unwrap_near(s->phi, tr->phi);
    s->theta = unwrap_near(s->theta, tr->theta);
    s->psi = unwrap_near(s->psi, tr->psi);
    const R d0 = s->phi - tr->phi;
    const R d1 = s->theta - tr->theta;
    const R d2 = s->psi - tr->psi;
    return d0 * d0 + d1 * d1 + d2 * d2;
}

static void track(TRACKER *tr, const ANGLES *canon, ANGLES *out)
{
    const cardan_seq_info *si = &cardan_seq_table[tr->seq];
    ANGLES a = *canon;
    if (!tr->started) {
        *out = a;
        out->alt = 0;
    } else if (a.lock != CARDAN_LOCK_NONE) {
        /* only theta and the combination are known: keep psi, rest to phi */
        const R sigma = a.lock == CARDAN_LOCK_SUM ? K(1.0) : K(-1.0);
        out->theta = unwrap_near(a.theta, tr->theta);
        out->psi = tr->psi;
        out->phi = unwrap_near(a.combo - sigma * tr->psi, tr->phi);
        out->combo = a.combo;
        out->lock = a.lock;
        out->alt = 0;
    } else {
        ANGLES b = a;
        b.phi = add_pi(a.phi);
        b.psi = add_pi(a.psi);
        if (si->euler) {
            b.theta = -a.theta;
        } else {
            b.theta = a.theta >= K(0.0) ? (PI_HI - a.theta) + PI_LO : (-PI_HI - a.theta) - PI_LO;
        }
        b.alt = 1;
        a.alt = 0;
        const R da = set_distance(tr, &a);
        const R db = set_distance(tr, &b);
        *out = db < da ? b : a;
    }
    tr->phi = out->phi;
    tr->theta = out->theta;
    tr->psi = out->psi;
    tr->started = 1;
}

cardan_status FN(cardan_tracker_update)(TRACKER *tr, const R t[9], ANGLES *out)
{
    if (tr == NULL || out == NULL || !seq_ok(tr->seq)) {
        return CARDAN_ERR_ARG;
    }
    ANGLES canon;
    const cardan_status st = FN(cardan_angles_from_matrix)(tr->seq, t, &canon, NULL);
    if (st != CARDAN_OK) {
        return st;
    }
    track(tr, &canon, out);
    return CARDAN_OK;
}

cardan_status FN(cardan_tracker_update_angles)(TRACKER *tr, const ANGLES *canon, ANGLES *out)
{
    if (tr == NULL || out == NULL || canon == NULL || !seq_ok(tr->seq)) {
        return CARDAN_ERR_ARG;
    }
    if (!isfinite(canon->phi) || !isfinite(canon->theta) || !isfinite(canon->psi) ||
        !isfinite(canon->combo)) {
        return CARDAN_ERR_NONFINITE;
    }
    track(tr, canon, out);
    return CARDAN_OK;
}

#endif /* !CARDAN_MATRICES_ONLY */
