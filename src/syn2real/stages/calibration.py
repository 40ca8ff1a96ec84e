"""`syn2real calibration`: is the embedded world calibrated to the paper's problem? Target, measured, met.

The targets of params.yaml `calibration` against the metrics under `--metrics`, written to `--out` (markdown)
and the CSV beside it; see `syn2real.report.calibration`. In the DAG the `tables` stage writes the same files
as `reports/tables/calibration.{md,csv}` (`syn2real tables --calibration`); this command is the quick check to
run while tuning `world.physics`, without rebuilding every table.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from syn2real.config import load_params, default_params_path
from syn2real.errors import UserError
from syn2real.report.calibration import calibration_rows, measured_text, summary, write_calibration


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="syn2real calibration", description=__doc__.splitlines()[0])
    ap.add_argument("--metrics", required=True, type=Path, help="metrics folder, reports/metrics")
    ap.add_argument("--out", required=True, type=Path,
                    help="markdown table, e.g. reports/tables/calibration.md (the CSV goes next to it)")
    ap.add_argument("--params", default=default_params_path())
    args = ap.parse_args(argv)
    if args.out.suffix == ".csv":
        raise UserError(f"--out {args.out} names the CSV; pass the markdown path (the CSV is written next to it).")
    rows = calibration_rows(load_params(args.params), args.metrics)
    write_calibration(rows, args.out)
    for r in rows:
        print(f"calibration {r.target}: {measured_text(r)} vs {r.bound} -> {r.verdict}")
    print(f"calibration: {summary(rows)} -> {args.out}")
    return 0
