/* SPDX-License-Identifier: MIT */
/**
 * @file bench.c
 * @brief make bench: matrix -> angles per sequence, double / float / fixed vs the naive formulas.
 *
 * The same N random rotations (Haar, from a fixed seed) are converted by
 * every variant; each round times all variants back to back over the whole
 * set, and the round's ratio variant/naive is taken.  Printed per sequence
 * and variant: `bench <variant> <seq> ns=<median ns per call> ratio=<median
 * of the per-round ratios to naive>`.  Medians over the rounds because the
 * machine is shared and noisy; ratios within one round because both sides
 * see the same load.
 *
 * naive: the seed's formulas, theta = asin(t31) (acos for Eulerian
 * sequences), phi and psi by atan2 of two entries, libm double, no checks.
 * The quat_* variants extract from the quaternions the rotations were made
 * from (cardan_angles_from_quat*, Q30 for fixed): a different input, timed
 * against the same naive matrix baseline; the *_batch variants run the
 * many-matrix entries (cardan_angles_from_matrices, _f, _q30) 1,024 matrices
 * a call.  After each sequence a comment line gives the fixed/float ratio of
 * the single matrix calls, the quaternion calls and the many-matrix entries
 * (issue 3's 2x target).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cardan.h"
#include "cardan_internal.h"
#include "naive_angles.h"
#ifdef BENCH_FIXED
#include "cardan_fixed.h"
#include "cardan_fixed_host.h"
#endif

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static uint64_t rng = 0x2545F4914F6CDD1Dull;

static double uniform01(void)
{
    rng ^= rng >> 12;
    rng ^= rng << 25;
    rng ^= rng >> 27;
    return (double)((rng * 0x2545F4914F6CDD1Dull) >> 11) * (1.0 / 9007199254740992.0);
}

/* The seed's formulas (naive baseline), through the same axis relabelling. */
NAIVE_ANGLES(naive, double, asin, acos, atan2)

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a;
    const double y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof v[0], cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

enum {
    V_NAIVE,
    V_DOUBLE,
    V_FLOAT,
    V_BDOUBLE,
    V_BFLOAT,
    V_QDOUBLE,
    V_QFLOAT,
    V_FIXED,
    V_QFIXED,
    V_BFIXED,
    V_COUNT
};
static const char *const vname[V_COUNT] = {
    "naive",       "double",     "float", "double_batch", "float_batch",
    "quat_double", "quat_float", "fixed", "quat_fixed",   "fixed_batch"};

/* cardan_angles_from_matrices(_f) a block at a time (the caller's buffer
 * stays in cache), phi copied out as the per-call loops do */
enum { BATCH = 1024 };

int main(int argc, char **argv)
{
    long n = 1000000;
    int rounds = 7;
    if (argc > 1) {
        n = strtol(argv[1], NULL, 10);
    }
    if (argc > 2) {
        rounds = (int)strtol(argv[2], NULL, 10);
    }
    if (n < 1 || rounds < 1 || rounds > 99) {
        fprintf(stderr, "usage: bench [N [ROUNDS]]\n");
        return 2;
    }
    double *td = malloc(sizeof(double) * 9 * (size_t)n);
    float *tf = malloc(sizeof(float) * 9 * (size_t)n);
    int32_t *tq = malloc(sizeof(int32_t) * 9 * (size_t)n);
    double *out = malloc(sizeof(double) * 3 * (size_t)n);
    double *qd = malloc(sizeof(double) * 4 * (size_t)n);
    float *qf = malloc(sizeof(float) * 4 * (size_t)n);
    int32_t *qq = malloc(sizeof(int32_t) * 4 * (size_t)n);
    int rc = 0;
    if (td == NULL || tf == NULL || tq == NULL || out == NULL || qd == NULL || qf == NULL ||
        qq == NULL) {
        fprintf(stderr, "bench: out of memory\n");
        rc = 1;
        goto done;
    }
    for (long k = 0; k < n; k++) {
        /* Haar-uniform rotation from a uniform unit quaternion (Shoemake) */
        const double u1 = uniform01();
        const double u2 = 2 * M_PI * uniform01();
        const double u3 = 2 * M_PI * uniform01();
        const double q[4] = {sqrt(1 - u1) * sin(u2), sqrt(1 - u1) * cos(u2), sqrt(u1) * sin(u3),
                             sqrt(u1) * cos(u3)};
        (void)cardan_matrix_from_quat(q, td + 9 * k);
        for (int i = 0; i < 4; i++) {
            qd[4 * k + i] = q[i];
            qf[4 * k + i] = (float)q[i];
#ifdef BENCH_FIXED
            qq[4 * k + i] = cardan_q30_from_double(q[i]);
#else
            qq[4 * k + i] = 0;
#endif
        }
        for (int i = 0; i < 9; i++) {
            tf[9 * k + i] = (float)td[9 * k + i];
#ifdef BENCH_FIXED
            tq[9 * k + i] = cardan_q30_from_double(td[9 * k + i]);
#else
            tq[9 * k + i] = 0;
#endif
        }
    }
    printf(
        "# bench: %ld random rotations, %d rounds, median ns per call and median ratio to naive\n",
        n, rounds);
    double sink = 0;
/* ns[v][r] of CALL (which sets the ANGLES a) for every k, phi copied out */
#define TIME_EACH(v, ANGLES, CALL)                                                                 \
    do {                                                                                           \
        const double t0_ = now_ns();                                                               \
        for (long k = 0; k < n; k++) {                                                             \
            ANGLES a;                                                                              \
            (void)(CALL);                                                                          \
            out[3 * k] = (double)a.phi;                                                            \
        }                                                                                          \
        ns[v][r] = (now_ns() - t0_) / (double)n;                                                   \
        sink += out[3 * (n - 1)];                                                                  \
    } while (0)
/* the same for the many-matrix entry FN over the matrices src, BATCH at a time */
#define TIME_BATCH(v, ANGLES, FN, src)                                                             \
    do {                                                                                           \
        const double t0_ = now_ns();                                                               \
        for (long k = 0; k < n; k += BATCH) {                                                      \
            static ANGLES a[BATCH];                                                                \
            const long m = n - k < BATCH ? n - k : BATCH;                                          \
            (void)FN(seq, (size_t)m, (src) + 9 * k, a, NULL, NULL);                                \
            for (long j = 0; j < m; j++) {                                                         \
                out[3 * (k + j)] = (double)a[j].phi;                                               \
            }                                                                                      \
        }                                                                                          \
        ns[v][r] = (now_ns() - t0_) / (double)n;                                                   \
        sink += out[3 * (n - 1)];                                                                  \
    } while (0)
    for (int s = 0; s < (int)CARDAN_SEQ_COUNT; s++) {
        const cardan_seq seq = (cardan_seq)s;
        const cardan_seq_info *si = &cardan_seq_table[s];
        double ns[V_COUNT][99];
        double ratio[V_COUNT][99];
        for (int r = 0; r < rounds; r++) {
            const double t0 = now_ns();
            for (long k = 0; k < n; k++) {
                naive(si, td + 9 * k, out + 3 * k);
            }
            ns[V_NAIVE][r] = (now_ns() - t0) / (double)n;
            sink += out[3 * (n - 1)];
            TIME_EACH(V_DOUBLE, cardan_angles,
                      cardan_angles_from_matrix(seq, td + 9 * k, &a, NULL));
            TIME_EACH(V_FLOAT, cardan_angles_f,
                      cardan_angles_from_matrix_f(seq, tf + 9 * k, &a, NULL));
            TIME_BATCH(V_BDOUBLE, cardan_angles, cardan_angles_from_matrices, td);
            TIME_BATCH(V_BFLOAT, cardan_angles_f, cardan_angles_from_matrices_f, tf);
            TIME_EACH(V_QDOUBLE, cardan_angles, cardan_angles_from_quat(seq, qd + 4 * k, &a, NULL));
            TIME_EACH(V_QFLOAT, cardan_angles_f,
                      cardan_angles_from_quat_f(seq, qf + 4 * k, &a, NULL));
#ifdef BENCH_FIXED
            TIME_EACH(V_FIXED, cardan_angles_q,
                      cardan_angles_from_matrix_q30(seq, tq + 9 * k, &a, NULL));
            TIME_EACH(V_QFIXED, cardan_angles_q,
                      cardan_angles_from_quat_q30(seq, qq + 4 * k, &a, NULL));
            TIME_BATCH(V_BFIXED, cardan_angles_q, cardan_angles_from_matrices_q30, tq);
#endif
            for (int v = 0; v < V_COUNT; v++) {
                ratio[v][r] = ns[v][r] / ns[V_NAIVE][r];
            }
        }
#ifdef BENCH_FIXED
        const int nv = V_COUNT;
#else
        const int nv = V_FIXED;
#endif
        for (int v = 0; v < nv; v++) {
            printf("bench %s %s ns=%.1f ratio=%.3f\n", vname[v], cardan_seq_name(seq),
                   median(ns[v], rounds), median(ratio[v], rounds));
        }
#ifdef BENCH_FIXED
        /* fixed / float within each round, for both inputs */
        double fm[99];
        double fq[99];
        double fb[99];
        for (int r = 0; r < rounds; r++) {
            fm[r] = ns[V_FIXED][r] / ns[V_FLOAT][r];
            fq[r] = ns[V_QFIXED][r] / ns[V_QFLOAT][r];
            fb[r] = ns[V_BFIXED][r] / ns[V_BFLOAT][r];
        }
        printf("# fixed/float %s matrix=%.2f quat=%.2f batch=%.2f\n", cardan_seq_name(seq),
               median(fm, rounds), median(fq, rounds), median(fb, rounds));
#endif
        fflush(stdout);
    }
#undef TIME_EACH
#undef TIME_BATCH
    printf("# checksum %g\n", sink);
done:
    free(td);
    free(tf);
    free(tq);
    free(out);
    free(qd);
    free(qf);
    free(qq);
    return rc;
}
