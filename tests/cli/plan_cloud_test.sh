#!/usr/bin/env bash
# fmp plan --cloud: a point cloud file in, the robot's points removed, the chosen path out as CSV.
# The --db/--problem mode still plans a stored problem.
# Usage: plan_cloud_test.sh FMP SPEC
set -uo pipefail
FMP=$1
SPEC=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "plan_cloud_test: $*" >&2; exit 1; }

# A table top below and beside the arm, 40 x 40 points, as a numpy float32 [1600, 3] file
# (written with the standard library: the test needs no numpy).
python3 - "$dir/x.npy" <<'PY' || fail "cannot write the .npy fixture"
import struct, sys
points = [(0.305 + 0.01 * i, -0.195 + 0.01 * j, -0.3) for i in range(40) for j in range(40)]
header = "{'descr': '<f4', 'fortran_order': False, 'shape': (%d, 3), }" % len(points)
header += " " * (63 - (10 + len(header)) % 64) + "\n"
with open(sys.argv[1], "wb") as f:
    f.write(b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode())
    for p in points:
        f.write(struct.pack("<3f", *p))
PY

start=-1.2,-1.2,1.6,-1.9,-1.57,0
goal=1.2,-1.2,1.6,-1.9,-1.57,0
"$FMP" plan --model ur5e-fmp --cloud "$dir/x.npy" --start "$start" --goal "$goal" --n 16 \
  --out "$dir/p.csv" >"$dir/out" 2>"$dir/err" || fail "fmp plan --cloud failed: $(cat "$dir/err")"
grep -q "1600 points, 0 on the robot (margin 0.02 m), 1600 kept as 20 boxes" "$dir/out" ||
  fail "unexpected summary: $(cat "$dir/out")"
header=$(head -n 1 "$dir/p.csv")
[[ $header == shoulder_pan_joint,shoulder_lift_joint,elbow_joint,wrist_1_joint,wrist_2_joint,wrist_3_joint ]] ||
  fail "CSV header '$header'"
rows=$(($(wc -l <"$dir/p.csv") - 1))
waypoints=$(sed -n 's/.*, \([0-9]*\) waypoints at .*/\1/p' "$dir/out")
[[ -n $waypoints && $rows == "$waypoints" && $rows -ge 2 ]] ||
  fail "CSV has $rows rows, the summary says '$waypoints' waypoints"
first=$(sed -n 2p "$dir/p.csv")
python3 -c "import sys; a=[float(x) for x in sys.argv[1].split(',')]; b=[float(x) for x in sys.argv[2].split(',')]; sys.exit(max(abs(x-y) for x,y in zip(a,b)) > 1e-9)" \
  "$first" "$start" || fail "the path starts at $first, not at the start $start"

# The JSON form carries the counts and the settings.
"$FMP" plan --model ur5e-fmp --cloud "$dir/x.npy" --start "$start" --goal "$goal" --n 16 \
  --margin 0.05 --out "$dir/p.json" >"$dir/out" 2>"$dir/err" || fail "fmp plan --out p.json failed: $(cat "$dir/err")"
python3 -c "
import json, sys
j = json.load(open(sys.argv[1]))
assert j['points_in'] == 1600 and j['obstacles'] == 20, j
assert j['settings']['margin_m'] == 0.05 and j['settings']['candidates'] == 16, j['settings']
assert len(j['path']) == j['waypoints'] and j['model_hash'], j
" "$dir/p.json" || fail "p.json does not hold what the run did"

# Errors: a start of the wrong dof, --db with --cloud, neither.
if "$FMP" plan --model ur5e-fmp --cloud "$dir/x.npy" --start 0,0,0 --goal "$goal" >"$dir/out" 2>"$dir/err"; then
  fail "a 3-value --start was accepted"
fi
grep -q -- "--start 0,0,0: expected 6 comma-separated numbers, got 3" "$dir/err" ||
  fail "wrong-dof message: $(cat "$dir/err")"
if "$FMP" plan --model ur5e-fmp --db "$dir/x.npy" --problem 1 --cloud "$dir/x.npy" --start "$start" \
  --goal "$goal" >"$dir/out" 2>"$dir/err"; then
  fail "--db with --cloud was accepted"
fi
grep -q -- "--db excludes --cloud" "$dir/err" || fail "--db with --cloud message: $(cat "$dir/err")"
if "$FMP" plan --model ur5e-fmp >"$dir/out" 2>"$dir/err"; then fail "neither --db nor --cloud was accepted"; fi
grep -q -- "needs --db with --problem, or --cloud with --start and --goal" "$dir/err" ||
  fail "neither message: $(cat "$dir/err")"
# The stored-problem mode is unchanged.
"$FMP" -q generate --spec "$SPEC" --scenes 1 --problems-per-scene 1 --seed 3 --out "$dir/a.db" 2>"$dir/err" ||
  fail "fmp generate failed: $(cat "$dir/err")"
"$FMP" plan --model ur5e-fmp --db "$dir/a.db" --problem 1 --n 4 --out "$dir/c.json" >"$dir/out" 2>"$dir/err" ||
  fail "fmp plan --db failed: $(cat "$dir/err")"
python3 -c "import json, sys; j = json.load(open(sys.argv[1])); assert len(j['paths']) == 4, j.keys()" \
  "$dir/c.json" || fail "fmp plan --db wrote no 4 candidates"
echo "plan_cloud_test: ok"
