"""`syn2real tables`: the paper's Tables 1-4 and S1 from our metrics, with the published numbers beside them.

Reads ``<metrics>/<test>/<model_ds>-<run>-<frames>[-s<seed>].json`` (missing files give "not run" rows), the
per-image ``.tsv`` beside them for ``significance.md`` (is each claimed difference more than image noise?) and
``claims.md`` (a verdict for every claim, over seeds x images), with ``--models`` each run's
``<models>/<model_ds>/<run>[-s<seed>]/train.json`` (did it converge? without it: "unknown") and, with
``--figures``, the ``nuscenes-{day,sa-ld,ra-full}-multi.samples.npz`` files of the nuScenes-like val set for the
qualitative figure.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from syn2real.config import load_params, default_params_path, replicate_seeds
from syn2real.io import atomic_path, write_json
from syn2real.errors import DataError
from syn2real.evaluation.aggregate import condition_groups
from syn2real.report import calibration, claims, ranges
from syn2real.report.headline import headline
from syn2real.report.figures import FIGURE_RUNS, qualitative_figure
from syn2real.report.significance import render, significance_frame
from syn2real.report.specs import TABLES
from syn2real.report.tables import build_table


def parse_args(argv: list[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="syn2real tables", description=__doc__)
    ap.add_argument("--metrics", required=True, help="metrics folder (reports/metrics)")
    ap.add_argument("--out", required=True, help="tables folder (reports/tables)")
    ap.add_argument("--models", default=None,
                    help="models folder (models); each run's train.json says whether it converged")
    ap.add_argument("--figures", default=None, help="figures folder; writes qualitative.png there")
    ap.add_argument("--figure-test", default="nuscenes", help="test set of the qualitative figure")
    ap.add_argument("--figure-frames", default="multi", choices=("single", "multi", "mono"))
    ap.add_argument("--calibration", action="store_true",
                    help="also write calibration.md / .csv into --out: the world's calibration targets (params "
                         "`calibration`) against the metrics (syn2real.report.calibration)")
    ap.add_argument("--headline", default=None,
                    help="also write this JSON: test AbsRel / RMSE / delta1 per condition of the Table 1 and 4 "
                         "rows (the DVC metrics that `dvc exp show` and `dvc metrics diff` print)")
    ap.add_argument("--params", default=default_params_path())
    return ap.parse_args(argv)


def condition_groups_for(source: str):
    """Per-image condition label -> groups: md4all's rule on real labels, '-' parts on the embedded world."""
    if source == "real":
        from syn2real.data.sources.real_common import eval_groups

        return eval_groups
    return condition_groups


def write_tables(metrics_dir: Path, out_dir: Path, replicate_seeds: tuple[int, ...], source: str,
                 resamples: int, models_dir: Path | None = None, train_seed: int = 0,
                 unit: str = "scene", interval: str = "t") -> list[Path]:
    """Every table as .md, .tex and .csv plus the paired-bootstrap comparisons (significance.md / .csv), the
    verdict for every claim (claims.md / .csv) and the error by depth range (depth_ranges.md / .csv), as one
    atomic folder (it replaces `out_dir`); returns the paths. `models_dir` holds the runs' train.json (None:
    convergence unknown); `train_seed` (params train.seed) names the plain-named runs' seed; `unit` (params
    tables.bootstrap_unit) is what the bootstraps resample, ``scene`` or ``image``; `interval` (params
    tables.seed_interval) is the claims' interval at two seeds or more, ``t`` or ``bootstrap``."""
    files = {f"{spec.name}.{ext}": text for spec in TABLES
             for ext, text in build_table(spec, metrics_dir, replicate_seeds, source, models_dir).items()}
    groups = condition_groups_for(source)
    frame = significance_frame(metrics_dir, groups, resamples, unit)
    files.update({f"significance.{ext}": text for ext, text in render(frame, resamples, unit).items()})
    verdicts = claims.claims_frame(metrics_dir, groups, replicate_seeds, resamples, models_dir, train_seed, unit,
                                   interval=interval)
    files.update({f"claims.{ext}": text for ext, text in claims.render(verdicts, resamples, unit, interval).items()})
    by_range = ranges.render(ranges.range_frame(metrics_dir, groups))
    files.update({f"depth_ranges.{ext}": text for ext, text in by_range.items()})
    with atomic_path(out_dir, directory=True) as tmp:
        for name, text in files.items():
            (tmp / name).write_text(text)
    return [out_dir / name for name in files]


def figure_inputs(metrics_dir: Path, test: str, frames: str) -> list[Path]:
    """The samples files of the figure's model columns (the plain-named runs of train.seed)."""
    return [metrics_dir / test / f"{test}-{run}-{frames}.samples.npz" for _, run in FIGURE_RUNS]


def main(argv: list[str]) -> int:
    args = parse_args(argv)
    params = load_params(args.params)
    metrics_dir, out_dir = Path(args.metrics), Path(args.out)
    models_dir = Path(args.models) if args.models else None
    for path in write_tables(metrics_dir, out_dir, replicate_seeds(params["dag"]), params["data"].source,
                             params["tables"].bootstrap_resamples, models_dir, params["train"].seed,
                             params["tables"].bootstrap_unit, params["tables"].seed_interval):
        print(f"wrote {path}")
    if args.calibration:
        rows = calibration.calibration_rows(params, metrics_dir)
        for path in calibration.write_calibration(rows, out_dir / "calibration.md"):
            print(f"wrote {path} ({calibration.summary(rows)})")
    if args.headline:
        write_json(Path(args.headline), headline(metrics_dir))
        print(f"wrote {args.headline}")
    if args.figures:
        out = Path(args.figures) / "qualitative.png"
        files = figure_inputs(metrics_dir, args.figure_test, args.figure_frames)
        present = [(f, title) for f, (title, _) in zip(files, FIGURE_RUNS) if f.is_file()]
        for f in sorted(set(files) - {f for f, _ in present}):
            print(f"qualitative figure: {f} not run (not in dag.evals); column left out")
        if not present:
            raise DataError(f"no samples for the qualitative figure: none of {[str(f) for f in files]} exists; "
                            f"add the nuscenes multi-frame evaluations of day / sa-ld / ra-full to dag.evals.")
        qualitative_figure([f for f, _ in present], [t for _, t in present], out)
        print(f"wrote {out}")
    return 0
