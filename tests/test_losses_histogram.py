"""Differentiable histogram, the authors' variant, and the KL structure prior."""

from __future__ import annotations

import math

import pytest
import torch
import torch.nn.functional as F

from syn2real.losses import (
    OFFICIAL_NUSCENES,
    OFFICIAL_ROBOTCAR,
    bin_centers,
    floor_histogram,
    hard_histogram,
    kl_prior_loss,
    official_histogram,
    soft_histogram,
)


def _depths(seed: int, shape=(2, 1, 16, 24), low=5.0, high=78.0, dtype=torch.float32) -> torch.Tensor:
    return low + (high - low) * torch.rand(shape, generator=torch.Generator().manual_seed(seed), dtype=dtype)


def _naive_soft_histogram(depth, num_bins, d_min, d_max, softness):
    """The paper's formula as the authors wrote it: a Python loop over bins, autograd through each."""
    width = (d_max - d_min) / num_bins
    a = softness * width
    x = depth.reshape(-1)
    return torch.stack([
        (torch.sigmoid((x - b + width / 2) / a) - torch.sigmoid((x - b - width / 2) / a)).mean()
        for b in bin_centers(num_bins, d_min, d_max, dtype=depth.dtype)
    ])


def test_bin_centers() -> None:
    torch.testing.assert_close(bin_centers(4, 0.0, 4.0), torch.tensor([0.5, 1.5, 2.5, 3.5]))
    centers = bin_centers()
    assert centers.shape == (100,) and centers[0].item() == pytest.approx(3.5 + 0.3825)


def test_single_pixel_at_a_centre_hand_value() -> None:
    # Pixel at b_n: P(n) = σ(L/2a) - σ(-L/2a) = tanh(1/(4s)); next bin σ(3/(2s))... with s = 1/2: σ(3) - σ(1).
    depth = bin_centers(4, 0.0, 4.0)[1].reshape(1, 1, 1, 1)
    p = soft_histogram(depth, 4, 0.0, 4.0, softness=0.5)
    assert p[1].item() == pytest.approx(math.tanh(0.5), rel=1e-6)
    sig = lambda u: 1 / (1 + math.exp(-u))  # noqa: E731
    assert p[2].item() == pytest.approx(sig(-1) - sig(-3), rel=1e-6)
    assert p[0].item() == pytest.approx(sig(3) - sig(1), rel=1e-6)


def test_sums_to_one_inside_range() -> None:
    p = soft_histogram(_depths(0))
    assert p.shape == (100,) and (p >= 0).all()
    assert p.sum().item() == pytest.approx(1.0, abs=1e-6)
    outside = soft_histogram(torch.tensor([1.0, 50.0, 120.0, 30.0]))
    assert outside.sum().item() == pytest.approx(0.5, abs=1e-6)  # pixels outside [3.5, 80] carry no mass


def test_approaches_hard_histogram_as_softness_shrinks() -> None:
    depth = _depths(1, low=3.5, high=80.0)
    hard = hard_histogram(depth)
    assert hard.sum().item() == pytest.approx(1.0)
    gaps = [(soft_histogram(depth, softness=s) - hard).abs().sum().item() for s in (0.5, 0.05, 0.005, 0.0005)]
    assert all(a > b for a, b in zip(gaps, gaps[1:]))
    assert gaps[-1] < 5e-3


def test_hard_histogram_hand_counts() -> None:
    depth = torch.tensor([0.2, 1.0, 1.5, 3.9, 4.0, 5.0, -1.0, 2.2])
    torch.testing.assert_close(hard_histogram(depth, 4, 0.0, 4.0), torch.tensor([1, 2, 1, 2]) / 8.0)


def test_matches_naive_loop_in_value_and_gradient() -> None:
    depth = _depths(2, (2, 1, 6, 8), low=2.0, high=85.0).requires_grad_()
    naive_depth = depth.detach().clone().requires_grad_()
    ours = soft_histogram(depth, 20, 3.5, 80.0, softness=0.2, max_elements=37)  # many small chunks
    naive = _naive_soft_histogram(naive_depth, 20, 3.5, 80.0, 0.2)
    torch.testing.assert_close(ours, naive, atol=1e-6, rtol=1e-5)
    weights = torch.linspace(-1, 1, 20)
    (ours * weights).sum().backward()
    (naive * weights).sum().backward()
    torch.testing.assert_close(depth.grad, naive_depth.grad, atol=1e-7, rtol=1e-4)


def test_chunking_does_not_change_the_result() -> None:
    depth = _depths(3)
    torch.testing.assert_close(soft_histogram(depth, max_elements=50), soft_histogram(depth), atol=1e-7, rtol=1e-6)


def test_gradients_finite_nonzero_and_gradcheck() -> None:
    depth = _depths(4, (1, 1, 4, 4))
    depth.requires_grad_()
    kl_prior_loss(soft_histogram(depth, softness=0.5), torch.full((100,), 0.01)).backward()
    assert torch.isfinite(depth.grad).all() and (depth.grad != 0).all()
    small = _depths(5, (1, 1, 2, 3), low=3.0, high=12.0, dtype=torch.float64).requires_grad_()
    assert torch.autograd.gradcheck(lambda d: soft_histogram(d, 8, 3.5, 11.5, 0.5, max_elements=5), (small,))


def test_backward_keeps_only_the_depth_alive() -> None:
    depth = _depths(6, (2, 1, 32, 48)).requires_grad_()
    saved = []
    with torch.autograd.graph.saved_tensors_hooks(lambda t: saved.append(t.numel()) or t, lambda t: t):
        soft_histogram(depth, num_bins=257).sum()
    # The loop formulation saves 2 x 257 sigmoid maps of every pixel; ours saves the pixels and the edges.
    assert sum(saved) <= depth.numel() + 2 * 258 + 16


def test_bf16_input_is_computed_in_float32() -> None:
    depth = _depths(7).to(torch.bfloat16)
    p = soft_histogram(depth)
    assert p.dtype == torch.float32
    torch.testing.assert_close(p, soft_histogram(depth.float()))


@pytest.mark.parametrize("preset", [OFFICIAL_NUSCENES, OFFICIAL_ROBOTCAR])
def test_official_histogram_matches_authors_formula(preset: dict) -> None:
    depth = _depths(8, (2, 1, 4, 6), low=1.0, high=85.0, dtype=torch.float64)
    k, width, softness = preset["num_centers"], preset["bin_width"], preset["softness"]
    h = official_histogram(depth, k, 3.5, 80.0, width, softness)
    centers = torch.linspace(3.5, 80.0, k, dtype=torch.float64)
    x, tau = depth.reshape(-1, 1), softness * width
    kernel = torch.sigmoid((x - (centers - width / 2)) / tau) - torch.sigmoid((x - (centers + width / 2)) / tau)
    expected = (kernel.sum(0) + 1e-7) / depth.numel()
    torch.testing.assert_close(h, expected / expected.sum())
    assert h.sum().item() == pytest.approx(1.0)


def test_kl_zero_for_equal_distributions() -> None:
    p = soft_histogram(_depths(9))
    assert kl_prior_loss(p, p).item() == pytest.approx(0.0, abs=1e-7)
    assert kl_prior_loss(p, p, direction="code").item() == pytest.approx(0.0, abs=1e-7)


@pytest.mark.filterwarnings("ignore:reduction. 'mean' divides")
def test_kl_two_bin_hand_values() -> None:
    p_adv, p_day = torch.tensor([0.25, 0.75]), torch.tensor([0.5, 0.5])
    paper = 0.25 * math.log(0.25 / 0.5) + 0.75 * math.log(0.75 / 0.5)
    code = (0.5 * math.log(0.5 / 0.25) + 0.5 * math.log(0.5 / 0.75)) / 2
    assert kl_prior_loss(p_adv, p_day).item() == pytest.approx(paper, rel=1e-6)
    assert kl_prior_loss(p_adv, p_day, direction="code").item() == pytest.approx(code, rel=1e-6)
    torch.testing.assert_close(kl_prior_loss(p_adv, p_day, "code"), F.kl_div(p_adv.log(), p_day, reduction="mean"))


def test_kl_empty_bins_and_prior_gets_no_gradient() -> None:
    p_adv = torch.tensor([0.0, 0.5, 0.5], requires_grad=True)
    p_day = torch.tensor([0.5, 0.5, 0.0], requires_grad=True)
    loss = kl_prior_loss(p_adv, p_day, "paper")  # floored at eps inside the logarithms
    loss.backward()
    assert torch.isfinite(loss) and torch.isfinite(p_adv.grad).all()
    # "code" is the authors' F.kl_div, unfloored: a prior bin at 0 adds 0, a student bin at 0 under prior
    # mass is infinite (their histogram never has one: `floor_histogram`).
    student = torch.tensor([0.25, 0.25, 0.5], requires_grad=True)
    loss = kl_prior_loss(student, p_day, "code")
    loss.backward()
    assert torch.isfinite(loss) and torch.isfinite(student.grad).all()
    assert kl_prior_loss(p_adv.detach(), p_day.detach(), "code").item() == math.inf
    both_empty = torch.tensor([0.0, 0.5, 0.5], requires_grad=True)  # F.kl_div: 0 * log 0 = NaN
    loss = kl_prior_loss(both_empty, torch.tensor([0.0, 0.5, 0.5]), "code")
    loss.backward()
    assert loss.item() == 0.0 and both_empty.grad.tolist() == pytest.approx([0.0, -1 / 3, -1 / 3])
    assert p_day.grad is None


@pytest.mark.filterwarnings("ignore:reduction. 'mean' divides")
@pytest.mark.parametrize("preset", [OFFICIAL_NUSCENES, OFFICIAL_ROBOTCAR])
def test_kl_code_is_the_authors_kl_div_on_bins_below_1e7(preset: dict) -> None:
    k, width, softness = preset["num_centers"], preset["bin_width"], preset["softness"]
    # Student depth in a narrow band: most of the authors' (floored) bins fall far below 1e-7.
    depth = _depths(11, (2, 1, 6, 8), low=10.0, high=20.0, dtype=torch.float64).requires_grad_()
    h = official_histogram(depth, k, 3.5, 80.0, width, softness)
    p_day = official_histogram(_depths(12, (2, 1, 6, 8), low=3.5, high=80.0, dtype=torch.float64), k, 3.5, 80.0,
                               width, softness)
    small = (h < 1e-7).detach()
    assert small.sum() > k // 2 and (h > 0).all()
    loss = kl_prior_loss(h, p_day, "code")
    expected = F.kl_div(h.log(), p_day, reduction="mean")  # the authors' line
    torch.testing.assert_close(loss, expected, rtol=1e-8, atol=0)
    grad, = torch.autograd.grad(loss, h, retain_graph=True)
    expected_grad, = torch.autograd.grad(expected, h, retain_graph=True)
    torch.testing.assert_close(grad, expected_grad, rtol=1e-8, atol=0)
    assert (grad[small] != 0).all()
    # A clamp at 1e-7 before the log (the former "code") is far off in value and blind in those bins.
    clamped = F.kl_div(h.clamp_min(1e-7).log(), p_day, reduction="mean")
    assert abs(clamped.item() - expected.item()) > 0.1 * expected.item()
    assert (torch.autograd.grad(clamped, h)[0][small] == 0).all()


def test_floor_histogram_is_the_authors_normalisation() -> None:
    p = torch.tensor([0.5, 0.3, 0.0, 0.0], dtype=torch.float64)  # a fifth of the 10 pixels outside the range
    h = floor_histogram(p, num_pixels=10, eps=1e-7)
    sums = p * 10 + 1e-7  # the authors: (Σ kernel + eps) / pixels, then / Σ
    torch.testing.assert_close(h, sums / sums.sum(), rtol=1e-12, atol=0)
    assert (h > 0).all() and h.sum().item() == pytest.approx(1.0, abs=1e-12)


def test_autocast_region_does_not_change_value_or_gradient() -> None:
    depth = _depths(10, (1, 1, 8, 8)).requires_grad_()
    reference = depth.detach().clone().requires_grad_()
    prior = torch.full((100,), 0.01)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        loss = kl_prior_loss(soft_histogram(depth), prior)
        loss.backward()
    expected = kl_prior_loss(soft_histogram(reference), prior)
    expected.backward()
    torch.testing.assert_close(loss, expected)
    torch.testing.assert_close(depth.grad, reference.grad)
