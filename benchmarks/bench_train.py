"""Training-step benchmark: the whole step of each objective (networks + losses + backward + Adam).

    python benchmarks/bench_train.py [--steps 5] [--sizes 64x192,96x320,320x576:2] [--precisions fp32,bf16,auto]
        [--objectives day,sa,ra] [--device cpu|cuda] [--grid] [--compile]

Objectives (objective_setups.py): `day` (Manydepth + mono teacher) in both phases, `before` and `after`
train_day.freeze_teacher_epoch; `sa` (sa-cv: frozen day model + student) and `ra` (ra-full: frozen day and SA
models + student), phase `n/a`. `auto` is timed as what it resolves to here (`requested` keeps the name).
Each configuration runs in its own process (peak memory is its own): one FLOP-counted warm-up step (torch's
FlopCounterMode: convolutions and matmuls, forward + backward), then the median of `--steps` timed steps.
`HxW:B` sets the batch of one size (default `--batch`, 8). Rows carry the issue-3 reference (Manydepth's
networks, forward + backward alone, batch 8 on the project's 2-core CPU: 1.21 s at 64x192, 2.66 s at 96x320),
the same reference re-measured in the same process, its steps alternating with ours
(`baseline_networks_fp32_s`: our Manydepth network set's fp32 forward + backward alone, on CPU at those two
sizes; the host is shared, so absolute seconds drift by +-15 % between runs while this ratio drifts less) and
the achieved GFLOP/s. A configuration that fails (e.g. out of memory) leaves a `failed` row and the others
still run. Writes reports/benchmarks/train_step.tsv.

`--grid` instead times the first size under OMP_NUM_THREADS 1 / 2 x OMP_WAIT_POLICY default / PASSIVE and
writes reports/benchmarks/train_threads.tsv (`best_env` picks the fastest; run_all.py uses it).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any, Callable

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import median_time, parse_size, peak_rss_mib, read_tsv, reports_dir, run_child, write_tsv  # noqa
from objective_setups import build_objective, phases, synthetic_batch  # noqa: F401 (synthetic_batch: tests)

REFERENCE_S = {(64, 192, 8): 1.21, (96, 320, 8): 2.66}
GRID = [("1", None), ("1", "PASSIVE"), ("2", None), ("2", "PASSIVE")]  # (threads, OMP_WAIT_POLICY)
COLUMNS = ["objective", "phase", "height", "width", "batch", "requested", "precision", "device", "channels_last", "compile", "median_s", "min_s",
           "reference_s", "speedup_vs_reference", "baseline_networks_fp32_s", "speedup_vs_baseline",
           "gflop_per_step", "gflop_per_s", "peak_rss_mib", "peak_gpu_mib", "threads", "omp_wait_policy"]


def reference_ratio(h: int, w: int, batch: int, median_s: float) -> tuple[object, object]:
    """(reference seconds, reference / ours) where a reference exists for this size and batch, else ''."""
    ref = REFERENCE_S.get((h, w, batch))
    return (ref, round(ref / median_s, 2)) if ref else ("", "")


def make_step(h: int, w: int, batch_size: int, precision: str, device: str = "cpu", compile_: bool = False,
              objective: str = "day", phase: str = "before") -> tuple[Callable[[], None], Any, Any]:
    """(step, train params with the resolved precision, params) of one configuration, as fit() prepares it."""
    from syn2real.config import load_params
    from syn2real.precision import autocast, resolve
    from syn2real.train.loop import make_optimizer, prepare_modules, set_deterministic, to_device

    p = load_params(Path(__file__).resolve().parents[1] / "params.yaml")
    dev = torch.device(device)
    precision = resolve(precision, dev)  # `auto` is timed as what it is here
    train = p["train"].__class__(**{**p["train"].__dict__, "precision": precision,
                                    "channels_last": precision != "fp32", "compile": compile_})
    set_deterministic()  # as fit() does
    obj = build_objective(objective, phase, {**p, "train": train}, h, w, dev)
    prepare_modules(obj, train)
    opt = make_optimizer(list(obj.trainable_parameters()), lr=1e-4)  # the training loop's own optimizer
    scaler = torch.amp.GradScaler(dev.type, enabled=precision == "fp16")
    batch = to_device(synthetic_batch(batch_size, h, w), dev, train.channels_last)

    def step() -> None:  # the loop's _train_step without its finiteness check
        opt.zero_grad(set_to_none=True)
        with autocast(dev, precision):
            loss = obj.step(batch)["loss"]
        scaler.scale(loss).backward()
        scaler.step(opt)
        scaler.update()
        if hasattr(obj, "after_step"):
            obj.after_step()

    return step, train, p


def measure(h: int, w: int, batch_size: int, precision: str, steps: int, device: str = "cpu",
            compile_: bool = False, objective: str = "day", phase: str = "before") -> dict:
    """Time one configuration in this process; returns the table row as a dict."""
    from torch.utils.flop_counter import FlopCounterMode

    requested, dev = precision, torch.device(device)
    step, train, p = make_step(h, w, batch_size, precision, device, compile_, objective, phase)
    precision = train.precision
    cuda = dev.type == "cuda"
    sync = torch.cuda.synchronize if cuda else None
    step()  # warm-up: compilation (train.compile, train.compile_losses) happens outside the count and timing
    with FlopCounterMode(display=False) as counter:
        step()
    peak_rss = peak_rss_mib()  # before the baseline network set exists
    has_reference = (h, w, batch_size) in REFERENCE_S and not cuda
    baseline_fn = baseline_step(p["model"], h, w, batch_size) if has_reference else None
    if baseline_fn is None:
        median, times = median_time(step, repeats=steps, warmup=0, sync=sync)
        baseline = ""
    else:  # alternate the two, so both see the same share of whatever else the host runs
        (median, times), (baseline, _) = interleaved_medians([step, baseline_fn], steps)
    gflop = counter.get_total_flops() / 1e9
    ref, speedup = reference_ratio(h, w, batch_size, median)
    return {"objective": objective, "phase": phase, "height": h, "width": w, "batch": batch_size,
            "requested": requested, "precision": precision, "device": dev.type,
            "channels_last": train.channels_last, "compile": compile_, "median_s": round(median, 3),
            "min_s": round(min(times), 3), "reference_s": ref, "speedup_vs_reference": speedup,
            "gflop_per_step": round(gflop, 1), "gflop_per_s": round(gflop / median, 1),
            "baseline_networks_fp32_s": round(baseline, 3) if baseline else "",
            "speedup_vs_baseline": round(baseline / median, 2) if baseline else "",
            "peak_rss_mib": round(peak_rss, 1),
            "peak_gpu_mib": round(torch.cuda.max_memory_allocated(dev) / 2**20, 1) if cuda else "",
            "threads": torch.get_num_threads(), "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY", "default")}


def baseline_step(model_params, h: int, w: int, batch_size: int) -> Callable[[], None]:
    """The issue's reference, to re-measure in this process: the same network set's fp32 forward+backward
    alone (no loss, no optimizer; bench_models.py's step), warmed up once. Its ratio does not depend on how
    busy the host was when the fixed reference seconds were taken."""
    from bench_models import make_inputs, train_step

    from syn2real.models import build_model

    torch.manual_seed(0)
    model = build_model(model_params, h, w, with_mono=True).train()
    x = make_inputs(batch_size, h, w, channels_last=False)
    train_step(model, x, "fp32", False)
    return lambda: train_step(model, x, "fp32", False)


def interleaved_medians(fns: list[Callable[[], object]], repeats: int) -> list[tuple[float, list[float]]]:
    """(median, times) of each CPU function, timed in turn `repeats` times (a, b, a, b, ...)."""
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeats):
        for fn, out in zip(fns, times):
            start = time.perf_counter()
            fn()
            out.append(time.perf_counter() - start)
    return [(statistics.median(t), t) for t in times]


def child_argv(h: int, w: int, b: int, precision: str, args: argparse.Namespace, objective: str = "day",
               phase: str = "before") -> list[str]:
    return [__file__, "--one", f"{h}:{w}:{b}:{precision}:{objective}:{phase}", "--steps", str(args.steps),
            "--device", args.device, *(["--compile"] if args.compile else [])]


def configurations(args: argparse.Namespace) -> list[tuple]:
    """(h, w, b, precision, objective, phase, threads, policy) per child process, in table order; the grid
    times the day objective before freeze_teacher_epoch at the first size only."""
    sizes = [parse_size(s, args.batch) for s in args.sizes.split(",")]
    if args.grid:
        return [(*sizes[0], pr, "day", "before", t, pol) for pr in args.precisions.split(",") for t, pol in GRID]
    return [(h, w, b, pr, obj, ph, None, None) for obj in args.objectives.split(",") for ph in phases(obj)
            for h, w, b in sizes for pr in args.precisions.split(",")]


def grid_env(threads: str, policy: str | None) -> dict[str, str | None]:
    return {"OMP_NUM_THREADS": threads, "OMP_WAIT_POLICY": policy}


def best_env(path: Path | None = None) -> dict[str, str | None]:
    """The (threads, wait policy) of the last `--grid` run with the least total step time over its rows
    (every precision counts); an empty dict when there is no grid table."""
    path = path or reports_dir() / "train_threads.tsv"
    if not path.is_file():
        return {}
    totals: dict[tuple[str, str], float] = {}
    for r in (r for r in read_tsv(path) if r["median_s"] != "failed"):
        key = (r["threads"], r["omp_wait_policy"])
        totals[key] = totals.get(key, 0.0) + float(r["median_s"])
    threads, policy = min(totals, key=totals.__getitem__)
    return grid_env(threads, None if policy == "default" else policy)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--sizes", default="64x192,96x320,320x576:2")
    ap.add_argument("--precisions", default="fp32,bf16", help="comma list of fp32, bf16, fp16, auto")
    ap.add_argument("--objectives", default="day,sa,ra", help="comma list of day, sa, ra (day: both phases)")
    ap.add_argument("--device", default="cpu", help="torch device type: cpu or cuda")
    ap.add_argument("--compile", action="store_true", help="torch.compile the networks (train.compile)")
    ap.add_argument("--grid", action="store_true", help="threads x OMP_WAIT_POLICY grid at the first size")
    ap.add_argument("--table", default="train_step", help="reports/benchmarks/<table>.tsv to write")
    ap.add_argument("--one", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:  # child process: one configuration, JSON on stdout
        h, w, b, precision, objective, phase = args.one.split(":")
        print(json.dumps(measure(int(h), int(w), int(b), precision, args.steps, args.device, args.compile,
                                 objective, phase)))
        return 0
    rows = []
    for h, w, b, precision, objective, phase, threads, policy in configurations(args):
        env = grid_env(threads, policy) if args.grid else {}
        try:
            row = run_child(child_argv(h, w, b, precision, args, objective, phase), env)
        except RuntimeError as err:  # e.g. out of memory: keep the other rows
            print(err, file=sys.stderr, flush=True)
            row = {"objective": objective, "phase": phase, "height": h, "width": w, "batch": b,
                   "requested": precision, "median_s": "failed", "threads": threads or "",
                   "omp_wait_policy": policy or "default"}
        rows.append([row.get(c, "") for c in COLUMNS])
        print(row, flush=True)
    write_tsv("train_threads" if args.grid else args.table, COLUMNS, rows,
              [f"median of {args.steps} steps after 1 FLOP-counted warm-up; one process per row; objective day | sa "
               "(sa-cv) | ra (ra-full); phase: day before / after train_day.freeze_teacher_epoch, n/a for sa and ra "
               "(their teachers are always frozen); "
               "reference = Manydepth networks' forward+backward alone, batch 8, project 2-core CPU; baseline = "
               "the same network set's fp32 forward+backward re-measured in this process, alternating with the step"])
    return 1 if any(r[COLUMNS.index("median_s")] == "failed" for r in rows) else 0


if __name__ == "__main__":
    raise SystemExit(main())
