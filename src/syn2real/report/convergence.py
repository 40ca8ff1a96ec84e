"""Did the model behind a table row converge? Read from its training stage's ``train.json``.

Training stages write ``convergence: {"converged": bool, ...}`` into
``models/<model_ds>/<run>[-s<seed>]/train.json``. A missing folder or file, a missing key or a value that is not
a boolean reads as "unknown": the tables say so rather than fail, since reference predictors have no training
and runs trained before the key existed have none.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Iterable

CONVERGED, UNCONVERGED, UNKNOWN = "converged", "unconverged", "unknown"


def train_json(models_dir: Path, model_ds: str, run: str, seed: int | None) -> Path:
    """``<models>/<model_ds>/<run>[-s<seed>]/train.json`` (seed None: the plain-named run of train.seed)."""
    suffix = "" if seed is None else f"-s{seed}"
    return Path(models_dir) / model_ds / f"{run}{suffix}" / "train.json"


def run_status(models_dir: Path | None, model_ds: str, run: str, seed: int | None) -> str:
    """`CONVERGED`, `UNCONVERGED` or `UNKNOWN` (no models folder given, no train.json, no boolean key)."""
    if models_dir is None:
        return UNKNOWN
    try:
        summary = json.loads(train_json(models_dir, model_ds, run, seed).read_text())
    except (OSError, ValueError):
        return UNKNOWN
    block = summary.get("convergence") if isinstance(summary, dict) else None
    flag = block.get("converged") if isinstance(block, dict) else None
    if not isinstance(flag, bool):  # a truthy string or number is a broken file, not a verdict
        return UNKNOWN
    return CONVERGED if flag else UNCONVERGED


def combine(statuses: Iterable[str]) -> str:
    """One status for several seeds: unconverged if any seed is, else unknown if any is, else converged.

    No statuses at all is unknown: nothing was checked.
    """
    found = set(statuses)
    if UNCONVERGED in found:
        return UNCONVERGED
    if UNKNOWN in found or not found:
        return UNKNOWN
    return CONVERGED
