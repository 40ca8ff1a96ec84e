"""`syn2real <command> ...`: one command per pipeline stage plus a few tools.

Each command lives in its own module under `syn2real.stages`, found by its docstring's first line
("`syn2real <command> ...`: help"), and exposes `main(argv) -> int`; modules are imported lazily so
`syn2real --help` stays fast and a broken optional dependency only affects its command.
"""

from __future__ import annotations

import ast
import datetime
import fcntl
import importlib
import os
import re
import sys
import time
from pathlib import Path

from syn2real import portable
from syn2real.errors import UserError

STAGES_DIR = Path(__file__).resolve().parent / "stages"
# A command module's docstring starts "`syn2real <command> [args]`: <one-line help>".
_HEAD = re.compile(r"^`syn2real (\w+)[^`]*`: (.+)$")
TOOLS = frozenset({"predict", "params", "doctor"})  # commands that are no pipeline stage


def discover_commands(stages_dir: Path = STAGES_DIR) -> dict[str, tuple[str, str]]:
    """``{command: (module, help)}`` of every module in `stages_dir` whose docstring names its command, so a
    new stage is its module, its params section and its dvc.yaml entry (nothing to register here). Read with
    `ast`, without importing: `syn2real --help` stays fast and a broken optional import affects one command."""
    found = {}
    for path in sorted(stages_dir.glob("*.py")):
        doc = ast.get_docstring(ast.parse(path.read_text(), filename=str(path)))
        head = _HEAD.match(doc.splitlines()[0]) if doc else None
        if head:
            found[head.group(1)] = (f"syn2real.stages.{path.stem}", head.group(2))
    return found


COMMANDS = discover_commands()


def _usage() -> str:
    width = max(map(len, COMMANDS))
    lines = ["usage: syn2real <command> [options]", "", "commands:"]
    lines += [f"  {name:<{width}}  {help_}" for name, (_, help_) in COMMANDS.items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"syn2real: unknown command '{name}'.\n\n{_usage()}", file=sys.stderr)
        return 2
    # OpenMP threads that spin while they wait make the step 1.6-2.2x slower beside one busy process and only
    # 1.1-1.4x faster on a quiet 2-core machine (reports/benchmarks/wait_policy.tsv), so waiting threads sleep.
    # Must be set before torch is imported. On a dedicated quiet machine export GOMP_SPINCOUNT=300000
    # (libgomp's own default spin, which takes precedence over this) or OMP_WAIT_POLICY=ACTIVE.
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    if name in portable.DATA_COMMANDS and not portable.use_portable_numpy(os.environ):
        print(f"syn2real {name}: note: {portable.NUMPY_ENV}={os.environ.get(portable.NUMPY_ENV)!r} is your own "
              "choice, so numpy may use kernels that round differently on other CPUs, and these files may not be "
              "the same bytes as another machine's (syn2real/portable.py).", file=sys.stderr)
    module = importlib.import_module(COMMANDS[name][0])
    start = time.perf_counter()
    try:
        code = int(module.main(rest) or 0)
    except UserError as err:
        print(f"syn2real {name}: error: {one_paragraph(err)}", file=sys.stderr)
        code = 1
    if name in PIPELINE_STAGES:
        log_stage_time(name, rest, time.perf_counter() - start, code)
    return code


def one_paragraph(err: BaseException) -> str:
    """The error as one paragraph (torch re-raises DataLoader worker errors with the worker's traceback)."""
    text = str(err)
    if "Original Traceback" in text:
        text = text.rstrip().splitlines()[-1].split(": ", 1)[-1]
    return " ".join(text.split())


PIPELINE_STAGES = frozenset(COMMANDS) - TOOLS
# An ignored log (logs/ is in .gitignore): a run never dirties the git tree. A run worth keeping is copied
# to reports/benchmarks/ by hand (README "Results" says which).
STAGE_TIMES = Path("logs/stage_times.tsv")


def log_stage_time(name: str, argv: list[str], seconds: float, code: int) -> None:
    """Append one row per stage run (not a pipeline output: a log both runners share, under a lock)."""
    if os.environ.get("SYN2REAL_NO_STAGE_LOG"):
        return
    try:
        STAGE_TIMES.parent.mkdir(parents=True, exist_ok=True)
        with open(STAGE_TIMES, "a") as log:
            fcntl.flock(log, fcntl.LOCK_EX)
            if log.tell() == 0:
                log.write("finished_utc\tstage\ttarget\twall_s\texit_code\n")
            target = next((argv[i + 1] for i, a in enumerate(argv[:-1]) if a in ("--out", "--out-dir")), "")
            stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
            log.write(f"{stamp}\t{name}\t{target}\t{seconds:.2f}\t{code}\n")
    except OSError:
        pass  # timing is a convenience; never fail a stage because the log is not writable


if __name__ == "__main__":
    raise SystemExit(main())
