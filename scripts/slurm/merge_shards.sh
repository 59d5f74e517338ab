#!/usr/bin/env bash
# Merges the complete shards of a dataset run into one database; reports every incomplete shard.
# Usage: merge_shards.sh --fmp FMP --out DATASET [--scenes N] [--incomplete skip|fail] SHARD...
#   complete = no run still 'running', a finished generate run, >= N scenes (N = --scenes, per
#   shard), at least one problem, and an expert trajectory row for every problem.
#   --incomplete skip (default): merge the complete shards, list the others, exit 1.
#   --incomplete fail: merge nothing while any shard is incomplete, exit 1.
# Idempotent: fmp db merge skips shards already merged into DATASET (by content hash), and when
# every complete shard is already there the merge is not run at all, so DATASET stays
# byte-identical. Exit 0 only when every shard was complete and merged (or already was).
set -euo pipefail
SLURM_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=lib.sh
source "$SLURM_DIR/lib.sh"
FMP_LOG_TAG=merge

FMP=${FMP:-}
OUT=
SCENES=0
INCOMPLETE=skip
shards=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --fmp) FMP=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --scenes) SCENES=$2; shift 2 ;;
    --incomplete) INCOMPLETE=$2; shift 2 ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    -*) fmp_die "merge_shards.sh: unknown option '$1'" ;;
    *) shards+=("$1"); shift ;;
  esac
done
[[ -x $FMP ]] || fmp_die "--fmp '$FMP' is not an executable"
[[ -n $OUT ]] || fmp_die "--out is required"
[[ $INCOMPLETE == skip || $INCOMPLETE == fail ]] || fmp_die "--incomplete must be skip or fail, got '$INCOMPLETE'"
((${#shards[@]} > 0)) || fmp_die "no shards given"
OUT_ABS=$(realpath -m "$OUT")
mkdir -p "$(dirname "$OUT_ABS")"
# One merge into OUT at a time (a resubmitted merge job, a user's manual merge).
exec 8>"$OUT_ABS.lock"
flock 8 || fmp_die "cannot lock $OUT_ABS.lock"

complete=()
incomplete=0
for s in "${shards[@]}"; do
  if state=$(fmp_shard_state "$s" "$SCENES"); then
    complete+=("$(realpath "$s")")
    echo "  $s: $state"
  else
    incomplete=$((incomplete + 1))
    echo "  $s: $state"
  fi
done
echo "merge: ${#complete[@]} complete, $incomplete incomplete of ${#shards[@]} shard(s)"
if ((incomplete > 0)) && [[ $INCOMPLETE == fail ]]; then
  echo "merge: --incomplete fail: nothing merged; rerun the incomplete shards' tasks (see squeue/sacct) and merge again"
  exit 1
fi

# Shards that a merge run of OUT lists with the rows they have now: fmp db merge would skip them
# as "already merged" (by content hash), so leave them out and write no empty merge run. A
# shard listed with other row counts is passed on, and fmp db merge refuses it loudly.
todo=("${complete[@]}")
if [[ -s $OUT_ABS && ${#complete[@]} -gt 0 ]]; then
  merged=$("$FMP" -q db query "$OUT_ABS" "SELECT DISTINCT json_extract(s.value, '\$.path') || ' ' ||
      json_extract(s.value, '\$.rows.runs') || ' ' || json_extract(s.value, '\$.rows.problems') || ' ' ||
      json_extract(s.value, '\$.rows.trajectories') FROM runs r, json_each(json_extract(r.settings_json, '\$.shards')) s
      WHERE r.kind = 'merge'" --csv | tail -n +2)
  todo=()
  for s in "${complete[@]}"; do
    read -r _ _ _ np _ nt nr _ <<<"$(fmp_shard_counts "$s")"
    grep -qxF -- "$s $nr $np $nt" <<<"$merged" || todo+=("$s")
  done
  if ((${#todo[@]} == 0)); then
    echo "merge: all ${#complete[@]} complete shard(s) are already in $OUT; nothing to do"
  fi
fi

rc=0
if ((${#todo[@]} > 0)); then
  "$FMP" db merge "$OUT_ABS" "${todo[@]}" || rc=$?
fi
if ((rc != 0)); then
  echo "merge: fmp db merge exited with $rc (see the skipped lines above)"
  exit "$rc"
fi
((incomplete == 0)) || { echo "merge: $incomplete incomplete shard(s) left out; rerun their tasks, then merge again"; exit 1; }
exit 0
