"""Photometric reprojection losses of monodepth2 / Manydepth: SSIM + L1, per-pixel minimum, auto-masking.

Conventions follow monodepth2 (`layers.SSIM`, `Trainer.compute_reprojection_loss`, `compute_losses`) and
Manydepth (`compute_loss_masks`: minima over source frames are taken before comparing with identity).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor

SSIM_C1 = 0.01**2  # monodepth2's SSIM stabilisers for images in [0, 1]
SSIM_C2 = 0.03**2
SSIM_WEIGHT = 0.85  # photometric = 0.85 SSIM + 0.15 L1 (monodepth2)
TIE_BREAK_STD = 1e-5  # monodepth2's noise on identity errors: "add random numbers to break ties"


def ssim(x: Tensor, y: Tensor, c1: float = SSIM_C1, c2: float = SSIM_C2) -> Tensor:
    """SSIM dissimilarity (1 - SSIM) / 2 over 3x3 reflection-padded windows (monodepth2's `SSIM`).

    Args:
        x: images, (B, C, H, W), values in [0, 1]; H, W >= 2.
        y: images, (B, C, H, W).
        c1: luminance stabiliser.
        c2: contrast stabiliser.

    Returns:
        Per-pixel, per-channel dissimilarity in [0, 1], (B, C, H, W); 0 where x == y.
    """
    x = F.pad(x, (1, 1, 1, 1), mode="reflect")
    y = F.pad(y, (1, 1, 1, 1), mode="reflect")
    mu_x = F.avg_pool2d(x, 3, 1)
    mu_y = F.avg_pool2d(y, 3, 1)
    sigma_x = F.avg_pool2d(x * x, 3, 1) - mu_x**2
    sigma_y = F.avg_pool2d(y * y, 3, 1) - mu_y**2
    sigma_xy = F.avg_pool2d(x * y, 3, 1) - mu_x * mu_y
    numerator = (2 * mu_x * mu_y + c1) * (2 * sigma_xy + c2)
    denominator = (mu_x**2 + mu_y**2 + c1) * (sigma_x + sigma_y + c2)
    return torch.clamp((1 - numerator / denominator) / 2, 0, 1)


def photometric_error(pred: Tensor, target: Tensor, ssim_weight: float = SSIM_WEIGHT) -> Tensor:
    """Per-pixel photometric error ssim_weight * SSIM + (1 - ssim_weight) * L1, averaged over channels.

    Args:
        pred: reconstructed (warped) image, (B, 3, H, W) in [0, 1].
        target: target image, (B, 3, H, W).
        ssim_weight: share of the SSIM term.

    Returns:
        Error map, (B, 1, H, W).
    """
    l1 = (pred - target).abs().mean(1, keepdim=True)
    structural = ssim(pred, target).mean(1, keepdim=True)
    return ssim_weight * structural + (1 - ssim_weight) * l1


def min_reprojection(errors: Tensor) -> Tensor:
    """Per-pixel minimum over source frames (monodepth2's occlusion handling).

    Args:
        errors: one error map per source frame, (B, S, H, W).

    Returns:
        Minimum error, (B, 1, H, W).
    """
    return errors.min(dim=1, keepdim=True).values


def automask(
    reprojection_errors: Tensor,
    identity_errors: Tensor,
    noise_std: float = TIE_BREAK_STD,
    generator: torch.Generator | None = None,
) -> tuple[Tensor, Tensor]:
    """Monodepth2 auto-mask: keep pixels whose warped error beats the unwarped (identity) error.

    Static pixels (camera at rest, objects moving with the camera) look as good unwarped as warped; they are
    dropped. Identity errors get tiny Gaussian noise so exact ties (e.g. textureless regions) are broken
    at random rather than always in one direction; the noise is deterministic given `generator`.

    Args:
        reprojection_errors: errors of the warped source frames, (B, S, H, W).
        identity_errors: errors of the unwarped source frames against the target, (B, S, H, W).
        noise_std: standard deviation of the tie-breaking noise (0 disables it).
        generator: random generator on the inputs' device, for reproducible noise.

    Returns:
        `(mask, combined)`: float mask (B, 1, H, W), 1 where reprojection wins; and the per-pixel minimum
        over reprojection and (noisy) identity errors, (B, 1, H, W).
    """
    reprojection = min_reprojection(reprojection_errors)
    identity = min_reprojection(identity_errors)
    if noise_std > 0:
        noise = torch.randn(identity.shape, generator=generator, device=identity.device, dtype=identity.dtype)
        identity = identity + noise * noise_std
    # Manydepth's argmin over cat([reprojection, identity]): ties go to reprojection (index 0).
    mask = (reprojection <= identity).to(reprojection.dtype)
    return mask, torch.minimum(reprojection, identity)


def masked_mean(values: Tensor, mask: Tensor, eps: float = 1e-7) -> Tensor:
    """Mean of `values` over pixels where `mask` is set (Manydepth's `sum / (mask.sum() + 1e-7)`).

    Args:
        values: (B, 1, H, W).
        mask: (B, 1, H, W), float or bool; broadcastable to `values`.
        eps: keeps an empty mask from dividing by zero.

    Returns:
        Scalar.
    """
    mask = mask.to(values.dtype)
    return (values * mask).sum() / (mask.expand_as(values).sum() + eps)


def reprojection_loss(
    reprojection_errors: Tensor,
    identity_errors: Tensor | None = None,
    mask: Tensor | None = None,
    noise_std: float = TIE_BREAK_STD,
    generator: torch.Generator | None = None,
) -> Tensor:
    """Masked mean of the per-pixel minimum reprojection error (Manydepth's `reprojection_loss`).

    Single-frame networks pass `identity_errors` (auto-masking). Manydepth's multi-frame network replaces the
    auto-mask by its own mask (reliable cost volume and no matching augmentation): pass it as `mask` with
    `identity_errors=None`. Both may be given; they multiply.

    Args:
        reprojection_errors: (B, S, H, W), one error map per source frame.
        identity_errors: (B, S, H, W) errors of the unwarped sources, or None for no auto-masking.
        mask: extra float mask (B, 1, H, W), or None.
        noise_std: tie-breaking noise for auto-masking.
        generator: random generator for that noise.

    Returns:
        Scalar loss.
    """
    error = min_reprojection(reprojection_errors)
    keep = torch.ones_like(error)
    if identity_errors is not None:
        keep, _ = automask(reprojection_errors, identity_errors, noise_std, generator)
    if mask is not None:
        keep = keep * mask.to(error.dtype)
    return masked_mean(error, keep)
