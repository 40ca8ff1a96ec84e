"""Tables and curves of the schedule experiment (README.md here) from the runs' metrics and loss curves.

    python reports/experiments/schedule/summarize.py --runs .cache/experiments/schedule --out reports/experiments/schedule

`--runs` (optional) copies the experiment's metrics JSON and curves into `<out>/runs/` first, so the committed
folder alone regenerates `table.md`, `table.tsv` and `curves.png`. The default schedule's numbers come from the
committed default run (`reports/metrics/nuscenes/`, train.seed 1) and the three-seed snapshot (`reports/seeds/`).
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

REPO = Path(__file__).resolve().parents[3]
SEEDS = (1, 2, 3)
FC = "SA 6 / RA 3, RA with frozen BN + code denominator"
# (schedule label, run, file stem in runs/ or None for the default run)
ROWS = [
    ("SA 2 / RA 1 (default)", "sa-ld", None), ("SA 2 / RA 1 (default)", "sa-cv", None),
    ("SA 2 / RA 1 (default)", "ra-plain", None), ("SA 2 / RA 1 (default)", "ra-full", None),
    ("SA 2 / RA 3", "ra-full", "ra3-ra-full"),
    ("SA 6 / RA 3", "sa-ld", "sa6-sa-ld"), ("SA 6 / RA 3", "sa-cv", "sa6-sa-cv"),
    ("SA 6 / RA 3", "ra-plain", "sa6ra3-ra-plain"), ("SA 6 / RA 3", "ra-full", "sa6ra3-ra-full"),
    (FC, "ra-full", "sa6ra3fc-ra-full"),
]
# schedules that trained no SA run of their own, and the schedule whose SA models they start from
SA_FROM = {"SA 2 / RA 3": "SA 2 / RA 1 (default)", FC: "SA 6 / RA 3"}


def metrics_path(runs: Path, run: str, stem: str | None, seed: int) -> Path:
    sfx = "" if seed == 1 else f"-s{seed}"
    if stem is not None:
        return runs / f"{stem}{sfx}.json"
    if seed == 1:
        return REPO / f"reports/metrics/nuscenes/nuscenes-{run}-multi.json"
    return REPO / f"reports/seeds/metrics/nuscenes-{run}-multi-s{seed}.json"


def long_table(runs: Path) -> pd.DataFrame:
    """One row per (schedule, run, seed, condition) with AbsRel and RMSE."""
    rows = []
    for schedule, run, stem in ROWS:
        for seed in SEEDS:
            metrics = json.loads(metrics_path(runs, run, stem, seed).read_text())
            for cond in ("day", "night", "rain"):
                rows.append({"schedule": schedule, "run": run, "seed": seed, "condition": cond,
                             "abs_rel": metrics[cond]["abs_rel"], "rmse": metrics[cond]["rmse"]})
    return pd.DataFrame(rows)


def mean_std(values) -> str:
    values = list(values)
    return f"{statistics.mean(values):.4f} ± {statistics.stdev(values):.4f}"


def summary_markdown(df: pd.DataFrame) -> str:
    """Per-seed night / rain AbsRel, the three-seed means, and paired per-seed differences."""
    lines = ["| schedule | run | seed 1 night / rain | seed 2 | seed 3 | night AbsRel | rain AbsRel | night RMSE | "
             "rain RMSE | day AbsRel |", "|---|---|---|---|---|---|---|---|---|---|"]
    for (schedule, run), g in df.groupby(["schedule", "run"], sort=False):
        cell = {c: g[g.condition == c].sort_values("seed") for c in ("day", "night", "rain")}
        seeds = [f"{n:.4f} / {r:.4f}" for n, r in zip(cell["night"].abs_rel, cell["rain"].abs_rel)]
        lines.append(f"| {schedule} | {run} | " + " | ".join(seeds) + f" | {mean_std(cell['night'].abs_rel)} | "
                     f"{mean_std(cell['rain'].abs_rel)} | {cell['night'].rmse.mean():.2f} | "
                     f"{cell['rain'].rmse.mean():.2f} | {cell['day'].abs_rel.mean():.4f} |")
    lines += ["", "Paired per-seed differences of AbsRel (mean ± sample std over the three seeds; < 0: the first "
              "run is better; every seed: the same sign on all three):", "",
              "| schedule | comparison | night | rain |", "|---|---|---|---|"]
    for schedule, g in df.groupby("schedule", sort=False):
        runs = set(g.run)
        for a, b in (("sa-cv", "sa-ld"), ("ra-full", "sa-cv"), ("ra-full", "ra-plain")):
            b_rows = df[df.schedule == SA_FROM[schedule]] if b.startswith("sa-") and b not in runs else g
            if a not in runs or b not in set(b_rows.run):
                continue
            diff = {c: (g[(g.run == a) & (g.condition == c)].set_index("seed").abs_rel
                        - b_rows[(b_rows.run == b) & (b_rows.condition == c)].set_index("seed").abs_rel)
                    for c in ("night", "rain")}
            cells = [mean_std(d) + (" (every seed)" if (d < 0).all() or (d > 0).all() else "") for d in diff.values()]
            lines.append(f"| {schedule} | {a} − {b} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot_curves(runs: Path, out: Path) -> None:
    """Seed-1 training losses of the longer runs; the dotted line is where the default schedule stops.

    With the same seed the first steps of the longer run are the default run's steps (checked: identical rows),
    so one line per term shows both.
    """
    default_sa = pd.read_csv(REPO / "reports/plots/nuscenes/sa-cv.tsv", sep="\t")
    default_ra = pd.read_csv(REPO / "reports/plots/nuscenes/ra-full.tsv", sep="\t")
    long_sa = pd.read_csv(runs / "sa6-sa-cv.curve.tsv", sep="\t")
    long_ra = pd.read_csv(runs / "ra3-ra-full.curve.tsv", sep="\t")
    fig, (sa_ax, ra_ax) = plt.subplots(1, 2, figsize=(10, 3.6))
    for term, label in (("loss", "L_syn (total)"), ("cv", "L_cv"), ("depth", "L_d")):
        sa_ax.plot(long_sa.step, long_sa[term], marker=".", label=label)
    for term, label in (("loss", "L_real (total)"), ("cv", "L_cv"), ("cd", "L_cd")):
        ra_ax.plot(long_ra.step, long_ra[term], marker=".", label=label)
    for ax, default, name in ((sa_ax, default_sa, "SA"), (ra_ax, default_ra, "RA")):
        ax.axvline(default.step.max(), color="grey", linestyle=":", label=f"default {name} schedule ends")
        ax.set(xlabel="step (batch 8; one row per 10 steps and at each epoch end)", ylabel="training loss")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    sa_ax.set_title("sa-cv, 6 epochs (nuScenes-like, seed 1)", fontsize=10)
    ra_ax.set_title("ra-full, 3 epochs from the default sa-cv (seed 1)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "curves.png", dpi=120)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, help="experiment output folder to copy metrics and curves from")
    parser.add_argument("--out", type=Path, default=Path(__file__).parent)
    args = parser.parse_args(argv)
    kept = args.out / "runs"
    if args.runs is not None:
        kept.mkdir(parents=True, exist_ok=True)
        for path in sorted(args.runs.glob("*.json")) + sorted(args.runs.glob("*.curve.tsv")):
            shutil.copy2(path, kept / path.name)
    df = long_table(kept)
    df.to_csv(args.out / "table.tsv", sep="\t", index=False, float_format="%.5f")
    (args.out / "table.md").write_text(summary_markdown(df))
    plot_curves(kept, args.out)
    print((args.out / "table.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
