"""The training curves as TensorBoard event files, beside the TSVs that `dvc plots` reads.

Every training stage of the DAG (which passes `--plots`) writes `logs/tensorboard/<ds>/<run>/` under the
working directory, the repository root for DVC and Snakemake: one scalar per curves.tsv column (each loss term,
the total `loss`, `lr`) at its `step`, and `val/<metric>` from val.tsv where the stage measures one. Event
files carry wall-clock stamps, so they live under the git- and DVC-ignored `logs/` and never in the weights
folder, whose bytes a rerun must reproduce. A rerun replaces its run's folder, so TensorBoard shows one curve
per run. View: `tensorboard --logdir logs/tensorboard`.
"""

from __future__ import annotations

import math
from pathlib import Path

from syn2real.io import atomic_path

LOGDIR = Path("logs") / "tensorboard"
NOT_CURVES = frozenset({"step", "epoch"})


def read_tsv(path: Path) -> list[dict[str, float]]:
    """Rows of a curves/val TSV as floats (empty cells and 'nan' are NaN)."""
    lines = path.read_text().splitlines()
    if not lines:
        return []
    header = lines[0].split("\t")
    return [{c: float(v) if v else math.nan for c, v in zip(header, line.split("\t"))} for line in lines[1:]]


def scalars(curves: list[dict[str, float]], val: list[dict[str, float]]) -> list[tuple[str, int, float]]:
    """(tag, step, value) of every finite curve cell; val rows become `val/<metric>`."""
    out = [(tag, int(row["step"]), v) for row in curves for tag, v in row.items()
           if tag not in NOT_CURVES and math.isfinite(v)]
    out += [(f"val/{tag}", int(row["step"]), v) for row in val for tag, v in row.items()
            if tag not in NOT_CURVES and math.isfinite(v)]
    return out


def run_logdir(weights: Path, root: Path = LOGDIR) -> Path:
    """`logs/tensorboard/<ds>/<run>` for the weights folder `models/<ds>/<run>`."""
    return root / weights.parent.name / weights.name


def write_events(weights: Path, logdir: Path) -> int:
    """Write the event file of `weights`' curves.tsv (and val.tsv) into `logdir`, replacing it; returns the
    number of scalars written."""
    from torch.utils.tensorboard import SummaryWriter

    curves = read_tsv(weights / "curves.tsv")
    val = read_tsv(weights / "val.tsv") if (weights / "val.tsv").is_file() else []
    points = scalars(curves, val)
    with atomic_path(logdir, directory=True) as tmp:
        writer = SummaryWriter(log_dir=str(tmp))
        for tag, step, value in points:
            writer.add_scalar(tag, value, global_step=step)
        writer.close()
    return len(points)
