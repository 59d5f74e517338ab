#!/usr/bin/env bash
# The data-scaling curve: the same training budget on growing subsets of one dataset, each model
# evaluated with FMP-1 and FMP-100 on one held-out suite. Writes DIR/scaling.csv and
# DIR/scaling.png (SR and validation loss against training trajectories).
# Usage: scripts/scaling.sh --db DATASET --suite SUITE --out DIR [--sizes 500,2000,8000,0]
#          [--steps N] [--parallel P] [--fmp PATH] [-- extra fmp train flags]
#   --sizes     training trajectories per point (fmp train --max-trajectories; 0 = all); the
#               validation split is the same for every point
#   --steps     optimisation steps of every point (default 3000): a fixed budget, so the curve
#               shows what more data buys at that budget
#   --parallel  trainings at once, one core each (default: nproc)
#   -- ...      passed to every fmp train, e.g. -- --augment yaw --ema 0.999
# Resumable: a finished model or evaluation is kept; an interrupted training resumes from its
# checkpoint.
set -euo pipefail
cd "$(dirname "$0")/.."
DB= SUITE= OUT= SIZES=500,2000,8000,0 STEPS=3000 PARALLEL=$(nproc) FMP=build/cli/fmp
EXTRA=()
die() { echo "scaling.sh: $*" >&2; exit 2; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --db) DB=$2; shift 2 ;;
    --suite) SUITE=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --sizes) SIZES=$2; shift 2 ;;
    --steps) STEPS=$2; shift 2 ;;
    --parallel) PARALLEL=$2; shift 2 ;;
    --fmp) FMP=$2; shift 2 ;;
    --) shift; EXTRA=("$@"); break ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[[ -f $DB ]] || die "--db '$DB' is not a file (scripts/dataset.sh makes one)"
[[ -f $SUITE ]] || die "--suite '$SUITE' is not a file (fmp suite make makes one)"
[[ -n $OUT ]] || die "--out is required"
[[ -x $FMP ]] || die "--fmp '$FMP' is not an executable"
[[ $STEPS =~ ^[0-9]+$ ]] && ((STEPS > 0)) || die "--steps must be a positive integer, got '$STEPS'"
IFS=, read -r -a sizes <<<"$SIZES"
for n in "${sizes[@]}"; do [[ $n =~ ^[0-9]+$ ]] || die "--sizes: '$n' is not a non-negative integer"; done
mkdir -p "$OUT"
# Debian's python3 (python3-matplotlib, from scripts/setup.sh), not another one first on PATH.
PY=python3
[[ -x /usr/bin/python3 ]] && PY=/usr/bin/python3
export FMP DB SUITE OUT STEPS TRAIN_EXTRA="${EXTRA[*]:-}"

# One point: train (resumes), then evaluate (resumes). Prints nothing on success; logs in OUT.
# shellcheck disable=SC2016
printf '%s\n' "${sizes[@]}" | xargs -P "$PARALLEL" -I{} bash -c '
  n={}; read -r -a extra <<<"$TRAIN_EXTRA"
  model=$OUT/fmp-$n.pt
  if [[ ! -f $model ]]; then
    "$FMP" train --db "$DB" --out "$model" --steps "$STEPS" --max-trajectories "$n" --threads 1 "${extra[@]}" \
      >"$OUT/train-$n.log" 2>&1 || { echo "scaling.sh: training $n failed (see $OUT/train-$n.log)" >&2; exit 255; }
  fi
  "$FMP" -q eval --suite "$SUITE" --planner fmp-1 --planner fmp-100 --model "$model" --workers 1 --torch-threads 1 \
    --results "$OUT/results-$n.db" >"$OUT/eval-$n.log" 2>&1 || { echo "scaling.sh: evaluating $n failed (see $OUT/eval-$n.log)" >&2; exit 255; }
  echo "scaling.sh: point $n done"
'

# The table: one row per point, from the model files and the results databases.
csv=$OUT/scaling.csv
echo "max_trajectories,train_trajectories,scenes,steps,val_loss,fmp1_sr,fmp100_sr,fmp100_time_s,samples_per_s" >"$csv"
for n in "${sizes[@]}"; do
  "$FMP" -q model info "$OUT/fmp-$n.pt" --json >"$OUT/fmp-$n.json"
  "$PY" - "$OUT/fmp-$n.json" "$OUT/results-$n.db" "$n" >>"$csv" <<'PY'
import json, sqlite3, sys
meta, results, n = json.load(open(sys.argv[1])), sys.argv[2], sys.argv[3]
con = sqlite3.connect(results)
sr = {label: (s, t) for label, s, t in con.execute(
    "SELECT r.planner, 100.0 * avg(e.success_5cm), avg(e.time_s) FROM eval_results e "
    "JOIN eval_runs r ON r.id = e.eval_run_id GROUP BY r.planner")}
d, st = meta["dataset"], meta["stats"]
curve = st.get("curve", [])
print(",".join(str(x) for x in [n, d["train_trajectories"], d["scenes"], st["steps"], curve[-1]["val_loss"] if curve else "",
      round(sr.get("fmp-1", (0, 0))[0], 1), round(sr.get("fmp-100", (0, 0))[0], 1),
      round(sr.get("fmp-100", (0, 0))[1], 3), round(st.get("samples_per_s", 0), 1)]))
PY
done
column -s, -t <"$csv"
"$PY" - "$csv" "$OUT/scaling.png" <<'PY' || echo "scaling.sh: no plot (python3-matplotlib missing?)"
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
rows = sorted(csv.DictReader(open(sys.argv[1])), key=lambda r: int(r["train_trajectories"]))
x = [int(r["train_trajectories"]) for r in rows]
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(x, [float(r["fmp100_sr"]) for r in rows], "o-", label="FMP-100 SR")
ax.plot(x, [float(r["fmp1_sr"]) for r in rows], "s-", label="FMP-1 SR")
ax.set_xscale("log"); ax.set_xlabel("training trajectories"); ax.set_ylabel("success rate (%)")
ax2 = ax.twinx()
ax2.plot(x, [float(r["val_loss"]) for r in rows], "k--", alpha=0.5, label="validation loss")
ax2.set_ylabel("validation loss")
lines = ax.get_legend_handles_labels(); lines2 = ax2.get_legend_handles_labels()
ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], loc="best")
ax.set_title("Data scaling at a fixed training budget (%s steps)" % rows[0]["steps"])
fig.tight_layout(); fig.savefig(sys.argv[2], dpi=120)
PY
echo "scaling.sh: $csv"
