#!/usr/bin/env bash
# A shard written before schema v9 (its hashes bare digits): this build migrates it in place and
# redoes nothing. Its generate run resumes (and still refuses other settings), its expert job finds
# every problem solved, and the rows' hashes now read "fnv1a64:<hex>". The pre-v9 shard is this
# build's own shard with its hashes stripped back to the digits, as older builds wrote them.
# Usage: upgrade_test.sh FMP SPEC
set -uo pipefail
FMP=$1
SPEC=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "upgrade_test: $*" >&2; exit 1; }
q() { "$FMP" -q db query "$1" "$2" --format csv | tail -n 1; }
gen() {
  "$FMP" -q generate --spec "$SPEC" --scenes 2 --problems-per-scene 2 --points "${1:-128}" --seed 5 \
    --placement-tries 150 --out "$dir/s.db"
}
expert=("$FMP" -q expert --db "$dir/s.db" --workers 1 --timeout 3)

gen 2>"$dir/err" || fail "generate failed: $(cat "$dir/err")"
"${expert[@]}" 2>"$dir/err" || fail "expert failed: $(cat "$dir/err")"
rows_before=$(q "$dir/s.db" "SELECT (SELECT count(*) FROM scenes) || ' ' || (SELECT count(*) FROM trajectories) || ' ' || (SELECT count(*) FROM robots) || ' ' || (SELECT count(*) FROM specs)")
[[ $(q "$dir/s.db" "SELECT count(*) FROM trajectories WHERE config_hash LIKE 'fnv1a64:%'") -gt 0 ]] ||
  fail "no expert rows with a prefixed config hash"

python3 - "$dir/s.db" <<'PY' || fail "cannot make the pre-v9 shard"
import sqlite3, sys
con = sqlite3.connect(sys.argv[1])
strip = lambda col: f"{col} = substr({col}, 9)"
con.executescript(f"""
UPDATE robots SET {strip('urdf_hash')};
UPDATE robots SET meshes_json = replace(meshes_json, '"hash":"fnv1a64:', '"hash":"') WHERE meshes_json IS NOT NULL;
UPDATE specs SET {strip('hash')};
UPDATE trajectories SET {strip('config_hash')} WHERE config_hash LIKE 'fnv1a64:%';
UPDATE runs SET settings_json = json_set(settings_json,
  '$.spec_hash', substr(json_extract(settings_json, '$.spec_hash'), 9),
  '$.urdf_hash', substr(json_extract(settings_json, '$.urdf_hash'), 9)) WHERE kind = 'generate';
PRAGMA user_version = 8;
""")
con.commit()
PY
[[ $(python3 -c 'import sqlite3,sys; print(sqlite3.connect(sys.argv[1]).execute("SELECT count(*) FROM robots WHERE length(urdf_hash) = 16").fetchone()[0])' "$dir/s.db") == 1 ]] ||
  fail "the shard is not pre-v9"

# The generate run resumes: nothing new. Other settings are still refused (the resume check found
# the old run by its bare spec hash).
gen 2>"$dir/err" || fail "the resumed generate failed: $(cat "$dir/err")"
[[ $(q "$dir/s.db" "PRAGMA user_version") == 9 ]] || fail "the shard was not migrated to v9"
if gen 64 2>"$dir/err"; then fail "a resume with other settings was accepted"; fi
grep -q "made with /points = 128; this run asks for 64" "$dir/err" || fail "unexpected message: $(cat "$dir/err")"
# The expert job finds every problem done.
"${expert[@]}" 2>"$dir/err" || fail "the resumed expert failed: $(cat "$dir/err")"
rows_after=$(q "$dir/s.db" "SELECT (SELECT count(*) FROM scenes) || ' ' || (SELECT count(*) FROM trajectories) || ' ' || (SELECT count(*) FROM robots) || ' ' || (SELECT count(*) FROM specs)")
[[ $rows_after == "$rows_before" ]] || fail "rows changed on resume: scenes trajectories robots specs $rows_before -> $rows_after"
# Every stored hash in the one spelling.
for sql in "SELECT count(*) FROM robots WHERE urdf_hash NOT LIKE 'fnv1a64:%'" \
  "SELECT count(*) FROM specs WHERE hash NOT LIKE 'fnv1a64:%'" \
  "SELECT count(*) FROM trajectories WHERE config_hash NOT LIKE 'fnv1a64:%'" \
  "SELECT count(*) FROM robots, json_each(robots.meshes_json) m WHERE json_extract(m.value, '$.hash') NOT LIKE 'fnv1a64:%'"; do
  [[ $(q "$dir/s.db" "$sql") == 0 ]] || fail "a bare hash is left: $sql"
done
echo "upgrade_test: ok ($rows_after scenes trajectories robots specs)"
