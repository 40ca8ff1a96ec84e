"""What one params change reruns under `dvc repro` and what it costs, from measured stage times.

    python benchmarks/rerun_cost.py                        # one row per train_ra key (DEFAULT_PROBES)
    python benchmarks/rerun_cost.py -S train_ra.beta=2 -S train.lr=1e-4   # these changes, one row each
    python benchmarks/rerun_cost.py --times logs/stage_times.tsv          # another run's stage times

For each change: the stage instances whose tracked params change (as DVC compares them), then every stage
downstream of one whose outputs change, where `check_params` (a constant stamp) and a `train_ra_params` view
whose content stays the same (`config.ra_variant_view`) rerun without changing anything after them. The cost
is the sum of each rerun stage's last measured wall time in the stage-times log (`syn2real` appends one row per
stage run), i.e. a sequential estimate on the machine that wrote the log, plus `--per-stage-s` for what the log
does not hold: DVC's own work between stages (hashing, the lock) and the unlogged stages (check_params, the
views). A change that alters a stage's work (train_ra.epochs, a resolution) is costed at the logged work.
Writes reports/benchmarks/rerun_cost.tsv.
"""

from __future__ import annotations

import argparse
import collections
import copy
import sys
from collections.abc import Mapping
from pathlib import Path

import yaml

from syn2real.config import Params, parse_params, ra_variant_view

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import read_tsv, write_tsv  # noqa: E402

DEFAULT_PROBES = ["train_ra.beta=2.0", "train_ra.epsilon=2.0", "train_ra.kl_weight=0.001",
                  "train_ra.kl_direction=code", "train_ra.gan_weight=0.1", "train_ra.cd_weight=0.5",
                  "train_ra.cv_weight=0.5", "train_ra.pose_weight=0.5", "train_ra.denominator=code",
                  "train_ra.batch_norm=frozen", "train_ra.static_camera_p=0.0"]  # not epochs: it changes the work
# DVC's time per rerun stage outside the stage commands: `dvc exp run -S train_ra.beta=2` on the default DAG
# (2026-12-24, 2-core AMD EPYC) took 5223 s for 52 stages whose logged times add up to 4631 s.
PER_STAGE_S = 11.4
INERT = {"check_params"}  # rerun on any params change, but write the same stamp
VIEW = "train_ra_params"


def lookup(params: Mapping, dotted: str) -> object:
    """The value at a dotted key (a whole section for a section name, the whole file for ""); None where absent."""
    node: object = params
    for part in dotted.split(".") if dotted else []:
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def assign(params: Mapping, change: str) -> dict:
    """A deep copy of `params` with `key=value` set (the value parsed as YAML, as `dvc exp run -S` does)."""
    key, _, text = change.partition("=")
    out = copy.deepcopy(dict(params))
    *parents, leaf = key.split(".")
    node = out
    for part in parents:
        node = node.get(part) if isinstance(node, dict) else None
    if not isinstance(node, dict) or leaf not in node:
        raise SystemExit(f"rerun_cost: '{key}' is not a key of the params file.")
    node[leaf] = yaml.safe_load(text)
    return out


def rerun_closure(upstream: Mapping[str, set[str]], direct: set[str], inert: set[str]) -> set[str]:
    """Stages that rerun: `direct` ones, then every stage with an upstream stage that reran and is not `inert`.

    Args:
        upstream: stage -> the stages whose outputs it depends on.
        direct: stages whose own tracked params changed.
        inert: stages whose outputs stay the same bytes when they rerun.
    """
    rerun, changed = set(direct), set(direct) - inert
    grew = True
    while grew:
        grew = False
        for stage, deps in upstream.items():
            if stage not in rerun and deps & changed:
                rerun.add(stage)
                changed |= {stage} - inert
                grew = True
    return rerun


def view_unchanged(stage: str, old: Params, new: Params) -> bool:
    """Whether a `train_ra_params@<dataset>-<variant>` view writes the same content under both params."""
    item = stage.split("@", 1)[1]
    dataset = next(d for d in old.dag.train_datasets if item.startswith(f"{d}-"))
    variant = item[len(dataset) + 1:]
    return ra_variant_view(old.train_ra, variant, old.prior) == ra_variant_view(new.train_ra, variant, new.prior)


def stage_graph(root: Path) -> tuple[dict[str, set[str]], dict[str, list[str]], dict[str, list[str]]]:
    """(upstream stages, tracked params.yaml keys, output paths) of every stage instance of the DVC project; a
    stage that tracks a params file without naming keys (check_params) tracks "" (all of it)."""
    from dvc.dependency.param import ParamsDependency
    from dvc.repo import Repo
    graph = Repo(str(root)).index.graph
    upstream = {s.addressing: {d.addressing for d in graph.successors(s)} for s in graph.nodes}
    tracked = {s.addressing: [k for d in s.deps if isinstance(d, ParamsDependency) for k in d.params or [""]]
               for s in graph.nodes}
    outs = {s.addressing: [o.def_path for o in s.outs] for s in graph.nodes}
    return upstream, tracked, outs


def last_times(path: Path) -> dict[str, float]:
    """target -> wall seconds of its last successful stage run in a stage-times log."""
    return {r["target"]: float(r["wall_s"]) for r in read_tsv(path) if r["exit_code"] == "0"}


def stage_seconds(outs: list[str], times: Mapping[str, float]) -> float | None:
    """A stage's logged time: the log names its `--out` (a file, or a folder holding its outputs)."""
    return next((t for target, t in times.items() for o in outs if o == target or o.startswith(f"{target}/")),
                None)


def cost_row(change: str, old: dict, graph: tuple, times: Mapping[str, float],
             per_stage_s: float = 0.0) -> list[object]:
    upstream, tracked, outs = graph
    new = assign(old, change)
    direct = {s for s, keys in tracked.items() if any(lookup(old, k) != lookup(new, k) for k in keys)}
    views = sorted(s for s in direct if s.startswith(f"{VIEW}@"))
    typed = [parse_params(p) for p in (old, new)] if views else []
    inert = INERT | {s for s in views if view_unchanged(s, *typed)}
    rerun = rerun_closure(upstream, direct, inert)
    seconds = {s: stage_seconds(outs[s], times) for s in rerun}
    kinds = collections.Counter(s.split("@")[0] for s in rerun)
    unmeasured = sorted(s for s, t in seconds.items() if t is None and s not in inert)
    minutes = sum(t for t in seconds.values() if t is not None) / 60
    wall = minutes + len(rerun) * per_stage_s / 60
    return [change, len(rerun), ", ".join(f"{k} {n}" for k, n in sorted(kinds.items())),
            kinds.get("train_ra", 0), f"{minutes:.1f}", f"{wall:.1f}", len(unmeasured), " ".join(unmeasured[:5])]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-S", "--set", dest="changes", action="append", help="key=value (repeatable)")
    ap.add_argument("--root", type=Path, default=Path("."))
    ap.add_argument("--times", type=Path, default=Path("reports/benchmarks/stage_times.tsv"))
    ap.add_argument("--per-stage-s", type=float, default=PER_STAGE_S, help="DVC's time per rerun stage")
    args = ap.parse_args()
    old = yaml.safe_load((args.root / "params.yaml").read_text())
    graph, times = stage_graph(args.root), last_times(args.times)
    rows = [cost_row(c, old, graph, times, args.per_stage_s) for c in args.changes or DEFAULT_PROBES]
    header = ["change", "stages", "by_kind", "train_ra_runs", "stage_min", "est_wall_min", "unmeasured",
              "unmeasured_first"]
    for row in rows:
        print("\t".join(map(str, row[:6])))
    write_tsv("rerun_cost", header, rows, notes=[
        f"stages that `dvc repro` reruns after the change (benchmarks/rerun_cost.py); stage_min = sum of each "
        f"one's last measured wall time in {args.times} (sequential, that log's machine); est_wall_min adds "
        f"{args.per_stage_s:g} s per rerun stage (DVC's work and the unlogged stages); unmeasured: rerun stages "
        f"with no time there"])


if __name__ == "__main__":
    main()
