"""fmp.Robot: FK equal to `fmp robot fk --json`, Jacobians, limits, the sphere model, errors."""
import json

import numpy as np
import pytest

import fmp
from conftest import ROOT, run_cli

# Known configurations of the UR5e (rad): zero, a reaching pose, joints near their limits.
KNOWN_Q = [
    [0, 0, 0, 0, 0, 0],
    [0.3, -1.2, 1.5, -0.8, 1.57, 0.2],
    [-6.2, -3.0, 3.1, 6.2, -6.2, 6.0],
]


def rotation(quat_wxyz):
    w, x, y, z = quat_wxyz
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


@pytest.fixture(scope="module")
def ur5e():
    return fmp.Robot()


def test_properties_of_the_default_ur5e(ur5e):
    assert ur5e.name == "ur5e"
    assert ur5e.dof == 6
    assert ur5e.joint_names == ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    assert ur5e.base_link == "base_link" and ur5e.tip_link == "tool0"
    assert ur5e.link_names[0] == "base_link" and "tool0" in ur5e.link_names
    np.testing.assert_allclose(ur5e.lower[2], -np.pi)
    np.testing.assert_allclose(ur5e.upper[2], np.pi)
    assert ur5e.lower.shape == ur5e.upper.shape == (6,)
    assert (ur5e.lower < ur5e.upper).all()


@pytest.mark.parametrize("q", KNOWN_Q)
def test_fk_equals_the_cli(ur5e, q):
    cli = json.loads(run_cli("robot", "fk", "--q", ",".join(map(repr, q)), "--json"))
    poses = ur5e.fk(np.array(q, dtype=float))
    assert poses["links"].shape == (len(ur5e.link_names), 4, 4)
    for i, name in enumerate(ur5e.link_names):
        pose = poses["links"][i]
        np.testing.assert_allclose(pose[:3, 3], cli["links"][name]["xyz"], atol=1e-12, err_msg=name)
        np.testing.assert_allclose(pose[:3, :3], rotation(cli["links"][name]["quat_wxyz"]), atol=1e-12,
                                   err_msg=name)
        np.testing.assert_array_equal(pose[3], [0, 0, 0, 1])
    assert cli["end_effector"]["link"] == ur5e.tip_link
    np.testing.assert_allclose(poses["tool"][:3, 3], cli["end_effector"]["xyz"], atol=1e-12)
    np.testing.assert_allclose(poses["tool"][:3, :3], rotation(cli["end_effector"]["quat_wxyz"]), atol=1e-12)


def test_batched_fk_equals_one_at_a_time(ur5e):
    q = ur5e.random_configurations(50, seed=3)
    batch = ur5e.fk(q)
    assert batch["links"].shape == (50, len(ur5e.link_names), 4, 4)
    assert batch["tool"].shape == (50, 4, 4)
    for i in range(50):
        one = ur5e.fk(q[i])
        np.testing.assert_array_equal(batch["links"][i], one["links"])
        np.testing.assert_array_equal(batch["tool"][i], one["tool"])


def test_jacobian_equals_finite_differences(ur5e):
    q = np.array(KNOWN_Q[1])
    jac = ur5e.jacobian(q)
    assert jac.shape == (6, 6)
    h = 1e-6
    tool = ur5e.fk(q)["tool"]
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = h
        plus, minus = ur5e.fk(q + dq)["tool"], ur5e.fk(q - dq)["tool"]
        np.testing.assert_allclose(jac[:3, j], (plus[:3, 3] - minus[:3, 3]) / (2 * h), atol=1e-7)
        # Angular velocity: the skew part of dR R^T.
        w = ((plus[:3, :3] - minus[:3, :3]) / (2 * h)) @ tool[:3, :3].T
        np.testing.assert_allclose(jac[3:, j], [w[2, 1], w[0, 2], w[1, 0]], atol=1e-7)
    batch = ur5e.jacobian(np.stack([q, q]))
    assert batch.shape == (2, 6, 6)
    np.testing.assert_array_equal(batch[1], jac)


def test_point_jacobian_of_an_offset_point(ur5e):
    q = np.array(KNOWN_Q[1])
    point = np.array([0.0, 0.0, 0.1])  # 10 cm along the tool's z axis
    jac = ur5e.jacobian(q, link="tool0", point=point)
    at_origin = ur5e.jacobian(q)
    r = ur5e.fk(q)["tool"][:3, :3] @ point
    # v_point = v_origin + w x r
    np.testing.assert_allclose(jac[:3], at_origin[:3] + np.cross(at_origin[3:].T, r).T, atol=1e-12)
    np.testing.assert_allclose(jac[3:], at_origin[3:], atol=1e-12)


def test_limits(ur5e):
    inside = ur5e.random_configurations(20, seed=1)
    assert ur5e.within_limits(inside).all()
    assert ((inside >= ur5e.lower) & (inside <= ur5e.upper)).all()
    outside = inside.copy()
    outside[4, 2] = 3.5  # elbow beyond pi
    flags = ur5e.within_limits(outside)
    assert flags.tolist() == [i != 4 for i in range(20)]
    with pytest.raises(fmp.Error, match="elbow_joint"):
        ur5e.fk(outside[4])
    assert ur5e.fk(outside[4], check_limits=False)["tool"].shape == (4, 4)


def test_random_configurations_are_seeded(ur5e):
    np.testing.assert_array_equal(ur5e.random_configurations(5, seed=9), ur5e.random_configurations(5, seed=9))
    assert not np.array_equal(ur5e.random_configurations(5, seed=9), ur5e.random_configurations(5, seed=10))


def test_sphere_model(ur5e):
    spheres, bodies = ur5e.spheres()
    assert spheres.ndim == 2 and spheres.shape[1] == 5 and len(spheres) > 10
    assert len(bodies) == len(spheres)
    assert (spheres[:, 4] > 0).all()
    for row, body in zip(spheres, bodies):
        assert ur5e.link_names[int(row[0])] == body
        assert body in ur5e.bodies


def test_from_db_is_the_stored_robot(shard, ur5e):
    stored = fmp.Robot.from_db(shard)
    assert stored.joint_names == ur5e.joint_names
    assert stored.link_names == ur5e.link_names
    q = ur5e.random_configurations(10, seed=2)
    np.testing.assert_array_equal(stored.fk(q)["tool"], ur5e.fk(q)["tool"])
    assert fmp.open(shard).robot(1).dof == 6
    with pytest.raises(fmp.Error, match="robots row 7"):
        fmp.Robot.from_db(shard, 7)


def test_a_missing_urdf_raises_fmp_error_naming_the_file(tmp_path):
    missing = tmp_path / "nowhere" / "arm.urdf"
    with pytest.raises(fmp.Error, match="arm.urdf") as raised:
        fmp.Robot(str(missing))
    assert isinstance(raised.value, RuntimeError)
    assert str(missing) in str(raised.value)


def test_a_malformed_urdf_names_the_file(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='hinge'><parent link='a'/>"
                   "<child link='b'/></joint><link name='b'/></robot>")
    with pytest.raises(fmp.Error, match="bad.urdf"):
        fmp.Robot(str(bad))


def test_a_wrong_shape_names_both_shapes(ur5e):
    with pytest.raises(fmp.Error, match=r"fk: q has shape \[3, 5\], expected \[6\] or \[N, 6\]"):
        ur5e.fk(np.zeros((3, 5)))


def test_another_urdf_with_base_and_tip(ur5e):
    forearm = fmp.Robot(str(ROOT / "robots/ur5e/ur5e.urdf"), tip_link="forearm_link")
    assert forearm.dof == 3 and forearm.tip_link == "forearm_link"
    q = np.array([0.3, -1.2, 1.5])
    full = ur5e.fk(np.concatenate([q, np.zeros(3)]))
    np.testing.assert_allclose(forearm.fk(q)["tool"], full["links"][ur5e.link_names.index("forearm_link")],
                               atol=1e-12)
