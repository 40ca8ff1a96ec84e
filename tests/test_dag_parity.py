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
    """Two more seeds (`syn2real params seeds`) add the replicate chain as more instances of the same stages
    (same in both runners) and leave every existing stage as it was (only `tables` reads the new metrics), so
    adding seeds reruns nothing that ran. A day-model replicate runs the plain day model's command, deps and
    params at its seed."""
    _, base_dvc, _ = graphs
    root = copy_repo(tmp_path)
    params_tool.main(["seeds", "2", "3", "4", "11", "12", "--params", str(root / "params.yaml")])  # shipped: 2, 3, 4
    dvc_stages, smk_stages = dag.dvc_graph(root), dag.snakemake_graph(root)
    assert not dag.compare(dvc_stages, smk_stages), "\n".join(dag.compare(dvc_stages, smk_stages))
    added = sorted(set(dvc_stages) - set(base_dvc))
    per_seed = [n.removesuffix("-s2") for n in base_dvc if n.endswith("-s2")]
    assert len(per_seed) >= 6 and sorted(added) == sorted(f"{n}-s{s}" for n in per_seed for s in (11, 12)), added
    assert {n.split("@")[0] for n in added} == {"train_day", "train_sa", "train_ra", "evaluate"}  # no new kind
    day12, day = dvc_stages["train_day@nuscenes-s12"], dvc_stages["train_day@nuscenes"]
    assert day12.cmd == day.cmd.replace("nuscenes/day", "nuscenes/day-s12").replace("--seed-tag=", "--seed-tag=-s12")
    assert (day12.deps, day12.params) == (day.deps, day.params)
    ra12 = dvc_stages["train_ra@nuscenes-ra-full-s12"]
    assert {"models/nuscenes/sa-cv-s12", "models/nuscenes/day", "data/checked/train_ra/nuscenes-ra-full"} <= ra12.deps
    assert ra12.cmd.endswith("--seed-tag=-s12") and "models/nuscenes/ra-full-s12" in ra12.outs
    assert "reports/metrics/nuscenes/nuscenes-sa-cv-multi-s11.json" in dvc_stages[
        "evaluate@nuscenes-nuscenes-sa-cv-multi-s11"].outs
    changed = [n for n in base_dvc if base_dvc[n] != dvc_stages[n]]
    assert changed == ["tables"], changed


def test_each_stage_kind_is_one_dvc_yaml_entry_for_every_seed():
    """The plain runs and their seed replicates are instances of one entry each (no `*_seed` twins)."""
    entries = dag.load_dvc_yaml(REPO)["stages"]
    assert not [k for k in entries if "seed" in k]
    stages = dag.resolve(dag.load_dvc_yaml(REPO), read_yaml(REPO / "params.yaml"))
    assert {s.kind for s in stages.values() if s.name.endswith("-s2")} == {"train_day", "train_sa", "train_ra",
                                                                            "evaluate"}


def test_the_committed_lock_records_only_stages_of_the_default_dag():
    """A lock entry no stage of dvc.yaml makes (a renamed or removed stage: DVC never prunes one) would be
    counted as a run stage and its hashes read as results of this DAG."""
    import yaml

    stages = dag.resolve(dag.load_dvc_yaml(REPO), read_yaml(REPO / "params.yaml"))
    locked = yaml.safe_load((REPO / "dvc.lock").read_text())["stages"]
    orphans = sorted(set(locked) - set(stages))
    assert not orphans, f"dvc.lock holds stages dvc.yaml no longer has: {orphans}"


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
    """train_ra.beta / epsilon (consistency reweighting), kl_* and gan_weight, the prior section and Dist_day
    are no RA training's params key or dependency: each run's training depends on its view folder, which holds
    exactly what its variant reads (from train_ra.variants in params.yaml: ra-plain reweights nothing and has
    no prior; ra-full's KL prior reads the prior section and Dist_day)."""
    _, dvc_stages, _ = graphs
    trainings = {n: s for n, s in dvc_stages.items() if n.startswith("train_ra@")}
    assert len(trainings) >= 5
    for name, stage in trainings.items():
        assert not stage.params & {"train_ra.beta", "train_ra.epsilon", "train_ra.kl_weight", "train_ra.gan_weight",
                                   "prior"}, name
        assert not any(d.startswith("data/prior") for d in stage.deps), name
        dataset, variant = re.search(r"@(nuscenes|robotcar)-(ra-[a-z]+)", name).groups()
        assert f"data/checked/train_ra/{dataset}-{variant}" in stage.deps, name
    params = parse_params(read_yaml(REPO / "params.yaml"))
    p, prior = params.train_ra, params.prior
    assert ra_variant_view(p, "ra-plain", prior) == {}
    assert ra_variant_view(p, "ra-cr", prior) == {"train_ra.beta": p.beta, "train_ra.epsilon": p.epsilon}
    assert set(ra_variant_view(p, "ra-full", prior)) == {"train_ra.beta", "train_ra.epsilon", "train_ra.kl_weight",
                                                         "train_ra.kl_direction", "prior.num_bins", "prior.min_depth",
                                                         "prior.max_depth", "prior.softness"}
    assert set(ra_variant_view(p, "ra-gan", prior)) == {"train_ra.beta", "train_ra.epsilon", "train_ra.gan_weight"}
    recorded = ra_variant_reads(p, "ra-plain", prior)  # what its train.json records
    assert recorded["train_ra.denominator"] == p.denominator
    assert not any(k in recorded for k in ("train_ra.beta", "train_ra.gan_weight", "prior.num_bins"))


def _stand_ins(root: Path, paths: list[str]) -> None:
    for path in paths:
        (root / path).parent.mkdir(parents=True, exist_ok=True)
        (root / path).write_text(f"stand-in for {path}\n")


def test_a_key_or_dist_day_change_reruns_exactly_the_variants_that_read_it_in_both_runners(tmp_path):
    """Real runs of the cheap part (check_params and the views) on stand-in priors, with the RA trainings'
    other deps stand-in files committed to dvc.lock as if trained. train_ra.beta changed: DVC finds ra-cr and
    ra-full stale, not ra-plain, and Snakemake plans the views of ra-cr, ra-full and ra-gan. prior.softness
    changed, then Dist_day itself: only the KL variant's view changes, so only train_ra@nuscenes-ra-full is
    stale."""
    root = copy_repo(tmp_path)
    env = {**os.environ, "DVC_NO_ANALYTICS": "1", "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    run = functools.partial(subprocess.run, cwd=root, env=env, capture_output=True, text=True, check=True)
    ra = [f"train_ra@nuscenes-{v}" for v in ("ra-plain", "ra-cr", "ra-full")]
    _stand_ins(root, [f for ds in ("nuscenes", "robotcar") for f in (f"data/index/{ds}/x", f"models/{ds}/day/x")]
               + ["data/prior/nuscenes/dist_day.tsv", "data/prior/robotcar/dist_day.tsv", "models/nuscenes/sa-cv/x"]
               + [f"models/nuscenes/{v}/x" for v in ("ra-plain", "ra-cr", "ra-full")]
               + [f"reports/plots/nuscenes/{v}.tsv" for v in ("ra-plain", "ra-cr", "ra-full")])
    run(["dvc", "repro", "check_params"])
    run(["dvc", "repro", "--single-item", "train_ra_params"])  # on the stand-in priors, not the real chain
    run(["dvc", "commit", "--force", *ra])
    folder = root / "data/checked/train_ra"

    def snapshot() -> dict[str, bytes]:
        return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}

    def changed_since(old: dict[str, bytes]) -> list[str]:
        return sorted(n for n, b in snapshot().items() if old.get(n) != b)

    views = [f"data/checked/train_ra/nuscenes-{v}" for v in ("ra-plain", "ra-cr", "ra-full", "ra-gan")]
    only_views = ["snakemake", "--cores", "1", "--allowed-rules", "train_ra_params"]  # the rest is stand-ins
    run([*only_views, "--force", *views])  # so Snakemake records the params it ran with
    assert (folder / "nuscenes-ra-full/dist_day.tsv").is_file() and not (folder / "nuscenes-ra-cr/dist_day.tsv").exists()
    edits = {"train_ra.beta=2.5": [f"{ds}-{v}/params.json" for ds in ("nuscenes", "robotcar")
                                   for v in ("ra-cr", "ra-full", "ra-gan")],
             "prior.softness=0.1": ["nuscenes-ra-full/params.json", "robotcar-ra-full/params.json"],
             "Dist_day": ["nuscenes-ra-full/dist_day.tsv"]}
    for edit, expected in edits.items():
        before = snapshot()
        if edit == "Dist_day":
            (root / "data/prior/nuscenes/dist_day.tsv").write_text("another Dist_day\n")
        else:
            params_tool.main(["use", "--params", str(root / "params.yaml"), "--set", edit])
        if edit == "train_ra.beta=2.5":
            dry = run([*only_views, "-n", *views])
            planned = dag._dry_run_jobs(dry.stdout + "\n" + dry.stderr)
            assert sorted(o for job in planned for o in job["output"]) == views[1:]
        run(["dvc", "repro", "--single-item", "train_ra_params"])
        assert changed_since(before) == expected, edit
        stale = set(json.loads(run(["dvc", "status", "--json", *ra]).stdout))
        assert stale == ({"train_ra@nuscenes-ra-cr", "train_ra@nuscenes-ra-full"} if "beta" in edit
                         else {"train_ra@nuscenes-ra-full"}), edit
        run(["dvc", "commit", "--force", *ra])
