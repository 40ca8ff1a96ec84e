"""Atomic outputs: an interrupted writer (exception in-process, SIGKILL of a real `syn2real generate`) leaves
the final path absent or unchanged, only `.tmp-*` siblings behind, and a rerun succeeds and cleans them up."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from syn2real import io as sio
from syn2real.cli import main
from syn2real.errors import UserError
from test_bad_input import write_params

REPO = Path(__file__).resolve().parents[1]


def temps(parent: Path) -> list[Path]:
    return sorted(parent.glob(".tmp-*"))


class Boom(RuntimeError):
    pass


def test_exception_inside_atomic_file_keeps_old_content(tmp_path):
    target = tmp_path / "metrics.json"
    with pytest.raises(Boom):
        with sio.atomic_path(target) as tmp:
            tmp.write_text('{"half": ')
            raise Boom()
    assert not target.exists() and temps(tmp_path) == []
    sio.write_text(target, "old\n")
    with pytest.raises(Boom):
        with sio.atomic_path(target) as tmp:
            tmp.write_text("new, half written")
            raise Boom()
    assert target.read_text() == "old\n" and temps(tmp_path) == []


def test_exception_inside_atomic_folder_keeps_old_folder(tmp_path):
    target = tmp_path / "index"
    with sio.atomic_path(target, directory=True) as tmp:
        (tmp / "train.csv").write_text("a\n1\n")
    with pytest.raises(Boom):
        with sio.atomic_path(target, directory=True) as tmp:
            (tmp / "train.csv").write_text("a\n2\n")
            (tmp / "extra.csv").write_text("x")
            raise Boom()
    assert sorted(p.name for p in target.iterdir()) == ["train.csv"]
    assert (target / "train.csv").read_text() == "a\n1\n" and temps(tmp_path) == []
    with sio.atomic_path(target, directory=True) as tmp:  # a successful rewrite replaces the folder whole
        (tmp / "val.csv").write_text("b\n")
    assert sorted(p.name for p in target.iterdir()) == ["val.csv"] and temps(tmp_path) == []


def test_torch_save_on_a_full_disk_is_a_clear_error_and_leaves_nothing(tmp_path, monkeypatch):
    """torch.save raises RuntimeError, not OSError, when the disk fills mid-write (the CI disk once did)."""
    import torch

    target = tmp_path / "state.pt"
    sio.write_text(target, "previous state")

    def full_disk_save(obj, path):
        Path(path).write_bytes(b"PK half a zip")
        raise RuntimeError("[enforce fail at inline_container.cc:672] . unexpected pos 66512960 vs 66512856")

    monkeypatch.setattr(torch, "save", full_disk_save)
    with pytest.raises(UserError, match=r"writing '.*state.pt' failed \(.*unexpected pos.*\); \d+ MB are free"):
        with sio.atomic_path(target) as tmp:
            torch.save({"w": 1}, tmp)
    assert target.read_text() == "previous state" and temps(tmp_path) == []
    with pytest.raises(RuntimeError, match="^shape mismatch$"):  # other RuntimeErrors pass through unchanged
        with sio.atomic_path(target) as tmp:
            raise RuntimeError("shape mismatch")


def test_failed_rename_puts_the_old_folder_back(tmp_path, monkeypatch):
    target = tmp_path / "index"
    with sio.atomic_path(target, directory=True) as tmp:
        (tmp / "train.csv").write_text("old")
    real = os.replace

    def replace(src, dst):  # moving the old folder aside works, installing the new one fails
        if Path(dst) == target and not Path(src).name.endswith("-old"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(src, dst)

    monkeypatch.setattr(sio.os, "replace", replace)
    with pytest.raises(UserError, match="no space left on the device while writing"):
        with sio.atomic_path(target, directory=True) as tmp:
            (tmp / "train.csv").write_text("new")
    assert (target / "train.csv").read_text() == "old" and temps(tmp_path) == []


@pytest.mark.parametrize("code, text", [(errno.ENOSPC, "no space left"), (errno.EROFS, "read-only"),
                                        (errno.EACCES, "read-only")])
def test_os_errors_inside_the_writer_become_user_errors(tmp_path, code, text):
    target = tmp_path / "out.bin"
    with pytest.raises(UserError, match=text) as err:
        with sio.atomic_path(target):
            raise OSError(code, os.strerror(code))
    assert str(target) in str(err.value) and not target.exists() and temps(tmp_path) == []


def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_rerun_removes_temps_of_dead_writers_only(tmp_path):
    target = tmp_path / "raw"
    dead = tmp_path / f".tmp-raw-{_dead_pid()}-abc_12xy"
    (dead / "images").mkdir(parents=True)
    dead_aside = tmp_path / f".tmp-raw-{_dead_pid()}-q9z8y7x6-old"
    dead_aside.mkdir()
    live = tmp_path / f".tmp-raw-{os.getppid()}-zzzzzzzz"  # our parent is alive: another writer at work
    live.mkdir()
    other = tmp_path / f".tmp-raw2-{_dead_pid()}-abcdefgh"  # a temp of another target
    other.mkdir()
    sio.write_text(target, "done")
    assert target.read_text() == "done"
    assert temps(tmp_path) == sorted([live, other])


def _images(paths: list[Path]) -> int:
    return sum(1 for t in paths for _ in t.rglob("*.png"))


def test_sigkill_during_generate_leaves_no_output_and_rerun_succeeds(tmp_path):
    # a world big enough (~2 s to render) that the kill lands mid-write
    params = write_params(tmp_path / "params.yaml", "world.presets.nuscenes.scenes=6",
                          "world.presets.nuscenes.frames_per_scene=12")
    out = tmp_path / "raw" / "nuscenes"
    cmd = [sys.executable, "-m", "syn2real.cli", "generate", "--dataset", "nuscenes", "--out", str(out),
           "--params", str(params)]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "SYN2REAL_NO_STAGE_LOG": "1"}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while _images(temps(out.parent)) < 3 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "generate finished before it could be killed"
    assert not out.exists()
    left = temps(out.parent)
    assert left and _images(left) >= 3  # the half-written render stayed in its temp
    assert [p for p in out.parent.iterdir() if p not in left] == []
    assert main(cmd[3:]) == 0  # the same command again, in-process
    assert (out / "frames.csv").is_file() and (out / "SOURCE.json").is_file()
    assert temps(out.parent) == []  # the killed writer's temp is gone
