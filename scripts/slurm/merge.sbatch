#!/usr/bin/env bash
# Final job of a dataset run: merges the complete shards into the dataset and prints fmp db stats.
# Submitted by submit.sh as: sbatch --dependency=afterany:EXPERT ... merge.sbatch RUN_DIR
# If expert tasks are still queued (requeued after the dependency was met), it resubmits itself
# behind them instead of merging early (at most 5 times).
#SBATCH --job-name=fmp-merge
#SBATCH --cpus-per-task=1
#SBATCH --open-mode=append
set -euo pipefail
RUN_DIR=${1:?usage: merge.sbatch RUN_DIR}
# shellcheck source=/dev/null
source "$RUN_DIR/run.env"
# shellcheck source=lib.sh
source "$FMP_SLURM_DIR/lib.sh"
FMP_LOG_TAG=merge
source "$RUN_DIR/jobs.env"

attempt=${FMP_MERGE_ATTEMPT:-1}
queued=$(squeue -h -r -j "$EXPERT_JOB" -t PENDING,RUNNING,SUSPENDED,CONFIGURING,COMPLETING -o %i 2>/dev/null | wc -l || true)
if ((queued > 0)) && ((attempt <= 5)); then
  fmp_log "$queued expert task(s) still queued (requeued?): resubmitting the merge behind them (attempt $((attempt + 1)))"
  job=$(FMP_MERGE_ATTEMPT=$((attempt + 1)) sbatch --parsable --export=ALL --dependency="afterany:$EXPERT_JOB" \
        "${MERGE_SBATCH_ARGS[@]}" "$FMP_SLURM_DIR/merge.sbatch" "$RUN_DIR")
  printf 'MERGE_JOB=%s\n' "${job%%;*}" >>"$RUN_DIR/jobs.env"
  exit 0
fi

shards=()
for ((i = 0; i < TASKS; ++i)); do shards+=("$(fmp_shard_path "$i")"); done
rc=0
"$FMP_SLURM_DIR/merge_shards.sh" --fmp "$FMP" --out "$DATASET" --scenes "$SCENES_PER_SHARD" \
  --incomplete "$INCOMPLETE" "${shards[@]}" || rc=$?
if [[ -s $DATASET ]]; then
  "$FMP" db stats "$DATASET"
fi
exit "$rc"
