"""Damaged real data through the real commands (issue 18): a fake nuScenes folder in the devkit's format, and
the RobotCar / DrivingStereo fakes, broken the way a cut-off download or copy breaks them.

Each case ends with exit 1 (or a DataError from the adapter) and a message that names the file and says how to
restore it from the dataset's download: `dvc repro generate` does nothing for real data.
"""

from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path

import cv2
import numpy as np
import pytest
from PIL import Image

from fakes.drivingstereo_fake import write_fake_drivingstereo
from fakes.nuscenes_fake import FakeScene, write_fake_nuscenes
from fakes.robotcar_fake import SCENES as RC_SCENES
from fakes.robotcar_fake import write_fake_robotcar
from syn2real.cli import main
from syn2real.config import SplitFractions, SplitParams, load_params
from syn2real.data.sources import drivingstereo as dstereo
from syn2real.data.sources import robotcar as rcar
from syn2real.errors import DataError
from test_bad_input import assert_no_metrics, assert_nothing_left, error_of, write_params

# The nuScenes cases go through the official devkit (`pip install -e '.[nuscenes]'`); the others do not.
devkit = pytest.mark.skipif(importlib.util.find_spec("nuscenes") is None, reason="needs nuscenes-devkit")

SCENES = [
    FakeScene("scene-0001", "Day, peds crossing"),                    # official train
    FakeScene("scene-0003", "Night, parking lot", lead_sweep=False),  # official val
    FakeScene("scene-0013", "Sunny, intersection"),                   # official val
]
VAL_LOG = "n000-fake-2"    # scene-0013's log: its keyframes get projected GT
TRAIN_LOG = "n000-fake-0"  # scene-0001's log: train rows with prev/next sweeps
RESTORE = "restore it from the nuScenes download"


@dataclasses.dataclass(frozen=True)
class Real:
    root: Path       # data.roots.nuscenes
    dataroot: Path   # the devkit's dataroot (md4all layout: <root>/trainval)
    params: Path
    raw: Path        # the generate output (SOURCE.json pointing at root)
    index: Path      # where split writes


def make_real(tmp: Path) -> Real:
    root = tmp / "nuscenes"
    dataroot = write_fake_nuscenes(root, SCENES)
    params = write_params(tmp / "params.yaml", "data.source=real", f"data.roots.nuscenes={root}")
    raw = tmp / "raw" / "nuscenes"
    assert main(["generate", "--dataset", "nuscenes", "--out", str(raw), "--params", str(params)]) == 0
    return Real(root, dataroot, params, raw, tmp / "index" / "nuscenes")


def split_argv(real: Real) -> list[str]:
    return ["split", "--dataset", "nuscenes", "--raw", str(real.raw), "--out", str(real.index),
            "--params", str(real.params)]


def split_error(real: Real, capsys) -> str:
    """`syn2real split` must fail with one paragraph that points at the download, and write no index."""
    msg = error_of(split_argv(real), capsys)
    assert RESTORE in msg and f"'{real.dataroot}'" in msg, msg
    assert "dvc repro generate" not in msg and "generate@" not in msg, msg
    assert_nothing_left(real.index)
    return msg


def first(folder: Path, log: str) -> Path:
    return sorted(folder.glob(f"{log}__*"))[0]


@pytest.fixture
def real(tmp_path) -> Real:
    return make_real(tmp_path)


@devkit
def test_the_intact_fake_splits(real, capsys):
    assert main(split_argv(real)) == 0
    assert (real.index / "val.csv").is_file() and any((real.index / "gt").rglob("*.png"))


@devkit
@pytest.mark.parametrize("size", [110, 0])
def test_cut_off_or_empty_lidar_file(real, capsys, size):
    lidar = first(real.dataroot / "samples" / "LIDAR_TOP", VAL_LOG)
    assert lidar.stat().st_size == 6 * 20  # six points of 5 float32
    lidar.write_bytes(lidar.read_bytes()[:size])
    msg = split_error(real, capsys)
    state = "is empty (0 bytes)" if size == 0 else "is 110 bytes, not a multiple of the 20-byte point record"
    assert f"nuScenes LIDAR_TOP file '{lidar}' {state}" in msg


@devkit
def test_keyframe_that_projects_no_lidar_point(real, capsys):
    lidar = first(real.dataroot / "samples" / "LIDAR_TOP", VAL_LOG)
    behind = np.array([[-5.0, 0.0, -0.3, 0.0, 0.0], [-9.0, 1.0, -0.3, 0.0, 0.0]], np.float32)
    behind.tofile(lidar)  # a valid file whose points all lie behind the camera
    msg = split_error(real, capsys)
    camera = first(real.dataroot / "samples" / "CAM_FRONT", VAL_LOG)
    assert "nuScenes keyframe sample-2-0" in msg and f"CAM_FRONT '{camera}'" in msg
    assert f"projects no LIDAR_TOP point of '{lidar}'" in msg


@devkit
@pytest.mark.parametrize("what", ["prev sweep", "keyframe image"])
def test_missing_camera_image_fails_at_split(real, capsys, what):
    if what == "prev sweep":  # the lead sweep before scene-0001's first (train) keyframe
        victim = first(real.dataroot / "sweeps" / "CAM_FRONT", TRAIN_LOG)
    else:  # a val keyframe
        victim = first(real.dataroot / "samples" / "CAM_FRONT", VAL_LOG)
    victim.unlink()
    msg = split_error(real, capsys)
    assert f"nuScenes CAM_FRONT {what} '{victim}'" in msg and "does not exist" in msg


def _noise_jpeg(path: Path, size: tuple[int, int]) -> None:
    """A JPEG with real scan data, so one cut to a third still decodes (partly grey) with OpenCV."""
    Image.fromarray(np.random.default_rng(0).integers(0, 255, (*size[::-1], 3), dtype=np.uint8)).save(path, quality=95)


@devkit
def test_truncated_jpeg_is_named_at_evaluation(real, tmp_path, capsys):
    from syn2real.models import build_model
    from syn2real.models.checkpoint import save_weights_folder

    victim = first(real.dataroot / "samples" / "CAM_FRONT", VAL_LOG)
    _noise_jpeg(victim, (64, 36))
    assert main(split_argv(real)) == 0
    p = load_params(real.params)
    weights = tmp_path / "weights"
    save_weights_folder(build_model(p["model"], p["data"].height, p["data"].width, with_mono=True), weights,
                        p["data"].height, p["data"].width)
    victim.write_bytes(victim.read_bytes()[: victim.stat().st_size // 3])
    assert cv2.imread(str(victim)) is not None  # what evaluated silently: OpenCV decodes the cut-off JPEG
    out = tmp_path / "metrics" / "m.json"
    msg = error_of(["evaluate", "--test", "nuscenes", "--split", "val", "--weights", str(weights), "--frames",
                    "single", "--out", str(out), "--index", str(real.index), "--params", str(real.params)], capsys)
    assert f"cannot read image '{victim}': the JPEG file is truncated" in msg
    assert "without its end-of-image marker FFD9" in msg and RESTORE in msg and "dvc repro" not in msg
    assert_no_metrics(out)


def test_truncation_check_has_no_false_alarms(tmp_path):
    """Complete files pass, also with padding or data after the end marker; cut ones are caught."""
    from syn2real.data.frames import read_depth, read_rgb, truncation

    img = np.random.default_rng(1).integers(0, 255, (40, 60, 3), dtype=np.uint8)
    depth = np.random.default_rng(1).integers(1, 60000, (40, 60)).astype(np.uint16)
    cv2.imwrite(str(tmp_path / "a.jpg"), img)
    cv2.imwrite(str(tmp_path / "a.png"), img)
    cv2.imwrite(str(tmp_path / "d.png"), depth)
    for name in ("a.jpg", "a.png", "d.png"):
        data = (tmp_path / name).read_bytes()
        assert truncation(tmp_path / name) is None
        for suffix, extra in (("pad", b"\0" * 100), ("more", b"an appended video " * 20)):
            (tmp_path / f"{suffix}_{name}").write_bytes(data + extra)
            assert truncation(tmp_path / f"{suffix}_{name}") is None
        (tmp_path / f"cut_{name}").write_bytes(data[: len(data) // 3])
        assert "truncated" in truncation(tmp_path / f"cut_{name}")
    with pytest.raises(DataError, match="the JPEG file is truncated"):
        read_rgb(tmp_path / "cut_a.jpg")
    with pytest.raises(DataError, match="cut_d.png"):
        read_depth(tmp_path / "cut_d.png")
    assert read_rgb(tmp_path / "more_a.jpg").shape == (40, 60, 3)


# ---------------------------------------------------------------------------------------------------------
# RobotCar (md4all's precomputed layout) and DrivingStereo


RC_SPLIT = SplitParams(seed=0, min_speed_mps=0.5,
                       fractions={"robotcar": SplitFractions(train=0.75, val=0.0, test=0.25)})
DS_SPLIT = SplitParams(seed=0, min_speed_mps=0.5,
                       fractions={"drivingstereo": SplitFractions(train=0.0, val=0.0, test=1.0)})


@pytest.mark.parametrize("damage", ["empty", "cut", "behind"])
def test_robotcar_damaged_cloud(tmp_path, damage):
    root = tmp_path / "robotcar"
    stamps = write_fake_robotcar(root, image_size=(64, 48))
    ts = stamps[RC_SCENES[0]][5]  # the val frame
    cloud = root / RC_SCENES[0] / rcar.PCD_DIR / f"{ts}.pcd.bin"
    if damage == "empty":
        cloud.write_bytes(b"")
    elif damage == "cut":
        cloud.write_bytes(cloud.read_bytes()[:50])
    else:
        np.ascontiguousarray(np.array([[-5.0, 0.0, 0.0], [-8.0, 1.0, 0.0]], np.float32).T).tofile(cloud)
    expected = {"empty": f"'{cloud}' is empty (0 bytes)",
                "cut": f"'{cloud}' is 50 bytes, not a multiple of the 12-byte point record",
                "behind": f"RobotCar frame {ts} of '{root / RC_SCENES[0]}' projects no point"}[damage]
    with pytest.raises(DataError) as err:
        rcar.build_index(root, RC_SPLIT, "robotcar", tmp_path / "gt")
    assert expected in str(err.value) and "restore it from the RobotCar download" in str(err.value)


def test_robotcar_missing_context_image(tmp_path):
    root = tmp_path / "robotcar"
    stamps = write_fake_robotcar(root, image_size=(64, 48))
    victim = root / RC_SCENES[1] / "stereo" / "left" / f"{stamps[RC_SCENES[1]][0]}.png"  # prev of train frame 1
    victim.unlink()
    with pytest.raises(DataError) as err:
        rcar.build_index(root, RC_SPLIT, "robotcar", tmp_path / "gt")
    assert f"RobotCar image '{victim}' does not exist" in str(err.value)
    assert "restore it from the RobotCar download" in str(err.value)


def test_drivingstereo_missing_image(tmp_path):
    names = write_fake_drivingstereo(tmp_path, per_weather=1)
    victim = tmp_path / "rainy" / "left-image-full-size" / names["rainy"][0]
    victim.unlink()
    with pytest.raises(DataError) as err:
        dstereo.build_index(tmp_path, DS_SPLIT, "drivingstereo", tmp_path)
    assert f"DrivingStereo image '{victim}' does not exist" in str(err.value)
    assert "restore it from the DrivingStereo download" in str(err.value)


def test_real_image_damaged_after_split_names_the_download(tmp_path):
    """Read-time messages for real data (training, evaluation) point at the download, per dataset."""
    from syn2real.data.frames import read_rgb

    stamps = write_fake_robotcar(tmp_path / "robotcar", image_size=(64, 48))
    victim = tmp_path / "robotcar" / RC_SCENES[0] / "stereo" / "left" / f"{stamps[RC_SCENES[0]][3]}.png"
    victim.write_bytes(b"not a png")
    with pytest.raises(DataError, match="restore it from the RobotCar download"):
        read_rgb(victim)
    names = write_fake_drivingstereo(tmp_path / "ds", per_weather=1)
    victim = tmp_path / "ds" / "foggy" / "left-image-full-size" / names["foggy"][0]
    victim.write_bytes(victim.read_bytes()[:-20])
    with pytest.raises(DataError, match="restore it from the DrivingStereo download"):
        read_rgb(victim)
