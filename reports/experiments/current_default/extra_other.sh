#!/usr/bin/env bash
# More RobotCar-like (day, night) and DrivingStereo-like (rain, fog) test scenes for the models the claims compare.
#   RUN=<a clone holding a finished default run> EXP=<the scratch folder of ../test_size/run.sh> bash extra_other.sh
# Renders RC day + RC night RobotCar-like scenes and DS rain + DS fog DrivingStereo-like ones (scene indices from
# 1000, past every preset's own and oracle scenes), evaluates every seed of the day model, md4all (sa-ld) and ours
# (ra-full) single-frame on them, merges them with the test split's per-image tables and with the nuScenes-like
# extra scenes of run.sh ($EXP/metrics/nuscenes, if there), and computes the claims as the tables stage does.
set -euo pipefail
: "${RUN:?folder of a finished default run}" "${EXP:?scratch folder}"
RC=${RC:-36} DS=${DS:-66}
tools=$(cd "$(dirname "$0")/../test_size" && pwd)
export DVC_NO_ANALYTICS=1
cd "$RUN"
[ -f "$EXP/extra_robotcar/index/test.csv" ] || python "$tools/extra_test.py" render --preset robotcar \
    --out "$EXP/extra_robotcar" --day "$RC" --night "$RC"
[ -f "$EXP/extra_drivingstereo/index/test.csv" ] || python "$tools/extra_test.py" render --preset drivingstereo \
    --out "$EXP/extra_drivingstereo" --rain "$DS" --fog "$DS"
for test in robotcar drivingstereo; do
  mkdir -p "$EXP/metrics/$test"
  for tsv in reports/metrics/"$test"/*-{day,sa-ld,ra-full}-single*.tsv; do
    name=$(basename "$tsv" .tsv)                      # <models>-<run>-single<tag>
    models=${name%%-*}; rest=${name#*-}; run=${rest%-single*}; tag=${rest#*-single}
    out="$EXP/metrics/$test/$name.json"
    [ -f "$out" ] || syn2real evaluate --test "$test" --split test --index "$EXP/extra_$test/index" \
        --weights "models/$models/$run$tag" --frames single --out "$out" | tail -3
  done
done
python "$tools/extra_test.py" merge --metrics reports/metrics --extra "$EXP/metrics" --out "$EXP/metrics_all"
echo "== test + every extra scene"; python "$tools/extra_test.py" claims --metrics "$EXP/metrics_all" --models models \
    --out "$EXP/claims_all"
