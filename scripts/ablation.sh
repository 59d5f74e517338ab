#!/usr/bin/env bash
# The paper's ablation on one dataset and one budget: every head (flow, diffusion, gmm,
# regression) and head network (mlp, unet, transformer, dit) trained with the same steps, batch
# and seed on the same backbone, then evaluated on one held-out suite into one results file, and
# `fmp report` of it (Table II block, parameter counts, SR/T against N and against NFE).
# Usage: scripts/ablation.sh --db DATASET --suite SUITE --out DIR [--steps N] [--batch B]
#          [--seed S] [--variants LIST] [--n LIST] [--flow-steps LIST] [--denoise-steps LIST]
#          [--parallel P] [--estimate-only] [--fmp PATH] [-- extra fmp train flags]
#   --variants      head/network pairs, comma-separated (default: flow/mlp,flow/unet,
#                   flow/transformer,flow/dit,diffusion/mlp,diffusion/unet,diffusion/transformer,
#                   diffusion/dit,gmm/mlp,regression/mlp)
#   --steps         optimisation steps of every variant (default 3000); --batch (default 64),
#                   --seed (default 1): the same for all
#   --n             best-of-N values of every sampled variant (default 1,100; regression: det-1)
#   --flow-steps    flow variants' Euler-step sweep (default 20)
#   --denoise-steps diffusion variants' sweep, e.g. 10,100 (default: the model's 100 DDPM steps;
#                   fewer = DDIM)
# Every variant is evaluated on every task of SUITE: for a shorter run make a smaller suite
# (fmp suite make --per-family K).
#   --parallel      trainings at once, one core each (default: nproc); evaluations run one at a
#                   time with --parallel workers
#   --estimate-only print the wall-time estimate and stop
# Before it starts it times a 12-step training and a 2-task evaluation of each variant and prints
# the estimated wall time. Resumable: a finished model or evaluation is kept, an interrupted
# training resumes from its checkpoint, and fmp eval skips the tasks it has.
set -euo pipefail
cd "$(dirname "$0")/.."
DB= SUITE= OUT= STEPS=3000 BATCH=64 SEED=1 N=1,100 FLOW_STEPS=20 DENOISE_STEPS= PARALLEL=$(nproc)
FMP=build/cli/fmp ESTIMATE_ONLY=0
VARIANTS=flow/mlp,flow/unet,flow/transformer,flow/dit,diffusion/mlp,diffusion/unet,diffusion/transformer,diffusion/dit,gmm/mlp,regression/mlp
EXTRA=()
die() { echo "ablation.sh: $*" >&2; exit 2; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --db) DB=$2; shift 2 ;;
    --suite) SUITE=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --steps) STEPS=$2; shift 2 ;;
    --batch) BATCH=$2; shift 2 ;;
    --seed) SEED=$2; shift 2 ;;
    --variants) VARIANTS=$2; shift 2 ;;
    --n) N=$2; shift 2 ;;
    --flow-steps) FLOW_STEPS=$2; shift 2 ;;
    --denoise-steps) DENOISE_STEPS=$2; shift 2 ;;
    --parallel) PARALLEL=$2; shift 2 ;;
    --estimate-only) ESTIMATE_ONLY=1; shift ;;
    --fmp) FMP=$2; shift 2 ;;
    --) shift; EXTRA=("$@"); break ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[[ -f $DB ]] || die "--db '$DB' is not a file (scripts/dataset.sh makes one)"
[[ -f $SUITE ]] || die "--suite '$SUITE' is not a file (fmp suite make makes one)"
[[ -n $OUT ]] || die "--out is required"
[[ -x $FMP ]] || die "--fmp '$FMP' is not an executable"
for v in STEPS BATCH PARALLEL; do [[ ${!v} =~ ^[0-9]+$ ]] && ((${!v} > 0)) || die "--${v,,} must be a positive integer, got '${!v}'"; done
IFS=, read -r -a variants <<<"$VARIANTS"
for v in "${variants[@]}"; do
  [[ $v =~ ^(flow|diffusion)/(mlp|unet|transformer|dit)$ || $v =~ ^(gmm|regression)/mlp$ ]] ||
    die "--variants: '$v' is not head/network (flow or diffusion with mlp, unet, transformer or dit; gmm/mlp; regression/mlp)"
done
mkdir -p "$OUT"
RESULTS=$OUT/results.db
PY=python3
[[ -x /usr/bin/python3 ]] && PY=/usr/bin/python3
name() { echo "${1/\//-}"; }  # flow/unet -> flow-unet
planner_of() {  # the eval planner names of a variant
  case "${1%/*}" in
    flow) echo fmp ;; diffusion) echo dmp ;; gmm) echo gmm ;; regression) echo det ;;
  esac
}
eval_flags() {  # the eval sweep of a variant
  local family; family=$(planner_of "$1")
  case $family in
    det) echo "--planner det-1" ;;
    fmp) echo "--planner fmp-1 --n $N --flow-steps $FLOW_STEPS" ;;
    dmp) echo "--planner dmp-1 --n $N${DENOISE_STEPS:+ --denoise-steps $DENOISE_STEPS}" ;;
    gmm) echo "--planner gmm-1 --n $N" ;;
  esac
}
train_flags() { echo "--head ${1%/*} --head-arch ${1#*/} --steps $STEPS --batch $BATCH --seed $SEED --threads 1"; }
tasks=$("$FMP" -q db query "$SUITE" "SELECT count(*) FROM suite_problems" --format csv | tail -n 1)

# ---- the estimate: a 12-step training and a 2-task evaluation of each variant, timed.
est=$OUT/estimate
mkdir -p "$est"
total_train=0 total_eval=0
printf '%-24s %12s %12s %14s\n' variant "train (s)" "eval (s)" "sampled runs"
for v in "${variants[@]}"; do
  n=$(name "$v")
  t0=$(date +%s.%N)
  # shellcheck disable=SC2046
  "$FMP" train --db "$DB" --out "$est/$n.pt" --no-resume --log-every 4 $(train_flags "$v" | sed "s/--steps $STEPS/--steps 12/") \
    "${EXTRA[@]}" >"$est/$n.train.log" 2>&1 || die "the 12-step training of $v failed (see $est/$n.train.log)"
  t1=$(date +%s.%N)
  rm -f "$est/$n.db"
  # shellcheck disable=SC2046
  "$FMP" -q eval --suite "$SUITE" --model "$est/$n.pt" --results "$est/$n.db" --limit 2 --workers 1 --torch-threads 1 \
    $(eval_flags "$v") >"$est/$n.eval.log" 2>&1 || die "the 2-task evaluation of $v failed (see $est/$n.eval.log)"
  t2=$(date +%s.%N)
  runs=$("$FMP" -q db query "$est/$n.db" "SELECT count(*) FROM eval_runs" --format csv | tail -n 1)
  # Training: the progress lines give the cumulative rate at steps 4 and 12, so steps 5-12 (past
  # the first steps' warm-up) give the time of one step; what the probe spent outside its steps
  # (data, grouping, validation, files) counts once.
  rates=$(grep -oE 'step (4|12)/12 .* ([0-9.]+) samples/s' "$est/$n.train.log" | grep -oE '[0-9.]+ samples/s' | cut -d' ' -f1 | tr '\n' ' ')
  read -r r4 r12 <<<"$rates"
  [[ -n ${r12:-} ]] || die "no training rate in $est/$n.train.log"
  train_s=$(awk -v a="$t0" -v b="$t1" -v r4="$r4" -v r12="$r12" -v s="$STEPS" -v bs="$BATCH" 'BEGIN {
    step = (12 * bs / r12 - 4 * bs / r4) / 8; once = (b - a) - 12 * bs / r12; if (once < 0) once = 0
    printf "%.0f", once + s * step }')
  eval_s=$(awk -v a="$t1" -v b="$t2" -v k="$tasks" 'BEGIN { printf "%.0f", (b - a) * k / 2 }')
  printf '%-24s %12s %12s %14s\n' "$v" "$train_s" "$eval_s" "$runs"
  total_train=$((total_train + train_s)) total_eval=$((total_eval + eval_s))
done
wall=$(( (total_train + PARALLEL - 1) / PARALLEL + total_eval / PARALLEL ))
echo "ablation.sh: ${#variants[@]} variants x $STEPS steps (batch $BATCH, seed $SEED), $tasks tasks each;" \
  "estimated wall time $((wall / 3600)) h $(((wall % 3600) / 60)) min ($PARALLEL cores; training ${total_train} s, evaluation ${total_eval} s of one core)"
((ESTIMATE_ONLY)) && exit 0

# ---- training, P at once (each resumes from its checkpoint).
export FMP DB OUT STEPS BATCH SEED TRAIN_EXTRA="${EXTRA[*]:-}"
# shellcheck disable=SC2016
printf '%s\n' "${variants[@]}" | xargs -P "$PARALLEL" -I{} bash -c '
  v={}; n=${v/\//-}; read -r -a extra <<<"$TRAIN_EXTRA"
  model=$OUT/$n.pt
  if [[ ! -f $model ]]; then
    "$FMP" train --db "$DB" --out "$model" --head "${v%/*}" --head-arch "${v#*/}" --steps "$STEPS" --batch "$BATCH" \
      --seed "$SEED" --threads 1 "${extra[@]}" >"$OUT/train-$n.log" 2>&1 ||
      { echo "ablation.sh: training $v failed (see $OUT/train-$n.log)" >&2; exit 255; }
  fi
  echo "ablation.sh: $v trained"
'

# ---- evaluation into one results file, one variant at a time (SQLite has one writer).
for v in "${variants[@]}"; do
  n=$(name "$v")
  # shellcheck disable=SC2046
  "$FMP" -q eval --suite "$SUITE" --model "$OUT/$n.pt" --results "$RESULTS" --workers "$PARALLEL" \
    $(eval_flags "$v") >"$OUT/eval-$n.log" 2>&1 || die "evaluating $v failed (see $OUT/eval-$n.log)"
  echo "ablation.sh: $v evaluated"
done
"$FMP" -q report --results "$RESULTS" --out "$OUT/report" >"$OUT/report.log" 2>&1 || die "fmp report failed (see $OUT/report.log)"
echo "ablation.sh: $OUT/report/report.md"
