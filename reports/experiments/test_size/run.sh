#!/usr/bin/env bash
# More night / rain test scenes for the models of a finished default run (README.md here).
#   RUN=<a clone holding a full default `dvc repro`> EXP=<scratch> bash run.sh
# N night + N rain fresh scenes (default 40 each), every nuScenes-like model of the run (each seed) evaluated
# multi-frame on them, then the claims on test + extra scenes and on the extra scenes alone.
set -euo pipefail
: "${RUN:?folder of a finished default run}" "${EXP:?scratch folder}"
N=${N:-40}
here=$(cd "$(dirname "$0")" && pwd)
export DVC_NO_ANALYTICS=1
cd "$RUN"
[ -f "$EXP/extra/index/test.csv" ] || python "$here/extra_test.py" render --out "$EXP/extra" --night "$N" --rain "$N"
mkdir -p "$EXP/metrics/nuscenes"
# Every nuScenes-like model of the run (all seeds): the claims compare their multi-frame evaluations.
for run in $(ls models/nuscenes); do
  base=$(sed -E 's/-s[0-9]+$//' <<< "$run"); tag=${run#"$base"}
  out="$EXP/metrics/nuscenes/nuscenes-$base-multi$tag.json"
  [ -f "$out" ] || syn2real evaluate --test nuscenes --split test --index "$EXP/extra/index" \
      --weights "models/nuscenes/$run" --frames multi --out "$out" | tail -4
done
python "$here/extra_test.py" merge --metrics reports/metrics --extra "$EXP/metrics" --out "$EXP/metrics_ext"
echo "== test + extra scenes"; python "$here/extra_test.py" claims --metrics "$EXP/metrics_ext" --models models --out "$EXP/claims_ext"
echo "== extra scenes alone"; python "$here/extra_test.py" claims --metrics "$EXP/metrics" --models models --out "$EXP/claims_extra_only"
for metric in abs_rel rmse; do
  echo "== $metric: test (13 scenes per adverse condition) | extra alone | test + extra"
  python "$here/extra_test.py" compare reports/tables/claims.csv "$EXP/claims_extra_only/claims.csv" \
      "$EXP/claims_ext/claims.csv" --names test extra test+extra --metric "$metric"
done
