"""`syn2real evaluate`: metrics per condition for one weights folder on one test split.

Writes the metrics JSON of docs/contracts.md, the per-image TSV beside it (same stem, `.tsv`) and a few
input / GT / prediction samples for the qualitative figure (same stem, `.samples.npz`). The three are one
result: they are written to temps and renamed into place together (the JSON last), so a failure (a full
disk) leaves the previous three, never a new `.tsv` beside an old `.json`.
"""

from __future__ import annotations

import argparse
import io
from pathlib import Path
from typing import Callable, Iterable

import numpy as np
import pandas as pd
import torch

from syn2real.train.distributed import DistInfo, default_device

from syn2real.config import load_params, default_params_path
from syn2real.errors import DataError, UserError
from syn2real.evaluation.aggregate import aggregate_rows, condition_groups, format_table
from syn2real.evaluation.baselines import baseline_model, protocol_for
from syn2real.evaluation.inference import FRAMES, run_evaluation
from syn2real.io import atomic_files, json_text


def parse_args(argv: list[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="syn2real evaluate", description=__doc__)
    ap.add_argument("--test", required=True, help="test dataset: nuscenes | robotcar | drivingstereo")
    ap.add_argument("--split", required=True, choices=("val", "test", "default"),
                    help="default: the test set's evaluation split in params dag.baselines")
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--weights", help="Manydepth-format weights folder")
    src.add_argument("--baseline", choices=("constant", "untrained"),
                     help="reference predictors instead of a model: the train split's median GT depth "
                          "everywhere, or the randomly initialised network (train.seed)")
    ap.add_argument("--frames", required=True, choices=FRAMES)
    ap.add_argument("--out", required=True, help="metrics JSON path (the .tsv and .samples.npz go beside it)")
    ap.add_argument("--index", default=None, help="index folder (default: data/index/<test>)")
    ap.add_argument("--params", default=default_params_path())
    ap.add_argument("--device", default=None, help="torch device, e.g. cpu or cuda (default: cuda if present)")
    return ap.parse_args(argv)


def default_split(params: dict, test: str) -> str:
    """The evaluation split of `test` (params dag.baselines), for commands that do not name one."""
    splits = params["dag"].baselines
    if test not in splits:
        raise UserError(f"--split default: params key 'dag.baselines' has no split for {test!r}; add "
                        f"'{test}: val' (or test) there, or pass --split val | test.")
    return splits[test]


def read_split(index_dir: Path, split: str) -> tuple[pd.DataFrame, Path]:
    """The rows of one index split and their root; an empty split is a DataError naming the fix."""
    from syn2real.data.dataset import load_index

    rows, root = load_index(index_dir, split, require_rows=False)
    if rows.empty:
        raise DataError(f"split '{split}' in '{index_dir / (split + '.csv')}' has no rows; check "
                        f"split.fractions in params.yaml (a 0 share writes the split empty) or evaluate "
                        f"another split.")
    return rows, root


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


def main(argv: list[str]) -> int:
    args = parse_args(argv)
    params = load_params(args.params)
    ev = params["evaluate"]
    protocol = protocol_for(params, args.test)
    index_dir = Path(args.index or f"data/index/{args.test}")
    if args.split == "default":
        args.split = default_split(params, args.test)
    index_rows, root = read_split(index_dir, args.split)

    from syn2real.evaluation.loading import load_model, make_loader, network_size  # heavy imports only when needed

    device = (torch.device(args.device) if args.device else default_device(DistInfo()))
    model = (load_model(args.weights, params, device, channels_last=ev.channels_last) if args.weights
             else baseline_model(args.baseline, params, index_dir, args.split, device))
    loader = make_loader(index_rows, root, args.frames, network_size(model, params), ev.batch_size,
                         ev.num_workers)
    rows, samples = run_evaluation(model, loader, args.frames, protocol, device=device, precision=ev.precision,
                                   sample_indices=pick_samples(index_rows["condition"], ev.figure_samples))
    if not rows:
        raise DataError(f"no image of split '{args.split}' in '{index_dir}' has valid ground truth "
                        f"({protocol.min_depth} < gt < {protocol.cap}); check the depth_gt column and the "
                        f"GT encoding (metres x 256).")
    rows, groups = md4all_groups(rows, index_rows, args.test, args.split)
    metrics = aggregate_rows(rows, groups)
    out = Path(args.out)
    write_outputs(out, metrics, rows_to_tsv(rows, index_rows), samples)
    print(format_table(metrics, f"{args.weights or args.baseline} on {args.test}/{args.split} ({args.frames}-frame, "
                                f"{protocol.name} protocol)"))
    return 0
