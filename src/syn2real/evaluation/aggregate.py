"""Per-image metric rows -> per-condition means (the metrics JSON of docs/contracts.md).

Each image is one row: ``condition`` plus the raw metrics (``abs_rel`` ...) and the median-scaled ones
(``abs_rel_median`` ...). Condition groups follow md4all: an image counts in every group that is a part of its
label (``night-rain`` counts in ``night`` and in ``rain``), so groups may overlap; ``all`` holds every image.
Means are over images (each image weighs the same), not over pixels.
"""

from __future__ import annotations

from typing import Callable, Iterable, Mapping, Sequence

from syn2real.config import CONDITIONS

# The seven metrics of `evaluation.metrics`, in table order (kept here, torch-free, for `tables`).
METRIC_NAMES: tuple[str, ...] = ("abs_rel", "sq_rel", "rmse", "rmse_log", "a1", "a2", "a3")

MEDIAN_SUFFIX = "_median"

# Ground-truth depth ranges (m) of the per-range diagnostics (metrics.depth_range_sums); the last one is open.
DEPTH_RANGES: tuple[float, ...] = (0.0, 5.0, 10.0, 20.0, 40.0, float("inf"))


def range_names(edges: tuple[float, ...] = DEPTH_RANGES) -> list[str]:
    """Column stems of the ranges: ``0_5``, ``5_10``, ..., ``40_inf``."""
    return [f"{lo:g}_{hi:g}" for lo, hi in zip(edges[:-1], edges[1:])]


def condition_groups(label: str) -> list[str]:
    """The condition groups an image with this label belongs to (``day-rain`` -> ``[day, rain]``)."""
    return [part for part in label.split("-") if part]


def _group_order(groups: Iterable[str]) -> list[str]:
    known = [c for c in CONDITIONS if c in groups]
    return known + sorted(set(groups) - set(known))


def group_members(labels: Iterable[str], groups: Callable[[str], Iterable[str]] = condition_groups
                  ) -> dict[str, list[int]]:
    """Positions of the images in each condition group (an image is in every group of its label)."""
    members: dict[str, list[int]] = {}
    for i, label in enumerate(labels):
        for group in groups(str(label)):
            members.setdefault(group, []).append(i)
    return members


def mean_metrics(rows: Sequence[Mapping[str, float]], suffix: str = "") -> dict[str, float]:
    """Mean of each metric over rows (images) plus ``count``.

    Args:
        rows: per-image rows holding ``<metric><suffix>`` for every metric name.
        suffix: ``""`` for raw metrics, ``"_median"`` for median-scaled ones.

    Returns:
        ``{metric: mean, ..., "count": len(rows)}``.
    """
    out: dict[str, float] = {m: sum(float(r[m + suffix]) for r in rows) / len(rows) for m in METRIC_NAMES}
    out["count"] = len(rows)
    return out


def aggregate_rows(rows: Sequence[Mapping[str, float | str]],
                   groups: Callable[[str], Iterable[str]] = condition_groups) -> dict:
    """Per-condition and overall means, raw and median-scaled.

    Args:
        rows: per-image rows (``condition``, raw metrics, ``*_median`` metrics). Must be non-empty.
        groups: label -> the groups an image belongs to; real data passes md4all's rule on ``condition_fine``
            (``syn2real.data.sources.real_common.eval_groups``: ``day-clear`` -> day, ``night-rain`` -> night
            and rain), because splitting ``day-clear`` on ``-`` would invent a ``clear`` group.

    Returns:
        ``{cond: {...}, "all": {...}, "median_scaled": {cond: {...}, "all": {...}}}``, conditions in the order
        day, night, rain, fog (then any others).
    """
    if not rows:
        raise ValueError("no per-image rows to aggregate")
    members = {g: [rows[i] for i in idx] for g, idx in group_members((r["condition"] for r in rows), groups).items()}
    order = _group_order(members)
    result: dict = {g: mean_metrics(members[g]) for g in order}
    result["all"] = mean_metrics(rows)
    median = {g: mean_metrics(members[g], MEDIAN_SUFFIX) for g in order}
    median["all"] = mean_metrics(rows, MEDIAN_SUFFIX)
    result["median_scaled"] = median
    return result


def format_table(metrics: Mapping, title: str = "") -> str:
    """A plain-text table of one metrics dict (raw and median-scaled blocks) for the terminal."""
    header = f"{'condition':<10} {'count':>6} " + " ".join(f"{m:>8}" for m in METRIC_NAMES)
    lines = [title] if title else []
    for block_name, block in (("raw (metric scale)", metrics),
                              ("median-scaled", metrics.get("median_scaled", {}))):
        lines += [f"-- {block_name}", header]
        for cond, vals in block.items():
            if cond == "median_scaled":
                continue
            cells = " ".join(f"{vals[m]:8.4f}" for m in METRIC_NAMES)
            lines.append(f"{cond:<10} {int(vals['count']):>6} {cells}")
    return "\n".join(lines)
