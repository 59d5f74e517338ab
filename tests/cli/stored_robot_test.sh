#!/usr/bin/env bash
# A suite carries its robot: made from MoveIt files for a mesh robot, it is evaluated without
# --urdf; a moved mesh is named; --urdf of another robot is refused.
# Usage: stored_robot_test.sh FMP SOURCE_DIR
set -uo pipefail
FMP=$1
SRC=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "stored_robot_test: $*" >&2; exit 1; }

# fmp's UR5e whose tool volume is an STL cube (8 cm) instead of a cylinder.
mkdir -p "$dir/robot"
sed 's#<geometry><cylinder radius="0.04" length="0.06"/></geometry>#<geometry><mesh filename="tool.stl"/></geometry>#' \
  "$SRC/robots/ur5e/ur5e.urdf" >"$dir/robot/tool_mesh.urdf"
grep -q 'tool.stl' "$dir/robot/tool_mesh.urdf" || fail "the URDF edit did not apply"
python3 - "$dir/robot/tool.stl" <<'PY'
import itertools, sys
h = 0.04
v = [(x, y, z) for x in (-h, h) for y in (-h, h) for z in (-h, h)]
quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
with open(sys.argv[1], "w") as f:
    f.write("solid cube\n")
    for a, b, c, d in quads:
        for t in ((a, b, c), (a, c, d)):
            f.write("facet normal 0 0 0\nouter loop\n")
            for i in t:
                f.write("vertex %g %g %g\n" % v[i])
            f.write("endloop\nendfacet\n")
    f.write("endsolid cube\n")
PY

"$FMP" -q import moveit --robot "$dir/robot/tool_mesh.urdf" --scene "$SRC/tests/data/moveit/tabletop_scene.yaml" \
  --request "$SRC/tests/data/moveit/ur5e_request.yaml" --db "$dir/s.db" 2>"$dir/err" || fail "import failed: $(cat "$dir/err")"
"$FMP" -q suite make --name mesh-tool --out "$dir/s.db" --existing --per-family 0 2>"$dir/err" ||
  fail "suite make --existing without --urdf failed: $(cat "$dir/err")"
"$FMP" -q eval --suite "$dir/s.db" --planner rrtc --results "$dir/r.db" --workers 1 2>"$dir/err" ||
  fail "eval without --urdf failed: $(cat "$dir/err")"
n=$("$FMP" -q db query "$dir/r.db" "SELECT count(*) FROM eval_results" --csv | tail -n 1)
[[ $n == 1 ]] || fail "expected 1 result row, got '$n'"
text=$("$FMP" -q db query "$dir/s.db" "SELECT count(*) FROM robots WHERE urdf_text LIKE '%tool.stl%' AND meshes_json LIKE '%tool.stl%'" --csv | tail -n 1)
[[ $text == 1 ]] || fail "the robots row does not carry the URDF text and its mesh ('$text')"

# --urdf of another robot is refused, naming the hash mismatch.
if "$FMP" -q eval --suite "$dir/s.db" --planner rrtc --results "$dir/r2.db" --urdf "$SRC/robots/ur5e/ur5e.urdf" 2>"$dir/err"; then
  fail "eval with another robot's --urdf succeeded"
fi
grep -q "made for another robot" "$dir/err" || fail "unexpected message for another robot: $(cat "$dir/err")"

# A moved mesh is named.
mv "$dir/robot/tool.stl" "$dir/robot/moved.stl"
if "$FMP" -q eval --suite "$dir/s.db" --planner rrtc --results "$dir/r3.db" 2>"$dir/err"; then
  fail "eval with the robot's mesh moved away succeeded"
fi
grep -q "mesh $dir/robot/tool.stl of link 'tool0' is missing" "$dir/err" || fail "unexpected message for a moved mesh: $(cat "$dir/err")"
echo "stored_robot_test: ok"
