"""Manydepth's matching encoder: a plane-sweep cost volume after ResNet layer 1, plus the paper's high-level
(layer-2) dot-product volume that L_cv distils.

The plane sweep is vectorised over depth bins: one ``grid_sample`` call samples the lookup features at all
bins (the grid is reshaped to (B, D*h, w, 2)), so there is no per-sample or per-bin Python loop. Only when
a volume would exceed ``MAX_SWEEP_ELEMENTS`` (paper resolution on a GPU) are the bins processed in chunks.

Deviations from Manydepth's ``match_features`` (all documented here, none changes a trained network):

* A bin counts as observed when its warped location is inside the border masks (``valid``), not when its
  value is non-zero. The two differ only where a feature difference is exactly 0, e.g. a perfect match.
* In ``dot`` mode the missing bins are filled with the per-pixel *minimum* similarity (the worst match),
  the analogue of Manydepth's per-pixel maximum difference. Either fill is erased by the confidence mask,
  which zeroes every pixel with a missing bin before ``reduce_conv``.
* With one lookup frame Manydepth's division by ``counts + 1e-7`` is a relative change of 1e-7; it is skipped.
"""

from __future__ import annotations

from typing import Literal

import torch
import torch.nn as nn
import torch.nn.functional as F
from torch import Tensor

from syn2real.geometry import depth_bins_sid, pixel_grid, project_depth_bins, scale_intrinsics, \
    scale_inv_intrinsics
from syn2real.models.resnet import NUM_CH_ENC, make_resnet, normalise

Mode = Literal["dot", "difference"]
EdgeMask = Literal["manydepth", "fixed", "official"]
MAX_SWEEP_ELEMENTS = 2 ** 28  # above this many warped feature values per chunk, sweep bins in chunks


def _sweep_chunk(current: Tensor, lookup: Tensor, grid: Tensor, mode: Mode) -> Tensor:
    b, d, h, w, _ = grid.shape
    warped = F.grid_sample(lookup, grid.reshape(b, d * h, w, 2), mode="bilinear", padding_mode="zeros",
                           align_corners=True).view(b, -1, d, h, w)
    cur = current.unsqueeze(2)
    if mode == "dot":
        return (warped * cur).mean(1)
    return (warped - cur).abs().mean(1)


def plane_sweep(current: Tensor, lookup: Tensor, grid: Tensor, mode: Mode) -> Tensor:
    """Per-bin similarity of current features and lookup features sampled at the bins' grids.

    Args:
        current: current-frame features, (B, C, h, w).
        lookup: lookup-frame features, (B, C, h, w).
        grid: sampling grids from :func:`syn2real.geometry.project_depth_bins`, (B, D, h, w, 2).
        mode: ``difference`` = mean over channels of |f_lookup - f_cur| (Manydepth, lower is better);
            ``dot`` = mean over channels of f_lookup * f_cur (the paper, higher is better).

    Returns:
        (B, D, h, w) float32 (computed with autocast off).
    """
    with torch.autocast(device_type=current.device.type, enabled=False):
        current, lookup, grid = current.float(), lookup.float().contiguous(), grid.float()
        b, c, d, h, w = current.shape[0], current.shape[1], *grid.shape[1:4]
        step = max(1, MAX_SWEEP_ELEMENTS // max(1, b * c * h * w))
        if step >= d:
            return _sweep_chunk(current, lookup, grid, mode)
        return torch.cat([_sweep_chunk(current, lookup, grid[:, i:i + step], mode) for i in range(0, d, step)], 1)


def valid_mask(grid: Tensor, edge: EdgeMask) -> Tensor:
    """Which (bin, pixel) samples are trusted: inside the lookup border and away from the current border.

    * ``manydepth`` (main volume): 2 <= x <= w-2, 2 <= y <= h-2, current pixels [2:-2, 2:-2].
    * ``fixed`` (high-level volume): 1 <= x <= w-2, 1 <= y <= h-2, current pixels [1:-1, 1:-1].
    * ``official``: the authors' high-level mask with H and W swapped: 1 <= x <= h-1, 1 <= y <= w-1.

    Args:
        grid: (B, D, h, w, 2) normalised sampling grids.
        edge: which mask.

    Returns:
        Bool mask (B, D, h, w).
    """
    h, w = grid.shape[2:4]
    x = (grid[..., 0] / 2 + 0.5) * (w - 1)
    y = (grid[..., 1] / 2 + 0.5) * (h - 1)
    if edge == "manydepth":
        lo, x_hi, y_hi, border = 2.0, w - 2, h - 2, 2
    elif edge == "fixed":
        lo, x_hi, y_hi, border = 1.0, w - 2, h - 2, 1
    elif edge == "official":
        lo, x_hi, y_hi, border = 1.0, h - 1, w - 1, 1
    else:
        raise ValueError(f"edge mask must be manydepth | fixed | official, got {edge!r}")
    ok = (x >= lo) & (x <= x_hi) & (y >= lo) & (y <= y_hi)
    inner = torch.zeros(h, w, dtype=torch.bool, device=grid.device)
    inner[border:h - border, border:w - border] = True
    return ok & inner


def _no_pose(T: Tensor, skip: Tensor | None) -> Tensor:
    """(B,) bool: samples whose volume is skipped (Manydepth: an all-zero pose means 'no lookup frame')."""
    none = (T == 0).flatten(1).all(1)
    return none if skip is None else none | skip.to(device=T.device, dtype=torch.bool).reshape(-1)


def match_features(current: Tensor, lookup: Tensor, T: Tensor, K: Tensor, inv_K: Tensor, bins: Tensor,
                   mode: Mode, skip: Tensor | None = None) -> tuple[Tensor, Tensor]:
    """Manydepth's low-level cost volume with missing bins filled by the worst per-pixel cost.

    Paper: Eq. (1)

    Args:
        current: current-frame features, (B, C, h, w).
        lookup: lookup-frame features, (B, C, h, w).
        T: current-to-lookup transform, (B, 4, 4).
        K: intrinsics at the feature resolution, (B, 4, 4).
        inv_K: their inverse, (B, 4, 4).
        bins: depth hypotheses, (D,).
        mode: ``difference`` | ``dot``.
        skip: (B,) bool, samples whose volume is zeroed (zero-pose augmentation), or None.

    Returns:
        ``(volume, valid)``, (B, D, h, w) float32 and bool.
    """
    h, w = current.shape[-2:]
    grid = project_depth_bins(bins, K, T, inv_K, h, w)
    valid = valid_mask(grid, "manydepth") & ~_no_pose(T, skip)[:, None, None, None]
    volume = plane_sweep(current, lookup, grid, mode)
    if mode == "difference":
        worst = torch.where(valid, volume, torch.zeros_like(volume)).amax(1, keepdim=True)
    else:
        big = torch.finfo(volume.dtype).max
        worst = torch.where(valid, volume, torch.full_like(volume, big)).amin(1, keepdim=True)
        worst = torch.where(valid.any(1, keepdim=True), worst, torch.zeros_like(worst))
    return torch.where(valid, volume, worst), valid


def high_level_volume(current: Tensor, lookup: Tensor, T: Tensor, K: Tensor, inv_K: Tensor, bins: Tensor,
                      edge: EdgeMask = "fixed") -> Tensor:
    """The authors' high-level volume: dot product of layer-2 features, zero outside the edge mask.

    Differentiable with respect to `current` (and `lookup`); no missing-bin fill, no confidence mask.

    Args:
        current: current-frame layer-2 features, (B, C, h, w).
        lookup: lookup-frame layer-2 features, (B, C, h, w).
        T: current-to-lookup transform, (B, 4, 4); an all-zero T gives a zero volume.
        K: intrinsics at this resolution (1/8), (B, 4, 4).
        inv_K: their inverse.
        bins: depth hypotheses, (D,).
        edge: ``fixed`` | ``official`` (the authors' H/W-swapped mask).

    Returns:
        (B, D, h, w) float32.
    """
    h, w = current.shape[-2:]
    grid = project_depth_bins(bins, K, T, inv_K, h, w)
    valid = valid_mask(grid, edge) & ~_no_pose(T, None)[:, None, None, None]
    return plane_sweep(current, lookup, grid, "dot") * valid


def best_bin_disparity(volume: Tensor, bins: Tensor, mode: Mode) -> Tensor:
    """1/depth of the best bin per pixel (Manydepth ``lowest_cost``): argmin cost, or argmax similarity.

    Args:
        volume: filled cost volume, (B, D, h, w).
        bins: (D,).
        mode: ``difference`` | ``dot``.

    Returns:
        (B, 1, h, w).
    """
    idx = volume.argmin(1, keepdim=True) if mode == "difference" else volume.argmax(1, keepdim=True)
    return 1.0 / bins.to(volume.dtype)[idx]


class _BackprojectBuffers(nn.Module):
    """The buffers of Manydepth's ``BackprojectDepth`` (kept only so ``encoder.pth`` has its exact keys)."""

    def __init__(self, batch: int, height: int, width: int):
        super().__init__()
        grid = pixel_grid(height, width)
        self.register_buffer("id_coords", grid[:2].reshape(2, height, width).clone())
        self.register_buffer("ones", torch.ones(batch, 1, height * width))
        self.register_buffer("pix_coords", grid.unsqueeze(0).repeat(batch, 1, 1))


class ResnetEncoderMatching(nn.Module):
    """Manydepth ``ResnetEncoderMatching`` with fixed SID bins and the high-level volume.

    Parameters and persistent buffers are exactly Manydepth's (``layer0..4``, ``backprojector.*``,
    ``prematching_conv``, ``reduce_conv``); the bins are non-persistent buffers. ``prematching_conv`` is
    defined but unused, as in Manydepth (its weights exist in every released ``encoder.pth``).
    """

    def __init__(self, num_layers: int, height: int, width: int, *, num_depth_bins: int, min_depth_bin: float,
                 max_depth_bin: float, mode: Mode, hl_num_bins: int, pretrained_path: str | None = None):
        super().__init__()
        self.num_ch_enc = NUM_CH_ENC[num_layers]
        self.height, self.width, self.mode = height, width, mode
        self.num_depth_bins, self.min_depth_bin, self.max_depth_bin = num_depth_bins, min_depth_bin, max_depth_bin
        net = make_resnet(num_layers, 1, pretrained_path)
        self.layer0 = nn.Sequential(net.conv1, net.bn1, net.relu)
        self.layer1 = nn.Sequential(net.maxpool, net.layer1)
        self.layer2, self.layer3, self.layer4 = net.layer2, net.layer3, net.layer4
        self.backprojector = _BackprojectBuffers(num_depth_bins, height // 4, width // 4)
        self.prematching_conv = nn.Sequential(nn.Conv2d(64, 16, 1), nn.ReLU(inplace=True))
        self.reduce_conv = nn.Sequential(
            nn.Conv2d(self.num_ch_enc[1] + num_depth_bins, self.num_ch_enc[1], 3, padding=1), nn.ReLU(inplace=True))
        self.register_buffer("depth_bins", depth_bins_sid(min_depth_bin, max_depth_bin, num_depth_bins),
                             persistent=False)
        self.register_buffer("hl_depth_bins", depth_bins_sid(min_depth_bin, max_depth_bin, hl_num_bins),
                             persistent=False)

    def _extract(self, image: Tensor) -> list[Tensor]:
        f0 = self.layer0(normalise(image))
        return [f0, self.layer1(f0)]

    def _reduce(self, feats: Tensor, volume: Tensor) -> Tensor:
        fmt = torch.channels_last if feats.is_contiguous(memory_format=torch.channels_last) else torch.contiguous_format
        volume = volume.to(feats.dtype).contiguous(memory_format=fmt)
        return self.reduce_conv(torch.cat([feats, volume], 1))

    def _volume(self, cur: Tensor, look: Tensor, T: Tensor, K4: Tensor, iK4: Tensor, skip: Tensor | None):
        volume, valid = match_features(cur, look, T, K4, iK4, self.depth_bins, self.mode, skip)
        confidence = valid.all(1, keepdim=True).to(volume.dtype)
        return volume, confidence

    def forward(self, image: Tensor, lookup: Tensor, T: Tensor, K: Tensor, inv_K: Tensor, *,
                zero_pose: Tensor | None = None, need_hl: bool = False,
                hl_edge_mask: Literal["fixed", "official"] = "fixed") -> dict[str, object]:
        """Encode the current frame with the cost volume against one lookup frame.

        Args:
            image: current frame (B, 3, H, W) in [0, 1].
            lookup: lookup frame (B, 3, H, W) in [0, 1].
            T: current-to-lookup transform (B, 4, 4).
            K: intrinsics at the network resolution H x W (B, 4, 4); scaled here to 1/4 and 1/8.
            inv_K: their inverse (B, 4, 4).
            zero_pose: (B,) bool, samples whose low-level volume is zeroed (Manydepth zero-pose
                augmentation); the high-level volume still uses `T`, as the authors' code.
            need_hl: also build the high-level volume (costs a no-grad reverse pass for the lookup's
                layer-2 features, as the authors' code).
            hl_edge_mask: ``fixed`` | ``official``.

        Returns:
            ``features`` (5 maps), ``cost_volume`` (B, D, H/4, W/4, masked as fed to ``reduce_conv``),
            ``confidence`` (B, 1, H/4, W/4), ``lowest_cost`` (B, 1, H/4, W/4) disparity of the best bin, and
            ``hl_cost_volume`` (B, hl_bins, H/8, W/8) when `need_hl`.
        """
        f0, f1 = self._extract(image)
        h4, w4 = f1.shape[-2:]
        sx, sy = w4 / image.shape[-1], h4 / image.shape[-2]
        K4, iK4 = scale_intrinsics(K, sx, sy), scale_inv_intrinsics(inv_K, sx, sy)
        # Manydepth builds the volume without gradient: only reduce_conv's feature input trains layer 0-1
        with torch.no_grad():
            # single-frame inference passes the current frame as its own lookup: same input, same features
            look1 = f1.detach() if lookup is image else self._extract(lookup)[1]
            volume, confidence = self._volume(f1.detach(), look1, T, K4, iK4, zero_pose)
            lowest = best_bin_disparity(volume, self.depth_bins, self.mode)
            volume = volume * confidence
        f2 = self.layer2(self._reduce(f1, volume))
        f3 = self.layer3(f2)
        out: dict[str, object] = {"features": [f0, f1, f2, f3, self.layer4(f3)], "cost_volume": volume,
                                  "confidence": confidence, "lowest_cost": lowest}
        if need_hl:
            out["hl_cost_volume"] = self._high_level(f1, look1, f2, T, K4, iK4, hl_edge_mask)
        return out

    def _high_level(self, f1: Tensor, look1: Tensor, f2: Tensor, T: Tensor, K4: Tensor, iK4: Tensor,
                    edge: EdgeMask) -> Tensor:
        with torch.no_grad():  # reverse matching: the lookup frame's own matching-aware layer-2 features
            none = _no_pose(T, None)
            eye = torch.eye(4, dtype=torch.float32, device=T.device).expand_as(T)
            T_inv = torch.linalg.inv(torch.where(none[:, None, None], eye, T.float()))
            volume, confidence = self._volume(look1, f1.detach(), T_inv, K4, iK4, none)
            look2 = self.layer2(self._reduce(look1, volume * confidence))
        sx, sy = f2.shape[-1] / f1.shape[-1], f2.shape[-2] / f1.shape[-2]
        K8, iK8 = scale_intrinsics(K4, sx, sy), scale_inv_intrinsics(iK4, sx, sy)
        return high_level_volume(f2, look2, T, K8, iK8, self.hl_depth_bins, edge)
