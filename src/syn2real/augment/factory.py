"""The translator Phi_aug chosen by `pair.translator`, shared by stages `pair` and `figures`."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from syn2real.augment import ClassicalTranslator, ExternalTranslator, Translator
from syn2real.config import PairParams
from syn2real.data.frames import read_rgb, resize


def _load(root: Path, rels: list[str], size: tuple[int, int]) -> list[np.ndarray]:
    return [resize(read_rgb(root / rel), *size) for rel in rels]


def make_translator(params: PairParams, root: Path, train: pd.DataFrame, conditions: list[str],
                    size: tuple[int, int]) -> Translator:
    """The translator chosen by `pair.translator` (the learned one is trained here, on the train split)."""
    if params.translator == "classical":
        return ClassicalTranslator(params.seed)
    if params.translator == "external":
        return ExternalTranslator(root, params.external_root)  # md4all layout: augment.external_path
    from syn2real.augment.learned import LearnedTranslator

    day = _load(root, sorted(set(train.loc[train["condition"] == "day", "image"])), size)
    adverse = {c: _load(root, sorted(set(train.loc[train["condition"] == c, "image"])), size)
               for c in conditions}
    return LearnedTranslator.fit(day, adverse, epochs=params.learned_epochs, size=params.learned_size,
                                 seed=params.seed)
