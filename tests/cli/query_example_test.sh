#!/usr/bin/env bash
# The Python route of db/README.md: scripts/query_example.py (sqlite3 + numpy, no fmp package)
# decodes a results file's arrays to the same numbers `fmp db query` prints with fmp_array.
# Usage: query_example_test.sh FMP SOURCE_DIR
set -uo pipefail
FMP=$1
SRC=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "query_example_test: $*" >&2; exit 1; }
# Debian's interpreter has python3-numpy; a user's own python3 may not.
PY=/usr/bin/python3
[[ -x $PY ]] || PY=python3

"$FMP" -q suite make --name q --out "$dir/s.db" --family tabletop --per-family 2 --seed 4 2>"$dir/err" || fail "suite make: $(cat "$dir/err")"
"$FMP" -q eval --suite "$dir/s.db" --results "$dir/r.db" --planner rrtc 2>"$dir/err" || fail "eval: $(cat "$dir/err")"
"$PY" "$SRC/scripts/query_example.py" "$dir/r.db" >"$dir/summary" 2>"$dir/err" || fail "query_example.py: $(cat "$dir/err")"
grep -q "rrtc *tabletop: SR" "$dir/summary" || fail "no SR line for rrtc/tabletop: $(cat "$dir/summary")"
grep -q "cloud points" "$dir/summary" || fail "no scene cloud line: $(cat "$dir/summary")"

id=$("$FMP" -q db query "$dir/r.db" "SELECT min(id) FROM problems" --csv | tail -n 1)
"$PY" "$SRC/scripts/query_example.py" "$dir/r.db" --problem "$id" --json >"$dir/py.json" || fail "query_example.py --problem failed"
"$FMP" -q db query "$dir/r.db" "SELECT start, start_shape, goal_pose, goal_pose_shape FROM problems WHERE id = $id" --json >"$dir/fmp.json" ||
  fail "fmp db query failed"
"$PY" - "$dir/py.json" "$dir/fmp.json" <<'PYEOF' || fail "Python and fmp disagree on problem $id"
import json, sys
py = json.load(open(sys.argv[1]))
fmp = json.load(open(sys.argv[2]))[0]
assert py["start"] == fmp["start"], (py["start"], fmp["start"])
assert py["goal_pose"] == fmp["goal_pose"], (py["goal_pose"], fmp["goal_pose"])
assert len(py["start"]) == 6 and len(py["goal_pose"]) == 4
PYEOF
echo "query_example_test: ok"
