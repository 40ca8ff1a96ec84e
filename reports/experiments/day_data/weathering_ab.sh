#!/usr/bin/env bash
# world.presets.nuscenes.weathering A/B at the default schedule (README.md here, section 7): the nuScenes-like
# world rendered with weathering W, split as committed, and the day model trained with the default params
# except that key; val only (the day stage's own val check, then diagnose.py on val and the paired oracle).
# EXP: scratch folder. W: weathering in [0, 1]. THREADS: torch threads (two runs side by side: 1 each).
set -euo pipefail
EXP=${EXP:?set EXP}; W=${W:?set W}; THREADS=${THREADS:-1}
run=$EXP/w$W
export DVC_NO_ANALYTICS=1 OMP_NUM_THREADS=$THREADS
mkdir -p "$run"
python - "$run" "$W" <<'PY'
import sys, yaml
run, w = sys.argv[1:]
p = yaml.safe_load(open("params.yaml"))
p["world"]["presets"]["nuscenes"]["weathering"] = float(w)
yaml.safe_dump(p, open(f"{run}/params.yaml", "w"), sort_keys=False)
PY
[ -f "$run/raw/nuscenes/frames.csv" ] || syn2real generate --dataset nuscenes --out "$run/raw/nuscenes" \
  --params "$run/params.yaml"
[ -f "$run/index/train.csv" ] || syn2real split --dataset nuscenes --raw "$run/raw/nuscenes" --out "$run/index" \
  --params "$run/params.yaml"
/usr/bin/time -v syn2real train_day --dataset nuscenes --index "$run/index" --out "$run/day" \
  --params "$run/params.yaml" --plots "$run/day.tsv" --state-dir "$run/state" --no-progress
D=reports/experiments/day_data/diagnose.py
python $D score --index "$run/index" --params "$run/params.yaml" --weights "$run/day"
python $D oracle --raw "$run/raw/nuscenes" --params "$run/params.yaml" --weights "$run/day"
python $D photometric --index "$run/index" --params "$run/params.yaml" --weights "$run/day" --samples 100
