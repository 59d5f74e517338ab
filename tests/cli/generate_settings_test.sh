#!/usr/bin/env bash
# fmp generate --settings FILE: a run's stored settings remake its shard, flags beside the file
# override it, a setting the run never checked before (base clearance) refuses a resume, and a
# bad file is named.
# Usage: generate_settings_test.sh FMP SPEC
set -uo pipefail
FMP=$1
SPEC=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "generate_settings_test: $*" >&2; exit 1; }
q() { "$FMP" -q db query "$1" "$2" --format csv | tail -n 1; }

"$FMP" -q generate --spec "$SPEC" --scenes 2 --problems-per-scene 2 --points 128 --seed 5 \
  --placement-tries 150 --out "$dir/a.db" 2>"$dir/err" || fail "generate failed: $(cat "$dir/err")"
q "$dir/a.db" "SELECT settings_json FROM runs WHERE kind = 'generate'" | python3 -c \
  'import csv,json,sys; print(json.dumps(json.loads(next(csv.reader(sys.stdin))[0])))' >"$dir/run.json" ||
  fail "cannot read the run's settings"
grep -q '"base_clearance_m": 0.2' "$dir/run.json" || fail "the run does not store base_clearance_m: $(cat "$dir/run.json")"
grep -q '"settings_hash": "fnv1a64:' "$dir/run.json" || fail "the run does not store settings_hash"

# The stored settings alone (without --points, --seed, ...) make the same rows in a new shard.
"$FMP" -q generate --spec "$SPEC" --scenes 2 --settings "$dir/run.json" --out "$dir/b.db" 2>"$dir/err" ||
  fail "generate --settings failed: $(cat "$dir/err")"
for sql in "SELECT group_concat(seed || ':' || hex(points), ',') FROM scenes" \
  "SELECT group_concat(hex(start) || hex(goal), ',') FROM problems" \
  "SELECT json_extract(settings_json, '$.settings_hash') FROM runs WHERE kind = 'generate'"; do
  [[ $(q "$dir/a.db" "$sql") == $(q "$dir/b.db" "$sql") ]] || fail "rows differ: $sql"
done

# A flag beside the file wins over it.
"$FMP" -q generate --spec "$SPEC" --scenes 1 --settings "$dir/run.json" --points 64 --out "$dir/c.db" 2>"$dir/err" ||
  fail "generate --settings --points failed: $(cat "$dir/err")"
[[ $(q "$dir/c.db" "SELECT json_extract(settings_json, '$.points') FROM runs") == 64 ]] || fail "--points did not override the file"

# Resuming a.db with another base clearance is refused, naming it; with the file, it resumes.
python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); j["base_clearance_m"]=0.3; json.dump(j, open(sys.argv[2], "w"))' \
  "$dir/run.json" "$dir/wide.json"
if "$FMP" -q generate --spec "$SPEC" --scenes 3 --settings "$dir/wide.json" --out "$dir/a.db" 2>"$dir/err"; then
  fail "a resume with another base clearance was accepted"
fi
grep -q "made with /base_clearance_m = 0.2; this run asks for 0.3" "$dir/err" || fail "unexpected message: $(cat "$dir/err")"
"$FMP" -q generate --spec "$SPEC" --scenes 3 --settings "$dir/run.json" --out "$dir/a.db" 2>"$dir/err" ||
  fail "the resume with the run's own settings failed: $(cat "$dir/err")"
[[ $(q "$dir/a.db" "SELECT count(*) FROM scenes") == 3 ]] || fail "expected 3 scenes after the resume"

# A wrongly typed value names the file and the field.
echo '{"points": "many"}' >"$dir/bad.json"
if "$FMP" -q generate --spec "$SPEC" --scenes 1 --settings "$dir/bad.json" --out "$dir/d.db" 2>"$dir/err"; then
  fail "a bad settings file was accepted"
fi
grep -q "$dir/bad.json: /points: expected number, got \"many\"" "$dir/err" || fail "unexpected message: $(cat "$dir/err")"
[[ ! -e $dir/d.db ]] || [[ $(q "$dir/d.db" "SELECT count(*) FROM scenes") == 0 ]] || fail "a refused run wrote scenes"
echo "generate_settings_test: ok"
