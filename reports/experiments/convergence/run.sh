#!/usr/bin/env bash
# Longer SA / RA schedules for the nuScenes-like Table 4 chain (README.md here): does training closer to a
# loss plateau change the claims? Calls the stage commands directly, so only the runs under study train.
#   RUN=<a clone where `dvc repro prior@nuscenes` ran> EXP=<scratch> bash run.sh
#   SA_EPOCHS=9 RA_EPOCHS=3 SEED=1 (defaults); ONLY='^sa-(ld|cv)$' trains and evaluates just the runs it matches
# Every run is evaluated multi-frame on val (for any choice) and on test (for the claims); then the claims of
# the tables stage are computed from the test metrics of these runs and the day model.
set -euo pipefail
: "${RUN:?folder holding models/nuscenes/day and data/prior/nuscenes}" "${EXP:?scratch folder}"
SA_EPOCHS=${SA_EPOCHS:-9} RA_EPOCHS=${RA_EPOCHS:-3} SEED=${SEED:-1}
here=$(cd "$(dirname "$0")" && pwd)
export DVC_NO_ANALYTICS=1
cd "$RUN"
mkdir -p "$EXP/metrics/nuscenes" "$EXP/val" "$EXP/models/nuscenes" "$EXP/plots"
cp params.yaml "$EXP/params.yaml"
# Replicates dropped first: a replicate tag may not repeat train.seed (SEED=2 would clash with the -s2 runs).
syn2real params seeds --params "$EXP/params.yaml" > /dev/null   # no replicates: one seed, $SEED
syn2real params use --params "$EXP/params.yaml" --set "train_sa.epochs=$SA_EPOCHS" --set "train_ra.epochs=$RA_EPOCHS" \
    --set "train.seed=$SEED" > /dev/null

evaluate() {  # evaluate RUN: multi-frame metrics of $EXP/models/RUN on val and test
  local run=$1 split
  for split in val test; do
    local out="$EXP/$([ $split = test ] && echo metrics/nuscenes || echo val)/nuscenes-$run-multi.json"
    [ -f "$out" ] || syn2real evaluate --test nuscenes --split "$split" --weights "$EXP/models/nuscenes/$run" --frames multi \
        --params "$EXP/params.yaml" --out "$out" | tail -4
  done
}

train() {  # train STAGE VARIANT ARGS...: one run into $EXP/models/VARIANT (skipped when it exists)
  local stage=$1 variant=$2; shift 2
  [[ "$variant" =~ ${ONLY:-.} ]] || return 0
  if [ ! -f "$EXP/models/nuscenes/$variant/train.json" ]; then
    echo "$(date -u +%FT%TZ) start $stage $variant"
    syn2real "$stage" --variant "$variant" --dataset nuscenes --index data/index/nuscenes --day models/nuscenes/day \
        --params "$EXP/params.yaml" --out "$EXP/models/nuscenes/$variant" --plots "$EXP/plots/$variant.tsv" \
        --state-dir "$EXP/state/$variant" --no-progress "$@"
    rm -rf "$EXP/state/$variant"
    echo "$(date -u +%FT%TZ) done $stage $variant"
  fi
  evaluate "$variant"
}

claims() {  # the claims of what has been evaluated so far (rows of runs not yet there: "not run")
  python "$here/../test_size/extra_test.py" claims --metrics "$EXP/metrics" --models "$EXP/models" \
      --params "$EXP/params.yaml" --out "$EXP/claims"
}

[ -d "$EXP/models/nuscenes/day" ] || cp -r models/nuscenes/day "$EXP/models/nuscenes/day"
evaluate day
# The RA chain first (sa-cv -> ra-plain -> ra-cr -> ra-full), sa-feat last: only the L_feat rows need it.
for variant in sa-ld sa-cv; do
  train train_sa "$variant" --paired data/paired/nuscenes
done
for variant in ra-plain ra-cr ra-full; do
  [[ "$variant" =~ ${ONLY:-.} ]] || continue
  syn2real params view --variant "$variant" --prior data/prior/nuscenes/dist_day.tsv --params "$EXP/params.yaml" \
      --out "$EXP/view/$variant" > /dev/null
  train train_ra "$variant" --sa "$EXP/models/nuscenes/sa-cv" --view "$EXP/view/$variant"
done
claims
train train_sa sa-feat --paired data/paired/nuscenes
claims
