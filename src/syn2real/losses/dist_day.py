"""Dist_day, the daytime depth distribution of the whole training set (paper Eq. (13)), and its table.

Dist_day is the soft histogram (`prior` params) of the frozen day model's multi-frame depth over the WHOLE
daytime training set, accumulated pixel-weighted over batches and normalised to sum 1. Stage `prior` writes it
as `dist_day.tsv`; stage `train_ra` reads it back for the KL structure prior.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

import torch

from syn2real.config import PriorParams
from syn2real.errors import DataError
from syn2real.losses.histogram import bin_centers, soft_histogram

BATCH = 16


def accumulate_histogram(depths: Iterable[torch.Tensor], prior: PriorParams) -> torch.Tensor:
    """Pixel-weighted soft histogram of many depth batches, normalised to sum 1.

    Paper: Eq. (13)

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
    """Multi-frame (-1, 0) depth (B, 1, H, W) of every sample, batch by batch, without gradient."""
    from syn2real.evaluation.inference import predict_depth
    from syn2real.precision import autocast
    from syn2real.train.loop import to_device

    loader = torch.utils.data.DataLoader(dataset, batch_size=BATCH, shuffle=False)
    for batch in loader:
        batch = to_device(batch, device, False)
        with torch.no_grad(), autocast(device, precision):
            yield predict_depth(model, batch, "multi").float().cpu()


def condition_histograms(model: Any, table: Any, root: Path, params: dict, device: torch.device
                         ) -> dict[str, torch.Tensor]:
    """The model's predicted-depth distribution (num_bins,) per condition present in `table` (index rows)."""
    from syn2real.data.dataset import DepthDataset

    hists = {}
    for condition in ("day", "night", "rain", "fog"):
        rows = table[table["condition"] == condition].reset_index(drop=True)
        if not rows.empty:
            ds = DepthDataset.from_params(rows, root, params["data"], train=False, seed=0)
            hists[condition] = accumulate_histogram(predicted_depths(model, ds, params["train"].precision, device),
                                                    params["prior"])
    return hists


def prior_tsv(probabilities: torch.Tensor, prior: PriorParams) -> str:
    """`dist_day.tsv`: one row per bin, `bin_center` (m) and `probability`."""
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
