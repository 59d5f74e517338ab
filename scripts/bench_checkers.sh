#!/usr/bin/env bash
# Bullet vs the sphere screen as the planners' hot-loop checker, in one run on one machine:
# RRT-Connect on heldout-v1 (fmp's UR5e) and on a MoveIt-format set with a mesh robot (a UR5e with
# STL links and a mesh gripper, written by build/bench/moveit_set and read with fmp import moveit).
# Usage: scripts/bench_checkers.sh [--out DIR] [--per-family N] [--moveit-per-family M] [--time-limit S]
# Prints per-family SR, mean and median T and screen_rejected for rrtc (spheres) and rrtc@bullet;
# the result databases stay in DIR for SQL. Resumable: a rerun skips what is already evaluated.
set -euo pipefail
cd "$(dirname "$0")/.."

OUT=work/bench_checkers
PER_FAMILY=20
MOVEIT_PER_FAMILY=10
TIME_LIMIT=5
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) OUT="$2"; shift 2 ;;
    --per-family) PER_FAMILY="$2"; shift 2 ;;
    --moveit-per-family) MOVEIT_PER_FAMILY="$2"; shift 2 ;;
    --time-limit) TIME_LIMIT="$2"; shift 2 ;;
    -h|--help) sed -n '2,7p' "$0"; exit 0 ;;
    *) echo "bench_checkers.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
FMP=build/cli/fmp
for exe in "$FMP" build/bench/moveit_set; do
  [[ -x "$exe" ]] || { echo "bench_checkers.sh: $exe is missing; run scripts/setup.sh first" >&2; exit 1; }
done
mkdir -p "$OUT"

table() {  # per-family SR / T / screen_rejected of every planner in a results db
  sqlite3 -header -column "$1" "
    WITH t AS (SELECT er.planner AS planner, s.family AS family, r.time_s AS t, r.success_5cm AS ok,
                      coalesce(json_extract(r.details_json, '$.screen_rejected'), 0) AS rej
               FROM eval_results r JOIN eval_runs er ON er.id = r.eval_run_id
               JOIN problems p ON p.id = r.problem_id JOIN scenes s ON s.id = p.scene_id),
    all_t AS (SELECT planner, family, t, ok, rej FROM t UNION ALL SELECT planner, 'ALL', t, ok, rej FROM t),
    o AS (SELECT *, ROW_NUMBER() OVER (PARTITION BY planner, family ORDER BY t) AS k,
                 COUNT(*) OVER (PARTITION BY planner, family) AS n FROM all_t)
    SELECT family, planner, n AS tasks, printf('%.1f', 100.0 * avg(ok)) AS sr_pct,
           printf('%.1f', 1000 * avg(t)) AS mean_ms,
           printf('%.2f', 1000 * max(CASE WHEN k = (n + 1) / 2 THEN t END)) AS median_ms, sum(rej) AS screen_rejected
    FROM o GROUP BY family, planner ORDER BY family, planner;"
}

echo "== heldout-v1 (fmp's UR5e), $PER_FAMILY tasks per family"
"$FMP" -q suite make --name heldout-v1 --out "$OUT/heldout-v1.db" --per-family "$PER_FAMILY" --seed 1 >/dev/null
"$FMP" -q eval --suite "$OUT/heldout-v1.db" --planner rrtc --checker spheres,bullet --time-limit "$TIME_LIMIT" \
  --results "$OUT/heldout-v1-res.db" --workers 1
table "$OUT/heldout-v1-res.db"

echo "== MoveIt-format set (UR5e with STL links and a mesh gripper), $MOVEIT_PER_FAMILY per family"
SET="$OUT/moveit"
if [[ ! -f "$SET/set.db" ]]; then
  build/bench/moveit_set "$SET" "$MOVEIT_PER_FAMILY" 1 >/dev/null
  "$FMP" -q import moveit --robot "$SET/robot/ur5e_mesh_gripper.urdf" --dir "$SET" --db "$SET/set.db" --split heldout >/dev/null
  "$FMP" -q suite make --name moveit-mesh --out "$SET/set.db" --existing --per-family 0 \
    --urdf "$SET/robot/ur5e_mesh_gripper.urdf" >/dev/null
fi
"$FMP" -q eval --suite "$SET/set.db" --planner rrtc --checker spheres,bullet --time-limit "$TIME_LIMIT" \
  --results "$OUT/moveit-res.db" --workers 1 --urdf "$SET/robot/ur5e_mesh_gripper.urdf"
table "$OUT/moveit-res.db"
