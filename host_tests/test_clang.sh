#!/usr/bin/env bash
# The library, the tools and the angle tests built with Clang (the same
# -Werror warnings as with GCC), and the tests of the vector lanes (the
# many-matrix entries against the single calls, bit for bit) run from that
# build: Clang's code for the lanes must give the same bits as GCC's.  The
# same tests again under Clang's ASan and UBSan, which check some undefined
# behaviour that GCC's do not (arithmetic on a null pointer).
set -u
pass=0
fail=0
check() { if eval "$2"; then pass=$((pass + 1)); echo "ok   $1"; else fail=$((fail + 1)); echo "FAIL $1"; fi; }
if ! command -v clang >/dev/null 2>&1; then
    echo "SKIP clang build: clang not installed (package clang)"
    echo "0 passed, 0 failed, 1 skipped"
    exit 0
fi
b=${BUILD:-build}/clang
jobs=${JOBS:-$(nproc 2>/dev/null || echo 1)}
log=$(mktemp)
trap 'rm -f "$log"' EXIT
if make -s --no-print-directory -j"$jobs" BUILD="$b" CC=clang all "$b/tests/test_fixed" \
    "$b/tests/test_cardan" >"$log" 2>&1; then
    pass=$((pass + 1))
    echo "ok   clang builds the library, the tools and the angle tests"
    check "clang: test_fixed's many-matrix lanes" "'$b/tests/test_fixed' matrices_same"
    check "clang: test_cardan's many-matrix lanes" "'$b/tests/test_cardan' matrices_same"
else
    fail=$((fail + 1))
    echo "FAIL clang build"
    head -40 "$log"
fi
if make -s --no-print-directory -j"$jobs" BUILD="$b-san" CC=clang SAN=1 "$b-san/tests/test_fixed" \
    "$b-san/tests/test_cardan" >"$log" 2>&1; then
    check "clang ASan+UBSan: test_fixed's many-matrix lanes" "'$b-san/tests/test_fixed' matrices_same"
    check "clang ASan+UBSan: test_cardan's many-matrix lanes" "'$b-san/tests/test_cardan' matrices_same"
else
    fail=$((fail + 1))
    echo "FAIL clang sanitizer build"
    head -40 "$log"
fi
echo "$pass passed, $fail failed, 0 skipped"
[ "$fail" -eq 0 ]
