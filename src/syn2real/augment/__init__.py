"""Phi_aug translators: daytime RGB -> synthetic night / rain (the paper's ForkGAN role).

Every translator maps `(image, condition, key) -> image`, with `image` a uint8 (H, W, 3) RGB array at the
network resolution and `key` the image's path relative to the dataset root (it seeds per-image noise and
locates external files). Translators see only the daytime RGB image: never depth, never light positions.
"""

from __future__ import annotations

import zlib
from pathlib import Path
from typing import Protocol

import numpy as np

from syn2real.augment import classical
from syn2real.errors import DataError

CONDITIONS = ("night", "rain")


class Translator(Protocol):
    def translate(self, image: np.ndarray, condition: str, key: str) -> np.ndarray:
        """uint8 (H, W, 3) daytime RGB -> uint8 (H, W, 3) synthetic `condition` RGB."""


def to_float(image: np.ndarray) -> np.ndarray:
    return image.astype(np.float32) / 255.0


def to_uint8(image: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(image * 255.0), 0, 255).astype(np.uint8)


class ClassicalTranslator:
    """Image-space day -> night / rain (`syn2real.augment.classical`), deterministic from `seed`.

    The noise of each image depends only on (seed, condition, key), so the output is the same whatever the
    order or the subset of frames translated.
    """

    def __init__(self, seed: int) -> None:
        self.seed = int(seed)

    def translate(self, image: np.ndarray, condition: str, key: str) -> np.ndarray:
        if condition not in classical.TRANSLATIONS:
            raise DataError(f"the classical translator has no '{condition}'; set 'pair.conditions' to a subset "
                            f"of {sorted(classical.TRANSLATIONS)}.")
        rng = np.random.default_rng([self.seed, CONDITIONS.index(condition), zlib.crc32(key.encode())])
        return to_uint8(classical.TRANSLATIONS[condition](to_float(image), rng))


class ExternalTranslator:
    """Already-translated images in md4all's layout: `<root>/<condition>/<original relative path>`.

    `root` is `pair.external_root` (relative to the dataset root unless absolute), e.g. nuScenes'
    `trainval/translated/night/samples/CAM_FRONT/<name>.jpg`. Images are resized to the daytime size.
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    def path(self, condition: str, key: str) -> Path:
        return self.root / condition / key

    def translate(self, image: np.ndarray, condition: str, key: str) -> np.ndarray:
        from syn2real.data.dataset import read_rgb, resize

        path = self.path(condition, key)
        if not path.is_file():
            raise DataError(f"translated image '{path}' is missing; put md4all's translations under "
                            f"'{self.root}/{{night,rain}}/<original relative path>' or set 'pair.translator' "
                            f"to classical.")
        return resize(read_rgb(path), image.shape[0], image.shape[1])
