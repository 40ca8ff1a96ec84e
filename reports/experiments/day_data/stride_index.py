"""Experiment driver (not part of the project): an index whose context frames are `--stride` frames away.

The world renders at 12 Hz (nuScenes sweeps); the day model sees frames t-k, t, t+k instead of t-1, t, t+1,
i.e. a k times longer baseline between the frames it warps, as a 12/k Hz camera would. Each scene is cut into
its k phases (frames p, p+k, p+2k, ...), each phase a sequence of the project's own sample builder, so poses,
speeds and paths come from the same code as `syn2real split`. Scenes keep the split of `--like` (the 1-frame
index), so train / val / test hold the same scenes.

    python stride_index.py --raw $EXP/raw/nuscenes --like $EXP/extra36/index --stride 3 --out $EXP/stride3/index
"""
import argparse
import json
import shutil
from pathlib import Path

import pandas as pd

from syn2real.config import load_params
from syn2real.data import index as index_lib

parser = argparse.ArgumentParser()
parser.add_argument("--raw", type=Path, required=True)
parser.add_argument("--like", type=Path, required=True, help="the stride-1 index whose scene split is kept")
parser.add_argument("--stride", type=int, required=True)
parser.add_argument("--out", type=Path, required=True)
parser.add_argument("--params", default="params.yaml")
args = parser.parse_args()

split = load_params(args.params)["split"]
tables = [pd.read_csv(args.raw / name) for name in ("frames.csv", "extra_frames.csv") if (args.raw / name).is_file()]
frames = pd.concat(tables, ignore_index=True).astype({"scene": str, "condition": str})
for column in ("time_s", "fx", "fy", "cx", "cy"):
    frames[column] = frames[column].astype(float)
split_of = {}
for name in ("train", "val", "test"):
    for scene in pd.read_csv(args.like / f"{name}.csv")["scene"].unique():
        split_of[scene] = name
frames = frames[frames["scene"].isin(split_of)]
phases = []
for phase in range(args.stride):
    part = frames[frames["frame"] % args.stride == phase]
    phases.append(index_lib.build_samples(part, index_lib.GT_COLUMN["nuscenes"]))
samples = pd.concat(phases, ignore_index=True).sort_values(["scene", "frame"], kind="stable")
args.out.mkdir(parents=True, exist_ok=True)
for name in ("train", "val", "test"):
    part = samples[samples["scene"].map(split_of) == name]
    if name == "train":
        part = part[part["speed_mps"] >= split.min_speed_mps]
    part.to_csv(args.out / f"{name}.csv", index=False)
    print(f"{name}: {len(part)} samples ({(part['condition'] == 'day').sum()} day)")
shutil.copy(args.like / "meta.json", args.out / "meta.json")
meta = json.loads((args.out / "meta.json").read_text())
meta["stride"] = args.stride
(args.out / "meta.json").write_text(json.dumps(meta, indent=2))
