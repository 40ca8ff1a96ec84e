"""Where the error sits: pixel-pooled AbsRel and log bias by ground-truth depth range (depth_ranges.md).

The paper's metrics average over images, and AbsRel (dominated by near pixels) and RMSE (dominated by far
ones) can move in opposite directions when a model shifts its depth scale. This table pools the pixels of a
condition's images per GT range from the per-image TSVs of `evaluate` (columns of
:func:`syn2real.evaluation.metrics.depth_range_sums`) for the Table 4 runs and the day model.
"""

from __future__ import annotations

import io
from pathlib import Path

import pandas as pd

from syn2real.evaluation.aggregate import condition_groups, group_members
from syn2real.evaluation.aggregate import range_names
from syn2real.report.specs import TABLES

CONDITIONS = ("day", "night", "rain")


def _rows() -> list[tuple[str, str, str, str]]:
    """(label, test, run, frames): the day model, then Table 4's rows."""
    table4 = next(t for t in TABLES if t.name == "table4")
    return [("day model", table4.test, "day", "multi")] + [(r.label, table4.test, r.run, r.frames)
                                                          for r in table4.rows]


def pooled_ranges(per_image: pd.DataFrame, groups=condition_groups) -> pd.DataFrame:
    """Per condition group and range: pixels, AbsRel = sum|d|/gt / n and log bias = sum ln(pred/gt) / n.

    Args:
        per_image: one evaluate TSV (``condition`` and the ``n_/abs_rel_sum_/log_ratio_sum_<range>`` columns).
        groups: label -> condition groups (an image counts in each, as the metrics JSON).
    """
    out = []
    members = group_members(per_image["condition"], groups)
    for group in (g for g in CONDITIONS if g in members):
        part = per_image.iloc[members[group]]
        for name in range_names():
            n = float(part[f"n_{name}"].sum())
            out.append({"condition": group, "range_m": name.replace("_", "-"), "pixels": int(n),
                        "abs_rel": float(part[f"abs_rel_sum_{name}"].sum()) / n if n else float("nan"),
                        "log_bias": float(part[f"log_ratio_sum_{name}"].sum()) / n if n else float("nan")})
    return pd.DataFrame(out)


def range_frame(metrics_dir: Path, groups=condition_groups) -> pd.DataFrame:
    """Every available run's pooled ranges, one row per (run, condition, range); runs not evaluated are left
    out (as are TSVs written before the range columns existed)."""
    frames = []
    for label, test, run, frames_mode in _rows():
        path = metrics_dir / test / f"{test}-{run}-{frames_mode}.tsv"
        if not path.is_file():
            continue
        per_image = pd.read_csv(path, sep="\t")
        if f"n_{range_names()[0]}" not in per_image.columns:
            continue
        frames.append(pooled_ranges(per_image, groups).assign(run=label))
    if not frames:
        return pd.DataFrame(columns=["run", "condition", "range_m", "pixels", "abs_rel", "log_bias"])
    frame = pd.concat(frames, ignore_index=True)
    return frame[["run", "condition", "range_m", "pixels", "abs_rel", "log_bias"]]


def render(frame: pd.DataFrame) -> dict[str, str]:
    """Markdown (one block per condition: AbsRel / log bias per range, runs as rows) and CSV."""
    csv = io.StringIO()
    frame.to_csv(csv, index=False, float_format="%.4f")
    lines = ["# Error by ground-truth depth range (nuScenes-like test, multi-frame, raw metric scale)", "",
             "Pixels pooled over the condition's images (not the per-image means of the tables). Each cell: "
             "AbsRel / log bias = mean ln(pred/gt) (> 0: too far). AbsRel weighs near pixels most, RMSE far "
             "ones; a model that moves its whole depth scale can improve one and worsen the other.", ""]
    for condition in CONDITIONS:
        part = frame[frame["condition"] == condition]
        if part.empty:
            continue
        ranges = list(dict.fromkeys(part["range_m"]))
        pixels = part.drop_duplicates("range_m").set_index("range_m")["pixels"]
        header = " | ".join(f"{r.replace('-inf', '+')} m ({pixels[r]} px)" for r in ranges)
        lines += [f"## {condition}", "", f"| run | {header} |",
                  "|---|" + "---|" * len(ranges)]
        for run, rows in part.groupby("run", sort=False):
            cells = rows.set_index("range_m")
            lines.append(f"| {run} | " + " | ".join(
                f"{cells.at[r, 'abs_rel']:.3f} / {cells.at[r, 'log_bias']:+.3f}" if cells.at[r, "pixels"] else "-"
                for r in ranges) + " |")
        lines.append("")
    return {"md": "\n".join(lines), "csv": csv.getvalue()}
