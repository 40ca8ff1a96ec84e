"""Where a model's error lies on the paired oracle: pixel-pooled AbsRel and log bias (mean ln(pred / gt)) per
ground-truth range, for the day render, the real night render and the synthetic (Φ_aug) night of the same
frames (README.md, section 4). The numbers are the evaluation's own (`score_oracle` under the dataset's
protocol, `report.ranges.pooled_ranges`), as `depth_ranges.md` shows them for the test split.

A log bias below 0 is under-estimation, whose per-pixel AbsRel cannot exceed 1; over-estimation is unbounded.

usage: night_errors.py <params.yaml> <raw dir> <index dir> <weights> [<out.tsv>]
"""
import json
import sys
import types
from pathlib import Path

import pandas as pd
import torch

from syn2real.config import load_params
from syn2real.evaluation.baselines import protocol_for
from syn2real.evaluation.loading import load_model
from syn2real.report import analysis
from syn2real.report.ranges import pooled_ranges
from syn2real.stages import figures

KEYS = [("day", "real"), ("night", "real"), ("night", "synthetic")]


def table(scores) -> pd.DataFrame:
    """Per (condition, kind) and range: share of the pixels, AbsRel, log bias and the range's share of the
    condition's pixel-pooled AbsRel (`abs_rel_contrib`, summing to the `all` row's AbsRel)."""
    out = []
    for condition, kind in KEYS:
        ranges = pooled_ranges(pd.DataFrame(scores[(condition, kind)]).assign(condition=condition))
        share = ranges.pixels / ranges.pixels.sum()
        ranges = ranges.assign(kind=kind, share=share, abs_rel_contrib=share * ranges.abs_rel)
        total = {"condition": condition, "kind": kind, "range_m": "all", "pixels": ranges.pixels.sum(),
                 "share": 1.0, "abs_rel": ranges.abs_rel_contrib.sum(),
                 "log_bias": (share * ranges.log_bias).sum(), "abs_rel_contrib": ranges.abs_rel_contrib.sum()}
        out += [pd.DataFrame([total]), ranges]
    return pd.concat(out)[["condition", "kind", "range_m", "pixels", "share", "abs_rel", "log_bias",
                           "abs_rel_contrib"]]


if __name__ == "__main__":
    params_path, raw, index, weights = sys.argv[1:5]
    params = load_params(params_path)
    model = load_model(weights, params, torch.device("cpu"))
    dataset = json.loads((Path(index) / "meta.json").read_text())["dataset"]
    args = types.SimpleNamespace(index=Path(index), raw=Path(raw), dataset=dataset)
    frames, preds, _ = figures.gap_stage(args, params, model, torch.device("cpu"))
    out = table(analysis.score_oracle(frames, preds, protocol_for(params, dataset)))
    print(out.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    if len(sys.argv) > 5:
        out.to_csv(sys.argv[5], sep="\t", index=False, float_format="%.4f")
