"""Shared benchmark helpers: machine description, medians, TSV output under reports/benchmarks/."""

from __future__ import annotations

import datetime
import os
import platform
import statistics
import time
from pathlib import Path
from typing import Callable

REPORTS = Path(__file__).resolve().parents[1] / "reports" / "benchmarks"


def machine() -> str:
    import torch

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    gpu = torch.cuda.get_device_name(0) if torch.cuda.is_available() else "no GPU"
    return (f"{cpu}; {os.cpu_count()} logical CPUs; torch {torch.__version__} ({torch.get_num_threads()} threads); "
            f"{gpu}; {datetime.date.today().isoformat()}")


def median_time(fn: Callable[[], object], repeats: int = 5, warmup: int = 1) -> tuple[float, list[float]]:
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), times


def write_tsv(name: str, header: list[str], rows: list[list[object]]) -> Path:
    """Write reports/benchmarks/<name>.tsv with a leading '# machine: ...' line."""
    REPORTS.mkdir(parents=True, exist_ok=True)
    path = REPORTS / f"{name}.tsv"
    lines = [f"# machine: {machine()}", "\t".join(header)]
    lines += ["\t".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in row) for row in rows]
    tmp = path.with_suffix(".tsv.tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)
    print(f"wrote {path}")
    return path
