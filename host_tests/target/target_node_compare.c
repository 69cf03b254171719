/* SPDX-License-Identifier: MIT */
/**
 * @file target_node_compare.c
 * @brief Compares the frame dump of target_node run on a target CPU with the host's run.
 *
 * Usage: target_node_compare HOST_DUMP TARGET_DUMP LABEL
 * The frame lines of both dumps ("N ..." and "F ...", see host_tests/target/target_node.c)
 * must come in the same number and order.
 * - "N" lines (fixed-point phases, STATUS and ACK frames): byte for byte identical.
 * - "F" lines (ANGLES/QUAT/JOINT of the float phases): identical tokens except "h:" (the
 *   payload, which may differ when a decoded field does), "a:" (wire angle, 0.01 degree,
 *   compared modulo 36000) within A_BOUND = 1 LSB, and "q:" (decoded quaternion component
 *   times 1e6) within Q_BOUND = 62 (two Q15 wire LSB, 2 / 32768).
 * The first differing line is printed.  Figures: frames compared, identical lines, largest
 * angle and quaternion deviations.  Ends with "N passed, N failed, N skipped"; exit 1 on any
 * failure.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "compare_result.h"

#define MAX_LINE 512
#define MAX_TOK  40
#define A_BOUND  1L
#define Q_BOUND  62L

/* Next frame line ("N " or "F ") of f into buf; 0 at the end of the file. */
static int next_frame(FILE *f, char *buf, size_t n)
{
    while (fgets(buf, (int)n, f) != NULL) {
        if ((buf[0] == 'N' || buf[0] == 'F') && buf[1] == ' ') {
            buf[strcspn(buf, "\n")] = '\0';
            return 1;
        }
    }
    return 0;
}

static size_t split(char *s, char *tok[MAX_TOK])
{
    size_t n = 0;
    for (char *t = strtok(s, " "); t != NULL && n < MAX_TOK; t = strtok(NULL, " ")) {
        tok[n++] = t;
    }
    return n;
}

/* 0 when the F lines agree within the bounds; updates the largest deviations. */
static int float_line_ok(const char *a, const char *b, long *max_a, long *max_q)
{
    char ca[MAX_LINE], cb[MAX_LINE];
    char *ta[MAX_TOK], *tb[MAX_TOK];
    int bad = 0;
    const int la = snprintf(ca, sizeof ca, "%s", a);
    const int lb = snprintf(cb, sizeof cb, "%s", b);
    if (la < 0 || (size_t)la >= sizeof ca || lb < 0 || (size_t)lb >= sizeof cb) {
        return 1; /* cannot happen (both come from MAX_LINE buffers): a mismatch, not a pass */
    }
    const size_t na = split(ca, ta);
    const size_t nb = split(cb, tb);
    if (na != nb) {
        return 1;
    }
    for (size_t i = 0; i < na; i++) {
        if (strncmp(ta[i], "h:", 2) == 0 && strncmp(tb[i], "h:", 2) == 0) {
            continue;
        }
        const int is_a = strncmp(ta[i], "a:", 2) == 0 && strncmp(tb[i], "a:", 2) == 0;
        const int is_q = strncmp(ta[i], "q:", 2) == 0 && strncmp(tb[i], "q:", 2) == 0;
        if (is_a || is_q) {
            long d = labs(strtol(ta[i] + 2, NULL, 10) - strtol(tb[i] + 2, NULL, 10));
            if (is_a) {
                d %= 36000L;
                d = d > 18000L ? 36000L - d : d;
                *max_a = d > *max_a ? d : *max_a;
                bad |= d > A_BOUND;
            } else {
                *max_q = d > *max_q ? d : *max_q;
                bad |= d > Q_BOUND;
            }
        } else if (strcmp(ta[i], tb[i]) != 0) {
            bad = 1;
        }
    }
    return bad;
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: %s HOST_DUMP TARGET_DUMP LABEL\n", argv[0]);
        return 2;
    }
    const char *label = argv[3];
    FILE *fh = fopen(argv[1], "r");
    FILE *ft = fopen(argv[2], "r");
    if (fh == NULL || ft == NULL) {
        compare_result(0, label, "node_dumps_readable");
        return compare_finish();
    }
    char lh[MAX_LINE], lt[MAX_LINE];
    long n = 0, n_exact = 0, n_float = 0, identical = 0, float_identical = 0;
    long max_a = 0, max_q = 0, first_bad = 0;
    int exact_ok = 1, float_ok = 1, count_ok = 1;
    for (;;) {
        const int gh = next_frame(fh, lh, sizeof lh);
        const int gt = next_frame(ft, lt, sizeof lt);
        if (!gh || !gt) {
            if (gh != gt) {
                count_ok = 0;
                printf("  %s: %s ends first after %ld frames\n", label, gh ? "target" : "host", n);
            }
            break;
        }
        n++;
        const int same = strcmp(lh, lt) == 0;
        identical += same;
        int bad = 0;
        if (lh[0] == 'F' && lt[0] == 'F') {
            n_float++;
            float_identical += same;
            if (!same && float_line_ok(lh, lt, &max_a, &max_q) != 0) {
                bad = 1;
                float_ok = 0;
            }
        } else {
            n_exact++;
            if (!same) {
                bad = 1;
                exact_ok = 0;
            }
        }
        if (bad && first_bad == 0) {
            first_bad = n;
            printf("  %s: first difference at frame %ld\n    host:   %s\n    target: %s\n", label,
                   n, lh, lt);
        }
    }
    fclose(fh);
    fclose(ft);
    compare_result(count_ok && n > 0, label, "node_frame_count");
    compare_result(exact_ok, label, "node_frames_bit_identical");
    compare_result(float_ok, label, "node_float_frames_within_bound");
    printf("  figure %s node frames: %ld compared, %ld identical (%ld exact-compared, all "
           "required identical; %ld float data frames, %ld identical), max deviation %ld cdeg "
           "(bound %ld), quaternion %ld e-6 (bound %ld)\n",
           label, n, identical, n_exact, n_float, float_identical, max_a, A_BOUND, max_q, Q_BOUND);
    return compare_finish();
}
