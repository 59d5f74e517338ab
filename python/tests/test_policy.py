"""fmp.Policy: planning on a numpy point cloud with the shipped model, the robot self-filter, errors."""
import numpy as np
import pytest

import fmp

START = np.array([-1.2, -1.2, 1.6, -1.9, -1.57, 0.0])
GOAL = np.array([1.2, -1.2, 1.6, -1.9, -1.57, 0.0])


@pytest.fixture(scope="module")
def ur5e():
    return fmp.Robot()


@pytest.fixture(scope="module")
def policy(ur5e):
    return fmp.Policy("ur5e-fmp", robot=ur5e)


def table_top():
    """40 x 40 points of a table top below and beside the arm (base frame, m)."""
    i, j = np.meshgrid(np.arange(40), np.arange(40), indexing="ij")
    return np.stack([0.305 + 0.01 * i.ravel(), -0.195 + 0.01 * j.ravel(),
                     np.full(i.size, -0.3)], axis=1).astype(np.float32)


def box_surface(centre, size, count, rng):
    """`count` points on the faces of an axis-aligned box."""
    p = rng.uniform(-0.5, 0.5, size=(count, 3))
    axis = rng.integers(0, 3, size=count)
    p[np.arange(count), axis] = np.where(rng.random(count) < 0.5, -0.5, 0.5)
    return (np.asarray(centre) + p * np.asarray(size)).astype(np.float32)


def sphere_clearance(robot, q, points):
    """Least distance (m) from each point to the surface of the robot's spheres at q."""
    spheres, _ = robot.spheres()
    links = robot.fk(q)["links"]
    least = np.full(len(points), np.inf)
    for body, x, y, z, radius in spheres:
        pose = links[int(body)]
        centre = pose[:3, :3] @ np.array([x, y, z]) + pose[:3, 3]
        least = np.minimum(least, np.linalg.norm(points - centre, axis=1) - radius)
    return least


def robot_points(robot, q, rng):
    """Points inside the robot's own links at q, found by Bullet's exact geometry (not by the
    sphere model): candidates near every link origin that collide as a 2 mm sphere."""
    origins = robot.fk(q)["links"][:, :3, 3]
    candidates = (origins[:, None, :] + rng.uniform(-0.08, 0.08, size=(len(origins), 40, 3)))
    inside = []
    for p in candidates.reshape(-1, 3):
        probe = {"name": "p", "kind": "sphere", "radius": 0.002,
                 "pose": {"xyz": p.tolist(), "quat_wxyz": [1, 0, 0, 0]}}
        if not fmp.Checker(robot, [probe], tier="bullet").valid(q):
            inside.append(p)
    return np.array(inside, dtype=np.float32)


def test_plan_on_a_numpy_cloud_starts_at_the_start(policy):
    result = policy.plan(table_top(), START, GOAL, n=16, seed=1)
    path = result["path"]
    assert path.dtype == np.float64 and path.ndim == 2 and path.shape[1] == 6
    assert path.shape[0] >= 2
    np.testing.assert_allclose(path[0], START, atol=1e-6)
    assert result["points_in"] == 1600 and result["points_removed"] == 0
    assert result["points_kept"] == 1600 and result["obstacles"] == 20
    assert result["candidates"] == 16 and 0 <= result["chosen"] < 16
    if result["satisfied"]:
        np.testing.assert_allclose(path[-1], GOAL, atol=1e-9)
        assert np.abs(np.diff(path, axis=0)).max() <= policy.max_step_rad + 1e-9
    assert set(result["times"]) == {"filter_s", "obstacles_s", "sample_s", "select_s",
                                    "complete_s", "total_s"}
    # The same seed, the same path.
    again = policy.plan(table_top(), START, GOAL, n=16, seed=1)
    np.testing.assert_array_equal(again["path"], path)


def test_remove_robot_points_removes_the_robot_and_keeps_a_box_beside_it(ur5e, policy):
    rng = np.random.default_rng(3)
    q = np.array([0.3, -1.2, 1.4, -1.8, -1.57, 0.2])
    on_robot = robot_points(ur5e, q, rng)
    assert len(on_robot) >= 50
    box = box_surface([0.0, 0.7, 0.15], [0.2, 0.2, 0.3], 2000, rng)
    assert sphere_clearance(ur5e, q, box).min() >= 0.3
    cloud = np.concatenate([on_robot, box])
    kept = policy.remove_robot_points(cloud, q)
    assert kept.dtype == np.float32 and kept.shape == box.shape
    np.testing.assert_array_equal(kept, box)
    # The filter follows the robot: with the arm turned away, the points stay.
    turned = q.copy()
    turned[0] += 2.5
    assert len(policy.remove_robot_points(on_robot, turned, margin=0.0)) > len(on_robot) // 2


def test_plan_writes_the_robot_out_of_the_scene(policy, ur5e):
    rng = np.random.default_rng(4)
    cloud = np.concatenate([robot_points(ur5e, START, rng), table_top()])
    result = policy.plan(cloud, START, GOAL, n=4)
    assert result["points_removed"] == len(cloud) - 1600 and result["points_kept"] == 1600


def test_errors_raise_fmp_error_with_the_message(policy):
    with pytest.raises(fmp.Error, match=r"plan: cloud has shape \[1600, 2\], expected \[P, 3\]"):
        policy.plan(table_top()[:, :2], START, GOAL)
    with pytest.raises(fmp.Error, match=r"plan: start has shape \[5\], expected \[6\]"):
        policy.plan(table_top(), START[:5], GOAL)
    with pytest.raises(fmp.Error, match=r"remove_robot_points: cloud has shape \[3\]"):
        policy.remove_robot_points(np.zeros(3), START)
    with pytest.raises(fmp.Error, match="no shipped model"):
        fmp.Policy("no-such-model")
