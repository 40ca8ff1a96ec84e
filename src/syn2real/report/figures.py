"""The qualitative grid of paper Fig. 4: input, ground truth, day model, sa-ld, ours, one row per condition.

Built from the ``<metrics>.samples.npz`` files the evaluate stage writes beside each metrics JSON (the same
val images, in the same order, for every model), so the figure needs no model or dataset of its own.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from syn2real.errors import DataError
from syn2real.io import atomic_path

# (column title, run) for the model columns; the files are <model_ds>-<run>-<frames>.samples.npz.
FIGURE_RUNS: tuple[tuple[str, str], ...] = (("Day model", "day"), ("Manydepth + md4all (sa-ld)", "sa-ld"),
                                            ("Ours (ra-full)", "ra-full"))


def colorize_depth(depth: np.ndarray, vmax: float | None = None, cmap: str = "magma") -> np.ndarray:
    """Colour a depth map through its inverse (near = bright), as monodepth2's figures.

    The bytes of `matplotlib`'s float RGBA rounded to uint8, computed through a uint8 table of the colour
    map and in place, so a 64-Mpixel map (`predict` on an 8000x8000 photo) costs ~1 GB, not ~5 GB.

    Args:
        depth: (H, W) metres; <= 0 means invalid (drawn black).
        vmax: disparity value mapped to the top of the colour map (default: 95th percentile).
        cmap: matplotlib colour map name.

    Returns:
        (H, W, 3) uint8 RGB.
    """
    from matplotlib import colormaps

    colours = colormaps[cmap]
    valid = depth > 0
    disp = np.maximum(depth, 1e-6)
    np.divide(1.0, disp, out=disp)
    disp[~valid] = 0.0
    if vmax is None:
        vmax = float(np.percentile(disp[valid], 95, overwrite_input=True)) if valid.any() else 1.0
    disp /= max(vmax, 1e-12)
    np.clip(disp, 0, 1, out=disp)
    # the colour map's own float-to-entry rule: x * N truncated, 1.0 falling in the last entry
    disp *= colours.N
    disp[disp == colours.N] = colours.N - 1
    bad = np.isnan(disp)
    table = (colours(np.arange(colours.N))[:, :3] * 255).round().astype(np.uint8)
    rgb = table[disp.astype(np.uint16 if colours.N <= 2**16 else np.intp)]
    rgb[bad] = (np.asarray(colours.get_bad()[:3]) * 255).round().astype(np.uint8)
    rgb[~valid] = 0
    return rgb


def dilate_sparse(depth: np.ndarray, radius: int = 1) -> np.ndarray:
    """Grow sparse LiDAR-like GT points so they are visible in a small figure (nearest valid wins)."""
    out = depth.copy()
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            shifted = np.roll(np.roll(depth, dy, axis=0), dx, axis=1)
            out = np.where((out <= 0) & (shifted > 0), shifted, out)
    return out


def load_samples(path: Path) -> dict[str, np.ndarray]:
    if not path.is_file():
        raise DataError(f"samples file '{path}' does not exist; run `syn2real evaluate` for that model first "
                        f"(it writes <out>.samples.npz beside the metrics JSON).")
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def pick_per_condition(samples: dict[str, np.ndarray], conditions: Sequence[str]) -> list[int]:
    """Position of the first kept sample of each condition present."""
    conds = samples["condition"].tolist()
    return [conds.index(c) for c in conditions if c in conds]


def qualitative_figure(sample_files: Sequence[Path], titles: Sequence[str], out: Path,
                       conditions: Sequence[str] = ("day", "night", "rain")) -> None:
    """Write the grid: rows = conditions, columns = input, GT, then one prediction per sample file.

    All sample files must hold the same dataset indices (evaluate picks them deterministically).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = [load_samples(Path(p)) for p in sample_files]
    picks = pick_per_condition(runs[0], conditions)
    if not picks:
        raise DataError(f"'{sample_files[0]}' holds no sample of conditions {list(conditions)}.")
    cols = ["Input", "Ground truth", *titles]
    fig, axes = plt.subplots(len(picks), len(cols), figsize=(2.6 * len(cols), 1.1 * len(picks) + 0.4),
                             squeeze=False)
    for r, pos in enumerate(picks):
        index, gt = runs[0]["index"][pos], runs[0]["gt"][pos]
        # one colour scale per row, from the GT, so a prediction that is too near or too far looks it
        vmax = float(np.percentile(1.0 / gt[gt > 0], 95)) if (gt > 0).any() else None
        panels = [runs[0]["image"][pos], colorize_depth(dilate_sparse(gt), vmax)]
        for run, path in zip(runs, sample_files):
            hit = np.flatnonzero(run["index"] == index)
            if not len(hit):
                raise DataError(f"'{path}' lacks sample index {index}; rerun its evaluate stage.")
            panels.append(colorize_depth(run["pred"][hit[0]], vmax))
        for c, panel in enumerate(panels):
            axes[r, c].imshow(panel)
            axes[r, c].set_xticks([]), axes[r, c].set_yticks([])
            if r == 0:
                axes[r, c].set_title(cols[c], fontsize=8)
        axes[r, 0].set_ylabel(str(runs[0]["condition"][pos]), fontsize=8)
    fig.tight_layout()
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
