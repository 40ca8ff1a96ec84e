"""`predict` on a large photo: memory per pixel bounded, and the depth colouring byte-equal to matplotlib's.

An 8000x8000 photo used to peak at 6.9 GB (about 93 bytes a pixel over the process's ~1 GB base): the
colouring went through matplotlib's float64 RGBA (32 bytes a pixel) and two float64 copies of it.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from syn2real.report.figures import colorize_depth

PARAMS = str(Path(__file__).resolve().parents[1] / "params.yaml")


def matplotlib_colours(depth: np.ndarray, vmax: float | None = None, cmap: str = "magma") -> np.ndarray:
    """The former implementation: matplotlib's float RGBA, rounded to bytes."""
    from matplotlib import colormaps

    valid = depth > 0
    disp = np.where(valid, 1.0 / np.maximum(depth, 1e-6), 0.0)
    if vmax is None:
        vmax = float(np.percentile(disp[valid], 95)) if valid.any() else 1.0
    rgb = colormaps[cmap](np.clip(disp / max(vmax, 1e-12), 0, 1))[..., :3]
    rgb[~valid] = 0
    return (rgb * 255).round().astype(np.uint8)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("vmax", [None, 0.25, float("nan")])
@pytest.mark.parametrize("cmap", ["magma", "viridis"])
def test_colorize_depth_equals_matplotlib(dtype, vmax, cmap):
    rng = np.random.default_rng(0)
    depth = rng.uniform(-1, 80, (37, 53)).astype(dtype)
    depth[0, :4] = [0.0, np.inf, np.nan, 1e-9]  # invalid, infinitely far, not a number, nearer than 1e-6
    depth[1, :2] = [1 / 0.25, 1 / 0.5]  # exactly vmax and beyond: the last colour-map entry
    assert np.array_equal(colorize_depth(depth, vmax, cmap), matplotlib_colours(depth, vmax, cmap))


def test_colorize_depth_with_nothing_valid_is_black():
    assert not colorize_depth(np.zeros((3, 4), np.float32)).any()


CHILD = """
import resource, sys
from syn2real.stages import predict
predict.main(sys.argv[1:])
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def _peak_kb(tmp_path: Path, weights: Path, image: Path) -> int:
    out = subprocess.run([sys.executable, "-c", CHILD, "--weights", str(weights), "--image", str(image),
                          "--out-dir", str(tmp_path / image.stem), "--params", PARAMS, "--device", "cpu"],
                         check=True, capture_output=True, text=True)
    return int(out.stdout.split()[-1])


@pytest.mark.slow
def test_predict_on_a_large_photo_costs_a_few_bytes_a_pixel(tmp_path):
    from syn2real.config import load_params
    from syn2real.models import build_model, save_weights_folder

    torch.manual_seed(0)
    weights = tmp_path / "day"
    save_weights_folder(build_model(load_params(PARAMS)["model"], 64, 96, with_mono=True), weights, 64, 96)
    small = np.random.default_rng(0).integers(0, 255, (100, 100, 3), dtype=np.uint8)
    cv2.imwrite(str(tmp_path / "small.png"), small)
    cv2.imwrite(str(tmp_path / "large.jpg"), cv2.resize(small, (4000, 4000), interpolation=cv2.INTER_CUBIC))
    base, large = _peak_kb(tmp_path, weights, tmp_path / "small.png"), _peak_kb(tmp_path, weights,
                                                                                 tmp_path / "large.jpg")
    per_pixel = (large - base) * 1024 / 4000**2
    # the photo (3 B), the float64 upsampled depth and its float32 copy (12 B), a few masks: ~17 B measured
    assert per_pixel < 40, f"predict used {per_pixel:.0f} bytes per input pixel over its base"
    assert np.load(tmp_path / "large" / "large_depth.npy").shape == (4000, 4000)
