#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# @file bench-target.sh
# @brief make bench-target: instructions per extraction on the emulated CPUs (TCG plugin counts).
#
# Usage: bench-target.sh PLUGIN_SO NM OUTDIR cpu:machine:elf...
# Runs each bench image (host_tests/target/bench_cardan.c) under QEMU with
# the instruction-count plugin between target_bench_begin and
# target_bench_end (addresses from nm), pairs the counts with the image's
# "window <variant> <seq>" labels in order, subtracts the empty calibration
# window and prints per CPU, variant and sequence
#   bench-target <cpu> <variant> <seq> instructions=<median>
# with the range over the inputs in a following "#" line.  Then, per CPU and
# variant, a second run profiles only that variant's windows and prints the
# functions taking the instructions (mean per extraction):
#   bench-target-profile <cpu> <variant> <function> <instructions>
# The counts are exact and identical on every run (no timing involved).
set -u
if [ $# -lt 4 ]; then
    echo "usage: $0 PLUGIN_SO NM OUTDIR cpu:machine:elf..." >&2
    exit 2
fi
plugin=$1
nm=$2
out=$3
shift 3
here=$(cd "$(dirname "$0")" && pwd)
runner="$here/run-qemu.sh"
qemu=${QEMU_ARM:-qemu-system-arm}
if ! command -v "$qemu" >/dev/null 2>&1; then
    echo "SKIP bench-target: $qemu not installed (package qemu-system-arm)"
    exit 0
fi
mkdir -p "$out"
status=0
for img in "$@"; do
    IFS=: read -r cpu machine elf <<<"$img"
    begin=$("$nm" "$elf" | awk '$3 == "target_bench_begin" {print "0x" $1}')
    end=$("$nm" "$elf" | awk '$3 == "target_bench_end" {print "0x" $1}')
    if [ -z "$begin" ] || [ -z "$end" ]; then
        echo "bench-target: markers not found in $elf"
        status=1
        continue
    fi
    counts="$out/$cpu.counts"
    labels="$out/$cpu.labels"
    if ! "$runner" "$machine" "$elf" "$plugin,begin=$begin,end=$end,out=$counts" >"$out/$cpu.out"; then
        echo "bench-target: $cpu run failed"
        status=1
        continue
    fi
    grep '^window ' "$out/$cpu.out" | awk '{print $2, $3}' >"$labels"
    grep '^# ' "$out/$cpu.out"
    if [ "$(wc -l <"$labels")" -ne "$(wc -l <"$counts")" ]; then
        echo "bench-target: $cpu: $(wc -l <"$labels") labels but $(wc -l <"$counts") counts"
        status=1
        continue
    fi
    # label count pairs, calibration subtracted; median and range per (variant, seq)
    paste -d' ' "$labels" <(awk '{print $2}' "$counts") | awk -v cpu="$cpu" '
        NR == 1 { calib = $3; next }
        { key = $1 " " $2; if (!(key in n)) order[++nk] = key; v[key, ++n[key]] = $3 - calib }
        END {
            print "# " cpu ": marker overhead " calib " instructions subtracted"
            for (k = 1; k <= nk; k++) {
                key = order[k]; m = n[key]
                for (i = 1; i <= m; i++) s[i] = v[key, i]
                for (i = 2; i <= m; i++) { x = s[i]; j = i - 1; while (j > 0 && s[j] > x) { s[j + 1] = s[j]; j-- } s[j + 1] = x }
                med = (m % 2) ? s[(m + 1) / 2] : (s[m / 2] + s[m / 2 + 1]) / 2
                split(key, kv, " ")
                printf "bench-target %s %s %s instructions=%d\n", cpu, kv[1], kv[2], med
                printf "#   %s %s %s: %d inputs, min %d, max %d\n", cpu, kv[1], kv[2], m, s[1], s[m]
            }
        }'
    # per-function breakdown: windows of each variant are contiguous
    "$nm" -n --defined-only "$elf" | awk '$2 ~ /^[tTwW]$/ {print $1, $3}' >"$out/$cpu.syms"
    for variant in $(awk 'NR > 1 {print $1}' "$labels" | uniq); do
        first=$(awk -v v="$variant" '$1 == v {print NR - 1; exit}' "$labels")
        last=$(awk -v v="$variant" '$1 == v {n = NR} END {print n}' "$labels")
        nwin=$((last - first))
        prof="$out/$cpu.$variant.prof"
        "$runner" "$machine" "$elf" \
            "$plugin,begin=$begin,end=$end,out=/dev/null,prof=$prof,from=$first,to=$last" \
            >/dev/null || continue
        awk -v cpu="$cpu" -v var="$variant" -v nwin="$nwin" '
            FNR == NR { a[++ns] = strtonum_hex($1); name[ns] = $2; next }
            {
                pc = strtonum_hex($1); lo = 1; hi = ns; f = "?"
                while (lo <= hi) { mid = int((lo + hi) / 2); if (a[mid] <= pc) { f = name[mid]; lo = mid + 1 } else hi = mid - 1 }
                tot[f] += $2
            }
            function strtonum_hex(h, i, c, x) {
                x = 0; h = tolower(h)
                for (i = 1; i <= length(h); i++) { c = index("0123456789abcdef", substr(h, i, 1)); x = x * 16 + c - 1 }
                return x
            }
            END { for (f in tot) printf "bench-target-profile %s %s %s %.1f\n", cpu, var, f, tot[f] / nwin }
        ' "$out/$cpu.syms" "$prof" | sort -k5,5 -g -r | head -n 8
    done
done
exit $status
