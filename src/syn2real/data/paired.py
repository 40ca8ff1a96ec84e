"""Synthetic pairs (`data/paired/<ds>/`, written by the `pair` stage) and the SA mix of day / night / rain.

Layout: `<paired>/<condition>/<relative image path with suffix .png>` plus `manifest.csv` with columns
`condition, image, paired` (`image` relative to the dataset root, `paired` relative to the paired folder).
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Mapping, Sequence

import pandas as pd

from syn2real.config import DataParams
from syn2real.data.frames import FRAME_COLUMN
from syn2real.errors import DataError

if TYPE_CHECKING:  # torch only where a dataset is built, so `pair` (manifest helpers) starts without it
    import torch

    from syn2real.data.dataset import DepthDataset

MANIFEST_COLUMNS = ("condition", "image", "paired")
_FIX = "run `dvc repro pair` (or `syn2real pair --dataset <ds> --index data/index/<ds> --out {paired}`)"


def paired_relpath(condition: str, image: str) -> str:
    """Where the synthetic `condition` version of `image` lives inside the paired folder."""
    return (Path(condition) / Path(image).with_suffix(".png")).as_posix()


def read_manifest(paired_dir: Path) -> pd.DataFrame:
    """`manifest.csv` of a paired folder (DataError naming the fix when it is missing)."""
    path = Path(paired_dir) / "manifest.csv"
    if not path.is_file():
        raise DataError(f"'{path}' is missing; {_FIX.format(paired=paired_dir)}.")
    table = pd.read_csv(path, dtype=str, keep_default_na=False)
    if list(table.columns) != list(MANIFEST_COLUMNS):
        raise DataError(f"'{path}' has columns {list(table.columns)}, expected {list(MANIFEST_COLUMNS)}; "
                        f"{_FIX.format(paired=paired_dir)}.")
    return table


class PairedImages:
    """`image_override` for SA: per sample, with shares `mix`, use the synthetic night/rain version.

    Each call draws one condition from the item's generator (so the choice is deterministic per seed, epoch
    and row) and swaps *all* frames of the sample; `color` stays the real daytime image, as in the authors'
    SA (md4all translation of `color_aug` only). Conditions of `mix` without synthetic images (RobotCar has
    no rain) are dropped with one warning and the remaining shares renormalised.
    """

    def __init__(self, paired_dir: str | Path, mix: Mapping[str, float]) -> None:
        self.paired_dir = Path(paired_dir)
        manifest = read_manifest(self.paired_dir)
        self.lookup = {(c, i): p for c, i, p in manifest.itertuples(index=False)}
        available = set(manifest["condition"]) | {"day"}
        dropped = sorted(c for c, w in mix.items() if w > 0 and c not in available)
        if dropped:
            warnings.warn(f"no synthetic {dropped} images in '{self.paired_dir}'; the SA mix uses only "
                          f"{sorted(available & set(mix))}.", stacklevel=2)
        shares = {c: float(w) for c, w in mix.items() if c in available and w > 0}
        if not shares:
            raise DataError(f"train_sa.mix {dict(mix)} leaves no condition with images in '{self.paired_dir}'.")
        total = sum(shares.values())
        self.shares = {c: w / total for c, w in shares.items()}

    def choose(self, gen: torch.Generator) -> str:
        """One condition drawn with probabilities `self.shares`."""
        import torch

        u, acc = torch.rand((), generator=gen).item(), 0.0
        for condition, share in self.shares.items():
            acc += share
            if u < acc:
                return condition
        return next(reversed(self.shares))

    def __call__(self, row: Mapping, gen: torch.Generator) -> tuple[str, dict[str, Path]] | None:
        condition = self.choose(gen)
        if condition == "day" or row["condition"] != "day":
            return None
        paths = {}
        for column in FRAME_COLUMN.values():
            rel = self.lookup.get((condition, row[column]))
            if rel is None:
                raise DataError(f"no synthetic {condition} version of '{row[column]}' in "
                                f"'{self.paired_dir / 'manifest.csv'}'; {_FIX.format(paired=self.paired_dir)}.")
            paths[column] = self.paired_dir / rel
        return condition, paths


def build_sa_dataset(index: pd.DataFrame, root: str | Path, paired_dir: str | Path, mix: Mapping[str, float],
                     seed: int, data: DataParams, frame_ids: Sequence[int] = (0, -1, 1)) -> DepthDataset:
    """The SA training set: daytime train samples whose student images follow `mix` (day/night/rain)."""
    day = index[index["condition"] == "day"].reset_index(drop=True)
    if day.empty:
        raise DataError("the train split has no daytime samples, so SA has nothing to translate; check "
                        "'split.fractions' and the world's condition shares in params.yaml.")
    from syn2real.data.dataset import DepthDataset

    return DepthDataset.from_params(day, root, data, train=True, seed=seed, frame_ids=frame_ids,
                                    image_override=PairedImages(paired_dir, mix))
