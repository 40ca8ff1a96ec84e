#!/usr/bin/env bash
# One calibration try (README.md here, sections 3-4): a preset's night / rain physics overridden, the train +
# val adverse scenes and the oracle re-rendered, the day model scored on both instruments.
# usage: EXP=<scratch with raw/nuscenes, index/nuscenes> WEIGHTS=<day model> C=<out dir> \
#        bash try.sh NAME '<night JSON>' '<rain JSON>'      # '{}' keeps the committed physics of a condition
#        CONDITIONS="night" re-renders (and prints) only the conditions named (default: night rain);
#        DATASET=robotcar FRAMES=single: another preset (default nuscenes) and frames (default multi)
# Writes $C/NAME.yaml (params), $C/r_NAME (re-rendered raw + index), $C/m_NAME.{json,tsv,log} (scenes
# instrument: val day against the adverse scenes) and $C/o_NAME.json (paired oracle); prints both ratios.
set -euo pipefail
EXP=${EXP:?set EXP}; WEIGHTS=${WEIGHTS:?set WEIGHTS}; C=${C:?set C}
name=$1; night=$2; rain=$3; here=$(dirname "$0"); ds=${DATASET:-nuscenes}
export DVC_NO_ANALYTICS=1 EXP
mkdir -p "$C"
python - "$C/$name.yaml" "$night" "$rain" "$ds" <<'PY'
import json, sys, yaml
out, night, rain, ds = sys.argv[1:]
p = yaml.safe_load(open("params.yaml"))
phys = p["world"]["presets"][ds]["physics"]
for cond, knobs in (("night", json.loads(night)), ("rain", json.loads(rain))):
    if knobs:
        phys.setdefault(cond, {}).update(knobs)
yaml.safe_dump(p, open(out, "w"), sort_keys=False)
print(phys)
PY
python "$here/rerender.py" "$C/$name.yaml" "$ds" val "$C/r_$name" ${CONDITIONS:-night rain}
syn2real evaluate --test "$ds" --split val --weights "$WEIGHTS" --frames "${FRAMES:-multi}" --out "$C/m_$name.json" \
  --index "$C/r_$name/index" --params "$C/$name.yaml" --device cpu > "$C/m_$name.log" 2>&1
python "$here/oracle_scores.py" "$C/$name.yaml" "$ds" "$C/r_$name/raw" "$C/r_$name/index" "$WEIGHTS" \
  "$C/o_$name.json"
python - "$C/m_$name.tsv" <<'PY'
import sys
import pandas as pd
m = pd.read_csv(sys.argv[1], sep="\t").groupby("condition")[["abs_rel", "rmse"]].mean()
for c in sorted(set(m.index) - {"day"}):
    print(f"scenes {c}/day: AbsRel {m.abs_rel[c] / m.abs_rel['day']:.2f} ({m.abs_rel[c]:.4f} / "
          f"{m.abs_rel['day']:.4f}), RMSE {m.rmse[c] / m.rmse['day']:.2f}")
PY
