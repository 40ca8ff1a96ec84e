"""Determinism (same params + seed => byte-identical metrics), `syn2real doctor`, and `dvc repro` after a
failure rerunning only the failed stage and what follows.

Resume after SIGTERM/SIGKILL and the non-finite-loss stop are tested in tests/test_train_loop.py.
"""

from __future__ import annotations

import importlib.metadata
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import copy_repo
from syn2real.cli import main
from test_bad_input import write_params

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
ENV = {**os.environ, "DVC_NO_ANALYTICS": "1", "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}",
       "SYN2REAL_NO_STAGE_LOG": "1", "OMP_NUM_THREADS": "1"}

# The DAG's own commands (dvc.yaml), from generate to one multi-frame evaluation, relative to the run folder.
METRICS = "reports/metrics/nuscenes/nuscenes-day-multi.json"
CHAIN = [
    ["generate", "--dataset", "nuscenes", "--out", "data/raw/nuscenes"],
    ["split", "--dataset", "nuscenes", "--raw", "data/raw/nuscenes", "--out", "data/index/nuscenes"],
    ["train_day", "--dataset", "nuscenes", "--index", "data/index/nuscenes", "--out", "models/nuscenes/day",
     "--no-progress"],
    ["evaluate", "--test", "nuscenes", "--split", "val", "--weights", "models/nuscenes/day", "--frames", "multi",
     "--out", METRICS],
]
CHAIN_SCRIPT = ("import sys\nfrom syn2real.cli import main\n"
                f"for argv in {CHAIN!r}:\n    code = main(argv)\n    if code:\n        sys.exit(code)\n")


def compared_files(root: Path) -> dict[str, bytes]:
    """Everything the chain wrote that must not depend on the process: data, weights and their train.json
    summaries, metrics."""
    files = {}
    for top in ("data", "models", "reports"):
        for path in sorted((root / top).rglob("*")):
            if path.is_file():
                files[str(path.relative_to(root))] = path.read_bytes()
    return files


def test_same_params_and_seed_give_byte_identical_metrics(tmp_path):
    """The tiny profile's chain twice, in two fresh folders and two processes with different hash seeds,
    running at the same time (so both share the 2 cores) with the same thread settings."""
    a, b = tmp_path / "a", tmp_path / "b"
    procs = []
    for root, hash_seed in ((a, "0"), (b, "123")):
        root.mkdir()
        write_params(root / "params.yaml")
        env = {**ENV, "PYTHONHASHSEED": hash_seed, "OMP_NUM_THREADS": "2"}
        procs.append(subprocess.Popen([sys.executable, "-c", CHAIN_SCRIPT], cwd=root, env=env,
                                      stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True))
    for proc in procs:
        log = proc.communicate(timeout=400)[0]
        assert proc.returncode == 0, log[-3000:]
    files_a, files_b = compared_files(a), compared_files(b)
    assert METRICS in files_a and "models/nuscenes/day/encoder.pth" in files_a
    assert files_a[METRICS] == files_b[METRICS]
    assert sorted(files_a) == sorted(files_b)
    differ = [name for name in files_a if files_a[name] != files_b[name]]
    assert differ == []


# ---------------------------------------------------------------------------------------------------------
# syn2real doctor


def test_doctor_prints_versions_and_devices(tmp_path, capsys, monkeypatch):
    import torch

    monkeypatch.chdir(tmp_path)
    write_params(tmp_path / "params.yaml")
    assert main(["doctor", "--no-dag"]) == 0
    out = capsys.readouterr().out
    for package in ("torch", "numpy", "dvc", "snakemake"):
        assert re.search(rf"^\s+{package}\s+{re.escape(importlib.metadata.version(package))}$", out, re.M), package
    assert re.search(rf"^\s+cpu\s+{torch.get_num_threads()} threads$", out, re.M)
    assert re.search(r"^\s+cuda(:0)?\s+", out, re.M)
    assert re.search(r"^\s+nuscenes\s+embedded world, not generated yet: data/raw/nuscenes$", out, re.M)
    assert out.rstrip().endswith("all good")


def test_doctor_reports_a_missing_real_dataset_root(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    found, missing = tmp_path / "ext" / "nuscenes", tmp_path / "ext" / "drivingstereo"
    found.mkdir(parents=True)
    write_params(tmp_path / "params.yaml", "data.source=real", f"data.roots.nuscenes={found}",
                 f"data.roots.drivingstereo={missing}")
    assert main(["doctor", "--no-dag"]) == 1
    out = capsys.readouterr().out
    assert re.search(rf"^\s+nuscenes\s+found: {re.escape(str(found))}$", out, re.M)
    assert re.search(rf"^\s+drivingstereo\s+MISSING: {re.escape(str(missing))}$", out, re.M)
    assert out.rstrip().endswith("problems found (see above)")


def test_doctor_reports_an_invalid_params_file(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write_params(tmp_path / "params.yaml", "train.lr=-1")
    assert main(["doctor", "--no-dag"]) == 1
    assert re.search(r"params.yaml\s+INVALID: params key 'train.lr' = -1", capsys.readouterr().out)


@pytest.fixture(scope="module")
def tiny_repo(module_tmp) -> Path:
    """A temp git copy of the repository switched to the tiny profile (the DAG as a user would run it)."""
    root = copy_repo(module_tmp.mktemp("repo"))
    run(["syn2real", "params", "use", "params/tiny.yaml"], root)
    run(["git", "commit", "-qam", "tiny profile"], root)
    return root


def run(cmd: list[str], cwd: Path, ok: bool = True) -> str:
    done = subprocess.run(cmd, cwd=cwd, env=ENV, capture_output=True, text=True, timeout=600)
    assert (done.returncode == 0) == ok, f"{' '.join(cmd)} -> {done.returncode}:\n{done.stdout[-3000:]}\n" \
                                         f"{done.stderr[-3000:]}"
    return done.stdout + done.stderr


def test_doctor_reports_dag_agreement_and_drift(tiny_repo, capsys, monkeypatch):
    from syn2real import dag

    monkeypatch.chdir(tiny_repo)
    assert main(["doctor"]) == 0
    assert re.search(r"^\s+dag\s+DVC and Snakemake see the same DAG$", capsys.readouterr().out, re.M)
    # a Snakefile that lost a rule: doctor names the drift and fails
    real = dag.snakemake_graph
    monkeypatch.setattr(dag, "snakemake_graph",
                        lambda root, *a: {k: v for k, v in real(root, *a).items() if k != "world_figure"})
    assert main(["doctor"]) == 1
    assert re.search(r"^\s+dag\s+1 difference\(s\): stage world_figure only in dvc.yaml$",
                     capsys.readouterr().out, re.M)


# ---------------------------------------------------------------------------------------------------------
# dvc repro after a failure


def ran_stages(log: str) -> list[str]:
    return re.findall(r"Running stage '([^']+)'", log)


@pytest.mark.slow
def test_dvc_repro_after_a_failure_reruns_only_the_failed_stage_and_what_follows(tiny_repo):
    """train_day fails (model.init: imagenet with a file that is there, so `check_params` passes, but is no
    torch file); generate and split succeed and are recorded. After the fix only train_day and the evaluation
    after it run."""
    target = "evaluate@nuscenes-nuscenes-day-mono"
    (tiny_repo / "imagenet").mkdir()
    (tiny_repo / "imagenet/resnet18.pth").write_bytes(b"not a torch file")
    run(["syn2real", "params", "use", "--set", "model.init=imagenet",
         "--set", "model.pretrained_path=imagenet/resnet18.pth"], tiny_repo)
    log = run(["dvc", "repro", target], tiny_repo, ok=False)
    assert ran_stages(log) == ["check_params", "generate@nuscenes", "split@nuscenes", "train_day@nuscenes"], log
    assert "model.pretrained_path 'imagenet/resnet18.pth' is not a readable torch file" in log
    assert not (tiny_repo / "models").exists()  # nothing half-written under the failed stage's output
    lock = (tiny_repo / "dvc.lock").read_text()
    assert "generate@nuscenes:" in lock and "split@nuscenes:" in lock and "train_day@nuscenes:" not in lock
    run(["syn2real", "params", "use", "--set", "model.init=random", "--set", "model.pretrained_path=null"], tiny_repo)
    log = run(["dvc", "repro", target], tiny_repo)
    assert ran_stages(log) == ["check_params", "train_day@nuscenes", target], log
    assert (tiny_repo / "reports/metrics/nuscenes/nuscenes-day-mono.json").is_file()
    assert ran_stages(run(["dvc", "repro", target], tiny_repo)) == []
