"""`syn2real figures`: the synthetic-vs-real gap (figure + DVC metric) and the consistency maps (paper Fig. 5).

Writes `<out-dir>/synthetic_vs_real.png`, `<out-dir>/consistency_maps.png` and the gap JSON (`--gap`):
the SA model's single-frame AbsRel on synthetic (Φ_aug of the oracle's day image) vs real adverse renders of
the same oracle frames, per condition, and the relative gap in %. See `syn2real.report.analysis`.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import torch

from syn2real.train.distributed import DistInfo, default_device

from syn2real.config import DATASETS, load_params, default_params_path
from syn2real.errors import DataError, UserError
from syn2real.io import write_json

ADVERSE = ("night", "rain")  # the conditions of paper Fig. 5


def parse_args(argv: list[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="syn2real figures", description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", required=True, choices=DATASETS)
    ap.add_argument("--raw", required=True, type=Path, help="raw folder with oracle.csv, data/raw/<ds>")
    ap.add_argument("--index", required=True, type=Path, help="index folder, data/index/<ds>")
    ap.add_argument("--day", required=True, type=Path, help="day model weights folder")
    ap.add_argument("--sa", required=True, type=Path, help="SA model weights folder (e.g. models/<ds>/sa-cv)")
    ap.add_argument("--out-dir", required=True, type=Path, help="figure folder, reports/figures")
    ap.add_argument("--gap", required=True, type=Path, help="gap JSON, reports/metrics/<ds>/gap.json")
    ap.add_argument("--distributions", required=True, type=Path,
                    help="Fig. 3c-d PNG: day and SA predicted-depth distributions on the train split")
    ap.add_argument("--rows", type=int, default=3, help="oracle frames shown / consistency rows per condition")
    ap.add_argument("--params", default=default_params_path())
    ap.add_argument("--device", default=None, help="torch device, e.g. cpu or cuda (default: cuda if present)")
    return ap.parse_args(argv)


def make_translate(params: dict, index: Path, size: tuple[int, int]) -> Any:
    """Φ_aug as the pair stage builds it (the learned translator is refitted on the train split)."""
    from syn2real.data.frames import load_index
    from syn2real.augment.factory import make_translator

    pair = params["pair"]
    train, root = load_index(index, "train", require_rows=pair.translator == "learned")
    return make_translator(pair, root, train, list(pair.conditions), size).translate


def gap_stage(args: argparse.Namespace, params: dict, model: Any, device: torch.device) -> tuple[list, dict, dict]:
    """Oracle frames, their predictions and the gap summary."""
    from syn2real.data.index import GT_COLUMN
    from syn2real.evaluation.loading import network_size
    from syn2real.report import analysis
    from syn2real.evaluation.baselines import protocol_for

    data = params["data"]
    translate = make_translate(params, args.index, (data.height, data.width))
    frames = analysis.load_oracle_frames(args.raw, analysis.read_oracle(args.raw), translate,
                                         params["pair"].conditions, (data.height, data.width),
                                         network_size(model, params), GT_COLUMN.get(args.dataset, "depth"))
    predict = analysis.model_predictor(model, device, params["evaluate"].precision)
    preds = analysis.predict_oracle(frames, predict)
    gap = analysis.summarize_gap(analysis.score_oracle(frames, preds, protocol_for(params, args.dataset)))
    return frames, preds, gap


def consistency_rows(args: argparse.Namespace, params: dict, day: Any, sa: Any, device: torch.device) -> list:
    """Panels (image, D_day, D_syn, C as numpy) of a few real night / rain rows of val, else train."""
    from syn2real.data.dataset import DepthDataset
    from syn2real.data.frames import load_index
    from syn2real.evaluation.loading import network_size
    from syn2real.report import analysis

    for split in ("val", "train"):
        table, root = load_index(args.index, split, require_rows=False)
        picks = analysis.pick_rows(table["condition"].tolist(), ADVERSE, args.rows)
        if picks:
            break
    else:
        raise DataError(f"neither the val nor the train split of '{args.index}' has real night or rain rows; "
                        f"the consistency maps need some (check world.presets.{args.dataset}.conditions).")
    h, w = network_size(sa, params)
    ds = DepthDataset(table.iloc[picks].reset_index(drop=True), root, height=h, width=w, num_scales=1,
                      frame_ids=(0, -1), train=False)
    batch = {k: v.to(device) if torch.is_tensor(v) else v
             for k, v in torch.utils.data.default_collate([ds[i] for i in range(len(ds))]).items()}
    ra = params["train_ra"]
    maps = analysis.consistency_panels(day, sa, batch, ra.beta, ra.denominator)
    images = (batch[("color", 0, 0)].clamp(0, 1) * 255).round().byte().permute(0, 2, 3, 1).cpu().numpy()
    return [{"condition": batch["condition"][i], "image": images[i],
             **{k: v[i, 0].cpu().numpy() for k, v in maps.items()}} for i in range(len(images))]


def draw_distributions(args: argparse.Namespace, params: dict, models: dict[str, Any], device: torch.device) -> None:
    """Paper Fig. 3c-d: each model's predicted-depth distribution per condition on the train split."""
    from syn2real.data.frames import load_index
    from syn2real.losses.dist_day import condition_histograms
    from syn2real.report.distributions import draw_depth_distributions

    table, root = load_index(args.index, "train")
    hists = {name: condition_histograms(model, table, root, params, device) for name, model in models.items()}
    draw_depth_distributions(hists, params["prior"], args.distributions, args.dataset)


def main(argv: list[str]) -> int:
    args = parse_args(argv)
    if args.rows < 1:
        raise UserError(f"--rows {args.rows} must be at least 1.")
    params = load_params(args.params)
    from syn2real.evaluation.loading import load_model
    from syn2real.report import analysis

    device = (torch.device(args.device) if args.device else default_device(DistInfo()))
    day, sa = (load_model(p, params, device) for p in (args.day, args.sa))
    if params["data"].source == "real":  # real data has no paired oracle: no gap, but the C maps still apply
        from syn2real.report.placeholder import draw_placeholder

        gap = {}
        gap_json = {"available": False, "reason": "data.source is real: no paired oracle to measure the gap on"}
        draw_placeholder(args.out_dir / "synthetic_vs_real.png", gap_json["reason"])
    else:
        frames, preds, gap = gap_stage(args, params, sa, device)
        gap_json = {"frames": "single", "sa": str(args.sa), "translator": params["pair"].translator, **gap}
        analysis.draw_synthetic_vs_real(frames, preds, gap, args.out_dir / "synthetic_vs_real.png", args.rows,
                                        args.sa.name)
    panels = consistency_rows(args, params, day, sa, device)
    ra = params["train_ra"]
    analysis.draw_consistency_maps(panels, args.out_dir / "consistency_maps.png", ra.beta, ra.denominator)
    draw_distributions(args, params, {"day": day, "SA": sa}, device)
    write_json(args.gap, gap_json)  # last: the metric marks the stage as done
    for cond, entry in gap.items():
        if cond != "day":
            pct = "n/a" if entry["gap_pct"] is None else f"{entry['gap_pct']:+.1f} %"
            print(f"{args.dataset} {cond}: AbsRel synthetic {entry['abs_rel_synthetic']:.4f} vs real "
                  f"{entry['abs_rel_real']:.4f} over {entry['count']} oracle frames: gap {pct}")
    return 0
