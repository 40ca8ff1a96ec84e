"""Pipeline overheads: no-op `dvc repro` time and which stages rerun after a one-key params change.

    python benchmarks/bench_dvc.py            # tiny profile in a temporary git copy (about 4 minutes)
    python benchmarks/bench_dvc.py --in-place # no-op timing only, on this checkout (after a `dvc repro`)
    python benchmarks/bench_dvc.py --quick    # smoke: `dvc status` / `snakemake -n` in a copy (seconds)

Writes reports/benchmarks/dvc.tsv.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from common import median_time, write_tsv  # noqa: E402

ENV = {**os.environ, "DVC_NO_ANALYTICS": "1", "SYN2REAL_NO_STAGE_LOG": "1",
       "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
KEYS = {"train_ra.beta": "2.0", "train_sa.variants.sa-cv.w_cv": "0.5", "evaluate.clamp_max": "70.0",
        "pair.seed": "3"}


def sh(cmd: list[str], cwd: Path) -> str:
    done = subprocess.run(cmd, cwd=cwd, env=ENV, capture_output=True, text=True)
    if done.returncode:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
    return done.stdout + done.stderr


def reruns_after(root: Path, key: str, value: str) -> tuple[list[str], list[str]]:
    """(stages dvc status calls stale, rules snakemake would rerun) after setting key=value, then undo."""
    original = (root / "params.yaml").read_text()
    sh(["syn2real", "params", "use", "--set", f"{key}={value}"], root)
    stale = sorted(json.loads(sh(["dvc", "status", "--json"], root) or "{}"))
    # The target goes first: --rerun-triggers takes several values and would swallow a target after it.
    dry = sh(["snakemake", "tables", "--cores", "2", "-n", "--rerun-triggers", "params"], root)
    # Snakemake prints its job table twice (before and after the job list): a set.
    rules = sorted({f"{r}x{n}" for r, n in re.findall(r"^(\w+)\s+(\d+)$", dry, flags=re.M) if r != "total"})
    (root / "params.yaml").write_text(original)
    return stale, rules


def dry_runs(root: Path, repeats: int) -> list[list[object]]:
    """DAG load + status cost without running anything: `dvc status` and `snakemake -n` (fresh copy)."""
    rows = []
    for what, cmd in (("dvc status (nothing built)", ["dvc", "status"]),
                      ("snakemake -n tables (nothing built)", ["snakemake", "--cores", "1", "-n", "tables"])):
        med, runs = median_time(lambda: sh(cmd, root), repeats=repeats, warmup=0)
        rows.append([what, med, " ".join(f"{t:.2f}" for t in runs), ""])
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--in-place", action="store_true")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    if args.in_place:
        root = Path.cwd()
        noop, runs = median_time(lambda: sh(["dvc", "repro"], root), repeats=args.repeats)
        write_tsv("dvc_noop_default", ["what", "median_s", "runs_s"],
                  [["dvc repro (no-op, default DAG)", noop, " ".join(f"{t:.2f}" for t in runs)]])
        return 0
    from conftest import copy_repo

    with tempfile.TemporaryDirectory() as tmp:
        root = copy_repo(Path(tmp))
        if args.quick:
            write_tsv("dvc_quick", ["what", "median_s", "runs_s", "snakemake"], dry_runs(root, args.repeats),
                      ["smoke only: nothing was built, so these time DAG loading and status checks"])
            return 0
        sh(["syn2real", "params", "use", "params/tiny.yaml"], root)
        sh(["git", "commit", "-qam", "tiny"], root)
        sh(["dvc", "repro"], root)
        # A real Snakemake run over the same outputs (byte-identical), not --touch: only a run records the
        # params provenance that Snakemake's rerun triggers compare against.
        sh(["snakemake", "--cores", "2", "--forceall", "tables", "world_figure"], root)
        noop, runs = median_time(lambda: sh(["dvc", "repro"], root), repeats=args.repeats)
        rows = [["dvc repro (no-op, tiny DAG)", f"{noop:.2f}", " ".join(f"{t:.2f}" for t in runs), ""]]
        for key, value in KEYS.items():
            stale, rules = reruns_after(root, key, value)
            rows.append([f"set {key}={value}", "", "dvc stale: " + ",".join(stale), "snakemake: " + ",".join(rules)])
        write_tsv("dvc", ["what", "median_s", "detail", "snakemake"], rows,
                  ["target: no-op dvc repro < 5 s",
                   "dvc status names the stages whose own params changed (dvc repro then reruns what follows "
                   "them); snakemake -n lists every job it would rerun, downstream included"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
