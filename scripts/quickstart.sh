#!/usr/bin/env bash
# The README's first command: set up everything, then run fmp's whole pipeline on a small
# default, into one working folder (FMP_WORK, default work/quickstart):
#   robot check -> generate scenes (3 training families) -> expert trajectories -> merge ->
#   train a small Flow Motion Policy briefly -> make a small held-out suite ->
#   evaluate fmp-1, fmp-100 and rrtc -> Markdown report with plots -> the shipped pretrained
#   model (models/ur5e-fmp.pt) on the same suite, for comparison.
# About 4 minutes after the build on a 2-core machine. A rerun resumes/skips finished steps.
set -euo pipefail
cd "$(dirname "$0")/.."
[[ -n "${FMP_SKIP_SETUP:-}" ]] || bash scripts/setup.sh  # FMP_SKIP_SETUP=1: already set up
FMP=build/cli/fmp
WORK=${FMP_WORK:-work/quickstart}
mkdir -p "$WORK"
step() { echo; echo "== $* =="; }

step "robot check (fmp's own UR5e)"
"$FMP" robot check --samples 5000

step "generate: 3 training families x 4 scenes x 6 problems"
seed=1
for family in tabletop_clutter bins_pair shelf_wide; do
  "$FMP" -q generate --spec "scenes/specs/$family.json" --scenes 4 --problems-per-scene 6 --seed $seed \
    --out "$WORK/shard_$family.db"
  seed=$((seed + 1))
done
"$FMP" -q generate --spec scenes/specs/tabletop_clutter.json --scenes 2 --problems-per-scene 6 --seed 50 \
  --split val --out "$WORK/shard_val.db"

step "expert: OMPL seed -> Ipopt -> verification (resumable)"
for shard in "$WORK"/shard_*.db; do
  "$FMP" -q expert --db "$shard" --workers 2 --timeout 5
done

step "merge the shards into one dataset"
rm -f "$WORK/dataset.db" "$WORK/dataset.db-wal" "$WORK/dataset.db-shm"
"$FMP" db merge "$WORK/dataset.db" "$WORK"/shard_*.db
"$FMP" db stats "$WORK/dataset.db" | head -20

step "train: a small Flow Motion Policy, 300 steps (the paper-size model: drop --small, raise --steps)"
train=("$FMP" train --db "$WORK/dataset.db" --out "$WORK/model.pt" --small --steps 300 --batch 32 --log-every 50)
# A checkpoint left by an earlier quickstart resumes; one made on other data (the shards changed,
# e.g. after an fmp update re-solved them) is refused by fmp train, and the demo starts over.
if ! "${train[@]}" 2> >(tee "$WORK/train.err" >&2); then
  grep -q "dataset hash differs" "$WORK/train.err" || exit 1
  echo "quickstart: the dataset changed since the checkpoint in $WORK was made; training from the start"
  "${train[@]}" --no-resume
fi

step "held-out suite: 2 problems per family (scenes/heldout)"
"$FMP" -q suite make --name quick --out "$WORK/suite.db" --per-family 2 --problems-per-scene 2 --seed 1

step "evaluate fmp-1, fmp-100 and rrtc on the suite"
"$FMP" eval --suite "$WORK/suite.db" --planner fmp-1 --planner fmp-100 --planner rrtc --model "$WORK/model.pt" \
  --time-limit 2 --workers 2 --results "$WORK/results.db"

step "report"
"$FMP" report --results "$WORK/results.db" --out "$WORK/report"

if [[ -f models/ur5e-fmp.pt ]]; then
  step "the shipped pretrained policy (models/ur5e-fmp.pt, see models/README.md) on the same suite"
  "$FMP" eval --suite "$WORK/suite.db" --planner fmp-1 --planner fmp-100 --model ur5e-fmp \
    --time-limit 2 --workers 2 --results "$WORK/results-ur5e-fmp.db"
  "$FMP" report --results "$WORK/results-ur5e-fmp.db" --out "$WORK/report-ur5e-fmp"
fi
echo
echo "quickstart: done. Report: $(cd "$WORK/report" && pwd)/report.md"
[[ -d $WORK/report-ur5e-fmp ]] && echo "The pretrained ur5e-fmp on the same tasks: $(cd "$WORK/report-ur5e-fmp" && pwd)/report.md"
echo "Everything is in SQLite: $FMP db query $WORK/results.db \"SELECT planner, status, time_s FROM eval_results JOIN eval_runs ON eval_runs.id = eval_run_id\""
