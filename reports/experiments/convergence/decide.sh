#!/usr/bin/env bash
# Section 5: do the runs the noise-aware check calls "unresolved" decide after the steps it predicted?
# Trains one SA variant of seed 1 for EPOCHS epochs (loss check only: nothing is evaluated) and prints its
# convergence block.
#   RUN=<a clone where `dvc repro train_sa@nuscenes-sa-ld` ran> EXP=<scratch> VARIANT=sa-ld EPOCHS=12 bash decide.sh
set -euo pipefail
: "${RUN:?clone holding models/nuscenes/day and data/paired/nuscenes}" "${EXP:?scratch folder}"
: "${VARIANT:?sa-ld | sa-cv | sa-feat}" "${EPOCHS:?SA epochs (47 steps each)}"
export DVC_NO_ANALYTICS=1
cd "$RUN"
mkdir -p "$EXP"
params="$EXP/params-$VARIANT.yaml"
cp params.yaml "$params"
syn2real params seeds --params "$params" > /dev/null   # no replicates: one seed, train.seed
syn2real params use --params "$params" --set "train_sa.epochs=$EPOCHS" > /dev/null
out="$EXP/models/$VARIANT-e$EPOCHS"
[ -f "$out/train.json" ] || syn2real train_sa --variant "$VARIANT" --dataset nuscenes --index data/index/nuscenes \
    --day models/nuscenes/day --paired data/paired/nuscenes --params "$params" --out "$out" \
    --plots "$EXP/$VARIANT-e$EPOCHS.tsv" --state-dir "$EXP/state/$VARIANT-e$EPOCHS" --no-progress
python -c "import json, sys; c = json.load(open(sys.argv[1]))['convergence']['checks'][0]; print(json.dumps(c, indent=1))" \
    "$out/train.json"
