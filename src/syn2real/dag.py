"""Both DAG runners as one comparable structure.

`dvc_graph` reads `dvc.yaml` through DVC's own index (templating and foreach expanded); `snakemake_graph`
builds Snakemake's DAG through its API. Both return ``{stage_name: Stage}`` with DVC's naming
(`split@nuscenes`, `train_sa@nuscenes-sa-cv`, ...), so `compare` can name every drift. Used by
`tests/test_dag_parity.py` and `syn2real doctor`.
"""

from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path

# How a Snakemake job's wildcards spell DVC's foreach key, per rule.
_KEY_WILDCARDS = {
    "generate": ("dataset",), "split": ("dataset",), "pair": ("dataset",), "train_day": ("dataset",),
    "prior": ("dataset",), "figures": ("dataset",), "baselines": ("dataset",),
    "train_sa": ("dataset", "variant"), "train_ra": ("dataset", "variant"),
    "evaluate": ("test", "models", "run", "frames"),
    "train_sa_seed": ("dataset", "variant", "seed"), "train_ra_seed": ("dataset", "variant", "seed"),
    "evaluate_seed": ("dataset", "run", "frames", "seed"),
}
_LOG_SUFFIX = re.compile(r"\s*2>&1\s*\|\s*tee\s+(-a\s+)?\S+\s*(?=&&|$)")


@dataclasses.dataclass(frozen=True)
class Stage:
    cmd: str
    deps: frozenset[str]
    outs: frozenset[str]
    params: frozenset[str]


def _norm_cmd(cmd: str | list[str]) -> str:
    """One command string: DVC's list form joined with '&&', Snakemake's `| tee <log>` suffixes removed."""
    if isinstance(cmd, (list, tuple)):
        cmd = " && ".join(cmd)
    return " ".join(_LOG_SUFFIX.sub(" ", cmd).split())


def _norm_path(path: str) -> str:
    return os.path.normpath(path)


def dvc_graph(root: str | Path) -> dict[str, Stage]:
    """Stages of `root/dvc.yaml`; a dep folder that holds other stages' outputs stands for those outputs."""
    from dvc.repo import Repo

    os.environ.setdefault("DVC_NO_ANALYTICS", "1")
    root = Path(root).resolve()
    with Repo(str(root)) as repo:
        raw = {}
        for stage in repo.index.stages:
            deps, params = set(), set()
            for dep in stage.deps:
                if hasattr(dep, "params"):
                    params.update(dep.params or [])
                else:
                    deps.add(_norm_path(dep.def_path))
            outs = {_norm_path(o.def_path) for o in stage.outs}
            raw[stage.name] = (stage.cmd, deps, outs, params)
    all_outs = {o for _, _, outs, _ in raw.values() for o in outs}
    graph = {}
    for name, (cmd, deps, outs, params) in raw.items():
        expanded = set()
        for dep in deps:
            inner = {o for o in all_outs if o.startswith(dep + os.sep)}
            expanded |= inner if inner and dep not in all_outs else {dep}
        graph[name] = Stage(_norm_cmd(cmd), frozenset(expanded), frozenset(outs), frozenset(params))
    return graph


def snakemake_graph(root: str | Path, target: str = "all") -> dict[str, Stage]:
    """Jobs of `root/Snakefile` needed for `target`, forced (as if nothing existed)."""
    from snakemake.api import SnakemakeApi
    from snakemake.settings.types import DAGSettings, OutputSettings, ResourceSettings

    root = Path(root).resolve()
    cwd = os.getcwd()
    os.chdir(root)
    try:
        with SnakemakeApi(OutputSettings(quiet={"all"})) as api:
            workflow_api = api.workflow(resource_settings=ResourceSettings(cores=2),
                                        snakefile=root / "Snakefile", workdir=root)
            dag_api = workflow_api.dag(dag_settings=DAGSettings(targets={target}, forceall=True))
            workflow = dag_api.workflow_api._workflow  # no public accessor for the job list in Snakemake 9
            workflow._prepare_dag(forceall=True, ignore_incomplete=True, lock_warn_only=True)
            workflow._build_dag()
            return {_job_name(job): _job_stage(job) for job in workflow.dag.jobs if job.rule.name != "all"}
    finally:
        os.chdir(cwd)


def _job_name(job) -> str:
    keys = _KEY_WILDCARDS.get(job.rule.name)
    if not keys:
        return job.rule.name
    return f"{job.rule.name}@" + "-".join(job.wildcards[k] for k in keys)


def _job_stage(job) -> Stage:
    tracked = getattr(job.params, "tracked", {}) or {}
    return Stage(_norm_cmd(job.shellcmd), frozenset(map(_norm_path, job.input)),
                 frozenset(map(_norm_path, job.output)), frozenset(tracked))


def compare(dvc: dict[str, Stage], smk: dict[str, Stage]) -> list[str]:
    """Human-readable differences; empty when the two graphs agree."""
    problems = [f"stage {n} only in dvc.yaml" for n in sorted(set(dvc) - set(smk))]
    problems += [f"stage {n} only in the Snakefile" for n in sorted(set(smk) - set(dvc))]
    for name in sorted(set(dvc) & set(smk)):
        a, b = dvc[name], smk[name]
        if a.cmd != b.cmd:
            problems.append(f"{name}: cmd differs:\n  dvc: {a.cmd}\n  smk: {b.cmd}")
        for field in ("deps", "outs", "params"):
            x, y = getattr(a, field), getattr(b, field)
            if x != y:
                problems.append(f"{name}: {field} differ: only dvc {sorted(x - y)}, only smk {sorted(y - x)}")
    return problems
