"""Where one objective's training step spends its time: torch.profiler self CPU time in buckets.

    python benchmarks/profile_train.py [--size 64x192] [--batch 8] [--precision fp32] [--steps 2]
        [--objectives day,sa,ra]

Per objective (and day phase), after one warm-up step, `--steps` profiled steps; every aten op's self CPU
time goes into one bucket by name (`BUCKETS`, first match wins; the rest is `other`). Writes
reports/benchmarks/train_profile.tsv: seconds per step and share of the step per bucket.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_train import make_step, phases  # noqa: E402
from common import parse_size, write_tsv  # noqa: E402

# (bucket, substrings of aten op names); order matters: backward convolutions before forward ones
BUCKETS = [("conv_bwd", ("convolution_backward", "conv2d_backward")),
           ("conv_fwd", ("convolution", "conv2d")),
           ("grid_sample", ("grid_sampler",)),
           ("batch_norm", ("batch_norm",)),
           ("adam", ("adam",)),
           ("copies", ("copy_", "_to_copy", "clone", "contiguous")),
           ("photometric", ("compiled", "avg_pool")),  # the compiled SSIM + L1 (eager: its 3x3 avg_pool)
           ("max_pool", ("max_pool",)),
           ("matmul", ("mm", "matmul")),
           ("elementwise", ("mul", "add", "sub", "div", "abs", "exp", "where", "clamp", "elu", "relu", "sigmoid",
                            "threshold", "pow", "sqrt", "log", "neg", "fill", "zero", "sum", "mean", "max", "min"))]


def bucket(name: str) -> str:
    """The bucket of one profiler event name (e.g. 'aten::mkldnn_convolution' -> conv_fwd)."""
    low = name.lower()
    for label, keys in BUCKETS:
        if any(k in low for k in keys):
            return label
    return "other"


def profile_step(step, steps: int) -> dict[str, float]:
    """Self CPU seconds per step in each bucket (leaf aten ops only, so nothing is counted twice)."""
    from torch.profiler import ProfilerActivity, profile

    step()
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(steps):
            step()
    out = {label: 0.0 for label, _ in BUCKETS} | {"other": 0.0}
    others = []
    for ev in prof.key_averages():
        out[bucket(ev.key)] += ev.self_cpu_time_total / 1e6 / steps
        others += [(ev.self_cpu_time_total / 1e6 / steps, ev.key)] if bucket(ev.key) == "other" else []
    print("largest in other:", sorted(others, reverse=True)[:6], flush=True)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="64x192")
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--precision", default="fp32")
    ap.add_argument("--steps", type=int, default=2)
    ap.add_argument("--objectives", default="day,sa,ra")
    args = ap.parse_args(argv)
    h, w, b = parse_size(args.size, args.batch)
    labels = [label for label, _ in BUCKETS] + ["other"]
    rows = []
    for objective in args.objectives.split(","):
        for phase in phases(objective):
            step, train, _ = make_step(h, w, b, args.precision, objective=objective, phase=phase)
            secs = profile_step(step, args.steps)
            total = sum(secs.values())
            rows.append([objective, phase, h, w, b, train.precision, round(total, 3)] +
                        [f"{secs[k]:.3f} ({100 * secs[k] / total:.0f} %)" for k in labels])
            print(rows[-1], flush=True)
    write_tsv("train_profile", ["objective", "phase", "height", "width", "batch", "precision", "step_self_s",
                                *labels], rows,
              [f"torch.profiler self CPU seconds per step (mean of {args.steps} steps after 1 warm-up) and share "
               "of the step per op bucket; buckets by aten op name (benchmarks/profile_train.py BUCKETS)"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
