#!/usr/bin/env bash
# Times the same dataset run with at most K array tasks at once, for each K, on the current Slurm
# cluster: generate and expert throughput (from the tasks' Slurm start/end times) and merge rows/s.
# Usage: scripts/slurm/throughput.sh --fmp PATH --work DIR [--tasks 4] [--scenes 3] [--problems 10]
#          [--concurrency "1 2"] [--workers 1] [--specs "scenes/specs/tabletop_clutter.json"]
#   e.g.  scripts/slurm/local_cluster.sh --fmp build/cli/fmp -- scripts/slurm/throughput.sh --fmp build/cli/fmp --work /tmp/tp
# Every K uses the same seed and specs, so the shards are identical and only the concurrency differs.
# One spec by default: shards of different families take very different times (boxes_on_floor
# ~4x tabletop_clutter here), and the slowest task would then bound the speed-up.
set -euo pipefail
SLURM_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=lib.sh
source "$SLURM_DIR/lib.sh"
FMP_LOG_TAG=throughput

FMP=
WORK=
TASKS=4
SCENES=3
PROBLEMS=10
WORKERS=1
CONCURRENCY="1 2"
SPECS="scenes/specs/tabletop_clutter.json"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --fmp) FMP=$2; shift 2 ;;
    --work) WORK=$2; shift 2 ;;
    --tasks) TASKS=$2; shift 2 ;;
    --scenes) SCENES=$2; shift 2 ;;
    --problems) PROBLEMS=$2; shift 2 ;;
    --workers) WORKERS=$2; shift 2 ;;
    --concurrency) CONCURRENCY=$2; shift 2 ;;
    --specs) SPECS=$2; shift 2 ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) fmp_die "unknown argument '$1'" ;;
  esac
done
[[ -x $FMP && -n $WORK ]] || fmp_die "--fmp and --work are required"
mkdir -p "$WORK"

# Start and end (epoch s) of every task of a job, from scontrol (kept MinJobAge after the end).
task_times() {
  scontrol show job "$1" 2>/dev/null | grep -o -E '(StartTime|EndTime)=[^ ]+' | cut -d= -f2 |
    while read -r t; do date -d "$t" +%s; done
}
span() { task_times "$1" | sort -n | awk 'NR == 1 {a = $1} {b = $1} END {print b - a}'; }

results=()
for k in $CONCURRENCY; do
  run=$WORK/k$k
  rm -rf "$run"
  t0=$(date +%s.%N)
  "$SLURM_DIR/submit.sh" --fmp "$FMP" --run-dir "$run" --tasks "$TASKS" --scenes "$SCENES" --problems "$PROBLEMS" \
    --workers "$WORKERS" --seed 9000 --max-concurrent "$k" \
    --specs "$SPECS" \
    --generate-time 00:30:00 --expert-time 00:30:00 --merge-time 00:30:00 >/dev/null
  # shellcheck source=/dev/null
  source "$run/jobs.env"
  while [[ -n $(squeue -h -j "$GENERATE_JOB,$EXPERT_JOB,$MERGE_JOB" 2>/dev/null) ]]; do sleep 0.5; done
  t1=$(date +%s.%N)
  ds=$run/dataset.db
  [[ -s $ds ]] || fmp_die "K=$k: no dataset (see $run/logs)"
  n_traj=$("$FMP" -q db query "$ds" "SELECT count(*) FROM trajectories" --csv | tail -n 1)
  n_prob=$("$FMP" -q db query "$ds" "SELECT count(*) FROM problems" --csv | tail -n 1)
  gen_s=$(span "$GENERATE_JOB")
  exp_s=$(span "$EXPERT_JOB")
  merge_line=$(grep -h 'rows/s' "$run"/logs/merge-*.out | tail -n 1)
  line=$(awk -v k="$k" -v w="$WORKERS" -v n="$n_traj" -v np="$n_prob" -v g="$gen_s" -v e="$exp_s" -v a="$t0" -v b="$t1" 'BEGIN {
    printf "K=%d concurrent tasks, %d worker(s) each: %d problems, %d trajectories; generate stage %d s (%.2f problems/s); expert stage %d s (%.3f trajectories/s); submit to merged %.1f s",
           k, w, np, n, g, (g > 0 ? np / g : 0), e, (e > 0 ? n / e : 0), b - a }')
  results+=("$line" "    merge: ${merge_line#*: }")
  fmp_log "$line"
done
printf '%s\n' "${results[@]}"
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) CPUs"
