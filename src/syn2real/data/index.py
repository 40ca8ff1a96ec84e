"""Raw frames table -> per-split sample index (pure; no file I/O).

A *sample* is a centre frame with its -1/+1 context frames. The rules, mirroring md4all's nuScenes loader:

- **Split by scene**, never by frame, so no scene leaks between splits. Scenes are assigned *per condition*
  (stratified): within each condition the sorted scene names are shuffled with `split.seed` and cut by
  `split.fractions.<ds>` with largest-remainder rounding, so a rare condition (nuScenes-like night, ~3 scenes)
  still reaches every split whose fraction is positive. A split with fraction 0 gets no scene.
- **Sequence ends are dropped**: the first and last frame of a scene are never centres (they lack one
  neighbour). md4all instead shifts them onto their neighbour (`correct_index`), which duplicates samples;
  dropping keeps every sample unique and every context frame real.
- **Relative poses** follow md4all's `get_pose()`: `T_prev = inv(T_w,prev) @ T_w,0` maps points from the
  centre camera to the previous camera (`X_prev = T_prev @ X_0`); likewise `T_next`.
- **Speed** is the mean over the two neighbours of ||delta translation|| / delta t, with delta t taken from
  `time_s` (= 1 / fps in the embedded world, the sweep timestamps for real data).
- **Static-frame rule** (md4all `drop_static`): TRAIN samples slower than `split.min_speed_mps` are dropped;
  val/test keep every sample, as md4all does.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
import pandas as pd

from syn2real.errors import DataError

SPLITS = ("train", "val", "test")
FRAME_COLUMNS = ("scene", "frame", "condition", "time_s", "image", "depth", "lidar", "fx", "fy", "cx", "cy",
                 "height", "width", "T_wc")
INDEX_COLUMNS = ("scene", "frame", "condition", "image", "image_prev", "image_next", "depth_gt", "fx", "fy",
                 "cx", "cy", "height", "width", "T_prev", "T_next", "speed_mps")
# nuScenes is evaluated on projected LiDAR, so its GT is the sparse LiDAR-like map; RobotCar (accumulated
# LiDAR) and DrivingStereo (stereo disparity) have near-dense GT, mirrored here by the dense z-depth.
GT_COLUMN = {"nuscenes": "lidar", "robotcar": "depth", "drivingstereo": "depth"}


def parse_matrix(text: str) -> np.ndarray:
    """16 space-separated floats (row-major) -> float64 array of shape (4, 4)."""
    values = np.array(str(text).split(), dtype=np.float64)
    if values.size != 16:
        raise DataError(f"a pose field holds {values.size} numbers instead of 16 (row-major 4x4): {text!r}; "
                        f"regenerate the raw data (`dvc repro generate`).")
    return values.reshape(4, 4)


def format_matrix(matrix: np.ndarray) -> str:
    """Array of shape (4, 4) -> 16 space-separated floats (row-major, round-trip exact)."""
    return " ".join(repr(float(v)) for v in np.asarray(matrix, dtype=np.float64).reshape(16))


def relative_pose(T_w_other: np.ndarray, T_w_centre: np.ndarray) -> np.ndarray:
    """Transform of points from the centre camera to the other camera.

    Args:
        T_w_other: (4, 4) camera-to-world pose of the other (context) frame.
        T_w_centre: (4, 4) camera-to-world pose of the centre frame.

    Returns:
        (4, 4) `inv(T_w_other) @ T_w_centre`, so that `X_other = T @ X_centre`.
    """
    return np.linalg.inv(T_w_other) @ T_w_centre


def _largest_remainder(n: int, fractions: Mapping[str, float]) -> dict[str, int]:
    """Cut `n` items into integer counts proportional to `fractions` (zero fraction => zero items)."""
    total = sum(fractions.values())
    if total <= 0:
        raise DataError("all split fractions are 0; set at least one of split.fractions.<ds>.{train,val,test} > 0.")
    exact = {k: n * f / total for k, f in fractions.items()}
    counts = {k: int(np.floor(v)) for k, v in exact.items()}
    # Ties go to the split listed first (train before val before test) so the cut is deterministic.
    order = sorted(fractions, key=lambda k: (-(exact[k] - counts[k]), SPLITS.index(k)))
    for k in order[: n - sum(counts.values())]:
        counts[k] += 1
    return counts


def assign_scenes(scene_conditions: Mapping[str, str], fractions: Mapping[str, float],
                  seed: int) -> dict[str, str]:
    """Assign every scene to a split, stratified by condition, deterministically from `seed`.

    Args:
        scene_conditions: scene name -> its condition.
        fractions: split name -> share of scenes (need not sum to 1; they are normalised).
        seed: shuffling seed.

    Returns:
        scene name -> split name.
    """
    assignment: dict[str, str] = {}
    for c_i, condition in enumerate(sorted(set(scene_conditions.values()))):
        scenes = sorted(s for s, c in scene_conditions.items() if c == condition)
        rng = np.random.default_rng([seed, c_i])
        shuffled = [scenes[i] for i in rng.permutation(len(scenes))]
        counts = _largest_remainder(len(shuffled), fractions)
        start = 0
        for split in SPLITS:
            for scene in shuffled[start:start + counts.get(split, 0)]:
                assignment[scene] = split
            start += counts.get(split, 0)
    return assignment


def _scene_samples(frames: pd.DataFrame, gt_column: str) -> list[dict]:
    """Samples of one scene (frames sorted by frame number); first and last frame are never centres."""
    poses = [parse_matrix(t) for t in frames["T_wc"]]
    times = frames["time_s"].to_numpy(dtype=np.float64)
    rows = frames.to_dict("records")
    samples = []
    for i in range(1, len(rows) - 1):
        T_prev, T_next = relative_pose(poses[i - 1], poses[i]), relative_pose(poses[i + 1], poses[i])
        dt_prev, dt_next = times[i] - times[i - 1], times[i + 1] - times[i]
        if dt_prev <= 0 or dt_next <= 0:
            raise DataError(f"scene {rows[i]['scene']!r}: time_s does not increase around frame "
                            f"{rows[i]['frame']}; regenerate the raw data (`dvc repro generate`).")
        speed = 0.5 * (np.linalg.norm(T_prev[:3, 3]) / dt_prev + np.linalg.norm(T_next[:3, 3]) / dt_next)
        row = rows[i]
        samples.append({
            "scene": row["scene"], "frame": int(row["frame"]), "condition": row["condition"],
            "image": row["image"], "image_prev": rows[i - 1]["image"], "image_next": rows[i + 1]["image"],
            "depth_gt": row[gt_column], "fx": row["fx"], "fy": row["fy"], "cx": row["cx"], "cy": row["cy"],
            "height": int(row["height"]), "width": int(row["width"]),
            "T_prev": format_matrix(T_prev), "T_next": format_matrix(T_next), "speed_mps": float(speed),
        })
    return samples


def build_samples(frames: pd.DataFrame, gt_column: str) -> pd.DataFrame:
    """All samples of a frames table (every scene), in (scene, frame) order, with INDEX_COLUMNS."""
    missing = [c for c in FRAME_COLUMNS if c not in frames.columns]
    if missing:
        raise DataError(f"frames table lacks columns {missing}; regenerate the raw data (`dvc repro generate`).")
    frames = frames.sort_values(["scene", "frame"], kind="stable")
    samples: list[dict] = []
    for _, scene_frames in frames.groupby("scene", sort=True):
        samples += _scene_samples(scene_frames.reset_index(drop=True), gt_column)
    return pd.DataFrame(samples, columns=list(INDEX_COLUMNS))


def scene_conditions(frames: pd.DataFrame) -> dict[str, str]:
    """Scene -> condition; a scene must have one condition for the whole sequence."""
    per_scene = frames.groupby("scene")["condition"].unique()
    mixed = [s for s, c in per_scene.items() if len(c) != 1]
    if mixed:
        raise DataError(f"scenes {mixed[:3]} mix several conditions; each scene must have one condition. "
                        f"Regenerate the raw data (`dvc repro generate`).")
    return {str(s): str(c[0]) for s, c in per_scene.items()}


def build_index(frames: pd.DataFrame, fractions: Mapping[str, float], *, seed: int, min_speed_mps: float,
                gt_column: str) -> dict[str, pd.DataFrame]:
    """Frames table -> {"train", "val", "test"} sample tables (INDEX_COLUMNS; possibly empty).

    Args:
        frames: one row per frame with FRAME_COLUMNS (docs/contracts.md, `frames.csv`).
        fractions: split -> share of scenes.
        seed: scene-assignment seed.
        min_speed_mps: md4all static-frame threshold, applied to train only.
        gt_column: frames column that becomes `depth_gt` (see GT_COLUMN).
    """
    samples = build_samples(frames, gt_column)
    assignment = assign_scenes(scene_conditions(frames), fractions, seed)
    split_of = samples["scene"].map(assignment)
    index = {split: samples[split_of == split].reset_index(drop=True) for split in SPLITS}
    index["train"] = index["train"][index["train"]["speed_mps"] >= min_speed_mps].reset_index(drop=True)
    return index


def counts(index: Mapping[str, pd.DataFrame]) -> dict[str, dict[str, int]]:
    """{split: {condition: number of samples}} (conditions sorted; empty splits give {})."""
    return {split: {str(c): int(n) for c, n in sorted(df["condition"].value_counts().items())}
            for split, df in index.items()}


def counts_table(table: Mapping[str, Mapping[str, int]], totals: Mapping[str, int] | None = None) -> str:
    """Plain-text table: one row per split, one column per condition group, plus the split's total.

    Args:
        table: {split: {condition group: samples}}, e.g. `counts` or md4all's overlapping groups.
        totals: {split: distinct samples}; needed where the groups overlap (a night-rain sample counts in
            both night and rain). None sums the groups, right only for disjoint ones such as `counts`'s.

    Returns:
        The table, columns right-aligned.
    """
    conditions = sorted({c for row in table.values() for c in row})
    header = ["split", *conditions, "total"]
    rows = [[split, *(str(table[split].get(c, 0)) for c in conditions),
             str(sum(table[split].values()) if totals is None else totals[split])] for split in table]
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    return "\n".join("  ".join(cell.rjust(w) for cell, w in zip(r, widths)) for r in [header, *rows])
