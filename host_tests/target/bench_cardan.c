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
#include "../../tools/naive_angles.h"

#define BENCH_N 31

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
