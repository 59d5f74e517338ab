#!/usr/bin/env python3
"""Trains a small PyTorch policy on an fmp dataset through fmp.torch.TrajectoryDataset.

The policy (ChunkPolicy) is a behaviour-cloning baseline, not the Flow Motion Policy: a
PointNet-style encoder (a shared MLP and a max pool) over the scene cloud, then an MLP from
(scene feature, q, goal) to the next H joint increments. It trains on exactly the batches
`fmp train` would (ds.train_batches: same seed, same samples, same yaw rotations), with the
masked L2 loss in fmp train's normalised increments, and is saved as a plain torch file that
evaluate_policy.py --torch-model rolls out through fmp.evaluate beside rrtc and ur5e-fmp.

    python3 examples/python/train_policy.py                                # a tiny new dataset
    python3 examples/python/train_policy.py --db dataset.db --steps 3000 --out work/bc.pt
    python3 examples/python/evaluate_policy.py --torch-model work/bc.pt
"""
import argparse
import pathlib
import subprocess
import time

import numpy as np
import torch
from torch import nn

from evaluate_policy import fmp_cli  # the fmp command, found as the evaluation example finds it
from fmp.torch import TrajectoryDataset

ROOT = pathlib.Path(__file__).resolve().parents[2]


class ChunkPolicy(nn.Module):
    """(scene cloud [B, P, 3], q [B, dof], goal [B, dof]) -> increments [B, H, dof], all in
    fmp train's normalised units for q, goal and increments."""

    def __init__(self, dof, chunk, width=128):
        super().__init__()
        self.dof, self.chunk = dof, chunk
        self.points = nn.Sequential(nn.Linear(3, 64), nn.ReLU(), nn.Linear(64, width), nn.ReLU())
        self.head = nn.Sequential(nn.Linear(width + 2 * dof, 256), nn.ReLU(), nn.Linear(256, 256),
                                  nn.ReLU(), nn.Linear(256, chunk * dof))

    def forward(self, scene, q, goal):
        feature = self.points(scene).max(dim=1).values
        return self.head(torch.cat([feature, q, goal], dim=-1)).view(-1, self.chunk, self.dof)


def save(path, policy, ds, steps, loss):
    torch.save({"state_dict": policy.state_dict(), "dof": policy.dof, "chunk": policy.chunk,
                "normalization": ds.normalization, "max_step_rad": ds.max_step_rad,
                "rollout": ds.settings["model"]["rollout"],
                "scene_points": ds.settings["model"]["scene_points"],
                "train_settings": ds.settings, "dataset": ds.provenance, "dataset_hash": ds.hash,
                "steps": steps, "loss": loss}, path)


class TorchPlanner:
    """A ChunkPolicy file as an fmp.evaluate policy: N rollouts of T steps, candidate 0 the
    policy's own increments, the others with Gaussian noise of `sigma` (in normalised units)
    on each chunk; every increment held to the dataset's step bound."""

    def __init__(self, path, sigma=0.5):
        self.file = torch.load(path)
        f = self.file
        self.policy = ChunkPolicy(f["dof"], f["chunk"])
        self.policy.load_state_dict(f["state_dict"])
        self.policy.eval()
        self.norm, self.sigma, self.path = f["normalization"], sigma, str(path)

    def settings(self):
        return {"policy": "ChunkPolicy", "file": self.path, "steps": self.file["steps"],
                "dataset_hash": self.file["dataset_hash"], "sigma": self.sigma}

    @torch.no_grad()
    def __call__(self, task):
        f, n, norm = self.file, task["n"], self.norm
        gen = torch.Generator().manual_seed(task["seed"])
        points = torch.from_numpy(task["points"])
        pick = torch.linspace(0, len(points) - 1, f["scene_points"]).long()  # fmp's even stride
        scene = points[pick].unsqueeze(0).expand(n, -1, -1)
        q = torch.from_numpy(task["start"]).float().expand(n, -1).clone()
        goal = ((torch.from_numpy(task["goal"]).float() - norm["q_mean"]) / norm["q_std"]).expand(n, -1)
        path = [q.clone()]
        bound = float(f["max_step_rad"])
        for _ in range(0, f["rollout"], f["chunk"]):
            dq = self.policy(scene, (q - norm["q_mean"]) / norm["q_std"], goal)
            noise = torch.randn(dq.shape, generator=gen) * self.sigma
            noise[0] = 0.0
            dq = ((dq + noise) * norm["dq_std"] + norm["dq_mean"]).clamp(-bound, bound)
            for h in range(f["chunk"]):
                q = q + dq[:, h]
                path.append(q.clone())
        return torch.stack(path, dim=1).double()  # [N, T + 1, dof]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", default="work/train-policy/dataset.db",
                        help="dataset with expert trajectories (a tiny one is made when absent)")
    parser.add_argument("--scenes", type=int, default=4, help="scenes of a new dataset")
    parser.add_argument("--out", default="work/train-policy/bc.pt", help="policy file to write")
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--batch", type=int, default=32)
    parser.add_argument("--chunk", type=int, default=16)
    parser.add_argument("--scene-points", type=int, default=512)
    parser.add_argument("--lr", type=float, default=1e-3)
    parser.add_argument("--augment", default="yaw", choices=["none", "yaw"])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--threads", type=int, default=2, help="torch threads")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    db, out = pathlib.Path(args.db), pathlib.Path(args.out)
    if not db.exists():
        cli = fmp_cli()
        db.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run([cli, "-q", "generate", "--spec", ROOT / "scenes/specs/tabletop_clutter.json",
                        "--scenes", str(args.scenes), "--problems-per-scene", "3", "--seed", "11",
                        "--out", db], check=True)
        subprocess.run([cli, "-q", "expert", "--db", db, "--workers", "2", "--timeout", "10"], check=True)

    ds = TrajectoryDataset(db, chunk=args.chunk, scene_points=args.scene_points, augment=args.augment,
                           seed=args.seed, batch=args.batch, scenes_per_batch=2, normalize=True)
    print(f"{ds}: {ds.provenance['train_trajectories']} train trajectories, "
          f"{ds.provenance['scenes']} scenes")
    policy = ChunkPolicy(len(ds.normalization["q_mean"]), args.chunk)
    optim = torch.optim.AdamW(policy.parameters(), lr=args.lr)
    loader = torch.utils.data.DataLoader(ds, batch_sampler=ds.train_batches(args.steps))
    t0, losses = time.perf_counter(), []
    for step, b in enumerate(loader):
        pred = policy(b["scene_points"], b["q"], b["goal"])
        mask = b["mask"].unsqueeze(-1)
        loss = (((pred - b["target"]) ** 2) * mask).sum() / (mask.sum() * pred.shape[-1]).clamp(min=1)
        optim.zero_grad()
        loss.backward()
        optim.step()
        losses.append(loss.item())
        if (step + 1) % max(1, args.steps // 10) == 0 or step + 1 == args.steps:
            rate = (step + 1) * args.batch / (time.perf_counter() - t0)
            print(f"step {step + 1}/{args.steps}  loss {np.mean(losses[-50:]):.4f}  {rate:.0f} samples/s")
    out.parent.mkdir(parents=True, exist_ok=True)
    save(out, policy, ds, args.steps, float(np.mean(losses[-50:])))
    print(f"wrote {out} (first loss {losses[0]:.4f}, last {np.mean(losses[-50:]):.4f})")


if __name__ == "__main__":
    main()
