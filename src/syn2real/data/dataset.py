"""Index rows -> Manydepth/monodepth2 batches.

Batch keys of one item (`DepthDataset[i]`; the DataLoader adds a leading batch dimension B). H x W is the
network size (`data.height` x `data.width`), scale s has size (H // 2**s, W // 2**s), s = 0..num_scales-1,
f runs over `frame_ids` (default 0, -1, +1):

- `("color", f, s)`: float32 (3, H_s, W_s) in [0, 1], the real image, never colour-jittered (teachers see it).
- `("color_aug", f, s)`: float32 (3, H_s, W_s) in [0, 1], the student's image: the same frame with the
  sample's colour jitter, or (SA, `image_override`) its synthetic night/rain version, jittered alike.
- `("K", s)`, `("inv_K", s)`: float32 (4, 4) intrinsics of scale s and their inverse.
- `"depth_gt"`: float32 (1, H_gt, W_gt) in metres at the stored GT resolution, 0 = invalid (all zeros when the
  row has no GT).
- `("relative_pose", f)` for f != 0: float32 (4, 4), points from the centre camera to camera f
  (`X_f = T @ X_0`; index columns `T_prev` / `T_next`).
- `"condition"`: str, the real condition of the sample; `"condition_aug"`: str, the condition of the
  `color_aug` images (differs only when a synthetic version was swapped in).
- `"index"`: int, the row number in the index table.

Pixel convention: the centre of pixel (u, v) is at integer coordinates (u, v), as in monodepth2's
back-projection meshgrid. Resizing a W-pixel row to W' pixels therefore maps cx to (cx + 0.5) W'/W - 0.5, and a
horizontal flip maps cx to W' - 1 - cx (the authors' `cx' = W/4 - 1 - cx`). The flip mirrors every frame and
the GT, but **not the relative pose**, exactly as the authors' code (a small inconsistency the networks see).

Augmentation (train only), drawn per item from a generator seeded by (seed, epoch, index), so batches are
identical across runs, DataLoader workers, DDP ranks and resumes: colour jitter with probability `jitter_p`
(monodepth2: one random order and one set of factors for all frames of a sample), horizontal flip with
probability `flip_p`. An image larger than the row's `height` x `width` is cropped to its top-left
`height` x `width` before resizing (RobotCar: the index declares the 1280x768 crop of the 1280x960 frames, which
drops the bonnet; K is given at the crop); a smaller image raises `DataError`, because the stored intrinsics
would no longer describe it. Synthetic override images are only resized (md4all stores them pre-cropped).
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np
import pandas as pd
import torch
import torch.nn.functional as F
import torchvision.transforms.functional as TF
from torch.utils.data import Dataset

from syn2real.config import DataParams
from syn2real.data.frames import (FRAME_COLUMN, POSE_COLUMN, crop_to_row, flip_intrinsics, read_depth,
                                  read_index_csv, read_rgb, resize, scale_intrinsics)
from syn2real.data.index import INDEX_COLUMNS, parse_matrix
from syn2real.errors import DataError, UserError

# Override hook: (row, generator) -> (condition, {frame column: image path}) or None to keep the real image.
ImageOverride = Callable[[Mapping, torch.Generator], "tuple[str, Mapping[str, Path]] | None"]


def sample_jitter(gen: torch.Generator, brightness: float, contrast: float, saturation: float,
                  hue: float) -> tuple[list[int], list[float]]:
    """torchvision ColorJitter parameters: a random order of the 4 ops and their factors."""
    order = torch.randperm(4, generator=gen).tolist()
    u = torch.rand(4, generator=gen).tolist()
    factors = [max(0.0, 1 - r) + u_i * (1 + r - max(0.0, 1 - r))
               for u_i, r in zip(u[:3], (brightness, contrast, saturation))]
    return order, factors + [(2 * u[3] - 1) * hue]


def apply_jitter(img: torch.Tensor, order: Sequence[int], factors: Sequence[float]) -> torch.Tensor:
    """Colour-jitter a (3, H, W) image in [0, 1] with fixed parameters (see `sample_jitter`)."""
    ops = (TF.adjust_brightness, TF.adjust_contrast, TF.adjust_saturation, TF.adjust_hue)
    for i in order:
        if factors[i] != (0.0 if i == 3 else 1.0):
            img = ops[i](img, factors[i])
    return img


def pyramid(img: torch.Tensor, num_scales: int) -> list[torch.Tensor]:
    """(3, H, W) -> [(3, H // 2**s, W // 2**s)] by area averaging (exact box filter at integer factors)."""
    h, w = img.shape[-2:]
    levels = [img]
    for s in range(1, num_scales):
        levels.append(F.interpolate(img[None], size=(h // 2**s, w // 2**s), mode="area")[0])
    return levels


def to_tensor(img: np.ndarray) -> torch.Tensor:
    """uint8 (H, W, 3) -> float32 (3, H, W) in [0, 1]."""
    return torch.from_numpy(np.ascontiguousarray(img)).permute(2, 0, 1).float().div_(255.0)


class DepthDataset(Dataset):
    """Index rows -> batch dicts with the keys in this module's docstring.

    Args:
        index: an index table (docs/contracts.md) or the path of one `<split>.csv`.
        root: folder the table's paths are relative to (`meta.json` root).
        height, width: network input size at scale 0.
        num_scales: number of pyramid scales.
        frame_ids: centre first, then context frames, from {0, -1, 1}.
        train: enable colour jitter and flip (evaluation gets clean, unflipped samples).
        jitter_p, brightness, contrast, saturation, hue: monodepth2 colour jitter (probability and ranges).
        flip_p: probability of a horizontal flip.
        seed: augmentation seed (combined with the epoch and the row number).
        image_override: optional hook that swaps the student's images (`color_aug`) for another version.
        gt_scale: 16-bit depth PNG value per metre.
    """

    def __init__(self, index: pd.DataFrame | str | Path, root: str | Path, *, height: int, width: int,
                 num_scales: int, frame_ids: Sequence[int] = (0, -1, 1), train: bool, jitter_p: float = 0.0,
                 brightness: float = 0.0, contrast: float = 0.0, saturation: float = 0.0, hue: float = 0.0,
                 flip_p: float = 0.0, seed: int = 0, image_override: ImageOverride | None = None,
                 gt_scale: float = 256.0) -> None:
        self.index = index if isinstance(index, pd.DataFrame) else read_index_csv(Path(index))
        missing = [c for c in INDEX_COLUMNS if c not in self.index.columns]
        if missing:
            raise DataError(f"index table lacks columns {missing}; rerun `dvc repro split`.")
        if not frame_ids or frame_ids[0] != 0 or any(f not in FRAME_COLUMN for f in frame_ids):
            raise UserError(f"frame_ids {tuple(frame_ids)} must start with 0 and use only 0, -1, 1.")
        self.root, self.frame_ids, self.train = Path(root), tuple(frame_ids), train
        self.height, self.width, self.num_scales = height, width, num_scales
        self.jitter_p, self.jitter = jitter_p, (brightness, contrast, saturation, hue)
        self.flip_p, self.seed, self.epoch = flip_p, seed, 0
        self.image_override, self.gt_scale = image_override, gt_scale

    @classmethod
    def from_params(cls, index: pd.DataFrame | str | Path, root: str | Path, data: DataParams, *, train: bool,
                    seed: int, **kwargs) -> "DepthDataset":
        """Build from the `data` params section (sizes, scales and augmentation ranges)."""
        return cls(index, root, height=data.height, width=data.width, num_scales=data.num_scales, train=train,
                   jitter_p=data.jitter_p, brightness=data.brightness, contrast=data.contrast,
                   saturation=data.saturation, hue=data.hue, flip_p=data.flip_p, seed=seed, **kwargs)

    def set_epoch(self, epoch: int) -> None:
        """Draw fresh augmentations each epoch (call before iterating, like DistributedSampler.set_epoch)."""
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return len(self.index)

    def generator(self, i: int) -> torch.Generator:
        """The item's own RNG, a pure function of (seed, epoch, i)."""
        state = np.random.SeedSequence([self.seed, self.epoch, i]).generate_state(2, dtype=np.uint32)
        return torch.Generator().manual_seed(int(state[0]) << 32 | int(state[1]))

    def _load_frame(self, rel: str, row: Mapping) -> torch.Tensor:
        path = self.root / rel
        img = crop_to_row(read_rgb(path), int(row["height"]), int(row["width"]), path)
        return to_tensor(resize(img, self.height, self.width))

    def _depth(self, row: Mapping) -> torch.Tensor:
        if not row["depth_gt"]:
            return torch.zeros(1, int(row["height"]), int(row["width"]))
        return torch.from_numpy(read_depth(self.root / row["depth_gt"], self.gt_scale))[None]

    def _intrinsics(self, row: Mapping, flip: bool) -> dict:
        out = {}
        for s in range(self.num_scales):
            hw = (self.height // 2**s, self.width // 2**s)
            K = scale_intrinsics(float(row["fx"]), float(row["fy"]), float(row["cx"]), float(row["cy"]),
                                 (int(row["height"]), int(row["width"])), hw)
            K = flip_intrinsics(K, hw[1]) if flip else K
            out[("K", s)] = torch.from_numpy(K).float()
            out[("inv_K", s)] = torch.from_numpy(np.linalg.inv(K)).float()
        return out

    def __getitem__(self, i: int) -> dict:
        row = self.index.iloc[int(i)].to_dict()
        gen = self.generator(int(i))
        flip_u, jitter_u = torch.rand(2, generator=gen).tolist()
        order, factors = sample_jitter(gen, *self.jitter)
        flip = self.train and flip_u < self.flip_p
        jitter = self.train and jitter_u < self.jitter_p
        override = self.image_override(row, gen) if self.image_override is not None else None
        item: dict = {"condition": row["condition"], "index": int(i),
                      "condition_aug": override[0] if override else row["condition"]}
        for f in self.frame_ids:
            color = self._load_frame(row[FRAME_COLUMN[f]], row)
            aug = color if override is None else to_tensor(
                resize(read_rgb(Path(override[1][FRAME_COLUMN[f]])), self.height, self.width))
            aug = apply_jitter(aug, order, factors) if jitter else aug
            for key, img in (("color", color), ("color_aug", aug)):
                img = img.flip(-1) if flip else img
                for s, level in enumerate(pyramid(img, self.num_scales)):
                    item[(key, f, s)] = level.contiguous()
            if f != 0:
                item[("relative_pose", f)] = torch.from_numpy(parse_matrix(row[POSE_COLUMN[f]])).float()
        depth = self._depth(row)
        item["depth_gt"] = depth.flip(-1) if flip else depth
        item["flipped"] = flip
        item.update(self._intrinsics(row, flip))
        return item
