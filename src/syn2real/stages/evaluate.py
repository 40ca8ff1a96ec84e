"""`syn2real evaluate`: metrics per condition for one weights folder on one test split.

Writes the metrics JSON of docs/contracts.md, the per-image TSV beside it (same stem, `.tsv`) and a few
input / GT / prediction samples for the qualitative figure (same stem, `.samples.npz`). The three are one
result: they are written to temps and renamed into place together (the JSON last), so a failure (a full
disk) leaves the previous three, never a new `.tsv` beside an old `.json`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
import torch

from syn2real.train.distributed import DistInfo, default_device

from syn2real.config import load_params, default_params_path
from syn2real.errors import DataError, UserError
from syn2real.evaluation.aggregate import aggregate_rows, format_table
from syn2real.evaluation.baselines import baseline_model, protocol_for
from syn2real.evaluation.inference import FRAMES, run_evaluation
from syn2real.evaluation.results import md4all_groups, pick_samples, rows_to_tsv, write_outputs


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
    from syn2real.data.frames import load_index

    rows, root = load_index(index_dir, split, require_rows=False)
    if rows.empty:
        raise DataError(f"split '{split}' in '{index_dir / (split + '.csv')}' has no rows; check "
                        f"split.fractions in params.yaml (a 0 share writes the split empty) or evaluate "
                        f"another split.")
    return rows, root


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
