"""Experiment driver (not part of the project): two evaluations of the same images, compared with a scene bootstrap.

Reads the per-image TSVs that `syn2real evaluate` writes beside its JSON (here: `--split val`), keeps one
condition, joins the two on the image index and prints each model's mean raw AbsRel, their paired difference
(b - a) and its 95 % interval with whole scenes resampled (`tables.bootstrap_unit: scene`), the image interval
beside it (README.md section 6).

    python paired_val.py --a $R/e12.tsv --b $R/e15.tsv --condition day
"""
import argparse
from pathlib import Path

import pandas as pd

from syn2real.report.significance import paired_bootstrap

parser = argparse.ArgumentParser()
parser.add_argument("--a", type=Path, required=True, help="per-image TSV of model a")
parser.add_argument("--b", type=Path, required=True, help="per-image TSV of model b (same images)")
parser.add_argument("--condition", default="day")
parser.add_argument("--metric", default="abs_rel")
args = parser.parse_args()

a, b = (pd.read_csv(p, sep="\t") for p in (args.a, args.b))
joined = a.merge(b, on="index", suffixes=("_a", "_b"))
if len(joined) != len(a) or len(joined) != len(b):
    raise SystemExit(f"{args.a} and {args.b} do not score the same images ({len(a)}, {len(b)}, {len(joined)} shared)")
joined = joined[joined["condition_a"] == args.condition]
scenes = joined["scene_a"].astype(str).to_numpy()
ma, mb = (joined[f"{args.metric}_{k}"].to_numpy() for k in "ab")
diff, low, high = paired_bootstrap(ma, mb, clusters=scenes)
_, img_low, img_high = paired_bootstrap(ma, mb)
print(f"{args.condition}: {len(joined)} images, {len(set(scenes))} scenes; {args.metric} a {ma.mean():.4f} "
      f"b {mb.mean():.4f}; b - a {diff:+.4f}, scene 95 % [{low:+.4f}, {high:+.4f}], "
      f"image 95 % [{img_low:+.4f}, {img_high:+.4f}]")
