"""fmp.torch.TrajectoryDataset: fmp train's samples, equal to the trainer's own batches."""
import json

import numpy as np
import pytest
import torch

import fmp
from conftest import ROOT, cli_query, run_cli
from fmp.torch import TrajectoryDataset


@pytest.fixture(scope="module")
def dataset_db(tmp_path_factory):
    """Three tabletop scenes with two problems each and their expert trajectories."""
    out = tmp_path_factory.mktemp("dataset") / "dataset.db"
    run_cli("-q", "generate", "--spec", ROOT / "scenes/specs/tabletop_clutter.json", "--scenes", 3,
            "--problems-per-scene", 2, "--seed", 1, "--out", out)
    run_cli("-q", "expert", "--db", out, "--workers", 2, "--timeout", 5)
    return out


SETTINGS = dict(chunk=8, seed=3, batch=12, scenes_per_batch=2, val_fraction=0.34)


def trainer_batch(ds, step):
    return fmp._fmp._trainer_batch(ds.path, json.dumps(ds.settings), ds.robot, step)


@pytest.mark.parametrize("augment", ["none", "yaw"])
def test_step_batches_equal_the_trainers_own(dataset_db, augment):
    ds = TrajectoryDataset(dataset_db, augment=augment, normalize=True, **SETTINGS)
    for step in (0, 1, 7):
        mine, ref = ds.step_batch(step), trainer_batch(ds, step)
        b = mine["q"].shape[0]
        assert b == 12
        for name in ("q", "goal", "robot_points", "scene_points"):
            np.testing.assert_array_equal(mine[name].numpy(), ref[name], err_msg=name)
        np.testing.assert_array_equal(mine["target"].reshape(b, -1).numpy(), ref["target"])
        mask = mine["mask"].unsqueeze(-1).expand(mine["target"].shape).reshape(b, -1)
        np.testing.assert_array_equal(mask.numpy(), ref["mask"])
        turned = mine["scene_yaw"].abs().max().item()
        assert (turned > 0) == (augment == "yaw")
    # A DataLoader over the batch sampler gives the same batches.
    loader = torch.utils.data.DataLoader(ds, batch_sampler=ds.train_batches(2))
    for step, batch in enumerate(loader):
        np.testing.assert_array_equal(batch["q"].numpy(), trainer_batch(ds, step)["q"])


def test_samples_are_the_stored_trajectories(dataset_db):
    ds = TrajectoryDataset(dataset_db, **SETTINGS)
    val = TrajectoryDataset(dataset_db, split="val", **SETTINGS)
    rows = cli_query(dataset_db, "SELECT t.id, t.waypoints, t.waypoints_shape, p.goal, p.goal_shape, p.scene_id "
                                 "FROM trajectories t "
                                 "JOIN problems p ON p.id = t.problem_id WHERE t.status = 'success' "
                                 "ORDER BY t.id")
    val_scenes = set(ds.provenance["val_scene_ids"])
    train_rows = [r for r in rows if r["scene_id"] not in val_scenes]
    assert len(ds) == sum(len(r["waypoints"]) - 1 for r in train_rows)
    assert len(val) == sum(len(r["waypoints"]) - 1 for r in rows if r["scene_id"] in val_scenes)
    assert len(ds) > 0 and len(val) > 0
    index = 0
    for r in train_rows:
        w = np.array(r["waypoints"])
        for t in (0, len(w) - 2):  # the first sample of a trajectory and its last
            s = ds[index + t]
            assert s["trajectory_id"].item() == r["id"] and s["waypoint"].item() == t
            np.testing.assert_allclose(s["q"].numpy(), w[t], atol=1e-6)
            np.testing.assert_allclose(s["goal"].numpy(), r["goal"], atol=1e-6)
            steps = np.diff(w[t:t + 9], axis=0)
            np.testing.assert_allclose(s["target"][:len(steps)].numpy(), steps, atol=1e-6)
            assert s["mask"].tolist() == [1.0] * len(steps) + [0.0] * (8 - len(steps))
            assert s["scene_points"].shape == (2048, 3) and s["robot_points"].shape == (256, 3)
        index += len(w) - 1
    # The robot cloud moves with q: it equals robot_points(q) (q given back in float32).
    s = ds[3]
    np.testing.assert_allclose(ds.robot_points(s["q"].double().numpy()).numpy(),
                               s["robot_points"].numpy(), atol=1e-6)


def test_yaw_augmentation_turns_scene_and_base_joint_together(dataset_db):
    plain = TrajectoryDataset(dataset_db, **SETTINGS)
    turned = TrajectoryDataset(dataset_db, augment="yaw", **SETTINGS)
    a, b = plain[5], turned[5]
    key = turned._key(5)
    assert key[0] == 5 and key[1] != 0.0
    c, s = np.cos(key[1]), np.sin(key[1])
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    np.testing.assert_allclose(b["scene_points"].numpy(), a["scene_points"].numpy() @ rot.T, atol=1e-5)
    np.testing.assert_allclose(b["q"][0].item() - a["q"][0].item(), key[2], atol=1e-5)
    np.testing.assert_array_equal(b["q"][1:].numpy(), a["q"][1:].numpy())
    np.testing.assert_array_equal(b["target"].numpy(), a["target"].numpy())
    # The arm turns with the base joint: the wrist's points turn by the scene's angle.
    np.testing.assert_allclose(b["robot_points"][-32:].numpy(), a["robot_points"][-32:].numpy() @ rot.T,
                               atol=1e-4)
    # Another epoch draws another rotation; the same epoch the same one.
    turned.set_epoch(1)
    assert turned._key(5)[1] != key[1]
    turned.set_epoch(0)
    assert turned._key(5) == key


def test_bad_arguments_raise_fmp_errors(dataset_db):
    with pytest.raises(fmp.Error, match="split 'test': expected train or val"):
        TrajectoryDataset(dataset_db, split="test")
    with pytest.raises(fmp.Error, match="--augment must be none or yaw, got 'roll'"):
        TrajectoryDataset(dataset_db, augment="roll")
    ds = TrajectoryDataset(dataset_db, **SETTINGS)
    with pytest.raises(fmp.Error, match=f"sample {len(ds)} of split train is out of range: it has {len(ds)} samples"):
        ds[len(ds)]
    with pytest.raises(fmp.Error, match="model.chunk must be a number"):
        TrajectoryDataset(dataset_db, settings={"model": {"chunk": "big"}})
    with pytest.raises(fmp.Error, match="no successful expert trajectories"):
        empty = dataset_db.parent / "empty.db"
        run_cli("-q", "generate", "--spec", ROOT / "scenes/specs/tabletop_clutter.json", "--scenes", 1,
                "--problems-per-scene", 1, "--seed", 2, "--out", empty)
        TrajectoryDataset(empty)
