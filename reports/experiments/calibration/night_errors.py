"""Where a model's error lies on the paired oracle: AbsRel and mean log(pred / gt) per LiDAR range bin, for the
day render, the real night render and the synthetic (Φ_aug) night of the same frames (README.md, section 4).

A mean log ratio below 0 is under-estimation, whose per-pixel AbsRel cannot exceed 1; over-estimation is
unbounded. Predictions are upsampled to the LiDAR image bilinearly, as the evaluation does.

usage: night_errors.py <params.yaml> <raw dir> <index dir> <weights> [<out.tsv>]
"""
import json
import sys
import types
from pathlib import Path

import numpy as np
import pandas as pd
import torch
import torch.nn.functional as F

from syn2real.config import load_params
from syn2real.evaluation.loading import load_model
from syn2real.stages import figures

BINS = [(0, 5), (5, 10), (10, 20), (20, 40), (40, 80)]   # metres; 80 m is the nuScenes-like cap
KEYS = [("day", "real"), ("night", "real"), ("night", "synthetic")]


def log_ratios(frames, preds, key):
    """(log(pred / gt), gt) over every valid LiDAR pixel of the oracle frames, for one (condition, kind)."""
    ratios, depths = [], []
    for i, d in preds[key].items():
        gt = torch.from_numpy(frames[i].gt)
        p = F.interpolate(d[None], size=gt.shape, mode="bilinear", align_corners=False)[0, 0]
        m = (gt > 0.1) & (gt < BINS[-1][1])
        ratios.append(torch.log(p[m] / gt[m]).numpy())
        depths.append(gt[m].numpy())
    return np.concatenate(ratios), np.concatenate(depths)


def table(frames, preds):
    rows = []
    for key in KEYS:
        lr, gt = log_ratios(frames, preds, key)
        err = np.abs(np.exp(lr) - 1)
        for lo, hi in [(0, BINS[-1][1])] + BINS:
            s = (gt >= lo) & (gt < hi)
            rows.append({"condition": key[0], "kind": key[1], "range_m": f"{lo}-{hi}", "share": s.mean(),
                         "abs_rel": err[s].mean(), "log_ratio": lr[s].mean(),
                         "abs_rel_contrib": err[s].sum() / len(err)})
    return pd.DataFrame(rows)


if __name__ == "__main__":
    params_path, raw, index, weights = sys.argv[1:5]
    params = load_params(params_path)
    model = load_model(weights, params, torch.device("cpu"))
    dataset = json.loads((Path(index) / "meta.json").read_text())["dataset"]
    args = types.SimpleNamespace(index=Path(index), raw=Path(raw), dataset=dataset)
    frames, preds, _ = figures.gap_stage(args, params, model, torch.device("cpu"))
    out = table(frames, preds)
    print(out.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    if len(sys.argv) > 5:
        out.to_csv(sys.argv[5], sep="\t", index=False, float_format="%.4f")
