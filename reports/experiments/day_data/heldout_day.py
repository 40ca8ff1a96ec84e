"""Experiment driver (not part of the project): an index whose val split is extra daytime scenes of no split.

`extra_day.py` appends the samples of scenes 100+ (past the preset's scenes and its oracle scenes) to a copy
of an index's train.csv. This writes an index folder whose `val.csv` holds exactly those appended samples, so
`diagnose.py score --index <out>` scores a day model on 36 unseen daytime scenes instead of val's 4.
No test image is involved; the extra scenes belong to no split of the default DAG.

    python heldout_day.py --index $W/index --extended $W/index_extra --out $W/heldday
"""
import argparse
import shutil
from pathlib import Path

import pandas as pd

parser = argparse.ArgumentParser()
parser.add_argument("--index", type=Path, required=True, help="the world's own index (split as committed)")
parser.add_argument("--extended", type=Path, required=True, help="the same index after extra_day.py")
parser.add_argument("--out", type=Path, required=True)
args = parser.parse_args()

own = pd.read_csv(args.index / "train.csv")
extended = pd.read_csv(args.extended / "train.csv")
assert extended.iloc[:len(own)]["scene"].equals(own["scene"]), "--extended must start with --index's train rows"
extra = extended.iloc[len(own):]
args.out.mkdir(parents=True, exist_ok=True)
for name in ("meta.json", "train.csv", "test.csv"):
    shutil.copy(args.index / name, args.out / name)
extra.to_csv(args.out / "val.csv", index=False)
print(f"{extra['scene'].nunique()} scenes, {len(extra)} samples "
      f"({(extra['condition'] == 'day').sum()} day) -> {args.out / 'val.csv'}")
