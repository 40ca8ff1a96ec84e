"""Distillation and reweighting terms: L_d, L_cv, L_T, L_feat, C, W, L_cd."""

from __future__ import annotations

import math

import pytest
import torch

from syn2real.errors import UserError
from syn2real.losses import (
    consistency_map,
    cost_volume_loss,
    depth_pseudo_label_loss,
    feature_loss,
    pose_loss,
    reweight,
    reweighted_pseudo_label_loss,
)


def _depth(seed: int, shape=(2, 1, 8, 12), dtype=torch.float32) -> torch.Tensor:
    return 1 + 79 * torch.rand(shape, generator=torch.Generator().manual_seed(seed), dtype=dtype)


def test_pseudo_label_loss_identical_is_zero() -> None:
    d = _depth(0)
    assert depth_pseudo_label_loss(d, d).item() == 0.0
    assert depth_pseudo_label_loss([d, d[..., ::2, ::2]], [d, d[..., ::2, ::2]], denominator="teacher").item() == 0.0


@pytest.mark.parametrize(("denominator", "expected"), [("student", 0.1 / 1.1), ("teacher", 0.1)])
def test_pseudo_label_loss_ten_percent_offset(denominator: str, expected: float) -> None:
    teacher = _depth(1)
    loss = depth_pseudo_label_loss(1.1 * teacher, teacher, denominator=denominator)
    assert loss.item() == pytest.approx(expected, rel=1e-5)


def test_pseudo_label_loss_averages_scales_and_applies_weight() -> None:
    t0, t1 = _depth(2), _depth(3, (2, 1, 4, 6))
    students, teachers = [1.1 * t0, 1.2 * t1], [t0, t1]
    assert depth_pseudo_label_loss(students, teachers, denominator="teacher").item() == pytest.approx(0.15, rel=1e-5)
    weights = [torch.full_like(t0, 2.0), torch.full_like(t1, 1.0)]
    loss = depth_pseudo_label_loss(students, teachers, weights, denominator="teacher")
    assert loss.item() == pytest.approx((2 * 0.1 + 0.2) / 2, rel=1e-5)


def test_teacher_form_equals_code_disparity_form() -> None:
    student, teacher = _depth(4, dtype=torch.float64), _depth(5, dtype=torch.float64)
    disp_s, disp_t = 1 / student, 1 / teacher
    code = ((disp_s - disp_t).abs() / disp_s).mean()  # the authors' L_d on scaled disparities
    torch.testing.assert_close(depth_pseudo_label_loss(student, teacher, denominator="teacher"), code)


def test_pseudo_label_loss_gradcheck_and_teacher_gets_no_gradient() -> None:
    student = _depth(6, (1, 1, 3, 4), torch.float64).requires_grad_()
    teacher = _depth(7, (1, 1, 3, 4), torch.float64).requires_grad_()
    weight = (torch.rand(1, 1, 3, 4, dtype=torch.float64) + 1).requires_grad_()
    for denominator in ("student", "teacher"):
        assert torch.autograd.gradcheck(lambda s: depth_pseudo_label_loss(s, teacher, weight, denominator), (student,))
    depth_pseudo_label_loss(student, teacher, weight).backward()
    assert teacher.grad is None and weight.grad is None and student.grad is not None


def test_pseudo_label_loss_rejects_mismatched_scales() -> None:
    d = _depth(8)
    with pytest.raises(UserError, match="per scale"):
        depth_pseudo_label_loss([d, d], [d])
    with pytest.raises(UserError, match="denominator"):
        depth_pseudo_label_loss(d, d, denominator="label")


def test_cost_volume_loss_value_and_no_teacher_gradient() -> None:
    cv_s = torch.zeros(2, 4, 3, 5, requires_grad=True)
    cv_t = torch.zeros(2, 4, 3, 5, requires_grad=True)
    with torch.no_grad():
        cv_t[:, 0] = 2.0  # a quarter of the elements differ by 2
    loss = cost_volume_loss(cv_s, cv_t)
    assert loss.item() == pytest.approx(0.5)
    loss.backward()
    assert cv_t.grad is None and cv_s.grad.abs().sum() > 0


def test_pose_loss_is_mse_per_term() -> None:
    aa_s, tr_s = torch.zeros(2, 2, 1, 3, requires_grad=True), torch.zeros(2, 2, 1, 3, requires_grad=True)
    aa_t, tr_t = torch.full((2, 2, 1, 3), 0.1, requires_grad=True), torch.zeros(2, 2, 1, 3, requires_grad=True)
    with torch.no_grad():
        tr_t[:, 0, 0, 2] = 1.0  # forward motion in slot 0 only: 2 of 12 elements
    terms = pose_loss(aa_s, tr_s, aa_t, tr_t)
    assert set(terms) == {"rot", "trans"}
    assert terms["rot"].item() == pytest.approx(0.01)
    assert terms["trans"].item() == pytest.approx(2 / 12)
    (terms["rot"] + terms["trans"]).backward()
    assert aa_t.grad is None and tr_t.grad is None and aa_s.grad is not None


def test_feature_loss_mean_over_levels() -> None:
    fs = [torch.zeros(1, 4, 4, 4, requires_grad=True), torch.zeros(1, 8, 2, 2, requires_grad=True)]
    ft = [torch.ones(1, 4, 4, 4, requires_grad=True), torch.full((1, 8, 2, 2), 3.0, requires_grad=True)]
    loss = feature_loss(fs, ft)
    assert loss.item() == pytest.approx(2.0)
    loss.backward()
    assert all(f.grad is None for f in ft)


def test_consistency_map_known_values() -> None:
    d = _depth(9)
    torch.testing.assert_close(consistency_map(d, d), torch.ones_like(d))
    d_syn, d_day = torch.full((1, 1, 2, 2), 10.0), torch.full((1, 1, 2, 2), 15.0)
    assert consistency_map(d_syn, d_day).mean().item() == pytest.approx(math.exp(-0.5))  # 50 % of D_syn
    assert consistency_map(d_syn, d_day, beta=2.0).mean().item() == pytest.approx(math.exp(-1.0))
    assert consistency_map(d_syn, d_day, denominator="code").mean().item() == pytest.approx(math.exp(-1 / 3))
    with pytest.raises(UserError, match="train_ra.denominator"):
        consistency_map(d_syn, d_day, denominator="student")


def test_code_consistency_map_equals_disparity_formula() -> None:
    d_syn, d_day = _depth(10, dtype=torch.float64), _depth(11, dtype=torch.float64)
    disp_syn, disp_day = 1 / d_syn, 1 / d_day
    code = torch.exp(-(disp_syn - disp_day).abs() / disp_syn)  # the authors' `confidence_map` on disparities
    torch.testing.assert_close(consistency_map(d_syn, d_day, denominator="code"), code)


@pytest.mark.parametrize("epsilon", [1.0, 0.1])
def test_weight_range(epsilon: float) -> None:
    # Depths 5-80 m in float64 keep C >= e^-15 representable next to 1 + epsilon.
    d_syn = 5 + 75 * torch.rand(2, 1, 8, 12, generator=torch.Generator().manual_seed(12), dtype=torch.float64)
    d_day = 5 + 75 * torch.rand(2, 1, 8, 12, generator=torch.Generator().manual_seed(13), dtype=torch.float64)
    w = reweight(consistency_map(d_syn, d_day), epsilon)
    assert (w > epsilon).all() and (w <= 1 + epsilon).all()
    assert w.min() < epsilon + 0.5 < w.max()  # random pairs cover a wide range of agreement


def test_reweighted_loss_known_value_and_frozen_inputs() -> None:
    d_syn = torch.full((1, 1, 2, 2), 10.0, requires_grad=True)
    d_day = torch.tensor([[[[10.0, 10.0, 15.0, 15.0]]]]).reshape(1, 1, 2, 2)
    d_real = torch.full((1, 1, 2, 2), 12.5, requires_grad=True)
    w = reweight(consistency_map(d_syn, d_day))  # 2 on the left, 1 + e^-0.5 on the right
    loss = reweighted_pseudo_label_loss(d_real, d_syn, w)
    expected = (2 * 2 + 2 * (1 + math.exp(-0.5))) / 4 * (2.5 / 12.5)
    assert loss.item() == pytest.approx(expected, rel=1e-6)
    loss.backward()
    assert d_syn.grad is None and d_real.grad is not None
    plain = reweighted_pseudo_label_loss(d_real, d_syn, None)
    assert plain.item() == pytest.approx(0.2, rel=1e-6)
