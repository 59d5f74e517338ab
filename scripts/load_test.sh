#!/usr/bin/env bash
# Load test of fmp eval (issue 16): RRT-Connect with W worker processes on a generated suite of
# >= 1,000 tasks, the resident memory of the fmp process tree sampled every second.
# Usage: scripts/load_test.sh [--out DIR] [--per-family N] [--workers W]
# Prints tasks, rows, throughput and RSS at start, middle and end; DIR keeps the databases and
# rss.csv (seconds, total RSS in MiB of fmp and its workers). Resumable: rerun to finish a suite.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=work/load_test
PER_FAMILY=170
WORKERS=2
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) OUT="$2"; shift 2 ;;
    --per-family) PER_FAMILY="$2"; shift 2 ;;
    --workers) WORKERS="$2"; shift 2 ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "load_test.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
FMP=build/cli/fmp
[[ -x $FMP ]] || { echo "load_test.sh: $FMP is missing; run scripts/setup.sh first" >&2; exit 1; }
mkdir -p "$OUT"
"$FMP" -q suite make --name load --out "$OUT/suite.db" --per-family "$PER_FAMILY" --seed 3
rm -f "$OUT/res.db" "$OUT/res.db-wal" "$OUT/res.db-shm"
start=$(date +%s.%N)
elapsed() { awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}'; }
"$FMP" -q eval --suite "$OUT/suite.db" --planner rrtc --results "$OUT/res.db" --workers "$WORKERS" &
pid=$!
echo "seconds,rss_mib" >"$OUT/rss.csv"
while kill -0 "$pid" 2>/dev/null; do
  # The eval process and its worker processes (children).
  rss=$(ps -o rss= --pid "$pid" --ppid "$pid" 2>/dev/null | awk '{s += $1} END {printf "%.1f", s / 1024}')
  echo "$(elapsed),$rss" >>"$OUT/rss.csv"
  sleep 1
done
wait "$pid"
wall=$(elapsed)
tasks=$("$FMP" -q db query "$OUT/suite.db" "SELECT problem_count FROM suites WHERE name = 'load'" --csv | tail -n 1)
rows=$("$FMP" -q db query "$OUT/res.db" "SELECT count(*) FROM eval_results" --csv | tail -n 1)
ok=$("$FMP" -q db query "$OUT/res.db" "SELECT printf('%.1f', 100.0 * avg(success_5cm)) FROM eval_results" --csv | tail -n 1)
n=$(($(wc -l <"$OUT/rss.csv") - 1))
rss_at() { sed -n "$(($1 + 1))p" "$OUT/rss.csv" | cut -d, -f2; }
echo "tasks $tasks, rows $rows (lost $((tasks - rows))), SR $ok %, wall ${wall} s, $(awk -v r="$rows" -v w="$wall" 'BEGIN {printf "%.1f", r / w}') tasks/s"
# Start: the third sample (the workers have loaded the robot and the suite by then).
echo "RSS (MiB, fmp + workers): start $(rss_at 3), middle $(rss_at $((n / 2))), end $(rss_at $((n - 1))), peak $(cut -d, -f2 "$OUT/rss.csv" | sort -n | tail -n 1), samples $n"
