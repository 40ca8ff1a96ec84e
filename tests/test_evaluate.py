"""The evaluate core with a fake model (which inputs each mode feeds), and the stage end to end on fake data."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch

from syn2real.errors import DataError, UserError
from syn2real.evaluation import loading
from syn2real.evaluation.inference import EvalProtocol, predict_depth, run_evaluation
from syn2real.evaluation import baselines
from syn2real.stages import evaluate as evaluate_stage

PARAMS = str(Path(__file__).resolve().parents[1] / "params.yaml")
MD4ALL = EvalProtocol("md4all", min_depth=0.1, cap=80.0, clamp_max=80.0)


class FakeModel:
    """Predicts a constant `scale` x 10 m depth; records the inputs of every call."""

    def __init__(self, scale=1.0):
        self.scale, self.calls = scale, []

    def predict_pose(self, source, target):
        self.calls.append(("pose", source, target))
        T = torch.eye(4).expand(source.shape[0], 4, 4).clone()
        return None, None, T

    def forward_multi(self, image, lookup, T_lookup, K, inv_K):
        self.calls.append(("multi", image, lookup))
        return {("depth", 0): torch.full_like(image[:, :1], 10.0 * self.scale)}

    def forward_mono(self, image):
        self.calls.append(("mono", image))
        return {("depth", 0): torch.full_like(image[:, :1], 10.0 * self.scale)}


def _batch(n=2, gt=10.0, conds=("day", "night")):
    cur, prev = torch.rand(n, 3, 8, 24), torch.rand(n, 3, 8, 24)
    return {("color", 0, 0): cur, ("color", -1, 0): prev, ("K", 0): torch.eye(4).repeat(n, 1, 1),
            ("inv_K", 0): torch.eye(4).repeat(n, 1, 1), "depth_gt": torch.full((n, 1, 16, 48), gt),
            "condition": list(conds[:n]), "index": torch.arange(n)}


def test_single_frame_uses_current_frame_twice():
    model, batch = FakeModel(), _batch()
    predict_depth(model, batch, "single")
    (_, src, tgt), (_, image, lookup) = model.calls
    assert src is batch[("color", 0, 0)] and tgt is src and lookup is image


def test_multi_frame_uses_previous_frame_and_own_pose():
    model, batch = FakeModel(), _batch()
    predict_depth(model, batch, "multi")
    (_, src, tgt), (_, image, lookup) = model.calls
    assert src is batch[("color", -1, 0)] and tgt is batch[("color", 0, 0)] and lookup is src


def test_mono_uses_the_mono_network_only():
    model = FakeModel()
    predict_depth(model, _batch(), "mono")
    assert [c[0] for c in model.calls] == ["mono"]


def test_run_evaluation_raw_vs_median_and_skips_images_without_gt():
    batch = _batch(n=2)
    batch["depth_gt"][1] = 0  # second image has no valid GT: skipped
    rows, samples = run_evaluation(FakeModel(scale=2.0), [batch], "single", MD4ALL,
                                   sample_indices=frozenset({0}))
    assert len(rows) == 1 and rows[0]["condition"] == "day"
    assert rows[0]["abs_rel"] == pytest.approx(1.0) and rows[0]["abs_rel_median"] == pytest.approx(0.0)
    assert samples[0]["image"].shape == (8, 24, 3) and samples[0]["gt"].shape == (16, 48)


@pytest.fixture(scope="module")
def saved_model(module_tmp):
    """A random-weight model at 64 x 96 and its Manydepth weights folder (built once: it is the slow part)."""
    from syn2real.config import load_params
    from syn2real.models import build_model, save_weights_folder

    torch.manual_seed(0)
    model = build_model(load_params(PARAMS)["model"], 64, 96, with_mono=False).eval()
    folder = module_tmp.mktemp("weights") / "day"
    save_weights_folder(model, folder, 64, 96)
    return model, folder


def test_bf16_autocast_agrees_with_fp32_on_a_real_network(saved_model):
    model = saved_model[0]
    batch = _batch(n=1)
    batch.update({("color", 0, 0): torch.rand(1, 3, 64, 96), ("color", -1, 0): torch.rand(1, 3, 64, 96)})
    K = torch.tensor([[60.0, 0, 47.5, 0], [0, 60.0, 31.5, 0], [0, 0, 1, 0], [0, 0, 0, 1]]).repeat(1, 1, 1)
    batch[("K", 0)], batch[("inv_K", 0)] = K, torch.linalg.inv(K)
    r32, _ = run_evaluation(model, [batch], "multi", MD4ALL, precision="fp32")
    r16, _ = run_evaluation(model, [batch], "multi", MD4ALL, precision="bf16")
    assert r16[0]["abs_rel"] == pytest.approx(r32[0]["abs_rel"], rel=0.05)


@pytest.fixture()
def fake_index(tmp_path):
    from fakes.raw_fake import write_fake_raw
    from syn2real.data.index import build_samples

    raw = tmp_path / "raw"
    frames = write_fake_raw(raw, {"s0": "day", "s1": "night"}, frames=4, height=32, width=96)
    samples = build_samples(frames, "lidar")
    index = tmp_path / "index"
    index.mkdir()
    samples.to_csv(index / "val.csv", index=False)
    samples.iloc[:0].to_csv(index / "test.csv", index=False)
    (index / "meta.json").write_text(json.dumps({"root": str(raw)}))
    return index, samples


def test_stage_writes_metrics_tsv_and_samples(tmp_path, fake_index, monkeypatch):
    index, samples = fake_index
    monkeypatch.setattr(loading, "load_model", lambda *a, **k: FakeModel(scale=2.0))
    out = tmp_path / "m" / "nuscenes-day-multi.json"
    argv = ["--test", "nuscenes", "--split", "val", "--weights", str(tmp_path), "--frames", "multi",
            "--out", str(out), "--index", str(index), "--params", PARAMS]
    assert evaluate_stage.main(argv) == 0
    metrics = json.loads(out.read_text())
    n_day = int((samples["condition"] == "day").sum())
    assert metrics["day"]["count"] == n_day and metrics["all"]["count"] == len(samples)
    assert set(metrics) == {"day", "night", "all", "median_scaled"}
    tsv = pd.read_csv(out.with_suffix(".tsv"), sep="\t")
    assert len(tsv) == len(samples) and {"scene", "frame", "abs_rel_median"} <= set(tsv.columns)
    # per-image mean: the JSON equals the mean of the TSV rows of that condition
    assert metrics["night"]["rmse"] == pytest.approx(tsv[tsv.condition == "night"]["rmse"].mean(), rel=1e-5)
    with np.load(out.with_suffix(".samples.npz")) as npz:
        assert sorted(set(npz["condition"])) == ["day", "night"] and npz["pred"].shape[1:] == (64, 192)


def test_stage_errors(tmp_path, fake_index, monkeypatch):
    index, _ = fake_index
    base = ["--test", "nuscenes", "--weights", str(tmp_path / "nope"), "--frames", "single", "--out",
            str(tmp_path / "x.json"), "--index", str(index), "--params", PARAMS]
    with pytest.raises(DataError, match="has no rows; check split.fractions"):
        evaluate_stage.main(base + ["--split", "test"])
    with pytest.raises(UserError, match="weights folder .* does not exist"):
        evaluate_stage.main(base + ["--split", "val"])
    val = pd.read_csv(index / "val.csv")
    val["depth_gt"] = ""
    val.to_csv(index / "val.csv", index=False)
    monkeypatch.setattr(loading, "load_model", lambda *a, **k: FakeModel())
    with pytest.raises(DataError, match="valid ground truth"):
        evaluate_stage.main(base + ["--split", "val"])
    assert not (tmp_path / "x.json").exists()


def test_stage_on_a_real_weights_folder_and_a_broken_one(tmp_path, fake_index, saved_model):
    import shutil

    index, samples = fake_index
    folder = tmp_path / "w"
    shutil.copytree(saved_model[1], folder)
    out = tmp_path / "m.json"
    argv = ["--test", "nuscenes", "--split", "val", "--weights", str(folder), "--frames", "single", "--out",
            str(out), "--index", str(index), "--params", PARAMS]
    assert evaluate_stage.main(argv) == 0
    with np.load(out.with_suffix(".samples.npz")) as npz:
        assert npz["pred"].shape[1:] == (64, 96)  # the folder's own input size, not data.height/width
    assert json.loads(out.read_text())["all"]["count"] == len(samples)
    state = torch.load(folder / "depth.pth")
    state.pop(next(iter(state)))
    torch.save(state, folder / "depth.pth")
    with pytest.raises(UserError, match="depth.pth"):
        evaluate_stage.main(argv)


def test_constant_baseline_predicts_the_train_median_everywhere(tmp_path, fake_index):
    """The constant reference: median of the train split's GT; with no train GT, the evaluated split's."""
    from syn2real.data.frames import load_index, read_depth

    index, samples = fake_index
    val_rows, root = load_index(index, "val")
    expected = float(np.median(np.concatenate([d[d > 0] for d in (read_depth(Path(root) / p)
                                                                     for p in val_rows["depth_gt"])])))
    # an empty train split (no GT): the stand-in is the val split's median, and every prediction equals it
    samples.iloc[:0].to_csv(index / "train.csv", index=False)
    assert baselines.constant_depth(index, "val") == pytest.approx(expected)
    samples.to_csv(index / "train.csv", index=False)
    assert baselines.constant_depth(index, "val") == pytest.approx(expected)  # same rows => same median
    out = tmp_path / "c" / "nuscenes-constant-single.json"
    assert evaluate_stage.main(["--test", "nuscenes", "--split", "val", "--baseline", "constant", "--frames",
                                "single", "--out", str(out), "--index", str(index), "--params", PARAMS]) == 0
    with np.load(out.with_suffix(".samples.npz")) as npz:
        assert np.allclose(npz["pred"], expected, rtol=1e-5)
    metrics = json.loads(out.read_text())
    assert 0 < metrics["all"]["abs_rel"] < 10 and metrics["all"]["count"] == len(samples)
