#!/usr/bin/env bash
# The README's first command: set up everything, then run fmp's main job on a small default.
# Until the generator, expert and policy stages land, the main job prints `fmp --help` and
# checks the default robot (FK, self-collision sampling, collision world).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
FMP=build/cli/fmp
WORK=${FMP_WORK:-work/quickstart}
mkdir -p "$WORK"
echo
"$FMP" --help
echo
echo "== robot check (fmp's own UR5e) =="
"$FMP" robot check --samples 5000
echo
echo "== forward kinematics at q = 0 =="
"$FMP" robot fk --q 0,0,0,0,0,0
echo
echo "== a database for the pipeline =="
"$FMP" db init "$WORK/quickstart.db"
"$FMP" db info "$WORK/quickstart.db"
echo
echo "quickstart: done; working folder $WORK"
