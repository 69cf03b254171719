/* SPDX-License-Identifier: MIT */
/**
 * @file bench_cardan.c
 * @brief make bench-target: one extraction per measurement window, for the QEMU instruction
 * counter.
 *
 * Each measurement prepares its input, then calls target_bench_begin(),
 * the function under test, target_bench_end(); the TCG plugin
 * (tools/qemu/insn_count.c) counts the instructions in between.  Before
 * each window the program prints "window <variant> <seq>", so the runner
 * (tools/qemu/bench-target.sh) pairs the plugin's counts with the labels in
 * order.  The first window is empty ("calib": the markers' own cost, which
 * the runner subtracts).  Variants, one extraction of the canonical angles
 * (no other set):
 *   float    cardan_angles_from_matrix_f      (on a CPU with an FPU only)
 *   fixed    cardan_angles_from_matrix_q30
 *   quat_f   cardan_angles_from_quat_f on the quaternions the matrices come from
 *            (scaled by 2^-14; on a CPU with an FPU only)
 *   fixed_quat cardan_angles_from_quat_q14 on those quaternions
 *   fixed_quat30 cardan_angles_from_quat_q30 on them times 2^16 (the node's call)
 *   naive_f  the seed's formulas with newlib's asinf/acosf and 2 atan2f
 *   naive_d  the same in double with asin/acos and 2 atan2 (soft float on both CPUs)
 *   atan2f   newlib's atan2f alone
 *   floor_f  bench_floor_zyx (bench_floor.c: the library's quaternion method
 *            stripped to one sequence, ZYX, on a CPU with an FPU only), on the
 *            quat_f inputs; then, outside the windows, its largest errors and
 *            those of cardan_angles_from_quat_f from a double evaluation of the
 *            same formulas over FLOOR_CHECK_N random quaternions, printed as
 *            "# floor_f ..." lines
 * Inputs: BENCH_N rotations from seeded Q14 quaternions (Q30 matrices; the
 * float variants get the same matrices scaled by 2^-30), for three
 * sequences (XYZ, ZYX Cardanian; ZXZ Eulerian).
 */
#include <math.h>
#include <stdint.h>

#include "cardan.h"
#include "cardan_fixed.h"
#include "cardan_internal.h"
#include "target.h"
#include "bench_floor.h"
#include "../../tools/naive_angles.h"

#define BENCH_N       31
#define FLOOR_CHECK_N 20000

static volatile float sink_f;
static volatile double sink_d;
static volatile int32_t sink_q;

static uint32_t rng_state = 0x2545F491u;

static uint32_t rng_next(void)
{
    uint32_t x = rng_state;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    rng_state = x;
    return x;
}

static int32_t tq[BENCH_N][9];
static int16_t tq14[BENCH_N][4];

static void make_inputs(void)
{
    for (int i = 0; i < BENCH_N; i++) {
        int16_t q[4];
        do {
            for (int k = 0; k < 4; k++) {
                q[k] = (int16_t)((int32_t)(rng_next() % 32769u) - 16384);
            }
        } while (q[0] == 0 && q[1] == 0 && q[2] == 0 && q[3] == 0);
        for (int k = 0; k < 4; k++) {
            tq14[i][k] = q[k];
        }
        (void)cardan_matrix_from_quat_q14(q, tq[i]);
    }
}

static void to_float(const int32_t *t, float *f)
{
    for (int k = 0; k < 9; k++) {
        f[k] = (float)t[k] * 0x1p-30f;
    }
}

static void label(const char *variant, cardan_seq seq)
{
    target_print_str("window ");
    target_print_str(variant);
    target_print_str(" ");
    target_print_str(cardan_seq_name(seq));
    target_print_str("\n");
}

/* The seed's formulas, as in tools/bench.c, in float and in double. */
NAIVE_ANGLES(naive_f, float, asinf, acosf, atan2f)
NAIVE_ANGLES(naive_d, double, asin, acos, atan2)

static const cardan_seq seqs[3] = {CARDAN_XYZ, CARDAN_ZYX, CARDAN_ZXZ};

#if defined(__ARM_FP) || !defined(__arm__)
/* |a - b| for angles, the shorter way round (rad) */
static double angle_diff(double a, double b)
{
    const double d = fabs(a - b);
    return d > 3.14159265358979 ? fabs(d - 6.28318530717959) : d;
}

/* ZYX angles of q in double by the same half angles (the pairs and their
 * products exact from float inputs): phi, theta, psi, combination */
static void floor_reference(const float q[4], double r[4])
{
    const double a0 = (double)q[0] - (double)q[2];
    const double a1 = (double)q[3] + (double)q[1];
    const double b0 = (double)q[2] + (double)q[0];
    const double b1 = (double)q[3] - (double)q[1];
    const double n1 = a0 * a0 + a1 * a1;
    const double n2 = b0 * b0 + b1 * b1;
    r[0] = atan2(a0 * b1 + a1 * b0, a0 * b0 - a1 * b1);
    r[1] = atan2(n2 - n1, 2.0 * sqrt(n1 * n2));
    r[2] = atan2(a1 * b0 - a0 * b1, a0 * b0 + a1 * b1);
    r[3] = n2 <= n1 ? atan2(2.0 * a0 * a1, a0 * a0 - a1 * a1)
                    : atan2(2.0 * b0 * b1, b0 * b0 - b1 * b1);
}

/* The floor kernel and the library against floor_reference over
 * FLOOR_CHECK_N random quaternions (a quarter of them near the lock or at
 * it): the largest error of each angle in nrad (phi and psi where unlocked),
 * and the inputs whose lock flags differ. */
static void floor_check(void)
{
    static const char *const names[4] = {"phi", "theta", "psi", "combination"};
    double worst_floor[4] = {0.0, 0.0, 0.0, 0.0};
    double worst_lib[4] = {0.0, 0.0, 0.0, 0.0};
    int32_t lock_differs = 0;
    int32_t locked = 0;
    for (int32_t i = 0; i < FLOOR_CHECK_N; i++) {
        float q[4];
        for (int k = 0; k < 4; k++) {
            q[k] = (float)((int32_t)(rng_next() % 65537u) - 32768) * 0x1p-15f;
        }
        if (i % 4 == 0) {
            /* near the lock or at it: the pair (w - y, z + x) or (y + w, z - x)
             * zero, plus e1, e2 of 2^-30 .. 2^-6 */
            const float sgn = (i / 4) % 2 == 0 ? 1.0f : -1.0f;
            const float scale = ldexpf(1.0f, -6 - (int)(rng_next() % 25u));
            q[2] = sgn * q[0] + scale * (float)((int32_t)(rng_next() % 2049u) - 1024) * 0x1p-10f;
            q[3] = -sgn * q[1] + scale * (float)((int32_t)(rng_next() % 2049u) - 1024) * 0x1p-10f;
        }
        float f[4];
        uint8_t fl;
        cardan_angles_f o;
        if (bench_floor_zyx(q, f, &fl) != 0 ||
            cardan_angles_from_quat_f(CARDAN_ZYX, q, &o, NULL) != CARDAN_OK) {
            continue;
        }
        const float lib[4] = {o.phi, o.theta, o.psi, o.combo};
        double ref[4];
        floor_reference(q, ref);
        if ((cardan_lock)fl != o.lock) {
            lock_differs++;
            continue;
        }
        locked += o.lock != CARDAN_LOCK_NONE;
        for (int k = 0; k < 4; k++) {
            if (o.lock == CARDAN_LOCK_NONE || k == 1 || k == 3) {
                const double df = angle_diff((double)f[k], ref[k]);
                const double dl = angle_diff((double)lib[k], ref[k]);
                worst_floor[k] = df > worst_floor[k] ? df : worst_floor[k];
                worst_lib[k] = dl > worst_lib[k] ? dl : worst_lib[k];
            }
        }
    }
    for (int k = 0; k < 4; k++) {
        target_print_str("# floor_f ZYX: largest error of ");
        target_print_str(names[k]);
        target_print_str(" from the double reference: floor ");
        target_print_dec((int64_t)(worst_floor[k] * 1e9 + 0.5));
        target_print_str(" nrad, cardan_angles_from_quat_f ");
        target_print_dec((int64_t)(worst_lib[k] * 1e9 + 0.5));
        target_print_str(" nrad\n");
    }
    target_print_str("# floor_f ZYX: ");
    target_print_dec(FLOOR_CHECK_N);
    target_print_str(" quaternions, ");
    target_print_dec(locked);
    target_print_str(" locked, lock flags differ on ");
    target_print_dec(lock_differs);
    target_print_str("\n");
}
#endif

int main(void);

int main(void)
{
    make_inputs();
    label("calib", CARDAN_XYZ);
    target_bench_begin();
    target_bench_end();

#if defined(__ARM_FP) || !defined(__arm__)
    for (int s = 0; s < 3; s++) {
        for (int i = 0; i < BENCH_N; i++) {
            float t[9];
            cardan_angles_f o;
            to_float(tq[i], t);
            label("float", seqs[s]);
            target_bench_begin();
            (void)cardan_angles_from_matrix_f(seqs[s], t, &o, NULL);
            target_bench_end();
            sink_f = o.phi;
        }
    }
#endif
    for (int s = 0; s < 3; s++) {
        for (int i = 0; i < BENCH_N; i++) {
            cardan_angles_q o;
            label("fixed", seqs[s]);
            target_bench_begin();
            (void)cardan_angles_from_matrix_q30(seqs[s], tq[i], &o, NULL);
            target_bench_end();
            sink_q = o.phi;
        }
    }
#if defined(__ARM_FP) || !defined(__arm__)
    for (int s = 0; s < 3; s++) {
        for (int i = 0; i < BENCH_N; i++) {
            float q[4];
            for (int k = 0; k < 4; k++) {
                q[k] = (float)tq14[i][k] * 0x1p-14f;
            }
            cardan_angles_f o;
            label("quat_f", seqs[s]);
            target_bench_begin();
            (void)cardan_angles_from_quat_f(seqs[s], q, &o, NULL);
            target_bench_end();
            sink_f = o.phi;
        }
    }
#endif
    for (int s = 0; s < 3; s++) {
        for (int i = 0; i < BENCH_N; i++) {
            cardan_angles_q o;
            label("fixed_quat", seqs[s]);
            target_bench_begin();
            (void)cardan_angles_from_quat_q14(seqs[s], tq14[i], &o, NULL);
            target_bench_end();
            sink_q = o.phi;
        }
    }
    for (int s = 0; s < 3; s++) {
        for (int i = 0; i < BENCH_N; i++) {
            int32_t q[4];
            for (int k = 0; k < 4; k++) {
                q[k] = (int32_t)tq14[i][k] * 65536;
            }
            cardan_angles_q o;
            label("fixed_quat30", seqs[s]);
            target_bench_begin();
            (void)cardan_angles_from_quat_q30(seqs[s], q, &o, NULL);
            target_bench_end();
            sink_q = o.phi;
        }
    }
    for (int s = 0; s < 3; s++) {
        const cardan_seq_info *si = &cardan_seq_table[seqs[s]];
        for (int i = 0; i < BENCH_N; i++) {
            float t[9];
            float o[3];
            to_float(tq[i], t);
            label("naive_f", seqs[s]);
            target_bench_begin();
            naive_f(si, t, o);
            target_bench_end();
            sink_f = o[0] + o[1] + o[2];
        }
    }
    for (int s = 0; s < 3; s++) {
        const cardan_seq_info *si = &cardan_seq_table[seqs[s]];
        for (int i = 0; i < BENCH_N; i++) {
            double t[9];
            double o[3];
            for (int k = 0; k < 9; k++) {
                t[k] = (double)tq[i][k] * 0x1p-30;
            }
            label("naive_d", seqs[s]);
            target_bench_begin();
            naive_d(si, t, o);
            target_bench_end();
            sink_d = o[0] + o[1] + o[2];
        }
    }
#if defined(__ARM_FP) || !defined(__arm__)
    for (int i = 0; i < BENCH_N; i++) {
        float q[4];
        for (int k = 0; k < 4; k++) {
            q[k] = (float)tq14[i][k] * 0x1p-14f;
        }
        float f[4];
        uint8_t fl;
        label("floor_f", CARDAN_ZYX);
        target_bench_begin();
        (void)bench_floor_zyx(q, f, &fl);
        target_bench_end();
        sink_f = f[0];
    }
    floor_check();
#endif
    for (int i = 0; i < BENCH_N; i++) {
        float t[9];
        to_float(tq[i], t);
        label("atan2f", CARDAN_XYZ);
        target_bench_begin();
        const float a = atan2f(t[1], t[0]);
        target_bench_end();
        sink_f = a;
    }
    target_print_str("bench done\n");
    target_print_flush();
    return 0;
}
