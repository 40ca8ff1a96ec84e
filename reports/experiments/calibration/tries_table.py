"""One markdown row per `try.sh` try of a tries folder: the night override and what both instruments read
(README.md here, section 4). With `--sa`, also the SA model's synthetic-vs-real gap on the oracle (the
`sa_<try>.json` files that oracle_scores.py wrote with the SA weights).

usage: tries_table.py <tries dir> [--sa] [try ...]    (default: every try, in the order given or by file time)
"""
import json
import sys
from pathlib import Path

import pandas as pd
import yaml


def night_of(params: Path, dataset: str) -> dict:
    return yaml.safe_load(params.read_text())["world"]["presets"][dataset]["physics"].get("night", {})


def override(params: Path, dataset: str) -> str:
    """The try's night knobs that differ from the committed params.yaml (run from the repository root)."""
    committed, night = night_of(Path("params.yaml"), dataset), night_of(params, dataset)
    return ", ".join(f"{k} {v}" for k, v in night.items() if committed.get(k) != v) or "(committed)"


def row(tries: Path, name: str, sa: bool) -> str:
    meta = json.loads((tries / f"r_{name}" / "index" / "meta.json").read_text())
    dataset = meta["dataset"]
    oracle = json.loads((tries / f"o_{name}.json").read_text())
    scenes = pd.read_csv(tries / f"m_{name}.tsv", sep="\t").groupby("condition")[["abs_rel", "rmse"]].mean()
    cells = [name, override(tries / f"{name}.yaml", dataset),
             f"{oracle['night']['abs_rel_real'] / oracle['day']['abs_rel']:.2f}",
             f"{scenes.abs_rel['night'] / scenes.abs_rel['day']:.2f}",
             f"{scenes.rmse['night'] / scenes.rmse['day']:.2f}"]
    if sa:
        gap = json.loads((tries / f"sa_{name}.json").read_text())["night"]
        cells.append(f"{gap['gap_pct']:+.1f} % (SE {100 * gap['abs_rel_diff_se'] / gap['abs_rel_synthetic']:.1f})")
    return "| " + " | ".join(cells) + " |"


if __name__ == "__main__":
    tries, sa = Path(sys.argv[1]), "--sa" in sys.argv
    names = [a for a in sys.argv[2:] if a != "--sa"] or [
        p.stem for p in sorted(tries.glob("*.yaml"), key=lambda p: p.stat().st_mtime)]
    head = ["try", "night override (over the preset's committed night)", "oracle night/day AbsRel",
            "scenes night/day AbsRel", "scenes night/day RMSE"] + (["SA gap at night (oracle)"] if sa else [])
    print("| " + " | ".join(head) + " |\n|" + "---|" * len(head))
    for name in names:
        print(row(tries, name, sa))
