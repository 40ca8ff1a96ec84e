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
from syn2real.config import TRANSLATED
from syn2real.errors import DataError

CONDITIONS = TRANSLATED  # the conditions pair.conditions may name


class Translator(Protocol):
    def translate(self, image: np.ndarray, condition: str, key: str) -> np.ndarray:
        """uint8 (H, W, 3) daytime RGB -> uint8 (H, W, 3) synthetic `condition` RGB.

        Paper: Eq. (5)
        """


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


# nuScenes version folders (md4all layout `<root>/trainval/v1.0-trainval/`) that start the index paths.
NUSCENES_VERSION_FOLDERS = ("trainval", "mini", "test")


def external_path(dataset_root: str | Path, external_root: str | Path, condition: str, key: str) -> Path:
    """Where md4all keeps the translated `condition` version of the image at index path `key`.

    md4all opens `join(<translation root>/<condition>, <file name relative to the devkit dataroot>)`, and its
    nuScenes translation root lives inside the version folder: `<root>/trainval/translated/night/samples/...`.
    Our nuScenes index paths start with that version folder (`trainval/samples/...`), so it is moved in front
    of `external_root`; every other key (RobotCar `<scene>/stereo/left/<ts>.png`) is used as it is. An absolute
    `external_root` stays absolute (then it is md4all's `LOAD.*_TRANSLATION_PATH` without the condition).

    Args:
        dataset_root: the dataset root (`data.roots.<ds>`), which index paths are relative to.
        external_root: `pair.external_root`, e.g. `translated`.
        condition: `night` | `rain`.
        key: index image path relative to `dataset_root`.
    """
    head, _, rest = key.partition("/")
    base, rel = Path(dataset_root), key
    if head in NUSCENES_VERSION_FOLDERS and rest:
        base, rel = base / head, rest
    return base / external_root / condition / rel


class ExternalTranslator:
    """Already-translated images (md4all's ForkGAN outputs) in md4all's layout (see `external_path`).

    nuScenes `<root>/trainval/translated/{night,rain}/samples/CAM_FRONT/<name>.jpg` for the index path
    `trainval/samples/CAM_FRONT/<name>.jpg` (sweeps likewise); RobotCar `<root>/translated/night/<rel>`.
    With `external_root` left empty, `root` (or, for nuScenes keys, `root/<version folder>`) holds
    `{night,rain}/...` directly. Images are resized to the daytime size.
    """

    def __init__(self, root: str | Path, external_root: str | Path = "") -> None:
        self.root, self.external_root = Path(root), Path(external_root)

    def path(self, condition: str, key: str) -> Path:
        return external_path(self.root, self.external_root, condition, key)

    def translate(self, image: np.ndarray, condition: str, key: str) -> np.ndarray:
        from syn2real.data.frames import read_rgb, resize

        path = self.path(condition, key)
        if not path.is_file():
            raise DataError(f"translated image '{path}' is missing; put md4all's {condition} translation of "
                            f"'{key}' there (layout: docs/datasets.md, 'Translated images'; sweeps used as "
                            f"context frames need one too), or set 'pair.translator' to classical.")
        return resize(read_rgb(path), image.shape[0], image.shape[1])
