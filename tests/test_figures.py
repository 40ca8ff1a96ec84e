"""The `figures` stage: synthetic-vs-real gap on the paired oracle, consistency maps, and their files."""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch
import yaml

from syn2real.config import deep_merge, read_yaml
from syn2real.errors import DataError
from syn2real.evaluation.inference import EvalProtocol
from syn2real.report import analysis

REPO = Path(__file__).resolve().parents[1]
MD4ALL = EvalProtocol(name="md4all", min_depth=0.1, cap=80.0, clamp_max=80.0)
H, W = 64, 96
KIND_CODE = {"synthetic": 0, "real": 1, "day": 2}


# ---------------------------------------------------------------------------------------------------------
# Gap on a hand-made oracle: images carry (frame, kind) in their first pixel so a fake model can route.


def _marked(frame: int, kind: str) -> np.ndarray:
    img = np.full((H, W, 3), 100, dtype=np.uint8)
    img[0, 0, :2] = (frame, KIND_CODE[kind])
    return img


def _hand_frames(n: int = 3) -> list[analysis.OracleFrame]:
    frames = []
    for i in range(n):
        gt = np.linspace(2.0 + i, 30.0, H * W, dtype=np.float32).reshape(H, W)
        gt[:4] = 0.0  # invalid pixels (sky) must be ignored, not scored
        frames.append(analysis.OracleFrame(
            f"s{i}", i, _marked(i, "day"), {c: _marked(i, "synthetic") for c in ("night", "rain")},
            {c: _marked(i, "real") for c in ("night", "rain")}, gt, np.eye(4)))
    return frames


def _fake_predict(frames: list[analysis.OracleFrame], real_factor: float = 2.0, day_factor: float = 1.0,
                  syn_factor: float = 1.0):
    """Depth = `syn_factor` x GT on synthetic images, `real_factor` x GT on real ones, `day_factor` on day."""
    factor = {0: syn_factor, 1: real_factor, 2: day_factor}

    def predict(images: torch.Tensor, K: torch.Tensor) -> torch.Tensor:
        out = []
        for img in images:
            frame, kind = (img[:2, 0, 0] * 255).round().int().tolist()
            gt = torch.from_numpy(frames[frame].gt)
            # invalid GT pixels get an arbitrary (wrong) depth: they must not count
            out.append(torch.where(gt > 0, gt * factor[kind], torch.full_like(gt, 50.0))[None])
        return torch.stack(out)

    return predict


def test_gap_equals_hand_values_when_real_predictions_are_twice_gt():
    frames = _hand_frames()
    preds = analysis.predict_oracle(frames, _fake_predict(frames, real_factor=2.0, day_factor=1.5))
    assert set(preds) == {("day", "real"), ("night", "synthetic"), ("night", "real"), ("rain", "synthetic"),
                          ("rain", "real")}
    gap = analysis.summarize_gap(analysis.score_oracle(frames, preds, MD4ALL))
    for cond in ("night", "rain"):
        assert gap[cond]["abs_rel_synthetic"] == pytest.approx(0.0, abs=1e-12)
        assert gap[cond]["abs_rel_real"] == pytest.approx(1.0, abs=1e-9)  # |gt - 2 gt| / gt
        assert gap[cond]["gap_pct"] is None and gap[cond]["count"] == 3
        assert gap[cond]["abs_rel_diff_se"] == pytest.approx(0.0, abs=1e-9)  # every frame differs by exactly 1
        # median scaling removes a global factor: both are exact then, and the gap is again unbounded
        assert gap[cond]["abs_rel_median_real"] == pytest.approx(0.0, abs=1e-9)
    assert gap["day"]["abs_rel"] == pytest.approx(0.5, abs=1e-9) and gap["day"]["count"] == 3


def test_gap_percentage_on_a_finite_case():
    frames = _hand_frames(2)
    predict = _fake_predict(frames, real_factor=1.3, syn_factor=1.1)
    gap = analysis.summarize_gap(analysis.score_oracle(frames, analysis.predict_oracle(frames, predict), MD4ALL))
    assert gap["night"]["abs_rel_synthetic"] == pytest.approx(0.1, abs=1e-6)
    assert gap["night"]["abs_rel_real"] == pytest.approx(0.3, abs=1e-6)
    assert gap["rain"]["gap_pct"] == pytest.approx(200.0, rel=1e-5)  # (0.3 - 0.1) / 0.1


def test_relative_gap_and_error_cases():
    assert analysis.relative_gap_pct(0.2, 0.34) == pytest.approx(70.0)
    assert analysis.relative_gap_pct(0.2, 0.1) == pytest.approx(-50.0)
    assert analysis.relative_gap_pct(0.0, 0.3) is None
    syn = [{"frame_pos": i, "abs_rel": 0.1} for i in range(3)]
    real = [{"frame_pos": i, "abs_rel": v} for i, v in enumerate((0.2, 0.4, 0.3))]  # diffs 0.1, 0.3, 0.2
    assert analysis.paired_se(syn, real) == pytest.approx(0.1 / math.sqrt(3))  # sample std 0.1
    assert analysis.paired_se(syn[:1], real[:1]) is None
    with pytest.raises(DataError, match="adverse"):
        analysis.summarize_gap({("day", "real"): [{"abs_rel": 0.1, "abs_rel_median": 0.1}]})


def test_read_oracle_missing_is_a_clear_error(tmp_path):
    with pytest.raises(DataError, match="oracle.csv"):
        analysis.read_oracle(tmp_path)


def test_pick_rows_is_even_and_per_condition():
    conds = ["day", "night", "night", "night", "rain", "night", "day", "rain"]
    assert analysis.pick_rows(conds, ("night", "rain"), 2) == [1, 5, 4, 7]
    assert analysis.pick_rows(conds, ("fog",), 2) == []


# ---------------------------------------------------------------------------------------------------------
# Consistency map against the formula


class PixelDepthModel:
    """Model API stand-in: depth = offset + scale x (red channel of the current frame)."""

    def __init__(self, offset: float, scale: float) -> None:
        self.offset, self.scale = offset, scale

    def predict_pose(self, source, target):
        return None, None, torch.eye(4).expand(len(source), 4, 4)

    def forward_multi(self, image, lookup, T, K, inv_K):
        return {("depth", 0): self.offset + self.scale * image[:, :1]}


@pytest.mark.parametrize("denominator", ["paper", "code"])
def test_consistency_map_equals_formula(denominator):
    torch.manual_seed(0)
    image = torch.rand(2, 3, 8, 12)
    batch = {("color", 0, 0): image, ("color", -1, 0): torch.rand(2, 3, 8, 12), ("K", 0): torch.eye(4).repeat(
        2, 1, 1), ("inv_K", 0): torch.eye(4).repeat(2, 1, 1)}
    out = analysis.consistency_panels(PixelDepthModel(5.0, 20.0), PixelDepthModel(9.0, 3.0), batch, 0.7,
                                      denominator)
    red = image[:, :1].numpy().astype(np.float64)
    d_day, d_syn = 5.0 + 20.0 * red, 9.0 + 3.0 * red
    expected = np.exp(-0.7 * np.abs(d_syn - d_day) / (d_syn if denominator == "paper" else d_day))
    np.testing.assert_allclose(out["C"].numpy(), expected, rtol=1e-5)
    np.testing.assert_allclose(out["d_day"].numpy(), d_day, rtol=1e-6)
    assert float(out["C"].max()) <= 1.0 and float(out["C"].min()) > 0.0


# ---------------------------------------------------------------------------------------------------------
# The stage end to end on a tiny generated world with random-weight models


@pytest.fixture(scope="module")
def tiny_world(module_tmp):
    from syn2real.config import load_params
    from syn2real.models import build_model, save_weights_folder
    from syn2real.stages import generate, split

    root = module_tmp.mktemp("figs")
    tiny = deep_merge(read_yaml(REPO / "params.yaml"), read_yaml(REPO / "params/tiny.yaml"))
    tiny["world"]["presets"]["nuscenes"].update(scenes=4, frames_per_scene=4)
    tiny["world"]["presets"]["nuscenes"]["conditions"] = {"day": 0.25, "night": 0.5, "rain": 0.25}
    params_path = root / "params.yaml"
    params_path.write_text(yaml.safe_dump(tiny))
    raw, index = root / "raw", root / "index"
    assert generate.main(["--dataset", "nuscenes", "--out", str(raw), "--params", str(params_path)]) == 0
    assert split.main(["--dataset", "nuscenes", "--raw", str(raw), "--out", str(index),
                       "--params", str(params_path)]) == 0
    model_params = load_params(params_path)["model"]
    for seed, run in ((0, "day"), (1, "sa-cv")):
        torch.manual_seed(seed)
        save_weights_folder(build_model(model_params, H, W, with_mono=False), root / run, H, W)
    return root, params_path, raw, index


def test_stage_writes_both_figures_and_the_gap_metric(tiny_world, capsys):
    from syn2real.stages import figures

    root, params_path, raw, index = tiny_world
    out, gap_path = root / "figures", root / "metrics" / "gap.json"
    argv = ["--dataset", "nuscenes", "--raw", str(raw), "--index", str(index), "--day", str(root / "day"),
            "--sa", str(root / "sa-cv"), "--out-dir", str(out), "--gap", str(gap_path), "--rows", "2",
            "--params", str(params_path), "--distributions", str(out / "depth_distributions.png")]
    assert figures.main(argv) == 0
    for name in ("synthetic_vs_real.png", "consistency_maps.png", "depth_distributions.png"):
        img = cv2.imread(str(out / name))
        assert img is not None and img.shape[0] > 100 and img.std() > 1.0
    gap = json.loads(gap_path.read_text())
    n_oracle = len(analysis.group_oracle(analysis.read_oracle(raw)))
    assert {"day", "night", "rain", "frames", "sa", "translator"} <= set(gap) and gap["frames"] == "single"
    for cond in ("night", "rain"):
        entry = gap[cond]
        assert set(entry) == {"abs_rel_synthetic", "abs_rel_real", "gap_pct", "abs_rel_median_synthetic",
                              "abs_rel_median_real", "gap_median_pct", "abs_rel_diff_se", "count"}
        assert entry["count"] == n_oracle
        assert entry["gap_pct"] == pytest.approx(
            100 * (entry["abs_rel_real"] - entry["abs_rel_synthetic"]) / entry["abs_rel_synthetic"])
        assert all(math.isfinite(v) for v in entry.values())
    assert "gap" in capsys.readouterr().out
    assert not list(out.glob(".tmp-*"))


def test_synthetic_images_are_exactly_the_pair_stages(tiny_world, tmp_path):
    """Φ_aug of the oracle day image equals what `syn2real pair` writes for that image."""
    from syn2real.augment import ClassicalTranslator
    from syn2real.data.frames import read_rgb
    from syn2real.stages.pair import translate_all

    _, params_path, raw, _ = tiny_world
    seed = yaml.safe_load(params_path.read_text())["pair"]["seed"]
    rows = analysis.read_oracle(raw)
    frames = analysis.load_oracle_frames(raw, rows, ClassicalTranslator(seed).translate, ("night", "rain"),
                                         (H, W), (H, W), "lidar")
    day_rel = next(r["image"] for r in rows if r["condition"] == "day")
    manifest = translate_all(ClassicalTranslator(seed), raw, [day_rel], ["night"], (H, W), tmp_path)
    paired = read_rgb(tmp_path / manifest["paired"].iloc[0])
    np.testing.assert_array_equal(frames[0].synthetic["night"], paired)
    real = next(r["image"] for r in rows if r["condition"] == "night")
    assert frames[0].real["night"].shape == (H, W, 3) and not np.array_equal(frames[0].real["night"], paired)
    assert real.startswith("oracle/night/")
