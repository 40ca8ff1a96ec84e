"""Consistency reweighting of Real Adaptation (paper Eq. 7-9): C, W = C + ε and L_cd.

Where the frozen SA model and the frozen day model agree on a real image, the SA pseudo-label is probably
right and gets weight up to 1 + ε; where they disagree it keeps only the weak weight ε.
"""

from __future__ import annotations

from typing import Literal

import torch
from torch import Tensor

from syn2real.errors import UserError
from syn2real.losses.distill import Denominator, Maps, depth_pseudo_label_loss

BETA = 1.0  # paper and code: scale of the disagreement in the exponent
EPSILON = 1.0  # paper and code: weight bias that keeps a weak supervision on inconsistent pixels


def consistency_map(
    d_syn: Tensor, d_day: Tensor, beta: float = BETA, denominator: Literal["paper", "code"] = "paper"
) -> Tensor:
    """C = exp(-β |D_syn - D_day| / D_syn) (paper Eq. 7) or / D_day (the code, computed on disparities).

    Paper: Eq. (9)

    Args:
        d_syn: depth of the frozen SA model, (B, 1, H, W), positive.
        d_day: depth of the frozen day model on the same image, (B, 1, H, W), positive.
        beta: scale of the disagreement.
        denominator: "paper" divides by D_syn; "code" by D_day (= |d_syn - d_day| / d_syn in disparity).

    Returns:
        Confidence in (0, 1], (B, 1, H, W), 1 where the two models agree; detached.
    """
    d_syn, d_day = d_syn.detach(), d_day.detach()
    if denominator == "paper":
        scale = d_syn
    elif denominator == "code":
        scale = d_day
    else:
        raise UserError(f"unknown train_ra.denominator '{denominator}'; use 'paper' (divide by D_syn) or "
                        f"'code' (the authors' disparity form, which divides by D_day).")
    return torch.exp(-beta * (d_syn - d_day).abs() / scale)


def reweight(confidence: Tensor, epsilon: float = EPSILON) -> Tensor:
    """W = C + ε (paper Eq. 8), in (ε, 1 + ε] for C in (0, 1].

    Paper: Eq. (10)

    Args:
        confidence: C, (B, 1, H, W).
        epsilon: weight bias.

    Returns:
        W, (B, 1, H, W); detached. (C below ~1e-7 (float32) or ~1e-16 (float64) rounds W to exactly ε.)
    """
    return confidence.detach() + epsilon


def reweighted_pseudo_label_loss(
    d_real: Maps, d_syn: Maps, weight: Maps | None, denominator: Denominator = "student"
) -> Tensor:
    """L_cd = mean W · |D_real - D_syn| / D_real (paper Eq. 9), averaged over scales.

    Paper: Eq. (11)

    Args:
        d_real: student depth on real images, (B, 1, H, W) or one map per scale.
        d_syn: frozen SA model depth, same shape(s); never receives a gradient.
        weight: W from `reweight`, same shape(s), or None for W = 1 (the ablation's plain RA).
        denominator: "student" (paper: D_real) or "teacher" (code: D_syn).

    Returns:
        Scalar loss.
    """
    return depth_pseudo_label_loss(d_real, d_syn, weight, denominator)
