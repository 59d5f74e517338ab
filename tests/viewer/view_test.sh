#!/usr/bin/env bash
# fmp view on a real eval task (fmp-100 and rrtc on one shelf task): the page's files, its data
# read back by the page's own loader in node (100 candidates with verdicts, both planners' paths, the
# re-drawn chosen candidate equal to the stored path), the other view kinds, and the errors.
# Leaves OUT/page-fmp (fmp-100 alone: one robot colour) for the browser test (viewer_browser).
# Usage: view_test.sh FMP SOURCE_DIR OUT
set -uo pipefail
FMP=$1 SRC=$2 OUT=$3
fail() { echo "view_test: $*" >&2; exit 1; }
command -v node >/dev/null || fail "node is not installed (scripts/setup.sh installs nodejs)"
rm -rf "$OUT" && mkdir -p "$OUT" || fail "cannot make $OUT"
cd "$OUT" || exit 1

"$FMP" -q suite make --name v --out s.db --family shelf1 --per-family 1 --seed 3 2>err || fail "suite make: $(cat err)"
cp s.db r.db
"$FMP" -q eval --suite s.db --results r.db --planner fmp-100 --planner rrtc --model ur5e-fmp --isolation threads 2>err ||
  fail "eval: $(cat err)"
task=$("$FMP" -q db query r.db "SELECT min(problem_id) FROM eval_results" --csv | tail -1)
chosen=$("$FMP" -q db query r.db "SELECT json_extract(r.details_json, '$.chosen') FROM eval_results r JOIN eval_runs e ON e.id = r.eval_run_id WHERE e.planner = 'fmp-100'" --csv | tail -1)

line=$("$FMP" view --db r.db --task "$task" --out page 2>err) || fail "fmp view --task: $(cat err)"
echo "view_test: $line"
[[ $line == *"100 candidates of fmp-100, chosen = stored path"* ]] || fail "expected 100 candidates whose chosen one is the stored path, got: $line"
for f in index.html data.js view.js loader.js three.min.js; do [[ -s page/$f ]] || fail "page/$f missing"; done
bytes=$(cat page/* | wc -c)
echo "view_test: page of a 100-candidate task: $bytes bytes"
(( bytes < 4 * 1024 * 1024 )) || fail "page is $bytes bytes, over 4 MiB"
grep -q "https\?://" page/index.html page/view.js && fail "the page refers to the network"

node - "$SRC/viewer/loader.js" page/data.js "$chosen" <<'JS' || fail "the page's data did not load as expected"
const L = require(process.argv[2]);
const v = L.load(L.parseDataScript(require('fs').readFileSync(process.argv[3], 'utf8')));
const s = L.summary(v), chosen = Number(process.argv[4]);
const check = (ok, what) => { if (!ok) { console.error('view_test: ' + what); process.exit(1); } };
check(s.candidates === 100, 'candidates ' + s.candidates);
check(s.valid + s.collision + s.goal_missed === 100, 'verdicts do not add up: ' + JSON.stringify(s));
check(v.motions.length === 2 && v.motions.map(m => m.label).join() === 'fmp-100,rrtc', 'motions ' + v.motions.map(m => m.label));
check(v.fan.chosen === chosen && v.fan.candidates[chosen].chosen, 'chosen ' + v.fan.chosen + ', the run chose ' + chosen);
check(v.motions.every(m => m.frames >= m.waypoints && m.waypoint_frames[m.waypoints - 1] === m.frames - 1), 'frames do not cover the waypoints');
check(v.robot.links.length > 0 && v.start.frames === 1 && v.goal.frames === 1, 'robot, start or goal missing');
// The first frame of every path is the start pose: the same link poses as the start ghost.
for (const m of v.motions) for (let l = 0; l < v.robot.links.length; ++l) {
  const a = L.poseMatrix(m, 0, l), b = L.poseMatrix(v.start, 0, l);
  check(a.every((x, i) => Math.abs(x - b[i]) < 1e-5), m.label + ': frame 0 of link ' + l + ' is not the start pose');
}
for (const c of v.fan.candidates) {
  check(c.verdict !== 'valid' || c.first_collision === -1, 'a valid candidate with a collision');
  check(c.verdict !== 'collision' || (c.first_collision >= 1 && c.first_collision <= c.goal_waypoint), 'a collision outside 1..goal');
  check((c.verdict === 'goal_missed') === (c.goal_waypoint === -1), 'goal verdict and goal waypoint disagree');
}
console.log('view_test: loader: ' + JSON.stringify(s) + ', frames ' + v.motions.map(m => m.frames));
JS

# The other kinds of view.
traj=$("$FMP" -q db query r.db "SELECT min(trajectory_id) FROM eval_results" --csv | tail -1)
line=$("$FMP" view --db r.db --trajectory "$traj" --out traj 2>err) || fail "fmp view --trajectory: $(cat err)"
[[ $line == *"1 paths"* ]] || fail "--trajectory: $line"
line=$("$FMP" view --db r.db --problem "$task" --out problem 2>err) || fail "fmp view --problem: $(cat err)"
[[ $line == *"2 paths"* ]] || fail "--problem (the two planners' stored trajectories): $line"
line=$("$FMP" view --db s.db --scene 1 --no-points --out scene 2>err) || fail "fmp view --scene: $(cat err)"
grep -q '"points"' scene/data.js && fail "--no-points wrote the point cloud"
line=$("$FMP" view --db r.db --task "$task" --planner fmp-100 --out page-fmp 2>err) || fail "fmp view --planner fmp-100: $(cat err)"
[[ $line == *"1 paths, 100 candidates"* ]] || fail "--planner fmp-100: $line"
line=$("$FMP" view --db r.db --task "$task" --planner rrtc --out rrtc 2>err) || fail "fmp view --planner rrtc: $(cat err)"
grep -q "no candidate fan: no fmp-N run" err || fail "--planner rrtc: expected the note that there is no fan, got: $(cat err)"

# fmp report --views links pages of the most informative tasks.
"$FMP" -q report --results r.db --out report --views 1 --no-plots 2>err || fail "fmp report --views: $(cat err)"
grep -q "| $task | shelf1 | .* | \[views/task-$task/index.html\](views/task-$task/index.html) |" report/report.md ||
  fail "report.md has no link to the view of task $task: $(sed -n '/## Views/,$p' report/report.md)"
[[ -s report/views/task-$task/data.js ]] || fail "report/views/task-$task: no page"

# A label with suffixes (@fs10, @truncated) is rebuilt from the run's stored settings, not parsed.
"$FMP" -q eval --suite s.db --results r.db --planner fmp-20 --flow-steps 10 --goal-completion off --model ur5e-fmp \
  --isolation threads 2>err || fail "eval fmp-20@fs10@truncated: $(cat err)"
label=$("$FMP" -q db query r.db "SELECT planner FROM eval_runs WHERE planner LIKE 'fmp-20%'" --csv | tail -1)
line=$("$FMP" view --db r.db --task "$task" --planner "$label" --out suffixed 2>err) || fail "fmp view --planner $label: $(cat err)"
[[ $line == *"20 candidates of $label, chosen = stored path"* ]] || fail "--planner $label: $line"

# A results file that holds a second suite: its copy of that suite's problems has other ids than the
# suite file, and the page shows the results file's problem.
"$FMP" -q suite make --name w --out s2.db --family tabletop --per-family 1 --seed 5 2>err || fail "suite make s2: $(cat err)"
"$FMP" -q eval --suite s2.db --results r.db --planner rrtc --isolation threads 2>err || fail "eval s2: $(cat err)"
task2=$("$FMP" -q db query r.db "SELECT max(problem_id) FROM eval_results" --csv | tail -1)
[[ $task2 != "$task" ]] || fail "the second suite's task has the first's id"
"$FMP" view --db s2.db --results r.db --task "$task2" --out second >/dev/null 2>err || fail "fmp view of the second suite's task: $(cat err)"
grep -q '"family":"tabletop"' second/data.js || fail "the second suite's task is not shown with its own problem (tabletop)"

# Errors name what is wrong.
expect_error() {
  local want=$1; shift
  "$FMP" view "$@" --out bad 2>err && fail "fmp view $*: succeeded"
  grep -q -- "$want" err || fail "fmp view $*: expected '$want', got: $(cat err)"
}
expect_error "task 999 has no eval results" --db r.db --task 999
expect_error "give exactly one of --scene, --problem, --trajectory and --task" --db r.db --scene 1 --task "$task"
expect_error "no problem 4242" --db r.db --problem 4242
expect_error "has no row of the planners asked for (it has fmp-100, rrtc, $label)" --db r.db --task "$task" --planner bitstar
echo "view_test: ok"
