#!/usr/bin/env bash
# A large, diverse training dataset on one machine: many scenes over every training family,
# few problems per scene, a validation split by scene, progress with ETA, resumable.
# Usage: scripts/dataset.sh [--out DIR] [--scenes N] [--val-scenes V] [--problems M]
#          [--shards S] [--workers W] [--seed X] [--timeout T] [--families "f1 f2 ..."]
#          [--robot NAME | --urdf PATH] [--fmp PATH] [--no-expert] [-- extra fmp expert flags]
#   --out DIR         where everything goes (default work/dataset): shards/, logs/, dataset.db,
#                     dataset.json (the settings and code version of the run)
#   --scenes N        training scenes per family (default 185: 12 families -> 2,220 scenes;
#                     the generator keeps about 9 of 10 problems, so about 21 k problems)
#   --val-scenes V    validation scenes per family, in their own shards with split 'val' (default 8)
#   --problems M      start/goal problems per scene (default 10; the generator may keep fewer)
#   --shards S        training shards per family (default 10); a shard is the unit of parallel
#                     work and of resume
#   --workers W       shards worked on at once, one core each (default: nproc)
#   --seed X          training shard k of family f is generated with seed X + 1000 f + k, its
#                     validation shards with X + 1000 f + 500 + k (default 20000)
#   --timeout T       fmp expert --timeout per problem, seconds (default 5)
#   --families "..."  training spec names of scenes/specs/ (default: all of them)
#   --robot NAME      a robot fmp ships, robots/NAME/NAME.urdf with its config (e.g. panda)
#   --urdf PATH       any robot URDF (its <name>.fmp.json config beside it, if any; default: fmp's
#                     UR5e). The shards store the robot; fmp expert and fmp train read it there
#   --fmp PATH        the fmp binary (default build/cli/fmp)
#   --no-expert       generate the shards only
#   -- ...            passed to every fmp expert call
# Resume: run the same command again. fmp generate skips the scenes a shard already holds and
# fmp expert the problems that already have a row, so a kill loses at most the items in flight;
# shards already complete are not touched, and dataset.db is rebuilt from the shards only when one
# changed. dataset.json (settings, code version, counts) and stats.txt (fmp db stats) describe it. Other settings into the same --out are
# refused (dataset.json records them). Held-out families (scenes/heldout/) are never used.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

OUT=work/dataset
SCENES=185
VAL_SCENES=8
PROBLEMS=10
SHARDS=10
WORKERS=$(nproc)
SEED=20000
TIMEOUT=5
FAMILIES=""
FMP=build/cli/fmp
URDF=""
EXPERT=1
EXTRA=()
die() { echo "dataset.sh: $*" >&2; exit 2; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) OUT=$2; shift 2 ;;
    --scenes) SCENES=$2; shift 2 ;;
    --val-scenes) VAL_SCENES=$2; shift 2 ;;
    --problems) PROBLEMS=$2; shift 2 ;;
    --shards) SHARDS=$2; shift 2 ;;
    --workers) WORKERS=$2; shift 2 ;;
    --seed) SEED=$2; shift 2 ;;
    --timeout) TIMEOUT=$2; shift 2 ;;
    --families) FAMILIES=$2; shift 2 ;;
    --fmp) FMP=$2; shift 2 ;;
    --robot)
      [[ -f robots/$2/$2.urdf ]] || die "--robot '$2': no robots/$2/$2.urdf (robots fmp ships: $(ls robots | tr '\n' ' '))"
      URDF=robots/$2/$2.urdf; shift 2 ;;
    --urdf) URDF=$2; shift 2 ;;
    --no-expert) EXPERT=0; shift ;;
    --) shift; EXTRA=("$@"); break ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
for v in SCENES PROBLEMS SHARDS WORKERS SEED; do
  [[ ${!v} =~ ^[0-9]+$ ]] && ((${!v} > 0)) || die "--${v,,} must be a positive integer, got '${!v}'"
done
[[ $VAL_SCENES =~ ^[0-9]+$ ]] || die "--val-scenes must be a non-negative integer, got '$VAL_SCENES'"
((SHARDS <= SCENES)) || die "--shards ($SHARDS) must not exceed --scenes ($SCENES)"
[[ -x $FMP ]] || die "--fmp '$FMP' is not an executable (build first: bash scripts/setup.sh)"
FMP=$(realpath "$FMP")
if [[ -n $URDF ]]; then
  [[ -f $URDF ]] || die "--urdf '$URDF': no such file"
  URDF=$(realpath --relative-base="$ROOT" "$URDF")  # inside the tree: relative, so a clone resumes
fi
command -v sqlite3 >/dev/null || die "sqlite3 is needed for progress (apt-get install sqlite3, or run scripts/setup.sh)"
if [[ -z $FAMILIES ]]; then
  FAMILIES=$(for f in scenes/specs/*.json; do basename "$f" .json; done | tr '\n' ' ')
fi
read -r -a families <<<"$FAMILIES"
for f in "${families[@]}"; do
  [[ -f scenes/specs/$f.json ]] || die "--families: no training spec scenes/specs/$f.json (held-out families are not allowed)"
done
for f in "${families[@]}"; do "$FMP" -q spec validate "scenes/specs/$f.json" >/dev/null || die "scenes/specs/$f.json does not validate"; done

mkdir -p "$OUT/shards" "$OUT/logs"
OUT=$(realpath "$OUT")
settings=$(printf '{"families":"%s","scenes":%d,"val_scenes":%d,"problems":%d,"shards":%d,"seed":%d,"timeout":%s,"expert_args":"%s"%s}' \
  "${families[*]}" "$SCENES" "$VAL_SCENES" "$PROBLEMS" "$SHARDS" "$SEED" "$TIMEOUT" "${EXTRA[*]:-}" \
  "${URDF:+,\"urdf\":\"$URDF\"}")  # fmp's UR5e writes no urdf key: older runs still resume
if [[ -f $OUT/settings.json ]]; then
  [[ $(cat "$OUT/settings.json") == "$settings" ]] || die "$OUT was made with other settings:
  there: $(cat "$OUT/settings.json")
  now:   $settings
  use another --out, or the same flags to resume"
else
  echo "$settings" >"$OUT/settings.json"
fi

# The shard list: "path spec scenes seed split" per line.
jobs_file=$OUT/shards.txt
: >"$jobs_file"
for fi in "${!families[@]}"; do
  f=${families[$fi]}
  for ((k = 0; k < SHARDS; k++)); do
    n=$((SCENES / SHARDS + (k < SCENES % SHARDS ? 1 : 0)))
    printf '%s/shards/%s-train-%02d.db scenes/specs/%s.json %d %d train\n' "$OUT" "$f" "$k" "$f" "$n" $((SEED + 1000 * fi + k)) >>"$jobs_file"
  done
  if ((VAL_SCENES > 0)); then
    printf '%s/shards/%s-val-00.db scenes/specs/%s.json %d %d val\n' "$OUT" "$f" "$f" "$VAL_SCENES" $((SEED + 1000 * fi + 500)) >>"$jobs_file"
  fi
done
n_shards=$(wc -l <"$jobs_file")
total_scenes=$(awk '{s += $3} END {print s}' "$jobs_file")
echo "dataset.sh: ${#families[@]} families, $n_shards shards, $total_scenes scenes x $PROBLEMS problems, $WORKERS at once -> $OUT"

# Progress: rows over all shards, every 30 s, with the rate since this run began and an ETA.
counts() {  # prints "scenes problems done trajectories" summed over the shards that exist
  local s=0 p=0 d=0 t=0 db row
  for db in "$OUT"/shards/*.db; do
    [[ -s $db ]] || continue
    row=$(sqlite3 -cmd '.timeout 5000' "$db" "SELECT (SELECT count(*) FROM scenes), (SELECT count(*) FROM problems),
      (SELECT count(DISTINCT problem_id) FROM trajectories WHERE planner = 'expert'),
      (SELECT count(*) FROM trajectories WHERE planner = 'expert' AND status = 'success')" 2>/dev/null) || continue
    IFS='|' read -r a b c e <<<"$row"
    s=$((s + a)); p=$((p + b)); d=$((d + c)); t=$((t + e))
  done
  echo "$s $p $d $t"
}
hms() { printf '%d:%02d:%02d' $(($1 / 3600)) $(($1 / 60 % 60)) $(($1 % 60)); }
progress() {  # $1 = stage name; runs until killed
  local start=$SECONDS base s p d t
  read -r _ _ base _ <<<"$(counts)"
  while sleep 30; do
    read -r s p d t <<<"$(counts)"
    local el=$((SECONDS - start)) rate eta="?"
    if [[ $1 == generate ]]; then
      echo "  [generate $(hms $el)] $s / $total_scenes scenes, $p problems"
    else
      rate=$(awk -v n=$((d - base)) -v e=$el 'BEGIN { printf "%.2f", (e > 0 ? n / e : 0) }')
      if ((d > base)); then eta=$(hms $(((p - d) * el / (d - base)))); fi
      echo "  [expert $(hms $el)] $d / $p problems done, $t trajectories, $rate problems/s, ETA $eta"
    fi
  done
}

run_stage() {  # $1 = generate|expert
  progress "$1" &
  local mon=$!
  trap 'kill $mon 2>/dev/null || true' RETURN
  local rc=0
  # One shard per line; xargs appends the line's fields (db spec scenes seed split) to the script's $0.
  # shellcheck disable=SC2016
  STAGE=$1 xargs -P "$WORKERS" -L 1 bash -c '
    db=$1 spec=$2 scenes=$3 seed=$4 split=$5
    read -r -a extra <<<"$EXPERT_EXTRA"
    log=$OUT/logs/$(basename "$db" .db).$STAGE.log
    # A shard already complete for this stage (scripts/slurm/lib.sh: fmp_shard_state) is not
    # touched: a rerun of a finished dataset changes nothing, so the merge can be skipped too.
    source scripts/slurm/lib.sh
    fmp_shard_state "$db" "$scenes" "$STAGE" >/dev/null && exit 0
    if [[ $STAGE == generate ]]; then
      robot=()
      [[ -n $URDF ]] && robot=(--urdf "$URDF")
      "$FMP" -q generate --spec "$spec" --scenes "$scenes" --problems-per-scene "$PROBLEMS" --seed "$seed" --split "$split" "${robot[@]}" --out "$db" >>"$log" 2>&1
    else
      "$FMP" -q expert --db "$db" --workers 1 --timeout "$TIMEOUT" "${extra[@]}" >>"$log" 2>&1
    fi || { echo "dataset.sh: $STAGE failed on $db (see $log)" >&2; exit 1; }  # xargs goes on with the next shard
  ' shard <"$jobs_file" || rc=$?
  return $rc
}
EXPERT_EXTRA="${EXTRA[*]:-}"
export OUT FMP PROBLEMS TIMEOUT EXPERT_EXTRA URDF

stage_start=$SECONDS
echo "== generate: $total_scenes scenes (resumes: stored scenes are skipped) =="
run_stage generate || die "generation failed on the shard(s) listed above; the others are done. Fix the cause (see their logs) and rerun the same command to resume"
read -r s p _ _ <<<"$(counts)"
generate_s=$((SECONDS - stage_start))
echo "generate: $s scenes, $p problems in $(hms $generate_s)"

if ((EXPERT)); then
  stage_start=$SECONDS
  echo "== expert: one process per shard, $WORKERS at once (resumes: solved problems are skipped) =="
  run_stage expert || die "the expert failed on the shard(s) listed above (nothing merged); the others are done. Fix the cause (see their logs) and rerun the same command to resume"
  read -r s p d t <<<"$(counts)"
  expert_s=$((SECONDS - stage_start))
  echo "expert: $d / $p problems, $t verified trajectories in $(hms $expert_s)"

  echo "== merge into $OUT/dataset.db =="
  # Rebuilt from the shards (seconds) whenever one changed, so a resumed run never merges a
  # shard twice; left as it is (with the models rows training wrote into it) when none did.
  mapfile -t shard_paths < <(awk '{print $1}' "$jobs_file")
  if [[ -f $OUT/dataset.db && -z $(find "$OUT/shards" -name '*.db*' -newer "$OUT/dataset.db" | head -n 1) ]]; then
    echo "dataset.db is up to date with every shard: not merged again"
  else
    rm -f "$OUT/dataset.db.tmp" "$OUT/dataset.db.tmp-wal" "$OUT/dataset.db.tmp-shm"
    "$FMP" -q db merge "$OUT/dataset.db.tmp" "${shard_paths[@]}"
    rm -f "$OUT/dataset.db-wal" "$OUT/dataset.db-shm"
    mv "$OUT/dataset.db.tmp" "$OUT/dataset.db"
  fi
  "$FMP" db stats "$OUT/dataset.db" >"$OUT/stats.txt"
  head -n 30 "$OUT/stats.txt"
  cat >"$OUT/dataset.json" <<EOF
{"settings": $settings, "code_version": "$(git -C "$ROOT" describe --always --dirty 2>/dev/null || echo unknown)",
 "scenes": $s, "problems": $p, "trajectories": $t, "workers": $WORKERS,
 "this_call": {"generate_s": $generate_s, "expert_s": $expert_s}, "finished_at": "$(date -u +%Y-%m-%dT%H:%M:%SZ)"}
EOF
  echo "dataset.sh: done: $OUT/dataset.db ($t trajectories from $s scenes); train with:"
  echo "  $FMP train --db $OUT/dataset.db --out models/my-model.pt"
fi
