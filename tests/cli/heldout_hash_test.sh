#!/usr/bin/env bash
# The documented held-out suites are what their commands make: heldout-v1 (the UR5e, every
# published UR5e number) and heldout-v1-panda (docs/results/panda) keep their hashes.
# Usage: heldout_hash_test.sh FMP SOURCE_DIR
set -uo pipefail
FMP=$1
SRC=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "heldout_hash_test: $*" >&2; exit 1; }

check() {  # name, expected hash, extra flags
  local name=$1 want=$2
  shift 2
  "$FMP" suite make --name "$name" --per-family 20 --seed 1 --out "$dir/$name.db" "$@" \
    >"$dir/out" 2>"$dir/err" || fail "$name: suite make failed: $(cat "$dir/err")"
  grep -q "120 problems, hash $want" "$dir/out" || fail "$name: expected hash $want: $(cat "$dir/out")"
  echo "$name: $want"
}
check heldout-v1 fnv1a64:e355bb389b013b94
check heldout-v1-panda fnv1a64:617a627aec3c93e8 --urdf "$SRC/robots/panda/panda.urdf"
