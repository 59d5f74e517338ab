#!/usr/bin/env bash
# The expert bar: per family (every training spec plus heldout-v1's six), the expert against
# RRT-Connect on the same problems, in one run on one machine.
# Usage: scripts/expert_bar.sh [--out DIR] [--scenes S] [--problems P] [--heldout-per-family N]
#          [--workers W] [--rrtc-time T] [--families "shelf_wide tabletop_clutter ..."] [--seed X]
#          [--fmp PATH] [-- extra fmp expert flags, e.g. --isolation threads]
# Prints per family: problems, expert verified success %, success among the problems RRT-Connect
# solves within T s (10), trajectories per second per core (successes / Σ per-problem wall time,
# each worker a core), mean Ipopt time, mean S and J of the stored trajectories, and where they
# came from (solver_stats_json.source). Resumable: shards, expert rows and eval rows are reused.
set -euo pipefail
cd "$(dirname "$0")/.."

OUT=work/expert_bar
SCENES=4
PROBLEMS=5
HELDOUT=20
WORKERS=1
RRTC_TIME=10
SEED=7
FAMILIES=""
FMP=build/cli/fmp
EXTRA=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) OUT="$2"; shift 2 ;;
    --scenes) SCENES="$2"; shift 2 ;;
    --problems) PROBLEMS="$2"; shift 2 ;;
    --heldout-per-family) HELDOUT="$2"; shift 2 ;;
    --workers) WORKERS="$2"; shift 2 ;;
    --rrtc-time) RRTC_TIME="$2"; shift 2 ;;
    --families) FAMILIES="$2"; shift 2 ;;
    --seed) SEED="$2"; shift 2 ;;
    --fmp) FMP="$2"; shift 2 ;;
    --) shift; EXTRA=("$@"); break ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) echo "expert_bar.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ -x "$FMP" ]] || { echo "expert_bar.sh: $FMP is missing; run scripts/setup.sh first" >&2; exit 1; }
command -v sqlite3 >/dev/null || { echo "expert_bar.sh: sqlite3 is missing (apt-get install sqlite3)" >&2; exit 1; }
mkdir -p "$OUT"
if [[ -z "$FAMILIES" ]]; then
  FAMILIES="$(ls scenes/specs/*.json | xargs -n1 basename | sed 's/\.json$//' | tr '\n' ' ') heldout-v1"
fi

solve() {  # db: the expert, then RRT-Connect as a suite over the same problems
  local db="$1"
  "$FMP" -q expert --db "$db" --workers "$WORKERS" "${EXTRA[@]}" >"$db.expert.log"
  "$FMP" -q eval --suite "$db" --planner rrtc --time-limit "$RRTC_TIME" --task-timeout "$((RRTC_TIME + 5))" \
    --workers "$WORKERS" >"$db.rrtc.log"
}

DBS=()
for family in $FAMILIES; do
  if [[ "$family" == heldout-v1 ]]; then
    db="$OUT/heldout-v1.db"
    "$FMP" -q suite make --name heldout-v1 --out "$db" --per-family "$HELDOUT" --seed 1 >/dev/null
  else
    db="$OUT/$family.db"
    spec="scenes/specs/$family.json"
    [[ -f "$spec" ]] || { echo "expert_bar.sh: no spec $spec" >&2; exit 2; }
    "$FMP" -q generate --spec "$spec" --out "$db" --scenes "$SCENES" --problems-per-scene "$PROBLEMS" --seed "$SEED" \
      --split train >/dev/null
    "$FMP" -q suite make --name "bar-$family" --out "$db" --existing --split train --per-family 0 >/dev/null
  fi
  echo "== $family" >&2
  solve "$db"
  DBS+=("$db")
done

# One row per family; the expert's latest settings (config_hash) per shard.
SQL="
WITH e AS (
  SELECT t.problem_id, p.family, t.status = 'success' AS ok, t.time_s, t.smoothness AS s, t.jerk AS j,
         json_extract(t.solver_stats_json, '\$.optimize_s') AS ipopt_s,
         json_extract(t.solver_stats_json, '\$.source') AS source
  FROM trajectories t JOIN problems p ON p.id = t.problem_id
  WHERE t.planner = 'expert' AND t.config_hash = (SELECT config_hash FROM trajectories WHERE planner = 'expert' ORDER BY id DESC LIMIT 1)),
r AS (SELECT problem_id, max(success_5cm) AS ok FROM eval_results GROUP BY problem_id)
SELECT e.family AS family, count(*) AS problems,
       printf('%.1f', 100.0 * avg(e.ok)) AS expert_pct,
       sum(r.ok) AS rrtc_solved,
       printf('%.1f', 100.0 * sum(CASE WHEN r.ok = 1 THEN e.ok ELSE 0 END) / max(1, sum(r.ok))) AS expert_pct_of_rrtc,
       printf('%.2f', sum(e.ok) / sum(e.time_s)) AS traj_per_s_core,
       printf('%.3f', avg(e.ipopt_s)) AS ipopt_s,
       printf('%.4f', avg(CASE WHEN e.ok THEN e.s END)) AS mean_s,
       printf('%.4f', avg(CASE WHEN e.ok THEN e.j END)) AS mean_j,
       (SELECT group_concat(source || ':' || n, ' ') FROM (SELECT e2.source, count(*) AS n FROM e e2
          WHERE e2.family = e.family AND e2.ok GROUP BY e2.source)) AS sources
FROM e LEFT JOIN r ON r.problem_id = e.problem_id GROUP BY e.family;"
first=1
for db in "${DBS[@]}"; do
  if [[ $first == 1 ]]; then sqlite3 -header -column "$db" "$SQL"; first=0; else sqlite3 -column "$db" "$SQL"; fi
done
