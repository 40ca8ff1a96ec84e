"""What the training loop needs from an objective, and a small base class that provides the plumbing.

An objective owns its networks (trainable and frozen), turns a batch into named, already weighted loss terms
(plus their sum under "loss") and writes its weights folder. The loop knows nothing about depth.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable, Protocol

import torch
from torch import nn

AUTOCAST_LOWER_PRECISION = (nn.Conv1d, nn.Conv2d, nn.Conv3d, nn.ConvTranspose2d, nn.Linear)  # autocast's low-precision ops


class Objective(Protocol):
    def trainable_parameters(self) -> Iterable[nn.Parameter]: ...
    def train_mode(self) -> None: ...
    def step(self, batch: dict) -> dict[str, torch.Tensor]: ...
    def export(self, folder: Path) -> None: ...


class ModuleObjective:
    """Base for objectives made of named modules: `self.trainable` (optimised) and `self.frozen` (eval, no grad).

    Subclasses set both dicts in `__init__` and implement `step` and `export`. Optional hooks the loop calls:
    `cast_frozen_weights(dtype)` (bf16 / fp16 runs, once, before the first step),
    `on_epoch_start(epoch)` and `after_step()` (after the optimizer step, e.g. a discriminator update).
    `extra_state()` / `load_extra_state(state)` add to what `state_dict` / `load_state_dict` save for resume.
    """

    trainable: dict[str, nn.Module]
    frozen: dict[str, nn.Module]

    def modules(self) -> dict[str, nn.Module]:
        return {**self.trainable, **{f"frozen.{k}": m for k, m in self.frozen.items()}}

    @property
    def device(self) -> torch.device:
        return next(p for m in self.modules().values() for p in m.parameters()).device

    def trainable_parameters(self) -> list[nn.Parameter]:
        return [p for m in self.trainable.values() for p in m.parameters()]

    def freeze_frozen(self) -> None:
        for m in self.frozen.values():
            m.eval()
            m.requires_grad_(False)

    def cast_frozen_weights(self, dtype: torch.dtype) -> None:
        """Cast the frozen networks' convolution and linear weights to the autocast `dtype`, once.

        Autocast caches its cast of a weight within a step only for leaf tensors that require grad, so a
        frozen network's fp32 weights would be cast again at every call (every step). Autocast runs exactly
        these layers in `dtype` anyway, so the results are bit-identical; BatchNorm keeps fp32 parameters and
        statistics. Afterwards the frozen networks must only run under autocast to `dtype`.
        """
        for m in self.frozen.values():
            for layer in m.modules():
                if isinstance(layer, AUTOCAST_LOWER_PRECISION):
                    layer.to(dtype)

    def train_mode(self) -> None:
        for m in self.trainable.values():
            m.train()
        for m in self.frozen.values():
            m.eval()  # frozen BatchNorm keeps its running statistics

    def eval_mode(self) -> None:
        """Every network in eval mode (the loop's probe loss; `train_mode` restores training)."""
        for m in self.modules().values():
            m.eval()

    def state_dict(self) -> dict[str, Any]:
        state = {name: m.state_dict() for name, m in self.trainable.items()}
        state["_extra"] = self.extra_state()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        for name, m in self.trainable.items():
            m.load_state_dict(state[name])
        self.load_extra_state(state.get("_extra", {}))

    def extra_state(self) -> dict[str, Any]:
        return {}

    def load_extra_state(self, state: dict[str, Any]) -> None:
        pass
