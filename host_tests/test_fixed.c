/* SPDX-License-Identifier: MIT */
/**
 * @file test_fixed.c
 * @brief cardan_fixed.h (integer angles) against long-double references on the same quantised
 * input.
 *
 * Every reference is computed here in long double from the Q30 (or Q14)
 * input converted back exactly: its nearest rotation (reference.h) and the
 * angles read with atan2l.  The lock combinations are derived numerically
 * from the convention's matrices, not taken from the library.
 */
#include <fenv.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cardan.h"
#include "cardan_fixed.h"
#include "cardan_fixed_host.h"
#include "cardan_fixed_internal.h" /* the many-matrix entry's loop and AVX2 lanes */
#include "cardan_internal.h"
#if defined(CARDAN_TEST_AVX2)
#include <xmmintrin.h> /* MXCSR */
#endif
#include "many_check.h"
#include "reference.h"
#include "testlib.h"

/* The issue's bound: 0.0005 degree. */
#define BOUND 8.7e-6
/* Rotation angle between a unit quaternion and its Q14 rounding, renormalised: 2^-13. */
#define Q14_TURN 0x1p-13

static const char *const seq_names[12] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX",
                                          "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ"};

static cardan_seq seq_of(int s)
{
    cardan_seq q = CARDAN_XYZ;
    (void)cardan_seq_parse(seq_names[s], &q);
    return q;
}

static int is_euler(int s)
{
    return seq_names[s][0] == seq_names[s][2];
}

/* ---- deterministic random numbers ---- */

static uint64_t rng_state = 0x9E3779B97F4A7C15u;

static uint64_t rng_next(void)
{
    uint64_t x = rng_state;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    rng_state = x;
    return x;
}

/* Uniform in [0, 1). */
static ld rng_unit(void)
{
    return (ld)(rng_next() >> 11) * 0x1p-53L;
}

static ld rng_range(ld lo, ld hi)
{
    return lo + (hi - lo) * rng_unit();
}

static ld rng_normal(void)
{
    ld u = rng_unit();
    while (u <= 0.0L) {
        u = rng_unit();
    }
    return sqrtl(-2.0L * logl(u)) * cosl(2.0L * REF_PI * rng_unit());
}

/* Haar-uniform unit quaternion. */
static void rng_quat(ld q[4])
{
    ld n = 0.0L;
    for (int i = 0; i < 4; i++) {
        q[i] = rng_normal();
        n += q[i] * q[i];
    }
    n = sqrtl(n);
    for (int i = 0; i < 4; i++) {
        q[i] /= n;
    }
}

/* ---- conversions written independently of the library ---- */

/* BAM32 to radians, INT32_MIN as +pi. */
static ld bam_ld(int32_t b)
{
    if (b == INT32_MIN) {
        return REF_PI;
    }
    return (ld)b * REF_PI / 2147483648.0L;
}

static ld bam64_ld(int64_t b)
{
    return (ld)b * REF_PI / 2147483648.0L;
}

static int32_t q30_ld(ld x)
{
    return (int32_t)llroundl(x * 1073741824.0L);
}

static void matrix_q30(ld t[3][3], int32_t q[9])
{
    for (int i = 0; i < 9; i++) {
        q[i] = q30_ld(t[i / 3][i % 3]);
    }
}

/* The Q30 matrix as doubles (exact). */
static void matrix_dbl(const int32_t q[9], double d[9])
{
    for (int i = 0; i < 9; i++) {
        d[i] = (double)q[i] * 0x1p-30;
    }
}

/* T of a quaternion (w, x, y, z), normalised: the transpose of the usual active R(q). */
static void quat_matrix_ld(const ld qin[4], ld t[3][3])
{
    ld n = sqrtl(qin[0] * qin[0] + qin[1] * qin[1] + qin[2] * qin[2] + qin[3] * qin[3]);
    const ld w = qin[0] / n;
    const ld x = qin[1] / n;
    const ld y = qin[2] / n;
    const ld z = qin[3] / n;
    const ld r[3][3] = {
        {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
        {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
        {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)},
    };
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            t[i][j] = r[j][i];
        }
    }
}

/* Unit quaternion of a rotation T (Shepperd on R = T^T), for building test inputs. */
static void matrix_quat_ld(ld t[3][3], ld q[4])
{
    const ld r00 = t[0][0];
    const ld r11 = t[1][1];
    const ld r22 = t[2][2];
    const ld tr = r00 + r11 + r22;
    /* R[i][j] = t[j][i] */
    if (tr >= r00 && tr >= r11 && tr >= r22) {
        const ld f = 2 * sqrtl(1 + tr);
        q[0] = f / 4;
        q[1] = (t[1][2] - t[2][1]) / f;
        q[2] = (t[2][0] - t[0][2]) / f;
        q[3] = (t[0][1] - t[1][0]) / f;
    } else if (r00 >= r11 && r00 >= r22) {
        const ld f = 2 * sqrtl(1 + r00 - r11 - r22);
        q[0] = (t[1][2] - t[2][1]) / f;
        q[1] = f / 4;
        q[2] = (t[0][1] + t[1][0]) / f;
        q[3] = (t[0][2] + t[2][0]) / f;
    } else if (r11 >= r22) {
        const ld f = 2 * sqrtl(1 - r00 + r11 - r22);
        q[0] = (t[2][0] - t[0][2]) / f;
        q[1] = (t[0][1] + t[1][0]) / f;
        q[2] = f / 4;
        q[3] = (t[1][2] + t[2][1]) / f;
    } else {
        const ld f = 2 * sqrtl(1 - r00 - r11 + r22);
        q[0] = (t[0][1] - t[1][0]) / f;
        q[1] = (t[0][2] + t[2][0]) / f;
        q[2] = (t[1][2] + t[2][1]) / f;
        q[3] = f / 4;
    }
}

/* ---- lock combinations, derived numerically from the convention ---- */

/* lock_sigma[s][u]: +1 if phi + psi is determined at the lower (u = 0) or upper lock, -1 for phi -
 * psi. */
static int lock_sigma[12][2];

static ld lock_theta(int s, int upper)
{
    if (is_euler(s)) {
        return upper ? REF_PI : 0.0L;
    }
    return upper ? REF_PI / 2 : -REF_PI / 2;
}

static ld mat_diff(ld a[3][3], ld b[3][3])
{
    ld m = 0.0L;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            m = fmaxl(m, fabsl(a[i][j] - b[i][j]));
        }
    }
    return m;
}

static void derive_locks(void)
{
    for (int s = 0; s < 12; s++) {
        for (int u = 0; u < 2; u++) {
            ld a[3][3];
            ld b[3][3];
            const ld th = lock_theta(s, u);
            ref_matrix(seq_names[s], 0.3L, th, 0.5L, a);
            /* phi + psi fixed: moving phi up and psi down leaves T unchanged */
            ref_matrix(seq_names[s], 0.4L, th, 0.4L, b);
            lock_sigma[s][u] = mat_diff(a, b) < 1e-15L ? 1 : -1;
        }
    }
}

/* sigma of the lock nearest theta (ties: the lower one, as documented). */
static int near_sigma(int s, ld theta)
{
    const int upper = is_euler(s) ? theta > REF_PI / 2 : theta > 0.0L;
    return lock_sigma[s][upper];
}

/*
 * sigma for the Q30 input m whose reference theta is theta: at the midpoint
 * between the locks (the sin theta entry t_KI, or for Eulerian sequences the
 * cos theta entry t_II, exactly zero) the lower lock, as documented.
 */
static int near_sigma_q(int s, ld theta, const int32_t m[9])
{
    const int i = seq_names[s][0] - 'X';
    const int k = seq_names[s][2] - 'X';
    const int entry = is_euler(s) ? m[3 * i + i] : m[3 * k + i];
    return entry == 0 ? lock_sigma[s][0] : near_sigma(s, theta);
}

/* |cos theta| (Cardanian) or |sin theta| (Eulerian). */
static ld lock_distance(int s, ld theta)
{
    return is_euler(s) ? fabsl(sinl(theta)) : fabsl(cosl(theta));
}

static int in_canonical_q(int s, const cardan_angles_q *a)
{
    if (is_euler(s)) {
        return a->theta >= 0 || a->theta == INT32_MIN;
    }
    return a->theta >= -CARDAN_BAM_HALF_PI && a->theta <= CARDAN_BAM_HALF_PI;
}

/* ---- error bookkeeping ---- */

typedef struct {
    double far3;   /* all three angles, c >= 1e-2 */
    double tc;     /* theta and combo, everywhere */
    double alt;    /* other set, c >= 1e-2 */
    double scaled; /* max of phi/psi error * c for CARDAN_LOCK_THRESHOLD_Q < c < 1e-2 */
    long n;
    long locked;
} err_acc;

/*
 * The documented accuracy (cardan_fixed.h), tighter than the issue's bound:
 * theta within DOC_A, phi and psi within DOC_A + DOC_B / c, the combination
 * within DOC_A near the lock (c < 0.25, taken from its own vector) and within
 * the sum of the phi and psi bounds elsewhere (phi + sigma psi there).  The
 * library switches at c = 0.2508 (from the matrix); below 0.24 the tighter
 * bound applies for sure.
 */
#define DOC_A 3e-8
#define DOC_B 2e-9

static double doc_combo(ld c)
{
    return c < 0.24L ? DOC_A : 2.0 * (DOC_A + DOC_B / (double)c);
}

/*
 * The documented accuracy of cardan_angles_from_quat_q14/_q30 (cardan_fixed.h):
 * theta within QDOC_T, the combination within QDOC_C, phi and psi within QDOC_A
 * (Q14) or QDOC_A + QDOC_B / c (Q30); its atan2 kernel within QDOC_K rad, its
 * lengths within a relative QDOC_L.
 */
#define QDOC_T 2e-7
#define QDOC_C 1.5e-7
#define QDOC_K 2.6e-8
#define QDOC_L 7e-8
#define QDOC_A 1e-7
#define QDOC_B 3e-9
/* Lock-distance band around the threshold in which the two paths may disagree on the flag. */
#define LOCK_HAIR 2e-8

/*
 * Extracts the Q30 matrix q in sequence s and compares with the long-double
 * reference of q's nearest rotation.  combo_ref (if not NULL) overrides the
 * reference combination (for inputs built at the lock).
 */
static void check_one(int s, const int32_t q[9], const ld *combo_ref, err_acc *e, const char *what)
{
    cardan_angles_q a;
    cardan_angles_q b;
    const cardan_status st = cardan_angles_from_matrix_q30(seq_of(s), q, &a, &b);
    CHECK(st == CARDAN_OK, "%s %s: status %d", what, seq_names[s], st);
    if (st != CARDAN_OK) {
        return;
    }
    double d[9];
    matrix_dbl(q, d);
    ld p[3][3];
    ref_polar(d, p);
    ld r[3];
    ref_angles(seq_names[s], p, r);
    const ld c = lock_distance(s, r[1]);
    const int sigma = near_sigma_q(s, r[1], q);
    e->n++;
    CHECK(in_canonical_q(s, &a), "%s %s: theta out of range %ld", what, seq_names[s],
          (long)a.theta);
    /* the combination holds exactly, and the lock split is psi = 0 */
    const uint32_t sum =
        (uint32_t)((uint32_t)a.phi + (uint32_t)(sigma > 0 ? a.psi : -(int64_t)a.psi));
    if (c > 4e-5L) {
        CHECK(sum == (uint32_t)a.combo, "%s %s: phi %+d psi != combo", what, seq_names[s], sigma);
    }
    const ld cref = combo_ref != NULL ? *combo_ref : r[0] + (ld)sigma * r[2];
    const double dt = ref_angdiff(bam_ld(a.theta), r[1]);
    const double dc = ref_angdiff(bam_ld(a.combo), cref);
    e->tc = fmax(e->tc, fmax(dt, dc));
    CHECK(dt <= BOUND && dc <= BOUND, "%s %s: theta err %.3g combo err %.3g (c %.3Lg)", what,
          seq_names[s], dt, dc, c);
    CHECK(dt <= DOC_A && dc <= doc_combo(c),
          "%s %s: theta err %.3g combo err %.3g above the documented %g, %g", what, seq_names[s],
          dt, dc, DOC_A, doc_combo(c));
    /* lock flag: set well inside the threshold, clear well outside */
    const ld thr = (ld)CARDAN_LOCK_THRESHOLD_Q * 0x1p-30L;
    if (c < 0.5L * thr) {
        CHECK(a.lock != CARDAN_LOCK_NONE, "%s %s: lock not flagged (c %.3Lg)", what, seq_names[s],
              c);
    }
    if (c > 2.0L * thr) {
        CHECK(a.lock == CARDAN_LOCK_NONE, "%s %s: lock flagged at c %.3Lg", what, seq_names[s], c);
    }
    if (a.lock != CARDAN_LOCK_NONE) {
        e->locked++;
        CHECK((a.lock == CARDAN_LOCK_SUM) == (sigma > 0), "%s %s: lock kind", what, seq_names[s]);
        CHECK(a.psi == 0 && a.phi == a.combo, "%s %s: lock split", what, seq_names[s]);
        CHECK(b.lock == a.lock && b.alt == 1, "%s %s: alt lock", what, seq_names[s]);
        return;
    }
    const double dp = ref_angdiff(bam_ld(a.phi), r[0]);
    const double ds = ref_angdiff(bam_ld(a.psi), r[2]);
    CHECK(fmax(dp, ds) <= DOC_A + DOC_B / (double)c,
          "%s %s: phi/psi err %.3g at c %.3Lg above the documented bound", what, seq_names[s],
          fmax(dp, ds), c);
    if (c >= 1e-2L) {
        const double d3 = fmax(dt, fmax(dp, ds));
        e->far3 = fmax(e->far3, d3);
        CHECK(d3 <= BOUND, "%s %s: far err phi %.3g theta %.3g psi %.3g", what, seq_names[s], dp,
              dt, ds);
        const ld rth = is_euler(s) ? -r[1] : REF_PI - r[1];
        const double da = fmax(
            ref_angdiff(bam_ld(b.phi), r[0] + REF_PI),
            fmax(ref_angdiff(bam_ld(b.theta), rth), ref_angdiff(bam_ld(b.psi), r[2] + REF_PI)));
        e->alt = fmax(e->alt, da);
        CHECK(da <= BOUND && b.alt == 1 && b.combo == a.combo, "%s %s: alt err %.3g", what,
              seq_names[s], da);
    } else {
        e->scaled = fmax(e->scaled, fmax(dp, ds) * (double)c);
    }
}

static void report(const char *what, const err_acc *e)
{
    test_figure(what,
                "%ld matrices (%ld locked): far(3 angles) %.3g rad, theta/combo %.3g rad, "
                "alt %.3g rad, near-lock phi/psi err*c %.3g",
                e->n, e->locked, e->far3, e->tc, e->alt, e->scaled);
}

/* ---- accuracy ---- */

static void test_random_million(void)
{
    err_acc e = {0, 0, 0, 0, 0, 0};
    rng_state = 0x1234567887654321u;
    for (long n = 0; n < 1000000; n++) {
        ld q[4];
        rng_quat(q);
        ld t[3][3];
        quat_matrix_ld(q, t);
        int32_t m[9];
        matrix_q30(t, m);
        check_one((int)(n % 12), m, NULL, &e, "random");
    }
    report("random (1e6, 12 sequences)", &e);
}

static void test_grid(void)
{
    err_acc e = {0, 0, 0, 0, 0, 0};
    for (int s = 0; s < 12; s++) {
        const int eu = is_euler(s);
        for (int i = -11; i <= 12; i++) {
            for (int j = 0; j <= 24; j++) {
                for (int k = -11; k <= 12; k++) {
                    const ld phi = (ld)i * REF_PI / 12;
                    const ld psi = (ld)k * REF_PI / 12;
                    const ld theta = eu ? (ld)j * REF_PI / 24 : ((ld)j - 12) * REF_PI / 24;
                    ld t[3][3];
                    ref_matrix(seq_names[s], phi, theta, psi, t);
                    int32_t m[9];
                    matrix_q30(t, m);
                    /* theta 0 or pi (Euler), -pi/2 or pi/2 (Cardan): j 0 or 24 for both */
                    const int at_lock = j == 0 || j == 24;
                    if (at_lock) {
                        const int sigma = lock_sigma[s][j == 24];
                        const ld combo = phi + (ld)sigma * psi;
                        check_one(s, m, &combo, &e, "grid");
                        cardan_angles_q a;
                        (void)cardan_angles_from_matrix_q30(seq_of(s), m, &a, NULL);
                        const int32_t th_exact =
                            eu ? (j == 24 ? INT32_MIN : 0)
                               : (j == 24 ? CARDAN_BAM_HALF_PI : -CARDAN_BAM_HALF_PI);
                        CHECK(a.theta == th_exact, "grid %s: theta %ld not exact at the lock",
                              seq_names[s], (long)a.theta);
                    } else {
                        check_one(s, m, NULL, &e, "grid");
                    }
                }
            }
        }
        /* the identity gives exact zeros (Eulerian: theta = 0 is the lock) */
        const int32_t id[9] = {CARDAN_Q30_ONE, 0, 0, 0, CARDAN_Q30_ONE, 0, 0, 0, CARDAN_Q30_ONE};
        cardan_angles_q a;
        CHECK(cardan_angles_from_matrix_q30(seq_of(s), id, &a, NULL) == CARDAN_OK && a.phi == 0 &&
                  a.theta == 0 && a.psi == 0 && a.combo == 0,
              "%s identity not exact", seq_names[s]);
    }
    report("grid (15 x 7.5 x 15 degrees)", &e);
}

static void test_near_lock(void)
{
    static const ld deltas[] = {1e-2L, 1e-3L, 1e-4L, 6e-5L, 3e-5L, 1.5e-5L, 1e-6L, 1e-9L, 0.0L};
    err_acc e = {0, 0, 0, 0, 0, 0};
    rng_state = 0x5555AAAA5555AAAAu;
    for (int s = 0; s < 12; s++) {
        for (size_t d = 0; d < sizeof deltas / sizeof deltas[0]; d++) {
            for (int u = 0; u < 2; u++) {
                for (int n = 0; n < 300; n++) {
                    const ld phi = rng_range(-REF_PI, REF_PI);
                    const ld psi = rng_range(-REF_PI, REF_PI);
                    const ld side = (n & 1) ? 1.0L : -1.0L;
                    /* move towards the inside of the canonical range, or out of it */
                    ld theta = lock_theta(s, u) + (u ? -1.0L : 1.0L) * side * deltas[d];
                    ld t[3][3];
                    ref_matrix(seq_names[s], phi, theta, psi, t);
                    int32_t m[9];
                    matrix_q30(t, m);
                    if (deltas[d] == 0.0L) {
                        const ld combo = phi + (ld)lock_sigma[s][u] * psi;
                        check_one(s, m, &combo, &e, "lock");
                    } else {
                        check_one(s, m, NULL, &e, "near-lock");
                    }
                }
            }
        }
    }
    report("near lock (delta 1e-2 .. 0)", &e);
}

/* ---- shared vectors ---- */

static void test_shared_vectors(void)
{
    err_acc e = {0, 0, 0, 0, 0, 0};
    double vs_file = 0.0;
    long rows = 0;
    long singular = 0;
    for (int s = 0; s < 12; s++) {
        char rel[64];
        char path[512];
        snprintf(rel, sizeof rel, "vectors/vectors_%s.csv", seq_names[s]);
        FILE *f = test_open_shared(rel, path, sizeof path);
        if (f == NULL) {
            test_skip("shared vectors not found (set CARDAN_SHARED_DIR)");
            return;
        }
        char line[2048];
        long lineno = 0;
        while (fgets(line, sizeof line, f) != NULL) {
            lineno++;
            if (lineno == 1) {
                continue;
            }
            ref_vector v;
            if (!ref_vector_parse(line, &v)) {
                CHECK(0, "%s:%ld unparsable", path, lineno);
                continue;
            }
            rows++;
            int32_t m[9];
            CHECK(cardan_matrix_to_q30(v.t, m) == CARDAN_OK, "%s:%ld conversion", path, lineno);
            /* the file's combination (of the unquantised row) and its lock kind */
            const ld combo = v.combo;
            check_one(s, m, &combo, &e, v.family);
            cardan_angles_q a;
            if (cardan_angles_from_matrix_q30(seq_of(s), m, &a, NULL) != CARDAN_OK) {
                continue;
            }
            if (v.dsing < 1.0 && a.lock != CARDAN_LOCK_NONE) {
                CHECK((a.lock == CARDAN_LOCK_SUM) == v.combo_sum, "%s:%ld lock kind", path, lineno);
            }
            if (v.singular) {
                singular++;
                CHECK(a.lock != CARDAN_LOCK_NONE && a.psi == 0 && a.phi == a.combo,
                      "%s:%ld exact lock not flagged/split", path, lineno);
                CHECK(ref_angdiff(bam_ld(a.theta), v.theta) <= BOUND, "%s:%ld singular theta", path,
                      lineno);
            }
            if (v.dsing > 1e-2 && strncmp(v.family, "perturbed", 9) != 0) {
                /* against the file's 50-digit reference of the unquantised row */
                const double d3 = fmax(
                    ref_angdiff(bam_ld(a.phi), v.phi),
                    fmax(ref_angdiff(bam_ld(a.theta), v.theta), ref_angdiff(bam_ld(a.psi), v.psi)));
                vs_file = fmax(vs_file, d3);
                CHECK(d3 <= BOUND, "%s:%ld vs file %.3g", path, lineno, d3);
            }
        }
        fclose(f);
    }
    report("shared vectors (Q30)", &e);
    test_figure("shared vectors vs the file's reference", "%ld rows (%ld singular): far %.3g rad",
                rows, singular, vs_file);
}

/* ---- nearest rotation ---- */

static void test_not_quite_rotation(void)
{
    /* a symmetric stretch I + eps S moves the matrix off orthonormal by about 2 eps */
    err_acc e = {0, 0, 0, 0, 0, 0};
    rng_state = 0x0F0F0F0F12345678u;
    for (int n = 0; n < 20000; n++) {
        ld q[4];
        rng_quat(q);
        ld t[3][3];
        quat_matrix_ld(q, t);
        ld sym[3][3];
        const ld eps = rng_range(1e-7L, 2e-4L);
        for (int i = 0; i < 3; i++) {
            for (int j = i; j < 3; j++) {
                sym[i][j] = sym[j][i] = (i == j ? 1.0L : 0.0L) + eps * rng_range(-1, 1);
            }
        }
        ld out[3][3];
        ref_mul(sym, t, out);
        int32_t m[9];
        matrix_q30(out, m);
        check_one(n % 12, m, NULL, &e, "stretched");
    }
    report("stretched matrices (deviation up to 8e-4)", &e);
}

/* 1 when all six deviations of t (|r1|^2 - 1, |r2|^2 - 1, r1.r2, r1 x r2 - r3) are within
 * 8 Q30 LSB, exactly (128-bit integers). */
static int deviations_within_8(const int32_t t[9])
{
    __extension__ typedef __int128 i128; /* GCC and Clang on 64-bit hosts */
    const i128 one = (i128)1 << 60;
    const i128 d[6] = {
        (i128)t[0] * t[0] + (i128)t[1] * t[1] + (i128)t[2] * t[2] - one,
        (i128)t[3] * t[3] + (i128)t[4] * t[4] + (i128)t[5] * t[5] - one,
        (i128)t[0] * t[3] + (i128)t[1] * t[4] + (i128)t[2] * t[5],
        (i128)t[1] * t[5] - (i128)t[2] * t[4] - (i128)t[6] * ((i128)1 << 30),
        (i128)t[2] * t[3] - (i128)t[0] * t[5] - (i128)t[7] * ((i128)1 << 30),
        (i128)t[0] * t[4] - (i128)t[1] * t[3] - (i128)t[8] * ((i128)1 << 30),
    };
    for (int i = 0; i < 6; i++) {
        if (d[i] > ((i128)8 << 30) || d[i] < -((i128)8 << 30)) {
            return 0;
        }
    }
    return 1;
}

/*
 * The matrix check's 64-bit shortcut (hosts and cores with a 64-bit multiply
 * take it before the 32-bit deviation): its verdict is the exact predicate
 * "every deviation within 8 LSB" (against 128-bit integers), and whenever it
 * holds the 32-bit deviation is at most 15, so the shortcut takes only
 * matrices the full check would take as they are (DEV_SKIP = 16).  Rounded
 * rotations with every element moved by up to p LSB (p up to 12) put the
 * deviations on both sides of 8 LSB; random words, elements at and beyond the
 * tolerance and INT32_MIN must be refused without overflow (UBSan).
 */
static void test_deviation_shortcut(void)
{
    static const int32_t pmax[8] = {0, 1, 2, 3, 4, 6, 8, 12};
    static const int32_t edge[4] = {ELEM_MAX, ELEM_MAX + 1, INT32_MIN, -ELEM_MAX - 1};
    long n = 0;
    long wrong = 0;
    long taken = 0;
    long beyond = 0;
    long rounded_taken = 0;
    long rounded = 0;
    uint32_t worst = 0;
    uint32_t refused_best = UINT32_MAX;
    rng_state = 0x5DEECE66D1234567u;
    for (int k = 0; k < 600000; k++) {
        int32_t m[9];
        const int family = k % 6;
        if (family == 4) {
            for (int i = 0; i < 9; i++) {
                m[i] = (int32_t)(uint32_t)rng_next();
            }
        } else {
            ld q[4];
            rng_quat(q);
            ld t[3][3];
            quat_matrix_ld(q, t);
            matrix_q30(t, m);
            const int32_t p = family == 0 ? 0 : pmax[rng_next() % 8];
            for (int i = 0; i < 9 && p > 0; i++) {
                m[i] += (int32_t)(rng_next() % (uint64_t)(2 * p + 1)) - p;
            }
            if (family == 5) {
                m[rng_next() % 9] = edge[rng_next() % 4];
            }
        }
        int small = -1;
        const uint32_t dev = cardan_fixed_test_deviation(m, &small);
        const int exact = deviations_within_8(m);
        n++;
        wrong += small != exact;
        if (small == 1) {
            taken++;
            worst = dev > worst ? dev : worst;
            beyond += dev > 15u;
        } else if (dev <= 16u) {
            refused_best = dev < refused_best ? dev : refused_best;
        }
        if (family == 0) {
            rounded++;
            rounded_taken += small == 1;
        }
    }
    CHECK(wrong == 0, "%ld of %ld verdicts differ from the exact 128-bit predicate", wrong, n);
    CHECK(beyond == 0, "%ld matrices taken by the shortcut have a deviation above 15", beyond);
    CHECK(rounded_taken == rounded, "%ld of %ld rounded rotations missed the shortcut",
          rounded - rounded_taken, rounded);
    test_figure("deviation shortcut",
                "%ld matrices: %ld taken (largest 32-bit deviation among them %u LSB, bound 15); "
                "%ld of %ld rounded rotations taken; smallest deviation of a refused matrix "
                "that the full check takes as it is: %u LSB",
                n, taken, (unsigned)worst, rounded_taken, rounded, (unsigned)refused_best);
}

/* ---- quaternions ---- */

/* Largest element error (Q30 LSB) of the library's matrix against the normalised long-double one.
 */
static double quat_matrix_err_q30(const ld q[4], const int32_t t[9])
{
    ld r[3][3];
    quat_matrix_ld(q, r);
    ld m = 0.0L;
    for (int i = 0; i < 9; i++) {
        m = fmaxl(m, fabsl((ld)t[i] - r[i / 3][i % 3] * 1073741824.0L));
    }
    return (double)m;
}

static void test_quat_matrix(void)
{
    double w30 = 0.0;
    double w14 = 0.0;
    rng_state = 0xDEADBEEFCAFEF00Du;
    for (int n = 0; n < 100000; n++) {
        ld q[4];
        rng_quat(q);
        /* any scale: unit, small, large, raw */
        static const ld scales30[] = {1.0L, 0.37L, 1.99L, 1e-3L, 1e-7L};
        static const ld scales14[] = {1.0L, 0.5L, 1.99L, 0.01L};
        const ld s30 = scales30[n % 5];
        const ld s14 = scales14[n % 4];
        int32_t q30[4];
        int16_t q14[4];
        ld g30[4];
        ld g14[4];
        for (int i = 0; i < 4; i++) {
            q30[i] = q30_ld(q[i] * s30);
            q14[i] = (int16_t)llroundl(q[i] * s14 * 16384.0L);
            g30[i] = (ld)q30[i];
            g14[i] = (ld)q14[i];
        }
        int32_t t[9];
        if (g30[0] != 0 || g30[1] != 0 || g30[2] != 0 || g30[3] != 0) {
            CHECK(cardan_matrix_from_quat_q30(q30, t) == CARDAN_OK, "q30 status");
            w30 = fmax(w30, quat_matrix_err_q30(g30, t));
        }
        if (g14[0] != 0 || g14[1] != 0 || g14[2] != 0 || g14[3] != 0) {
            CHECK(cardan_matrix_from_quat_q14(q14, t) == CARDAN_OK, "q14 status");
            w14 = fmax(w14, quat_matrix_err_q30(g14, t));
        }
    }
    CHECK(w30 <= 3.0 && w14 <= 3.0, "quaternion matrix errors %.3g / %.3g LSB", w30, w14);
    /* extremes and exact cases */
    static const int16_t e14[][4] = {
        {16384, 0, 0, 0},
        {0, 16384, 0, 0},
        {0, 0, 0, -16384},
        {1, 0, 0, 0},
        {-32768, -32768, -32768, -32768},
        {32767, -32768, 1, 0},
        {0, 0, 1, 1},
        {3, -1, 2, 7},
    };
    for (size_t k = 0; k < sizeof e14 / sizeof e14[0]; k++) {
        int32_t t[9];
        const ld g[4] = {e14[k][0], e14[k][1], e14[k][2], e14[k][3]};
        CHECK(cardan_matrix_from_quat_q14(e14[k], t) == CARDAN_OK, "q14 extreme %zu", k);
        const double err = quat_matrix_err_q30(g, t);
        w14 = fmax(w14, err);
        CHECK(err <= 3.0, "q14 extreme %zu: %.3g LSB", k, err);
    }
    static const int32_t e30[][4] = {
        {INT32_MIN, INT32_MIN, INT32_MIN, INT32_MIN},
        {INT32_MAX, 0, 0, INT32_MIN},
        {0, 0, 0, 1},
        {1073741824, 0, 0, 0},
        {5, -3, 0, 0},
    };
    for (size_t k = 0; k < sizeof e30 / sizeof e30[0]; k++) {
        int32_t t[9];
        const ld g[4] = {e30[k][0], e30[k][1], e30[k][2], e30[k][3]};
        CHECK(cardan_matrix_from_quat_q30(e30[k], t) == CARDAN_OK, "q30 extreme %zu", k);
        const double err = quat_matrix_err_q30(g, t);
        w30 = fmax(w30, err);
        CHECK(err <= 3.0, "q30 extreme %zu: %.3g LSB", k, err);
    }
    int32_t t[9];
    (void)cardan_matrix_from_quat_q14(e14[0], t);
    CHECK(t[0] == CARDAN_Q30_ONE && t[4] == CARDAN_Q30_ONE && t[8] == CARDAN_Q30_ONE && t[1] == 0 &&
              t[2] == 0 && t[3] == 0 && t[5] == 0 && t[6] == 0 && t[7] == 0,
          "identity not exact");
    (void)cardan_matrix_from_quat_q14(e14[1], t);
    CHECK(t[0] == CARDAN_Q30_ONE && t[4] == -CARDAN_Q30_ONE && t[8] == -CARDAN_Q30_ONE,
          "180 degrees about x not exact");
    test_figure("quaternion -> Q30 matrix", "worst element error Q30 %.3g LSB, Q14 %.3g LSB", w30,
                w14);
}

/* Angles of the orientation from a Q14 quaternion against the unquantised truth. */
static void test_quat_q14_bound(void)
{
    double wt = 0.0;
    double wc = 0.0;
    double wp = 0.0; /* phi/psi error * c, c >= 1e-2 */
    double same = 0.0;
    rng_state = 0x0123456789ABCDEFu;
    for (int n = 0; n < 200000; n++) {
        const int s = n % 12;
        ld q[4];
        if (n % 4 == 0) {
            /* near the lock, where the bound on phi/psi does not hold but on theta/combo does */
            ld t0[3][3];
            const ld th = lock_theta(s, n % 8 == 0) + (is_euler(s) && n % 8 != 0 ? 1 : -1) *
                                                          (n % 8 == 0 ? 1 : -1) *
                                                          rng_range(0, 1e-3L);
            ref_matrix(seq_names[s], rng_range(-REF_PI, REF_PI), th, rng_range(-REF_PI, REF_PI),
                       t0);
            matrix_quat_ld(t0, q);
        } else {
            rng_quat(q);
        }
        ld t[3][3];
        quat_matrix_ld(q, t);
        ld r[3];
        ref_angles(seq_names[s], t, r);
        const ld c = lock_distance(s, r[1]);
        int16_t q14[4];
        ld g[4];
        for (int i = 0; i < 4; i++) {
            q14[i] = (int16_t)llroundl(q[i] * 16384.0L);
            g[i] = (ld)q14[i];
        }
        int32_t m[9];
        cardan_angles_q a;
        CHECK(cardan_matrix_from_quat_q14(q14, m) == CARDAN_OK &&
                  cardan_angles_from_matrix_q30(seq_of(s), m, &a, NULL) == CARDAN_OK,
              "q14 status");
        /* the implementation alone: against the reference of the quantised quaternion */
        ld tq[3][3];
        quat_matrix_ld(g, tq);
        ld rq[3];
        ref_angles(seq_names[s], tq, rq);
        const double dtq = ref_angdiff(bam_ld(a.theta), rq[1]);
        same = fmax(same, dtq);
        CHECK(dtq <= BOUND, "q14 theta vs quantised reference %.3g", dtq);
        /* end to end: against the orientation before quantisation */
        const double dt = ref_angdiff(bam_ld(a.theta), r[1]);
        /* the combination of the lock nearest the measured theta (the two differ near the
         * midpoint between the locks, which the quantisation may cross) */
        const int sigma = near_sigma(s, bam_ld(a.theta));
        const double dc = ref_angdiff(bam_ld(a.combo), r[0] + (ld)sigma * r[2]);
        wt = fmax(wt, dt / Q14_TURN);
        wc = fmax(wc, dc / (M_SQRT2 * Q14_TURN));
        CHECK(dt <= 1.001 * Q14_TURN + 2e-8, "q14 theta err %.3g > bound", dt);
        CHECK(dc <= 1.001 * M_SQRT2 * Q14_TURN + 2e-8, "q14 combo err %.3g > bound", dc);
        if (c >= 1e-2L && a.lock == CARDAN_LOCK_NONE) {
            const double dp =
                fmax(ref_angdiff(bam_ld(a.phi), r[0]), ref_angdiff(bam_ld(a.psi), r[2]));
            const double rel = dp * (double)c / Q14_TURN;
            wp = fmax(wp, rel);
            CHECK(dp <= 1.02 * Q14_TURN / (double)c + 2e-7, "q14 phi/psi err %.3g at c %.3Lg", dp,
                  c);
            const double dsame =
                fmax(ref_angdiff(bam_ld(a.phi), rq[0]), ref_angdiff(bam_ld(a.psi), rq[2]));
            same = fmax(same, dsame);
            CHECK(dsame <= BOUND, "q14 phi/psi vs quantised reference %.3g", dsame);
        }
    }
    test_figure("Q14 quaternion input, worst error / bound",
                "theta %.3f of 2^-13, combo %.3f of sqrt(2) 2^-13, phi/psi %.3f of 2^-13/c; "
                "vs the quantised input %.3g rad",
                wt, wc, wp, same);
}

/* ---- joints ---- */

static void test_joints(void)
{
    double w30 = 0.0;
    double wq30 = 0.0;
    double wq14 = 0.0;
    rng_state = 0xABCDEF0123456789u;
    for (int n = 0; n < 60000; n++) {
        const int s = n % 12;
        ld qp[4];
        ld qd[4];
        rng_quat(qp);
        rng_quat(qd);
        ld tp[3][3];
        ld td[3][3];
        quat_matrix_ld(qp, tp);
        quat_matrix_ld(qd, td);
        int32_t mp[9];
        int32_t md[9];
        matrix_q30(tp, mp);
        matrix_q30(td, md);
        /* reference: T_D/P = T_D/G T_P/G^T of the quantised matrices' nearest rotations */
        double dp[9];
        double dd[9];
        matrix_dbl(mp, dp);
        matrix_dbl(md, dd);
        ld pp[3][3];
        ld pd[3][3];
        ref_polar(dp, pp);
        ref_polar(dd, pd);
        ld ptr[3][3];
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) {
                ptr[i][j] = pp[j][i];
            }
        }
        ld j3[3][3];
        ref_mul(pd, ptr, j3);
        ld r[3];
        ref_angles(seq_names[s], j3, r);
        const ld c = lock_distance(s, r[1]);
        cardan_angles_q a;
        CHECK(cardan_joint_angles_q30(seq_of(s), mp, md, &a, NULL) == CARDAN_OK, "joint status");
        if (c >= 1e-2L) {
            const double d3 =
                fmax(ref_angdiff(bam_ld(a.phi), r[0]),
                     fmax(ref_angdiff(bam_ld(a.theta), r[1]), ref_angdiff(bam_ld(a.psi), r[2])));
            w30 = fmax(w30, d3);
            CHECK(d3 <= BOUND, "joint q30 matrices %.3g", d3);
        }
        /* from quaternions: Q30 against the quantised quaternions, Q14 against the truth */
        int32_t p30[4];
        int32_t d30[4];
        int16_t p14[4];
        int16_t d14[4];
        ld gp[4];
        ld gd[4];
        for (int i = 0; i < 4; i++) {
            p30[i] = q30_ld(qp[i]);
            d30[i] = q30_ld(qd[i]);
            p14[i] = (int16_t)llroundl(qp[i] * 16384.0L);
            d14[i] = (int16_t)llroundl(qd[i] * 16384.0L);
            gp[i] = (ld)p30[i];
            gd[i] = (ld)d30[i];
        }
        quat_matrix_ld(gp, tp);
        quat_matrix_ld(gd, td);
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) {
                ptr[i][j] = tp[j][i];
            }
        }
        ref_mul(td, ptr, j3);
        ld rq[3];
        ref_angles(seq_names[s], j3, rq);
        cardan_angles_q b;
        CHECK(cardan_joint_angles_quat_q30(seq_of(s), p30, d30, &b, NULL) == CARDAN_OK,
              "joint q30 status");
        cardan_angles_q h;
        CHECK(cardan_joint_angles_quat_q14(seq_of(s), p14, d14, &h, NULL) == CARDAN_OK,
              "joint q14 status");
        const ld cq = lock_distance(s, rq[1]);
        if (cq >= 1e-2L) {
            const double d3 =
                fmax(ref_angdiff(bam_ld(b.phi), rq[0]),
                     fmax(ref_angdiff(bam_ld(b.theta), rq[1]), ref_angdiff(bam_ld(b.psi), rq[2])));
            wq30 = fmax(wq30, d3);
            CHECK(d3 <= BOUND, "joint q30 quaternions %.3g", d3);
        }
        /* Q14: two quantised inputs, twice the turn of one */
        const double dt = ref_angdiff(bam_ld(h.theta), r[1]);
        wq14 = fmax(wq14, dt / (2 * Q14_TURN));
        CHECK(dt <= 2.002 * Q14_TURN + 2e-8, "joint q14 theta err %.3g", dt);
        if (c >= 1e-2L) {
            const double dps =
                fmax(ref_angdiff(bam_ld(h.phi), r[0]), ref_angdiff(bam_ld(h.psi), r[2]));
            CHECK(dps <= 2.04 * Q14_TURN / (double)c + 2e-7, "joint q14 phi/psi err %.3g", dps);
        }
    }
    test_figure("joint angles",
                "Q30 matrices %.3g rad, Q30 quaternions %.3g rad (far), Q14 "
                "theta %.3f of 2^-12",
                w30, wq30, wq14);
    /* P = identity: the joint angles are D's own (the joint path extracts
     * from the scaled product quaternion: equal within the sum of both paths'
     * documented bounds, theta QDOC_T + DOC_A, phi and psi QDOC_A + DOC_A +
     * (QDOC_B + DOC_B) / c, here c = |cos theta| = 0.978: 157 and 92 BAM32
     * units) */
    const int16_t one[4] = {CARDAN_Q14_ONE, 0, 0, 0};
    const int16_t d[4] = {9000, -7000, 5000, 8000};
    int32_t t[9];
    cardan_angles_q a;
    cardan_angles_q b;
    (void)cardan_matrix_from_quat_q14(d, t);
    CHECK(cardan_angles_from_matrix_q30(CARDAN_ZXY, t, &a, NULL) == CARDAN_OK &&
              cardan_joint_angles_quat_q14(CARDAN_ZXY, one, d, &b, NULL) == CARDAN_OK,
          "status");
    const ld bam_rad = REF_PI * 0x1p-31L;
    const ld cj = fabsl(cosl(bam_ld(a.theta)));
    const ld lim_t = (QDOC_T + DOC_A) / bam_rad;
    const ld lim_p = (QDOC_A + DOC_A + (QDOC_B + DOC_B) / cj) / bam_rad;
    const ld dphi = fabsl((ld)(int32_t)((uint32_t)a.phi - (uint32_t)b.phi));
    const ld dth = fabsl((ld)(int32_t)((uint32_t)a.theta - (uint32_t)b.theta));
    const ld dpsi = fabsl((ld)(int32_t)((uint32_t)a.psi - (uint32_t)b.psi));
    CHECK(cj > 0.9L && dth <= lim_t && dphi <= lim_p && dpsi <= lim_p,
          "joint with identity proximal differs: %.0Lf %.0Lf %.0Lf BAM32 (limits %.0Lf, %.0Lf)",
          dphi, dth, dpsi, lim_p, lim_t);
}

/* ---- tracker ---- */

static void track_path(int s, int samples, void (*path)(int k, ld ang[3]), double *worst,
                       cardan_angles_q64 *last)
{
    cardan_tracker_q tr;
    CHECK(cardan_tracker_init_q(&tr, seq_of(s)) == CARDAN_OK, "init");
    for (int k = 0; k < samples; k++) {
        ld ang[3];
        path(k, ang);
        ld t[3][3];
        ref_matrix(seq_names[s], ang[0], ang[1], ang[2], t);
        int32_t m[9];
        matrix_q30(t, m);
        cardan_angles_q64 o;
        CHECK(cardan_tracker_update_q(&tr, m, &o) == CARDAN_OK, "update %d", k);
        const double dt = (double)fabsl(bam64_ld(o.theta) - ang[1]);
        const ld c = lock_distance(s, ang[1]);
        CHECK(dt <= BOUND, "%s sample %d theta %.3g", seq_names[s], k, dt);
        if (c >= 1e-2L) {
            const double d3 = fmax(dt, fmax((double)fabsl(bam64_ld(o.phi) - ang[0]),
                                            (double)fabsl(bam64_ld(o.psi) - ang[2])));
            *worst = fmax(*worst, d3);
            CHECK(d3 <= BOUND, "%s sample %d: err %.3g (phi %.6Lf vs %.6Lf)", seq_names[s], k, d3,
                  bam64_ld(o.phi), ang[0]);
        }
        *last = o;
    }
}

static void path_somersault(int k, ld a[3])
{
    a[0] = (ld)k * 6 * REF_PI / 600; /* three turns */
    a[1] = 0.2L;
    a[2] = -0.3L + 0.001L * k;
}

static void path_over_half_pi(int k, ld a[3])
{
    a[0] = 0.3L;
    a[1] = 0.0005L + 0.005L * k; /* 0 .. 2.5 rad, past pi/2 */
    a[2] = -0.4L;
}

static void path_euler_through_zero(int k, ld a[3])
{
    a[0] = 1.0L - 0.002L * k;
    a[1] = 0.5L - 0.0031L * k; /* 0.5 .. -0.5, past the lock at 0 */
    a[2] = 2.0L + 0.004L * k;
}

static void test_tracker_paths(void)
{
    double worst = 0.0;
    cardan_angles_q64 o;
    track_path(0, 601, path_somersault, &worst, &o);
    CHECK(llabs(o.phi - 3 * ((int64_t)1 << 32)) < 10000, "somersault end %lld", (long long)o.phi);
    CHECK(cardan_bam64_to_cdeg32(o.phi) == 108000, "somersault end in cdeg %ld",
          (long)cardan_bam64_to_cdeg32(o.phi));
    track_path(0, 501, path_over_half_pi, &worst, &o);
    CHECK(o.alt == 1 && o.theta > CARDAN_BAM_HALF_PI, "theta did not pass pi/2");
    track_path(10, 323, path_euler_through_zero, &worst, &o);
    CHECK(o.alt == 1 && o.theta < 0, "Eulerian theta did not pass 0");
    track_path(5, 601, path_somersault, &worst, &o);
    test_figure("tracker paths", "worst error %.3g rad (c >= 1e-2)", worst);
}

static void test_tracker_lock(void)
{
    /* XYZ through theta = pi/2 exactly at sample 50, with phi and psi moving */
    cardan_tracker_q tr;
    CHECK(cardan_tracker_init_q(&tr, CARDAN_XYZ) == CARDAN_OK, "init");
    cardan_angles_q64 prev = {0, 0, 0, 0, CARDAN_LOCK_NONE, 0};
    int locks = 0;
    for (int k = 0; k <= 100; k++) {
        const ld phi = 0.2L + 0.01L * k;
        const ld theta = REF_PI / 2 + 0.01L * (k - 50);
        const ld psi = -0.1L + 0.005L * k;
        ld t[3][3];
        ref_matrix("XYZ", phi, theta, psi, t);
        int32_t m[9];
        matrix_q30(t, m);
        cardan_angles_q64 o;
        CHECK(cardan_tracker_update_q(&tr, m, &o) == CARDAN_OK, "update %d", k);
        CHECK((double)fabsl(bam64_ld(o.theta) - theta) <= BOUND, "theta at %d", k);
        if (k == 50) {
            locks++;
            CHECK(o.lock == CARDAN_LOCK_SUM, "lock not flagged at the lock");
            CHECK(o.psi == prev.psi, "psi not kept at the lock");
            CHECK((uint32_t)(uint64_t)(o.phi + o.psi) == (uint32_t)o.combo, "phi + psi != combo");
            CHECK((double)fabsl(bam64_ld(o.phi + o.psi) - (phi + psi)) <= BOUND,
                  "combination at the lock");
        } else {
            CHECK(o.lock == CARDAN_LOCK_NONE, "lock flagged at %d", k);
        }
        if (k < 49 || k > 51) {
            const double d =
                fmax((double)fabsl(bam64_ld(o.phi) - phi), (double)fabsl(bam64_ld(o.psi) - psi));
            CHECK(d <= BOUND, "sample %d off the path by %.3g", k, d);
        }
        if (k > 50) {
            CHECK(o.alt == 1, "other set not picked past the lock (%d)", k);
        }
        prev = o;
    }
    CHECK(locks == 1, "lock sample");
}

/* cardan_tracker_rebase_q: the history moved by exact multiples of 2^32 into (-2^31, 2^31],
 * and every later output exactly the unrebased tracker's minus whole turns (bit for bit). */
static void test_tracker_rebase_q(void)
{
    cardan_tracker_q a, b;
    CHECK(cardan_tracker_rebase_q(NULL) == CARDAN_ERR_ARG, "NULL");
    CHECK(cardan_tracker_init_q(&a, CARDAN_ZXZ) == CARDAN_OK &&
              cardan_tracker_init_q(&b, CARDAN_ZXZ) == CARDAN_OK,
          "init");
    CHECK(cardan_tracker_rebase_q(&a) == CARDAN_OK && a.started == 0, "no history: no-op");
    int bad = 0, outside = 0;
    for (int k = 0; k <= 4000; k++) {
        ld t[3][3];
        int32_t m[9];
        const ld phi = 2.0L * 3.14159265358979323846264338327950288L * 12.0L * k / 4000.0L + 0.3L;
        const ld psi = -2.0L * 3.14159265358979323846264338327950288L * 9.0L * k / 4000.0L;
        ref_matrix("ZXZ", phi, 0.8L + 0.5L * sinl(0.01L * k), psi, t);
        matrix_q30(t, m);
        cardan_angles_q64 oa = {0}, ob = {0};
        CHECK(cardan_tracker_update_q(&a, m, &oa) == CARDAN_OK &&
                  cardan_tracker_update_q(&b, m, &ob) == CARDAN_OK,
              "update %d", k);
        const int64_t d[3] = {ob.phi - oa.phi, ob.theta - oa.theta, ob.psi - oa.psi};
        for (int j = 0; j < 3; j++) {
            bad += (d[j] & 0xFFFFFFFFll) != 0;
        }
        if (k % 7 == 0) {
            CHECK(cardan_tracker_rebase_q(&a) == CARDAN_OK, "rebase");
            const int64_t h[3] = {a.phi, a.theta, a.psi};
            for (int j = 0; j < 3; j++) {
                outside += h[j] <= -((int64_t)1 << 31) || h[j] > ((int64_t)1 << 31);
            }
        }
        if (k == 4000) {
            CHECK(ob.phi > 11ll * ((int64_t)1 << 32) && ob.psi < -8ll * ((int64_t)1 << 32),
                  "unrebased: %lld %lld", (long long)ob.phi, (long long)ob.psi);
        }
    }
    CHECK(bad == 0 && outside == 0, "%d outputs not whole turns apart, %d history values outside",
          bad, outside);
}

static void test_tracker_reset_errors(void)
{
    cardan_tracker_q tr;
    CHECK(cardan_tracker_init_q(NULL, CARDAN_XYZ) == CARDAN_ERR_ARG, "init NULL");
    CHECK(cardan_tracker_init_q(&tr, (cardan_seq)12) == CARDAN_ERR_ARG, "init bad seq");
    CHECK(cardan_tracker_init_q(&tr, (cardan_seq)-1) == CARDAN_ERR_ARG, "init negative seq");
    cardan_tracker_reset_q(NULL);
    CHECK(cardan_tracker_init_q(&tr, CARDAN_XYZ) == CARDAN_OK, "init");
    ld t[3][3];
    int32_t m[9];
    cardan_angles_q64 o;
    /* two samples past pi/2, continuously: the second uses the other set */
    ref_matrix("XYZ", 0.1L, 1.5L, 0.2L, t);
    matrix_q30(t, m);
    CHECK(cardan_tracker_update_q(&tr, m, &o) == CARDAN_OK, "first");
    ref_matrix("XYZ", 0.1L, 1.7L, 0.2L, t);
    matrix_q30(t, m);
    CHECK(cardan_tracker_update_q(&tr, m, &o) == CARDAN_OK && o.alt == 1, "continuous set");
    /* an error keeps the history and leaves out untouched */
    int32_t bad[9];
    memcpy(bad, m, sizeof bad);
    bad[0] = INT32_MAX;
    cardan_angles_q64 sentinel;
    memset(&sentinel, 0x5A, sizeof sentinel);
    cardan_angles_q64 o2 = sentinel;
    CHECK(cardan_tracker_update_q(&tr, bad, &o2) == CARDAN_ERR_NOT_ROTATION, "bad matrix");
    CHECK(memcmp(&o2, &sentinel, sizeof o2) == 0, "out touched on error");
    CHECK(cardan_tracker_update_q(&tr, NULL, &o2) == CARDAN_ERR_ARG, "NULL matrix");
    CHECK(cardan_tracker_update_q(&tr, m, NULL) == CARDAN_ERR_ARG, "NULL out");
    CHECK(cardan_tracker_update_q(NULL, m, &o2) == CARDAN_ERR_ARG, "NULL tracker");
    CHECK(cardan_tracker_update_q(&tr, m, &o2) == CARDAN_OK && o2.alt == 1 && o2.theta == o.theta,
          "history lost after an error");
    /* after a reset: the canonical set again */
    cardan_tracker_reset_q(&tr);
    CHECK(cardan_tracker_update_q(&tr, m, &o2) == CARDAN_OK && o2.alt == 0 &&
              o2.theta < CARDAN_BAM_HALF_PI,
          "reset did not restart from the canonical set");
    /* update_angles: a canonical sample from elsewhere, and its argument checks */
    cardan_angles_q c;
    CHECK(cardan_angles_from_matrix_q30(CARDAN_XYZ, m, &c, NULL) == CARDAN_OK, "extract");
    const int64_t th_prev = o2.theta;
    CHECK(cardan_tracker_update_angles_q(&tr, &c, &o2) == CARDAN_OK && o2.theta == th_prev &&
              o2.alt == 0,
          "update_angles");
    CHECK(cardan_tracker_update_angles_q(&tr, NULL, &o2) == CARDAN_ERR_ARG, "NULL canon");
    CHECK(cardan_tracker_update_angles_q(NULL, &c, &o2) == CARDAN_ERR_ARG, "NULL tracker");
    CHECK(cardan_tracker_update_angles_q(&tr, &c, NULL) == CARDAN_ERR_ARG, "NULL out");
    c.lock = (cardan_lock)7;
    CHECK(cardan_tracker_update_angles_q(&tr, &c, &o2) == CARDAN_ERR_ARG, "bad lock value");
}

/* ---- angles directly from quaternions ---- */

/*
 * lock_probe[s][u][g]: T of the exactly locked orientation (phi = gamma, theta at lock u, psi =
 * 0) for gamma = 0, pi/2, pi, -pi/2.  Every T' with phi + sigma psi = gamma at lock u is such a
 * matrix, and for any T the trace of T_L(gamma)^T T is a + b cos gamma + c sin gamma, largest
 * at gamma = the combination of lock u (the scalar part of the relative quaternion is
 * cos(delta / 2) cos((combo - gamma) / 2)): the reference combination, well conditioned at
 * and near the lock, from matrices only.
 */
static ld lock_probe[12][2][4][3][3];

static void derive_lock_probes(void)
{
    for (int s = 0; s < 12; s++) {
        for (int u = 0; u < 2; u++) {
            for (int g = 0; g < 4; g++) {
                ref_matrix(seq_names[s], (ld)g * REF_PI / 2, lock_theta(s, u), 0.0L,
                           lock_probe[s][u][g]);
            }
        }
    }
}

static ld trace_tt(ld a[3][3], ld b[3][3])
{
    ld r = 0.0L;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            r += a[i][j] * b[i][j];
        }
    }
    return r;
}

/* The combination of lock u (phi + sigma psi) of the rotation t. */
static ld combo_ld(int s, int u, ld t[3][3])
{
    const ld b = (trace_tt(lock_probe[s][u][0], t) - trace_tt(lock_probe[s][u][2], t)) / 2;
    const ld c = (trace_tt(lock_probe[s][u][1], t) - trace_tt(lock_probe[s][u][3], t)) / 2;
    return atan2l(c, b);
}

typedef struct {
    double theta;  /* theta, everywhere */
    double combo;  /* combination, everywhere */
    double far3;   /* phi and psi, c >= 1e-2 */
    double pp_all; /* phi and psi, everywhere but at the lock */
    double scaled; /* phi/psi error * c, c < 1e-2, not locked */
    double alt;    /* other set, c >= 1e-2 */
    double
        vs_mat; /* largest difference to the matrix path (theta, combo; phi, psi for c >= 1e-2) */
    long n;
    long locked;
    long flag_differs; /* lock flag differs from the matrix path's (inside the hair only) */
} qerr_acc;

/*
 * One quaternion g (its integer components as long double), already extracted into a
 * (status st) and its other set b; m the matrix path's result on the same quaternion
 * (status mst).  Checks against the long-double reference of the quantised quaternion.
 */
static void check_quat(int s, const ld g[4], int q30, cardan_status st, const cardan_angles_q *a,
                       const cardan_angles_q *b, cardan_status mst, const cardan_angles_q *m,
                       qerr_acc *e, const char *what)
{
    CHECK(st == CARDAN_OK && mst == CARDAN_OK, "%s %s: status %d / matrix %d", what, seq_names[s],
          st, mst);
    if (st != CARDAN_OK || mst != CARDAN_OK) {
        return;
    }
    ld t[3][3];
    quat_matrix_ld(g, t);
    ld r[3];
    ref_angles(seq_names[s], t, r);
    const ld c = lock_distance(s, r[1]);
    /* the documented phi/psi bound */
    const double pb = QDOC_A + (q30 ? QDOC_B / (double)c : 0.0);
    e->n++;
    CHECK(in_canonical_q(s, a), "%s %s: theta out of range %ld", what, seq_names[s],
          (long)a->theta);
    /* the lock nearest the reference theta; within 1e-9 of the midpoint (where the rounding may
     * order the two halves of the quaternion either way) either lock's combination */
    const int upper = is_euler(s) ? r[1] > REF_PI / 2 : r[1] > 0.0L;
    const ld mid = is_euler(s) ? REF_PI / 2 : 0.0L;
    const int at_mid = fabsl(r[1] - mid) < 1e-9L;
    int u = upper;
    double dc = ref_angdiff(bam_ld(a->combo), combo_ld(s, u, t));
    if (at_mid) {
        const double d2 = ref_angdiff(bam_ld(a->combo), combo_ld(s, !u, t));
        if (d2 < dc) {
            dc = d2;
            u = !u;
        }
    }
    const int sigma = lock_sigma[s][u];
    const double dt = ref_angdiff(bam_ld(a->theta), r[1]);
    e->theta = fmax(e->theta, dt);
    e->combo = fmax(e->combo, dc);
    CHECK(dt <= BOUND && dc <= BOUND, "%s %s: theta err %.3g combo err %.3g (c %.3Lg)", what,
          seq_names[s], dt, dc, c);
    CHECK(dt <= QDOC_T && dc <= QDOC_C,
          "%s %s: theta err %.3g combo err %.3g above the documented %g / %g (c %.3Lg)", what,
          seq_names[s], dt, dc, QDOC_T, QDOC_C, c);
    /* the lock kind is the nearest lock's, the combination holds exactly */
    const cardan_lock kind = sigma > 0 ? CARDAN_LOCK_SUM : CARDAN_LOCK_DIFF;
    const uint32_t sum =
        (uint32_t)((uint32_t)a->phi + (uint32_t)(sigma > 0 ? a->psi : -(int64_t)a->psi));
    CHECK(sum == (uint32_t)a->combo, "%s %s: phi %+d psi != combo", what, seq_names[s], sigma);
    /* lock flag: the reference's side of the threshold, and the matrix path's flag */
    const ld thr = (ld)CARDAN_LOCK_THRESHOLD_Q * 0x1p-30L;
    if (fabsl(c - thr) > LOCK_HAIR) {
        CHECK((a->lock != CARDAN_LOCK_NONE) == (c < thr), "%s %s: lock flag %d at c %.6Lg", what,
              seq_names[s], a->lock, c);
        CHECK(a->lock == m->lock, "%s %s: lock %d, matrix path %d (c %.6Lg)", what, seq_names[s],
              a->lock, m->lock, c);
    } else if (a->lock != m->lock) {
        e->flag_differs++;
    }
    /* the same orientation as the matrix path (within the sum of both documented bounds) */
    const double mt = ref_angdiff(bam_ld(a->theta), bam_ld(m->theta));
    /* (at the midpoint the matrix path may have taken the other lock's combination) */
    const double mc = at_mid ? 0.0 : ref_angdiff(bam_ld(a->combo), bam_ld(m->combo));
    e->vs_mat = fmax(e->vs_mat, fmax(mt, mc));
    CHECK(mt <= QDOC_T + DOC_A && mc <= QDOC_C + doc_combo(c),
          "%s %s: theta %.3g combo %.3g off the matrix path", what, seq_names[s], mt, mc);
    if (a->lock != CARDAN_LOCK_NONE) {
        e->locked++;
        CHECK(a->lock == kind, "%s %s: lock kind %d", what, seq_names[s], a->lock);
        CHECK(a->psi == 0 && a->phi == a->combo, "%s %s: lock split", what, seq_names[s]);
    } else {
        const double dp = ref_angdiff(bam_ld(a->phi), r[0]);
        const double ds = ref_angdiff(bam_ld(a->psi), r[2]);
        e->pp_all = fmax(e->pp_all, fmax(dp, ds));
        CHECK(fmax(dp, ds) <= pb, "%s %s: phi/psi err %.3g at c %.3Lg above the documented %.3g",
              what, seq_names[s], fmax(dp, ds), c, pb);
        if (c >= 1e-2L) {
            e->far3 = fmax(e->far3, fmax(dp, ds));
            CHECK(fmax(dp, ds) <= BOUND, "%s %s: far err phi %.3g psi %.3g", what, seq_names[s], dp,
                  ds);
            const double mp = ref_angdiff(bam_ld(a->phi), bam_ld(m->phi));
            const double ms = ref_angdiff(bam_ld(a->psi), bam_ld(m->psi));
            const double lim = pb + DOC_A + DOC_B / (double)c;
            e->vs_mat = fmax(e->vs_mat, fmax(mp, ms));
            CHECK(mp <= lim && ms <= lim, "%s %s: phi %.3g psi %.3g off the matrix path", what,
                  seq_names[s], mp, ms);
        } else {
            e->scaled = fmax(e->scaled, fmax(dp, ds) * (double)c);
        }
    }
    /* the other set: the canonical one's values moved as documented, and the same rotation */
    if (b != NULL) {
        const uint32_t th2 = is_euler(s) ? (uint32_t)0 - (uint32_t)a->theta
                                         : (uint32_t)0x80000000u - (uint32_t)a->theta;
        CHECK(b->alt == 1 && a->alt == 0 && b->lock == a->lock && b->combo == a->combo &&
                  (uint32_t)b->phi == (uint32_t)a->phi + 0x80000000u &&
                  (uint32_t)b->psi == (uint32_t)a->psi + 0x80000000u && (uint32_t)b->theta == th2,
              "%s %s: other set", what, seq_names[s]);
        if (c >= 1e-2L) {
            ld tb[3][3];
            ref_matrix(seq_names[s], bam_ld(b->phi), bam_ld(b->theta), bam_ld(b->psi), tb);
            const double da = (double)mat_diff(tb, t);
            e->alt = fmax(e->alt, da);
            CHECK(da <= 2.0 * (QDOC_T + pb), "%s %s: other set off the rotation by %.3g", what,
                  seq_names[s], da);
        }
    }
}

static void qreport(const char *what, const qerr_acc *e)
{
    test_figure(what,
                "%ld quaternions (%ld locked): theta %.3g rad, combo %.3g rad, phi/psi (c >= "
                "1e-2) %.3g rad, phi/psi (not locked) %.3g rad, near-lock phi/psi err*c %.3g, "
                "other set %.3g, vs matrix path %.3g rad, lock flags differing inside the +-%g "
                "band: %ld",
                e->n, e->locked, e->theta, e->combo, e->far3, e->pp_all, e->scaled, e->alt,
                e->vs_mat, LOCK_HAIR, e->flag_differs);
}

/* cardan_angles_from_quat_q30 of q, or _q14 of q (then every |q[i]| <= 2^15). */
static cardan_status quat_extract(int q30, int s, const int32_t q[4], cardan_angles_q *a,
                                  cardan_angles_q *b)
{
    if (q30) {
        return cardan_angles_from_quat_q30(seq_of(s), q, a, b);
    }
    const int16_t h[4] = {(int16_t)q[0], (int16_t)q[1], (int16_t)q[2], (int16_t)q[3]};
    return cardan_angles_from_quat_q14(seq_of(s), h, a, b);
}

/* Extracts the Q30 (q30 = 1) or Q14 quaternion q (and -q, which must give the same bits) in
 * sequence s, and the matrix path on the same quaternion. */
static void run_quat(int q30, int s, const int32_t q[4], qerr_acc *e, const char *what)
{
    cardan_angles_q a;
    cardan_angles_q b;
    cardan_angles_q m;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    memset(&m, 0, sizeof m);
    const cardan_status st = quat_extract(q30, s, q, &a, &b);
    int32_t t[9];
    cardan_status mst;
    if (q30) {
        mst = cardan_matrix_from_quat_q30(q, t);
    } else {
        const int16_t h[4] = {(int16_t)q[0], (int16_t)q[1], (int16_t)q[2], (int16_t)q[3]};
        mst = cardan_matrix_from_quat_q14(h, t);
    }
    if (mst == CARDAN_OK) {
        mst = cardan_angles_from_matrix_q30(seq_of(s), t, &m, NULL);
    }
    const ld g[4] = {q[0], q[1], q[2], q[3]};
    check_quat(s, g, q30, st, &a, &b, mst, &m, e, what);
    const int32_t lowest = q30 ? INT32_MIN : INT16_MIN; /* -lowest is not representable */
    if (q[0] != lowest && q[1] != lowest && q[2] != lowest && q[3] != lowest) {
        const int32_t n[4] = {-q[0], -q[1], -q[2], -q[3]};
        cardan_angles_q an;
        cardan_angles_q bn;
        memset(&an, 0, sizeof an);
        memset(&bn, 0, sizeof bn);
        CHECK(quat_extract(q30, s, n, &an, &bn) == st && memcmp(&an, &a, sizeof a) == 0 &&
                  memcmp(&bn, &b, sizeof b) == 0,
              "%s %s: -q differs from q", what, seq_names[s]);
    }
}

static void run_q14(int s, const int16_t q[4], qerr_acc *e, const char *what)
{
    const int32_t w[4] = {q[0], q[1], q[2], q[3]};
    run_quat(0, s, w, e, what);
}

static void run_q30(int s, const int32_t q[4], qerr_acc *e, const char *what)
{
    run_quat(1, s, q, e, what);
}

/* The unit quaternion q scaled by sc and rounded to Q14 / Q30 (0 when all round to zero). */
static int quant_q14(const ld q[4], ld sc, int16_t o[4])
{
    int nz = 0;
    for (int i = 0; i < 4; i++) {
        o[i] = (int16_t)llroundl(q[i] * sc * 16384.0L);
        nz |= o[i] != 0;
    }
    return nz;
}

static int quant_q30(const ld q[4], ld sc, int32_t o[4])
{
    int nz = 0;
    for (int i = 0; i < 4; i++) {
        o[i] = q30_ld(q[i] * sc);
        nz |= o[i] != 0;
    }
    return nz;
}

static void test_quat_random(void)
{
    /* any scale: unit, half, nearly 2 (the int16_t limit), |q| = 2^10 and 2^6 Q14 units */
    static const ld scales14[] = {1.0L, 0.5L, 1.98L, 0x1p-4L, 0x1p-8L};
    static const ld scales30[] = {1.0L, 0.37L, 1.99L, 1e-3L, 1e-6L};
    qerr_acc e14;
    qerr_acc e30;
    memset(&e14, 0, sizeof e14);
    memset(&e30, 0, sizeof e30);
    rng_state = 0x7A5C3E1F2B4D6F80u;
    for (long n = 0; n < 1000000; n++) {
        const int s = (int)(n % 12);
        ld q[4];
        rng_quat(q);
        if (n & 1) {
            int32_t q30[4];
            if (quant_q30(q, scales30[(n / 2) % 5], q30)) {
                run_q30(s, q30, &e30, "random q30");
            }
        } else {
            int16_t q14[4];
            if (quant_q14(q, scales14[(n / 2) % 5], q14)) {
                run_q14(s, q14, &e14, "random q14");
            }
        }
    }
    qreport("quaternion path, random Q14 (5e5, 12 sequences, 5 scales)", &e14);
    qreport("quaternion path, random Q30 (5e5, 12 sequences, 5 scales)", &e30);
}

static void test_quat_near_lock(void)
{
    /* theta offsets from the lock: around the threshold (3.0518e-5) and down to exactly 0 */
    static const ld deltas[] = {1e-3L, 1e-4L,   3.2e-5L, 3.06e-5L, 3.0518e-5L, 3.05e-5L,
                                3e-5L, 1.5e-5L, 1e-6L,   1e-9L,    0.0L};
    qerr_acc e;
    memset(&e, 0, sizeof e);
    rng_state = 0x3C3C5A5A96966969u;
    for (int s = 0; s < 12; s++) {
        for (size_t d = 0; d < sizeof deltas / sizeof deltas[0]; d++) {
            for (int u = 0; u < 2; u++) {
                for (int n = 0; n < 200; n++) {
                    const ld side = (n & 1) ? 1.0L : -1.0L;
                    const ld theta = lock_theta(s, u) + (u ? -1.0L : 1.0L) * side * deltas[d];
                    ld t[3][3];
                    ref_matrix(seq_names[s], rng_range(-REF_PI, REF_PI), theta,
                               rng_range(-REF_PI, REF_PI), t);
                    ld q[4];
                    matrix_quat_ld(t, q);
                    if (n & 2) {
                        int32_t q30[4];
                        (void)quant_q30(q, (n & 4) ? 1.0L : 0.61L, q30);
                        run_q30(s, q30, &e, "near-lock q30");
                    } else {
                        int16_t q14[4];
                        (void)quant_q14(q, (n & 4) ? 1.0L : 0.61L, q14);
                        run_q14(s, q14, &e, "near-lock q14");
                    }
                }
            }
        }
    }
    qreport("quaternion path, near lock (delta 1e-3 .. 0, both sides)", &e);
}

/*
 * Exactly singular quaternions: Eulerian (w, x_i, 0, 0) at theta = 0 and (0, 0, x_j, x_k) at pi;
 * Cardanian (w, x_i, -w, -e x_i) at theta = -pi/2 and (w, x_i, w, e x_i) at +pi/2 (components by
 * axis, e the parity).  Theta is exact there, the lock flagged, psi = 0.
 */
static void test_quat_singular(void)
{
    qerr_acc e;
    memset(&e, 0, sizeof e);
    rng_state = 0x1029384756AFBECDu;
    for (int s = 0; s < 12; s++) {
        const int i = seq_names[s][0] - 'X';
        const int j = seq_names[s][1] - 'X';
        const int k = 3 - i - j;
        /* parity of (i, j, k): +1 when cyclic */
        const int par = (j - i + 3) % 3 == 1 ? 1 : -1;
        for (int u = 0; u < 2; u++) {
            for (int n = 0; n < 400; n++) {
                const ld sc = n < 200 ? 16384.0L : 1073741824.0L * 0.7L;
                const ld a0 = rng_range(-1, 1) * sc;
                const ld a1 = rng_range(-1, 1) * sc;
                ld c[4] = {0, 0, 0, 0}; /* (w, x, y, z) */
                if (is_euler(s)) {
                    if (u == 0) {
                        c[0] = a0;
                        c[1 + i] = a1;
                    } else {
                        c[1 + j] = a0;
                        c[1 + k] = a1;
                    }
                } else {
                    const ld sg = u == 0 ? -1.0L : 1.0L;
                    c[0] = a0;
                    c[1 + i] = a1;
                    c[1 + j] = sg * a0;
                    c[1 + k] = sg * (ld)par * a1;
                }
                if (n < 200) {
                    int16_t q14[4];
                    int nz = 0;
                    for (int m = 0; m < 4; m++) {
                        q14[m] = (int16_t)llroundl(c[m]);
                        nz |= q14[m] != 0;
                    }
                    if (!nz) {
                        continue;
                    }
                    run_q14(s, q14, &e, "singular q14");
                    cardan_angles_q a;
                    (void)cardan_angles_from_quat_q14(seq_of(s), q14, &a, NULL);
                    const int32_t th = is_euler(s) ? (u ? INT32_MIN : 0)
                                                   : (u ? CARDAN_BAM_HALF_PI : -CARDAN_BAM_HALF_PI);
                    CHECK(a.theta == th && a.lock != CARDAN_LOCK_NONE && a.psi == 0,
                          "singular q14 %s u=%d: theta %ld lock %d", seq_names[s], u, (long)a.theta,
                          a.lock);
                } else {
                    int32_t q30[4];
                    int nz = 0;
                    for (int m = 0; m < 4; m++) {
                        q30[m] = (int32_t)llroundl(c[m]);
                        nz |= q30[m] != 0;
                    }
                    if (!nz) {
                        continue;
                    }
                    run_q30(s, q30, &e, "singular q30");
                    cardan_angles_q a;
                    (void)cardan_angles_from_quat_q30(seq_of(s), q30, &a, NULL);
                    const int32_t th = is_euler(s) ? (u ? INT32_MIN : 0)
                                                   : (u ? CARDAN_BAM_HALF_PI : -CARDAN_BAM_HALF_PI);
                    CHECK(a.theta == th && a.lock != CARDAN_LOCK_NONE && a.psi == 0,
                          "singular q30 %s u=%d: theta %ld lock %d", seq_names[s], u, (long)a.theta,
                          a.lock);
                }
            }
        }
        /* the identity: exact zeros */
        const int16_t id14[4] = {CARDAN_Q14_ONE, 0, 0, 0};
        cardan_angles_q a;
        CHECK(cardan_angles_from_quat_q14(seq_of(s), id14, &a, NULL) == CARDAN_OK && a.phi == 0 &&
                  a.theta == 0 && a.psi == 0 && a.combo == 0,
              "%s identity not exact", seq_names[s]);
    }
    qreport("quaternion path, exactly singular", &e);
}

/*
 * The midpoint between the locks exactly (Eulerian theta = pi/2, Cardanian theta = 0):
 * |(w', x'_i)| = |(x'_j, x'_k)| in integers (Eulerian (w, x_i, x_j, x_k) = (a, b, +-b, +-a) or
 * (a, b, +-a, +-b); Cardanian w x_j + e x_i x_k = 0 with x_i = a b, x_k = c d, w = a c, x_j = -e
 * b d).  The combination is the lower lock's, as in the matrix path.
 */
static void test_quat_midpoint(void)
{
    double worst = 0.0;
    long n_ok = 0;
    rng_state = 0x5A5AF0F01234ABCDu;
    for (int s = 0; s < 12; s++) {
        const int i = seq_names[s][0] - 'X';
        const int j = seq_names[s][1] - 'X';
        const int k = 3 - i - j;
        const int par = (j - i + 3) % 3 == 1 ? 1 : -1;
        for (int n = 0; n < 400; n++) {
            const int wide = n >= 200;
            const long lim = wide ? 32767 : 127;
            long v[4];
            for (int m = 0; m < 4; m++) {
                v[m] = (long)(rng_next() % (uint64_t)(2 * lim + 1)) - lim;
            }
            ld c[4] = {0, 0, 0, 0};
            if (is_euler(s)) {
                const long sa = (n & 1) ? -1 : 1;
                const long sb = (n & 2) ? -1 : 1;
                const long a = v[0] * (wide ? 16384 : 64);
                const long b = v[1] * (wide ? 16384 : 64);
                c[0] = (ld)a;
                c[1 + i] = (ld)b;
                c[1 + j] = (ld)((n & 4) ? sb * b : sa * a);
                c[1 + k] = (ld)((n & 4) ? sa * a : sb * b);
            } else {
                c[1 + i] = (ld)(v[0] * v[1]);
                c[1 + k] = (ld)(v[2] * v[3]);
                c[0] = (ld)(v[0] * v[2]);
                c[1 + j] = (ld)(-par * v[1] * v[3]);
            }
            if (c[0] == 0 && c[1] == 0 && c[2] == 0 && c[3] == 0) {
                continue;
            }
            cardan_angles_q a;
            cardan_angles_q mq;
            int32_t t[9];
            cardan_status st;
            cardan_status mst;
            if (wide) {
                const int32_t q30[4] = {(int32_t)c[0], (int32_t)c[1], (int32_t)c[2], (int32_t)c[3]};
                st = cardan_angles_from_quat_q30(seq_of(s), q30, &a, NULL);
                mst = cardan_matrix_from_quat_q30(q30, t);
            } else {
                const int16_t q14[4] = {(int16_t)c[0], (int16_t)c[1], (int16_t)c[2], (int16_t)c[3]};
                st = cardan_angles_from_quat_q14(seq_of(s), q14, &a, NULL);
                mst = cardan_matrix_from_quat_q14(q14, t);
            }
            if (mst == CARDAN_OK) {
                mst = cardan_angles_from_matrix_q30(seq_of(s), t, &mq, NULL);
            }
            CHECK(st == CARDAN_OK && mst == CARDAN_OK, "midpoint %s: status", seq_names[s]);
            if (st != CARDAN_OK || mst != CARDAN_OK) {
                continue;
            }
            ld tl[3][3];
            quat_matrix_ld(c, tl);
            const double dc = ref_angdiff(bam_ld(a.combo), combo_ld(s, 0, tl));
            const double dm = ref_angdiff(bam_ld(a.combo), bam_ld(mq.combo));
            worst = fmax(worst, dc);
            CHECK(dc <= QDOC_C && dm <= QDOC_C + DOC_A + 2 * DOC_B,
                  "midpoint %s: combo %.3g from the lower lock's, %.3g from the matrix path's",
                  seq_names[s], dc, dm);
            n_ok++;
        }
    }
    test_figure("quaternion path, exact midpoints",
                "%ld quaternions: lower lock's combination within %.3g rad", n_ok, worst);
}

/* Extreme components (the int16_t/int32_t limits, tiny quaternions) and the argument errors. */
static void test_quat_edges_errors(void)
{
    qerr_acc e;
    memset(&e, 0, sizeof e);
    static const int16_t e14[][4] = {
        {-32768, -32768, -32768, -32768},
        {32767, -32768, 1, 0},
        {0, 0, 1, 1},
        {3, -1, 2, 7},
        {1, 0, 0, 0},
        {0, 0, 0, -1},
        {1, 1, 1, 1},
        {-32768, 0, 0, 0},
    };
    static const int32_t e30[][4] = {
        {INT32_MIN, INT32_MIN, INT32_MIN, INT32_MIN},
        {INT32_MAX, 0, 0, INT32_MIN},
        {INT32_MAX, INT32_MAX, INT32_MIN, INT32_MAX},
        {0, 0, 0, 1},
        {5, -3, 0, 0},
        {123456789, -987654321, 55555, -2},
    };
    for (int s = 0; s < 12; s++) {
        for (size_t k = 0; k < sizeof e14 / sizeof e14[0]; k++) {
            run_q14(s, e14[k], &e, "extreme q14");
        }
        for (size_t k = 0; k < sizeof e30 / sizeof e30[0]; k++) {
            run_q30(s, e30[k], &e, "extreme q30");
        }
    }
    qreport("quaternion path, extreme components", &e);
    /* errors: outputs untouched */
    const int16_t z14[4] = {0, 0, 0, 0};
    const int32_t z30[4] = {0, 0, 0, 0};
    const int16_t u14[4] = {CARDAN_Q14_ONE, 0, 0, 0};
    const int32_t u30[4] = {CARDAN_Q30_ONE, 0, 0, 0};
    cardan_angles_q sentinel;
    memset(&sentinel, 0xA5, sizeof sentinel);
    cardan_angles_q a = sentinel;
    cardan_angles_q b = sentinel;
    int32_t t[9];
    CHECK(cardan_matrix_from_quat_q14(z14, t) == CARDAN_ERR_DEGENERATE, "matrix path zero q14");
    for (int s = 0; s < 12; s++) {
        CHECK(cardan_angles_from_quat_q14(seq_of(s), z14, &a, &b) == CARDAN_ERR_DEGENERATE,
              "zero q14 %s", seq_names[s]);
        CHECK(cardan_angles_from_quat_q30(seq_of(s), z30, &a, &b) == CARDAN_ERR_DEGENERATE,
              "zero q30 %s", seq_names[s]);
    }
    CHECK(cardan_angles_from_quat_q14((cardan_seq)12, u14, &a, &b) == CARDAN_ERR_ARG, "bad seq");
    CHECK(cardan_angles_from_quat_q14((cardan_seq)-1, u14, &a, &b) == CARDAN_ERR_ARG, "neg seq");
    CHECK(cardan_angles_from_quat_q30((cardan_seq)12, u30, &a, &b) == CARDAN_ERR_ARG,
          "q30 bad seq");
    CHECK(cardan_angles_from_quat_q30((cardan_seq)-1, u30, &a, &b) == CARDAN_ERR_ARG,
          "q30 neg seq");
    CHECK(cardan_angles_from_quat_q14(CARDAN_XYZ, NULL, &a, &b) == CARDAN_ERR_ARG, "NULL q14");
    CHECK(cardan_angles_from_quat_q30(CARDAN_XYZ, NULL, &a, &b) == CARDAN_ERR_ARG, "NULL q30");
    CHECK(cardan_angles_from_quat_q14(CARDAN_XYZ, u14, NULL, &b) == CARDAN_ERR_ARG, "NULL out q14");
    CHECK(cardan_angles_from_quat_q30(CARDAN_XYZ, u30, NULL, &b) == CARDAN_ERR_ARG, "NULL out q30");
    /* a zero quaternion with a bad seq: the argument error first */
    CHECK(cardan_angles_from_quat_q14((cardan_seq)12, z14, &a, &b) == CARDAN_ERR_ARG,
          "zero q14, bad seq");
    CHECK(memcmp(&a, &sentinel, sizeof a) == 0 && memcmp(&b, &sentinel, sizeof b) == 0,
          "outputs touched on error");
    /* alt is optional */
    CHECK(cardan_angles_from_quat_q14(CARDAN_ZXZ, u14, &a, NULL) == CARDAN_OK &&
              cardan_angles_from_quat_q30(CARDAN_ZXZ, u30, &a, NULL) == CARDAN_OK,
          "NULL alt");
}

/* ---- input errors ---- */

static void test_input_errors(void)
{
    const int32_t id[9] = {CARDAN_Q30_ONE, 0, 0, 0, CARDAN_Q30_ONE, 0, 0, 0, CARDAN_Q30_ONE};
    cardan_angles_q sentinel;
    memset(&sentinel, 0xA5, sizeof sentinel);
    cardan_angles_q a = sentinel;
    cardan_angles_q b = sentinel;
    CHECK(cardan_angles_from_matrix_q30(CARDAN_XYZ, NULL, &a, &b) == CARDAN_ERR_ARG, "NULL t");
    CHECK(cardan_angles_from_matrix_q30(CARDAN_XYZ, id, NULL, &b) == CARDAN_ERR_ARG, "NULL out");
    CHECK(cardan_angles_from_matrix_q30((cardan_seq)12, id, &a, &b) == CARDAN_ERR_ARG, "bad seq");
    CHECK(cardan_angles_from_matrix_q30((cardan_seq)-1, id, &a, &b) == CARDAN_ERR_ARG, "neg seq");
    /* not rotations: too large, scaled beyond the tolerance, reflected, zero */
    int32_t m[9];
    memcpy(m, id, sizeof m);
    m[4] = INT32_MAX;
    CHECK(cardan_angles_from_matrix_q30(CARDAN_XYZ, m, &a, &b) == CARDAN_ERR_NOT_ROTATION, "big");
    memcpy(m, id, sizeof m);
    m[2] = INT32_MIN;
    CHECK(cardan_angles_from_matrix_q30(CARDAN_XYZ, m, &a, &b) == CARDAN_ERR_NOT_ROTATION, "min");
    ld t[3][3];
    ref_matrix("ZYX", 0.4L, -0.3L, 1.1L, t);
    for (int i = 0; i < 9; i++) {
        m[i] = q30_ld(t[i / 3][i % 3] * 1.0006L); /* deviation 1.2e-3 */
    }
    CHECK(cardan_angles_from_matrix_q30(CARDAN_ZYX, m, &a, &b) == CARDAN_ERR_NOT_ROTATION,
          "scaled 1.0006");
    for (int i = 0; i < 9; i++) {
        m[i] = q30_ld(t[i / 3][i % 3] * 1.0004L); /* deviation 8e-4: accepted, made orthonormal */
    }
    cardan_angles_q ok;
    CHECK(cardan_angles_from_matrix_q30(CARDAN_ZYX, m, &ok, NULL) == CARDAN_OK, "scaled 1.0004");
    CHECK(ref_angdiff(bam_ld(ok.phi), 0.4L) <= BOUND &&
              ref_angdiff(bam_ld(ok.theta), -0.3L) <= BOUND &&
              ref_angdiff(bam_ld(ok.psi), 1.1L) <= BOUND,
          "scaled 1.0004 angles");
    matrix_q30(t, m);
    for (int i = 6; i < 9; i++) {
        m[i] = -m[i]; /* det = -1 */
    }
    CHECK(cardan_angles_from_matrix_q30(CARDAN_ZYX, m, &a, &b) == CARDAN_ERR_NOT_ROTATION,
          "reflection");
    memset(m, 0, sizeof m);
    CHECK(cardan_angles_from_matrix_q30(CARDAN_ZYX, m, &a, &b) == CARDAN_ERR_NOT_ROTATION, "zero");
    CHECK(memcmp(&a, &sentinel, sizeof a) == 0 && memcmp(&b, &sentinel, sizeof b) == 0,
          "outputs touched on error");
    /* quaternions */
    const int16_t z14[4] = {0, 0, 0, 0};
    const int32_t z30[4] = {0, 0, 0, 0};
    const int16_t u14[4] = {CARDAN_Q14_ONE, 0, 0, 0};
    const int32_t u30[4] = {CARDAN_Q30_ONE, 0, 0, 0};
    int32_t tq[9];
    CHECK(cardan_matrix_from_quat_q14(z14, tq) == CARDAN_ERR_DEGENERATE, "zero q14");
    CHECK(cardan_matrix_from_quat_q30(z30, tq) == CARDAN_ERR_DEGENERATE, "zero q30");
    CHECK(cardan_matrix_from_quat_q14(NULL, tq) == CARDAN_ERR_ARG, "NULL q14");
    CHECK(cardan_matrix_from_quat_q14(u14, NULL) == CARDAN_ERR_ARG, "NULL t q14");
    CHECK(cardan_matrix_from_quat_q30(NULL, tq) == CARDAN_ERR_ARG, "NULL q30");
    CHECK(cardan_matrix_from_quat_q30(u30, NULL) == CARDAN_ERR_ARG, "NULL t q30");
    /* joints */
    CHECK(cardan_joint_angles_quat_q14(CARDAN_XYZ, z14, u14, &a, NULL) == CARDAN_ERR_DEGENERATE,
          "joint zero p");
    CHECK(cardan_joint_angles_quat_q14(CARDAN_XYZ, u14, z14, &a, NULL) == CARDAN_ERR_DEGENERATE,
          "joint zero d");
    CHECK(cardan_joint_angles_quat_q30(CARDAN_XYZ, z30, u30, &a, NULL) == CARDAN_ERR_DEGENERATE,
          "joint q30 zero p");
    CHECK(cardan_joint_angles_quat_q30(CARDAN_XYZ, u30, z30, &a, NULL) == CARDAN_ERR_DEGENERATE,
          "joint q30 zero d");
    CHECK(cardan_joint_angles_quat_q14(CARDAN_XYZ, NULL, u14, &a, NULL) == CARDAN_ERR_ARG,
          "NULL p");
    CHECK(cardan_joint_angles_quat_q14(CARDAN_XYZ, u14, NULL, &a, NULL) == CARDAN_ERR_ARG,
          "NULL d");
    CHECK(cardan_joint_angles_quat_q14(CARDAN_XYZ, u14, u14, NULL, NULL) == CARDAN_ERR_ARG,
          "NULL out");
    CHECK(cardan_joint_angles_quat_q14((cardan_seq)12, u14, u14, &a, NULL) == CARDAN_ERR_ARG,
          "joint bad seq");
    CHECK(cardan_joint_angles_quat_q30((cardan_seq)12, u30, u30, &a, NULL) == CARDAN_ERR_ARG,
          "joint q30 bad seq");
    CHECK(cardan_joint_angles_quat_q30(CARDAN_XYZ, NULL, u30, &a, NULL) == CARDAN_ERR_ARG,
          "joint q30 NULL");
    memset(m, 0, sizeof m);
    CHECK(cardan_joint_angles_q30(CARDAN_XYZ, m, id, &a, NULL) == CARDAN_ERR_NOT_ROTATION,
          "joint bad proximal");
    CHECK(cardan_joint_angles_q30(CARDAN_XYZ, id, m, &a, NULL) == CARDAN_ERR_NOT_ROTATION,
          "joint bad distal");
    CHECK(cardan_joint_angles_q30(CARDAN_XYZ, NULL, id, &a, NULL) == CARDAN_ERR_ARG, "joint NULL");
    CHECK(cardan_joint_angles_q30(CARDAN_XYZ, id, id, NULL, NULL) == CARDAN_ERR_ARG,
          "joint NULL out");
    CHECK(cardan_joint_angles_q30((cardan_seq)12, id, id, &a, NULL) == CARDAN_ERR_ARG,
          "joint matrices bad seq");
    CHECK(cardan_joint_matrix_q30(id, id, NULL) == CARDAN_ERR_ARG, "joint matrix NULL");
    /* host conversions */
    double dm[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    int32_t qm[9] = {7, 7, 7, 7, 7, 7, 7, 7, 7};
    dm[4] = NAN;
    CHECK(cardan_matrix_to_q30(dm, qm) == CARDAN_ERR_NONFINITE && qm[0] == 7, "NaN matrix");
    dm[4] = INFINITY;
    CHECK(cardan_matrix_to_q30(dm, qm) == CARDAN_ERR_NONFINITE, "inf matrix");
    CHECK(cardan_matrix_to_q30(NULL, qm) == CARDAN_ERR_ARG, "NULL matrix");
    const double dq[4] = {1, NAN, 0, 0};
    int16_t o14[4];
    int32_t o30[4];
    CHECK(cardan_quat_to_q14(dq, o14) == CARDAN_ERR_NONFINITE, "NaN quat q14");
    CHECK(cardan_quat_to_q30(dq, o30) == CARDAN_ERR_NONFINITE, "NaN quat q30");
    CHECK(cardan_quat_to_q14(NULL, o14) == CARDAN_ERR_ARG, "NULL quat q14");
    CHECK(cardan_quat_to_q30(dq, NULL) == CARDAN_ERR_ARG, "NULL quat q30");
    cardan_angles r;
    CHECK(cardan_angles_q_to_rad(NULL, &r) == CARDAN_ERR_ARG, "NULL angles");
    CHECK(cardan_angles_q64_to_rad(NULL, &r) == CARDAN_ERR_ARG, "NULL angles64");
    CHECK(cardan_quat_q14_from_q30(NULL, o14) == CARDAN_ERR_ARG, "NULL q14_from_q30");
}

/* ---- conversions ---- */

static void test_conversions(void)
{
    /* BAM32 -> 0.01 degree: exact cases, halves, the +-180 edge */
    CHECK(cardan_bam_to_cdeg(0) == 0, "0");
    CHECK(cardan_bam_to_cdeg(CARDAN_BAM_HALF_PI) == 9000, "90");
    CHECK(cardan_bam_to_cdeg(-CARDAN_BAM_HALF_PI) == -9000, "-90");
    CHECK(cardan_bam_to_cdeg(INT32_MIN) == 18000, "+180");
    CHECK(cardan_bam_to_cdeg(INT32_MAX) == 18000, "just below +180");
    CHECK(cardan_bam_to_cdeg(INT32_MIN + 1) == 18000, "just above -180");
    CHECK(cardan_bam_to_cdeg((int32_t)1 << 26) == 563, "562.5 rounds up");
    CHECK(cardan_bam_to_cdeg(-((int32_t)1 << 26)) == -563, "-562.5 rounds down");
    CHECK(cardan_bam_to_cdeg(3 * ((int32_t)1 << 26)) == 1688, "1687.5");
    CHECK(cardan_bam_to_cdeg(((int32_t)1 << 26) - 1) == 562, "below a half");
    /* against long double on random values */
    rng_state = 0x1111222233334444u;
    long bad = 0;
    for (int n = 0; n < 200000; n++) {
        const int32_t b = (int32_t)(uint32_t)rng_next();
        const ld x = (ld)b * 36000.0L / 4294967296.0L;
        ld r = x >= 0 ? floorl(x + 0.5L) : -floorl(-x + 0.5L);
        if (r == -18000.0L) {
            r = 18000.0L;
        }
        bad += (ld)cardan_bam_to_cdeg(b) != r;
    }
    CHECK(bad == 0, "%ld cdeg values differ from long double", bad);
    /* 0.01 degree -> BAM32: nearest, and the round trip */
    bad = 0;
    for (int c = -17999; c <= 18000; c++) {
        const int32_t b = cardan_bam_from_cdeg((int16_t)c);
        bad += cardan_bam_to_cdeg(b) != c;
        ld exact = (ld)c * 4294967296.0L / 36000.0L;
        if (c == 18000) {
            exact -= 4294967296.0L;
        }
        bad += fabsl((ld)b - exact) > 0.5L;
    }
    CHECK(bad == 0, "%ld cdeg -> BAM values wrong", bad);
    CHECK(cardan_bam_from_cdeg(-18000) == INT32_MIN && cardan_bam_from_cdeg(18000) == INT32_MIN,
          "+-180 -> +pi");
    CHECK(cardan_bam_from_cdeg(9000) == CARDAN_BAM_HALF_PI && cardan_bam_from_cdeg(0) == 0, "90");
    CHECK(cardan_bam_from_cdeg(27000) == -CARDAN_BAM_HALF_PI, "270 wraps to -90");
    /* unwrapped */
    CHECK(cardan_bam64_to_cdeg32(3 * ((int64_t)1 << 32)) == 108000, "6 pi");
    CHECK(cardan_bam64_to_cdeg32(-3 * ((int64_t)1 << 32)) == -108000, "-6 pi");
    CHECK(cardan_bam64_to_cdeg32((int64_t)1 << 26) == 563, "half up");
    CHECK(cardan_bam64_to_cdeg32(INT64_MAX) == INT32_MAX &&
              cardan_bam64_to_cdeg32(INT64_MIN) == INT32_MIN,
          "saturation");
    /* 2^58 / 1125 = 256204778801521.8 BAM32 units is 2^31 centidegrees */
    CHECK(cardan_bam64_to_cdeg32(256204778801522) == INT32_MAX &&
              cardan_bam64_to_cdeg32(256204778801522 - 200000) == 2147483646 &&
              cardan_bam64_to_cdeg32(-256204778801522 + 200000) == -2147483646,
          "saturation edge");
    /* BAM16 */
    CHECK(cardan_bam_to_bam16(0) == 0 && cardan_bam_to_bam16(CARDAN_BAM_HALF_PI) == 16384, "bam16");
    CHECK(cardan_bam_to_bam16(INT32_MIN) == INT16_MIN, "bam16 pi");
    CHECK(cardan_bam_to_bam16(0x8000) == 1 && cardan_bam_to_bam16(0x7FFF) == 0, "bam16 half");
    CHECK(cardan_bam_to_bam16(-0x8000) == 0 && cardan_bam_to_bam16(-0x8001) == -1, "bam16 -half");
    CHECK(cardan_bam_to_bam16(INT32_MAX) == INT16_MIN, "bam16 wraps to pi");
    /* Q30 -> Q14 quaternion */
    const int32_t q30[4] = {CARDAN_Q30_ONE, -CARDAN_Q30_ONE, 0x8000, INT32_MIN};
    int16_t q14[4];
    CHECK(cardan_quat_q14_from_q30(q30, q14) == CARDAN_OK && q14[0] == 16384 && q14[1] == -16384 &&
              q14[2] == 1 && q14[3] == INT16_MIN,
          "q14 from q30");
    const int32_t q30b[4] = {INT32_MAX, -0x8000, 0x7FFF, -0x8001};
    CHECK(cardan_quat_q14_from_q30(q30b, q14) == CARDAN_OK && q14[0] == INT16_MAX && q14[1] == -1 &&
              q14[2] == 0 && q14[3] == -1,
          "q14 from q30 rounding/saturation");
    /* host: double -> Q30 / Q14 */
    CHECK(cardan_q30_from_double(0.0) == 0 && cardan_q30_from_double(1.0) == CARDAN_Q30_ONE &&
              cardan_q30_from_double(-1.0) == -CARDAN_Q30_ONE,
          "q30 exact");
    CHECK(cardan_q30_from_double(2.0) == INT32_MAX && cardan_q30_from_double(-2.0) == INT32_MIN &&
              cardan_q30_from_double(1e300) == INT32_MAX &&
              cardan_q30_from_double(-INFINITY) == INT32_MIN,
          "q30 saturation");
    CHECK(cardan_q30_from_double(NAN) == 0, "q30 NaN");
    CHECK(cardan_q30_from_double(0x1p-31) == 1 && cardan_q30_from_double(-0x1p-31) == -1 &&
              cardan_q30_from_double(0x1.8p-30) == 2 && cardan_q30_from_double(0x1.7ffp-31) == 1 &&
              cardan_q30_from_double(0x1.fffp-32) == 0,
          "q30 rounding");
    CHECK(cardan_q14_from_double(1.0) == 16384 && cardan_q14_from_double(2.0) == INT16_MAX &&
              cardan_q14_from_double(-2.0) == INT16_MIN && cardan_q14_from_double(0x1p-15) == 1 &&
              cardan_q14_from_double(-0x1p-15) == -1 && cardan_q14_from_double(NAN) == 0,
          "q14");
    /* host: BAM -> radians */
    CHECK(cardan_bam_to_rad(0) == 0.0 && cardan_bam_to_rad(CARDAN_BAM_HALF_PI) == M_PI / 2 &&
              cardan_bam_to_rad(-CARDAN_BAM_HALF_PI) == -M_PI / 2 &&
              cardan_bam_to_rad(INT32_MIN) == M_PI,
          "bam_to_rad exact");
    CHECK(cardan_bam_to_rad(INT32_MIN + 1) > -M_PI && cardan_bam_to_rad(INT32_MAX) < M_PI,
          "bam_to_rad edges");
    CHECK(cardan_bam64_to_rad(3 * ((int64_t)1 << 32)) == 6 * M_PI, "bam64 6 pi");
    CHECK(cardan_bam_from_rad(M_PI) == INT32_MIN && cardan_bam_from_rad(-M_PI) == INT32_MIN &&
              cardan_bam_from_rad(M_PI / 2) == CARDAN_BAM_HALF_PI &&
              cardan_bam_from_rad(3 * M_PI / 2) == -CARDAN_BAM_HALF_PI &&
              cardan_bam_from_rad(NAN) == 0 && cardan_bam_from_rad(1e300) == 0,
          "bam_from_rad");
    bad = 0;
    for (int n = 0; n < 100000; n++) {
        const int32_t b = (int32_t)(uint32_t)rng_next();
        bad += cardan_bam_from_rad(cardan_bam_to_rad(b)) != b;
        bad += fabsl((ld)cardan_bam_to_rad(b) - bam_ld(b)) > 4.5e-16L;
    }
    CHECK(bad == 0, "%ld BAM <-> rad values wrong", bad);
    cardan_angles_q aq = {INT32_MIN,           CARDAN_BAM_HALF_PI, 0,
                          -CARDAN_BAM_HALF_PI, CARDAN_LOCK_SUM,    1};
    cardan_angles r;
    CHECK(cardan_angles_q_to_rad(&aq, &r) == CARDAN_OK && r.phi == M_PI && r.theta == M_PI / 2 &&
              r.psi == 0.0 && r.combo == -M_PI / 2 && r.lock == CARDAN_LOCK_SUM && r.alt == 1,
          "angles_q_to_rad");
    cardan_angles_q64 a64 = {
        3 * ((int64_t)1 << 32), -((int64_t)1 << 30), 0, INT32_MIN, CARDAN_LOCK_NONE, 0};
    CHECK(cardan_angles_q64_to_rad(&a64, &r) == CARDAN_OK && r.phi == 6 * M_PI &&
              r.theta == -M_PI / 2 && r.combo == M_PI,
          "angles_q64_to_rad");
}

/* ---- the quaternion path's atan2 kernel and its tables ---- */

/*
 * Every entry of the kernel's tables against its formula (cardan_fixed.c), computed here in
 * long double and rounded to nearest (no entry lies within 1e-3 units of a half, far beyond
 * long double's error): qatan_tab[k] = atan(k / 128) in 2^-34 turn; qlen_tab[k] = 2^31 128 /
 * |(128, k)|; recip_tab[i] = 2^46 / Xm, Xm = (i + 1/2) 2^22 + 2^30; qrc_tab[i] = T 2^16 + s
 * + 2^15, T = 4 R / (2 pi), s = 2^30 (4 R / (2 pi T) - 1).
 */
static void test_quat_tables(void)
{
    const uint32_t *qa = NULL;
    const uint32_t *ql = NULL;
    const uint32_t *qr = NULL;
    const uint16_t *rt = NULL;
    int bad = 0;
    cardan_fixed_test_tables(&qa, &ql, &qr, &rt);
    for (int k = 0; k <= 128; k++) {
        const long long a = llroundl(atanl((ld)k / 128.0L) * 17179869184.0L / (2.0L * REF_PI));
        const long long l = llroundl(2147483648.0L * 128.0L / sqrtl(128.0L * 128.0L + (ld)k * k));
        if ((long long)qa[k] != a || (long long)ql[k] != l) {
            bad++;
            CHECK(0, "k %d: qatan %u want %lld, qlen %u want %lld", k, qa[k], a, ql[k], l);
        }
    }
    for (int i = 0; i < 256; i++) {
        const ld xm = ((ld)i + 0.5L) * 4194304.0L + 1073741824.0L;
        const long long r = llroundl(70368744177664.0L / xm);
        const long long t = llroundl(4.0L * (ld)r / (2.0L * REF_PI));
        const long long sr =
            llroundl(1073741824.0L * (4.0L * (ld)r / (2.0L * REF_PI * (ld)t) - 1.0L));
        const long long q = t * 65536 + sr + 32768;
        if ((long long)rt[i] != r || (long long)qr[i] != q) {
            bad++;
            CHECK(0, "i %d: recip %u want %lld, qrc 0x%08X want 0x%08llX", i, rt[i], r, qr[i], q);
        }
    }
    /* quat_octant's table step k = round((num >> 15) R / 2^24) indexes qatan_tab and qlen_tab
     * unclamped: for every seed index (den >> 22 = 256 + i) the largest num >> 15 (num = den
     * at the top of the interval) must give k <= 128 */
    unsigned kmax = 0;
    for (uint32_t i = 0; i < 256u; i++) {
        const uint32_t top = ((256u + i) << 7) + 127u;
        const unsigned k = (unsigned)((((top * rt[i]) >> 23) + 1u) >> 1);
        kmax = k > kmax ? k : kmax;
    }
    CHECK(kmax <= 128u, "table step up to %u (tables end at 128)", kmax);
    test_figure("quaternion kernel tables",
                "129 + 129 + 256 + 256 entries, %d differ; largest table step %u", bad, kmax);
}

/* The kernel at (num, den): its angle error (rad) and length error (input units). */
static void octant_err(uint32_t num, uint32_t den, double *ea, double *el, ld *len)
{
    uint32_t mag = 0;
    const uint32_t a = cardan_fixed_test_octant(num, den, &mag);
    const ld ref = atan2l((ld)num, (ld)den);
    *ea = (double)fabsl((ld)a * REF_PI / 2147483648.0L - ref);
    *len = hypotl((ld)num, (ld)den);
    *el = (double)fabsl((ld)mag - *len);
}

/*
 * The kernel's length rounding, by scale: den in [2^30, 2^31) is not shifted, so its length
 * is the kernel's m (times 2 for x >= 2^31); the same vector divided by 2^s (num and den
 * multiples of 2^s) is shifted back up by s, so it must give the same angle and that length
 * rounded (half up) to 2^s units.  The host and the Arm targets round with different code
 * (a branch there, a masked shift pair here): this holds the host's to the documented rule.
 */
static void test_quat_kernel_scale(void)
{
    int bad = 0;
    for (long j = 0; j < 2000000L; j++) {
        const unsigned s = 1u + (unsigned)(j % 30);
        const uint32_t mask = ~((1u << s) - 1u);
        const uint32_t den = (0x40000000u | ((uint32_t)(rng_next() >> 32) & 0x3FFFFFFFu)) & mask;
        const uint32_t num = (uint32_t)(((rng_next() >> 32) * (uint64_t)den) >> 32) & mask;
        uint32_t mag1 = 0;
        uint32_t mag2 = 0;
        const uint32_t a1 = cardan_fixed_test_octant(num, den, &mag1);
        const uint32_t a2 = cardan_fixed_test_octant(num >> s, den >> s, &mag2);
        const uint64_t want = ((uint64_t)mag1 + ((uint64_t)1 << (s - 1u))) >> s;
        if (a1 != a2 || mag2 != want) {
            if (bad < 5) {
                CHECK(0, "(%u, %u) / 2^%u: angle %u / %u, length %u, want %llu", num, den, s, a1,
                      a2, mag2, (unsigned long long)want);
            }
            bad++;
        }
    }
    CHECK(bad == 0, "%d of 2,000,000 scaled vectors off", bad);
}

/*
 * The kernel alone against long double, on its documented bounds (cardan_fixed.c, before
 * quat_octant): the angle within QDOC_K rad; the length, for lengths below 2^32, within
 * QDOC_L relative plus the rounding to whole input units and the low bit that den >= 2^31
 * drops (2 units).  Inputs: every table point k / 128 at scales from 1 to 2^24, both sides of
 * every point where the table index changes, the edges (num = 0, num = den, den = 1, den near
 * 2^30, 2^31 and 2^32), and 4 x 10^6 random vectors of log-uniform scale.
 */
static void test_quat_kernel(void)
{
    double wa = 0.0;
    double wl_rel = 0.0;
    long n = 0;
    int bad = 0;
    uint32_t worst_num = 0;
    uint32_t worst_den = 0;
    for (int pass = 0; pass < 3; pass++) {
        const long count = pass == 0 ? 129L * 25L : (pass == 1 ? 256L * 128L * 4L : 4000000L);
        for (long j = 0; j < count; j++) {
            uint32_t num;
            uint32_t den;
            if (pass == 0) {
                const uint32_t k = (uint32_t)(j % 129);
                const uint32_t m = 1u << (j / 129);
                den = 128u * m;
                num = k * m;
            } else if (pass == 1) {
                /* den across the seed intervals of [2^30, 2^31), num just below and above the
                 * points (k + 1/2) den / 128 where the table index changes */
                const uint32_t i = (uint32_t)(j / 512);
                const uint32_t k = (uint32_t)((j / 4) % 128);
                const uint32_t side = (uint32_t)(j % 4);
                den = 0x40000000u + (i << 22) + (uint32_t)(rng_next() & 0x3FFFFFu);
                const uint64_t mid = ((uint64_t)(2u * k + 1u) * den) / 256u;
                const int64_t d = side == 0 ? -2 : (side == 1 ? -1 : (side == 2 ? 1 : 2));
                num = (uint32_t)((int64_t)mid + d);
                if (num > den) {
                    num = den;
                }
            } else {
                const unsigned sh = (unsigned)(rng_next() % 32u);
                den = (uint32_t)(rng_next() >> 32) >> sh;
                den = den == 0u ? 1u : den;
                num = (uint32_t)(((rng_next() >> 32) * (uint64_t)den) >> 32);
                if (j < 64) {
                    /* edges */
                    static const uint32_t dens[8] = {1u,          2u,          0x3FFFFFFFu,
                                                     0x40000000u, 0x7FFFFFFFu, 0x80000000u,
                                                     0xFFFFFFFEu, 0xFFFFFFFFu};
                    den = dens[j % 8];
                    num = (j / 8) % 2 == 0 ? 0u : den;
                    num = (j / 16) % 2 == 0 ? num : den / 2u;
                    num = (j / 32) % 2 == 0 ? num : den - 1u;
                }
            }
            double ea;
            double el;
            ld len;
            octant_err(num, den, &ea, &el, &len);
            n++;
            if (ea > wa) {
                wa = ea;
                worst_num = num;
                worst_den = den;
            }
            int ok = ea <= QDOC_K;
            if (len < 4294967295.0L) {
                const double rel = (double)((ld)el / len);
                if (len >= 1073741824.0L && rel > wl_rel) {
                    wl_rel = rel;
                }
                ok = ok && (ld)el <= (ld)QDOC_L * len + 2.0L;
            }
            if (!ok && ++bad <= 8) {
                CHECK(0, "(%u, %u): angle error %.3g rad, length error %.3g units of %.10Lg", den,
                      num, ea, el, len);
            }
        }
    }
    test_figure("quaternion kernel",
                "%ld vectors: angle within %.3g rad (bound %g; worst at den %u num %u), "
                "length within a relative %.3g for lengths above 2^30 (bound %g)",
                n, wa, QDOC_K, worst_den, worst_num, wl_rel, QDOC_L);
    CHECK(bad == 0, "%d vectors beyond the kernel's documented bounds", bad);
}

/* ---- many matrices: the single call's statuses and bits ---- */

/*
 * Matrix k of the mixed Q30 set: rotations, near and at the lock, quarter
 * turns (exact 0 and +-2^30 entries), |sin theta| (Cardanian) or |cos theta|
 * (Eulerian) at FAST_MAX and a few LSB off, |cos theta| or |sin theta| near
 * the lock threshold, phi at odd multiples of pi/4 (rows with equal
 * components), one entry moved by up to 2^21 LSB (the Newton-Schulz path and
 * beyond the tolerance), random bits, entries just beyond 1 + tol, and
 * vectors whose larger component lies just below a power of two (the
 * normalisations' edges); the families shuffled so that the lanes of one
 * block mix.
 */
static void many_matrix_q30(int s, int32_t m[9])
{
    const int eu = is_euler(s);
    const uint64_t family = rng_next() % 10;
    ld phi = rng_range(-REF_PI, REF_PI);
    ld psi = rng_range(-REF_PI, REF_PI);
    ld theta = eu ? rng_range(0, REF_PI) : rng_range(-REF_PI / 2, REF_PI / 2);
    const int upper = (int)(rng_next() & 1u);
    const ld sgn = (rng_next() & 1u) ? 1.0L : -1.0L;
    int32_t fast_entry = 0; /* family 3: |the entry that decides psi's path| */
    if (family == 1) {
        /* near the lock, or at it */
        const int k = (int)(rng_next() % 10);
        theta = lock_theta(s, upper) + (k == 9 ? 0.0L : sgn * powl(10.0L, -(ld)(k + 1)));
    } else if (family == 2) {
        phi = (ld)((int)(rng_next() % 4) - 1) * REF_PI / 2;
        psi = (ld)((int)(rng_next() % 4) - 1) * REF_PI / 2;
        theta =
            eu ? (ld)(rng_next() % 3) * REF_PI / 2 : (ld)((int)(rng_next() % 3) - 1) * REF_PI / 2;
    } else if (family == 3) {
        /* the entry that decides psi's path (Cardanian t31 = sin theta, Eulerian t11 =
         * cos theta) at FAST_MAX + d */
        fast_entry = (int32_t)FAST_MAX + (int32_t)(rng_next() % 7) - 3;
        const ld v = (ld)fast_entry / 1073741824.0L;
        theta = eu ? (sgn > 0 ? acosl(v) : REF_PI - acosl(v)) : sgn * asinl(v);
    } else if (family == 4) {
        /* the length of phi's row (|cos theta| or |sin theta|) at the lock threshold + d */
        const ld v =
            ((ld)CARDAN_LOCK_THRESHOLD_Q + (ld)((int)(rng_next() % 9) - 4)) / 1073741824.0L;
        theta = eu ? (upper ? REF_PI - asinl(v) : asinl(v)) : sgn * acosl(v);
    } else if (family == 5) {
        phi = (ld)(2 * (int)(rng_next() % 4) - 3) * REF_PI / 4;
    } else if (family == 9) {
        /* normalisation edges: phi's row of length 2^k - d (k = 27..30) nearly along an axis,
         * or (at and near the lock) the combination's pair near 2 (2^31) along an axis */
        const ld eps = sgn * powl(10.0L, -(ld)(4 + rng_next() % 5));
        if (rng_next() & 1u) {
            const ld v =
                (ld)((1u << (27 + rng_next() % 4)) - (uint32_t)(rng_next() % 5)) / 1073741824.0L;
            theta = eu ? (upper ? REF_PI - asinl(v) : asinl(v)) : sgn * acosl(v);
            phi = (ld)((int)(rng_next() % 4) - 1) * REF_PI / 2 + eps;
        } else {
            const int k = (int)(rng_next() % 6);
            theta = lock_theta(s, upper) + (k == 5 ? 0.0L : sgn * powl(10.0L, -(ld)(k + 2)));
            phi = (ld)((int)(rng_next() % 4) - 1) * REF_PI / 2 + eps;
            psi = (ld)((int)(rng_next() % 4) - 1) * REF_PI / 2;
        }
    }
    ld t[3][3];
    ref_matrix(seq_names[s], phi, theta, psi, t);
    matrix_q30(t, m);
    if (family == 3) {
        const cardan_seq_info *si = &cardan_seq_table[seq_of(s)];
        int32_t *e = &m[si->idx[eu ? 0 : 6]];
        *e = *e < 0 ? -fast_entry : fast_entry; /* exactly (rounding the angle may miss by 1) */
    } else if (family == 6) {
        /* one entry off by up to +-2^b LSB, b in 0..21 (tolerance: 1073742) */
        const int64_t r = (int64_t)1 << (rng_next() % 22);
        m[rng_next() % 9] += (int32_t)((int64_t)(rng_next() % (uint64_t)(2 * r + 1)) - r);
    } else if (family == 7) {
        for (int i = 0; i < 9; i++) {
            m[i] = (int32_t)(uint32_t)rng_next();
        }
    } else if (family == 8) {
        static const int32_t edge[4] = {ELEM_MAX, ELEM_MAX + 1, INT32_MIN, -ELEM_MAX - 1};
        m[rng_next() % 9] = edge[rng_next() % 4];
    }
}

MANY_CHECK(many_check_q, int32_t, cardan_angles_q, cardan_angles_from_matrix_q30,
           cardan_angles_from_matrices_q30)
MANY_CHECK(many_check_q_loop, int32_t, cardan_angles_q, cardan_angles_from_matrix_q30,
           cardan_angles_from_matrices_q30_loop)
#if defined(CARDAN_TEST_AVX2)
MANY_CHECK(many_check_q_avx2, int32_t, cardan_angles_q, cardan_angles_from_matrix_q30,
           cardan_angles_from_matrices_q30_avx2)
#endif

/*
 * cardan_angles_from_matrices_q30 (and its loop and, on CPUs with AVX2, its
 * 24 lanes) against cardan_angles_from_matrix_q30 on the mixed set, bit
 * for bit and status for status, for all 12 sequences; its argument errors.
 */
static void test_matrices_same_bits(void)
{
    static int32_t tm[9 * MANY_N];
    static cardan_angles_q o1[MANY_N], a1[MANY_N], o2[MANY_N], a2[MANY_N];
    static cardan_status st[MANY_N];
    static cardan_status st2[MANY_N];
    long bad = 0;
    long failed = 0;
    long locked = 0;
    long near = 0;
    int lanes = 0;
#if defined(CARDAN_TEST_AVX2)
    lanes = __builtin_cpu_supports("avx2");
#endif
    rng_state = 0x0123456789ABCDEFu;
    for (int s = 0; s < 12; s++) {
        const cardan_seq seq = seq_of(s);
        const cardan_seq_info *si = &cardan_seq_table[seq];
        for (size_t k = 0; k < MANY_N; k++) {
            many_matrix_q30(s, tm + 9 * k);
            const int32_t v = tm[9 * k + si->idx[si->euler ? 0 : 6]];
            near += (v < 0 ? -(int64_t)v : v) > (int64_t)FAST_MAX;
        }
        bad += many_check_q(seq, tm, o1, a1, o2, a2, st, st2);
        bad += many_check_q_loop(seq, tm, o1, a1, o2, a2, st, st2);
#if defined(CARDAN_TEST_AVX2)
        if (lanes) {
            bad += many_check_q_avx2(seq, tm, o1, a1, o2, a2, st, st2);
        }
#endif
        for (size_t k = 0; k < MANY_N; k++) {
            failed += st[k] != CARDAN_OK;
            locked += st[k] == CARDAN_OK && o1[k].lock != CARDAN_LOCK_NONE;
        }
    }
    CHECK(bad == 0, "%ld mismatches between the many-matrix entries and the single call", bad);
#if defined(CARDAN_TEST_AVX2)
    if (lanes) {
        /* the lanes' reciprocal seeds (a float division) against the table, all 256 */
        const uint32_t *qa;
        const uint32_t *ql;
        const uint32_t *qr;
        const uint16_t *recip;
        cardan_fixed_test_tables(&qa, &ql, &qr, &recip);
        uint32_t seed[256];
        cardan_fixed_avx2_test_seeds(seed);
        int seeds_bad = 0;
        for (int k = 0; k < 256; k++) {
            seeds_bad += seed[k] != recip[k];
        }
        CHECK(seeds_bad == 0, "%d of 256 lane reciprocal seeds differ from recip_tab", seeds_bad);
        /* other rounding modes: the same bits (the entry leaves the lanes for the loop) */
        static const int modes[3] = {FE_UPWARD, FE_DOWNWARD, FE_TOWARDZERO};
        long bad_modes = 0;
        for (int m = 0; m < 3; m++) {
            const cardan_seq seq = seq_of(m);
            rng_state = 0x0123456789ABCDEFu + (uint64_t)m;
            for (size_t k = 0; k < MANY_N; k++) {
                many_matrix_q30(m, tm + 9 * k);
            }
            CHECK(fesetround(modes[m]) == 0, "fesetround %d", modes[m]);
            bad_modes += many_check_q_avx2(seq, tm, o1, a1, o2, a2, st, st2);
            (void)fesetround(FE_TONEAREST);
        }
        CHECK(bad_modes == 0, "%ld mismatches of the AVX2 entry under directed rounding",
              bad_modes);
        /* the inexact exception unmasked (MXCSR bit 12 clear): the lanes' float steps would
         * trap (SIGFPE ends this program); the entry must take the loop */
        const unsigned csr = _mm_getcsr();
        _mm_setcsr(csr & ~0x1000u);
        const long bad_trap = many_check_q_avx2(seq_of(3), tm, o1, a1, o2, a2, st, st2);
        _mm_setcsr(csr);
        CHECK(bad_trap == 0, "%ld mismatches of the AVX2 entry with inexact unmasked", bad_trap);
    }
#endif
    test_figure("many Q30 matrices",
                "12 x %d mixed matrices through the public entry, its loop%s: %ld mismatches "
                "(%ld failed, %ld locked, %ld beyond FAST_MAX)",
                (int)MANY_N, lanes ? " and its AVX2 lanes" : "", bad, failed, locked, near);
    if (!lanes) {
        test_skip("this CPU has no AVX2 (or this is not x86-64): the AVX2 lanes are not "
                  "run; the public entry and the loop were compared");
    }
    /* argument errors: nothing written */
    cardan_angles_q pat;
    memset(&pat, 0x5A, sizeof pat);
    o2[0] = pat;
    CHECK(cardan_angles_from_matrices_q30(CARDAN_SEQ_COUNT, 1, tm, o2, NULL, NULL) ==
              CARDAN_ERR_ARG,
          "bad seq accepted");
    CHECK(cardan_angles_from_matrices_q30(CARDAN_XYZ, 1, NULL, o2, NULL, NULL) == CARDAN_ERR_ARG,
          "NULL t accepted");
    CHECK(cardan_angles_from_matrices_q30(CARDAN_XYZ, 1, tm, NULL, NULL, NULL) == CARDAN_ERR_ARG,
          "NULL out accepted");
    CHECK(cardan_angles_from_matrices_q30(CARDAN_XYZ, 0, NULL, NULL, NULL, NULL) == CARDAN_OK,
          "n = 0 with NULL arrays is not OK");
    CHECK(memcmp(&o2[0], &pat, sizeof pat) == 0, "an argument error wrote out");
}

static const test_case cases[] = {
    TEST(test_quat_tables),
    TEST(test_quat_kernel),
    TEST(test_quat_kernel_scale),
    TEST(test_random_million),
    TEST(test_grid),
    TEST(test_near_lock),
    TEST(test_shared_vectors),
    TEST(test_not_quite_rotation),
    TEST(test_deviation_shortcut),
    TEST(test_quat_matrix),
    TEST(test_quat_q14_bound),
    TEST(test_quat_random),
    TEST(test_quat_near_lock),
    TEST(test_quat_singular),
    TEST(test_quat_midpoint),
    TEST(test_quat_edges_errors),
    TEST(test_joints),
    TEST(test_tracker_paths),
    TEST(test_tracker_lock),
    TEST(test_tracker_reset_errors),
    TEST(test_tracker_rebase_q),
    TEST(test_input_errors),
    TEST(test_conversions),
    TEST(test_matrices_same_bits),
};

int main(int argc, char **argv)
{
    derive_locks();
    derive_lock_probes();
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
