"""Write one preset of the embedded world in the `data/raw/<ds>/` layout of docs/contracts.md."""

from __future__ import annotations

import csv
import time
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


def write_preset(out: Path, name: str, preset, world, progress: bool = True) -> dict:
    """Render every frame of preset `name` plus its paired oracle into folder `out` (which must exist).

    The conditions' physics are `world.physics` with the preset's partial `physics` override merged over it.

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
    rows = []
    for f in iter_frames(plans, world.seed, name, preset.lidar_beams):
        image, depth, lidar = _paths(f)
        _write_png(out / image, f.rgb)
        _write_png(out / depth, encode_depth(f.depth))
        _write_png(out / lidar, encode_depth(f.lidar))
        rows.append(_row(f, image, depth, lidar))
        bar.update()
    _write_csv(out / "frames.csv", rows)
    oracle = []
    for s, i in picks:
        for cond in CONDITIONS:
            f = render_plan_frame(oracle_plans[s], i, cond, world.seed, name, preset.lidar_beams)
            image, depth, lidar = (f"oracle/{p}" for p in _paths(f))
            if cond == CONDITIONS[0]:  # depth and LiDAR are the same under every condition
                _write_png(out / depth, encode_depth(f.depth))
                _write_png(out / lidar, encode_depth(f.lidar))
            _write_png(out / "oracle" / cond / f"{f.scene}/{f.frame:04d}.png", f.rgb)
            oracle.append(_row(f, f"oracle/{cond}/{f.scene}/{f.frame:04d}.png", depth, lidar))
            bar.update()
    _write_csv(out / "oracle.csv", oracle)
    bar.close()
    seconds = time.perf_counter() - start
    counts = {c: sum(p.condition == c for p in plans) for c in CONDITIONS}
    n = total + len(oracle)
    return {"frames": total, "oracle_frames": len(oracle), "seconds": seconds, "fps": n / seconds,
            "conditions": {c: k for c, k in counts.items() if k}}
