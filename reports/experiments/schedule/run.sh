#!/bin/bash
# The schedule experiment, as run on 2026-12-13 (see README.md here). It calls the stage commands directly,
# so that only the SA / RA runs under study are trained (a `dvc exp run --temp -S train_sa.epochs=6
# -S train_ra.epochs=3` also retrains and evaluates every other SA / RA run of both datasets).
# Needs the committed default run (models/nuscenes/day, sa-cv, data/prior/nuscenes) and, for seeds 2 and 3,
# the replicate models of dag.replicates.seeds=[2, 3] (models/nuscenes/day-s2, sa-cv-s2, ...).
# usage: bash reports/experiments/schedule/run.sh [OUT]   (default OUT: .cache/experiments/schedule)
#        SEEDS="2" ONLY='^ra3-' bash reports/experiments/schedule/run.sh   (a subset: seeds, run-name regex)
set -euo pipefail
export DVC_NO_ANALYTICS=1
OUT=${1:-.cache/experiments/schedule}
HERE=$(dirname "$0")
mkdir -p "$OUT"

params() {  # params() NAME KEY=VALUE...: a copy of params.yaml with the overrides
  local name=$1; shift
  cp params.yaml "$OUT/$name.params.yaml"
  syn2real params use --params "$OUT/$name.params.yaml" $(printf -- '--set %s ' "$@") > /dev/null
}

train_eval() {  # train_eval NAME STAGE VARIANT SEED ARGS...: train one run, evaluate it multi-frame on val
  local name=$1 stage=$2 variant=$3 seed=$4; shift 4
  [[ "$name" =~ ${ONLY:-.} ]] || return 0
  syn2real "$stage" --variant "$variant" --dataset nuscenes --index data/index/nuscenes --seed "$seed" \
    --params "$OUT/$name.params.yaml" --out "$OUT/$name" --plots "$OUT/$name.curve.tsv" \
    --state-dir "$OUT/$name.state" --no-progress "$@" 2> "$OUT/$name.log"
  syn2real evaluate --test nuscenes --split val --weights "$OUT/$name" --frames multi \
    --params "$OUT/$name.params.yaml" --out "$OUT/$name.json" 2>> "$OUT/$name.log"
}

for seed in ${SEEDS:-1 2 3}; do
  sfx=$([ "$seed" = 1 ] && echo "" || echo "-s$seed")
  day=models/nuscenes/day$sfx prior=data/prior/nuscenes$sfx/dist_day.tsv
  # RA 3 epochs from the default SA model (SA 2 epochs)
  params "ra3-ra-full$sfx" train_ra.epochs=3
  train_eval "ra3-ra-full$sfx" train_ra ra-full "$seed" --day "$day" --sa "models/nuscenes/sa-cv$sfx" --prior "$prior"
  # SA 6 epochs, then RA 3 epochs from it
  for variant in sa-ld sa-cv; do
    params "sa6-$variant$sfx" train_sa.epochs=6
    train_eval "sa6-$variant$sfx" train_sa "$variant" "$seed" --day "$day" --paired data/paired/nuscenes
  done
  for variant in ra-plain ra-full; do
    params "sa6ra3-$variant$sfx" train_ra.epochs=3
    train_eval "sa6ra3-$variant$sfx" train_ra "$variant" "$seed" --day "$day" --sa "$OUT/sa6-sa-cv$sfx" --prior "$prior"
  done
  # the same with frozen student BatchNorm and the code's L_cd denominator (README: both options)
  params "sa6ra3fc-ra-full$sfx" train_ra.epochs=3 train_ra.batch_norm=frozen train_ra.denominator=code
  train_eval "sa6ra3fc-ra-full$sfx" train_ra ra-full "$seed" --day "$day" --sa "$OUT/sa6-sa-cv$sfx" --prior "$prior"
done
if [ -z "${SEEDS:-}${ONLY:-}" ]; then  # a subset run leaves the committed summary alone
  python "$HERE/summarize.py" --runs "$OUT" --out "$HERE"
fi
