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


LOW_SPACE_MB = 256  # below this much free space, a write error without a reason is taken for a full disk


def free_mb(path: str | Path) -> float | None:
    """Free space in MB on the disk that holds `path` (its nearest existing ancestor), None if unknown."""
    for folder in (Path(path), *Path(path).absolute().parents):
        try:
            return shutil.disk_usage(folder).free / 2**20
        except OSError:
            continue
    return None


def _failed_file(err: OSError, path: Path, work: Path | None) -> str:
    """' (file ...)' naming the file that failed, under its final name rather than the temp one."""
    name = err.filename or ""
    if name and work is not None:
        name = str(name).replace(str(work), str(path))
    return f" (file '{name}')" if name and str(name) != str(path) else ""


def _explain_os_error(err: OSError, path: Path, work: Path | None = None, *,
                      outcome: str = "Nothing was left behind.") -> UserError:
    """A UserError naming the output, the file that failed, the cause and the fix.

    Args:
        err: the error of the write, rename or folder creation.
        path: the final output. work: its temp path (names in `err` are shown under the final name).
        outcome: the sentence on what the failure left (true for an `atomic_path` write: the temp is removed
            and an existing output is unchanged).
    """
    where = f"'{path}'{_failed_file(err, path, work)}"
    free = free_mb(path.parent)
    free_text = f"{free:.0f} MB are free on its disk" if free is not None else "its free space is unknown"
    fix = "free some disk space (e.g. `dvc gc`, remove old runs under models/) and rerun."
    if err.errno in (errno.ENOSPC, errno.EDQUOT):
        cause = "no space left on the device" if err.errno == errno.ENOSPC else "the disk quota is exceeded"
        return UserError(f"{cause} while writing {where}; {free_text}: {fix} {outcome}")
    if err.errno in (errno.EACCES, errno.EROFS, errno.EPERM):
        return UserError(f"cannot write {where}: the folder is read-only or not yours ({err.strerror}); "
                         f"fix its permissions or run from a writable checkout. {outcome}")
    reason = str(err).replace(str(work), str(path)) if work is not None else str(err)
    if err.errno is None and free is not None and free < LOW_SPACE_MB:
        # OpenCV's imwrite only returns False on a full disk; its callers raise OSError without an errno
        return UserError(f"no space left on the device while writing {where} ({reason}); only {free_text}: "
                         f"{fix} {outcome}")
    return UserError(f"cannot write {where}: {reason}; {free_text}. Check that the disk is not full and the "
                     f"folder is writable, then rerun. {outcome}")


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
        raise _explain_os_error(err, target, work) from err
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


@contextlib.contextmanager
def atomic_files(*targets: str | Path) -> Iterator[tuple[Path, ...]]:
    """Temp paths for several files that form one result; they replace the targets together, or none does.

    Only when the block succeeds are the files renamed into place, in the order given (put the file that
    marks the result as done last): each existing target is first moved aside into its temp folder and,
    should a later rename fail, every target is put back as it was. On any error the temps go, so a failure
    leaves the previous set (or no set) and never a mix of old and new files.
    """
    targets = tuple(Path(t) for t in targets)
    tmps: list[Path] = []
    try:
        for target in targets:
            target.parent.mkdir(parents=True, exist_ok=True)
            tmps.append(Path(tempfile.mkdtemp(prefix=f".tmp-{target.name}-{os.getpid()}-", dir=target.parent)))
    except OSError as err:
        for tmp in tmps:
            shutil.rmtree(tmp, ignore_errors=True)
        raise _explain_os_error(err, targets[len(tmps)], outcome=_set_outcome(targets, True)) from err
    works = tuple(tmp / target.name for tmp, target in zip(tmps, targets))
    try:
        yield works
        _swap_set(works, targets, tmps)
        for target in targets:
            remove_stale_temps(target)
    except _SwapError as swap:
        raise _explain_os_error(swap.err, swap.target, swap.work,
                                outcome=_set_outcome(targets, swap.restored)) from swap.err
    except OSError as err:
        target, work = next(((t, w) for t, w in zip(targets, works) if str(w) == str(err.filename or "")),
                            (targets[0], works[0]))
        raise _explain_os_error(err, target, work, outcome=_set_outcome(targets, True)) from err
    except RuntimeError as err:
        if not _TORCH_WRITE_FAILURE.search(str(err)):
            raise
        raise _explain_torch_write_failure(err, targets[0]) from err
    finally:
        for tmp in tmps:
            shutil.rmtree(tmp, ignore_errors=True)


def _set_outcome(targets: tuple[Path, ...], intact: bool) -> str:
    """The sentence on what a failed `atomic_files` left, true to the state of the targets."""
    names = ", ".join(f"'{t.name}'" for t in targets)
    if not intact:
        return (f"Putting the previous {names} back failed too, so they may be a mix of old and new files: "
                f"rerun to write all of them again.")
    present = [t for t in targets if t.exists()]
    if not present:
        return f"None of {names} was written, and no temp file was left behind."
    kept = "they keep" if len(present) == len(targets) else "the ones present keep"
    return f"{names} were not replaced: {kept} the previous results, and no temp file was left behind."


class _SwapError(Exception):
    """A failed rename of `atomic_files`, after the renames before it were undone (`restored`: cleanly)."""

    def __init__(self, err: OSError, target: Path, work: Path, restored: bool):
        super().__init__(str(err))
        self.err, self.target, self.work, self.restored = err, target, work, restored


def _swap_set(works: tuple[Path, ...], targets: tuple[Path, ...], tmps: list[Path]) -> None:
    """Rename every work file onto its target; on a failed rename undo the renames done so far."""
    done: list[list] = []  # [target, where its previous file went (None: there was none), new file installed]
    for work, target, tmp in zip(works, targets, tmps):
        entry = [target, tmp / f"{target.name}.previous" if target.exists() else None, False]
        try:
            if entry[1] is not None:
                os.replace(target, entry[1])
            done.append(entry)
            os.replace(work, target)
            entry[2] = True
        except OSError as err:
            raise _SwapError(err, target, work, _undo(done)) from err


def _undo(done: list[list]) -> bool:
    """Put the previous files back in reverse order; False if any could not be."""
    ok = True
    for target, aside, installed in reversed(done):
        try:
            if aside is not None:
                os.replace(aside, target)
            elif installed:
                os.unlink(target)
        except OSError:
            ok = False
    return ok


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


def json_text(obj: Any) -> str:
    """The JSON text every metrics/summary file of the project is written with (sorted keys, indent 2)."""
    return json.dumps(obj, indent=2, sort_keys=True) + "\n"


def write_json(path: str | Path, obj: Any) -> None:
    write_text(path, json_text(obj))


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
