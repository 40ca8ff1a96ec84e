"""`syn2real world_figure`: one grid of every embedded preset x condition (image above its depth).

Uses the paired oracle (`oracle.csv`) that `generate` writes, so each row shows one frame of a preset under
all four conditions with the shared ground-truth depth.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import cv2
import numpy as np

from syn2real.report.placeholder import draw_placeholder
from syn2real.config import CONDITIONS, load_params, default_params_path
from syn2real.errors import DataError
from syn2real.io import atomic_path


def _read_rgb(path: Path) -> np.ndarray:
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise DataError(f"image '{path}' is missing or corrupt; rerun `dvc repro generate`.")
    return img[..., ::-1]


def _read_depth(path: Path) -> np.ndarray:
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None or img.dtype != np.uint16:
        raise DataError(f"depth '{path}' is missing or not a 16-bit PNG; rerun `dvc repro generate`.")
    return img.astype(np.float32) / 256.0


def oracle_sample(folder: Path, pick: int) -> dict[str, tuple[np.ndarray, np.ndarray]] | None:
    """{condition: (rgb, depth)} of the `pick`-th oracle frame of one preset folder, or None if it has none."""
    table = folder / "oracle.csv"
    if not table.is_file():
        return None
    with open(table, newline="") as fh:
        rows = list(csv.DictReader(fh))
    frames = list(dict.fromkeys((r["scene"], r["frame"]) for r in rows))
    if not frames:
        return None
    key = frames[pick % len(frames)]
    out = {}
    for r in rows:
        if (r["scene"], r["frame"]) == key:
            out[r["condition"]] = (_read_rgb(folder / r["image"]), _read_depth(folder / r["depth"]))
    return out


def draw(samples: dict[str, dict], out: Path) -> None:
    """Grid: one row pair (image, depth) per preset, one column per condition."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(samples)
    fig, axes = plt.subplots(2 * len(names), len(CONDITIONS), figsize=(4.2 * len(CONDITIONS), 2.9 * len(names)),
                             squeeze=False)
    for r, name in enumerate(names):
        for c, cond in enumerate(CONDITIONS):
            ax_img, ax_dep = axes[2 * r, c], axes[2 * r + 1, c]
            rgb, depth = samples[name].get(cond, (None, None))
            if rgb is not None:
                ax_img.imshow(rgb)
                inv = np.where(depth > 0, 1.0 / np.maximum(depth, 1e-3), 0)
                ax_dep.imshow(inv, cmap="magma", vmin=0, vmax=np.percentile(inv[inv > 0], 95) if (inv > 0).any() else 1)
            ax_img.set_title(f"{name} / {cond}", fontsize=9)
            for ax in (ax_img, ax_dep):
                ax.set_xticks([])
                ax.set_yticks([])
        axes[2 * r + 1, 0].set_ylabel("1 / depth", fontsize=8)
    fig.tight_layout(pad=0.3)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=110, format="png", metadata={"Software": None})
    plt.close(fig)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="syn2real world_figure", description=__doc__.splitlines()[0])
    parser.add_argument("--raw", required=True, type=Path, help="folder holding data/raw/<dataset>/")
    parser.add_argument("--out", required=True, type=Path, help="output PNG")
    parser.add_argument("--pick", type=int, default=0, help="which oracle frame of each preset to show")
    parser.add_argument("--params", default=default_params_path())
    args = parser.parse_args(argv)
    params = load_params(args.params)
    world = params["world"]
    if params["data"].source == "real":  # the DAG keeps its shape on real data; there is no world to show
        draw_placeholder(args.out, "data.source is real: the embedded world is not used")
        print(f"world_figure: data.source is real; placeholder -> {args.out}")
        return 0
    samples = {}
    for name in world.presets:
        sample = oracle_sample(args.raw / name, args.pick)
        if sample:
            samples[name] = sample
    if not samples:
        raise DataError(f"no oracle frames under '{args.raw}/<dataset>/oracle.csv'; run `syn2real generate` "
                        f"(data.source: procedural) first.")
    draw(samples, args.out)
    print(f"world_figure: {len(samples)} presets x {len(CONDITIONS)} conditions -> {args.out}")
    return 0
