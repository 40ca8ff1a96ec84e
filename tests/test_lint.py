"""ruff passes on the repository, and CI lints before it runs exactly the README's test command."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _commands(text: str) -> list[str]:
    return [line.strip() for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]


def test_ci_lints_then_runs_the_readme_test_command():
    ci = _commands((REPO / ".ci" / "run").read_text())
    block = re.search(r"## Test\n\n```bash\n(.*?)```", (REPO / "README.md").read_text(), re.S).group(1)
    readme_test = block.splitlines()[0].split("#")[0].strip()
    assert readme_test == "python -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder"
    assert ci[-1] == readme_test
    assert ci.index("ruff check .") < len(ci) - 1  # the lint runs first and stops CI on a finding
    assert "ruff" in (REPO / "pyproject.toml").read_text().split("[project.optional-dependencies]")[1].split("\n")[1]


@pytest.mark.skipif(shutil.which("ruff") is None, reason="ruff not installed (pip install -e '.[dev]')")
def test_ruff_finds_nothing():
    out = subprocess.run(["ruff", "check", "."], cwd=REPO, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
