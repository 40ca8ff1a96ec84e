"""Seed replicates as entries of the dag run tables, so dvc.yaml defines each stage once.

A replicate of the run ``<ds>-<variant>`` at seed ``s`` is the entry ``<ds>-<variant>-s<s>: {dataset, variant,
tag: -s<s>}`` of ``dag.sa_runs`` / ``dag.ra_runs`` (folder ``models/<ds>/<variant>-s<s>``), and each
plain evaluation of that run gets a copy with ``tag: -s<s>`` (metrics file ``...-<frames>-s<s>.json``). Every
chain starts from the one day model and prior: a replicate of the day model (run name ``<ds>-day``), the entry
``<ds>-s<s>: {dataset, tag}`` of ``dag.day_runs`` beside the plain ``<ds>: {dataset, tag: ""}``, is a
comparator only (``models/<ds>/day-s<s>``), whose evaluations give the day-model rows their training noise.
DVC expands one `foreach` per stage kind over these tables; it has no way to form "plain runs and their seed
product" from a seed list by itself, so `syn2real params seeds 2 3` writes the entries (``with_seeds``) instead
of a runner deriving them.
"""

from __future__ import annotations

from typing import Any, Iterable, Mapping, Sequence

RUN_TABLES = ("sa_runs", "ra_runs")
TABLES = ("day_runs", *RUN_TABLES, "evals")
DAY = "day"
Tables = dict[str, dict[str, dict[str, Any]]]


def seed_tag(seed: int) -> str:
    return f"-s{seed}"


def day_run(dataset: str) -> str:
    """The run name of a dataset's day model in `--runs` (its table key is the dataset itself)."""
    return f"{dataset}-{DAY}"


def replicated_runs(dag: Mapping[str, Any]) -> list[str]:
    """Names of the plain runs (``<ds>-day``, ``<ds>-<variant>``) that have at least one seed replicate, in
    table order."""
    found = {f"{r['dataset']}-{r['variant']}" for t in RUN_TABLES for r in dag[t].values() if r["tag"]}
    found |= {day_run(r["dataset"]) for r in dag["day_runs"].values() if r["tag"]}
    return [name for name in plain_runs(dag) if name in found]


def plain_runs(dag: Mapping[str, Any]) -> list[str]:
    """Every run a replicate can be made of, in table order: the day models, the plain SA and RA runs."""
    days = [day_run(r["dataset"]) for r in dag["day_runs"].values() if not r["tag"]]
    return [*days, *(n for t in RUN_TABLES for n, r in dag[t].items() if not r["tag"])]


def _with_init(dag: Mapping[str, Any], runs: Iterable[str], init_from: str) -> list[str]:
    """`runs` plus the SA run each replicated RA run starts from (train_ra.init_from on its dataset)."""
    wanted, plain = list(dict.fromkeys(runs)), plain_runs(dag)
    unknown = [n for n in wanted if n not in plain]
    if unknown:
        raise ValueError(f"--runs names {unknown}, which are neither day models (<dataset>-day) nor plain runs "
                         f"of dag.sa_runs / dag.ra_runs; choose from {plain}.")
    starts = [f"{dag['ra_runs'][n]['dataset']}-{init_from}" for n in wanted if n in dag["ra_runs"]]
    return list(dict.fromkeys([*starts, *wanted]))


def with_seeds(dag: Mapping[str, Any], seeds: Sequence[int], runs: Iterable[str], init_from: str) -> Tables:
    """The run tables with exactly `seeds` replicated for the plain `runs` (and the SA runs their RA runs
    start from) and every other replicate dropped; plain entries stay as they are, replicates follow them.

    Args:
        dag: the raw ``dag`` section (``day_runs``, ``sa_runs``, ``ra_runs``, ``evals``: name -> entry).
        seeds: replicate seeds; empty drops every replicate.
        runs: plain run names (``<ds>-day``, ``<ds>-<variant>``) to replicate.
        init_from: ``train_ra.init_from``.
    """
    chosen = _with_init(dag, runs, init_from)
    out: Tables = {t: {n: dict(e) for n, e in dag[t].items() if not e["tag"]} for t in TABLES}
    days = [r["dataset"] for r in dag["day_runs"].values() if not r["tag"] and day_run(r["dataset"]) in chosen]
    for seed in seeds:
        tag = seed_tag(seed)
        out["day_runs"].update({f"{ds}{tag}": {"dataset": ds, "tag": tag} for ds in days})
        for table in RUN_TABLES:
            for name, entry in list(out[table].items()):
                if name in chosen and not entry["tag"]:
                    out[table][f"{name}{tag}"] = {**entry, "tag": tag}
        for name, ev in list(out["evals"].items()):
            if not ev["tag"] and f"{ev['models']}-{ev['run']}" in chosen:
                out["evals"][f"{name}{tag}"] = {**ev, "tag": tag}
    return out
