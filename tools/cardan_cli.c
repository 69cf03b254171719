/* SPDX-License-Identifier: MIT */
/**
 * @file cardan_cli.c
 * @brief The cardan command-line tool: orientation angles, matrices and joint angles of text rows.
 *
 * cardan angles|matrix|joint --seq SEQ [options] [FILE]; see usage() for the
 * options.  Rows come from FILE or standard input ("-" is standard input),
 * one output row per input row.  A bad row is reported on standard error as
 * "cardan: FILE:LINE: what", gives no output row, and processing goes on
 * with the next row (nothing else is lost); the exit status is then 1.
 * Exit status: 0 all rows good, 1 a bad row, an unreadable input or a write
 * error, 2 a usage error.
 */
#include "cardan.h"
#include "cardan_fixed.h"
#include "cardan_fixed_host.h"
#include "cli_rows.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>

#ifndef CARDAN_VERSION
#define CARDAN_VERSION "0.1.0"
#endif

/* pi to more digits than any long double holds. */
#define CLI_PI_L 3.141592653589793238462643383279502884L

/* Most numbers in one row (joint with two matrices). */
#define CLI_MAX_FIELDS 18

typedef enum { CMD_ANGLES, CMD_MATRIX, CMD_JOINT } cli_cmd;

/* Options of one run. */
typedef struct {
    cli_cmd cmd;
    const char *cmd_name;
    cardan_seq seq;
    int have_seq;
    int alt;
    int track;
    int use_float;
    int deg;
    int quat;
    int fixed;
    int q14;
    const char *file; /* NULL or "-": standard input */
} cli_opts;

/* State carried across rows. */
typedef struct {
    cardan_tracker tr;
    cardan_tracker_f tr_f;
    cardan_tracker_q tr_q;
    unsigned long long tracked; /* rows fed to the tracker so far */
} cli_state;

/* One output row of angles (radians). */
typedef struct {
    double phi;
    double theta;
    double psi;
    cardan_lock lock;
} cli_out;

static void usage(FILE *f)
{
    fputs("usage: cardan angles --seq SEQ [--alt] [--track] [--float | --fixed [--q14]] [--deg]\n"
          "                     [--quat] [FILE]\n"
          "       cardan matrix --seq SEQ [--deg] [--float] [FILE]\n"
          "       cardan joint  --seq SEQ [--quat] [--alt] [--track] [--float | --fixed [--q14]]\n"
          "                     [--deg] [FILE]\n"
          "       cardan --help | --version\n"
          "\n"
          "Reads rows of numbers separated by commas and/or white space from FILE or\n"
          "standard input (FILE '-'); blank lines and lines starting with '#' are skipped.\n"
          "Writes one row per input row, numbers as %.17g, comma separated.\n"
          "\n"
          "  angles  input t11 t12 t13 t21 ... t33 (rotation matrix T_B/A, row-major),\n"
          "          or with --quat w x y z (Hamilton, scalar first, B relative to A);\n"
          "          output phi,theta,psi,lock\n"
          "  matrix  input phi theta psi; output t11,...,t33\n"
          "  joint   input proximal then distal matrix (18 numbers, both relative to the\n"
          "          global frame), or with --quat proximal w x y z then distal w x y z;\n"
          "          output the angles of distal relative to proximal, as angles\n"
          "\n"
          "  --seq SEQ  XYZ XZY YXZ YZX ZXY ZYX XYX XZX YXY YZY ZXZ ZYZ (also --seq=SEQ)\n"
          "  --alt      the other solution set; with --track: start on the other set\n"
          "  --track    follow the rows as a time series: nearest solution set, unwrapped\n"
          "             angles, at the lock the previous psi is kept\n"
          "  --float    compute in single precision\n"
          "  --fixed    compute in fixed point (cardan_fixed.h): input to Q30 (range [-2, 2)),\n"
          "             angles from BAM32 back to radians\n"
          "  --q14      with --fixed --quat: quaternions to Q14 (1.0 = 2^14) instead of Q30\n"
          "  --deg      angles in degrees (output of angles/joint, input of matrix)\n"
          "  --quat     quaternion input\n"
          "\n"
          "lock is 0, sum (only phi+psi is determined: gimbal lock) or diff (only phi-psi).\n"
          "A bad row is reported as 'cardan: FILE:LINE: ...' and skipped; the other rows\n"
          "are processed.  Exit status: 0 ok, 1 bad row or I/O error, 2 usage error.\n",
          f);
}

/* Prints a usage error and returns the exit status 2. */
static int usage_error(const char *what, const char *arg)
{
    if (arg != NULL) {
        fprintf(stderr, "cardan: %s '%s'\n", what, arg);
    } else {
        fprintf(stderr, "cardan: %s\n", what);
    }
    fputs("try 'cardan --help'\n", stderr);
    return 2;
}

/*
 * Parses argv into *o.  Returns -1 to go on, else the exit status (0 after
 * --help or --version, 2 on a usage error).
 */
static int parse_args(int argc, char **argv, cli_opts *o)
{
    memset(o, 0, sizeof *o);
    if (argc < 2) {
        return usage_error("missing command (angles, matrix or joint)", NULL);
    }
    const char *c = argv[1];
    if (strcmp(c, "--help") == 0 || strcmp(c, "-h") == 0) {
        usage(stdout);
        return 0;
    }
    if (strcmp(c, "--version") == 0) {
        printf("cardan %s\n", CARDAN_VERSION);
        return 0;
    }
    if (strcmp(c, "angles") == 0) {
        o->cmd = CMD_ANGLES;
    } else if (strcmp(c, "matrix") == 0) {
        o->cmd = CMD_MATRIX;
    } else if (strcmp(c, "joint") == 0) {
        o->cmd = CMD_JOINT;
    } else if (c[0] == '-') {
        return usage_error("unknown option", c);
    } else {
        return usage_error("unknown command", c);
    }
    o->cmd_name = c;
    int files_only = 0;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        if (files_only || a[0] != '-' || strcmp(a, "-") == 0) {
            if (o->file != NULL) {
                return usage_error("more than one input file:", a);
            }
            o->file = a;
            continue;
        }
        if (strcmp(a, "--") == 0) {
            files_only = 1;
        } else if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "--seq") == 0 || strncmp(a, "--seq=", 6) == 0) {
            const char *v = NULL;
            if (a[5] == '=') {
                v = a + 6;
            } else if (i + 1 < argc) {
                v = argv[++i];
            } else {
                return usage_error("option needs a value:", "--seq");
            }
            if (cardan_seq_parse(v, &o->seq) != CARDAN_OK) {
                return usage_error("unknown sequence (XYZ XZY YXZ YZX ZXY ZYX XYX XZX YXY YZY "
                                   "ZXZ ZYZ):",
                                   v);
            }
            o->have_seq = 1;
        } else if (strcmp(a, "--deg") == 0) {
            o->deg = 1;
        } else if (strcmp(a, "--float") == 0) {
            o->use_float = 1;
        } else if (strcmp(a, "--alt") == 0 && o->cmd != CMD_MATRIX) {
            o->alt = 1;
        } else if (strcmp(a, "--track") == 0 && o->cmd != CMD_MATRIX) {
            o->track = 1;
        } else if (strcmp(a, "--quat") == 0 && o->cmd != CMD_MATRIX) {
            o->quat = 1;
        } else if (strcmp(a, "--fixed") == 0 && o->cmd != CMD_MATRIX) {
            o->fixed = 1;
        } else if (strcmp(a, "--q14") == 0 && o->cmd != CMD_MATRIX) {
            o->q14 = 1;
        } else if (strcmp(a, "--alt") == 0 || strcmp(a, "--track") == 0 ||
                   strcmp(a, "--quat") == 0 || strcmp(a, "--fixed") == 0 ||
                   strcmp(a, "--q14") == 0) {
            fprintf(stderr, "cardan: option '%s' does not apply to '%s'\n", a, o->cmd_name);
            fputs("try 'cardan --help'\n", stderr);
            return 2;
        } else {
            return usage_error("unknown option", a);
        }
    }
    if (!o->have_seq) {
        return usage_error("missing --seq", NULL);
    }
    if (o->fixed && o->use_float) {
        return usage_error("--fixed and --float exclude each other", NULL);
    }
    if (o->q14 && !(o->fixed && o->quat)) {
        return usage_error("--q14 needs --fixed and --quat", NULL);
    }
    return -1;
}

/* Number of fields in an input row. */
static size_t row_fields(const cli_opts *o)
{
    switch (o->cmd) {
    case CMD_MATRIX:
        return 3;
    case CMD_JOINT:
        return o->quat ? 8 : 18;
    case CMD_ANGLES:
    default:
        return o->quat ? 4 : 9;
    }
}

/* Degrees to radians: reduced exactly to (-180, 180] first, converted in long double. */
static double rad_from_deg(double d)
{
    double r = fmod(d, 360.0);
    if (r > 180.0) {
        r -= 360.0;
    } else if (r <= -180.0) {
        r += 360.0;
    }
    return (double)((long double)r * CLI_PI_L / 180.0L);
}

static double deg_from_rad(double r)
{
    return (double)((long double)r * 180.0L / CLI_PI_L);
}

/* Prints a number as %.17g, -0 as 0. */
static void put_num(double v, const char *after)
{
    printf("%.17g%s", v + 0.0, after);
}

static const char *lock_name(cardan_lock lock)
{
    switch (lock) {
    case CARDAN_LOCK_SUM:
        return "sum";
    case CARDAN_LOCK_DIFF:
        return "diff";
    case CARDAN_LOCK_NONE:
    default:
        return "0";
    }
}

static void put_angles(const cli_opts *o, const cli_out *a)
{
    const double k[3] = {a->phi, a->theta, a->psi};
    for (int i = 0; i < 3; i++) {
        put_num(o->deg ? deg_from_rad(k[i]) : k[i], ",");
    }
    printf("%s\n", lock_name(a->lock));
}

/* Converts v[0..n) to float; on a value beyond FLT_MAX writes a message and returns -1. */
static int floats_from(const double *v, size_t n, float *f, char *msg, size_t msg_len)
{
    for (size_t i = 0; i < n; i++) {
        if (fabs(v[i]) > (double)FLT_MAX) {
            snprintf(msg, msg_len, "field %zu is out of range for float: %g", i + 1, v[i]);
            return -1;
        }
        f[i] = (float)v[i];
    }
    return 0;
}

/*
 * Converts v[0..n) to Q30 (q30) or, with q14, Q14 (q16); the range is
 * [-2, 2) for both (values within half an LSB below 2 saturate to the
 * largest code).  Beyond it writes a message and returns -1.
 */
static int fixed_from(const double *v, size_t n, int q14, int32_t *q30, int16_t *q16, char *msg,
                      size_t msg_len)
{
    for (size_t i = 0; i < n; i++) {
        if (!(v[i] >= -2.0 && v[i] < 2.0)) {
            snprintf(msg, msg_len, "field %zu is out of range for %s [-2, 2): %g", i + 1,
                     q14 ? "Q14" : "Q30", v[i]);
            return -1;
        }
        if (q14) {
            q16[i] = cardan_q14_from_double(v[i]);
        } else {
            q30[i] = cardan_q30_from_double(v[i]);
        }
    }
    return 0;
}

/* Message for a library error on row v (double values of the row as parsed). */
static void describe_status(const cli_opts *o, cardan_status st, const double *v, char *msg,
                            size_t msg_len)
{
    const char *which = "";
    if (o->cmd == CMD_JOINT) {
        /* The library does not say which segment is bad: ask it about each one. */
        int prox_bad;
        if (o->fixed) {
            int32_t t[9];
            if (o->quat) {
                int16_t q16[4];
                int32_t q32[4];
                for (int i = 0; i < 4; i++) {
                    q16[i] = cardan_q14_from_double(v[i]);
                    q32[i] = cardan_q30_from_double(v[i]);
                }
                prox_bad = (o->q14 ? cardan_matrix_from_quat_q14(q16, t)
                                   : cardan_matrix_from_quat_q30(q32, t)) != CARDAN_OK;
            } else {
                cardan_angles_q tmp;
                for (int i = 0; i < 9; i++) {
                    t[i] = cardan_q30_from_double(v[i]);
                }
                prox_bad = cardan_angles_from_matrix_q30(o->seq, t, &tmp, NULL) != CARDAN_OK;
            }
        } else if (o->use_float) {
            float f[9];
            for (int i = 0; i < 9; i++) {
                f[i] = (float)v[i]; /* range checked by floats_from before */
            }
            cardan_angles_f tmp;
            prox_bad = o->quat ? cardan_quat_normalize_f(f) != CARDAN_OK
                               : cardan_angles_from_matrix_f(o->seq, f, &tmp, NULL) != CARDAN_OK;
        } else {
            double q[4] = {v[0], v[1], v[2], v[3]};
            cardan_angles tmp;
            prox_bad = o->quat ? cardan_quat_normalize(q) != CARDAN_OK
                               : cardan_angles_from_matrix(o->seq, v, &tmp, NULL) != CARDAN_OK;
        }
        which = prox_bad ? "proximal " : "distal ";
    }
    switch (st) {
    case CARDAN_ERR_NOT_ROTATION:
        snprintf(msg, msg_len,
                 "%smatrix is not a rotation (orthonormality or det = +1 off by more than %g)",
                 which, CARDAN_ROT_TOL);
        break;
    case CARDAN_ERR_DEGENERATE:
        snprintf(msg, msg_len, "%squaternion is zero (or too small to normalise)", which);
        break;
    case CARDAN_ERR_NONFINITE:
        snprintf(msg, msg_len, "%sinput is not finite", which);
        break;
    default:
        snprintf(msg, msg_len, "unexpected library error %d", (int)st);
        break;
    }
}

/* Angles of a row in double: canonical set *c and other set *a. */
static cardan_status angles_double(const cli_opts *o, const double *v, cardan_angles *c,
                                   cardan_angles *a)
{
    if (o->cmd == CMD_JOINT) {
        return o->quat ? cardan_joint_angles_quat(o->seq, v, v + 4, c, a)
                       : cardan_joint_angles(o->seq, v, v + 9, c, a);
    }
    if (o->quat) {
        return cardan_angles_from_quat(o->seq, v, c, a);
    }
    return cardan_angles_from_matrix(o->seq, v, c, a);
}

/* Angles of a row in float. */
static cardan_status angles_float(const cli_opts *o, const float *v, cardan_angles_f *c,
                                  cardan_angles_f *a)
{
    if (o->cmd == CMD_JOINT) {
        return o->quat ? cardan_joint_angles_quat_f(o->seq, v, v + 4, c, a)
                       : cardan_joint_angles_f(o->seq, v, v + 9, c, a);
    }
    if (o->quat) {
        return cardan_angles_from_quat_f(o->seq, v, c, a);
    }
    return cardan_angles_from_matrix_f(o->seq, v, c, a);
}

/* Angles of a row in fixed point (Q30 or Q14 input, BAM32 output). */
static cardan_status angles_fixed(const cli_opts *o, const int32_t *q30, const int16_t *q16,
                                  cardan_angles_q *c, cardan_angles_q *a)
{
    if (o->cmd == CMD_JOINT) {
        if (!o->quat) {
            return cardan_joint_angles_q30(o->seq, q30, q30 + 9, c, a);
        }
        return o->q14 ? cardan_joint_angles_quat_q14(o->seq, q16, q16 + 4, c, a)
                      : cardan_joint_angles_quat_q30(o->seq, q30, q30 + 4, c, a);
    }
    if (o->quat) {
        int32_t t[9];
        const cardan_status st =
            o->q14 ? cardan_matrix_from_quat_q14(q16, t) : cardan_matrix_from_quat_q30(q30, t);
        return st != CARDAN_OK ? st : cardan_angles_from_matrix_q30(o->seq, t, c, a);
    }
    return cardan_angles_from_matrix_q30(o->seq, q30, c, a);
}

/* Fixed-point path of row_angles. */
static cardan_status row_fixed(const cli_opts *o, cli_state *s, const double *v, cli_out *out,
                               char *msg, size_t msg_len, int *conv_failed)
{
    int32_t q30[CLI_MAX_FIELDS];
    int16_t q16[CLI_MAX_FIELDS];
    if (fixed_from(v, row_fields(o), o->q14, q30, q16, msg, msg_len) != 0) {
        *conv_failed = 1;
        return CARDAN_ERR_ARG;
    }
    cardan_angles_q c;
    cardan_angles_q a;
    const cardan_status st = angles_fixed(o, q30, q16, &c, &a);
    if (st != CARDAN_OK) {
        return st;
    }
    if (o->track) {
        cardan_angles_q64 r;
        const cardan_status ts =
            cardan_tracker_update_angles_q(&s->tr_q, (o->alt && s->tracked == 0) ? &a : &c, &r);
        s->tracked++;
        if (ts == CARDAN_OK) {
            out->phi = cardan_bam64_to_rad(r.phi);
            out->theta = cardan_bam64_to_rad(r.theta);
            out->psi = cardan_bam64_to_rad(r.psi);
            out->lock = r.lock;
        }
        return ts;
    }
    const cardan_angles_q *r = o->alt ? &a : &c;
    out->phi = cardan_bam_to_rad(r->phi);
    out->theta = cardan_bam_to_rad(r->theta);
    out->psi = cardan_bam_to_rad(r->psi);
    out->lock = r->lock;
    return CARDAN_OK;
}

/*
 * angles and joint: one row.  With --track the canonical set goes to the
 * tracker (which picks the nearest set itself); with --alt the first tracked
 * row feeds the other set instead, so the series starts on that branch.
 */
static int row_angles(const cli_opts *o, cli_state *s, const double *v, cli_out *out, char *msg,
                      size_t msg_len)
{
    const size_t n = row_fields(o);
    cardan_status st;
    if (o->fixed) {
        int conv_failed = 0;
        st = row_fixed(o, s, v, out, msg, msg_len, &conv_failed);
        if (conv_failed) {
            return -1;
        }
    } else if (o->use_float) {
        float f[CLI_MAX_FIELDS];
        if (floats_from(v, n, f, msg, msg_len) != 0) {
            return -1;
        }
        cardan_angles_f c;
        cardan_angles_f a;
        cardan_angles_f r;
        st = angles_float(o, f, &c, &a);
        if (st == CARDAN_OK) {
            if (o->track) {
                st = cardan_tracker_update_angles_f(&s->tr_f, (o->alt && s->tracked == 0) ? &a : &c,
                                                    &r);
                s->tracked++;
            } else {
                r = o->alt ? a : c;
            }
        }
        if (st == CARDAN_OK) {
            out->phi = (double)r.phi;
            out->theta = (double)r.theta;
            out->psi = (double)r.psi;
            out->lock = r.lock;
        }
    } else {
        cardan_angles c;
        cardan_angles a;
        cardan_angles r;
        st = angles_double(o, v, &c, &a);
        if (st == CARDAN_OK) {
            if (o->track) {
                st =
                    cardan_tracker_update_angles(&s->tr, (o->alt && s->tracked == 0) ? &a : &c, &r);
                s->tracked++;
            } else {
                r = o->alt ? a : c;
            }
        }
        if (st == CARDAN_OK) {
            out->phi = r.phi;
            out->theta = r.theta;
            out->psi = r.psi;
            out->lock = r.lock;
        }
    }
    if (st != CARDAN_OK) {
        describe_status(o, st, v, msg, msg_len);
        return -1;
    }
    return 0;
}

/* matrix: one row of angles -> the 9 entries of T. */
static int row_matrix(const cli_opts *o, const double *v, double t[9], char *msg, size_t msg_len)
{
    double ang[3];
    for (int i = 0; i < 3; i++) {
        ang[i] = o->deg ? rad_from_deg(v[i]) : v[i];
    }
    cardan_status st;
    if (o->use_float) {
        float f[3];
        float tf[9];
        if (floats_from(ang, 3, f, msg, msg_len) != 0) {
            return -1;
        }
        st = cardan_matrix_from_angles_f(o->seq, f[0], f[1], f[2], tf);
        if (st == CARDAN_OK) {
            for (int i = 0; i < 9; i++) {
                t[i] = (double)tf[i];
            }
        }
    } else {
        st = cardan_matrix_from_angles(o->seq, ang[0], ang[1], ang[2], t);
    }
    if (st != CARDAN_OK) {
        describe_status(o, st, v, msg, msg_len);
        return -1;
    }
    return 0;
}

/* Processes one input (already opened); returns the exit status. */
static int run_stream(const cli_opts *o, FILE *fp, const char *name, int *write_errno)
{
    cli_state s;
    memset(&s, 0, sizeof s);
    (void)cardan_tracker_init(&s.tr, o->seq);
    (void)cardan_tracker_init_f(&s.tr_f, o->seq);
    (void)cardan_tracker_init_q(&s.tr_q, o->seq);
    const size_t nf = row_fields(o);
    char *line = NULL;
    size_t cap = 0;
    unsigned long long lineno = 0;
    int bad = 0;
    int read_errno = 0;
    for (;;) {
        errno = 0;
        const ssize_t len = getline(&line, &cap, fp);
        if (len < 0) {
            read_errno = errno;
            break;
        }
        lineno++;
        double v[CLI_MAX_FIELDS];
        cli_row_error err;
        char msg[256];
        const cli_row_status rs = cli_row_parse(line, (size_t)len, v, nf, &err);
        if (rs == CLI_ROW_SKIP) {
            continue;
        }
        int ok = 0;
        if (rs != CLI_ROW_OK) {
            cli_row_describe(rs, &err, nf, msg, sizeof msg);
        } else if (o->cmd == CMD_MATRIX) {
            double t[9];
            if (row_matrix(o, v, t, msg, sizeof msg) == 0) {
                for (int i = 0; i < 9; i++) {
                    put_num(t[i], i < 8 ? "," : "\n");
                }
                ok = 1;
            }
        } else {
            cli_out a;
            if (row_angles(o, &s, v, &a, msg, sizeof msg) == 0) {
                put_angles(o, &a);
                ok = 1;
            }
        }
        if (!ok) {
            fprintf(stderr, "cardan: %s:%llu: %s\n", name, lineno, msg);
            bad = 1;
        }
        if (ferror(stdout)) {
            *write_errno = errno;
            break; /* reported by main */
        }
    }
    free(line);
    int rc = bad ? 1 : 0;
    if (ferror(fp) || (!feof(fp) && !ferror(stdout))) {
        fprintf(stderr, "cardan: %s: read error: %s\n", name,
                strerror(read_errno != 0 ? read_errno : EIO));
        rc = 1;
    }
    return rc;
}

int main(int argc, char **argv)
{
    cli_opts o;
    const int prc = parse_args(argc, argv, &o);
    if (prc >= 0) {
        if (fflush(stdout) != 0) {
            fprintf(stderr, "cardan: write error: %s\n", strerror(errno));
            return 1;
        }
        return prc;
    }
    FILE *fp = stdin;
    const char *name = "<stdin>";
    if (o.file != NULL && strcmp(o.file, "-") != 0) {
        fp = fopen(o.file, "r");
        if (fp == NULL) {
            fprintf(stderr, "cardan: cannot open '%s': %s\n", o.file, strerror(errno));
            return 1;
        }
        name = o.file;
    }
    int write_errno = 0;
    int rc = run_stream(&o, fp, name, &write_errno);
    if (fp != stdin) {
        fclose(fp);
    }
    errno = 0;
    if (fflush(stdout) != 0 || ferror(stdout)) {
        const int e = write_errno != 0 ? write_errno : errno;
        fprintf(stderr, "cardan: write error: %s\n", strerror(e != 0 ? e : EIO));
        rc = 1;
    }
    return rc;
}
