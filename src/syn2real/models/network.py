"""The full network set of one trained model (Manydepth + its mono teacher) behind one small API."""

from __future__ import annotations

from typing import Any, Literal

import torch
import torch.nn as nn
from torch import Tensor

from syn2real.config import NETWORK_MIN_SIDE, NETWORK_MULTIPLE, ModelParams
from syn2real.errors import UserError
from syn2real.geometry import disp_to_depth, transformation_from_parameters
from syn2real.models.decoders import DepthDecoder, PoseDecoder
from syn2real.models.matching import ResnetEncoderMatching
from syn2real.models.resnet import ResnetEncoder


class Syn2RealModel(nn.Module):
    """Manydepth's six networks; attribute names are the weights-folder file names.

    Attributes:
        encoder: ResnetEncoderMatching (multi-frame depth encoder with the cost volume).
        depth: DepthDecoder of the multi-frame network.
        pose_encoder: ResnetEncoder on 2 stacked images.
        pose: PoseDecoder.
        mono_encoder, mono_depth: the single-frame teacher, or None.
        params: the ModelParams this model was built with; height, width: network input size.
    """

    def __init__(self, p: ModelParams, height: int, width: int, *, with_mono: bool):
        super().__init__()
        self.params, self.height, self.width = p, height, width
        imagenet = p.pretrained_path if p.init == "imagenet" else None  # the config rejects a path with random
        self.encoder = ResnetEncoderMatching(
            p.num_layers, height, width, num_depth_bins=p.num_depth_bins, min_depth_bin=p.min_depth_bin,
            max_depth_bin=p.max_depth_bin, mode=p.cost_volume_mode, hl_num_bins=p.hl_num_bins,
            pretrained_path=imagenet)
        self.depth = DepthDecoder(self.encoder.num_ch_enc)
        self.pose_encoder = ResnetEncoder(p.num_layers, 2, imagenet)
        self.pose = PoseDecoder(self.pose_encoder.num_ch_enc[-1])
        self.mono_encoder = ResnetEncoder(p.num_layers, 1, imagenet) if with_mono else None
        self.mono_depth = DepthDecoder(self.mono_encoder.num_ch_enc) if with_mono else None

    def _with_depth(self, out: dict[Any, Any]) -> dict[Any, Any]:
        for s in range(4):
            out[("depth", s)] = disp_to_depth(out[("disp", s)], self.params.min_depth, self.params.max_depth)[1]
        return out

    def predict_pose(self, source: Tensor, target: Tensor, *,
                     previous: bool | Tensor = True) -> tuple[Tensor, Tensor, Tensor]:
        """Relative pose between a source frame and the target (current) frame, as Manydepth.

        Paper: Eq. (2)

        Args:
            source: source frame (B, 3, H, W) in [0, 1].
            target: target/current frame (B, 3, H, W).
            previous: True (or per sample, a (B,) bool tensor) when the source precedes the target (frame -1):
                the pose net sees (source, target) and the result is inverted; False for frame +1: it sees
                (target, source). Either way ``T`` maps target points to the source frame. Stack both pairs
                along the batch with a bool tensor to run them in one call.

        Returns:
            ``(axisangle, translation, T)``: raw decoder outputs (B, 2, 1, 3) (x0.01 scaled) and T (B, 4, 4).
        """
        if isinstance(previous, bool):
            first, second = (source, target) if previous else (target, source)
        else:
            sel = previous.to(device=source.device, dtype=torch.bool).reshape(-1, 1, 1, 1)
            first, second = torch.where(sel, source, target), torch.where(sel, target, source)
        axisangle, translation = self.pose(self.pose_encoder(torch.cat([first, second], 1))[-1])
        T = transformation_from_parameters(axisangle[:, 0], translation[:, 0], invert=previous)
        return axisangle, translation, T

    def forward_multi(self, image: Tensor, lookup: Tensor, T_lookup: Tensor, K: Tensor, inv_K: Tensor, *,
                      zero_pose: Tensor | None = None, static_camera: Tensor | None = None, need_hl: bool = False,
                      hl_edge_mask: Literal["fixed", "official"] = "fixed") -> dict[Any, Any]:
        """Multi-frame depth of `image` matched against `lookup` (frame -1).

        Paper: Eq. (3)

        Args:
            image: current frame (B, 3, H, W) in [0, 1].
            lookup: lookup frame (B, 3, H, W) in [0, 1].
            T_lookup: current-to-lookup transform (B, 4, 4), e.g. ``predict_pose(lookup, image)[2]``.
            K: intrinsics at network resolution (B, 4, 4). inv_K: their inverse.
            zero_pose: (B,) bool, Manydepth's zero-pose augmentation (low-level volume zeroed).
            static_camera: (B,) bool, Manydepth's static-camera augmentation (lookup := current frame).
            need_hl: also return the high-level volume. hl_edge_mask: ``fixed`` | ``official``.

        Returns:
            ``("disp", s)`` (B, 1, H/2^s, W/2^s) sigmoid outputs and ``("depth", s)`` metres for s = 0..3 (float32),
            ``features``, ``cost_volume``, ``confidence``, ``lowest_cost`` (see ResnetEncoderMatching.forward),
            and ``hl_cost_volume`` (B, hl_num_bins, H/8, W/8) when `need_hl`.
        """
        if static_camera is not None:
            lookup = torch.where(static_camera.to(torch.bool).reshape(-1, 1, 1, 1), image, lookup)
        out = self.encoder(image, lookup, T_lookup, K, inv_K, zero_pose=zero_pose, need_hl=need_hl,
                           hl_edge_mask=hl_edge_mask)
        out.update(self.depth(out["features"]))
        return self._with_depth(out)

    def forward_mono(self, image: Tensor) -> dict[Any, Any]:
        """Single-frame teacher: ``("disp", s)``, ``("depth", s)`` for s = 0..3 and ``features``."""
        if self.mono_encoder is None or self.mono_depth is None:
            raise UserError("this model has no mono network (its weights folder has no mono_encoder.pth / "
                            "mono_depth.pth); evaluate it with --frames single or multi.")
        features = self.mono_encoder(image)
        out: dict[Any, Any] = {"features": features}
        out.update(self.mono_depth(features))
        return self._with_depth(out)


def build_model(p: ModelParams, height: int, width: int, *, with_mono: bool) -> Syn2RealModel:
    """Build the network set for inputs of `height` x `width` (multiples of 32, at least 64).

    Raises:
        UserError: a size that is not a multiple of 32, or an empty depth-bin range.
    """
    if height % NETWORK_MULTIPLE or width % NETWORK_MULTIPLE or min(height, width) < NETWORK_MIN_SIDE:
        raise UserError(f"network input {height}x{width} must be a multiple of 32 and at least 64 in both sides "
                        f"(ResNet downsamples 5 times and the decoder reflect-pads the 1/32 map); fix data.height / "
                        f"data.width.")
    if not p.min_depth_bin < p.max_depth_bin or not p.min_depth < p.max_depth:
        raise UserError(f"model.min_depth_bin ({p.min_depth_bin}) must be < model.max_depth_bin "
                        f"({p.max_depth_bin}) and model.min_depth ({p.min_depth}) < model.max_depth "
                        f"({p.max_depth}).")
    return Syn2RealModel(p, height, width, with_mono=with_mono)
