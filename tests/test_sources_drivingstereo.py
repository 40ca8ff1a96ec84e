"""DrivingStereo weather adapter on a fake folder, and the shared real-source helpers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from fakes.drivingstereo_fake import write_fake_drivingstereo
from syn2real.config import SplitFractions, SplitParams
from syn2real.data.sources import drivingstereo as ds
from syn2real.data.sources import real_common as rc
from syn2real.errors import DataError, UserError

SPLIT = SplitParams(seed=0, min_speed_mps=0.5,
                    fractions={"drivingstereo": SplitFractions(train=0.0, val=0.0, test=1.0)})


@pytest.mark.parametrize("with_lists", [True, False])
def test_test_only_rows_with_gt(tmp_path, with_lists):
    names = write_fake_drivingstereo(tmp_path, per_weather=2, with_lists=with_lists)
    index = ds.build_index(tmp_path, SPLIT, "drivingstereo", tmp_path / "unused")
    assert len(index["train"]) == len(index["val"]) == 0 and list(index["train"].columns) == list(rc.REAL_COLUMNS)
    test = index["test"]
    assert list(test["condition"]) == ["rain", "rain", "fog", "fog"]
    assert list(test["image"]) == [f"{w}/left-image-full-size/{n}" for w in ("rainy", "foggy") for n in names[w]]
    assert (test["image_prev"] == test["image"]).all() and (test["T_prev"] == rc.IDENTITY).all()
    assert (test["fx"] == 2000.0).all() and (test["cy"] == 400.0).all()
    depth = rc.read_depth_png(tmp_path / test.iloc[1]["depth_gt"])  # second rainy frame: 20 m, top row invalid
    assert depth[0].max() == 0 and np.all(depth[1:] == 20.0)
    assert rc.condition_counts(index)["test"] == {"rain": 2, "fog": 2}


def test_missing_depth_and_calibration_are_named(tmp_path):
    names = write_fake_drivingstereo(tmp_path, per_weather=1)
    missing = tmp_path / "foggy" / "depth-map-full-size" / names["foggy"][0]
    missing.unlink()
    with pytest.raises(DataError, match=names["foggy"][0]):
        ds.build_index(tmp_path, SPLIT, "drivingstereo", tmp_path)
    for calib in (tmp_path / "full-image-calib").iterdir():
        calib.unlink()
    with pytest.raises(DataError, match="full-image-calib"):
        ds.build_index(tmp_path, SPLIT, "drivingstereo", tmp_path)
    with pytest.raises(UserError, match="nuscenes"):
        ds.build_index(tmp_path, SPLIT, "nuscenes", tmp_path)


def test_depth_png_round_trip_and_out_of_range(tmp_path):
    depth = np.array([[0.0, 1.0 / 256, 12.3456], [80.0, 300.0, np.nan]])
    rc.write_depth_png(tmp_path / "d.png", depth)
    back = rc.read_depth_png(tmp_path / "d.png")
    np.testing.assert_allclose(back[0], [0.0, 1.0 / 256, round(12.3456 * 256) / 256], atol=1e-6)
    assert back[1].tolist() == [80.0, 0.0, 0.0]  # beyond 256 m and NaN become invalid, never clipped


def test_eval_groups_reproduce_paper_arithmetic():
    # nuScenes val: 4449 day-clear, 968 day-rain, 482 night-clear, 120 night-rain (6019 keyframes).
    fine = ["day-clear"] * 4449 + ["day-rain"] * 968 + ["night-clear"] * 482 + ["night-rain"] * 120
    counts = rc.eval_group_counts(pd.DataFrame({"condition_fine": fine}))
    assert counts == {"day": 4449, "rain": 1088, "night": 602}
    assert rc.eval_groups("night-rain") == ("night", "rain")
