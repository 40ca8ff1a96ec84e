"""Atomic file and folder writes: a temp path next to the target, then `os.replace`.

An interrupted writer leaves at most a `.tmp-*` sibling, never a half-written file under the final name, so
no later stage (or DVC/Snakemake) can mistake a partial artifact for a finished one.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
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
        tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{target.name}-", dir=target.parent))
    except OSError as err:
        raise _explain_os_error(err, target) from err
    work = tmp if directory else tmp / target.name
    try:
        yield work
        if target.is_dir() and not target.is_symlink():
            shutil.rmtree(target)
        os.replace(work, target)
    except OSError as err:
        raise _explain_os_error(err, target) from err
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def write_text(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json(path: str | Path, obj: Any) -> None:
    write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def write_bytes(path: str | Path, data: bytes) -> None:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
