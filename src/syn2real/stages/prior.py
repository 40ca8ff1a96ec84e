"""`syn2real prior`: Dist_day, the daytime depth distribution (paper Eq. 10-12), and the Fig. 3c-d figure.

Dist_day is the soft histogram (`prior` params) of the frozen day model's multi-frame depth over the WHOLE
daytime training set, accumulated pixel-weighted over batches and normalised to sum 1. The figure shows the
day model's and the SA model's predicted-depth distributions on real day / night / rain training images.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Iterable

import torch

from syn2real.config import PriorParams, load_params
from syn2real.errors import DataError
from syn2real.io import atomic_path, write_text
from syn2real.losses.histogram import bin_centers, soft_histogram
from syn2real.precision import autocast
from syn2real.train.loop import to_device

BATCH = 16


def accumulate_histogram(depths: Iterable[torch.Tensor], prior: PriorParams) -> torch.Tensor:
    """Pixel-weighted soft histogram of many depth batches, normalised to sum 1.

    Args:
        depths: depth maps (B, 1, H, W) in metres, any number of batches.
        prior: bins and softness.

    Returns:
        Probabilities (num_bins,) float64.
    """
    total, pixels = None, 0
    for depth in depths:
        h = soft_histogram(depth.double(), prior.num_bins, prior.min_depth, prior.max_depth, prior.softness)
        total = h * depth.numel() if total is None else total + h * depth.numel()
        pixels += depth.numel()
    if total is None or float(total.sum()) <= 0:
        raise DataError("no predicted depth fell inside [prior.min_depth, prior.max_depth]; check the model "
                        "and 'prior.min_depth/max_depth' in params.yaml.")
    return total / total.sum()


def predicted_depths(model: Any, dataset: Any, precision: str, device: torch.device) -> Iterable[torch.Tensor]:
    """Multi-frame (-1, 0) depth of every sample, batch by batch, without gradient."""
    from syn2real.evaluation.inference import predict_depth

    loader = torch.utils.data.DataLoader(dataset, batch_size=BATCH, shuffle=False)
    for batch in loader:
        batch = to_device(batch, device, False)
        with torch.no_grad(), autocast(device, precision):
            yield predict_depth(model, batch, "multi").float().cpu()


def prior_tsv(probabilities: torch.Tensor, prior: PriorParams) -> str:
    centers = bin_centers(prior.num_bins, prior.min_depth, prior.max_depth, dtype=torch.float64)
    rows = [f"{float(c):.6f}\t{float(p):.10f}" for c, p in zip(centers, probabilities)]
    return "bin_center\tprobability\n" + "\n".join(rows) + "\n"


def read_prior(path: Path, prior: PriorParams) -> list[float]:
    """Probabilities of a `dist_day.tsv`; its bins must be those of the `prior` params."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"prior table '{path}' does not exist; run `dvc repro prior` (or `syn2real prior`).")
    lines = path.read_text().splitlines()[1:]
    try:
        values = [float(line.split("\t")[1]) for line in lines if line.strip()]
    except (IndexError, ValueError) as err:
        raise DataError(f"prior table '{path}' is malformed ({err}); rerun `syn2real prior`.") from err
    if len(values) != prior.num_bins:
        raise DataError(f"prior table '{path}' has {len(values)} bins but 'prior.num_bins' is {prior.num_bins}; "
                        f"rerun `dvc repro prior` after changing the prior params.")
    return values


def _figure(hists: dict[str, dict[str, torch.Tensor]], prior: PriorParams, path: Path, dataset: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    centers = bin_centers(prior.num_bins, prior.min_depth, prior.max_depth).numpy()
    fig, axes = plt.subplots(1, len(hists), figsize=(5 * len(hists), 3.2), squeeze=False)
    for ax, (model_name, per_condition) in zip(axes[0], hists.items()):
        for condition, h in per_condition.items():
            ax.plot(centers, h.numpy(), label=condition)
        ax.set(title=f"{model_name} model ({dataset} train)", xlabel="predicted depth (m)", ylabel="share")
        ax.legend()
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="syn2real prior", description=__doc__)
    for flag in ("--dataset", "--index", "--day", "--sa", "--out"):
        parser.add_argument(flag, required=True)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--figure", default=None, help="default reports/figures/depth_distributions_<ds>.png")
    args = parser.parse_args(argv)
    params = load_params(args.params)
    from syn2real.data.dataset import DepthDataset, load_index
    from syn2real.train import setup
    from syn2real.train.distributed import DistInfo, default_device

    device = default_device(DistInfo())
    table, root = load_index(Path(args.index), "train")
    models = {"day": setup.load_frozen(Path(args.day), params, device),
              "SA": setup.load_frozen(Path(args.sa), params, device)}
    hists: dict[str, dict[str, torch.Tensor]] = {name: {} for name in models}
    for condition in ("day", "night", "rain", "fog"):
        rows = table[table["condition"] == condition].reset_index(drop=True)
        if rows.empty:
            continue
        ds = DepthDataset.from_params(rows, root, params["data"], train=False, seed=0)
        for name, model in models.items():
            depths = predicted_depths(model, ds, params["train"].precision, device)
            hists[name][condition] = accumulate_histogram(depths, params["prior"])
    if "day" not in hists["day"]:
        raise DataError(f"the train split of '{args.index}' has no daytime samples; Dist_day needs them.")
    write_text(Path(args.out) / "dist_day.tsv", prior_tsv(hists["day"]["day"], params["prior"]))
    _figure(hists, params["prior"], Path(args.figure or f"reports/figures/depth_distributions_{args.dataset}.png"),
            args.dataset)
    return 0
