#!/usr/bin/env bash
# Builds (incrementally) and runs the test suite; long tests (label "slow") only with --slow.
# Usage: scripts/test.sh [--sanitize] [--slow] [--slurm]   (--slurm: only the local Slurm cluster test)
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=build
SANITIZE=OFF
LABELS=(-LE slow)
while [[ $# -gt 0 ]]; do
  case "$1" in
    --sanitize) SANITIZE=ON; BUILD_DIR=build-asan; shift ;;
    --slow) LABELS=(); shift ;;
    --slurm) LABELS=(-L slurm); shift ;;
    -h|--help) sed -n '2,3p' "$0"; exit 0 ;;
    *) echo "test.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done

if [[ ! -f "$BUILD_DIR/build.ninja" ]]; then
  BENCH=ON
  [[ $SANITIZE == ON ]] && BENCH=OFF  # benchmarks are not tests; skip them under sanitizers
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DFMP_SANITIZE="$SANITIZE" \
    -DFMP_BUILD_BENCH="$BENCH" >/dev/null
fi
cmake --build "$BUILD_DIR" -j "$(nproc)"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)" "${LABELS[@]}"

# The Python package's tests (pytest), against the package this build made.
if [[ -f "$BUILD_DIR/python/fmp/__init__.py" && ${LABELS[*]} != "-L slurm" ]]; then
  PYTHONPATH="$PWD/$BUILD_DIR/python" PYTHONDONTWRITEBYTECODE=1 FMP_BUILD_DIR="$PWD/$BUILD_DIR" \
    /usr/bin/python3 -m pytest -q -p no:cacheprovider python/tests
fi
