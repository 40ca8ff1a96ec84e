"""What one evaluation writes: the per-image TSV, the qualitative samples and the metrics JSON as one set, and
md4all's condition grouping of real-data rows. Pure helpers of `syn2real evaluate` (stages/evaluate.py)."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Callable, Iterable

import numpy as np
import pandas as pd

from syn2real.evaluation.aggregate import condition_groups
from syn2real.io import atomic_files, json_text


def pick_samples(conditions: pd.Series, per_condition: int) -> frozenset[int]:
    """Evenly spaced row positions per condition, deterministic (the qualitative figure's inputs)."""
    picked: list[int] = []
    for cond in sorted(set(conditions)):
        pos = np.flatnonzero(conditions.to_numpy() == cond)
        if per_condition and len(pos):
            picked += pos[np.linspace(0, len(pos) - 1, min(per_condition, len(pos))).round().astype(int)].tolist()
    return frozenset(int(i) for i in picked)


def rows_to_tsv(rows: list[dict], index_rows: pd.DataFrame) -> str:
    """Per-image TSV: index, scene, frame (from the index), condition, raw and median-scaled metrics."""
    table = pd.DataFrame(rows)
    for col in ("frame", "scene"):
        if col in index_rows:
            table.insert(1, col, index_rows[col].to_numpy()[table["index"].to_numpy()])
    buf = io.StringIO()
    table.to_csv(buf, sep="\t", index=False, float_format="%.6g")
    return buf.getvalue()


def write_samples(path: Path, samples: list[dict]) -> None:
    """The kept samples as one .npz at `path` (not atomic: give it a temp path): index, condition,
    image (n,H,W,3) uint8, gt (n,Hgt,Wgt), pred (n,H,W)."""
    samples = sorted(samples, key=lambda s: s["index"])
    arrays = {"index": np.array([s["index"] for s in samples], dtype=np.int64),
              "condition": np.array([s["condition"] for s in samples], dtype=str)}
    for key in ("image", "gt", "pred"):
        arrays[key] = np.stack([s[key] for s in samples]) if samples else np.zeros((0, 1, 1))
    with open(path, "wb") as fh:
        np.savez_compressed(fh, **arrays)


def write_outputs(out: Path, metrics: dict, tsv: str, samples: list[dict]) -> None:
    """The metrics JSON, its `.tsv` and `.samples.npz` as one set: all replaced together or none (the JSON,
    the DVC metric that marks the run as done, renamed last)."""
    with atomic_files(out.with_suffix(".tsv"), out.with_suffix(".samples.npz"), out) as (tsv_tmp, npz_tmp, js_tmp):
        tsv_tmp.write_text(tsv)
        write_samples(npz_tmp, samples)
        js_tmp.write_text(json_text(metrics))


# Images per md4all condition group in the paper's test sets (nuScenes val: 6019 images, 120 night-rain in both).
PAPER_GROUP_COUNTS = {("nuscenes", "val"): {"day": 4449, "rain": 1088, "night": 602}}


def md4all_groups(rows: list[dict], index_rows: pd.DataFrame, test: str, split: str
                  ) -> tuple[list[dict], Callable[[str], Iterable[str]]]:
    """Relabel scored rows with `condition_fine` (real data) and return md4all's grouping rule for them.

    Without a `condition_fine` column (the embedded world) rows and the default grouping are kept. Prints the
    images per group next to the paper's counts, so a run on the full dataset can be checked at a glance.
    """
    if "condition_fine" not in index_rows.columns:
        return rows, condition_groups
    from syn2real.data.sources.real_common import eval_group_counts, eval_groups

    fine = index_rows["condition_fine"].to_numpy()
    rows = [{**r, "condition": str(fine[r["index"]])} for r in rows]
    counts = eval_group_counts(pd.DataFrame({"condition_fine": [r["condition"] for r in rows]}))
    paper = PAPER_GROUP_COUNTS.get((test, split))
    print(f"{test}/{split}: images per md4all condition group {counts}"
          + (f" (paper: {paper})" if paper else "") + f"; {len(rows)} of {len(index_rows)} have valid GT")
    return rows, eval_groups
