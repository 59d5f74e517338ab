"""fmp from Python: fmp's robot model, collision checkers and databases on numpy arrays.

A second thin front end over the stage libraries the ``fmp`` command uses (the compiled module
``fmp._fmp``); every error is an ``fmp.Error`` (a RuntimeError) with fmp's one-line message.

    import fmp
    robot = fmp.Robot()                          # fmp's UR5e (or Robot("x.urdf"), Robot.from_db(path))
    db = fmp.open("shard.db")                    # read-only
    checker = fmp.Checker(robot, db.scene(1), tier="spheres")
    q = robot.random_configurations(1000, seed=1)
    free = checker.valid(q)                      # bool[1000], Bullet's verdicts
    poses = robot.fk(q)["tool"]                  # [1000, 4, 4]
    fmp.evaluate("suite.db", my_policy, "results.db", "mine", n=100)   # any policy, fmp's judge
    fmp.Policy("ur5e-fmp").plan(cloud, start, goal, n=100)    # a sensor's cloud, robot removed

    from fmp.torch import TrajectoryDataset      # fmp train's samples as a torch Dataset (imports torch)
    ds = TrajectoryDataset("dataset.db", split="train", chunk=16, augment="yaw")
"""

import json as _json

import numpy as _np

from . import _fmp
from ._fmp import Checker, Error, Policy, Robot, Scene, __version__

__all__ = ["Checker", "Database", "Error", "Policy", "Robot", "Scene", "evaluate", "open", "__version__"]

_SPLITS = ("train", "val", "heldout")


def open(path):  # noqa: A001 - fmp.open reads as the file function it is
    """Opens an fmp database (shard, dataset, suite, results) read-only."""
    return Database(path)


def _as_candidates(value):
    """A policy's answer as numpy: torch tensors (or lists of them) through .numpy()."""
    if isinstance(value, (list, tuple)):
        return [_as_candidates(v) for v in value]
    if hasattr(value, "detach") and hasattr(value, "numpy"):  # a torch.Tensor, without importing torch
        return value.detach().cpu().numpy()
    return value


def evaluate(suite, policy, results, name, n=100, settings=None, *, seed=1, suite_name="",
             checker="spheres", selection="first-valid", goal_completion=True,
             task_timeout_s=60.0, limit=0, safety_distance_m=0.01, max_step_rad=0.0,
             store_paths=True, on_error="raise", robot=None):
    """Evaluates a Python policy on a held-out suite as `fmp eval` evaluates fmp-N.

    `policy(task)` gets a dict per task: points float32 [P, 3] (the scene cloud, base frame, m),
    start, goal float64 [dof] (rad), goal_pose [4, 4] (base_T_tip), robot (an fmp.Robot), dof,
    n, seed (derived from `seed` and the problem id: the policy's randomness), problem_id,
    scene_id, family and time_left_s. It returns up to n candidate paths, each starting at the
    start: an array [N, K, dof] (numpy, torch, anything numpy converts) or a list of [K_i, dof]
    arrays. fmp then does what it does for fmp-N: best-of-N (the first candidate, in order, that
    reaches the goal pose within 5 cm / 15 deg with no waypoint closer than safety_distance_m to
    the scene; `selection="min-cost"`: the least costly), goal completion of that choice, and
    Bullet's judgement of SR, C, S, J. T is the wall-clock time from the task in to the chosen
    path out, the policy call included.

    Rows go to `results` (None: the suite file), the suite copied in first: one eval run labelled
    "<name>-<n>" (planner kind "external") whose settings, and hash, hold `settings` (a JSON dict
    naming the policy's own parameters) and every rule above. A second call with the same
    arguments resumes: it skips tasks already done and writes no duplicate. Tasks run one at a
    time in this thread's process (the GIL is held only for the policy call).

    on_error="raise" (default): an exception of the policy, or an answer fmp cannot read (a wrong
    shape, a candidate not starting at the start), stops the evaluation and is raised here, with
    no row for that task; "record": an `error` row, and on. Returns a dict: results, label,
    eval_run_id, run_id, suite_hash, tasks, pending, processed, by_status, screen_rejected,
    seconds. `fmp report --results R.db` and `fmp view` read the rows as any eval run's.
    """
    if not callable(policy):
        raise Error(f"policy: expected a callable (task dict -> candidates [N, K, dof]), got a "
                    f"{type(policy).__name__}")
    return _fmp.evaluate(suite, lambda task: _as_candidates(policy(task)), results, name, n,
                         settings, seed, suite_name, checker, selection, goal_completion,
                         task_timeout_s, limit, safety_distance_m, max_step_rad, store_paths,
                         on_error, robot)


def _column(rows, name):
    return [row[name] for row in rows]


def _stacked(rows, name, where):
    values = _column(rows, name)
    if not values:
        return _np.zeros((0, 0))
    shapes = {v.shape for v in values}
    if len(shapes) != 1:
        raise Error(f"{where}: {name} has several shapes {sorted(shapes)}: select one robot's rows")
    return _np.stack(values)


class Database:
    """A read-only fmp database: robots, scenes, problems, trajectories and eval results as
    numpy arrays and plain dicts, with their ids and splits (db/README.md has the columns)."""

    def __init__(self, path):
        self._db = _fmp.Database(path)

    @property
    def path(self):
        return self._db.path

    def __repr__(self):
        return f"<fmp.Database {self.path!r}>"

    def query(self, sql, params=()):
        """Rows of one SQL statement as dicts; a blob X selected with X_shape is a numpy array."""
        return self._db.query(sql, list(params))

    def robots(self):
        """Every robots row: [{id, name, dof, joint_names, base_link, tip_link, urdf_path, urdf_hash}]."""
        rows = self.query(
            "SELECT id, name, dof, joint_names_json, base_link, tip_link, urdf_path, urdf_hash "
            "FROM robots ORDER BY id")
        for row in rows:
            row["joint_names"] = _json.loads(row.pop("joint_names_json"))
        return rows

    def robot(self, robot_id=None):
        """The fmp.Robot of a robots row (default: the one the problems were made for)."""
        return Robot.from_db(self.path, robot_id)

    def scenes(self):
        """Columns of every scene: {id: int64[S], family: [S], split: [S], seed: [S], spec_id: [S]}.
        A scene's split is its problems' (the spec's when it has none, or problems of several)."""
        rows = self.query(
            "SELECT s.id, s.family, COALESCE((SELECT CASE WHEN count(DISTINCT p.split) = 1 "
            "THEN min(p.split) END FROM problems p WHERE p.scene_id = s.id), sp.split) AS split, "
            "s.seed, s.spec_id FROM scenes s LEFT JOIN specs sp ON sp.id = s.spec_id ORDER BY s.id")
        return {
            "id": _np.array(_column(rows, "id"), dtype=_np.int64),
            "family": _column(rows, "family"),
            "split": _column(rows, "split"),
            "seed": _column(rows, "seed"),
            "spec_id": _column(rows, "spec_id"),
        }

    def scene(self, scene_id):
        """Scene `scene_id`: obstacles (dicts), point cloud float32 [P, 3], mesh, metadata."""
        return self._db.scene(int(scene_id))

    def problems(self, split=None):
        """Columns of the problems (of `split`: train, val or heldout), in id order:
        {id, scene_id, robot_id: int64[N], family, split, seed, target_region: [N],
         start, goal: float64[N, dof] (rad), goal_pose: float64[N, 4, 4] (base_T_tip, m)}."""
        if split is not None and split not in _SPLITS:
            raise Error(f"problems: split '{split}': expected one of {', '.join(_SPLITS)}")
        rows = self.query(
            "SELECT id, scene_id, robot_id, family, split, seed, start, start_shape, goal, "
            "goal_shape, goal_pose, goal_pose_shape, target_region FROM problems"
            + (" WHERE split = ?1" if split else "") + " ORDER BY id",
            [split] if split else [])
        where = f"{self.path}: problems"
        out = {name: _np.array(_column(rows, name), dtype=_np.int64)
               for name in ("id", "scene_id", "robot_id")}
        for name in ("family", "split", "seed", "target_region"):
            out[name] = _column(rows, name)
        for name in ("start", "goal", "goal_pose"):
            out[name] = _stacked(rows, name, where)
        return out

    def trajectories(self, problem_id=None):
        """Trajectories (of one problem), in id order: [{id, problem_id, run_id, planner, status,
        waypoints: float64[K, dof] or None, time_s, length_rad, smoothness, jerk, seed,
        solver_stats}]."""
        rows = self.query(
            "SELECT id, problem_id, run_id, planner, status, waypoints, waypoints_shape, time_s, "
            "length_rad, smoothness, jerk, seed, solver_stats_json FROM trajectories"
            + (" WHERE problem_id = ?1" if problem_id is not None else "") + " ORDER BY id",
            [int(problem_id)] if problem_id is not None else [])
        for row in rows:
            row.pop("waypoints_shape", None)  # left as text only when waypoints is NULL
            stats = row.pop("solver_stats_json")
            row["solver_stats"] = _json.loads(stats) if stats else {}
        return rows

    def eval_runs(self):
        """Every eval run: [{id, run_id, planner, suite_hash, model_id, settings, started_at, ended_at}]."""
        rows = self.query(
            "SELECT id, run_id, planner, suite_hash, model_id, settings_json, started_at, ended_at "
            "FROM eval_runs ORDER BY id")
        for row in rows:
            row["settings"] = _json.loads(row.pop("settings_json"))
        return rows

    def eval_results(self, eval_run_id=None):
        """Every eval_results row (of one eval run) with its run's planner, in id order; the
        details_json column comes parsed as `details`."""
        rows = self.query(
            "SELECT r.*, e.planner FROM eval_results r JOIN eval_runs e ON e.id = r.eval_run_id"
            + (" WHERE r.eval_run_id = ?1" if eval_run_id is not None else "") + " ORDER BY r.id",
            [int(eval_run_id)] if eval_run_id is not None else [])
        for row in rows:
            details = row.pop("details_json", None)
            row["details"] = _json.loads(details) if details else {}
        return rows
