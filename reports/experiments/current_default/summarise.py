"""Verdict counts and decided rows of several claims tables (experiment helper, not part of the project).

    python summarise.py NAME=claims.csv [NAME=claims.csv ...]

Prints, per metric, holds / fails / unresolved of each table (rows "not run" left out of the count), then every
row that some table decides, with its relative difference and verdict in each.
"""
import sys

import pandas as pd

KEYS = ["table", "claim", "condition", "metric"]
METRICS = ["abs_rel", "rmse", "abs_rel_median"]


def main() -> None:
    tables = dict(arg.split("=", 1) for arg in sys.argv[1:])
    frames = {name: pd.read_csv(path).set_index(KEYS) for name, path in tables.items()}
    print("| metric | " + " | ".join(frames) + " |\n|---|" + "---|" * len(frames))
    for metric in METRICS:
        cells = []
        for f in frames.values():
            v = f[f.index.get_level_values("metric") == metric].verdict.value_counts()
            cells.append(f"{v.get('holds', 0)} / {v.get('fails', 0)} / {v.get('unresolved', 0)}")
        print(f"| {metric} | " + " | ".join(cells) + " |")
    first = next(iter(frames.values()))
    decided = [k for k in first.index if any(f.verdict.get(k) in ("holds", "fails") for f in frames.values())]
    print("\n| claim | condition | metric | " + " | ".join(frames) + " |\n|---|---|---|" + "---|" * len(frames))
    for key in decided:
        cells = []
        for f in frames.values():
            r = f.loc[key] if key in f.index else None
            cells.append("n/a" if r is None or r.verdict == "not run" else
                         f"{r.our_diff_pct:+.1f} % [{r.ci_low:+.4f}, {r.ci_high:+.4f}] {r.verdict}")
        print(f"| {key[0]}: {key[1]} | {key[2]} | {key[3]} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
