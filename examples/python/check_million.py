#!/usr/bin/env python3
"""Checks a million UR5e configurations from numpy with fmp.Checker and prints checks/s.

The configurations are drawn with numpy inside the joint limits and handed to Checker.valid in
batches (1, 16 and 1024 by default): the batch loop runs in C++ without the GIL, so a batch of
1024 costs one Python call. One thread by default (checks/s per core); --threads K runs K
threads, each with its own Checker, on parts of the same array.

    python3 examples/python/check_million.py                           # a built-in tabletop
    python3 examples/python/check_million.py --db shard.db --scene 1   # a stored scene
    python3 examples/python/check_million.py --tier bullet --n 100000 --batch 1024
"""
import argparse
import threading
import time

import numpy as np

import fmp


def box(name, xyz, size, yaw=0.0):
    return {"name": name, "kind": "box", "size": list(size),
            "pose": {"xyz": list(xyz), "quat_wxyz": [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]}}


def cylinder(name, xyz, radius, length):
    return {"name": name, "kind": "cylinder", "radius": radius, "length": length,
            "pose": {"xyz": list(xyz), "quat_wxyz": [1.0, 0.0, 0.0, 0.0]}}


# A table in front of the robot (base frame, metres) with a few objects on it.
TABLETOP = [
    box("table/top", [0.65, 0.0, -0.03], [0.7, 1.3, 0.04]),
    box("block", [0.55, -0.35, 0.04], [0.08, 0.07, 0.08], yaw=0.6),
    box("crate", [0.75, 0.3, 0.09], [0.2, 0.25, 0.18]),
    cylinder("can", [0.5, 0.05, 0.05], 0.035, 0.1),
    cylinder("bottle", [0.7, -0.1, 0.1], 0.04, 0.2),
]


def check_all(checker, q, batch):
    """Verdicts of every row of q, `batch` rows a call."""
    free = np.empty(len(q), dtype=bool)
    for start in range(0, len(q), batch):
        free[start:start + batch] = checker.valid(q[start:start + batch])
    return free


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", help="an fmp database; with --scene, check in its stored scene")
    parser.add_argument("--scene", type=int, default=1, help="scene id in --db (default 1)")
    parser.add_argument("--tier", default="spheres", choices=["spheres", "bullet"])
    parser.add_argument("--n", type=int, default=1_000_000, help="configurations (default 1,000,000)")
    parser.add_argument("--batch", default="1,16,1024", help="batch sizes, comma-separated")
    parser.add_argument("--threads", type=int, default=1, help="threads, one Checker each")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()

    robot = fmp.Robot.from_db(args.db) if args.db else fmp.Robot()
    scene = fmp.open(args.db).scene(args.scene) if args.db else TABLETOP
    checkers = [fmp.Checker(robot, scene, tier=args.tier) for _ in range(args.threads)]
    rng = np.random.default_rng(args.seed)
    q = rng.uniform(robot.lower, robot.upper, size=(args.n, robot.dof))
    where = f"{args.db} scene {args.scene}" if args.db else "a built-in tabletop"
    print(f"{robot.name}, {checkers[0].obstacle_count} obstacles ({where}), tier {args.tier}, "
          f"{args.n:,} configurations, {args.threads} thread(s)")

    reference = None
    for batch in (int(b) for b in args.batch.split(",")):
        parts = np.array_split(np.arange(args.n), args.threads)
        verdicts = [None] * args.threads

        def work(k, batch=batch):
            verdicts[k] = check_all(checkers[k], q[parts[k]], batch)

        threads = [threading.Thread(target=work, args=(k,)) for k in range(args.threads)]
        begin = time.perf_counter()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        seconds = time.perf_counter() - begin
        free = np.concatenate(verdicts)
        # Every batch size gives the same verdicts.
        if reference is None:
            reference = free
        elif not np.array_equal(free, reference):
            raise SystemExit(f"batch {batch}: verdicts differ from the first batch size")
        print(f"  batch {batch:>5}: {args.n / seconds:>12,.0f} checks/s  ({seconds:.2f} s, "
              f"{free.mean():.1%} free)")
    stats = checkers[0].screen_stats()
    if stats:
        print(f"  sphere screen: {stats['flagged'] / stats['configurations']:.1%} of the configurations "
              f"flagged and handed to Bullet, {stats['cleared'] / max(stats['flagged'], 1):.1%} of those free")


if __name__ == "__main__":
    main()
