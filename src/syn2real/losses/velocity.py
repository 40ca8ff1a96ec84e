"""md4all's velocity supervision: metric scale from the length of the ego translation."""

from __future__ import annotations

import torch
from torch import Tensor

VELOCITY_WEIGHT = 0.02  # md4all / packnet-sfm weak velocity supervision weight (applied by the caller)


def velocity_loss(t_pred: Tensor, t_gt: Tensor) -> Tensor:
    """Mean | ||t_pred|| - ||t_gt|| | over the batch.

    Only the translation length is supervised, not its direction, so the pose network keeps learning the
    direction from photometric consistency while the scale becomes metric.

    Args:
        t_pred: predicted translations, (..., 3) (e.g. (B, 3), or (B, 3) from a (B, 4, 4) pose's [:, :3, 3]).
        t_gt: ground-truth (ego-pose) translations, same shape; no gradient.

    Returns:
        Scalar loss.
    """
    pred_norm = torch.linalg.vector_norm(t_pred, dim=-1)
    gt_norm = torch.linalg.vector_norm(t_gt.detach(), dim=-1)
    return (pred_norm - gt_norm).abs().mean()
