"""Batched, augmentation-free inference for evaluation: single-, multi-frame and mono modes.

* ``single``: both inputs are the current frame; the pose comes from the pose net on (I0, I0), as the
  authors' RobotCar evaluation (``process_batch_val_single``).
* ``multi``: the lookup frame is -1 and the pose is the model's own prediction on (I-1, I0) (nuScenes eval).
* ``mono``: Manydepth's single-frame teacher network (our Monodepth2-style row).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Iterable, Literal, Mapping, Protocol

import torch

from syn2real.evaluation.aggregate import MEDIAN_SUFFIX
from syn2real.evaluation.metrics import (depth_range_sums, evaluate_batch, score_pixels, valid_pixels,
                                        weatherdepth_settings)
from syn2real.precision import autocast

Frames = Literal["single", "multi", "mono"]
FRAMES: tuple[str, ...] = ("single", "multi", "mono")


class DepthModel(Protocol):
    """What evaluation needs from ``syn2real.models.Syn2RealModel``."""

    def forward_multi(self, image: torch.Tensor, lookup: torch.Tensor, T_lookup: torch.Tensor,
                      K: torch.Tensor, inv_K: torch.Tensor) -> Mapping[Any, torch.Tensor]: ...

    def forward_mono(self, image: torch.Tensor) -> Mapping[Any, torch.Tensor]: ...

    def predict_pose(self, source: torch.Tensor, target: torch.Tensor) -> tuple[torch.Tensor, ...]: ...


@dataclasses.dataclass(frozen=True)
class EvalProtocol:
    """How one test set is scored (see :mod:`syn2real.evaluation.metrics`)."""

    name: Literal["md4all", "weatherdepth"]
    min_depth: float
    cap: float | None
    clamp_max: float


def predict_depth(model: DepthModel, batch: Mapping[Any, Any], frames: Frames) -> torch.Tensor:
    """Depth of frame 0 for a batch.

    Args:
        model: a loaded model in eval mode.
        batch: DepthDataset batch with ``("color", 0, 0)`` (B, 3, H, W), for ``multi`` also
            ``("color", -1, 0)``, and ``("K", 0)`` / ``("inv_K", 0)`` (B, 4, 4) at network resolution.
        frames: ``single`` | ``multi`` | ``mono``.

    Returns:
        depth in metres, shape (B, 1, H, W).
    """
    image = batch[("color", 0, 0)]
    if frames == "mono":
        return model.forward_mono(image)[("depth", 0)]
    if frames == "single":
        lookup = image
    elif frames == "multi":
        lookup = batch[("color", -1, 0)]
    else:
        raise ValueError(f"frames must be one of {FRAMES}, got {frames!r}")
    # Pose from the lookup frame to the current one, as Manydepth's ("cam_T_cam", 0, -1).
    T_lookup = model.predict_pose(lookup, image)[-1]
    outputs = model.forward_multi(image, lookup, T_lookup, batch[("K", 0)], batch[("inv_K", 0)])
    return outputs[("depth", 0)]


def score_batch(gt: torch.Tensor, pred: torch.Tensor, protocol: EvalProtocol) -> list[dict[str, float] | None]:
    """Raw and median-scaled metrics of each image as flat rows (None where no GT pixel is valid); md4all rows
    also carry the per-depth-range sums of :func:`~syn2real.evaluation.metrics.depth_range_sums` (raw scale).

    Args:
        gt: (B, 1, Hgt, Wgt) metres, 0 = invalid. pred: (B, 1, H, W) metres.
        protocol: md4all (raw + per-image median scaling) or weatherdepth (always median-scaled: both equal).
    """
    ranges: dict[str, torch.Tensor] = {}
    if protocol.name == "weatherdepth":
        scored, raw = evaluate_batch(gt, pred, **weatherdepth_settings())
        med = raw
    else:  # one upsampling and one valid-pixel selection for both scorings
        px = valid_pixels(gt, pred, protocol.min_depth, protocol.cap)
        scored, raw = score_pixels(px, protocol.min_depth, protocol.clamp_max, median_scaling=False)
        med = score_pixels(px, protocol.min_depth, protocol.clamp_max, median_scaling=True)[1]
        ranges = depth_range_sums(px.gt, px.pred.clamp(protocol.min_depth, protocol.clamp_max), px.rows,
                                  len(px.counts))
    columns = {**raw, **{k + MEDIAN_SUFFIX: v for k, v in med.items()}, **ranges}
    lists = {k: v.tolist() for k, v in columns.items()}
    return [{k: v[i] for k, v in lists.items()} if ok else None for i, ok in enumerate(scored.tolist())]


def _to_device(batch: Mapping[Any, Any], device: torch.device) -> dict:
    return {k: v.to(device) if torch.is_tensor(v) else v for k, v in batch.items()}


def run_evaluation(model: DepthModel, batches: Iterable[Mapping[Any, Any]], frames: Frames,
                   protocol: EvalProtocol, *, device: torch.device | str = "cpu", precision: str = "fp32",
                   sample_indices: frozenset[int] = frozenset()) -> tuple[list[dict], list[dict]]:
    """Score every image of every batch.

    Args:
        model: model in eval mode, already on ``device``.
        batches: DepthDataset batches (``"depth_gt"`` (B, 1, Hgt, Wgt), ``"condition"`` list[str],
            ``"index"`` (B,)).
        frames: inference mode.
        protocol: scoring protocol.
        device: where inference runs.
        precision: ``auto`` | ``fp32`` | ``bf16`` | ``fp16`` autocast for the networks (metrics always in float64).
        sample_indices: dataset indices whose input, GT and prediction are kept (qualitative figure).

    Returns:
        (rows, samples): one row per scored image (``index``, ``condition``, metrics, ``*_median``); images
        without valid GT are skipped. Samples: ``index``, ``condition``, ``image`` (H, W, 3) uint8,
        ``gt`` (Hgt, Wgt) and ``pred`` (H, W) float32 numpy arrays.
    """
    device = torch.device(device)
    rows: list[dict] = []
    samples: list[dict] = []
    with torch.inference_mode():
        for batch in batches:
            batch = _to_device(batch, device)
            with autocast(device, precision):
                depth = predict_depth(model, batch, frames)
            depth = depth.float()
            scores = score_batch(batch["depth_gt"], depth, protocol)
            for i, (idx, cond, row) in enumerate(zip(batch["index"].tolist(), batch["condition"], scores)):
                if row is not None:
                    rows.append({"index": int(idx), "condition": str(cond), **row})
                if int(idx) in sample_indices:
                    samples.append(_sample(batch, i, depth[i], int(idx), str(cond)))
    return rows, samples


def _sample(batch: Mapping[Any, Any], i: int, depth: torch.Tensor, idx: int, cond: str) -> dict:
    image = (batch[("color", 0, 0)][i].float().clamp(0, 1) * 255).round().byte().permute(1, 2, 0)
    return {"index": idx, "condition": cond, "image": image.cpu().numpy(),
            "gt": batch["depth_gt"][i, 0].float().cpu().numpy(), "pred": depth[0].cpu().numpy()}
