"""Manydepth self-supervised training of the day model with its mono teacher (paper §3.1, Eq. 4).

Implemented (Manydepth `trainer.py`, md4all velocity):
- poses for the pairs (-1, 0) and (+1, 0) from ONE batched pose-network call;
- multi-frame network on (-1, 0) with the (detached) predicted pose; per sample, static-camera augmentation
  (lookup := current frame, p = `static_camera_p`) or else zero-pose augmentation (p = `zero_pose_p`);
- mono teacher on frame 0 trained on the same photometric loss with auto-masking;
- reprojection of frames +-1 into 0 at 4 scales upsampled to full resolution, `ssim_weight` SSIM + L1,
  per-pixel minimum, auto-masking; for the multi-frame net the mask also drops unreliable cost-volume pixels
  and augmented samples, which instead follow the mono teacher (consistency loss, scale 0);
- edge-aware smoothness `smoothness_weight` / 2^s on mean-normalised disparity;
- velocity loss `velocity_weight` | |t_pred| - |t_gt| | on both pairs from the GT relative poses;
- at `freeze_teacher_epoch` the mono teacher and the pose network are frozen (eval, no grad); their terms
  are then reported as 0.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor

from syn2real import geometry
from syn2real.config import TrainDayParams
from syn2real.losses import consistency, photometric, smoothness, velocity
from syn2real.train.compiling import compiled_or_eager
from syn2real.train.objectives.base import ModuleObjective

TEACHER_PARTS = ("mono_encoder", "mono_depth", "pose_encoder", "pose")
PARTS = ("encoder", "depth") + TEACHER_PARTS
TERMS = ("photo_multi", "photo_mono", "smooth_multi", "smooth_mono", "consistency", "velocity", "pose_gt")
MIRROR_X = torch.diag(torch.tensor([-1.0, 1.0, 1.0, 1.0]))


def ground_truth_poses(batch: dict) -> dict[int, Tensor]:
    """The index's relative poses (frame 0 -> f), mirrored for horizontally flipped samples (F T F)."""
    out = {}
    for f in (-1, 1):
        T = batch[("relative_pose", f)].float()
        flipped = batch.get("flipped")
        if flipped is not None:
            F_ = MIRROR_X.to(T)
            mirrored = F_ @ T @ F_
            T = torch.where(torch.as_tensor(flipped, device=T.device).view(-1, 1, 1), mirrored, T)
        out[f] = T
    return out


def init_disparity_bias(decoder: torch.nn.Module, depth: float, min_depth: float, max_depth: float) -> None:
    """Set the bias of every disparity head so a zero feature map predicts `depth` metres.

    Manydepth's heads start at sigmoid(0), i.e. ~0.2 m with the 0.1-80 m range: far below the fixed 3.5-80 m
    matching bins, so the matching mask rejects every pixel until the mono net has learned metres. Starting
    inside the bin range lets the cost volume take part from the first steps of a short from-scratch run.
    """
    s = (1.0 / depth - 1.0 / max_depth) / (1.0 / min_depth - 1.0 / max_depth)
    logit = float(torch.logit(torch.tensor(s, dtype=torch.float64)))
    for name, module in decoder.named_modules():
        if isinstance(module, torch.nn.Conv2d) and module.out_channels == 1 and module.bias is not None:
            with torch.no_grad():
                module.bias.fill_(logit)


class DayObjective(ModuleObjective):
    """Manydepth + mono teacher + md4all velocity on daytime video (batch keys of docs/contracts.md).

    Paper: Eq. (4)
    """

    def __init__(self, model: Any, p: TrainDayParams, *, num_scales: int, min_depth: float, max_depth: float,
                 height: int, width: int, compile_losses: bool = False) -> None:
        self.model, self.p = model, p
        self.photometric_error = compiled_or_eager(photometric.photometric_error, compile_losses)
        self.num_scales, self.min_depth, self.max_depth = num_scales, min_depth, max_depth
        self.height, self.width = height, width
        self.trainable = {name: getattr(model, name) for name in PARTS}
        self.frozen = {}
        self.teacher_frozen = False
        if p.init_depth is not None:
            for decoder in (model.depth, model.mono_depth):
                init_disparity_bias(decoder, p.init_depth, min_depth, max_depth)

    def on_epoch_start(self, epoch: int) -> None:
        self.teacher_frozen = epoch >= self.p.freeze_teacher_epoch
        for name in TEACHER_PARTS:
            self.trainable[name].requires_grad_(not self.teacher_frozen)

    def train_mode(self) -> None:
        super().train_mode()
        if self.teacher_frozen:
            for name in TEACHER_PARTS:
                self.trainable[name].eval()

    def _poses(self, batch: dict) -> dict[int, Tensor]:
        """T (B, 4, 4) mapping frame-0 points into frame f, for f = -1, +1, in one pose-network call."""
        cur = batch[("color_aug", 0, 0)]
        source = torch.cat([batch[("color_aug", -1, 0)], batch[("color_aug", 1, 0)]])
        with torch.set_grad_enabled(not self.teacher_frozen and torch.is_grad_enabled()):
            previous = torch.arange(2 * cur.shape[0], device=cur.device) < cur.shape[0]
            T = self.model.predict_pose(source, torch.cat([cur, cur]), previous=previous)[-1]
        T_prev, T_next = T.float().chunk(2)
        return {-1: T_prev, 1: T_next}

    def _matching_inputs(self, batch: dict, T_prev: Tensor) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """Lookup frame, matching pose, zero-pose flags (B,) and augmented flags (B, 1, 1, 1)."""
        cur, lookup = batch[("color_aug", 0, 0)], batch[("color_aug", -1, 0)]
        u = torch.rand(cur.shape[0], device=cur.device)
        static = u < self.p.static_camera_p
        zero = (~static) & (u < self.p.static_camera_p + self.p.zero_pose_p)
        lookup = torch.where(static.view(-1, 1, 1, 1), cur, lookup)
        augmented = (static | zero).to(cur.dtype).view(-1, 1, 1, 1)
        return lookup, T_prev.detach(), zero, augmented

    def _full_res_depths(self, outputs: dict) -> list[Tensor]:
        """Depth (B, 1, H, W) per scale from disparities upsampled to full resolution (monodepth2 v2)."""
        out = []
        for s in range(self.num_scales):
            disp = F.interpolate(outputs[("disp", s)].float(), size=(self.height, self.width),
                                 mode="bilinear", align_corners=False)
            out.append(geometry.disp_to_depth(disp, self.min_depth, self.max_depth)[1])
        return out

    def _reprojection_errors(self, batch: dict, depth: Tensor, poses: dict[int, Tensor]) -> Tensor:
        target = batch[("color", 0, 0)].float()
        K, inv_K = batch[("K", 0)].float(), batch[("inv_K", 0)].float()
        errors = [self.photometric_error(
            geometry.warp(batch[("color", f, 0)].float(), depth, poses[f], K, inv_K), target, self.p.ssim_weight)
            for f in (-1, 1)]
        return torch.cat(errors, 1)

    def _identity_errors(self, batch: dict) -> Tensor:
        target = batch[("color", 0, 0)].float()
        return torch.cat([self.photometric_error(batch[("color", f, 0)].float(), target, self.p.ssim_weight)
                          for f in (-1, 1)], 1)

    def _smoothness(self, batch: dict, outputs: dict) -> Tensor:
        total = sum(smoothness.edge_aware_smoothness(outputs[("disp", s)].float(), batch[("color", 0, s)].float())
                    * smoothness.smoothness_weight(s, self.p.smoothness_weight) for s in range(self.num_scales))
        return total / self.num_scales

    def _multi_terms(self, batch: dict, multi: dict, mono_depths: list[Tensor], poses: dict[int, Tensor],
                     identity: Tensor, augmented: Tensor) -> dict[str, Tensor]:
        depths = self._full_res_depths(multi)
        keep = torch.ones_like(depths[0])
        if "lowest_cost" in multi:  # Manydepth's matching mask: best-bin depth vs mono depth
            lowest = F.interpolate(multi["lowest_cost"].float(), size=keep.shape[-2:], mode="nearest")
            keep = consistency.matching_mask(mono_depths[0], 1.0 / lowest.clamp_min(1e-6))
        confidence = multi.get("confidence")
        if confidence is not None:
            confidence = F.interpolate(confidence.float(), size=keep.shape[-2:], mode="nearest")
        keep, _ = consistency.multi_frame_masks(keep, confidence, augmented)
        photo, cons_mask = [], None
        for s, depth in enumerate(depths):
            errors = self._reprojection_errors(batch, depth, poses)
            auto, _ = photometric.automask(errors, identity)
            mask = auto * keep
            photo.append(photometric.masked_mean(photometric.min_reprojection(errors), mask))
            cons_mask = 1 - mask if s == 0 else cons_mask
        terms = {"photo_multi": torch.stack(photo).mean(), "smooth_multi": self._smoothness(batch, multi)}
        cons = consistency.consistency_loss(depths[0], mono_depths[0], cons_mask) if self.p.consistency else None
        terms["consistency"] = cons if cons is not None else depths[0].new_zeros(())
        return terms

    def _mono_terms(self, batch: dict, mono: dict, depths: list[Tensor], poses: dict[int, Tensor],
                    identity: Tensor) -> dict[str, Tensor]:
        photo = [photometric.reprojection_loss(self._reprojection_errors(batch, d, poses), identity)
                 for d in depths]
        return {"photo_mono": torch.stack(photo).mean(), "smooth_mono": self._smoothness(batch, mono)}

    def _velocity(self, batch: dict, poses: dict[int, Tensor]) -> Tensor:
        t_pred = torch.cat([poses[f][:, :3, 3] for f in (-1, 1)])
        t_gt = torch.cat([batch[("relative_pose", f)][:, :3, 3].float() for f in (-1, 1)])
        return self.p.velocity_weight * velocity.velocity_loss(t_pred, t_gt)

    def _pose_supervision(self, predicted: dict[int, Tensor], truth: dict[int, Tensor]) -> Tensor:
        """L1 between predicted and ground-truth relative poses (translation in m, rotation matrix entries)."""
        return sum(((predicted[f][:, :3, :] - truth[f][:, :3, :]).abs().mean()) for f in (-1, 1)) / 2

    def step(self, batch: dict) -> dict[str, Tensor]:
        predicted = self._poses(batch)
        poses = ground_truth_poses(batch) if self.p.warp_pose == "ground_truth" else predicted
        lookup, T_match, zero, augmented = self._matching_inputs(batch, poses[-1])
        cur = batch[("color_aug", 0, 0)]
        multi = self.model.forward_multi(cur, lookup, T_match, batch[("K", 0)], batch[("inv_K", 0)],
                                         zero_pose=zero)
        with torch.set_grad_enabled(not self.teacher_frozen and torch.is_grad_enabled()):
            mono = self.model.forward_mono(cur)
        mono_depths = self._full_res_depths(mono)
        # The losses read the full-resolution frames 18 times a step: float32 and row-major once (the
        # fused photometric kernel is ~25 % slower on channels-last 3-channel images).
        batch = {**batch, **{("color", f, 0): batch[("color", f, 0)].float().contiguous() for f in (-1, 0, 1)}}
        identity = self._identity_errors(batch)
        terms = self._multi_terms(batch, multi, mono_depths, poses, identity, augmented)
        zero_t = identity.new_zeros(())
        terms["pose_gt"] = zero_t
        if self.teacher_frozen:
            terms.update(photo_mono=zero_t, smooth_mono=zero_t, velocity=zero_t)
        else:
            terms.update(self._mono_terms(batch, mono, mono_depths, poses, identity))
            terms["velocity"] = self._velocity(batch, predicted)
            if self.p.warp_pose == "ground_truth":
                terms["pose_gt"] = self.p.pose_gt_weight * self._pose_supervision(predicted, poses)
        terms = {name: terms[name] for name in TERMS}
        terms["loss"] = torch.stack(list(terms.values())).sum()
        return terms

    def export(self, folder: Path) -> None:
        from syn2real.models import save_weights_folder

        save_weights_folder(self.model, folder, self.height, self.width)

    def extra_state(self) -> dict[str, Any]:
        return {"teacher_frozen": self.teacher_frozen}
