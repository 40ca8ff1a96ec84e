"""nuScenes adapter through the official devkit (`pip install -e '.[nuscenes]'`), following md4all.

- Version folder: md4all's layout `<root>/trainval/v1.0-trainval/` (or `<root>/mini/v1.0-mini/`) or the plain
  devkit layout `<root>/v1.0-trainval/`; an optional `<root>/test/v1.0-test/` adds the test split.
- Scene -> split from `nuscenes.utils.splits.create_splits_scenes()` (official lists); for v1.0-mini md4all's
  rule: scene-table indices 1 and 9 are val, the rest train.
- Scene -> condition from the lower-cased description: "night" -> night-*, "rain" -> *-rain (pure substring
  test, as md4all; the published counts come from it). v1.0-test descriptions carry no weather, so md4all's
  hard-coded CAM_FRONT filename ranges label it (`TEST_WEATHER_RANGES`).
- CAM_FRONT keyframes are the samples; context frames are the adjacent camera sweeps (`sample_data`
  prev/next, ~12 Hz), not the neighbouring 2 Hz keyframes.
- Train keeps md4all's static filter: both sweeps must exist and the mean ego speed to them must reach
  `split.min_speed_mps`. Val/test keep every keyframe (a missing sweep is replaced by the centre frame with
  an identity pose, so every keyframe is evaluated exactly once).
- Intrinsics are the per-log calibration of each sample. md4all uses the first CAM_FRONT calibration for every
  scene (a quirk); the per-sample one is the correct K and the one its GT projection uses.
- GT (val/test): the LIDAR_TOP keyframe sweep projected with `NuScenesExplorer.map_pointcloud_to_image`
  (min_dist 1 m), pixels int-truncated, last write wins (md4all `generate_image_from_points`), kept at the
  image resolution (900x1600) and written to `<gt_dir>/<camera file>.png`.
- Split time checks what the index refers to: every CAM_FRONT keyframe and sweep image of a kept row exists,
  every GT keyframe's `.pcd.bin` holds whole 20-byte point records, and its projection has at least one
  point; a failure names the file and says to restore it from the nuScenes download.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from syn2real.config import SplitParams
from syn2real.data.index import SPLITS, format_matrix
from syn2real.data.sources import real_common as rc
from syn2real.errors import DataError, UserError

LOG = logging.getLogger(__name__)
TABLES = ("attribute", "calibrated_sensor", "category", "ego_pose", "instance", "log", "map", "sample",
          "sample_annotation", "sample_data", "scene", "sensor", "visibility")
CAMERA, LIDAR = "CAM_FRONT", "LIDAR_TOP"
MIN_DIST = 1.0
MINI_VAL_INDICES = (1, 9)
# md4all modify_weather_descriptions_of_nuscenes_scenes(): inclusive ranges of the first sample's CAM_FRONT
# file name (lexicographic compare) in v1.0-test; everything else is day-clear.
TEST_WEATHER_RANGES = (
    ("day-rain", "n008-2018-09-18-14-18-33-0400__CAM_FRONT__1537294719112404",
     "n008-2018-09-18-14-18-33-0400__CAM_FRONT__1537295445612404"),
    ("night-clear", "n015-2018-11-14-19-21-41+0800__CAM_FRONT__1542194502662460",
     "n015-2018-11-14-19-52-02+0800__CAM_FRONT__1542196694912460"),
)


def _devkit() -> Any:
    try:
        from nuscenes import nuscenes as devkit
    except ImportError as err:
        raise UserError("the nuScenes source needs the official devkit: `pip install -e '.[nuscenes]'` "
                        "(nuscenes-devkit==1.2.0).") from err
    return devkit


def find_versions(root: Path) -> dict[str, tuple[Path, str]]:
    """{'trainval' | 'mini' | 'test': (dataroot, version)} for the version folders present under `root`."""
    found: dict[str, tuple[Path, str]] = {}
    for v in ("trainval", "mini", "test"):
        for dataroot in (root / v, root):
            if (dataroot / f"v1.0-{v}").is_dir():
                found[v] = (dataroot, f"v1.0-{v}")
                break
    if "trainval" in found and "mini" in found:
        del found["mini"]  # mini scenes are a subset of trainval: indexing both would duplicate them
    if not set(found) - {"test"}:
        raise DataError(f"no nuScenes version folder under '{root}': expected '{root}/trainval/v1.0-trainval/' "
                        f"(md4all layout), '{root}/v1.0-trainval/' or '{root}/mini/v1.0-mini/'. Set "
                        f"`data.roots.nuscenes` to the folder that holds it.")
    return found


def load_nuscenes(dataroot: Path, version: str) -> Any:
    """Open a version with the devkit after checking that its 13 tables and map masks exist."""
    for table in TABLES:
        rc.require(dataroot / version / f"{table}.json", "nuScenes table",
                   "unpack the nuScenes metadata (v1.0-*-meta) into the version folder.")
    devkit = _devkit()
    try:
        return devkit.NuScenes(version=version, dataroot=str(dataroot), verbose=False)
    except (AssertionError, KeyError, ValueError) as err:
        raise DataError(f"the devkit could not load nuScenes '{dataroot / version}' ({err!r}); check that the "
                        f"tables are complete and every map PNG named in map.json exists.") from err


def fine_condition(description: str) -> str:
    """md4all get_scenes_weather_info(): scene description -> day-clear | day-rain | night-clear | night-rain."""
    d = description.lower()
    return ("night" if "night" in d else "day") + ("-rain" if "rain" in d else "-clear")


def test_condition(first_camera_file: str) -> str:
    """md4all's v1.0-test label from the scene's first CAM_FRONT file name."""
    name = Path(first_camera_file).name
    for label, lo, hi in TEST_WEATHER_RANGES:
        if lo <= name <= hi:
            return label
    return "day-clear"


def scene_splits(nusc: Any, kind: str) -> dict[str, str]:
    """Scene name -> split ('train' | 'val' | 'test') for one loaded version."""
    names = [s["name"] for s in nusc.scene]
    if kind == "test":
        return {n: "test" for n in names}
    if kind == "mini":
        return {n: ("val" if i in MINI_VAL_INDICES else "train") for i, n in enumerate(names)}
    from nuscenes.utils.splits import create_splits_scenes

    official = create_splits_scenes()
    lookup = {n: split for split in ("train", "val") for n in official[split]}
    return {n: lookup[n] for n in names if n in lookup}


def _matrix(record: dict) -> np.ndarray:
    from nuscenes.utils.geometry_utils import transform_matrix
    from pyquaternion import Quaternion

    return transform_matrix(record["translation"], Quaternion(record["rotation"]))


def camera_to_global(nusc: Any, sd: dict) -> np.ndarray:
    """(4, 4) camera-to-global pose of one camera sample_data (ego pose at its time @ calibration)."""
    ego = nusc.get("ego_pose", sd["ego_pose_token"])
    calib = nusc.get("calibrated_sensor", sd["calibrated_sensor_token"])
    return _matrix(ego) @ _matrix(calib)


def relative_pose(nusc: Any, centre: dict, other: dict) -> np.ndarray:
    """md4all get_pose(): (4, 4) transform of points from the centre camera to the other camera."""
    return np.linalg.inv(camera_to_global(nusc, other)) @ camera_to_global(nusc, centre)


def context(nusc: Any, centre: dict, step: int) -> dict | None:
    """The adjacent camera sweep (step -1 = prev, +1 = next) or None at the end of the chain."""
    token = centre["prev" if step < 0 else "next"]
    return nusc.get("sample_data", token) if token else None


def points_to_depth_map(points: np.ndarray, depths: np.ndarray, height: int, width: int) -> np.ndarray:
    """md4all generate_image_from_points(): sparse (H, W) float32 map, int-truncated pixels, last write wins.

    Args:
        points: (>=2, N) pixel coordinates (u, v) of the projected points.
        depths: (N,) camera-frame z in metres.
    """
    u, v = points[0].astype(np.int32), points[1].astype(np.int32)
    depth_map = np.zeros((height, width), dtype=np.float32)
    depth_map[v, u] = depths  # numpy fancy assignment keeps the last of duplicate indices
    return depth_map


POINT_RECORD_BYTES = 5 * 4  # LIDAR_TOP .pcd.bin: x, y, z, intensity, ring index as float32


def _restore(nusc: Any) -> str:
    return rc.restore_fix("nuscenes", nusc.dataroot)


def check_lidar_file(nusc: Any, lidar: dict) -> Path:
    """The keyframe's `.pcd.bin`, checked: it exists and holds whole 20-byte point records.

    The devkit reads the file with `np.fromfile(...).reshape(-1, 5)`, which silently drops a cut-off tail
    (a file cut to 1003 bytes gives 50 of its points) and turns an empty file into an empty cloud.
    """
    path = rc.require_real(Path(nusc.dataroot) / lidar["filename"], "nuScenes LIDAR_TOP file", "nuscenes",
                           nusc.dataroot)
    rc.check_record_file(path, POINT_RECORD_BYTES, "nuScenes LIDAR_TOP file", _restore(nusc))
    return path


def lidar_depth(nusc: Any, sample: dict) -> np.ndarray:
    """Projected LIDAR_TOP keyframe sweep of a sample in its CAM_FRONT image: float32 (H, W) metres."""
    cam = nusc.get("sample_data", sample["data"][CAMERA])
    lidar = nusc.get("sample_data", sample["data"][LIDAR])
    rc.require_real(Path(nusc.dataroot) / cam["filename"], "nuScenes CAM_FRONT file", "nuscenes", nusc.dataroot)
    path = check_lidar_file(nusc, lidar)
    points, depths, image = nusc.explorer.map_pointcloud_to_image(lidar["token"], cam["token"],
                                                                  min_dist=MIN_DIST)
    width, height = image.size
    depth_map = points_to_depth_map(points, depths, height, width)
    if not depth_map.any():
        raise DataError(f"nuScenes keyframe {sample['token']} (CAM_FRONT '{Path(nusc.dataroot) / cam['filename']}') "
                        f"projects no LIDAR_TOP point of '{path}' into its image (none lies in the image at "
                        f">= {MIN_DIST:g} m), so it would be evaluated on an empty ground-truth map; the point "
                        f"cloud (or the calibration tables) is damaged: {_restore(nusc)}.")
    return depth_map


def _speeds(centre: dict, others: list[tuple[dict, np.ndarray]]) -> float:
    speeds = [np.linalg.norm(T[:3, 3]) / max(abs(o["timestamp"] - centre["timestamp"]) * 1e-6, 1e-9)
              for o, T in others]
    return float(np.mean(speeds)) if speeds else 0.0


def sample_row(nusc: Any, sample: dict, frame: int, scene: str, fine: str, prefix: str) -> dict:
    """Index row of one CAM_FRONT keyframe (depth_gt empty; has_prev/has_next in the row for filtering)."""
    cam = nusc.get("sample_data", sample["data"][CAMERA])
    K = np.asarray(nusc.get("calibrated_sensor", cam["calibrated_sensor_token"])["camera_intrinsic"])
    prev, nxt = context(nusc, cam, -1), context(nusc, cam, +1)
    poses = {k: (o, relative_pose(nusc, cam, o)) for k, o in (("prev", prev), ("next", nxt)) if o}
    path = {k: prefix + (poses[k][0] if k in poses else cam)["filename"] for k in ("prev", "next")}
    return {
        "scene": scene, "frame": frame, "condition": rc.FINE_TO_CONDITION[fine], "condition_fine": fine,
        "image": prefix + cam["filename"], "image_prev": path["prev"], "image_next": path["next"],
        "depth_gt": "", "fx": float(K[0, 0]), "fy": float(K[1, 1]), "cx": float(K[0, 2]), "cy": float(K[1, 2]),
        "height": int(cam["height"]), "width": int(cam["width"]),
        "T_prev": format_matrix(poses["prev"][1]) if "prev" in poses else rc.IDENTITY,
        "T_next": format_matrix(poses["next"][1]) if "next" in poses else rc.IDENTITY,
        "speed_mps": _speeds(cam, list(poses.values())), "_complete": len(poses) == 2,
        "_sample": sample["token"], "_files": {"keyframe": cam, **{k: o for k, (o, _) in poses.items()}},
    }


def check_images(nusc: Any, row: dict) -> None:
    """Every CAM_FRONT sample/sweep image an index row refers to exists (checked when the row is kept), so a
    missing sweep fails here, naming the file, and not later in training or evaluation."""
    for role, sd in row["_files"].items():
        what = "CAM_FRONT keyframe image" if role == "keyframe" else f"CAM_FRONT {role} sweep"
        path = Path(nusc.dataroot) / sd["filename"]
        if not path.is_file():
            raise DataError(f"nuScenes {what} '{path}' (of keyframe {row['_sample']}, scene "
                            f"{row['scene']}) does not exist; {_restore(nusc)}. See docs/datasets.md for the "
                            f"folder layout.")


def scene_samples(nusc: Any, scene: dict) -> list[dict]:
    """The scene's samples in time order (following sample.next from first_sample_token)."""
    samples, token = [], scene["first_sample_token"]
    while token:
        sample = nusc.get("sample", token)
        samples.append(sample)
        token = sample["next"]
    return samples


def _index_version(nusc: Any, kind: str, prefix: str, split_params: SplitParams,
                   gt_dir: Path) -> dict[str, list[dict]]:
    rows: dict[str, list[dict]] = {s: [] for s in SPLITS}
    splits = scene_splits(nusc, kind)
    for scene in nusc.scene:
        split = splits.get(scene["name"])
        if split is None:
            continue
        samples = scene_samples(nusc, scene)
        if kind == "test":
            fine = test_condition(nusc.get("sample_data", samples[0]["data"][CAMERA])["filename"])
        else:
            fine = fine_condition(scene["description"])
        for frame, sample in enumerate(samples):
            row = sample_row(nusc, sample, frame, scene["name"], fine, prefix)
            if split == "train":
                if row["_complete"] and row["speed_mps"] >= split_params.min_speed_mps:
                    check_images(nusc, row)
                    rows[split].append(row)
                continue
            check_images(nusc, row)
            target, row["depth_gt"] = rc.gt_entry(gt_dir, Path(row["image"]).with_suffix(".png"))
            rc.write_depth_png(target, lidar_depth(nusc, sample))
            rows[split].append(row)
    return rows


def build_index(root: Path, split_params: SplitParams, dataset: str, gt_dir: Path) -> dict[str, pd.DataFrame]:
    """nuScenes -> {"train", "val", "test"} index tables (docs/contracts.md columns + condition_fine).

    Args:
        root: dataset root (`data.roots.nuscenes`); index paths are relative to it.
        split_params: `split` section; only `min_speed_mps` is used (the scene split is the official one,
            so `split.fractions` does not apply to real data).
        dataset: must be "nuscenes".
        gt_dir: folder for the projected LiDAR GT PNGs (`<index folder>/gt`); `depth_gt` = "gt/<relative>".
    """
    rc.check_dataset(dataset, "nuscenes")
    root = Path(root)
    rows: dict[str, list[dict]] = {s: [] for s in SPLITS}
    for kind, (dataroot, version) in find_versions(root).items():
        nusc = load_nuscenes(dataroot, version)
        prefix = "" if dataroot == root else dataroot.relative_to(root).as_posix() + "/"
        for split, split_rows in _index_version(nusc, kind, prefix, split_params, Path(gt_dir)).items():
            rows[split] += split_rows
    index = {split: rc.to_frame(r) for split, r in rows.items()}
    LOG.info("nuScenes samples per md4all condition group: %s", rc.condition_counts(index))
    return index
