#!/usr/bin/env bash
# fmp -q prints nothing but errors on job commands; inspection commands still print their result.
# Usage: quiet_test.sh FMP SPEC
set -uo pipefail
FMP=$1
SPEC=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "quiet_test: $*" >&2; exit 1; }

# A job: nothing on stdout or stderr with -q; its summary without.
"$FMP" -q generate --spec "$SPEC" --scenes 1 --problems-per-scene 1 --seed 3 --out "$dir/a.db" >"$dir/out" 2>"$dir/err" ||
  fail "fmp -q generate failed: $(cat "$dir/err")"
[[ ! -s $dir/out ]] || fail "fmp -q generate printed on stdout: $(head -c 300 "$dir/out")"
[[ ! -s $dir/err ]] || fail "fmp -q generate printed on stderr: $(head -c 300 "$dir/err")"
"$FMP" generate --spec "$SPEC" --scenes 1 --problems-per-scene 1 --seed 3 --out "$dir/b.db" >"$dir/out" 2>"$dir/err" ||
  fail "fmp generate failed"
[[ -s $dir/out || -s $dir/err ]] || fail "fmp generate without -q printed nothing (the test would prove nothing)"
"$FMP" -q db merge "$dir/m.db" "$dir/a.db" >"$dir/out" 2>&1 || fail "fmp -q db merge failed"
[[ ! -s $dir/out ]] || fail "fmp -q db merge printed: $(head -c 300 "$dir/out")"

# OMPL's own console (BIT* warns whenever one is made) is quiet too.
"$FMP" -q suite make --name q --out "$dir/s.db" --per-family 1 --seed 2 >"$dir/out" 2>"$dir/err" || fail "fmp -q suite make failed: $(cat "$dir/err")"
"$FMP" -q eval --suite "$dir/s.db" --planner bitstar --time-limit 0.2 --limit 1 --results "$dir/r.db" >>"$dir/out" 2>>"$dir/err" ||
  fail "fmp -q eval failed: $(cat "$dir/err")"
[[ ! -s $dir/out && ! -s $dir/err ]] || fail "fmp -q suite make / eval printed: $(head -c 300 "$dir/out" "$dir/err")"

# An inspection command keeps its result.
n=$("$FMP" -q db query "$dir/a.db" "SELECT count(*) FROM scenes" --csv 2>"$dir/err" | tail -n 1)
[[ $n == 1 ]] || fail "fmp -q db query printed '$n', expected 1"
[[ ! -s $dir/err ]] || fail "fmp -q db query printed on stderr: $(cat "$dir/err")"

# Errors still reach stderr, with a non-zero exit.
if "$FMP" -q generate --spec "$dir/missing.json" --scenes 1 --out "$dir/c.db" >"$dir/out" 2>"$dir/err"; then
  fail "fmp -q generate with a missing spec succeeded"
fi
[[ -s $dir/err ]] || fail "fmp -q generate with a missing spec printed no error"
[[ ! -s $dir/out ]] || fail "fmp -q generate with a missing spec printed on stdout"
echo "quiet_test: ok"
