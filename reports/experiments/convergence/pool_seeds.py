"""Pool run.sh folders of different seeds into the layout the tables stage reads, for a claims table over seeds.

    python pool_seeds.py --exp <EXP of SEED=1> <EXP of SEED=2> ... --out <POOL>
    python ../test_size/extra_test.py claims --metrics <POOL>/metrics --models <POOL>/models \
        --params <POOL>/params.yaml --out <POOL>/claims

The first folder's seed (its params.yaml `train.seed`) is the plain-named run, each other folder's runs become
the ``-s<seed>`` replicates, exactly as `dvc repro` names them (README "Seeds"): its test metrics
(``metrics/nuscenes/nuscenes-<run>-multi<tag>.{json,tsv}``) and train.json files are linked, not copied, and
the pooled params.yaml is the first folder's with the other seeds as `dag` replicates. The day model is shared
by every seed (one day model and prior, as in the default DAG), so only the first folder's evaluation of it is
used. The folders must differ only in `train.seed`: anything else would pool different experiments.
"""

from __future__ import annotations

import argparse
import subprocess
from pathlib import Path

import yaml


def seed_of(exp: Path) -> int:
    return int(yaml.safe_load((exp / "params.yaml").read_text())["train"]["seed"])


def check_same_experiment(exps: list[Path]) -> None:
    """Stop unless every folder's params.yaml equals the first's outside `train.seed` and `dag`."""
    def comparable(exp: Path) -> dict:
        params = yaml.safe_load((exp / "params.yaml").read_text())
        params["train"] = {k: v for k, v in params["train"].items() if k != "seed"}
        return {k: v for k, v in params.items() if k != "dag"}
    first = comparable(exps[0])
    for exp in exps[1:]:
        if comparable(exp) != first:
            raise SystemExit(f"{exp}/params.yaml differs from {exps[0]}/params.yaml in more than train.seed: "
                             f"pooling them would mix two experiments")


def link(source: Path, target: Path) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    if target.is_symlink() or target.exists():
        target.unlink()
    target.symlink_to(source.resolve())


def pool(exps: list[Path], out: Path) -> tuple[list[int], list[str]]:
    """Link each folder's test metrics and train.json files under `out`; returns the replicate seeds and the
    runs they replicate (``nuscenes-<variant>``, as `syn2real params seeds --runs` names them)."""
    plain = seed_of(exps[0])
    replicates, runs = [], set()
    for exp in exps:
        seed = seed_of(exp)
        tag = "" if seed == plain else f"-s{seed}"
        replicates += [seed] if tag else []
        for metrics in sorted((exp / "metrics" / "nuscenes").glob("nuscenes-*-multi.*")):
            run = metrics.name[len("nuscenes-"):-len("-multi" + metrics.suffix)]
            if metrics.suffix in (".json", ".tsv") and not (tag and run == "day"):
                link(metrics, out / "metrics" / "nuscenes" / f"nuscenes-{run}-multi{tag}{metrics.suffix}")
        for train_json in sorted((exp / "models" / "nuscenes").glob("*/train.json")):
            if not (tag and train_json.parent.name == "day"):
                runs |= {f"nuscenes-{train_json.parent.name}"} if tag else set()
                link(train_json, out / "models" / "nuscenes" / f"{train_json.parent.name}{tag}" / "train.json")
    return replicates, sorted(runs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--exp", type=Path, nargs="+", required=True, help="run.sh folders, one per seed")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    seeds = [seed_of(e) for e in args.exp]
    if len(set(seeds)) != len(seeds):
        raise SystemExit(f"two folders have the same train.seed ({seeds}): pool one folder per seed")
    check_same_experiment(args.exp)
    replicates, runs = pool(args.exp, args.out)
    params = args.out / "params.yaml"
    params.write_text((args.exp[0] / "params.yaml").read_text())
    command = ["syn2real", "params", "seeds", *map(str, replicates), "--runs", *runs, "--params", str(params)]
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    print(f"{args.out}: seed {seeds[0]} plain-named, replicates {replicates} of {' '.join(runs)}")


if __name__ == "__main__":
    main()
