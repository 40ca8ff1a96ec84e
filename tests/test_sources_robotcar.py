"""RobotCar adapter on a fake md4all-precomputed folder."""

from __future__ import annotations

import cv2
import numpy as np
import pandas as pd
import pytest

from fakes.robotcar_fake import DT_US, FX, HAND_PIXELS, SCENES, write_fake_robotcar
from syn2real.config import SplitFractions, SplitParams
from syn2real.data.dataset import DepthDataset
from syn2real.data.index import parse_matrix
from syn2real.data.sources import real_common as rc
from syn2real.data.sources import robotcar as rcar
from syn2real.errors import DataError

SPLIT = SplitParams(seed=0, min_speed_mps=0.5,
                    fractions={"robotcar": SplitFractions(train=0.75, val=0.0, test=0.25)})


@pytest.fixture(scope="module")
def built(module_tmp):
    tmp = module_tmp.mktemp("rc")
    stamps = write_fake_robotcar(tmp / "robotcar", image_size=(64, 48))
    return rcar.build_index(tmp / "robotcar", SPLIT, "robotcar", tmp / "index" / "gt"), tmp / "index", stamps


def test_splits_filter_and_conditions(built):
    index, _, stamps = built
    assert {k: len(v) for k, v in index.items()} == {"train": 6, "val": 2, "test": 2}  # 4 - 1 filtered per scene
    assert stamps[SCENES[0]][2] not in set(index["train"]["frame"].astype(str))
    assert index["val"].groupby("scene")["condition"].first().to_dict() == {SCENES[0]: "day", SCENES[1]: "night"}
    assert rc.condition_counts(index)["test"] == {"day": 1, "night": 1}


def test_intrinsics_at_crop_size(built):
    row = built[0]["train"].iloc[0]
    # The index describes the 1280x768 top crop; resizing to 320 rows then scales fy by 320/768 (md4all: /960).
    assert (row["height"], row["width"]) == (768, 1280)
    assert (row["fx"], row["fy"], row["cx"], row["cy"]) == (FX, FX, 640.0, 480.0)


def test_pose_in_camera_axes_and_speed(built):
    row = built[0]["train"].iloc[0]
    step = 5.0 * DT_US * 1e-6
    expected_prev, expected_next = np.eye(4), np.eye(4)
    expected_prev[2, 3], expected_next[2, 3] = step, -step  # driving forward = optical +z
    np.testing.assert_allclose(parse_matrix(row["T_prev"]), expected_prev, atol=1e-12)
    np.testing.assert_allclose(parse_matrix(row["T_next"]), expected_next, atol=1e-12)
    assert row["speed_mps"] == pytest.approx(5.0)
    assert row["image_prev"].endswith(f"{int(row['frame']) - DT_US}.png")


def test_projection_of_hand_placed_points(built):
    index, index_dir, _ = built
    for split in ("val", "test"):
        gt = rc.read_depth_png(index_dir / index[split].iloc[0]["depth_gt"])
        assert gt.shape == (768, 1280)
        found = {(int(v), int(u)): float(gt[v, u]) for v, u in np.argwhere(gt > 0)}
        assert found == pytest.approx(HAND_PIXELS, abs=0.5 / 256)


def test_test_rows_take_context_from_timestamps(built):
    index, _, stamps = built
    row = index["test"].iloc[0]
    assert row["image_prev"].endswith(f"{stamps[SCENES[0]][5]}.png")
    assert row["image_next"].endswith(f"{stamps[SCENES[0]][7]}.png")


def test_euler_matches_independent_rotation():
    # yaw of 90 degrees turns x into y; roll of 90 degrees turns y into z.
    np.testing.assert_allclose(rcar.euler_se3([0, 0, 0, 0, 0, np.pi / 2])[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(rcar.euler_se3([1, 2, 3, np.pi / 2, 0, 0])[:3] @ [0, 1, 0, 1], [1, 2, 4], atol=1e-12)


def test_missing_files_are_named(tmp_path):
    root = tmp_path / "robotcar"
    stamps = write_fake_robotcar(root, image_size=(8, 6))
    cloud = root / SCENES[1] / rcar.PCD_DIR / f"{stamps[SCENES[1]][5]}.pcd.bin"
    cloud.unlink()
    with pytest.raises(DataError, match=cloud.name):
        rcar.build_index(root, SPLIT, "robotcar", tmp_path / "gt")
    (root / "models" / "stereo_wide_left.txt").unlink()
    with pytest.raises(DataError, match="stereo_wide_left.txt"):
        rcar.build_index(root, SPLIT, "robotcar", tmp_path / "gt")


def test_dataset_crops_the_bonnet_before_resizing(tmp_path):
    """A 1280x960 frame with an index row of 1280x768: the Dataset keeps the top-left crop, then resizes."""
    img = np.full((960, 1280, 3), 100, np.uint8)
    img[768:] = 250  # the bonnet rows: must not reach the network input
    img[:384, :640] = 0  # top-left quadrant of the crop: exactly the top-left quadrant after resizing
    cv2.imwrite(str(tmp_path / "f.png"), img)
    row = {"scene": "s", "frame": 0, "condition": "day", "image": "f.png", "image_prev": "f.png",
           "image_next": "f.png", "depth_gt": "", "fx": FX, "fy": FX, "cx": 640.0, "cy": 384.0, "height": 768,
           "width": 1280, "T_prev": rc.IDENTITY, "T_next": rc.IDENTITY, "speed_mps": 0.0}
    ds = DepthDataset(pd.DataFrame([row]), tmp_path, height=64, width=96, num_scales=1, frame_ids=(0,),
                      train=False)
    color = ds[0][("color", 0, 0)] * 255
    assert float(color[:, :32, :48].max()) == 0.0 and float((color[:, 32:, :] - 100).abs().max()) < 0.5
    assert float(ds[0][("K", 0)][1, 1]) == pytest.approx(FX * 64 / 768)  # fy scaled by the crop height
    small = row | {"height": 1000}
    with pytest.raises(DataError, match="f.png"):
        DepthDataset(pd.DataFrame([small]), tmp_path, height=64, width=96, num_scales=1, frame_ids=(0,),
                     train=False)[0]
