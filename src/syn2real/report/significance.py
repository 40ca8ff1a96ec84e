"""Is a difference between two runs more than noise? A paired bootstrap over the test images.

The tables compare runs by their mean AbsRel over a few dozen test images; on the embedded world's val split
(22 night and 22 rain images) such means move by a few per cent between near-identical models. For every
claim of the paper's tables and every step of the Table 4 ablation, this module takes the per-image metrics
of both runs (the evaluate stage's ``<stem>.tsv``), pairs them by image, and resamples the images: the
mean of ``baseline - ours`` (positive = ours is better) with its 95 % percentile interval. An interval that
contains 0 says the two runs are not distinguishable on this test set. It measures the test images' sampling
noise only, not training noise: two trainings that differ only in float rounding can land further apart
than these intervals (README "Results"); seed replicates (`syn2real params seeds`) measure that.

The resampled unit is params `tables.bootstrap_unit`: ``scene`` (default) draws whole scenes with replacement
(a cluster bootstrap: every image of a drawn scene, as often as the scene is drawn), ``image`` draws images.
The images of one scene are consecutive frames of one drive, so they are not independent: on 36 unseen
daytime scenes of the embedded world the scene bootstrap's standard error is 3.1-3.4x the image bootstrap's
(reports/experiments/day_data/README.md, section 5), i.e. the image unit overstates the test set's precision.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np
import pandas as pd

from syn2real.report.specs import TABLES, RowSpec, TableSpec
from syn2real.report.tables import metrics_file

RESAMPLES = 10_000
METRICS = ("abs_rel", "rmse")
HEADERS = {"abs_rel": "ΔAbsRel", "rmse": "ΔRMSE (m)"}


def resample_weights(rng: np.random.Generator, clusters: np.ndarray | None, n: int,
                     resamples: int) -> np.ndarray:
    """How often each of n images enters each bootstrap resample, (R, n).

    Args:
        rng: the resampling generator (draws R x K cluster indices).
        clusters: (n,) cluster label of each image (e.g. its scene); the K distinct labels are drawn with
            replacement and an image counts once per draw of its cluster. None: every image is its own
            cluster (the plain image bootstrap).
        n: number of images.
        resamples: R.
    """
    labels = np.arange(n) if clusters is None else np.asarray(clusters)
    if labels.shape != (n,):
        raise ValueError(f"need one cluster label per image ({n}), got shape {labels.shape}")
    _, member = np.unique(labels, return_inverse=True)
    k = int(member.max()) + 1
    draws = rng.integers(0, k, size=(resamples, k)) + k * np.arange(resamples)[:, None]
    counts = np.bincount(draws.ravel(), minlength=resamples * k).reshape(resamples, k)
    return counts[:, member].astype(np.float64)


def weighted_means(weights: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Per resample, the weighted mean of `values` (R, n) or (n,) under `weights` (R, n)."""
    return (weights * values).sum(1) / weights.sum(1)


def paired_bootstrap(ours: np.ndarray, baseline: np.ndarray, resamples: int = RESAMPLES,
                     seed: int = 0, clusters: np.ndarray | None = None) -> tuple[float, float, float]:
    """Mean of ``baseline - ours`` over images and its 95 % percentile bootstrap interval.

    Args:
        ours: per-image values, (N,).
        baseline: per-image values of the same images in the same order, (N,).
        resamples: bootstrap resamples.
        seed: resampling seed (the result is deterministic).
        clusters: (N,) scene of each image to resample scenes (`resample_weights`); None resamples images.

    Returns:
        ``(mean, low, high)``.
    """
    diff = np.asarray(baseline, dtype=np.float64) - np.asarray(ours, dtype=np.float64)
    if diff.ndim != 1 or diff.size == 0:
        raise ValueError(f"need two equally long, non-empty per-image series, got shape {diff.shape}")
    weights = resample_weights(np.random.default_rng(seed), clusters, diff.size, resamples)
    low, high = np.percentile(weighted_means(weights, diff), [2.5, 97.5])
    return float(diff.mean()), float(low), float(high)


def scene_labels(joined: pd.DataFrame, unit: str) -> np.ndarray | None:
    """The clusters `unit` resamples for the joined per-image rows: their scenes (``scene`` unit; the rows
    must carry the evaluate stage's ``scene`` column) or None (``image`` unit)."""
    if unit == "image":
        return None
    if unit != "scene":
        raise ValueError(f"unknown bootstrap unit {unit!r}: use 'scene' or 'image'")
    column = "scene_ours" if "scene_ours" in joined else "scene"
    if column not in joined:
        raise ValueError("the per-image metrics have no 'scene' column (evaluated before it existed?): rerun "
                         "`dvc repro evaluate`, or set tables.bootstrap_unit: image")
    return joined[column].astype(str).to_numpy()


def comparisons(tables: Sequence[TableSpec] = TABLES) -> list[tuple[TableSpec, RowSpec, RowSpec]]:
    """(table, ours, baseline) for every claim and every consecutive step of the Table 4 ablation."""
    out = []
    for spec in tables:
        rows = {r.label: r for r in spec.rows}
        pairs = [(rows[c.ours], rows[c.baseline]) for c in spec.claims]
        if spec.paper_table == "4":
            pairs += [(b, a) for a, b in zip(spec.rows, spec.rows[1:])]
        seen = set()
        for ours, base in pairs:
            if (ours.label, base.label) not in seen:
                seen.add((ours.label, base.label))
                out.append((spec, ours, base))
    return out


def _per_image(metrics_dir: Path, test: str, row: RowSpec) -> pd.DataFrame | None:
    path = metrics_file(metrics_dir, test, row, None).with_suffix(".tsv")
    return pd.read_csv(path, sep="\t", dtype={"condition": str}) if path.is_file() else None


def _verdict(low: float, high: float) -> str:
    return "ours better" if low > 0 else "baseline better" if high < 0 else "not distinguishable"


def compare(spec: TableSpec, ours: RowSpec, base: RowSpec, metrics_dir: Path,
            groups: Callable[[str], Iterable[str]], resamples: int = RESAMPLES, unit: str = "scene") -> list[dict]:
    """One record per condition of the table (empty when either run has no per-image file), on the
    plain-named runs of train.seed; `groups` maps an image's condition label to its groups (md4all's
    overlapping groups on real data); `unit`: what the bootstrap resamples (``scene`` | ``image``).
    """
    a, b = _per_image(metrics_dir, spec.test, ours), _per_image(metrics_dir, spec.test, base)
    if a is None or b is None:
        return []
    joined = a.merge(b, on="index", suffixes=("_ours", "_base"), validate="one_to_one")
    if len(joined) != len(a) or len(joined) != len(b):
        raise ValueError(f"{ours.run} and {base.run} were evaluated on different images of {spec.test}")
    records = []
    for cond in spec.conditions:
        part = joined[[cond in groups(c) for c in joined["condition_ours"]]]
        if part.empty:
            continue
        clusters = scene_labels(part, unit)
        rec = {"table": spec.name, "test": spec.test, "ours": ours.label, "baseline": base.label,
               "condition": cond, "images": len(part),
               "scenes": part["scene_ours"].nunique() if "scene_ours" in part else None}
        for m in METRICS:
            mean, low, high = paired_bootstrap(part[f"{m}_ours"].to_numpy(), part[f"{m}_base"].to_numpy(),
                                               resamples, clusters=clusters)
            rec.update({f"{m}_diff": mean, f"{m}_low": low, f"{m}_high": high,
                        f"{m}_verdict": _verdict(low, high)})
        records.append(rec)
    return records


def significance_frame(metrics_dir: Path, groups: Callable[[str], Iterable[str]],
                       resamples: int = RESAMPLES, unit: str = "scene") -> pd.DataFrame:
    """Every comparison, on the plain-named runs (train.seed), as one frame."""
    records = [rec for spec, ours, base in comparisons()
               for rec in compare(spec, ours, base, metrics_dir, groups, resamples, unit)]
    return pd.DataFrame.from_records(records)


def render(frame: pd.DataFrame, resamples: int = RESAMPLES, unit: str = "scene") -> dict[str, str]:
    """``{"md": ..., "csv": ...}``; `unit` names what the bootstrap resampled (``scene`` | ``image``)."""
    drawn = "whole scenes (all their images)" if unit == "scene" else "the images"
    lines = ["# Paired differences between runs (bootstrap over the test images)", "",
             f"Per image, baseline minus ours (positive = ours is better), mean over images and its 95 % interval "
             f"over {resamples} resamples of {drawn} (seed 0). An interval containing 0: not distinguishable "
             "on this test set. Raw metric scale. This is test-image sampling noise only, not training noise "
             "(seeds): a narrow interval says the two trained models differ, not that the method would.", "",
             "| Table | Ours | Baseline | Condition | Images | Scenes | " + " | ".join(HEADERS[m] for m in METRICS)
             + " |", "|---|---|---|---|---|---|" + "---|" * len(METRICS)]
    for r in frame.to_dict("records"):
        cells = [f"{r[f'{m}_diff']:+.4f} [{r[f'{m}_low']:+.4f}, {r[f'{m}_high']:+.4f}] {r[f'{m}_verdict']}"
                 for m in METRICS]
        lines.append(f"| {r['table']} | {r['ours']} | {r['baseline']} | {r['condition']} | {r['images']} | "
                     f"{r['scenes']} | " + " | ".join(cells) + " |")
    if frame.empty:
        lines.append("\nNo pair of runs with per-image metrics was found.")
    buf = io.StringIO()
    frame.to_csv(buf, index=False, float_format="%.6g")
    return {"md": "\n".join(lines) + "\n", "csv": buf.getvalue()}
