"""dvc.yaml is the one description of the DAG: DVC's own expansion of it and the jobs Snakemake plans from it
(the Snakefile reads it through syn2real.dag) agree on stage names, commands, deps, outs and params keys."""

from __future__ import annotations

import dataclasses
import functools
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO, copy_repo
from syn2real import dag
from syn2real.config import parse_params, ra_variant_reads, ra_variant_view, read_yaml
from syn2real.stages import params_tool


@pytest.fixture(scope="module")
def graphs(module_tmp):
    root = copy_repo(module_tmp.mktemp("parity"))
    return root, dag.dvc_graph(root), dag.snakemake_graph(root)


def test_dvc_and_snakemake_declare_the_same_dag(graphs):
    _, dvc_stages, smk_stages = graphs
    assert len(dvc_stages) > 10
    problems = dag.compare(dvc_stages, smk_stages)
    assert not problems, "\n".join(problems)


def test_every_stage_tracks_its_code_params_and_the_params_check(graphs):
    _, dvc_stages, _ = graphs
    for name, stage in dvc_stages.items():
        assert any(d.startswith("src/syn2real") for d in stage.deps), f"{name} does not track its code"
        if name != "paper_map":
            assert stage.params, f"{name} tracks no params"
        if name != "check_params":
            assert "data/checked/params.txt" in stage.deps, f"{name} may run before params.yaml is checked"
    assert dvc_stages["check_params"].params == {dag.WHOLE_FILE}


def test_compare_names_every_kind_of_drift(graphs):
    _, dvc_stages, smk_stages = graphs
    name = "split@nuscenes"
    drifted = dict(smk_stages)
    drifted[name] = dataclasses.replace(smk_stages[name], params=smk_stages[name].params - {"split.seed"},
                                        cmd=smk_stages[name].cmd + " --extra")
    del drifted["tables"]
    problems = "\n".join(dag.compare(dvc_stages, drifted))
    assert "stage tables only in dvc.yaml" in problems
    assert f"{name}: cmd differs" in problems
    assert "only dvc ['split.seed']" in problems


def test_resolver_expands_foreach_matrix_and_params_like_dvc():
    """Hand-checkable: a dict foreach keeps its keys, a matrix joins scalar values with '-', a whole-string
    reference keeps its type, other references become text (booleans lower-case, as DVC writes them)."""
    params = {"runs": {"a-x": {"ds": "a", "v": "x"}}, "seeds": [3, 4], "flag": True, "n": 2}
    spec = {"stages": {
        "t": {"foreach": "${runs}", "do": {"cmd": "t ${item.v} ${flag}", "outs": ["m/${item.ds}/${item.v}"],
                                           "params": ["p.${item.v}"]}},
        "s": {"matrix": {"v": ["x"], "seed": "${seeds}"}, "cmd": ["a ${item.seed}", "b ${n}"],
              "deps": ["m/a"], "outs": [{"o/${item.v}-s${item.seed}.json": {"cache": False}}]}}}
    stages = dag.resolve(spec, params)
    assert sorted(stages) == ["s@x-3", "s@x-4", "t@a-x"]
    assert stages["t@a-x"].cmd == "t x true" and stages["t@a-x"].params == ("p.x",)
    assert stages["s@x-4"].cmd == "a 4 && b 2" and stages["s@x-4"].outs == ("o/x-s4.json",)
    assert stages["s@x-3"].deps == ("m/a/x",)  # a folder of another stage's outputs stands for them
    assert dag.kind_outputs(spec, params) == {"t": ["m/{ds}/{v}"], "s": ["o/{v}-s{seed}.json"]}


def test_the_dag_description_is_small_and_each_stage_is_written_once():
    lines = sum(len(p.read_text().splitlines()) for p in [REPO / "dvc.yaml", REPO / "Snakefile",
                                                          *(REPO / "workflow/rules").glob("*")])
    assert lines <= 492, lines
    assert not (REPO / "workflow/rules").exists() or not any((REPO / "workflow/rules").iterdir())
    assert len(re.findall(r"^rule ", (REPO / "Snakefile").read_text(), re.M)) == 1  # `all`; the rest from dvc.yaml


def test_seed_replicates_add_the_same_stages_to_both_runners_and_change_none(graphs, tmp_path):
    """Two more seeds in `dag.replicates.seeds` add the replicate chain (same in both runners) and leave every
    existing stage as it was (only `tables` reads the new metrics), so adding seeds reruns nothing that ran."""
    _, base_dvc, _ = graphs
    root = copy_repo(tmp_path)
    seeds = list(read_yaml(root / "params.yaml")["dag"]["replicates"]["seeds"]) + [11, 12]
    params_tool.main(["use", "--params", str(root / "params.yaml"), "--set", f"dag.replicates.seeds={seeds}"])
    dvc_stages, smk_stages = dag.dvc_graph(root), dag.snakemake_graph(root)
    assert not dag.compare(dvc_stages, smk_stages), "\n".join(dag.compare(dvc_stages, smk_stages))
    added = sorted(set(dvc_stages) - set(base_dvc))
    rep = read_yaml(root / "params.yaml")["dag"]["replicates"]
    per_seed = len(rep["sa_variants"]) + len(rep["ra_variants"]) + len(rep["runs"]) * len(rep["frames"])
    assert len(added) == 2 * per_seed and all("_seed@" in n for n in added), added
    assert "train_ra_seed@nuscenes-ra-full-12" in added and "evaluate_seed@nuscenes-sa-cv-multi-11" in added
    ra12 = dvc_stages["train_ra_seed@nuscenes-ra-full-12"]
    assert {"models/nuscenes/sa-cv-s12", "models/nuscenes/day", "data/prior/nuscenes"} <= ra12.deps
    assert "--seed 12" in ra12.cmd
    changed = [n for n in base_dvc if base_dvc[n] != dvc_stages[n]]
    assert changed == ["tables"], changed


def test_snakemake_overrides_reach_the_stage_commands(tmp_path, monkeypatch):
    """`--config` / `--configfile` values are handed to the stages (they read params.yaml otherwise)."""
    import yaml

    from syn2real import dag
    from syn2real.config import PARAMS_ENV, default_params_path, load_params

    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv(PARAMS_ENV, raising=False)
    on_disk = yaml.safe_load((REPO / "params.yaml").read_text())
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(on_disk, sort_keys=False))
    assert dag.hand_down_overrides(on_disk, "params.yaml") is None
    assert default_params_path() == "params.yaml"
    changed = {**on_disk, "train_ra": {**on_disk["train_ra"], "beta": 5.0}}
    path = dag.hand_down_overrides(changed, "params.yaml")
    assert path is not None and default_params_path() == str(path)
    assert load_params(default_params_path())["train_ra"].beta == 5.0
    assert load_params("params.yaml")["train_ra"].beta == on_disk["train_ra"]["beta"]  # the file is untouched
    assert dag.hand_down_overrides(on_disk, "params.yaml") is None and PARAMS_ENV not in __import__("os").environ


def test_a_variant_only_key_is_tracked_by_exactly_the_variants_that_read_it(graphs):
    """train_ra.beta / epsilon (consistency reweighting), kl_* and gan_weight are no RA training's params key:
    each variant's training depends on its view file, which holds exactly the keys it reads (from
    train_ra.variants in params.yaml: ra-plain reweights nothing and has no prior)."""
    _, dvc_stages, _ = graphs
    trainings = {n: s for n, s in dvc_stages.items() if n.startswith(("train_ra@", "train_ra_seed@"))}
    assert len(trainings) >= 5
    for name, stage in trainings.items():
        assert not stage.params & {"train_ra.beta", "train_ra.epsilon", "train_ra.kl_weight", "train_ra.gan_weight"}
        variant = re.search(r"(ra-[a-z]+)", name).group(1)
        assert f"data/checked/train_ra/{variant}.json" in stage.deps, name
    p = parse_params(read_yaml(REPO / "params.yaml")).train_ra
    assert ra_variant_view(p, "ra-plain") == {}
    assert ra_variant_view(p, "ra-cr") == {"train_ra.beta": p.beta, "train_ra.epsilon": p.epsilon}
    assert set(ra_variant_view(p, "ra-full")) == {"train_ra.beta", "train_ra.epsilon", "train_ra.kl_weight",
                                                  "train_ra.kl_direction"}
    assert set(ra_variant_view(p, "ra-gan")) == {"train_ra.beta", "train_ra.epsilon", "train_ra.gan_weight"}
    recorded = ra_variant_reads(p, "ra-plain")  # what its train.json records
    assert "beta" not in recorded and "gan_weight" not in recorded and recorded["denominator"] == p.denominator


def test_changing_beta_reruns_the_reweighting_variants_not_ra_plain_in_both_runners(tmp_path):
    """Real runs of the cheap part (check_params and the views), then train_ra.beta changed: DVC finds
    train_ra@nuscenes-ra-cr stale and ra-plain not (their other deps are stand-in files, committed to dvc.lock
    as if trained); Snakemake plans the views of ra-cr, ra-full and ra-gan, so their trainings, not ra-plain's."""
    root = copy_repo(tmp_path)
    env = {**os.environ, "DVC_NO_ANALYTICS": "1", "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    run = functools.partial(subprocess.run, cwd=root, env=env, capture_output=True, text=True, check=True)
    run(["dvc", "repro", "train_ra_params"])
    ra = ["train_ra@nuscenes-ra-plain", "train_ra@nuscenes-ra-cr"]
    for path in ("data/index/nuscenes/x", "data/prior/nuscenes/x", "models/nuscenes/day/x", "models/nuscenes/sa-cv/x",
                 "models/nuscenes/ra-plain/x", "models/nuscenes/ra-cr/x", "reports/plots/nuscenes/ra-plain.tsv",
                 "reports/plots/nuscenes/ra-cr.tsv"):
        (root / path).parent.mkdir(parents=True, exist_ok=True)
        (root / path).write_text("stand-in\n")
    run(["dvc", "commit", "--force", *ra])
    views = {p.name: p.read_bytes() for p in (root / "data/checked/train_ra").glob("*.json")}
    targets = [f"data/checked/train_ra/{v}.json" for v in ("ra-plain", "ra-cr", "ra-full", "ra-gan")]
    run(["snakemake", "--cores", "1", "--forceall", *targets])  # so Snakemake records the params it ran with
    params_tool.main(["use", "--params", str(root / "params.yaml"), "--set", "train_ra.beta=2.5"])
    dry = run(["snakemake", "--cores", "1", "-n", *targets])
    planned = dag._dry_run_jobs(dry.stdout + "\n" + dry.stderr)
    assert sorted(o for job in planned for o in job["output"]) == targets[1:]
    run(["dvc", "repro", "train_ra_params"])
    changed = sorted(n for n, old in views.items() if (root / "data/checked/train_ra" / n).read_bytes() != old)
    assert changed == ["ra-cr.json", "ra-full.json", "ra-gan.json"]
    assert set(json.loads(run(["dvc", "status", "--json", *ra]).stdout)) == {"train_ra@nuscenes-ra-cr"}
