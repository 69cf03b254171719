/* SPDX-License-Identifier: MIT */
/**
 * @file test_sim_bvh.c
 * @brief Checker for host_tests/test_sim.sh: JOINT angles of `cardan-sim --bvh` decoded by
 *        `cardan-dump --csv` against the BVH file, within the CAN path's quantisation.
 *
 * Usage: test_sim_bvh FILE.bvh JOINT SEQ TRUTH ROWS.csv LEAD_US
 *
 * The reference is computed here, independently of tools/sim_motion.c and of
 * bvh_global_matrices: forward kinematics in long double from the active BVH matrices
 * (R = R1 R2 R3 of the channels, global = parent_global R), the segment frames T = R^T as
 * quaternions, slerp between the two frames around each model sample time (the truth file
 * gives the proximal and distal sensors' sample times: they differ), and the joint
 * q = conj(q_P(t0)) q_D(t1).  The decoded angles (0.01 degree, sequence SEQ) are composed
 * into a passive matrix here and compared as a rotation: the angle between the decoded and
 * the reference joint orientation must not exceed
 *   2^-12 rad (two Q14 quaternions, cardan_fixed.h) + 3 * 8.73e-5 rad (three angles rounded
 *   to 0.01 degree) + 1e-5 rad (float arithmetic) = 5.16e-4 rad,
 * which holds at and near the gimbal lock too (no angle split is compared).
 * Prints "ok"/"FAIL" lines with the figures; exit 0 when every valid row is within the bound
 * and at least 100 rows were checked.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bvh.h"
#include "cardan.h"

static const long double PI_L = 3.141592653589793238462643383279502884L;

static void act_elem(int axis, long double a, long double r[9])
{
    long double c = cosl(a), s = sinl(a);
    memset(r, 0, 9 * sizeof r[0]);
    int i = (axis + 1) % 3, k = (axis + 2) % 3;
    r[4 * axis] = 1;
    r[4 * i] = c;
    r[4 * k] = c;
    r[3 * i + k] = -s; /* active: transpose of the passive elementary rotation */
    r[3 * k + i] = s;
}

static void mul_l(const long double a[9], const long double b[9], long double c[9])
{
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 3; k++) {
            c[3 * i + k] = a[3 * i] * b[k] + a[3 * i + 1] * b[3 + k] + a[3 * i + 2] * b[6 + k];
        }
    }
}

/* Unit quaternion of the active rotation matrix r (Shepperd), w >= 0. */
static void quat_of_active(const long double r[9], long double q[4])
{
    long double tr = r[0] + r[4] + r[8];
    if (tr > 0) {
        long double s = sqrtl(tr + 1) * 2;
        q[0] = s / 4;
        q[1] = (r[7] - r[5]) / s;
        q[2] = (r[2] - r[6]) / s;
        q[3] = (r[3] - r[1]) / s;
    } else if (r[0] > r[4] && r[0] > r[8]) {
        long double s = sqrtl(1 + r[0] - r[4] - r[8]) * 2;
        q[0] = (r[7] - r[5]) / s;
        q[1] = s / 4;
        q[2] = (r[1] + r[3]) / s;
        q[3] = (r[2] + r[6]) / s;
    } else if (r[4] > r[8]) {
        long double s = sqrtl(1 + r[4] - r[0] - r[8]) * 2;
        q[0] = (r[2] - r[6]) / s;
        q[1] = (r[1] + r[3]) / s;
        q[2] = s / 4;
        q[3] = (r[5] + r[7]) / s;
    } else {
        long double s = sqrtl(1 + r[8] - r[0] - r[4]) * 2;
        q[0] = (r[3] - r[1]) / s;
        q[1] = (r[2] + r[6]) / s;
        q[2] = (r[5] + r[7]) / s;
        q[3] = s / 4;
    }
    if (q[0] < 0) {
        for (int i = 0; i < 4; i++) {
            q[i] = -q[i];
        }
    }
}

static void qmul_l(const long double a[4], const long double b[4], long double r[4])
{
    long double t[4] = {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
    memcpy(r, t, sizeof t);
}

static void slerp_l(const long double a[4], const long double b0[4], long double u,
                    long double q[4])
{
    long double b[4];
    long double d = a[0] * b0[0] + a[1] * b0[1] + a[2] * b0[2] + a[3] * b0[3];
    long double sg = d < 0 ? -1 : 1;
    for (int i = 0; i < 4; i++) {
        b[i] = sg * b0[i];
    }
    d = fabsl(d);
    long double wa = 1 - u, wb = u;
    if (d < 0.9999L) {
        long double th = acosl(d);
        wa = sinl((1 - u) * th) / sinl(th);
        wb = sinl(u * th) / sinl(th);
    }
    long double n = 0;
    for (int i = 0; i < 4; i++) {
        q[i] = wa * a[i] + wb * b[i];
        n += q[i] * q[i];
    }
    n = sqrtl(n);
    for (int i = 0; i < 4; i++) {
        q[i] /= n;
    }
}

int main(int argc, char **argv)
{
    if (argc != 7) {
        fprintf(stderr, "usage: test_sim_bvh FILE.bvh JOINT SEQ TRUTH ROWS.csv LEAD_US\n");
        return 2;
    }
    static bvh_file f;
    char err[200];
    if (bvh_load(argv[1], &f, err, sizeof err) != BVH_OK) {
        fprintf(stderr, "FAIL bvh: %s\n", err);
        return 1;
    }
    int jd = bvh_find_joint(&f, argv[2]);
    cardan_seq seq;
    if (jd < 0 || f.joint[jd].parent < 0 || cardan_seq_parse(argv[3], &seq) != CARDAN_OK) {
        fprintf(stderr, "FAIL: joint or sequence\n");
        bvh_free(&f);
        return 1;
    }
    int jp = f.joint[jd].parent;
    const double lead_us = atof(argv[6]);
    /* segment quaternions of P and D per frame (long double FK) */
    long double(*qp)[4] = malloc((size_t)f.nframes * sizeof *qp);
    long double(*qd)[4] = malloc((size_t)f.nframes * sizeof *qd);
    long double *g = malloc((size_t)f.njoints * 9 * sizeof *g);
    if (qp == NULL || qd == NULL || g == NULL) {
        free(qp);
        free(qd);
        free(g);
        bvh_free(&f);
        return 1;
    }
    for (long fr = 0; fr < f.nframes; fr++) {
        const double *row = f.motion + (size_t)fr * (size_t)f.nchannels;
        for (int j = 0; j < f.njoints; j++) {
            const bvh_joint *jt = &f.joint[j];
            long double local[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
            for (int k = 0; k < jt->nrot; k++) {
                long double r[9], tmp[9];
                act_elem(jt->rot_axis[k],
                         (long double)row[jt->chan_offset + jt->rot_index[k]] * PI_L / 180, r);
                mul_l(local, r, tmp);
                memcpy(local, tmp, sizeof tmp);
            }
            if (jt->parent < 0) {
                memcpy(&g[9 * j], local, sizeof local);
            } else {
                mul_l(&g[9 * jt->parent], local, &g[9 * j]);
            }
        }
        /* q with R(q) = global (active) = transpose(T_seg/G): the sensor quaternion */
        quat_of_active(&g[9 * jp], qp[fr]);
        quat_of_active(&g[9 * jd], qd[fr]);
    }
    /* truth: frame time -> sample times */
    FILE *tf = fopen(argv[4], "r");
    FILE *cf = fopen(argv[5], "r");
    if (tf == NULL || cf == NULL) {
        fprintf(stderr, "FAIL: cannot open truth or rows\n");
        if (tf != NULL) {
            fclose(tf);
        }
        if (cf != NULL) {
            fclose(cf);
        }
        free(qp);
        free(qd);
        free(g);
        bvh_free(&f);
        return 1;
    }
    long cap = 1 << 16, nt = 0;
    long long(*tr)[3] = malloc((size_t)cap * sizeof *tr);
    unsigned nodeid;
    while (tr != NULL && nt < cap &&
           fscanf(tf, "%lld %u %lld %lld", &tr[nt][0], &nodeid, &tr[nt][1], &tr[nt][2]) == 4) {
        nt++;
    }
    fclose(tf);
    char line[512];
    long checked = 0, bad = 0, missing = 0;
    double worst = 0.0;
    const double bound = 0x1p-12 + 3 * 8.73e-5 + 1e-5;
    long it = 0;
    while (fgets(line, sizeof line, cf) != NULL) {
        char *fld[24];
        int nf = 0;
        for (char *p = line; nf < 24;) {
            fld[nf++] = p;
            char *c = strchr(p, ',');
            if (c == NULL) {
                break;
            }
            *c = '\0';
            p = c + 1;
        }
        if (nf < 20 || fld[14][0] == '\0' || atoi(fld[19]) != 0 || line[0] == 't') {
            continue;
        }
        long long tus = llround(atof(fld[0]) * 1e6);
        while (it < nt && tr[it][0] < tus) {
            it++;
        }
        if (it >= nt || tr[it][0] != tus) {
            missing++;
            continue;
        }
        double tau[2] = {((double)tr[it][1] - lead_us) * 1e-6,
                         ((double)tr[it][2] - lead_us) * 1e-6};
        if (tau[0] < 0 || tau[1] < 0) {
            continue;
        }
        long double q[2][4];
        for (int s = 0; s < 2; s++) {
            long double x = (long double)tau[s] / (long double)f.frame_time;
            long i0 = (long)floorl(x);
            if (i0 >= f.nframes - 1) {
                i0 = f.nframes - 2;
            }
            long double u = x - (long double)i0;
            if (u > 1) {
                u = 1;
            }
            slerp_l(s == 0 ? qp[i0] : qd[i0], s == 0 ? qp[i0 + 1] : qd[i0 + 1], u, q[s]);
        }
        long double cp[4] = {q[0][0], -q[0][1], -q[0][2], -q[0][3]};
        long double qj[4];
        qmul_l(cp, q[1], qj);
        /* decoded angles -> passive matrix -> active R = T^T -> quaternion */
        double a[3] = {atof(fld[14]), atof(fld[15]), atof(fld[16])};
        long double t[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        for (int k = 0; k < 3; k++) {
            long double r[9], tmp[9], rt[9];
            act_elem(cardan_seq_axis(seq, k), (long double)a[k] * PI_L / 180, r);
            for (int m = 0; m < 9; m++) {
                rt[m] = r[3 * (m % 3) + m / 3]; /* passive elementary = transpose of active */
            }
            mul_l(rt, t, tmp); /* T = R_K R_J R_I */
            memcpy(t, tmp, sizeof tmp);
        }
        long double ra[9];
        for (int m = 0; m < 9; m++) {
            ra[m] = t[3 * (m % 3) + m / 3];
        }
        long double qa[4];
        quat_of_active(ra, qa);
        long double d = fabsl(qa[0] * qj[0] + qa[1] * qj[1] + qa[2] * qj[2] + qa[3] * qj[3]);
        double ang = (double)(2 * acosl(d > 1 ? 1 : d));
        worst = fmax(worst, ang);
        if (ang > bound) {
            if (bad < 3) {
                printf("  t=%.4f: %.2f %.2f %.2f off by %.3g rad\n", tau[1], a[0], a[1], a[2], ang);
            }
            bad++;
        }
        checked++;
    }
    fclose(cf);
    printf("  figure bvh %s via cardan-sim/cardan-dump: %ld samples, worst %.3g rad (bound %.3g), "
           "%ld outside, %ld without truth\n",
           argv[2], checked, worst, bound, bad, missing);
    free(qp);
    free(qd);
    free(g);
    free(tr);
    bvh_free(&f);
    return (checked >= 100 && bad == 0 && missing == 0) ? 0 : 1;
}
