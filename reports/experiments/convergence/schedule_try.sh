#!/usr/bin/env bash
# Section 7: RA with an lr schedule (warm-up over the first WARMUP steps, linear decay over the last DECAY share of
# the steps to TO x lr) against the constant lr, paired: the same seed, SA init (sa-cv of that seed) and data order.
# Both RA runs are trained here, with the probe on (2 batches, a record only). Scores on the VAL split only
# (multi-frame), never test.
#   RUN=<clone where `dvc repro train_sa@nuscenes-sa-cv-s2 ...` ran for the SEEDS> EXP=<scratch> \
#       WARMUP=10 DECAY=0.5 TO=0.1 SEEDS="1 2 3 4" VARIANTS="ra-full" bash schedule_try.sh
set -euo pipefail
: "${RUN:?clone}" "${EXP:?scratch folder}" "${WARMUP:?steps}" "${DECAY:?share}" "${TO:?factor}"
export DVC_NO_ANALYTICS=1
cd "$RUN"
mkdir -p "$EXP/metrics"
tag="w$WARMUP-d$DECAY-to$TO"
for config in constant "$tag"; do
    params="$EXP/params-$config.yaml"
    cp params.yaml "$params"
    syn2real params seeds --params "$params" > /dev/null
    schedule="{warmup_steps: 0, decay_share: 0.0, decay_to: 1.0}"
    [ "$config" = constant ] || schedule="{warmup_steps: $WARMUP, decay_share: $DECAY, decay_to: $TO}"
    syn2real params use --params "$params" --set "train_ra.convergence.probe_batches=2" \
        --set "train_ra.schedule=$schedule" > /dev/null
done
for seed in ${SEEDS:-1}; do
    suffix=""; [ "$seed" = 1 ] || suffix="-s$seed"
    for variant in ${VARIANTS:-ra-full}; do
        for config in constant "$tag"; do
            name="$variant$suffix-$config"
            out="$EXP/models/$name"
            [ -f "$out/train.json" ] || syn2real train_ra --variant "$variant" --dataset nuscenes \
                --index data/index/nuscenes --day models/nuscenes/day --sa "models/nuscenes/sa-cv$suffix" \
                --view "data/checked/train_ra/nuscenes-$variant" --params "$EXP/params-$config.yaml" --out "$out" \
                --plots "$EXP/$name.tsv" --state-dir "$EXP/state/$name" --seed "$seed" --no-progress
            [ -f "$EXP/metrics/$name.json" ] || syn2real evaluate --test nuscenes --split val --weights "$out" \
                --frames multi --out "$EXP/metrics/$name.json" > /dev/null
        done
    done
done
python - "$EXP" <<'PY'
import glob, json, os, sys
exp = sys.argv[1]
print("run\tval_day_abs_rel\tval_night_abs_rel\tval_rain_abs_rel\tloss_status\tloss_change\tloss_half_width\t"
      "probe_change\tprobe_spread\tprobe_lag1")
for path in sorted(glob.glob(f"{exp}/metrics/*.json")):
    name = os.path.basename(path)[:-5]
    m = json.load(open(path))
    block = json.load(open(f"{exp}/models/{name}/train.json"))["convergence"]
    c, p = block["checks"][0], block["probe"]
    print(f"{name}\t{m['day']['abs_rel']:.4f}\t{m['night']['abs_rel']:.4f}\t{m['rain']['abs_rel']:.4f}\t{c['status']}\t"
          f"{c['value']:.4f}\t{c['half_width']:.4f}\t{p['change']:.4f}\t{p['spread']:.4f}\t{p['lag1_autocorrelation']:.2f}")
PY
