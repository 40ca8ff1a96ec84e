"""What bounds the day model's val AbsRel near 0.21: the self-supervised signal, or the network at 64x192?

Two diagnostics on the nuScenes-like world (README.md section 4), no test image looked at:

- `photometric`: on training frames, the day model's own photometric objective (SSIM + L1, per-pixel minimum
  over frames -1/+1, auto-masking, GT poses as the default `warp_pose: ground_truth`) evaluated with the
  world's dense ground-truth depth, with the trained mono net's depth and with a constant depth. If a wrong
  depth scores lower than the truth, the objective itself steers away from the truth.
- `supervised`: the same mono network (ResNet-18 + decoder, random init, 64x192) trained on the same daytime
  frames with the dense GT depth as a target (scale-invariant log loss), scored on the val split's daytime
  images as the day stage scores them. It bounds what this network can learn at this size.
- `score`: the same val numbers for a trained day model's mono net; `multi`: the day stage's own val check
  (multi-frame) of a trained day model on any index's val split; `oracle`: the mono net's AbsRel per
  condition on the paired oracle frames.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd
import torch
import torch.nn.functional as F

from syn2real import geometry
from syn2real.config import load_params
from syn2real.data.dataset import DepthDataset
from syn2real.data.frames import load_index, read_depth
from syn2real.losses import photometric
from syn2real.models import build_model
from syn2real.models.checkpoint import load_weights_folder


def dense_depth(root: Path, rows: pd.DataFrame, idx: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
    """(B, 1, H, W) dense GT depth (metres, 0 = no surface) at network size, nearest-neighbour."""
    maps = []
    for i in idx.tolist():
        rel = str(rows.iloc[i]["depth_gt"]).replace("lidar/", "depth/", 1)
        d = torch.from_numpy(read_depth(root / rel))[None, None]
        maps.append(F.interpolate(d, size=size, mode="nearest")[0])
    return torch.stack(maps)


def objective(batch: dict, depth: torch.Tensor, ssim_weight: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-pixel min reprojection error (B, 1, H, W) and its auto-mask, with the GT relative poses."""
    target = batch[("color", 0, 0)]
    K, inv_K = batch[("K", 0)], batch[("inv_K", 0)]
    rep = torch.cat([photometric.photometric_error(
        geometry.warp(batch[("color", f, 0)], depth, batch[("relative_pose", f)], K, inv_K), target, ssim_weight)
        for f in (-1, 1)], 1)
    ident = torch.cat([photometric.photometric_error(batch[("color", f, 0)], target, ssim_weight)
                       for f in (-1, 1)], 1)
    mask, _ = photometric.automask(rep, ident, 0.0, None)
    return photometric.min_reprojection(rep), mask


def run_photometric(args: argparse.Namespace) -> None:
    params = load_params(args.params)
    data = params["data"]
    table, root = load_index(args.index, "train")
    day = table[table["condition"] == "day"].reset_index(drop=True)
    day = day.iloc[:: max(1, len(day) // args.samples)].reset_index(drop=True)
    ds = DepthDataset(day, root, height=data.height, width=data.width, num_scales=1, train=False)
    loader = torch.utils.data.DataLoader(ds, batch_size=8)
    model = load_weights_folder(args.weights, params["model"]).eval()
    sums: dict[str, list[float]] = {}
    with torch.no_grad():
        for batch in loader:
            gt = dense_depth(root, day, batch["index"], (data.height, data.width))
            sky = gt <= 0
            gt_filled = torch.where(sky, torch.full_like(gt, params["model"].max_depth), gt).clamp(max=params["model"].max_depth)
            mono = model.forward_mono(batch[("color", 0, 0)])[("depth", 0)]
            candidates = {"gt": gt_filled, "mono": mono, "const10": torch.full_like(gt, 10.0)}
            candidates.update({f"gt_x{f:g}": gt_filled * f for f in {*args.scales, 0.8, 1.25}})
            err = {name: objective(batch, d, params["train_day"].ssim_weight) for name, d in candidates.items()}
            ground = ~sky
            for name, (e, m) in err.items():
                sums.setdefault(f"{name}_all", []).append(float(e.mean()))
                sums.setdefault(f"{name}_masked", []).append(float((e * m).sum() / m.sum().clamp(min=1)))
            sums.setdefault("mono_beats_gt", []).append(float(((err["mono"][0] < err["gt"][0]) & ground).float().sum()
                                                              / ground.float().sum()))
            off = torch.minimum(err["gt_x0.8"][0], err["gt_x1.25"][0]) - err["gt"][0]
            sums.setdefault("informative", []).append(float(((off > args.margin) & ground).float().sum()
                                                            / ground.float().sum()))
            ratio = (mono / gt.clamp(min=1e-3))[ground]
            sums.setdefault("mono_absrel_train", []).append(float((ratio - 1).abs().mean()))
    print(f"{len(day)} daytime training frames at {data.height}x{data.width}")
    for k, v in sums.items():
        print(f"{k:20s} {np.mean(v):.5f}")


def si_log_loss(pred: torch.Tensor, gt: torch.Tensor) -> torch.Tensor:
    """Scale-invariant log loss (Eigen et al., lambda 0.85) over pixels with ground truth."""
    valid = gt > 0
    d = torch.log(pred[valid]) - torch.log(gt[valid])
    return torch.sqrt((d ** 2).mean() - 0.85 * d.mean() ** 2 + 1e-12) + 0.1 * d.abs().mean()


def val_day_loader(index: Path, data) -> tuple[pd.DataFrame, torch.utils.data.DataLoader]:
    """The val split's daytime rows and their unaugmented frame-0 batches at network size."""
    val, root = load_index(index, "val")
    val = val[val["condition"] == "day"].reset_index(drop=True)
    dataset = DepthDataset(val, root, height=data.height, width=data.width, num_scales=1, frame_ids=(0,),
                           train=False)
    return val, torch.utils.data.DataLoader(dataset, batch_size=16)


def val_abs_rel(model, loader, cap: float) -> tuple[float, float]:
    """Mean raw and median-scaled AbsRel of the mono net over the loader (GT = the index's sparse LiDAR)."""
    raw, med = [], []
    model.eval()
    with torch.no_grad():
        for batch in loader:
            pred = model.forward_mono(batch[("color", 0, 0)])[("depth", 0)]
            gt = batch["depth_gt"]
            pred = F.interpolate(pred, size=gt.shape[-2:], mode="bilinear", align_corners=False)
            for p, g in zip(pred, gt):
                v = (g > 0) & (g < cap)
                p_, g_ = p[v].clamp(max=cap), g[v]
                raw.append(float(((p_ - g_).abs() / g_).mean()))
                p_ = (p_ * g_.median() / p_.median()).clamp(max=cap)
                med.append(float(((p_ - g_).abs() / g_).mean()))
    model.train()
    return float(np.mean(raw)), float(np.mean(med))


def run_supervised(args: argparse.Namespace) -> None:
    torch.manual_seed(0)
    params = load_params(args.params)
    data = params["data"]
    table, root = load_index(args.index, "train")
    day = table[table["condition"] == "day"].reset_index(drop=True)
    ds = DepthDataset.from_params(day, root, data, train=True, seed=0, frame_ids=(0,))
    val, vloader = val_day_loader(args.index, data)
    model = build_model(params["model"], data.height, data.width, with_mono=True)
    net = torch.nn.ModuleList([model.mono_encoder, model.mono_depth])
    opt = torch.optim.Adam(net.parameters(), lr=args.lr)
    cap = params["evaluate"].caps["nuscenes"]
    step, t0 = 0, time.time()
    print(f"{len(day)} daytime training frames, {len(val)} val day images; step val_raw val_median loss s")
    for epoch in range(args.epochs):
        ds.set_epoch(epoch)
        for batch in torch.utils.data.DataLoader(ds, batch_size=args.batch_size, shuffle=True, drop_last=True):
            gt = dense_depth(root, day, batch["index"], (data.height, data.width))
            if batch.get("flipped") is not None:
                gt = torch.where(torch.as_tensor(batch["flipped"]).view(-1, 1, 1, 1), gt.flip(-1), gt)
            out = model.forward_mono(batch[("color_aug", 0, 0)])
            loss = sum(si_log_loss(F.interpolate(out[("depth", s)], size=gt.shape[-2:], mode="bilinear",
                                                 align_corners=False), gt) for s in range(4)) / 4
            opt.zero_grad()
            loss.backward()
            opt.step()
            step += 1
        raw, med = val_abs_rel(model, vloader, cap)
        print(f"epoch {epoch + 1} step {step} {raw:.4f} {med:.4f} {float(loss.detach()):.4f} {time.time() - t0:.0f}",
              flush=True)


def run_score(args: argparse.Namespace) -> None:
    """The val numbers of `supervised` for a trained day model's mono net (same scorer, same images)."""
    params = load_params(args.params)
    data = params["data"]
    val, vloader = val_day_loader(args.index, data)
    model = load_weights_folder(args.weights, params["model"])
    raw, med = val_abs_rel(model, vloader, params["evaluate"].caps["nuscenes"])
    print(f"{args.weights}: mono net, {len(val)} val day images: raw AbsRel {raw:.4f}, median-scaled {med:.4f}")


def run_multi(args: argparse.Namespace) -> None:
    """The day stage's own val check (multi-frame, raw metric scale) of a trained day model on `--index`'s val."""
    from syn2real.stages.train_day import day_validation

    params = load_params(args.params)
    model = load_weights_folder(args.weights, params["model"])
    check = day_validation(argparse.Namespace(index=args.index, dataset="nuscenes"), params, model,
                           torch.device("cpu"))
    print(f"{args.weights}: multi-frame val AbsRel on {args.index}: {check.measure():.4f}")


def run_oracle(args: argparse.Namespace) -> None:
    """Mono-net AbsRel per condition on the paired oracle (the same frames rendered in every condition)."""
    from syn2real.data.frames import read_rgb, resize

    params = load_params(args.params)
    data, cap = params["data"], params["evaluate"].caps["nuscenes"]
    oracle = pd.read_csv(args.raw / "oracle.csv")
    model = load_weights_folder(args.weights, params["model"]).eval()
    scores: dict[str, list[float]] = {}
    with torch.no_grad():
        for _, row in oracle.iterrows():
            img = resize(read_rgb(args.raw / row["image"]), data.height, data.width)
            x = torch.from_numpy(np.ascontiguousarray(img)).permute(2, 0, 1)[None].float() / 255.0
            gt = torch.from_numpy(read_depth(args.raw / row["lidar"]))
            pred = F.interpolate(model.forward_mono(x)[("depth", 0)], size=gt.shape, mode="bilinear",
                                 align_corners=False)[0, 0]
            v = (gt > 0) & (gt < cap)
            scores.setdefault(row["condition"], []).append(float(((pred[v].clamp(max=cap) - gt[v]).abs() / gt[v]).mean()))
    day = np.mean(scores["day"])
    print(f"{args.weights}: oracle mono raw AbsRel " + ", ".join(
        f"{c} {np.mean(v):.4f} (x{np.mean(v) / day:.2f}, n={len(v)})" for c, v in scores.items()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mode", choices=("photometric", "supervised", "score", "multi", "oracle"))
    ap.add_argument("--index", type=Path)
    ap.add_argument("--raw", type=Path, help="oracle: the raw world folder (oracle.csv)")
    ap.add_argument("--params", type=Path, default=Path("params.yaml"))
    ap.add_argument("--weights", type=Path, help="photometric: a day-model weights folder")
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--scales", type=float, nargs="*", default=[0.8, 0.9, 1.1, 1.25],
                    help="photometric: also score the GT depth times these factors")
    ap.add_argument("--margin", type=float, default=0.01,
                    help="photometric: a pixel is informative when depth x0.8 and x1.25 both raise its error by this")
    ap.add_argument("--epochs", type=int, default=10)
    ap.add_argument("--batch-size", type=int, default=8)
    ap.add_argument("--lr", type=float, default=2e-4)
    args = ap.parse_args()
    {"photometric": run_photometric, "supervised": run_supervised, "score": run_score, "multi": run_multi,
     "oracle": run_oracle}[args.mode](args)


if __name__ == "__main__":
    main()
