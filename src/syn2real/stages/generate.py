"""`syn2real generate`: render one embedded-world preset into `data/raw/<ds>/` (docs/contracts.md).

With `data.source: real` nothing is rendered: the stage checks that `data.roots.<ds>` exists and writes only
`SOURCE.json` pointing at it, so the DAG has the same shape for real and embedded data.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from syn2real.config import CONDITIONS, DATASETS, load_params, default_params_path
from syn2real.errors import UserError
from syn2real.io import atomic_path, write_json


def _real(out: Path, dataset: str, roots: dict) -> None:
    root = roots.get(dataset)
    if root is None or not Path(root).is_dir():
        raise UserError(f"dataset root {root!r} for '{dataset}' does not exist; set params key "
                        f"'data.roots.{dataset}' to the folder holding {dataset} (see README), or set "
                        f"'data.source: procedural' to use the embedded world.")
    with atomic_path(out, directory=True) as tmp:
        write_json(tmp / "SOURCE.json", {"source": "real", "root": str(root)})
    print(f"generate {dataset}: data.source is real; {out}/SOURCE.json points to {root}")


def _procedural(out: Path, dataset: str, world, workers: int) -> None:
    from syn2real.world import write_preset

    preset = world.presets.get(dataset)
    if preset is None:
        raise UserError(f"params section 'world.presets' has no preset '{dataset}'; add one (see the "
                        f"existing presets in params.yaml) or drop '{dataset}' from 'dag.datasets'.")
    bad = {c: v for c, v in preset.conditions.items() if c not in CONDITIONS or v < 0}
    if bad or sum(preset.conditions.values()) <= 0:
        raise UserError(f"params key 'world.presets.{dataset}.conditions' = {preset.conditions!r} is invalid; "
                        f"use non-negative shares (not all zero) of {list(CONDITIONS)}.")
    with atomic_path(out, directory=True) as tmp:
        try:
            stats = write_preset(tmp, dataset, preset, world, workers=workers)
        except BaseException:
            _close_progress_bars()
            raise
        write_json(tmp / "SOURCE.json", {"source": "procedural", "preset": dataset, "seed": world.seed,
                                         "style": preset.style})
    n = stats["frames"] + stats["oracle_frames"]
    print(f"generate {dataset}: {stats['frames']} frames + {stats['oracle_frames']} oracle frames in "
          f"{stats['seconds']:.1f} s ({n / stats['seconds']:.1f} frames/s); scenes per condition "
          f"{stats['conditions']} -> {out}")


def _cpus() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _close_progress_bars() -> None:
    """End the render's progress bar line, so the error message (a full disk, say) starts a line of its own
    instead of being glued to the bar, which the exception would keep open until the process exits."""
    from tqdm import tqdm

    for bar in list(getattr(tqdm, "_instances", ())):
        bar.close()


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="syn2real generate", description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", required=True, choices=DATASETS)
    parser.add_argument("--out", required=True, type=Path, help="output folder, e.g. data/raw/<dataset>")
    parser.add_argument("--params", default=default_params_path(), help="params file (default: params.yaml)")
    parser.add_argument("--workers", type=int, default=_cpus(),
                        help="render processes, one scene at a time each (default: the CPUs this process may use); "
                             "the files are the same for any number")
    args = parser.parse_args(argv)
    if args.workers < 1:
        raise UserError(f"--workers {args.workers}: use 1 or more render processes.")
    params = load_params(args.params)
    if params["data"].source == "real":
        _real(args.out, args.dataset, params["data"].roots)
    else:
        _procedural(args.out, args.dataset, params["world"], args.workers)
    return 0
