"""Depth metrics of the md4all / Manydepth evaluator and the WeatherDepth (DrivingStereo) protocol.

The protocol, per image: upsample the prediction bilinearly (align_corners=True) to the ground-truth
resolution, keep pixels with ``min_depth < gt < cap``, optionally scale the prediction by
``median(gt) / median(pred)`` on those pixels, clamp it to ``[min_depth, clamp_max]``, then compute the seven
metrics. Metrics are averaged over images afterwards (:mod:`syn2real.evaluation.aggregate`), never pooled
over pixels. The cap and the clamp differ on purpose on RobotCar (GT < 50 m scored, predictions clamped to
80 m), as in the authors' code.
"""

from __future__ import annotations

import dataclasses

import torch
import torch.nn.functional as F

from syn2real.evaluation.aggregate import DEPTH_RANGES, range_names


# WeatherDepth's DrivingStereo protocol: every gt > 0 pixel is scored, median scaling always on.
WEATHERDEPTH_MIN_DEPTH = 1e-3
WEATHERDEPTH_MAX_DEPTH = 80.0


def segment_depth_metrics(gt: torch.Tensor, pred: torch.Tensor, rows: torch.Tensor,
                          num_rows: int) -> dict[str, torch.Tensor]:
    """The seven standard depth metrics per image over its valid pixels (the one definition).

    Args:
        gt: ground-truth depth of the valid pixels of all images, shape (P,), metres, > 0.
        pred: predicted depth of the same pixels, shape (P,), metres, > 0.
        rows: image of each pixel, shape (P,), int64 in [0, num_rows).
        num_rows: number of images B; an image without a pixel gives NaN.

    Returns:
        ``abs_rel`` = mean(|gt-pred|/gt), ``sq_rel`` = mean((gt-pred)^2/gt), ``rmse`` = sqrt(mean((gt-pred)^2)),
        ``rmse_log`` = sqrt(mean((ln gt - ln pred)^2)), ``a1/a2/a3`` = fraction with
        max(gt/pred, pred/gt) < 1.25, 1.25^2, 1.25^3; each of shape (B,), float64.
    """
    # float64 so values do not depend on the inference dtype (bf16 runs)
    gt, pred = gt.double(), pred.double()
    count = torch.zeros(num_rows, dtype=torch.float64, device=gt.device).index_add_(0, rows, torch.ones_like(gt))

    def mean(x: torch.Tensor) -> torch.Tensor:
        return torch.zeros_like(count).index_add_(0, rows, x) / count

    thresh = torch.maximum(gt / pred, pred / gt)
    diff = gt - pred
    return {
        "abs_rel": mean(diff.abs() / gt),
        "sq_rel": mean(diff.square() / gt),
        "rmse": mean(diff.square()).sqrt(),
        "rmse_log": mean((gt.log() - pred.log()).square()).sqrt(),
        "a1": mean((thresh < 1.25).double()),
        "a2": mean((thresh < 1.25**2).double()),
        "a3": mean((thresh < 1.25**3).double()),
    }


def depth_range_sums(gt: torch.Tensor, pred: torch.Tensor, rows: torch.Tensor, num_rows: int,
                     edges: tuple[float, ...] = DEPTH_RANGES) -> dict[str, torch.Tensor]:
    """Per image and ground-truth depth range: pixel count and the sums of |gt-pred|/gt and ln(pred/gt).

    Summed over many images and divided by the count, they give a range's pixel-pooled AbsRel and its log bias
    (> 0: predicted too far), i.e. where the error sits: AbsRel is dominated by near pixels, RMSE by far ones.

    Args:
        gt, pred: valid pixels as for :func:`segment_depth_metrics`, shape (P,), metres, > 0.
        rows: image of each pixel, shape (P,), int64 in [0, num_rows).
        num_rows: number of images B.

    Returns:
        ``n_<r>``, ``abs_rel_sum_<r>``, ``log_ratio_sum_<r>`` for each range name ``<r>``, each (B,) float64.
    """
    gt, pred = gt.double(), pred.double()
    which = torch.bucketize(gt, gt.new_tensor(edges[1:-1]), right=True)
    zeros = torch.zeros(num_rows, dtype=torch.float64, device=gt.device)
    out = {}
    for r, name in enumerate(range_names(edges)):
        inside = (which == r).double()
        out[f"n_{name}"] = zeros.index_add(0, rows, inside)
        out[f"abs_rel_sum_{name}"] = zeros.index_add(0, rows, inside * (gt - pred).abs() / gt)
        out[f"log_ratio_sum_{name}"] = zeros.index_add(0, rows, inside * (pred / gt).log())
    return out


def compute_depth_metrics(gt: torch.Tensor, pred: torch.Tensor) -> dict[str, float]:
    """The seven standard depth metrics on matching valid pixels (see :func:`segment_depth_metrics`).

    Args:
        gt: ground-truth depth, shape (N,), metres, all > 0.
        pred: predicted depth, shape (N,), metres, all > 0.

    Returns:
        ``abs_rel, sq_rel, rmse, rmse_log, a1, a2, a3`` as Python floats.
    """
    if gt.shape != pred.shape or gt.dim() != 1 or gt.numel() == 0:
        raise ValueError(f"gt and pred must be equal, non-empty 1-D tensors; got {tuple(gt.shape)} and "
                         f"{tuple(pred.shape)}")
    out = segment_depth_metrics(gt, pred, torch.zeros(gt.numel(), dtype=torch.long, device=gt.device), 1)
    return {k: v.item() for k, v in out.items()}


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


@dataclasses.dataclass(frozen=True)
class ValidPixels:
    """The scored pixels of a batch: GT and upsampled prediction there, and the image of each pixel."""
    gt: torch.Tensor      # (P,) float64 metres
    pred: torch.Tensor    # (P,) float64 metres, not clamped or scaled
    rows: torch.Tensor    # (P,) int64, ascending
    counts: torch.Tensor  # (B,) int64 valid pixels per image


def valid_pixels(gt_maps: torch.Tensor, pred_maps: torch.Tensor, min_depth: float,
                 cap: float | None) -> ValidPixels:
    """Upsample the predictions to the GT (once) and keep the pixels with ``min_depth < gt < cap``.

    Args:
        gt_maps: (B, 1, Hgt, Wgt) metres, 0 = invalid. pred_maps: (B, 1, H, W) metres, any resolution.
    """
    b = gt_maps.shape[0]
    gt = gt_maps.reshape(b, -1).double()
    pred = upsample_to(pred_maps.reshape(b, 1, *pred_maps.shape[-2:]), tuple(gt_maps.shape[-2:])).reshape(b, -1)
    mask = valid_mask(gt, min_depth, cap)
    rows = torch.arange(b, device=gt.device)[:, None].expand_as(mask)[mask]
    return ValidPixels(gt[mask], pred.double()[mask], rows, mask.sum(1))


def score_pixels(px: ValidPixels, min_depth: float, clamp_max: float, median_scaling: bool,
                 clamp_min: float | None = None) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Per-image metrics of :class:`ValidPixels` (see :func:`evaluate_batch` for the arguments)."""
    pred = px.pred
    if median_scaling:
        sizes = px.counts.tolist()
        ratio = torch.stack([g.median() / p.median() if g.numel() else g.new_tensor(float("nan"))
                             for g, p in zip(px.gt.split(sizes), pred.split(sizes))])
        pred = pred * ratio[px.rows]
    pred = pred.clamp(min_depth if clamp_min is None else clamp_min, clamp_max)
    return px.counts > 0, segment_depth_metrics(px.gt, pred, px.rows, len(px.counts))


def evaluate_batch(gt_maps: torch.Tensor, pred_maps: torch.Tensor, min_depth: float, cap: float | None,
                   clamp_max: float, median_scaling: bool, clamp_min: float | None = None,
                   ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Per-image metrics of a batch under the md4all protocol, without a Python loop over pixels.

    Args:
        gt_maps: ground truth, shape (B, 1, Hgt, Wgt), metres, 0 = invalid.
        pred_maps: predictions, shape (B, 1, H, W), metres, any resolution (upsampled to Hgt x Wgt).
        min_depth: valid gt > min_depth; also the lower clamp unless ``clamp_min`` is given.
        cap: valid gt < cap (None: no cap).
        clamp_max: predictions clamped to at most this.
        median_scaling: per image, scale by median(gt)/median(pred) on valid pixels before clamping (the
            lower of the two middle values for an even count, as ``torch.median``).
        clamp_min: lower clamp of the predictions (defaults to ``min_depth``).

    Returns:
        (scored (B,) bool: the image has a valid pixel, metrics {name: (B,) float64}; NaN where not scored).
    """
    return score_pixels(valid_pixels(gt_maps, pred_maps, min_depth, cap), min_depth, clamp_max, median_scaling,
                        clamp_min)


def evaluate_image(gt_map: torch.Tensor, pred_map: torch.Tensor, min_depth: float, cap: float | None,
                   clamp_max: float, median_scaling: bool, clamp_min: float | None = None,
                   ) -> dict[str, float] | None:
    """Metrics of one image under the md4all protocol (:func:`evaluate_batch` with B = 1).

    Args:
        gt_map: ground truth, shape (Hgt, Wgt) or (1, Hgt, Wgt), metres, 0 = invalid.
        pred_map: prediction, shape (H, W) or (1, H, W), metres, any resolution.
        min_depth, cap, clamp_max, median_scaling, clamp_min: as :func:`evaluate_batch`.

    Returns:
        the metric dict of :func:`compute_depth_metrics`, or None when the image has no valid pixel
        (such an image is skipped and not counted, as in md4all).
    """
    scored, metrics = evaluate_batch(gt_map.reshape(1, 1, *gt_map.shape[-2:]),
                                     pred_map.reshape(1, 1, *pred_map.shape[-2:]), min_depth, cap, clamp_max,
                                     median_scaling, clamp_min)
    return {k: v.item() for k, v in metrics.items()} if bool(scored[0]) else None


def weatherdepth_settings() -> dict:
    """Keyword arguments of :func:`evaluate_batch` for WeatherDepth's DrivingStereo protocol.

    Valid pixels are gt > 0 (no cap), the prediction is always median-scaled per image and clamped to
    [1e-3, 80] (``WD: Evaluate.py`` with ``--eval_mono``).
    """
    return dict(min_depth=0.0, cap=None, clamp_max=WEATHERDEPTH_MAX_DEPTH, median_scaling=True,
                clamp_min=WEATHERDEPTH_MIN_DEPTH)


def evaluate_image_weatherdepth(gt_map: torch.Tensor, pred_map: torch.Tensor) -> dict[str, float] | None:
    """Metrics of one image under WeatherDepth's DrivingStereo protocol (see :func:`weatherdepth_settings`)."""
    return evaluate_image(gt_map, pred_map, **weatherdepth_settings())
