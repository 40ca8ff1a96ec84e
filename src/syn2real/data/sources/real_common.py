"""Helpers shared by the real-dataset adapters (nuScenes, RobotCar, DrivingStereo).

Conventions every real adapter follows (docs/datasets.md):

- Index paths are relative to the dataset `root`, except `depth_gt` values that start with `gt/`: those are
  ground-truth maps this project computed (projected LiDAR) and wrote into the `gt_dir` the split stage gave
  us, which is `<index folder>/gt`; the split stage resolves them relative to the index folder.
- `condition` is the coarse training label (day / night / rain / fog); `condition_fine` keeps md4all's label
  (day-clear, day-rain, night-clear, night-rain; rain / fog for DrivingStereo). md4all groups night-rain into
  night, so `condition` does too.
- Evaluation groups are md4all's substring groups on `condition_fine` (`EVAL_GROUPS`): night-rain counts for
  both `night` and `rain`, and `day` means day-clear. That is how the paper's nuScenes val counts
  (4449 day / 1088 rain / 602 night, 6019 images, 120 of them night-rain) come about.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable, Mapping

import cv2
import numpy as np
import pandas as pd

from syn2real.data.index import INDEX_COLUMNS, SPLITS, format_matrix
from syn2real.errors import DataError, UserError
from syn2real.io import atomic_path

REAL_COLUMNS = (*INDEX_COLUMNS, "condition_fine")
FINE_TO_CONDITION = {"day-clear": "day", "day-rain": "rain", "night-clear": "night", "night-rain": "night",
                     "rain": "rain", "fog": "fog"}
# group -> substring of condition_fine that puts a sample in the group (md4all evaluator.py, paper tables).
EVAL_GROUPS = {"day": "day-clear", "night": "night", "rain": "rain", "fog": "fog"}
GT_PREFIX = "gt/"
GT_SCALE = 256.0
IDENTITY = format_matrix(np.eye(4))


def check_dataset(dataset: str, expected: str) -> None:
    """Fail early when the split stage routes a dataset to the wrong adapter."""
    if dataset != expected:
        raise UserError(f"the {expected} adapter was asked to index dataset {dataset!r}; "
                        f"check `data.roots` and the `--dataset` argument of `syn2real split`.")


def require(path: Path, what: str, fix: str) -> Path:
    """Return `path` if it exists, else raise a DataError that names it and how to get it."""
    if not path.exists():
        raise DataError(f"{what} '{path}' does not exist; {fix} See docs/datasets.md for the folder layout.")
    return path


# How to get a missing or damaged file of a real dataset back: from the dataset's own download (the embedded
# world's `dvc repro generate` does nothing for real data). `{root}` is the dataset (or devkit data) root.
RESTORE = {
    "nuscenes": "restore it from the nuScenes download: unpack the file again from the v1.0 blobs archive "
                "that holds it (samples/ and sweeps/ of the *_blobs.tgz parts) into '{root}', then rerun",
    "robotcar": "restore it from the RobotCar download (the traversal's archive) into '{root}' and rerun the "
                "md4all precompute script that writes it (precompute_rgb_images.py for images, "
                "precompute_depth_gt.py for clouds), then rerun",
    "drivingstereo": "restore it from the DrivingStereo download ('Different weathers', full-size left images "
                     "and depth maps) into '{root}', then rerun",
}


def restore_fix(dataset: str, root: Path | str) -> str:
    """The restore sentence for one real dataset (see `RESTORE`)."""
    return RESTORE[dataset].format(root=root)


def require_real(path: Path, what: str, dataset: str, root: Path | str) -> Path:
    """`require` with the restore-from-the-download fix of a real dataset."""
    return require(path, what, restore_fix(dataset, root) + ".")


def check_record_file(path: Path, record_bytes: int, what: str, fix: str) -> int:
    """Number of fixed-size records in a binary point file; an empty file or a size that is not a multiple of
    the record size (a cut-off download or copy) raises a DataError naming it."""
    size = path.stat().st_size
    if size == 0 or size % record_bytes:
        state = "is empty (0 bytes)" if size == 0 else (f"is {size} bytes, not a multiple of the {record_bytes}-byte "
                                                        f"point record, so it was cut off")
        raise DataError(f"{what} '{path}' {state}; {fix}.")
    return size // record_bytes


def identify(path: Path) -> tuple[str, Path] | None:
    """(dataset, root) of a file inside a real dataset's folder layout, from marker files beside its
    ancestors; None when the path is in no known layout. Used only to word error messages."""
    for folder in Path(path).absolute().parents:
        if any(folder.glob("v1.0-*/sample_data.json")):
            return "nuscenes", folder
        if (folder / "models" / "stereo_wide_left.txt").is_file() or (folder / "stereo.timestamps").is_file():
            return "robotcar", folder if (folder / "models").is_dir() else folder.parent
        if (folder / "full-image-calib").is_dir() or folder.name in ("rainy", "foggy") and (
                folder / "left-image-full-size").is_dir():
            return "drivingstereo", folder if (folder / "full-image-calib").is_dir() else folder.parent
    return None


def eval_groups(condition_fine: str) -> tuple[str, ...]:
    """md4all's evaluation groups of one sample, e.g. 'night-rain' -> ('night', 'rain')."""
    return tuple(g for g, sub in EVAL_GROUPS.items() if sub in condition_fine)


def eval_group_counts(frame: pd.DataFrame) -> dict[str, int]:
    """{group: number of samples} with md4all's overlapping groups; groups without samples are left out."""
    counts = {g: 0 for g in EVAL_GROUPS}
    for fine in frame["condition_fine"]:
        for g in eval_groups(str(fine)):
            counts[g] += 1
    return {g: n for g, n in counts.items() if n}


def condition_counts(index: Mapping[str, pd.DataFrame]) -> dict[str, dict[str, int]]:
    """{split: {group: n}} for a whole index (what the evaluator prints next to the paper's counts)."""
    return {split: eval_group_counts(df) for split, df in index.items()}


def to_frame(rows: Iterable[dict]) -> pd.DataFrame:
    """Rows -> DataFrame with exactly REAL_COLUMNS (header only when there are no rows)."""
    return pd.DataFrame(list(rows), columns=list(REAL_COLUMNS))


def empty_index() -> dict[str, pd.DataFrame]:
    return {split: to_frame([]) for split in SPLITS}


def write_depth_png(path: Path, depth: np.ndarray) -> None:
    """Write a (H, W) metric depth map as a 16-bit PNG of round(m * 256), 0 = invalid (atomic).

    Depths beyond 65535/256 = 256 m do not fit the encoding and are written as invalid rather than clipped,
    so no wrong value enters the metrics.
    """
    scaled = np.round(np.asarray(depth, dtype=np.float64) * GT_SCALE)
    scaled[(scaled > 65535) | ~np.isfinite(scaled) | (scaled < 0)] = 0
    with atomic_path(path) as tmp:
        if not cv2.imwrite(str(tmp), scaled.astype(np.uint16)):
            raise DataError(f"could not write the depth PNG '{path}'; check the disk and the folder.")


def read_depth_png(path: Path) -> np.ndarray:
    """16-bit depth PNG -> float32 (H, W) metres (0 = invalid)."""
    raw = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if raw is None or raw.dtype != np.uint16 or raw.ndim != 2:
        raise DataError(f"'{path}' is not a single-channel 16-bit depth PNG (metres x 256).")
    return raw.astype(np.float32) / GT_SCALE


def gt_entry(gt_dir: Path, relative: str | Path) -> tuple[Path, str]:
    """Where to write a computed GT map and the `depth_gt` value that points at it."""
    relative = Path(relative).as_posix()
    return Path(gt_dir) / relative, GT_PREFIX + relative
