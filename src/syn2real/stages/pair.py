"""`syn2real pair`: translate the daytime train frames (centres and context) to synthetic night / rain.

Writes `<out>/<condition>/<relative image path, .png>` at the network resolution and `<out>/manifest.csv`
(`condition, image, paired`), as one atomic folder.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import cv2
import pandas as pd
from tqdm import tqdm

from syn2real.augment import Translator
from syn2real.augment.factory import make_translator
from syn2real.config import DATASETS, load_params, default_params_path
from syn2real.data.frames import FRAME_COLUMN, load_index, read_rgb, resize
from syn2real.data.paired import MANIFEST_COLUMNS, paired_relpath
from syn2real.errors import DataError
from syn2real.io import atomic_path


def day_frames(train: pd.DataFrame) -> list[str]:
    """Every frame a daytime train sample references (centre and context), each once, sorted."""
    day = train[train["condition"] == "day"]
    return sorted(set().union(*(day[c] for c in FRAME_COLUMN.values())))


def dataset_conditions(index_dir: Path) -> set[str]:
    """Conditions present in any split of the dataset (from meta.json counts)."""
    meta = json.loads((index_dir / "meta.json").read_text())
    return {c for per_split in meta["counts"].values() for c in per_split}


def translate_all(translator: Translator, root: Path, frames: list[str], conditions: list[str],
                  size: tuple[int, int], out: Path) -> pd.DataFrame:
    """Write every frame x condition under `out`; returns the manifest."""
    rows = []
    for rel in tqdm(frames, desc="pair", unit="frame", file=sys.stderr, mininterval=2.0):
        day = resize(read_rgb(root / rel), *size)
        for condition in conditions:
            target = paired_relpath(condition, rel)
            (out / target).parent.mkdir(parents=True, exist_ok=True)
            img = translator.translate(day, condition, rel)
            if not cv2.imwrite(str(out / target), cv2.cvtColor(img, cv2.COLOR_RGB2BGR)):
                raise DataError(f"cannot write '{out / target}' (disk full or folder not writable?); free "
                                f"disk space or fix the permissions of '{out.parent}' and rerun. Nothing was "
                                f"left behind.")
            rows.append((condition, rel, target))
    return pd.DataFrame(rows, columns=list(MANIFEST_COLUMNS))


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="syn2real pair", description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", required=True, choices=DATASETS)
    parser.add_argument("--index", required=True, type=Path, help="split output, data/index/<ds>")
    parser.add_argument("--out", required=True, type=Path, help="paired folder, data/paired/<ds>")
    parser.add_argument("--params", default=default_params_path())
    args = parser.parse_args(argv)
    params = load_params(args.params)
    pair, size = params["pair"], (params["data"].height, params["data"].width)
    train, root = load_index(args.index, "train")
    present = dataset_conditions(args.index)
    conditions = [c for c in pair.conditions if c in present]
    for c in sorted(set(pair.conditions) - set(conditions)):
        print(f"syn2real pair: warning: {args.dataset} has no real '{c}' images; skipping synthetic {c}.",
              file=sys.stderr)
    frames = day_frames(train)
    if not frames:
        raise DataError(f"the train split of '{args.index}' has no daytime samples to translate; check "
                        f"'split.fractions.{args.dataset}' and the world's condition shares.")
    translator = make_translator(pair, root, train, conditions, size)
    start = time.perf_counter()
    with atomic_path(args.out, directory=True) as tmp:
        manifest = translate_all(translator, root, frames, conditions, size, tmp)
        manifest.to_csv(tmp / "manifest.csv", index=False)
    seconds = time.perf_counter() - start
    print(f"{args.dataset}: {len(frames)} day frames -> {conditions} with '{pair.translator}' in {seconds:.1f} s "
          f"({len(frames) / max(seconds, 1e-9):.1f} frames/s) -> {args.out}")
    return 0
