"""Data parallelism over processes launched by `torchrun` (gloo on CPU, nccl on GPU).

Gradients are averaged with one all-reduce per step over the trainable parameters, which is what
`DistributedDataParallel` computes (without its backward overlap). Keeping it explicit lets an objective own
several networks (and, for ra-gan, a second optimizer) without wrapping each one. With per-rank batch =
global batch / world and losses that are means over samples, the averaged gradient equals the single-process
gradient of the global batch. BatchNorm statistics stay per rank, as in plain DDP.
"""

from __future__ import annotations

import dataclasses
import datetime
import os
from typing import Iterable

import torch
import torch.distributed as dist

from syn2real.errors import UserError


@dataclasses.dataclass(frozen=True)
class DistInfo:
    rank: int = 0
    world: int = 1
    local_rank: int = 0

    @property
    def main(self) -> bool:
        return self.rank == 0


def init_from_env() -> DistInfo:
    """Join the process group described by torchrun's env vars (WORLD_SIZE, RANK, LOCAL_RANK)."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1:
        return DistInfo()
    info = DistInfo(int(os.environ["RANK"]), world, int(os.environ.get("LOCAL_RANK", "0")))
    if not dist.is_initialized():
        backend = "nccl" if torch.cuda.is_available() else "gloo"
        if backend == "nccl":
            torch.cuda.set_device(info.local_rank)
        dist.init_process_group(backend, timeout=datetime.timedelta(minutes=30))
    return info


def current() -> DistInfo:
    """The DistInfo of an already initialised process group (single process otherwise)."""
    if not (dist.is_available() and dist.is_initialized()):
        return DistInfo()
    return DistInfo(dist.get_rank(), dist.get_world_size(), int(os.environ.get("LOCAL_RANK", "0")))


def default_device(info: DistInfo) -> torch.device:
    """cuda:<local_rank> when a GPU is present, else the CPU."""
    return torch.device("cuda", info.local_rank) if torch.cuda.is_available() else torch.device("cpu")


def check_batch(global_batch: int, info: DistInfo) -> int:
    """Per-rank batch size; the global batch must split evenly so results match one process."""
    if global_batch % info.world:
        raise UserError(f"params key 'train.batch_size' = {global_batch} does not split over {info.world} "
                        f"processes; choose a multiple of the torchrun --nproc_per_node value.")
    return global_batch // info.world


def broadcast_parameters(params: Iterable[torch.Tensor], info: DistInfo) -> None:
    """Copy rank 0's values into every rank (same start even if inits differ)."""
    if info.world > 1:
        for p in params:
            dist.broadcast(p.data, src=0)


def all_reduce_gradients(params: Iterable[torch.nn.Parameter], info: DistInfo) -> None:
    """Average `.grad` over ranks; a grad missing on some ranks counts as zero there."""
    if info.world <= 1:
        return
    params = [p for p in params if p.requires_grad]
    if not params:
        return
    device = params[0].device
    has = torch.tensor([p.grad is not None for p in params], dtype=torch.float32, device=device)
    dist.all_reduce(has, op=dist.ReduceOp.MAX)
    live = [p for p, h in zip(params, has.tolist()) if h > 0]
    for p in live:
        if p.grad is None:
            p.grad = torch.zeros_like(p)
    if live:
        flat = torch.cat([p.grad.reshape(-1) for p in live])
        dist.all_reduce(flat)
        flat /= info.world
        offset = 0
        for p in live:
            n = p.grad.numel()
            p.grad.copy_(flat[offset:offset + n].view_as(p.grad))
            offset += n


def all_reduce_mean(value: torch.Tensor, info: DistInfo) -> torch.Tensor:
    """Mean of a tensor over ranks (for logging and the non-finite check)."""
    if info.world <= 1:
        return value
    value = value.clone()
    dist.all_reduce(value)
    return value / info.world


def all_reduce_min(value: torch.Tensor, info: DistInfo) -> torch.Tensor:
    if info.world > 1:
        value = value.clone()
        dist.all_reduce(value, op=dist.ReduceOp.MIN)
    return value


def barrier(info: DistInfo) -> None:
    if info.world > 1:
        dist.barrier()
