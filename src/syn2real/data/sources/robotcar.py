"""Oxford RobotCar adapter for md4all's precomputed layout (docs/datasets.md).

md4all runs the RobotCar SDK once (`precompute_rgb_images.py`, `precompute_depth_gt.py`,
`precompute_pose_gt.py`) and reads only the results. The SDK is not on PyPI, so the two pieces of it needed
to read those results are re-implemented here and cited: `CameraModel` intrinsics/projection
(`python/camera_model.py`) and `build_se3_transform` (`python/transform.py`).

- Traversals: 2014-12-09-13-21-02 (day-clear) and 2014-12-16-18-44-24 (night-clear); camera stereo/left.
- Splits from `<root>/splits/<scene>_{train,val}_stride_1.txt` (`prev cur next` timestamps) and
  `<scene>_test.txt` (first token); train drops `<root>/filter/filter_train_samples.txt` (md4all's static and
  over-exposure filter) when that file exists. Test rows take their context from `<scene>/stereo.timestamps`.
- Images are 1280x960; the network sees the top-left 1280x768 crop (the bottom rows show the bonnet), so the
  index gives height=768, width=1280 and the Dataset crops the top-left (height, width) before resizing to
  544x320. Resizing must scale fy/cy by 320/768: md4all scales them by 320/960 (its ORIGINAL_SIZE, i.e. the
  uncropped height), which makes fy and cy 0.8x too small; we fix that by giving K at the crop size.
- GT (val/test): the precomputed accumulated LMS-front cloud (`.pcd.bin`, float32 3xN in the SDK's camera
  frame) projected as `CameraModel.project`, pixels rounded, nearest depth per pixel (md4all, RNW issue #2),
  cropped to 768x1280. The 50 m evaluation cap is `evaluate.caps.robotcar`, not baked into the maps.
- Poses from `<scene>/poses_synchronized.json` (SDK VO poses of prev/next relative to the centre, vehicle
  frame), converted to the centre-camera -> context-camera transform of the index contract.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pandas as pd

from syn2real.config import SplitParams
from syn2real.data.index import SPLITS, format_matrix
from syn2real.data.sources import real_common as rc
from syn2real.errors import DataError

LOG = logging.getLogger(__name__)
SCENES = {"2014-12-09-13-21-02": "day-clear", "2014-12-16-18-44-24": "night-clear"}
CAMERA = "stereo/left"
RAW_HW = (960, 1280)
CROP_HW = (768, 1280)
PCD_DIR = "lms_front_synchronized/vo/time_margin=+-4.0e+06"
SPLIT_FILES = {"train": "{scene}_train_stride_1.txt", "val": "{scene}_val_stride_1.txt", "test": "{scene}_test.txt"}


def euler_se3(xyzrpy: list[float]) -> np.ndarray:
    """SDK build_se3_transform: (4, 4) from x, y, z, roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll)."""
    x, y, z, r, p, w = xyzrpy
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(w), -np.sin(w), 0], [np.sin(w), np.cos(w), 0], [0, 0, 1]])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rz @ ry @ rx, (x, y, z)
    return T


def _floats(path: Path, what: str) -> list[list[float]]:
    rc.require(path, what, "copy the RobotCar SDK's models/ and extrinsics/ folders into the root.")
    try:
        return [[float(v) for v in line.split()] for line in path.read_text().splitlines() if line.strip()]
    except ValueError as err:
        raise DataError(f"{what} '{path}' holds non-numeric values ({err}).") from err


def read_camera_model(root: Path) -> tuple[np.ndarray, np.ndarray]:
    """SDK CameraModel for stereo/left: (K (3, 3), G_camera_image (4, 4)) from models/stereo_wide_left.txt."""
    path = root / "models" / "stereo_wide_left.txt"
    rows = _floats(path, "RobotCar camera model")
    if len(rows) != 5 or len(rows[0]) != 4 or any(len(r) != 4 for r in rows[1:]):
        raise DataError(f"RobotCar camera model '{path}' must hold 'fx fy cx cy' and a 4x4 G_camera_image.")
    fx, fy, cx, cy = rows[0]
    return np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]]), np.array(rows[1:])


def read_extrinsics(root: Path) -> np.ndarray:
    """G_camera_vehicle (4, 4) from extrinsics/stereo.txt (VO frame = vehicle frame, as md4all uses VO)."""
    path = root / "extrinsics" / "stereo.txt"
    rows = _floats(path, "RobotCar extrinsics")
    if not rows or len(rows[0]) != 6:
        raise DataError(f"RobotCar extrinsics '{path}' must start with 'x y z roll pitch yaw'.")
    return euler_se3(rows[0])


def project(xyz: np.ndarray, K: np.ndarray, G_camera_image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """SDK CameraModel.project with md4all's image_size (959, 1279): points in the SDK camera frame -> pixels.

    Args:
        xyz: (3, N) points in the SDK camera frame (the `.pcd.bin` content).
    Returns:
        uv (2, M) pixel coordinates and depth (M,) optical-axis depth of the points inside the image.
    """
    xyzw = np.linalg.solve(G_camera_image, np.vstack([xyz, np.ones((1, xyz.shape[1]))]))
    xyzw = xyzw[:, xyzw[2] >= 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = np.vstack([K[0, 0] * xyzw[0] / xyzw[2] + K[0, 2], K[1, 1] * xyzw[1] / xyzw[2] + K[1, 2]])
    h, w = RAW_HW[0] - 1, RAW_HW[1] - 1
    inside = (uv[0] >= 0.5) & (uv[0] <= w) & (uv[1] >= 0.5) & (uv[1] <= h)
    return uv[:, inside], xyzw[2, inside]


def zbuffer_depth_map(uv: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """md4all generate_image_from_points(): rounded pixels, nearest depth wins; cropped to CROP_HW."""
    u, v = np.round(uv).astype(np.int64)
    depth_map = np.full(RAW_HW, np.inf, dtype=np.float64)
    np.minimum.at(depth_map, (v, u), depth)
    depth_map[~np.isfinite(depth_map)] = 0.0
    return depth_map[: CROP_HW[0], : CROP_HW[1]].astype(np.float32)


POINT_RECORD_BYTES = 3 * 4  # precomputed cloud: float32 3xN (x, y, z rows), so whole 12-byte points


def _restore(root: Path) -> str:
    return rc.restore_fix("robotcar", root)


def lidar_depth(root: Path, scene: str, ts: str, K: np.ndarray, G_ci: np.ndarray) -> np.ndarray:
    """GT map of one val/test frame; an empty, cut-off or non-projecting cloud raises a DataError naming it."""
    path = rc.require(root / scene / PCD_DIR / f"{ts}.pcd.bin", "RobotCar precomputed LiDAR cloud",
                      "run md4all's data/robotcar/precompute_depth_gt.py for val and test.")
    rc.check_record_file(path, POINT_RECORD_BYTES, "RobotCar precomputed LiDAR cloud", _restore(root))
    flat = np.fromfile(path, dtype=np.float32)
    depth_map = zbuffer_depth_map(*project(flat.reshape(3, -1).astype(np.float64), K, G_ci))
    if not depth_map.any():
        raise DataError(f"RobotCar frame {ts} of '{root / scene}' projects no point of the precomputed cloud "
                        f"'{path}' into the {CROP_HW[1]}x{CROP_HW[0]} crop, so it would be evaluated on an empty "
                        f"ground-truth map; the cloud is damaged: {_restore(root)}.")
    return depth_map


def read_split(path: Path, split: str) -> list[tuple[str, str, str]]:
    """(prev, centre, next) timestamps per line; test lines hold the centre only (context filled later)."""
    rc.require(path, "RobotCar split file", "get md4all's split files (README, Google form) into splits/.")
    rows = []
    for line in path.read_text().splitlines():
        tokens = line.split()
        if not tokens:
            continue
        if split == "test":
            rows.append(("", tokens[0], ""))
        elif len(tokens) >= 3:
            rows.append((tokens[0], tokens[1], tokens[2]))
        else:
            raise DataError(f"RobotCar split file '{path}' line {line!r} must hold 'prev cur next' timestamps.")
    return rows


def read_poses(root: Path, scene: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """centre timestamp -> (pose_to_prev, pose_to_next), SDK VO poses (context relative to centre)."""
    path = root / scene / "poses_synchronized.json"
    if not path.exists():
        return {}
    try:
        records = json.loads(path.read_text())
        return {str(r["timestamp"]): (np.array(r["pose_to_prev"], float), np.array(r["pose_to_next"], float))
                for r in records}
    except (ValueError, KeyError, TypeError) as err:
        raise DataError(f"RobotCar poses '{path}' are not md4all's poses_synchronized.json ({err!r}).") from err


def camera_pose(pose_to_context: np.ndarray, vehicle_to_optical: np.ndarray) -> np.ndarray:
    """SDK pose of a context frame in the centre vehicle frame -> centre camera -> context camera (4, 4).

    The SDK pose maps context-vehicle coordinates into the centre-vehicle frame, so points go centre ->
    context through its inverse; conjugating with the vehicle -> optical-camera transform expresses it in
    camera axes (x right, y down, z forward), as the index contract wants.
    """
    return vehicle_to_optical @ np.linalg.inv(pose_to_context) @ np.linalg.inv(vehicle_to_optical)


def _neighbours(root: Path, scene: str) -> dict[str, tuple[str, str]]:
    path = rc.require(root / scene / "stereo.timestamps", "RobotCar timestamps file",
                      "it ships with every RobotCar traversal: restore it from the traversal's download.")
    stamps = [line.split()[0] for line in path.read_text().splitlines() if line.strip()]
    return {t: (stamps[max(i - 1, 0)], stamps[min(i + 1, len(stamps) - 1)]) for i, t in enumerate(stamps)}


class _Scene:
    """Per-traversal context shared by its rows: camera model, poses, test neighbours."""

    def __init__(self, root: Path, scene: str) -> None:
        self.root, self.scene, self.fine = root, scene, SCENES[scene]
        self.K, self.G_ci = read_camera_model(root)
        self.vehicle_to_optical = np.linalg.inv(self.G_ci) @ read_extrinsics(root)
        self.poses = read_poses(root, scene)

    def image(self, ts: str) -> str:
        rel = f"{self.scene}/{CAMERA}/{ts}.png"
        rc.require(self.root / rel, "RobotCar image", "restore it from the RobotCar download (the traversal's "
                   "stereo/left archive) and run md4all's precompute_rgb_images.py (demosaic + undistort in place) "
                   "on the traversal.")
        return rel

    def row(self, prev: str, ts: str, nxt: str) -> dict:
        known = ts in self.poses
        T = [camera_pose(P, self.vehicle_to_optical) for P in self.poses[ts]] if known else [np.eye(4)] * 2
        speeds = [np.linalg.norm(T_i[:3, 3]) / max(abs(int(ts) - int(o)) * 1e-6, 1e-9)
                  for T_i, o in zip(T, (prev, nxt)) if known and o != ts]
        return {
            "scene": self.scene, "frame": int(ts), "condition": rc.FINE_TO_CONDITION[self.fine],
            "condition_fine": self.fine, "image": self.image(ts), "image_prev": self.image(prev),
            "image_next": self.image(nxt), "depth_gt": "", "fx": self.K[0, 0], "fy": self.K[1, 1],
            "cx": self.K[0, 2], "cy": self.K[1, 2], "height": CROP_HW[0], "width": CROP_HW[1],
            "T_prev": format_matrix(T[0]), "T_next": format_matrix(T[1]),
            "speed_mps": float(np.mean(speeds)) if speeds else 0.0, "_pose": known,
        }


def _filter_list(root: Path) -> set[str]:
    path = root / "filter" / "filter_train_samples.txt"
    if not path.exists():
        LOG.warning("RobotCar: %s not found, training frames are not filtered (md4all drops static and "
                    "over-exposed frames with it).", path)
        return set()
    return {line.strip() for line in path.read_text().splitlines() if line.strip()}


def _split_rows(root: Path, sc: _Scene, split: str, dropped: set[str], gt_dir: Path) -> list[dict]:
    entries = read_split(root / "splits" / SPLIT_FILES[split].format(scene=sc.scene), split)
    neighbours = _neighbours(root, sc.scene) if split == "test" else {}
    rows = []
    for prev, ts, nxt in entries:
        if split == "train" and ts in dropped:
            continue
        if split == "test":
            prev, nxt = neighbours.get(ts, (ts, ts))
        elif split == "train" and ts not in sc.poses:  # the velocity loss needs it; eval does not
            raise DataError(f"RobotCar: no pose for {split} timestamp {ts} in '{root / sc.scene}/"
                            f"poses_synchronized.json'; get md4all's merged poses file (README, Google form).")
        row = sc.row(prev, ts, nxt)
        if split != "train":
            target, row["depth_gt"] = rc.gt_entry(gt_dir, f"{sc.scene}/{ts}.png")
            rc.write_depth_png(target, lidar_depth(root, sc.scene, ts, sc.K, sc.G_ci))
        rows.append(row)
    return rows


def build_index(root: Path, split_params: SplitParams, dataset: str, gt_dir: Path) -> dict[str, pd.DataFrame]:
    """RobotCar (md4all precomputed layout) -> {"train", "val", "test"} index tables.

    Args:
        root: dataset root (`data.roots.robotcar`); index paths are relative to it.
        split_params: `split` section; unused beyond validation (md4all's split files fix the split, and its
            filter file replaces the speed threshold).
        dataset: must be "robotcar".
        gt_dir: folder for the projected LiDAR GT PNGs (`<index folder>/gt`); `depth_gt` = "gt/<scene>/<ts>.png".
    """
    rc.check_dataset(dataset, "robotcar")
    root = Path(root)
    dropped = _filter_list(root)
    rows: dict[str, list[dict]] = {s: [] for s in SPLITS}
    for scene in SCENES:
        rc.require(root / scene, "RobotCar traversal folder", "download it from the RobotCar website.")
        sc = _Scene(root, scene)
        for split in SPLITS:
            rows[split] += _split_rows(root, sc, split, dropped, Path(gt_dir))
    index = {split: rc.to_frame(r) for split, r in rows.items()}
    LOG.info("RobotCar samples per condition group: %s", rc.condition_counts(index))
    return index
