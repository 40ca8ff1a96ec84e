"""Paper Fig. 3c-d: the day and SA models' predicted-depth distributions on real day / night / rain images."""

from __future__ import annotations

from pathlib import Path

import torch

from syn2real.config import PriorParams
from syn2real.io import atomic_path
from syn2real.losses.histogram import bin_centers


def draw_depth_distributions(hists: dict[str, dict[str, torch.Tensor]], prior: PriorParams, path: Path,
                             dataset: str) -> None:
    """One panel per model, one curve per condition: probability (num_bins,) against the bin centre (m)."""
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
