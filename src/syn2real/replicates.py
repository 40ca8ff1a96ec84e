"""Seed replicates as entries of the dag run tables, so dvc.yaml defines each stage once.

A replicate of the run ``<ds>-<variant>`` at seed ``s`` is the entry ``<ds>-<variant>-s<s>: {dataset, variant,
tag: -s<s>}`` of ``dag.sa_runs`` / ``dag.ra_runs`` (folder ``models/<ds>/<variant>-s<s>``), and each
plain evaluation of that run gets a copy with ``tag: -s<s>`` (metrics file ``...-<frames>-s<s>.json``). The
day model and the prior are shared by every seed. DVC expands one `foreach` per stage kind over these tables;
it has no way to form "plain runs and their seed product" from a seed list by itself, so
`syn2real params seeds 2 3` writes the entries (``with_seeds``) instead of a runner deriving them.
"""

from __future__ import annotations

from typing import Any, Iterable, Mapping, Sequence

RUN_TABLES = ("sa_runs", "ra_runs")
TABLES = (*RUN_TABLES, "evals")
Tables = dict[str, dict[str, dict[str, Any]]]


def seed_tag(seed: int) -> str:
    return f"-s{seed}"


def replicated_runs(dag: Mapping[str, Any]) -> list[str]:
    """Names of the plain runs (``<ds>-<variant>``) that have at least one seed replicate, in table order."""
    found = {f"{r['dataset']}-{r['variant']}" for t in RUN_TABLES for r in dag[t].values() if r["tag"]}
    return [name for t in RUN_TABLES for name, r in dag[t].items() if not r["tag"] and name in found]


def _with_init(dag: Mapping[str, Any], runs: Iterable[str], init_from: str) -> list[str]:
    """`runs` plus the SA run each replicated RA run starts from (train_ra.init_from on its dataset)."""
    wanted = list(dict.fromkeys(runs))
    unknown = [n for n in wanted if not any(n in dag[t] and not dag[t][n]["tag"] for t in RUN_TABLES)]
    if unknown:
        plain = [n for t in RUN_TABLES for n, r in dag[t].items() if not r["tag"]]
        raise ValueError(f"--runs names {unknown}, which are not plain runs of dag.sa_runs / dag.ra_runs; "
                         f"choose from {plain}.")
    starts = [f"{dag['ra_runs'][n]['dataset']}-{init_from}" for n in wanted if n in dag["ra_runs"]]
    return list(dict.fromkeys([*starts, *wanted]))


def with_seeds(dag: Mapping[str, Any], seeds: Sequence[int], runs: Iterable[str], init_from: str) -> Tables:
    """The run tables with exactly `seeds` replicated for the plain `runs` (and the SA runs their RA runs
    start from) and every other replicate dropped; plain entries stay as they are, replicates follow them.

    Args:
        dag: the raw ``dag`` section (``sa_runs``, ``ra_runs``, ``evals``: name -> entry).
        seeds: replicate seeds; empty drops every replicate.
        runs: plain run names (``<ds>-<variant>``) to replicate.
        init_from: ``train_ra.init_from``.
    """
    chosen = _with_init(dag, runs, init_from)
    out: Tables = {t: {n: dict(e) for n, e in dag[t].items() if not e["tag"]} for t in TABLES}
    for seed in seeds:
        tag = seed_tag(seed)
        for table in RUN_TABLES:
            for name, entry in list(out[table].items()):
                if name in chosen and not entry["tag"]:
                    out[table][f"{name}{tag}"] = {**entry, "tag": tag}
        for name, ev in list(out["evals"].items()):
            if not ev["tag"] and f"{ev['models']}-{ev['run']}" in chosen:
                out["evals"][f"{name}{tag}"] = {**ev, "tag": tag}
    return out
