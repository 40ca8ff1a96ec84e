"""A tiny nuScenes folder in the exact on-disk format (13 JSON tables, JPGs, `.pcd.bin`), for the real devkit.

Geometry is chosen so projections can be computed by hand: the ego drives along global +x without rotation,
CAM_FRONT sits 1 m ahead of and 1.5 m above the ego origin looking along +x (camera z = ego x, camera x =
-ego y, camera y = -ego z) with fx = fy = 50, cx = 32, cy = 18 on a 64x36 image, and LIDAR_TOP sits 1.8 m
above the ego origin, unrotated. The LiDAR keyframe is captured `lidar_ahead_m` further along the road than
the camera keyframe (same timestamp, its own ego pose), so ego-motion compensation shifts depths by that much.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
from PIL import Image

WIDTH, HEIGHT, F, CX, CY = 64, 36, 50.0, 32.0, 18.0
CAM_T, LIDAR_T = (1.0, 0.0, 1.5), (0.0, 0.0, 1.8)
CAM_Q = (0.5, -0.5, 0.5, -0.5)  # w, x, y, z of R_ego_cam = [[0,0,1],[-1,0,0],[0,-1,0]]
DT_US = 83_333  # ~12 Hz camera sweeps
STEP = 6        # sweeps per keyframe interval (2 Hz keyframes)
# (x, y, z) in the LiDAR frame; with lidar_ahead_m = 0 they land at (u, v, depth) in HAND_PIXELS.
HAND_POINTS = np.array([
    [10.0, 0.0, -0.3],    # straight ahead: (32, 18), z = 9
    [6.0, -1.0, -0.8],    # right and below: u = 50*1/5+32 = 42, v = 50*0.5/5+18 = 23, z = 5
    [1.5, 0.0, -0.3],     # 0.5 m in front of the camera: dropped (min_dist 1 m)
    [-5.0, 0.0, -0.3],    # behind the camera: dropped
    [11.0, 2.28, -0.3],   # u = 50*(-2.28)/10+32 = 20.6 -> truncated to 20, v = 18, z = 10
    [20.0, 0.0, -0.3],    # same pixel as the first point, written later: last write wins, z = 19
], dtype=np.float32)
HAND_PIXELS = {(18, 32): 19.0, (23, 42): 5.0, (18, 20): 10.0}  # (v, u) -> depth at lidar_ahead_m = 0


@dataclasses.dataclass
class FakeScene:
    name: str
    description: str
    keyframes: int = 3
    speed_mps: float = 6.0
    lead_sweep: bool = True   # a camera sweep before the first keyframe (else the first keyframe lacks prev)


def _tok(*parts: object) -> str:
    return "-".join(str(p) for p in parts)


def _write_tables(version_dir: Path, tables: dict[str, list]) -> None:
    version_dir.mkdir(parents=True, exist_ok=True)
    for name, records in tables.items():
        (version_dir / f"{name}.json").write_text(json.dumps(records))


def _camera_chain(scene: FakeScene, s_i: int, t0: int) -> list[dict]:
    """Camera frames of one scene: optional lead sweep, keyframes every STEP frames, one trailing sweep."""
    lead = 1 if scene.lead_sweep else 0
    n = lead + (scene.keyframes - 1) * STEP + 2
    frames = []
    for i in range(n):
        key = i >= lead and (i - lead) % STEP == 0 and (i - lead) // STEP < scene.keyframes
        frames.append({"i": i, "t": t0 + i * DT_US, "key": key, "x": scene.speed_mps * i * DT_US * 1e-6,
                       "token": _tok("cam", s_i, i)})
    return frames


def _scene_records(scene: FakeScene, s_i: int, log: str, t0: int, lidar_ahead_m: float) -> dict[str, list]:
    out: dict[str, list] = {"sample": [], "sample_data": [], "ego_pose": []}
    frames = _camera_chain(scene, s_i, t0)
    keys = [f for f in frames if f["key"]]
    sample_tokens = [_tok("sample", s_i, k) for k in range(len(keys))]
    for k, f in enumerate(keys):
        out["sample"].append({"token": sample_tokens[k], "timestamp": f["t"], "scene_token": _tok("scene", s_i),
                              "prev": sample_tokens[k - 1] if k else "",
                              "next": sample_tokens[k + 1] if k + 1 < len(keys) else ""})
    for j, f in enumerate(frames):
        sample_k = min(sum(1 for kf in keys if kf["t"] < f["t"]) if not f["key"] else keys.index(f),
                       len(keys) - 1)
        folder = "samples" if f["key"] else "sweeps"
        out["ego_pose"].append({"token": _tok("ego", f["token"]), "timestamp": f["t"],
                                "translation": [f["x"], 0.0, 0.0], "rotation": [1.0, 0.0, 0.0, 0.0]})
        out["sample_data"].append({
            "token": f["token"], "sample_token": sample_tokens[sample_k], "ego_pose_token": _tok("ego", f["token"]),
            "calibrated_sensor_token": "calib-cam", "timestamp": f["t"], "fileformat": "jpg",
            "is_key_frame": f["key"], "height": HEIGHT, "width": WIDTH,
            "filename": f"{folder}/CAM_FRONT/{log}__CAM_FRONT__{f['t']}.jpg",
            "prev": frames[j - 1]["token"] if j else "", "next": frames[j + 1]["token"] if j + 1 < len(frames) else ""})
    for k, f in enumerate(keys):
        token = _tok("lidar", s_i, k)
        out["ego_pose"].append({"token": _tok("ego", token), "timestamp": f["t"],
                                "translation": [f["x"] + lidar_ahead_m, 0.0, 0.0], "rotation": [1.0, 0, 0, 0]})
        out["sample_data"].append({
            "token": token, "sample_token": sample_tokens[k], "ego_pose_token": _tok("ego", token),
            "calibrated_sensor_token": "calib-lidar", "timestamp": f["t"], "fileformat": "pcd",
            "is_key_frame": True, "height": 0, "width": 0,
            "filename": f"samples/LIDAR_TOP/{log}__LIDAR_TOP__{f['t']}.pcd.bin",
            "prev": _tok("lidar", s_i, k - 1) if k else "",
            "next": _tok("lidar", s_i, k + 1) if k + 1 < len(keys) else ""})
    out["scene"] = [{"token": _tok("scene", s_i), "name": scene.name, "description": scene.description,
                     "log_token": _tok("log", s_i), "nbr_samples": len(keys),
                     "first_sample_token": sample_tokens[0], "last_sample_token": sample_tokens[-1]}]
    return out


def _write_blobs(dataroot: Path, sample_data: list[dict], points: np.ndarray) -> None:
    for sd in sample_data:
        path = dataroot / sd["filename"]
        path.parent.mkdir(parents=True, exist_ok=True)
        if sd["fileformat"] == "jpg":
            Image.new("RGB", (WIDTH, HEIGHT), (90, 110, 130)).save(path)
        else:
            cloud = np.concatenate([points, np.zeros((len(points), 2), np.float32)], axis=1)  # + intensity, ring
            cloud.astype(np.float32).tofile(path)


def write_fake_nuscenes(root: Path, scenes: list[FakeScene], *, version: str = "trainval",
                        lidar_ahead_m: float = 0.0, points: np.ndarray = HAND_POINTS) -> Path:
    """Write `<root>/<version>/{v1.0-<version>/*.json, samples/, sweeps/, maps/}` (md4all layout).

    Returns the devkit dataroot (`<root>/<version>`).
    """
    dataroot = root / version
    tables: dict[str, list] = {t: [] for t in ("attribute", "category", "instance", "sample_annotation",
                                               "visibility", "sample", "sample_data", "ego_pose", "scene")}
    tables["sensor"] = [{"token": "sensor-cam", "channel": "CAM_FRONT", "modality": "camera"},
                        {"token": "sensor-lidar", "channel": "LIDAR_TOP", "modality": "lidar"}]
    tables["calibrated_sensor"] = [
        {"token": "calib-cam", "sensor_token": "sensor-cam", "translation": list(CAM_T), "rotation": list(CAM_Q),
         "camera_intrinsic": [[F, 0.0, CX], [0.0, F, CY], [0.0, 0.0, 1.0]]},
        {"token": "calib-lidar", "sensor_token": "sensor-lidar", "translation": list(LIDAR_T),
         "rotation": [1.0, 0.0, 0.0, 0.0], "camera_intrinsic": []}]
    tables["log"] = [{"token": _tok("log", i), "logfile": f"n000-fake-{i}", "vehicle": "n000",
                      "date_captured": "2018-01-01", "location": "boston-seaport"} for i in range(len(scenes))]
    tables["map"] = [{"token": "map-0", "log_tokens": [log["token"] for log in tables["log"]],
                      "category": "semantic_prior", "filename": "maps/fake.png"}]
    for s_i, scene in enumerate(scenes):
        recs = _scene_records(scene, s_i, f"n000-fake-{s_i}", 1_500_000_000_000_000 + s_i * 10**9, lidar_ahead_m)
        for name, records in recs.items():
            tables[name] += records
    _write_tables(dataroot / f"v1.0-{version}", tables)
    (dataroot / "maps").mkdir(parents=True, exist_ok=True)
    Image.new("L", (4, 4), 255).save(dataroot / "maps" / "fake.png")
    _write_blobs(dataroot, tables["sample_data"], points)
    return dataroot
