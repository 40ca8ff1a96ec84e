#!/usr/bin/env bash
# Day model with more daytime training scenes at the default step budget; val only (see README.md here).
# EXP: scratch folder. EXTRA: extra day scenes. EPOCHS / STEP / FREEZE / VAL_EVERY: the schedule.
set -euo pipefail
EXP=${EXP:?set EXP}; EXTRA=${EXTRA:-36}; EPOCHS=${EPOCHS:-5}; STEP=${STEP:-3}; FREEZE=${FREEZE:-4}
VAL_EVERY=${VAL_EVERY:-1}; TAG=${TAG:-e$EPOCHS}
here=$(cd "$(dirname "$0")" && pwd)
export DVC_NO_ANALYTICS=1
mkdir -p "$EXP"
[ -f "$EXP/raw/nuscenes/frames.csv" ] || syn2real generate --dataset nuscenes --out "$EXP/raw/nuscenes"
run=$EXP/extra$EXTRA
if [ ! -f "$run/index/train.csv" ]; then
  rm -rf "$run"; mkdir -p "$run"
  syn2real split --dataset nuscenes --raw "$EXP/raw/nuscenes" --out "$run/index"
  python "$here/extra_day.py" --raw "$EXP/raw/nuscenes" --index "$run/index" --scenes "$EXTRA"
fi
python - "$run/params_$TAG.yaml" "$EPOCHS" "$STEP" "$FREEZE" "$VAL_EVERY" <<'PY'
import sys, yaml
out, epochs, step, freeze, every = sys.argv[1], *map(int, sys.argv[2:])
p = yaml.safe_load(open("params.yaml"))
p["train_day"].update(epochs=epochs, freeze_teacher_epoch=freeze)
p["train_day"]["convergence"]["val_every"] = every
p["train"]["step_size"] = step
yaml.safe_dump(p, open(out, "w"), sort_keys=False)
PY
/usr/bin/time -v syn2real train_day --dataset nuscenes --index "$run/index" --out "$run/day_$TAG" \
  --params "$run/params_$TAG.yaml" --plots "$run/day_$TAG.tsv" --state-dir "$run/state_$TAG" --no-progress
