"""Synthetic Adaptation (paper §3.2): L_syn = w_d L_d + w_cv L_cv + w_T L_T (+ w_feat L_feat ablation).

The frozen day model sees the clean daytime `color` frames, once per batch under no_grad; the student
(initialised from the day model) sees `color_aug`, the synthetic night/rain version (train_sa.mix). As the
authors' code: the student's matching pose is detached, so its pose network learns only from L_T; L_d is
computed per decoder scale at native resolution; per sample the student gets the static-camera /
zero-pose matching augmentation (p = train_sa.static_camera_p / zero_pose_p), the teacher never.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from torch import Tensor

from syn2real.config import SAVariant
from syn2real.losses import distill
from syn2real.train.objectives.base import ModuleObjective

STUDENT_PARTS = ("encoder", "depth", "pose_encoder", "pose")


def teacher_pass(model: Any, batch: dict, key: str, need_hl: bool, hl_edge_mask: str) -> dict[str, Any]:
    """A frozen model on frames (-1, 0) of `key` with its own pose; no grad. Adds "axisangle", "translation"."""
    # no_grad, not inference_mode: the same time (1.24 vs 1.23 s, 64x192 batch 8 fp32, docs/scaling.md), and an
    # inference tensor cannot be saved for backward (L_cd with `denominator: code` divides by the teacher depth)
    with torch.no_grad():
        axisangle, translation, T = model.predict_pose(batch[(key, -1, 0)], batch[(key, 0, 0)])
        out = dict(model.forward_multi(batch[(key, 0, 0)], batch[(key, -1, 0)], T, batch[("K", 0)],
                                       batch[("inv_K", 0)], need_hl=need_hl, hl_edge_mask=hl_edge_mask))
    out.update(axisangle=axisangle, translation=translation)
    return out


def matching_augmentation(cur: Tensor, lookup: Tensor, static_p: float, zero_p: float) -> tuple[Tensor, Tensor]:
    """Manydepth's per-sample augmentation: lookup := current (p = static_p), else zero pose (p = zero_p).

    Returns:
        The lookup frames (B, 3, H, W) and the zero-pose flags (B,) bool.
    """
    u = torch.rand(cur.shape[0], device=cur.device)
    static = u < static_p
    zero = (~static) & (u < static_p + zero_p)
    return torch.where(static.view(-1, 1, 1, 1), cur, lookup), zero


def student_pass(model: Any, batch: dict, need_hl: bool, hl_edge_mask: str, static_p: float,
                 zero_p: float) -> dict[str, Any]:
    """The student on `color_aug` (-1, 0): pose with grad, matching with the detached pose."""
    cur, prev = batch[("color_aug", 0, 0)], batch[("color_aug", -1, 0)]
    axisangle, translation, T = model.predict_pose(prev, cur)
    lookup, zero = matching_augmentation(cur, prev, static_p, zero_p)
    out = dict(model.forward_multi(cur, lookup, T.detach(), batch[("K", 0)], batch[("inv_K", 0)],
                                   zero_pose=zero, need_hl=need_hl, hl_edge_mask=hl_edge_mask))
    out.update(axisangle=axisangle, translation=translation)
    return out


def depths(out: dict, num_scales: int) -> list[Tensor]:
    return [out[("depth", s)].float() for s in range(num_scales)]


def cost_volume_term(student: dict, teacher: dict, weight: float) -> Tensor:
    """Weighted L_cv between the high-level cost volumes; a zero (not computed) when `weight` is 0."""
    if weight <= 0:
        return student[("depth", 0)].new_zeros((), dtype=torch.float32)
    return weight * distill.cost_volume_loss(student["hl_cost_volume"].float(), teacher["hl_cost_volume"].float())


def pose_terms(student: dict, teacher: dict, weight: float) -> dict[str, Tensor]:
    """Weighted L_T split into its "rot" and "trans" parts."""
    pose = distill.pose_loss(student["axisangle"].float(), student["translation"].float(),
                             teacher["axisangle"].float(), teacher["translation"].float())
    return {"rot": weight * pose["rot"], "trans": weight * pose["trans"]}


def distill_terms(student: dict, teacher: dict, w: SAVariant, num_scales: int) -> dict[str, Tensor]:
    """Weighted L_d, L_cv, L_T (rot + trans) and L_feat of a student against a frozen teacher.

    Paper: Eq. (8)
    """
    zero = student[("depth", 0)].new_zeros((), dtype=torch.float32)
    terms = {"depth": w.w_d * distill.depth_pseudo_label_loss(depths(student, num_scales),
                                                              depths(teacher, num_scales))}
    terms["cv"] = cost_volume_term(student, teacher, w.w_cv)
    terms.update(pose_terms(student, teacher, w.w_T))
    terms["feat"] = (w.w_feat * distill.feature_loss([f.float() for f in student["features"]],
                                                     [f.float() for f in teacher["features"]])
                     if w.w_feat > 0 else zero)
    return terms


class SAObjective(ModuleObjective):
    """Student on synthetic adverse frames against the frozen day model on the daytime originals."""

    def __init__(self, student: Any, day: Any, variant: SAVariant, *, num_scales: int, cv_edge_mask: str,
                 static_camera_p: float, zero_pose_p: float, height: int, width: int) -> None:
        self.student, self.day, self.variant = student, day, variant
        self.num_scales, self.cv_edge_mask = num_scales, cv_edge_mask
        self.static_p, self.zero_p, self.height, self.width = static_camera_p, zero_pose_p, height, width
        self.trainable = {name: getattr(student, name) for name in STUDENT_PARTS}
        self.frozen = {name: getattr(day, name) for name in STUDENT_PARTS}
        self.freeze_frozen()

    def step(self, batch: dict) -> dict[str, Tensor]:
        need_hl = self.variant.w_cv > 0
        teacher = teacher_pass(self.day, batch, "color", need_hl, self.cv_edge_mask)
        student = student_pass(self.student, batch, need_hl, self.cv_edge_mask, self.static_p, self.zero_p)
        terms = distill_terms(student, teacher, self.variant, self.num_scales)
        terms["loss"] = torch.stack(list(terms.values())).sum()
        return terms

    def export(self, folder: Path) -> None:
        from syn2real.models import save_weights_folder

        save_weights_folder(self.student, folder, self.height, self.width)
