"""Manydepth's consistency loss: where the cost volume cannot be trusted, follow the mono teacher.

Follows nianticlabs/manydepth `trainer.py`: `compute_matching_mask` (the cost volume's argmin depth and the
mono depth disagree by more than 100 % relative in either direction), the multi-frame branch of
`compute_losses` (reprojection mask = encoder confidence mask · matching mask · (1 - augmentation mask),
consistency mask = 1 - reprojection mask) and `consistency_loss = (|D_multi - D_mono.detach()| · mask).mean()`.
"""

from __future__ import annotations

from torch import Tensor

MATCHING_THRESHOLD = 1.0  # Manydepth: relative disagreement above which the cost volume is unreliable


def matching_mask(mono_depth: Tensor, matching_depth: Tensor, threshold: float = MATCHING_THRESHOLD) -> Tensor:
    """Manydepth's `compute_matching_mask`: 1 where the cost volume's depth agrees with the mono depth.

    Args:
        mono_depth: depth of the single-frame teacher, (B, 1, H, W), positive.
        matching_depth: depth of the cost volume's lowest-cost bin, (B, 1, H, W), positive.
        threshold: largest accepted relative disagreement (both directions).

    Returns:
        Float mask (B, 1, H, W); 1 = cost volume trustworthy. No gradient.
    """
    mono_depth, matching_depth = mono_depth.detach(), matching_depth.detach()
    ok = ((matching_depth - mono_depth) / mono_depth) < threshold
    ok = ok & (((mono_depth - matching_depth) / matching_depth) < threshold)
    return ok.to(mono_depth.dtype)


def multi_frame_masks(
    matching: Tensor, confidence: Tensor | None = None, augmented: Tensor | None = None
) -> tuple[Tensor, Tensor]:
    """Split pixels between the reprojection loss and the consistency loss, as Manydepth's multi-frame branch.

    Args:
        matching: `matching_mask`, (B, 1, H, W).
        confidence: the encoder's cost-volume confidence mask, (B, 1, H, W), or None (all ones).
        augmented: 1 for samples/pixels whose matching input was corrupted by the static-camera or
            zero-pose augmentation, broadcastable to (B, 1, H, W), or None.

    Returns:
        `(reprojection_mask, consistency_mask)`, both float (B, 1, H, W), summing to 1.
    """
    keep = matching.detach()
    if confidence is not None:
        keep = keep * confidence.detach().to(keep.dtype)
    if augmented is not None:
        keep = keep * (1 - augmented.detach().to(keep.dtype))
    return keep, 1 - keep


def consistency_loss(multi_depth: Tensor, mono_depth: Tensor, consistency_mask: Tensor) -> Tensor:
    """L1 between multi-frame and (detached) mono depth on unreliable pixels, mean over all pixels.

    Args:
        multi_depth: multi-frame depth, (B, 1, H, W).
        mono_depth: mono teacher depth, (B, 1, H, W); never receives a gradient.
        consistency_mask: (B, 1, H, W), 1 where the cost volume is unreliable.

    Returns:
        Scalar loss.
    """
    return ((multi_depth - mono_depth.detach()).abs() * consistency_mask.detach()).mean()
