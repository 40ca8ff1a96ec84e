"""Depth discriminator and GAN losses of the `ra-gan` variant."""

from __future__ import annotations

import math

import pytest
import torch

from syn2real.errors import UserError
from syn2real.losses import DepthDiscriminator, discriminator_loss, generator_loss


def test_discriminator_output_shape() -> None:
    net = DepthDiscriminator(base_channels=8, num_layers=3)
    assert net(torch.full((2, 1, 32, 96), 20.0)).shape == (2, 1, 4, 12)


def test_loss_hand_values() -> None:
    ones, zeros = torch.ones(2, 1, 3, 3), torch.zeros(2, 1, 3, 3)
    assert discriminator_loss(ones, zeros).item() == 0.0
    assert discriminator_loss(zeros, zeros).item() == pytest.approx(0.5)
    assert generator_loss(ones).item() == 0.0 and generator_loss(zeros).item() == pytest.approx(0.5)
    assert discriminator_loss(zeros, zeros, "nonsaturating").item() == pytest.approx(2 * math.log(2))
    assert generator_loss(zeros, "nonsaturating").item() == pytest.approx(math.log(2))
    with pytest.raises(UserError, match="lsgan"):
        generator_loss(zeros, "wgan")


def _toy_batches(generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    rows = torch.linspace(60.0, 5.0, 32).reshape(1, 1, 32, 1).expand(4, 1, 32, 32)
    day = rows + torch.randn(4, 1, 32, 32, generator=generator)  # far at the top, near at the bottom
    adverse = torch.full((4, 1, 32, 32), 8.0) + torch.randn(4, 1, 32, 32, generator=generator)  # all near
    return day, adverse


@pytest.mark.parametrize("kind", ["lsgan", "nonsaturating"])
def test_discriminator_learns_separable_toy_data(kind: str) -> None:
    torch.manual_seed(0)
    net = DepthDiscriminator(base_channels=8, num_layers=2)
    optimiser = torch.optim.Adam(net.parameters(), lr=5e-3)
    g = torch.Generator().manual_seed(1)
    losses = []
    for _ in range(20):
        day, adverse = _toy_batches(g)
        loss = discriminator_loss(net(day), net(adverse), kind)
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
        losses.append(loss.item())
    assert losses[-1] < 0.5 * losses[0]
    day, adverse = _toy_batches(g)
    assert net(day).mean() > net(adverse).mean()  # it now tells held-out day maps from adverse ones


def test_generator_gradient_reaches_student_not_discriminator_targets() -> None:
    net = DepthDiscriminator(base_channels=8, num_layers=2)
    student = torch.full((2, 1, 16, 16), 10.0, requires_grad=True)
    day = torch.full((2, 1, 16, 16), 30.0, requires_grad=True)
    generator_loss(net(student)).backward()
    assert student.grad is not None and torch.isfinite(student.grad).all() and student.grad.abs().sum() > 0
    assert day.grad is None
