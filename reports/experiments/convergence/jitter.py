"""Section 6: how much does the RA model itself wander from step to step, and what sets it?

From a weights folder (`--student`, e.g. the trained ra-full or its init sa-cv), trains `--steps` RA steps
(variant ra-full, seed 1's params, a fixed data order) at `--lr`, after `--warm` steps at lr 0 that only fill
Adam's moments and BN's running statistics, and measures the probe loss (the objective on 2 fixed training
batches, eval mode, fixed randomness: `syn2real.train.loop.probe_loss`) before the first and after every step.
Prints the series, its mean, spread (sd / mean) and lag-1 autocorrelation. Run in a clone where the seed-1
nuScenes-like chain ran:

    python reports/experiments/convergence/jitter.py --student models/nuscenes/ra-full --lr 1e-4 --warm 5 --steps 16
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
from pathlib import Path

import torch
from torch.utils.data import default_collate

from syn2real.config import VIEW_PRIOR, load_params
from syn2real.data.dataset import DepthDataset
from syn2real.data.frames import load_index
from syn2real.losses.dist_day import read_prior
from syn2real.precision import autocast, resolve
from syn2real.train import setup
from syn2real.train.convergence import lag1_autocorrelation
from syn2real.train.distributed import DistInfo
from syn2real.train.loop import (SeededItems, derived_seed, make_optimizer, make_probe, prepare_modules, probe_loss,
                                 seed_everything, set_deterministic, to_device, total_steps)
from syn2real.train.objectives.ra import RAObjective


def build(student: Path, params: dict) -> tuple[RAObjective, DepthDataset]:
    p, data = params["train_ra"], params["data"]
    table, root = load_index(Path("data/index/nuscenes"), "train")
    dataset = DepthDataset.from_params(table, root, data, train=True, seed=params["train"].seed)
    prior = read_prior(Path("data/checked/train_ra/nuscenes-ra-full") / VIEW_PRIOR, params["prior"])
    device = torch.device("cpu")
    objective = RAObjective(
        setup.load_student(student, params, device), setup.load_frozen(Path("models/nuscenes/sa-cv"), params, device),
        setup.load_frozen(Path("models/nuscenes/day"), params, device), p, p.variants["ra-full"],
        prior=params["prior"], dist_day=torch.tensor(prior, dtype=torch.float32), num_scales=data.num_scales,
        cv_edge_mask=params["train_sa"].cv_edge_mask, static_camera_p=p.static_camera_p, zero_pose_p=p.zero_pose_p,
        height=data.height, width=data.width, lr=params["train"].lr)
    return objective, dataset


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--student", type=Path, required=True)
    ap.add_argument("--lr", type=float, required=True)
    ap.add_argument("--warm", type=int, default=5)
    ap.add_argument("--steps", type=int, default=16)
    args = ap.parse_args()
    params = load_params(Path("params.yaml"))
    train = dataclasses.replace(params["train"], precision=resolve(params["train"].precision, torch.device("cpu")))
    seed_everything(train.seed)
    set_deterministic()
    objective, dataset = build(args.student, params)
    prepare_modules(objective, train)
    optimizer = make_optimizer(objective.trainable_parameters(), args.lr)
    criterion = dataclasses.replace(params["train_ra"].convergence, probe_batches=2)
    probe = make_probe(dataset, train, total_steps(dataset, train, DistInfo(0, 1, 0), 1), criterion,
                       torch.device("cpu"))
    order = torch.randperm(len(dataset), generator=torch.Generator().manual_seed(5)).tolist()
    objective.train_mode()
    series = []
    for step in range(args.warm + args.steps):
        if step >= args.warm:
            series.append(probe_loss(objective, probe, train))
        items = [SeededItems(dataset, train.seed)[(0, i)] for i in order[step * 8:(step + 1) * 8]]
        batch = to_device(default_collate(items), torch.device("cpu"), train.channels_last)
        seed_everything(derived_seed(train.seed, 0, step, 1))
        for group in optimizer.param_groups:
            group["lr"] = 0.0 if step < args.warm else args.lr
        optimizer.zero_grad(set_to_none=True)
        with autocast(torch.device("cpu"), train.precision):
            terms = objective.step(batch)
        terms["loss"].backward()
        optimizer.step()
        objective.after_step()
    series.append(probe_loss(objective, probe, train))
    mean = statistics.mean(series)
    print(f"student {args.student} lr {args.lr:g} warm {args.warm}: probe " + " ".join(f"{v:.4f}" for v in series))
    print(f"  mean {mean:.4f}  spread {statistics.stdev(series) / mean:.3f}  lag-1 {lag1_autocorrelation(series):.2f}"
          f"  first -> after 1 step {series[0]:.4f} -> {series[1]:.4f}")


if __name__ == "__main__":
    main()
