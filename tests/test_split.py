"""Split stage: scene-level split, context frames, relative poses, static rule, CLI outputs and errors."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fakes.raw_fake import write_fake_raw
from syn2real.data import index as index_lib
from syn2real.errors import DataError
from syn2real.stages import split as split_stage

PARAMS = Path(__file__).resolve().parents[1] / "params.yaml"
FPS, SPEED = 10.0, 5.0
SCENES = {**{f"s-{i:02d}": "day" for i in range(8)}, **{f"n-{i:02d}": "night" for i in range(4)},
          "r-00": "rain"}


@pytest.fixture(scope="module")
def raw(module_tmp) -> Path:
    root = module_tmp.mktemp("raw") / "nuscenes"
    write_fake_raw(root, SCENES, frames=6, height=16, width=32, fps=FPS, speed_mps=SPEED,
                   stopped=[("s-00", 2), ("s-00", 3)])
    return root


def _frames(raw: Path) -> pd.DataFrame:
    return pd.read_csv(raw / "frames.csv", dtype={"scene": str})


def test_split_by_scene_is_disjoint_stratified_and_deterministic(raw):
    fractions = {"train": 0.75, "val": 0.25, "test": 0.0}
    kw = dict(seed=3, min_speed_mps=0.5, gt_column="lidar")
    index = index_lib.build_index(_frames(raw), fractions, **kw)
    scenes = {split: set(df["scene"]) for split, df in index.items()}
    assert not scenes["train"] & scenes["val"]
    assert index["test"].empty and list(index["test"].columns) == list(index_lib.INDEX_COLUMNS)
    assert scenes["train"] | scenes["val"] == set(SCENES)
    # Stratified: 8 day scenes -> 6/2, 4 night -> 3/1, the single rain scene goes to the larger share.
    val_conditions = sorted(SCENES[s] for s in scenes["val"])
    assert val_conditions == ["day", "day", "night"]
    again = index_lib.build_index(_frames(raw), fractions, **kw)
    for split in index:
        pd.testing.assert_frame_equal(index[split], again[split])


def test_context_frames_and_sequence_ends(raw):
    samples = index_lib.build_samples(_frames(raw), "depth")
    assert len(samples) == len(SCENES) * (6 - 2)
    assert set(samples["frame"]) == {1, 2, 3, 4}  # first and last frame are never centres
    row = samples[(samples["scene"] == "n-01") & (samples["frame"] == 3)].iloc[0]
    assert row["image_prev"].endswith("n-01/000002.png") and row["image_next"].endswith("n-01/000004.png")
    assert row["depth_gt"] == "depth/n-01/000003.png"


def test_forward_translation_pose_convention(raw):
    samples = index_lib.build_samples(_frames(raw), "lidar")
    row = samples[(samples["scene"] == "s-03") & (samples["frame"] == 2)].iloc[0]
    d = SPEED / FPS
    T_prev, T_next = index_lib.parse_matrix(row["T_prev"]), index_lib.parse_matrix(row["T_next"])
    # The centre camera is d ahead of the previous one: its origin lies at +d along the previous camera's z.
    expected_prev, expected_next = np.eye(4), np.eye(4)
    expected_prev[2, 3], expected_next[2, 3] = d, -d
    np.testing.assert_array_equal(T_prev, expected_prev)
    np.testing.assert_array_equal(T_next, expected_next)
    assert row["speed_mps"] == pytest.approx(SPEED)
    assert row["depth_gt"] == "lidar/s-03/000002.png"


def test_relative_pose_matches_points_in_both_frames():
    rng = np.random.default_rng(0)
    T_w = [np.eye(4), np.eye(4)]
    for T in T_w:
        angle = rng.uniform(-0.3, 0.3)
        T[:3, :3] = [[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]]
        T[:3, 3] = rng.normal(size=3)
    X_world = np.array([1.0, -2.0, 7.0, 1.0])
    X_prev, X_0 = np.linalg.solve(T_w[0], X_world), np.linalg.solve(T_w[1], X_world)
    np.testing.assert_allclose(index_lib.relative_pose(T_w[0], T_w[1]) @ X_0, X_prev, atol=1e-12)


def test_static_rule_drops_stopped_frame_in_train_only(raw):
    frames = _frames(raw)
    kw = dict(seed=0, min_speed_mps=0.5, gt_column="lidar")
    train = index_lib.build_index(frames, {"train": 1.0, "val": 0.0, "test": 0.0}, **kw)["train"]
    val = index_lib.build_index(frames, {"train": 0.0, "val": 1.0, "test": 0.0}, **kw)["val"]
    stopped = lambda df: set(df[df["scene"] == "s-00"]["frame"])  # noqa: E731
    # Frame 2: speeds 0 (1->2) and 0 (2->3) -> dropped; frames 1 and 3 average 2.5 m/s -> kept.
    assert stopped(train) == {1, 3, 4}
    assert stopped(val) == {1, 2, 3, 4}
    assert len(val) == len(SCENES) * 4 and len(train) == len(val) - 1


def test_counts_table():
    idx = {"train": pd.DataFrame({"condition": ["day", "day", "night"]}),
           "val": pd.DataFrame({"condition": ["rain"]}), "test": pd.DataFrame({"condition": []})}
    table = index_lib.counts(idx)
    assert table == {"train": {"day": 2, "night": 1}, "val": {"rain": 1}, "test": {}}
    text = index_lib.counts_table(table)
    assert text.splitlines()[0].split() == ["split", "day", "night", "rain", "total"]
    assert text.splitlines()[1].split() == ["train", "2", "1", "0", "3"]


def test_counts_table_total_counts_distinct_samples_not_overlapping_groups():
    from syn2real.data.sources.real_common import condition_counts

    fine = ["day-clear"] * 4 + ["night-rain"] * 4 + ["night-clear", "day-rain", "day-rain", "night-rain"]
    index = {"val": pd.DataFrame({"condition_fine": fine})}
    table = condition_counts(index)
    assert table == {"val": {"day": 4, "night": 6, "rain": 7}}  # 17 group memberships for 12 samples
    text = index_lib.counts_table(table, totals={"val": len(index["val"])})
    assert text.splitlines()[1].split() == ["val", "4", "6", "7", "12"]


def _split_real_with(build_index, raw, tmp_path, monkeypatch):
    """Run `syn2real split` with data.source real and the nuScenes adapter replaced by `build_index`;
    returns the index folder."""
    import sys
    import types

    import yaml

    monkeypatch.setitem(sys.modules, "syn2real.data.sources.nuscenes", types.SimpleNamespace(build_index=build_index))
    fake_raw = tmp_path / "raw"
    fake_raw.mkdir()
    (fake_raw / "SOURCE.json").write_text(json.dumps({"source": "real", "root": str(raw)}))
    params = yaml.safe_load(PARAMS.read_text())
    params["data"]["source"] = "real"
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    out = tmp_path / "index"
    split_stage.main(["--dataset", "nuscenes", "--raw", str(fake_raw), "--out", str(out),
                      "--params", str(tmp_path / "params.yaml")])
    return out


def test_cli_prints_distinct_samples_as_total_of_overlapping_groups(raw, tmp_path, monkeypatch, capsys):
    samples = index_lib.build_samples(_frames(raw), "depth")
    fine = ["night-rain", "night-rain", "day-clear"]  # 5 group memberships for 3 samples

    def build_index(root, split_params, dataset, gt_dir):
        return {split: samples.iloc[:3].assign(condition_fine=fine) for split in ("train", "val", "test")}

    _split_real_with(build_index, raw, tmp_path, monkeypatch)
    lines = [line.split() for line in capsys.readouterr().out.splitlines()[1:]]
    assert lines[0] == ["split", "day", "night", "rain", "total"]
    assert lines[1:] == [[split, "1", "2", "2", "3"] for split in ("train", "val", "test")]


def test_cli_writes_index_folder(raw, tmp_path, capsys):
    out = tmp_path / "index" / "nuscenes"
    assert split_stage.main(["--dataset", "nuscenes", "--raw", str(raw), "--out", str(out),
                             "--params", str(PARAMS)]) == 0
    meta = json.loads((out / "meta.json").read_text())
    assert meta["root"] == str(raw) and meta["gt_scale"] == 256.0 and meta["source"] == "procedural"
    tables = {s: pd.read_csv(out / f"{s}.csv", keep_default_na=False) for s in ("train", "val", "test")}
    assert all(list(df.columns) == list(index_lib.INDEX_COLUMNS) for df in tables.values())
    scenes = {split: set(df["scene"]) for split, df in tables.items()}
    assert not (scenes["train"] & scenes["val"] or scenes["train"] & scenes["test"] or scenes["val"] & scenes["test"])
    for split, df in tables.items():
        assert sum(meta["counts"][split].values()) == len(df)
        assert all((raw / p).is_file() for p in df["image"])
    assert "total" in capsys.readouterr().out


def test_index_changes_with_any_raw_byte(raw, tmp_path):
    """meta.json's raw digest is what makes data/index/<ds> stand for data/raw/<ds> in the DAG: one changed
    byte of any raw file (here a depth map the index does not name directly) changes it; Snakemake's
    timestamp file does not."""
    copy = tmp_path / "raw"
    shutil.copytree(raw, copy)
    digest = split_stage.raw_digest(copy)
    assert digest == split_stage.raw_digest(raw)
    (copy / ".snakemake_timestamp").write_text("")
    assert split_stage.raw_digest(copy) == digest
    victim = sorted((copy / "depth").rglob("*.png"))[-1]
    data = bytearray(victim.read_bytes())
    data[-5] ^= 1
    victim.write_bytes(bytes(data))
    assert split_stage.raw_digest(copy) != digest
    out = tmp_path / "index"
    split_stage.main(["--dataset", "nuscenes", "--raw", str(copy), "--out", str(out), "--params", str(PARAMS)])
    assert json.loads((out / "meta.json").read_text())["raw_sha256"] == split_stage.raw_digest(copy)


def test_cli_errors_name_the_path(raw, tmp_path):
    out = tmp_path / "out"
    with pytest.raises(DataError, match="does not exist.*generate"):
        split_stage.main(["--dataset", "nuscenes", "--raw", str(tmp_path / "nope"), "--out", str(out),
                          "--params", str(PARAMS)])
    broken = tmp_path / "broken"
    frames = write_fake_raw(broken, {"a": "day"}, frames=4, height=16, width=32)
    (broken / frames["image"][2]).unlink()
    with pytest.raises(DataError, match=str(broken / frames["image"][2])):
        split_stage.main(["--dataset", "nuscenes", "--raw", str(broken), "--out", str(out),
                          "--params", str(PARAMS)])
    (broken / "frames.csv").unlink()
    with pytest.raises(DataError, match="frames.csv"):
        split_stage.main(["--dataset", "nuscenes", "--raw", str(broken), "--out", str(out),
                          "--params", str(PARAMS)])
    assert not out.exists() and not list(tmp_path.glob(".tmp-*"))


def test_real_source_dispatches_to_adapter_and_resolves_computed_gt(raw, tmp_path, monkeypatch):
    import cv2

    from syn2real.data.dataset import DepthDataset

    from syn2real.data.frames import load_index

    samples = index_lib.build_samples(_frames(raw), "depth")
    calls = {}

    def build_index(root, split_params, dataset, gt_dir):
        calls.update(root=root, dataset=dataset)
        (gt_dir / "cam").mkdir(parents=True)
        cv2.imwrite(str(gt_dir / "cam" / "g.png"), np.full((16, 32), 512, np.uint16))  # 2 m everywhere
        train = samples.iloc[:2].assign(depth_gt="gt/cam/g.png", condition_fine="day-clear")
        return {"train": train, "val": samples.iloc[2:3].assign(condition_fine="day-clear")}

    out = _split_real_with(build_index, raw, tmp_path, monkeypatch)
    assert calls == {"root": raw, "dataset": "nuscenes"}
    assert json.loads((out / "meta.json").read_text())["root"] == str(raw)
    table, root = load_index(out, "train")
    assert list(table.columns[:16]) == list(index_lib.INDEX_COLUMNS) and "condition_fine" in table.columns
    item = DepthDataset(table, root, height=16, width=32, num_scales=1, train=False)[0]
    assert float(item["depth_gt"].min()) == float(item["depth_gt"].max()) == 2.0
    assert pd.read_csv(out / "test.csv").empty
