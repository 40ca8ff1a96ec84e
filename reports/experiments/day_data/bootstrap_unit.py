"""Experiment driver (not part of the project): how much wider is a scene bootstrap than an image bootstrap?

Scores two day models' mono nets on the same images (`--index`'s val split, e.g. `heldout_day.py`'s 36
scenes) and prints, for each model and for their paired difference, the standard error of the mean under an
image bootstrap and under a scene bootstrap (README.md section 5; `tables.bootstrap_unit`).

    python bootstrap_unit.py --index $W/heldday --a $A/params.yaml $A/day --b $B/params.yaml $B/day
"""
import argparse
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from diagnose import val_day_loader
from syn2real.config import load_params
from syn2real.models.checkpoint import load_weights_folder
from syn2real.report.significance import resample_weights, weighted_means


def per_image_abs_rel(index: Path, params_path: Path, weights: Path) -> tuple[np.ndarray, np.ndarray]:
    """(N,) raw mono AbsRel of each val day image and (N,) its scene."""
    params = load_params(params_path)
    cap = params["evaluate"].caps["nuscenes"]
    rows, loader = val_day_loader(index, params["data"])
    model = load_weights_folder(weights, params["model"]).eval()
    out = []
    with torch.no_grad():
        for batch in loader:
            gt = batch["depth_gt"]
            pred = F.interpolate(model.forward_mono(batch[("color", 0, 0)])[("depth", 0)], size=gt.shape[-2:],
                                 mode="bilinear", align_corners=False)
            for p, g in zip(pred, gt):
                v = (g > 0) & (g < cap)
                out.append(float(((p[v].clamp(max=cap) - g[v]).abs() / g[v]).mean()))
    return np.array(out), rows["scene"].to_numpy()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--index", type=Path, required=True)
    ap.add_argument("--a", type=Path, nargs=2, required=True, metavar=("PARAMS", "WEIGHTS"))
    ap.add_argument("--b", type=Path, nargs=2, required=True, metavar=("PARAMS", "WEIGHTS"))
    ap.add_argument("--resamples", type=int, default=4000)
    args = ap.parse_args()
    a, scenes = per_image_abs_rel(args.index, *args.a)
    b, _ = per_image_abs_rel(args.index, *args.b)
    for name, x in (("a", a), ("b", b), ("a - b (paired)", a - b)):
        stats = {unit: weighted_means(resample_weights(np.random.default_rng(0), clusters, x.size, args.resamples), x)
                 for unit, clusters in (("image", None), ("scene", scenes))}
        se = {unit: s.std() for unit, s in stats.items()}
        low, high = np.percentile(stats["scene"], [2.5, 97.5])
        print(f"{name}: mean {x.mean():.4f}; SE image bootstrap {se['image']:.4f}, scene bootstrap "
              f"{se['scene']:.4f} (x{se['scene'] / se['image']:.1f}); 95% scene CI [{low:.4f}, {high:.4f}]")


if __name__ == "__main__":
    main()
