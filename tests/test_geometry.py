"""Geometry: hand-computed projections, identity warps, Rodrigues cross-checks, SID bins, gradients."""

from __future__ import annotations

import math

import pytest
import torch
import torch.nn.functional as F

from syn2real import geometry as g


def _K(fx: float, fy: float, cx: float, cy: float, batch: int = 1, dtype=torch.float32) -> torch.Tensor:
    K = torch.eye(4, dtype=dtype)
    K[0, 0], K[1, 1], K[0, 2], K[1, 2] = fx, fy, cx, cy
    return K.expand(batch, 4, 4).clone()


def _pose(aa, t, dtype=torch.float32) -> torch.Tensor:
    return g.transformation_from_parameters(torch.tensor([aa], dtype=dtype), torch.tensor([t], dtype=dtype))


def test_backproject_hand_point():
    K = _K(50.0, 40.0, 24.0, 8.0)
    depth = torch.full((1, 1, 16, 48), 2.0)
    depth[0, 0, 3, 30] = 5.0
    pts = g.backproject(depth, torch.linalg.inv(K))
    assert pts.shape == (1, 4, 16 * 48)
    p = pts[0, :, 3 * 48 + 30]
    expected = torch.tensor([(30 - 24.0) / 50.0 * 5.0, (3 - 8.0) / 40.0 * 5.0, 5.0, 1.0])
    torch.testing.assert_close(p, expected)


def test_project_hand_point():
    # fx=fy=4, cx=3.5, cy=1.5; X=(1, .5, 2) moved by t=(.5, 0, 2) -> (1.5, .5, 4) -> (u, v) = (5, 2)
    H, W = 4, 8
    points = torch.zeros(1, 4, H * W)
    points[0, :, :] = torch.tensor([0.0, 0.0, 1.0, 1.0])[:, None]
    points[0, :, 5] = torch.tensor([1.0, 0.5, 2.0, 1.0])
    T = _pose([0.0, 0.0, 0.0], [0.5, 0.0, 2.0])
    grid = g.project(points, _K(4.0, 4.0, 3.5, 1.5), T, H, W)
    assert grid.shape == (1, H, W, 2)
    x, y = grid[0, 0, 5]  # point 5 is row 0, column 5 of the output grid
    assert x.item() == pytest.approx((5.0 / (W - 1) - 0.5) * 2, abs=1e-6)
    assert y.item() == pytest.approx((2.0 / (H - 1) - 0.5) * 2, abs=1e-6)


def test_identity_pose_warp_returns_source():
    torch.manual_seed(0)
    B, H, W = 2, 24, 40
    K = _K(0.58 * W, 1.92 * H, 0.5 * W, 0.5 * H, B)  # KITTI-like normalised intrinsics
    image = torch.rand(B, 3, H, W)
    depth = torch.full((B, 1, H, W), 7.5)
    T = torch.eye(4).expand(B, 4, 4)
    warped = g.warp(image, depth, T, K, torch.linalg.inv(K))
    torch.testing.assert_close(warped, image, atol=1e-5, rtol=0)


def test_pure_translation_shifts_by_disparity():
    # moving the camera by -b along x shifts a fronto-parallel plane at depth z by fx*b/z pixels
    H, W, fx, z = 8, 32, 16.0, 4.0
    image = torch.arange(W, dtype=torch.float32).expand(1, 1, H, W).clone()
    T = _pose([0, 0, 0], [-1.0, 0, 0])  # X_src = X_tgt - (1, 0, 0): u_src = u - fx / z = u - 4
    K = _K(fx, fx, W / 2, H / 2)
    warped = g.warp(image, torch.full((1, 1, H, W), z), T, K, torch.linalg.inv(K))
    torch.testing.assert_close(warped[0, 0, :, 4:], image[0, 0, :, :-4], atol=1e-4, rtol=0)


def test_axisangle_matches_matrix_exp_and_round_trips():
    torch.manual_seed(1)
    direction = torch.nn.functional.normalize(torch.randn(16, 3, dtype=torch.float64), dim=-1)
    aa = direction * torch.linspace(0.0, 2.5, 16, dtype=torch.float64)[:, None]  # log map ill-posed near pi
    R = g.axisangle_to_matrix(aa)
    x, y, z = aa.unbind(-1)
    zero = torch.zeros_like(x)
    skew = torch.stack([zero, -z, y, z, zero, -x, -y, x, zero], -1).view(-1, 3, 3)
    # monodepth2 divides by (angle + 1e-7), a relative error of ~1e-7 that we keep for fidelity
    torch.testing.assert_close(R[:, :3, :3], torch.linalg.matrix_exp(skew), atol=1e-6, rtol=1e-6)
    torch.testing.assert_close(R[:, 3], torch.tensor([0.0, 0, 0, 1], dtype=torch.float64).expand(16, 4))
    torch.testing.assert_close(g.matrix_to_axisangle(R), aa, atol=1e-6, rtol=1e-6)


def test_axisangle_known_rotation():
    R = g.axisangle_to_matrix(torch.tensor([[0.0, 0.0, math.pi / 2]]))[0, :3, :3]
    torch.testing.assert_close(R @ torch.tensor([1.0, 0, 0]), torch.tensor([0.0, 1, 0]), atol=1e-6, rtol=0)


def test_transformation_invert_and_per_sample_invert():
    torch.manual_seed(2)
    aa, t = torch.randn(3, 1, 3) * 0.3, torch.randn(3, 1, 3)
    fwd = g.transformation_from_parameters(aa, t, invert=False)
    inv = g.transformation_from_parameters(aa, t, invert=True)
    torch.testing.assert_close(inv @ fwd, torch.eye(4).expand(3, 4, 4), atol=1e-5, rtol=0)
    # monodepth2: forward = translate(t) @ R
    torch.testing.assert_close(fwd[:, :3, 3], t[:, 0])
    mixed = g.transformation_from_parameters(aa, t, invert=torch.tensor([True, False, True]))
    torch.testing.assert_close(mixed, torch.stack([inv[0], fwd[1], inv[2]]))


def test_sid_bins():
    bins = g.depth_bins_sid(3.5, 80.0, 96)
    assert bins.shape == (96,)
    assert bins[0].item() == pytest.approx(3.5, rel=1e-6) and bins[-1].item() == pytest.approx(80.0, rel=1e-6)
    ratios = bins[1:] / bins[:-1]
    torch.testing.assert_close(ratios, torch.full_like(ratios, (80 / 3.5) ** (1 / 95)))
    with pytest.raises(ValueError):
        g.depth_bins_sid(5.0, 1.0, 8)


def test_disp_to_depth_ends():
    scaled, depth = g.disp_to_depth(torch.tensor([0.0, 1.0]), 0.1, 80.0)
    torch.testing.assert_close(depth, torch.tensor([80.0, 0.1]))
    torch.testing.assert_close(scaled * depth, torch.ones(2))


def test_scale_intrinsics_and_inverse():
    K = _K(100.0, 90.0, 48.0, 16.0, 2)
    Ks = g.scale_intrinsics(K, 0.25, 0.5)
    assert Ks[0, 0, 0].item() == 25.0 and Ks[0, 0, 2].item() == 12.0 and Ks[0, 1, 1].item() == 45.0
    assert Ks[0, 1, 2].item() == 8.0 and Ks[0, 2, 2].item() == 1.0
    torch.testing.assert_close(g.scale_inv_intrinsics(torch.linalg.inv(K), 0.25, 0.5), torch.linalg.inv(Ks))


def test_project_depth_bins_equals_per_bin_projection():
    torch.manual_seed(3)
    B, h, w = 2, 6, 10
    K = _K(8.0, 8.0, 5.0, 3.0, B)
    T = g.transformation_from_parameters(torch.randn(B, 1, 3) * 0.05, torch.randn(B, 1, 3) * 0.3)
    bins = g.depth_bins_sid(1.0, 20.0, 5)
    grids = g.project_depth_bins(bins, K, T, torch.linalg.inv(K), h, w)
    for i, d in enumerate(bins):
        ref = g.project(g.backproject(torch.full((B, 1, h, w), d.item()), torch.linalg.inv(K)), K, T, h, w)
        torch.testing.assert_close(grids[:, i], ref, atol=1e-5, rtol=1e-5)


def test_warp_gradcheck():
    torch.manual_seed(4)
    H, W = 4, 5
    K = _K(4.0, 4.0, 2.0, 1.5, dtype=torch.float64)
    inv_K = torch.linalg.inv(K)
    image = torch.rand(1, 2, H, W, dtype=torch.float64, requires_grad=True)
    depth = (2.0 + torch.rand(1, 1, H, W, dtype=torch.float64)).requires_grad_()
    T = _pose([0.01, 0.02, 0.0], [0.13, 0.05, 0.07], dtype=torch.float64).requires_grad_()
    assert torch.autograd.gradcheck(lambda i, d, t: g.warp(i, d, t, K, inv_K), (image, depth, T))


def test_geometry_stays_fp32_under_bf16_autocast():
    torch.manual_seed(5)
    B, H, W = 1, 16, 192
    K = _K(120.0, 120.0, 96.0, 8.0, B)
    image, depth = torch.rand(B, 3, H, W), 5 + torch.rand(B, 1, H, W)
    T = _pose([0.0, 0.01, 0.0], [0.2, 0.0, 0.5])
    ref = g.warp(image, depth, T, K, torch.linalg.inv(K))
    with torch.autocast("cpu", dtype=torch.bfloat16):
        got = g.warp(image, depth, T, K, torch.linalg.inv(K))
        grid = g.project_depth_bins(torch.tensor([5.0, 50.0]), K, T, torch.linalg.inv(K), H, W)
    assert got.dtype == torch.float32 and grid.dtype == torch.float32
    # a bf16 matmul would move pixels by up to ~0.5 px at this width; we require fp32 agreement
    torch.testing.assert_close(got, ref, atol=1e-5, rtol=0)
    assert F.l1_loss(got, ref).item() < 1e-6
