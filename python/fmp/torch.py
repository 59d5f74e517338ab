"""fmp.torch: the samples `fmp train` learns from, as a PyTorch dataset.

    import torch
    from fmp.torch import TrajectoryDataset
    ds = TrajectoryDataset("dataset.db", split="train", chunk=16, augment="yaw", seed=1)
    len(ds), ds[0]["target"].shape                     # samples, [H, dof]
    # any order, one augmentation per sample and epoch (ds.set_epoch(e)):
    loader = torch.utils.data.DataLoader(ds, batch_size=64, shuffle=True)
    # or exactly fmp train's batches, step by step (same seed, same samples, same rotations):
    loader = torch.utils.data.DataLoader(ds, batch_sampler=ds.train_batches(steps=2000))

A sample is one waypoint t of a successful expert trajectory with an increment ahead, built by
the same C++ code the trainer uses (policy::TrainingData): scene_points float32 [Ns, 3] (the
scene's cloud resampled to Ns, base frame, m), robot_points [Nr, 3] (the points pre-sampled on
the links, moved by FK to q), q and goal [dof] (rad), target [H, dof] (the next H increments
q_{t+h+1} - q_{t+h}; 0 past the trajectory's end), mask [H] (1 where an increment exists), and
the int64 ids trajectory_id, problem_id, scene_id, waypoint. normalize=True gives q, goal and
target as the network sees them (fmp train's per-joint statistics, `normalization`).
"""

import json as _json

import torch as _torch
from torch.utils.data import Dataset as _Dataset
from torch.utils.data import Sampler as _Sampler

from . import _fmp
from ._fmp import Error, Robot

__all__ = ["TrajectoryDataset", "StepBatches"]

_ARRAYS = ("scene_points", "robot_points", "q", "goal", "target", "mask")
_IDS = ("trajectory_id", "problem_id", "scene_id", "waypoint")


def _os_path(path):
    import os
    return os.fspath(path)


class TrajectoryDataset(_Dataset):
    """Map-style dataset of fmp train's samples of one split (train or val) of a database.

    The keyword arguments are fmp train's flags of the same names (`fmp train --help`); they
    decide the samples (chunk H, point counts, the validation split, augmentation, and, for
    train_batches, the batch plan). `settings`: a model file's train_settings dict instead
    (fmp.open(db).query("SELECT ...") or `fmp model info --json`); keyword arguments given
    explicitly are then ignored. `robot`: an fmp.Robot (default: the database's robot).

    Indexing: ds[i] (i in range(len(ds))) draws sample i, augmented (augment="yaw") by a
    rotation seeded by (seed, i, epoch); ds[(i, scene_yaw, shift)] is sample i turned by that
    rotation (the keys train_batches yields). The database is opened read-only.
    """

    def __init__(self, db, split="train", chunk=16, *, scene_points=2048, robot_points=256,
                 augment="none", seed=1, batch=64, scenes_per_batch=4, val_fraction=0.1,
                 max_trajectories=0, val_samples=512, normalize=False, robot=None,
                 settings=None):
        if split not in ("train", "val"):
            raise Error(f"TrajectoryDataset: split '{split}': expected train or val")
        if settings is None:
            settings = {
                "seed": int(seed), "batch": int(batch), "scenes_per_batch": int(scenes_per_batch),
                "val_fraction": float(val_fraction), "max_trajectories": int(max_trajectories),
                "val_samples": int(val_samples), "augment": augment,
                "model": {"chunk": int(chunk), "scene_points": int(scene_points),
                          "robot_points": int(robot_points)},
            }
        self.path = _os_path(db)
        self.split = split
        self.normalize = bool(normalize)
        self.robot = robot if robot is not None else Robot.from_db(self.path)
        self._data = _fmp.TrainingData(self.path, _json.dumps(settings), self.robot)
        self.settings = _json.loads(self._data.settings_json)
        self.provenance = _json.loads(self._data.provenance_json)
        self.hash = self._data.hash
        self.epoch = 0
        norm = self._data.normalization
        self.normalization = {k: _torch.as_tensor(v, dtype=_torch.float32)
                              for k, v in norm.items() if k != "max_step_rad"}
        self.max_step_rad = norm["max_step_rad"]
        self._len = self._data.size(split)

    def __len__(self):
        return self._len

    def __repr__(self):
        return (f"<fmp.torch.TrajectoryDataset {self.path!r} split={self.split} "
                f"samples={self._len} chunk={self.settings['model']['chunk']}>")

    def set_epoch(self, epoch):
        """The epoch the per-sample augmentation of ds[i] is drawn for."""
        self.epoch = int(epoch)

    def _key(self, key):
        if isinstance(key, int) or (hasattr(key, "__index__") and not isinstance(key, (tuple, list))):
            index = key.__index__()
            if index < 0:
                index += self._len
            if self.split == "train":
                return self._data.augmented_key(index, self.epoch)
            return (index, 0.0, 0.0)
        return tuple(key)

    def batch(self, keys):
        """The samples of `keys` stacked into tensors [B, ...] in one native call (faster than
        collating ds[k] one by one)."""
        keys = [self._key(k) for k in keys]
        raw = self._data.samples(self.split, keys)
        out = {name: _torch.from_numpy(raw[name]) for name in _ARRAYS + _IDS}
        if self.normalize:
            n = self.normalization
            out["q"] = (out["q"] - n["q_mean"]) / n["q_std"]
            out["goal"] = (out["goal"] - n["q_mean"]) / n["q_std"]
            out["target"] = (out["target"] - n["dq_mean"]) / n["dq_std"]
        return out

    def __getitem__(self, key):
        return {name: value[0] for name, value in self.batch([key]).items()}

    def step_batch(self, step):
        """fmp train's batch at training step `step`, stacked as batch() stacks, plus scene_of
        (the batch scene of each sample) and scene_yaw (each batch scene's rotation)."""
        if self.split != "train":
            raise Error("step_batch: fmp train's batches come from the train split")
        plan = self._data.step_batch(int(step))
        out = self.batch(plan["keys"])
        out["scene_of"] = _torch.tensor(plan["scene_of"], dtype=_torch.int64)
        out["scene_yaw"] = _torch.tensor(plan["scene_yaw"], dtype=_torch.float64)
        return out

    def train_batches(self, steps, start=0):
        """A batch sampler yielding the keys of fmp train's batches of steps start..steps-1."""
        return StepBatches(self, steps, start)

    def robot_points(self, q):
        """The samples' robot cloud at configurations q [N, dof] (or [dof]) as a float32 tensor
        [N, Nr, 3] (or [Nr, 3]): what a policy trained on this dataset needs when it rolls out."""
        return _torch.from_numpy(self._data.robot_points(q))

    def validation_keys(self):
        """The fixed validation samples fmp train scores (keys into the val split)."""
        return self._data.validation_keys()


class StepBatches(_Sampler):
    """The keys of fmp train's batches, one list per training step (a DataLoader batch_sampler
    over a TrajectoryDataset of the train split)."""

    def __init__(self, dataset, steps, start=0):
        if dataset.split != "train":
            raise Error("train_batches: fmp train's batches come from the train split")
        self._data = dataset._data
        self.start = int(start)
        self.steps = int(steps)

    def __len__(self):
        return max(0, self.steps - self.start)

    def __iter__(self):
        for step in range(self.start, self.steps):
            yield self._data.step_batch(step)["keys"]
