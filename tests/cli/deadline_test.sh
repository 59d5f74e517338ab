#!/usr/bin/env bash
# fmp eval stops a task at --task-timeout from inside the planner (threads mode: nothing is
# killed): a BIT* given 30 s and a 100-candidate policy roll-out of 4,096 steps (2 s) both end within
# the rule (the timeout + 10 %, at least 1 s) and are recorded `timeout`. The policy is checked
# between its calls and Euler steps, so one call must stay well under 1 s: 500 candidates take
# 1.7 s a call under AddressSanitizer, 100 about 0.35 s.
# Usage: deadline_test.sh FMP
set -uo pipefail
FMP=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "deadline_test: $*" >&2; exit 1; }

"$FMP" -q suite make --name d --out "$dir/s.db" --family shelf1 shelf3 --per-family 1 --seed 2 2>"$dir/err" ||
  fail "fmp suite make failed: $(cat "$dir/err")"

# check LABEL TIMEOUT: every row of the eval run LABEL is `timeout`, stopped within the rule.
check() {
  local label=$1 timeout=$2
  local rows
  rows=$("$FMP" -q db query "$dir/r.db" \
    "SELECT r.status || ' ' || r.time_s FROM eval_results r JOIN eval_runs e ON e.id = r.eval_run_id WHERE e.planner = '$label'" \
    --csv | tail -n +2)
  [[ -n $rows ]] || fail "$label: no rows"
  local limit
  limit=$(awk -v t="$timeout" 'BEGIN { d = 0.1 * t; if (d < 1) d = 1; print t + d }')
  while read -r status time; do
    [[ $status == timeout ]] || fail "$label: status '$status' (time $time s), expected timeout"
    awk -v t="$time" -v l="$limit" 'BEGIN { exit !(t <= l) }' || fail "$label: stopped after $time s, past $limit s"
    echo "deadline_test: $label stopped after $time s (task timeout $timeout s)"
  done <<<"$rows"
}

# --hard-deadline far away: the process kill is not what stops these tasks.
"$FMP" -q eval --suite "$dir/s.db" --results "$dir/r.db" --planner bitstar --time-limit 30 --task-timeout 1 \
  --isolation threads --hard-deadline 300 2>"$dir/err" || fail "fmp eval bitstar failed: $(cat "$dir/err")"
check bitstar 1
"$FMP" -q eval --suite "$dir/s.db" --results "$dir/r.db" --planner fmp-100 --model ur5e-fmp --rollout-steps 4096 --no-early-exit \
  --task-timeout 2 --isolation threads --hard-deadline 300 2>"$dir/err" || fail "fmp eval fmp-100 failed: $(cat "$dir/err")"
check fmp-100 2
echo "deadline_test: ok"
