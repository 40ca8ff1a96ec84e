"""Evaluation throughput: frames/s of batched inference + metrics at the network size (default 64x192).

    OMP_NUM_THREADS=2 python benchmarks/bench_eval.py [--height 64 --width 192 --batch 16 --repeats 5]
        [--frames single multi mono] [--precisions fp32 bf16] [--channels-last 0 1]

Times `run_evaluation` (networks under inference_mode + per-image metrics at a 128x384 sparse, LiDAR-like GT,
the prediction upsampled bilinearly) on in-memory batches, so the number excludes PNG decoding; fp32 and bf16 autocast, with and
without channels-last, for single-frame, multi-frame and mono. A random-weight ResNet-18 model costs the same
as a trained one. Target: >= 50 frames/s single-frame at 64x192 on the project's 2-core CPU.
Writes reports/benchmarks/eval.tsv.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import median_time, write_tsv  # noqa: E402

from syn2real.config import load_params  # noqa: E402
from syn2real.evaluation.inference import EvalProtocol, run_evaluation  # noqa: E402
from syn2real.models import build_model  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def make_batch(n: int, h: int, w: int) -> dict:
    K = torch.tensor([[0.7 * w, 0, (w - 1) / 2, 0], [0, 0.7 * w, (h - 1) / 2, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    return {("color", 0, 0): torch.rand(n, 3, h, w), ("color", -1, 0): torch.rand(n, 3, h, w),
            ("K", 0): K.repeat(n, 1, 1), ("inv_K", 0): torch.linalg.inv(K).repeat(n, 1, 1),
            "depth_gt": sparse_gt(n, 2 * h, 2 * w), "condition": ["day"] * n, "index": torch.arange(n)}


def sparse_gt(n: int, h: int, w: int, valid: float = 0.12) -> torch.Tensor:
    """LiDAR-like ground truth: `valid` of the pixels (the embedded world's val split has 11.9 % valid,
    nuScenes' projected LiDAR far fewer) at 1-60 m, the rest 0 (invalid)."""
    g = torch.Generator().manual_seed(1)
    depth = 1 + torch.rand(n, 1, h, w, generator=g) * 59
    return torch.where(torch.rand(n, 1, h, w, generator=g) < valid, depth, torch.zeros(()))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--height", type=int, default=64)
    ap.add_argument("--width", type=int, default=192)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--batches", type=int, default=2, help="batches per timed run")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--frames", nargs="+", default=["single", "multi", "mono"])
    ap.add_argument("--precisions", nargs="+", default=["fp32", "bf16"])
    ap.add_argument("--channels-last", nargs="+", type=int, default=[0, 1], help="1 = NHWC, 0 = NCHW")
    ap.add_argument("--device", default="cpu", help="torch device, e.g. cpu or cuda")
    args = ap.parse_args(argv)
    params = load_params(REPO / "params.yaml")
    torch.manual_seed(0)
    device = torch.device(args.device)
    sync = torch.cuda.synchronize if device.type == "cuda" else None
    model = build_model(params["model"], args.height, args.width, with_mono=True).to(device).eval()
    batches = [make_batch(args.batch, args.height, args.width) for _ in range(args.batches)]
    protocol = EvalProtocol("md4all", 0.1, 80.0, 80.0)
    n_frames = args.batch * args.batches
    rows = []
    for channels_last in map(bool, args.channels_last):
        model = model.to(memory_format=torch.channels_last if channels_last else torch.contiguous_format)
        for precision in args.precisions:
            for frames in args.frames:
                med, times = median_time(lambda: run_evaluation(model, batches, frames, protocol, device=device,
                                                                precision=precision), repeats=args.repeats,
                                         sync=sync)
                fps = n_frames / med
                rows.append([frames, precision, device.type, channels_last, args.height, args.width, args.batch,
                             med / n_frames * 1000, fps, n_frames / min(times), torch.get_num_threads(),
                             os.getloadavg()[0]])
                print(f"{frames:6s} {precision} channels_last={channels_last}: {fps:6.1f} frames/s "
                      f"(median of {args.repeats}, best {n_frames / min(times):.1f})")
    write_tsv("eval", ["frames", "precision", "device", "channels_last", "height", "width", "batch", "ms_per_frame",
                       "frames_per_s_median", "frames_per_s_best", "threads", "load_avg_1min"], rows,
              ["target: >= 50 frames/s single-frame at 64x192 (issue 7)"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
