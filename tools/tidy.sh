#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# @file tidy.sh
# @brief make tidy: clang-tidy (.clang-tidy, host_tests/.clang-tidy) on the given C files.
#
# Usage: tools/tidy.sh FILE.c...   (JOBS=n parallel runs, default the number of CPUs)
# Each file gets the flags it is built with where they matter: the AVX2
# objects -mavx2, the dispatching objects their defines, and the Cortex-M
# code (firmware/target, firmware/mcu, the QEMU probes) the M4F target with
# newlib's headers. Exit status 1 when any file has a finding.
set -u
if [ "${1:-}" = "--one" ]; then
    f=$2
    extra=()
    case $f in
    *_avx2.c) extra=(-mavx2) ;;
    cardan/cardan_double.c) extra=(-DCARDAN_AVX2_DISPATCH) ;;
    cardan/cardan_float.c) extra=(-DCARDAN_AVX2_MATRICES) ;;
    cardan/cardan_fixed.c) extra=(-DCARDAN_FIXED_AVX2) ;;
    firmware/target/* | firmware/mcu/* | host_tests/target/target_count_probe.c | \
        host_tests/target/target_exit_probe.c)
        extra=(--target=arm-none-eabi -mcpu=cortex-m4 -mthumb -mfloat-abi=hard
            -mfpu=fpv4-sp-d16 -isystem /usr/lib/arm-none-eabi/include) ;;
    esac
    out=$(clang-tidy --quiet "$f" -- -std=c11 -D_DEFAULT_SOURCE "${extra[@]}" -Icardan \
        -Ihal/include -Ihal -Ihal/mock -Ihal/linux -Ihal/mcu -Ifirmware -Ifirmware/mcu \
        -Ifirmware/target -Itools -Ihost_tests 2>&1)
    rc=$?
    if [ $rc -ne 0 ] || printf '%s\n' "$out" | grep -q 'warning:\|error:'; then
        printf '%s\n' "$out" | grep -v '^[0-9]* warnings\? generated\.$'
        exit 1
    fi
    exit 0
fi
if ! command -v clang-tidy >/dev/null 2>&1; then
    echo "tidy: clang-tidy not installed (package clang-tidy)" >&2
    exit 2
fi
jobs=${JOBS:-$(nproc 2>/dev/null || echo 2)}
printf '%s\n' "$@" | xargs -P "$jobs" -n 1 "$0" --one
