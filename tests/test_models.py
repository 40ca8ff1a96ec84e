"""Networks, cost volumes and the Manydepth checkpoint format."""

from __future__ import annotations

import dataclasses
import re
import shutil
from pathlib import Path

import pytest
import torch
import torch.nn.functional as F

from syn2real import geometry as g
from syn2real.config import ModelParams
from syn2real.errors import UserError
from syn2real.models import build_model, high_level_volume, load_weights_folder, match_features, \
    save_weights_folder
from syn2real.models.matching import plane_sweep, valid_mask
from syn2real.models.resnet import ResnetEncoder

_ROOT = Path(__file__).resolve().parents[1]
_TSV_NAME = "manydepth-checkpoint-keys.tsv"
TSV = next((p for p in (_ROOT / "docs" / "reference" / _TSV_NAME, _ROOT / "shared" / "reference" / _TSV_NAME,
                        _ROOT.parent / "shared" / "reference" / _TSV_NAME) if p.is_file()), _ROOT / _TSV_NAME)
H, W = 64, 96


def _params(**kw) -> ModelParams:
    base = dict(num_layers=18, init="random", pretrained_path=None, cost_volume_mode="dot", min_depth=0.1,
                max_depth=80.0, num_depth_bins=8, min_depth_bin=3.5, max_depth_bin=80.0, hl_num_bins=4)
    return ModelParams(**{**base, **kw})


def _K(batch: int, height: int = H, width: int = W) -> torch.Tensor:
    K = torch.eye(4)
    K[0, 0], K[1, 1], K[0, 2], K[1, 2] = 0.58 * width, 1.92 * height, 0.5 * width, 0.5 * height
    return K.expand(batch, 4, 4).clone()


def _pose(batch: int, tz: float = 0.8, ry: float = 0.01) -> torch.Tensor:
    return g.transformation_from_parameters(torch.tensor([[0.0, ry, 0.0]] * batch),
                                            torch.tensor([[0.05, 0.0, -tz]] * batch))


@pytest.fixture(scope="module")
def model():
    torch.manual_seed(0)
    return build_model(_params(), H, W, with_mono=True).eval()


# ---------------------------------------------------------------------------------------------- cost volumes

def _loop_volume(cur, look, T, K, bins, mode, edge):
    """Manydepth's per-sample, per-bin loop (independent of project_depth_bins / plane_sweep)."""
    B, C, h, w = cur.shape
    out = torch.zeros(B, len(bins), h, w)
    inv_K = torch.linalg.inv(K)
    for b in range(B):
        for i, d in enumerate(bins):
            pts = g.backproject(torch.full((1, 1, h, w), float(d)), inv_K[b:b + 1])
            grid = g.project(pts, K[b:b + 1], T[b:b + 1], h, w)
            warped = F.grid_sample(look[b:b + 1], grid, padding_mode="zeros", align_corners=True)
            sim = (warped * cur[b:b + 1]).mean(1) if mode == "dot" else (warped - cur[b:b + 1]).abs().mean(1)
            x = (grid[..., 0] / 2 + 0.5) * (w - 1)
            y = (grid[..., 1] / 2 + 0.5) * (h - 1)
            if edge == "manydepth":
                m = (x >= 2) & (x <= w - 2) & (y >= 2) & (y <= h - 2)
                m[:, :2], m[:, -2:], m[:, :, :2], m[:, :, -2:] = False, False, False, False
            else:  # the authors' high-level mask, H and W swapped when 'official'
                xh, yh = (h - 1, w - 1) if edge == "official" else (w - 2, h - 2)
                m = (x >= 1) & (x <= xh) & (y >= 1) & (y <= yh)
                m[:, :1], m[:, -1:], m[:, :, :1], m[:, :, -1:] = False, False, False, False
            out[b, i] = (sim * m)[0]
    return out


def test_difference_volume_identity_pose_has_zero_minimum():
    torch.manual_seed(1)
    B, h, w = 2, 12, 20
    feats = torch.rand(B, 8, h, w)
    K = g.scale_intrinsics(_K(B, 4 * h, 4 * w), 0.25, 0.25)
    bins = g.depth_bins_sid(3.5, 80.0, 6)
    vol, valid = match_features(feats, feats, torch.eye(4).expand(B, 4, 4), K, torch.linalg.inv(K), bins,
                                "difference")
    inner = valid.all(1)
    assert inner[:, 2:-2, 2:-2].all() and not inner[:, :2].any()
    assert vol.amin(1)[inner].abs().max().item() < 1e-5
    # and a shifted lookup does not match anywhere near as well
    vol2, _ = match_features(feats, feats.roll(3, -1), torch.eye(4).expand(B, 4, 4), K, torch.linalg.inv(K), bins,
                             "difference")
    assert vol2.amin(1)[inner].mean().item() > 0.1


def test_encoder_identity_pose_same_frame_difference_volume(model):
    m = build_model(_params(cost_volume_mode="difference"), H, W, with_mono=False).eval()
    img = torch.rand(2, 3, H, W)
    with torch.no_grad():
        out = m.forward_multi(img, img, torch.eye(4).expand(2, 4, 4), _K(2), torch.linalg.inv(_K(2)))
    conf = out["confidence"][:, 0].bool()
    assert conf.float().mean() > 0.5
    assert out["cost_volume"].amin(1)[conf].abs().max().item() < 1e-4


@pytest.mark.parametrize("mode", ["dot", "difference"])
def test_vectorised_volume_equals_loop(mode):
    torch.manual_seed(2)
    B, C, h, w = 2, 5, 10, 14
    cur, look = torch.rand(B, C, h, w), torch.rand(B, C, h, w)
    K = g.scale_intrinsics(_K(B, 4 * h, 4 * w), 0.25, 0.25)
    T = _pose(B)
    bins = g.depth_bins_sid(3.5, 80.0, 7)
    grid = g.project_depth_bins(bins, K, T, torch.linalg.inv(K), h, w)
    got = plane_sweep(cur, look, grid, mode) * valid_mask(grid, "manydepth")
    torch.testing.assert_close(got, _loop_volume(cur, look, T, K, bins, mode, "manydepth"), atol=1e-5, rtol=1e-4)


@pytest.mark.parametrize("edge", ["fixed", "official"])
def test_high_level_volume_equals_loop(edge):
    torch.manual_seed(3)
    B, C, h, w = 2, 6, 8, 24
    cur, look = torch.rand(B, C, h, w), torch.rand(B, C, h, w)
    K = g.scale_intrinsics(_K(B, 8 * h, 8 * w), 0.125, 0.125)
    T, bins = _pose(B), g.depth_bins_sid(3.5, 80.0, 5)
    got = high_level_volume(cur, look, T, K, torch.linalg.inv(K), bins, edge)
    torch.testing.assert_close(got, _loop_volume(cur, look, T, K, bins, "dot", edge), atol=1e-5, rtol=1e-4)
    if edge == "official":  # the swapped mask keeps only columns x <= h-1: the right part is zero
        assert got[..., h:].abs().sum() == 0 and got[..., 1:h - 1].abs().sum() > 0


def test_zero_pose_mask_zeroes_volume(model):
    torch.manual_seed(4)
    img, look = torch.rand(2, 3, H, W), torch.rand(2, 3, H, W)
    K, T = _K(2), _pose(2)
    with torch.no_grad():
        out = model.forward_multi(img, look, T, K, torch.linalg.inv(K), zero_pose=torch.tensor([True, False]),
                                  need_hl=True)
        zeroT = model.forward_multi(img, look, T * torch.tensor([0.0, 1.0])[:, None, None], K, torch.linalg.inv(K))
    assert out["cost_volume"][0].abs().sum() == 0 and out["confidence"][0].sum() == 0
    assert out["cost_volume"][1].abs().sum() > 0 and out["confidence"][1].sum() > 0
    assert out["hl_cost_volume"][0].abs().sum() > 0  # the high-level volume keeps the un-zeroed pose
    torch.testing.assert_close(zeroT["cost_volume"][0], torch.zeros_like(zeroT["cost_volume"][0]))


def test_static_camera_replaces_lookup(model):
    img, look = torch.rand(2, 3, H, W), torch.rand(2, 3, H, W)
    K, T = _K(2), _pose(2)
    with torch.no_grad():
        a = model.forward_multi(img, look, T, K, torch.linalg.inv(K), static_camera=torch.tensor([True, True]))
        b = model.forward_multi(img, img, T, K, torch.linalg.inv(K))
    torch.testing.assert_close(a[("disp", 0)], b[("disp", 0)])


def test_single_frame_reuses_the_current_features_exactly(model):
    """Single-frame inference passes the current frame as its own lookup; reusing its features (same
    object) must equal encoding the lookup again (a copy)."""
    img = torch.rand(2, 3, H, W)
    K, T = _K(2), _pose(2)
    with torch.no_grad():
        reused = model.forward_multi(img, img, T, K, torch.linalg.inv(K))
        encoded = model.forward_multi(img, img.clone(), T, K, torch.linalg.inv(K))
    for key in (("disp", 0), "cost_volume"):
        torch.testing.assert_close(reused[key], encoded[key], atol=0, rtol=0)


# ---------------------------------------------------------------------------------------------- networks

def test_output_shapes_and_gradients():
    torch.manual_seed(5)
    m = build_model(_params(), H, W, with_mono=True).train()
    img, look = torch.rand(2, 3, H, W), torch.rand(2, 3, H, W)
    out = m.forward_multi(img, look, _pose(2), _K(2), torch.linalg.inv(_K(2)), need_hl=True)
    for s in range(4):
        assert out[("disp", s)].shape == (2, 1, H // 2 ** s, W // 2 ** s)
        d = out[("depth", s)]
        assert ((d >= 0.1 - 1e-4) & (d <= 80 + 1e-3)).all()
    assert out["cost_volume"].shape == (2, 8, H // 4, W // 4) and not out["cost_volume"].requires_grad
    assert out["hl_cost_volume"].shape == (2, 4, H // 8, W // 8) and out["hl_cost_volume"].requires_grad
    out["hl_cost_volume"].mean().backward()
    assert m.encoder.layer2[0].conv1.weight.grad.abs().sum() > 0  # L_cv reaches layer 2 ...
    assert m.encoder.reduce_conv[0].weight.grad.abs().sum() > 0
    assert m.encoder.layer3[0].conv1.weight.grad is None  # ... but not beyond


def test_predict_pose_both_pairs_in_one_call(model):
    torch.manual_seed(6)
    prev, cur, nxt = (torch.rand(2, 3, H, W) for _ in range(3))
    with torch.no_grad():
        aa_p, t_p, T_p = model.predict_pose(prev, cur)
        aa_n, t_n, T_n = model.predict_pose(nxt, cur, previous=False)
        aa, t, T = model.predict_pose(torch.cat([prev, nxt]), torch.cat([cur, cur]),
                                      previous=torch.tensor([True, True, False, False]))
    assert aa.shape == (4, 2, 1, 3) and T.shape == (4, 4, 4)
    torch.testing.assert_close(T, torch.cat([T_p, T_n]), atol=1e-6, rtol=1e-5)
    expected = g.transformation_from_parameters(aa_p[:, 0], t_p[:, 0], invert=True)
    torch.testing.assert_close(T_p, expected)


def test_pretrained_conv1_duplicated_and_halved(tmp_path):
    torch.manual_seed(7)
    ref = ResnetEncoder(18).encoder
    torch.save(ref.state_dict(), tmp_path / "resnet18.pth")
    pose = ResnetEncoder(18, 2, str(tmp_path / "resnet18.pth")).eval()
    torch.testing.assert_close(pose.encoder.conv1.weight, torch.cat([ref.conv1.weight] * 2, 1) / 2)
    x = torch.rand(1, 3, 64, 64)
    mono = ResnetEncoder(18, 1, str(tmp_path / "resnet18.pth")).eval()
    with torch.no_grad():  # a stack of two identical frames gives the ImageNet network's response
        torch.testing.assert_close(pose(torch.cat([x, x], 1))[-1], mono(x)[-1], atol=1e-4, rtol=1e-4)
    with pytest.raises(UserError, match="never downloaded"):
        ResnetEncoder(18, 1, str(tmp_path / "absent.pth"))


def test_model_init_imagenet_reads_the_file_random_does_not(tmp_path):
    """`model.init: imagenet` starts every encoder from the file; a missing file says where torchvision has it."""
    torch.manual_seed(7)
    ref = ResnetEncoder(18).encoder
    torch.save(ref.state_dict(), tmp_path / "resnet18.pth")
    m = build_model(_params(init="imagenet", pretrained_path=str(tmp_path / "resnet18.pth")), H, W, with_mono=True)
    torch.testing.assert_close(m.mono_encoder.encoder.conv1.weight, ref.conv1.weight)
    torch.testing.assert_close(m.pose_encoder.encoder.layer4[1].conv2.weight, ref.layer4[1].conv2.weight)
    torch.manual_seed(7)  # the same seed, random init: the file is not read
    r = build_model(_params(), H, W, with_mono=True)
    assert not torch.equal(r.mono_encoder.encoder.conv1.weight, ref.conv1.weight)
    with pytest.raises(UserError, match=r"model.init is 'imagenet' but model.pretrained_path '.*absent.pth' does "
                                        r"not exist; it is torchvision's published ImageNet ResNet-18 weights"):
        build_model(_params(init="imagenet", pretrained_path=str(tmp_path / "absent.pth")), H, W, with_mono=False)


def test_bf16_autocast_channels_last_close_to_fp32():
    torch.manual_seed(8)
    m = build_model(_params(), H, W, with_mono=True).eval()
    img, look = torch.rand(2, 3, H, W), torch.rand(2, 3, H, W)
    K, T = _K(2), _pose(2)
    with torch.no_grad():
        ref = m.forward_multi(img, look, T, K, torch.linalg.inv(K), need_hl=True)
        m_cl = m.to(memory_format=torch.channels_last)
        cl = [x.contiguous(memory_format=torch.channels_last) for x in (img, look)]
        with torch.autocast("cpu", dtype=torch.bfloat16):
            got = m_cl.forward_multi(cl[0], cl[1], T, K, torch.linalg.inv(K), need_hl=True)
            mono = m_cl.forward_mono(cl[0])
            _, _, T_bf = m_cl.predict_pose(cl[1], cl[0])
    assert got[("disp", 0)].dtype == torch.float32 and T_bf.dtype == torch.float32
    assert torch.isfinite(mono[("depth", 0)]).all()
    rel = (got[("depth", 0)] - ref[("depth", 0)]).abs() / ref[("depth", 0)]
    assert rel.mean().item() < 0.05
    assert (got["hl_cost_volume"] - ref["hl_cost_volume"]).abs().mean() < 0.05 * ref["hl_cost_volume"].abs().mean()


# ---------------------------------------------------------------------------------------------- checkpoints

def _parse_tsv(path: Path) -> dict[str, dict[str, tuple[tuple[int, ...], str]]]:
    files: dict[str, dict] = {}
    current = None
    for line in path.read_text().splitlines():
        if line.startswith("## "):
            current = files.setdefault(line.split()[1], {})
        elif line and not line.startswith("#"):
            name, shape, dtype = line.split("\t")
            current[name] = (tuple(int(n) for n in re.findall(r"\d+", shape)), dtype)
    return files


def _state_signature(state: dict) -> dict[str, tuple[tuple[int, ...], str]]:
    return {k: (tuple(v.shape), str(v.dtype).removeprefix("torch.")) for k, v in state.items() if torch.is_tensor(v)}


@pytest.mark.skipif(not TSV.is_file(), reason="reference key listing not available")
def test_state_dicts_match_manydepth_key_listing():
    reference = _parse_tsv(TSV)
    assert set(reference) == {"encoder.pth", "depth.pth", "pose_encoder.pth", "pose.pth", "mono_encoder.pth",
                              "mono_depth.pth"}
    m = build_model(_params(num_depth_bins=96, hl_num_bins=64), 192, 640, with_mono=True)
    for name, expected in reference.items():
        got = _state_signature(getattr(m, name.removesuffix(".pth")).state_dict())
        assert got == expected, f"{name}: differs in {sorted(set(got) ^ set(expected))[:5]}"


@pytest.fixture(scope="module")
def saved(model, module_tmp):
    folder = module_tmp.mktemp("weights") / "w"
    save_weights_folder(model, folder, H, W)
    return folder


def _copy(folder: Path, dest: Path, skip: tuple[str, ...] = ()) -> Path:
    dest.mkdir()
    for f in folder.iterdir():
        if f.name not in skip:
            shutil.copy(f, dest / f.name)
    return dest


def test_save_writes_exact_state_and_round_trips(model, saved):
    enc = torch.load(saved / "encoder.pth", weights_only=True)
    assert (enc["height"], enc["width"], enc["min_depth_bin"], enc["max_depth_bin"]) == (H, W, 3.5, 80.0)
    assert _state_signature(enc) == _state_signature(model.encoder.state_dict())
    assert sorted(f.name for f in saved.iterdir()) == ["depth.pth", "encoder.pth", "model.json", "mono_depth.pth",
                                                       "mono_encoder.pth", "pose.pth", "pose_encoder.pth"]
    loaded = load_weights_folder(saved).eval()
    img, look, K, T = torch.rand(2, 3, H, W), torch.rand(2, 3, H, W), _K(2), _pose(2)
    with torch.no_grad():
        a = model.forward_multi(img, look, T, K, torch.linalg.inv(K), need_hl=True)
        b = loaded.forward_multi(img, look, T, K, torch.linalg.inv(K), need_hl=True)
        pa, pb = model.predict_pose(look, img)[2], loaded.predict_pose(look, img)[2]
        ma, mb = model.forward_mono(img), loaded.forward_mono(img)
    for key in [("depth", 0), ("depth", 3), "cost_volume", "hl_cost_volume"]:
        torch.testing.assert_close(a[key], b[key], atol=0, rtol=0)
    torch.testing.assert_close(pa, pb, atol=0, rtol=0)
    torch.testing.assert_close(ma[("disp", 0)], mb[("disp", 0)], atol=0, rtol=0)


def test_load_infers_architecture_and_tolerates_extras(saved, tmp_path):
    # a foreign (plain Manydepth / authors') folder: no model.json, no mono files, an extra buffer group
    folder = _copy(saved, tmp_path / "foreign", skip=("model.json", "mono_encoder.pth", "mono_depth.pth"))
    enc = torch.load(folder / "encoder.pth", weights_only=True)
    enc["backprojector_high_level.ones"] = torch.ones(64, 1, 40 * 72)
    torch.save(enc, folder / "encoder.pth")
    with pytest.raises(UserError, match="model.json"):
        load_weights_folder(folder)
    p = _params(num_depth_bins=32, min_depth_bin=0.5, cost_volume_mode="difference")
    loaded = load_weights_folder(folder, p)
    assert loaded.mono_encoder is None
    assert (loaded.height, loaded.width, loaded.params.num_depth_bins) == (H, W, 8)  # from the files
    assert loaded.params.min_depth_bin == 3.5 and loaded.params.cost_volume_mode == "difference"
    with pytest.raises(UserError, match="mono"):
        loaded.forward_mono(torch.rand(1, 3, H, W))


def test_wrong_shaped_key_is_named(saved, tmp_path):
    folder = _copy(saved, tmp_path / "bad")
    state = torch.load(folder / "depth.pth", weights_only=True)
    state["decoder.10.conv.weight"] = torch.zeros(1, 8, 3, 3)
    del state["decoder.11.conv.bias"]
    torch.save(state, folder / "depth.pth")
    with pytest.raises(UserError) as err:
        load_weights_folder(folder)
    msg = str(err.value)
    assert "decoder.10.conv.weight" in msg and "(1, 8, 3, 3)" in msg and "depth.pth" in msg
    assert "missing: decoder.11.conv.bias" in msg
    (folder / "mono_depth.pth").unlink()
    with pytest.raises(UserError, match="only one of"):
        load_weights_folder(folder)


def test_missing_folder_and_files(tmp_path):
    with pytest.raises(UserError, match=r"nowhere.*encoder\.pth"):
        load_weights_folder(tmp_path / "nowhere")
    (tmp_path / "encoder.pth").write_bytes(b"not a torch file")
    for name in ("depth.pth", "pose_encoder.pth", "pose.pth"):
        torch.save({}, tmp_path / name)
    with pytest.raises(UserError, match="cannot read weights file .*encoder.pth"):
        load_weights_folder(tmp_path, _params())


def test_build_model_rejects_bad_size():
    with pytest.raises(UserError, match="multiple of 32"):
        build_model(_params(), 60, 96, with_mono=False)
    with pytest.raises(UserError, match="at least 64"):
        build_model(_params(), 32, 96, with_mono=False)
    with pytest.raises(UserError, match="min_depth_bin"):
        build_model(dataclasses.replace(_params(), min_depth_bin=90.0), 64, 96, with_mono=False)


def test_conv3x3_is_reflection_padded():
    """monodepth2's Conv3x3: border rows/columns mirrored (without the edge), not zero-padded."""
    from syn2real.models.decoders import Conv3x3

    conv = Conv3x3(3, 4)
    x = torch.rand(2, 3, 5, 7)
    mirrored = torch.cat([x[..., 1:2, :], x, x[..., -2:-1, :]], -2)
    mirrored = torch.cat([mirrored[..., 1:2], mirrored, mirrored[..., -2:-1]], -1)
    expected = F.conv2d(mirrored, conv.conv.weight, conv.conv.bias)
    torch.testing.assert_close(conv(x), expected, atol=1e-6, rtol=1e-6)
    assert not torch.allclose(conv(x), F.conv2d(x, conv.conv.weight, conv.conv.bias, padding=1))
    assert set(conv.state_dict()) == {"conv.weight", "conv.bias"}  # Manydepth's key names


def test_chunked_sweep_equals_single_pass(monkeypatch):
    import syn2real.models.matching as matching

    torch.manual_seed(9)
    cur, look = torch.rand(2, 4, 6, 10), torch.rand(2, 4, 6, 10)
    K = g.scale_intrinsics(_K(2, 24, 40), 0.25, 0.25)
    grid = g.project_depth_bins(g.depth_bins_sid(3.5, 80.0, 7), K, _pose(2), torch.linalg.inv(K), 6, 10)
    whole = plane_sweep(cur, look, grid, "difference")
    monkeypatch.setattr(matching, "MAX_SWEEP_ELEMENTS", 2 * 4 * 6 * 10 * 3)  # 3 bins per chunk
    torch.testing.assert_close(matching.plane_sweep(cur, look, grid, "difference"), whole, atol=0, rtol=0)
