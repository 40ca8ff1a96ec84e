"""Runner interplay: one trainer per resume folder, and a trainer dies with the runner that started it.

Run as a script (`python tests/test_runner_guard.py OUT STATE`) it is a slow toy trainer (0.25 s a step, far
more steps than a test waits for) that follows its runner as `syn2real train_*` does; it writes
`STATE.started` after its first step and, when stopped by SIGTERM, `STATE.stopped` with the message.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from test_train_loop import PARAMS, ToyData, ToyObjective, _train  # noqa: E402

from syn2real.errors import UserError  # noqa: E402
from syn2real.io import write_text  # noqa: E402
from syn2real.train import checkpoint, guard  # noqa: E402
from syn2real.train.loop import TrainingInterrupted, fit  # noqa: E402

ENV = {**os.environ, "OMP_NUM_THREADS": "1"}


def _wait_for(path: Path, timeout: float = 60.0) -> None:
    end = time.monotonic() + timeout
    while not path.exists():
        assert time.monotonic() < end, f"{path} did not appear in {timeout} s"
        time.sleep(0.05)


def _start_trainer(tmp_path: Path, parent: list[str]) -> subprocess.Popen:
    """Start the slow toy trainer under `parent` (a command prefix) and wait for its first step."""
    cmd = parent + [sys.executable, __file__, str(tmp_path / "w"), str(tmp_path / "s")]
    proc = subprocess.Popen(cmd, env=ENV)
    _wait_for(tmp_path / "s.started")
    return proc


def test_a_second_trainer_on_one_resume_folder_names_the_holder(tmp_path):
    holder = _start_trainer(tmp_path, [])
    pid = int((tmp_path / "s.started").read_text())
    try:
        message = rf"'{re.escape(str(tmp_path / 's'))}' is in use by another training process \(PID {pid}\)"
        with pytest.raises(UserError, match=message + ".*pass another --state-dir"):
            _train(tmp_path / "w2", tmp_path / "s")
        assert (tmp_path / "s" / guard.LOCK_FILE).read_text().strip() == str(pid)
        assert not (tmp_path / "w2").exists()
    finally:
        holder.kill()
        holder.wait()
    # SIGKILL leaves no stale lock: the kernel dropped it with the process, so the next trainer runs
    assert _train(tmp_path / "w2", tmp_path / "s").steps == 18 and (tmp_path / "w2" / "net.pth").is_file()


def test_the_lock_is_released_on_error_in_the_same_process(tmp_path):
    with pytest.raises(TrainingInterrupted, match="SIGTERM at step 5"):
        _train(tmp_path / "w", tmp_path / "s", term_at=5)
    assert not (tmp_path / "s" / guard.LOCK_FILE).exists() and (tmp_path / "s" / checkpoint.STATE_FILE).is_file()
    assert _train(tmp_path / "w", tmp_path / "s").resumed_from_step == 5
    assert not (tmp_path / "s").exists()  # lock file and state go with the finished run


def test_sigterm_during_the_last_validation_writes_no_weights(tmp_path):
    from syn2real.train.convergence import Validation

    def measure() -> float:  # the runner dies while the last epoch's val metric is measured
        os.kill(os.getpid(), signal.SIGTERM)
        return 0.5

    validation = Validation("abs_rel", "val AbsRel", 3, 0.02, measure)
    with pytest.raises(TrainingInterrupted, match="SIGTERM at step 18"):  # 3 epochs x 6 steps: after the last
        fit(ToyObjective(), ToyData(), PARAMS, epochs=3, lr=PARAMS.lr, out_dir=tmp_path / "w",
            state_dir=tmp_path / "s", config={"toy": 1}, progress=False, validation=validation)
    assert not (tmp_path / "w").exists() and (tmp_path / "s" / checkpoint.STATE_FILE).is_file()


# dash, /bin/sh on Debian, keeps itself as the trainer's parent for `sh -c CMD` (as DVC runs commands with
# SHELL=/bin/sh); python's Popen is a runner without a shell, as bash's exec of a lone command gives.
RUNNER = [sys.executable, "-c", "import subprocess, sys; subprocess.run(sys.argv[1:])"]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("shell", [False, True], ids=["direct", "through-sh"])
def test_trainer_stops_when_its_runner_is_killed(tmp_path, shell):
    import shlex

    trainer = [sys.executable, __file__, str(tmp_path / "w"), str(tmp_path / "s")]
    runner = subprocess.Popen(RUNNER + (["sh", "-c", shlex.join(trainer)] if shell else trainer), env=ENV)
    _wait_for(tmp_path / "s.started")
    pid = int((tmp_path / "s.started").read_text())
    assert guard.parent_of(pid) != os.getpid()  # the runner (or its shell) is the trainer's parent
    runner.kill()  # SIGKILL: the runner gets no chance to stop its child
    runner.wait()
    _wait_for(tmp_path / "s.stopped", timeout=30)
    assert "stopped by SIGTERM" in (tmp_path / "s.stopped").read_text()
    assert (tmp_path / "s" / checkpoint.STATE_FILE).is_file()  # resumable ...
    assert not (tmp_path / "w").exists()  # ... and no weights folder written behind the user's back


def test_parent_of_reads_proc(tmp_path):
    if not Path("/proc/self/stat").exists():
        pytest.skip("no /proc")
    assert guard.parent_of(os.getpid()) == os.getppid()
    assert guard.parent_of(2**22 + 12345) is None


def test_a_nohup_trainer_is_left_alone():
    child = "import signal; from syn2real.train import guard; print(guard.detached())"
    out = subprocess.run(["nohup", sys.executable, "-c", child], capture_output=True, text=True, env=ENV)
    plain = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, env=ENV)
    assert (out.stdout.strip(), plain.stdout.strip()) == ("True", "False")


class SlowToy(ToyObjective):
    def __init__(self, marker: Path) -> None:
        super().__init__()
        self.marker = marker

    def step(self, batch: dict) -> dict:
        if self.calls == 1:  # atomically: the test reads it as soon as the name exists
            write_text(self.marker, str(os.getpid()))
        time.sleep(0.25)
        return super().step(batch)


def _slow_trainer(out: Path, state: Path) -> int:
    guard.die_with_runner(poll_s=0.2)
    try:
        fit(SlowToy(Path(f"{state}.started")), ToyData(), PARAMS, epochs=50, lr=PARAMS.lr, out_dir=out,
            state_dir=state, config={"toy": 1}, progress=False)
    except TrainingInterrupted as err:
        write_text(Path(f"{state}.stopped"), str(err))
        return 1
    return 0


if __name__ == "__main__":
    import torch

    torch.set_num_threads(1)
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    sys.exit(_slow_trainer(Path(sys.argv[1]), Path(sys.argv[2])))
