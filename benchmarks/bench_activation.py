"""What the decoders' ELU costs: torch's ELU against an exp-based one, op alone, evaluation and training step.

    OMP_NUM_THREADS=2 python benchmarks/bench_activation.py [--repeats 7] [--objectives day:before day:after sa ra]

ELU(x) = x for x > 0, exp(x) - 1 otherwise. torch computes the negative side with `expm1`, which on the CPUs
measured here is several times slower than `exp`; ELU follows every 3x3 convolution of the depth decoders (and
their pose / mono twins). The candidate, `exp_elu`, is relu(x) + exp(min(x, 0)) - 1 with the backward of
ELU(inplace=True) (the gradient from the output: 1 where y > 0, y + 1 elsewhere). It differs from torch's ELU by
at most ~1e-7 in fp32 (exp(x) - 1 rounds where expm1 does not), so adopting it changes every trained bit: it is
measured here, not used by the project. Rows:

- `op`: one ELU on a decoder-sized tensor (batch 32, 16 x 64 x 192), fp32 and bf16; also exp and expm1 alone.
- `eval`: `run_evaluation` multi-frame at 64x192, batch 32, `evaluate.precision` resolved (bench_eval.py's
  in-memory batches), each ELU in turn.
- `step`: the training step of each objective at 64x192, batch 8, `train.precision` resolved (bench_train.py).

Each pair is timed interleaved (a, b, a, b, ...) in one process; `ratio` = torch / exp_elu (> 1: exp_elu is
faster). Writes reports/benchmarks/activation.tsv.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Callable

import torch
from torch import nn

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_eval import make_batch  # noqa: E402
from bench_train import interleaved_medians, make_step  # noqa: E402
from common import write_tsv  # noqa: E402

from syn2real.config import load_params  # noqa: E402
from syn2real.evaluation.inference import EvalProtocol, run_evaluation  # noqa: E402
from syn2real.models import build_model  # noqa: E402
from syn2real.precision import resolve  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
TORCH_ELU = nn.ELU.forward


class _ExpELU(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x: torch.Tensor) -> torch.Tensor:
        y = torch.exp(torch.clamp(x, max=0)).sub_(1).add_(torch.relu(x))
        ctx.save_for_backward(y)
        return y

    @staticmethod
    def backward(ctx, grad: torch.Tensor) -> torch.Tensor:
        (y,) = ctx.saved_tensors
        return grad * torch.where(y > 0, 1.0, y + 1).to(grad.dtype)


def exp_elu(x: torch.Tensor) -> torch.Tensor:
    """ELU (alpha 1) from exp instead of expm1, any shape."""
    return _ExpELU.apply(x)


def with_elu(use_exp: bool, fn: Callable[[], object]) -> Callable[[], object]:
    """`fn` run with every nn.ELU computing torch's ELU or exp_elu."""
    def run() -> object:
        nn.ELU.forward = (lambda self, x: exp_elu(x)) if use_exp else TORCH_ELU
        try:
            return fn()
        finally:
            nn.ELU.forward = TORCH_ELU
    return run


def pair(fn: Callable[[], object], repeats: int) -> tuple[float, float]:
    """(median seconds with torch's ELU, with exp_elu), after one warm-up of each."""
    fns = [with_elu(False, fn), with_elu(True, fn)]
    for f in fns:
        f()
    (a, _), (b, _) = interleaved_medians(fns, repeats)
    return a, b


def op_rows(repeats: int) -> list[list[object]]:
    rows = []
    for dtype in (torch.float32, torch.bfloat16):
        x = torch.randn(32, 16, 64, 192).to(dtype)
        fns = [lambda: nn.functional.elu(x), lambda: exp_elu(x), lambda: torch.exp(x), lambda: torch.expm1(x)]
        for f in fns:
            f()
        (elu, _), (fast, _), (exp, _), (expm1, _) = interleaved_medians(fns, repeats)
        name = str(dtype).removeprefix("torch.")
        rows.append(["op", f"elu on 32x16x64x192 (exp {exp * 1e3:.1f} ms, expm1 {expm1 * 1e3:.1f} ms)", name,
                     elu, fast])
    return rows


def eval_row(repeats: int) -> list[object]:
    params = load_params(REPO / "params.yaml")
    precision = resolve(params["evaluate"].precision, torch.device("cpu"))
    torch.manual_seed(0)
    model = build_model(params["model"], 64, 192, with_mono=True).eval().to(memory_format=torch.channels_last)
    batches = [make_batch(32, 64, 192)]
    protocol = EvalProtocol("md4all", 0.1, 80.0, 80.0)
    evaluate = lambda: run_evaluation(model, batches, "multi", protocol, device=torch.device("cpu"),  # noqa: E731
                                      precision=precision)
    elu, fast = pair(evaluate, repeats)
    return ["eval", "multi-frame, batch 32", precision, elu, fast]


def step_row(objective: str, repeats: int) -> list[object]:
    name, _, phase = objective.partition(":")
    step, train, _ = make_step(64, 192, 8, "auto", objective=name, phase=phase or "n/a")
    elu, fast = pair(step, repeats)
    return ["step", f"{name} {phase or 'n/a'}, batch 8", train.precision, elu, fast]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--objectives", nargs="+", default=["day:before", "day:after", "sa", "ra"])
    args = ap.parse_args(argv)
    rows = op_rows(args.repeats) + [eval_row(args.repeats)]
    rows += [step_row(o, args.repeats) for o in args.objectives]
    out = [[kind, what, precision, round(a * 1e3, 2), round(b * 1e3, 2), round(a / b, 3), torch.get_num_threads(),
            round(os.getloadavg()[0], 2)] for kind, what, precision, a, b in rows]
    for r in out:
        print("\t".join(map(str, r)))
    write_tsv("activation", ["kind", "what", "precision", "torch_elu_ms", "exp_elu_ms", "ratio", "threads",
                             "load_avg_1min"], out,
              [f"median of {args.repeats}, interleaved; ratio = torch_elu / exp_elu (> 1: exp_elu faster)"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
