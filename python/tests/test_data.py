"""fmp.open: robots, scenes, problems, trajectories and eval results equal `fmp db query` rows."""
import json

import numpy as np
import pytest

import fmp
from conftest import cli_query

PROBLEM_COLUMNS = ("id, scene_id, robot_id, family, split, seed, start, start_shape, goal, goal_shape, "
                   "goal_pose, goal_pose_shape, target_region")


def same_json(a, b, path="value"):
    """Equal up to float rounding of the JSON text (nested dicts and lists)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), path
        for k in a:
            same_json(a[k], b[k], f"{path}/{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            same_json(x, y, f"{path}/{i}")
    elif isinstance(a, float) or isinstance(b, float):
        assert a == pytest.approx(b, rel=1e-15, abs=1e-15), path
    else:
        assert a == b, path


def test_problems_equal_the_cli_query(shard):
    cli = cli_query(shard, f"SELECT {PROBLEM_COLUMNS} FROM problems ORDER BY id")
    problems = fmp.open(shard).problems()
    assert len(cli) == 2 and problems["id"].tolist() == [row["id"] for row in cli]
    for name in ("scene_id", "robot_id"):
        assert problems[name].tolist() == [row[name] for row in cli]
    for name in ("family", "split", "seed", "target_region"):
        assert problems[name] == [row[name] for row in cli]
    for name in ("start", "goal", "goal_pose"):
        assert problems[name].dtype == np.float64
        np.testing.assert_array_equal(problems[name], np.array([row[name] for row in cli]))
    assert problems["start"].shape == (2, 6) and problems["goal_pose"].shape == (2, 4, 4)


def test_problems_by_split(shard):
    db = fmp.open(shard)
    assert db.problems("train")["id"].tolist() == db.problems()["id"].tolist()
    held = db.problems(split="heldout")
    assert len(held["id"]) == 0 and held["start"].shape == (0, 0)
    with pytest.raises(fmp.Error, match="split 'test'"):
        db.problems("test")


def test_robots_equal_the_cli_query(shard):
    cli = cli_query(shard, "SELECT id, name, dof, joint_names_json, base_link, tip_link, urdf_hash FROM robots")
    robots = fmp.open(shard).robots()
    assert len(robots) == len(cli) == 1
    for key in ("id", "name", "dof", "base_link", "tip_link", "urdf_hash"):
        assert robots[0][key] == cli[0][key]
    assert robots[0]["joint_names"] == json.loads(cli[0]["joint_names_json"])


def test_scenes_and_a_scene_equal_the_cli_query(shard):
    db = fmp.open(shard)
    scenes = db.scenes()
    cli = cli_query(shard, "SELECT id, family, seed, spec_id, obstacles_json, points, points_shape, "
                           "mesh_vertices, mesh_vertices_shape, mesh_faces, mesh_faces_shape, "
                           "base_pose, base_pose_shape FROM scenes ORDER BY id")
    assert scenes["id"].tolist() == [row["id"] for row in cli]
    assert scenes["family"] == [row["family"] for row in cli]
    assert scenes["seed"] == [row["seed"] for row in cli]
    assert scenes["split"] == ["train"]
    scene = db.scene(cli[0]["id"])
    assert scene.id == cli[0]["id"] and scene.family == cli[0]["family"]
    same_json(scene.obstacles, json.loads(cli[0]["obstacles_json"]), "obstacles")
    assert scene.points.dtype == np.float32 and scene.points.shape == (4096, 3)
    np.testing.assert_array_equal(scene.points, np.array(cli[0]["points"], dtype=np.float32))
    np.testing.assert_array_equal(scene.mesh_vertices, np.array(cli[0]["mesh_vertices"], dtype=np.float32))
    np.testing.assert_array_equal(scene.mesh_faces, np.array(cli[0]["mesh_faces"], dtype=np.int32))
    np.testing.assert_array_equal(scene.base_pose, np.array(cli[0]["base_pose"]))
    assert isinstance(scene.metadata, dict)


def test_trajectories_equal_the_cli_query(shard):
    cli = cli_query(shard, "SELECT id, problem_id, planner, status, waypoints, waypoints_shape, time_s, "
                           "length_rad FROM trajectories ORDER BY id")
    trajectories = fmp.open(shard).trajectories()
    assert len(trajectories) == len(cli) > 0
    for mine, theirs in zip(trajectories, cli):
        for key in ("id", "problem_id", "planner", "status", "time_s", "length_rad"):
            assert mine[key] == theirs[key], key
        if theirs["waypoints"] is None:
            assert mine["waypoints"] is None
        else:
            assert mine["waypoints"].shape == tuple(json.loads(theirs["waypoints_shape"]))
            np.testing.assert_array_equal(mine["waypoints"], np.array(theirs["waypoints"]))
    one = fmp.open(shard).trajectories(problem_id=cli[0]["problem_id"])
    assert [t["id"] for t in one] == [row["id"] for row in cli if row["problem_id"] == cli[0]["problem_id"]]


def test_eval_results_equal_the_cli_query(results):
    cli = cli_query(results, "SELECT r.*, e.planner FROM eval_results r JOIN eval_runs e "
                             "ON e.id = r.eval_run_id ORDER BY r.id")
    rows = fmp.open(results).eval_results()
    assert len(rows) == len(cli) == 1
    for mine, theirs in zip(rows, cli):
        details = theirs.pop("details_json")
        assert mine.pop("details") == (json.loads(details) if details else {})
        assert mine == theirs
    runs = fmp.open(results).eval_runs()
    assert [r["planner"] for r in runs] == ["rrtc"] and isinstance(runs[0]["settings"], dict)


def test_query_decodes_arrays_and_binds_parameters(shard):
    db = fmp.open(shard)
    rows = db.query("SELECT id, start, start_shape, length(start) AS bytes FROM problems WHERE id = ?1", [2])
    assert list(rows[0]) == ["id", "start", "bytes"] and rows[0]["bytes"] == 48
    np.testing.assert_array_equal(rows[0]["start"], db.problems()["start"][1])
    # A blob without its shape stays bytes.
    assert isinstance(db.query("SELECT start FROM problems LIMIT 1")[0]["start"], bytes)


def test_read_only_and_errors(shard, tmp_path):
    db = fmp.open(shard)
    with pytest.raises(fmp.Error, match="readonly|read-only|read only"):
        db.query("DELETE FROM problems")
    with pytest.raises(fmp.Error, match="no scene with id 99"):
        db.scene(99)
    missing = tmp_path / "missing.db"
    with pytest.raises(fmp.Error, match="missing.db"):
        fmp.open(missing)
    assert not missing.exists()
