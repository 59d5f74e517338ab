#!/usr/bin/env bash
# Submits a dataset run to Slurm: generate array -> expert array -> merge job (+ fmp db stats).
# Usage: scripts/slurm/submit.sh --run-dir DIR [--config F] [--fmp PATH] [options]
#   --config F            defaults (bash key=value; default scripts/slurm/dataset.conf)
#   --fmp PATH            fmp binary on a filesystem the nodes see (default build/cli/fmp)
#   --run-dir DIR         shards/, logs/, run.env, jobs.env and dataset.db go here (shared FS)
#   --tasks N  --scenes N  --problems N  --seed S  --split train|val  --workers W
#   --specs "A.json B.json@val ..."   spec mix (shard i uses entry i mod count)
#   --generate-args "..." --expert-args "..."   extra flags for fmp generate / fmp expert
#   --generate-time T --expert-time T --merge-time T   sbatch --time values
#   --max-concurrent K    at most K tasks of each array at once
#   --incomplete skip|fail   merge policy for incomplete shards (see merge_shards.sh)
#   --out PATH            dataset database (default RUN_DIR/dataset.db)
#   --sbatch-arg ARG      extra sbatch argument for every job, repeatable (--partition=..., --account=...)
#   --dry-run             print the sbatch commands instead of running them
# Resubmitting into the same RUN_DIR with the same settings resumes the run: finished shards are
# kept and the merge adds only what is new.
set -euo pipefail
SLURM_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO_ROOT=$(cd "$SLURM_DIR/../.." && pwd)
# shellcheck source=lib.sh
source "$SLURM_DIR/lib.sh"
FMP_LOG_TAG=submit

CONFIG=$SLURM_DIR/dataset.conf
args=("$@")
for ((k = 0; k < ${#args[@]}; ++k)); do
  [[ ${args[k]} == --config ]] && CONFIG=${args[k + 1]:?--config needs a file}
done
[[ -f $CONFIG ]] || fmp_die "config '$CONFIG' not found"
# shellcheck source=dataset.conf
source "$CONFIG"

FMP=$REPO_ROOT/build/cli/fmp
RUN_DIR=
DATASET=
DRY_RUN=0
extra_sbatch=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --config) shift 2 ;;
    --fmp) FMP=$2; shift 2 ;;
    --run-dir) RUN_DIR=$2; shift 2 ;;
    --tasks) TASKS=$2; shift 2 ;;
    --scenes) SCENES_PER_SHARD=$2; shift 2 ;;
    --problems) PROBLEMS_PER_SCENE=$2; shift 2 ;;
    --seed) SEED=$2; shift 2 ;;
    --split) SPLIT=$2; shift 2 ;;
    --workers) EXPERT_WORKERS=$2; shift 2 ;;
    --specs) read -r -a SPECS <<<"$2"; shift 2 ;;
    --generate-args) GENERATE_ARGS=$2; shift 2 ;;
    --expert-args) EXPERT_ARGS=$2; shift 2 ;;
    --generate-time) GENERATE_TIME=$2; shift 2 ;;
    --expert-time) EXPERT_TIME=$2; shift 2 ;;
    --merge-time) MERGE_TIME=$2; shift 2 ;;
    --max-concurrent) MAX_CONCURRENT=$2; shift 2 ;;
    --incomplete) INCOMPLETE=$2; shift 2 ;;
    --out) DATASET=$2; shift 2 ;;
    --sbatch-arg) extra_sbatch+=("$2"); shift 2 ;;
    --dry-run) DRY_RUN=1; shift ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) fmp_die "unknown argument '$1' (see --help)" ;;
  esac
done

# --- checks before anything is queued ------------------------------------------------------
[[ -n $RUN_DIR ]] || fmp_die "--run-dir is required"
[[ -x $FMP ]] || fmp_die "fmp binary '$FMP' is not executable (build it, or pass --fmp)"
FMP=$(realpath "$FMP")
is_int() { [[ $1 =~ ^[0-9]+$ ]]; }
is_int "$TASKS" && ((TASKS > 0)) || fmp_die "--tasks: expected a positive integer, got '$TASKS'"
is_int "$SCENES_PER_SHARD" && ((SCENES_PER_SHARD > 0)) || fmp_die "--scenes: expected a positive integer, got '$SCENES_PER_SHARD'"
is_int "$PROBLEMS_PER_SCENE" && ((PROBLEMS_PER_SCENE > 0)) || fmp_die "--problems: expected a positive integer, got '$PROBLEMS_PER_SCENE'"
is_int "$SEED" || fmp_die "--seed: expected a non-negative integer, got '$SEED'"
is_int "$EXPERT_WORKERS" && ((EXPERT_WORKERS > 0)) || fmp_die "--workers: expected a positive integer, got '$EXPERT_WORKERS'"
[[ -z $MAX_CONCURRENT ]] || { is_int "$MAX_CONCURRENT" && ((MAX_CONCURRENT > 0)); } || fmp_die "--max-concurrent: expected a positive integer, got '$MAX_CONCURRENT'"
[[ $INCOMPLETE == skip || $INCOMPLETE == fail ]] || fmp_die "--incomplete: expected skip or fail, got '$INCOMPLETE'"
[[ $SPLIT == train || $SPLIT == val ]] || fmp_die "--split: expected train or val, got '$SPLIT'"
((${#SPECS[@]} > 0)) || fmp_die "no specs (SPECS in $CONFIG or --specs)"
abs_specs=()
for entry in "${SPECS[@]}"; do
  spec=${entry%@*}
  split=$SPLIT
  [[ $entry == *@* ]] && split=${entry##*@}
  [[ $split == train || $split == val ]] || fmp_die "spec entry '$entry': split must be train or val"
  [[ $spec == /* ]] || spec=$REPO_ROOT/$spec
  [[ -f $spec ]] || fmp_die "spec '$spec' not found"
  [[ $spec != */scenes/heldout/* ]] || fmp_die "spec '$spec' is a held-out family; it never makes training data"
  if [[ $entry == *@* ]]; then abs_specs+=("$spec@$split"); else abs_specs+=("$spec"); fi
done
unique_specs=()
while IFS= read -r s; do unique_specs+=("$s"); done < <(printf '%s\n' "${abs_specs[@]%@*}" | sort -u)
"$FMP" -q spec validate "${unique_specs[@]}" >/dev/null || fmp_die "fmp spec validate rejected a spec (above)"
if [[ $DRY_RUN -eq 0 ]]; then
  command -v sbatch >/dev/null || fmp_die "sbatch not found: run this on a Slurm login node"
  max_array=$(scontrol show config 2>/dev/null | awk '$1 == "MaxArraySize" {print $3}')
  if [[ -n $max_array ]] && ((TASKS > max_array - 1)); then
    fmp_die "--tasks $TASKS exceeds this cluster's MaxArraySize $max_array (use more scenes per shard)"
  fi
fi

mkdir -p "$RUN_DIR/shards" "$RUN_DIR/logs"
RUN_DIR=$(realpath "$RUN_DIR")
[[ -n $DATASET ]] || DATASET=$RUN_DIR/dataset.db
DATASET=$(realpath -m "$DATASET")

# --- run.env: everything a task needs, absolute paths, sourced by the .sbatch scripts ----------
q() { printf '%q' "$1"; }
{
  echo "# fmp Slurm dataset run, written by scripts/slurm/submit.sh"
  echo "FMP=$(q "$FMP")"
  echo "FMP_SLURM_DIR=$(q "$SLURM_DIR")"
  echo "RUN_DIR=$(q "$RUN_DIR")"
  echo "DATASET=$(q "$DATASET")"
  echo "TASKS=$TASKS"
  printf 'SPECS=('; printf ' %q' "${abs_specs[@]}"; echo ' )'
  echo "SPLIT=$SPLIT"
  echo "SCENES_PER_SHARD=$SCENES_PER_SHARD"
  echo "PROBLEMS_PER_SCENE=$PROBLEMS_PER_SCENE"
  echo "SEED=$SEED"
  echo "EXPERT_WORKERS=$EXPERT_WORKERS"
  echo "GENERATE_ARGS=$(q "$GENERATE_ARGS")"
  echo "EXPERT_ARGS=$(q "$EXPERT_ARGS")"
  echo "INCOMPLETE=$INCOMPLETE"
  echo "MAX_SELF_REQUEUES=$MAX_SELF_REQUEUES"
} >"$RUN_DIR/run.env.new"
# What a shard's rows depend on must not change under an existing run.
shard_keys='^(FMP|TASKS|SPECS|SPLIT|SCENES_PER_SHARD|PROBLEMS_PER_SCENE|SEED|GENERATE_ARGS|EXPERT_ARGS)='
if [[ -f $RUN_DIR/run.env ]] && ! diff <(grep -E "$shard_keys" "$RUN_DIR/run.env") <(grep -E "$shard_keys" "$RUN_DIR/run.env.new") >/dev/null; then
  diff <(grep -E "$shard_keys" "$RUN_DIR/run.env") <(grep -E "$shard_keys" "$RUN_DIR/run.env.new") >&2 || true
  rm -f "$RUN_DIR/run.env.new"
  fmp_die "$RUN_DIR holds a run with other settings (above, < old > new); use another --run-dir"
fi

array="0-$((TASKS - 1))${MAX_CONCURRENT:+%$MAX_CONCURRENT}"
logs=$RUN_DIR/logs
common=(--parsable --chdir="$RUN_DIR" "${SBATCH_ARGS[@]}" "${extra_sbatch[@]}")
warn=(--signal="B:USR1@$WARN_SECONDS")
gen_args=("${common[@]}" --array="$array" --time="$GENERATE_TIME" "${warn[@]}" --cpus-per-task=1
          --output="$logs/generate-%A_%a.out")
expert_args=("${common[@]}" --array="$array" --time="$EXPERT_TIME" "${warn[@]}"
             --cpus-per-task="$EXPERT_WORKERS" --output="$logs/expert-%A_%a.out")
merge_args=("${common[@]}" --time="$MERGE_TIME" --cpus-per-task=1 --output="$logs/merge-%j.out")
{
  printf 'MERGE_SBATCH_ARGS=('; printf ' %q' "${merge_args[@]}"; echo ' )'
} >>"$RUN_DIR/run.env.new"

submit() {  # prints the job id of: sbatch ARGS... (or, dry, the command and a placeholder id)
  if ((DRY_RUN)); then
    printf 'sbatch' >&2; printf ' %q' "$@" >&2; echo >&2
    echo "DRY_${#dry_ids[@]}"
  else
    local out
    out=$(sbatch "$@") || fmp_die "sbatch failed: $out"
    echo "${out%%;*}"
  fi
}
dry_ids=()
mv "$RUN_DIR/run.env.new" "$RUN_DIR/run.env"
gen=$(submit "${gen_args[@]}" "$SLURM_DIR/generate.sbatch" "$RUN_DIR"); dry_ids+=("$gen")
expert=$(submit "${expert_args[@]}" --dependency="afterany:$gen" "$SLURM_DIR/expert.sbatch" "$RUN_DIR"); dry_ids+=("$expert")
printf 'GENERATE_JOB=%s\nEXPERT_JOB=%s\n' "$gen" "$expert" >"$RUN_DIR/jobs.env"
merge=$(submit "${merge_args[@]}" --dependency="afterany:$expert" "$SLURM_DIR/merge.sbatch" "$RUN_DIR")
printf 'MERGE_JOB=%s\n' "$merge" >>"$RUN_DIR/jobs.env"

cat <<EOF
submitted: generate $gen (array $array), expert $expert, merge $merge
  $TASKS shards x $SCENES_PER_SHARD scenes x $PROBLEMS_PER_SCENE problems, specs: ${#SPECS[@]}, seed $SEED+i
  run dir: $RUN_DIR   dataset: $DATASET
watch:  squeue -u \$USER    sacct -j $gen,$expert,$merge -X    $SLURM_DIR/status.sh $RUN_DIR
EOF
