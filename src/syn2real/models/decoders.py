"""Manydepth's DepthDecoder and PoseDecoder, with its parameter names (``decoder.*`` and ``net.*``)."""

from __future__ import annotations

from collections import OrderedDict
from typing import Sequence

import torch
import torch.nn as nn
import torch.nn.functional as F
from torch import Tensor

NUM_CH_DEC = (16, 32, 64, 128, 256)


class Conv3x3(nn.Module):
    """Reflection-padded 3x3 convolution (monodepth2 ``Conv3x3``; parameters under ``conv``).

    ``padding_mode="reflect"`` (one F.pad): on this CPU in bf16 channels-last it beat padding by two
    concatenations, 2.2x for the whole inference network and ~17 % for a training step (benchmarks/).
    """

    def __init__(self, in_channels: int, out_channels: int):
        super().__init__()
        self.conv = nn.Conv2d(in_channels, out_channels, 3, padding=1, padding_mode="reflect")

    def forward(self, x: Tensor) -> Tensor:
        return self.conv(x)


class ConvBlock(nn.Module):
    """Conv3x3 followed by ELU (monodepth2 ``ConvBlock``; parameters under ``conv.conv``)."""

    def __init__(self, in_channels: int, out_channels: int):
        super().__init__()
        self.conv = Conv3x3(in_channels, out_channels)
        self.nonlin = nn.ELU(inplace=True)

    def forward(self, x: Tensor) -> Tensor:
        return self.nonlin(self.conv(x))


class DepthDecoder(nn.Module):
    """U-Net decoder with skips and sigmoid disparities at 4 scales (Manydepth ``DepthDecoder``).

    ``decoder`` is a ModuleList in Manydepth's order: (upconv 4,0), (upconv 4,1), ..., (upconv 0,1), then
    ``dispconv`` for scales 0..3, so ``depth.pth`` keys are ``decoder.0 ... decoder.13``.
    """

    def __init__(self, num_ch_enc: Sequence[int], scales: Sequence[int] = range(4)):
        super().__init__()
        self.scales = tuple(scales)
        convs: OrderedDict[tuple, nn.Module] = OrderedDict()
        for i in range(4, -1, -1):
            ch_in = num_ch_enc[-1] if i == 4 else NUM_CH_DEC[i + 1]
            convs[("upconv", i, 0)] = ConvBlock(ch_in, NUM_CH_DEC[i])
            ch_in = NUM_CH_DEC[i] + (num_ch_enc[i - 1] if i > 0 else 0)
            convs[("upconv", i, 1)] = ConvBlock(ch_in, NUM_CH_DEC[i])
        for s in self.scales:
            convs[("dispconv", s)] = Conv3x3(NUM_CH_DEC[s], 1)
        self._index = {k: n for n, k in enumerate(convs)}
        self.decoder = nn.ModuleList(list(convs.values()))

    def _conv(self, *key) -> nn.Module:
        return self.decoder[self._index[key]]

    def forward(self, features: Sequence[Tensor]) -> dict[tuple[str, int], Tensor]:
        """Args: the encoder's 5 feature maps. Returns: {("disp", s): (B, 1, H/2^s, W/2^s)} in (0, 1), float32."""
        out = {}
        x = features[-1]
        for i in range(4, -1, -1):
            x = F.interpolate(self._conv("upconv", i, 0)(x), scale_factor=2, mode="nearest")
            if i > 0:
                x = torch.cat([x, features[i - 1]], 1)
            x = self._conv("upconv", i, 1)(x)
            if i in self.scales:
                # float32 out: losses and disp_to_depth must not run in bf16
                out[("disp", i)] = torch.sigmoid(self._conv("dispconv", i)(x).float())
        return out


class PoseDecoder(nn.Module):
    """Manydepth ``PoseDecoder(num_input_features=1, num_frames_to_predict_for=2)``: ``net.0..3``.

    Outputs are scaled by 0.01, as in Manydepth, and returned as float32.
    """

    def __init__(self, num_ch_last: int, num_frames_to_predict_for: int = 2):
        super().__init__()
        self.num_frames = num_frames_to_predict_for
        self.net = nn.ModuleList([
            nn.Conv2d(num_ch_last, 256, 1),            # squeeze
            nn.Conv2d(256, 256, 3, 1, 1),              # pose 0
            nn.Conv2d(256, 256, 3, 1, 1),              # pose 1
            nn.Conv2d(256, 6 * num_frames_to_predict_for, 1),  # pose 2
        ])

    def forward(self, last_features: Tensor) -> tuple[Tensor, Tensor]:
        """Args: the pose encoder's last feature map (B, C, h, w). Returns: axisangle, translation (B, 2, 1, 3)."""
        x = F.relu(self.net[0](last_features))
        x = F.relu(self.net[1](x))
        x = F.relu(self.net[2](x))
        x = self.net[3](x).float().mean(3).mean(2)
        x = 0.01 * x.view(-1, self.num_frames, 1, 6)
        return x[..., :3], x[..., 3:]
