"""Shared set-up of the training stages: params, process group, device, run fingerprint, model loading."""

from __future__ import annotations

import argparse
import dataclasses
import os
import re
import sys
from pathlib import Path
from typing import Any

import torch

from syn2real.config import TAG_PATTERN, default_params_path, load_params, tag_seed
from syn2real.errors import UserError
from syn2real.io import tree_digest, write_text
from syn2real.train import distributed, guard
from syn2real.train.distributed import DistInfo
from syn2real.train.loop import seed_everything


def base_parser(prog: str, description: str) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=f"syn2real {prog}", description=description)
    parser.add_argument("--dataset", required=True, help="nuscenes | robotcar | drivingstereo")
    parser.add_argument("--index", required=True, type=Path, help="data/index/<ds>")
    parser.add_argument("--out", required=True, type=Path, help="weights folder to write (models/<ds>/<run>)")
    parser.add_argument("--params", default=default_params_path(), type=Path)
    parser.add_argument("--state-dir", type=Path, default=None,
                        help="resume state folder (default .cache/train/<ds>/<run>)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar (logs, CI)")
    parser.add_argument("--plots", type=Path, default=None,
                        help="also write the loss curves here (reports/plots/<ds>/<run>.tsv, a DVC plot) and as "
                             "TensorBoard events to logs/tensorboard/<ds>/<run>")
    seeds = parser.add_mutually_exclusive_group()
    seeds.add_argument("--seed", type=int, default=None, help="train with this seed instead of train.seed")
    seeds.add_argument("--seed-tag", dest="seed", type=seed_of_tag, default=None, metavar="TAG",
                       help="the seed tag of a dag.sa_runs / ra_runs entry: '' trains with train.seed (the "
                            "plain-named run), '-s<seed>' with that seed (its replicate)")
    return parser


def seed_of_tag(tag: str) -> int | None:
    """`--seed-tag` value: '' -> None (train.seed), '-s<seed>' -> seed."""
    if not re.match(TAG_PATTERN, tag):
        raise argparse.ArgumentTypeError(f"a seed tag is '' or '-s<seed>' (e.g. -s2), got {tag!r}")
    return tag_seed(tag)


def publish_curves(args: argparse.Namespace) -> None:
    """Copy the weights folder's curves.tsv to the DVC plots path, and write them for TensorBoard (rank 0)."""
    from syn2real.train import tensorboard_events

    curves = args.out / "curves.tsv"
    if args.plots is None or not curves.is_file() or os.environ.get("RANK", "0") != "0":
        return
    write_text(args.plots, curves.read_text())
    tensorboard_events.write_events(args.out, tensorboard_events.run_logdir(args.out))


def relaunch_under_torchrun(devices: int) -> None:
    """`train.devices > 1` outside torchrun: re-run this very command under torchrun (same CLI for DVC,
    Snakemake and users), so the DAG's commands never change with the number of processes."""
    if not Path(sys.argv[0]).name.startswith("syn2real"):
        raise UserError(f"params key 'train.devices' = {devices} needs torchrun: run `torchrun --nproc_per_node "
                        f"{devices} -m syn2real.cli ...` with the same arguments, or set 'train.devices: 1'.")
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", f"--nproc_per_node={devices}",
           "-m", "syn2real.cli", *sys.argv[1:]]
    print("train.devices =", devices, "-> relaunching under torchrun:", " ".join(cmd[1:]), flush=True)
    os.execv(sys.executable, cmd)


def start(args: argparse.Namespace) -> tuple[dict[str, Any], DistInfo, torch.device]:
    """Die with the runner, validate params, join torchrun's process group, seed, pick the device."""
    guard.die_with_runner()  # a killed `dvc repro` / `snakemake` must not leave an orphan that writes weights
    params = load_params(args.params)
    if args.seed is not None:  # the whole run (data order, augmentation, init, resume key) follows it
        params = {**params, "train": dataclasses.replace(params["train"], seed=args.seed)}
    if params["train"].devices > 1 and "WORLD_SIZE" not in os.environ:
        relaunch_under_torchrun(params["train"].devices)
    info = distributed.init_from_env()
    seed_everything(params["train"].seed)
    return params, info, distributed.default_device(info)


def state_dir(args: argparse.Namespace) -> Path:
    return args.state_dir or Path(".cache") / "train" / args.dataset / args.out.name


def file_digest(*paths: Path) -> str:
    """Content hash of input files (index tables, weights) so changed inputs restart training. Snakemake's
    marker in folder outputs is left out, so both runners record the same digest."""
    return tree_digest(*paths, skip=frozenset({"curves.tsv", "losses.tsv", "probe.tsv", "train.json", "CARD.md",
                                                    ".snakemake_timestamp"}))[:16]


def sections(params: dict[str, Any], *names: str) -> dict[str, Any]:
    return {n: dataclasses.asdict(params[n]) for n in names}


def load_frozen(folder: Path, params: dict[str, Any], device: torch.device) -> Any:
    """A weights folder as a model on `device` in eval mode with no gradients."""
    from syn2real.models import load_weights_folder

    model = load_weights_folder(folder, params["model"]).to(device)
    model.eval().requires_grad_(False)
    return model


def load_student(folder: Path, params: dict[str, Any], device: torch.device) -> Any:
    """A weights folder as the trainable student (the mono teacher is not trained in SA/RA)."""
    from syn2real.models import load_weights_folder

    model = load_weights_folder(folder, params["model"])
    model.mono_encoder = model.mono_depth = None  # SA/RA weights folders carry no mono network
    return model.to(device)
