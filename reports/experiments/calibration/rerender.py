"""Calibration experiment tool: re-render only the adverse scenes of one split with other physics.

Writes <out>/raw (a mirror of the generated raw folder: every file hard-linked except the re-rendered
adverse frames of the chosen split) and <out>/index (the split's index with its root pointing there), so
the day model can be evaluated on the new renders without regenerating the whole preset.

usage: rerender.py <params.yaml> <dataset> val|test <out> [conditions...]
"""
import json
import os
import shutil
import sys
from pathlib import Path

import pandas as pd

from syn2real.config import load_params, merge_physics
from syn2real.world.conditions import physics_table
from syn2real.world.dataset import _paths, _write_png
from syn2real.world.generator import plan_oracle_scenes, plan_scenes, render_plan_frame
from syn2real.world.textures import NoiseBank

params_path, dataset, split, out = sys.argv[1:5]
conditions = sys.argv[5:] or ["night", "rain"]
out = Path(out)
params = load_params(params_path)
world = params["world"]
preset = world.presets[dataset]
src_raw, src_index = Path(os.environ.get("EXP", ".cache/calibration")) / "raw" / dataset, Path(os.environ.get("EXP", ".cache/calibration")) / "index" / dataset
# Split "val": the adverse scenes of train and val. The day model never sees them (it trains on daytime frames
# only), so they are held out for it, and they are not test. The calibration index's "val" = val day + these.
# Split "test": the test split as it is (its day frames and its re-rendered adverse scenes), for reading a
# choice on test after it was committed (README.md here, sections 3-4), never for making one.
if split == "test":
    test = pd.read_csv(src_index / "test.csv")
    adverse, day = test[test["condition"].isin(conditions)], test[test["condition"] == "day"]
else:
    val = pd.read_csv(src_index / "val.csv")
    adverse = pd.concat([pd.read_csv(src_index / "train.csv"), val])
    adverse, day = adverse[adverse["condition"].isin(conditions)], val[val["condition"] == "day"]
rows = pd.concat([day, adverse])
scenes = sorted(set(adverse["scene"]))

if out.exists():
    shutil.rmtree(out)
raw = out / "raw"
for dirpath, _, files in os.walk(src_raw):
    rel = Path(dirpath).relative_to(src_raw)
    (raw / rel).mkdir(parents=True, exist_ok=True)
    for f in files:
        os.link(Path(dirpath) / f, raw / rel / f)

noise = NoiseBank(world.seed)
physics = physics_table(merge_physics(world.physics, preset.physics, f"world.presets.{dataset}.physics"))
plans = {p.name: p for p in plan_scenes(dataset, preset, world.seed, world.fps, noise, physics)}
for name in ([] if os.environ.get("ORACLE_ONLY") else scenes):
    plan = plans[name]
    for i in range(len(plan.traj.s)):
        f = render_plan_frame(plan, i, plan.condition, world.seed, dataset, preset.lidar_beams)
        image = raw / _paths(f)[0]
        image.unlink()  # a hard link: replace, never write through it
        _write_png(image, f.rgb)

# The paired oracle's adverse renders too (dedicated scenes, no split).
oracle = pd.read_csv(src_raw / "oracle.csv")
oplans = {p.name: p for p in plan_oracle_scenes(dataset, preset, world.seed, world.fps, noise,
                                                world.oracle_frames, physics)}
for r in oracle[oracle["condition"].isin(conditions)].itertuples():
    f = render_plan_frame(oplans[r.scene], int(r.frame), r.condition, world.seed, dataset, preset.lidar_beams)
    (raw / r.image).unlink()
    _write_png(raw / r.image, f.rgb)

index = out / "index"
shutil.copytree(src_index, index)
rows.to_csv(index / f"{split}.csv", index=False)
meta = json.loads((index / "meta.json").read_text())
meta["root"] = str(raw)
(index / "meta.json").write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")
print(f"re-rendered {len(scenes)} scenes ({', '.join(conditions)}) of {dataset}/{split} -> {out}")
