"""A tiny fake `data/raw/<ds>/` folder in the generate stage's format (docs/contracts.md), for tests.

Independent of the renderer: smooth random textures, random dense depth, a sparse LiDAR-like copy every
fourth row, and a camera moving along +z at constant speed (optionally stopped on chosen frames).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Iterable, Mapping

import cv2
import numpy as np
import pandas as pd

from syn2real.data.index import FRAME_COLUMNS, format_matrix


def _texture(rng: np.random.Generator, height: int, width: int, brightness: float) -> np.ndarray:
    """Smooth random RGB texture (uint8, H x W x 3): blurred noise, so edges and gradients exist."""
    noise = rng.random((height // 4 + 1, width // 4 + 1, 3)).astype(np.float32)
    img = cv2.resize(noise, (width, height), interpolation=cv2.INTER_CUBIC)
    return np.clip(img * brightness * 255.0, 0, 255).astype(np.uint8)


def _write_frame(raw: Path, scene: str, k: int, rng: np.random.Generator, height: int, width: int,
                 brightness: float) -> dict[str, str]:
    """Image, dense depth (2-60 m) and its every-fourth-row LiDAR-like copy; returns their relative paths."""
    rel = {kind: f"{kind}/{scene}/{k:06d}.png" for kind in ("images", "depth", "lidar")}
    for path in rel.values():
        (raw / path).parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(raw / rel["images"]), _texture(rng, height, width, brightness))
    depth = (rng.uniform(2.0, 60.0, (height, width)) * 256).astype(np.uint16)
    lidar = np.zeros_like(depth)
    lidar[::4] = depth[::4]
    cv2.imwrite(str(raw / rel["depth"]), depth)
    cv2.imwrite(str(raw / rel["lidar"]), lidar)
    return rel


def write_fake_raw(raw: Path, scenes: Mapping[str, str], *, frames: int = 5, height: int = 32, width: int = 96,
                   fps: float = 10.0, speed_mps: float = 5.0, stopped: Iterable[tuple[str, int]] = (),
                   seed: int = 0) -> pd.DataFrame:
    """Write `raw/{frames.csv, SOURCE.json, images/, depth/, lidar/}` and return the frames table.

    Args:
        raw: folder to create.
        scenes: scene name -> condition.
        frames: frames per scene.
        height, width: stored resolution.
        fps: frame rate (time_s = frame / fps).
        speed_mps: forward speed; the camera does not move between frame k-1 and k for (scene, k) in `stopped`.
        seed: texture/depth seed.
    """
    rng = np.random.default_rng(seed)
    stopped = set(stopped)
    fx = fy = 0.8 * width
    rows = []
    for scene, condition in scenes.items():
        z = 0.0
        for k in range(frames):
            if k > 0 and (scene, k) not in stopped:
                z += speed_mps / fps
            rel = _write_frame(raw, scene, k, rng, height, width, 0.25 if condition == "night" else 1.0)
            T = np.eye(4)
            T[2, 3] = z
            rows.append({"scene": scene, "frame": k, "condition": condition, "time_s": k / fps,
                         "image": rel["images"], "depth": rel["depth"], "lidar": rel["lidar"],
                         "fx": fx, "fy": fy, "cx": (width - 1) / 2, "cy": (height - 1) / 2,
                         "height": height, "width": width, "T_wc": format_matrix(T)})
    table = pd.DataFrame(rows, columns=list(FRAME_COLUMNS))
    table.to_csv(raw / "frames.csv", index=False)
    (raw / "SOURCE.json").write_text(json.dumps({"source": "procedural", "preset": "fake", "seed": seed}))
    return table
