/* SPDX-License-Identifier: MIT */
/**
 * @file cardan_seq.c
 * @brief The 12 rotation sequences: table, names and parsing.
 */
#include <stddef.h>

#include "cardan_internal.h"

const cardan_seq_info cardan_seq_table[CARDAN_SEQ_COUNT] = CARDAN_SEQ_TABLE_INIT;

static int seq_valid(cardan_seq seq)
{
    return (unsigned)seq < (unsigned)CARDAN_SEQ_COUNT;
}

const char *cardan_seq_name(cardan_seq seq)
{
    return seq_valid(seq) ? cardan_seq_table[seq].name : NULL;
}

static char upper(char c)
{
    if (c >= 'a' && c <= 'z') {
        return (char)(c - 'a' + 'A');
    }
    return c;
}

cardan_status cardan_seq_parse(const char *name, cardan_seq *seq)
{
    if (name == NULL || seq == NULL) {
        return CARDAN_ERR_ARG;
    }
    for (int s = 0; s < (int)CARDAN_SEQ_COUNT; s++) {
        const char *n = cardan_seq_table[s].name;
        if (upper(name[0]) == n[0] && upper(name[1]) == n[1] && upper(name[2]) == n[2] &&
            name[3] == '\0' && name[0] != '\0' && name[1] != '\0') {
            *seq = (cardan_seq)s;
            return CARDAN_OK;
        }
    }
    return CARDAN_ERR_ARG;
}

int cardan_seq_is_euler(cardan_seq seq)
{
    return seq_valid(seq) ? cardan_seq_table[seq].euler : -1;
}

int cardan_seq_axis(cardan_seq seq, int n)
{
    if (!seq_valid(seq) || n < 0 || n > 2) {
        return -1;
    }
    const cardan_seq_info *s = &cardan_seq_table[seq];
    return (n == 2 && s->euler) ? s->p[0] : s->p[n];
}
