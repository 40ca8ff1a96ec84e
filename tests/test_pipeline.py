"""The whole DAG on the tiny profile, with both runners, in temporary git copies of the repo.

Checks: `dvc repro` and `snakemake --cores 2` produce the same files (byte-identical data and metrics);
changing one param makes exactly the stages that read it stale, in both tools; a second `dvc repro` is a no-op.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import copy_repo

pytestmark = pytest.mark.slow
BIN = Path(sys.executable).parent
ENV = {**os.environ, "DVC_NO_ANALYTICS": "1", "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}",
       "SYN2REAL_NO_STAGE_LOG": "1"}
COMPARED = ("data/raw", "data/index", "data/paired", "data/prior", "models", "reports/metrics", "reports/tables")


def run(cmd: list[str], cwd: Path, timeout: int = 600) -> str:
    done = subprocess.run(cmd, cwd=cwd, env=ENV, capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, f"{' '.join(cmd)} failed:\n{done.stdout[-4000:]}\n{done.stderr[-4000:]}"
    return done.stdout + done.stderr


def run_together(jobs: list[tuple[list[str], Path]], timeout: int = 900) -> list[str]:
    """`run` for several commands at once; every one must succeed."""
    procs = [subprocess.Popen(cmd, cwd=cwd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for cmd, cwd in jobs]
    logs = [proc.communicate(timeout=timeout)[0] for proc in procs]
    for (cmd, _), proc, log in zip(jobs, procs, logs):
        assert proc.returncode == 0, f"{' '.join(cmd)} failed:\n{log[-8000:]}"
    return logs


def tiny_copy(dest: Path) -> Path:
    root = copy_repo(dest)
    run(["syn2real", "params", "use", "params/tiny.yaml"], root)
    run(["git", "commit", "-qam", "tiny profile"], root)
    return root


def digests(root: Path) -> dict[str, str]:
    out = {}
    for top in COMPARED:
        for path in sorted((root / top).rglob("*")):
            if path.is_file() and path.name != ".snakemake_timestamp" and path.suffix != ".log":
                out[str(path.relative_to(root))] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


@pytest.fixture(scope="module")
def runs(module_tmp):
    dvc_root = tiny_copy(module_tmp.mktemp("dvc"))
    smk_root = tiny_copy(module_tmp.mktemp("smk"))
    # Side by side: most of a tiny stage is single-threaded Python start-up, and each tool still gives torch
    # the same thread count as alone, so the outputs stay bit-identical.
    dvc_log, smk_log = run_together([(["dvc", "repro"], dvc_root),
                                     (["snakemake", "--cores", "2", "tables"], smk_root)])  # as the README says
    return dvc_root, smk_root, dvc_log, smk_log


def test_both_runners_produce_identical_outputs(runs):
    dvc_root, smk_root, _, _ = runs
    a, b = digests(dvc_root), digests(smk_root)
    assert any(k.startswith("reports/tables/") for k in a), "no tables were written"
    assert set(a) == set(b), f"file sets differ: {sorted(set(a) ^ set(b))[:10]}"
    differing = [k for k in a if a[k] != b[k]]
    assert not differing, f"outputs differ between dvc and snakemake: {differing[:10]}"


def test_every_stage_ran_and_wrote_metrics(runs):
    dvc_root, _, dvc_log, _ = runs
    metrics = sorted(p for p in (dvc_root / "reports/metrics").rglob("*.json") if p.name != "gap.json")
    assert len(metrics) == 6  # 4 dag.evals + the 2 reference predictors of dag.baselines
    assert json.loads((dvc_root / "reports/metrics/nuscenes/gap.json").read_text())["night"]["count"] > 0
    for path in metrics:
        values = json.loads(path.read_text())
        assert values["all"]["count"] > 0 and values["all"]["abs_rel"] > 0
    assert (dvc_root / "reports/figures/world_samples.png").stat().st_size > 1000


def test_snakemake_report_holds_the_tables_and_figures(runs):
    """The README's two commands, exactly: `snakemake --cores 2 tables` (the fixture), then the report."""
    smk_root = runs[1]
    run(["snakemake", "--cores", "2", "--report", "report.html"], smk_root)
    assert "Undefined substitution" not in (smk_root / "report.html").read_text(errors="replace")
    html = (smk_root / "report.html").read_text(errors="replace")
    for name in ("qualitative.png", "consistency_maps.png", "synthetic_vs_real.png", "world_samples.png",
                 "table1.csv", "table4.csv", "tableS1.csv", "Tables", "Figures"):
        assert name in html, f"{name} missing from the Snakemake report"


def test_noop_repro_is_fast_and_runs_nothing(runs):
    dvc_root = runs[0]
    start = time.perf_counter()
    log = run(["dvc", "repro"], dvc_root)
    assert "Running stage" not in log
    assert time.perf_counter() - start < 30


def stale_dvc_stages(root: Path) -> set[str]:
    status = json.loads(run(["dvc", "status", "--json"], root) or "{}")
    return set(status)


def stale_snakemake_rules(root: Path) -> dict[str, int]:
    log = run(["snakemake", "--cores", "2", "-n", "tables"], root)
    rows = re.findall(r"^(\w+)\s+(\d+)$", log, flags=re.M)
    return {rule: int(n) for rule, n in rows if rule not in ("total", "all")}


def test_one_param_change_reruns_exactly_its_readers(runs):
    dvc_root, smk_root, _, _ = runs
    for root in (dvc_root, smk_root):
        run(["syn2real", "params", "use", "--set", "train_ra.beta=2.0"], root)
    # train_ra.beta is read by the reweighting RA variants (through their params view) and by the consistency-map
    # figure (C uses beta), nothing else. check_params tracks the whole file and reruns, but writes the same
    # content: nothing downstream reruns for it; so do the views under DVC (ra-plain's stays the same).
    views = {f"train_ra_params@nuscenes-{v}" for v in ("ra-plain", "ra-cr", "ra-full", "ra-gan")}
    assert stale_dvc_stages(dvc_root) == {"check_params", "figures@nuscenes"} | views
    assert stale_snakemake_rules(smk_root) == {"train_ra_params": 1, "train_ra": 1, "evaluate": 2, "figures": 1,
                                               "tables": 1}
    log = run(["dvc", "repro"], dvc_root)
    ran = set(re.findall(r"Running stage '([^']+)'", log))
    assert ran == {"check_params", "train_ra@nuscenes-ra-full", "figures@nuscenes", "evaluate@nuscenes-nuscenes-ra-full-single",
                   "evaluate@drivingstereo-nuscenes-ra-full-single", "tables"} | views


def test_comparing_runs_with_dvc_experiments_and_snakemake_config(runs):
    """The README's "Comparing runs" commands, on the tiny DAG: an experiment with one key changed, then the
    diff commands; and the Snakemake way to change a key without editing params.yaml."""
    dvc_root, smk_root, _, _ = runs
    run(["git", "add", "-A"], dvc_root)
    run(["git", "commit", "-qm", "baseline run"], dvc_root)
    log = run(["dvc", "exp", "run", "-S", "train_ra.beta=3.0"], dvc_root)
    assert "Running stage 'train_ra@nuscenes-ra-full'" in log and "Running stage 'train_day" not in log
    shown = json.loads(run(["dvc", "exp", "show", "--json"], dvc_root))
    assert "train_ra.beta" in json.dumps(shown) or '"beta": 3.0' in json.dumps(shown)
    params_diff = json.loads(run(["dvc", "params", "diff", "--json"], dvc_root))
    beta = params_diff["params.yaml"]["train_ra.beta"]
    assert (beta["old"], beta["new"]) == (2.0, 3.0)
    metrics_diff = json.loads(run(["dvc", "metrics", "diff", "--json"], dvc_root))
    assert list(metrics_diff) == ["reports/headline.json"], sorted(metrics_diff)  # headline only, one screen
    changed = {key for key in metrics_diff["reports/headline.json"] if "ra-full" in key}
    assert changed, f"no ra-full headline metric changed: {metrics_diff}"
    # The README's commands: the first grows by one column per changed headline metric (no dependency hashes),
    # the second is one screen however much changed.
    for args, one_screen in ((["--only-changed", "--drop", r"^(data|models|reports|src|docs)(/|$)"], False),
                             (["--drop", ".*", "--keep",
                               r"^(Experiment|Created|train_ra\.beta|table[14]/ra-full-.*\.night\.abs_rel)$"], True)):
        table = subprocess.run(["dvc", "exp", "show", "--no-pager", *args], cwd=dvc_root, text=True, check=True,
                               capture_output=True, env={**ENV, "COLUMNS": "100000"}).stdout  # unclipped width
        assert "train_ra.beta" in table and "table1/ra-full-single." in table, table
        header = next(line for line in table.splitlines() if "Experiment" in line).split()
        assert not [col for col in header if col.startswith(("data/", "models/", "src/", "docs/"))], header
        if one_screen:
            assert max(map(len, table.splitlines())) <= 200, table
    plots = run(["dvc", "plots", "diff", "--json"], dvc_root)
    assert "ra-full" in plots
    # Snakemake: --config overrides one key over params.yaml; the plan reruns only the readers of that key
    dry = run(["snakemake", "--cores", "2", "-n", "--config", "train_ra={beta: 5.0}"], smk_root)
    rows = dict(re.findall(r"^(\w+)\s+(\d+)$", dry, flags=re.M))
    assert rows.get("train_ra") == "1" and "train_day" not in rows and "train_sa" not in rows


def test_seed_replicates_rerun_nothing_that_ran_and_give_mean_and_std(runs):
    """Adding a seed (`syn2real params seeds 7 --runs nuscenes-ra-full`) makes only the replicate chain and the
    tables stale, in both runners; after `dvc repro` the tables print mean ± std over train.seed and the
    replicate."""
    dvc_root, smk_root, _, _ = runs
    before = stale_snakemake_rules(smk_root)  # what earlier tests left stale in the Snakemake copy
    for root in (dvc_root, smk_root):
        run(["syn2real", "params", "seeds", "7", "--runs", "nuscenes-ra-full"], root)
    replicate = {"train_sa@nuscenes-sa-cv-s7", "train_ra@nuscenes-ra-full-s7",
                 "evaluate@nuscenes-nuscenes-ra-full-single-s7", "evaluate@drivingstereo-nuscenes-ra-full-single-s7"}
    assert stale_dvc_stages(dvc_root) == replicate | {"check_params", "tables"}
    planned = stale_snakemake_rules(smk_root)
    added = {r: planned.get(r, 0) - before.get(r, 0) for r in ("train_sa", "train_ra", "evaluate", "train_day", "prior")}
    assert added == {"train_sa": 1, "train_ra": 1, "evaluate": 2, "train_day": 0, "prior": 0}, (before, planned)
    log = run(["dvc", "repro"], dvc_root)
    assert set(re.findall(r"Running stage '([^']+)'", log)) == replicate | {"check_params", "tables"}
    weights = dvc_root / "models/nuscenes"
    assert (weights / "ra-full-s7/depth.pth").read_bytes() != (weights / "ra-full/depth.pth").read_bytes()
    table1 = (dvc_root / "reports/tables/table1.md").read_text()
    assert "sample std over up to 2 training seeds" in table1
    row = next(line for line in table1.splitlines() if line.startswith("| Ours-Single (ra-full)"))  # † marks an unconverged model
    assert row.count("±") == 12, row  # 3 conditions x 4 metrics, each mean ± std over the two seeds


def test_a_params_typo_stops_both_runners_before_any_output_is_deleted(runs):
    """A tracked key given a wrong type makes train_ra stale; the check (DVC: stage check_params, first in
    the DAG; Snakemake: at parse time) stops the run with the project's message and the outputs stay."""
    dvc_root, smk_root, _, _ = runs
    for root in (dvc_root, smk_root):
        weights = root / "models/nuscenes/ra-full/depth.pth"
        before, params = weights.read_bytes(), (root / "params.yaml").read_text()
        (root / "params.yaml").write_text(params.replace("  beta: ", "  beta: 2.O  #", 1))
        cmd = ["dvc", "repro"] if root == dvc_root else ["snakemake", "--cores", "2", "tables"]
        done = subprocess.run(cmd, cwd=root, env=ENV, capture_output=True, text=True, timeout=300)
        (root / "params.yaml").write_text(params)
        assert done.returncode != 0 and "train_ra.beta" in done.stdout + done.stderr, done.stdout[-2000:]
        assert weights.read_bytes() == before, f"{cmd[0]} touched the weights before checking params"


def test_an_interrupted_forcerun_is_redone_by_the_plain_command(runs):
    """`snakemake --forcerun train_day tables` killed while train_day runs (its weights folder already
    removed): the plain `snakemake --cores 2 tables` afterwards plans train_day again, it does not say
    'Nothing to be done' with the folder missing."""
    import signal

    _, smk_root, _, _ = runs
    day = smk_root / "models/nuscenes/day"
    assert day.is_dir()
    proc = subprocess.Popen(["snakemake", "--cores", "2", "--forcerun", "train_day", "tables"], cwd=smk_root,
                            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 300
    while day.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.2)
    time.sleep(1.0)  # inside the training job now
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not day.exists(), "train_day finished before the kill; the test needs a longer training"
    run(["snakemake", "--cores", "2", "--unlock"], smk_root)  # a killed Snakemake leaves its lock (its message says so)
    planned = stale_snakemake_rules(smk_root)
    assert planned.get("train_day") == 1, planned
