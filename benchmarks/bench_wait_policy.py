"""OpenMP wait policy of the training step, on a quiet CPU and beside busy processes.

    python benchmarks/bench_wait_policy.py [--steps 5] [--size 64x192] [--objectives day,sa,ra]
        [--loads 0,1] [--spins passive,1000,10000,default]

Each row times one training step configuration (bench_train.py's child: one process, one warm-up step, the
median of `--steps`) at torch's default thread count under one OpenMP wait setting, while `load` busy
processes (pure-Python loops, one core each) run beside it. Settings: `passive` (OMP_WAIT_POLICY=PASSIVE: a
waiting thread sleeps at once), a number N (GOMP_SPINCOUNT=N: it spins N iterations first), `default` (both
unset: libgomp spins 300,000 iterations, about 3 ms) and `active` (OMP_WAIT_POLICY=ACTIVE: it never sleeps).
`syn2real`'s commands set OMP_WAIT_POLICY=PASSIVE unless the environment sets it (src/syn2real/cli.py), and
GOMP_SPINCOUNT, where set, overrides it; this table is what that default rests on. Writes
reports/benchmarks/wait_policy.tsv with each row's ratio to `passive` at the same load and objective.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_train import child_argv  # noqa: E402
from common import parse_size, run_child, write_tsv  # noqa: E402

COLUMNS = ["objective", "phase", "height", "width", "batch", "load", "setting", "median_s", "min_s",
           "vs_passive"]
BUSY = "while True: pass"


def setting_env(setting: str) -> dict[str, str | None]:
    """The environment of one wait setting (None removes a variable)."""
    if setting in ("passive", "active"):
        return {"OMP_WAIT_POLICY": setting.upper(), "GOMP_SPINCOUNT": None}
    if setting == "default":
        return {"OMP_WAIT_POLICY": None, "GOMP_SPINCOUNT": None}
    if not setting.isdigit():
        raise SystemExit(f"unknown wait setting {setting!r}: passive, active, default or a spin count")
    return {"OMP_WAIT_POLICY": None, "GOMP_SPINCOUNT": setting}


@contextmanager
def busy_processes(n: int) -> Iterator[None]:
    """`n` single-core busy loops for the duration of the block."""
    procs = [subprocess.Popen([sys.executable, "-c", BUSY]) for _ in range(n)]
    try:
        yield
    finally:
        for p in procs:
            p.kill()
            p.wait()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--size", default="64x192")
    ap.add_argument("--objectives", default="day,sa,ra", help="comma list of day, sa, ra (day: phase before)")
    ap.add_argument("--loads", default="0,1", help="comma list: busy processes beside the step")
    ap.add_argument("--spins", default="passive,1000,10000,default", help="comma list of wait settings")
    args = ap.parse_args(argv)
    h, w, b = parse_size(args.size, 8)
    child = argparse.Namespace(steps=args.steps, device="cpu", compile=False)
    rows = []
    for objective in args.objectives.split(","):
        phase = "before" if objective == "day" else "n/a"
        for load in (int(x) for x in args.loads.split(",")):
            passive = None
            for setting in args.spins.split(","):
                with busy_processes(load):
                    row = run_child(child_argv(h, w, b, "fp32", child, objective, phase), setting_env(setting))
                median = float(row["median_s"])
                passive = median if setting == "passive" else passive
                ratio = round(median / passive, 2) if passive else ""
                rows.append([objective, phase, h, w, b, load, setting, median, row["min_s"], ratio])
                print(dict(zip(COLUMNS, rows[-1])), flush=True)
    write_tsv("wait_policy", COLUMNS, rows, [
        f"median of {args.steps} training steps after 1 warm-up, fp32, torch's default threads, one process per "
        "row; load = busy single-core processes running beside it; vs_passive = median / the passive row's "
        "median at the same objective and load"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
