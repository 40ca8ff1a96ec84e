"""Frames/s of the embedded world per preset and condition (median of several runs, CPU time and wall time).

    python benchmarks/bench_world.py [--params params.yaml] [--frames 4] [--repeats 3] [--presets ...]

Writes `reports/benchmarks/world.tsv` (common.write_tsv: machine line, one row per preset x condition) and
notes the estimated time to generate the default data of every preset (frames weighted by condition shares).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import write_tsv  # noqa: E402

from syn2real.config import load_params  # noqa: E402
from syn2real.world.conditions import CONDITIONS, physics_table  # noqa: E402
from syn2real.world.generator import plan_scene, render_plan_frame  # noqa: E402
from syn2real.world.textures import NoiseBank  # noqa: E402


def bench(name: str, preset, world, cond: str, frames: int, repeats: int) -> tuple[float, float]:
    """Median (cpu frames/s, wall frames/s) over `repeats` runs of `frames` frames of one scene."""
    plan = plan_scene(name, preset, world.seed, world.fps, NoiseBank(world.seed), 0, cond,
                      physics_table(world.physics_for(name)))
    render_plan_frame(plan, 0, cond, world.seed, name, preset.lidar_beams)  # warm-up
    cpu, wall = [], []
    for _ in range(repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        for i in range(frames):
            render_plan_frame(plan, i % preset.frames_per_scene, cond, world.seed, name, preset.lidar_beams)
        cpu.append(frames / (time.process_time() - c0))
        wall.append(frames / (time.perf_counter() - w0))
    return statistics.median(cpu), statistics.median(wall)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default=str(Path(__file__).resolve().parents[1] / "params.yaml"))
    ap.add_argument("--frames", type=int, default=4)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--presets", nargs="*", default=None, help="only these presets (default: all)")
    ap.add_argument("--conditions", nargs="*", default=None, help="only these conditions (default: all)")
    args = ap.parse_args(argv)
    world = load_params(args.params)["world"]
    rows, est_cpu, est_wall = [], 0.0, 0.0
    for name, p in world.presets.items():
        if args.presets and name not in args.presets:
            continue
        for cond in args.conditions or CONDITIONS:
            cpu, wall = bench(name, p, world, cond, args.frames, args.repeats)
            rows.append([name, cond, p.height, p.width, round(cpu, 2), round(wall, 2)])
            print(*rows[-1], sep="\t", flush=True)
            n = p.scenes * p.frames_per_scene * p.conditions.get(cond, 0) / sum(p.conditions.values())
            est_cpu, est_wall = est_cpu + (n + world.oracle_frames) / cpu, est_wall + (n + world.oracle_frames) / wall
    note = (f"estimated default generation of the benchmarked presets (rendering only): {est_cpu:.0f} s CPU, "
            f"{est_wall:.0f} s wall at this load; median of {args.repeats} runs of {args.frames} frames")
    print(note)
    write_tsv("world", ["preset", "condition", "height", "width", "cpu_fps", "wall_fps"], rows, [note])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
