#!/usr/bin/env bash
# The README's first command: set up everything, then run fmp's main job on a small default:
# check the robot, generate a small shard of scenes and problems, fill it with expert
# trajectories, and print the dataset statistics. (The policy and evaluator stages will extend
# this job when they land.)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
FMP=build/cli/fmp
WORK=${FMP_WORK:-work/quickstart}
mkdir -p "$WORK"
echo
echo "== robot check (fmp's own UR5e) =="
"$FMP" robot check --samples 5000
echo
echo "== generate: 4 tabletop scenes x 5 problems =="
"$FMP" generate --spec scenes/specs/tabletop_clutter.json --scenes 4 --problems-per-scene 5 --seed 1 \
  --out "$WORK/shard.db"
echo
echo "== expert: OMPL seed -> Ipopt -> verification =="
"$FMP" expert --db "$WORK/shard.db" --workers 2
echo
echo "== dataset =="
"$FMP" db stats "$WORK/shard.db"
"$FMP" db check "$WORK/shard.db"
echo
echo "quickstart: done; the shard is $WORK/shard.db (query it with: $FMP db query $WORK/shard.db \"SELECT ...\")"
