/* SPDX-License-Identifier: MIT */
/**
 * @file test_cardan.c
 * @brief cardan.h (double and float) against the shared 50-digit vectors and long-double
 * references.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cardan.h"
#include "cardan_internal.h" /* the sequence table; the SSE2/AVX2 objects' entries */
#include "many_check.h"
#include "reference.h"
#include "testlib.h"

static const char *const seq_names[12] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX",
                                          "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ"};

static cardan_seq seq_of(int s)
{
    cardan_seq q;
    (void)cardan_seq_parse(seq_names[s], &q);
    return q;
}

/* Canonical ranges, with pi and pi/2 as rounded to the type under test. */
/* +1 if the first three distinct axes of the name are a cyclic order of X, Y, Z, else -1. */
static int cardan_seq_table_parity(int s)
{
    const char *n = seq_names[s];
    const int i = n[0] - 'X';
    const int j = n[1] - 'X';
    return ((j - i + 3) % 3 == 1) ? 1 : -1;
}

static int in_canonical(int use_float, int euler, double phi, double theta, double psi)
{
    const double pi = use_float ? (double)(float)M_PI : M_PI;
    int ok = phi > -pi && phi <= pi && psi > -pi && psi <= pi;
    if (euler) {
        ok = ok && theta >= 0.0 && theta <= pi;
    } else {
        ok = ok && theta >= -pi / 2 && theta <= pi / 2; /* pi/2 = pi*0.5 exactly */
    }
    return ok;
}

/* ---- shared vectors ---- */

typedef struct {
    double far3;    /* all three angles, dsing > 1e-2, not perturbed */
    double near_tc; /* theta and combo, every non-perturbed row */
    double pert_tc; /* theta and combo, perturbed rows */
    double alt;     /* other set, far rows */
    long rows;
} vec_err;

static void vectors_one(int s, int use_float, vec_err *e)
{
    char rel[64];
    char path[512];
    snprintf(rel, sizeof rel, "vectors/vectors_%s.csv", seq_names[s]);
    FILE *f = test_open_shared(rel, path, sizeof path);
    if (f == NULL) {
        return;
    }
    const cardan_seq seq = seq_of(s);
    const int euler = cardan_seq_is_euler(seq);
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
        e->rows++;
        double phi;
        double theta;
        double psi;
        double combo;
        double aphi;
        double atheta;
        double apsi;
        cardan_lock lock;
        cardan_status st;
        if (use_float) {
            float tf[9];
            for (int i = 0; i < 9; i++) {
                tf[i] = (float)v.t[i];
            }
            cardan_angles_f a;
            cardan_angles_f b;
            st = cardan_angles_from_matrix_f(seq, tf, &a, &b);
            phi = a.phi;
            theta = a.theta;
            psi = a.psi;
            combo = a.combo;
            lock = a.lock;
            aphi = b.phi;
            atheta = b.theta;
            apsi = b.psi;
        } else {
            cardan_angles a;
            cardan_angles b;
            st = cardan_angles_from_matrix(seq, v.t, &a, &b);
            phi = a.phi;
            theta = a.theta;
            psi = a.psi;
            combo = a.combo;
            lock = a.lock;
            aphi = b.phi;
            atheta = b.theta;
            apsi = b.psi;
        }
        CHECK(st == CARDAN_OK, "%s:%ld status %d", path, lineno, st);
        if (st != CARDAN_OK) {
            continue;
        }
        CHECK(!isnan(phi) && !isnan(theta) && !isnan(psi), "%s:%ld NaN", path, lineno);
        CHECK(in_canonical(use_float, euler, phi, theta, psi),
              "%s:%ld out of range %.17g %.17g %.17g", path, lineno, phi, theta, psi);
        const double pi_t = use_float ? (double)(float)M_PI : M_PI;
        CHECK(combo > -pi_t && combo <= pi_t, "%s:%ld combo out of range", path, lineno);
        const int perturbed = strncmp(v.family, "perturbed", 9) == 0;
        const double dt = fabs(theta - v.theta);
        const double dc = ref_angdiff(combo, v.combo);
        /* the combination must also hold between the returned phi and psi */
        const double sigma = v.combo_sum ? 1.0 : -1.0;
        if (v.dsing < 1.0) {
            CHECK((lock == CARDAN_LOCK_NONE) || ((lock == CARDAN_LOCK_SUM) == v.combo_sum),
                  "%s:%ld lock kind", path, lineno);
        }
        if (perturbed) {
            e->pert_tc = fmax(e->pert_tc, fmax(dt, dc));
            continue;
        }
        const double dcons = ref_angdiff((ld)phi + sigma * (ld)psi, combo);
        if (v.dsing < 1e-2) {
            CHECK(dcons < (use_float ? 1e-6 : 4e-15), "%s:%ld phi,psi inconsistent with combo %g",
                  path, lineno, dcons);
        }
        e->near_tc = fmax(e->near_tc, fmax(dt, dc));
        if (v.singular) {
            CHECK(lock != CARDAN_LOCK_NONE, "%s:%ld exact lock not flagged", path, lineno);
            CHECK(psi == 0.0 && phi == combo, "%s:%ld lock split", path, lineno);
        }
        if (v.dsing > 1e-2) {
            const double d3 = fmax(ref_angdiff(phi, v.phi), fmax(dt, ref_angdiff(psi, v.psi)));
            e->far3 = fmax(e->far3, d3);
            /* other set: (phi + pi, pi - theta or -theta, psi + pi) */
            const ld rth = euler ? -(ld)v.theta : REF_PI - (ld)v.theta;
            const double da =
                fmax(ref_angdiff(aphi, (ld)v.phi + REF_PI),
                     fmax(ref_angdiff(atheta, rth), ref_angdiff(apsi, (ld)v.psi + REF_PI)));
            e->alt = fmax(e->alt, da);
            CHECK(aphi > -pi_t && aphi <= pi_t && apsi > -pi_t && apsi <= pi_t && atheta > -pi_t &&
                      atheta <= pi_t,
                  "%s:%ld alt out of range", path, lineno);
        }
    }
    fclose(f);
}

static void vectors_run(int use_float)
{
    const double lim_far = use_float ? 6e-7 : 2e-15;
    const double lim_near = use_float ? 1e-6 : 4e-15;
    const double lim_pert = 2e-6;
    vec_err tot = {0, 0, 0, 0, 0};
    for (int s = 0; s < 12; s++) {
        vec_err e = {0, 0, 0, 0, 0};
        vectors_one(s, use_float, &e);
        if (e.rows == 0) {
            test_skip("shared vectors not found (set CARDAN_SHARED_DIR)");
            return;
        }
        CHECK(e.far3 <= lim_far, "%s far: %.3g > %.3g", seq_names[s], e.far3, lim_far);
        CHECK(e.alt <= lim_far, "%s alt: %.3g > %.3g", seq_names[s], e.alt, lim_far);
        CHECK(e.near_tc <= lim_near, "%s theta/combo: %.3g > %.3g", seq_names[s], e.near_tc,
              lim_near);
        CHECK(e.pert_tc <= lim_pert, "%s perturbed: %.3g > %.3g", seq_names[s], e.pert_tc,
              lim_pert);
        tot.far3 = fmax(tot.far3, e.far3);
        tot.alt = fmax(tot.alt, e.alt);
        tot.near_tc = fmax(tot.near_tc, e.near_tc);
        tot.pert_tc = fmax(tot.pert_tc, e.pert_tc);
        tot.rows += e.rows;
    }
    test_figure(use_float ? "vectors float worst" : "vectors double worst",
                "%ld rows: far(3 angles) %.3g, alt %.3g, theta/combo %.3g, perturbed %.3g rad",
                tot.rows, tot.far3, tot.alt, tot.near_tc, tot.pert_tc);
}

static void test_vectors_double(void)
{
    vectors_run(0);
}

static void test_vectors_float(void)
{
    vectors_run(1);
}

/* ---- random rotations against the long-double reference ---- */

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;

static uint64_t rng_next(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 0x2545F4914F6CDD1Dull;
}

/* uniform in [a, b) */
static ld rng_uniform(ld a, ld b)
{
    return a + (b - a) * (ld)(rng_next() >> 11) * (1.0L / 9007199254740992.0L);
}

static ld lock_theta(int euler, int upper)
{
    if (euler) {
        return upper ? REF_PI : 0.0L;
    }
    return upper ? REF_PI / 2 : -REF_PI / 2;
}

/* A random canonical angle set; near > 0 puts theta within near of a lock. */
static void random_angles(int euler, ld near, ld a[3])
{
    a[0] = rng_uniform(-REF_PI, REF_PI);
    a[2] = rng_uniform(-REF_PI, REF_PI);
    if (near > 0) {
        const int upper = (int)(rng_next() & 1u);
        const ld d = near * rng_uniform(0.5L, 1.0L);
        const ld l = lock_theta(euler, upper);
        a[1] = upper ? l - d : l + d;
    } else if (euler) {
        a[1] = acosl(rng_uniform(-1.0L, 1.0L));
    } else {
        a[1] = asinl(rng_uniform(-1.0L, 1.0L));
    }
}

typedef struct {
    double far3;
    double tc;
} rnd_err;

static void random_one(int s, int use_float, ld near, long n, rnd_err *e)
{
    const cardan_seq seq = seq_of(s);
    const int euler = cardan_seq_is_euler(seq);
    for (long k = 0; k < n; k++) {
        ld ang[3];
        random_angles(euler, near, ang);
        ld tl[3][3];
        ref_matrix(seq_names[s], ang[0], ang[1], ang[2], tl);
        double td[9];
        float tf[9];
        for (int i = 0; i < 9; i++) {
            td[i] = (double)tl[i / 3][i % 3];
            tf[i] = (float)tl[i / 3][i % 3];
            if (use_float) {
                td[i] = (double)tf[i];
            }
        }
        double got[3];
        double combo;
        cardan_status st;
        cardan_lock lock;
        if (use_float) {
            cardan_angles_f a;
            st = cardan_angles_from_matrix_f(seq, tf, &a, NULL);
            got[0] = a.phi;
            got[1] = a.theta;
            got[2] = a.psi;
            combo = a.combo;
            lock = a.lock;
        } else {
            cardan_angles a;
            st = cardan_angles_from_matrix(seq, td, &a, NULL);
            got[0] = a.phi;
            got[1] = a.theta;
            got[2] = a.psi;
            combo = a.combo;
            lock = a.lock;
        }
        CHECK(st == CARDAN_OK, "%s status %d", seq_names[s], st);
        ld q[3][3];
        ref_polar(td, q);
        if (near == 0) {
            ld ref[3];
            ref_angles(seq_names[s], q, ref);
            double c = euler ? (double)fabsl(sinl(ref[1])) : (double)fabsl(cosl(ref[1]));
            if (c > 1e-2) {
                const double d =
                    fmax(ref_angdiff(got[0], ref[0]),
                         fmax(fabs(got[1] - (double)ref[1]), ref_angdiff(got[2], ref[2])));
                if (d > e->far3) {
                    e->far3 = d;
                }
            }
        } else {
            /* theta and the combination of the generating angles (of the
             * nearest rotation of the rounded matrix to within ~eps) */
            const int upper = euler ? ang[1] > REF_PI / 2 : ang[1] > 0;
            const int kind_sum = euler ? !upper : (upper == (cardan_seq_table_parity(s) > 0));
            CHECK(lock == CARDAN_LOCK_NONE || (lock == CARDAN_LOCK_SUM) == kind_sum, "%s lock kind",
                  seq_names[s]);
            const ld cref = ang[0] + (kind_sum ? 1.0L : -1.0L) * ang[2];
            const double d = fmax(fabs(got[1] - (double)ang[1]), ref_angdiff(combo, cref));
            /* and phi, psi consistent with it */
            const ld sigma = kind_sum ? 1.0L : -1.0L;
            const double dc = ref_angdiff((ld)got[0] + sigma * (ld)got[2], (ld)combo);
            e->tc = fmax(e->tc, fmax(d, dc));
        }
    }
}

static void random_run(int use_float)
{
    rnd_err far = {0, 0};
    rnd_err near = {0, 0};
    const long n = 20000;
    for (int s = 0; s < 12; s++) {
        random_one(s, use_float, 0, n, &far);
        static const ld nears[4] = {1e-3L, 1e-6L, 1e-9L, 1e-13L};
        for (int k = 0; k < 4; k++) {
            random_one(s, use_float, nears[k], n / 8, &near);
        }
    }
    const double lf = use_float ? 6e-7 : 2e-15;
    const double ln = use_float ? 1e-6 : 4e-15;
    CHECK(far.far3 <= lf, "far %.3g > %.3g", far.far3, lf);
    CHECK(near.tc <= ln, "near theta/combo %.3g > %.3g", near.tc, ln);
    test_figure(use_float ? "random float worst" : "random double worst",
                "%ld rotations: far(3 angles) %.3g rad, near-lock theta/combo %.3g rad",
                12 * (n + n / 2), far.far3, near.tc);
}

static void test_random_double(void)
{
    random_run(0);
}

static void test_random_float(void)
{
    random_run(1);
}

/* ---- gimbal lock: which combination, derived from the definition ---- */

/* An exactly singular matrix: the long-double product rounded, entries that
 * are zero in exact arithmetic set to zero. */
static void lock_matrix(int s, ld phi, ld theta, ld psi, double t[9])
{
    ld m[3][3];
    ref_matrix(seq_names[s], phi, theta, psi, m);
    for (int i = 0; i < 9; i++) {
        const ld v = m[i / 3][i % 3];
        t[i] = fabsl(v) < 1e-15L ? 0.0 : (double)v;
    }
}

static void test_lock_each_sequence(void)
{
    for (int s = 0; s < 12; s++) {
        const cardan_seq seq = seq_of(s);
        const int euler = cardan_seq_is_euler(seq);
        for (int upper = 0; upper < 2; upper++) {
            const ld th = lock_theta(euler, upper);
            /* Which combination does the matrix fix?  Shift phi and psi by +d
             * and -d (sum kept) or both by +d (difference kept): the kept
             * one leaves T unchanged.  Derived from T's definition only. */
            ld a[3][3];
            ld b[3][3];
            ld c[3][3];
            ref_matrix(seq_names[s], 0.4L, th, 0.1L, a);
            ref_matrix(seq_names[s], 0.4L + 0.3L, th, 0.1L - 0.3L, b);
            ref_matrix(seq_names[s], 0.4L + 0.3L, th, 0.1L + 0.3L, c);
            ld db = 0;
            ld dcm = 0;
            for (int i = 0; i < 3; i++) {
                for (int j = 0; j < 3; j++) {
                    db = fmaxl(db, fabsl(a[i][j] - b[i][j]));
                    dcm = fmaxl(dcm, fabsl(a[i][j] - c[i][j]));
                }
            }
            const int sum = db < 1e-15L;
            CHECK(sum != (dcm < 1e-15L), "%s: exactly one combination is fixed", seq_names[s]);
            for (int k = 0; k < 50; k++) {
                const ld phi = rng_uniform(-REF_PI, REF_PI);
                const ld psi = rng_uniform(-REF_PI, REF_PI);
                double t[9];
                lock_matrix(s, phi, th, psi, t);
                cardan_angles o;
                cardan_angles alt;
                const cardan_status st = cardan_angles_from_matrix(seq, t, &o, &alt);
                CHECK(st == CARDAN_OK, "%s status", seq_names[s]);
                CHECK(o.lock == (sum ? CARDAN_LOCK_SUM : CARDAN_LOCK_DIFF), "%s %s: lock %d",
                      seq_names[s], upper ? "upper" : "lower", o.lock);
                CHECK(o.theta == (double)th || (euler && !upper && o.theta == 0.0),
                      "%s theta %.17g not exact", seq_names[s], o.theta);
                const ld comb = sum ? phi + psi : phi - psi;
                CHECK(ref_angdiff(o.combo, comb) <= 4e-16, "%s combo %.17g vs %.17Lg", seq_names[s],
                      o.combo, comb);
                CHECK(o.psi == 0.0 && o.phi == o.combo, "%s split psi=0", seq_names[s]);
                /* the reported angles reproduce the matrix */
                double back[9];
                (void)cardan_matrix_from_angles(seq, o.phi, o.theta, o.psi, back);
                double dm = 0;
                for (int i = 0; i < 9; i++) {
                    dm = fmax(dm, fabs(back[i] - t[i]));
                }
                CHECK(dm < 1e-15, "%s lock angles do not reproduce T (%.3g)", seq_names[s], dm);
                (void)cardan_matrix_from_angles(seq, alt.phi, alt.theta, alt.psi, back);
                dm = 0;
                for (int i = 0; i < 9; i++) {
                    dm = fmax(dm, fabs(back[i] - t[i]));
                }
                CHECK(dm < 1e-15, "%s lock alt set does not reproduce T (%.3g)", seq_names[s], dm);
                /* float: same flag, theta and combination */
                float tf[9];
                for (int i = 0; i < 9; i++) {
                    tf[i] = (float)t[i];
                }
                cardan_angles_f of;
                CHECK(cardan_angles_from_matrix_f(seq, tf, &of, NULL) == CARDAN_OK, "float status");
                CHECK(of.lock == o.lock, "%s float lock flag", seq_names[s]);
                CHECK(fabs((double)of.theta - (double)th) <= 2e-7 &&
                          ref_angdiff(of.combo, comb) <= 1e-6,
                      "%s float theta/combo", seq_names[s]);
            }
        }
    }
}

/* ---- input checks ---- */

static void test_input_errors(void)
{
    double t[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    cardan_angles o = {0};
    o.phi = 123.0;
    CHECK(cardan_angles_from_matrix((cardan_seq)12, t, &o, NULL) == CARDAN_ERR_ARG, "bad seq");
    CHECK(cardan_angles_from_matrix((cardan_seq)-1, t, &o, NULL) == CARDAN_ERR_ARG, "negative seq");
    CHECK(cardan_angles_from_matrix(CARDAN_XYZ, NULL, &o, NULL) == CARDAN_ERR_ARG, "NULL t");
    CHECK(cardan_angles_from_matrix(CARDAN_XYZ, t, NULL, NULL) == CARDAN_ERR_ARG, "NULL out");
    for (int i = 0; i < 9; i++) {
        const double bad[3] = {NAN, INFINITY, -INFINITY};
        for (int b = 0; b < 3; b++) {
            double u[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
            u[i] = bad[b];
            CHECK(cardan_angles_from_matrix(CARDAN_ZXZ, u, &o, NULL) == CARDAN_ERR_NONFINITE,
                  "non-finite entry %d", i);
            float uf[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
            uf[i] = (float)bad[b];
            cardan_angles_f of;
            CHECK(cardan_angles_from_matrix_f(CARDAN_ZXZ, uf, &of, NULL) == CARDAN_ERR_NONFINITE,
                  "float non-finite entry %d", i);
        }
    }
    CHECK(o.phi == 123.0, "output untouched on error");
    /* not rotations: scaled, reflection (det -1), a general matrix, zero */
    const double notrot[4][9] = {
        {1.01, 0, 0, 0, 1.01, 0, 0, 0, 1.01},
        {1, 0, 0, 0, 1, 0, 0, 0, -1},
        {0.5, 0.2, 0.1, -0.3, 0.9, 0.4, 0.2, 0.1, 0.8},
        {0, 0, 0, 0, 0, 0, 0, 0, 0},
    };
    for (int k = 0; k < 4; k++) {
        CHECK(cardan_angles_from_matrix(CARDAN_XYZ, notrot[k], &o, NULL) == CARDAN_ERR_NOT_ROTATION,
              "not a rotation %d", k);
        double q[4];
        CHECK(cardan_quat_from_matrix(notrot[k], q) == CARDAN_ERR_NOT_ROTATION, "quat %d", k);
    }
    /* just beyond and within the tolerance */
    double scaled[9] = {1 + 0.6e-3, 0, 0, 0, 1 + 0.6e-3, 0, 0, 0, 1 + 0.6e-3};
    CHECK(cardan_angles_from_matrix(CARDAN_XYZ, scaled, &o, NULL) == CARDAN_ERR_NOT_ROTATION,
          "deviation 1.2e-3 rejected");
    double matrix_bad[9];
    (void)cardan_matrix_from_angles(CARDAN_XYZ, 5.0, 0.1, 0.2, matrix_bad);
    CHECK(cardan_matrix_from_angles(CARDAN_XYZ, NAN, 0, 0, matrix_bad) == CARDAN_ERR_NONFINITE,
          "NaN angle");
    CHECK(cardan_matrix_from_angles((cardan_seq)99, 0, 0, 0, matrix_bad) == CARDAN_ERR_ARG,
          "bad seq");
}

/* Within tolerance: the angles are those of the nearest rotation. */
static void test_noisy_matrix_nearest_rotation(void)
{
    double worst = 0;
    for (int s = 0; s < 12; s++) {
        const cardan_seq seq = seq_of(s);
        for (int k = 0; k < 2000; k++) {
            ld ang[3];
            random_angles(cardan_seq_is_euler(seq), 0, ang);
            ld m[3][3];
            ref_matrix(seq_names[s], ang[0], ang[1], ang[2], m);
            double t[9];
            const ld amp = (k % 2) ? 3e-4L : 1e-7L;
            for (int i = 0; i < 9; i++) {
                t[i] = (double)(m[i / 3][i % 3] + rng_uniform(-amp, amp));
            }
            cardan_angles o;
            CHECK(cardan_angles_from_matrix(seq, t, &o, NULL) == CARDAN_OK, "noisy accepted");
            ld q[3][3];
            ref_polar(t, q);
            ld ref[3];
            ref_angles(seq_names[s], q, ref);
            const double c = cardan_seq_is_euler(seq) ? (double)fabsl(sinl(ref[1]))
                                                      : (double)fabsl(cosl(ref[1]));
            if (c > 1e-2) {
                const double d =
                    fmax(ref_angdiff(o.phi, ref[0]),
                         fmax(fabs(o.theta - (double)ref[1]), ref_angdiff(o.psi, ref[2])));
                worst = fmax(worst, d);
            }
        }
    }
    CHECK(worst <= 4e-15, "noisy matrices: %.3g from the nearest rotation", worst);
    test_figure("noisy (<=3e-4) matrices vs nearest rotation", "%.3g rad", worst);
}

/* ---- round trips and the convention itself ---- */

static void test_matrix_from_angles_matches_definition(void)
{
    double worst = 0;
    for (int s = 0; s < 12; s++) {
        for (int k = 0; k < 1000; k++) {
            ld a[3];
            random_angles(cardan_seq_is_euler(seq_of(s)), 0, a);
            ld m[3][3];
            ref_matrix(seq_names[s], a[0], a[1], a[2], m);
            double t[9];
            CHECK(cardan_matrix_from_angles(seq_of(s), (double)a[0], (double)a[1], (double)a[2],
                                            t) == CARDAN_OK,
                  "status");
            for (int i = 0; i < 9; i++) {
                worst = fmax(worst, (double)fabsl((ld)t[i] - m[i / 3][i % 3]));
            }
        }
    }
    CHECK(worst < 1e-15, "matrix_from_angles vs definition: %.3g", worst);
    /* the seed's XYZ entries, literally */
    double t[9];
    const double ph = 0.3;
    const double th = -0.7;
    const double ps = 1.9;
    (void)cardan_matrix_from_angles(CARDAN_XYZ, ph, th, ps, t);
    CHECK(fabs(t[6] - sin(th)) < 1e-16 && fabs(t[7] + sin(ph) * cos(th)) < 1e-16 &&
              fabs(t[8] - cos(ph) * cos(th)) < 1e-16 && fabs(t[3] + cos(th) * sin(ps)) < 1e-16 &&
              fabs(t[0] - cos(th) * cos(ps)) < 1e-16,
          "seed equation [3]");
}

/* ---- tracker on synthetic trajectories with known generating angles ---- */

typedef void (*traj_fn)(ld u, ld a[3]);

typedef struct {
    double worst;    /* max |tracked - generating| over non-lock samples */
    long locks;      /* samples flagged locked */
    double lock_err; /* max error of theta and the combination at locked samples */
    int psi_kept;    /* every locked sample kept the previous psi */
} track_result;

static void run_track(int s, traj_fn f, long n, int use_float, track_result *r)
{
    const cardan_seq seq = seq_of(s);
    cardan_tracker tr;
    cardan_tracker_f trf;
    CHECK(cardan_tracker_init(&tr, seq) == CARDAN_OK, "init");
    CHECK(cardan_tracker_init_f(&trf, seq) == CARDAN_OK, "init f");
    r->worst = 0;
    r->locks = 0;
    r->lock_err = 0;
    r->psi_kept = 1;
    double prev_psi = 0;
    for (long k = 0; k <= n; k++) {
        ld a[3];
        f((ld)k / (ld)n, a);
        ld m[3][3];
        ref_matrix(seq_names[s], a[0], a[1], a[2], m);
        double t[9];
        float tf[9];
        for (int i = 0; i < 9; i++) {
            const ld v = m[i / 3][i % 3];
            t[i] = fabsl(v) < 1e-18L ? 0.0 : (double)v;
            tf[i] = (float)t[i];
        }
        double g[3];
        cardan_lock lock;
        double combo;
        if (use_float) {
            cardan_angles_f o;
            CHECK(cardan_tracker_update_f(&trf, tf, &o) == CARDAN_OK, "update f");
            g[0] = o.phi;
            g[1] = o.theta;
            g[2] = o.psi;
            lock = o.lock;
            combo = o.combo;
        } else {
            cardan_angles o;
            CHECK(cardan_tracker_update(&tr, t, &o) == CARDAN_OK, "update");
            g[0] = o.phi;
            g[1] = o.theta;
            g[2] = o.psi;
            lock = o.lock;
            combo = o.combo;
        }
        if (lock != CARDAN_LOCK_NONE) {
            r->locks++;
            const ld sigma = lock == CARDAN_LOCK_SUM ? 1.0L : -1.0L;
            r->lock_err = fmax(r->lock_err, fabs(g[1] - (double)a[1]));
            r->lock_err =
                fmax(r->lock_err, ref_angdiff((ld)g[0] + sigma * (ld)g[2], a[0] + sigma * a[2]));
            r->lock_err = fmax(r->lock_err, ref_angdiff(combo, a[0] + sigma * a[2]));
            if (k > 0 && g[2] != prev_psi) {
                r->psi_kept = 0;
            }
        } else {
            for (int i = 0; i < 3; i++) {
                r->worst = fmax(r->worst, (double)fabsl((ld)g[i] - a[i]));
            }
        }
        prev_psi = g[2];
    }
}

/* gymnast: triple somersault (phi to 6 pi) with a full twist (psi to 2 pi), XYZ */
static void traj_somersault(ld u, ld a[3])
{
    a[0] = 6 * REF_PI * u;
    a[1] = 0.35L * sinl(2 * REF_PI * u);
    a[2] = 2 * REF_PI * u * u * (3 - 2 * u);
}

/* shoulder abduction 0 -> 170 degrees as the second angle, with flexion and rotation */
static void traj_abduction(ld u, ld a[3])
{
    a[0] = 0.25L * sinl(REF_PI * u);
    a[1] = 170.0L * REF_PI / 180.0L * u;
    a[2] = -0.6L * u + 0.1L * sinl(3 * u);
}

/* exactly through the lock theta = pi/2 at u = 1/2 */
static void traj_through_lock(ld u, ld a[3])
{
    a[0] = 1.0L * u - 0.3L;
    a[1] = REF_PI * u;
    a[2] = -0.5L * u + 0.2L;
}

/* close to the lock (1e-7 rad at u = 1/2) without reaching it */
static void traj_near_lock(ld u, ld a[3])
{
    a[0] = 2.0L * u;
    a[1] = REF_PI / 2 - 1e-7L - 0.8L * (u - 0.5L) * (u - 0.5L);
    a[2] = 0.7L - 1.5L * u;
}

/* Eulerian ZXZ through theta = 0 (canonical theta >= 0 cannot follow) and multi-turn phi */
static void traj_euler_zero(ld u, ld a[3])
{
    a[0] = 4 * REF_PI * u + 0.1L;
    a[1] = 0.6L - 1.2L * u + 1e-4L;
    a[2] = -3 * REF_PI * u;
}

static int seq_index(const char *name)
{
    for (int s = 0; s < 12; s++) {
        if (strcmp(seq_names[s], name) == 0) {
            return s;
        }
    }
    return 0;
}

static void test_tracker_trajectories(void)
{
    static const struct {
        const char *name;
        const char *seq;
        traj_fn f;
        long n;
        int expect_lock;
    } trajs[] = {
        {"somersault", "XYZ", traj_somersault, 3000, 0},
        {"abduction", "XYZ", traj_abduction, 1013, 0},
        {"abduction", "YXZ", traj_abduction, 1013, 0},
        {"through lock", "XYZ", traj_through_lock, 1000, 1},
        {"through lock", "ZYX", traj_through_lock, 1000, 1},
        {"near lock", "XYZ", traj_near_lock, 1000, 0},
        {"euler through 0", "ZXZ", traj_euler_zero, 1200, 0},
        {"euler through 0", "YZY", traj_euler_zero, 1200, 0},
    };
    for (size_t k = 0; k < TEST_COUNT(trajs); k++) {
        for (int fl = 0; fl < 2; fl++) {
            track_result r;
            const int s = seq_index(trajs[k].seq);
            run_track(s, trajs[k].f, trajs[k].n, fl, &r);
            /* near the lock phi and psi carry eps/|cos theta|: 1e-7 rad away
             * that is 2e-9 in double; the float path at its own scale */
            const int near = strcmp(trajs[k].name, "near lock") == 0;
            const double lim = fl ? (near ? 1.0 : 2e-5) : (near ? 1e-8 : 2e-13);
            if (!(fl && near)) {
                CHECK(r.worst <= lim, "%s %s %s: tracked vs generating %.3g > %.3g", trajs[k].name,
                      trajs[k].seq, fl ? "float" : "double", r.worst, lim);
            }
            if (trajs[k].expect_lock && !fl) {
                CHECK(r.locks == 1, "%s %s: %ld locked samples", trajs[k].name, trajs[k].seq,
                      r.locks);
            }
            CHECK(r.lock_err <= (fl ? 1e-6 : 4e-15), "%s %s: theta/combo at lock %.3g",
                  trajs[k].name, trajs[k].seq, r.lock_err);
            CHECK(r.psi_kept, "%s %s: psi not kept at the lock", trajs[k].name, trajs[k].seq);
            char what[96];
            snprintf(what, sizeof what, "tracker %s %s %s", trajs[k].name, trajs[k].seq,
                     fl ? "float" : "double");
            test_figure(what, "max |tracked - generating| %.3g rad, %ld locked samples", r.worst,
                        r.locks);
        }
    }
}

/* Tracking a path whose sampled angles jump by about pi (every second sample
 * at the lock) must still never jump by 2 pi; and reset restarts canonically. */
static void test_tracker_reset_and_errors(void)
{
    cardan_tracker tr;
    CHECK(cardan_tracker_init(&tr, (cardan_seq)77) == CARDAN_ERR_ARG, "bad seq");
    CHECK(cardan_tracker_init(NULL, CARDAN_XYZ) == CARDAN_ERR_ARG, "NULL");
    CHECK(cardan_tracker_init(&tr, CARDAN_XYZ) == CARDAN_OK, "init");
    cardan_angles o;
    double t[9];
    for (int k = 0; k <= 100; k++) {
        (void)cardan_matrix_from_angles(CARDAN_XYZ, 0.1 * k, 0.2, 0.0, t);
        CHECK(cardan_tracker_update(&tr, t, &o) == CARDAN_OK, "update");
    }
    CHECK(fabs(o.phi - 10.0) < 1e-12, "unwrapped to 10 rad: %.17g", o.phi);
    double bad[9] = {NAN, 0, 0, 0, 1, 0, 0, 0, 1};
    cardan_angles keep = o;
    CHECK(cardan_tracker_update(&tr, bad, &o) == CARDAN_ERR_NONFINITE, "NaN rejected");
    CHECK(memcmp(&keep, &o, sizeof o) == 0, "output untouched on error");
    (void)cardan_matrix_from_angles(CARDAN_XYZ, 10.1, 0.2, 0.0, t);
    CHECK(cardan_tracker_update(&tr, t, &o) == CARDAN_OK && fabs(o.phi - 10.1) < 1e-12,
          "history kept across the error");
    cardan_tracker_reset(&tr);
    CHECK(cardan_tracker_update(&tr, t, &o) == CARDAN_OK && fabs(o.phi - (10.1 - 4 * M_PI)) < 1e-12,
          "after reset: canonical %.17g", o.phi);
    cardan_tracker_reset(NULL);
    /* update_angles with a locked canonical sample keeps psi */
    cardan_angles c = {0.5, M_PI / 2, 0.0, 0.5, CARDAN_LOCK_SUM, 0};
    CHECK(cardan_tracker_update_angles(&tr, &c, &o) == CARDAN_OK, "update_angles");
    /* previous sample: phi = 10.1 - 4 pi = -2.466, psi = 0; the combination
     * 0.5 goes to phi (0.5 is the turn of 0.5 nearest -2.466) */
    CHECK(o.psi == 0.0 && o.phi == 0.5 && o.lock == CARDAN_LOCK_SUM,
          "update_angles lock split %.17g %.17g", o.phi, o.psi);
    CHECK(cardan_tracker_update_angles(&tr, NULL, &o) == CARDAN_ERR_ARG, "NULL canon");
}

/* The other set's theta at the edges of its range: never -pi (returned as +pi), never -0;
 * matrix and quaternion paths, double and float. */
static void test_alt_theta_range_edges(void)
{
    static const struct {
        cardan_seq seq;
        double theta;
    } cases[] = {
        {CARDAN_ZXZ, M_PI},   {CARDAN_ZXZ, 0.0},    {CARDAN_XYX, M_PI},  {CARDAN_YZY, 0.0},
        {CARDAN_XYZ, -1e-17}, {CARDAN_ZYX, -1e-17}, {CARDAN_XYZ, -1e-9}, {CARDAN_YXZ, 0.0},
    };
    int bad = 0;
    for (size_t k = 0; k < TEST_COUNT(cases); k++) {
        double t[9], q[4];
        float tf[9], qf[4];
        cardan_angles c, a;
        cardan_angles_f cf, af;
        (void)cardan_matrix_from_angles(cases[k].seq, 0.3, cases[k].theta, 0.2, t);
        (void)cardan_quat_from_matrix(t, q);
        for (int i = 0; i < 9; i++) {
            tf[i] = (float)t[i];
        }
        for (int i = 0; i < 4; i++) {
            qf[i] = (float)q[i];
        }
        double th[4];
        th[0] = cardan_angles_from_matrix(cases[k].seq, t, &c, &a) == CARDAN_OK ? a.theta : NAN;
        th[1] = cardan_angles_from_quat(cases[k].seq, q, &c, &a) == CARDAN_OK ? a.theta : NAN;
        th[2] = cardan_angles_from_matrix_f(cases[k].seq, tf, &cf, &af) == CARDAN_OK
                    ? (double)af.theta
                    : NAN;
        th[3] = cardan_angles_from_quat_f(cases[k].seq, qf, &cf, &af) == CARDAN_OK
                    ? (double)af.theta
                    : NAN;
        for (int j = 0; j < 4; j++) {
            const double pi = j < 2 ? M_PI : (double)(float)M_PI; /* float: pi rounded up */
            const int b = !(th[j] > -pi && th[j] <= pi) || (th[j] == 0.0 && signbit(th[j]));
            bad += b;
            if (b) {
                fprintf(stderr, "  %s theta %.3g path %d: alt theta %.17g\n",
                        cardan_seq_name(cases[k].seq), cases[k].theta, j, th[j]);
            }
        }
    }
    CHECK(bad == 0, "%d other-set thetas outside (-pi, pi] or -0", bad);
}

/* cardan_tracker_rebase: history moved by whole turns into (-pi, pi], the outputs after it
 * those of an unrebased tracker minus the same whole turns; and a float history kept near 0
 * keeps its precision over thousands of turns (an unrebased one does not). */
static void test_tracker_rebase(void)
{
    cardan_tracker a, b;
    cardan_tracker_f af, bf;
    CHECK(cardan_tracker_rebase(NULL) == CARDAN_ERR_ARG &&
              cardan_tracker_rebase_f(NULL) == CARDAN_ERR_ARG,
          "NULL");
    CHECK(cardan_tracker_init(&a, CARDAN_XYZ) == CARDAN_OK &&
              cardan_tracker_init(&b, CARDAN_XYZ) == CARDAN_OK,
          "init");
    CHECK(cardan_tracker_rebase(&a) == CARDAN_OK && a.started == 0, "no history: no-op");
    /* a history beyond 1e9 turns cannot be moved: the tracker restarts */
    a.started = 1;
    a.phi = 0.5;
    a.theta = 1e30;
    a.psi = -7.0;
    CHECK(cardan_tracker_rebase(&a) == CARDAN_OK && a.started == 0, "1e30 rad: restart");
    CHECK(cardan_tracker_init(&a, CARDAN_XYZ) == CARDAN_OK, "init again");
    /* phi 10 turns forward, psi 7 turns back, theta nodding: the outputs of a (rebased every
     * 50 samples) and b (never) differ by whole turns only */
    double worst_turn = 0, worst_range = 0;
    for (int k = 0; k <= 5000; k++) {
        const double phi = 2.0 * M_PI * 10.0 * k / 5000.0 + 0.3;
        const double theta = 0.4 * sin(0.01 * k);
        const double psi = -2.0 * M_PI * 7.0 * k / 5000.0 - 0.2;
        double t[9];
        cardan_angles oa = {0}, ob = {0};
        (void)cardan_matrix_from_angles(CARDAN_XYZ, phi, theta, psi, t);
        CHECK(cardan_tracker_update(&a, t, &oa) == CARDAN_OK &&
                  cardan_tracker_update(&b, t, &ob) == CARDAN_OK,
              "update %d", k);
        const double d[3] = {ob.phi - oa.phi, ob.theta - oa.theta, ob.psi - oa.psi};
        for (int j = 0; j < 3; j++) {
            const double turns = d[j] / (2.0 * M_PI);
            const double e = fabs(turns - nearbyint(turns));
            worst_turn = e > worst_turn ? e : worst_turn;
        }
        if (k % 50 == 0) {
            CHECK(cardan_tracker_rebase(&a) == CARDAN_OK, "rebase");
            const double h[3] = {a.phi, a.theta, a.psi};
            for (int j = 0; j < 3; j++) {
                const double out = h[j] > M_PI ? h[j] - M_PI : (h[j] <= -M_PI ? -M_PI - h[j] : 0);
                worst_range = out > worst_range ? out : worst_range;
            }
        }
        if (k == 5000) {
            CHECK(fabs(ob.phi - phi) < 1e-12 && fabs(ob.psi - psi) < 1e-12,
                  "unrebased: phi %.17g psi %.17g", ob.phi, ob.psi);
        }
    }
    CHECK(worst_turn < 1e-12 && worst_range == 0.0,
          "rebased outputs off whole turns by %.3g turn, history outside (-pi, pi] by %.3g",
          worst_turn, worst_range);
    /* float: 3,000 turns of psi at 0.4 turn per sample */
    CHECK(cardan_tracker_init_f(&af, CARDAN_XYZ) == CARDAN_OK &&
              cardan_tracker_init_f(&bf, CARDAN_XYZ) == CARDAN_OK,
          "init f");
    double worst_a = 0, worst_b = 0;
    for (long k = 0; k <= 7500; k++) {
        const double psi = 2.0 * M_PI * fmod(0.4 * (double)k, 1.0);
        const float phi = 0.3f * (float)sin(0.01 * (double)k), theta = 0.2f;
        float t[9];
        cardan_angles_f oa, ob;
        (void)cardan_matrix_from_angles_f(CARDAN_XYZ, phi, theta, (float)psi, t);
        CHECK(cardan_tracker_update_f(&af, t, &oa) == CARDAN_OK &&
                  cardan_tracker_update_f(&bf, t, &ob) == CARDAN_OK,
              "update f %ld", k);
        CHECK(cardan_tracker_rebase_f(&af) == CARDAN_OK, "rebase f");
        /* the error of each output modulo a turn */
        const double ea = remainder((double)oa.psi - psi, 2.0 * M_PI);
        const double eb = remainder((double)ob.psi - psi, 2.0 * M_PI);
        worst_a = fabs(ea) > worst_a ? fabs(ea) : worst_a;
        worst_b = fabs(eb) > worst_b ? fabs(eb) : worst_b;
    }
    CHECK(worst_a <= 1e-6, "float, rebased: psi modulo a turn off by %.3g rad", worst_a);
    CHECK(worst_b > 1e-4, "float, not rebased: psi off by only %.3g rad after 3,000 turns",
          worst_b);
    test_figure("tracker rebase",
                "double: outputs whole turns apart within %.2g turn; float 3,000 turns: psi "
                "error modulo a turn %.3g rad rebased, %.3g rad not",
                worst_turn, worst_a, worst_b);
}

/* ---- quaternions ---- */

static void ld_qmul(const ld a[4], const ld b[4], ld r[4])
{
    r[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    r[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    r[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    r[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

static void test_quaternion_convention(void)
{
    double worst = 0;
    for (int k = 0; k < 5000; k++) {
        ld ql[4];
        ld n = 0;
        for (int i = 0; i < 4; i++) {
            ql[i] = rng_uniform(-1, 1);
            n += ql[i] * ql[i];
        }
        n = sqrtl(n);
        double q[4];
        for (int i = 0; i < 4; i++) {
            ql[i] /= n;
            q[i] = (double)ql[i];
        }
        double t[9];
        CHECK(cardan_matrix_from_quat(q, t) == CARDAN_OK, "status");
        /* v_A = q v_B q*, and v_B = T v_A, so T^T v_B = v_A */
        for (int axis = 0; axis < 3; axis++) {
            const ld vb[4] = {0, axis == 0, axis == 1, axis == 2};
            const ld qc[4] = {ql[0], -ql[1], -ql[2], -ql[3]};
            ld tmp[4];
            ld va[4];
            ld_qmul(ql, vb, tmp);
            ld_qmul(tmp, qc, va);
            for (int i = 0; i < 3; i++) {
                /* (T^T v_B)_i = T[axis][i] */
                worst = fmax(worst, (double)fabsl((ld)t[3 * axis + i] - va[1 + i]));
            }
        }
        /* -q and a scaled q give the same T */
        double mq[4] = {-q[0] * 3.5, -q[1] * 3.5, -q[2] * 3.5, -q[3] * 3.5};
        double t2[9];
        (void)cardan_matrix_from_quat(mq, t2);
        for (int i = 0; i < 9; i++) {
            worst = fmax(worst, fabs(t2[i] - t[i]));
        }
        /* matrix -> quaternion -> matrix, w >= 0 */
        double back[4];
        CHECK(cardan_quat_from_matrix(t, back) == CARDAN_OK, "quat_from_matrix");
        CHECK(back[0] >= 0, "w >= 0");
        const double sgn = q[0] < 0 ? -1.0 : 1.0;
        for (int i = 0; i < 4; i++) {
            worst = fmax(worst, fabs(back[i] - sgn * q[i]));
        }
    }
    CHECK(worst < 2e-15, "quaternion convention: %.3g", worst);
    test_figure("quaternion <-> matrix worst", "%.3g", worst);
    /* 180-degree turns: w = 0, first non-zero component positive */
    const double t180[9] = {-1, 0, 0, 0, 1, 0, 0, 0, -1}; /* about Y */
    double q[4];
    CHECK(cardan_quat_from_matrix(t180, q) == CARDAN_OK && q[0] == 0.0 && fabs(q[2] - 1) < 1e-16 &&
              !signbit(q[0]),
          "180 about Y: %g %g %g %g", q[0], q[1], q[2], q[3]);
    /* errors */
    double z[4] = {0, 0, 0, 0};
    double t[9];
    CHECK(cardan_matrix_from_quat(z, t) == CARDAN_ERR_DEGENERATE, "zero quaternion");
    double nq[4] = {1, NAN, 0, 0};
    CHECK(cardan_matrix_from_quat(nq, t) == CARDAN_ERR_NONFINITE, "NaN quaternion");
    CHECK(cardan_quat_normalize(z) == CARDAN_ERR_DEGENERATE, "normalize zero");
    double tiny[4] = {1e-300, 0, 2e-300, 0};
    double huge[4] = {1e300, 0, 1e300, 0};
    CHECK(cardan_quat_normalize(tiny) == CARDAN_OK && fabs(tiny[2] - 2 / sqrt(5.0)) < 1e-15,
          "normalize tiny");
    CHECK(cardan_quat_normalize(huge) == CARDAN_OK && fabs(huge[0] - sqrt(0.5)) < 1e-15,
          "normalize huge");
    float qf[4] = {0.5f, 0.5f, 0.5f, 0.5f};
    float tf[9];
    CHECK(cardan_matrix_from_quat_f(qf, tf) == CARDAN_OK && tf[1] == 1.0f && tf[5] == 1.0f &&
              tf[6] == 1.0f,
          "float: 120 degrees about (1,1,1) permutes the axes");
}

/* ---- angles straight from a quaternion ---- */

/* q_a(t) = (cos t/2, sin t/2 e_a) multiplied in the sequence's order: the
 * quaternion whose R(q) is the transpose of ref_matrix (checked below). */
static void ld_seq_quat(const char *name, const ld ang[3], ld q[4])
{
    ld r[4] = {1, 0, 0, 0};
    for (int n = 0; n < 3; n++) {
        ld e[4] = {cosl(ang[n] / 2), 0, 0, 0};
        e[1 + name[n] - 'X'] = sinl(ang[n] / 2);
        ld tmp[4];
        ld_qmul(r, e, tmp);
        memcpy(r, tmp, sizeof tmp);
    }
    memcpy(q, r, sizeof r);
}

/* T of a quaternion in long double: the transpose of the active R(q/|q|). */
static void ld_quat_matrix(const ld in[4], ld t[3][3])
{
    const ld n = sqrtl(in[0] * in[0] + in[1] * in[1] + in[2] * in[2] + in[3] * in[3]);
    const ld w = in[0] / n;
    const ld x = in[1] / n;
    const ld y = in[2] / n;
    const ld z = in[3] / n;
    const ld r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                        {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                        {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            t[i][j] = r[j][i];
        }
    }
}

typedef struct {
    double far3, tc, alt, vs_matrix;
    long lock_differs, n;
} quat_err;

/* One extraction of sequence s from q (rounded to the type under test). */
static cardan_status quat_extract(int s, int use_float, const ld ql[4], cardan_angles *a,
                                  cardan_angles *alt, double qd[4])
{
    const cardan_seq seq = seq_of(s);
    if (use_float) {
        float qf[4];
        for (int i = 0; i < 4; i++) {
            qf[i] = (float)ql[i];
            qd[i] = qf[i];
        }
        cardan_angles_f af;
        cardan_angles_f bf;
        const cardan_status st = cardan_angles_from_quat_f(seq, qf, &af, &bf);
        a->phi = af.phi;
        a->theta = af.theta;
        a->psi = af.psi;
        a->combo = af.combo;
        a->lock = af.lock;
        alt->phi = bf.phi;
        alt->theta = bf.theta;
        alt->psi = bf.psi;
        alt->combo = bf.combo;
        alt->lock = bf.lock;
        return st;
    }
    for (int i = 0; i < 4; i++) {
        qd[i] = (double)ql[i];
    }
    return cardan_angles_from_quat(seq, qd, a, alt);
}

static void quat_one(int s, int use_float, ld near, long n, quat_err *e)
{
    const cardan_seq seq = seq_of(s);
    const int euler = cardan_seq_is_euler(seq);
    const double thr = use_float ? (double)CARDAN_LOCK_THRESHOLD_F : CARDAN_LOCK_THRESHOLD;
    for (long k = 0; k < n; k++) {
        ld ang[3];
        random_angles(euler, near, ang);
        ld ql[4];
        ld_seq_quat(seq_names[s], ang, ql);
        /* any scale and sign: 2^-20 .. 2^20 */
        const ld scale = ldexpl(rng_uniform(1, 2), (int)(rng_next() % 41) - 20) *
                         ((rng_next() & 1u) ? -1.0L : 1.0L);
        for (int i = 0; i < 4; i++) {
            ql[i] *= scale;
        }
        cardan_angles a;
        cardan_angles b;
        double qd[4];
        const cardan_status st = quat_extract(s, use_float, ql, &a, &b, qd);
        e->n++;
        CHECK(st == CARDAN_OK, "%s status %d", seq_names[s], st);
        if (st != CARDAN_OK) {
            return;
        }
        CHECK(in_canonical(use_float, euler, a.phi, a.theta, a.psi), "%s canonical range",
              seq_names[s]);
        ld qr[4] = {qd[0], qd[1], qd[2], qd[3]};
        ld tl[3][3];
        ld_quat_matrix(qr, tl);
        if (near == 0) {
            ld ref[3];
            ref_angles(seq_names[s], tl, ref);
            const double c = euler ? (double)fabsl(sinl(ref[1])) : (double)fabsl(cosl(ref[1]));
            if (c > 1e-2) {
                const double d =
                    fmax(ref_angdiff(a.phi, ref[0]),
                         fmax(fabs(a.theta - (double)ref[1]), ref_angdiff(a.psi, ref[2])));
                e->far3 = fmax(e->far3, d);
                /* the other set: the same rotation */
                ld tb[3][3];
                ref_matrix(seq_names[s], b.phi, b.theta, b.psi, tb);
                for (int i = 0; i < 9; i++) {
                    e->alt = fmax(e->alt, (double)fabsl(tb[i / 3][i % 3] - tl[i / 3][i % 3]));
                }
                CHECK(b.phi > -M_PI - 1e-6 && b.phi <= M_PI + 1e-6 && b.psi > -M_PI - 1e-6 &&
                          b.psi <= M_PI + 1e-6,
                      "alt range");
            }
        } else {
            const int upper = euler ? ang[1] > REF_PI / 2 : ang[1] > 0;
            const int kind_sum = euler ? !upper : (upper == (cardan_seq_table_parity(s) > 0));
            CHECK(a.lock == CARDAN_LOCK_NONE || (a.lock == CARDAN_LOCK_SUM) == kind_sum,
                  "%s lock kind", seq_names[s]);
            const ld cref = ang[0] + (kind_sum ? 1.0L : -1.0L) * ang[2];
            const double d = fmax(fabs(a.theta - (double)ang[1]), ref_angdiff(a.combo, cref));
            const ld sigma = kind_sum ? 1.0L : -1.0L;
            const double dc = ref_angdiff((ld)a.phi + sigma * (ld)a.psi, (ld)a.combo);
            e->tc = fmax(e->tc, fmax(d, dc));
            if (a.lock != CARDAN_LOCK_NONE) {
                CHECK(a.psi == 0.0 && a.phi == a.combo, "%s at the lock: psi = 0, phi = combo",
                      seq_names[s]);
            }
        }
        /* the matrix path on the same quaternion: the same lock decision
         * (up to a hair at the threshold) and the same angles */
        cardan_angles m;
        if (use_float) {
            float qf[4] = {(float)qd[0], (float)qd[1], (float)qd[2], (float)qd[3]};
            float tf[9];
            cardan_angles_f mf;
            (void)cardan_matrix_from_quat_f(qf, tf);
            (void)cardan_angles_from_matrix_f(seq, tf, &mf, NULL);
            m.phi = mf.phi;
            m.theta = mf.theta;
            m.psi = mf.psi;
            m.combo = mf.combo;
            m.lock = mf.lock;
        } else {
            double td[9];
            (void)cardan_matrix_from_quat(qd, td);
            (void)cardan_angles_from_matrix(seq, td, &m, NULL);
        }
        const double c_true = euler ? (double)fabsl(sinl(ang[1])) : (double)fabsl(cosl(ang[1]));
        if ((a.lock != CARDAN_LOCK_NONE) != (m.lock != CARDAN_LOCK_NONE)) {
            e->lock_differs++;
            CHECK(fabs(c_true - thr) < 1e-3 * thr, "%s lock flag differs from the matrix path's",
                  seq_names[s]);
        } else {
            /* phi and psi scaled by |cos theta| (|sin theta|): rounding the
             * matrix moves them by about eps / c */
            double d = fmax(fabs(a.theta - m.theta), ref_angdiff(a.combo, m.combo));
            if (c_true > 1e-2) {
                d = fmax(d, c_true * fmax(ref_angdiff(a.phi, m.phi), ref_angdiff(a.psi, m.psi)));
            }
            e->vs_matrix = fmax(e->vs_matrix, d);
        }
    }
}

static void quat_run(int use_float)
{
    quat_err far = {0};
    quat_err near = {0};
    const long n = 20000;
    for (int s = 0; s < 12; s++) {
        quat_one(s, use_float, 0, n, &far);
        static const ld nears[5] = {1e-2L, 1e-3L, 1e-6L, 1e-9L, 1e-13L};
        for (int k = 0; k < 5; k++) {
            quat_one(s, use_float, nears[k], n / 8, &near);
        }
    }
    const double lf = use_float ? 6e-7 : 2e-15;
    const double ln = use_float ? 1e-6 : 4e-15;
    const double la = use_float ? 1e-6 : 4e-15;
    CHECK(far.far3 <= lf, "far %.3g > %.3g", far.far3, lf);
    CHECK(near.tc <= ln, "near theta/combo %.3g > %.3g", near.tc, ln);
    CHECK(far.alt <= la, "other set %.3g > %.3g", far.alt, la);
    const double vm = fmax(far.vs_matrix, near.vs_matrix);
    CHECK(vm <= 2 * lf, "vs matrix path %.3g", vm);
    test_figure(use_float ? "quat float worst" : "quat double worst",
                "%ld quaternions (scales 2^-20..2^20): far(3 angles) %.3g rad, near-lock "
                "theta/combo %.3g rad, other set %.3g, vs the matrix path %.3g rad, lock "
                "decisions differing %ld (all at the threshold)",
                far.n + near.n, far.far3, near.tc, far.alt, vm,
                far.lock_differs + near.lock_differs);
}

static void test_quat_extraction_double(void)
{
    quat_run(0);
}

static void test_quat_extraction_float(void)
{
    quat_run(1);
}

/* The premise of the half-angle method and the exact locks, every sequence. */
static void test_quat_extraction_exact(void)
{
    for (int s = 0; s < 12; s++) {
        const cardan_seq seq = seq_of(s);
        const int euler = cardan_seq_is_euler(seq);
        /* q_i q_j q_k is the quaternion of ref_matrix (the convention) */
        const ld ang[3] = {0.3L, euler ? 1.1L : -0.7L, 2.9L};
        ld ql[4];
        ld_seq_quat(seq_names[s], ang, ql);
        ld tq[3][3];
        ld tr[3][3];
        ld_quat_matrix(ql, tq);
        ref_matrix(seq_names[s], ang[0], ang[1], ang[2], tr);
        double dm = 0;
        for (int i = 0; i < 9; i++) {
            dm = fmax(dm, (double)fabsl(tq[i / 3][i % 3] - tr[i / 3][i % 3]));
        }
        CHECK(dm < 1e-17, "%s: q_i q_j q_k is not the quaternion of T (%.3g)", seq_names[s], dm);
        /* exactly singular: theta' = 0 or pi, both kinds */
        for (int upper = 0; upper < 2; upper++) {
            const ld la[3] = {1.25L, lock_theta(euler, upper), -0.5L};
            ld qs[4];
            ld_seq_quat(seq_names[s], la, qs);
            const int kind_sum = euler ? !upper : (upper == (cardan_seq_table_parity(s) > 0));
            const ld cref = la[0] + (kind_sum ? 1.0L : -1.0L) * la[2];
            for (int f = 0; f < 2; f++) {
                cardan_angles a;
                cardan_angles b;
                double qd[4];
                CHECK(quat_extract(s, f, qs, &a, &b, qd) == CARDAN_OK, "status");
                const double tol = f ? 1e-6 : 4e-15;
                CHECK(a.lock == (kind_sum ? CARDAN_LOCK_SUM : CARDAN_LOCK_DIFF) && a.psi == 0.0 &&
                          a.phi == a.combo && fabs(a.theta - (double)la[1]) <= tol &&
                          ref_angdiff(a.combo, cref) <= tol,
                      "%s %s lock (%s): lock %d theta %.17g combo %.17g (want %.17g)", seq_names[s],
                      upper ? "upper" : "lower", f ? "float" : "double", a.lock, a.theta, a.combo,
                      (double)cref);
                CHECK(b.lock == a.lock && b.alt == 1, "%s alt at the lock", seq_names[s]);
            }
        }
        /* q and -q, extreme scales: the same angles */
        const double q0[4] = {0.5, -0.1, 0.7, 0.2};
        cardan_angles r0;
        CHECK(cardan_angles_from_quat(seq, q0, &r0, NULL) == CARDAN_OK, "status");
        static const double scales[6] = {-1.0, 1e-300, 3e300, 4.9e-324 / 0.1, -1e-200, 1e150};
        for (int k = 0; k < 6; k++) {
            double qs[4];
            for (int i = 0; i < 4; i++) {
                qs[i] = q0[i] * scales[k];
            }
            if (k == 3) {
                qs[0] = 5e-324; /* denormals only */
                qs[1] = 0;
                qs[2] = 1e-323;
                qs[3] = 0;
            }
            cardan_angles r;
            CHECK(cardan_angles_from_quat(seq, qs, &r, NULL) == CARDAN_OK, "scale %g", scales[k]);
            if (k != 3) {
                CHECK(ref_angdiff(r.phi, r0.phi) < 1e-15 && fabs(r.theta - r0.theta) < 1e-15 &&
                          ref_angdiff(r.psi, r0.psi) < 1e-15,
                      "%s scale %g changes the angles", seq_names[s], scales[k]);
            }
        }
        const float qf0[4] = {0.5f, -0.1f, 0.7f, 0.2f};
        cardan_angles_f rf0;
        CHECK(cardan_angles_from_quat_f(seq, qf0, &rf0, NULL) == CARDAN_OK, "status");
        static const float fscales[4] = {-1.0f, 1e-30f, 3e37f, 1e-38f};
        for (int k = 0; k < 4; k++) {
            float qs[4];
            for (int i = 0; i < 4; i++) {
                qs[i] = qf0[i] * fscales[k];
            }
            cardan_angles_f r;
            CHECK(cardan_angles_from_quat_f(seq, qs, &r, NULL) == CARDAN_OK &&
                      ref_angdiff(r.phi, rf0.phi) < 1e-6 && fabsf(r.theta - rf0.theta) < 1e-6 &&
                      ref_angdiff(r.psi, rf0.psi) < 1e-6,
                  "%s float scale %g", seq_names[s], (double)fscales[k]);
        }
    }
    /* errors, *out untouched */
    cardan_angles a = {9, 9, 9, 9, CARDAN_LOCK_NONE, 0};
    const double z[4] = {0, 0, 0, 0};
    const double nq[4] = {1, NAN, 0, 0};
    const double iq[4] = {INFINITY, 0, 0, 0};
    const double ok[4] = {1, 0, 0, 0};
    CHECK(cardan_angles_from_quat(CARDAN_XYZ, z, &a, NULL) == CARDAN_ERR_DEGENERATE, "zero");
    CHECK(cardan_angles_from_quat(CARDAN_XYZ, nq, &a, NULL) == CARDAN_ERR_NONFINITE, "NaN");
    CHECK(cardan_angles_from_quat(CARDAN_ZXZ, iq, &a, NULL) == CARDAN_ERR_NONFINITE, "Inf");
    CHECK(cardan_angles_from_quat(CARDAN_XYZ, NULL, &a, NULL) == CARDAN_ERR_ARG, "NULL q");
    CHECK(cardan_angles_from_quat(CARDAN_XYZ, ok, NULL, NULL) == CARDAN_ERR_ARG, "NULL out");
    CHECK(cardan_angles_from_quat((cardan_seq)12, ok, &a, NULL) == CARDAN_ERR_ARG, "bad seq");
    CHECK(a.phi == 9 && a.theta == 9 && a.psi == 9, "out untouched on error");
    const float zf[4] = {0, 0, 0, 0};
    const float nf[4] = {0, 0, NAN, 1};
    cardan_angles_f af;
    CHECK(cardan_angles_from_quat_f(CARDAN_YZX, zf, &af, NULL) == CARDAN_ERR_DEGENERATE,
          "float zero");
    CHECK(cardan_angles_from_quat_f(CARDAN_YZX, nf, &af, NULL) == CARDAN_ERR_NONFINITE,
          "float NaN");
}

/* ---- joints ---- */

static void test_joint_angles(void)
{
    double worst = 0;
    for (int s = 0; s < 12; s++) {
        const cardan_seq seq = seq_of(s);
        for (int k = 0; k < 500; k++) {
            /* proximal P: any orientation; joint J: known angles; distal D = J P */
            ld pa[3];
            ld ja[3];
            random_angles(0, 0, pa);
            random_angles(cardan_seq_is_euler(seq), 0, ja);
            ld p[3][3];
            ld j[3][3];
            ld d[3][3];
            ref_matrix("ZXY", pa[0], pa[1], pa[2], p);
            ref_matrix(seq_names[s], ja[0], ja[1], ja[2], j);
            ref_mul(j, p, d);
            double tp[9];
            double td[9];
            for (int i = 0; i < 9; i++) {
                tp[i] = (double)p[i / 3][i % 3];
                td[i] = (double)d[i / 3][i % 3];
            }
            const ld c = cardan_seq_is_euler(seq) ? fabsl(sinl(ja[1])) : fabsl(cosl(ja[1]));
            if (c < 1e-2L) {
                continue;
            }
            cardan_angles o;
            CHECK(cardan_joint_angles(seq, tp, td, &o, NULL) == CARDAN_OK, "joint");
            worst = fmax(worst, fmax(ref_angdiff(o.phi, ja[0]), fmax(fabs(o.theta - (double)ja[1]),
                                                                     ref_angdiff(o.psi, ja[2]))));
            /* the same from the segments' quaternions */
            double qp[4];
            double qd[4];
            (void)cardan_quat_from_matrix(tp, qp);
            (void)cardan_quat_from_matrix(td, qd);
            cardan_angles oq;
            CHECK(cardan_joint_angles_quat(seq, qp, qd, &oq, NULL) == CARDAN_OK, "joint quat");
            worst =
                fmax(worst, fmax(ref_angdiff(oq.phi, ja[0]),
                                 fmax(fabs(oq.theta - (double)ja[1]), ref_angdiff(oq.psi, ja[2]))));
            float tpf[9];
            float tdf[9];
            for (int i = 0; i < 9; i++) {
                tpf[i] = (float)tp[i];
                tdf[i] = (float)td[i];
            }
            cardan_angles_f of;
            CHECK(cardan_joint_angles_f(seq, tpf, tdf, &of, NULL) == CARDAN_OK, "joint f");
            CHECK(fmax(ref_angdiff(of.phi, ja[0]), ref_angdiff(of.psi, ja[2])) < 5e-5 &&
                      fabs(of.theta - (double)ja[1]) < 5e-6,
                  "float joint");
        }
    }
    CHECK(worst < 1e-13, "joint angles vs generating: %.3g", worst);
    test_figure("joint angles (matrices and quaternions) vs generating", "%.3g rad", worst);
    double bad[9] = {2, 0, 0, 0, 1, 0, 0, 0, 1};
    double id[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    cardan_angles o;
    CHECK(cardan_joint_angles(CARDAN_XYZ, bad, id, &o, NULL) == CARDAN_ERR_NOT_ROTATION, "bad P");
    CHECK(cardan_joint_angles(CARDAN_XYZ, id, bad, &o, NULL) == CARDAN_ERR_NOT_ROTATION, "bad D");
    double zq[4] = {0, 0, 0, 0};
    double q1[4] = {1, 0, 0, 0};
    CHECK(cardan_joint_angles_quat(CARDAN_XYZ, zq, q1, &o, NULL) == CARDAN_ERR_DEGENERATE,
          "zero q");
}

/* ---- markers ---- */

static void test_frame_from_markers(void)
{
    /* seed-style thigh: origin at the knee centre, Z to the hip, X towards the lateral marker */
    const double knee[3] = {0.1, 0.2, 0.5};
    const double hip[3] = {0.1, 0.2, 0.9};
    const double lat[3] = {0.3, 0.2, 0.52};
    double t[9];
    CHECK(cardan_frame_from_markers(knee, hip, lat, CARDAN_AXIS_Z, CARDAN_AXIS_X, t) == CARDAN_OK,
          "status");
    const double expect[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double d = 0;
    for (int i = 0; i < 9; i++) {
        d = fmax(d, fabs(t[i] - expect[i]));
    }
    CHECK(d < 1e-15, "thigh frame is the identity here (%.3g)", d);
    /* every (primary, secondary) pair: right-handed orthonormal, primary along O->A */
    for (int k = 0; k < 200; k++) {
        double o[3];
        double a[3];
        double b[3];
        for (int i = 0; i < 3; i++) {
            o[i] = (double)rng_uniform(-1, 1);
            a[i] = (double)rng_uniform(-1, 1);
            b[i] = (double)rng_uniform(-1, 1);
        }
        for (int p = 0; p < 3; p++) {
            for (int q = 0; q < 3; q++) {
                if (p == q) {
                    CHECK(cardan_frame_from_markers(o, a, b, (cardan_axis)p, (cardan_axis)q, t) ==
                              CARDAN_ERR_ARG,
                          "same axes");
                    continue;
                }
                CHECK(cardan_frame_from_markers(o, a, b, (cardan_axis)p, (cardan_axis)q, t) ==
                          CARDAN_OK,
                      "status");
                cardan_angles ang;
                CHECK(cardan_angles_from_matrix(CARDAN_XYZ, t, &ang, NULL) == CARDAN_OK,
                      "a rotation (det +1)");
                double oa[3] = {a[0] - o[0], a[1] - o[1], a[2] - o[2]};
                double ob[3] = {b[0] - o[0], b[1] - o[1], b[2] - o[2]};
                const double na = sqrt(oa[0] * oa[0] + oa[1] * oa[1] + oa[2] * oa[2]);
                double dp = 0;
                for (int i = 0; i < 3; i++) {
                    dp = fmax(dp, fabs(t[3 * p + i] - oa[i] / na));
                }
                CHECK(dp < 1e-14, "primary along O->A");
                const double sb = t[3 * q] * ob[0] + t[3 * q + 1] * ob[1] + t[3 * q + 2] * ob[2];
                const int third = 3 - p - q;
                const double tb =
                    t[3 * third] * ob[0] + t[3 * third + 1] * ob[1] + t[3 * third + 2] * ob[2];
                CHECK(sb > 0 && fabs(tb) < 1e-14, "secondary in the plane, towards B");
            }
        }
    }
    const double same[3] = {0.1, 0.2, 0.5};
    const double col[3] = {0.1, 0.2, 1.3};
    CHECK(cardan_frame_from_markers(knee, same, lat, CARDAN_AXIS_Z, CARDAN_AXIS_X, t) ==
              CARDAN_ERR_DEGENERATE,
          "coincident");
    CHECK(cardan_frame_from_markers(knee, hip, col, CARDAN_AXIS_Z, CARDAN_AXIS_X, t) ==
              CARDAN_ERR_DEGENERATE,
          "collinear");
    const double nanm[3] = {NAN, 0, 0};
    CHECK(cardan_frame_from_markers(knee, nanm, lat, CARDAN_AXIS_Z, CARDAN_AXIS_X, t) ==
              CARDAN_ERR_NONFINITE,
          "NaN marker");
    CHECK(cardan_frame_from_markers(knee, hip, lat, (cardan_axis)3, CARDAN_AXIS_X, t) ==
              CARDAN_ERR_ARG,
          "bad axis");
}

/* ---- angular velocity ---- */

static void test_rates(void)
{
    double worst = 0;
    double worst_inv = 0;
    for (int s = 0; s < 12; s++) {
        const cardan_seq seq = seq_of(s);
        for (int k = 0; k < 300; k++) {
            ld a[3];
            random_angles(cardan_seq_is_euler(seq), 0, a);
            const ld r[3] = {rng_uniform(-3, 3), rng_uniform(-3, 3), rng_uniform(-3, 3)};
            /* finite differences of T(angles + rates t): [w_B]x = -T' T^T */
            const ld h = 1e-7L;
            ld tp[3][3];
            ld tm[3][3];
            ld t0[3][3];
            ref_matrix(seq_names[s], a[0] + r[0] * h, a[1] + r[1] * h, a[2] + r[2] * h, tp);
            ref_matrix(seq_names[s], a[0] - r[0] * h, a[1] - r[1] * h, a[2] - r[2] * h, tm);
            ref_matrix(seq_names[s], a[0], a[1], a[2], t0);
            ld w[3][3];
            for (int i = 0; i < 3; i++) {
                for (int j = 0; j < 3; j++) {
                    ld acc = 0;
                    for (int m = 0; m < 3; m++) {
                        acc += (tp[i][m] - tm[i][m]) / (2 * h) * t0[j][m];
                    }
                    w[i][j] = -acc;
                }
            }
            const ld wb[3] = {w[2][1], w[0][2], w[1][0]};
            ld wa[3];
            for (int i = 0; i < 3; i++) {
                wa[i] = t0[0][i] * wb[0] + t0[1][i] * wb[1] + t0[2][i] * wb[2];
            }
            const double ad[3] = {(double)a[0], (double)a[1], (double)a[2]};
            const double rd[3] = {(double)r[0], (double)r[1], (double)r[2]};
            double ob[3];
            double oa[3];
            CHECK(cardan_omega_from_rates(seq, ad, rd, CARDAN_FRAME_BODY, ob) == CARDAN_OK, "body");
            CHECK(cardan_omega_from_rates(seq, ad, rd, CARDAN_FRAME_REFERENCE, oa) == CARDAN_OK,
                  "reference");
            for (int i = 0; i < 3; i++) {
                worst = fmax(worst, (double)fabsl((ld)ob[i] - wb[i]));
                worst = fmax(worst, (double)fabsl((ld)oa[i] - wa[i]));
            }
            const ld c = cardan_seq_is_euler(seq) ? fabsl(sinl(a[1])) : fabsl(cosl(a[1]));
            double back[3];
            for (int fr = 0; fr < 2; fr++) {
                const cardan_frame frame = fr ? CARDAN_FRAME_REFERENCE : CARDAN_FRAME_BODY;
                CHECK(cardan_rates_from_omega(seq, ad, fr ? oa : ob, frame, back) == CARDAN_OK,
                      "inverse");
                for (int i = 0; i < 3; i++) {
                    worst_inv = fmax(worst_inv, fabs(back[i] - rd[i]) * (double)c);
                }
            }
        }
        /* at the lock the inverse is singular */
        const int euler = cardan_seq_is_euler(seq);
        const double lk[3] = {0.3, euler ? 0.0 : M_PI / 2, 0.2};
        const double om[3] = {1, 2, 3};
        double rr[3] = {7, 7, 7};
        CHECK(cardan_rates_from_omega(seq, lk, om, CARDAN_FRAME_BODY, rr) == CARDAN_ERR_SINGULAR &&
                  rr[0] == 7,
              "%s: singular at the lock", seq_names[s]);
        float lkf[3] = {0.3f, euler ? 0.0f : 1.5707964f, 0.2f};
        float omf[3] = {1, 2, 3};
        float rf[3];
        CHECK(cardan_rates_from_omega_f(seq, lkf, omf, CARDAN_FRAME_BODY, rf) ==
                  CARDAN_ERR_SINGULAR,
              "%s: float singular at the lock", seq_names[s]);
    }
    CHECK(worst < 1e-7, "omega vs finite differences: %.3g", worst);
    CHECK(worst_inv < 1e-13, "rates round trip (scaled by |cos|): %.3g", worst_inv);
    test_figure("omega vs finite differences (h = 1e-7)", "%.3g rad/s", worst);
    const double a0[3] = {0, 0, 0};
    double o3[3];
    CHECK(cardan_omega_from_rates(CARDAN_XYZ, a0, a0, (cardan_frame)5, o3) == CARDAN_ERR_ARG,
          "frame");
    const double an[3] = {NAN, 0, 0};
    CHECK(cardan_omega_from_rates(CARDAN_XYZ, an, a0, CARDAN_FRAME_BODY, o3) ==
              CARDAN_ERR_NONFINITE,
          "NaN angle");
}

static void test_seq_names(void)
{
    for (int s = 0; s < 12; s++) {
        cardan_seq q;
        CHECK(cardan_seq_parse(seq_names[s], &q) == CARDAN_OK && (int)q == s, "parse %s",
              seq_names[s]);
        CHECK(strcmp(cardan_seq_name(q), seq_names[s]) == 0, "name");
        CHECK(cardan_seq_is_euler(q) == (s >= 6), "euler flag");
    }
    cardan_seq q;
    CHECK(cardan_seq_parse("zyx", &q) == CARDAN_OK && q == CARDAN_ZYX, "lower case");
    CHECK(cardan_seq_parse("XYZZ", &q) == CARDAN_ERR_ARG &&
              cardan_seq_parse("XY", &q) == CARDAN_ERR_ARG &&
              cardan_seq_parse("XXY", &q) == CARDAN_ERR_ARG &&
              cardan_seq_parse("", &q) == CARDAN_ERR_ARG &&
              cardan_seq_parse(NULL, &q) == CARDAN_ERR_ARG,
          "bad names");
    CHECK(cardan_seq_name((cardan_seq)12) == NULL && cardan_seq_is_euler((cardan_seq)12) == -1 &&
              cardan_seq_axis(CARDAN_ZXZ, 2) == 2 && cardan_seq_axis(CARDAN_ZXZ, 1) == 0 &&
              cardan_seq_axis(CARDAN_ZXZ, 3) == -1,
          "accessors");
}

/* ---- any bit pattern: a status, never UB (run under UBSan), never NaN out ---- */

static double random_bits_double(void)
{
    uint64_t b = rng_next();
    double d;
    switch (b & 7u) {
    case 0: /* small-magnitude entries, the interesting range */
        return (double)rng_uniform(-1.2L, 1.2L);
    case 1:
        return (b & 8u) ? 0.0 : -0.0;
    default:
        b = rng_next();
        memcpy(&d, &b, sizeof d);
        return d;
    }
}

static void test_any_input_gives_a_status(void)
{
    long ok = 0;
    for (long k = 0; k < 200000; k++) {
        double t[9];
        float tf[9];
        for (int i = 0; i < 9; i++) {
            t[i] = random_bits_double();
        }
        if (k % 2 == 0) {
            /* a rotation with one entry off by 10^-(0..17) */
            ld m[3][3];
            ref_matrix("ZXZ", rng_uniform(-4, 4), rng_uniform(-4, 4), rng_uniform(-4, 4), m);
            for (int i = 0; i < 9; i++) {
                t[i] = (double)m[i / 3][i % 3];
            }
            t[rng_next() % 9] += (double)rng_uniform(-1, 1) * pow(10.0, -(double)(rng_next() % 18));
        }
        for (int i = 0; i < 9; i++) {
            tf[i] = (float)t[i];
        }
        const cardan_seq seq = (cardan_seq)(k % 12);
        cardan_angles a;
        cardan_angles b;
        const cardan_status st = cardan_angles_from_matrix(seq, t, &a, &b);
        CHECK(st == CARDAN_OK || st == CARDAN_ERR_NONFINITE || st == CARDAN_ERR_NOT_ROTATION,
              "status %d", st);
        if (st == CARDAN_OK) {
            ok++;
            CHECK(isfinite(a.phi) && isfinite(a.theta) && isfinite(a.psi) && isfinite(b.phi),
                  "finite output");
        }
        cardan_angles_f af;
        const cardan_status sf = cardan_angles_from_matrix_f(seq, tf, &af, NULL);
        CHECK(sf == CARDAN_OK || sf == CARDAN_ERR_NONFINITE || sf == CARDAN_ERR_NOT_ROTATION,
              "float status %d", sf);
        double q[4];
        double f[9];
        (void)cardan_quat_from_matrix(t, q);
        (void)cardan_matrix_from_quat(t, f);
        (void)cardan_joint_angles_quat(seq, t, t + 4, &a, NULL);
        (void)cardan_joint_angles(seq, t, f, &a, NULL);
        double r[3];
        (void)cardan_rates_from_omega(seq, t, t + 3, CARDAN_FRAME_BODY, r);
        (void)cardan_omega_from_rates(seq, t, t + 3, CARDAN_FRAME_REFERENCE, r);
        (void)cardan_frame_from_markers(t, t + 3, t + 6, CARDAN_AXIS_Z, CARDAN_AXIS_X, f);
        (void)cardan_matrix_from_angles(seq, t[0], t[1], t[2], f);
        cardan_tracker tr;
        (void)cardan_tracker_init(&tr, seq);
        (void)cardan_tracker_update(&tr, t, &a);
        (void)cardan_tracker_update(&tr, t, &a);
    }
    test_figure("random bit patterns", "200000 matrices, %ld accepted as rotations", ok);
}

/* ---- many matrices: the single call's statuses and bits ---- */

/* Matrix k of the mixed set: rotations, near and at the lock, axis-aligned
 * (exact 0 and -0 and 1 entries), noisy, random bits, NaN and infinity; the
 * families are shuffled so that the lanes of one block mix. */
static void many_matrix(int s, double t[9])
{
    const int euler = seq_names[s][0] == seq_names[s][2];
    const uint64_t family = rng_next() % 7;
    ld a[3];
    ld m[3][3];
    random_angles(euler, family == 1 ? powl(10.0L, -(ld)(1 + rng_next() % 15)) : 0, a);
    if (family == 2) {
        for (int i = 0; i < 3; i++) {
            a[i] = (ld)((int)(rng_next() % 4) - 1) * REF_PI / 2;
        }
    } else if (family == 6) {
        /* |cos theta| (Cardanian) or |sin theta| (Eulerian) at a threshold of the extraction
         * (the double or float lock threshold, or 0.125 where phi stops coming from the
         * combination), exactly or up to 4 ulps off; phi a quarter-turn multiple, so that
         * the pair that gives it is (0, +-that value) exactly */
        static const double thr[3] = {CARDAN_LOCK_THRESHOLD, (double)CARDAN_LOCK_THRESHOLD_F,
                                      0.125};
        double sm = thr[rng_next() % 3];
        const int k = (int)(rng_next() % 9) - 4;
        for (int i = 0; i < (k < 0 ? -k : k); i++) {
            sm = nextafter(sm, k < 0 ? 0.0 : 1.0);
        }
        const ld th = euler ? asinl((ld)sm) : acosl((ld)sm);
        const int other = (int)(rng_next() & 1u);
        a[1] = euler ? (other ? REF_PI - th : th) : (other ? -th : th);
        a[0] = (ld)((int)(rng_next() % 4) - 1) * REF_PI / 2;
    }
    ref_matrix(seq_names[s], a[0], a[1], a[2], m);
    for (int i = 0; i < 9; i++) {
        t[i] = (double)m[i / 3][i % 3];
        if (family == 2) {
            /* exact entries; zeros of either sign */
            t[i] = fabs(t[i]) < 0.5 ? ((rng_next() & 1u) ? 0.0 : -0.0) : (t[i] > 0 ? 1.0 : -1.0);
        } else if (family == 6 && fabs(t[i]) < 1e-18) {
            t[i] = (rng_next() & 1u) ? 0.0 : -0.0; /* the long double pi's residue */
        }
    }
    if (family == 3) {
        t[rng_next() % 9] += (double)rng_uniform(-1, 1) * pow(10.0, -(double)(3 + rng_next() % 12));
    } else if (family == 4) {
        for (int i = 0; i < 9; i++) {
            t[i] = random_bits_double();
        }
    } else if (family == 5) {
        t[rng_next() % 9] = (rng_next() & 1u) ? NAN : -INFINITY;
    }
}

/* 1 when the extraction's |cos theta| (Cardanian) or |sin theta| (Eulerian) of t, computed as
 * it computes it, is one of its thresholds exactly (in double, or in float for tf). */
static int at_threshold(int s, const double *t, const float *tf)
{
    const cardan_seq_info *si = &cardan_seq_table[s];
    const int r = si->euler ? 0 : 2;
    const double a = CARDAN_M(si, t, r, 1);
    const double b = CARDAN_M(si, t, r, 2);
    const double sd = sqrt(a * a + b * b);
    const float af = CARDAN_M(si, tf, r, 1);
    const float bf = CARDAN_M(si, tf, r, 2);
    const float sf = sqrtf(af * af + bf * bf);
    return sd == CARDAN_LOCK_THRESHOLD || sd == 0.125 || sf == CARDAN_LOCK_THRESHOLD_F ||
           sf == 0.125f;
}

MANY_CHECK(many_check_d, double, cardan_angles, cardan_angles_from_matrix,
           cardan_angles_from_matrices)
MANY_CHECK(many_check_f, float, cardan_angles_f, cardan_angles_from_matrix_f,
           cardan_angles_from_matrices_f)
#if defined(CARDAN_TEST_AVX2)
MANY_CHECK(many_check_d_sse2, double, cardan_angles, cardan_angles_from_matrix,
           cardan_angles_from_matrices_sse2)
MANY_CHECK(many_check_d_avx2, double, cardan_angles, cardan_angles_from_matrix,
           cardan_angles_from_matrices_avx2)
MANY_CHECK(many_check_f_sse2, float, cardan_angles_f, cardan_angles_from_matrix_f,
           cardan_angles_from_matrices_sse2_f)
MANY_CHECK(many_check_f_avx2, float, cardan_angles_f, cardan_angles_from_matrix_f,
           cardan_angles_from_matrices_avx2_f)
#endif

static void test_matrices_same_bits(void)
{
    static double td[9 * MANY_N];
    static float tf[9 * MANY_N];
    static cardan_angles d1[MANY_N], d2[MANY_N], d3[MANY_N], d4[MANY_N];
    static cardan_angles_f f1[MANY_N], f2[MANY_N], f3[MANY_N], f4[MANY_N];
    static cardan_status st[MANY_N];
    static cardan_status st2[MANY_N];
    long bad = 0;
    long failed = 0;
    long at_thr = 0;
    long objects = 2;
    for (int s = 0; s < 12; s++) {
        const cardan_seq seq = seq_of(s);
        for (size_t k = 0; k < MANY_N; k++) {
            many_matrix(s, td + 9 * k);
        }
        for (size_t i = 0; i < 9 * MANY_N; i++) {
            tf[i] = (float)td[i];
        }
        bad += many_check_d(seq, td, d1, d2, d3, d4, st, st2);
        for (size_t k = 0; k < MANY_N; k++) {
            failed += st[k] != CARDAN_OK;
            at_thr += at_threshold(s, td + 9 * k, tf + 9 * k);
        }
        bad += many_check_f(seq, tf, f1, f2, f3, f4, st, st2);
#if defined(CARDAN_TEST_AVX2)
        bad += many_check_d_sse2(seq, td, d1, d2, d3, d4, st, st2);
        bad += many_check_f_sse2(seq, tf, f1, f2, f3, f4, st, st2);
        objects = 4;
        if (__builtin_cpu_supports("avx2")) {
            objects = 6;
            bad += many_check_d_avx2(seq, td, d1, d2, d3, d4, st, st2);
            bad += many_check_f_avx2(seq, tf, f1, f2, f3, f4, st, st2);
        }
#endif
    }
    CHECK(bad == 0, "%ld mismatches between the many-matrix entries and the single call", bad);
    /* argument errors; n = 0 needs no arrays */
    double t[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    CHECK(cardan_angles_from_matrices((cardan_seq)12, 1, t, d1, NULL, NULL) == CARDAN_ERR_ARG &&
              cardan_angles_from_matrices(CARDAN_XYZ, 1, NULL, d1, NULL, NULL) == CARDAN_ERR_ARG &&
              cardan_angles_from_matrices(CARDAN_XYZ, 1, t, NULL, NULL, NULL) == CARDAN_ERR_ARG &&
              cardan_angles_from_matrices(CARDAN_XYZ, 0, NULL, NULL, NULL, NULL) == CARDAN_OK &&
              cardan_angles_from_matrices_f((cardan_seq)-1, 1, tf, f1, NULL, NULL) ==
                  CARDAN_ERR_ARG &&
              cardan_angles_from_matrices_f(CARDAN_XYZ, 0, NULL, NULL, NULL, NULL) == CARDAN_OK,
          "argument errors");
#if defined(CARDAN_TEST_AVX2)
    if (objects < 6) {
        test_skip("this CPU has no AVX2: the AVX2 many-matrix objects were not run");
    }
#endif
    CHECK(at_thr > 1000, "only %ld matrices at a threshold exactly", at_thr);
    test_figure("many matrices",
                "12 x %d mixed matrices (%ld failing, %ld at a lock or near-lock threshold "
                "exactly) through %ld entries (double, float%s), %ld mismatches",
                MANY_N, failed, at_thr, objects, objects > 2 ? ", their SSE2 and AVX2 objects" : "",
                bad);
}

#if defined(CARDAN_TEST_AVX2)
/* ---- x86-64: the AVX2 object gives the SSE2 object's bits ---- */

static int same_angles(const cardan_angles *a, const cardan_angles *b)
{
    return memcmp(&a->phi, &b->phi, sizeof a->phi) == 0 &&
           memcmp(&a->theta, &b->theta, sizeof a->theta) == 0 &&
           memcmp(&a->psi, &b->psi, sizeof a->psi) == 0 &&
           memcmp(&a->combo, &b->combo, sizeof a->combo) == 0 && a->lock == b->lock &&
           a->alt == b->alt;
}

typedef cardan_status (*extract_fn)(cardan_seq, const double *, cardan_angles *, cardan_angles *);

/* 1 when the SSE2 and AVX2 objects give the same status and bits for input v
 * of sequence s; a mismatch is reported while fewer than 5 were seen. */
static int same_objects(extract_fn sse2, extract_fn avx2, int s, const double *v, const char *what,
                        long k, long seen)
{
    cardan_angles a1;
    cardan_angles b1;
    cardan_angles a2;
    cardan_angles b2;
    memset(&a1, 0, sizeof a1);
    memset(&b1, 0, sizeof b1);
    memset(&a2, 0, sizeof a2);
    memset(&b2, 0, sizeof b2);
    const cardan_status st1 = sse2(seq_of(s), v, &a1, &b1);
    const cardan_status st2 = avx2(seq_of(s), v, &a2, &b2);
    const int same =
        st1 == st2 && (st1 != CARDAN_OK || (same_angles(&a1, &a2) && same_angles(&b1, &b2)));
    if (!same && seen < 5) {
        CHECK(0, "%s %s %ld: status %d / %d, phi %.17g / %.17g", seq_names[s], what, k, st1, st2,
              a1.phi, a2.phi);
    }
    return same;
}

static void test_avx2_same_bits(void)
{
    if (!__builtin_cpu_supports("avx2")) {
        test_skip("this CPU has no AVX2: cardan_angles_from_matrix runs the SSE2 object only");
        return;
    }
    long n = 0;
    long differ = 0;
    for (long k = 0; k < 400000; k++) {
        const int s = (int)(k % 12);
        double t[9];
        ld m[3][3];
        const long family = k % 4;
        if (family == 3) {
            for (int i = 0; i < 9; i++) {
                t[i] = random_bits_double();
            }
        } else {
            ld a[3];
            random_angles(seq_names[s][0] == seq_names[s][2],
                          family == 1 ? powl(10.0L, -(ld)(1 + rng_next() % 15)) : 0, a);
            ref_matrix(seq_names[s], a[0], a[1], a[2], m);
            for (int i = 0; i < 9; i++) {
                t[i] = (double)m[i / 3][i % 3];
            }
            if (family == 2) {
                /* sensor-like noise: the orthonormalising path */
                t[rng_next() % 9] +=
                    (double)rng_uniform(-1, 1) * pow(10.0, -(double)(3 + rng_next() % 12));
            }
        }
        n++;
        differ += !same_objects(cardan_angles_from_matrix_sse2, cardan_angles_from_matrix_avx2, s,
                                t, "matrix", k, differ);
    }
    /* the quaternion extraction: random, near-lock, extreme-scale and random-bit quaternions */
    for (long k = 0; k < 200000; k++) {
        const int s = (int)(k % 12);
        double q[4];
        const long family = k % 4;
        if (family == 3) {
            for (int i = 0; i < 4; i++) {
                q[i] = random_bits_double();
            }
        } else {
            ld a[3];
            random_angles(seq_names[s][0] == seq_names[s][2],
                          family == 1 ? powl(10.0L, -(ld)(1 + rng_next() % 15)) : 0, a);
            ld ql[4];
            ld_seq_quat(seq_names[s], a, ql);
            const ld scale = family == 2 ? ldexpl(1.0L, (int)(rng_next() % 1200) - 600) : 1.0L;
            for (int i = 0; i < 4; i++) {
                q[i] = (double)(ql[i] * scale);
            }
        }
        n++;
        differ += !same_objects(cardan_angles_from_quat_sse2, cardan_angles_from_quat_avx2, s, q,
                                "quaternion", k, differ);
    }
    CHECK(differ == 0, "%ld of %ld extractions differ", differ, n);
    test_figure("avx2 vs sse2",
                "%ld extractions (matrices: rotations, near the lock, noisy, random bits; "
                "quaternions: random, near the lock, scales 2^-600..2^600, random bits), %ld "
                "differ",
                n, differ);
}
#endif

static const test_case cases[] = {
    TEST(test_vectors_double),
    TEST(test_vectors_float),
    TEST(test_random_double),
    TEST(test_random_float),
    TEST(test_lock_each_sequence),
    TEST(test_input_errors),
    TEST(test_noisy_matrix_nearest_rotation),
    TEST(test_matrix_from_angles_matches_definition),
    TEST(test_tracker_trajectories),
    TEST(test_tracker_reset_and_errors),
    TEST(test_tracker_rebase),
    TEST(test_alt_theta_range_edges),
    TEST(test_quaternion_convention),
    TEST(test_quat_extraction_exact),
    TEST(test_quat_extraction_double),
    TEST(test_quat_extraction_float),
    TEST(test_joint_angles),
    TEST(test_frame_from_markers),
    TEST(test_rates),
    TEST(test_seq_names),
    TEST(test_any_input_gives_a_status),
    TEST(test_matrices_same_bits),
#if defined(CARDAN_TEST_AVX2)
    TEST(test_avx2_same_bits),
#endif
};

int main(int argc, char **argv)
{
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
