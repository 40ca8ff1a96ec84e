"""Frames/s of the embedded world per preset and condition (median of several runs, CPU time and wall time).

    python benchmarks/bench_world.py [--params params.yaml] [--frames 4] [--repeats 3]

Writes `reports/benchmarks/world.tsv` (a `# machine:` line, then one row per preset x condition) and prints
the estimated time to generate the default data of every preset (frames weighted by condition shares).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from syn2real.config import load_params
from syn2real.world.conditions import CONDITIONS
from syn2real.world.generator import plan_scene, render_plan_frame
from syn2real.world.textures import NoiseBank


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"# machine: {cpu}; {os.cpu_count()} cores; load avg {load:.1f}; numpy {np.__version__}; "
            f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}")


def bench(name: str, preset, world, cond: str, frames: int, repeats: int) -> tuple[float, float]:
    """Median (cpu frames/s, wall frames/s) over `repeats` runs of `frames` frames of one scene."""
    plan = plan_scene(name, preset, world.seed, world.fps, NoiseBank(world.seed), 0, cond)
    render_plan_frame(plan, 0, cond, world.seed, name, preset.lidar_beams)  # warm-up
    cpu, wall = [], []
    for _ in range(repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        for i in range(frames):
            render_plan_frame(plan, i % preset.frames_per_scene, cond, world.seed, name, preset.lidar_beams)
        cpu.append(frames / (time.process_time() - c0))
        wall.append(frames / (time.perf_counter() - w0))
    return statistics.median(cpu), statistics.median(wall)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--frames", type=int, default=4)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default="reports/benchmarks/world.tsv")
    args = ap.parse_args()
    world = load_params(args.params)["world"]
    lines = [machine(), "preset\tcondition\theight\twidth\tcpu_fps\twall_fps"]
    est_cpu = est_wall = 0.0
    for name, p in world.presets.items():
        for cond in CONDITIONS:
            cpu, wall = bench(name, p, world, cond, args.frames, args.repeats)
            lines.append(f"{name}\t{cond}\t{p.height}\t{p.width}\t{cpu:.2f}\t{wall:.2f}")
            print(lines[-1], flush=True)
            n = p.scenes * p.frames_per_scene * p.conditions.get(cond, 0) / sum(p.conditions.values())
            n += world.oracle_frames
            est_cpu, est_wall = est_cpu + n / cpu, est_wall + n / wall
    lines.append(f"# estimated default generation (all presets, rendering only): {est_cpu:.0f} s CPU, "
                 f"{est_wall:.0f} s wall at this load")
    print(lines[-1])
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
