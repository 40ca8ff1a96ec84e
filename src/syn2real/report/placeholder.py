"""A PNG that only says why a figure is empty (a declared DVC / Snakemake output must exist)."""

from __future__ import annotations

from pathlib import Path

from syn2real.io import atomic_path


def draw_placeholder(out: Path, text: str) -> None:
    """A small PNG holding only `text` (the DVC/Snakemake output must exist)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(4, 1))
    fig.text(0.5, 0.5, text, ha="center", va="center", fontsize=8)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=110, format="png", metadata={"Software": None})
    plt.close(fig)
