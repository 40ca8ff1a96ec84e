"""Does bf16 autocast keep the day model's accuracy? Train it in fp32 and in bf16 + channels-last, compare.

    python benchmarks/bench_precision.py [--epochs 4] [--dataset nuscenes] [--precisions fp32,bf16]

Uses the default DAG's own data (`data/raw/<ds>`, `data/index/<ds>`: run `dvc repro split@<ds>` first) and
the stage commands a user runs: `syn2real train_day` with params.yaml where only `train_day.epochs` (and
`train_day.freeze_teacher_epoch`, kept at the same fraction of the schedule), `train.precision` and
`train.channels_last` (and the same two keys of `evaluate`) differ, then `syn2real evaluate --frames multi`
on the val split. Same seed, same sample order: the two runs differ only in arithmetic. Writes
reports/benchmarks/precision.tsv (AbsRel / RMSE / delta<1.25 per condition). It is not timed: step times are
benchmarks/bench_train.py's job (medians on a quiet machine).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import REPO, write_tsv  # noqa: E402

CONDITIONS = ("day", "night", "rain")
METRICS = ("abs_rel", "rmse", "a1")


def variant_params(work: Path, precision: str, epochs: int) -> Path:
    """params.yaml with this precision and a shortened day schedule, written into `work`."""
    from ruamel.yaml import YAML

    yaml = YAML()
    params = yaml.load((REPO / "params.yaml").read_text())
    day = params["train_day"]
    day["freeze_teacher_epoch"] = max(1, round(day["freeze_teacher_epoch"] * epochs / day["epochs"]))
    day["epochs"] = epochs
    params["train"]["precision"] = precision
    params["train"]["channels_last"] = precision != "fp32"
    params["evaluate"]["precision"] = precision  # the fp32 row is the all-fp32 pipeline
    params["evaluate"]["channels_last"] = precision != "fp32"
    path = work / f"params-{precision}.yaml"
    with path.open("w") as f:
        yaml.dump(params, f)
    return path


def run(cmd: list[str]) -> None:
    subprocess.run(cmd, check=True, cwd=REPO, env={**os.environ, "SYN2REAL_NO_STAGE_LOG": "1"})


def train_and_evaluate(work: Path, dataset: str, precision: str, epochs: int) -> dict:
    params = variant_params(work, precision, epochs)
    weights, metrics = work / f"day-{precision}", work / f"metrics-{precision}.json"
    run(["syn2real", "train_day", "--dataset", dataset, "--index", f"data/index/{dataset}",
                   "--out", str(weights), "--params", str(params), "--state-dir", str(work / f"state-{precision}"),
                   "--no-progress"])
    run(["syn2real", "evaluate", "--test", dataset, "--split", "val", "--weights", str(weights), "--frames",
         "multi", "--out", str(metrics), "--params", str(params)])
    result = json.loads(metrics.read_text())
    return {"precision": precision, "epochs": epochs,
            **{f"{m}_{c}": round(result[c][m], 4) for c in CONDITIONS for m in METRICS}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--epochs", type=int, default=4)
    ap.add_argument("--dataset", default="nuscenes")
    ap.add_argument("--precisions", default="fp32,bf16")
    args = ap.parse_args(argv)
    if not (REPO / "data" / "index" / args.dataset / "train.csv").is_file():
        raise SystemExit(f"no data/index/{args.dataset}: run `dvc repro split@{args.dataset}` first")
    with tempfile.TemporaryDirectory(prefix="bench-precision-") as tmp:
        rows = [train_and_evaluate(Path(tmp), args.dataset, p, args.epochs) for p in args.precisions.split(",")]
    header = list(rows[0])
    write_tsv("precision", header, [[r[h] for h in header] for r in rows],
              [f"{args.dataset}-like val, multi-frame, metric scale; day model, {args.epochs} epochs, same seed; "
               "bf16 rows use channels-last"])
    for r in rows:
        print(r, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
