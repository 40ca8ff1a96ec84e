"""The DAG on real-dataset folders (tiny fakes in the exact on-disk formats), in process.

With the params switch (`params use params/tiny.yaml params/tiny_real.yaml --set data.roots.<ds>=<root>`):
nuScenes generate (SOURCE.json only) -> split -> pair (external: md4all-layout translations) -> train_day
(1 epoch) -> evaluate single + multi; RobotCar and DrivingStereo split -> evaluate of that model; and a
Manydepth folder without our `model.json` (128 bins, like the authors' nuScenes release) evaluated as is.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

pytest.importorskip("nuscenes")

from fakes.drivingstereo_fake import write_fake_drivingstereo  # noqa: E402
from fakes.nuscenes_fake import FakeScene, write_fake_nuscenes  # noqa: E402
from fakes.robotcar_fake import write_fake_robotcar  # noqa: E402
from syn2real import cli  # noqa: E402
from syn2real.augment import external_path  # noqa: E402
from syn2real.config import load_params  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
SCENES = [
    FakeScene("scene-0001", "Day, peds crossing"),        # official train, day-clear
    FakeScene("scene-0004", "Night, wet road, rain"),     # train, night-rain
    FakeScene("scene-0003", "Night, parking lot"),        # val, night-clear
    FakeScene("scene-0012", "Rain, trucks"),              # val, day-rain
    FakeScene("scene-0013", "Sunny, intersection"),       # val, day-clear
    FakeScene("scene-0014", "Night, rain, intersection"),  # val, night-rain: in the night and the rain group
]
TRANSLATED = {"night": 20, "rain": 230}  # grey level of the fake md4all translations


def run(*argv: str) -> None:
    assert cli.main(list(argv)) == 0, f"syn2real {' '.join(argv)} failed"


def use_profile(ws: Path, *sets: str) -> Path:
    params = ws / "params.yaml"
    shutil.copy(REPO / "params.yaml", params)
    args = [str(REPO / "params" / "tiny.yaml"), str(REPO / "params" / "tiny_real.yaml")]
    run("params", "use", *args, *(a for s in sets for a in ("--set", s)), "--params", str(params))
    return params


def write_translations(root: Path, train_csv: Path) -> int:
    """md4all layout: <root>/trainval/translated/{night,rain}/<path below trainval/>, at md4all's 576x320."""
    train = pd.read_csv(train_csv, dtype=str, keep_default_na=False)
    day = train[train["condition"] == "day"]
    frames = sorted(set(day["image"]) | set(day["image_prev"]) | set(day["image_next"]))
    for rel in frames:
        for condition, grey in TRANSLATED.items():
            target = root / "trainval" / "translated" / condition / rel.split("/", 1)[1]
            target.parent.mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(target), np.full((320, 576, 3), grey, np.uint8))
    return len(frames)


@pytest.fixture(scope="module")
def nuscenes_dag(tmp_path_factory):
    """Run the nuScenes part of the DAG once; tests inspect its outputs."""
    ws = tmp_path_factory.mktemp("real_dag")
    root = ws / "nuscenes"
    write_fake_nuscenes(root, SCENES)
    params = str(use_profile(ws, f"data.roots.nuscenes={root}"))
    run("generate", "--dataset", "nuscenes", "--out", str(ws / "raw"), "--params", params)
    run("split", "--dataset", "nuscenes", "--raw", str(ws / "raw"), "--out", str(ws / "index"), "--params", params)
    translated = write_translations(root, ws / "index" / "train.csv")
    run("pair", "--dataset", "nuscenes", "--index", str(ws / "index"), "--out", str(ws / "paired"),
        "--params", params)
    run("train_day", "--dataset", "nuscenes", "--index", str(ws / "index"), "--out", str(ws / "day"),
        "--state-dir", str(ws / "state"), "--no-progress", "--params", params)
    for frames in ("single", "multi"):
        run("evaluate", "--test", "nuscenes", "--split", "val", "--weights", str(ws / "day"), "--frames", frames,
            "--index", str(ws / "index"), "--out", str(ws / "metrics" / f"day-{frames}.json"), "--params", params)
    return ws, root, translated


def test_generate_writes_only_source_json(nuscenes_dag):
    ws, root, _ = nuscenes_dag
    assert [p.name for p in (ws / "raw").iterdir()] == ["SOURCE.json"]
    assert json.loads((ws / "raw" / "SOURCE.json").read_text()) == {"source": "real", "root": str(root)}


def test_world_figure_is_a_placeholder_on_real_data(nuscenes_dag, tmp_path):
    ws, _, _ = nuscenes_dag
    out = tmp_path / "world_samples.png"
    run("world_figure", "--raw", str(ws / "raw"), "--out", str(out), "--params", str(ws / "params.yaml"))
    img = cv2.imread(str(out))
    assert img is not None and img.shape[2] == 3  # the DAG output exists, although there is no world to draw


def test_split_keeps_fine_labels_and_md4all_counts(nuscenes_dag):
    ws, root, _ = nuscenes_dag
    meta = json.loads((ws / "index" / "meta.json").read_text())
    assert meta["source"] == "real" and meta["root"] == str(root)
    # 3 keyframes per scene; val: day-clear 1 scene, day-rain 1, night-clear 1, night-rain 1 (in both groups).
    assert meta["counts"]["val"] == {"day": 3, "night": 6, "rain": 6}
    assert meta["counts"]["train"] == {"day": 3, "night": 3, "rain": 3}
    val = pd.read_csv(ws / "index" / "val.csv", dtype=str, keep_default_na=False)
    assert list(val.columns[-1:]) == ["condition_fine"]
    assert set(val["condition_fine"]) == {"day-clear", "day-rain", "night-clear", "night-rain"}
    for rel in val["depth_gt"]:  # GT written atomically inside the index folder, relative to it
        assert rel.startswith("gt/") and (ws / "index" / rel).is_file()


def test_pair_external_reads_md4all_translations(nuscenes_dag):
    ws, root, translated = nuscenes_dag
    manifest = pd.read_csv(ws / "paired" / "manifest.csv")
    assert len(manifest) == 2 * translated and set(manifest["condition"]) == {"night", "rain"}
    for condition, grey in TRANSLATED.items():
        row = manifest[manifest["condition"] == condition].iloc[0]
        img = cv2.imread(str(ws / "paired" / row["paired"]))
        params = load_params(ws / "params.yaml")
        assert img.shape == (params["data"].height, params["data"].width, 3)
        assert np.abs(img.astype(int) - grey).max() <= 1  # the translation itself, not a classical one
    assert manifest["image"].str.startswith("trainval/sweeps/").any()  # context sweeps are paired too


def test_external_path_md4all_layout(tmp_path):
    key = "trainval/samples/CAM_FRONT/n008__CAM_FRONT__1.jpg"
    assert external_path(tmp_path, "translated", "night", key) == \
        tmp_path / "trainval/translated/night/samples/CAM_FRONT/n008__CAM_FRONT__1.jpg"
    rc_key = "2014-12-09-13-21-02/stereo/left/1418130000000000.png"
    assert external_path(tmp_path, "translated", "night", rc_key) == tmp_path / "translated/night" / rc_key
    absolute = tmp_path / "elsewhere"  # md4all's LOAD.DAY_NIGHT_TRANSLATION_PATH minus the condition
    assert external_path(tmp_path, absolute, "rain", key) == absolute / "rain/samples/CAM_FRONT/n008__CAM_FRONT__1.jpg"


def test_train_day_and_evaluate_group_md4all_style(nuscenes_dag):
    ws, _, _ = nuscenes_dag
    summary = json.loads((ws / "day" / "train.json").read_text())
    assert summary["samples"] == 3 and summary["steps"] >= 1  # the 3 day-clear train keyframes only
    assert np.isfinite(summary["final"]["loss"]) and summary["final"]["velocity"] > 0  # poses reach the loss
    for frames in ("single", "multi"):
        metrics = json.loads((ws / "metrics" / f"day-{frames}.json").read_text())
        assert {g: metrics[g]["count"] for g in ("day", "night", "rain")} == {"day": 3, "night": 6, "rain": 6}
        assert metrics["all"]["count"] == 12 and "clear" not in metrics
        per_image = pd.read_csv(ws / "metrics" / f"day-{frames}.tsv", sep="\t")
        night = per_image[per_image["condition"].str.contains("night")]["abs_rel"].mean()
        assert metrics["night"]["abs_rel"] == pytest.approx(night, rel=1e-5)  # night-rain rows included
        assert np.isfinite(metrics["all"]["abs_rel"])


def test_robotcar_and_drivingstereo_evaluate_the_nuscenes_model(nuscenes_dag, tmp_path):
    ws, _, _ = nuscenes_dag
    write_fake_robotcar(tmp_path / "robotcar")
    write_fake_drivingstereo(tmp_path / "ds", size=(800, 1762))  # the real full size, as the index declares
    params = str(use_profile(tmp_path, f"data.roots.robotcar={tmp_path / 'robotcar'}",
                             f"data.roots.drivingstereo={tmp_path / 'ds'}"))
    expected = {"robotcar": ("test", {"day": 1, "night": 1}), "drivingstereo": ("test", {"rain": 2, "fog": 2})}
    for ds, (split, groups) in expected.items():
        run("generate", "--dataset", ds, "--out", str(tmp_path / "raw" / ds), "--params", params)
        run("split", "--dataset", ds, "--raw", str(tmp_path / "raw" / ds), "--out", str(tmp_path / "index" / ds),
            "--params", params)
        out = tmp_path / "metrics" / f"{ds}.json"
        run("evaluate", "--test", ds, "--split", split, "--weights", str(ws / "day"), "--frames", "single",
            "--index", str(tmp_path / "index" / ds), "--out", str(out), "--params", params)
        metrics = json.loads(out.read_text())
        assert {g: metrics[g]["count"] for g in groups} == groups
        assert np.isfinite(metrics["all"]["abs_rel"])
    samples = np.load(tmp_path / "metrics" / "robotcar.samples.npz")
    assert samples["gt"].shape[1:] == (768, 1280)  # GT kept at the crop, the prediction upsampled to it


def test_evaluate_foreign_folder_without_sidecar_128_bins(nuscenes_dag, tmp_path):
    """The authors' nuScenes release has 128 bins and no model.json: bins come from reduce_conv."""
    import dataclasses

    from syn2real.models import build_model, load_weights_folder, save_weights_folder

    ws, _, _ = nuscenes_dag
    params = load_params(ws / "params.yaml")
    assert params["model"].num_depth_bins != 128  # the params alone would build the wrong encoder
    foreign = tmp_path / "released"
    model = build_model(dataclasses.replace(params["model"], num_depth_bins=128), 64, 96, with_mono=False)
    save_weights_folder(model, foreign, 64, 96)
    (foreign / "model.json").unlink()
    assert load_weights_folder(foreign, params["model"]).encoder.num_depth_bins == 128
    out = tmp_path / "released-multi.json"
    run("evaluate", "--test", "nuscenes", "--split", "val", "--weights", str(foreign), "--frames", "multi",
        "--index", str(ws / "index"), "--out", str(out), "--params", str(ws / "params.yaml"))
    metrics = json.loads(out.read_text())
    assert metrics["all"]["count"] == 12 and np.isfinite(metrics["all"]["rmse"])
