"""DrivingStereo weather subsets (rainy, foggy), test only, as WeatherDepth uses them (docs/datasets.md).

- Frames: `<root>/{rainy,foggy}/left-image-full-size/<name>.png` (1762x800) with the GT depth of the same name
  in `depth-map-full-size/` (16-bit PNG, metres x 256, 0 = invalid). The paper uses 500 rainy + 500 foggy.
- Which frames: WeatherDepth's lists `<root>/splits/{rainy,foggy}.txt` (one time suffix per line; name =
  sequence prefix + suffix + ".png") when present, else every image in the folder. WeatherDepth's own loader
  opens `rain.txt` although its file is `rainy.txt`; we read `rainy.txt`.
- No consecutive frames exist, so evaluation is single-frame: each row is its own context (identity pose).
- Intrinsics from the sequence's full-size calibration `<root>/full-image-calib/<sequence>.txt`
  (KITTI style, `P_rect_101`); the metrics do not depend on them (median scaling), the cost volume input does.
- `depth_gt` points at the dataset's own PNG (relative to `root`, no `gt/` prefix): it is already in the
  index's encoding, so nothing is copied.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd

from syn2real.config import SplitParams
from syn2real.data.sources import real_common as rc
from syn2real.errors import DataError

LOG = logging.getLogger(__name__)
WEATHERS = {"rainy": "rain", "foggy": "fog"}
PREFIXES = {"rainy": "2018-08-17-09-45-58_2018-08-17-10-", "foggy": "2018-10-25-07-37-26_2018-10-25-"}
IMAGE_DIR, DEPTH_DIR = "left-image-full-size", "depth-map-full-size"
RAW_HW = (800, 1762)
PAPER_COUNT = 500


def frame_names(root: Path, weather: str) -> list[str]:
    """Image file names of one weather, from WeatherDepth's split list or, without it, the folder."""
    listing = root / "splits" / f"{weather}.txt"
    if listing.exists():
        return [PREFIXES[weather] + line.strip() + ".png" for line in listing.read_text().splitlines()
                if line.strip()]
    folder = rc.require(root / weather / IMAGE_DIR, "DrivingStereo image folder",
                        "unpack the 'Different weathers' left images (full size) there.")
    return sorted(p.name for p in folder.iterdir() if p.suffix.lower() in (".png", ".jpg"))


def read_intrinsics(root: Path, sequence: str) -> tuple[float, float, float, float]:
    """fx, fy, cx, cy of P_rect_101 from the sequence's full-size calibration file."""
    path = rc.require(root / "full-image-calib" / f"{sequence}.txt", "DrivingStereo calibration file",
                      "unpack the full-size calibration (full-image-calib) of the weather sequences.")
    for line in path.read_text().splitlines():
        key, _, values = line.partition(":")
        if key.strip() == "P_rect_101":
            P = np.array(values.split(), dtype=np.float64)
            if P.size == 12:
                P = P.reshape(3, 4)
                return float(P[0, 0]), float(P[1, 1]), float(P[0, 2]), float(P[1, 2])
    raise DataError(f"DrivingStereo calibration '{path}' has no 12-value 'P_rect_101:' line.")


def weather_rows(root: Path, weather: str) -> list[dict]:
    rows, calib = [], {}
    for frame, name in enumerate(frame_names(root, weather)):
        image = f"{weather}/{IMAGE_DIR}/{name}"
        if not (root / image).exists() and (root / image).with_suffix(".jpg").exists():
            image = str(Path(image).with_suffix(".jpg"))
        rc.require(root / image, "DrivingStereo image", f"{rc.restore_fix('drivingstereo', root)}; or, if "
                   f"the split list '{root / 'splits' / (weather + '.txt')}' names a frame the set lacks, fix it.")
        depth = rc.require(root / weather / DEPTH_DIR / Path(name).with_suffix(".png").name,
                           "DrivingStereo depth map", f"{rc.restore_fix('drivingstereo', root)} (the full-size "
                           f"depth maps of the weather set).")
        sequence = name[:19]
        calib[sequence] = calib.get(sequence) or read_intrinsics(root, sequence)
        fx, fy, cx, cy = calib[sequence]
        rows.append({"scene": sequence, "frame": frame, "condition": WEATHERS[weather],
                     "condition_fine": WEATHERS[weather], "image": image, "image_prev": image,
                     "image_next": image, "depth_gt": depth.relative_to(root).as_posix(), "fx": fx, "fy": fy,
                     "cx": cx, "cy": cy, "height": RAW_HW[0], "width": RAW_HW[1], "T_prev": rc.IDENTITY,
                     "T_next": rc.IDENTITY, "speed_mps": 0.0})
    if len(rows) != PAPER_COUNT:
        LOG.warning("DrivingStereo %s: %d frames (the paper uses %d).", weather, len(rows), PAPER_COUNT)
    return rows


def build_index(root: Path, split_params: SplitParams, dataset: str, gt_dir: Path) -> dict[str, pd.DataFrame]:
    """DrivingStereo weather -> {"train": empty, "val": empty, "test": rainy + foggy rows}.

    Args:
        root: dataset root (`data.roots.drivingstereo`); index paths are relative to it.
        split_params: `split` section (unused: the set is test-only by design).
        dataset: must be "drivingstereo".
        gt_dir: unused (the GT maps are the dataset's own PNGs); accepted for the common interface.
    """
    rc.check_dataset(dataset, "drivingstereo")
    root = Path(root)
    rc.require(root, "DrivingStereo root", "set `data.roots.drivingstereo`.")
    index = rc.empty_index()
    index["test"] = rc.to_frame(row for w in WEATHERS for row in weather_rows(root, w))
    return index
