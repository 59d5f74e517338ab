#!/usr/bin/env bash
# `fmp robot setup`: the shipped Panda and fmp's UR5e with a hand-written SRDF give the config
# the SRDF describes, and a second run with the same inputs changes no byte.
set -euo pipefail
FMP="$1"
SRC="$2"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# The Panda from its URDF and SRDF, into a scratch directory.
"$FMP" robot setup --urdf "$SRC/robots/panda/panda.urdf" --srdf "$SRC/robots/panda/panda.srdf" \
  --out "$TMP/panda" > "$TMP/panda1.txt"
cat "$TMP/panda1.txt"
grep -q "group: panda_arm, chain panda_link0 -> panda_hand_tcp, 7 DOF" "$TMP/panda1.txt" || fail "panda chain"
grep -q "disabled pairs: 11 from the SRDF, 7 adjacent" "$TMP/panda1.txt" || fail "panda pairs"
grep -q "neutral start 'ready'" "$TMP/panda1.txt" || fail "panda ready"
grep -q "free of self collision" "$TMP/panda1.txt" || fail "panda neutral start in collision"
cmp "$TMP/panda/panda.urdf" "$SRC/robots/panda/panda.urdf" || fail "the URDF copy differs"
cp "$TMP/panda/panda.fmp.json" "$TMP/panda_first.json"
"$FMP" robot setup --urdf "$SRC/robots/panda/panda.urdf" --srdf "$SRC/robots/panda/panda.srdf" \
  --out "$TMP/panda" > "$TMP/panda2.txt"
grep -q "unchanged .*panda.fmp.json" "$TMP/panda2.txt" || fail "second panda run rewrote the config"
cmp "$TMP/panda/panda.fmp.json" "$TMP/panda_first.json" || fail "second panda run changed bytes"
# Everything but the code version in the provenance equals the shipped config.
python3 - "$TMP/panda/panda.fmp.json" "$SRC/robots/panda/panda.fmp.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
for c in (a, b):
    c["provenance"].pop("code_version")
    c["collision_spheres"]["fit"].pop("code_version")
assert a == b, "robots/panda/panda.fmp.json is not what `fmp robot setup` writes"
PY

# fmp's UR5e with a small hand-written SRDF.
cat > "$TMP/ur5e.srdf" <<'XML'
<?xml version="1.0"?>
<robot name="ur5e">
  <group name="manipulator">
    <chain base_link="base_link" tip_link="tool0"/>
  </group>
  <group_state name="home" group="manipulator">
    <joint name="shoulder_pan_joint" value="0"/>
    <joint name="shoulder_lift_joint" value="-1.5707"/>
    <joint name="elbow_joint" value="1.5707"/>
    <joint name="wrist_1_joint" value="-1.5707"/>
    <joint name="wrist_2_joint" value="-1.5707"/>
    <joint name="wrist_3_joint" value="0"/>
  </group_state>
  <disable_collisions link1="base_link" link2="shoulder_link" reason="Adjacent"/>
  <disable_collisions link1="base_link" link2="upper_arm_link" reason="Never"/>
  <disable_collisions link1="wrist_1_link" link2="wrist_3_link" reason="Never"/>
</robot>
XML
"$FMP" robot setup --urdf "$SRC/robots/ur5e/ur5e.urdf" --srdf "$TMP/ur5e.srdf" --out "$TMP/ur5e" \
  > "$TMP/ur5e1.txt"
cat "$TMP/ur5e1.txt"
grep -q "disabled pairs: 2 from the SRDF" "$TMP/ur5e1.txt" || fail "ur5e pairs"
python3 - "$TMP/ur5e/ur5e.fmp.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
pairs = sorted((p["a"], p["b"], p["reason"]) for p in c["disabled_collision_pairs"])
assert pairs == [("base_link", "upper_arm_link", "never"), ("wrist_1_link", "wrist_3_link", "never")], pairs
assert c["tip_link"] == "tool0", c["tip_link"]
assert c["named_states"]["home"]["elbow_joint"] == 1.5707, c["named_states"]
PY
cp "$TMP/ur5e/ur5e.fmp.json" "$TMP/ur5e_first.json"
"$FMP" robot setup --urdf "$SRC/robots/ur5e/ur5e.urdf" --srdf "$TMP/ur5e.srdf" --out "$TMP/ur5e" \
  > "$TMP/ur5e2.txt"
cmp "$TMP/ur5e/ur5e.fmp.json" "$TMP/ur5e_first.json" || fail "second ur5e run changed bytes"
grep -q "unchanged .*ur5e.urdf" "$TMP/ur5e2.txt" || fail "second ur5e run rewrote the URDF"
# The written robot loads on its own and plans from its named state.
"$FMP" robot info --urdf "$TMP/ur5e/ur5e.urdf" | grep -q "tip tool0" || fail "the written robot"

# Without an SRDF the pairs are sampled as `fmp robot check` samples them.
"$FMP" robot setup --urdf "$SRC/robots/ur5e/ur5e.urdf" --out "$TMP/sampled" --samples 500 \
  | grep -q "by sampling (500 samples, seed 1)" || fail "sampled pairs"

# Mesh URIs: package:// resolved through --package-path and written relative to the output, so
# the copy loads without it; no mesh file is copied.
mkdir -p "$TMP/pkgs/blockpkg/meshes"
cp "$SRC/tests/data/moveit/block.obj" "$TMP/pkgs/blockpkg/meshes/"
cat > "$TMP/meshy.urdf" <<'XML'
<?xml version="1.0"?>
<robot name="meshy">
  <link name="base"/>
  <link name="arm">
    <visual><geometry><mesh filename="package://blockpkg/meshes/block.obj"/></geometry></visual>
    <collision><origin xyz="0.3 0 0"/><geometry><mesh filename="package://blockpkg/meshes/block.obj"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
</robot>
XML
"$FMP" robot setup --urdf "$TMP/meshy.urdf" --package-path "$TMP/pkgs" --out "$TMP/meshy" \
  --samples 200 > "$TMP/meshy1.txt"
cat "$TMP/meshy1.txt"
grep -q "link meshes: 1 " "$TMP/meshy1.txt" || fail "mesh robot: link meshes"
[ "$(grep -c 'filename="../pkgs/blockpkg/meshes/block.obj"' "$TMP/meshy/meshy.urdf")" = 2 ] \
  || { cat "$TMP/meshy/meshy.urdf"; fail "mesh URIs not resolved"; }
[ "$(find "$TMP/meshy" -type f | wc -l)" = 2 ] || fail "setup copied more than the URDF and config"
"$FMP" robot info --urdf "$TMP/meshy/meshy.urdf" > /dev/null || fail "the copy does not load"
cp "$TMP/meshy/meshy.fmp.json" "$TMP/meshy_first.json"
"$FMP" robot setup --urdf "$TMP/meshy.urdf" --package-path "$TMP/pkgs" --out "$TMP/meshy" \
  --samples 200 | grep -q "unchanged .*meshy.fmp.json" || fail "second mesh run rewrote the config"
cmp "$TMP/meshy/meshy.fmp.json" "$TMP/meshy_first.json" || fail "second mesh run changed bytes"

# An unknown link is refused with the file and line.
sed 's/wrist_3_link/wrist_9_link/' "$TMP/ur5e.srdf" > "$TMP/bad.srdf"
if "$FMP" robot setup --urdf "$SRC/robots/ur5e/ur5e.urdf" --srdf "$TMP/bad.srdf" \
  --out "$TMP/bad" > "$TMP/bad.txt" 2>&1; then
  fail "an unknown link was accepted"
fi
grep -q "bad.srdf:16: <disable_collisions>: link2 'wrist_9_link' is not a link" "$TMP/bad.txt" \
  || { cat "$TMP/bad.txt"; fail "message"; }
[ ! -e "$TMP/bad/ur5e.fmp.json" ] || fail "a config was written for a refused SRDF"
echo "robot setup: ok"
