#!/usr/bin/env bash
# RobotCar-like night physics candidates, each scored on the paired oracle (night/day AbsRel of the default
# RobotCar-like day model on the same 120 frames; no split's image). usage: robotcar_night.sh NAME key=value...
set -euo pipefail
EXP=${EXP:?set EXP}; name=$1; shift
here=$(cd "$(dirname "$0")" && pwd)
python "$here/candidate.py" "$EXP/cal/$name.yaml" robotcar night "$@"
EXP=$EXP ORACLE_ONLY=1 python "$here/../calibration/rerender.py" "$EXP/cal/$name.yaml" robotcar val "$EXP/cal/$name" night
python "$here/../calibration/oracle_scores.py" "$EXP/cal/$name.yaml" robotcar "$EXP/cal/$name/raw" \
  "$EXP/cal/$name/index" "$EXP/models/robotcar/day" "$EXP/cal/$name.json"
rm -rf "$EXP/cal/$name"
