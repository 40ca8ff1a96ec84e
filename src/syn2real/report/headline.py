"""The headline metrics DVC compares across experiments (`dvc exp show`, `dvc metrics diff`): test AbsRel, RMSE
and delta1 per condition for the rows of Tables 1 and 4, from the full per-evaluation JSONs."""

from __future__ import annotations

import json
from pathlib import Path

from syn2real.report.specs import TABLES
from syn2real.report.tables import metrics_file

HEADLINE_TABLES = ("table1", "table4")
METRICS = ("abs_rel", "rmse", "a1")


def headline(metrics_dir: Path) -> dict[str, dict[str, dict[str, float]]]:
    """``{"<table>/<run>-<frames>": {condition: {abs_rel, rmse, a1}}}`` for every row evaluated so far (raw
    metric scale, 4 significant digits: enough to rank runs, short enough for one screen)."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    for spec in (s for s in TABLES if s.name in HEADLINE_TABLES):
        for row in spec.rows:
            path = metrics_file(metrics_dir, spec.test, row, None)
            if not path.is_file():
                continue
            values = json.loads(path.read_text())
            out[f"{spec.name}/{row.run}-{row.frames}"] = {
                cond: {m: float(f"{values[cond][m]:.4g}") for m in METRICS}
                for cond in spec.conditions if cond in values}
    return out
