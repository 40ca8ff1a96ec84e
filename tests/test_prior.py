"""Dist_day: pixel-weighted soft histogram over many batches, normalised; TSV round trip."""

from __future__ import annotations

import math

import pytest
import torch

from syn2real.config import PriorParams
from syn2real.errors import DataError
from syn2real.losses.dist_day import accumulate_histogram, predicted_depths, prior_tsv, read_prior

PRIOR = PriorParams(num_bins=5, min_depth=0.0 + 3.5, max_depth=13.5, softness=0.05)  # L = 2, a = 0.1


def _hand_histogram(depth: float) -> list[float]:
    """P(n) = sigma((D - b_n + L/2)/a) - sigma((D - b_n - L/2)/a), written out with math.exp."""
    sig = lambda x: 1.0 / (1.0 + math.exp(-x))  # noqa: E731
    L, a = 2.0, 0.1
    return [sig((depth - (3.5 + L * (n + 0.5)) + L / 2) / a) - sig((depth - (3.5 + L * (n + 0.5)) - L / 2) / a)
            for n in range(5)]


class ConstantDepthModel:
    """Stand-in with the model API: every pixel at `depth` metres."""

    def __init__(self, depth: float) -> None:
        self.value = depth

    def predict_pose(self, source, target):
        return None, None, torch.eye(4).expand(len(source), 4, 4)

    def forward_multi(self, image, lookup, T, K, inv_K):
        return {("depth", 0): torch.full((len(image), 1, *image.shape[-2:]), self.value)}


def test_constant_depth_model_matches_hand_histogram_and_sums_to_one():
    items = [{("color", 0, 0): torch.rand(3, 8, 12), ("color", -1, 0): torch.rand(3, 8, 12),
              ("K", 0): torch.eye(4), ("inv_K", 0): torch.eye(4)} for _ in range(20)]
    p = accumulate_histogram(predicted_depths(ConstantDepthModel(6.2), items, "fp32", torch.device("cpu")), PRIOR)
    hand = torch.tensor(_hand_histogram(6.2), dtype=torch.float64)
    assert float(p.sum()) == pytest.approx(1.0, abs=1e-12)
    torch.testing.assert_close(p, hand / hand.sum())
    assert int(p.argmax()) == 1  # 6.2 m lies in [5.5, 7.5)


def test_accumulation_is_pixel_weighted_over_the_whole_set():
    batches = [torch.full((2, 1, 4, 4), 4.0), torch.full((1, 1, 4, 4), 10.0)]
    p = accumulate_histogram(iter(batches), PRIOR)
    expected = 2 * torch.tensor(_hand_histogram(4.0)) + torch.tensor(_hand_histogram(10.0))
    torch.testing.assert_close(p, (expected / expected.sum()).double())


def test_tsv_round_trip_and_bin_check(tmp_path):
    p = accumulate_histogram(iter([torch.full((1, 1, 2, 2), 8.0)]), PRIOR)
    path = tmp_path / "dist_day.tsv"
    path.write_text(prior_tsv(p, PRIOR))
    lines = path.read_text().splitlines()
    assert lines[0] == "bin_center\tprobability" and lines[1].startswith("4.500000\t")
    assert read_prior(path, PRIOR) == pytest.approx(p.tolist(), abs=1e-9)
    with pytest.raises(DataError, match="prior.num_bins"):
        read_prior(path, PriorParams(num_bins=7, min_depth=3.5, max_depth=13.5, softness=0.05))


def test_all_depths_out_of_range_is_a_clear_error():
    with pytest.raises(DataError, match="prior.min_depth"):
        accumulate_histogram(iter([torch.full((1, 1, 2, 2), 200.0)]), PRIOR)
