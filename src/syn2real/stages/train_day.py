"""`syn2real train_day`: the daytime Manydepth model with its mono teacher, self-supervised (paper §3.1).

Convergence (params `train_day.convergence`): besides the loss plateau, the day AbsRel on the val split's
daytime samples is measured every `val_every` epochs and after the last one, as the evaluate stage scores it
(multi-frame inference, raw metric scale, md4all protocol with `evaluate`'s caps, clamp and precision). The
curve goes to train.json and `val.tsv` in the weights folder.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd
import torch

from syn2real.data.dataset import DepthDataset

from syn2real.data.frames import load_index
from syn2real.errors import DataError, UserError
from syn2real.evaluation.inference import EvalProtocol
from syn2real.train import setup
from syn2real.train.convergence import Validation
from syn2real.train.loop import fit
from syn2real.train.objectives.day import DayObjective


def val_protocol(params: dict[str, Any], dataset: str) -> EvalProtocol:
    """The md4all protocol with the evaluate stage's settings for `dataset` (raw metric scale is scored)."""
    ev = params["evaluate"]
    if dataset not in ev.caps:
        raise UserError(f"params key 'evaluate.caps' has no entry for '{dataset}'; the day model's val check "
                        f"scores with it. Add one.")
    return EvalProtocol(name="md4all", min_depth=ev.min_depth, cap=ev.caps[dataset], clamp_max=ev.clamp_max)


def day_val_rows(index: Path) -> tuple[pd.DataFrame, Path]:
    """The val split's daytime rows that have ground truth (possibly none: no val.csv, an empty split)."""
    if not (index / "val.csv").is_file():
        return pd.DataFrame(), index
    table, root = load_index(index, "val", require_rows=False)
    if table.empty:
        return table, root
    keep = (table["condition"] == "day") & table["depth_gt"].fillna("").astype(str).ne("")
    return table[keep].reset_index(drop=True), root


def mean_abs_rel(model: Any, loader: Any, protocol: EvalProtocol, device: torch.device,
                 precision: str) -> float | None:
    """Mean raw AbsRel over the loader's images (None when no image has valid ground truth).

    The model is scored in eval mode and handed back in the mode it came in (the loop sets each network's
    mode at the next epoch start).
    """
    from syn2real.evaluation.aggregate import mean_metrics
    from syn2real.evaluation.inference import run_evaluation

    was_training = model.training
    model.eval()
    rows, _ = run_evaluation(model, loader, "multi", protocol, device=device, precision=precision)
    model.train(was_training)
    return mean_metrics(rows)["abs_rel"] if rows else None


def day_validation(args: Any, params: dict[str, Any], model: Any, device: torch.device) -> Validation:
    """The val AbsRel hook of the day stage (its `measure` is None when the val split has no day sample)."""
    conv, ev, data = params["train_day"].convergence, params["evaluate"], params["data"]
    rows, root = day_val_rows(args.index)
    if rows.empty:
        return Validation("abs_rel", "val AbsRel", conv.val_every, conv.val_tol, None,
                          "no val split (no daytime val sample with ground truth)")
    from syn2real.evaluation.loading import make_loader

    loader = make_loader(rows, root, "multi", (data.height, data.width), ev.batch_size, 0)
    protocol = val_protocol(params, args.dataset)
    print(f"val check: {len(rows)} daytime val images every {conv.val_every} epoch(s)")
    return Validation("abs_rel", "val AbsRel", conv.val_every, conv.val_tol,
                      lambda: mean_abs_rel(model, loader, protocol, device, ev.precision))


def main(argv: list[str]) -> int:
    args = setup.base_parser("train_day", __doc__).parse_args(argv)
    params, info, device = setup.start(args)
    data, p = params["data"], params["train_day"]
    table, root = load_index(args.index, "train")
    day = table[table["condition"] == "day"].reset_index(drop=True)
    if day.empty:
        raise DataError(f"the train split of '{args.index}' has no daytime samples; the day model needs them "
                        f"(check 'world.presets.<ds>.conditions' and 'split.fractions').")
    dataset = DepthDataset.from_params(day, root, data, train=True, seed=params["train"].seed)
    from syn2real.models import build_model

    model = build_model(params["model"], data.height, data.width, with_mono=True).to(device)
    objective = DayObjective(model, p, num_scales=data.num_scales, min_depth=params["model"].min_depth,
                             max_depth=params["model"].max_depth, height=data.height, width=data.width,
                             compile_losses=params["train"].compile_losses)
    validation = day_validation(args, params, model, device)
    config = {"stage": "train_day", "dataset": args.dataset, "index": setup.file_digest(args.index / "train.csv"),
              **setup.sections(params, "model", "data", "train_day"), "val": val_config(args, params)}
    fit(objective, dataset, params["train"], epochs=p.epochs, lr=p.lr, out_dir=args.out,
        state_dir=setup.state_dir(args), config=config, progress=not args.no_progress,
        summary={"stage": "train_day", "samples": len(dataset)}, criterion=p.convergence,
        validation=validation)
    setup.publish_curves(args)
    return 0


def val_config(args: Any, params: dict[str, Any]) -> dict[str, Any]:
    """What the val numbers depend on besides the model: the val index and the scoring settings."""
    val = args.index / "val.csv"
    protocol = val_protocol(params, args.dataset)
    return {"index": setup.file_digest(val) if val.is_file() else None, "min_depth": protocol.min_depth,
            "cap": protocol.cap, "clamp_max": protocol.clamp_max, "precision": params["evaluate"].precision,
            "batch_size": params["evaluate"].batch_size}
