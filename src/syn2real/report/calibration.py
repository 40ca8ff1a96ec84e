"""The embedded world's calibration targets (params.yaml `calibration`): paper, measured, bound, met.

The embedded world stands in for real data by reproducing the paper's problem: its conditions are tuned until
the *baseline's* troubles match what the paper measured on real data, i.e. the converged day model's adverse /
day error ratios (Table 1 and 2, Manydepth rows) and the SA model's synthetic-vs-real gap (Fig. 2a). Each
target becomes one `Row`, judged from the evaluate stage's metrics JSONs and the `figures` stage's gap JSON;
a measurement that does not exist (yet) reads "not measured", so a partial run still gives a table. Written
by `syn2real tables --calibration` (the DAG) and `syn2real calibration` (a quick check while tuning
`world.physics`).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
from pathlib import Path
from typing import Any, Mapping

from syn2real.config import EvalSpec, GapTarget, RatioTarget
from syn2real.errors import DataError
from syn2real.io import atomic_files

NOT_MEASURED = "not measured"
COLUMNS = ("target", "quantity", "unit", "paper", "measured", "bound", "met", "split", "images", "source", "note")


@dataclasses.dataclass(frozen=True)
class Row:
    """One calibration target as judged; `measured` and `met` are None when it was not measured."""

    target: str
    quantity: str
    unit: str                    # "" for ratios, "%" for gaps
    paper: str
    measured: float | None
    bound: str
    met: bool | None
    split: str
    images: str
    source: str
    note: str

    @property
    def verdict(self) -> str:
        return NOT_MEASURED if self.met is None else ("yes" if self.met else "no")


def metrics_path(metrics_dir: Path, ev: EvalSpec) -> Path:
    """The evaluate stage's JSON: ``<metrics>/<test>/<models>-<run>-<frames><tag>.json``."""
    return Path(metrics_dir) / ev.test / f"{ev.models}-{ev.run}-{ev.frames}{ev.tag}.json"


def read_json(path: Path) -> dict | None:
    """The JSON object at `path`, None when the file does not exist; a corrupt file is an error."""
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise DataError(f"'{path}' is not readable JSON ({err}); rerun the stage that writes it.") from err
    if not isinstance(data, dict):
        raise DataError(f"'{path}' must hold a JSON object; rerun the stage that writes it.")
    return data


def _fmt(value: float | None, digits: int = 2, sign: bool = False) -> str:
    """A measured number rounded for the table, n/a when None."""
    if value is None:
        return "n/a"
    return f"{value:+.{digits}f}" if sign else f"{value:.{digits}f}"


def _given(value: float | None, sign: str = "") -> str:
    """A params value as written (2.0 stays 2.0), n/a when null."""
    return "n/a" if value is None else f"{value:{sign}}"


def ratio_bound(t: RatioTarget) -> str:
    """The bound as the params state it: 'target ± tolerance' or '≥ at_least'."""
    return f"{t.target} ± {t.tolerance}" if t.target is not None else f"≥ {t.at_least}"


def ratio_met(t: RatioTarget, ratio: float) -> bool:
    """Within target ± tolerance (a hair of float slack: 2.3 is within 2.0 ± 0.3), or at least `at_least`."""
    if t.target is not None:
        return abs(ratio - t.target) <= t.tolerance + 1e-12
    return ratio >= t.at_least


def _metric_of(metrics: Mapping[str, Any], cond: str, metric: str) -> tuple[float, int] | None:
    """(value, image count) of one condition's metric, None when the condition has no (valid) images."""
    entry = metrics.get(cond)
    if not isinstance(entry, Mapping) or not entry.get("count") or metric not in entry:
        return None
    value = float(entry[metric])
    return (value, int(entry["count"])) if math.isfinite(value) else None


def judge_ratio(name: str, t: RatioTarget, evals: Mapping[str, EvalSpec], metrics_dir: Path) -> Row:
    """One ratio target against the metrics JSON of its evaluation (not measured when anything is missing)."""
    quantity = f"{t.metric} {t.condition} / day"
    base = dict(target=name, quantity=quantity, unit="", paper=_given(t.paper), bound=ratio_bound(t))
    ev = evals.get(t.evaluation)
    if ev is None:
        return Row(**base, measured=None, met=None, split="", images="", source="",
                   note=f"evaluation '{t.evaluation}' is not in dag.evals")
    path = metrics_path(metrics_dir, ev)
    frames = f"{ev.split}, {ev.frames}-frame"
    metrics = read_json(path)
    if metrics is None:
        return Row(**base, measured=None, met=None, split=frames, images="", source=str(path),
                   note="metrics file missing: run the evaluate stage")
    adverse, day = _metric_of(metrics, t.condition, t.metric), _metric_of(metrics, "day", t.metric)
    missing = [c for c, v in ((t.condition, adverse), ("day", day)) if v is None]
    if missing or day[0] <= 0:
        why = f"no {' or '.join(missing)} images" if missing else "day error is 0"
        return Row(**base, measured=None, met=None, split=frames, images="", source=str(path), note=why)
    ratio = adverse[0] / day[0]
    return Row(**base, measured=ratio, met=ratio_met(t, ratio), split=frames,
               images=f"{t.condition} {adverse[1]}, day {day[1]}", source=str(path),
               note=f"{t.metric} {adverse[0]:.4g} / {day[0]:.4g}")


def judge_gap(name: str, t: GapTarget, metrics_dir: Path) -> Row:
    """One gap target against `<metrics>/<dataset>/gap.json` (written by the `figures` stage)."""
    path = Path(metrics_dir) / t.dataset / "gap.json"
    base = dict(target=name, quantity=f"SA AbsRel gap {t.condition}, real vs synthetic", unit="%",
                paper=_given(t.paper, "+") + (" %" if t.paper is not None else ""),
                bound=f"≥ {t.at_least:+} % on ≥ {t.min_frames} frames", split="paired oracle", source=str(path))
    gap = read_json(path)
    if gap is None:
        return Row(**base, measured=None, met=None, images="", note="gap file missing: run the figures stage")
    if gap.get("available") is False:
        return Row(**base, measured=None, met=None, images="", note=str(gap.get("reason", "no paired oracle")))
    entry = gap.get(t.condition)
    if not isinstance(entry, Mapping) or entry.get("gap_pct") is None:
        why = "synthetic AbsRel is 0" if isinstance(entry, Mapping) else f"no {t.condition} oracle frames"
        return Row(**base, measured=None, met=None, images="", note=why)
    pct, count = float(entry["gap_pct"]), int(entry.get("count", 0))
    enough = count >= t.min_frames
    note = (f"AbsRel {entry.get('abs_rel_real', float('nan')):.4g} real vs "
            f"{entry.get('abs_rel_synthetic', float('nan')):.4g} synthetic")
    if entry.get("abs_rel_diff_se") is not None:
        note += f", SE of the difference {entry['abs_rel_diff_se']:.3g}"
    if not enough:
        note += f"; only {count} frames (< {t.min_frames})"
    return Row(**base, measured=pct, met=pct >= t.at_least and enough, images=f"{t.condition} {count}", note=note)


def calibration_rows(params: Mapping[str, Any], metrics_dir: Path) -> list[Row]:
    """Every target of params `calibration`, ratios first, in the file's order."""
    cal, evals = params["calibration"], params["dag"].evals
    rows = [judge_ratio(name, t, evals, metrics_dir) for name, t in cal.ratios.items()]
    rows += [judge_gap(name, t, metrics_dir) for name, t in cal.gaps.items()]
    return rows


def measured_text(row: Row) -> str:
    """The measured value as the table prints it: a ratio to 2 decimals, a gap in signed %, — if unmeasured."""
    if row.measured is None:
        return "—"
    return _fmt(row.measured, 1, sign=True) + " %" if row.unit == "%" else _fmt(row.measured)


def markdown(rows: list[Row]) -> str:
    """The calibration table with a one-line summary; notes say why a row is not measured."""
    met = sum(r.met is True for r in rows)
    unmeasured = sum(r.met is None for r in rows)
    lines = ["# Calibration of the embedded world", "",
             "Targets: params.yaml `calibration` (the day model's adverse / day error ratios of the paper's Table 1 "
             "and 2 Manydepth rows, the SA model's synthetic-vs-real gap of Fig. 2a). Paper values are on real "
             "data; ours on the split each row names. Only `world.physics` is tuned against them.", "",
             f"**{met} of {len(rows)} targets met**, {len(rows) - met - unmeasured} not met, {unmeasured} not "
             f"measured.", "",
             "| target | quantity | paper | measured | bound | met | split | images | note |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        cells = (r.target, r.quantity, r.paper, measured_text(r), r.bound, r.verdict, r.split, r.images, r.note)
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    sources = sorted({r.source for r in rows if r.source})
    lines += ["", "Sources: " + ", ".join(f"`{s}`" for s in sources) if sources else "", ""]
    return "\n".join(lines).rstrip("\n") + "\n"


def csv_text(rows: list[Row]) -> str:
    """The same rows, machine-readable: `measured` unrounded, `met` yes / no / not measured."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    for r in rows:
        writer.writerow([r.target, r.quantity, r.unit, r.paper, "" if r.measured is None else repr(r.measured),
                         r.bound, r.verdict, r.split, r.images, r.source, r.note])
    return out.getvalue()


def write_calibration(rows: list[Row], md_path: Path) -> list[Path]:
    """`md_path` and the CSV beside it (same stem), together or not at all; returns both paths."""
    csv_path = Path(md_path).with_suffix(".csv")
    with atomic_files(csv_path, md_path) as (csv_tmp, md_tmp):
        csv_tmp.write_text(csv_text(rows))
        md_tmp.write_text(markdown(rows))
    return [csv_path, Path(md_path)]


def summary(rows: list[Row]) -> str:
    """One line for the console: how many targets are met."""
    return f"{sum(r.met is True for r in rows)} of {len(rows)} calibration targets met"
