"""Data-loader throughput: samples/s of `DepthDataset` through the training loop's own DataLoader.

    python benchmarks/bench_loader.py [--scenes 4 --frames-per-scene 8] [--workers 0 1 2] [--batch 8]
        [--repeats 3]

Renders a small nuScenes-like world (the `nuscenes` preset of params.yaml with fewer scenes, day only) into a
temporary folder, indexes every moving frame, and times full epochs of the loader `fit` uses
(`syn2real.train.loop._loader`: seeded batch sampler, per-item seeded colour jitter and flip, PNG decoding,
resize to data.height x data.width, 4-scale pyramids; pinned memory when the device is CUDA) for each worker
count. Worker start-up is part of every epoch, as in training. Writes reports/benchmarks/loader.tsv.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import REPO, median_time, write_tsv  # noqa: E402

from syn2real.config import load_params  # noqa: E402


def make_world(out: Path, params: dict, scenes: int, frames_per_scene: int) -> Path:
    """Render a reduced `nuscenes` preset (day only, no stops) into `out`; returns the raw folder."""
    from syn2real.world.dataset import write_preset

    world = params["world"]
    preset = dataclasses.replace(world.presets["nuscenes"], scenes=scenes, frames_per_scene=frames_per_scene,
                                 stop_prob=0.0, conditions={"day": 1.0})
    world = dataclasses.replace(world, oracle_frames=0, presets={"nuscenes": preset})
    out.mkdir(parents=True, exist_ok=True)
    write_preset(out, "nuscenes", preset, world, progress=False)
    return out


def make_dataset(raw: Path, params: dict):
    """Training-mode DepthDataset over every sample of the rendered world (augmentation on)."""
    from syn2real.data import index as index_lib
    from syn2real.data.dataset import DepthDataset
    from syn2real.data.sources.procedural import read_frames

    samples = index_lib.build_samples(read_frames(raw, "nuscenes"), index_lib.GT_COLUMN["nuscenes"])
    return DepthDataset.from_params(samples, raw, params["data"], train=True, seed=params["train"].seed)


def epoch_time(dataset, train, workers: int, device: torch.device, repeats: int) -> tuple[float, int]:
    """(median seconds of one full epoch, samples per epoch) with `workers` DataLoader workers."""
    from syn2real.train.distributed import DistInfo
    from syn2real.train.loop import _loader

    train = dataclasses.replace(train, num_workers=workers)
    loader = _loader(dataset, train, DistInfo(), 0, 0, device)
    n = len(loader) * train.batch_size

    def one_epoch() -> None:
        for batch in loader:
            batch[("color_aug", 0, 0)].to(device, non_blocking=True)

    median, _ = median_time(one_epoch, repeats=repeats, warmup=1)
    return median, n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=4)
    ap.add_argument("--frames-per-scene", type=int, default=8)
    ap.add_argument("--workers", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--device", default="cpu")
    args = ap.parse_args(argv)
    params = load_params(REPO / "params.yaml")
    train = dataclasses.replace(params["train"], batch_size=args.batch)
    data = params["data"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        dataset = make_dataset(make_world(Path(tmp) / "raw", params, args.scenes, args.frames_per_scene), params)
        for workers in args.workers:
            median, n = epoch_time(dataset, train, workers, torch.device(args.device), args.repeats)
            rows.append([workers, args.batch, data.height, data.width, n, round(median, 3), round(n / median, 1)])
            print(*rows[-1], sep="\t", flush=True)
    write_tsv("loader", ["workers", "batch", "height", "width", "samples_per_epoch", "median_epoch_s",
                         "samples_per_s"], rows,
              [f"{args.scenes} scenes x {args.frames_per_scene} frames rendered at the nuscenes preset size, "
               f"frames (0, -1, +1) x 4 scales, jitter/flip on; median of {args.repeats} epochs after 1 warm-up"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
