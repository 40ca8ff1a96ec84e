"""Phi_aug translators (classical, learned, external) and the pair stage's outputs."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
import torch
import yaml

from fakes.raw_fake import write_fake_raw
from syn2real.augment import ClassicalTranslator, ExternalTranslator
from syn2real.augment.classical import luminance
from syn2real.augment.learned import LearnedTranslator, PatchDiscriminator, TinyGenerator, lsgan_loss
from syn2real.errors import DataError
from syn2real.stages import pair as pair_stage
from syn2real.stages import split as split_stage

PARAMS = Path(__file__).resolve().parents[1] / "params.yaml"
H, W = 64, 96  # data.height / width must be sizes the networks accept (multiples of 32, >= 64)


def _day_image(seed: int = 0) -> np.ndarray:
    """Coloured blocks with fine texture: strong edges, daytime brightness."""
    rng = np.random.default_rng(seed)
    blocks = cv2.resize(rng.integers(40, 230, (4, 12, 3)).astype(np.uint8), (W, H),
                        interpolation=cv2.INTER_NEAREST)
    return np.clip(blocks.astype(int) + rng.integers(-12, 12, (H, W, 3)), 0, 255).astype(np.uint8)


def _grad_corr(a: np.ndarray, b: np.ndarray) -> float:
    def grad(x):
        lum = luminance(x.astype(np.float32) / 255.0)
        return np.hypot(cv2.Sobel(lum, cv2.CV_32F, 1, 0), cv2.Sobel(lum, cv2.CV_32F, 0, 1)).ravel()
    return float(np.corrcoef(grad(a), grad(b))[0, 1])


def test_classical_is_deterministic_and_per_image():
    img = _day_image()
    for condition in ("night", "rain"):
        a = ClassicalTranslator(3).translate(img, condition, "x/1.png")
        b = ClassicalTranslator(3).translate(img, condition, "x/1.png")
        assert a.shape == img.shape and a.dtype == np.uint8
        np.testing.assert_array_equal(a, b)
        assert not np.array_equal(a, ClassicalTranslator(3).translate(img, condition, "x/2.png"))
        assert not np.array_equal(a, ClassicalTranslator(4).translate(img, condition, "x/1.png"))


def test_classical_night_darkens_and_keeps_edges():
    img = _day_image()
    night = ClassicalTranslator(0).translate(img, "night", "k")
    day_lum, night_lum = luminance(img / 255.0).mean(), luminance(night / 255.0).mean()
    assert night_lum <= 0.5 * day_lum
    assert night[..., 2].mean() > night[..., 0].mean()  # cold tint: blue above red
    assert _grad_corr(img, night) > 0.6


def test_classical_rain_desaturates_lowers_contrast_and_keeps_edges():
    img = _day_image()
    rain = ClassicalTranslator(0).translate(img, "rain", "k")
    chroma = lambda x: float((x.astype(np.float32).max(-1) - x.astype(np.float32).min(-1)).mean())  # noqa
    assert chroma(rain) < 0.7 * chroma(img)
    assert luminance(rain / 255.0).std() < luminance(img / 255.0).std()
    assert luminance(rain[: H // 8] / 255.0).mean() < luminance(img[: H // 8] / 255.0).mean()  # darker sky
    assert _grad_corr(img, rain) > 0.6


def test_learned_translator_trains_a_few_steps_and_translates():
    day = [_day_image(i) for i in range(4)]
    night = [(_day_image(10 + i) * 0.2).astype(np.uint8) for i in range(2)]
    model = LearnedTranslator.fit(day, {"night": night}, epochs=1, size=16, seed=0)
    gen = model.generators["night"]
    fresh = TinyGenerator()
    assert any(not torch.equal(p, q) for p, q in zip(gen.state_dict().values(), fresh.state_dict().values()))
    with torch.no_grad():
        y = gen(torch.rand(2, 3, 16, 24))
    assert y.shape == (2, 3, 16, 24) and 0.0 <= float(y.min()) and float(y.max()) <= 1.0
    odd = model.translate(_day_image()[:30, :94], "night", "k")  # not a multiple of 4: padded and cropped
    assert odd.shape == (30, 94, 3) and odd.dtype == np.uint8
    again = LearnedTranslator.fit(day, {"night": night}, epochs=1, size=16, seed=0)
    np.testing.assert_array_equal(again.translate(day[0], "night", "k"), model.translate(day[0], "night", "k"))


def test_lsgan_and_patch_discriminator():
    scores = torch.tensor([0.0, 1.0, 2.0])
    assert float(lsgan_loss(scores, True)) == pytest.approx((1 + 0 + 1) / 3)
    assert float(lsgan_loss(scores, False)) == pytest.approx((0 + 1 + 4) / 3)
    assert PatchDiscriminator()(torch.rand(2, 3, 32, 32)).shape == (2, 1, 7, 7)


def test_external_reads_md4all_layout(tmp_path):
    rel = "samples/CAM_FRONT/n008__CAM_FRONT__1.jpg"
    target = tmp_path / "translated" / "night" / rel
    target.parent.mkdir(parents=True)
    stored = np.zeros((2 * H, 2 * W, 3), np.uint8)
    stored[..., 0] = 200  # red in RGB
    cv2.imwrite(str(target), cv2.cvtColor(stored, cv2.COLOR_RGB2BGR))
    out = ExternalTranslator(tmp_path / "translated").translate(_day_image(), "night", rel)
    assert out.shape == (H, W, 3) and np.abs(out[..., 0].astype(int) - 200).max() <= 2
    assert out[..., 2].max() <= 2
    with pytest.raises(DataError, match=str(tmp_path / "translated" / "rain" / rel)):
        ExternalTranslator(tmp_path / "translated").translate(_day_image(), "rain", rel)


def _params(tmp_path: Path, **pair) -> Path:
    raw = yaml.safe_load(PARAMS.read_text())
    raw["data"].update(height=H, width=W)
    raw["pair"].update(pair)
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def _index(tmp_path: Path, dataset: str, scenes: dict[str, str], params: Path) -> Path:
    raw = tmp_path / "raw" / dataset
    write_fake_raw(raw, scenes, frames=5, height=2 * H, width=2 * W)
    out = tmp_path / "index" / dataset
    split_stage.main(["--dataset", dataset, "--raw", str(raw), "--out", str(out), "--params", str(params)])
    return out


def test_pair_stage_translates_every_day_frame_once(tmp_path, capsys):
    params = _params(tmp_path, translator="classical")
    scenes = {"d0": "day", "d1": "day", "d2": "day", "d3": "day", "n0": "night", "r0": "rain"}
    index = _index(tmp_path, "nuscenes", scenes, params)
    train = pd.read_csv(index / "train.csv", keep_default_na=False)
    day = train[train["condition"] == "day"]
    expected = set(day["image"]) | set(day["image_prev"]) | set(day["image_next"])
    out = tmp_path / "paired" / "nuscenes"
    assert pair_stage.main(["--dataset", "nuscenes", "--index", str(index), "--out", str(out),
                            "--params", str(params)]) == 0
    manifest = pd.read_csv(out / "manifest.csv")
    assert len(manifest) == 2 * len(expected) and set(manifest["image"]) == expected
    assert set(manifest["condition"]) == {"night", "rain"}
    for rel in manifest["paired"]:
        assert cv2.imread(str(out / rel)).shape == (H, W, 3)
    assert "frames/s" in capsys.readouterr().out
    first = {rel: (out / rel).read_bytes() for rel in manifest["paired"][:4]}
    pair_stage.main(["--dataset", "nuscenes", "--index", str(index), "--out", str(out), "--params", str(params)])
    assert all((out / rel).read_bytes() == data for rel, data in first.items())


def test_pair_stage_skips_rain_without_real_rain(tmp_path, capsys):
    params = _params(tmp_path, translator="classical")
    index = _index(tmp_path, "robotcar", {"d0": "day", "d1": "day", "d2": "day", "n0": "night"}, params)
    out = tmp_path / "paired" / "robotcar"
    pair_stage.main(["--dataset", "robotcar", "--index", str(index), "--out", str(out), "--params", str(params)])
    assert set(pd.read_csv(out / "manifest.csv")["condition"]) == {"night"}
    assert capsys.readouterr().err.count("skipping synthetic rain") == 1
    assert not (out / "rain").exists()


def test_pair_stage_external_missing_file_leaves_no_output(tmp_path):
    params = _params(tmp_path, translator="external")
    index = _index(tmp_path, "robotcar", {"d0": "day", "n0": "night"}, params)
    out = tmp_path / "paired" / "robotcar"
    with pytest.raises(DataError, match="translated/night/images"):
        pair_stage.main(["--dataset", "robotcar", "--index", str(index), "--out", str(out),
                         "--params", str(params)])
    assert not out.exists()
