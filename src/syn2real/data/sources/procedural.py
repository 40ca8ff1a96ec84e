"""Adapter for the embedded procedural world: `data/raw/<ds>/frames.csv` -> index tables.

Same interface as the real-dataset adapters (`build_index(root, split_params, dataset)`), so the split stage
treats every source alike.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from syn2real.config import SplitParams
from syn2real.data import index as index_lib
from syn2real.errors import DataError

_FIX = "run `syn2real generate --dataset {ds} --out {raw}` (or `dvc repro generate`)"


def read_frames(raw: Path, dataset: str) -> pd.DataFrame:
    """Read and check `raw/frames.csv`: columns present and every referenced file on disk."""
    fix = _FIX.format(ds=dataset, raw=raw)
    if not raw.is_dir():
        raise DataError(f"raw data folder '{raw}' does not exist; {fix}.")
    csv = raw / "frames.csv"
    if not csv.is_file():
        raise DataError(f"'{csv}' is missing, so '{raw}' is not a finished generate output; {fix}.")
    try:
        frames = pd.read_csv(csv, dtype={"scene": str, "condition": str}, keep_default_na=False)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise DataError(f"'{csv}' is not a readable CSV ({err}); {fix}.") from err
    missing = [c for c in index_lib.FRAME_COLUMNS if c not in frames.columns]
    if missing:
        raise DataError(f"'{csv}' lacks columns {missing} (see docs/contracts.md); {fix}.")
    if frames.empty:
        raise DataError(f"'{csv}' has no frames; {fix}.")
    for column in ("image", "depth", "lidar"):
        for rel in frames[column]:
            if rel and not (raw / rel).is_file():
                raise DataError(f"'{raw / rel}' (column '{column}' of '{csv}') does not exist; {fix}.")
    return frames


def build_index(root: Path, split_params: SplitParams, dataset: str,
                gt_dir: Path | None = None) -> dict[str, pd.DataFrame]:
    """Index tables of one embedded-world preset; paths stay relative to `root` (the raw folder).

    `gt_dir` is unused (the world renders its own GT next to the images); it keeps the adapters' interface.
    """
    if dataset not in split_params.fractions:
        raise DataError(f"params key 'split.fractions.{dataset}' is missing; add the train/val/test shares "
                        f"of '{dataset}' to params.yaml.")
    fractions = vars(split_params.fractions[dataset])
    return index_lib.build_index(read_frames(Path(root), dataset), fractions, seed=split_params.seed,
                                 min_speed_mps=split_params.min_speed_mps,
                                 gt_column=index_lib.GT_COLUMN[dataset])
