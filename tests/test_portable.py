"""Portable numerics of the data stages (syn2real/portable.py): numpy's AVX-512 kernels are off for `generate`
and `pair` run as commands, so the embedded world has the same bytes on every x86-64 CPU."""

from __future__ import annotations

import hashlib
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from syn2real import portable
from syn2real.config import deep_merge, read_yaml

REPO = Path(__file__).resolve().parents[1]
OURS = portable.PORTABLE_VALUE

# sha256 (16 hex digits) over the relative paths and bytes of the tiny profile's RobotCar-like world
# (params.yaml + params/tiny.yaml), rendered by `syn2real generate` with numpy's AVX-512 kernels off: the world an
# AVX2-only CPU renders (linux x86_64, numpy 1.26.4, opencv 4.10). Rendered with AVX-512 on, 12 of its 45 files
# differ (2026-12-25, AMD EPYC with AVX-512). A deliberate change of the world or of those params changes it too:
# then recompute it with `tree_digest` below.
TINY_ROBOTCAR = "20238a1802615cea"


def tree_digest(root: Path) -> str:
    h = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        h.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:16]


def child_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != portable.NUMPY_ENV}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO / "src"), env.get("PYTHONPATH", "")])
    return {**env, **extra}


def after_cli_help(command: str, code: str, **env: str) -> subprocess.CompletedProcess:
    """Run `cli.main([command, '--help'])` in a fresh interpreter, then `code` there."""
    probe = (f"from syn2real import cli\ntry:\n    cli.main([{command!r}, '--help'])\nexcept SystemExit:\n"
             f"    pass\n{code}")
    return subprocess.run([sys.executable, "-c", probe], env=child_env(**env), capture_output=True, text=True,
                          check=True)


def test_sets_the_variable_only_before_numpy_loads_and_never_over_the_users():
    env: dict[str, str] = {}
    assert portable.use_portable_numpy(env, loaded={}) and env == {portable.NUMPY_ENV: OURS}
    late: dict[str, str] = {}
    assert not portable.use_portable_numpy(late, loaded={"numpy": object()}) and late == {}
    for users in ("", "AVX512F"):
        mine = {portable.NUMPY_ENV: users}
        assert not portable.use_portable_numpy(mine, loaded={}) and mine == {portable.NUMPY_ENV: users}
    assert portable.use_portable_numpy({portable.NUMPY_ENV: OURS}, loaded={})


@pytest.mark.parametrize("command, portable_kernels", [("generate", True), ("pair", True), ("evaluate", False)])
def test_data_commands_run_with_numpys_avx512_kernels_off(command, portable_kernels):
    code = ("import json, os, numpy\nfeatures = numpy.core._multiarray_umath.__cpu_features__\n"
            "print(json.dumps({'env': os.environ.get('NPY_DISABLE_CPU_FEATURES'), "
            "'avx512': any(features.get(f, False) for f in " + repr(portable.NUMPY_AVX512) + ")}))")
    out = after_cli_help(command, code).stdout
    state = json.loads(out.strip().splitlines()[-1])
    assert (state["env"] == OURS) is portable_kernels
    if portable_kernels:  # off whether disabled or absent; on an AVX-512 CPU only the variable turns them off
        assert state["avx512"] is False


def test_a_users_own_numpy_features_are_kept_and_named():
    done = after_cli_help("pair", "import os\nprint(os.environ['NPY_DISABLE_CPU_FEATURES'])",
                          NPY_DISABLE_CPU_FEATURES="AVX512_ICL")
    assert done.stdout.strip().splitlines()[-1] == "AVX512_ICL"
    assert "NPY_DISABLE_CPU_FEATURES='AVX512_ICL' is your own choice" in done.stderr


@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="the digest is of x86-64 numpy kernels")
def test_generate_renders_the_avx2_world_on_every_x86_cpu(tmp_path):
    params = tmp_path / "params.yaml"
    merged = deep_merge(read_yaml(REPO / "params.yaml"), read_yaml(REPO / "params" / "tiny.yaml"))
    params.write_text(yaml.safe_dump(merged, sort_keys=False))
    out = tmp_path / "robotcar"
    subprocess.run([sys.executable, "-m", "syn2real.cli", "generate", "--dataset", "robotcar", "--out", str(out),
                    "--params", str(params)], env=child_env(), cwd=tmp_path, check=True,
                   capture_output=True)
    assert tree_digest(out) == TINY_ROBOTCAR, (
        "the tiny RobotCar-like world is not the AVX2 CPU's: if the world or its params changed on purpose, "
        "update TINY_ROBOTCAR; otherwise this machine's numpy/OpenCV round differently (see syn2real/portable.py)")
