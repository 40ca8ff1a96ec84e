"""`syn2real predict` on a saved (random) weights folder: both files, shapes, and errors on bad images."""

from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from syn2real.errors import UserError
from syn2real.stages import predict

PARAMS = str(Path(__file__).resolve().parents[1] / "params.yaml")


@pytest.fixture(scope="module")
def weights(module_tmp):
    from syn2real.config import load_params
    from syn2real.models import build_model, save_weights_folder

    torch.manual_seed(0)
    folder = module_tmp.mktemp("w") / "day"
    save_weights_folder(build_model(load_params(PARAMS)["model"], 64, 96, with_mono=True), folder, 64, 96)
    return folder


def _image(path, h=50, w=120, seed=0):
    cv2.imwrite(str(path), np.random.default_rng(seed).integers(0, 255, (h, w, 3), dtype=np.uint8))
    return path


@pytest.fixture(scope="module")
def loaded(weights):
    from syn2real.models import load_weights_folder

    return load_weights_folder(weights).eval()


@pytest.mark.parametrize("mode", ["single", "multi", "mono"])
def test_predict_writes_png_and_npy_at_input_size(tmp_path, weights, loaded, mode, monkeypatch):
    from syn2real.evaluation import loading

    if mode != "single":  # one mode goes through the real folder loading; the others reuse the loaded model
        monkeypatch.setattr(loading, "load_model", lambda *a, **k: loaded)
    image = _image(tmp_path / "a.png")
    argv = ["--weights", str(weights), "--image", str(image), "--out-dir", str(tmp_path / "o"), "--params", PARAMS]
    argv += ["--prev", str(_image(tmp_path / "b.png", seed=1))] if mode == "multi" else []
    argv += ["--mono"] if mode == "mono" else []
    assert predict.main(argv) == 0
    depth = np.load(tmp_path / "o" / "a_depth.npy")
    png = cv2.imread(str(tmp_path / "o" / "a_depth.png"))
    assert depth.shape == (50, 120) and depth.dtype == np.float32 and png.shape == (50, 120, 3)
    assert np.all(depth >= 0.1 - 1e-4) and np.all(depth <= 80 + 1e-3)  # the model's disp_to_depth range


def test_predict_matches_the_model_directly(loaded):
    model = loaded
    img = np.random.default_rng(3).integers(0, 255, (64, 96, 3), dtype=np.uint8)
    depth = predict.predict_file(model, img, None, (64, 96), 70.0)
    x = torch.from_numpy(img).permute(2, 0, 1).float().div(255)[None]
    with torch.inference_mode():
        T = model.predict_pose(x, x)[2]
        K = predict.intrinsics(64, 96, 70.0)[None]
        ref = model.forward_multi(x, x, T, K, torch.linalg.inv(K))[("depth", 0)][0, 0].numpy()
    assert np.allclose(depth, ref, rtol=1e-4)


def test_intrinsics_from_field_of_view():
    K = predict.intrinsics(64, 192, 90.0)  # tan(45 deg) = 1 -> f = W / 2
    assert K[0, 0] == pytest.approx(96.0) and K[1, 1] == pytest.approx(96.0) and K[0, 2] == pytest.approx(95.5)


def test_corrupt_or_missing_image_is_a_user_error_naming_it(tmp_path, weights):
    bad = tmp_path / "broken.png"
    bad.write_bytes(b"\x89PNG not really")
    for path in (bad, tmp_path / "missing.png"):
        with pytest.raises(UserError, match=path.name):
            predict.main(["--weights", str(weights), "--image", str(path), "--out-dir", str(tmp_path / "o"),
                          "--params", PARAMS])
    assert not (tmp_path / "o").exists()


def test_prev_frame_of_other_size_is_rejected(tmp_path, weights):
    with pytest.raises(UserError, match="same camera"):
        predict.main(["--weights", str(weights), "--image", str(_image(tmp_path / "a.png")), "--prev",
                      str(_image(tmp_path / "b.png", h=40)), "--out-dir", str(tmp_path), "--params", PARAMS])
