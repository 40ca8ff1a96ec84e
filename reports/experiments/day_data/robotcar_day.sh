#!/usr/bin/env bash
# The default RobotCar-like day model (params.yaml as committed), for calibrating the RobotCar-like night on
# the paired oracle (reports/experiments/calibration/oracle_scores.py). EXP: scratch folder.
set -euo pipefail
EXP=${EXP:?set EXP}
export DVC_NO_ANALYTICS=1
[ -f "$EXP/raw/robotcar/frames.csv" ] || syn2real generate --dataset robotcar --out "$EXP/raw/robotcar"
[ -f "$EXP/index/robotcar/train.csv" ] || syn2real split --dataset robotcar --raw "$EXP/raw/robotcar" --out "$EXP/index/robotcar"
/usr/bin/time -v syn2real train_day --dataset robotcar --index "$EXP/index/robotcar" --out "$EXP/models/robotcar/day" \
  --plots "$EXP/models/robotcar/day.tsv" --state-dir "$EXP/state/robotcar-day" --no-progress
