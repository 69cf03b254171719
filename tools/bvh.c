/* SPDX-License-Identifier: MIT */
/**
 * @file bvh.c
 * @brief BVH reader (white-space tokens, any line endings) and forward kinematics.
 */
#include "bvh.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- tokens ---- */

typedef struct {
    const char *p;
    const char *end;
    long count; /* tokens read so far */
    const char *tok;
    size_t tok_len;
} bvh_lexer;

static int bvh_is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

/* Next token into lx->tok; 0 at the end of the text. */
static int bvh_next(bvh_lexer *lx)
{
    while (lx->p < lx->end && bvh_is_space(*lx->p)) {
        lx->p++;
    }
    if (lx->p >= lx->end) {
        lx->tok = NULL;
        lx->tok_len = 0;
        return 0;
    }
    lx->tok = lx->p;
    while (lx->p < lx->end && !bvh_is_space(*lx->p)) {
        lx->p++;
    }
    lx->tok_len = (size_t)(lx->p - lx->tok);
    lx->count++;
    return 1;
}

static int bvh_tok_is(const bvh_lexer *lx, const char *word)
{
    size_t n = strlen(word);
    return lx->tok != NULL && lx->tok_len == n && memcmp(lx->tok, word, n) == 0;
}

static void bvh_msg(char *err, size_t err_len, const char *fmt, ...)
{
    if (err == NULL || err_len == 0) {
        return;
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, err_len, fmt, ap);
    va_end(ap);
}

/* Describes the current token for a message (at most 32 bytes, non-printables as '?'). */
static const char *bvh_tok_text(const bvh_lexer *lx, char buf[40])
{
    if (lx->tok == NULL) {
        return "end of file";
    }
    size_t n = lx->tok_len < 32 ? lx->tok_len : 32;
    for (size_t i = 0; i < n; i++) {
        char c = lx->tok[i];
        if (c < 0x20 || c >= 0x7f) {
            c = '?';
        }
        buf[i] = c;
    }
    buf[n] = '\0';
    return buf;
}

/* Current token as a finite double; 0 on failure. */
static int bvh_tok_number(const bvh_lexer *lx, double *v)
{
    char buf[64];
    if (lx->tok == NULL || lx->tok_len == 0 || lx->tok_len >= sizeof buf) {
        return 0;
    }
    memcpy(buf, lx->tok, lx->tok_len);
    buf[lx->tok_len] = '\0';
    if (strlen(buf) != lx->tok_len) {
        return 0; /* NUL byte inside */
    }
    char *endp = NULL;
    errno = 0;
    double d = strtod(buf, &endp);
    if (endp != buf + lx->tok_len || errno == ERANGE || !isfinite(d)) {
        return 0;
    }
    *v = d;
    return 1;
}

static int bvh_expect_number(bvh_lexer *lx, double *v, const char *what, char *err, size_t err_len)
{
    char tb[40];
    if (!bvh_next(lx) || !bvh_tok_number(lx, v)) {
        bvh_msg(err, err_len, "token %ld: %s expected, found '%s'", lx->count, what,
                bvh_tok_text(lx, tb));
        return 0;
    }
    return 1;
}

static int bvh_channel_parse(const bvh_lexer *lx, bvh_channel *c)
{
    static const char *const names[] = {"Xposition", "Yposition", "Zposition",
                                        "Xrotation", "Yrotation", "Zrotation"};
    for (int i = 0; i < 6; i++) {
        if (bvh_tok_is(lx, names[i])) {
            *c = (bvh_channel)i;
            return 1;
        }
    }
    return 0;
}

/* ---- hierarchy ---- */

/* Parses the body of a joint block after its name: "{ OFFSET .. CHANNELS .. children }". */
static bvh_status bvh_parse_joint(bvh_lexer *lx, bvh_file *f, int parent, int depth, char *err,
                                  size_t err_len)
{
    char tb[40];
    if (depth > BVH_MAX_JOINTS) {
        bvh_msg(err, err_len, "token %ld: hierarchy nested too deeply", lx->count);
        return BVH_ERR_LIMIT;
    }
    if (f->njoints >= BVH_MAX_JOINTS) {
        bvh_msg(err, err_len, "token %ld: more than %d joints", lx->count, BVH_MAX_JOINTS);
        return BVH_ERR_LIMIT;
    }
    if (!bvh_next(lx)) {
        bvh_msg(err, err_len, "token %ld: joint name expected, found end of file", lx->count);
        return BVH_ERR_SYNTAX;
    }
    int j = f->njoints++;
    bvh_joint *jt = &f->joint[j];
    memset(jt, 0, sizeof *jt);
    if (lx->tok_len >= BVH_NAME_MAX) {
        bvh_msg(err, err_len, "token %ld: joint name longer than %d bytes", lx->count,
                BVH_NAME_MAX - 1);
        return BVH_ERR_LIMIT;
    }
    memcpy(jt->name, lx->tok, lx->tok_len);
    jt->name[lx->tok_len] = '\0';
    jt->parent = parent;
    jt->chan_offset = f->nchannels;
    if (!bvh_next(lx) || !bvh_tok_is(lx, "{")) {
        bvh_msg(err, err_len, "token %ld: '{' expected after joint %s, found '%s'", lx->count,
                jt->name, bvh_tok_text(lx, tb));
        return BVH_ERR_SYNTAX;
    }
    int have_offset = 0;
    int have_channels = 0;
    for (;;) {
        if (!bvh_next(lx)) {
            bvh_msg(err, err_len, "token %ld: end of file inside joint %s", lx->count, jt->name);
            return BVH_ERR_SYNTAX;
        }
        if (bvh_tok_is(lx, "}")) {
            break;
        }
        if (bvh_tok_is(lx, "OFFSET")) {
            for (int k = 0; k < 3; k++) {
                if (!bvh_expect_number(lx, &jt->offset[k], "OFFSET value", err, err_len)) {
                    return BVH_ERR_SYNTAX;
                }
            }
            have_offset = 1;
        } else if (bvh_tok_is(lx, "CHANNELS")) {
            double n = 0.0;
            if (have_channels || !bvh_expect_number(lx, &n, "channel count", err, err_len)) {
                if (have_channels) {
                    bvh_msg(err, err_len, "token %ld: second CHANNELS in joint %s", lx->count,
                            jt->name);
                }
                return BVH_ERR_SYNTAX;
            }
            if (n < 0.0 || n > BVH_MAX_CHANNELS || n != floor(n)) {
                bvh_msg(err, err_len, "token %ld: channel count of %s must be 0..%d", lx->count,
                        jt->name, BVH_MAX_CHANNELS);
                return BVH_ERR_LIMIT;
            }
            jt->nchan = (int)n;
            for (int k = 0; k < jt->nchan; k++) {
                if (!bvh_next(lx) || !bvh_channel_parse(lx, &jt->chan[k])) {
                    bvh_msg(err, err_len, "token %ld: channel name expected in %s, found '%s'",
                            lx->count, jt->name, bvh_tok_text(lx, tb));
                    return BVH_ERR_SYNTAX;
                }
                if (jt->chan[k] >= BVH_XROT) {
                    if (jt->nrot == 3) {
                        bvh_msg(err, err_len, "token %ld: more than 3 rotation channels in %s",
                                lx->count, jt->name);
                        return BVH_ERR_SYNTAX;
                    }
                    jt->rot_axis[jt->nrot] = (int)jt->chan[k] - (int)BVH_XROT;
                    jt->rot_index[jt->nrot] = k;
                    jt->nrot++;
                }
            }
            f->nchannels += jt->nchan;
            have_channels = 1;
        } else if (bvh_tok_is(lx, "JOINT")) {
            bvh_status st = bvh_parse_joint(lx, f, j, depth + 1, err, err_len);
            if (st != BVH_OK) {
                return st;
            }
        } else if (bvh_tok_is(lx, "End")) {
            /* End Site { OFFSET x y z } : not a joint */
            double dummy = 0.0;
            if (!bvh_next(lx) || !bvh_tok_is(lx, "Site") || !bvh_next(lx) || !bvh_tok_is(lx, "{") ||
                !bvh_next(lx) || !bvh_tok_is(lx, "OFFSET")) {
                bvh_msg(err, err_len, "token %ld: malformed End Site in %s at '%s'", lx->count,
                        jt->name, bvh_tok_text(lx, tb));
                return BVH_ERR_SYNTAX;
            }
            for (int k = 0; k < 3; k++) {
                if (!bvh_expect_number(lx, &dummy, "End Site OFFSET value", err, err_len)) {
                    return BVH_ERR_SYNTAX;
                }
            }
            if (!bvh_next(lx) || !bvh_tok_is(lx, "}")) {
                bvh_msg(err, err_len, "token %ld: '}' expected after End Site in %s, found '%s'",
                        lx->count, jt->name, bvh_tok_text(lx, tb));
                return BVH_ERR_SYNTAX;
            }
        } else {
            bvh_msg(err, err_len, "token %ld: unexpected '%s' in joint %s", lx->count,
                    bvh_tok_text(lx, tb), jt->name);
            return BVH_ERR_SYNTAX;
        }
    }
    if (!have_offset) {
        bvh_msg(err, err_len, "token %ld: joint %s has no OFFSET", lx->count, jt->name);
        return BVH_ERR_SYNTAX;
    }
    return BVH_OK;
}

bvh_status bvh_parse(const char *text, size_t len, bvh_file *out, char *err, size_t err_len)
{
    char tb[40];
    if (text == NULL || out == NULL) {
        bvh_msg(err, err_len, "NULL argument");
        return BVH_ERR_ARG;
    }
    memset(out, 0, sizeof *out);
    bvh_lexer lx = {text, text + len, 0, NULL, 0};
    bvh_status st = BVH_OK;
    if (!bvh_next(&lx) || !bvh_tok_is(&lx, "HIERARCHY")) {
        bvh_msg(err, err_len, "token %ld: HIERARCHY expected, found '%s'", lx.count,
                bvh_tok_text(&lx, tb));
        return BVH_ERR_SYNTAX;
    }
    for (;;) {
        if (!bvh_next(&lx)) {
            bvh_msg(err, err_len, "token %ld: MOTION expected, found end of file", lx.count);
            return BVH_ERR_SYNTAX;
        }
        if (bvh_tok_is(&lx, "MOTION")) {
            break;
        }
        if (!bvh_tok_is(&lx, "ROOT")) {
            bvh_msg(err, err_len, "token %ld: ROOT or MOTION expected, found '%s'", lx.count,
                    bvh_tok_text(&lx, tb));
            return BVH_ERR_SYNTAX;
        }
        st = bvh_parse_joint(&lx, out, -1, 0, err, err_len);
        if (st != BVH_OK) {
            return st;
        }
    }
    if (out->njoints == 0) {
        bvh_msg(err, err_len, "token %ld: no ROOT before MOTION", lx.count);
        return BVH_ERR_SYNTAX;
    }
    double frames = 0.0;
    if (!bvh_next(&lx) || !bvh_tok_is(&lx, "Frames:") ||
        !bvh_expect_number(&lx, &frames, "frame count", err, err_len)) {
        if (lx.tok != NULL && !bvh_tok_is(&lx, "Frames:")) {
            bvh_msg(err, err_len, "token %ld: 'Frames:' expected, found '%s'", lx.count,
                    bvh_tok_text(&lx, tb));
        }
        return BVH_ERR_SYNTAX;
    }
    if (frames < 0.0 || frames != floor(frames) || frames > 1e7) {
        bvh_msg(err, err_len, "token %ld: frame count must be a whole number 0..1e7", lx.count);
        return BVH_ERR_MOTION;
    }
    double ft = 0.0;
    if (!bvh_next(&lx) || !bvh_tok_is(&lx, "Frame") || !bvh_next(&lx) ||
        !bvh_tok_is(&lx, "Time:") || !bvh_expect_number(&lx, &ft, "frame time", err, err_len)) {
        if (lx.tok == NULL || (!bvh_tok_is(&lx, "Frame") && !bvh_tok_is(&lx, "Time:"))) {
            bvh_msg(err, err_len, "token %ld: 'Frame Time:' expected, found '%s'", lx.count,
                    bvh_tok_text(&lx, tb));
        }
        return BVH_ERR_SYNTAX;
    }
    if (!(ft > 0.0)) {
        bvh_msg(err, err_len, "token %ld: frame time must be positive", lx.count);
        return BVH_ERR_MOTION;
    }
    out->nframes = (long)frames;
    out->frame_time = ft;
    size_t nvals = (size_t)out->nframes * (size_t)out->nchannels;
    if (nvals > 0) {
        out->motion = malloc(nvals * sizeof(double));
        if (out->motion == NULL) {
            bvh_msg(err, err_len, "out of memory for %zu values", nvals);
            return BVH_ERR_LIMIT;
        }
    }
    for (size_t i = 0; i < nvals; i++) {
        if (!bvh_next(&lx) || !bvh_tok_number(&lx, &out->motion[i])) {
            bvh_msg(err, err_len, "frame %zu, channel %zu: number expected, found '%s'",
                    i / (size_t)out->nchannels, i % (size_t)out->nchannels, bvh_tok_text(&lx, tb));
            bvh_free(out);
            return BVH_ERR_MOTION;
        }
    }
    if (bvh_next(&lx)) {
        bvh_msg(err, err_len, "token %ld: data after the last of %ld frames: '%s'", lx.count,
                out->nframes, bvh_tok_text(&lx, tb));
        bvh_free(out);
        return BVH_ERR_MOTION;
    }
    return BVH_OK;
}

bvh_status bvh_load(const char *path, bvh_file *out, char *err, size_t err_len)
{
    if (path == NULL || out == NULL) {
        bvh_msg(err, err_len, "NULL argument");
        return BVH_ERR_ARG;
    }
    FILE *fp = fopen(path, "rb");
    if (fp == NULL) {
        bvh_msg(err, err_len, "%s: %s", path, strerror(errno));
        return BVH_ERR_IO;
    }
    size_t cap = 1 << 16;
    size_t len = 0;
    char *buf = malloc(cap);
    bvh_status st = BVH_OK;
    int failed = buf == NULL;
    while (!failed) {
        if (len == cap) {
            char *nb = realloc(buf, cap * 2);
            if (nb == NULL) {
                failed = 1;
                break;
            }
            buf = nb;
            cap *= 2;
        }
        size_t n = fread(buf + len, 1, cap - len, fp);
        len += n;
        if (n == 0) {
            break;
        }
    }
    if (failed || ferror(fp)) {
        bvh_msg(err, err_len, "%s: read error", path);
        st = BVH_ERR_IO;
    } else {
        st = bvh_parse(buf, len, out, err, err_len);
    }
    free(buf);
    fclose(fp);
    return st;
}

void bvh_free(bvh_file *f)
{
    if (f != NULL) {
        free(f->motion);
        f->motion = NULL;
    }
}

int bvh_find_joint(const bvh_file *f, const char *name)
{
    if (f == NULL || name == NULL) {
        return -1;
    }
    for (int j = 0; j < f->njoints; j++) {
        if (strcmp(f->joint[j].name, name) == 0) {
            return j;
        }
    }
    return -1;
}

bvh_status bvh_joint_angles(const bvh_file *f, int j, long frame, cardan_seq *seq, double angles[3])
{
    if (f == NULL || seq == NULL || angles == NULL || j < 0 || j >= f->njoints || frame < 0 ||
        frame >= f->nframes) {
        return BVH_ERR_ARG;
    }
    const bvh_joint *jt = &f->joint[j];
    if (jt->nrot != 3 || jt->rot_axis[1] == jt->rot_axis[0] || jt->rot_axis[2] == jt->rot_axis[1]) {
        return BVH_ERR_ARG;
    }
    char name[4] = {(char)('X' + jt->rot_axis[0]), (char)('X' + jt->rot_axis[1]),
                    (char)('X' + jt->rot_axis[2]), '\0'};
    if (cardan_seq_parse(name, seq) != CARDAN_OK) {
        return BVH_ERR_ARG;
    }
    const double *row = f->motion + (size_t)frame * (size_t)f->nchannels;
    const double deg = 3.14159265358979323846 / 180.0;
    for (int k = 0; k < 3; k++) {
        angles[k] = row[jt->chan_offset + jt->rot_index[k]] * deg;
    }
    return BVH_OK;
}

/* c = a * b (3x3 row-major). */
static void bvh_mul(const double a[9], const double b[9], double c[9])
{
    for (int r = 0; r < 3; r++) {
        for (int k = 0; k < 3; k++) {
            c[3 * r + k] = a[3 * r] * b[k] + a[3 * r + 1] * b[3 + k] + a[3 * r + 2] * b[6 + k];
        }
    }
}

/* Passive elementary rotation about axis (0 = X .. 2 = Z) by a radians (CONVENTIONS.md). */
static void bvh_elementary(int axis, double a, double r[9])
{
    double c = cos(a);
    double s = sin(a);
    int i = (axis + 1) % 3;
    int k = (axis + 2) % 3;
    memset(r, 0, 9 * sizeof(double));
    r[4 * axis] = 1.0;
    r[4 * i] = c;
    r[4 * k] = c;
    r[3 * i + k] = s;
    r[3 * k + i] = -s;
}

bvh_status bvh_global_matrices(const bvh_file *f, long frame, double *t)
{
    if (f == NULL || t == NULL || frame < 0 || frame >= f->nframes) {
        return BVH_ERR_ARG;
    }
    const double deg = 3.14159265358979323846 / 180.0;
    const double *row = f->motion + (size_t)frame * (size_t)f->nchannels;
    /* Parents precede their children in file order, so one pass suffices:
     * T_j/G = T_j/parent * T_parent/G, T_j/parent = R_n(a_n) ... R_1(a_1) (passive). */
    for (int j = 0; j < f->njoints; j++) {
        const bvh_joint *jt = &f->joint[j];
        double local[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        for (int k = 0; k < jt->nrot; k++) {
            double r[9];
            double tmp[9];
            bvh_elementary(jt->rot_axis[k], row[jt->chan_offset + jt->rot_index[k]] * deg, r);
            bvh_mul(r, local, tmp);
            memcpy(local, tmp, sizeof tmp);
        }
        if (jt->parent < 0) {
            memcpy(&t[9 * j], local, sizeof local);
        } else {
            bvh_mul(local, &t[9 * jt->parent], &t[9 * j]);
        }
    }
    return BVH_OK;
}
