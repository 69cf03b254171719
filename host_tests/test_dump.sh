#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# @file test_dump.sh
# @brief End-to-end tests of cardan-dump: exact outputs for hand-made logs, bad input.
#
# Logs are built from frames encoded by firmware/canp.h (the helper dump-encode, from
# tools/dump_encode.c) plus hand-written bad lines.  The expected tables, CSV rows and joint
# angles are written by hand from the inputs: angles in 0.01 degree are printed exactly,
# quaternions are chosen exactly representable on the wire (0, 0.5, 1), and the joint of
# q_d = (0.5, 0.5, 0.5, 0.5) relative to the identity is the XYZ gimbal lock worked out in
# the comment at that case.  Binaries: $CARDAN_DUMP_BIN and $DUMP_ENCODE_BIN (set by
# tools/sim.mk), else build/.  Ends with "N passed, N failed, N skipped".
set -u

root=$(cd "$(dirname "$0")/.." && pwd)
dump=${CARDAN_DUMP_BIN:-$root/build/cardan-dump}
enc=${DUMP_ENCODE_BIN:-$root/build/tests/dump-encode}
# shellcheck source=host_tests/testlib.sh
. "$root/host_tests/testlib.sh"
# same NAME EXPECTED_FILE ACTUAL_FILE
same() {
    if diff -u "$2" "$3" >"$tmp/diff"; then
        t_ok "$1"
    else
        t_fail "$1" "output differs"
        head -n 30 "$tmp/diff"
    fi
}

if [ ! -x "$dump" ] || [ ! -x "$enc" ]; then
    t_fail setup "binaries missing: $dump $enc"
    echo "$pass passed, $fail failed, $skip skipped"
    exit 1
fi

# ---- A: two nodes, clean --------------------------------------------------
cat >"$tmp/a.txt" <<'EOF'
1000000 status0 1 0 2 0 0 0 100
1000000 angles 1 0 1000 -500 17990 0 0 0
1000000 quat 1 0 1 0 0 0 0
1000200 angles 2 0 0 9000 0 1 0 0
1000200 quat 2 0 0.5 0.5 0.5 0.5 0
1010000 angles 1 1 1100 -500 -17990 0 0 0
1010000 quat 1 1 1 0 0 0 0
1010200 angles 2 1 0 9000 0 1 0 0
1010200 quat 2 1 0.5 0.5 0.5 0.5 0
1020000 angles 1 2 1200 -500 -17980 0 0 0
1020000 quat 1 2 1 0 0 0 0
1020200 angles 2 2 0 9000 0 1 0 0
1020200 quat 2 2 0.5 0.5 0.5 0.5 0
EOF
"$enc" <"$tmp/a.txt" >"$tmp/a.log" || t_fail encode "dump-encode failed"
# psi 179.90 -> -179.90 -> -179.80 on the wire is 179.90, 180.10, 180.20 continuous.
cat >"$tmp/a.want" <<'EOF'
node 1  RUN XYZ segment float 100 Hz
  samples 3  rate 100.0 Hz  lost 0  corrupt 0 (crc 0, length 0, rtr 0, counter 0)  repeated 0  bad fields 0
  ANGLES phi   12.00  theta   -5.00  psi  180.20  lock -    alt 0 invalid 0  frames 3
  QUAT   w 1.0000  x 0.0000  y 0.0000  z 0.0000  frames 3
  STATUS frames 1  calib 0x00 0x00
node 2
  samples 3  rate 100.0 Hz  lost 0  corrupt 0 (crc 0, length 0, rtr 0, counter 0)  repeated 0  bad fields 0
  ANGLES phi    0.00  theta   90.00  psi    0.00  lock sum  alt 0 invalid 0  frames 3
  QUAT   w 0.5000  x 0.5000  y 0.5000  z 0.5000  frames 3
input: 13 lines, 13 frames, 0 bad lines, 0 unknown ids, 0 error frames
EOF
"$dump" "$tmp/a.log" >"$tmp/a.out" 2>&1
rc=$?
[ $rc -eq 0 ] || t_fail table_exit "exit $rc"
same table_two_nodes "$tmp/a.want" "$tmp/a.out"

# the same log from standard input, with CRLF line endings
sed 's/$/\r/' "$tmp/a.log" | "$dump" - >"$tmp/a2.out" 2>&1
same table_stdin_crlf "$tmp/a.want" "$tmp/a2.out"

# the same frames as CAN FD ("##0"): receivers accept both formats
sed 's/#/##0/' "$tmp/a.log" | "$dump" >"$tmp/a3.out" 2>&1
same table_fd_frames "$tmp/a.want" "$tmp/a3.out"

# ---- B: CSV, one row per sample ---------------------------------------------
cat >"$tmp/b.want" <<'EOF'
time_s,node,sample,phi_deg,theta_deg,psi_deg,lock,alt,invalid,qw,qx,qy,qz,quat_invalid,joint_phi_deg,joint_theta_deg,joint_psi_deg,joint_lock,joint_alt,joint_invalid
1.000000,1,0,10.00,-5.00,179.90,0,0,0,1.00000,0.00000,0.00000,0.00000,0,,,,,,
1.000200,2,0,0.00,90.00,0.00,1,0,0,0.50000,0.50000,0.50000,0.50000,0,,,,,,
1.010000,1,1,11.00,-5.00,180.10,0,0,0,1.00000,0.00000,0.00000,0.00000,0,,,,,,
1.010200,2,1,0.00,90.00,0.00,1,0,0,0.50000,0.50000,0.50000,0.50000,0,,,,,,
1.020000,1,2,12.00,-5.00,180.20,0,0,0,1.00000,0.00000,0.00000,0.00000,0,,,,,,
1.020200,2,2,0.00,90.00,0.00,1,0,0,0.50000,0.50000,0.50000,0.50000,0,,,,,,
EOF
# a node's row comes out when its next sample starts (the last ones at end of input, in node
# order), which here is time order
"$dump" --csv "$tmp/a.log" >"$tmp/b.out" 2>"$tmp/b.err"
same csv_rows "$tmp/b.want" "$tmp/b.out"
if grep -q '^input: 13 lines, 13 frames, 0 bad lines' "$tmp/b.err"; then
    t_ok csv_summary_on_stderr
else
    t_fail csv_summary_on_stderr "$(cat "$tmp/b.err")"
fi

# ---- B2: --rows, a row per sample (every 2nd), interleaved in closing order ----------
cat >"$tmp/r.want" <<'EOF'
node frame   seq    t(s)   phi(deg) theta(deg)   psi(deg)  lock
   1 ANGLES XYZ     1.000      10.00      -5.00     179.90  -
   2 ANGLES ?       1.000       0.00      90.00       0.00  sum
   1 ANGLES XYZ     1.020      12.00      -5.00     180.20  -
   2 ANGLES ?       1.020       0.00      90.00       0.00  sum
EOF
"$dump" --rows --every 2 "$tmp/a.log" 2>&1 | head -n 5 >"$tmp/r.out"
same rows_every_2 "$tmp/r.want" "$tmp/r.out"
# leading invalid samples are counted, later ones shown as invalid; JOINT rows win over ANGLES
cat >"$tmp/r2.txt" <<'EOF'
1000000 angles 4 0 0 0 0 0 0 1
1000000 joint 4 0 0 0 0 0 0 1
1010000 angles 4 1 100 0 0 0 0 0
1010000 joint 4 1 -4550 1 2 0 0 0
1020000 angles 4 2 0 0 0 0 0 1
1020000 joint 4 2 0 0 0 0 0 1
EOF
"$enc" <"$tmp/r2.txt" | "$dump" --rows 2>&1 | head -n 4 >"$tmp/r2.out"
cat >"$tmp/r2.want" <<'EOF'
node frame   seq    t(s)   phi(deg) theta(deg)   psi(deg)  lock
   4 JOINT  (1 invalid samples before the first valid one: sensor booting or still)
   4 JOINT  ?       1.010     -45.50       0.01       0.02  -
   4 JOINT  ?       1.020          -          -          -  invalid
EOF
same rows_leading_invalid "$tmp/r2.want" "$tmp/r2.out"

# ---- C: joint angles on the consumer side ----------------------------------
# q_p = identity, q_d = (1/2)(1, 1, 1, 1): R(q_d) maps x->y, y->z, z->x, so
# T = R^T = [0 1 0; 0 0 1; 1 0 0].  XYZ: t31 = sin(theta) = 1, theta = 90 (lock, SUM),
# phi + psi = atan2(t23, t22) = atan2(1, 0) = 90; without history psi = 0, phi = 90; with
# history the tracker keeps psi = 0.  Pairs: each node-2 sample (t + 200 us) with node 1's
# sample at t (nearer than t + 10 ms).
cat >"$tmp/c.want" <<'EOF'
joint 1 -> 2 (XYZ):   phi(deg) theta(deg)   psi(deg)  lock
  t =     1.000 s             90.00      90.00       0.00  sum
  t =     1.010 s             90.00      90.00       0.00  sum
  t =     1.020 s             90.00      90.00       0.00  sum
EOF
"$dump" --joint 1,2 "$tmp/a.log" 2>&1 | head -n 4 >"$tmp/c.out"
same joint_rows_lock "$tmp/c.want" "$tmp/c.out"
"$dump" --joint 1,2 --csv "$tmp/a.log" >"$tmp/c2.out" 2>"$tmp/c2.err"
cat >"$tmp/c2.want" <<'EOF'
time_s,prox,dist,phi_deg,theta_deg,psi_deg,lock,alt,dt_ms
1.000200,1,2,90.0000,90.0000,0.0000,1,0,0.200
1.010200,1,2,90.0000,90.0000,0.0000,1,0,0.200
1.020200,1,2,90.0000,90.0000,0.0000,1,0,0.200
EOF
same joint_csv "$tmp/c2.want" "$tmp/c2.out"
if grep -q '^joint 1 -> 2: 3 rows, 0 unpaired, 0 errors' "$tmp/c2.err"; then
    t_ok joint_summary
else
    t_fail joint_summary "$(cat "$tmp/c2.err")"
fi
# the other way round: node 1 relative to node 2 is the inverse, T^T = [0 0 1; 1 0 0; 0 1 0]:
# t31 = 0, theta = 0; phi = atan2(-t32, t33) = atan2(-1, 0) = -90; psi = atan2(-t21, t11) =
# atan2(-1, 0) = -90.  Node 1's samples come first: each pairs with node 2's nearer sample
# 200 us later; the last one pairs at end of input.
"$dump" --joint 2,1 --csv "$tmp/a.log" 2>/dev/null >"$tmp/c3.out"
cat >"$tmp/c3.want" <<'EOF'
time_s,prox,dist,phi_deg,theta_deg,psi_deg,lock,alt,dt_ms
1.000000,2,1,-90.0000,0.0000,-90.0000,0,0,-0.200
1.010000,2,1,-90.0000,0.0000,-90.0000,0,0,-0.200
1.020000,2,1,-90.0000,0.0000,-90.0000,0,0,-0.200
EOF
same joint_csv_inverse "$tmp/c3.want" "$tmp/c3.out"
# pairs further apart than --max-gap are not formed
"$dump" --joint 1,2 --csv --max-gap 1 "$tmp/a.log" 2>"$tmp/c4.err" >/dev/null
if grep -q '^joint 1 -> 2: 3 rows' "$tmp/c4.err"; then
    t_ok joint_max_gap_within
else
    t_fail joint_max_gap_within "$(cat "$tmp/c4.err")"
fi
awk '$2 == "angles" && $3 == 2 { $1 = $1 + 5000 } $2 == "quat" && $3 == 2 { $1 = $1 + 5000 } { print }' \
    "$tmp/a.txt" | "$enc" >"$tmp/c5.log"
"$dump" --joint 1,2 --csv --max-gap 4 "$tmp/c5.log" 2>"$tmp/c5.err" >/dev/null
if grep -q '^joint 1 -> 2: 0 rows, 3 unpaired, 0 errors' "$tmp/c5.err"; then
    t_ok joint_max_gap_beyond
else
    t_fail joint_max_gap_beyond "$(cat "$tmp/c5.err")"
fi

# ---- D: bad input: reported, counted, never a crash ------------------------
# node 1: samples 0, 1, 3 (sample 2 lost), sample 1's ANGLES repeated, a CRC error, an RTR
# and a short frame on 0x181, an unknown identifier, an extended one, an error frame, a
# garbage line, bad hex, and a last line cut in the middle (no newline).
cat >"$tmp/d.txt" <<'EOF'
1000000 angles 1 0 100 200 300 0 0 0
1010000 angles 1 1 110 200 300 0 0 0
1030000 angles 1 3 130 200 300 0 0 0
1040000 angles! 1 4 140 200 300 0 0 0
EOF
"$enc" <"$tmp/d.txt" >"$tmp/d0.log"
{
    sed -n 1,2p "$tmp/d0.log"
    sed -n 2p "$tmp/d0.log"
    sed -n 3,4p "$tmp/d0.log"
    echo "(1.050000) vcan0 181#R"
    echo "(1.051000) vcan0 181#0102"
    echo "(1.052000) vcan0 123#00"
    echo "(1.053000) vcan0 00000181#0000000000000000"
    echo "(1.054000) vcan0 20000004#0000080000000000"
    echo "this is not a log line"
    echo "(1.055000) vcan0 181#0G"
    printf '(1.060000) vcan0 181#01020'
} >"$tmp/d.log"
cat >"$tmp/d.want" <<'EOF'
node 1
  samples 4  rate 100.0 Hz  lost 1  corrupt 3 (crc 1, length 1, rtr 1, counter 0)  repeated 1  bad fields 0
  ANGLES phi    1.30  theta    2.00  psi    3.00  lock -    alt 0 invalid 0  frames 7
input: 13 lines, 10 frames, 3 bad lines (last line has no newline: truncated log?), 2 unknown ids, 1 error frames
EOF
"$dump" "$tmp/d.log" >"$tmp/d.out" 2>"$tmp/d.err"
rc=$?
same bad_input_counted "$tmp/d.want" "$tmp/d.out"
[ $rc -eq 0 ] && t_ok bad_input_exit_0 || t_fail bad_input_exit_0 "exit $rc"
cat >"$tmp/d.errwant" <<'EOF'
cardan-dump: line 11: bad timestamp
cardan-dump: line 12: bad data bytes
cardan-dump: line 13: bad data bytes (last line, no newline: truncated log?)
EOF
same bad_lines_reported "$tmp/d.errwant" "$tmp/d.err"
"$dump" --strict --quiet "$tmp/d.log" >/dev/null 2>&1
rc=$?
[ $rc -eq 3 ] && t_ok strict_exit_3 || t_fail strict_exit_3 "exit $rc"
"$dump" --strict --quiet "$tmp/a.log" >/dev/null 2>&1
rc=$?
[ $rc -eq 0 ] && t_ok strict_clean_exit_0 || t_fail strict_clean_exit_0 "exit $rc"

# empty input, a line longer than the line buffer, binary bytes
: | "$dump" >"$tmp/e.out" 2>&1
echo "input: 0 lines, 0 frames, 0 bad lines, 0 unknown ids, 0 error frames" >"$tmp/e.want"
same empty_input "$tmp/e.want" "$tmp/e.out"
{
    head -c 10000 /dev/zero | tr '\0' 'A'
    echo
    printf '\001\002\377\000\n'
    cat "$tmp/a.log"
} | "$dump" --quiet >/dev/null 2>"$tmp/f.err"
rc=$?
if [ $rc -eq 0 ] && grep -q '^input: 15 lines, 13 frames, 2 bad lines' "$tmp/f.err" &&
    grep -q 'line 1: longer than' "$tmp/f.err"; then
    t_ok long_and_binary_lines
else
    t_fail long_and_binary_lines "exit $rc: $(cat "$tmp/f.err")"
fi

# mutation fuzz: 300 logs, each the good log with a few characters replaced or cut; the
# program must exit 0 every time (no crash, no sanitizer report in the asan build)
crashes=0
for seed in $(seq 1 300); do
    awk -v seed="$seed" 'BEGIN { srand(seed); chars = "0123456789ABCDEF#().R xZ" }
        { line = $0
          if (rand() < 0.3) {
              p = int(rand() * length(line)) + 1
              c = substr(chars, int(rand() * length(chars)) + 1, 1)
              line = substr(line, 1, p - 1) c substr(line, p + 1)
          }
          if (rand() < 0.05) { line = substr(line, 1, int(rand() * length(line))) }
          print line }' "$tmp/a.log" >"$tmp/m.log"
    "$dump" --joint 1,2 --plot "$tmp/m.svg" "$tmp/m.log" >/dev/null 2>&1
    rc=$?
    if [ $rc -ne 0 ]; then
        crashes=$((crashes + 1))
        cp "$tmp/m.log" "$tmp/crash-$seed.log"
    fi
done
[ $crashes -eq 0 ] && t_ok mutation_fuzz_300 || t_fail mutation_fuzz_300 "$crashes runs failed"

# ---- E: plot -----------------------------------------------------------------
"$dump" --joint 1,2 --plot "$tmp/p.svg" "$tmp/a.log" >/dev/null 2>&1
rc=$?
if [ $rc -ne 0 ] || [ ! -s "$tmp/p.svg" ]; then
    t_fail plot_written "exit $rc"
else
    # three panels, three series (joint, node 1 ANGLES, node 2 ANGLES), one line per panel
    # and series, and lock marks: node 2's 3 samples and the joint's 3, in each panel
    panels=$(grep -c '^<g>' "$tmp/p.svg")
    lines=$(grep -c '^<polyline' "$tmp/p.svg")
    marks=$(grep -c 'stroke="red" stroke-width="2"/>$' "$tmp/p.svg")
    if [ "$panels" -eq 3 ] && [ "$lines" -eq 9 ] && [ "$marks" -eq 18 ] &&
        head -n 1 "$tmp/p.svg" | grep -q '^<?xml' && tail -n 1 "$tmp/p.svg" | grep -q '^</svg>$'; then
        t_ok plot_structure
    else
        t_fail plot_structure "panels $panels polylines $lines lock marks $marks"
    fi
    if command -v python3 >/dev/null 2>&1; then
        if python3 -c 'import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])' "$tmp/p.svg"; then
            t_ok plot_well_formed_xml
        else
            t_fail plot_well_formed_xml "XML parser rejects it"
        fi
    else
        t_skip plot_well_formed_xml "python3 not installed"
    fi
fi
"$dump" --plot "$tmp/q.svg" "$tmp/e.want" >/dev/null 2>&1
if grep -q 'no data' "$tmp/q.svg"; then t_ok plot_no_data; else t_fail plot_no_data "no note"; fi
# log timestamps (candump -l: seconds since 1970): the time labels count from a whole-second
# origin named in the axis title, one label per tick (at %g they would all be 1.7e+09)
awk '{ $1 = $1 + 1700000000000000; print }' OFMT='%.0f' CONVFMT='%.0f' "$tmp/a.txt" >"$tmp/abs.txt"
"$enc" <"$tmp/abs.txt" >"$tmp/abs.log" || t_fail encode_abs "dump-encode failed"
"$dump" --joint 1,2 --plot "$tmp/abs.svg" "$tmp/abs.log" >/dev/null 2>&1
ticks=$(grep -o 'stroke="#eeeeee"/><text[^>]*>[^<]*' "$tmp/abs.svg" | sed 's/.*>//')
nticks=$(printf '%s\n' "$ticks" | grep -c .)
ndistinct=$(printf '%s\n' "$ticks" | sort -u | grep -c .)
first=$(printf '%s\n' "$ticks" | head -n 5 | tr '\n' ' ')
if grep -q 'time (s) since 1700000001<' "$tmp/abs.svg" && [ "$nticks" -eq 15 ] &&
    [ "$ndistinct" -eq 5 ] && [ "$first" = "0 0.005 0.01 0.015 0.02 " ]; then
    t_ok plot_log_time_labels
else
    t_fail plot_log_time_labels "$nticks ticks, $ndistinct distinct labels, first panel: $first"
fi
"$dump" --plot /nonexistent/dir/p.svg "$tmp/a.log" >/dev/null 2>&1
rc=$?
[ $rc -eq 1 ] && t_ok plot_unwritable_exit_1 || t_fail plot_unwritable_exit_1 "exit $rc"

# ---- F: usage ----------------------------------------------------------------
for args in "--bogus" "--joint 1" "--joint 1,1" "--joint 0,2" "--joint 1,200" "--seq ABC" \
    "--every 0" "--max-gap x" "/nonexistent.log" "a.log b.log" "--can vcan9 a.log"; do
    # shellcheck disable=SC2086
    "$dump" $args </dev/null >/dev/null 2>&1
    rc=$?
    [ $rc -eq 1 ] && t_ok "usage_error [$args]" || t_fail "usage_error [$args]" "exit $rc"
done
"$dump" --help | grep -q '^usage: cardan-dump' && t_ok help || t_fail help "no usage text"

# ---- G: a failed write to standard output is an error (exit 1, reported) ------------
if [ -w /dev/full ]; then
    for args in "--rows" "--csv" "" "--joint 1,2 --csv" "--help"; do
        # shellcheck disable=SC2086
        "$dump" $args "$tmp/a.log" >/dev/full 2>"$tmp/err"
        rc=$?
        if [ $rc -eq 1 ] && grep -q '^cardan-dump: write error: No space left on device$' "$tmp/err"; then
            t_ok "stdout_write_error [$args]"
        else
            t_fail "stdout_write_error [$args]" "exit $rc: $(head -c 300 "$tmp/err")"
        fi
    done
    # --quiet writes nothing to standard output: nothing fails
    "$dump" --quiet "$tmp/a.log" >/dev/full 2>/dev/null
    rc=$?
    [ $rc -eq 0 ] && t_ok quiet_to_full_stdout_exit_0 || t_fail quiet_to_full_stdout_exit_0 "exit $rc"
else
    t_skip stdout_write_error "/dev/full not writable"
fi

echo "$pass passed, $fail failed, $skip skipped"
[ "$fail" -eq 0 ]
