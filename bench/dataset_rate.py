#!/usr/bin/env python3
"""Samples/s of fmp.torch.TrajectoryDataset (step batches, one item at a time, a DataLoader) on a
dataset, beside what `fmp train` reports for its own batch assembly on the same data.

    /usr/bin/python3 bench/dataset_rate.py DATASET.db [--seconds 3]

The trainer's figure: `fmp train --db DATASET.db --out /tmp/t.pt --steps 40` then
`fmp model info /tmp/t.pt --json`: stats.samples_per_s / stats.data_share.
"""
import argparse
import time

import torch

from fmp.torch import TrajectoryDataset


def rate(call, per_call, seconds):
    start, n = time.perf_counter(), 0
    while time.perf_counter() - start < seconds:
        call()
        n += per_call
    return n / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("db")
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--batch", type=int, default=64)
    args = parser.parse_args()
    torch.set_num_threads(1)
    for augment in ("none", "yaw"):
        ds = TrajectoryDataset(args.db, augment=augment, batch=args.batch, normalize=True)
        step = iter(range(10 ** 9))
        keys = list(range(min(args.batch, len(ds))))
        batches = rate(lambda: ds.step_batch(next(step)), args.batch, args.seconds)
        items = rate(lambda: [ds[k] for k in keys], len(keys), args.seconds)
        loader = rate(lambda: [b for b in torch.utils.data.DataLoader(
            ds, batch_sampler=ds.train_batches(1))], args.batch, args.seconds)
        print(f"augment {augment}: step_batch {batches:,.0f} samples/s, ds[i] {items:,.0f} samples/s, "
              f"DataLoader(train_batches) {loader:,.0f} samples/s")


if __name__ == "__main__":
    main()
