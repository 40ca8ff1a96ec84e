"""dvc.yaml and the Snakefile declare the same DAG: stage names, commands, deps, outs and params keys."""

from __future__ import annotations

import dataclasses

import pytest

from conftest import copy_repo
from syn2real import dag


@pytest.fixture(scope="module")
def graphs(tmp_path_factory):
    root = copy_repo(tmp_path_factory.mktemp("parity"))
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
