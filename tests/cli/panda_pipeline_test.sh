#!/usr/bin/env bash
# fmp's Panda through the pipeline: problems from a held-out spec start at the SRDF's `ready`
# pose, and RRT-Connect and the expert solve them with paths Bullet verifies (eval's SR judge).
# Usage: panda_pipeline_test.sh FMP SOURCE_DIR
set -uo pipefail
FMP=$1
SRC=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "panda_pipeline_test: $*" >&2; exit 1; }
query() { "$FMP" -q db query "$1" "$2" --csv | tail -n 1; }

"$FMP" generate --spec "$SRC/scenes/heldout/tabletop.json" --split heldout \
  --urdf "$SRC/robots/panda/panda.urdf" --scenes 1 --problems-per-scene 4 --seed 1 --points 512 \
  --out "$dir/p.db" >"$dir/out" 2>"$dir/err" || fail "generate failed: $(cat "$dir/err")"
cat "$dir/out"
grep -q "1 scenes and 4 problems written" "$dir/out" || fail "expected 4 problems: $(cat "$dir/out")"
if grep -q "start:neutral" "$dir/out"; then fail "the neutral start was rejected"; fi
[[ $(query "$dir/p.db" "SELECT name || ' ' || dof FROM robots") == "panda 7" ]] ||
  fail "the shard does not store the Panda"

# Every neutral start is robots/panda/panda.srdf's `ready`, bit for bit (little-endian doubles).
ready=$(python3 -c 'import struct; print(struct.pack("<7d", 0, -0.785, 0, -2.356, 0, 1.571, 0.785).hex().upper())')
n_neutral=$(query "$dir/p.db" "SELECT count(*) FROM problems WHERE start_kind = 'neutral'")
[[ $n_neutral -ge 1 ]] || fail "seed 1 was expected to give a neutral start (got $n_neutral)"
n_ready=$(query "$dir/p.db" "SELECT count(*) FROM problems WHERE start_kind = 'neutral' AND hex(start) = '$ready'")
[[ $n_ready == "$n_neutral" ]] || fail "$n_ready of $n_neutral neutral starts are the ready pose"

# RRT-Connect and the expert: every task a Bullet-verified success (SR is Bullet's judgement:
# goal within 5 cm / 15 deg, limits, scene and self collision at every waypoint and segment).
"$FMP" -q suite make --name panda-pipeline --out "$dir/p.db" --existing --per-family 0 2>"$dir/err" ||
  fail "suite make --existing failed: $(cat "$dir/err")"
"$FMP" -q eval --suite "$dir/p.db" --results "$dir/r.db" --planner rrtc --planner expert \
  --workers 1 --time-limit 5 2>"$dir/err" || fail "eval failed: $(cat "$dir/err")"
for planner in rrtc expert; do
  solved=$(query "$dir/r.db" "SELECT sum(e.success_5cm) || '/' || count(*) FROM eval_results e JOIN eval_runs r ON r.id = e.eval_run_id WHERE r.planner = '$planner'")
  [[ $solved == "4/4" ]] || fail "$planner solved $solved Panda tasks"
done
# The shipped Panda policy (models/panda-fmp.pt) by its name: a Panda model, and fmp-N on the
# same tasks writes one judged row a task.
"$FMP" model info panda-fmp >"$dir/info" 2>&1 || fail "model info panda-fmp failed: $(cat "$dir/info")"
grep -q "robot panda" "$dir/info" || fail "panda-fmp is not a Panda model: $(cat "$dir/info")"
"$FMP" -q eval --suite "$dir/p.db" --results "$dir/r.db" --planner fmp-10 --model panda-fmp \
  --workers 1 2>"$dir/err" || fail "eval fmp-10 --model panda-fmp failed: $(cat "$dir/err")"
rows=$(query "$dir/r.db" "SELECT count(*) || ' ' || sum(e.status IN ('success', 'collision', 'goal_missed')) FROM eval_results e JOIN eval_runs r ON r.id = e.eval_run_id WHERE r.planner = 'fmp-10'")
[[ $rows == "4 4" ]] || fail "fmp-10 with panda-fmp: expected 4 judged rows, got '$rows'"
echo "panda_pipeline_test: ok ($n_neutral of 4 starts at ready; rrtc and expert 4/4; panda-fmp judged on 4)"
