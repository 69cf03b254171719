/* SPDX-License-Identifier: MIT */
/**
 * @file target_compare.c
 * @brief Compares the dump of target_cardan run on a target CPU with the host's run.
 *
 * Usage: target_compare HOST_DUMP TARGET_DUMP LABEL [BOUND]
 * - "Q" lines (fixed point): the target must print exactly the host's lines,
 *   same count, same order, byte for byte (bit-identical results).
 * - "F" lines (float), when the target dump has any: same count, same
 *   tokens except the "a:"/"f:" ones (IEEE single bit patterns in hex),
 *   whose values must agree within BOUND (default 2^-20 = 9.5e-7, four ulp
 *   of pi); "a:" tokens (canonical angles in (-pi, pi]) are compared modulo
 *   2 pi, so that +pi and -pi + tiny count as neighbours; "f:" tokens beyond
 *   [-4, 4] (unwrapped tracker angles reach 6 pi) within BOUND |value| / 4,
 *   four ulp of the value.  The largest difference (so scaled) per line tag
 *   is printed as a figure.
 * Other lines (checks, closing line) are not compared.  Ends with the line
 * "N passed, N failed, N skipped" and exits 1 on any failure.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "compare_result.h"

#define MAX_LINE 1024
#define MAX_TOK  48
#define MAX_TAGS 32

typedef struct {
    char **lines;
    size_t n;
    size_t cap;
} line_list;

typedef struct {
    char q[MAX_TAGS][24];
    double max_diff[MAX_TAGS];
    long lines[MAX_TAGS];
    long identical[MAX_TAGS];
    int n;
} tag_stats;

static int push(line_list *l, const char *s)
{
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 4096;
        char **p = realloc(l->lines, cap * sizeof *p);
        if (p == NULL) {
            return -1;
        }
        l->lines = p;
        l->cap = cap;
    }
    size_t len = strlen(s);
    char *c = malloc(len + 1);
    if (c == NULL) {
        return -1;
    }
    memcpy(c, s, len + 1);
    l->lines[l->n++] = c;
    return 0;
}

static void free_lines(line_list *l)
{
    for (size_t i = 0; i < l->n; i++) {
        free(l->lines[i]);
    }
    free(l->lines);
    l->lines = NULL;
    l->n = 0;
    l->cap = 0;
}

static void free_all(line_list *hq, line_list *hf, line_list *tq, line_list *tf)
{
    free_lines(hq);
    free_lines(hf);
    free_lines(tq);
    free_lines(tf);
}

/* Reads the lines starting with "Q " into q and "F " into f. */
static int read_dump(const char *path, line_list *q, line_list *f)
{
    FILE *fp = fopen(path, "r");
    if (fp == NULL) {
        printf("cannot open %s\n", path);
        return -1;
    }
    char buf[MAX_LINE];
    int rc = 0;
    while (rc == 0 && fgets(buf, sizeof buf, fp) != NULL) {
        buf[strcspn(buf, "\r\n")] = '\0';
        if (strncmp(buf, "Q ", 2) == 0) {
            rc = push(q, buf);
        } else if (strncmp(buf, "F ", 2) == 0) {
            rc = push(f, buf);
        }
    }
    fclose(fp);
    return rc;
}

static int split(char *s, char **tok)
{
    int n = 0;
    for (char *p = strtok(s, " "); p != NULL && n < MAX_TOK; p = strtok(NULL, " ")) {
        tok[n++] = p;
    }
    return n;
}

static double bits_to_double(const char *hex)
{
    uint32_t u = (uint32_t)strtoul(hex, NULL, 16);
    float f;
    memcpy(&f, &u, sizeof f);
    return (double)f;
}

static int tag_index(tag_stats *st, const char *tag)
{
    for (int i = 0; i < st->n; i++) {
        if (strcmp(st->q[i], tag) == 0) {
            return i;
        }
    }
    if (st->n == MAX_TAGS) {
        return MAX_TAGS - 1;
    }
    snprintf(st->q[st->n], sizeof st->q[0], "%s", tag);
    st->max_diff[st->n] = 0.0;
    st->lines[st->n] = 0;
    st->identical[st->n] = 0;
    return st->n++;
}

/*
 * Compares one pair of F lines: returns -1 on a structural mismatch (token
 * count, integer token, NaN against a number), else the largest value
 * difference (0 when all equal).
 */
static double compare_f(const char *hl, const char *tl, char *tag, size_t tag_size)
{
    char hb[MAX_LINE];
    char tb[MAX_LINE];
    char *ht[MAX_TOK];
    char *tt[MAX_TOK];
    snprintf(hb, sizeof hb, "%s", hl);
    snprintf(tb, sizeof tb, "%s", tl);
    const int hn = split(hb, ht);
    const int tn = split(tb, tt);
    snprintf(tag, tag_size, "%s", hn > 1 ? ht[1] : "?");
    if (hn != tn) {
        return -1.0;
    }
    double worst = 0.0;
    for (int i = 0; i < hn; i++) {
        const int is_a = strncmp(ht[i], "a:", 2) == 0;
        const int is_f = strncmp(ht[i], "f:", 2) == 0;
        if (!is_a && !is_f) {
            if (strcmp(ht[i], tt[i]) != 0) {
                return -1.0;
            }
            continue;
        }
        if (strncmp(ht[i], tt[i], 2) != 0) {
            return -1.0;
        }
        const double h = bits_to_double(ht[i] + 2);
        const double t = bits_to_double(tt[i] + 2);
        if (isnan(h) || isnan(t)) {
            if (!(isnan(h) && isnan(t))) {
                return -1.0;
            }
            continue;
        }
        double d = fabs(h - t);
        if (is_a) {
            const double two_pi = 6.283185307179586;
            d = fmin(d, fabs(d - two_pi));
        } else {
            /* unwrapped or other values beyond [-4, 4]: the bound scales with
             * the value (four ulp of it, as 2^-20 is four ulp of pi) */
            d /= fmax(1.0, fabs(h) / 4.0);
        }
        worst = fmax(worst, d);
    }
    return worst;
}

int main(int argc, char **argv)
{
    if (argc < 4) {
        fprintf(stderr, "usage: %s HOST_DUMP TARGET_DUMP LABEL [BOUND]\n", argv[0]);
        return 2;
    }
    const char *label = argv[3];
    const double bound = argc > 4 ? strtod(argv[4], NULL) : 0x1p-20;
    line_list hq = {0}, hf = {0}, tq = {0}, tf = {0};
    if (read_dump(argv[1], &hq, &hf) != 0 || read_dump(argv[2], &tq, &tf) != 0) {
        printf("0 passed, 1 failed, 0 skipped\n");
        free_all(&hq, &hf, &tq, &tf);
        return 1;
    }

    /* fixed point: bit-identical */
    size_t first_bad = 0;
    int q_ok = hq.n > 0 && hq.n == tq.n;
    for (size_t i = 0; q_ok && i < hq.n; i++) {
        if (strcmp(hq.lines[i], tq.lines[i]) != 0) {
            q_ok = 0;
            first_bad = i;
        }
    }
    if (!q_ok && hq.n > 0 && first_bad < hq.n) {
        printf("  first difference at Q line %zu:\n    host:   %s\n    target: %s\n", first_bad,
               hq.lines[first_bad], first_bad < tq.n ? tq.lines[first_bad] : "(missing)");
    }
    printf("  figure %s fixed lines: host %zu, target %zu\n", label, hq.n, tq.n);
    compare_result(q_ok, label, "fixed_bit_identical");

    /* float: within the bound */
    if (tf.n > 0) {
        tag_stats st;
        st.n = 0;
        int f_ok = tf.n == hf.n;
        double worst = 0.0;
        long n_identical = 0;
        for (size_t i = 0; i < hf.n && i < tf.n; i++) {
            char tag[24];
            const double d = compare_f(hf.lines[i], tf.lines[i], tag, sizeof tag);
            const int k = tag_index(&st, tag);
            st.lines[k]++;
            if (d < 0.0 || d > bound) {
                if (f_ok) {
                    printf("  first float mismatch (%s):\n    host:   %s\n    target: %s\n",
                           d < 0.0 ? "structure" : "beyond bound", hf.lines[i], tf.lines[i]);
                }
                f_ok = 0;
            }
            if (d == 0.0) {
                st.identical[k]++;
                n_identical++;
            } else if (d > 0.0) {
                st.max_diff[k] = fmax(st.max_diff[k], d);
                worst = fmax(worst, d);
            }
        }
        for (int k = 0; k < st.n; k++) {
            printf("  figure %s float %-9s lines %5ld bit-identical %5ld max |diff| %.3g\n", label,
                   st.q[k], st.lines[k], st.identical[k], st.max_diff[k]);
        }
        printf("  figure %s float: %zu lines, %ld bit-identical, max |diff| %.3g (bound %.3g)\n",
               label, hf.n, n_identical, worst, bound);
        compare_result(f_ok, label, "float_within_bound");
    }
    free_all(&hq, &hf, &tq, &tf);
    return compare_finish();
}
