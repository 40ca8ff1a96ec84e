"""The weights card: `CARD.md` in every exported weights folder, what a user needs before using the weights.

It is rendered from the folder's own train.json when the loop exports it (so it is written atomically with the
weights and holds no wall-clock time: a rerun writes the same bytes): the data, a digest of the params, the
schedule, whether training converged, and where the test metrics are. The metrics are not copied in: the
evaluate stages read this folder, and a stage writing into its own input would make DVC see the training
output modified and the DAG cyclic. The card names the metrics files instead.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from syn2real.train import checkpoint

CARD_FILE = "CARD.md"


def params_digest(record: dict[str, Any]) -> str:
    """16 hex digits of train.json's `train` and `config` (equal digests: the same settings and inputs)."""
    return checkpoint.config_key({"train": record.get("train"), "config": record.get("config")})


def data_line(record: dict[str, Any]) -> str:
    config = record.get("config") or {}
    parts = [f"dataset `{config.get('dataset', '?')}`", f"{record.get('samples', '?')} training samples"]
    if config.get("index"):  # the day stage: its train index table
        parts.append(f"train index digest `{config['index']}`")
    if config.get("inputs"):  # SA / RA: index table, paired images or prior, teacher weights folders
        parts.append(f"inputs digest `{config['inputs']}` (index, paired data or prior, teacher weights)")
    return ", ".join(parts)


def schedule_line(record: dict[str, Any], lr: float) -> str:
    t = record.get("train", {})
    return (f"{record.get('epochs')} epochs, {record.get('steps')} steps of global batch {t.get('batch_size')}, "
            f"Adam lr {lr:g} (StepLR x{t.get('gamma')} every {t.get('step_size')} epochs), precision "
            f"{t.get('precision')}, seed {t.get('seed')}, {record.get('world_size', 1)} process(es)")


def convergence_line(record: dict[str, Any]) -> str:
    block = record.get("convergence")
    if not block:
        return "not judged (the stage has no convergence criterion)"
    checks = "; ".join(f"{c['name']} {'passed' if c['passed'] else 'failed'}"
                       + (f" ({c['note']})" if c.get("note") else "") for c in block["checks"])
    return f"{'yes' if block['converged'] else 'no'}: {checks}"


def render(out_dir: Path, record: dict[str, Any], lr: float) -> str:
    """CARD.md text for the weights folder `models/<ds>/<run>` whose train.json is `record`."""
    ds, run = Path(out_dir).parent.name, Path(out_dir).name
    stage = record.get("stage", "?") + (f" --variant {record['variant']}" if record.get("variant") else "")
    final = ", ".join(f"{k} {v:.4g}" for k, v in sorted(record.get("final", {}).items()))
    rows = [("stage", f"`{stage}`"), ("data", data_line(record)),
            ("params digest", f"`{params_digest(record)}` (train.json's `train` and `config`)"),
            ("schedule", schedule_line(record, lr)), ("converged", convergence_line(record)),
            ("final losses", final or "none"),
            ("test metrics", f"not in this folder: `reports/metrics/<test>/{ds}-{run}-<frames>.json`, written by "
                             f"the evaluate stages that read it (`dvc metrics show`, README \"Results\")")]
    lines = [f"# Weights card: {ds}/{run}", "", "Manydepth-format weights (encoder.pth, depth.pth, pose_encoder.pth, "
             "pose.pth; day models also mono_encoder.pth, mono_depth.pth); full record in train.json.", "",
             "| | |", "|---|---|"] + [f"| {k} | {v.replace('|', '/')} |" for k, v in rows]
    return "\n".join(lines) + "\n"
