"""A small unpaired translator (CycleGAN-style) standing in for ForkGAN: day <-> night, day <-> rain.

Per condition c: generators G: day -> c and F: c -> day (a tiny ResNet: 7x7 stem, two stride-2 downs, two
residual blocks, two ups), PatchGAN discriminators D_c and D_day, least-squares GAN losses (LSGAN) and the
cycle loss lambda * (|F(G(x)) - x| + |G(F(y)) - y|). Trained on random square crops of the train split's
daytime and real adverse images; applied fully-convolutionally to whole images. It sees only RGB.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

from syn2real.augment import to_float, to_uint8
from syn2real.errors import DataError

CYCLE_WEIGHT = 10.0                  # CycleGAN's lambda
LR, BETAS = 2e-4, (0.5, 0.999)       # CycleGAN's Adam settings
BATCH_SIZE = 4
WIDTH = 16                           # channels of the first generator layer (tiny on purpose: CPU budget)


def _conv(cin: int, cout: int, k: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, k, stride, k // 2, padding_mode="reflect"),
                         nn.InstanceNorm2d(cout), nn.ReLU(inplace=True))


class _Residual(nn.Module):
    def __init__(self, ch: int) -> None:
        super().__init__()
        self.body = nn.Sequential(_conv(ch, ch, 3), nn.Conv2d(ch, ch, 3, 1, 1, padding_mode="reflect"),
                                  nn.InstanceNorm2d(ch))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.body(x)


class TinyGenerator(nn.Module):
    """(B, 3, H, W) in [0, 1] -> (B, 3, H, W) in [0, 1]; H and W multiples of 4."""

    def __init__(self, width: int = WIDTH) -> None:
        super().__init__()
        w = width
        self.net = nn.Sequential(
            _conv(3, w, 7), _conv(w, 2 * w, 3, 2), _conv(2 * w, 4 * w, 3, 2), _Residual(4 * w), _Residual(4 * w),
            nn.Upsample(scale_factor=2, mode="nearest"), _conv(4 * w, 2 * w, 3),
            nn.Upsample(scale_factor=2, mode="nearest"), _conv(2 * w, w, 3),
            nn.Conv2d(w, 3, 7, 1, 3, padding_mode="reflect"))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.sigmoid(self.net(x))


class PatchDiscriminator(nn.Module):
    """(B, 3, H, W) -> (B, 1, H/4 - 1, W/4 - 1) realness scores of overlapping patches (no sigmoid: LSGAN)."""

    def __init__(self, width: int = WIDTH) -> None:
        super().__init__()
        w = width
        self.net = nn.Sequential(nn.Conv2d(3, w, 4, 2, 1), nn.LeakyReLU(0.2, inplace=True),
                                 nn.Conv2d(w, 2 * w, 4, 2, 1), nn.InstanceNorm2d(2 * w),
                                 nn.LeakyReLU(0.2, inplace=True), nn.Conv2d(2 * w, 1, 4, 1, 1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x * 2 - 1)


def lsgan_loss(scores: torch.Tensor, real: bool) -> torch.Tensor:
    """Least-squares GAN loss: mean (D(x) - 1)^2 for real targets, mean D(x)^2 for fake ones."""
    return ((scores - float(real)) ** 2).mean()


def random_crops(images: torch.Tensor, size: int, count: int, gen: torch.Generator) -> torch.Tensor:
    """`count` random (3, size, size) crops from a stack (N, 3, H, W) (images drawn with replacement)."""
    n, _, h, w = images.shape
    if h < size or w < size:
        raise DataError(f"'pair.learned_size' = {size} is larger than the images ({h}x{w}); lower it.")
    idx = torch.randint(n, (count,), generator=gen).tolist()
    ys = torch.randint(h - size + 1, (count,), generator=gen).tolist()
    xs = torch.randint(w - size + 1, (count,), generator=gen).tolist()
    return torch.stack([images[i, :, y:y + size, x:x + size] for i, y, x in zip(idx, ys, xs)])


def _stack(images: Sequence[np.ndarray]) -> torch.Tensor:
    return torch.from_numpy(np.stack([to_float(i) for i in images])).permute(0, 3, 1, 2).contiguous()


def cycle_step(nets: Mapping[str, nn.Module], opt_g: torch.optim.Optimizer, opt_d: torch.optim.Optimizer,
               x: torch.Tensor, y: torch.Tensor) -> dict[str, float]:
    """One CycleGAN update on day crops `x` and adverse crops `y` (both (B, 3, S, S))."""
    G, Fb, D_y, D_x = nets["G"], nets["F"], nets["D_adv"], nets["D_day"]
    fake_y, fake_x = G(x), Fb(y)
    adv = lsgan_loss(D_y(fake_y), True) + lsgan_loss(D_x(fake_x), True)
    cycle = (Fb(fake_y) - x).abs().mean() + (G(fake_x) - y).abs().mean()
    opt_g.zero_grad(set_to_none=True)
    (adv + CYCLE_WEIGHT * cycle).backward()
    opt_g.step()
    d_loss = 0.5 * (lsgan_loss(D_y(y), True) + lsgan_loss(D_y(fake_y.detach()), False)
                    + lsgan_loss(D_x(x), True) + lsgan_loss(D_x(fake_x.detach()), False))
    opt_d.zero_grad(set_to_none=True)
    d_loss.backward()
    opt_d.step()
    return {"adv": adv.item(), "cycle": cycle.item(), "disc": d_loss.item()}


def fit_condition(day: torch.Tensor, adverse: torch.Tensor, *, epochs: int, size: int,
                  gen: torch.Generator) -> TinyGenerator:
    """Train G: day -> adverse; returns G in eval mode.

    One epoch is one pass over the smaller domain (usually the real adverse images), which keeps the default
    (2 epochs, 64 px crops) near a minute on two CPU cores for the embedded world.
    """
    nets = {"G": TinyGenerator(), "F": TinyGenerator(), "D_adv": PatchDiscriminator(),
            "D_day": PatchDiscriminator()}
    opt_g = torch.optim.Adam([*nets["G"].parameters(), *nets["F"].parameters()], lr=LR, betas=BETAS)
    opt_d = torch.optim.Adam([*nets["D_adv"].parameters(), *nets["D_day"].parameters()], lr=LR, betas=BETAS)
    steps = epochs * math.ceil(min(len(day), len(adverse)) / BATCH_SIZE)
    for _ in range(steps):
        cycle_step(nets, opt_g, opt_d, random_crops(day, size, BATCH_SIZE, gen),
                   random_crops(adverse, size, BATCH_SIZE, gen))
    return nets["G"].eval()


class LearnedTranslator:
    """Day -> condition with one trained `TinyGenerator` per condition."""

    def __init__(self, generators: Mapping[str, TinyGenerator]) -> None:
        self.generators = dict(generators)

    @classmethod
    def fit(cls, day: Sequence[np.ndarray], adverse: Mapping[str, Sequence[np.ndarray]], *, epochs: int,
            size: int, seed: int) -> "LearnedTranslator":
        """Train on uint8 (H, W, 3) RGB images: daytime ones and real ones per adverse condition."""
        generators = {}
        with torch.random.fork_rng(devices=[]):
            for c_i, (condition, images) in enumerate(sorted(adverse.items())):
                if not len(images) or not len(day):
                    raise DataError(f"the learned translator needs daytime and real {condition} images in the "
                                    f"train split; set 'pair.translator' to classical.")
                torch.manual_seed(seed * 1000 + c_i)  # weight init; crops use their own generator
                gen = torch.Generator().manual_seed(seed * 1000 + c_i)
                generators[condition] = fit_condition(_stack(day), _stack(images), epochs=epochs, size=size,
                                                      gen=gen)
        return cls(generators)

    @torch.no_grad()
    def translate(self, image: np.ndarray, condition: str, key: str) -> np.ndarray:
        if condition not in self.generators:
            raise DataError(f"the learned translator was not trained for '{condition}'.")
        x = _stack([image])
        h, w = x.shape[-2:]
        pad_h, pad_w = (-h) % 4, (-w) % 4
        x = F.pad(x, (0, pad_w, 0, pad_h), mode="reflect") if pad_h or pad_w else x
        y = self.generators[condition](x)[..., :h, :w]
        return to_uint8(y[0].permute(1, 2, 0).numpy())
