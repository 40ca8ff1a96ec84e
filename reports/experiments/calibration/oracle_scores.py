"""Paired-oracle scores of one weights folder: day-model AbsRel per condition on the very same frames (real
renders) and the synthetic-vs-real gap (Φ_aug of the day render), via the figures stage's own functions.

usage: calib_oracle.py <params.yaml> <dataset> <raw dir> <index dir> <weights> <out.json>
"""
import json
import sys
import types
from pathlib import Path

import torch

from syn2real.config import load_params
from syn2real.evaluation.loading import load_model
from syn2real.stages import figures

params_path, dataset, raw, index, weights, out = sys.argv[1:7]
params = load_params(params_path)
model = load_model(weights, params, torch.device("cpu"))
args = types.SimpleNamespace(index=Path(index), raw=Path(raw), dataset=dataset)
_, _, gap = figures.gap_stage(args, params, model, torch.device("cpu"))
Path(out).write_text(json.dumps(gap, indent=1))
day = gap["day"]["abs_rel"]
print(f"oracle {Path(out).stem}: day {day:.4f} ({gap['day']['count']} frames); " + "; ".join(
    f"{c}: real {e['abs_rel_real']:.4f} (x{e['abs_rel_real'] / day:.2f} day) synthetic {e['abs_rel_synthetic']:.4f}"
    f" gap {e['gap_pct']:+.1f} %" for c, e in gap.items() if c != "day"))
