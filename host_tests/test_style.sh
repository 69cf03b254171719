#!/usr/bin/env bash
# The tree is clang-format clean (.clang-format), cppcheck clean and clang-tidy clean (.clang-tidy).
set -u
pass=0
fail=0
skip=0
for t in format-check lint tidy; do
    tool=clang-format
    [ "$t" = lint ] && tool=cppcheck
    [ "$t" = tidy ] && tool=clang-tidy
    if ! command -v "$tool" >/dev/null 2>&1; then
        skip=$((skip + 1))
        echo "SKIP $t: $tool not installed"
        continue
    fi
    if out=$(make -s --no-print-directory "$t" </dev/null 2>&1); then
        pass=$((pass + 1))
        echo "ok   $t"
        # a part that could not be checked here says SKIP (e.g. a backend whose headers are absent)
        while IFS= read -r line; do
            skip=$((skip + 1))
            echo "$line"
        done < <(printf '%s\n' "$out" | grep '^SKIP ')
    else
        fail=$((fail + 1))
        echo "FAIL $t"
        echo "$out" | head -40
    fi
done
echo "$pass passed, $fail failed, $skip skipped"
[ "$fail" -eq 0 ]
