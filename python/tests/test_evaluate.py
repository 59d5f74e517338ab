"""fmp.evaluate: a Python policy through fmp eval's best-of-N, Bullet judgement and rows."""
import json
import os
import signal
import time

import numpy as np
import pytest

import fmp
from conftest import cli_query, run_cli


@pytest.fixture(scope="module")
def heldout(tmp_path_factory):
    """A six-task heldout-v1 suite (one per family) and rrtc's results on it (stored paths)."""
    folder = tmp_path_factory.mktemp("evaluate")
    suite, rrtc = folder / "suite.db", folder / "rrtc.db"
    run_cli("-q", "suite", "make", "--name", "heldout-v1", "--out", suite, "--per-family", 1,
            "--seed", 3)
    run_cli("-q", "eval", "--suite", suite, "--planner", "rrtc", "--results", rrtc, "--workers", 1,
            "--time-limit", 2)
    return suite, rrtc


def stored_paths(rrtc):
    """problem id -> rrtc's chosen path (interpolated to the dataset step), for its successes."""
    db = fmp.open(rrtc)
    ok = {r["problem_id"] for r in db.eval_results() if r["status"] == "success"}
    return {t["problem_id"]: t["waypoints"] for t in db.trajectories() if t["problem_id"] in ok}


def line(task, step=0.05):
    """The straight joint-space line start -> goal at `step` rad per joint, as [1, K, dof]."""
    k = int(np.ceil(np.max(np.abs(task["goal"] - task["start"])) / step)) + 1
    return np.linspace(task["start"], task["goal"], k)[None]


def rows(results, label):
    return cli_query(results, "SELECT r.problem_id, r.status, r.time_s, r.length_rad, r.details_json "
                              "FROM eval_results r JOIN eval_runs e ON e.id = r.eval_run_id "
                              f"WHERE e.planner = '{label}' ORDER BY r.problem_id")


def test_stored_expert_paths_solve_every_task_they_solve(heldout, tmp_path):
    suite, rrtc = heldout
    paths = stored_paths(rrtc)
    assert len(paths) >= 4  # rrtc solves most of these six tasks
    seen = []

    def policy(task):
        seen.append(task)
        path = paths.get(task["problem_id"])
        return line(task)[:, :2] if path is None else path[None]

    out = fmp.evaluate(suite, policy, tmp_path / "r.db", "stored", n=1, settings={"source": "rrtc"})
    assert out["label"] == "stored-1" and out["tasks"] == 6 and out["processed"] == 6
    assert len(seen) == 6 and seen[0]["points"].dtype == np.float32 and seen[0]["points"].shape[1] == 3
    assert seen[0]["start"].shape == (6,) and seen[0]["goal_pose"].shape == (4, 4) and seen[0]["n"] == 1
    assert isinstance(seen[0]["robot"], fmp.Robot) and seen[0]["dof"] == 6
    ours = {r["problem_id"]: r for r in rows(tmp_path / "r.db", "stored-1")}
    theirs = {r["problem_id"]: r for r in rows(rrtc, "rrtc")}
    assert {p for p, r in ours.items() if r["status"] == "success"} == set(paths)
    for p in paths:
        # fmp-N's rule: truncated where it first reaches the goal region, then (when no waypoint
        # is within safety_distance_m of the scene) joined to the goal configuration, so never
        # longer than the path given.
        details = json.loads(ours[p]["details_json"])
        assert details["costs"] == [0 if details["satisfied"] else 1]
        if details["satisfied"]:
            assert details["goal_completion"] in ("joined", "at_goal")
        assert ours[p]["length_rad"] <= theirs[p]["length_rad"] + 1e-9
    # The policy's call is in T.
    for r in ours.values():
        details = json.loads(r["details_json"])
        assert r["time_s"] >= details["policy_s"] > 0
    runs = fmp.open(tmp_path / "r.db").eval_runs()
    assert [r["planner"] for r in runs] == ["stored-1"]
    assert runs[0]["settings"]["kind"] == "external"
    assert runs[0]["settings"]["policy_settings"] == {"source": "rrtc"}


def test_straight_lines_through_obstacles_solve_none(heldout, tmp_path):
    suite, _ = heldout
    db = fmp.open(suite)
    robot = db.robot()
    problems = db.problems()
    blocked = set()
    for i, pid in enumerate(problems["id"]):
        checker = fmp.Checker(robot, db.scene(problems["scene_id"][i]), tier="bullet")
        if not checker.motions_free(problems["start"][i], problems["goal"][i]):
            blocked.add(int(pid))
    out = fmp.evaluate(suite, line, tmp_path / "r.db", "line", n=1, task_timeout_s=30)
    got = {r["problem_id"]: r["status"] for r in rows(tmp_path / "r.db", "line-1")}
    assert out["processed"] == 6 and len(got) == 6
    blocked &= set(got)  # the suite's tasks (the file has other problems too)
    assert len(blocked) >= 3  # held-out tasks put obstacles between start and goal
    assert {p: s for p, s in got.items() if p in blocked} == {p: "collision" for p in blocked}
    # Where the straight line is free it is a solution, judged as any other.
    assert all(s == "success" for p, s in got.items() if p not in blocked)


def test_a_second_call_resumes_without_duplicates(heldout, tmp_path):
    suite, _ = heldout
    calls = []

    def policy(task):
        calls.append(task["problem_id"])
        return np.concatenate([line(task)] * 3)

    results = tmp_path / "r.db"
    first = fmp.evaluate(suite, policy, results, "lines", n=3, limit=2)
    assert first["processed"] == 2 and len(calls) == 2
    second = fmp.evaluate(suite, policy, results, "lines", n=3)
    assert second["pending"] == 4 and second["processed"] == 4 and len(calls) == 6
    third = fmp.evaluate(suite, policy, results, "lines", n=3)
    assert third["pending"] == 0 and third["processed"] == 0 and len(calls) == 6
    assert first["eval_run_id"] == second["eval_run_id"] == third["eval_run_id"]
    counts = cli_query(results, "SELECT count(*) AS n, count(DISTINCT problem_id) AS d FROM eval_results")
    assert counts == [{"n": 6, "d": 6}]
    # Other settings (or another seed) are another eval run.
    other = fmp.evaluate(suite, policy, results, "lines", n=3, settings={"temperature": 0.5})
    assert other["eval_run_id"] != first["eval_run_id"] and other["processed"] == 6
    assert len(cli_query(results, "SELECT id FROM eval_runs")) == 2


def test_same_seed_same_rows(heldout, tmp_path):
    suite, _ = heldout

    def noisy(task):  # its only randomness is the task's seed
        rng = np.random.default_rng(task["seed"])
        c = np.concatenate([line(task)] * 4)
        c[:, 1:] += rng.normal(0, 0.02, size=c[:, 1:].shape)
        return c

    for name in ("a.db", "b.db"):
        fmp.evaluate(suite, noisy, tmp_path / name, "noisy", n=4, seed=7)
    sql = "SELECT problem_id, status, length_rad, smoothness, candidates_checked FROM eval_results ORDER BY problem_id"
    assert cli_query(tmp_path / "a.db", sql) == cli_query(tmp_path / "b.db", sql)


def test_report_and_view_read_the_rows(heldout, tmp_path):
    suite, rrtc = heldout
    paths = stored_paths(rrtc)
    results = tmp_path / "r.db"
    fmp.evaluate(suite, lambda t: paths[t["problem_id"]][None] if t["problem_id"] in paths else line(t),
                 results, "stored", n=1)
    run_cli("-q", "eval", "--suite", suite, "--planner", "rrtc", "--results", results, "--workers", 1,
            "--time-limit", 2)
    run_cli("-q", "report", "--results", results, "--out", tmp_path / "report", "--no-plots")
    report = (tmp_path / "report" / "report.md").read_text()
    assert "stored-1" in report and "rrtc" in report
    task = next(iter(paths))
    run_cli("-q", "view", "--db", results, "--task", task, "--out", tmp_path / "view")
    assert (tmp_path / "view" / "index.html").exists()


def test_a_wrong_shape_raises_naming_it(heldout, tmp_path):
    suite, _ = heldout
    results = tmp_path / "r.db"
    with pytest.raises(fmp.Error, match=r"shape \[\d+, 6\], expected \[N, K, 6\]"):
        fmp.evaluate(suite, lambda t: line(t)[0], results, "flat", n=1)
    with pytest.raises(fmp.Error, match=r"shape \[1, \d+, 5\]"):
        fmp.evaluate(suite, lambda t: line(t)[:, :, :5], results, "short", n=1)
    with pytest.raises(fmp.Error, match="returned 2 candidates, more than n = 1"):
        fmp.evaluate(suite, lambda t: np.concatenate([line(t)] * 2), results, "many", n=1)
    with pytest.raises(fmp.Error, match="candidate 0 starts"):
        fmp.evaluate(suite, lambda t: line(t)[:, ::-1], results, "backwards", n=1)
    # No row for the task it stopped at: a fixed policy resumes there.
    assert cli_query(results, "SELECT count(*) AS n FROM eval_results") == [{"n": 0}]


def test_the_policys_exception_is_raised_or_recorded(heldout, tmp_path):
    suite, _ = heldout

    def broken(task):
        raise KeyError("no such weight")

    with pytest.raises(KeyError, match="no such weight"):
        fmp.evaluate(suite, broken, tmp_path / "r.db", "broken", n=1)
    out = fmp.evaluate(suite, broken, tmp_path / "r.db", "broken", n=1, on_error="record")
    assert out["by_status"] == {"error": 6}
    with pytest.raises(fmp.Error, match="planner name 'rrtc'"):
        fmp.evaluate(suite, line, tmp_path / "r.db", "rrtc", n=1)
    with pytest.raises(fmp.Error, match="policy: expected a callable"):
        fmp.evaluate(suite, None, tmp_path / "r.db", "none", n=1)


def test_ctrl_c_stops_after_the_task_in_flight_and_a_later_call_resumes(heldout, tmp_path):
    suite, _ = heldout
    calls = []

    def interrupted(task):  # Ctrl-C while the policy works on the second task
        calls.append(task["problem_id"])
        if len(calls) == 2:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.3)
        return line(task)

    results = tmp_path / "r.db"
    # Python's own Ctrl-C handler, whatever started the tests: a shell runs a command started
    # with & (no job control) with SIGINT ignored, and then no KeyboardInterrupt ever comes.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            fmp.evaluate(suite, interrupted, results, "line", n=1)
    finally:
        signal.signal(signal.SIGINT, previous)
    written = cli_query(results, "SELECT count(*) AS n FROM eval_results")[0]["n"]
    assert 2 <= written < 6  # the task in flight is written, the run stops there
    assert cli_query(results, "SELECT status FROM runs WHERE kind = 'eval'") == [{"status": "interrupted"}]
    out = fmp.evaluate(suite, line, results, "line", n=1)
    assert out["pending"] == 6 - written
    assert cli_query(results, "SELECT count(*) AS n, count(DISTINCT problem_id) AS d FROM eval_results") == [
        {"n": 6, "d": 6}]


class FakeTensor:
    """What fmp.evaluate uses of a torch.Tensor (python3-torch is not needed by the tests)."""

    def __init__(self, array):
        self.array = array

    def detach(self):
        return self

    def cpu(self):
        return self

    def numpy(self):
        return self.array


def test_lists_of_paths_and_tensors_are_candidates(heldout, tmp_path):
    suite, _ = heldout

    def ragged(task):  # two straight lines of different K, the first a torch-like tensor
        return [FakeTensor(line(task, 0.1)[0]), line(task, 0.05)[0]]

    out = fmp.evaluate(suite, ragged, tmp_path / "r.db", "ragged", n=2)
    assert out["processed"] == 6 and out["by_status"] == {"collision": 6}
    for r in fmp.open(tmp_path / "r.db").eval_results():
        assert r["details"]["candidates"] == 2 and len(r["details"]["costs"]) == 2
    with pytest.raises(fmp.Error, match=r"candidate 1 has shape \[\d+, 3\]"):
        fmp.evaluate(suite, lambda t: [line(t)[0], line(t)[0][:, :3]], tmp_path / "r.db", "bad", n=2)


def test_a_torch_policy(heldout, tmp_path):
    torch = pytest.importorskip("torch")  # python3-torch, the LibTorch fmp links
    suite, rrtc = heldout
    paths = {p: torch.from_numpy(w).float() for p, w in stored_paths(rrtc).items()}

    def policy(task):  # float32 tensors, with grad: the start within float32 rounding
        gen = torch.Generator().manual_seed(task["seed"] % 2**63)
        path = paths.get(task["problem_id"], torch.from_numpy(line(task)[0]).float())
        noisy = path[None].repeat(4, 1, 1)
        noisy[1:, 1:] += 0.5 * torch.randn(3, path.shape[0] - 1, 6, generator=gen)
        return torch.cat([noisy[1:], path[None]]).requires_grad_(True)

    out = fmp.evaluate(suite, policy, tmp_path / "r.db", "torch", n=4)
    assert out["by_status"].get("success", 0) == len(paths)
    for r in fmp.open(tmp_path / "r.db").eval_results():
        if r["status"] == "success":
            assert r["details"]["chosen"] == 3  # the noisy ones collide or miss; the stored path
