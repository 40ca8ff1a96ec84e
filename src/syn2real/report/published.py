"""The paper's published numbers (CVPR 2025, Tables 1-4 and S1), on the REAL datasets.

Transcribed from the paper's tables into ``paper_results.csv`` (the paper: CITATION.cff). These are
published real-data results (nuScenes, RobotCar, DrivingStereo at 320x576 / 320x544), not numbers this
pipeline produced; tables print them in their own, labelled block, never mixed into our rows.
"""

from __future__ import annotations

import functools
import io
from importlib import resources

import pandas as pd

PUBLISHED_LABEL = "Published in the paper (real datasets; not produced by this pipeline)"
NUMERIC = ("abs_rel", "sq_rel", "rmse", "delta1")


@functools.lru_cache(maxsize=1)
def _load_text() -> str:
    return resources.files("syn2real.report").joinpath("paper_results.csv").read_text()


def load_published() -> pd.DataFrame:
    """All published rows: table, dataset, condition, method, test_frames, cited_from and the four metrics.

    ``delta1`` is in percent, as printed; a dash in the paper (not reported) becomes NaN.
    """
    frame = pd.read_csv(io.StringIO(_load_text()), dtype={"table": str, "test_frames": str})
    for col in NUMERIC:
        frame[col] = pd.to_numeric(frame[col].replace("-", None), errors="coerce")
    frame["cited_from"] = frame["cited_from"].fillna("")
    return frame


def published_table(table: str) -> pd.DataFrame:
    """Published rows of one table (``"1"``, ``"2"``, ``"3"``, ``"4"``, ``"S1"``), in the paper's order."""
    frame = load_published()
    rows = frame[frame["table"] == str(table)]
    if rows.empty:
        raise KeyError(f"the paper has no table {table!r}; known: {sorted(frame['table'].unique())}")
    return rows.reset_index(drop=True)


def published_value(table: str, method: str, condition: str, metric: str) -> float | None:
    """One published number, or None when the paper does not report it."""
    rows = published_table(table)
    hit = rows[(rows["method"] == method) & (rows["condition"] == condition)]
    if hit.empty or metric not in hit.columns or pd.isna(hit.iloc[0][metric]):
        return None
    return float(hit.iloc[0][metric])
