"""dvc.yaml, the one description of the DAG, resolved without DVC, for the Snakefile and the parity checks.

`resolve` expands dvc.yaml's templating (`${...}`, `foreach`, `matrix`) against the params the way DVC does,
with plain YAML parsing, into ``{stage_name: Stage}`` with DVC's names (`split@nuscenes`,
`train_sa@nuscenes-sa-cv`, ...). The Snakefile builds one rule per stage kind from it (`kinds`); the parity
test compares DVC's own expansion (`dvc_graph`) and the jobs Snakemake plans (`snakemake_graph`, parsed from
`snakemake --dry-run --forceall --printshellcmds`) with `compare`. Used by tests/test_dag_parity.py and
`syn2real doctor`.
"""

from __future__ import annotations

import dataclasses
import itertools
import os
import re
import subprocess
from pathlib import Path
from typing import Any, Mapping

import yaml

_VAR = re.compile(r"\$\{\s*([^}]*?)\s*\}")
_LOG_SUFFIX = re.compile(r"\s*2>&1\s*\|\s*tee\s+(-a\s+)?\S+\s*$")
WHOLE_FILE = "params.yaml:"  # a `params: [params.yaml:]` entry: every key (only check_params has it)


@dataclasses.dataclass(frozen=True)
class Stage:
    cmd: str
    deps: frozenset[str]
    outs: frozenset[str]
    params: frozenset[str]


@dataclasses.dataclass(frozen=True)
class Instance:
    """One resolved stage: its kind (the dvc.yaml entry), its iteration item, and what it runs and tracks."""
    kind: str
    name: str
    item: Any
    cmd: str
    deps: tuple[str, ...]
    outs: tuple[str, ...]
    params: tuple[str, ...]


def lookup(expr: str, context: Mapping[str, Any]) -> Any:
    node: Any = context
    for part in filter(None, re.split(r"[.\[\]]", expr)):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


def typed(config: Any) -> Any:
    """Snakemake's config with `--config` values typed: `--config 'train_ra={beta: 5.0}'` gives the string
    '5.0' inside a mapping; YAML reads it back as the float params.yaml would hold."""
    if isinstance(config, dict):
        return {k: typed(v) for k, v in config.items()}
    if isinstance(config, list):
        return [typed(v) for v in config]
    if isinstance(config, str) and config:  # "" stays "" (a plain run's seed tag), YAML would read None
        try:
            value = yaml.safe_load(config)
        except yaml.YAMLError:
            return config
        return value if isinstance(value, (int, float, bool)) or value is None else config
    return config


def hand_down_overrides(params: dict, params_file: str | Path,
                        effective: str | Path = ".snakemake/syn2real/params.yaml") -> Path | None:
    """Make the stage commands read Snakemake's effective config when --config / --configfile changed it.

    The commands read params.yaml (they are DVC's too); without this an override would change Snakemake's
    plan but not what the stages compute. The effective params go to `effective`, whose path reaches the jobs
    through SYN2REAL_PARAMS in this process's environment (jobs inherit it). Returns that path, or None
    when the config equals `params_file` (nothing to hand down: the variable is cleared).
    """
    from syn2real.config import PARAMS_ENV, read_yaml

    if params == read_yaml(Path(params_file)):
        os.environ.pop(PARAMS_ENV, None)
        return None
    path = Path(effective)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(params, sort_keys=False))
    os.environ[PARAMS_ENV] = str(path)
    return path


def _to_str(value: Any) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)


def interpolate(value: Any, context: Mapping[str, Any]) -> Any:
    """DVC's `${a.b}` substitution: a whole-string reference keeps the value's type, others become text."""
    if isinstance(value, str):
        whole = _VAR.fullmatch(value)
        if whole:
            return lookup(whole.group(1), context)
        return _VAR.sub(lambda m: _to_str(lookup(m.group(1), context)), value)
    if isinstance(value, list):
        return [interpolate(v, context) for v in value]
    if isinstance(value, dict):
        return {interpolate(k, context): interpolate(v, context) for k, v in value.items()}
    return value


def iterations(definition: Mapping[str, Any], params: Mapping[str, Any]) -> dict[str, Any]:
    """`{key: item}` of a foreach / matrix stage (DVC's naming), `{"": None}` for a plain stage."""
    if "foreach" in definition:
        items = interpolate(definition["foreach"], params)
        return dict(items) if isinstance(items, dict) else {_to_str(i): i for i in items}
    if "matrix" in definition:
        dims = {k: interpolate(v, params) for k, v in definition["matrix"].items()}
        combos = itertools.product(*dims.values())
        return {"-".join(map(_to_str, c)): dict(zip(dims, c)) for c in combos}
    return {"": None}


def _paths(entries: list) -> list[str]:
    """Paths of an outs / metrics / plots list (entries are `path` or `{path: flags}`)."""
    return [p for e in entries or [] for p in ([e] if isinstance(e, str) else e)]


def _instance(kind: str, key: str, item: Any, body: Mapping, params: Mapping) -> Instance:
    context = {**params, "item": item, "key": key}
    cmd = interpolate(body["cmd"], context)
    outs = [p for section in ("outs", "metrics", "plots") for p in _paths(interpolate(body.get(section), context))]
    keys = [p if isinstance(p, str) else WHOLE_FILE for p in interpolate(body.get("params", []), context)]
    return Instance(kind, f"{kind}@{key}" if key else kind, item, " && ".join(cmd) if isinstance(cmd, list) else cmd,
                    tuple(interpolate(body.get("deps", []), context)), tuple(outs), tuple(keys))


def load_dvc_yaml(root: str | Path) -> dict[str, Any]:
    return yaml.safe_load((Path(root) / "dvc.yaml").read_text())


def resolve(dvc_yaml: Mapping[str, Any], params: Mapping[str, Any]) -> dict[str, Instance]:
    """Every stage of dvc.yaml for these params, deps naming a folder of other stages' outputs replaced by
    those outputs (Snakemake needs the files that make it; DVC hashes the folder, the same thing)."""
    stages = {}
    for kind, definition in dvc_yaml["stages"].items():
        body = definition.get("do", definition)
        for key, item in iterations(definition, params).items():
            inst = _instance(kind, key, item, body, params)
            stages[inst.name] = inst
    all_outs = {o for s in stages.values() for o in s.outs}
    for name, s in stages.items():
        deps = [d2 for d in s.deps for d2 in (sorted(o for o in all_outs if o.startswith(d.rstrip("/") + "/"))
                                              if d not in all_outs else []) or [d]]
        stages[name] = dataclasses.replace(s, deps=tuple(dict.fromkeys(deps)))
    return stages


def wildcard_pattern(template: str, params: Mapping[str, Any]) -> str:
    """An out template as a Snakemake pattern: `${item.dataset}` -> `{dataset}`, `${item}` / `${key}` ->
    `{item}` / `{key}`, and any other `${a.b}` (a params value) resolved."""
    def sub(m: re.Match) -> str:
        expr = m.group(1)
        if expr in ("item", "key") or expr.startswith("item."):
            return "{" + expr.split(".")[-1] + "}"
        return _to_str(lookup(expr, params))
    return _VAR.sub(sub, template)


def kind_outputs(dvc_yaml: Mapping[str, Any], params: Mapping[str, Any]) -> dict[str, list[str]]:
    """Per stage kind, its out patterns (with Snakemake wildcards) in dvc.yaml order."""
    kinds = {}
    for kind, definition in dvc_yaml["stages"].items():
        body = definition.get("do", definition)
        kinds[kind] = [wildcard_pattern(p, params) for s in ("outs", "metrics", "plots") for p in _paths(body.get(s))]
    return kinds


# ----------------------------------------------------------------------------------------------------------
# The two runners' own views, for the parity test and `syn2real doctor`


def _norm_cmd(cmd: str) -> str:
    """The Snakefile's `(<cmd>) 2>&1 | tee <log>` as the dvc.yaml command."""
    cmd = _LOG_SUFFIX.sub("", cmd.strip())
    return " ".join((cmd[1:-1] if cmd.startswith("(") and cmd.endswith(")") else cmd).split())


def dvc_graph(root: str | Path) -> dict[str, Stage]:
    """Stages as DVC itself expands dvc.yaml (through its Python API, `dvc.repo.Repo`)."""
    from dvc.repo import Repo

    os.environ.setdefault("DVC_NO_ANALYTICS", "1")
    with Repo(str(Path(root).resolve())) as repo:
        raw = {}
        for stage in repo.index.stages:
            params = {p for d in stage.deps if hasattr(d, "params") for p in (d.params or [WHOLE_FILE])}
            deps = [os.path.normpath(d.def_path) for d in stage.deps if not hasattr(d, "params")]
            cmd = " && ".join(stage.cmd) if isinstance(stage.cmd, list) else stage.cmd
            raw[stage.name] = (cmd, deps, [os.path.normpath(o.def_path) for o in stage.outs], params)
    all_outs = {o for _, _, outs, _ in raw.values() for o in outs}
    graph = {}
    for name, (cmd, deps, outs, params) in raw.items():
        expanded = {e for d in deps for e in ({o for o in all_outs if o.startswith(d + os.sep)}
                                              if d not in all_outs else set()) or {d}}
        graph[name] = Stage(" ".join(cmd.split()), frozenset(expanded), frozenset(outs), frozenset(params))
    return graph


def _dry_run_jobs(text: str) -> list[dict[str, Any]]:
    """Jobs of `snakemake -n -F -p` output: rule, input, output and the `Shell command:` line."""
    jobs: list[dict[str, Any]] = []
    for line in text.splitlines():
        if head := re.match(r"^(?:local)?rule (\w+):$", line):
            jobs.append({"rule": head.group(1), "input": [], "output": [], "shell": ""})
        elif jobs and (m := re.match(r"^    (input|output): (.*)$", line)):
            jobs[-1][m.group(1)] = [p.strip() for p in m.group(2).split(",") if p.strip()]
        elif jobs and line.startswith("Shell command: "):
            jobs[-1]["shell"] = line.removeprefix("Shell command: ")
    return jobs


def snakemake_graph(root: str | Path, target: str = "all") -> dict[str, Stage]:
    """Jobs Snakemake plans for `target` as if nothing existed, named by the dvc.yaml stage with their outputs
    (params keys: the Snakefile tracks the resolver's, compared against DVC's by `compare`)."""
    root = Path(root).resolve()
    done = subprocess.run(["snakemake", "--dry-run", "--forceall", "--printshellcmds", "--cores", "2", target],
                          cwd=root, capture_output=True, text=True, check=False)
    if done.returncode:
        raise RuntimeError(f"snakemake --dry-run failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
    from syn2real.config import read_yaml

    by_outs = {frozenset(s.outs): s for s in resolve(load_dvc_yaml(root), read_yaml(root / "params.yaml")).values()}
    graph = {}
    for job in _dry_run_jobs(done.stdout + "\n" + done.stderr):
        if job["rule"] == "all":
            continue
        outs = frozenset(map(os.path.normpath, job["output"]))
        inst = by_outs.get(outs)
        name = inst.name if inst else f"{job['rule']}?{sorted(outs)[:1]}"
        graph[name] = Stage(_norm_cmd(job["shell"]), frozenset(map(os.path.normpath, job["input"])), outs,
                            frozenset(inst.params if inst else ()))
    return graph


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
