"""The paper's tables from our metrics files, with the published real-data rows in a separate block.

Cells are AbsRel, SqRel, RMSE, delta1 (percent) per condition, raw metric-scale results. In each block the best
value per column is bold and the second underlined. Rows whose metrics files are missing say "not run". A row
whose model did not converge (``convergence.converged`` false in its ``train.json``, any seed) carries a dagger
and a footnote; where that cannot be read, the footnote lists the row as "convergence unknown".
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
from pathlib import Path
from typing import Mapping, Sequence

import pandas as pd

from syn2real.report import convergence
from syn2real.report.published import PUBLISHED_LABEL, published_table
from syn2real.report.specs import Claim, RowSpec, TableSpec

METRICS: tuple[str, ...] = ("abs_rel", "sq_rel", "rmse", "delta1")
HEADERS = {"abs_rel": "AbsRel", "sq_rel": "SqRel", "rmse": "RMSE", "delta1": "δ1"}
LATEX_HEADERS = {"abs_rel": "AbsRel", "sq_rel": "SqRel", "rmse": "RMSE", "delta1": r"$\delta_1$"}
DIGITS = {"abs_rel": 4, "sq_rel": 3, "rmse": 3, "delta1": 2}
HIGHER_IS_BETTER = {"delta1"}
FRAMES_TEXT = {"single": "1", "multi": "2(-1,0)", "mono": "1"}
OURS_LABELS = {"procedural": "Ours: this pipeline on the embedded procedural world (raw metric scale)",
               "real": "Ours: this pipeline on the real datasets of data.roots (raw metric scale)"}
NOT_RUN = "not run"
REFERENCE_PREFIX = "Reference:"  # rows that calibrate the scale of the numbers; they take no best/second mark
DAGGER = "†"
UNCONVERGED_NOTE = ("model did not converge by its training stage's criterion (`convergence.converged` false in "
                    "models/<ds>/<run>[-s<seed>]/train.json, at least one seed; its loss check's `status` says "
                    "`changing`, shown still moving, or `unresolved`, too short to tell): its numbers say little "
                    "about the method.")

Values = dict[str, dict[str, "Stat"]]  # condition -> metric -> Stat


@dataclasses.dataclass(frozen=True)
class Stat:
    mean: float
    std: float | None = None   # across seeds; None with one seed
    n: int = 1


@dataclasses.dataclass(frozen=True)
class Row:
    label: str
    frames: str
    source: str                 # metrics file(s) or published method
    values: Values | None       # None: not run
    convergence: str | None = None  # convergence.CONVERGED / UNCONVERGED / UNKNOWN; None: untrained or not run


@dataclasses.dataclass(frozen=True)
class Block:
    title: str
    rows: tuple[Row, ...]


def metrics_file(metrics_dir: Path, test: str, row: RowSpec, seed: int | None) -> Path:
    """``<metrics>/<test>/<model_ds>-<run>-<frames>[-s<seed>].json``."""
    suffix = "" if seed is None else f"-s{seed}"
    return Path(metrics_dir) / test / f"{row.model_ds}-{row.run}-{row.frames}{suffix}.json"


def _stat(samples: Sequence[float]) -> Stat:
    mean = sum(samples) / len(samples)
    if len(samples) == 1:
        return Stat(mean)
    var = sum((x - mean) ** 2 for x in samples) / (len(samples) - 1)
    return Stat(mean, math.sqrt(var), len(samples))


def load_our_values(paths: Sequence[Path], conditions: Sequence[str]) -> Values | None:
    """Mean (± sample std over seeds) of the raw metrics; None when no file exists. delta1 in percent."""
    found = [json.loads(p.read_text()) for p in paths if p.is_file()]
    if not found:
        return None
    values: Values = {}
    for cond in conditions:
        per_seed = [m[cond] for m in found if cond in m]
        if len(per_seed) != len(found):
            continue  # condition absent from a run: the cell says n/a
        values[cond] = {"abs_rel": _stat([m["abs_rel"] for m in per_seed]),
                        "sq_rel": _stat([m["sq_rel"] for m in per_seed]),
                        "rmse": _stat([m["rmse"] for m in per_seed]),
                        "delta1": _stat([100.0 * m["a1"] for m in per_seed])}
    return values


def row_convergence(row: RowSpec, seeds: Sequence[int | None], models_dir: Path | None) -> str | None:
    """Convergence of the row's model over the seeds it was evaluated at; None for reference predictors
    (untrained by design) and for rows not run."""
    if row.label.startswith(REFERENCE_PREFIX) or not seeds:
        return None
    return convergence.combine(convergence.run_status(models_dir, row.model_ds, row.run, s) for s in seeds)


def our_block(spec: TableSpec, metrics_dir: Path, replicate_seeds: Sequence[int] = (),
              data_source: str = "procedural", models_dir: Path | None = None) -> Block:
    """Our rows of one table from the metrics folder: the plain-named run (train.seed) plus whichever of its
    ``-s<seed>`` replicates exist (`replicate_seeds`: config.replicate_seeds of the dag run tables); `data_source` (params
    `data.source`) names the data; `models_dir` holds the runs' ``train.json`` (None: convergence unknown)."""
    seed_list: list[int | None] = [None, *replicate_seeds]
    rows = []
    for r in spec.rows:
        paths = [metrics_file(metrics_dir, spec.test, r, s) for s in seed_list]
        source = ", ".join(str(p) for p in paths)
        evaluated = [s for s, p in zip(seed_list, paths) if p.is_file()]
        rows.append(Row(r.label, FRAMES_TEXT[r.frames], source, load_our_values(paths, spec.conditions),
                        row_convergence(r, evaluated, models_dir)))
    return Block(OURS_LABELS[data_source], tuple(rows))


def published_block(spec: TableSpec) -> Block:
    """The paper's rows of the same table, in its order."""
    frame = published_table(spec.paper_table)
    rows = []
    for method in dict.fromkeys(frame["method"]):
        sub = frame[frame["method"] == method]
        values: Values = {}
        for _, rec in sub.iterrows():
            values[rec["condition"]] = {m: Stat(float(rec[m])) for m in METRICS if not pd.isna(rec[m])}
        rows.append(Row(method, str(sub.iloc[0]["test_frames"]), "paper", values))
    return Block(PUBLISHED_LABEL, tuple(rows))


def rank_marks(block: Block, conditions: Sequence[str]) -> dict[tuple[str, str, str], str]:
    """``{(row label, condition, metric): "best" | "second"}`` within one block (ties share a mark);
    reference predictors (labels starting with `REFERENCE_PREFIX`) are not ranked."""
    marks: dict[tuple[str, str, str], str] = {}
    for cond in conditions:
        for metric in METRICS:
            scored = [(r.label, r.values[cond][metric].mean) for r in block.rows
                      if r.values and metric in r.values.get(cond, {}) and not r.label.startswith(REFERENCE_PREFIX)]
            distinct = sorted({v for _, v in scored}, reverse=metric in HIGHER_IS_BETTER)
            for label, v in scored:
                if v == distinct[0]:
                    marks[(label, cond, metric)] = "best"
                elif len(distinct) > 1 and v == distinct[1]:
                    marks[(label, cond, metric)] = "second"
    return marks


def format_stat(stat: Stat, metric: str) -> str:
    """``0.1234`` or ``0.1234 ± 0.0012`` (several seeds)."""
    d = DIGITS[metric]
    text = f"{stat.mean:.{d}f}"
    return text if stat.std is None else f"{text} ± {stat.std:.{d}f}"


def relative_improvement(ours: Values, base: Values, conditions: Sequence[str], metric: str) -> float | None:
    """Mean over conditions of the relative improvement in percent (positive = ours better)."""
    gains = []
    for cond in conditions:
        o, b = ours.get(cond, {}).get(metric), base.get(cond, {}).get(metric)
        if o is None or b is None or b.mean == 0:
            return None
        diff = o.mean - b.mean if metric in HIGHER_IS_BETTER else b.mean - o.mean
        gains.append(100.0 * diff / b.mean)
    return sum(gains) / len(gains)


def claim_rows(spec: TableSpec, ours: Block, published: Block) -> list[dict]:
    """Each claim of the spec on our rows and on the corresponding published rows."""
    by_label = {r.label: r for r in ours.rows}
    paper_name = {r.label: r.published for r in spec.rows}
    pub = {r.label: r for r in published.rows}
    out = []
    for claim in spec.claims:
        pairs = (("ours", by_label.get(claim.ours), by_label.get(claim.baseline)),
                 ("published", pub.get(paper_name.get(claim.ours) or ""),
                  pub.get(paper_name.get(claim.baseline) or "")))
        for which, o, b in pairs:
            gains = {m: (relative_improvement(o.values, b.values, claim.conditions, m)
                         if o and b and o.values and b.values else None) for m in METRICS}
            out.append({"which": which, "claim": claim, "gains": gains})
    return out


def convergence_notes(block: Block) -> list[str]:
    """Markdown footnotes of one block: the dagger's meaning, and the rows whose convergence is unknown."""
    notes = []
    if any(r.convergence == convergence.UNCONVERGED for r in block.rows):
        notes.append(f"{DAGGER} {UNCONVERGED_NOTE}")
    unknown = [r.label for r in block.rows if r.convergence == convergence.UNKNOWN]
    if unknown:
        notes.append("Convergence unknown (no train.json, or no `convergence.converged` in it) for: "
                     + "; ".join(unknown) + ".")
    return notes


def _label(row: Row, dagger: str = DAGGER, escape=lambda text: text) -> str:
    """The row's label, escaped, with the dagger when its model did not converge."""
    text = escape(row.label)
    return f"{text} {dagger}" if row.convergence == convergence.UNCONVERGED else text


def _claim_text(claim: Claim) -> str:
    return f"{claim.ours} vs {claim.baseline}, mean over {', '.join(claim.conditions)} ({claim.note})"


def _gain_text(gain: float | None) -> str:
    return "n/a" if gain is None else f"{gain:+.1f} %"


def _cell_md(row: Row, cond: str, metric: str, marks: Mapping) -> str:
    stat = (row.values or {}).get(cond, {}).get(metric)
    if stat is None:
        return "-"
    text = format_stat(stat, metric)
    mark = marks.get((row.label, cond, metric))
    return f"**{text}**" if mark == "best" else f"<u>{text}</u>" if mark == "second" else text


def render_markdown(spec: TableSpec, blocks: Sequence[Block], claims: Sequence[dict]) -> str:
    """One Markdown document: a table per block, then the relative improvements."""
    cols = [f"{c} {HEADERS[m]}" for c in spec.conditions for m in METRICS]
    lines = [f"# {spec.name}: {spec.title}", ""]
    for block in blocks:
        marks = rank_marks(block, spec.conditions)
        lines += [f"## {block.title}", "", "| Method | Frames | " + " | ".join(cols) + " |",
                  "|---|---|" + "---|" * len(cols)]
        for row in block.rows:
            cells = ([NOT_RUN] + [""] * (len(cols) - 1) if row.values is None else
                     [_cell_md(row, c, m, marks) for c in spec.conditions for m in METRICS])
            lines.append(f"| {_label(row)} | {row.frames} | " + " | ".join(cells) + " |")
        lines.append("")
        notes = convergence_notes(block)
        lines += [*notes, ""] if notes else []
    seeds = max((st.n for b in blocks for r in b.rows for per in (r.values or {}).values() for st in per.values()),
                default=1)
    if seeds > 1:
        lines += [f"Values with ± are the mean and sample std over up to {seeds} training seeds (train.seed and "
                  "the -s<seed> replicates of the dag run tables; the CSV has n_seeds per row); plain values are one seed.", ""]
    lines += ["## Relative improvement (the paper's way: per condition (base - ours) / base, then the mean; "
              "δ1: (ours - base) / base)", "", "| Rows | Source | " + " | ".join(HEADERS.values()) + " |",
              "|---|---|" + "---|" * len(METRICS)]
    for c in claims:
        gains = " | ".join(_gain_text(c["gains"][m]) for m in METRICS)
        lines.append(f"| {_claim_text(c['claim'])} | {c['which']} | {gains} |")
    return "\n".join(lines) + "\n"


_TEX_DAGGER = r"$^\dagger$"


def _latex_escape(text: str) -> str:
    for a, b in (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("_", r"\_"), ("#", r"\#"),
                 ("±", r"$\pm$")):
        text = text.replace(a, b)
    return text


def _cell_tex(row: Row, cond: str, metric: str, marks: Mapping) -> str:
    stat = (row.values or {}).get(cond, {}).get(metric)
    if stat is None:
        return "-"
    text = _latex_escape(format_stat(stat, metric))
    mark = marks.get((row.label, cond, metric))
    return rf"\textbf{{{text}}}" if mark == "best" else rf"\underline{{{text}}}" if mark == "second" else text


def render_latex(spec: TableSpec, blocks: Sequence[Block]) -> str:
    """A tabular in the paper's layout: Method, Test frames, then AbsRel SqRel RMSE δ1 per condition."""
    n = len(spec.conditions) * len(METRICS)
    head = " & ".join(rf"\multicolumn{{{len(METRICS)}}}{{c}}{{{c.capitalize()}}}" for c in spec.conditions)
    sub = " & ".join(LATEX_HEADERS[m] for _ in spec.conditions for m in METRICS)
    lines = [f"% {spec.name}: {_latex_escape(spec.title)} (generated by `syn2real tables`)",
             r"\begin{tabular}{ll" + "c" * n + "}", r"\toprule",
             rf"Method & Test frames & {head} \\", rf" & & {sub} \\", r"\midrule"]
    for block in blocks:
        marks = rank_marks(block, spec.conditions)
        lines.append(rf"\multicolumn{{{n + 2}}}{{l}}{{\emph{{{_latex_escape(block.title)}}}}} \\")
        for row in block.rows:
            cells = ([rf"\multicolumn{{{n}}}{{c}}{{{NOT_RUN}}}"] if row.values is None else
                     [_cell_tex(row, c, m, marks) for c in spec.conditions for m in METRICS])
            lines.append(f"{_label(row, _TEX_DAGGER, _latex_escape)} & {row.frames} & " + " & ".join(cells) + r" \\")
        lines.append(r"\midrule")
    lines[-1] = r"\bottomrule"
    if any(r.convergence == convergence.UNCONVERGED for b in blocks for r in b.rows):
        note = _latex_escape(UNCONVERGED_NOTE).replace("<", "$<$").replace(">", "$>$")
        lines.append(rf"\multicolumn{{{n + 2}}}{{l}}{{\footnotesize {_TEX_DAGGER} {note}}} \\")
    return "\n".join(lines + [r"\end{tabular}"]) + "\n"


def render_csv(spec: TableSpec, blocks: Sequence[Block], claims: Sequence[dict]) -> str:
    """Wide CSV: one line per row (block, method, frames, status, <cond>_<metric>[_std]) and per claim."""
    records = []
    for block in blocks:
        for row in block.rows:
            rec = {"block": "ours" if block.title in OURS_LABELS.values() else "published", "method": row.label,
                   "frames": row.frames, "source": row.source, "status": NOT_RUN if row.values is None else "ok",
                   "convergence": row.convergence}
            for cond, per_metric in (row.values or {}).items():
                for m, stat in per_metric.items():
                    rec[f"{cond}_{m}"] = stat.mean
                    rec[f"{cond}_{m}_std"] = stat.std
                    rec["n_seeds"] = stat.n
            records.append(rec)
    for c in claims:
        rec = {"block": f"improvement_{c['which']}", "method": _claim_text(c["claim"]), "status": "ok"}
        rec.update({f"improvement_{m}_pct": c["gains"][m] for m in METRICS})
        records.append(rec)
    buf = io.StringIO()
    pd.DataFrame.from_records(records).to_csv(buf, index=False, float_format="%.6g")
    return buf.getvalue()


def build_table(spec: TableSpec, metrics_dir: Path, replicate_seeds: Sequence[int] = (),
                source: str = "procedural", models_dir: Path | None = None) -> dict[str, str]:
    """``{"md": ..., "tex": ..., "csv": ...}`` for one table; `source` is params `data.source`, `models_dir`
    the folder of the runs' ``train.json`` (None: convergence unknown)."""
    ours, published = our_block(spec, metrics_dir, replicate_seeds, source, models_dir), published_block(spec)
    claims = claim_rows(spec, ours, published)
    blocks = (ours, published)
    return {"md": render_markdown(spec, blocks, claims), "tex": render_latex(spec, blocks),
            "csv": render_csv(spec, blocks, claims)}
