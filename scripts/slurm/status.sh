#!/usr/bin/env bash
# Progress of a dataset run: the Slurm jobs still queued and each shard's rows and state.
# Usage: scripts/slurm/status.sh RUN_DIR [--stats]   (--stats: also fmp db stats of every shard)
# Reads shards while tasks write them (SQLite WAL readers never block the writer).
set -euo pipefail
RUN_DIR=${1:?usage: status.sh RUN_DIR [--stats]}
STATS=0
[[ ${2:-} == --stats ]] && STATS=1
# shellcheck source=/dev/null
source "$RUN_DIR/run.env"
# shellcheck source=lib.sh
source "$FMP_SLURM_DIR/lib.sh"
[[ -f $RUN_DIR/jobs.env ]] && source "$RUN_DIR/jobs.env"

if command -v squeue >/dev/null && [[ -n ${GENERATE_JOB:-} ]]; then
  echo "queued jobs (generate $GENERATE_JOB, expert $EXPERT_JOB, merge ${MERGE_JOB:-?}):"
  squeue -h -r -j "$GENERATE_JOB,$EXPERT_JOB${MERGE_JOB:+,$MERGE_JOB}" -o '  %.18i %.9P %.14j %.8T %.10M %R' 2>/dev/null || echo "  (squeue failed)"
fi
printf '%-12s %7s %8s %12s  %s\n' shard scenes problems trajectories state
done_shards=0 scenes=0 problems=0 trajectories=0
for ((i = 0; i < TASKS; ++i)); do
  shard=$(fmp_shard_path "$i")
  state=$(fmp_shard_state "$shard" "$SCENES_PER_SHARD") && done_shards=$((done_shards + 1))
  counts="0 0 0 0 0 0 0 0"
  [[ -s $shard ]] && counts=$(fmp_shard_counts "$shard" 2>/dev/null || echo "0 0 0 0 0 0 0 0")
  read -r _ _ ns np _ nt _ _ <<<"$counts"
  scenes=$((scenes + ns)); problems=$((problems + np)); trajectories=$((trajectories + nt))
  printf '%-12s %7s %8s %12s  %s\n' "$(basename "$shard" .db)" "$ns" "$np" "$nt" "$state"
  if ((STATS)) && [[ -s $shard ]]; then "$FMP" db stats "$shard" | sed 's/^/    /'; fi
done
printf '%-12s %7s %8s %12s  %s\n' total "$scenes" "$problems" "$trajectories" "$done_shards of $TASKS shards complete"
if [[ -s $DATASET ]]; then
  echo "dataset $DATASET:"
  "$FMP" -q db query "$DATASET" "SELECT (SELECT count(*) FROM scenes) AS scenes, (SELECT count(*) FROM problems) AS problems,
      (SELECT count(*) FROM trajectories) AS trajectories, (SELECT count(*) FROM runs WHERE kind = 'merge') AS merges" | sed 's/^/  /'
fi
