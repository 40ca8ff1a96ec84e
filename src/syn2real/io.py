"""Atomic file and folder writes: a temp path next to the target, then `os.replace`.

An interrupted writer leaves at most a `.tmp-*` sibling, never a half-written file under the final name, so
no later stage (or DVC/Snakemake) can mistake a partial artifact for a finished one.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Any, Iterator

from syn2real.errors import UserError


def _explain_os_error(err: OSError, path: Path) -> UserError:
    if err.errno == errno.ENOSPC:
        return UserError(f"no space left on the device while writing '{path}'; free some disk space "
                         f"(e.g. `dvc gc`, remove old runs under models/) and rerun. Nothing was left behind.")
    if err.errno in (errno.EACCES, errno.EROFS, errno.EPERM):
        return UserError(f"cannot write '{path}': the folder is read-only or not yours ({err.strerror}); "
                         f"fix its permissions or run from a writable checkout. Nothing was left behind.")
    return UserError(f"cannot write '{path}': {err}")


# torch.save reports a failed write (full disk, quota) as a RuntimeError from its C++ zip writer, not as an
# OSError; these are the messages it uses (seen on a CI disk that filled: "unexpected pos N vs M").
_TORCH_WRITE_FAILURE = re.compile(r"unexpected pos|iostream error|PytorchStreamWriter failed|file write failed")


def _explain_torch_write_failure(err: RuntimeError, path: Path) -> UserError:
    free_mb = shutil.disk_usage(path.parent).free / 2**20
    message = str(err).strip().splitlines()[-1][:200]  # torch puts the reason on the last line
    return UserError(f"writing '{path}' failed ({message}); {free_mb:.0f} MB are free on its disk, and a full "
                     f"disk is the usual cause: free some space (e.g. `dvc gc`, remove old runs under models/) "
                     f"and rerun. Nothing was left behind.")


@contextlib.contextmanager
def atomic_path(target: str | Path, *, directory: bool = False) -> Iterator[Path]:
    """Yield a temporary path; on success it replaces `target`, on any error it is removed.

    Args:
        target: final file or folder path.
        directory: create the temporary path as an empty folder.
    """
    target = Path(target)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        # The pid in the name lets a later writer of the same target remove what a killed one left behind.
        tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{target.name}-{os.getpid()}-", dir=target.parent))
    except OSError as err:
        raise _explain_os_error(err, target) from err
    work = tmp if directory else tmp / target.name
    try:
        yield work
        _swap(work, target, tmp)
        remove_stale_temps(target)
    except OSError as err:
        raise _explain_os_error(err, target) from err
    except RuntimeError as err:
        if not _TORCH_WRITE_FAILURE.search(str(err)):
            raise
        raise _explain_torch_write_failure(err, target) from err
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _swap(work: Path, target: Path, tmp: Path) -> None:
    """Rename `work` to `target`; an existing target folder is moved aside first, and put back on failure,
    so a failed swap (read-only folder, full disk) leaves the previous output unchanged."""
    if not target.is_dir() or target.is_symlink():
        os.replace(work, target)
        return
    aside = tmp.parent / f"{tmp.name}-old"  # a `.tmp-<name>-<pid>-*` name: a killed swap is cleaned later
    os.replace(target, aside)
    try:
        os.replace(work, target)
    except OSError:
        os.replace(aside, target)
        raise
    shutil.rmtree(aside, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by another user
        return True
    return True


def remove_stale_temps(target: str | Path) -> list[Path]:
    """Remove `.tmp-<name>-<pid>-*` siblings of `target` whose writer process is gone (killed mid-write).

    Temps of a live process (another writer of the same target) are left alone. Returns the removed paths.
    """
    target = Path(target)
    if any(part.startswith(".tmp-") for part in target.parent.parts):
        return []  # inside another writer's temp folder, which goes as a whole (and listing it costs time)
    pattern = re.compile(rf"\.tmp-{re.escape(target.name)}-(\d+)-[a-z0-9_]+(-old)?")
    removed = []
    for sibling in target.parent.glob(".tmp-*"):
        match = pattern.fullmatch(sibling.name)
        if match and int(match.group(1)) != os.getpid() and not _alive(int(match.group(1))):
            shutil.rmtree(sibling, ignore_errors=True)
            removed.append(sibling)
    return removed


def write_text(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json(path: str | Path, obj: Any) -> None:
    write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def write_bytes(path: str | Path, data: bytes) -> None:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def tree_digest(*paths: str | Path, skip: frozenset[str] = frozenset()) -> str:
    """SHA-256 of the files under `paths` (a file stands for itself): relative names and bytes, in sorted
    order, leaving out files named in `skip`. Equal digests mean equal contents."""
    h = hashlib.sha256()
    for path in map(Path, paths):
        files = sorted(f for f in path.rglob("*") if f.is_file()) if path.is_dir() else [path]
        for f in files:
            if f.name not in skip:
                h.update(str(f.relative_to(path) if path.is_dir() else f.name).encode() + b"\0")
                h.update(f.read_bytes())
    return h.hexdigest()
