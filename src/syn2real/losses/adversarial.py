"""Depth-map discriminator and GAN losses for the `ra-gan` variant (supplementary, GAN vs structure prior).

The discriminator learns to tell the frozen day model's predictions on daytime images ("real") from the
student's predictions on adverse images ("fake"); the student is pushed to make its adverse-condition depth
maps look like daytime ones, the implicit counterpart of the explicit KL depth-distribution prior.
"""

from __future__ import annotations

from typing import Literal

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from syn2real.errors import UserError

GanLoss = Literal["lsgan", "nonsaturating"]
MAX_DEPTH = 80.0  # depth is normalised by the prediction range before the discriminator
LEAKY_SLOPE = 0.2  # PatchGAN convention


class DepthDiscriminator(nn.Module):
    """PatchGAN-style discriminator on depth maps: strided 4x4 convolutions, one logit per patch.

    Depth is mapped to [-1, 1] by `depth / max_depth`, so metric scale (which the velocity loss made
    meaningful) stays visible to the discriminator.

    Args:
        base_channels: channels of the first convolution; doubled at every further layer.
        num_layers: strided (x1/2) convolutions.
        max_depth: depth that maps to 1.
    """

    def __init__(self, base_channels: int = 32, num_layers: int = 3, max_depth: float = MAX_DEPTH) -> None:
        super().__init__()
        self.max_depth = max_depth
        layers: list[nn.Module] = []
        channels_in = 1
        for i in range(num_layers):
            channels_out = base_channels * 2**i
            # No normalisation layers: instance norm would hide the absolute depth level, which is
            # exactly where adverse predictions differ from daytime ones (paper Fig. 3c-d).
            layers.append(nn.Conv2d(channels_in, channels_out, 4, stride=2, padding=1))
            layers.append(nn.LeakyReLU(LEAKY_SLOPE))
            channels_in = channels_out
        layers.append(nn.Conv2d(channels_in, 1, 3, padding=1))
        self.net = nn.Sequential(*layers)

    def forward(self, depth: Tensor) -> Tensor:
        """Patch logits.

        Args:
            depth: depth maps, (B, 1, H, W), H and W divisible by 2^num_layers.

        Returns:
            Logits, (B, 1, H / 2^num_layers, W / 2^num_layers).
        """
        x = (depth / self.max_depth).clamp(0, 1) * 2 - 1
        return self.net(x)


def _check(kind: str) -> None:
    if kind not in ("lsgan", "nonsaturating"):
        raise UserError(f"unknown GAN loss '{kind}'; use 'lsgan' (least squares) or 'nonsaturating'.")


def discriminator_loss(real_logits: Tensor, fake_logits: Tensor, kind: GanLoss = "lsgan") -> Tensor:
    """Discriminator objective: real -> 1, fake -> 0.

    Compute `fake_logits` from detached student depth, so this loss trains the discriminator only.

    Args:
        real_logits: logits on day-model predictions of daytime images, any shape.
        fake_logits: logits on student predictions of adverse images, any shape.
        kind: "lsgan" (0.5 E[(D(r) - 1)^2] + 0.5 E[D(f)^2]) or "nonsaturating" (binary cross-entropy).

    Returns:
        Scalar loss.
    """
    _check(kind)
    if kind == "lsgan":
        return 0.5 * ((real_logits - 1) ** 2).mean() + 0.5 * (fake_logits**2).mean()
    real = F.binary_cross_entropy_with_logits(real_logits, torch.ones_like(real_logits))
    fake = F.binary_cross_entropy_with_logits(fake_logits, torch.zeros_like(fake_logits))
    return real + fake


def generator_loss(fake_logits: Tensor, kind: GanLoss = "lsgan") -> Tensor:
    """Student (generator) objective: make the discriminator call its adverse depth maps real.

    Args:
        fake_logits: discriminator logits on (non-detached) student predictions, any shape.
        kind: "lsgan" (0.5 E[(D(f) - 1)^2]) or "nonsaturating" (-E[log σ(D(f))]).

    Returns:
        Scalar loss.
    """
    _check(kind)
    if kind == "lsgan":
        return 0.5 * ((fake_logits - 1) ** 2).mean()
    return F.binary_cross_entropy_with_logits(fake_logits, torch.ones_like(fake_logits))
