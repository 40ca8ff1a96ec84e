"""Resume state: everything needed to continue a run bit-for-bit, saved atomically.

The state lives in `.cache/train/<ds>/<run>/state.pt` (outside the DVC-tracked weights folder). It is keyed
by a hash of the params that matter, so a changed config never resumes from a stale run, and it is deleted
once the weights folder is written: it serves interrupted runs only, so a rerun after a finished run (DVC saw
changed code, `dvc repro -f`) trains again instead of re-exporting the old result.
"""

from __future__ import annotations

import hashlib
import json
import random
from pathlib import Path
from typing import Any

import numpy as np
import torch

from syn2real.io import atomic_path

STATE_FILE = "state.pt"


def config_key(config: Any) -> str:
    """Stable hex digest of a JSON-able description of the run (params, inputs)."""
    text = json.dumps(config, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def rng_state() -> dict[str, Any]:
    """Snapshot of every random generator the training step may touch."""
    state = {"torch": torch.get_rng_state(), "python": random.getstate(), "numpy": np.random.get_state()}
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def set_rng_state(state: dict[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    random.setstate(state["python"])
    np.random.set_state(state["numpy"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


def optimizer_state(optimizer: torch.optim.Optimizer) -> dict[str, Any]:
    """`optimizer.state_dict()` without the per-parameter state (Adam's two moments) of frozen parameters.

    A parameter with `requires_grad` False gets no gradient, so the optimizer never reads its moments again
    (objectives freeze for good: the day teacher from `freeze_teacher_epoch` on). Its weights stay in the
    objective's state. Resume stays exact, and the state shrinks by twice the frozen weights' size.
    """
    state = optimizer.state_dict()
    params = [p for group in optimizer.param_groups for p in group["params"]]  # state_dict's index order
    state["state"] = {i: s for i, s in state["state"].items() if params[i].requires_grad}
    return state


def save_state(state_dir: str | Path, state: dict[str, Any]) -> Path:
    """Write `state` to `state_dir/state.pt` atomically (a kill mid-write leaves the previous state)."""
    target = Path(state_dir) / STATE_FILE
    with atomic_path(target) as tmp:
        torch.save(state, tmp)
    return target


def load_state(state_dir: str | Path, key: str) -> dict[str, Any] | None:
    """The saved state if it exists and belongs to the run with hash `key`, else None (start fresh)."""
    path = Path(state_dir) / STATE_FILE
    if not path.is_file():
        return None
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception:  # noqa: BLE001 - a corrupt state (e.g. disk full) means: start fresh, never crash
        return None
    return state if state.get("key") == key else None


def clear_state(state_dir: str | Path) -> None:
    """Delete the resume state of a finished run (and its folder when nothing else is in it)."""
    folder = Path(state_dir)
    (folder / STATE_FILE).unlink(missing_ok=True)
    if folder.is_dir() and not any(folder.iterdir()):
        folder.rmdir()
