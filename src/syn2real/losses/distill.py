"""Teacher-student distillation terms of Synthetic Adaptation (paper §3.2): L_d, L_cv, L_T, L_feat.

Every target (teacher output) and every weight map is detached here, so a frozen model can never receive a
gradient through these losses whatever the caller forgets.
"""

from __future__ import annotations

from typing import Literal, Sequence

import torch
from torch import Tensor

from syn2real.errors import UserError

Denominator = Literal["student", "teacher"]
Maps = Tensor | Sequence[Tensor]


def _as_list(maps: Maps) -> list[Tensor]:
    return [maps] if isinstance(maps, Tensor) else list(maps)


def relative_error(d_student: Tensor, d_teacher: Tensor, denominator: Denominator = "student") -> Tensor:
    """Per-pixel |D_s - D_t| / D_s (paper Eq. 5) or / D_t (the authors' code, an AbsRel against the label).

    The code computes |d_s - d_t| / d_s on disparities d = 1/D, which equals |D_s - D_t| / D_t in depth.

    Args:
        d_student: student depth, (B, 1, H, W), positive.
        d_teacher: pseudo-label depth, (B, 1, H, W), positive; detached here.
        denominator: "student" (paper) or "teacher" (code).

    Returns:
        Relative error map, (B, 1, H, W).
    """
    d_teacher = d_teacher.detach()
    if denominator == "student":
        return (d_student - d_teacher).abs() / d_student
    if denominator == "teacher":
        return (d_student - d_teacher).abs() / d_teacher
    raise UserError(f"unknown pseudo-label denominator '{denominator}'; use 'student' (paper Eq. 5) "
                    f"or 'teacher' (the authors' code).")


def depth_pseudo_label_loss(
    d_student: Maps, d_teacher: Maps, weight: Maps | None = None, denominator: Denominator = "student"
) -> Tensor:
    """L_d = mean W · |D_s - D_t| / D_s, averaged over the given scales (paper Eq. 5; with W, Eq. 9).

    Paper: Eq. (6)

    Args:
        d_student: student depth, (B, 1, H, W), or one such map per scale (any resolution each).
        d_teacher: teacher depth with the same shape(s); never receives a gradient.
        weight: per-pixel weights W with the same shape(s), or None for W = 1; never receives a gradient.
        denominator: "student" (paper) or "teacher" (code, see `relative_error`).

    Returns:
        Scalar loss: the mean over scales of the per-scale pixel means.
    """
    students, teachers = _as_list(d_student), _as_list(d_teacher)
    weights = [None] * len(students) if weight is None else _as_list(weight)
    if not len(students) == len(teachers) == len(weights) or not students:
        raise UserError(f"depth_pseudo_label_loss got {len(students)} student, {len(teachers)} teacher and "
                        f"{len(weights)} weight maps; pass one of each per scale.")
    terms = []
    for student, teacher, w in zip(students, teachers, weights):
        error = relative_error(student, teacher, denominator)
        terms.append((error if w is None else w.detach() * error).mean())
    return torch.stack(terms).mean()


def cost_volume_loss(cv_student: Tensor, cv_teacher: Tensor) -> Tensor:
    """L_cv = mean |cv_s - cv_t| over all elements (paper Eq. 6), zeros included as in the code.

    Paper: Eq. (7)

    Args:
        cv_student: student cost volume, (B, bins, h, w).
        cv_teacher: teacher cost volume, same shape; never receives a gradient.

    Returns:
        Scalar loss.
    """
    return (cv_student - cv_teacher.detach()).abs().mean()


def pose_loss(axisangle_s: Tensor, trans_s: Tensor, axisangle_t: Tensor, trans_t: Tensor) -> dict[str, Tensor]:
    """L_T as the authors' code: MSE on the raw pose-decoder outputs, rotation and translation separately.

    The paper writes an L2 norm; the code uses the mean squared error of the decoder's axis-angle and
    translation outputs (already x0.01 inside the decoder), averaged over every output slot.

    Args:
        axisangle_s: student axis-angle, e.g. (B, 2, 1, 3) from a Manydepth PoseDecoder.
        trans_s: student translation, same shape.
        axisangle_t: teacher axis-angle, same shape; never receives a gradient.
        trans_t: teacher translation, same shape; never receives a gradient.

    Returns:
        `{"rot": scalar, "trans": scalar}`; L_T = rot + trans.
    """
    return {
        "rot": ((axisangle_s - axisangle_t.detach()) ** 2).mean(),
        "trans": ((trans_s - trans_t.detach()) ** 2).mean(),
    }


def feature_loss(feats_student: Sequence[Tensor], feats_teacher: Sequence[Tensor]) -> Tensor:
    """L_feat (the paper's ablation): mean over encoder levels of the mean L1 between feature maps.

    Args:
        feats_student: student encoder features, one (B, C_l, H_l, W_l) tensor per level.
        feats_teacher: teacher features, same shapes; never receive a gradient.

    Returns:
        Scalar loss.
    """
    if len(feats_student) != len(feats_teacher) or not feats_student:
        raise UserError(f"feature_loss got {len(feats_student)} student and {len(feats_teacher)} teacher "
                        f"feature levels; pass the same encoder levels for both.")
    terms = [(fs - ft.detach()).abs().mean() for fs, ft in zip(feats_student, feats_teacher)]
    return torch.stack(terms).mean()
