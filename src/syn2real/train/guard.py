"""Runner interplay of a training process: one trainer per resume folder, and no trainer outliving its runner.

Two trainers on one `.cache/train/<ds>/<run>/` would overwrite each other's resume state, and a trainer whose
`dvc repro` / `snakemake` was killed would go on as an orphan and later write the weights folder behind the
user's back. `resume_lock` holds an `fcntl.flock` on `<state_dir>/lock` for the whole fit; the kernel drops
it when the process ends however it ends, so a lock is never stale. `die_with_runner` turns the death of the
runner into a SIGTERM, which the loop's handler answers by saving the resume state and stopping without
writing the weights folder.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Iterator

from syn2real.errors import UserError

LOCK_FILE = "lock"
PR_SET_PDEATHSIG = 1  # linux/prctl.h
# A runner may start the command through a shell that stays alive as the trainer's parent (dash does not
# exec the last command of `sh -c`, bash does): then the runner is the shell's parent.
SHELLS = frozenset({"sh", "dash", "bash", "zsh", "ksh", "fish"})
POLL_S = 1.0
_watching = False  # one watcher per process (stages run in-process in the tests)


@contextlib.contextmanager
def resume_lock(state_dir: str | Path, enabled: bool = True) -> Iterator[None]:
    """Hold an exclusive lock on `state_dir` (its `lock` file holds the holder's PID) for the block.

    Raises:
        UserError: another live process holds it (naming that PID and how to proceed).
    """
    if not enabled:
        yield
        return
    import fcntl

    path = Path(state_dir) / LOCK_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            if err.errno not in (errno.EWOULDBLOCK, errno.EACCES):
                raise
            handle.seek(0)
            holder = handle.read().strip() or "unknown"
            raise UserError(
                f"the resume folder '{state_dir}' is in use by another training process (PID {holder}), which "
                f"holds its lock file '{path}'; two trainers on one folder would overwrite each other's state. "
                f"Wait for that run to finish or stop it (`kill {holder}`, it saves its state and a rerun "
                f"resumes), or pass another --state-dir.") from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        try:
            yield
        finally:
            path.unlink(missing_ok=True)  # still locked here: a later trainer creates and locks a new file
            with contextlib.suppress(OSError):  # a finished run leaves no folder (a failed one keeps its state)
                path.parent.rmdir()


def parent_of(pid: int) -> int | None:
    """The parent PID of `pid` from /proc (None where /proc is missing or the process is gone)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return int(stat.rsplit(")", 1)[1].split()[1])  # the name in (...) may hold spaces; ppid follows the state


def process_name(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/comm").read_text().strip()
    except OSError:
        return ""


def watched_chain() -> list[tuple[int, int | None]]:
    """(pid, its expected parent) of the processes whose reparenting means the runner is gone.

    Always our own (pid, parent); when the parent is a shell, also (shell, runner).
    """
    parent = os.getppid()
    chain: list[tuple[int, int | None]] = [(os.getpid(), parent)]
    if process_name(parent) in SHELLS:
        chain.append((parent, parent_of(parent)))
    return chain


def runner_gone(chain: list[tuple[int, int | None]]) -> bool:
    """True once a watched process has been reparented (its parent died), or the shell itself is gone."""
    for pid, expected in chain:
        now = os.getppid() if pid == os.getpid() else parent_of(pid)
        if now != expected:
            return True
    return False


def set_parent_death_signal(sig: int = signal.SIGTERM) -> bool:
    """Linux: have the kernel send `sig` when the parent thread dies (prctl PR_SET_PDEATHSIG)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def detached() -> bool:
    """True when the user asked this process to survive its parent (nohup, setsid) or it is init's child."""
    hup_ignored = hasattr(signal, "SIGHUP") and signal.getsignal(signal.SIGHUP) == signal.SIG_IGN
    own_session = hasattr(os, "getsid") and os.getsid(0) == os.getpid()
    return hup_ignored or own_session or os.getppid() <= 1


def die_with_runner(poll_s: float = POLL_S) -> None:
    """SIGTERM this process when the runner that started it dies (call once at trainer start).

    The kernel's parent-death signal covers the direct parent at once; a daemon thread polling the parent
    chain covers a shell between runner and trainer, and platforms without prctl. A trainer asked to outlive
    its parent is left alone: one started under `nohup` (SIGHUP ignored) or `setsid` (its own session
    leader), or whose parent is already init.
    """
    global _watching
    if _watching or detached():
        return
    _watching = True
    chain = watched_chain()
    set_parent_death_signal()
    if runner_gone(chain):  # the parent died before the signal was armed
        os.kill(os.getpid(), signal.SIGTERM)
        return

    def poll() -> None:
        while not runner_gone(chain):
            time.sleep(poll_s)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=poll, name="syn2real-runner-watch", daemon=True).start()
