/* SPDX-License-Identifier: MIT */
/**
 * @file bench_floor.h
 * @brief make bench-target: a stripped float ZYX extraction, the floor for the M4F count.
 */
#ifndef HOST_TESTS_TARGET_BENCH_FLOOR_H
#define HOST_TESTS_TARGET_BENCH_FLOOR_H

#include <stdint.h>

/**
 * ZYX angles of q = (w, x, y, z) (any length with |q|^2 in [2^-40, 2^40]):
 * out = {phi, theta, psi, combination} in rad, *lock as cardan_lock; 0, or
 * -1 (|q|^2 out of range, nothing written).  Not the library: no argument
 * or finiteness checks, one sequence, no other set, FMA allowed.
 */
int bench_floor_zyx(const float q[4], float out[4], uint8_t *lock);

#endif
