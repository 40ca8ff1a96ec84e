"""Self-supervised losses of the day model: photometric, auto-mask, smoothness, consistency, velocity."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from syn2real.losses import (
    automask,
    consistency_loss,
    edge_aware_smoothness,
    matching_mask,
    min_reprojection,
    multi_frame_masks,
    photometric_error,
    reprojection_loss,
    smoothness_weight,
    ssim,
    velocity_loss,
)
from syn2real.losses.photometric import SSIM_C1, SSIM_C2
from syn2real.train.compiling import compiled_or_eager


def _ssim_numpy(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Independent per-pixel SSIM dissimilarity with explicit 3x3 windows over reflection padding."""
    xp, yp = np.pad(x, 1, mode="reflect"), np.pad(y, 1, mode="reflect")
    out = np.zeros_like(x)
    for i in range(x.shape[0]):
        for j in range(x.shape[1]):
            a, b = xp[i : i + 3, j : j + 3].ravel(), yp[i : i + 3, j : j + 3].ravel()
            ma, mb = a.mean(), b.mean()
            va, vb, cov = a.var(), b.var(), ((a - ma) * (b - mb)).mean()
            s = (2 * ma * mb + SSIM_C1) * (2 * cov + SSIM_C2) / ((ma**2 + mb**2 + SSIM_C1) * (va + vb + SSIM_C2))
            out[i, j] = np.clip((1 - s) / 2, 0, 1)
    return out


def test_ssim_identical_images_is_zero() -> None:
    x = torch.rand(2, 3, 8, 12, generator=torch.Generator().manual_seed(0))
    assert ssim(x, x).abs().max() < 1e-6
    assert photometric_error(x, x).abs().max() < 1e-6


def test_ssim_constant_offset_matches_formula() -> None:
    x = torch.full((1, 3, 6, 7), 0.3, dtype=torch.float64)
    y = x + 0.2
    # Constant images: zero variance, so SSIM = (2 mu_x mu_y + C1) / (mu_x^2 + mu_y^2 + C1).
    expected = (1 - (2 * 0.3 * 0.5 + SSIM_C1) / (0.3**2 + 0.5**2 + SSIM_C1)) / 2
    torch.testing.assert_close(ssim(x, y), torch.full_like(x, expected))
    photo = photometric_error(x, y, ssim_weight=0.85)
    torch.testing.assert_close(photo, torch.full((1, 1, 6, 7), 0.85 * expected + 0.15 * 0.2, dtype=torch.float64))


def test_ssim_matches_independent_windowed_formula() -> None:
    g = torch.Generator().manual_seed(1)
    x = torch.rand(1, 1, 5, 6, generator=g, dtype=torch.float64)
    y = torch.rand(1, 1, 5, 6, generator=g, dtype=torch.float64)
    expected = _ssim_numpy(x[0, 0].numpy(), y[0, 0].numpy())
    np.testing.assert_allclose(ssim(x, y)[0, 0].numpy(), expected, rtol=1e-10, atol=1e-12)


def test_photometric_gradcheck() -> None:
    g = torch.Generator().manual_seed(2)
    pred = torch.rand(1, 3, 4, 5, generator=g, dtype=torch.float64, requires_grad=True)
    target = torch.rand(1, 3, 4, 5, generator=g, dtype=torch.float64)
    assert torch.autograd.gradcheck(lambda p: photometric_error(p, target), (pred,))


def test_min_reprojection_picks_per_pixel_minimum() -> None:
    errors = torch.tensor([[[[0.2, 0.9]], [[0.4, 0.3]]]])  # (1, 2, 1, 2)
    torch.testing.assert_close(min_reprojection(errors), torch.tensor([[[[0.2, 0.3]]]]))


def test_automask_picks_identity_when_smaller() -> None:
    reprojection = torch.tensor([[[[0.2, 0.5, 0.4]], [[0.4, 0.6, 0.4]]]])
    identity = torch.tensor([[[[0.3, 0.1, 0.4]], [[0.9, 0.7, 0.8]]]])
    mask, combined = automask(reprojection, identity, noise_std=0.0)
    # Pixel 0: 0.2 < 0.3 keep; pixel 1: identity 0.1 wins; pixel 2: a tie goes to reprojection.
    torch.testing.assert_close(mask, torch.tensor([[[[1.0, 0.0, 1.0]]]]))
    torch.testing.assert_close(combined, torch.tensor([[[[0.2, 0.1, 0.4]]]]))


def test_automask_noise_is_deterministic_given_generator() -> None:
    reprojection = torch.full((2, 2, 4, 4), 0.5)
    identity = torch.full((2, 2, 4, 4), 0.5)
    first = automask(reprojection, identity, generator=torch.Generator().manual_seed(3))
    second = automask(reprojection, identity, generator=torch.Generator().manual_seed(3))
    torch.testing.assert_close(first, second)
    assert 0 < first[0].mean() < 1  # exact ties are broken both ways
    assert (first[1] - 0.5).abs().max() < 1e-4


def test_reprojection_loss_masked_mean() -> None:
    reprojection = torch.tensor([[[[0.2, 0.5]], [[0.4, 0.6]]]])
    identity = torch.tensor([[[[0.3, 0.1]], [[0.9, 0.7]]]])
    loss = reprojection_loss(reprojection, identity, noise_std=0.0)
    torch.testing.assert_close(loss, torch.tensor(0.2 / (1 + 1e-7)))
    # Manydepth multi-frame: no auto-mask, an explicit mask instead.
    loss = reprojection_loss(reprojection, mask=torch.tensor([[[[0.0, 1.0]]]]))
    torch.testing.assert_close(loss, torch.tensor(0.5 / (1 + 1e-7)))


def test_smoothness_of_constant_disparity_is_zero() -> None:
    disp = torch.full((2, 1, 6, 8), 0.3)
    image = torch.rand(2, 3, 6, 8, generator=torch.Generator().manual_seed(4))
    assert edge_aware_smoothness(disp, image).item() == pytest.approx(0.0, abs=1e-7)


@pytest.mark.parametrize("width", [5, 8])
def test_smoothness_of_ramp(width: int) -> None:
    height = 4
    disp = torch.arange(1, width + 1, dtype=torch.float64).expand(1, 1, height, width)
    flat = torch.full((1, 3, height, width), 0.5, dtype=torch.float64)
    # Normalised by its mean (W+1)/2 the ramp steps by 2/(W+1) along x and not at all along y.
    expected_flat = 2 / (width + 1)
    assert edge_aware_smoothness(disp, flat).item() == pytest.approx(expected_flat, rel=1e-6)
    edge = flat.clone()
    edge[..., 2:] += 1.0  # one image edge between columns 1 and 2: that step is weighted e^-1
    expected_edge = expected_flat * ((width - 2) + math.exp(-1)) / (width - 1)
    assert edge_aware_smoothness(disp, edge).item() == pytest.approx(expected_edge, rel=1e-6)


def test_smoothness_is_scale_invariant_and_weight_halves() -> None:
    disp = torch.rand(1, 1, 6, 8, generator=torch.Generator().manual_seed(5)) + 0.1
    image = torch.rand(1, 3, 6, 8, generator=torch.Generator().manual_seed(6))
    torch.testing.assert_close(edge_aware_smoothness(disp, image), edge_aware_smoothness(3 * disp, image))
    assert smoothness_weight(0) == 1e-3 and smoothness_weight(3) == 1e-3 / 8


def test_matching_mask_follows_manydepth_threshold() -> None:
    mono = torch.full((1, 1, 1, 5), 10.0)
    matching = torch.tensor([[[[10.0, 25.0, 4.0, 19.0, 5.5]]]])
    # relative gaps: 0, 1.5 (too far), 1.5 the other way (too near), 0.9, 0.82
    torch.testing.assert_close(matching_mask(mono, matching), torch.tensor([[[[1.0, 0.0, 0.0, 1.0, 1.0]]]]))


def test_multi_frame_masks_partition_pixels() -> None:
    matching = torch.tensor([[[[1.0, 0.0, 1.0, 1.0]]]])
    confidence = torch.tensor([[[[1.0, 1.0, 0.0, 1.0]]]])
    reproj, consist = multi_frame_masks(matching, confidence)
    torch.testing.assert_close(reproj, torch.tensor([[[[1.0, 0.0, 0.0, 1.0]]]]))
    torch.testing.assert_close(reproj + consist, torch.ones_like(reproj))
    reproj, consist = multi_frame_masks(matching, confidence, augmented=torch.ones(1, 1, 1, 1))
    assert reproj.sum() == 0 and consist.sum() == 4


def test_consistency_loss_value_and_no_teacher_gradient() -> None:
    multi = torch.tensor([[[[2.0, 5.0, 7.0, 1.0]]]], requires_grad=True)
    mono = torch.tensor([[[[3.0, 5.0, 4.0, 9.0]]]], requires_grad=True)
    mask = torch.tensor([[[[1.0, 1.0, 0.0, 1.0]]]])
    loss = consistency_loss(multi, mono, mask)
    assert loss.item() == pytest.approx((1 + 0 + 0 + 8) / 4)
    loss.backward()
    assert mono.grad is None
    torch.testing.assert_close(multi.grad, torch.tensor([[[[-0.25, 0.0, 0.0, -0.25]]]]))


def test_velocity_loss_known_value_and_gradient_at_rest() -> None:
    t_pred = torch.tensor([[3.0, 4.0, 0.0], [1.0, 0.0, 0.0]], requires_grad=True)
    t_gt = torch.tensor([[0.0, 0.0, 2.0], [0.0, 0.0, 1.0]])
    assert velocity_loss(t_pred, t_gt).item() == pytest.approx(1.5)
    velocity_loss(t_pred, t_gt).backward()
    torch.testing.assert_close(t_pred.grad[0], torch.tensor([0.3, 0.4, 0.0]))  # 0.5 * unit vector
    still = torch.zeros(2, 3, requires_grad=True)
    velocity_loss(still, torch.zeros(2, 3)).backward()
    assert torch.isfinite(still.grad).all()


def test_compiled_photometric_error_matches_eager_values_and_gradients() -> None:
    g = torch.Generator().manual_seed(7)
    pred = torch.rand(2, 3, 12, 20, generator=g)
    target = torch.rand(2, 3, 12, 20, generator=g)
    fused = compiled_or_eager(photometric_error, True)
    grads = []
    for fn in (photometric_error, fused):
        x = pred.clone().requires_grad_()
        out = fn(x, target, 0.85)
        (out * torch.linspace(0, 1, out.numel()).view_as(out)).sum().backward()
        grads.append((out.detach(), x.grad))
    (eager, eager_grad), (compiled, compiled_grad) = grads
    assert torch.allclose(compiled, eager, atol=1e-5)
    assert torch.allclose(compiled_grad, eager_grad, atol=1e-5)
    assert compiled_grad.abs().sum() > 0


def test_compile_failure_falls_back_to_eager_with_a_warning(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken_compile(fn, **kwargs):
        def call(*args, **kw):
            raise RuntimeError("no C++ compiler found")
        return call

    monkeypatch.setattr(torch, "compile", broken_compile)
    fn = compiled_or_eager(photometric_error, True)
    x, y = torch.rand(1, 3, 4, 5), torch.rand(1, 3, 4, 5)
    with pytest.warns(RuntimeWarning, match="no C\\+\\+ compiler found"):
        out = fn(x, y, 0.85)
    assert torch.equal(out, photometric_error(x, y, 0.85))
    assert compiled_or_eager(photometric_error, False) is photometric_error
