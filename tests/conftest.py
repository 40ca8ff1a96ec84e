"""Shared test fixtures. Tests never touch the working tree's data: DVC/Snakemake runs happen in temp copies."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path
from typing import Iterator

import pytest

REPO = Path(__file__).resolve().parents[1]
os.environ.setdefault("DVC_NO_ANALYTICS", "1")
os.environ.setdefault("SYN2REAL_NO_STAGE_LOG", "1")
if os.environ.get("PYTEST_XDIST_WORKER"):
    import torch

    # `pytest -n 2` on 2 cores: one torch thread per worker process, so the two workers do not fight over the
    # cores. Only in-process: the environment (OMP_NUM_THREADS) stays as it is, so the DVC and Snakemake runs
    # the tests start keep torch's default thread count, which Snakemake's `threads: workflow.cores` matches
    # (their outputs are compared bit for bit).
    torch.set_num_threads(1)


def has_cuda() -> bool:
    import torch

    return torch.cuda.is_available()


# The modules that run whole DAGs, longest first. Under `pytest -n 2 --dist loadfile --no-loadscope-reorder`
# (the README's command) each module goes to one worker in this order, so the longest starts at once on one
# worker while the other takes the rest; in file order test_pipeline would start halfway through the suite.
LONGEST_FIRST = ("test_pipeline", "test_real_dag", "test_reliability", "test_train_objectives", "test_bad_input",
                 "test_train_loop", "test_predict_memory", "test_runner_guard")


def run_longest_first(items: list) -> None:
    """Reorder `items` in place: LONGEST_FIRST's modules first, in that order; the rest keep theirs."""
    def rank(item) -> int:
        name = item.module.__name__.rsplit(".", 1)[-1] if item.module else ""
        return LONGEST_FIRST.index(name) if name in LONGEST_FIRST else len(LONGEST_FIRST)

    items.sort(key=rank)  # stable: the order inside each module, and among the others, is pytest's


def pytest_collection_modifyitems(config, items):
    if os.environ.get("PYTEST_XDIST_WORKER"):
        run_longest_first(items)
    if has_cuda():
        return
    skip = pytest.mark.skip(reason="needs a CUDA device")
    for item in items:
        if "gpu" in item.keywords:
            item.add_marker(skip)


class ModuleTmp:
    """`tmp_path_factory.mktemp` for one test module's shared fixtures, all under one removable folder."""

    def __init__(self, root: Path):
        self.root = root

    def mktemp(self, name: str) -> Path:
        index = sum(1 for _ in self.root.glob(f"{name}*"))  # numbered, as pytest's: repeated names don't clash
        path = self.root / f"{name}{index}"
        path.mkdir(parents=True)
        return path


@pytest.fixture(scope="module")
def module_tmp(tmp_path_factory, request) -> Iterator[ModuleTmp]:
    """Folders for a module's shared fixtures, removed once the module's tests are done and all passed.

    pytest otherwise keeps every module fixture's folder to the end of the session; the DAG runs leave
    checkpoints and DVC caches of hundreds of MB each, and their sum once filled a CI disk.
    """
    failed_before = request.session.testsfailed
    root = tmp_path_factory.mktemp(request.module.__name__.rsplit(".", 1)[-1])
    yield ModuleTmp(root)
    if request.session.testsfailed == failed_before:
        shutil.rmtree(root, ignore_errors=True)


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO


def copy_repo(dest: Path) -> Path:
    """Copy the tracked + untracked-not-ignored files of the repo into `dest` and make it a fresh git repo."""
    listed = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=REPO, check=True,
                            capture_output=True).stdout.decode().split("\0")
    for rel in filter(None, listed):
        src = REPO / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    # A copy starts without results: the committed dvc.lock, metrics and curves of the default run would
    # otherwise make stages look up to date (or leave extra metric files) in the tiny-profile runs.
    for rel in ("dvc.lock", "reports/metrics", "reports/plots", "reports/headline.json",
                "reports/benchmarks/stage_times.tsv"):
        target = dest / rel
        if target.is_dir():
            shutil.rmtree(target)
        elif target.exists():
            target.unlink()
    env = {**os.environ, "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
           "GIT_COMMITTER_EMAIL": "t@t"}
    for cmd in (["git", "init", "-q"], ["git", "add", "-A"], ["git", "commit", "-qm", "copy"]):
        subprocess.run(cmd, cwd=dest, check=True, env=env, capture_output=True)
    # Outputs hard-linked to the DVC cache instead of copied (DVC makes them read-only): a tiny DAG's weights
    # take ~370 MB once instead of twice. `config.local` is git-ignored, so the copy stays clean.
    (dest / ".dvc" / "config.local").write_text("[cache]\n    type = \"reflink,hardlink,copy\"\n")
    return dest
