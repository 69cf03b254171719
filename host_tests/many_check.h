/* SPDX-License-Identifier: MIT */
/**
 * @file many_check.h
 * @brief The check of a many-matrix entry against its single call (test_cardan.c, test_fixed.c).
 *
 * MANY_CHECK expands to a function that calls rng_next() (uint64_t, no
 * arguments), which the including file defines before it expands the macro.
 */
#ifndef HOST_TESTS_MANY_CHECK_H
#define HOST_TESTS_MANY_CHECK_H

#include <stddef.h>
#include <string.h>

enum { MANY_N = 4099 }; /* not a multiple of any lane count */

/* a and b (angle structs of any precision) alike member by member, bits of the angles */
#define SAME_ANGLES(a, b)                                                                          \
    (memcmp(&(a).phi, &(b).phi, sizeof(a).phi) == 0 &&                                             \
     memcmp(&(a).theta, &(b).theta, sizeof(a).theta) == 0 &&                                       \
     memcmp(&(a).psi, &(b).psi, sizeof(a).psi) == 0 &&                                             \
     memcmp(&(a).combo, &(b).combo, sizeof(a).combo) == 0 && (a).lock == (b).lock &&               \
     (a).alt == (b).alt)

/*
 * MANY_CHECK(name, R, ANGLES, ONE, MANY) defines long name(...): the
 * many-matrix entry MANY (entries of type R, angles ANGLES) against the
 * single call ONE on every matrix of tm (MANY_N of them): the whole set with
 * alt and st, then 300 windows (any start, 0..40 long) with or without alt
 * and st, each output prefilled so that untouched (failed) entries compare
 * too, and the entries just before and after a window untouched; the return
 * value is the first failed matrix's status.  Counts the mismatches.
 */
#define MANY_CHECK(name, R, ANGLES, ONE, MANY)                                                     \
    static long name(cardan_seq seq, const R *tm, ANGLES *o1, ANGLES *a1, ANGLES *o2, ANGLES *a2,  \
                     cardan_status *st, cardan_status *st2)                                        \
    {                                                                                              \
        long bad = 0;                                                                              \
        const size_t bytes = sizeof(ANGLES) * MANY_N;                                              \
        ANGLES pat;                                                                                \
        memset(&pat, 0x5A, sizeof pat);                                                            \
        memset(o1, 0x5A, bytes);                                                                   \
        memset(a1, 0x5A, bytes);                                                                   \
        memset(o2, 0x5A, bytes);                                                                   \
        memset(a2, 0x5A, bytes);                                                                   \
        cardan_status first = CARDAN_OK;                                                           \
        const cardan_status got = MANY(seq, MANY_N, tm, o2, a2, st);                               \
        for (size_t k = 0; k < MANY_N; k++) {                                                      \
            const cardan_status s1 = ONE(seq, tm + 9 * k, &o1[k], &a1[k]);                         \
            first = first == CARDAN_OK ? s1 : first;                                               \
            bad += st[k] != s1 || !SAME_ANGLES(o1[k], o2[k]) || !SAME_ANGLES(a1[k], a2[k]);        \
        }                                                                                          \
        bad += got != first;                                                                       \
        for (int w = 0; w < 300; w++) {                                                            \
            const size_t off = (size_t)(rng_next() % (MANY_N - 40));                               \
            const size_t len = (size_t)(rng_next() % 41);                                          \
            const int with_alt = (int)(rng_next() & 1u);                                           \
            const int with_st = (int)(rng_next() & 1u);                                            \
            memset(o2, 0x5A, bytes);                                                               \
            memset(a2, 0x5A, bytes);                                                               \
            cardan_status wfirst = CARDAN_OK;                                                      \
            for (size_t k = off; k < off + len; k++) {                                             \
                wfirst = wfirst == CARDAN_OK ? st[k] : wfirst;                                     \
                st2[k] = (cardan_status)99;                                                        \
            }                                                                                      \
            bad += MANY(seq, len, tm + 9 * off, o2 + off, with_alt ? a2 + off : NULL,              \
                        with_st ? st2 + off : NULL) != wfirst;                                     \
            for (size_t k = off; k < off + len; k++) {                                             \
                bad += !SAME_ANGLES(o1[k], o2[k]);                                                 \
                bad += with_alt && !SAME_ANGLES(a1[k], a2[k]);                                     \
                bad += st2[k] != (with_st ? st[k] : (cardan_status)99);                            \
            }                                                                                      \
            /* just before and just after the window: untouched */                                 \
            bad += off > 0 && (!SAME_ANGLES(o2[off - 1], pat) || !SAME_ANGLES(a2[off - 1], pat));  \
            bad += !SAME_ANGLES(o2[off + len], pat) || !SAME_ANGLES(a2[off + len], pat);           \
            bad += !with_alt && len > 0 && !SAME_ANGLES(a2[off], pat);                             \
        }                                                                                          \
        return bad;                                                                                \
    }

#endif
