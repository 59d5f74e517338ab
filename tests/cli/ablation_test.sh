#!/usr/bin/env bash
# The ablation end to end on a tiny dataset: scripts/ablation.sh trains heads with one budget,
# evaluates them as fmp-N, dmp-N (a DDPM/DDIM sweep), gmm-N and det-1 into one results file and
# reports the Table II block; a second run resumes without retraining or re-evaluating; planner
# names that do not fit the model's head are refused with a message naming both.
# Usage: ablation_test.sh FMP SOURCE_DIR
set -uo pipefail
FMP=$1
SRC=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "ablation_test: $*" >&2; exit 1; }

"$FMP" -q generate --spec "$SRC/tests/data/specs/mini_table.json" --scenes 3 --problems-per-scene 3 --points 256 --seed 5 \
  --out "$dir/d.db" || fail "fmp generate failed"
"$FMP" -q expert --db "$dir/d.db" || fail "fmp expert failed"
"$FMP" -q suite make --name tiny --out "$dir/s.db" --per-family 1 --seed 2 --points 512 || fail "fmp suite make failed"
cat >"$dir/tiny.json" <<'EOF'
{"d_model":32,"heads":2,"layers":1,"ff":64,"head_hidden":64,"scene_points":128,"scene_sa1_centers":32,"scene_tokens":4,
 "robot_points":64,"robot_sa1_centers":16,"robot_tokens":8,"unet_channels":16,"diffusion_steps":10,"gmm_components":3}
EOF
variants=flow/mlp,diffusion/unet,gmm/mlp,regression/mlp
run() {
  bash "$SRC/scripts/ablation.sh" --fmp "$FMP" --db "$dir/d.db" --suite "$dir/s.db" --out "$dir/abl" --variants $variants \
    --steps 3 --batch 8 --n 1,3 --denoise-steps 4,10 --parallel 2 -- --model-config "$dir/tiny.json" --scenes-per-batch 1
}
run >"$dir/run1.log" 2>&1 || fail "ablation.sh failed: $(tail -n 20 "$dir/run1.log")"
grep -q "estimated wall time" "$dir/run1.log" || fail "no wall-time estimate printed up front"
report=$dir/abl/report/report.md
[[ -f $report ]] || fail "no report"
for want in "Ablation — formulations × head networks" "Parameter counts (paper Table III)" "SR and T against N per head" \
  "SR and T against the sampler's steps" "dmp-3@ds4" "det-1" "gmm-3" "best-of-N has nothing to choose"; do
  grep -qF "$want" "$report" || fail "the report lacks '$want'"
done
q() { "$FMP" -q db query "$dir/abl/results.db" "$1" --format csv | tail -n +2; }
# One eval run per label: fmp-1, fmp-3; dmp-{1,3}@ds{4,10}; gmm-1, gmm-3; det-1.
runs=$(q "SELECT group_concat(planner, ' ') FROM (SELECT planner FROM eval_runs ORDER BY planner)")
[[ $runs == "det-1 dmp-1@ds10 dmp-1@ds4 dmp-3@ds10 dmp-3@ds4 fmp-1 fmp-3 gmm-1 gmm-3" ]] || fail "eval runs: '$runs'"
rows=$(q "SELECT count(*) FROM eval_results")
[[ $rows == 54 ]] || fail "expected 9 runs x 6 tasks = 54 results, got $rows"
heads=$(q "SELECT group_concat(h, ' ') FROM (SELECT json_extract(config_json, '\$.head') || '/' || json_extract(config_json, '\$.head_arch') AS h FROM models ORDER BY id)")
[[ $heads == "flow/mlp diffusion/unet gmm/mlp regression/mlp" ]] || fail "models: '$heads'"

# Resume: nothing is trained or evaluated again.
stamp=$(stat -c %Y "$dir/abl/diffusion-unet.pt")
sleep 1
run >"$dir/run2.log" 2>&1 || fail "the second ablation.sh run failed: $(tail -n 20 "$dir/run2.log")"
[[ $(stat -c %Y "$dir/abl/diffusion-unet.pt") == "$stamp" ]] || fail "the second run retrained diffusion/unet"
[[ $(q "SELECT count(*) FROM eval_results") == 54 ]] || fail "the second run added results"

# A planner name that does not fit the model's head, and det-N.
if "$FMP" -q eval --suite "$dir/s.db" --planner fmp-2 --model "$dir/abl/diffusion-unet.pt" --results "$dir/x.db" 2>"$dir/err"; then
  fail "fmp-2 with a diffusion model was accepted"
fi
grep -qF "samples a flow head, but $dir/abl/diffusion-unet.pt has a diffusion head (use dmp-N with this model)" "$dir/err" ||
  fail "wrong message for fmp-2 with a diffusion model: $(cat "$dir/err")"
if "$FMP" -q eval --suite "$dir/s.db" --planner det-4 --model "$dir/abl/regression-mlp.pt" --results "$dir/x.db" 2>"$dir/err"; then
  fail "det-4 was accepted"
fi
grep -qF "best-of-N has nothing to choose (use det-1)" "$dir/err" || fail "wrong message for det-4: $(cat "$dir/err")"
if "$FMP" -q eval --suite "$dir/s.db" --planner dmp-2+guide --model "$dir/abl/diffusion-unet.pt" --results "$dir/x.db" 2>"$dir/err"; then
  fail "dmp-2+guide was accepted"
fi
grep -qF "+guide steers the flow head's Euler steps" "$dir/err" || fail "wrong message for dmp-2+guide: $(cat "$dir/err")"
echo "ablation_test: ok"
