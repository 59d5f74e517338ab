#!/usr/bin/env bash
# The policy on a GPU against the CPU, in one run: builds fmp against a CUDA LibTorch (for
# example the one a PyTorch installation bundles), trains a few hundred steps on each device from
# the same tiny dataset, and times FMP-100 with the shipped ur5e-fmp on each device on the same
# small held-out suite. Writes OUT/gpu_check.json and prints a table.
# Usage: scripts/gpu_check.sh [--torch-prefix DIR] [--build DIR] [--fmp PATH] [--out DIR]
#          [--steps N] [--tasks-per-family K]
#   --torch-prefix DIR  CMake prefix of a LibTorch with CUDA (default: what
#                       `python3 -c "import torch; print(torch.utils.cmake_prefix_path)"` prints);
#                       the build with Debian's LibTorch stays the project's default
#   --build DIR         build folder for that configuration (default build-cuda)
#   --fmp PATH          use this fmp binary instead of building one (its LibTorch decides whether
#                       CUDA is there)
#   --out DIR           where the data, models and results go (default work/gpu-check)
#   --steps N           training steps per device (default 300)
#   --tasks-per-family  held-out tasks per family for the timing (default 3: 18 tasks)
# Without a usable CUDA device the GPU half is skipped and the JSON says so ("cuda": false): the
# CPU half still runs, so the script is checked on machines without a GPU too.
set -euo pipefail
cd "$(dirname "$0")/.."
PREFIX="" BUILD=build-cuda FMP="" OUT=work/gpu-check STEPS=300 PER_FAMILY=3
die() { echo "gpu_check.sh: $*" >&2; exit 2; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --torch-prefix) PREFIX=$2; shift 2 ;;
    --build) BUILD=$2; shift 2 ;;
    --fmp) FMP=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --steps) STEPS=$2; shift 2 ;;
    --tasks-per-family) PER_FAMILY=$2; shift 2 ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[[ $STEPS =~ ^[0-9]+$ ]] && ((STEPS > 0)) || die "--steps must be a positive integer, got '$STEPS'"
[[ $PER_FAMILY =~ ^[0-9]+$ ]] && ((PER_FAMILY > 0)) ||
  die "--tasks-per-family must be a positive integer, got '$PER_FAMILY'"
mkdir -p "$OUT"

if [[ -z $FMP ]]; then
  if [[ -z $PREFIX ]]; then
    PREFIX=$(python3 -c "import torch; print(torch.utils.cmake_prefix_path)" 2>/dev/null) ||
      die "no --torch-prefix and no python3 torch to ask for one"
  fi
  [[ -d $PREFIX ]] || die "--torch-prefix '$PREFIX' is not a folder"
  echo "== build: $BUILD against LibTorch in $PREFIX"
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$PREFIX" \
    -DFMP_BUILD_PYTHON=OFF -DFMP_BUILD_BENCH=OFF -DFMP_BUILD_TESTS=OFF >"$OUT/configure.log" 2>&1 ||
    die "configure failed (see $OUT/configure.log)"
  cmake --build "$BUILD" --target fmp -j"$(nproc)" >"$OUT/build.log" 2>&1 ||
    die "build failed (see $OUT/build.log)"
  FMP=$BUILD/cli/fmp
fi
[[ -x $FMP ]] || die "--fmp '$FMP' is not an executable"

echo "== data: a tiny dataset and a small held-out suite"
bash scripts/dataset.sh --fmp "$FMP" --families "tabletop_clutter shelf_wide" --scenes 3 \
  --val-scenes 1 --problems 4 --shards 1 --workers 1 --out "$OUT/ds" >"$OUT/dataset.log" 2>&1 ||
  die "dataset failed (see $OUT/dataset.log)"
"$FMP" -q suite make --name gpu-check --per-family "$PER_FAMILY" --seed 5 --out "$OUT/suite.db" \
  >"$OUT/suite.log" 2>&1 || die "suite make failed (see $OUT/suite.log)"

# CUDA usable? fmp refuses a device its LibTorch has not, with that message; ask once.
problem=$("$FMP" -q db query "$OUT/suite.db" "SELECT min(id) FROM problems" --csv | tail -n 1)
cuda=true
if ! "$FMP" -q plan --model ur5e-fmp --db "$OUT/suite.db" --problem "$problem" --n 1 \
  --device cuda >"$OUT/cuda_probe.log" 2>&1; then
  grep -q "no usable CUDA device" "$OUT/cuda_probe.log" ||
    die "the CUDA probe failed (see $OUT/cuda_probe.log)"
  cuda=false
  echo "== no usable CUDA device with this LibTorch: the GPU half is skipped"
fi
devices=(cpu)
$cuda && devices+=(cuda)

json="{\"fmp\": \"$("$FMP" --version)\", \"cuda\": $cuda, \"steps\": $STEPS"
for d in "${devices[@]}"; do
  echo "== train $STEPS steps on $d"
  rm -f "$OUT/m_$d.pt" "$OUT/m_$d.pt.ckpt"
  t0=$(date +%s.%N)
  "$FMP" -q train --db "$OUT/ds/dataset.db" --out "$OUT/m_$d.pt" --steps "$STEPS" --batch 64 \
    --device "$d" --no-resume >"$OUT/train_$d.log" 2>&1 || die "training on $d failed (see $OUT/train_$d.log)"
  train_s=$(python3 -c "import time; print(round(time.time() - $t0, 2))")
  echo "== FMP-100 with ur5e-fmp on $d"
  rm -f "$OUT/r_$d.db"
  "$FMP" -q eval --suite "$OUT/suite.db" --results "$OUT/r_$d.db" --planner fmp-100 \
    --model ur5e-fmp --device "$d" --workers 1 >"$OUT/eval_$d.log" 2>&1 ||
    die "eval on $d failed (see $OUT/eval_$d.log)"
  read -r sr t < <("$FMP" -q db query "$OUT/r_$d.db" \
    "SELECT round(100.0 * avg(success_5cm), 1), round(avg(time_s), 4) FROM eval_results" --csv |
    tail -n 1 | tr ',' ' ')
  json+=", \"$d\": {\"train_s\": $train_s, \"fmp100_sr_pct\": $sr, \"fmp100_t_s\": $t}"
  printf '%-5s train %4s steps %8s s   FMP-100 SR %5s %%   T %s s/task\n' "$d" "$STEPS" \
    "$train_s" "$sr" "$t"
done
echo "$json}" >"$OUT/gpu_check.json"
echo "wrote $OUT/gpu_check.json"
