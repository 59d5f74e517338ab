#!/usr/bin/env bash
# `fmp export ompl-benchmark` as a user runs it: a real eval's results file out as an OMPL
# benchmark database, read back with the sqlite3 shell; an existing --out is refused without
# --force, and a file without eval runs is refused naming it, writing nothing.
# Usage: ompl_benchmark_test.sh FMP
set -uo pipefail
FMP=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "ompl_benchmark_test: $*" >&2; exit 1; }
command -v sqlite3 >/dev/null || fail "the sqlite3 shell is missing (scripts/setup.sh installs it)"
q() { sqlite3 "$1" "$2" 2>"$dir/err" || fail "sqlite3 $1 '$2': $(cat "$dir/err")"; }

"$FMP" -q suite make --name q --out "$dir/s.db" --per-family 1 --seed 2 2>"$dir/err" || fail "suite make: $(cat "$dir/err")"
"$FMP" -q eval --suite "$dir/s.db" --planner rrtc --time-limit 0.5 --limit 3 --results "$dir/r.db" 2>"$dir/err" ||
  fail "eval: $(cat "$dir/err")"
families=$(q "$dir/r.db" "SELECT count(DISTINCT p.family) FROM eval_results r JOIN problems p ON p.id = r.problem_id")
results=$(q "$dir/r.db" "SELECT count(*) FROM eval_results")
[[ $results -ge 2 && $families -ge 2 ]] || fail "the eval wrote $results results in $families families; the test needs two families"

"$FMP" export ompl-benchmark --results "$dir/r.db" --out "$dir/b.db" >"$dir/out" 2>"$dir/err" || fail "export: $(cat "$dir/err")"
grep -q "$families experiment(s), 1 planner config(s), $results run(s)" "$dir/out" || fail "summary: $(cat "$dir/out")"
[[ $(q "$dir/b.db" "SELECT count(*) FROM experiments") == "$families" ]] || fail "experiments != families ($families)"
[[ $(q "$dir/b.db" "SELECT group_concat(name) FROM plannerConfigs") == rrtc ]] || fail "plannerConfigs: $(q "$dir/b.db" "SELECT * FROM plannerConfigs")"
[[ $(q "$dir/b.db" "SELECT count(*) FROM runs") == "$results" ]] || fail "runs != eval results ($results)"
# Each run carries its eval row's T and SR, exactly.
diff <(q "$dir/r.db" "SELECT id, time_s, success_5cm, length_rad FROM eval_results ORDER BY id") \
  <(q "$dir/b.db" "SELECT f.result_id, r.time, r.solved, r.solution_length FROM runs r JOIN fmp_runs f ON f.runid = r.id ORDER BY f.result_id") \
  >"$dir/diff" || fail "runs differ from eval_results: $(cat "$dir/diff")"
[[ $(q "$dir/b.db" "SELECT type FROM pragma_table_info('runs') WHERE name = 'solved'") == BOOLEAN ]] || fail "solved is not BOOLEAN"
[[ $(q "$dir/b.db" "SELECT description FROM enums WHERE name = 'status' AND value = 6") == "Exact solution" ]] || fail "status enum"

# An existing --out is kept unless --force.
if "$FMP" export ompl-benchmark --results "$dir/r.db" --out "$dir/b.db" >"$dir/out" 2>"$dir/err"; then
  fail "an existing --out was replaced without --force"
fi
grep -q "b.db: already exists" "$dir/err" || fail "refusal does not name the file: $(cat "$dir/err")"
"$FMP" -q export ompl-benchmark --results "$dir/r.db" --out "$dir/b.db" --force >/dev/null 2>"$dir/err" || fail "--force: $(cat "$dir/err")"
[[ $(q "$dir/b.db" "SELECT count(*) FROM runs") == "$results" ]] || fail "--force wrote another run count"

# A file without eval runs (the suite itself) is refused by name, and nothing is written.
if "$FMP" export ompl-benchmark --results "$dir/s.db" --out "$dir/none.db" >"$dir/out" 2>"$dir/err"; then
  fail "a file without eval runs was exported"
fi
grep -q "s.db: no eval results to export" "$dir/err" || fail "refusal does not say why: $(cat "$dir/err")"
ls "$dir" | grep -q "^none.db" && fail "a refused export left $(ls "$dir" | grep "^none.db")"
"$FMP" export ompl-benchmark --help | grep -q -- "--force" || fail "--help does not mention --force"
echo "ompl_benchmark_test: ok"
