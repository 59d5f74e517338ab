#!/usr/bin/env python3
"""Reads an fmp database with Python's own sqlite3 and numpy, no fmp package.

Arrays are little-endian blobs with their shape beside them in <column>_shape (a JSON list);
the element type is fixed per column: float64 everywhere except scenes.points (float32) and
mesh faces (int32). Usage:

    python3 scripts/query_example.py RESULTS.db            # prints what it finds
    python3 scripts/query_example.py RESULTS.db --problem 1 --json   # one problem's arrays as JSON
"""
import argparse
import json
import sqlite3
import sys

import numpy as np


def array(blob, shape_json, dtype="<f8"):
    """The numpy array of one blob column (shape from its _shape column)."""
    shape = json.loads(shape_json)
    values = np.frombuffer(blob, dtype=dtype)
    if values.size != int(np.prod(shape, dtype=np.int64)):
        raise ValueError(f"{len(blob)} bytes do not hold shape {shape} of {dtype}")
    return values.reshape(shape)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("db", help="an fmp database (suite, results, dataset)")
    parser.add_argument("--problem", type=int, help="print this problem's start, goal and goal pose")
    parser.add_argument("--json", action="store_true", help="with --problem: JSON instead of text")
    args = parser.parse_args()
    # Read-only, as fmp db query opens it.
    con = sqlite3.connect(f"file:{args.db}?mode=ro", uri=True)

    if args.problem is not None:
        row = con.execute(
            "SELECT family, start, start_shape, goal, goal_shape, goal_pose, goal_pose_shape FROM problems WHERE id = ?",
            (args.problem,)).fetchone()
        if row is None:
            sys.exit(f"{args.db}: no problem {args.problem}")
        family, start, start_shape, goal, goal_shape, pose, pose_shape = row
        q0, q1, base_T_goal = array(start, start_shape), array(goal, goal_shape), array(pose, pose_shape)
        if args.json:
            print(json.dumps({"family": family, "start": q0.tolist(), "goal": q1.tolist(), "goal_pose": base_T_goal.tolist()}))
        else:
            print(f"problem {args.problem} ({family}): start {np.round(q0, 3)}, goal {np.round(q1, 3)}")
            print(f"  goal position (m, base frame): {np.round(base_T_goal[:3, 3], 3)}")
        return

    # SR per family and planner: the join every results question starts from.
    rows = con.execute(
        "SELECT e.planner, p.family, count(*), avg(r.success_5cm), avg(r.time_s) FROM eval_results r "
        "JOIN eval_runs e ON e.id = r.eval_run_id JOIN problems p ON p.id = r.problem_id "
        "GROUP BY e.planner, p.family ORDER BY e.planner, p.family").fetchall()
    for planner, family, n, sr, t in rows:
        print(f"{planner:>12} {family:>10}: SR {100 * sr:5.1f} % of {n}, mean T {t:.3f} s")
    # A stored path: waypoints [K, dof].
    traj = con.execute("SELECT id, planner, waypoints, waypoints_shape FROM trajectories ORDER BY id LIMIT 1").fetchone()
    if traj is not None:
        path = array(traj[2], traj[3])
        length = np.abs(np.diff(path, axis=0)).sum()
        print(f"trajectory {traj[0]} ({traj[1]}): {path.shape[0]} waypoints, joint-space length {length:.3f} rad")
    points = con.execute("SELECT id, points, points_shape FROM scenes ORDER BY id LIMIT 1").fetchone()
    if points is not None:
        cloud = array(points[1], points[2], "<f4")
        print(f"scene {points[0]}: {cloud.shape[0]} cloud points, z from {cloud[:, 2].min():.3f} to {cloud[:, 2].max():.3f} m")


if __name__ == "__main__":
    main()
