"""Depth metrics of the md4all / Manydepth evaluator and the WeatherDepth (DrivingStereo) protocol.

The protocol, per image: upsample the prediction bilinearly (align_corners=True) to the ground-truth
resolution, keep pixels with ``min_depth < gt < cap``, optionally scale the prediction by
``median(gt) / median(pred)`` on those pixels, clamp it to ``[min_depth, clamp_max]``, then compute the seven
metrics. Metrics are averaged over images afterwards (:mod:`syn2real.evaluation.aggregate`), never pooled
over pixels. The cap and the clamp differ on purpose on RobotCar (GT < 50 m scored, predictions clamped to
80 m), as in the authors' code.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

METRIC_NAMES: tuple[str, ...] = ("abs_rel", "sq_rel", "rmse", "rmse_log", "a1", "a2", "a3")

# WeatherDepth's DrivingStereo protocol: every gt > 0 pixel is scored, median scaling always on.
WEATHERDEPTH_MIN_DEPTH = 1e-3
WEATHERDEPTH_MAX_DEPTH = 80.0


def compute_depth_metrics(gt: torch.Tensor, pred: torch.Tensor) -> dict[str, float]:
    """The seven standard depth metrics on matching valid pixels.

    Args:
        gt: ground-truth depth, shape (N,), metres, all > 0.
        pred: predicted depth, shape (N,), metres, all > 0.

    Returns:
        ``abs_rel`` = mean(|gt-pred|/gt), ``sq_rel`` = mean((gt-pred)^2/gt), ``rmse`` = sqrt(mean((gt-pred)^2)),
        ``rmse_log`` = sqrt(mean((ln gt - ln pred)^2)), ``a1/a2/a3`` = fraction with
        max(gt/pred, pred/gt) < 1.25, 1.25^2, 1.25^3. Python floats.
    """
    if gt.shape != pred.shape or gt.dim() != 1 or gt.numel() == 0:
        raise ValueError(f"gt and pred must be equal, non-empty 1-D tensors; got {tuple(gt.shape)} and "
                         f"{tuple(pred.shape)}")
    # float64 so per-image values do not depend on the inference dtype (bf16 runs).
    gt, pred = gt.double(), pred.double()
    thresh = torch.maximum(gt / pred, pred / gt)
    diff = gt - pred
    return {
        "abs_rel": (diff.abs() / gt).mean().item(),
        "sq_rel": (diff.square() / gt).mean().item(),
        "rmse": diff.square().mean().sqrt().item(),
        "rmse_log": (gt.log() - pred.log()).square().mean().sqrt().item(),
        "a1": (thresh < 1.25).double().mean().item(),
        "a2": (thresh < 1.25**2).double().mean().item(),
        "a3": (thresh < 1.25**3).double().mean().item(),
    }


def valid_mask(gt: torch.Tensor, min_depth: float, cap: float | None) -> torch.Tensor:
    """Pixels scored by the evaluator: ``min_depth < gt < cap`` (strict); ``cap=None`` means no upper bound.

    Args:
        gt: ground-truth depth of any shape, 0 where invalid.
        min_depth: exclusive lower bound (md4all: 0.1; WeatherDepth: 0, i.e. gt > 0).
        cap: exclusive upper bound (80 m nuScenes, 50 m RobotCar) or None.

    Returns:
        bool tensor, same shape as ``gt``.
    """
    mask = gt > min_depth
    if cap is not None:
        mask &= gt < cap
    return mask & torch.isfinite(gt)


def median_scale(pred: torch.Tensor, gt: torch.Tensor) -> torch.Tensor:
    """Scale a prediction by median(gt) / median(pred) (monodepth2's per-image median scaling).

    Args:
        pred: predicted depth on valid pixels, shape (N,).
        gt: ground-truth depth on the same pixels, shape (N,).

    Returns:
        scaled prediction, shape (N,).
    """
    return pred * (gt.median() / pred.median())


def upsample_to(pred_map: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
    """Bilinear upsampling (align_corners=True, as md4all) of a depth map to the GT resolution.

    Args:
        pred_map: depth, shape (H, W), (1, H, W) or (B, 1, H, W).
        size: target (Hgt, Wgt).

    Returns:
        depth of shape (Hgt, Wgt) (or (B, 1, Hgt, Wgt) for a 4-D input).
    """
    four_d = pred_map.dim() == 4
    x = pred_map if four_d else pred_map.reshape(1, 1, *pred_map.shape[-2:])
    if tuple(x.shape[-2:]) != tuple(size):
        # float64: interpolation weights in float32 put ~1e-7 relative noise into otherwise exact metrics
        x = F.interpolate(x.double(), size=size, mode="bilinear", align_corners=True)
    return x if four_d else x[0, 0]


def evaluate_image(gt_map: torch.Tensor, pred_map: torch.Tensor, min_depth: float, cap: float | None,
                   clamp_max: float, median_scaling: bool, clamp_min: float | None = None,
                   ) -> dict[str, float] | None:
    """Metrics of one image under the md4all protocol.

    Args:
        gt_map: ground truth, shape (Hgt, Wgt) or (1, Hgt, Wgt), metres, 0 = invalid.
        pred_map: prediction, shape (H, W) or (1, H, W), metres, any resolution.
        min_depth: valid gt > min_depth; also the lower clamp unless ``clamp_min`` is given.
        cap: valid gt < cap (None: no cap).
        clamp_max: predictions clamped to at most this.
        median_scaling: scale by median(gt)/median(pred) on valid pixels before clamping.
        clamp_min: lower clamp of the predictions (defaults to ``min_depth``).

    Returns:
        the metric dict of :func:`compute_depth_metrics`, or None when the image has no valid pixel
        (such an image is skipped and not counted, as in md4all).
    """
    gt = gt_map.reshape(gt_map.shape[-2:])
    pred = upsample_to(pred_map.reshape(pred_map.shape[-2:]), tuple(gt.shape))
    mask = valid_mask(gt, min_depth, cap)
    if not bool(mask.any()):
        return None
    gt_v, pred_v = gt[mask].double(), pred[mask].double()
    if median_scaling:
        pred_v = median_scale(pred_v, gt_v)
    low = min_depth if clamp_min is None else clamp_min
    return compute_depth_metrics(gt_v, pred_v.clamp(low, clamp_max))


def evaluate_image_weatherdepth(gt_map: torch.Tensor, pred_map: torch.Tensor) -> dict[str, float] | None:
    """Metrics of one image under WeatherDepth's DrivingStereo protocol.

    Valid pixels are gt > 0 (no cap), the prediction is always median-scaled per image and clamped to
    [1e-3, 80] (``WD: Evaluate.py`` with ``--eval_mono``).

    Args:
        gt_map: ground truth, shape (Hgt, Wgt) or (1, Hgt, Wgt), metres, 0 = invalid.
        pred_map: prediction, shape (H, W) or (1, H, W), metres.

    Returns:
        metric dict, or None when no pixel is valid.
    """
    return evaluate_image(gt_map, pred_map, min_depth=0.0, cap=None, clamp_max=WEATHERDEPTH_MAX_DEPTH,
                          median_scaling=True, clamp_min=WEATHERDEPTH_MIN_DEPTH)
