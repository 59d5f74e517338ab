#!/usr/bin/env bash
# Clean shutdown: SIGTERM to fmp generate, fmp expert and fmp eval mid-run. Each exits with 143,
# marks its run interrupted, leaves a sound database without half-written items, and a rerun of
# the same command completes the work with the exact row counts.
# Usage: signal_test.sh FMP SPEC
set -uo pipefail
FMP=$1
SPEC=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "signal_test: $*" >&2; exit 1; }
q() { "$FMP" -q db query "$1" "$2" --csv 2>/dev/null | tail -n 1; }

# Starts "$@" in the background, waits until SQL $2 on db $1 returns > 0, sends SIGTERM, and
# checks the exit status 143.
stop_when() {
  local db=$1 sql=$2 label=$3
  shift 3
  "$@" >"$dir/$label.out" 2>"$dir/$label.err" &
  local pid=$! n=0
  for _ in $(seq 1 600); do
    kill -0 "$pid" 2>/dev/null || fail "$label finished before it could be stopped (make the job longer)"
    n=$(q "$db" "$sql")
    [[ -n $n && $n -gt 0 ]] && break
    sleep 0.1
  done
  kill -TERM "$pid"
  wait "$pid"
  local rc=$?
  [[ $rc == 143 ]] || fail "$label: exit status $rc after SIGTERM, expected 143: $(tail -c 400 "$dir/$label.err")"
  grep -q "interrupted by SIGTERM" "$dir/$label.err" || fail "$label: no interruption message: $(tail -c 400 "$dir/$label.err")"
  [[ $(q "$db" "PRAGMA integrity_check") == ok ]] || fail "$label: integrity_check failed"
}

# generate: stopped after its first scenes; every stored scene has its problems.
N=150
stop_when "$dir/g.db" "SELECT count(*) FROM scenes" generate \
  "$FMP" generate --spec "$SPEC" --scenes $N --problems-per-scene 1 --seed 5 --out "$dir/g.db"
[[ $(q "$dir/g.db" "SELECT count(*) FROM runs WHERE kind = 'generate' AND status = 'interrupted'") == 1 ]] ||
  fail "generate: its run is not interrupted"
scenes=$(q "$dir/g.db" "SELECT count(*) FROM scenes")
((scenes >= 1 && scenes < N)) || fail "generate: $scenes scenes after the stop"
[[ $(q "$dir/g.db" "SELECT count(*) FROM scenes s WHERE NOT EXISTS (SELECT 1 FROM problems p WHERE p.scene_id = s.id)") == 0 ]] ||
  fail "generate: a scene without its problems"
"$FMP" -q generate --spec "$SPEC" --scenes $N --problems-per-scene 1 --seed 5 --out "$dir/g.db" || fail "generate: the rerun failed"
[[ $(q "$dir/g.db" "SELECT count(*) FROM scenes") == "$N" ]] || fail "generate: the rerun did not complete $N scenes"

"$FMP" -q generate --spec "$SPEC" --scenes 80 --problems-per-scene 2 --seed 6 --out "$dir/s.db" || fail "generate for the expert failed"
problems=$(q "$dir/s.db" "SELECT count(*) FROM problems")

# expert: stopped after its first trajectory; the rerun solves exactly the rest.
stop_when "$dir/s.db" "SELECT count(*) FROM trajectories" expert "$FMP" expert --db "$dir/s.db" --workers 2
[[ $(q "$dir/s.db" "SELECT count(*) FROM runs WHERE kind = 'expert' AND status = 'interrupted'") == 1 ]] ||
  fail "expert: its run is not interrupted"
done_before=$(q "$dir/s.db" "SELECT count(DISTINCT problem_id) FROM trajectories")
((done_before < problems)) || fail "expert: finished everything before the stop"
"$FMP" -q expert --db "$dir/s.db" --workers 2 || fail "expert: the rerun failed"
[[ $(q "$dir/s.db" "SELECT count(*) FROM trajectories") == "$problems" ]] ||
  fail "expert: $(q "$dir/s.db" "SELECT count(*) FROM trajectories") trajectory rows for $problems problems after the rerun"

# eval: stopped after its first result row; the rerun writes exactly the rest. BIT* uses its
# whole --time-limit: 3 s a task keeps the job (12 tasks, 2 workers) running well past the
# first row even when the polling queries are slow (AddressSanitizer).
"$FMP" -q suite make --name sig --out "$dir/suite.db" --per-family 2 --seed 4 || fail "suite make failed"
tasks=$(q "$dir/suite.db" "SELECT problem_count FROM suites")
stop_when "$dir/r.db" "SELECT count(*) FROM eval_results" eval \
  "$FMP" eval --suite "$dir/suite.db" --planner bitstar --time-limit 3 --results "$dir/r.db" --workers 2
[[ $(q "$dir/r.db" "SELECT count(*) FROM runs WHERE kind = 'eval' AND status = 'interrupted'") == 1 ]] ||
  fail "eval: its run is not interrupted"
"$FMP" -q eval --suite "$dir/suite.db" --planner bitstar --time-limit 3 --results "$dir/r.db" --workers 2 || fail "eval: the rerun failed"
[[ $(q "$dir/r.db" "SELECT count(*) FROM eval_results") == "$tasks" ]] || fail "eval: not $tasks rows after the rerun"
echo "signal_test: ok ($scenes of $N scenes, $done_before of $problems trajectories before the stops)"
