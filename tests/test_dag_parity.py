"""dvc.yaml and the Snakefile declare the same DAG: stage names, commands, deps, outs and params keys."""

from __future__ import annotations

import dataclasses

import pytest

from conftest import copy_repo
from syn2real import dag
from syn2real.config import read_yaml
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


def test_every_stage_tracks_its_code_and_params(graphs):
    _, dvc_stages, _ = graphs
    for name, stage in dvc_stages.items():
        assert any(d.startswith("src/syn2real/stages/") for d in stage.deps), f"{name} does not track its code"
        if not name.startswith("world_figure"):
            assert stage.params, f"{name} tracks no params"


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
