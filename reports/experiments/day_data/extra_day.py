"""Experiment driver (not part of the project): add daytime *training* scenes to a split nuScenes-like world.

Renders `--scenes` extra day scenes of the preset (scene indices from `--first`, past the preset's own scenes
and its paired-oracle scenes, so no existing scene changes) into the raw folder, and appends their samples
to the index's train.csv only. val.csv and test.csv are untouched, so val numbers stay comparable with the
default world's.

    python extra_day.py --raw $EXP/raw/nuscenes --index $EXP/index/nuscenes --scenes 36 --first 100
"""
import argparse
from pathlib import Path

import pandas as pd

from syn2real.config import load_params, merge_physics
from syn2real.data import index as index_lib
from syn2real.world.conditions import physics_table
from syn2real.world.dataset import _paths, _row, _write_png, encode_depth
from syn2real.world.generator import iter_frames, plan_scene
from syn2real.world.textures import NoiseBank

parser = argparse.ArgumentParser()
parser.add_argument("--raw", type=Path, required=True)
parser.add_argument("--index", type=Path, required=True)
parser.add_argument("--scenes", type=int, required=True)
parser.add_argument("--first", type=int, default=100)
parser.add_argument("--params", default="params.yaml")
args = parser.parse_args()

params = load_params(args.params)
world, split = params["world"], params["split"]
name = "nuscenes"
preset = world.presets[name]
physics = physics_table(merge_physics(world.physics, preset.physics, f"world.presets.{name}.physics"))
noise = NoiseBank(world.seed)
assert args.first >= preset.scenes + 10, "extra scenes must not overlap the preset's or the oracle's scenes"
plans = [plan_scene(name, preset, world.seed, world.fps, noise, args.first + k, "day", physics)
         for k in range(args.scenes)]
rows = []
for f in iter_frames(plans, world.seed, name, preset.lidar_beams):
    image, depth, lidar = _paths(f)
    _write_png(args.raw / image, f.rgb)
    _write_png(args.raw / depth, encode_depth(f.depth))
    _write_png(args.raw / lidar, encode_depth(f.lidar))
    rows.append(_row(f, image, depth, lidar))
frames = pd.DataFrame(rows).astype({"scene": str, "condition": str})
for column in ("time_s", "fx", "fy", "cx", "cy"):
    frames[column] = frames[column].astype(float)
frames.to_csv(args.raw / "extra_frames.csv", index=False)
samples = index_lib.build_samples(frames, index_lib.GT_COLUMN[name])
samples = samples[samples["speed_mps"] >= split.min_speed_mps]
train = pd.read_csv(args.index / "train.csv")
before = len(train)
train = pd.concat([train, samples], ignore_index=True)
train.to_csv(args.index / "train.csv", index=False)
print(f"{len(plans)} extra day scenes, {len(frames)} frames: train {before} -> {len(train)} samples "
      f"({(train['condition'] == 'day').sum()} day)")
