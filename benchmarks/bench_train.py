"""Training-step benchmark: the whole day-objective step (networks + losses + backward + Adam), batch 8.

    python benchmarks/bench_train.py [--steps 5] [--sizes 64x192,96x320] [--precisions fp32,bf16]

Writes `reports/benchmarks/train_step.tsv`: median step time of `--steps` timed steps after one warm-up,
peak resident memory of the process (each configuration runs in its own subprocess), FLOPs of one step
(torch's FlopCounterMode) and achieved GFLOP/s, beside the issue-3 reference (Manydepth networks' forward +
backward alone: 1.21 s at 64x192, 2.66 s at 96x320 on this CPU).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import torch

REFERENCE_S = {(64, 192): 1.21, (96, 320): 2.66}


def _batch(b: int, h: int, w: int) -> dict:
    g = torch.Generator().manual_seed(0)
    batch = {}
    for f in (0, -1, 1):
        for s in range(4):
            x = torch.rand(b, 3, h >> s, w >> s, generator=g)
            batch[("color", f, s)] = batch[("color_aug", f, s)] = x
    K = torch.tensor([[0.6 * w, 0, w / 2, 0], [0, 0.6 * w, h / 2, 0], [0, 0, 1, 0], [0, 0, 0, 1]]).expand(b, 4, 4)
    batch[("K", 0)], batch[("inv_K", 0)] = K.clone(), torch.linalg.inv(K)
    for f in (-1, 1):
        T = torch.eye(4).expand(b, 4, 4).clone()
        T[:, 2, 3] = -0.6 * f
        batch[("relative_pose", f)] = T
    return batch


def measure(h: int, w: int, precision: str, steps: int, batch_size: int) -> dict:
    """One configuration, in this process: returns the row of the table."""
    from torch.utils.flop_counter import FlopCounterMode

    from syn2real.config import load_params
    from syn2real.models import build_model
    from syn2real.train.loop import DTYPES, prepare_modules, to_device
    from syn2real.train.objectives.day import DayObjective

    p = load_params()
    train = p["train"].__class__(**{**p["train"].__dict__, "precision": precision,
                                    "channels_last": precision != "fp32"})
    torch.manual_seed(0)
    model = build_model(p["model"], h, w, with_mono=True)
    obj = DayObjective(model, p["train_day"], num_scales=4, min_depth=0.1, max_depth=80.0, height=h, width=w)
    prepare_modules(obj, train)
    obj.on_epoch_start(0)
    obj.train_mode()
    opt = torch.optim.Adam(obj.trainable_parameters(), lr=1e-4)
    batch = to_device(_batch(batch_size, h, w), torch.device("cpu"), train.channels_last)

    def step() -> None:
        opt.zero_grad(set_to_none=True)
        with torch.autocast("cpu", dtype=DTYPES[precision], enabled=precision != "fp32"):
            loss = obj.step(batch)["loss"]
        loss.backward()
        opt.step()

    with FlopCounterMode(display=False) as counter:
        step()
    times = []
    for _ in range(steps):
        t0 = time.perf_counter()
        step()
        times.append(time.perf_counter() - t0)
    median = statistics.median(times)
    flops = counter.get_total_flops()
    return {"height": h, "width": w, "batch": batch_size, "precision": precision,
            "channels_last": train.channels_last, "median_s": round(median, 3),
            "reference_s": REFERENCE_S.get((h, w), float("nan")),
            "speedup_vs_reference": round(REFERENCE_S.get((h, w), float("nan")) / median, 2),
            "gflop_per_step": round(flops / 1e9, 1), "gflop_per_s": round(flops / 1e9 / median, 1),
            "peak_rss_mib": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
            "threads": torch.get_num_threads(), "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY", "")}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=5)
    parser.add_argument("--batch", type=int, default=8)
    parser.add_argument("--sizes", default="64x192,96x320")
    parser.add_argument("--precisions", default="fp32,bf16")
    parser.add_argument("--out", default="reports/benchmarks/train_step.tsv")
    parser.add_argument("--one", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:  # child process: one configuration, JSON on stdout
        h, w, precision = args.one.split(":")
        print(json.dumps(measure(int(h), int(w), precision, args.steps, args.batch)))
        return 0
    rows = []
    for size in args.sizes.split(","):
        h, w = size.split("x")
        for precision in args.precisions.split(","):
            # A busy 2-core machine stalls OpenMP's spinning barriers (x50 slower elementwise ops, measured).
            env = {"OMP_WAIT_POLICY": "PASSIVE", **os.environ}
            out = subprocess.run([sys.executable, __file__, "--one", f"{h}:{w}:{precision}", "--steps",
                                  str(args.steps), "--batch", str(args.batch)], check=True, capture_output=True,
                                 text=True, env=env)
            rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
            print(rows[-1], flush=True)
    from syn2real.io import write_text

    machine = f"# {platform.processor() or platform.machine()}, torch {torch.__version__}, " \
              f"{torch.get_num_threads()} threads; median of {args.steps} steps after 1 warm-up\n"
    cols = list(rows[0])
    lines = [machine + "\t".join(cols)] + ["\t".join(str(r[c]) for c in cols) for r in rows]
    write_text(Path(args.out), "\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
