#!/usr/bin/env bash
# A Panda policy end to end: scripts/dataset.sh --robot panda makes 7-joint expert trajectories
# (resumable: a rerun adds no row; another robot into the same folder is refused), fmp train
# trains on them for the robot the dataset stores (no --urdf: before, it took fmp's UR5e) and
# fmp plan samples 7-joint candidates for a stored Panda problem.
# Usage: panda_policy_test.sh FMP SOURCE_DIR
set -uo pipefail
FMP=$1
SRC=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "panda_policy_test: $*" >&2; exit 1; }
query() { "$FMP" -q db query "$1" "$2" --csv | tail -n 1; }
dataset() {
  bash "$SRC/scripts/dataset.sh" --fmp "$FMP" --families tabletop_clutter --scenes 2 --val-scenes 1 \
    --problems 3 --shards 1 --workers 1 --out "$dir/ds" "$@"
}

# --robot NAME names a shipped robot wherever --urdf is taken.
"$FMP" robot info --robot panda >"$dir/info" 2>&1 || fail "robot info --robot panda: $(cat "$dir/info")"
grep -q "dof 7, base panda_link0" "$dir/info" || fail "robot info --robot panda: $(head -n 3 "$dir/info")"
if "$FMP" robot info --robot nobot >"$dir/info" 2>&1; then fail "--robot nobot was accepted"; fi
grep -q "not a robot fmp ships (.*panda, ur5e)" "$dir/info" || fail "--robot nobot: $(cat "$dir/info")"
if "$FMP" generate --robot panda --urdf x.urdf --spec s --out o >"$dir/info" 2>&1; then
  fail "--robot with --urdf was accepted"
fi

dataset --robot panda >"$dir/out" 2>&1 || fail "dataset.sh --robot panda failed: $(tail -n 5 "$dir/out")"
db=$dir/ds/dataset.db
[[ $(query "$db" "SELECT group_concat(name || ' ' || dof) FROM robots") == "panda 7" ]] ||
  fail "the dataset does not store the Panda alone: $(query "$db" "SELECT group_concat(name) FROM robots")"
n=$(query "$db" "SELECT count(*) FROM trajectories WHERE planner = 'expert' AND status = 'success'")
((n >= 3)) || fail "expected at least 3 expert trajectories, got $n"
[[ $(query "$db" "SELECT count(*) FROM trajectories WHERE waypoints_shape NOT LIKE '%,7]'") == 0 ]] ||
  fail "a trajectory without 7 joints"
grep -q '"urdf":"robots/panda/panda.urdf"' "$dir/ds/settings.json" ||
  fail "settings.json does not record the robot: $(cat "$dir/ds/settings.json")"

# Resume: the same command again adds nothing; another robot into the folder is refused.
rows=$(query "$db" "SELECT (SELECT count(*) FROM problems) || ' ' || (SELECT count(*) FROM trajectories)")
dataset --robot panda >"$dir/out2" 2>&1 || fail "the rerun failed: $(tail -n 5 "$dir/out2")"
[[ $(query "$db" "SELECT (SELECT count(*) FROM problems) || ' ' || (SELECT count(*) FROM trajectories)") == "$rows" ]] ||
  fail "the rerun changed the rows ($rows before)"
if dataset >"$dir/out3" 2>&1; then fail "the UR5e into the Panda's folder was accepted"; fi
grep -q "was made with other settings" "$dir/out3" || fail "unexpected refusal: $(tail -n 3 "$dir/out3")"
dataset --robot nobot >"$dir/out4" 2>&1 && fail "--robot nobot was accepted"
grep -q "no robots/nobot/nobot.urdf" "$dir/out4" || fail "unexpected message: $(cat "$dir/out4")"

# Train a few steps for the stored robot, then plan a stored Panda problem.
"$FMP" -q train --db "$db" --out "$dir/m.pt" --small --steps 3 --batch 4 --threads 1 2>"$dir/err" ||
  fail "train failed: $(cat "$dir/err")"
"$FMP" model info "$dir/m.pt" >"$dir/info" 2>&1 || fail "model info failed: $(cat "$dir/info")"
grep -q "robot panda" "$dir/info" || fail "the model is not the Panda's: $(cat "$dir/info")"
problem=$(query "$db" "SELECT min(id) FROM problems WHERE split = 'train'")
"$FMP" -q plan --model "$dir/m.pt" --db "$db" --problem "$problem" --n 4 --out "$dir/plan.json" \
  >/dev/null 2>"$dir/err" || fail "plan failed: $(cat "$dir/err")"
python3 - "$dir/plan.json" <<'EOF' || fail "the candidates are not 4 paths of 7-joint waypoints"
import json, sys
paths = json.load(open(sys.argv[1]))["paths"]
assert len(paths) == 4 and all(len(q) == 7 for p in paths for q in p), [len(p[0]) for p in paths]
EOF
echo "panda_policy_test: ok ($n Panda trajectories, resumed with no new row, trained, 4 candidates planned)"
