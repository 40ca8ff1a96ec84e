#!/usr/bin/env bash
# Section 6: the probe on longer runs. Trains one SA or RA variant of seed 1 for EPOCHS epochs with the probe on
# (PROBE fixed batches, default 2; nothing is evaluated) and prints the loss check and the probe record.
#   RUN=<a clone where the seed-1 nuScenes-like chain ran> EXP=<scratch> STAGE=sa VARIANT=sa-ld EPOCHS=12 bash probe.sh
#   RUN=... EXP=... STAGE=ra VARIANT=ra-full EPOCHS=3 bash probe.sh      # RA from that clone's sa-cv
set -euo pipefail
: "${RUN:?clone holding models/nuscenes/day, sa-cv and data/paired/nuscenes}" "${EXP:?scratch folder}"
: "${STAGE:?sa | ra}" "${VARIANT:?e.g. sa-ld | ra-full}" "${EPOCHS:?epochs (SA 47 steps each, RA 92)}"
export DVC_NO_ANALYTICS=1
cd "$RUN"
mkdir -p "$EXP"
params="$EXP/params-$VARIANT.yaml"
cp params.yaml "$params"
syn2real params seeds --params "$params" > /dev/null   # no replicates: one seed, train.seed
syn2real params use --params "$params" --set "train_$STAGE.epochs=$EPOCHS" \
    --set "train_$STAGE.convergence.probe_batches=${PROBE:-2}" > /dev/null
out="$EXP/models/$VARIANT-e$EPOCHS"
common=(--variant "$VARIANT" --dataset nuscenes --index data/index/nuscenes --day models/nuscenes/day
        --params "$params" --out "$out" --plots "$EXP/$VARIANT-e$EPOCHS.tsv"
        --state-dir "$EXP/state/$VARIANT-e$EPOCHS" --no-progress)
if [ ! -f "$out/train.json" ]; then
    if [ "$STAGE" = sa ]; then
        syn2real train_sa "${common[@]}" --paired data/paired/nuscenes
    else
        syn2real train_ra "${common[@]}" --sa models/nuscenes/sa-cv --view "data/checked/train_ra/nuscenes-$VARIANT"
    fi
fi
python - "$out/train.json" <<'PY'
import json, sys
block = json.load(open(sys.argv[1]))["convergence"]
check = block["checks"][0]
print(check["name"], check.get("status"), check["value"], check.get("half_width"), "|", check["note"])
print("probe", json.dumps(block.get("probe")))
PY
