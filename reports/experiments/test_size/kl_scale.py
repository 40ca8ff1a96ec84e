"""Can the KL structure prior see a global depth scale? Per model, the prior's KL as a function of a global
factor on the model's own depth, over the real images RA trains on.

    python kl_scale.py --run <clone of a finished run> [--dataset nuscenes] [--split train] [--condition night]
        [--models day sa-cv ra-cr ra-full] [--seeds 1 2 3 4] [--out kl_scale.tsv]

For each model, the multi-frame depth D of every image of the split and condition (no test image is read with
the defaults), then, over global factors s = exp(u), KL(u) = the paper's L_dis^KL (`kl_prior_loss`, direction
"paper") between the soft histogram of s * D over all those images (`accumulate_histogram`, params `prior`) and
the run's Dist_day (both over every pixel, as in training). Columns: `log_ratio`, the images' mean log(D /
ground truth) over valid pixels (> 0: too far); `kl`, KL(0); `u_star`, the log factor that minimises KL on the
grid (a prior that sees the scale would read about -log_ratio); `slope`, dKL/du at u = 0 (central difference);
`pull`, train_ra.kl_weight * |slope|.

Why `pull` is the number to read: RA's student starts as its SA teacher Phi_syn, and L_cd = mean W |D_real -
D_syn| / D_real has a kink there: for D_real = e^u D_syn it is mean(W) |1 - e^-u|, slope +-mean(W) at u = 0.
So alpha_1 L_cd + alpha_2 KL can move the global scale off Phi_syn's only where alpha_2 |dKL/du| exceeds
alpha_1 mean(W), and W = C + epsilon >= epsilon (`reweight`; 1 by default, W = 1 without reweighting); L_cv,
also distilled from Phi_syn, pins it further.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from syn2real.config import load_params
from syn2real.data.dataset import DepthDataset
from syn2real.data.frames import load_index
from syn2real.evaluation.metrics import upsample_to, valid_mask
from syn2real.losses.dist_day import BATCH, accumulate_histogram, read_prior
from syn2real.losses.histogram import kl_prior_loss
from syn2real.train.setup import load_frozen

GRID = np.round(np.linspace(-0.6, 0.6, 61), 3)  # log factors u, step 0.02


def depths_and_log_ratio(model, dataset, min_depth: float, cap: float) -> tuple[list[torch.Tensor], float]:
    """Multi-frame depth batches (B, 1, H, W) of `dataset` and the images' mean log(pred / gt)."""
    from syn2real.evaluation.inference import predict_depth

    depths, ratios = [], []
    for batch in torch.utils.data.DataLoader(dataset, batch_size=BATCH, shuffle=False):
        with torch.no_grad():
            depth = predict_depth(model, batch, "multi").float()
        depths.append(depth)
        gt = batch["depth_gt"]
        pred = upsample_to(depth, tuple(gt.shape[-2:]))
        for p, g in zip(pred, gt):
            ok = valid_mask(g, min_depth, cap)
            ratios.append(float(torch.log(p[ok] / g[ok]).mean()))
    return depths, float(np.mean(ratios))


def kl_curve(depths: list[torch.Tensor], p_day: torch.Tensor, prior) -> np.ndarray:
    """KL(P_adv(e^u D) || P_day) for every u of GRID."""
    return np.array([float(kl_prior_loss(accumulate_histogram((d * float(np.exp(u)) for d in depths), prior),
                                         p_day)) for u in GRID])


def model_row(run: Path, dataset: str, name: str, seed: int, data: DepthDataset, params: dict, p_day: torch.Tensor
              ) -> dict:
    folder = run / "models" / dataset / (name if seed == 1 or name == "day" else f"{name}-s{seed}")
    model = load_frozen(folder, params, torch.device("cpu"))
    ev = params["evaluate"]
    depths, log_ratio = depths_and_log_ratio(model, data, ev.min_depth, ev.caps[dataset])
    kl = kl_curve(depths, p_day, params["prior"])
    zero, step = int(np.argmin(np.abs(GRID))), float(GRID[1] - GRID[0])
    slope = (kl[zero + 1] - kl[zero - 1]) / (2 * step)
    return {"model": name, "seed": seed, "images": len(data), "log_ratio": log_ratio, "kl": kl[zero],
            "u_star": float(GRID[int(np.argmin(kl))]), "slope": slope,
            "pull": params["train_ra"].kl_weight * abs(slope)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, required=True)
    ap.add_argument("--dataset", default="nuscenes")
    ap.add_argument("--split", default="train")
    ap.add_argument("--condition", default="night")
    ap.add_argument("--models", nargs="+", default=["day", "sa-cv", "ra-cr", "ra-full"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3, 4])
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    params = load_params(args.run / "params.yaml")
    table, root = load_index(args.run / "data" / "index" / args.dataset, args.split)
    rows = table[table["condition"] == args.condition].reset_index(drop=True)
    data = DepthDataset.from_params(rows, root, params["data"], train=False, seed=0)
    prior_path = args.run / "data" / "prior" / args.dataset / "dist_day.tsv"
    p_day = torch.tensor(read_prior(prior_path, params["prior"]), dtype=torch.float64)
    out = pd.DataFrame([model_row(args.run, args.dataset, m, s, data, params, p_day)
                        for m in args.models for s in ([1] if m == "day" else args.seeds)])
    print(out.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    if args.out:
        out.to_csv(args.out, sep="\t", index=False, float_format="%.6g")


if __name__ == "__main__":
    main()
