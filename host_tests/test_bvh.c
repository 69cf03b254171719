/* SPDX-License-Identifier: MIT */
/**
 * @file test_bvh.c
 * @brief BVH reader (tools/bvh.c) and the library's joint angles on real motion capture.
 *
 * The real-data case reads CMU 131_03 (../shared/data, SKIP when absent), rebuilds every
 * segment's global orientation with its own forward kinematics in long double from the
 * *active* BVH matrices (R = R1(a1) R2(a2) R3(a3), global = parent_global * R), turns them
 * into the project's passive frames (T = transpose), computes each joint's relative
 * orientation with cardan_joint_matrix and extracts the angles in the joint's own channel
 * order (bvh.h derives the mapping: channel order = sequence, same angles and signs).
 * The file's channel angles must come back within 1e-9 degree, modulo 360 degrees, in the
 * canonical or the other solution set, and at gimbal lock as theta and the combination.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bvh.h"
#include "cardan.h"
#include "testlib.h"

static const long double PI_L = 3.141592653589793238462643383279502884L;

static const char small_bvh[] = "HIERARCHY\r\n"
                                "ROOT Hips\r\n"
                                "{\n"
                                "\tOFFSET 0 0 0\r\n"
                                "\tCHANNELS 6 Xposition Yposition Zposition Zrotation "
                                "Yrotation Xrotation\n"
                                "\tJOINT Arm\r\n"
                                "\t{\n"
                                "\t\tOFFSET 1 2 3\n"
                                "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\r\n"
                                "\t\tEnd Site\n"
                                "\t\t{\r\n"
                                "\t\t\tOFFSET 0 1 0\n"
                                "\t\t}\n"
                                "\t}\r\n"
                                "}\n"
                                "MOTION\r\n"
                                "Frames: 2\n"
                                "Frame Time: .0083333\r\n"
                                "1 2 3 90 0 0 0 0 0\r\n"
                                "0 0 0 0 0 0 10 20 30\n";

static void test_parse_mixed_line_endings(void)
{
    bvh_file f;
    char err[160] = "";
    bvh_status st = bvh_parse(small_bvh, strlen(small_bvh), &f, err, sizeof err);
    CHECK(st == BVH_OK, "status %d: %s", (int)st, err);
    if (st != BVH_OK) {
        return;
    }
    CHECK(f.njoints == 2 && f.nchannels == 9 && f.nframes == 2, "counts %d %d %ld", f.njoints,
          f.nchannels, f.nframes);
    CHECK(fabs(f.frame_time - 0.0083333) < 1e-15, "frame time %.17g", f.frame_time);
    CHECK(strcmp(f.joint[1].name, "Arm") == 0 && f.joint[1].parent == 0, "joint 1 %s %d",
          f.joint[1].name, f.joint[1].parent);
    CHECK(f.joint[1].offset[2] == 3.0 && f.joint[1].chan_offset == 6, "arm offset/chan");
    CHECK(bvh_find_joint(&f, "Arm") == 1 && bvh_find_joint(&f, "Leg") == -1, "find");
    cardan_seq seq;
    double a[3];
    CHECK(bvh_joint_angles(&f, 1, 1, &seq, a) == BVH_OK && seq == CARDAN_ZXY, "arm seq %d",
          (int)seq);
    CHECK(fabs(a[0] - 10.0 * (double)PI_L / 180.0) < 1e-15 &&
              fabs(a[2] - 30.0 * (double)PI_L / 180.0) < 1e-15,
          "arm angles");
    CHECK(bvh_joint_angles(&f, 0, 0, &seq, a) == BVH_OK && seq == CARDAN_ZYX, "root seq");
    CHECK(bvh_joint_angles(&f, 2, 0, &seq, a) == BVH_ERR_ARG, "bad joint");
    CHECK(bvh_joint_angles(&f, 0, 2, &seq, a) == BVH_ERR_ARG, "bad frame");
    CHECK(bvh_global_matrices(&f, 5, (double[18]){0}) == BVH_ERR_ARG, "bad frame (fk)");
    /* Frame 0: root Zrotation 90 (active): the child's x axis points along the parent's +y,
     * so row 1 of T_root/G (root's x axis written in G) is (0, 1, 0), row 2 is (-1, 0, 0). */
    double t[18];
    CHECK(bvh_global_matrices(&f, 0, t) == BVH_OK, "fk");
    const double want[9] = {0, 1, 0, -1, 0, 0, 0, 0, 1};
    double e = 0.0;
    for (int i = 0; i < 9; i++) {
        e = fmax(e, fabs(t[i] - want[i]));
        e = fmax(e, fabs(t[9 + i] - want[i])); /* Arm has zero rotation in frame 0 */
    }
    CHECK(e < 1e-15, "Zrotation 90: error %g", e);
    bvh_free(&f);
    bvh_free(NULL);
}

/* Every malformed variant is rejected with the expected code and a message. */
static void test_malformed(void)
{
    static const struct {
        const char *text;
        bvh_status want;
    } cases[] = {
        {"", BVH_ERR_SYNTAX},
        {"HIERARCHY", BVH_ERR_SYNTAX},
        {"HIERARCHY MOTION Frames: 0 Frame Time: 0.1", BVH_ERR_SYNTAX},
        {"HIERARCHY ROOT A OFFSET 0 0 0 } MOTION", BVH_ERR_SYNTAX},
        {"HIERARCHY ROOT A { OFFSET 0 0 } MOTION Frames: 0 Frame Time: 0.1", BVH_ERR_SYNTAX},
        {"HIERARCHY ROOT A { OFFSET 0 0 x } MOTION Frames: 0 Frame Time: 0.1", BVH_ERR_SYNTAX},
        {"HIERARCHY ROOT A { CHANNELS 0 } MOTION Frames: 0 Frame Time: 0.1", BVH_ERR_SYNTAX},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 7 } MOTION", BVH_ERR_LIMIT},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 1 Wrotation } MOTION", BVH_ERR_SYNTAX},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 4 Xrotation Yrotation Zrotation Xrotation }",
         BVH_ERR_SYNTAX},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 1 Xrotation CHANNELS 1 Xrotation }",
         BVH_ERR_SYNTAX},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 End Site { OFFSET 0 0 } } MOTION", BVH_ERR_SYNTAX},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 Foo } MOTION", BVH_ERR_SYNTAX},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 JOINT B { OFFSET 0 0 0 }", BVH_ERR_SYNTAX},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 } MOTION Frame Time: 0.1", BVH_ERR_SYNTAX},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 } MOTION Frames: -1 Frame Time: 0.1", BVH_ERR_MOTION},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 } MOTION Frames: 1.5 Frame Time: 0.1", BVH_ERR_MOTION},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 } MOTION Frames: 1 Frames: 0.1", BVH_ERR_SYNTAX},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 } MOTION Frames: 1 Frame Time: 0", BVH_ERR_MOTION},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 1 Xrotation } MOTION Frames: 2 Frame Time: "
         "0.1 5",
         BVH_ERR_MOTION},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 1 Xrotation } MOTION Frames: 1 Frame Time: "
         "0.1 nan",
         BVH_ERR_MOTION},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 1 Xrotation } MOTION Frames: 1 Frame Time: "
         "0.1 1e999",
         BVH_ERR_MOTION},
        {"HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 1 Xrotation } MOTION Frames: 1 Frame Time: "
         "0.1 1 2",
         BVH_ERR_MOTION},
        {"HIERARCHY ROOT "
         "AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA { OFFSET 0 0 0 "
         "} MOTION",
         BVH_ERR_LIMIT},
    };
    for (size_t i = 0; i < TEST_COUNT(cases); i++) {
        bvh_file f;
        char err[160] = "";
        bvh_status st = bvh_parse(cases[i].text, strlen(cases[i].text), &f, err, sizeof err);
        CHECK(st == cases[i].want, "case %zu: status %d, want %d (%s)", i, (int)st,
              (int)cases[i].want, err);
        CHECK(err[0] != '\0', "case %zu: no message", i);
        if (st == BVH_OK) {
            bvh_free(&f);
        }
    }
    /* A NUL byte inside a number, and a truncated copy of the good file at every length. */
    char nul[] = "HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 1 Xrotation } MOTION Frames: 1 Frame "
                 "Time: 0.1 12";
    nul[sizeof nul - 2] = '\0';
    bvh_file f;
    CHECK(bvh_parse(nul, sizeof nul - 1, &f, NULL, 0) == BVH_ERR_MOTION, "NUL in a value");
    size_t n = strlen(small_bvh);
    int accepted = 0;
    for (size_t len = 0; len < n; len++) {
        char err[160];
        bvh_status st = bvh_parse(small_bvh, len, &f, err, sizeof err);
        if (st == BVH_OK) {
            accepted++; /* only cuts inside the last number or its trailing white space */
            bvh_free(&f);
        }
    }
    CHECK(accepted <= 4, "%d truncations accepted", accepted);
    CHECK(bvh_parse(NULL, 0, &f, NULL, 0) == BVH_ERR_ARG, "NULL text");
    char err[160];
    CHECK(bvh_load("/nonexistent/x.bvh", &f, err, sizeof err) == BVH_ERR_IO, "missing file");
}

/* ---- independent forward kinematics (long double, active matrices) ---- */

static void act_elem(int axis, long double a, long double r[9])
{
    long double c = cosl(a);
    long double s = sinl(a);
    memset(r, 0, 9 * sizeof r[0]);
    if (axis == 0) { /* Rx active: [1 0 0; 0 c -s; 0 s c] */
        r[0] = 1;
        r[4] = c;
        r[5] = -s;
        r[7] = s;
        r[8] = c;
    } else if (axis == 1) { /* Ry active: [c 0 s; 0 1 0; -s 0 c] */
        r[0] = c;
        r[2] = s;
        r[4] = 1;
        r[6] = -s;
        r[8] = c;
    } else { /* Rz active: [c -s 0; s c 0; 0 0 1] */
        r[0] = c;
        r[1] = -s;
        r[3] = s;
        r[4] = c;
        r[8] = 1;
    }
}

static void mul_l(const long double a[9], const long double b[9], long double c[9])
{
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 3; k++) {
            c[3 * i + k] = a[3 * i] * b[k] + a[3 * i + 1] * b[3 + k] + a[3 * i + 2] * b[6 + k];
        }
    }
}

/* Difference of two angles in degrees, reduced modulo 360 into [-180, 180]. */
static double ang_diff_deg(double a, double b)
{
    double d = fmod(a - b, 360.0);
    if (d > 180.0) {
        d -= 360.0;
    } else if (d < -180.0) {
        d += 360.0;
    }
    return fabs(d);
}

/* Error (deg) of an extracted set against the file's angles (deg), lock-aware. */
static double set_error(const cardan_angles *s, const double want[3])
{
    const double r2d = 180.0 / (double)PI_L;
    double th = ang_diff_deg(s->theta * r2d, want[1]);
    if (s->lock == CARDAN_LOCK_NONE) {
        return fmax(th,
                    fmax(ang_diff_deg(s->phi * r2d, want[0]), ang_diff_deg(s->psi * r2d, want[2])));
    }
    double wc = s->lock == CARDAN_LOCK_SUM ? want[0] + want[2] : want[0] - want[2];
    return fmax(th, ang_diff_deg(s->combo * r2d, wc));
}

static void test_cmu_131_03(void)
{
    char path[512];
    FILE *probe = test_open_shared("data/cmu_131_03_start_hop_stop.bvh", path, sizeof path);
    if (probe == NULL) {
        char why[600];
        snprintf(why, sizeof why, "%s not readable (set CARDAN_SHARED_DIR)", path);
        test_skip(why);
        return;
    }
    fclose(probe);
    bvh_file *f = malloc(sizeof *f);
    CHECK(f != NULL, "malloc");
    if (f == NULL) {
        return;
    }
    char err[200] = "";
    bvh_status st = bvh_load(path, f, err, sizeof err);
    CHECK(st == BVH_OK, "load: %d %s", (int)st, err);
    if (st != BVH_OK) {
        free(f);
        return;
    }
    /* Facts from the data's README: 31 joints, 96 channels, 1102 frames at 120 Hz. */
    CHECK(f->njoints == 31 && f->nchannels == 96 && f->nframes == 1102, "counts %d %d %ld",
          f->njoints, f->nchannels, f->nframes);
    int n_zyx = 0;
    int n_zxy = 0;
    for (int j = 0; j < f->njoints; j++) {
        cardan_seq s;
        double a[3];
        CHECK(bvh_joint_angles(f, j, 0, &s, a) == BVH_OK, "joint %s", f->joint[j].name);
        n_zyx += s == CARDAN_ZYX;
        n_zxy += s == CARDAN_ZXY;
    }
    CHECK(n_zyx == 19 && n_zxy == 12, "orders: %d ZYX, %d ZXY", n_zyx, n_zxy);

    const int nj = f->njoints;
    long double *g = calloc((size_t)nj * 9, sizeof *g);
    double *tg = calloc((size_t)nj * 9, sizeof *tg);
    double *tfk = calloc((size_t)nj * 9, sizeof *tfk);
    CHECK(g != NULL && tg != NULL && tfk != NULL, "malloc");
    double worst = 0.0;
    double worst_fk = 0.0;
    long n_alt = 0;
    long n_lock = 0;
    long n_checked = 0;
    long n_beyond = 0;
    double min_cos = 1.0;
    const char *worst_joint = "";
    long worst_frame = -1;
    for (long fr = 0; g != NULL && tg != NULL && tfk != NULL && fr < f->nframes; fr++) {
        const double *row = f->motion + (size_t)fr * (size_t)f->nchannels;
        for (int j = 0; j < nj; j++) {
            const bvh_joint *jt = &f->joint[j];
            long double local[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
            for (int k = 0; k < jt->nrot; k++) {
                long double r[9];
                long double tmp[9];
                act_elem(jt->rot_axis[k],
                         (long double)row[jt->chan_offset + jt->rot_index[k]] * PI_L / 180.0L, r);
                mul_l(local, r, tmp); /* R = R1 R2 R3 */
                memcpy(local, tmp, sizeof tmp);
            }
            if (jt->parent < 0) {
                memcpy(&g[9 * j], local, sizeof local);
            } else {
                mul_l(&g[9 * jt->parent], local, &g[9 * j]);
            }
            for (int r = 0; r < 3; r++) { /* T_j/G = transpose(global) */
                for (int c = 0; c < 3; c++) {
                    tg[9 * j + 3 * r + c] = (double)g[9 * j + 3 * c + r];
                }
            }
        }
        CHECK(bvh_global_matrices(f, fr, tfk) == BVH_OK, "fk frame %ld", fr);
        for (int i = 0; i < 9 * nj; i++) {
            worst_fk = fmax(worst_fk, fabs(tfk[i] - tg[i]));
        }
        for (int j = 0; j < nj; j++) {
            const bvh_joint *jt = &f->joint[j];
            cardan_seq seq;
            double a[3];
            if (bvh_joint_angles(f, j, fr, &seq, a) != BVH_OK) {
                continue;
            }
            double want[3];
            for (int k = 0; k < 3; k++) {
                want[k] = row[jt->chan_offset + jt->rot_index[k]];
                n_beyond += (k == 1 && fabs(want[k]) > 90.0) || fabs(want[k]) > 180.0;
            }
            static const double ident[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
            const double *tp = jt->parent < 0 ? ident : &tg[9 * jt->parent];
            double trel[9];
            cardan_angles out;
            cardan_angles alt;
            cardan_status cs = cardan_joint_matrix(tp, &tg[9 * j], trel);
            if (cs == CARDAN_OK) {
                cs = cardan_angles_from_matrix(seq, trel, &out, &alt);
            }
            CHECK(cs == CARDAN_OK, "frame %ld joint %s: status %d", fr, jt->name, (int)cs);
            if (cs != CARDAN_OK) {
                continue;
            }
            double e0 = set_error(&out, want);
            double e1 = set_error(&alt, want);
            double e = fmin(e0, e1);
            n_alt += e1 < e0;
            n_lock += out.lock != CARDAN_LOCK_NONE;
            min_cos = fmin(min_cos, fabs(cos(out.theta)));
            n_checked++;
            if (e > worst) {
                worst = e;
                worst_joint = jt->name;
                worst_frame = fr;
            }
        }
    }
    CHECK(n_checked == 31L * 1102L, "%ld joint samples checked", n_checked);
    CHECK(worst <= 1e-9, "worst error %.3g deg (joint %s, frame %ld)", worst, worst_joint,
          worst_frame);
    CHECK(worst_fk <= 1e-13, "bvh_global_matrices vs long double: %.3g", worst_fk);
    test_figure("cmu_131_03 worst angle error (deg)", "%.3g at joint %s frame %ld", worst,
                worst_joint, worst_frame);
    test_figure("cmu_131_03 joint samples",
                "%ld (%ld via the other set, %ld locked, %ld "
                "channel angles outside the canonical ranges; min |cos theta| %.3g)",
                n_checked, n_alt, n_lock, n_beyond, min_cos);
    test_figure("cmu_131_03 bvh_global_matrices max element error", "%.3g", worst_fk);
    free(g);
    free(tg);
    free(tfk);
    bvh_free(f);
    free(f);
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {
        TEST(test_parse_mixed_line_endings),
        TEST(test_malformed),
        TEST(test_cmu_131_03),
    };
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
