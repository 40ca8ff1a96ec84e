"""Manydepth weights folders, both ways.

A folder holds ``encoder.pth`` (state dict + ``height``, ``width``, ``min_depth_bin``, ``max_depth_bin``),
``depth.pth``, ``pose_encoder.pth``, ``pose.pth`` and optionally ``mono_encoder.pth`` + ``mono_depth.pth``,
with Manydepth's names and shapes, so folders released by Manydepth's and the paper's authors load here and
ours load there. What the Manydepth format does not record (cost-volume mode, disparity range, high-level
bins) we write to a sidecar ``model.json``; for a foreign folder it comes from the ``model`` params.

Before a folder is used, what it says about itself must agree: the size, bins and ResNet depth stored in
``encoder.pth`` against ``model.json`` and against the ``model`` / ``data`` config that training recorded in
``train.json`` (a folder written by `syn2real train_*`). A contradiction (e.g. an ``encoder.pth`` of a 64x128
model in a folder whose ``train.json`` says 64x96) is an error listing every mismatched key.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import torch
import torch.nn as nn

from syn2real.config import ModelParams
from syn2real.errors import UserError
from syn2real.io import atomic_path, write_json
from syn2real.models.network import Syn2RealModel, build_model
from syn2real.models.resnet import NUM_CH_ENC

REQUIRED = ("encoder.pth", "depth.pth", "pose_encoder.pth", "pose.pth")
MONO = ("mono_encoder.pth", "mono_depth.pth")
ENCODER_META = ("height", "width", "min_depth_bin", "max_depth_bin")
SIDECAR = "model.json"
SUMMARY = "train.json"
SIDECAR_KEYS = ("cost_volume_mode", "min_depth", "max_depth", "hl_num_bins")
# Parameter-free extras in released encoders (Syn2Real-Depth's nuScenes high-level backprojector).
TOLERATED_PREFIXES = ("backprojector_high_level.", "projector_high_level.", "projector.")


def _cpu_state(module: nn.Module) -> dict[str, torch.Tensor]:
    return {k: v.detach().to("cpu").contiguous() for k, v in module.state_dict().items()}


def _save(obj: Any, path: Path) -> None:
    with atomic_path(path) as tmp:
        torch.save(obj, tmp)


def save_weights_folder(model: Syn2RealModel, folder: str | Path, height: int, width: int) -> None:
    """Write `model` as a Manydepth weights folder (each file atomically; other files are left alone).

    Args:
        model: the network set.
        folder: target folder (created).
        height: network input height, stored in encoder.pth. width: likewise.
    """
    if (height, width) != (model.height, model.width):
        raise UserError(f"save_weights_folder: size {height}x{width} differs from the model's "
                        f"{model.height}x{model.width}; the encoder's buffers are built for the latter.")
    folder = Path(folder)
    enc = model.encoder
    encoder_state: dict[str, Any] = _cpu_state(enc)
    encoder_state.update(height=int(height), width=int(width), min_depth_bin=float(enc.min_depth_bin),
                         max_depth_bin=float(enc.max_depth_bin))
    _save(encoder_state, folder / "encoder.pth")
    for name in ("depth", "pose_encoder", "pose", "mono_encoder", "mono_depth"):
        module = getattr(model, name)
        if module is not None:
            _save(_cpu_state(module), folder / f"{name}.pth")
    p = model.params
    write_json(folder / SIDECAR, {"format": "manydepth", "num_layers": p.num_layers,
                                  "num_depth_bins": p.num_depth_bins, **{k: getattr(p, k) for k in SIDECAR_KEYS}})


def _read(path: Path) -> dict[str, Any]:
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - any unreadable file is the same user error
        raise UserError(f"cannot read weights file '{path}' ({type(err).__name__}: {err}); it must be a "
                        f"torch state dict saved by Manydepth or syn2real.") from err
    if not isinstance(state, dict):
        raise UserError(f"weights file '{path}' holds a {type(state).__name__}, not a state dict.")
    return state


def _check_folder(folder: Path) -> bool:
    """Raise unless the required files exist; return whether the mono pair is there."""
    missing = [f for f in REQUIRED if not (folder / f).is_file()]
    if not folder.is_dir() or missing:
        what = "does not exist" if not folder.is_dir() else f"lacks {', '.join(missing)}"
        raise UserError(f"weights folder '{folder}' {what}; a Manydepth weights folder must contain "
                        f"{', '.join(REQUIRED)} (and optionally {', '.join(MONO)}). Train one first or fix the path.")
    mono = [(folder / f).is_file() for f in MONO]
    if any(mono) and not all(mono):
        raise UserError(f"weights folder '{folder}' has only one of {', '.join(MONO)}; both or neither must exist.")
    return all(mono)


def _read_json(path: Path) -> dict[str, Any] | None:
    """A metadata JSON of the folder (None when absent); an unreadable one is a UserError naming it."""
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise UserError(f"cannot read '{path}' ({err}); it is damaged: copy the weights folder again from the "
                        f"run that wrote it, or retrain it.") from err
    if not isinstance(data, dict):
        raise UserError(f"'{path}' holds a JSON {type(data).__name__}, not an object; copy the weights folder "
                        f"again from the run that wrote it, or retrain it.")
    return data


def _infer_params(folder: Path, enc: dict[str, Any], p: ModelParams | None) -> tuple[ModelParams, int, int]:
    path = folder / "encoder.pth"
    absent = [k for k in (*ENCODER_META, "layer0.0.weight", "reduce_conv.0.weight") if k not in enc]
    if absent:
        raise UserError(f"'{path}' is not a Manydepth ResnetEncoderMatching checkpoint: it lacks {absent}.")
    num_layers = 50 if "layer1.1.0.conv3.weight" in enc else 18
    bins = int(enc["reduce_conv.0.weight"].shape[1]) - NUM_CH_ENC[num_layers][1]
    extra = _read_json(folder / SIDECAR)
    if extra is None and p is None:
        raise UserError(f"weights folder '{folder}' has no {SIDECAR} (a foreign Manydepth folder); pass the "
                        f"model params (cost_volume_mode, min_depth, max_depth, hl_num_bins) to load it.")
    absent = [k for k in SIDECAR_KEYS if extra is not None and k not in extra]
    if absent:
        raise UserError(f"'{folder / SIDECAR}' lacks {absent}; copy the weights folder again from the run that "
                        f"wrote it, or retrain it.")
    fields = {k: extra[k] for k in SIDECAR_KEYS} if extra is not None else {}
    base = p if p is not None else ModelParams(num_layers=num_layers, init="random", pretrained_path=None,
                                               num_depth_bins=bins, min_depth_bin=1.0, max_depth_bin=2.0, **fields)
    inferred = dataclasses.replace(base, num_layers=num_layers, init="random", pretrained_path=None,
                                   num_depth_bins=bins, min_depth_bin=float(enc["min_depth_bin"]),
                                   max_depth_bin=float(enc["max_depth_bin"]), **fields)
    return inferred, int(enc["height"]), int(enc["width"])


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return float(a) == float(b)
    return a == b


def check_consistency(folder: str | Path, params: ModelParams, height: int, width: int) -> None:
    """Raise unless the folder's records agree with what `encoder.pth` holds (see the module docstring).

    Args:
        folder: the weights folder.
        params, height, width: what `_infer_params` read from the files (ResNet depth and bins from the
            encoder's tensors, input size from its ``height`` / ``width``, the rest from ``model.json``).

    Raises:
        UserError: listing every key on which ``encoder.pth``, ``model.json`` and ``train.json`` disagree.
    """
    folder = Path(folder)
    sidecar = _read_json(folder / SIDECAR) or {}
    summary = _read_json(folder / SUMMARY) or {}
    config = summary.get("config") if isinstance(summary.get("config"), dict) else {}
    recorded = {section: config.get(section) if isinstance(config.get(section), dict) else {}
                for section in ("model", "data")}
    encoder = {"data.height": height, "data.width": width, "model.num_layers": params.num_layers,
               "model.num_depth_bins": params.num_depth_bins}
    side = {f"model.{k}": v for k, v in sidecar.items() if k in ("num_layers", "num_depth_bins", *SIDECAR_KEYS)}
    train = {f"{section}.{k}": v for section, values in recorded.items() for k, v in values.items()}
    problems = []
    for key, value in encoder.items():
        for name, other in (("model.json", side), (SUMMARY, train)):
            if key in other and not _same(value, other[key]):
                problems.append(f"{key}: encoder.pth has {value!r}, {name} says {other[key]!r}")
    for key in sorted(set(side) - set(encoder)):
        if key in train and not _same(side[key], train[key]):
            problems.append(f"{key}: model.json says {side[key]!r}, {SUMMARY} says {train[key]!r}")
    if problems:
        raise UserError(f"weights folder '{folder}' contradicts itself, so it cannot be used: "
                        f"{'; '.join(problems)} (encoder.pth stores the input size as height/width, the bins in "
                        f"reduce_conv.0.weight, the ResNet depth in its layers). Its files come from different "
                        f"runs, or one was replaced: copy the whole folder from one training run, or retrain it.")


def _load_module(module: nn.Module, state: dict[str, Any], path: Path) -> None:
    """Strict load that names every missing, unexpected and mis-shaped key."""
    state = {k: v for k, v in state.items() if k not in ENCODER_META and not k.startswith(TOLERATED_PREFIXES)}
    expected = module.state_dict()
    missing = sorted(set(expected) - set(state))
    unexpected = sorted(set(state) - set(expected))
    shaped = sorted(f"{k} {tuple(state[k].shape)} (model expects {tuple(v.shape)})" for k, v in expected.items()
                    if k in state and (not torch.is_tensor(state[k]) or state[k].shape != v.shape))
    problems = [f"{label}: {', '.join(keys[:12])}{' ...' if len(keys) > 12 else ''} ({len(keys)} keys)"
                for label, keys in (("missing", missing), ("unexpected", unexpected), ("mis-shaped", shaped))
                if keys]
    if problems:
        raise UserError(f"weights file '{path}' does not match the {type(module).__name__} it was loaded into; "
                        f"{'; '.join(problems)}. Check that the folder is a Manydepth weights folder of a "
                        f"supported architecture (ResNet-18/50) and that its files belong together.")
    module.load_state_dict(state, strict=True)


def load_weights_folder(folder: str | Path, p: ModelParams | None = None) -> Syn2RealModel:
    """Load a Manydepth weights folder; the architecture comes from the files.

    ResNet depth, number of bins (from ``reduce_conv``), bin range and input size come from ``encoder.pth``;
    cost-volume mode, disparity range and high-level bins from ``model.json``, else from `p`.

    Args:
        folder: the weights folder.
        p: model params for what the files do not say (required for a folder without ``model.json``).

    Returns:
        The model in train mode on the CPU (call ``.eval()`` / ``.to(device)`` as needed).

    Raises:
        UserError: missing folder/files, unreadable files, keys that do not match (named, per file), or a
            folder whose own metadata contradicts its encoder (`check_consistency`).
    """
    folder = Path(folder)
    with_mono = _check_folder(folder)
    enc = _read(folder / "encoder.pth")
    params, height, width = _infer_params(folder, enc, p)
    check_consistency(folder, params, height, width)
    model = build_model(params, height, width, with_mono=with_mono)
    _load_module(model.encoder, enc, folder / "encoder.pth")
    for name in ("depth", "pose_encoder", "pose", *(("mono_encoder", "mono_depth") if with_mono else ())):
        _load_module(getattr(model, name), _read(folder / f"{name}.pth"), folder / f"{name}.pth")
    return model
