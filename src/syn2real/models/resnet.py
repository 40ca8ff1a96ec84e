"""ResNet backbones with Manydepth's module layout (so the state-dict keys match its checkpoints).

ImageNet weights (``model.init: imagenet``) are read only from a local file (``model.pretrained_path``); nothing
is ever downloaded.
"""

from __future__ import annotations

from pathlib import Path

import torch
import torch.nn as nn
import torchvision.models as tvm
from torch import Tensor

from syn2real.config import imagenet_missing
from syn2real.errors import UserError

NUM_CH_ENC = {18: (64, 64, 128, 256, 512), 50: (64, 256, 512, 1024, 2048)}
IMAGENET_MEAN, IMAGENET_STD = 0.45, 0.225  # Manydepth's scalar normalisation, (x - 0.45) / 0.225


def normalise(image: Tensor) -> Tensor:
    """[0, 1] image -> network input, as Manydepth ``(x - 0.45) / 0.225``."""
    return (image - IMAGENET_MEAN) / IMAGENET_STD


def load_imagenet_state(path: str | Path, num_layers: int = 18) -> dict[str, Tensor]:
    """Read a torchvision ResNet state dict from a local file.

    Raises:
        UserError: the file is missing (the message says where torchvision publishes it) or is not a ResNet
            state dict.
    """
    path = Path(path)
    if not path.is_file():
        raise UserError(imagenet_missing(path, num_layers))
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - any unreadable file is the same user error
        raise UserError(f"model.pretrained_path '{path}' is not a readable torch file ({err}).") from err
    if isinstance(state, dict) and "state_dict" in state:
        state = state["state_dict"]
    if not isinstance(state, dict) or "conv1.weight" not in state:
        raise UserError(f"model.pretrained_path '{path}' is not a torchvision ResNet state dict "
                        f"(no 'conv1.weight' key).")
    return state


def make_resnet(num_layers: int, num_input_images: int = 1, pretrained_path: str | None = None) -> tvm.ResNet:
    """A torchvision ResNet whose conv1 takes `num_input_images` stacked RGB images.

    With ImageNet weights, conv1 is repeated along its input channels and divided by `num_input_images`,
    as Manydepth's ``resnet_multiimage_input``, so a stack of identical images gives the ImageNet response.

    Args:
        num_layers: 18 or 50.
        num_input_images: 1 for depth encoders, 2 for the pose encoder.
        pretrained_path: local ImageNet state dict, or None for random (Kaiming) init.
    """
    if num_layers not in NUM_CH_ENC:
        raise UserError(f"model.num_layers = {num_layers} is not supported; choose 18 or 50.")
    net = tvm.resnet18(weights=None) if num_layers == 18 else tvm.resnet50(weights=None)
    if num_input_images > 1:
        net.conv1 = nn.Conv2d(3 * num_input_images, 64, kernel_size=7, stride=2, padding=3, bias=False)
        nn.init.kaiming_normal_(net.conv1.weight, mode="fan_out", nonlinearity="relu")
    if pretrained_path is not None:
        state = dict(load_imagenet_state(pretrained_path, num_layers))
        state["conv1.weight"] = torch.cat([state["conv1.weight"]] * num_input_images, 1) / num_input_images
        try:
            net.load_state_dict(state)
        except RuntimeError as err:
            raise UserError(f"model.pretrained_path '{pretrained_path}' does not fit a ResNet-{num_layers}: "
                            f"{err}") from err
    return net


class ResnetEncoder(nn.Module):
    """Manydepth/monodepth2 ``ResnetEncoder``: five feature maps at 1/2 ... 1/32 resolution.

    State-dict keys are ``encoder.*`` (the whole torchvision ResNet, fc included, as Manydepth saves it).
    """

    def __init__(self, num_layers: int, num_input_images: int = 1, pretrained_path: str | None = None):
        super().__init__()
        self.num_ch_enc = NUM_CH_ENC[num_layers]
        self.num_input_images = num_input_images
        self.encoder = make_resnet(num_layers, num_input_images, pretrained_path)

    def forward(self, image: Tensor) -> list[Tensor]:
        """Args: image (B, 3*num_input_images, H, W) in [0, 1]. Returns: [(B, C_i, H/2^(i+1), W/2^(i+1))]."""
        e = self.encoder
        f0 = e.relu(e.bn1(e.conv1(normalise(image))))
        f1 = e.layer1(e.maxpool(f0))
        f2 = e.layer2(f1)
        f3 = e.layer3(f2)
        return [f0, f1, f2, f3, e.layer4(f3)]
