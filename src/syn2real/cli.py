"""`syn2real <command> ...`: one command per pipeline stage plus a few tools.

Each command lives in its own module under `syn2real.stages` and exposes `main(argv) -> int`; modules are
imported lazily so `syn2real --help` stays fast and a broken optional dependency only affects its command.
"""

from __future__ import annotations

import datetime
import fcntl
import importlib
import os
import sys
import time
from pathlib import Path

from syn2real.errors import UserError

COMMANDS: dict[str, tuple[str, str]] = {
    "generate": ("syn2real.stages.generate", "render an embedded-world preset into data/raw/<dataset>"),
    "world_figure": ("syn2real.stages.world_figure", "grid of every preset x condition with its depth"),
    "split": ("syn2real.stages.split", "build train/val/test index tables for one dataset"),
    "pair": ("syn2real.stages.pair", "translate daytime training frames to synthetic night/rain (Phi_aug)"),
    "train_day": ("syn2real.stages.train_day", "train the daytime Manydepth model (self-supervised)"),
    "prior": ("syn2real.stages.prior", "daytime depth distribution Dist_day from the day model"),
    "train_sa": ("syn2real.stages.train_sa", "synthetic adaptation (L_d, L_cv, L_T)"),
    "train_ra": ("syn2real.stages.train_ra", "real adaptation (consistency reweighting, KL prior)"),
    "evaluate": ("syn2real.stages.evaluate", "metrics per condition for one weights folder on one test set"),
    "figures": ("syn2real.stages.figures", "synthetic-vs-real gap (figure + gap.json) and consistency maps"),
    "tables": ("syn2real.stages.tables", "the paper's tables and figures from our metrics"),
    "calibration": ("syn2real.stages.calibration", "the world's calibration targets: paper, measured, met"),
    "predict": ("syn2real.stages.predict", "depth for your own images from a Manydepth-format folder"),
    "paper_map": ("syn2real.stages.paper_map", "docs/paper_map.md: every equation of the paper -> its code"),
    "params": ("syn2real.stages.params_tool", "validate params.yaml or switch it to a profile"),
    "doctor": ("syn2real.stages.doctor", "versions, devices, dataset roots, DAG agreement"),
}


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
    # Busy-waiting OpenMP threads make small tensor ops ~50x slower on a shared 2-core machine; must be set
    # before torch is imported. Export OMP_WAIT_POLICY=ACTIVE to override on a dedicated box.
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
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


PIPELINE_STAGES = frozenset(COMMANDS) - {"predict", "params", "doctor"}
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
