"""A tiny DrivingStereo weather folder: rainy/foggy left images, 16-bit depth PNGs, WeatherDepth split lists."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

PREFIXES = {"rainy": "2018-08-17-09-45-58_2018-08-17-10-", "foggy": "2018-10-25-07-37-26_2018-10-25-"}
P_RECT = (2000.0, 0.0, 880.0, 0.0, 0.0, 2000.0, 400.0, 0.0, 0.0, 0.0, 1.0, 0.0)


def write_fake_drivingstereo(root: Path, *, per_weather: int = 2, size: tuple[int, int] = (40, 88),
                             with_lists: bool = True) -> dict[str, list[str]]:
    """Write `root/{rainy,foggy}/{left-image-full-size,depth-map-full-size}/`, calib and split lists.

    Depth map k of a weather holds (k + 1) * 10 m everywhere except a zero (invalid) top row.
    Returns {weather: file names}.
    """
    names: dict[str, list[str]] = {}
    (root / "full-image-calib").mkdir(parents=True)
    (root / "splits").mkdir()
    for weather, prefix in PREFIXES.items():
        suffixes = [f"{10 + k:02d}-00-{100 + k}" for k in range(per_weather)]
        names[weather] = [prefix + s + ".png" for s in suffixes]
        for sub in ("left-image-full-size", "depth-map-full-size"):
            (root / weather / sub).mkdir(parents=True)
        for k, name in enumerate(names[weather]):
            cv2.imwrite(str(root / weather / "left-image-full-size" / name), np.full((*size, 3), 120, np.uint8))
            depth = np.full(size, (k + 1) * 10 * 256, np.uint16)
            depth[0] = 0
            cv2.imwrite(str(root / weather / "depth-map-full-size" / name), depth)
        (root / "full-image-calib" / f"{prefix[:19]}.txt").write_text(
            "S_rect_101: 1762 800\nP_rect_101: " + " ".join(str(v) for v in P_RECT) + "\n")
        if with_lists:
            (root / "splits" / f"{weather}.txt").write_text("".join(s + "\n" for s in suffixes))
    return names
