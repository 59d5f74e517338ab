#!/usr/bin/env bash
# Builds the libFuzzer harnesses (fuzz/, clang, ASan + UBSan) in build-fuzz/, seeds each corpus
# from the shipped files, and runs every harness for --time seconds. An input slower than 1 s,
# a crash, a leak or a sanitizer report fails the run; its input is kept in build-fuzz/artifacts/.
# Usage: scripts/fuzz.sh [--time SECONDS] [--jobs N] [--timeout SECONDS] [--only NAME ...]
#   NAME: spec moveit urdf model blob db (default: all). The corpora in build-fuzz/corpus/ grow
#   from run to run; build-fuzz/fuzz-report.txt gets each harness's executions, coverage, CPU time
#   and slowest input. --timeout (default 1) is the per-input limit that counts as a hang; with
#   more harnesses than cores give it room, and inputs slower than 1 s are still kept
#   (artifacts/NAME-slow-unit-*) to be timed alone.
set -euo pipefail
cd "$(dirname "$0")/.."

TIME=60
JOBS=$(nproc)
TIMEOUT=1
ALL=(spec moveit urdf model blob db)
ONLY=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --time) TIME=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    --timeout) TIMEOUT=$2; shift 2 ;;
    --only) shift; while [[ $# -gt 0 && $1 != --* ]]; do ONLY+=("$1"); shift; done ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "fuzz.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
((${#ONLY[@]})) || ONLY=("${ALL[@]}")
for n in "${ONLY[@]}"; do
  [[ " ${ALL[*]} " == *" $n "* ]] || { echo "fuzz.sh: unknown harness '$n' (choose from ${ALL[*]})" >&2; exit 2; }
done
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ is missing (scripts/setup.sh installs clang)" >&2; exit 1; }

B=build-fuzz
if [[ ! -f $B/build.ninja ]]; then
  CC=clang CXX=clang++ cmake -S . -B $B -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFMP_FUZZ=ON \
    -DFMP_BUILD_TESTS=OFF -DFMP_BUILD_BENCH=OFF >/dev/null
fi
targets=()
for n in "${ONLY[@]}"; do targets+=("${n}_fuzz"); done
cmake --build $B -j "$(nproc)" --target "${targets[@]}"

# Seed corpora (once; libFuzzer adds what it finds).
seed() { [[ -d $B/corpus/$1 ]] && [[ -n $(ls -A "$B/corpus/$1") ]]; }
mkdir -p $B/corpus $B/artifacts
if ! seed spec; then
  mkdir -p $B/corpus/spec
  cp scenes/specs/*.json scenes/heldout/*.json tests/data/specs/*.json $B/corpus/spec/
fi
if ! seed urdf; then
  mkdir -p $B/corpus/urdf
  for f in robots/*/*.urdf tests/data/robots/*.urdf; do cp "$f" "$B/corpus/urdf/$(basename "$(dirname "$f")")-$(basename "$f")"; done
fi
if ! seed moveit; then
  # The harness's first byte picks the reader: even = planning scene, odd = request.
  mkdir -p $B/corpus/moveit
  for f in tests/data/moveit/*.yaml; do
    if [[ $(basename "$f") == *request* ]]; then k=1; else k=0; fi
    { printf '%s' "$k"; cat "$f"; } >"$B/corpus/moveit/$(basename "$f")"
  done
fi
if ! seed blob; then
  # Shape JSON, a NUL byte, the little-endian bytes: a pose, points, faces, a matrix.
  mkdir -p $B/corpus/blob
  python3 - "$B/corpus/blob" <<'EOF'
import struct, sys
d = sys.argv[1]
def write(name, shape, fmt, values):
    open(f"{d}/{name}", "wb").write(shape.encode() + b"\0" + struct.pack("<" + fmt * len(values), *values))
write("pose", "[4,4]", "d", [1, 0, 0, 0.5, 0, 1, 0, 0, 0, 0, 1, 0.2, 0, 0, 0, 1])
write("points", "[3,3]", "f", [0.1, 0.2, 0.3, -1, 0, 1, 2.5, 0, -0.5])
write("faces", "[2,3]", "i", [0, 1, 2, 2, 1, 3])
write("matrix", "[2,3]", "d", [1, 2, 3, 4, 5, 6])
write("vector", "[6]", "d", [0, -1.5, 1.5, 0, 0.5, 0])
EOF
fi
if ! seed db || ! seed model; then
  FMP=build/cli/fmp
  [[ -x $FMP ]] || { echo "fuzz.sh: the db and model corpora are made with $FMP: build it first (scripts/setup.sh)" >&2; exit 1; }
  tmp=$(mktemp -d)
  "$FMP" -q generate --spec tests/data/specs/mini_table.json --scenes 2 --problems-per-scene 2 --points 64 --seed 3 --out "$tmp/d.db"
  "$FMP" -q expert --db "$tmp/d.db"
  if ! seed model; then
    mkdir -p $B/corpus/model
    # A tiny network: the seed should be small, not good.
    echo '{"d_model":16,"heads":2,"layers":1,"ff":32,"head_hidden":32,"scene_points":64,"scene_sa1_centers":16,"scene_tokens":4,"robot_points":64}' >"$tmp/tiny.json"
    "$FMP" -q train --db "$tmp/d.db" --out "$B/corpus/model/tiny.pt" --steps 2 --batch 4 --scenes-per-batch 1 --threads 1 \
      --model-config "$tmp/tiny.json"
    rm -f "$B/corpus/model/tiny.pt.ckpt"
  fi
  if ! seed db; then
    mkdir -p $B/corpus/db
    # One file, no WAL beside it (the harness opens its input read-only).
    python3 -c "import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); c.execute('PRAGMA journal_mode=DELETE'); c.execute('VACUUM'); c.close()" "$tmp/d.db"
    cp "$tmp/d.db" $B/corpus/db/mini.db
  fi
  rm -rf "$tmp"
fi

# Inputs that once crashed or hung a harness stay in its corpus (fuzz/regressions/NAME/).
for n in "${ONLY[@]}"; do
  if [[ -d fuzz/regressions/$n ]]; then cp -n fuzz/regressions/$n/* "$B/corpus/$n/"; fi
done

# Run: each harness alone for TIME s, JOBS at once; a finding ends it at once.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
run() {
  local n=$1
  local t0
  t0=$(date +%s)
  touch "$B/$n.start"  # the report counts this run's slow inputs: those newer than this file
  # The harness's user + system CPU seconds go to NAME.cpu (several harnesses may share a core).
  local rc=0
  TIMEFORMAT="%U %S"
  { time "$B/fuzz/${n}_fuzz" "$B/corpus/$n" -max_total_time="$TIME" -timeout="$TIMEOUT" \
    -report_slow_units=1 -rss_limit_mb=4096 -print_final_stats=1 \
    -artifact_prefix="$B/artifacts/$n-" >"$B/$n.log" 2>&1; } 2>"$B/$n.cpu" || rc=$?
  echo "$(($(date +%s) - t0))" >"$B/$n.wall"
  return $rc
}
pids=() names=()
status=0
for n in "${ONLY[@]}"; do
  while (($(jobs -rp | wc -l) >= JOBS)); do wait -n || true; done
  echo "fuzz.sh: $n for $TIME s"
  run "$n" &
  pids+=($!) names+=("$n")
done
: >$B/fuzz-report.txt
for i in "${!pids[@]}"; do
  n=${names[$i]}
  if wait "${pids[$i]}"; then verdict=ok; else verdict=FAILED; status=1; fi
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$B/$n.log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$B/$n.log" | tail -n 1 | grep -o '[0-9]*' || echo "?")
  ft=$(grep -o 'ft: [0-9]*' "$B/$n.log" | tail -n 1 | grep -o '[0-9]*' || echo "?")
  slowest=$(grep -o 'stat::slowest_unit_time_sec: *[0-9]*' "$B/$n.log" | grep -o '[0-9]*$' || echo "?")
  rss=$(grep -o 'stat::peak_rss_mb: *[0-9]*' "$B/$n.log" | grep -o '[0-9]*$' || echo "?")
  cpu=$(awk '{printf "%.0f", $1 + $2}' "$B/$n.cpu" 2>/dev/null || echo "?")
  line="$n: $verdict, $execs executions in $(cat "$B/$n.wall" 2>/dev/null || echo "?") s ($cpu CPU s), coverage $cov edges, $ft features, corpus $(ls "$B/corpus/$n" | wc -l) inputs, slowest input $slowest s, peak RSS $rss MB, $(find "$B/artifacts" -name "$n-slow-unit-*" -newer "$B/$n.start" | wc -l) inputs over 1 s"
  echo "$line" | tee -a $B/fuzz-report.txt
  if [[ $verdict != ok ]]; then
    grep -E "ERROR|SUMMARY|Test unit written|timeout after|terminate called|what\(\)" "$B/$n.log" | head -n 8 >&2 || true
  fi
done
exit $status
