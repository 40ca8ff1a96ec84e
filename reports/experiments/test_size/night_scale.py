"""How much of a run's night error is one global scale: per model and seed, raw vs median-scaled AbsRel and the
mean log depth ratio, from the evaluate stage's per-image tables.

    python night_scale.py --metrics <run>/reports/metrics/nuscenes [--condition night] [--out scale.tsv]

Per image, `log_ratio` = sum over the depth ranges of `log_ratio_sum_*` / sum of `n_*`: the mean over the valid
pixels of log(prediction / ground truth), raw metric scale (> 0: predicted too far). Prints one row per
multi-frame evaluation (model, seed) and, over the adapted runs, the share of
the variance of raw AbsRel across runs that a straight line in the mean log ratio explains (R²; the day model
and the untrained network left out).
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import numpy as np
import pandas as pd

from syn2real.evaluation.aggregate import range_names
BASELINES = ("day", "untrained", "constant")  # not adapted: left out of the R²
NAME = re.compile(r"^nuscenes-(?P<run>[a-z-]+?)-multi(?:-s(?P<seed>\d+))?\.tsv$")


def log_ratio(frame: pd.DataFrame) -> pd.Series:
    """Per image: mean log(prediction / ground truth) over its valid pixels."""
    total = sum(frame[f"log_ratio_sum_{r}"] for r in range_names())
    return total / sum(frame[f"n_{r}"] for r in range_names())


def rows(metrics: Path, condition: str) -> pd.DataFrame:
    out = []
    for path in sorted(metrics.glob("nuscenes-*-multi*.tsv")):
        hit = NAME.match(path.name)
        if not hit:
            continue
        frame = pd.read_csv(path, sep="\t")
        part = frame[frame["condition"] == condition]
        ratio = log_ratio(part)
        out.append({"run": hit["run"], "seed": int(hit["seed"] or 1), "images": len(part),
                    "abs_rel": part["abs_rel"].mean(), "abs_rel_median": part["abs_rel_median"].mean(),
                    "log_ratio": ratio.mean(), "log_ratio_sd": ratio.std()})
    return pd.DataFrame(out).sort_values(["run", "seed"])


def explained(frame: pd.DataFrame) -> float:
    """R² of raw AbsRel on the mean log ratio over the adapted runs."""
    adapted = frame[~frame["run"].isin(BASELINES)]
    x, y = adapted["log_ratio"].to_numpy(), adapted["abs_rel"].to_numpy()
    return float(np.corrcoef(x, y)[0, 1] ** 2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--metrics", type=Path, required=True)
    ap.add_argument("--condition", default="night")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    frame = rows(args.metrics, args.condition)
    print(frame.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    print(f"R² of raw AbsRel on the mean log ratio over the {int((~frame['run'].isin(BASELINES)).sum())} adapted runs: "
          f"{explained(frame):.2f}")
    if args.out:
        frame.to_csv(args.out, sep="\t", index=False, float_format="%.6g")


if __name__ == "__main__":
    main()
