#!/usr/bin/env bash
# world.fps A/B at the default schedule (README.md here, section 5): the nuScenes-like world rendered at FPS,
# split as committed, and the day model trained with the default params except `world.fps`; val only.
# EXP: scratch folder. FPS: camera frame rate. THREADS: torch threads (two runs side by side: 1 each).
# EPOCHS / FREEZE (optional): train_day.epochs / freeze_teacher_epoch instead of the defaults; TAG names the run.
set -euo pipefail
EXP=${EXP:?set EXP}; FPS=${FPS:?set FPS}; THREADS=${THREADS:-1}; EPOCHS=${EPOCHS:-}; FREEZE=${FREEZE:-}
run=$EXP/fps$FPS; tag=${TAG:-day}
export DVC_NO_ANALYTICS=1 OMP_NUM_THREADS=$THREADS
mkdir -p "$run"
python - "$run" "$tag" "$FPS" "$EPOCHS" "$FREEZE" <<'PY'
import sys, yaml
run, tag, fps, epochs, freeze = sys.argv[1:]
p = yaml.safe_load(open("params.yaml"))
p["world"]["fps"] = float(fps)
yaml.safe_dump(p, open(f"{run}/params.yaml", "w"), sort_keys=False)  # the world's params
p["train_day"].update({k: int(v) for k, v in (("epochs", epochs), ("freeze_teacher_epoch", freeze)) if v})
yaml.safe_dump(p, open(f"{run}/params_{tag}.yaml", "w"), sort_keys=False)
PY
[ -f "$run/raw/nuscenes/frames.csv" ] || syn2real generate --dataset nuscenes --out "$run/raw/nuscenes" --params "$run/params.yaml"
[ -f "$run/index/train.csv" ] || syn2real split --dataset nuscenes --raw "$run/raw/nuscenes" --out "$run/index" --params "$run/params.yaml"
/usr/bin/time -v syn2real train_day --dataset nuscenes --index "$run/index" --out "$run/$tag" \
  --params "$run/params_$tag.yaml" --plots "$run/$tag.tsv" --state-dir "$run/state_$tag" --no-progress
