"""DepthDataset: batch keys/shapes, intrinsics per scale, flip, jitter, determinism, bad files, SA mixing."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
import torch
import torch.nn.functional as F

from fakes.raw_fake import write_fake_raw
from syn2real.data import index as index_lib
from syn2real.data.dataset import DepthDataset, apply_jitter, sample_jitter
from syn2real.data.frames import flip_intrinsics, read_rgb, scale_intrinsics
from syn2real.data.paired import PairedImages, build_sa_dataset, paired_relpath
from syn2real.errors import DataError

H, W, SCALES = 64, 192, 4  # the smallest network size data.height/width accept
STORED = (96, 288)
JITTER = dict(brightness=0.2, contrast=0.2, saturation=0.2, hue=0.1)


@pytest.fixture(scope="module")
def data(module_tmp) -> tuple[pd.DataFrame, Path]:
    raw = module_tmp.mktemp("raw") / "ds"
    write_fake_raw(raw, {"a": "day", "b": "night"}, frames=5, height=STORED[0], width=STORED[1])
    frames = pd.read_csv(raw / "frames.csv", dtype={"scene": str})
    samples = index_lib.build_samples(frames, "lidar")
    return samples, raw


def _dataset(data, **kw) -> DepthDataset:
    samples, raw = data
    kw = {"train": False, **kw}
    return DepthDataset(kw.pop("index", samples), raw, height=H, width=W, num_scales=SCALES, **kw)


def test_item_keys_shapes_and_dtypes(data):
    item = _dataset(data)[0]
    for f in (0, -1, 1):
        for s in range(SCALES):
            for key in ("color", "color_aug"):
                img = item[(key, f, s)]
                assert img.shape == (3, H // 2**s, W // 2**s) and img.dtype == torch.float32
                assert 0.0 <= float(img.min()) and float(img.max()) <= 1.0
    for s in range(SCALES):
        assert item[("K", s)].shape == (4, 4) and item[("K", s)].dtype == torch.float32
        torch.testing.assert_close(item[("K", s)] @ item[("inv_K", s)], torch.eye(4), atol=1e-5, rtol=0)
    assert item["depth_gt"].shape == (1, *STORED) and item["depth_gt"].dtype == torch.float32
    for f in (-1, 1):
        assert item[("relative_pose", f)].shape == (4, 4)
    assert ("relative_pose", 0) not in item
    assert item["condition"] == "day" and item["condition_aug"] == "day" and item["index"] == 0
    batch = torch.utils.data.default_collate([item, _dataset(data)[1]])
    assert batch[("color", 0, 0)].shape == (2, 3, H, W) and batch["condition"] == ["day", "day"]


def test_depth_gt_in_metres_and_empty_gt(data):
    samples, raw = data
    item = _dataset(data)[2]
    stored = cv2.imread(str(raw / samples["depth_gt"][2]), cv2.IMREAD_UNCHANGED)
    torch.testing.assert_close(item["depth_gt"][0], torch.from_numpy(stored.astype(np.float32) / 256.0))
    no_gt = samples.assign(depth_gt="")
    assert float(_dataset(data, index=no_gt)[0]["depth_gt"].abs().sum()) == 0.0


def test_intrinsics_scaled_by_hand(data):
    # Fake camera: fx = fy = 0.8 * 288 = 230.4, cx = 143.5, cy = 47.5 at 288 x 96 -> network 192 x 64 (a = 2/3);
    # a pixel-centre scale is (c + 0.5) * a - 0.5.
    item = _dataset(data)[0]
    expected = {0: (153.6, 153.6, 95.5, 31.5), 1: (76.8, 76.8, 47.5, 15.5), 3: (19.2, 19.2, 11.5, 3.5)}
    for s, (fx, fy, cx, cy) in expected.items():
        K = item[("K", s)]
        torch.testing.assert_close(K[[0, 1, 0, 1], [0, 1, 2, 2]], torch.tensor([fx, fy, cx, cy]))
    # Off-centre principal point, halving: (cx + 0.5) / 2 - 0.5.
    K = scale_intrinsics(100.0, 80.0, 10.0, 5.0, (20, 40), (10, 20))
    np.testing.assert_allclose(K[[0, 1, 0, 1], [0, 1, 2, 2]], [50.0, 40.0, 4.75, 2.25])


def test_scaled_intrinsics_agree_with_resized_pixel_centres():
    K = scale_intrinsics(90.0, 90.0, 30.3, 11.7, (24, 64), (8, 16))
    K2 = scale_intrinsics(90.0, 90.0, 30.3, 11.7, (24, 64), (24, 64))
    X = np.array([0.7, -0.4, 5.0])
    u_src = K2[:3, :3] @ X / X[2]
    u_dst = K[:3, :3] @ X / X[2]
    # Pixel-centre convention: a source coordinate u lands at (u + 0.5) * a - 0.5 after resizing.
    np.testing.assert_allclose(u_dst[:2], (u_src[:2] + 0.5) * np.array([16 / 64, 8 / 24]) - 0.5)


def _project(K: torch.Tensor, X: torch.Tensor) -> torch.Tensor:
    uvw = X @ K[:3, :3].T
    return uvw[:, :2] / uvw[:, 2:]


def _sample(img: torch.Tensor, uv: torch.Tensor) -> torch.Tensor:
    h, w = img.shape[-2:]
    grid = torch.stack([2 * uv[:, 0] / (w - 1) - 1, 2 * uv[:, 1] / (h - 1) - 1], -1)[None, None]
    return F.grid_sample(img[None].double(), grid.double(), align_corners=True)[0, :, 0]


def test_flip_mirrors_images_gt_and_principal_point_not_pose(data):
    plain, flipped = _dataset(data)[1], _dataset(data, train=True, flip_p=1.0)[1]
    for s in range(SCALES):
        w_s = W // 2**s
        for f in (0, -1, 1):
            torch.testing.assert_close(flipped[("color", f, s)], plain[("color", f, s)].flip(-1))
            torch.testing.assert_close(flipped[("color_aug", f, s)], plain[("color_aug", f, s)].flip(-1))
        assert float(flipped[("K", s)][0, 2]) == pytest.approx(w_s - 1 - float(plain[("K", s)][0, 2]))
        K_twice = flip_intrinsics(flip_intrinsics(plain[("K", s)].double().numpy(), w_s), w_s)
        np.testing.assert_allclose(K_twice, plain[("K", s)].double().numpy())
    torch.testing.assert_close(flipped["depth_gt"], plain["depth_gt"].flip(-1))
    torch.testing.assert_close(flipped["depth_gt"].flip(-1), plain["depth_gt"])
    torch.testing.assert_close(flipped[("relative_pose", 1)], plain[("relative_pose", 1)])


def test_flipped_image_warped_with_flipped_K_is_consistent(data):
    plain, flipped = _dataset(data)[0], _dataset(data, train=True, flip_p=1.0)[0]
    gen = torch.Generator().manual_seed(0)
    s = 1
    K, K_flip = plain[("K", s)].double(), flipped[("K", s)].double()
    h, w = H // 2**s, W // 2**s
    X = torch.stack([torch.rand(64, generator=gen) * 4 - 2, torch.rand(64, generator=gen) * 2 - 1,
                     torch.rand(64, generator=gen) * 10 + 4], -1).double()
    uv = _project(K, X)
    inside = (uv[:, 0] >= 0) & (uv[:, 0] <= w - 1) & (uv[:, 1] >= 0) & (uv[:, 1] <= h - 1)
    assert int(inside.sum()) > 20
    X_mirror = X * torch.tensor([-1.0, 1.0, 1.0], dtype=torch.float64)
    a = _sample(plain[("color", 0, s)], uv[inside])
    b = _sample(flipped[("color", 0, s)], _project(K_flip, X_mirror)[inside])
    torch.testing.assert_close(a, b, atol=1e-6, rtol=0)


def test_jitter_is_identical_on_all_frames_and_never_touches_color(data):
    samples, raw = data
    same = samples.iloc[[0]].assign(image_prev=samples["image"][0], image_next=samples["image"][0])
    clean = _dataset(data, index=same)[0]
    jittered = _dataset(data, index=same, train=True, jitter_p=1.0, **JITTER)[0]
    for s in range(SCALES):
        for f in (-1, 1):
            torch.testing.assert_close(jittered[("color_aug", f, s)], jittered[("color_aug", 0, s)])
        torch.testing.assert_close(jittered[("color", 0, s)], clean[("color", 0, s)])
    assert float((jittered[("color_aug", 0, 0)] - clean[("color", 0, 0)]).abs().mean()) > 1e-3
    off = _dataset(data, train=True, jitter_p=0.0, **JITTER)[0]
    torch.testing.assert_close(off[("color_aug", 0, 0)], off[("color", 0, 0)])


def test_jitter_parameters_within_ranges():
    gen = torch.Generator().manual_seed(5)
    for _ in range(50):
        order, (b, c, s, h) = sample_jitter(gen, **JITTER)
        assert sorted(order) == [0, 1, 2, 3]
        assert 0.8 <= b <= 1.2 and 0.8 <= c <= 1.2 and 0.8 <= s <= 1.2 and -0.1 <= h <= 0.1
    img = torch.rand(3, 4, 4)
    torch.testing.assert_close(apply_jitter(img, [0, 1, 2, 3], [1.0, 1.0, 1.0, 0.0]), img)
    torch.testing.assert_close(apply_jitter(img, [0], [0.5, 1.0, 1.0, 0.0]), img * 0.5)


def test_augmentation_is_deterministic_per_seed_and_epoch(data):
    kw = dict(train=True, jitter_p=0.5, flip_p=0.5, seed=7, **JITTER)
    a, b = _dataset(data, **kw), _dataset(data, **kw)
    for i in range(len(a)):
        torch.testing.assert_close(a[i][("color_aug", 0, 0)], b[i][("color_aug", 0, 0)])
    clean = _dataset(data)
    flipped = lambda ds, i: bool(torch.equal(ds[i][("color", 0, 0)], clean[i][("color", 0, 0)].flip(-1)))  # noqa
    patterns = set()
    for epoch in range(6):
        a.set_epoch(epoch)
        patterns.add(tuple(flipped(a, i) for i in range(len(a))))
    assert len(patterns) > 1  # a new epoch draws new flips


def test_corrupt_and_missing_and_resized_images_raise(data, tmp_path):
    samples, raw = data
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"\x89PNG\r\n\x1a\nnot really a png")
    with pytest.raises(DataError, match="bad.png"):
        read_rgb(bad)
    row = samples.iloc[[0]].assign(image_prev=str(bad))
    with pytest.raises(DataError, match=str(bad)):
        _dataset(data, index=row)[0]
    with pytest.raises(DataError, match="missing.png"):
        _dataset(data, index=samples.iloc[[0]].assign(image_next="missing.png"))[0]
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((10, 20, 3), np.uint8))
    with pytest.raises(DataError, match="small.png"):
        _dataset(data, index=samples.iloc[[0]].assign(image=str(small)))[0]


def _fake_paired(data, out: Path, conditions: tuple[str, ...]) -> Path:
    samples, raw = data
    rows = []
    for rel in sorted(set(samples["image"]) | set(samples["image_prev"]) | set(samples["image_next"])):
        for c in conditions:
            target = out / paired_relpath(c, rel)
            target.parent.mkdir(parents=True, exist_ok=True)
            value = {"night": 10, "rain": 200}[c]
            cv2.imwrite(str(target), np.full((H, W, 3), value, np.uint8))
            rows.append((c, rel, paired_relpath(c, rel)))
    pd.DataFrame(rows, columns=["condition", "image", "paired"]).to_csv(out / "manifest.csv", index=False)
    return out


def test_sa_mix_swaps_color_aug_only_with_the_configured_shares(data, tmp_path, recwarn):
    from syn2real.config import load_params

    params = load_params(Path(__file__).resolve().parents[1] / "params.yaml")
    samples, raw = data
    paired = _fake_paired(data, tmp_path / "paired", ("night", "rain"))
    mix = {"day": 0.5, "night": 0.25, "rain": 0.25}
    override = PairedImages(paired, mix)
    gen = torch.Generator().manual_seed(0)
    draws = pd.Series([override.choose(gen) for _ in range(4000)]).value_counts(normalize=True)
    for c, share in mix.items():
        assert abs(draws[c] - share) < 0.03
    small = dataclasses.replace(params["data"], height=H, width=W, num_scales=SCALES, jitter_p=0.0, flip_p=0.0)
    ds = build_sa_dataset(samples, raw, paired, mix, seed=0, data=small)
    assert set(ds.index["condition"]) == {"day"}
    clean = _dataset(data)
    seen = set()
    for i in range(len(ds)):
        item = ds[i]
        seen.add(item["condition_aug"])
        torch.testing.assert_close(item[("color", 0, 0)], clean[i][("color", 0, 0)])
        if item["condition_aug"] != "day":
            level = {"night": 10, "rain": 200}[item["condition_aug"]] / 255.0
            for f in (0, -1, 1):
                torch.testing.assert_close(item[("color_aug", f, 0)], torch.full((3, H, W), level))
    assert seen - {"day"}
    night_only = PairedImages(_fake_paired(data, tmp_path / "robotcar", ("night",)), mix)
    assert night_only.shares == pytest.approx({"day": 2 / 3, "night": 1 / 3})
    assert any("rain" in str(w.message) for w in recwarn)
