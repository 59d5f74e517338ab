#!/usr/bin/env python3
"""Evaluates a Python policy with fmp.evaluate beside rrtc and the shipped ur5e-fmp, one results file.

The policy is a sampling baseline in numpy: N candidate paths a task, the first the straight
joint-space line start -> goal, each other through a random via configuration near the
midpoint, all at the dataset's step. fmp.evaluate applies fmp-N's best-of-N, goal completion and
Bullet judgement to them and writes eval rows; `fmp eval` adds rrtc and fmp-N (the shipped
ur5e-fmp) to the same file, and `fmp report` writes Table I of all three.

    python3 examples/python/evaluate_policy.py                          # heldout-v1, 2 per family
    python3 examples/python/evaluate_policy.py --suite suite.db --results results.db --n 100
    python3 examples/python/evaluate_policy.py --torch-model work/bc.pt   # + train_policy.py's policy
"""
import argparse
import os
import pathlib
import shutil
import subprocess

import numpy as np

import fmp

ROOT = pathlib.Path(__file__).resolve().parents[2]


def fmp_cli():
    """The fmp command: $FMP_CLI, else the build's, else the one on PATH."""
    for candidate in (os.environ.get("FMP_CLI"), ROOT / "build" / "cli" / "fmp", shutil.which("fmp")):
        if candidate and pathlib.Path(candidate).exists():
            return str(candidate)
    raise SystemExit("no fmp command: build it (scripts/setup.sh) or set FMP_CLI")


def densify(waypoints, step):
    """The polyline through `waypoints` [M, dof] at most `step` rad per joint and step."""
    out = [waypoints[:1]]
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        k = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
        out.append(a + (b - a) * (np.arange(1, k + 1) / k)[:, None])
    return np.concatenate(out)


class ViaPolicy:
    """N candidates: the straight line, then lines through random via configurations."""

    def __init__(self, sigma_rad=0.6, step_rad=0.05):
        self.sigma_rad, self.step_rad = sigma_rad, step_rad

    def settings(self):
        return {"policy": "via", "sigma_rad": self.sigma_rad, "step_rad": self.step_rad}

    def __call__(self, task):
        rng = np.random.default_rng(task["seed"])  # the task's seed: same seed, same rows
        robot, start, goal = task["robot"], task["start"], task["goal"]
        paths = [densify(np.stack([start, goal]), self.step_rad)]
        for _ in range(task["n"] - 1):
            via = np.clip((start + goal) / 2 + rng.normal(0, self.sigma_rad, len(start)),
                          robot.lower, robot.upper)
            paths.append(densify(np.stack([start, via, goal]), self.step_rad))
        return paths  # a list: the paths have different lengths


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="work/evaluate-policy/suite.db",
                        help="held-out suite (made with fmp suite make when absent)")
    parser.add_argument("--per-family", type=int, default=2, help="tasks per family of a new suite")
    parser.add_argument("--results", default="work/evaluate-policy/results.db")
    parser.add_argument("--n", type=int, default=16, help="candidates a task (the policy and fmp-N)")
    parser.add_argument("--model", default="ur5e-fmp", help="fmp-N's model ('' to leave fmp-N out)")
    parser.add_argument("--torch-model", default=None,
                        help="a policy file of train_policy.py, evaluated too (label bc-N)")
    parser.add_argument("--report", default=None, help="report folder (default: beside the results)")
    args = parser.parse_args()
    cli = fmp_cli()
    suite, results = pathlib.Path(args.suite), pathlib.Path(args.results)
    results.parent.mkdir(parents=True, exist_ok=True)
    if not suite.exists():
        suite.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run([cli, "-q", "suite", "make", "--name", "heldout-v1", "--out", suite,
                        "--per-family", str(args.per_family), "--seed", "3"], check=True)

    policy = ViaPolicy()
    out = fmp.evaluate(suite, policy, results, "via", n=args.n, settings=policy.settings())
    print(f"{out['label']}: {out['processed']} of {out['tasks']} tasks evaluated now, {out['by_status']}")
    if args.torch_model:
        import sys
        sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
        from train_policy import TorchPlanner

        bc = TorchPlanner(args.torch_model)
        out = fmp.evaluate(suite, bc, results, "bc", n=args.n, settings=bc.settings())
        print(f"{out['label']}: {out['processed']} of {out['tasks']} tasks evaluated now, {out['by_status']}")
    planners = [["--planner", "rrtc"]]
    if args.model:
        planners.append(["--planner", f"fmp-{args.n}", "--model", args.model])
    for planner in planners:
        subprocess.run([cli, "-q", "eval", "--suite", suite, "--results", results, "--workers", "1",
                        *planner], check=True)
    report = pathlib.Path(args.report) if args.report else results.parent / "report"
    subprocess.run([cli, "-q", "report", "--results", results, "--out", report, "--no-plots"], check=True)

    rows = fmp.open(results).eval_results()
    for label in dict.fromkeys(r["planner"] for r in rows):
        mine = [r for r in rows if r["planner"] == label]
        solved = sum(r["status"] == "success" for r in mine)
        t = np.median([r["time_s"] for r in mine])
        print(f"{label:>12}: SR {100 * solved / len(mine):5.1f} % ({solved}/{len(mine)}), median T {t:.4f} s")
    print(f"report: {report / 'report.md'}")


if __name__ == "__main__":
    main()
