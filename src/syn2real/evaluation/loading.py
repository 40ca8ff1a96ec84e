"""Adapters from evaluation to the model and data packages (weights folder -> model, index -> batches)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd
import torch

from syn2real.errors import UserError


def resolve_device(name: str | torch.device, flag: str = "--device") -> torch.device:
    """A torch device the machine has; a malformed name, or a CUDA/MPS device without that GPU, is a UserError
    (torch would fail later with a driver RuntimeError or an assertion)."""
    try:
        device = torch.device(name)
    except (RuntimeError, TypeError) as err:
        raise UserError(f"{flag} {name!s} is not a torch device name ({err}); use cpu, cuda or cuda:<index>, "
                        f"or leave {flag} out to use the GPU when there is one.") from err
    if device.type == "cuda":
        count = torch.cuda.device_count() if torch.cuda.is_available() else 0
        if count == 0:
            raise UserError(f"{flag} {name!s}: this machine has no usable CUDA GPU (torch {torch.__version__} "
                            f"sees none: no NVIDIA driver, CUDA_VISIBLE_DEVICES empty, or a CPU-only torch "
                            f"build); use {flag} cpu, or leave {flag} out to pick the GPU when there is one.")
        if device.index is not None and device.index >= count:
            raise UserError(f"{flag} {name!s}: this machine has {count} CUDA GPU(s), numbered 0 to {count - 1}; "
                            f"pick one of them or use {flag} cpu.")
    elif device.type == "mps" and not (hasattr(torch.backends, "mps") and torch.backends.mps.is_available()):
        raise UserError(f"{flag} {name!s}: Apple's MPS backend is not available here; use {flag} cpu.")
    elif device.type not in ("cpu", "cuda", "mps"):
        raise UserError(f"{flag} {name!s}: device type '{device.type}' is not supported here; use cpu or cuda.")
    return device


def load_model(weights: str | Path, params: dict, device: torch.device, *, channels_last: bool = False) -> Any:
    """Load any Manydepth-format weights folder (architecture inferred from its files) in eval mode.

    Args:
        weights: folder with encoder.pth, depth.pth, pose_encoder.pth, pose.pth (+ mono_*.pth).
        params: validated params (``model`` section gives what the files do not say).
        device: inference device.
        channels_last: convert the networks to NHWC.

    Raises:
        UserError: folder missing, or files that do not match a known architecture (from the loader).
    """
    from syn2real.models import load_weights_folder

    device = resolve_device(device)
    folder = Path(weights)
    if not folder.is_dir():
        raise UserError(f"weights folder '{folder}' does not exist; train it first (e.g. `dvc repro`) or pass "
                        f"the path of a Manydepth-format folder to --weights.")
    model = load_weights_folder(folder, params["model"])
    model = model.to(device).eval()
    if channels_last:
        model = model.to(memory_format=torch.channels_last)
    return model


def network_size(model: Any, params: dict) -> tuple[int, int]:
    """The input size the weights were trained at (encoder.pth height/width), else data.height/width.

    A foreign folder (e.g. the authors' 320x576 nuScenes model) must see images at its own size, whatever
    params.yaml says.
    """
    h, w = getattr(model, "height", None), getattr(model, "width", None)
    return (int(h), int(w)) if h and w else (params["data"].height, params["data"].width)


def make_loader(index: pd.DataFrame, root: str | Path, frames: str, size: tuple[int, int], batch_size: int,
                num_workers: int) -> torch.utils.data.DataLoader:
    """Unaugmented, ordered batches of one split at network size (frame -1 loaded only for multi-frame)."""
    from syn2real.data.dataset import DepthDataset

    frame_ids = (0, -1) if frames == "multi" else (0,)
    dataset = DepthDataset(index, root, height=size[0], width=size[1], num_scales=1, frame_ids=frame_ids,
                           train=False)
    return torch.utils.data.DataLoader(dataset, batch_size=batch_size, shuffle=False, drop_last=False,
                                       num_workers=num_workers)
