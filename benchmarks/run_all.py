"""Run every benchmark in sequence and write their tables under reports/benchmarks/.

    python benchmarks/run_all.py             # full suite (about 19 min on the Xeon before the SA/RA rows;
                                             # the train step's 16 configurations alone: 36 min on a
                                             # loaded AVX2-only 2-core EPYC)
    python benchmarks/run_all.py --quick     # smoke of every benchmark (~2-3 min), tables in quick/
    python benchmarks/run_all.py --list      # print the plan only
    python benchmarks/run_all.py --only train eval  |  --skip dvc  |  --device cuda

Order: world renderer frames/s -> data loader samples/s -> the training step under OMP_NUM_THREADS 1/2 x
OMP_WAIT_POLICY default/PASSIVE (`train_threads.tsv`) -> the network forward+backward alone (`models.tsv`) ->
the whole training step of the day (both phases), SA and RA objectives at 64x192 and 96x320 (`train_step.tsv`;
a GPU adds 320x576) -> the day step at 320x576 on the CPU (`train_step_large.tsv`) -> a per-op-bucket profile
of each objective's step (`train_profile.tsv`) -> evaluation frames/s
(`eval.tsv`) -> DVC no-op and one-key-change reruns (`dvc.tsv`). The torch benchmarks after the grid run
under its fastest setting. Each benchmark is its own process; a failing one is reported and the rest still
run. `summary.tsv` lists every step with its status, wall time and environment; the exit code is 1 if any
step failed. `--quick` writes to reports/benchmarks/quick/ so smoke numbers never replace real ones.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import REPO, child_env, read_tsv, write_tsv  # noqa: E402

HERE = Path(__file__).resolve().parent


@dataclasses.dataclass(frozen=True)
class Step:
    name: str
    script: str
    args: tuple[str, ...]
    best_env: bool = False  # run under the fastest threads / wait policy of the train_threads grid


def _full(device: str) -> list[Step]:
    gpu = device != "cpu"
    dev = ("--device", device)
    return [
        Step("world", "bench_world.py", ("--frames", "4", "--repeats", "3")),
        Step("loader", "bench_loader.py", ("--scenes", "4", "--frames-per-scene", "8", "--workers", "0", "1",
                                           "2", "--repeats", "3", *dev)),
        *([] if gpu else [Step("train_threads", "bench_train.py", ("--grid", "--sizes", "64x192",
                                                                    "--precisions", "fp32,auto", "--steps", "5"))]),
        *([] if gpu else [Step("models", "bench_models.py", ("--sizes", "64x192", "96x320", "--repeats", "5"),
                               best_env=True)]),
        # day (both phases), SA and RA steps at the two sizes against the same-process baseline; `auto`
        # is bf16 where native (AMX, GPU), fp32 on an AVX2-only CPU (where bf16 is ~6x slower); on a GPU also
        # the paper's 320x576 at batch 12
        Step("train", "bench_train.py", ("--sizes", "64x192,96x320,320x576:12" if gpu else "64x192,96x320",
                                         "--precisions", "fp32,bf16,fp16" if gpu else "fp32,auto",
                                         "--objectives", "day,sa,ra", "--steps", "5", *dev), best_env=True),
        # 320x576 on the CPU, day step only: batch 2 and 8 (measured under load: batch 2 bf16 8.6 s/step, 3.8 GB)
        *([] if gpu else [Step("train_large", "bench_train.py", (
            "--sizes", "320x576:2,320x576:8", "--precisions", "fp32,auto", "--objectives", "day", "--steps", "5",
            "--table", "train_step_large"), best_env=True)]),
        *([] if gpu else [Step("profile", "profile_train.py", ("--size", "64x192", "--steps", "2"), best_env=True)]),
        Step("eval", "bench_eval.py", ("--repeats", "5", *dev), best_env=True),
        # the stages' OpenMP wait policy (cli.py: PASSIVE) against spinning, quiet and beside a busy process
        *([] if gpu else [Step("wait_policy", "bench_wait_policy.py", ("--steps", "5", "--loads", "0,1"))]),
        Step("dvc", "bench_dvc.py", ("--repeats", "3")),
    ]


def _quick(device: str) -> list[Step]:
    gpu = device != "cpu"
    dev = ("--device", device)
    return [
        Step("world", "bench_world.py", ("--frames", "1", "--repeats", "1", "--presets", "nuscenes",
                                         "--conditions", "day", "night")),
        Step("loader", "bench_loader.py", ("--scenes", "2", "--frames-per-scene", "6", "--workers", "0", "1",
                                           "--batch", "4", "--repeats", "1", *dev)),
        *([] if gpu else [Step("train_threads", "bench_train.py", ("--grid", "--sizes", "64x64:2", "--precisions",
                                                                    "auto", "--steps", "1"))]),
        *([] if gpu else [Step("models", "bench_models.py", ("--sizes", "64x64", "--batch", "2", "--repeats",
                                                              "1", "--precisions", "fp32"), best_env=True)]),
        Step("train", "bench_train.py", ("--sizes", "64x192:2", "--precisions", "fp32,auto", "--objectives",
                                         "day,sa,ra", "--steps", "1", *dev), best_env=True),
        *([] if gpu else [Step("profile", "profile_train.py", ("--size", "64x96", "--batch", "2", "--steps", "1",
                                                               "--objectives", "sa"), best_env=True)]),
        Step("eval", "bench_eval.py", ("--repeats", "1", "--batch", "4", "--batches", "1", "--frames", "single",
                                       "--precisions", "fp32", "bf16", "--channels-last", "1", *dev),
             best_env=True),
        Step("dvc", "bench_dvc.py", ("--quick", "--repeats", "1")),
    ]


def plan(quick: bool, device: str = "cpu", only: list[str] | None = None,
         skip: list[str] | None = None) -> list[Step]:
    """The benchmark steps to run, in order, filtered by `only` / `skip` step names."""
    steps = (_quick if quick else _full)(device)
    names = {s.name for s in steps}
    unknown = sorted((set(only or []) | set(skip or [])) - names)
    if unknown:
        raise SystemExit(f"unknown benchmark step(s) {unknown}; choose from {sorted(names)}")
    return [s for s in steps if (not only or s.name in only) and s.name not in (skip or [])]


def out_dir(quick: bool) -> Path:
    base = Path(os.environ.get("SYN2REAL_BENCH_DIR", REPO / "reports" / "benchmarks"))
    return base / "quick" if quick else base


def step_env(step: Step, bench_dir: Path) -> dict[str, str | None]:
    """Environment overrides of one step: the output folder, and the grid's fastest threads / policy."""
    env: dict[str, str | None] = {"SYN2REAL_BENCH_DIR": str(bench_dir)}
    if step.best_env:
        from bench_train import best_env

        env.update(best_env(bench_dir / "train_threads.tsv"))
    return env


def run_step(step: Step, env: dict[str, str | None]) -> tuple[int, float]:
    """(exit code, wall seconds) of one benchmark run in its own process, output streamed through."""
    print(f"\n=== {step.name}: python benchmarks/{step.script} {' '.join(step.args)}", flush=True)
    start = time.perf_counter()
    code = subprocess.call([sys.executable, str(HERE / step.script), *step.args], cwd=REPO, env=child_env(env))
    return code, time.perf_counter() - start


def with_earlier_rows(rows: list[list[object]], summary: Path, columns: list[str]) -> list[list[object]]:
    """`rows` of the steps just run, in the plan's order, after the earlier summary's rows of the other steps,
    so an --only rerun of one step keeps the record of the rest."""
    ran = {r[0] for r in rows}
    earlier = [[old[c] for c in columns] for old in (read_tsv(summary) if summary.is_file() else [])
               if old["step"] not in ran]
    order = {s.name: k for k, s in enumerate(plan(False, "cpu", None, None))}
    return sorted(earlier + rows, key=lambda r: order.get(str(r[0]), len(order)))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short smoke of every benchmark")
    ap.add_argument("--device", default="cpu", help="cpu or cuda (loader, train and eval benchmarks)")
    ap.add_argument("--only", nargs="+", default=None, help="step names to run")
    ap.add_argument("--skip", nargs="+", default=None, help="step names to leave out")
    ap.add_argument("--list", action="store_true", help="print the plan and exit")
    args = ap.parse_args(argv)
    steps = plan(args.quick, args.device, args.only, args.skip)
    bench_dir = out_dir(args.quick)
    if args.list:
        for s in steps:
            print(f"{s.name:14s} python benchmarks/{s.script} {' '.join(s.args)}")
        return 0
    rows = []
    for s in steps:
        env = step_env(s, bench_dir)
        code, wall = run_step(s, env)
        shown = " ".join(f"{k}={'(unset)' if v is None else v}" for k, v in env.items()
                         if k != "SYN2REAL_BENCH_DIR")
        rows.append([s.name, "ok" if code == 0 else f"FAILED (exit {code})", round(wall, 1), shown,
                     f"benchmarks/{s.script} {' '.join(s.args)}"])
    os.environ["SYN2REAL_BENCH_DIR"] = str(bench_dir)
    partial = bool(args.only or args.skip)
    columns = ["step", "status", "wall_s", "env", "command"]
    write_tsv("summary", columns, with_earlier_rows(rows, bench_dir / "summary.tsv", columns) if partial else rows,
              ["quick smoke: numbers are not measurements" if args.quick else
               "partial run: the rows of steps it did not run are from the earlier summary" if partial else
               "full suite"])
    failed = [r[0] for r in rows if r[1] != "ok"]
    print(f"\n{len(rows) - len(failed)}/{len(rows)} benchmarks ok" + (f"; failed: {failed}" if failed else "")
          + f"; tables in {bench_dir}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
