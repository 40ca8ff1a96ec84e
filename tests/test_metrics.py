"""Metrics against hand-computed values, the valid mask, median scaling, upsampling and per-image averaging."""

import math

import numpy as np

import pytest
import torch

from syn2real.evaluation.aggregate import METRIC_NAMES, aggregate_rows, condition_groups
from syn2real.evaluation.metrics import (
    compute_depth_metrics,
    evaluate_batch,
    evaluate_image,
    evaluate_image_weatherdepth,
    median_scale,
    upsample_to,
    valid_mask,
)


def test_four_pixel_example_by_hand():
    gt = torch.tensor([1.0, 2.0, 4.0, 10.0])
    pred = torch.tensor([1.0, 3.0, 3.0, 18.0])
    m = compute_depth_metrics(gt, pred)
    # |d|/gt = 0, .5, .25, .8 ; d^2/gt = 0, .5, .25, 6.4 ; d^2 = 0, 1, 1, 64
    assert m["abs_rel"] == pytest.approx((0 + 0.5 + 0.25 + 0.8) / 4)
    assert m["sq_rel"] == pytest.approx((0 + 0.5 + 0.25 + 6.4) / 4)
    assert m["rmse"] == pytest.approx(math.sqrt(66 / 4))
    logs = [0, math.log(1.5), math.log(4 / 3), math.log(1.8)]
    assert m["rmse_log"] == pytest.approx(math.sqrt(sum(x * x for x in logs) / 4))
    # ratios 1, 1.5, 1.333, 1.8 -> < 1.25: one ; < 1.5625: three ; < 1.953: all four
    assert (m["a1"], m["a2"], m["a3"]) == pytest.approx((0.25, 0.75, 1.0))


def test_perfect_prediction():
    gt = torch.linspace(1, 70, 50)
    m = compute_depth_metrics(gt, gt.clone())
    assert m["abs_rel"] == 0 and m["rmse"] == 0 and m["rmse_log"] == 0
    assert m["a1"] == m["a2"] == m["a3"] == 1


def test_metrics_reject_mismatched_shapes():
    with pytest.raises(ValueError):
        compute_depth_metrics(torch.ones(3), torch.ones(4))


def test_valid_mask_is_strict_and_caps():
    gt = torch.tensor([0.0, 0.1, 0.2, 49.9, 50.0, 79.0, 80.0])
    assert valid_mask(gt, 0.1, 50.0).tolist() == [False, False, True, True, False, False, False]
    assert valid_mask(gt, 0.1, 80.0).tolist() == [False, False, True, True, True, True, False]
    assert valid_mask(gt, 0.0, None).tolist() == [False] + [True] * 6


def test_median_scaling_makes_scaled_prediction_perfect():
    gt = torch.rand(4, 6) * 30 + 2
    raw = evaluate_image(gt, 2 * gt, 0.1, 80.0, 80.0, median_scaling=False)
    med = evaluate_image(gt, 2 * gt, 0.1, 80.0, 80.0, median_scaling=True)
    assert raw["abs_rel"] == pytest.approx(1.0)
    assert med["abs_rel"] == pytest.approx(0.0, abs=1e-12) and med["a1"] == 1
    assert torch.allclose(median_scale(torch.tensor([2.0, 4.0, 6.0]), torch.tensor([1.0, 2.0, 3.0])),
                          torch.tensor([1.0, 2.0, 3.0]))


def test_clamping_happens_after_median_scaling():
    gt = torch.tensor([[10.0, 10.0, 10.0]])
    pred = torch.tensor([[0.01, 1.0, 100.0]])
    # raw: clamp to [0.1, 80] -> 0.1, 1, 80 ; scaled by 10/1 first -> 0.1, 10, 1000 -> clamped 0.1, 10, 80
    raw = evaluate_image(gt, pred, 0.1, 80.0, 80.0, median_scaling=False)
    med = evaluate_image(gt, pred, 0.1, 80.0, 80.0, median_scaling=True)
    assert raw["abs_rel"] == pytest.approx((0.99 + 0.9 + 7.0) / 3)
    assert med["abs_rel"] == pytest.approx((0.99 + 0.0 + 7.0) / 3)


def test_image_without_valid_gt_is_skipped():
    assert evaluate_image(torch.zeros(4, 4), torch.ones(4, 4), 0.1, 80.0, 80.0, False) is None
    assert evaluate_image(torch.full((4, 4), 90.0), torch.ones(4, 4), 0.1, 80.0, 80.0, False) is None


def test_upsampling_to_gt_resolution_align_corners():
    pred = torch.tensor([[1.0, 3.0]])  # 1 x 2 -> 1 x 5 with align_corners=True: endpoints kept, linear between
    up = upsample_to(pred, (1, 5))
    assert torch.allclose(up, torch.tensor([[1.0, 1.5, 2.0, 2.5, 3.0]], dtype=up.dtype))
    gt = torch.full((4, 8), 2.0)
    m = evaluate_image(gt, torch.full((1, 2, 4), 2.0), 0.1, 80.0, 80.0, False)
    assert m["abs_rel"] == pytest.approx(0.0, abs=1e-6)


def test_weatherdepth_protocol_has_no_cap_and_always_median_scales():
    gt = torch.tensor([[0.05, 100.0, 0.0, 10.0]])
    pred = 3 * gt.clamp(min=1e-3)
    m = evaluate_image_weatherdepth(gt, pred)
    # 0.05 and 100 m count (gt > 0, no cap); median scaling removes the factor 3, but 300 m clamps to 80
    md = evaluate_image(gt, pred, 0.1, 80.0, 80.0, median_scaling=True)
    assert md["abs_rel"] == pytest.approx(0.0, abs=1e-12)  # md4all: only the 10 m pixel is valid
    assert m["abs_rel"] == pytest.approx((0 + 0.2 + 0) / 3)


def _row(cond, value):
    row = {"condition": cond}
    row.update({m: value for m in METRIC_NAMES})
    row.update({m + "_median": value / 2 for m in METRIC_NAMES})
    return row


def test_per_image_mean_differs_from_pixel_pooling():
    # image A: 1 valid pixel with abs_rel 1 ; image B: 3 valid pixels with abs_rel 0
    gt_a, pred_a = torch.tensor([[1.0, 0.0, 0.0, 0.0]]), torch.tensor([[2.0, 5.0, 5.0, 5.0]])
    gt_b, pred_b = torch.tensor([[0.0, 4.0, 4.0, 4.0]]), torch.tensor([[9.0, 4.0, 4.0, 4.0]])
    rows = []
    for gt, pred in ((gt_a, pred_a), (gt_b, pred_b)):
        r = {"condition": "day"}
        r.update(evaluate_image(gt, pred, 0.1, 80.0, 80.0, False))
        r.update({k + "_median": v for k, v in evaluate_image(gt, pred, 0.1, 80.0, 80.0, True).items()})
        rows.append(r)
    per_image = aggregate_rows(rows)["day"]["abs_rel"]
    mask = torch.cat([gt_a, gt_b], 1) > 0.1
    pooled = compute_depth_metrics(torch.cat([gt_a, gt_b], 1)[mask], torch.cat([pred_a, pred_b], 1)[mask])
    assert per_image == pytest.approx(0.5) and pooled["abs_rel"] == pytest.approx(0.25)


def test_aggregate_groups_counts_and_median_block():
    rows = [_row("day", 0.1), _row("day", 0.3), _row("night", 0.5), _row("night-rain", 0.7)]
    agg = aggregate_rows(rows)
    assert list(agg)[:3] == ["day", "night", "rain"]
    assert agg["day"]["abs_rel"] == pytest.approx(0.2) and agg["day"]["count"] == 2
    assert agg["night"]["count"] == 2 and agg["night"]["rmse"] == pytest.approx(0.6)
    assert agg["rain"]["count"] == 1 and agg["all"]["count"] == 4
    assert agg["all"]["a1"] == pytest.approx(0.4)
    assert agg["median_scaled"]["day"]["abs_rel"] == pytest.approx(0.1)
    assert condition_groups("day-clear") == ["day", "clear"]


def _numpy_reference(gt, pred, median_scaling):
    """monodepth2's evaluate_depth.py, image by image, in numpy (an independent implementation)."""
    out = []
    for g, p in zip(gt, pred):
        mask = (g > 0.1) & (g < 80)
        if not mask.any():
            out.append(None)
            continue
        g, p = g[mask], p[mask]
        if median_scaling:
            p = p * np.sort(g)[(len(g) - 1) // 2] / np.sort(p)[(len(p) - 1) // 2]  # torch's lower median
        p = np.clip(p, 0.1, 80)
        thresh = np.maximum(g / p, p / g)
        out.append({"abs_rel": np.mean(np.abs(g - p) / g), "sq_rel": np.mean((g - p) ** 2 / g),
                    "rmse": np.sqrt(np.mean((g - p) ** 2)), "rmse_log": np.sqrt(np.mean((np.log(g) - np.log(p)) ** 2)),
                    "a1": np.mean(thresh < 1.25), "a2": np.mean(thresh < 1.25**2), "a3": np.mean(thresh < 1.25**3)})
    return out


@pytest.mark.parametrize("median_scaling", [False, True])
def test_batched_evaluation_matches_numpy_reference_per_image(median_scaling):
    gen = torch.Generator().manual_seed(0)
    gt = torch.rand(3, 1, 6, 10, generator=gen) * 90  # some pixels beyond the cap, some below 0.1 m
    gt[gt < 5] = 0
    gt[2] = 0  # no valid pixel: not scored
    pred = torch.rand(3, 1, 6, 10, generator=gen) * 100 + 0.01
    scored, got = evaluate_batch(gt, pred, 0.1, 80.0, 80.0, median_scaling)
    ref = _numpy_reference(gt[:, 0].reshape(3, -1).double().numpy(), pred[:, 0].reshape(3, -1).double().numpy(),
                           median_scaling)
    assert scored.tolist() == [r is not None for r in ref] == [True, True, False]
    for i in range(2):
        for name in METRIC_NAMES:
            assert got[name][i].item() == pytest.approx(ref[i][name], rel=1e-9), name


def test_depth_range_sums_by_hand():
    from syn2real.evaluation.aggregate import range_names
    from syn2real.evaluation.metrics import depth_range_sums

    # image 0: gt 2 m (pred 3: |d|/gt = 0.5, ln 1.5) and 30 m (pred 15: 0.5, ln 0.5); image 1: gt 50 m exact
    gt = torch.tensor([2.0, 30.0, 50.0])
    pred = torch.tensor([3.0, 15.0, 50.0])
    out = depth_range_sums(gt, pred, torch.tensor([0, 0, 1]), 2)
    assert range_names() == ["0_5", "5_10", "10_20", "20_40", "40_inf"]
    assert out["n_0_5"].tolist() == [1.0, 0.0] and out["n_20_40"].tolist() == [1.0, 0.0]
    assert out["n_40_inf"].tolist() == [0.0, 1.0] and out["n_5_10"].sum() == 0
    assert out["abs_rel_sum_0_5"].tolist() == pytest.approx([0.5, 0.0])
    assert out["log_ratio_sum_0_5"][0].item() == pytest.approx(math.log(1.5))
    assert out["log_ratio_sum_20_40"][0].item() == pytest.approx(math.log(0.5))
    assert out["abs_rel_sum_40_inf"].tolist() == [0.0, 0.0]
    # the range sums add up to the pooled AbsRel of all pixels
    total = sum(out[f"abs_rel_sum_{r}"].sum() for r in range_names()) / 3
    assert total.item() == pytest.approx(((gt - pred).abs() / gt).mean().item())


def test_score_batch_rows_carry_range_sums_for_md4all_only():
    from syn2real.evaluation.inference import EvalProtocol, score_batch

    gt = torch.zeros(1, 1, 4, 4)
    gt[0, 0, :2] = 4.0
    gt[0, 0, 2:] = 30.0
    pred = torch.full((1, 1, 4, 4), 6.0)
    row = score_batch(gt, pred, EvalProtocol("md4all", 0.1, 80.0, 80.0))[0]
    assert row["n_0_5"] == 8 and row["n_20_40"] == 8
    assert row["abs_rel_sum_0_5"] == pytest.approx(8 * 0.5)
    assert row["abs_rel"] == pytest.approx((8 * 0.5 + 8 * 0.8) / 16)
    wd = score_batch(gt, pred, EvalProtocol("weatherdepth", 1e-3, None, 80.0))[0]
    assert "n_0_5" not in wd
