"""The claims' seed x scene t interval: t quantiles, hand-computed variance terms, and its coverage against the
percentile bootstrap's when training noise dominates (the reason it is the default)."""

import math

import numpy as np
import pytest

from syn2real.report import claims
from syn2real.report.seed_interval import (satterthwaite_df, seed_scene_t_interval, seeds_to_decide,
                                           student_t_cdf, student_t_quantile, variance_terms)


@pytest.mark.parametrize("df, expected", [
    (1, math.tan(math.pi * 0.475)),              # Cauchy: closed form, 12.7062
    (2, math.sqrt(2 * 0.95 ** 2 / (1 - 0.95 ** 2))),  # F(t) = 1/2 + t / (2 sqrt(2 + t^2)): 4.3027
    (5, 2.570582), (30, 2.042272),                # printed tables
    (1e7, 1.959964),                              # the normal limit
])
def test_student_t_quantile_matches_closed_forms_and_tables(df, expected):
    assert student_t_quantile(0.975, df) == pytest.approx(expected, rel=2e-6)


def test_student_t_cdf_is_symmetric_and_inverts_the_quantile():
    assert student_t_cdf(0.0, 3.0) == pytest.approx(0.5)
    assert student_t_cdf(-1.3, 2.5) == pytest.approx(1 - student_t_cdf(1.3, 2.5), abs=1e-12)
    assert student_t_cdf(student_t_quantile(0.9, 3.7), 3.7) == pytest.approx(0.9, abs=1e-9)


def test_student_t_quantile_at_fractional_df_agrees_with_scipy():
    stats = pytest.importorskip("scipy.stats")
    for df in (1.3, 2.7, 11.5):
        assert student_t_quantile(0.975, df) == pytest.approx(stats.t.ppf(0.975, df), rel=1e-6)


def test_variance_terms_by_hand():
    # diff[s, i] = a_s + b_k: seed effects +-0.1, two scenes of 2 images at 0 and 0.4.
    diff = np.array([[0.1, 0.1, 0.5, 0.5], [-0.1, -0.1, 0.3, 0.3]])
    v_seed, v_scene, n_seeds, n_scenes = variance_terms(diff, np.array([7, 7, 9, 9]))
    # per-seed means 0.3 and 0.1: var (ddof 1) 0.02, / 2 seeds
    assert v_seed == pytest.approx(0.01)
    # seed-averaged scene means 0.0 and 0.4 around mu 0.2: K / (K - 1) * sum (n_k r_k)^2 / N^2 = 2 * 0.32 / 16
    assert v_scene == pytest.approx(0.04)
    assert (n_seeds, n_scenes) == (2, 2)
    # equal sizes: the same as var(dbar_k) / K; images as the unit: var over the 4 seed-averaged images / 4
    assert variance_terms(diff)[1] == pytest.approx(np.var([0.0, 0.0, 0.4, 0.4], ddof=1) / 4)


def test_satterthwaite_df_between_its_bounds_and_exact_for_one_term():
    assert satterthwaite_df(0.01, 0.0, 3, 13) == pytest.approx(2.0)
    assert satterthwaite_df(0.0, 0.02, 3, 13) == pytest.approx(12.0)
    both = satterthwaite_df(0.01, 0.01, 3, 13)
    assert 2.0 < both < 14.0
    assert both == pytest.approx(0.02 ** 2 / (0.01 ** 2 / 2 + 0.01 ** 2 / 12))
    assert satterthwaite_df(0.0, 0.0, 2, 2) == math.inf


def test_interval_is_mean_plus_minus_t_sqrt_v():
    diff = np.array([[0.1, 0.1, 0.5, 0.5], [-0.1, -0.1, 0.3, 0.3]])
    scenes = np.array([0, 0, 1, 1])
    mean, low, high = seed_scene_t_interval(diff, scenes)
    dof = 0.05 ** 2 / (0.01 ** 2 + 0.04 ** 2)  # both terms have 1 df
    half = student_t_quantile(0.975, dof) * math.sqrt(0.05)
    assert mean == pytest.approx(0.2)
    assert (low, high) == pytest.approx((0.2 - half, 0.2 + half))


def _null_experiments(n_seeds: int, trials: int, rng: np.random.Generator):
    """(S, N) differences with no effect: a seed effect of sd 1 per seed, small scene noise (13 scenes x 4)."""
    scenes = np.repeat(np.arange(13), 4)
    for _ in range(trials):
        seed_effect = rng.normal(0.0, 1.0, size=(n_seeds, 1))
        yield seed_effect + rng.normal(0.0, 0.05, size=(n_seeds, scenes.size)), scenes


@pytest.mark.parametrize("n_seeds, bootstrap_floor", [(2, 0.35), (3, 0.15)])
def test_t_interval_keeps_its_level_where_the_seed_bootstrap_does_not(n_seeds, bootstrap_floor):
    rng = np.random.default_rng(4)
    decided_t = decided_boot = trials = 0
    for diff, scenes in _null_experiments(n_seeds, 300, rng):
        trials += 1
        _, low, high = claims.interval_of(diff, 400, scenes, "t")
        decided_t += low > 0 or high < 0
        _, low, high = claims.interval_of(diff, 400, scenes, "bootstrap")
        decided_boot += low > 0 or high < 0
    # nominal 5 %: the t interval stays near it (binomial sd at 300 trials: 1.3 %), the bootstrap decides the
    # null whenever all seeds share a sign (2 / 2**S: 50 % / 25 %)
    assert decided_t / trials < 0.09
    assert decided_boot / trials > bootstrap_floor


def test_one_seed_keeps_the_bootstrap_and_unknown_intervals_are_refused():
    diff = np.random.default_rng(0).normal(0.1, 0.05, size=(1, 40))
    assert claims.interval_of(diff, 500, None, "t") == claims.seed_image_bootstrap(diff, 500)
    with pytest.raises(ValueError, match="tables.seed_interval"):
        claims.interval_of(np.ones((2, 3)), 100, None, "normal")


def test_seeds_to_decide_by_hand_and_never_when_the_test_set_is_too_small():
    # seed means 0.9 and 1.1, no scene spread: half-width t(n - 1) * sqrt(0.02 / n) is 1.27 at n = 2 (12.71 *
    # 0.1: the interval holds 0) and 0.351 at n = 3 (4.303 * 0.0816)
    diff = np.array([[0.9] * 6, [1.1] * 6])
    assert seed_scene_t_interval(diff, np.repeat([0, 1, 2], 2))[1] < 0
    assert seeds_to_decide(diff, np.repeat([0, 1, 2], 2)) == 3
    assert claims.seeds_needed(diff, clusters=np.repeat([0, 1, 2], 2), interval="t") == "3"
    # a mean of 0.01 against scene means spread over +-1: no number of seeds narrows the scene term enough
    noisy = np.array([[1.01, -0.99, 1.01, -0.99], [1.01, -0.99, 1.01, -0.99]])
    assert seeds_to_decide(noisy) is None
    assert claims.seeds_needed(noisy, interval="t").startswith("never at 4 images (≥ ")
