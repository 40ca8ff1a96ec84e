"""Autocast precision by name, with `auto` choosing bf16 only where the hardware computes it natively.

bf16 autocast pays on GPUs with bf16 units and on CPUs with AVX512-BF16 or AMX. Elsewhere it is a trap:
on a 2-core AVX2 CPU (AMD EPYC, 2026-12-21) oneDNN has no bf16 convolution, PyTorch falls back to its
im2col `_slow_conv2d`, and the embedded day step takes 24.9 s instead of 3.9 s in fp32
(reports/benchmarks/precision_auto.tsv). `auto` therefore resolves per machine; the resolved name is what
train.json and the evaluation JSONs record.
"""

from __future__ import annotations

import contextlib
import functools
from pathlib import Path

import torch

DTYPES = {"fp32": torch.float32, "bf16": torch.bfloat16, "fp16": torch.float16}
NATIVE_BF16_CPU_FLAGS = frozenset({"avx512_bf16", "amx_bf16"})


@functools.lru_cache(maxsize=1)
def cpu_flags(cpuinfo: str = "/proc/cpuinfo") -> frozenset[str]:
    """The CPU feature flags the kernel reports (empty where there is no /proc/cpuinfo, e.g. macOS)."""
    path = Path(cpuinfo)
    if not path.is_file():
        return frozenset()
    for line in path.read_text(errors="replace").splitlines():
        if line.startswith("flags"):
            return frozenset(line.split(":", 1)[1].split())
    return frozenset()


def native_bf16(device: torch.device | str, flags: frozenset[str] | None = None) -> bool:
    """Whether `device` computes bf16 convolutions and matmuls in hardware.

    Args:
        device: a torch device.
        flags: CPU flags to judge (default: this machine's); for tests.
    """
    device = torch.device(device)
    if device.type == "cuda":
        return torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    if device.type == "cpu":
        return bool(NATIVE_BF16_CPU_FLAGS & (cpu_flags() if flags is None else flags))
    return False


def resolve(precision: str, device: torch.device | str, flags: frozenset[str] | None = None) -> str:
    """`fp32` | `bf16` | `fp16` for a params value that may be `auto` (bf16 where native, else fp32)."""
    if precision == "auto":
        return "bf16" if native_bf16(device, flags) else "fp32"
    if precision not in DTYPES:
        raise ValueError(f"unknown precision {precision!r}; expected auto, fp32, bf16 or fp16")
    return precision


def autocast(device: torch.device | str, precision: str) -> contextlib.AbstractContextManager:
    """Autocast to the resolved precision on `device` (no autocast at all for fp32)."""
    device = torch.device(device)
    resolved = resolve(precision, device)
    if resolved == "fp32":
        return contextlib.nullcontext()
    return torch.autocast(device_type=device.type, dtype=DTYPES[resolved])
