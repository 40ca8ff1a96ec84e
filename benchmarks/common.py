"""Shared benchmark helpers: machine description, medians, per-configuration child processes, TSV output.

Every benchmark writes `reports/benchmarks/<name>.tsv` through `write_tsv`: a `# machine: ...` line (CPU,
cores, load average, threads, OpenMP settings, GPU, date), the header, one row per configuration and optional
`# ` note lines. `SYN2REAL_BENCH_DIR` redirects the folder (tests, side-by-side runs).
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable, Iterable, Sequence

REPO = Path(__file__).resolve().parents[1]


def reports_dir() -> Path:
    return Path(os.environ.get("SYN2REAL_BENCH_DIR", REPO / "reports" / "benchmarks"))


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> str:
    """One line naming everything that moves the numbers: CPU, load, threads, OpenMP policy, GPU, versions."""
    import torch

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    gpu = torch.cuda.get_device_name(0) if torch.cuda.is_available() else "no GPU"
    omp = {k: os.environ.get(k, "unset") for k in ("OMP_NUM_THREADS", "OMP_WAIT_POLICY")}
    return (f"{cpu_name()}; {os.cpu_count()} logical CPUs; load avg {load:.2f}; torch {torch.__version__} "
            f"({torch.get_num_threads()} threads); " + "; ".join(f"{k}={v}" for k, v in omp.items()) +
            f"; {gpu}; {datetime.date.today().isoformat()}")


def median_time(fn: Callable[[], object], repeats: int = 5, warmup: int = 1,
                sync: Callable[[], object] | None = None) -> tuple[float, list[float]]:
    """Median wall time of `fn` over `repeats` calls after `warmup` untimed ones.

    `sync` (e.g. `torch.cuda.synchronize`) runs before each clock read so queued GPU work is counted.
    """
    sync = sync or (lambda: None)
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(max(repeats, 1)):
        sync()
        start = time.perf_counter()
        fn()
        sync()
        times.append(time.perf_counter() - start)
    return statistics.median(times), times


def parse_size(text: str, batch: int) -> tuple[int, int, int]:
    """'HxW' or 'HxW:B' -> (H, W, B), B defaulting to `batch`."""
    size, _, b = text.partition(":")
    try:
        h, w = (int(v) for v in size.lower().split("x"))
        return h, w, int(b) if b else batch
    except ValueError:
        raise SystemExit(f"size {text!r} is not HxW or HxW:BATCH (e.g. 64x192 or 320x576:2)") from None


def peak_rss_mib() -> float:
    """Peak resident memory of this process so far (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def child_env(env: dict[str, str | None] | None) -> dict[str, str]:
    """os.environ updated by `env`; a None value removes the variable (e.g. OMP_WAIT_POLICY's default)."""
    merged = {**os.environ, **{k: v for k, v in (env or {}).items() if v is not None}}
    return {k: v for k, v in merged.items() if (env or {}).get(k, "") is not None}


def run_child(argv: Sequence[str], env: dict[str, str | None] | None = None) -> dict:
    """Run `python argv...` (one configuration in a fresh process) and return the JSON of its last line."""
    done = subprocess.run([sys.executable, *argv], capture_output=True, text=True, env=child_env(env))
    if done.returncode:
        raise RuntimeError(f"{' '.join(argv)} failed (exit {done.returncode}):\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def tsv_text(header: Sequence[str], rows: Iterable[Sequence[object]], notes: Iterable[str] = ()) -> str:
    lines = [f"# machine: {machine()}", "\t".join(header)]
    lines += ["\t".join(fmt(v) for v in row) for row in rows]
    lines += [f"# {n}" for n in notes]
    return "\n".join(lines) + "\n"


def write_tsv(name: str, header: Sequence[str], rows: Iterable[Sequence[object]],
              notes: Iterable[str] = ()) -> Path:
    """Write `<reports_dir>/<name>.tsv` atomically (machine line, header, rows, `# ` notes)."""
    from syn2real.io import write_text

    path = reports_dir() / f"{name}.tsv"
    write_text(path, tsv_text(header, rows, notes))
    print(f"wrote {path}", flush=True)
    return path


def read_tsv(path: Path) -> list[dict[str, str]]:
    """Rows of a table written by `write_tsv` (comment lines skipped)."""
    return read_tsv_text(Path(path).read_text())


def read_tsv_text(text: str) -> list[dict[str, str]]:
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    header = lines[0].split("\t")
    return [dict(zip(header, ln.split("\t"))) for ln in lines[1:]]
