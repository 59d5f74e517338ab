"""fmp.Checker: the sphere tier equals Bullet on random configurations, known verdicts, motions,
distances, the GIL released, errors."""
import threading

import numpy as np
import pytest

import fmp


@pytest.fixture(scope="module")
def ur5e():
    return fmp.Robot()


@pytest.fixture(scope="module")
def scene(shard):
    return fmp.open(shard).scene(1)


def sphere(name, xyz, radius):
    return {"name": name, "kind": "sphere", "radius": radius,
            "pose": {"xyz": list(xyz), "quat_wxyz": [1, 0, 0, 0]}}


def test_spheres_tier_equals_bullet_on_1000_random_configurations(ur5e, scene):
    q = ur5e.random_configurations(1000, seed=1)
    spheres = fmp.Checker(ur5e, scene, tier="spheres")
    bullet = fmp.Checker(ur5e, scene, tier="bullet")
    assert spheres.tier == "spheres" and bullet.tier == "bullet"
    verdict = spheres.valid(q)
    assert verdict.dtype == bool and verdict.shape == (1000,)
    np.testing.assert_array_equal(verdict, bullet.valid(q))
    # Both verdicts occur, and the screen handed some configurations to Bullet that Bullet cleared.
    assert 100 < verdict.sum() < 900
    stats = spheres.screen_stats()
    assert stats["configurations"] == 1000 and stats["flagged"] >= 1000 - verdict.sum()
    assert bullet.screen_stats() is None
    # One at a time, the same answers.
    for i in range(0, 1000, 37):
        assert bullet.valid(q[i]) == verdict[i]


def test_obstacle_dicts_give_the_scene_verdicts(ur5e, scene):
    q = ur5e.random_configurations(300, seed=4)
    from_dicts = fmp.Checker(ur5e, scene.obstacles, tier="bullet")
    assert from_dicts.obstacle_count == scene.obstacle_count
    np.testing.assert_array_equal(from_dicts.valid(q), fmp.Checker(ur5e, scene, tier="bullet").valid(q))


def test_known_verdicts(ur5e):
    q = np.zeros(6)
    tool = ur5e.fk(q)["tool"][:3, 3]
    for tier in ("spheres", "bullet"):
        assert fmp.Checker(ur5e, None, tier=tier).valid(q)  # no obstacles, no self collision at zero
        at_tool = fmp.Checker(ur5e, [sphere("ball", tool, 0.03)], tier=tier)
        assert not at_tool.valid(q)
        far = fmp.Checker(ur5e, [sphere("ball", [3.0, 3.0, 3.0], 0.1)], tier=tier)
        assert far.valid(q)
        assert far.distances(q, threshold=0.5) == 0.5  # nothing within the threshold


def test_distance_to_a_sphere_in_front_of_the_tool(ur5e):
    q = np.zeros(6)
    tool = ur5e.fk(q)["tool"]
    # At zero the arm reaches out along -x: a ball 30 cm further out, radius 5 cm.
    centre = tool[:3, 3] + np.array([-0.3, 0.0, 0.0])
    bullet = fmp.Checker(ur5e, [sphere("ball", centre, 0.05)], tier="bullet")
    spheres = fmp.Checker(ur5e, [sphere("ball", centre, 0.05)], tier="spheres")
    d = bullet.distances(q, threshold=1.0)
    assert 0.0 < d < 0.25 + 1e-9  # the tool flange is nearer than its origin, never farther
    assert spheres.distances(q, threshold=1.0) == pytest.approx(d, abs=1e-9)


def test_distances_agree_between_tiers(ur5e, scene):
    q = ur5e.random_configurations(200, seed=5)
    bullet = fmp.Checker(ur5e, scene, tier="bullet").distances(q, threshold=0.3)
    spheres = fmp.Checker(ur5e, scene, tier="spheres").distances(q, threshold=0.3)
    assert bullet.shape == (200,)
    np.testing.assert_allclose(spheres, bullet, atol=1e-9)
    assert (bullet <= 0.3).all() and (bullet < 0).any()
    # A configuration with clearance is free of the scene (self collision aside).
    free = fmp.Checker(ur5e, scene, tier="bullet").valid(q)
    assert not free[bullet <= 0].any()


def test_motions(ur5e, scene):
    a = ur5e.random_configurations(200, seed=6)
    b = ur5e.random_configurations(200, seed=7)
    bullet = fmp.Checker(ur5e, scene, tier="bullet")
    spheres = fmp.Checker(ur5e, scene, tier="spheres")
    moves = bullet.motions_free(a, b, resolution=0.02)
    np.testing.assert_array_equal(spheres.motions_free(a, b, resolution=0.02), moves)
    # A free motion ends at a free configuration; a zero-length motion checks its end only.
    assert bullet.valid(b)[moves].all()
    np.testing.assert_array_equal(bullet.motions_free(a, a), bullet.valid(a))
    assert moves.any() and not moves.all()


def test_threads_share_a_checker(ur5e, scene):
    checker = fmp.Checker(ur5e, scene, tier="spheres")
    q = ur5e.random_configurations(2000, seed=8)
    expected = checker.valid(q)
    answers = [None] * 4

    def work(i):
        answers[i] = checker.valid(q)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a in answers:
        np.testing.assert_array_equal(a, expected)


def test_errors(ur5e, scene):
    checker = fmp.Checker(ur5e, scene)
    q = ur5e.random_configurations(5, seed=1)
    q[3, 2] = 4.0
    with pytest.raises(fmp.Error, match=r"valid: q\[3\]: .*elbow_joint"):
        checker.valid(q)
    with pytest.raises(fmp.Error, match=r"valid: q has shape \[5, 7\]"):
        checker.valid(np.zeros((5, 7)))
    with pytest.raises(fmp.Error, match="tier"):
        fmp.Checker(ur5e, scene, tier="fcl")
    with pytest.raises(fmp.Error, match="motions_free: a has shape"):
        checker.motions_free(np.zeros((2, 6)), np.zeros((3, 6)))
    with pytest.raises(fmp.Error, match="obstacles"):
        fmp.Checker(ur5e, [{"name": "x", "kind": "box", "size": [1, 1],
                            "pose": {"xyz": [0, 0, 0], "quat_wxyz": [1, 0, 0, 0]}}])
