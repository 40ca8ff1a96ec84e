"""A tiny RobotCar folder in md4all's precomputed layout (SDK models/extrinsics, splits, poses, `.pcd.bin`).

Hand-checkable geometry: fx = fy = 100, cx = 640, cy = 480; G_camera_image maps optical axes (x right,
y down, z forward) to the SDK camera axes (x forward, y right, z down); extrinsics are the identity, so the
vehicle frame is the SDK camera frame. The car drives along vehicle +x at `speed_mps`, frames 0.1 s apart.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image

FX, CX, CY = 100.0, 640.0, 480.0
G_CAMERA_IMAGE = np.array([[0, 0, 1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1.0]])
DT_US = 100_000
# SDK camera frame (x fwd, y right, z down) -> expected (v, u): depth in the 768x1280 crop.
HAND_POINTS = np.array([
    [10.0, 1.0, 0.5],     # u = 100*0.1+640 = 650, v = 100*0.05+480 = 485, z = 10
    [20.0, 2.0, 1.0],     # same pixel, farther: the z-buffer keeps 10
    [10.0, 1.06, 0.5],    # u = 650.6 -> rounded to 651
    [1.0, 0.0, 8.0],      # v = 1280 > 959: outside the image
    [1.0, 0.0, 3.0],      # v = 780: inside the 960-row image, removed by the 768-row crop
    [-5.0, 0.0, 0.0],     # behind the camera
], dtype=np.float32)
HAND_PIXELS = {(485, 650): 10.0, (485, 651): 10.0}
SCENES = ("2014-12-09-13-21-02", "2014-12-16-18-44-24")


def _pose(dx: float) -> list[list[float]]:
    T = np.eye(4)
    T[0, 3] = dx
    return T.tolist()


def write_fake_robotcar(root: Path, *, frames: int = 8, speed_mps: float = 5.0, filtered: tuple[int, ...] = (2,),
                        image_size: tuple[int, int] = (1280, 960)) -> dict[str, list[str]]:
    """Write the layout and return {scene: timestamps}; train = frames 1..4, val = 5, test = 6."""
    (root / "models").mkdir(parents=True)
    (root / "models" / "stereo_wide_left.txt").write_text(
        f"{FX} {FX} {CX} {CY}\n" + "\n".join(" ".join(str(v) for v in r) for r in G_CAMERA_IMAGE) + "\n")
    (root / "extrinsics").mkdir()
    (root / "extrinsics" / "stereo.txt").write_text("0 0 0 0 0 0\n")
    (root / "splits").mkdir()
    stamps: dict[str, list[str]] = {}
    drop = []
    for s_i, scene in enumerate(SCENES):
        ts = [str(1418130000000000 + s_i * 10**12 + k * DT_US) for k in range(frames)]
        stamps[scene] = ts
        img_dir = root / scene / "stereo" / "left"
        img_dir.mkdir(parents=True)
        for t in ts:
            Image.new("RGB", image_size, (80, 80, 80)).save(img_dir / f"{t}.png")
        (root / scene / "stereo.timestamps").write_text("".join(f"{t} 1\n" for t in ts))
        triple = lambda k: f"{ts[k - 1]} {ts[k]} {ts[k + 1]}\n"  # noqa: E731
        (root / "splits" / f"{scene}_train_stride_1.txt").write_text("".join(triple(k) for k in range(1, 5)))
        (root / "splits" / f"{scene}_val_stride_1.txt").write_text(triple(5))
        (root / "splits" / f"{scene}_test.txt").write_text(f"{ts[6]} \n")
        step = speed_mps * DT_US * 1e-6
        poses = [{"timestamp": int(ts[k]), "prev": int(ts[k - 1]), "next": int(ts[k]),
                  "pose_to_prev": _pose(-step), "pose_to_next": _pose(step)} for k in range(1, 6)]
        (root / scene / "poses_synchronized.json").write_text(json.dumps(poses))
        pcd = root / scene / "lms_front_synchronized" / "vo" / "time_margin=+-4.0e+06"
        pcd.mkdir(parents=True)
        for k in (5, 6):
            np.ascontiguousarray(HAND_POINTS.T).tofile(pcd / f"{ts[k]}.pcd.bin")
        drop += [ts[k] for k in filtered]
    (root / "filter").mkdir()
    (root / "filter" / "filter_train_samples.txt").write_text("".join(f"{t}\n" for t in drop))
    return stamps
