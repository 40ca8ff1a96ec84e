"""Write one preset of the embedded world in the `data/raw/<ds>/` layout of docs/contracts.md."""

from __future__ import annotations

import contextlib
import csv
import multiprocessing
import time
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from syn2real.config import merge_physics
from syn2real.world.conditions import CONDITIONS, physics_table
from syn2real.world.generator import (Frame, iter_frames, oracle_picks, plan_oracle_scenes, plan_scenes,
                                      render_plan_frame)
from syn2real.world.textures import NoiseBank

COLUMNS = ["scene", "frame", "condition", "time_s", "image", "depth", "lidar", "fx", "fy", "cx", "cy",
           "height", "width", "T_wc"]
DEPTH_SCALE = 256.0


def encode_depth(depth: np.ndarray) -> np.ndarray:
    """Metres -> uint16 PNG values (metres x 256, 0 = invalid)."""
    return np.clip(np.round(depth * DEPTH_SCALE), 0, 65535).astype(np.uint16)


def _write_png(path: Path, array: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    img = array[..., ::-1] if array.ndim == 3 else array  # RGB -> OpenCV's BGR
    if not cv2.imwrite(str(path), np.ascontiguousarray(img)):
        raise OSError(f"could not write {path}")


def _row(f: Frame, image: str, depth: str, lidar: str) -> dict:
    # The renderer casts rays through pixel centres u + 0.5 (pixel-edge origin); the files use the
    # OpenCV/monodepth2 convention of integer pixel centres, so the principal point moves by half a pixel.
    K = f.K.copy()
    K[0, 2] -= 0.5
    K[1, 2] -= 0.5
    return {"scene": f.scene, "frame": f.frame, "condition": f.condition, "time_s": f"{f.time_s:.6f}",
            "image": image, "depth": depth, "lidar": lidar, "fx": f"{K[0, 0]:.6f}", "fy": f"{K[1, 1]:.6f}",
            "cx": f"{K[0, 2]:.6f}", "cy": f"{K[1, 2]:.6f}", "height": f.rgb.shape[0], "width": f.rgb.shape[1],
            "T_wc": " ".join(f"{v:.9g}" for v in f.T_wc.ravel())}


def _paths(f: Frame) -> tuple[str, str, str]:
    stem = f"{f.scene}/{f.frame:04d}.png"
    return f"images/{stem}", f"depth/{stem}", f"lidar/{stem}"


def _write_csv(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)


def _render_scene(job: tuple) -> list[Frame]:
    """Every frame of one scene plan, in frame order (rendered only: the parent process writes the files)."""
    plan, world_seed, name, beams = job
    return list(iter_frames([plan], world_seed, name, beams))


def _render_oracle(job: tuple) -> list[Frame]:
    """One paired-oracle frame under every condition."""
    plan, i, world_seed, name, beams = job
    return [render_plan_frame(plan, i, cond, world_seed, name, beams) for cond in CONDITIONS]


def _rendered(fn, jobs: list[tuple], workers: int) -> Iterator[list[Frame]]:
    """`fn(job)` for every job, in order; rendered in `workers` processes when > 1.

    Workers only render and never touch the output folder, so a killed run leaves no process writing into it
    and one process writes the same files in the same order as before.
    """
    if workers <= 1 or len(jobs) <= 1:
        yield from map(fn, jobs)
        return
    # spawn, not fork: the parent may hold threads (the bar's monitor, torch's pool) that fork would copy
    with multiprocessing.get_context("spawn").Pool(min(workers, len(jobs))) as pool:
        yield from pool.imap(fn, jobs)


def _write_frame(out: Path, f: Frame) -> dict:
    image, depth, lidar = _paths(f)
    _write_png(out / image, f.rgb)
    _write_png(out / depth, encode_depth(f.depth))
    _write_png(out / lidar, encode_depth(f.lidar))
    return _row(f, image, depth, lidar)


def _write_oracle_frame(out: Path, f: Frame) -> dict:
    image, depth, lidar = (f"oracle/{p}" for p in _paths(f))
    if f.condition == CONDITIONS[0]:  # depth and LiDAR are the same under every condition
        _write_png(out / depth, encode_depth(f.depth))
        _write_png(out / lidar, encode_depth(f.lidar))
    _write_png(out / "oracle" / f.condition / f"{f.scene}/{f.frame:04d}.png", f.rgb)
    return _row(f, f"oracle/{f.condition}/{f.scene}/{f.frame:04d}.png", depth, lidar)


def _write_rendered(out: Path, render, jobs: list[tuple], workers: int, write, bar: tqdm) -> list[dict]:
    """Write every frame that `render` makes of `jobs` with `write(out, frame)`; the CSV rows in job order."""
    rows = []
    with contextlib.closing(_rendered(render, jobs, workers)) as parts:  # a failed write stops the workers
        for frames in parts:
            rows += [write(out, f) for f in frames]
            bar.update(len(frames))
    return rows


def write_preset(out: Path, name: str, preset, world, progress: bool = True, workers: int = 1) -> dict:
    """Render every frame of preset `name` plus its paired oracle into folder `out` (which must exist).

    The conditions' physics are `world.physics` with the preset's partial `physics` override merged over it.
    Every frame's noise is seeded by its own ids, so rendering in `workers` processes (a scene at a time each)
    writes the same bytes as one process.

    Returns:
        {"frames": n, "oracle_frames": m, "seconds": s, "fps": n / s, "conditions": {condition: scenes}}.
    """
    start = time.perf_counter()
    noise = NoiseBank(world.seed)
    physics = physics_table(merge_physics(world.physics, preset.physics, f"world.presets.{name}.physics"))
    plans = plan_scenes(name, preset, world.seed, world.fps, noise, physics)
    total = preset.scenes * preset.frames_per_scene
    oracle_plans = plan_oracle_scenes(name, preset, world.seed, world.fps, noise, world.oracle_frames, physics)
    picks = oracle_picks(oracle_plans, world.oracle_frames)
    bar = tqdm(total=total + len(picks) * len(CONDITIONS), desc=f"generate {name}", unit="frame",
               disable=not progress, mininterval=1.0)
    beams = preset.lidar_beams
    jobs = [(p, world.seed, name, beams) for p in plans]
    rows = _write_rendered(out, _render_scene, jobs, workers, _write_frame, bar)
    _write_csv(out / "frames.csv", rows)
    jobs = [(oracle_plans[s], i, world.seed, name, beams) for s, i in picks]
    oracle = _write_rendered(out, _render_oracle, jobs, workers, _write_oracle_frame, bar)
    _write_csv(out / "oracle.csv", oracle)
    bar.close()
    seconds = time.perf_counter() - start
    counts = {c: sum(p.condition == c for p in plans) for c in CONDITIONS}
    n = total + len(oracle)
    return {"frames": total, "oracle_frames": len(oracle), "seconds": seconds, "fps": n / seconds,
            "conditions": {c: k for c, k in counts.items() if k}}
