"""The whole DAG on real-dataset folders (tiny fakes in the exact on-disk formats), run by DVC.

As a user with the data runs it, in a temporary git copy of the repo: `syn2real params use params/tiny.yaml
params/tiny_real.yaml --set data.roots.nuscenes=<root> --set data.roots.drivingstereo=<root>`, `dvc repro
split@nuscenes`, md4all-layout translations written into the nuScenes root (as md4all users have them), then
`dvc repro`: generate (SOURCE.json only) -> split -> pair (external) -> train_day -> train_sa -> prior ->
figures -> train_ra -> evaluate (nuScenes val, DrivingStereo zero-shot) -> baselines -> tables. RobotCar and
a Manydepth folder without our `model.json` (128 bins, like the authors' nuScenes release) are evaluated
with the DAG's day model.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

pytest.importorskip("nuscenes")

from conftest import copy_repo  # noqa: E402
from fakes.drivingstereo_fake import write_fake_drivingstereo  # noqa: E402
from fakes.nuscenes_fake import FakeScene, write_fake_nuscenes  # noqa: E402
from fakes.robotcar_fake import write_fake_robotcar  # noqa: E402
from syn2real import cli  # noqa: E402
from syn2real.augment import external_path  # noqa: E402
from syn2real.config import load_params  # noqa: E402

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
ENV = {**os.environ, "DVC_NO_ANALYTICS": "1", "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}",
       "SYN2REAL_NO_STAGE_LOG": "1"}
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


def shell(cmd: list[str], cwd: Path) -> str:
    done = subprocess.run(cmd, cwd=cwd, env=ENV, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, f"{' '.join(cmd)} failed:\n{done.stdout[-4000:]}\n{done.stderr[-4000:]}"
    return done.stdout + done.stderr


def use_profile(repo: Path, *sets: str) -> Path:
    """The documented switch: `syn2real params use params/tiny.yaml params/tiny_real.yaml --set ...`."""
    args = ["params/tiny.yaml", "params/tiny_real.yaml"]
    shell(["syn2real", "params", "use", *args, *(a for s in sets for a in ("--set", s))], repo)
    return repo / "params.yaml"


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
def nuscenes_dag(module_tmp):
    """`dvc repro` of the whole tiny DAG over fake nuScenes and DrivingStereo roots; tests inspect it."""
    ws = module_tmp.mktemp("real_dag")
    root, ds_root = ws / "nuscenes", ws / "drivingstereo"
    write_fake_nuscenes(root, SCENES)
    write_fake_drivingstereo(ds_root, size=(800, 1762))  # the real full size, as the index declares
    (ws / "repo").mkdir()
    repo = copy_repo(ws / "repo")
    use_profile(repo, f"data.roots.nuscenes={root}", f"data.roots.drivingstereo={ds_root}")
    shell(["git", "commit", "-qam", "real-data profile"], repo)
    shell(["dvc", "repro", "split@nuscenes"], repo)
    translated = write_translations(root, repo / "data" / "index" / "nuscenes" / "train.csv")
    log = shell(["dvc", "repro"], repo)
    return repo, root, translated, log


def test_every_stage_ran_on_the_real_folders(nuscenes_dag):
    repo, _, _, log = nuscenes_dag
    assert "up to date" in shell(["dvc", "status"], repo)
    for stage in ("pair@nuscenes", "train_day@nuscenes", "train_sa@nuscenes-sa-cv",
                  "prior@nuscenes", "figures@nuscenes", "train_ra@nuscenes-ra-full", "baselines@nuscenes",
                  "evaluate@drivingstereo-nuscenes-ra-full-single", "tables"):
        assert f"Running stage '{stage}'" in log  # generate/split@nuscenes ran before the translations
    for run_name in ("day", "sa-cv", "ra-full"):
        summary = json.loads((repo / "models" / "nuscenes" / run_name / "train.json").read_text())
        assert summary["steps"] >= 1 and np.isfinite(summary["final"]["loss"])
    prior = pd.read_csv(next((repo / "data" / "prior" / "nuscenes").glob("*.tsv")), sep="\t")
    assert prior.iloc[:, 1].sum() == pytest.approx(1.0, abs=1e-3)
    table1 = (repo / "reports" / "tables" / "table1.md").read_text()
    assert "real datasets of data.roots" in table1 and "embedded procedural world" not in table1
    assert len(list((repo / "reports" / "tables").glob("table*.*"))) == 15
    assert (repo / "reports" / "tables" / "significance.md").is_file()
    for fig in ("figures/nuscenes/synthetic_vs_real.png", "figures/nuscenes/consistency_maps.png",
                "figures/qualitative.png", "figures/nuscenes/depth_distributions.png"):
        assert cv2.imread(str(repo / "reports" / fig)) is not None, fig
    ds = json.loads((repo / "reports/metrics/drivingstereo/nuscenes-ra-full-single.json").read_text())
    assert {g: ds[g]["count"] for g in ("rain", "fog")} == {"rain": 2, "fog": 2}


def test_generate_writes_only_source_json(nuscenes_dag):
    repo, root, _, _ = nuscenes_dag
    raw = repo / "data" / "raw" / "nuscenes"
    assert [p.name for p in raw.iterdir()] == ["SOURCE.json"]
    assert json.loads((raw / "SOURCE.json").read_text()) == {"source": "real", "root": str(root)}


def test_world_figure_is_a_placeholder_on_real_data(nuscenes_dag):
    repo, _, _, _ = nuscenes_dag
    img = cv2.imread(str(repo / "reports" / "figures" / "world_samples.png"))
    assert img is not None and img.shape[2] == 3  # the DAG output exists, although there is no world to draw


def test_split_keeps_fine_labels_and_md4all_counts(nuscenes_dag):
    repo, root, _, _ = nuscenes_dag
    index = repo / "data" / "index" / "nuscenes"
    meta = json.loads((index / "meta.json").read_text())
    assert meta["source"] == "real" and meta["root"] == str(root)
    # 3 keyframes per scene; val: day-clear 1 scene, day-rain 1, night-clear 1, night-rain 1 (in both groups).
    assert meta["counts"]["val"] == {"day": 3, "night": 6, "rain": 6}
    assert meta["counts"]["train"] == {"day": 3, "night": 3, "rain": 3}
    val = pd.read_csv(index / "val.csv", dtype=str, keep_default_na=False)
    assert list(val.columns[-1:]) == ["condition_fine"]
    assert set(val["condition_fine"]) == {"day-clear", "day-rain", "night-clear", "night-rain"}
    for rel in val["depth_gt"]:  # GT written atomically inside the index folder, relative to it
        assert rel.startswith("gt/") and (index / rel).is_file()


def test_pair_external_reads_md4all_translations(nuscenes_dag):
    repo, root, translated, _ = nuscenes_dag
    paired = repo / "data" / "paired" / "nuscenes"
    manifest = pd.read_csv(paired / "manifest.csv")
    assert len(manifest) == 2 * translated and set(manifest["condition"]) == {"night", "rain"}
    params = load_params(repo / "params.yaml")
    for condition, grey in TRANSLATED.items():
        row = manifest[manifest["condition"] == condition].iloc[0]
        img = cv2.imread(str(paired / row["paired"]))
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
    repo, _, _, _ = nuscenes_dag
    summary = json.loads((repo / "models" / "nuscenes" / "day" / "train.json").read_text())
    assert summary["samples"] == 3 and summary["steps"] >= 1  # the 3 day-clear train keyframes only
    assert np.isfinite(summary["final"]["loss"]) and summary["final"]["velocity"] > 0  # poses reach the loss
    metrics_dir = repo / "reports" / "metrics" / "nuscenes"
    for name in ("nuscenes-day-multi", "nuscenes-ra-full-single"):
        metrics = json.loads((metrics_dir / f"{name}.json").read_text())
        assert {g: metrics[g]["count"] for g in ("day", "night", "rain")} == {"day": 3, "night": 6, "rain": 6}
        assert metrics["all"]["count"] == 12 and "clear" not in metrics
        per_image = pd.read_csv(metrics_dir / f"{name}.tsv", sep="\t")
        night = per_image[per_image["condition"].str.contains("night")]["abs_rel"].mean()
        assert metrics["night"]["abs_rel"] == pytest.approx(night, rel=1e-5)  # night-rain rows included
        assert np.isfinite(metrics["all"]["abs_rel"])


def test_robotcar_evaluates_the_nuscenes_model(nuscenes_dag, tmp_path):
    repo, _, _, _ = nuscenes_dag
    write_fake_robotcar(tmp_path / "robotcar")
    params = tmp_path / "params.yaml"
    params.write_text((REPO / "params.yaml").read_text())
    run("params", "use", str(REPO / "params" / "tiny.yaml"), str(REPO / "params" / "tiny_real.yaml"),
        "--set", f"data.roots.robotcar={tmp_path / 'robotcar'}", "--params", str(params))
    raw, index, out = tmp_path / "raw", tmp_path / "index", tmp_path / "robotcar.json"
    run("generate", "--dataset", "robotcar", "--out", str(raw), "--params", str(params))
    run("split", "--dataset", "robotcar", "--raw", str(raw), "--out", str(index), "--params", str(params))
    run("evaluate", "--test", "robotcar", "--split", "test", "--weights", str(repo / "models" / "nuscenes" / "day"),
        "--frames", "single", "--index", str(index), "--out", str(out), "--params", str(params))
    metrics = json.loads(out.read_text())
    assert {g: metrics[g]["count"] for g in ("day", "night")} == {"day": 1, "night": 1}
    assert np.isfinite(metrics["all"]["abs_rel"])
    samples = np.load(tmp_path / "robotcar.samples.npz")
    assert samples["gt"].shape[1:] == (768, 1280)  # GT kept at the crop, the prediction upsampled to it


def test_evaluate_foreign_folder_without_sidecar_128_bins(nuscenes_dag, tmp_path):
    """The authors' nuScenes release has 128 bins and no model.json: bins come from reduce_conv."""
    import dataclasses

    from syn2real.models import build_model, load_weights_folder, save_weights_folder

    repo, _, _, _ = nuscenes_dag
    params = load_params(repo / "params.yaml")
    assert params["model"].num_depth_bins != 128  # the params alone would build the wrong encoder
    foreign = tmp_path / "released"
    model = build_model(dataclasses.replace(params["model"], num_depth_bins=128), 64, 96, with_mono=False)
    save_weights_folder(model, foreign, 64, 96)
    (foreign / "model.json").unlink()
    assert load_weights_folder(foreign, params["model"]).encoder.num_depth_bins == 128
    out = tmp_path / "released-multi.json"
    run("evaluate", "--test", "nuscenes", "--split", "val", "--weights", str(foreign), "--frames", "multi",
        "--index", str(repo / "data" / "index" / "nuscenes"), "--out", str(out),
        "--params", str(repo / "params.yaml"))
    metrics = json.loads(out.read_text())
    assert metrics["all"]["count"] == 12 and np.isfinite(metrics["all"]["rmse"])
