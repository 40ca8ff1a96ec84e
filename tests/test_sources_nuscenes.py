"""nuScenes adapter on a fake nuScenes folder loaded through the real devkit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("nuscenes")

from fakes.nuscenes_fake import DT_US, HAND_PIXELS, FakeScene, write_fake_nuscenes  # noqa: E402
from syn2real.config import SplitFractions, SplitParams  # noqa: E402
from syn2real.data.index import parse_matrix  # noqa: E402
from syn2real.data.sources import nuscenes as ns  # noqa: E402
from syn2real.data.sources import real_common as rc  # noqa: E402
from syn2real.errors import DataError  # noqa: E402

SPLIT = SplitParams(seed=0, min_speed_mps=0.5,
                    fractions={"nuscenes": SplitFractions(train=0.75, val=0.25, test=0.0)})
SCENES = [
    FakeScene("scene-0001", "Day, peds crossing"),                  # official train
    FakeScene("scene-0002", "Waiting at light, rain", speed_mps=0.0),  # train, static -> dropped
    FakeScene("scene-0004", "Night, wet road, rain"),               # train, night-rain
    FakeScene("scene-0003", "Night, parking lot", lead_sweep=False),  # official val, first keyframe lacks prev
    FakeScene("scene-0012", "Rain, trucks"),                       # val, day-rain
    FakeScene("scene-0013", "Sunny, intersection"),                # val, day-clear
]


def _build(tmp: Path, **kwargs) -> tuple[dict, Path]:
    write_fake_nuscenes(tmp / "nuscenes", SCENES, **kwargs)
    index = ns.build_index(tmp / "nuscenes", SPLIT, "nuscenes", tmp / "index" / "gt")
    return index, tmp / "index"


@pytest.fixture(scope="module")
def built(module_tmp):
    return _build(module_tmp.mktemp("ns"))


def test_split_counts_and_static_filter(built):
    index, _ = built
    assert {k: len(v) for k, v in index.items()} == {"train": 6, "val": 9, "test": 0}
    assert sorted(set(index["train"]["scene"])) == ["scene-0001", "scene-0004"]  # scene-0002 never moves
    assert sorted(set(index["val"]["scene"])) == ["scene-0003", "scene-0012", "scene-0013"]
    np.testing.assert_allclose(index["train"]["speed_mps"], 6.0, rtol=1e-6)
    assert (index["train"]["depth_gt"] == "").all() and (index["val"]["depth_gt"].str.startswith("gt/")).all()


def test_condition_grouping(built):
    index, _ = built
    assert ns.fine_condition("Night, RAIN, peds") == "night-rain"
    assert ns.fine_condition("Rainy afternoon") == "day-rain"  # pure substring rule, as md4all
    assert ns.fine_condition("Nightclub area") == "night-clear"
    fine = index["val"].groupby("scene")["condition_fine"].first().to_dict()
    assert fine == {"scene-0003": "night-clear", "scene-0012": "day-rain", "scene-0013": "day-clear"}
    coarse = index["train"].groupby("scene")["condition"].first().to_dict()
    assert coarse == {"scene-0001": "day", "scene-0004": "night"}  # night-rain counts as night for training
    # md4all groups overlap: night-rain is in night and rain; day means day-clear.
    assert rc.condition_counts(index) == {"train": {"day": 3, "night": 3, "rain": 3},
                                          "val": {"day": 3, "night": 3, "rain": 3}, "test": {}}


def test_context_frames_are_adjacent_sweeps(built):
    index, _ = built
    row = index["train"].iloc[0]
    t = lambda path: int(Path(path).stem.split("__")[-1])  # noqa: E731
    assert "sweeps/CAM_FRONT/" in row["image_prev"] and "sweeps/CAM_FRONT/" in row["image_next"]
    assert t(row["image"]) - t(row["image_prev"]) == DT_US and t(row["image_next"]) - t(row["image"]) == DT_US
    # The ego moves 6 m/s along the camera's optical axis: the next camera sees centre points 0.5 m closer.
    step = 6.0 * DT_US * 1e-6
    expected_next, expected_prev = np.eye(4), np.eye(4)
    expected_next[2, 3], expected_prev[2, 3] = -step, step
    np.testing.assert_allclose(parse_matrix(row["T_next"]), expected_next, atol=1e-9)
    np.testing.assert_allclose(parse_matrix(row["T_prev"]), expected_prev, atol=1e-9)


def test_keyframe_without_prev_sweep_uses_itself_in_val(built):
    index, _ = built
    first = index["val"][index["val"]["scene"] == "scene-0003"].iloc[0]
    assert first["image_prev"] == first["image"] and first["T_prev"] == rc.IDENTITY
    assert "sweeps/" in first["image_next"]


def test_lidar_projection_of_hand_placed_points(built):
    index, index_dir = built
    row = index["val"].iloc[0]
    gt = rc.read_depth_png(index_dir / row["depth_gt"])
    assert gt.shape == (36, 64) and (row["height"], row["width"]) == (36, 64)
    found = {(int(v), int(u)): float(gt[v, u]) for v, u in np.argwhere(gt > 0)}
    assert found.keys() == HAND_PIXELS.keys()
    for pixel, depth in HAND_PIXELS.items():
        assert found[pixel] == pytest.approx(depth, abs=0.5 / 256)


def test_lidar_is_compensated_for_ego_motion(tmp_path):
    index, index_dir = _build(tmp_path, lidar_ahead_m=0.5)
    gt = rc.read_depth_png(index_dir / index["val"].iloc[0]["depth_gt"])
    assert gt[18, 32] == pytest.approx(19.5, abs=0.5 / 256)  # on the optical axis: only the depth moves


def test_missing_table_and_file_are_named(tmp_path):
    root = tmp_path / "nuscenes"
    dataroot = write_fake_nuscenes(root, SCENES[:1] + SCENES[3:4])
    lidar = sorted((dataroot / "samples" / "LIDAR_TOP").glob("n000-fake-1__*"))[0]  # the val scene's sweep
    lidar.unlink()
    with pytest.raises(DataError, match=lidar.name):
        ns.build_index(root, SPLIT, "nuscenes", tmp_path / "gt")
    (dataroot / "v1.0-trainval" / "sample_data.json").unlink()
    with pytest.raises(DataError, match="sample_data.json"):
        ns.build_index(root, SPLIT, "nuscenes", tmp_path / "gt")
    with pytest.raises(DataError, match="v1.0-trainval"):
        ns.build_index(tmp_path / "empty", SPLIT, "nuscenes", tmp_path / "gt")
