"""Summarise the convergence experiment (README.md here): per run, the loss-plateau check with its noise and
the val / test AbsRel per condition, for the committed default run and each folder run.sh wrote.

    python summarize.py --repo <checkout of main> --exp long=<EXP> default-rerun=<EXP> --out <folder>

The committed default run contributes its curves (reports/plots/nuscenes/<run>[-s<seed>].tsv) and test metrics
(reports/metrics/nuscenes/nuscenes-<run>-multi[-s<seed>].json) of every seed; a folder's runs are compared with
the committed run of its own seed (its params.yaml `train.seed`). The committed train.json files are DVC
outputs, not in git, so their plateau values are recomputed from the curves (each row, a mean of the steps since
the previous row, stands for every one of those steps; the long runs' train.json values check the
approximation).

Noise of the plateau check: with per-step loss std sigma (estimated from the differences of consecutive curve
rows over the second half of the run, which cancel the slow trend: var(r_i - r_{i-1}) = sigma^2 (1/k_i +
1/k_{i-1}) for rows of k steps), the difference of two w-step window means has standard error
sigma sqrt(2 / w); relative to the first window's mean it is the noise floor of the check. A plateau value
inside twice its noise says the windows are too short to tell a 2 % plateau from a slope.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from syn2real.train.convergence import relative_change, window_steps

RUNS = ["day", "sa-ld", "sa-feat", "sa-cv", "ra-plain", "ra-cr", "ra-full"]
CONDITIONS = ["day", "night", "rain"]


def spans(curves: pd.DataFrame) -> np.ndarray:
    """Steps each curve row covers (a row is the mean of the steps since the previous row)."""
    return np.diff(np.concatenate([[0], curves["step"].to_numpy()]))


def per_step(curves: pd.DataFrame, column: str = "loss") -> np.ndarray:
    """`column` at every step, each curve row's value standing for the steps it covers."""
    return np.repeat(curves[column].to_numpy(), spans(curves))


def plateau(losses: np.ndarray, window: float) -> tuple[float, float, int]:
    """(relative change of the two last window means, first window mean, window steps): the loop's check
    (`syn2real.train.convergence.loss_plateau`) with the first window's mean, which the noise floor needs."""
    n, w = len(losses), window_steps(len(losses), window)
    prev, last = losses[n - 2 * w:n - w].mean(), losses[n - w:].mean()
    return relative_change(prev, last), prev, w


def step_sigma(curves: pd.DataFrame) -> float:
    """Per-step loss std from consecutive curve-row differences over the second half of the run."""
    k = spans(curves).astype(float)
    r = curves["loss"].to_numpy()
    late = np.arange(1, len(r))[len(r) // 2:]
    return float(np.sqrt(np.mean((r[late] - r[late - 1]) ** 2 / (1 / k[late] + 1 / k[late - 1]))))


def prefix_difference(curves: pd.DataFrame, default: pd.DataFrame) -> float:
    """Largest |loss difference| of the rows the longer run shares with the default run (same steps)."""
    both = curves.merge(default, on="step", suffixes=("", "_default"))
    both = both[both["step"] <= default["step"].iloc[-1]]
    return float((both["loss"] - both["loss_default"]).abs().max())


def epoch_means(curves: pd.DataFrame) -> dict[str, float]:
    """Mean total loss per epoch (each curve row weighted by the steps it covers)."""
    losses, epochs = per_step(curves), per_step(curves, "epoch")
    return {f"epoch {e}": float(losses[epochs == e].mean()) for e in np.unique(epochs)}


def depth_ranges(per_image_tsv: Path, condition: str) -> dict[str, float]:
    """Pixel-pooled AbsRel and mean log(pred / gt) per GT depth range (m) of one condition's test images."""
    table = pd.read_csv(per_image_tsv, sep="\t")
    table = table[table["condition"] == condition]
    out = {}
    for col in [c for c in table.columns if c.startswith("n_")]:
        span = col[2:]
        n = table[col].sum()
        out[f"AbsRel {span} m"] = table[f"abs_rel_sum_{span}"].sum() / n if n else math.nan
        out[f"log bias {span} m"] = table[f"log_ratio_sum_{span}"].sum() / n if n else math.nan
    return out


def abs_rel(metrics_json: Path) -> dict[str, float]:
    """AbsRel per condition of one evaluate output (raw metric scale)."""
    data = json.loads(metrics_json.read_text())
    return {c: data[c]["abs_rel"] for c in CONDITIONS if c in data}


def window_of(params: dict, run: str) -> float:
    stage = "train_day" if run == "day" else "train_sa" if run.startswith("sa-") else "train_ra"
    return params[stage]["convergence"]["window"]


def row(schedule: str, run: str, curves: pd.DataFrame, window: float, train_json: Path | None,
        test: Path, val: Path | None) -> dict:
    change, prev, w = plateau(per_step(curves), window)
    out = {"schedule": schedule, "run": run, "steps": int(curves["step"].iloc[-1]),
           "plateau_from_curves": change, "plateau_noise_se": step_sigma(curves) * math.sqrt(2 / w) / prev}
    if train_json is not None and train_json.exists():
        block = json.loads(train_json.read_text()).get("convergence", {})
        checks = {c["name"]: c for c in block.get("checks", [])}
        out.update({"plateau": checks.get("loss_plateau", {}).get("value"), "converged": block.get("converged")})
    for split, path in (("test", test), ("val", val)):
        if path is not None and path.exists():
            out.update({f"{split}_{c}": v for c, v in abs_rel(path).items()})
    return out


def committed_seeds(params: dict, plots: Path) -> list[tuple[int, str]]:
    """(seed, file tag) of the committed default run: train.seed plain-named, then each ``-s<seed>`` replicate."""
    tags = sorted({p.stem.rsplit("-s", 1)[1] for p in plots.glob("*-s*.tsv")}, key=int)
    return [(params["train"]["seed"], "")] + [(int(t), f"-s{t}") for t in tags]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repo", type=Path, required=True, help="checkout of main (the committed default run)")
    parser.add_argument("--exp", nargs="+", required=True, help="NAME=FOLDER of run.sh outputs")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    params = yaml.safe_load((args.repo / "params.yaml").read_text())
    plots, committed = args.repo / "reports" / "plots" / "nuscenes", args.repo / "reports" / "metrics" / "nuscenes"
    rows, epoch_rows = [], []
    for seed, tag in committed_seeds(params, plots):
        for run in RUNS:
            if (curves := plots / f"{run}{tag}.tsv").exists():
                rows.append({"seed": seed, **row("committed", run, pd.read_csv(curves, sep="\t"), window_of(params, run),
                                                 None, committed / f"nuscenes-{run}-multi{tag}.json", None)})
    exps = [(name, Path(folder)) for name, folder in (item.split("=", 1) for item in args.exp)]
    exp_params = {exp: yaml.safe_load((exp / "params.yaml").read_text()) for _, exp in exps}
    for name, exp in exps:
        seed = exp_params[exp]["train"]["seed"]
        tag = "" if seed == params["train"]["seed"] else f"-s{seed}"  # the committed run of the same seed
        for run in RUNS:
            model = exp / "models" / "nuscenes" / run
            if run != "day" and (model / "train.json").exists():
                curves = pd.read_csv(model / "curves.tsv", sep="\t")
                rows.append({"seed": seed, **row(name, run, curves, window_of(exp_params[exp], run), model / "train.json",
                                                 exp / "metrics" / "nuscenes" / f"nuscenes-{run}-multi.json",
                                                 exp / "val" / f"nuscenes-{run}-multi.json")})
                if (plots / f"{run}{tag}.tsv").exists():  # a seed the committed run has
                    default = pd.read_csv(plots / f"{run}{tag}.tsv", sep="\t")
                    rows[-1]["prefix_vs_default"] = prefix_difference(curves, default)
                epoch_rows.append({"schedule": name, "seed": seed, "run": run, **epoch_means(curves)})
    frame = pd.DataFrame(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    frame.to_csv(args.out / "runs.tsv", sep="\t", index=False, float_format="%.6g")
    print(frame.to_markdown(index=False, floatfmt=".4f"))
    tsvs = [(name, exp_params[exp]["train"]["seed"], run, exp / "metrics" / "nuscenes" / f"nuscenes-{run}-multi.tsv")
            for name, exp in exps for run in RUNS]
    ranges = pd.DataFrame([{"schedule": name, "seed": seed, "run": run, **depth_ranges(tsv, "night")}
                           for name, seed, run, tsv in tsvs if tsv.exists()])
    ranges.to_csv(args.out / "night_depth_ranges.tsv", sep="\t", index=False, float_format="%.6g")
    print(ranges.to_markdown(index=False, floatfmt=".4f"))
    epochs = pd.DataFrame(epoch_rows)
    epochs.to_csv(args.out / "epoch_loss.tsv", sep="\t", index=False, float_format="%.6g")
    print(epochs.to_markdown(index=False, floatfmt=".4f"))


if __name__ == "__main__":
    main()
