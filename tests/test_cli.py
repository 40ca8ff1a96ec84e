"""`syn2real <command>`: commands are found from the stage modules' docstrings, so adding a stage touches its
module, its params section and its dvc.yaml entry only."""

from __future__ import annotations

import re

from conftest import REPO
from syn2real import cli, dag


def test_every_stage_module_is_a_command_and_every_dag_command_exists():
    modules = {p.stem for p in cli.STAGES_DIR.glob("*.py")} - {"__init__"}
    assert {m for m, _ in cli.COMMANDS.values()} == {f"syn2real.stages.{m}" for m in modules}
    used = {re.match(r"syn2real (\w+)", c).group(1) for e in dag.load_dvc_yaml(REPO)["stages"].values()
            for c in ([e.get("do", e)["cmd"]] if isinstance(e.get("do", e)["cmd"], str) else e.get("do", e)["cmd"])}
    assert used <= set(cli.COMMANDS) and {"train_sa", "params", "paper_map"} <= used
    assert cli.COMMANDS["params"][0] == "syn2real.stages.params_tool"
    assert cli.PIPELINE_STAGES == set(cli.COMMANDS) - {"predict", "params", "doctor"}


def test_a_new_module_with_the_docstring_head_is_found_and_others_are_not(tmp_path):
    (tmp_path / "depth_hist.py").write_text('"""`syn2real depth_hist --run <r>`: a histogram of depths."""\n')
    (tmp_path / "helpers.py").write_text('"""Shared helpers (no command)."""\n')
    (tmp_path / "bare.py").write_text("X = 1\n")
    assert cli.discover_commands(tmp_path) == {"depth_hist": ("syn2real.stages.depth_hist", "a histogram of depths.")}


def test_help_lists_the_commands_and_an_unknown_one_is_refused(capsys):
    assert cli.main(["--help"]) == 0
    assert re.search(r"^  train_ra\s+Real Adaptation", capsys.readouterr().out, re.M)
    assert cli.main(["trian_ra"]) == 2
    assert "unknown command 'trian_ra'" in capsys.readouterr().err
