#!/usr/bin/env bash
# Array task i of a dataset run: runs fmp expert on shard i (resumable), first completing the shard's
# generate part if its generate task did not (so a requeued or failed generate task is made good here).
# Submitted by submit.sh as: sbatch --array=0-(TASKS-1) --dependency=afterany:GEN ... expert.sbatch RUN_DIR
#SBATCH --job-name=fmp-expert
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
RUN_DIR=${1:?usage: expert.sbatch RUN_DIR}
# shellcheck source=/dev/null
source "$RUN_DIR/run.env"
# shellcheck source=lib.sh
source "$FMP_SLURM_DIR/lib.sh"
fmp_array_task expert "${SLURM_ARRAY_TASK_ID:?not an array task}"
