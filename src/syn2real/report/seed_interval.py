"""A 95 % interval of a paired difference over training seeds x test scenes that stays honest at 2-5 seeds.

Why not the percentile bootstrap over seeds: with S seeds the resampled seed mean takes few values, and its
2.5 / 97.5 percentiles sit at (or inside) the extreme seeds. So whenever every seed's difference has the same
sign, the interval excludes 0: under no effect and a training noise that dominates the test noise, that happens
with probability 2 / 2**S (50 % at two seeds, 25 % at three), against the nominal 5 %
(`tests/test_seed_interval.py` measures it). Bootstraps over few clusters are known to be anti-conservative; the
standard remedy is a t quantile with the clusters' degrees of freedom.

The model: ``diff[s, i] = mu + a_s + b_k(i) + e_si``, a seed effect ``a_s`` (training noise), a scene effect
``b_k`` shared by every seed (the test images are the same at every seed) and a residual. The estimator is the
mean of all (seed, image) pairs; its variance is estimated as the sum of

* the seed term ``var(m_s) / S`` over the per-seed means ``m_s`` (sample variance, ddof 1), and
* the scene term ``K / (K - 1) * sum_k (n_k * (dbar_k - mu))**2 / N**2``, the cluster-robust variance of a mean
  over the seed-averaged differences ``dbar_k`` of the K scenes of ``n_k`` images (N in all; equal scene sizes
  give ``var(dbar_k) / K``).

Both include the residual once more (a slightly conservative double count). The interval is mu +- t * sqrt(V)
with t the Student quantile at the Welch-Satterthwaite degrees of freedom of the two terms, between
min(S - 1, K - 1) and S + K - 2. With images as the unit every image is its own scene.
"""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np

_SIMPSON_STEPS = 4000  # even; the CDF integral's error is far below 1e-6 for the quantiles used here


def student_t_cdf(x: float, df: float) -> float:
    """P(T <= x) of Student's t with `df` (> 0, fractional allowed) degrees of freedom, by Simpson's rule."""
    if df <= 0:
        raise ValueError(f"degrees of freedom must be positive, got {df}")
    log_norm = math.lgamma((df + 1) / 2) - math.lgamma(df / 2) - 0.5 * math.log(df * math.pi)
    t = np.linspace(0.0, abs(x), _SIMPSON_STEPS + 1)
    pdf = np.exp(log_norm - (df + 1) / 2 * np.log1p(t * t / df))
    weights = np.ones_like(t)
    weights[1:-1:2], weights[2:-1:2] = 4.0, 2.0
    half = float(weights @ pdf) * (t[1] - t[0]) / 3.0
    return 0.5 + math.copysign(half, x)


def student_t_quantile(p: float, df: float) -> float:
    """x with P(T <= x) = p (0.5 <= p < 1), by bisection on `student_t_cdf`; df >= 1e6 (or inf) uses the normal."""
    if not 0.5 <= p < 1.0:
        raise ValueError(f"p must be in [0.5, 1), got {p}")
    if df >= 1e6:
        return NormalDist().inv_cdf(p)
    low, high = 0.0, 1.0
    while student_t_cdf(high, df) < p:
        low, high = high, 2 * high
    for _ in range(60):
        mid = (low + high) / 2
        low, high = (mid, high) if student_t_cdf(mid, df) < p else (low, mid)
    return (low + high) / 2


def variance_terms(diff: np.ndarray, clusters: np.ndarray | None = None) -> tuple[float, float, int, int]:
    """The seed and scene terms of the mean's variance (module docstring) and their counts S and K.

    Args:
        diff: baseline - ours, (S seeds, N images), images paired across seeds.
        clusters: (N,) scene of each image; None: each image is its own scene.

    Returns:
        ``(v_seed, v_scene, S, K)``; v_seed is 0 with one seed, v_scene 0 with one scene.
    """
    diff = np.asarray(diff, dtype=np.float64)
    n_seeds, n_images = diff.shape
    labels = np.arange(n_images) if clusters is None else np.asarray(clusters)
    _, member = np.unique(labels, return_inverse=True)
    n_scenes = int(member.max()) + 1
    mean = float(diff.mean())
    v_seed = float(diff.mean(1).var(ddof=1)) / n_seeds if n_seeds > 1 else 0.0
    residual_sums = np.bincount(member, weights=diff.mean(0) - mean, minlength=n_scenes)  # n_k (dbar_k - mu)
    v_scene = (n_scenes / (n_scenes - 1) * float(residual_sums @ residual_sums) / n_images ** 2
               if n_scenes > 1 else 0.0)
    return v_seed, v_scene, n_seeds, n_scenes


def satterthwaite_df(v_seed: float, v_scene: float, n_seeds: int, n_scenes: int) -> float:
    """Welch-Satterthwaite degrees of freedom of v_seed (S - 1 df) + v_scene (K - 1 df)."""
    parts = [(v, n - 1) for v, n in ((v_seed, n_seeds), (v_scene, n_scenes)) if n > 1 and v > 0]
    if not parts:
        return math.inf
    return sum(v for v, _ in parts) ** 2 / sum(v * v / dof for v, dof in parts)


def seed_scene_t_interval(diff: np.ndarray, clusters: np.ndarray | None = None,
                          level: float = 0.95) -> tuple[float, float, float]:
    """Mean of ``diff`` and its `level` interval over seeds and scenes (module docstring).

    Args:
        diff: baseline - ours, (S seeds, N images); S >= 2 for a training-noise term.
        clusters: (N,) scene of each image; None: each image is its own scene.
        level: two-sided coverage.

    Returns:
        ``(mean, low, high)``.
    """
    diff = np.asarray(diff, dtype=np.float64)
    if diff.ndim != 2 or diff.size == 0:
        raise ValueError(f"need a non-empty (seeds, images) array, got shape {diff.shape}")
    v_seed, v_scene, n_seeds, n_scenes = variance_terms(diff, clusters)
    dof = satterthwaite_df(v_seed, v_scene, n_seeds, n_scenes)
    half = student_t_quantile(0.5 + level / 2, dof) * math.sqrt(v_seed + v_scene)
    mean = float(diff.mean())
    return mean, mean - half, mean + half


def seeds_to_decide(diff: np.ndarray, clusters: np.ndarray | None = None, level: float = 0.95,
                    most: int = 100_000) -> int | None:
    """The fewest seeds n (more than now) at which this interval's half-width would fall below |mean|, with
    the seed variance and the scene term as measured now (the scene term does not shrink: same test set).

    Returns:
        n, or None when no n up to `most` suffices (the scene term alone is too wide: more test data needed).
    """
    diff = np.asarray(diff, dtype=np.float64)
    v_seed, v_scene, n_seeds, n_scenes = variance_terms(diff, clusters)
    s2_seed, target = v_seed * n_seeds, abs(float(diff.mean()))
    p = 0.5 + level / 2

    def half_width(n: int) -> float:
        dof = satterthwaite_df(s2_seed / n, v_scene, n, n_scenes)
        return student_t_quantile(p, dof) * math.sqrt(s2_seed / n + v_scene)

    if half_width(most) >= target:
        return None
    low, high = n_seeds, most  # half_width(low) >= target (or low is now); half_width(high) < target
    while high - low > 1:
        mid = (low + high) // 2
        low, high = (mid, high) if half_width(mid) >= target else (low, mid)
    return max(high, n_seeds + 1)
