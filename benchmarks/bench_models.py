"""Forward+backward time of the full Manydepth network set (before any loss), fp32 vs bf16 autocast.

    OMP_NUM_THREADS=2 python benchmarks/bench_models.py [--batch 8 --repeats 5 --sizes 64x192 96x320]

One step = multi-frame encoder with the cost volume + depth decoder, the pose net on both pairs (-1, 0) and
(+1, 0) in one call, and the mono encoder + decoder; backward of a dummy scalar over all outputs. Reference
(issue [2/8]): Manydepth's own networks take 1.21 s at 64x192 and 2.66 s at 96x320, batch 8, on the project's
2-core CPU. GFLOP per step is counted by torch's FlopCounterMode (convolutions and matmuls, forward +
backward). Each configuration runs in a fresh process (peak RSS is that process's). Writes
reports/benchmarks/models.tsv (median of `--repeats` steps after one warm-up). The machine is shared: the
load average is recorded, and `OMP_NUM_THREADS=1` gives steadier numbers when other jobs run.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import resource
import sys
from pathlib import Path

import torch
from torch.utils.flop_counter import FlopCounterMode

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import median_time, write_tsv  # noqa: E402

from syn2real.config import load_params  # noqa: E402
from syn2real.models import build_model  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
REFERENCE_S = {(64, 192): 1.21, (96, 320): 2.66}


def make_inputs(batch: int, h: int, w: int, channels_last: bool) -> dict[str, torch.Tensor]:
    K = torch.tensor([[0.58 * w, 0, 0.5 * w, 0], [0, 1.92 * h, 0.5 * h, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    fmt = torch.channels_last if channels_last else torch.contiguous_format
    imgs = {f: torch.rand(batch, 3, h, w).contiguous(memory_format=fmt) for f in (-1, 0, 1)}
    return {"prev": imgs[-1], "cur": imgs[0], "next": imgs[1], "K": K.repeat(batch, 1, 1),
            "inv_K": torch.linalg.inv(K).repeat(batch, 1, 1)}


def train_step(model, x: dict[str, torch.Tensor], precision: str, need_hl: bool) -> None:
    b = x["cur"].shape[0]
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=precision == "bf16"):
        previous = torch.tensor([True] * b + [False] * b)
        axisangle, translation, T = model.predict_pose(torch.cat([x["prev"], x["next"]]),
                                                       torch.cat([x["cur"], x["cur"]]), previous=previous)
        multi = model.forward_multi(x["cur"], x["prev"], T[:b].detach(), x["K"], x["inv_K"], need_hl=need_hl)
        mono = model.forward_mono(x["cur"])
    loss = axisangle.abs().mean() + translation.abs().mean()
    for s in range(4):
        loss = loss + multi[("disp", s)].mean() + mono[("disp", s)].mean()
    if need_hl:
        loss = loss + multi["hl_cost_volume"].mean()
    model.zero_grad(set_to_none=True)
    loss.backward()


def gflop_per_step(model, x, precision: str, need_hl: bool) -> float:
    counter = FlopCounterMode(display=False)
    with counter:
        train_step(model, x, precision, need_hl)
    return counter.get_total_flops() / 1e9


def bench(params, h: int, w: int, batch: int, precision: str, need_hl: bool, repeats: int) -> list[object]:
    torch.manual_seed(0)
    channels_last = precision == "bf16"
    model = build_model(params, h, w, with_mono=True).train()
    if channels_last:
        model = model.to(memory_format=torch.channels_last)
    x = make_inputs(batch, h, w, channels_last)
    gflop = gflop_per_step(model, x, precision, need_hl)
    median, times = median_time(lambda: train_step(model, x, precision, need_hl), repeats=repeats, warmup=1)
    ref = REFERENCE_S.get((h, w))
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return [f"{h}x{w}", batch, precision, channels_last, need_hl, params.num_depth_bins, median, min(times),
            ref if ref else "", median / ref if ref else "", gflop, gflop / median, peak_mib]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--sizes", nargs="+", default=["64x192", "96x320"])
    ap.add_argument("--precisions", nargs="+", default=["fp32", "bf16"], choices=["fp32", "bf16"])
    ap.add_argument("--hl", action="store_true", help="also time the high-level volume (SA/RA students)")
    ap.add_argument("--params", default=str(REPO / "params.yaml"))
    args = ap.parse_args(argv)
    params = load_params(args.params)["model"]
    rows = []
    for size in args.sizes:
        h, w = (int(v) for v in size.split("x"))
        for precision in args.precisions:
            for need_hl in ([False, True] if args.hl else [False]):
                # a fresh process per configuration, so peak RSS and allocator state are its own
                with multiprocessing.get_context("spawn").Pool(1) as pool:
                    row = pool.apply(bench, (params, h, w, args.batch, precision, need_hl, args.repeats))
                print("\t".join(str(v) for v in row), flush=True)
                rows.append(row)
    header = ["size", "batch", "precision", "channels_last", "high_level", "bins", "median_s", "min_s",
              "reference_s", "ratio_to_reference", "gflop_per_step", "gflop_per_s", "peak_rss_mib"]
    load = os.getloadavg()[0]
    rows.append([f"# load average at the end: {load:.2f} (other jobs on this CPU inflate the times)"] +
                [""] * (len(header) - 1))
    write_tsv("models", header, rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
