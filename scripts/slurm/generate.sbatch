#!/usr/bin/env bash
# Array task i of a dataset run: generates shard i (fmp generate --seed SEED+i; resumes a partial shard).
# Submitted by submit.sh as: sbatch --array=0-(TASKS-1) ... generate.sbatch RUN_DIR
#SBATCH --job-name=fmp-generate
#SBATCH --cpus-per-task=1
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
RUN_DIR=${1:?usage: generate.sbatch RUN_DIR}
# shellcheck source=/dev/null
source "$RUN_DIR/run.env"
# shellcheck source=lib.sh
source "$FMP_SLURM_DIR/lib.sh"
fmp_array_task generate "${SLURM_ARRAY_TASK_ID:?not an array task}"
