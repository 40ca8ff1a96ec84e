#!/usr/bin/env bash
# The claims of the day-model rows, by the default's tables code, on a clone's outputs (run from its root):
# with the day models replicated (scratch/all_tables) and with their plain runs only (scratch/once_tables,
# the view of a default whose day models were trained once; the day-s<n> metrics and models left out).
set -euo pipefail
rm -rf scratch/once scratch/all_tables scratch/once_tables
for t in nuscenes drivingstereo robotcar; do
  mkdir -p scratch/once/metrics/$t
  for f in reports/metrics/$t/*; do
    case "$f" in *-day-*-s[0-9]*) continue;; esac
    ln -s "$PWD/$f" scratch/once/metrics/$t/
  done
done
for m in models/*/*; do
  case "$m" in */day-s*) continue;; esac
  mkdir -p "scratch/once/$(dirname "$m")" && ln -s "$PWD/$m" "scratch/once/$(dirname "$m")/"
done
syn2real tables --metrics reports/metrics --models models --out scratch/all_tables > scratch/all_tables.log
syn2real tables --metrics scratch/once/metrics --models scratch/once/models --out scratch/once_tables > scratch/once_tables.log
python - <<'PY'
import pandas as pd
pd.set_option("display.width", 250)
for v in ("once", "all"):
    f = pd.read_csv(f"scratch/{v}_tables/claims.csv")
    f = f[(f.verdict != "not run")]
    f.to_csv(f"scratch/claims_{v}.csv", index=False)
    print(f"--- {v}")
    print(f[["table", "baseline", "condition", "metric", "our_diff", "our_diff_pct", "ci_low", "ci_high", "n_seeds",
             "verdict", "seeds_needed", "trained_once"]].to_string(index=False))
PY
