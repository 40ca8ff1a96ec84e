"""`syn2real split`: per-dataset train/val/test index tables (docs/contracts.md, `data/index/<ds>/`).

The core is `syn2real.data.index` (pure); this module only picks the source adapter, writes the folder
atomically and prints the counts per split x condition.
"""

from __future__ import annotations

import argparse
import importlib
import json
from pathlib import Path

import pandas as pd

from syn2real.config import DATASETS, load_params, default_params_path
from syn2real.data.index import INDEX_COLUMNS, SPLITS, counts, counts_table
from syn2real.errors import DataError
from syn2real.io import atomic_path, tree_digest

GT_SCALE = 256.0


def _read_source(raw: Path, dataset: str) -> dict:
    path = raw / "SOURCE.json"
    if not path.is_file():
        raise DataError(f"'{path}' is missing, so '{raw}' is not a finished generate output; run "
                        f"`syn2real generate --dataset {dataset} --out {raw}` (or `dvc repro generate`).")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise DataError(f"'{path}' is not valid JSON ({err}); rerun `dvc repro generate`.") from err


def build(dataset: str, raw: Path, source: str, split_params, gt_dir: Path) -> tuple[dict[str, pd.DataFrame], str]:
    """Index tables and the root their paths are relative to, from the adapter of `source`.

    Real adapters write the GT maps they compute (projected LiDAR) into `gt_dir` (`<index folder>/gt`) and
    point `depth_gt` at them as `gt/<relative path>`, resolved against the index folder (`load_index`).
    """
    if not raw.is_dir():
        raise DataError(f"raw data folder '{raw}' does not exist; run `syn2real generate --dataset {dataset} "
                        f"--out {raw}` (or `dvc repro generate`).")
    info = _read_source(raw, dataset)
    if info.get("source") != source:
        raise DataError(f"'{raw / 'SOURCE.json'}' says source {info.get('source')!r} but params key "
                        f"'data.source' is {source!r}; rerun `dvc repro generate` after changing data.source.")
    if source == "real":
        root = str(info.get("root", ""))
        if not root or not Path(root).is_dir():
            raise DataError(f"dataset root {root!r} named in '{raw / 'SOURCE.json'}' does not exist; set "
                            f"'data.roots.{dataset}' to your {dataset} folder and rerun `dvc repro generate`.")
        adapter = importlib.import_module(f"syn2real.data.sources.{dataset}")
    else:
        root = str(raw)
        adapter = importlib.import_module("syn2real.data.sources.procedural")
    index = adapter.build_index(Path(root), split_params, dataset, gt_dir)
    return {split: _check_columns(index.get(split), split, dataset) for split in SPLITS}, root


def _check_columns(df: pd.DataFrame | None, split: str, dataset: str) -> pd.DataFrame:
    if df is None:
        return pd.DataFrame(columns=list(INDEX_COLUMNS))
    missing = [c for c in INDEX_COLUMNS if c not in df.columns]
    if missing:
        raise DataError(f"the {dataset} adapter returned a '{split}' table without columns {missing}; "
                        f"see docs/contracts.md for the index schema.")
    # Contract columns first; adapter extras (e.g. `condition_fine` of real data) are kept after them.
    return df[[*INDEX_COLUMNS, *(c for c in df.columns if c not in INDEX_COLUMNS)]]


def meta_counts(index: dict[str, pd.DataFrame]) -> dict[str, dict[str, int]]:
    """meta.json counts: md4all's overlapping evaluation groups where the adapter gives `condition_fine`
    (real data: nuScenes night-rain counts in night and rain, day means day-clear), else plain conditions."""
    if all("condition_fine" in df.columns for df in index.values()):
        from syn2real.data.sources.real_common import condition_counts

        return condition_counts(index)
    return counts(index)


def raw_digest(raw: Path) -> str:
    """Digest of every file of the generate output: the index's stand-in for `data/raw/<ds>` as a DVC /
    Snakemake dependency (the stages after split read raw frames only through the index), so a changed raw
    file changes meta.json and reruns them. Snakemake's `.snakemake_timestamp` is not content."""
    return tree_digest(raw, skip=frozenset({".snakemake_timestamp"}))


def write_index(folder: Path, index: dict[str, pd.DataFrame], meta: dict) -> None:
    """Write `{train,val,test}.csv` + `meta.json` into `folder` (the atomic temp folder)."""
    for split in SPLITS:
        index[split].to_csv(folder / f"{split}.csv", index=False)
    (folder / "meta.json").write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="syn2real split", description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", required=True, choices=DATASETS)
    parser.add_argument("--raw", required=True, type=Path, help="generate output, data/raw/<ds>")
    parser.add_argument("--out", required=True, type=Path, help="index folder, data/index/<ds>")
    parser.add_argument("--params", default=default_params_path())
    args = parser.parse_args(argv)
    params = load_params(args.params)
    with atomic_path(args.out, directory=True) as tmp:
        index, root = build(args.dataset, args.raw, params["data"].source, params["split"], tmp / "gt")
        table = meta_counts(index)
        write_index(tmp, index, {"dataset": args.dataset, "source": params["data"].source, "root": root,
                                 "gt_scale": GT_SCALE, "counts": table, "raw_sha256": raw_digest(args.raw)})
    groups = "md4all condition group (overlapping)" if "condition_fine" in index["train"].columns else "condition"
    print(f"{args.dataset}: samples per split x {groups} -> {args.out}")
    print(counts_table(table, totals={split: len(df) for split, df in index.items()}))
    return 0
