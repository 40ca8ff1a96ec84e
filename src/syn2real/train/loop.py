"""The one training loop shared by train_day, train_sa and train_ra.

`fit` runs any objective (see `objectives.base`): seeding and deterministic mode, Adam + StepLR (stepped per
epoch), autocast by `train.precision`, channels-last, optional `torch.compile`, data parallelism over torchrun
processes, a tqdm bar, a per-term `curves.tsv` and a `train.json` summary, and resume state written every
`train.checkpoint_every` steps, every epoch and on SIGTERM. `train.json` holds no wall-clock times (they go to
stderr and stage_times.tsv): a rerun writes the same bytes, so a forced rerun does not restale what follows.

Convergence (`train/convergence.py`): besides the curves (interval means every `log_every` steps) the loop keeps
the total loss of every step, the probe loss (the objective on fixed batches, measured after the steps
`convergence.probe_steps` names) and, when the stage gives a `Validation`, a val metric measured between
epochs; all live in the resume state, and train.json's `convergence` block judges them. The probe and the val
measurement restore every generator and the train mode, so a run trains exactly as one without them.

Bit-exact resume rests on three rules: the data order is a pure function of (seed, epoch) (a seeded
DistributedSampler; done steps are skipped), every sample's augmentation randomness is seeded from
(seed, epoch, index), and every step's own randomness from (seed, epoch, step). Nothing depends on how many
steps ran in this process.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import random
import signal
import sys
import time
from pathlib import Path
from typing import Any, Iterator

import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset, DistributedSampler, default_collate
from tqdm import tqdm

from syn2real.config import TrainParams
from syn2real.errors import DataError, NonFiniteLossError, UserError
from syn2real.io import atomic_path, write_json, write_text
from syn2real.precision import DTYPES, autocast
from syn2real.precision import resolve as resolve_precision
from syn2real.train import card, checkpoint, convergence, distributed, guard, schedule
from syn2real.train.convergence import Validation
from syn2real.train.distributed import DistInfo

# Part of the resume key: a state written by a loop that kept other records is never resumed.
STATE_VERSION = 3
# The (epoch, index) key of the probe batches' augmentation draws: no training epoch reaches it.
PROBE_EPOCH = 1_000_003


class TrainingInterrupted(UserError):
    """SIGTERM arrived; the state was saved and the same command resumes."""


@dataclasses.dataclass
class FitResult:
    steps: int
    epochs: int
    final: dict[str, float]
    wall_s: float
    samples_per_s: float
    resumed_from_step: int
    converged: bool | None = None  # None: no convergence criterion was given (main rank only)


def seed_everything(seed: int) -> None:
    """Seed Python, NumPy and torch (call before building networks so every rank starts alike)."""
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def set_deterministic() -> None:
    """Deterministic kernels where they exist (warn, not fail, where they do not)."""
    torch.use_deterministic_algorithms(True, warn_only=True)
    # Deterministic mode also fills every new tensor with NaN to expose reads of uninitialised memory: a
    # debugging aid that changes no result and cost ~10 % of a 64x192 training step here.
    torch.utils.deterministic.fill_uninitialized_memory = False
    torch.backends.cudnn.deterministic = True
    torch.backends.cudnn.benchmark = False


def derived_seed(*parts: int) -> int:
    """A 63-bit seed that is a pure function of `parts` (no Python hash randomisation)."""
    return int(checkpoint.config_key(list(parts)), 16) & (2**63 - 1)


class SeededItems(Dataset):
    """Wraps a dataset so item (epoch, i) is drawn with RNGs seeded from (seed, epoch, i).

    The augmentation of a sample then depends neither on the worker that loads it nor on the process count
    nor on a resume, which is what makes restarts and DDP reproduce the single uninterrupted run.
    """

    def __init__(self, dataset: Dataset, seed: int) -> None:
        self.dataset, self.seed = dataset, seed

    def __len__(self) -> int:
        return len(self.dataset)  # type: ignore[arg-type]

    def __getitem__(self, key: tuple[int, int]) -> Any:
        epoch, index = key
        seed_everything(derived_seed(self.seed, epoch, index))
        return self.dataset[index]


class ResumableBatchSampler:
    """Per-rank batches of (epoch, index) from a seeded DistributedSampler, skipping `skip` done steps.

    Rank r takes every world-th index of one permutation, so the union of the ranks' batch b is exactly the
    single-process global batch b.
    """

    def __init__(self, dataset: Dataset, info: DistInfo, seed: int, per_rank: int, epoch: int,
                 skip: int = 0) -> None:
        self.sampler = DistributedSampler(dataset, num_replicas=info.world, rank=info.rank, shuffle=True,
                                          seed=seed, drop_last=True)
        self.sampler.set_epoch(epoch)
        self.per_rank, self.epoch, self.skip = per_rank, epoch, skip

    def steps(self) -> int:
        return len(self.sampler) // self.per_rank

    def __len__(self) -> int:
        return max(self.steps() - self.skip, 0)

    def __iter__(self) -> Iterator[list[tuple[int, int]]]:
        order = list(self.sampler)
        for b in range(self.skip, self.steps()):
            yield [(self.epoch, i) for i in order[b * self.per_rank:(b + 1) * self.per_rank]]


def to_device(batch: Any, device: torch.device, channels_last: bool) -> Any:
    """Move every tensor of a (nested) batch; images (4-D float) go channels-last when asked."""
    if isinstance(batch, torch.Tensor):
        out = batch.to(device, non_blocking=True)
        if channels_last and out.dim() == 4 and out.is_floating_point():
            out = out.contiguous(memory_format=torch.channels_last)
        return out
    if isinstance(batch, dict):
        return {k: to_device(v, device, channels_last) for k, v in batch.items()}
    if isinstance(batch, (list, tuple)) and batch and isinstance(batch[0], torch.Tensor):
        return type(batch)(to_device(v, device, channels_last) for v in batch)
    return batch


def prepare_modules(objective: Any, params: TrainParams) -> None:
    """channels-last weights, frozen weights in the autocast dtype (bf16 / fp16: no per-step casts) and
    optional in-place `torch.compile` of every network the objective owns."""
    modules = objective.modules().values() if hasattr(objective, "modules") else []
    precision = resolve_precision(params.precision, objective.device) if modules else "fp32"
    if precision != "fp32" and hasattr(objective, "cast_frozen_weights"):
        objective.cast_frozen_weights(DTYPES[precision])
    for m in modules:
        if params.channels_last:
            m.to(memory_format=torch.channels_last)
        if params.compile:
            # `Module.compile` only wraps `__call__`; a container used through other methods (the whole
            # Syn2RealModel: forward_multi / predict_pose) would compile nothing, so compile its parts.
            for part in [m] if type(m).forward is not torch.nn.Module.forward else m.children():
                part.compile()


def make_optimizer(trainable: list[torch.nn.Parameter], lr: float) -> torch.optim.Adam:
    """Adam with the fused kernel: ~4x faster than the default per-tensor loop on CPU, with the same maths."""
    return torch.optim.Adam(trainable, lr=lr, fused=all(p.is_floating_point() for p in trainable))


def _check_finite(terms: dict[str, torch.Tensor], info: DistInfo) -> str | None:
    """Name of the first non-finite term on any rank (None if all are finite)."""
    names = list(terms)
    flags = torch.stack([torch.isfinite(terms[n].detach().float()).all() for n in names]).float()
    flags = distributed.all_reduce_min(flags, info)
    bad = [n for n, ok in zip(names, flags.tolist()) if ok < 1]
    return (sorted(bad, key=lambda n: n == "loss")[0]) if bad else None


@dataclasses.dataclass
class _Run:
    """Mutable bookkeeping of one fit() call; `state()` is what resume needs."""

    objective: Any
    optimizer: torch.optim.Optimizer
    scheduler: torch.optim.lr_scheduler.StepLR
    scaler: torch.amp.GradScaler
    key: str
    epoch: int = 0
    step_in_epoch: int = 0
    global_step: int = 0
    curves: list[dict[str, float]] = dataclasses.field(default_factory=list)
    pending: dict[str, list[float]] = dataclasses.field(default_factory=dict)
    last: dict[str, float] = dataclasses.field(default_factory=dict)
    losses: list[float] = dataclasses.field(default_factory=list)  # total loss of every step (rank mean)
    val: list[dict[str, float]] = dataclasses.field(default_factory=list)  # val curve rows (main rank)
    probe: list[dict[str, float]] = dataclasses.field(default_factory=list)  # probe loss rows {step, loss}
    probe_set: "Probe | None" = None  # the fixed batches and the steps to measure them after (not saved)
    schedule: Any = None  # per-step lr multipliers (`train/schedule.py`; None: none)
    total_steps: int = 0  # steps of the whole run (the schedule's decay counts back from it)
    lr_factor: float = 1.0  # the multiplier of the last step taken (the curves log the lr it used)

    def state(self) -> dict[str, Any]:
        return {"key": self.key, "epoch": self.epoch, "step_in_epoch": self.step_in_epoch,
                "global_step": self.global_step, "objective": self.objective.state_dict(),
                "optimizer": checkpoint.optimizer_state(self.optimizer), "scheduler": self.scheduler.state_dict(),
                "scaler": self.scaler.state_dict(), "rng": checkpoint.rng_state(), "curves": self.curves,
                "pending": self.pending, "last": self.last, "losses": self.losses, "val": self.val,
                "probe": self.probe}

    def restore(self, state: dict[str, Any]) -> None:
        self.objective.load_state_dict(state["objective"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.scheduler.load_state_dict(state["scheduler"])
        self.scaler.load_state_dict(state["scaler"])
        checkpoint.set_rng_state(state["rng"])
        for name in ("epoch", "step_in_epoch", "global_step", "curves", "pending", "last", "losses", "val",
                     "probe"):
            setattr(self, name, state[name])


@dataclasses.dataclass(frozen=True)
class Probe:
    """The probe: fixed training batches (on the device) and the 1-based steps after which their loss is measured."""

    batches: list[Any]
    steps: frozenset[int]


@contextlib.contextmanager
def _rng_preserved() -> Iterator[None]:
    """Every generator (Python, NumPy, torch) as it was on entry, whatever the block draws."""
    rng = checkpoint.rng_state()
    try:
        yield
    finally:
        checkpoint.set_rng_state(rng)


def total_steps(dataset: Dataset, params: TrainParams, info: DistInfo, epochs: int) -> int:
    """Optimizer steps of a whole run (every epoch has the same number: drop_last)."""
    per_rank = distributed.check_batch(params.batch_size, info)
    return ResumableBatchSampler(dataset, info, params.seed, per_rank, 0).steps() * epochs


@contextlib.contextmanager
def _scaled_lr(optimizer: torch.optim.Optimizer, factor: float) -> Iterator[None]:
    """Every group's lr times `factor` for one step, then as before (so StepLR keeps its own values)."""
    base = [group["lr"] for group in optimizer.param_groups]
    for group in optimizer.param_groups:
        group["lr"] = group["lr"] * factor
    try:
        yield
    finally:
        for group, lr in zip(optimizer.param_groups, base):
            group["lr"] = lr


def make_probe(dataset: Dataset, params: TrainParams, steps: int, criterion: Any,
               device: torch.device) -> Probe | None:
    """The probe of a `steps`-step run, or None where `criterion.probe_batches` is 0 (or there is no criterion).

    The samples are a seeded draw of `probe_batches * batch_size` training indices, augmented from
    (seed, PROBE_EPOCH, index); every rank builds the same global batches, so the probe loss does not depend
    on the process count.
    """
    count = getattr(criterion, "probe_batches", 0) * params.batch_size
    if not count or not len(dataset):  # type: ignore[arg-type]
        return None
    with _rng_preserved():
        order = torch.randperm(len(dataset), generator=torch.Generator().manual_seed(
            derived_seed(params.seed, PROBE_EPOCH)))[:count].tolist()
        if hasattr(dataset, "set_epoch"):  # the loader sets each training epoch again
            dataset.set_epoch(PROBE_EPOCH)
        items = [SeededItems(dataset, params.seed)[(PROBE_EPOCH, i)] for i in order]
    batches = [to_device(default_collate(items[b:b + params.batch_size]), device, params.channels_last)
               for b in range(0, len(items), params.batch_size)]
    return Probe(batches, frozenset(convergence.probe_steps(steps, criterion.window, criterion.probe_points)))


def probe_loss(objective: Any, probe: Probe, params: TrainParams) -> float:
    """The objective's mean total loss on the probe batches: eval mode, no grad, step randomness seeded from
    (seed, PROBE_EPOCH, batch) every time; the train mode and every generator are restored afterwards."""
    total = 0.0
    with _rng_preserved(), torch.no_grad(), autocast(objective.device, params.precision):
        objective.eval_mode()
        for b, batch in enumerate(probe.batches):
            seed_everything(derived_seed(params.seed, PROBE_EPOCH, b))
            total += float(objective.step(batch)["loss"])
    objective.train_mode()
    return total / len(probe.batches)


def _train_step(run: _Run, batch: Any, params: TrainParams, info: DistInfo, state_dir: Path) -> dict:
    device = run.objective.device
    run.optimizer.zero_grad(set_to_none=True)
    with autocast(device, params.precision):
        terms = run.objective.step(batch)
    if "loss" not in terms:
        raise TypeError("objective.step() must return a dict with a 'loss' entry (the weighted sum).")
    bad = _check_finite(terms, info)
    if bad is not None:
        if info.main:
            checkpoint.save_state(state_dir, run.state())  # the model has not taken the bad step: still good
        raise NonFiniteLossError(
            f"loss term '{bad}' became {float(terms[bad].detach()):g} at step {run.global_step + 1} "
            f"(epoch {run.epoch + 1}); training stopped and the last good state is kept in '{state_dir}'. "
            f"Lower the learning rate, try `train.precision: fp32`, or check the inputs of that term.")
    run.scaler.scale(terms["loss"]).backward()
    distributed.all_reduce_gradients(run.objective.trainable_parameters(), info)
    run.lr_factor = schedule.lr_factor(run.global_step, run.total_steps, run.schedule) if run.schedule else 1.0
    with _scaled_lr(run.optimizer, run.lr_factor):
        run.scaler.step(run.optimizer)
    run.scaler.update()
    if hasattr(run.objective, "after_step"):
        run.objective.after_step()
    return {k: v.detach().float() for k, v in terms.items()}


def _log(run: _Run, terms: dict[str, torch.Tensor], params: TrainParams, info: DistInfo, end: bool) -> None:
    """Accumulate terms; every log_every steps (and at epoch end) append one mean row to the curves and each
    of those steps' total loss to `run.losses` (both averaged over ranks, in one all-reduce)."""
    for k, v in terms.items():
        run.pending.setdefault(k, []).append(float(v))
    if run.global_step % params.log_every and not end or not run.pending:
        return
    names = list(run.pending)
    flat = [sum(run.pending[n]) / len(run.pending[n]) for n in names] + run.pending["loss"]
    values = torch.tensor(flat, dtype=torch.float64)
    values = distributed.all_reduce_mean(values.to(run.objective.device), info).cpu()
    means = values[:len(names)]
    row = {"step": run.global_step, "epoch": run.epoch + 1, "lr": run.optimizer.param_groups[0]["lr"] * run.lr_factor}
    row.update({n: float(m) for n, m in zip(names, means)})
    run.curves.append(row)
    run.last = {n: float(m) for n, m in zip(names, means)}
    run.losses.extend(values[len(names):].tolist())
    run.pending = {}


def _loader(dataset: Dataset, params: TrainParams, info: DistInfo, epoch: int, skip: int,
            device: torch.device) -> DataLoader:
    per_rank = distributed.check_batch(params.batch_size, info)
    if hasattr(dataset, "set_epoch"):  # DepthDataset draws its augmentations from (seed, epoch, index)
        dataset.set_epoch(epoch)
    sampler = ResumableBatchSampler(dataset, info, params.seed, per_rank, epoch, skip)
    if sampler.steps() == 0:
        raise DataError(f"the training set has {len(dataset)} samples, fewer than one global batch of "
                        f"{params.batch_size}; lower 'train.batch_size' or check the index files.")
    return DataLoader(SeededItems(dataset, params.seed), batch_sampler=sampler, num_workers=params.num_workers,
                      pin_memory=device.type == "cuda",
                      generator=torch.Generator().manual_seed(derived_seed(params.seed, epoch)))


class _SigtermFlag:
    """Turns SIGTERM into a flag checked between steps (state is saved, then we stop)."""

    def __init__(self) -> None:
        self.raised, self.previous = False, None

    def __enter__(self) -> "_SigtermFlag":
        try:
            self.previous = signal.signal(signal.SIGTERM, self._handle)
        except ValueError:  # not the main thread: no handler, SIGKILL-style resume still works
            self.previous = None
        return self

    def _handle(self, signum: int, frame: Any) -> None:
        self.raised = True

    def __exit__(self, *exc: Any) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGTERM, self.previous)


def _run_key(params: TrainParams, epochs: int, lr: float, config: Any) -> str:
    # Settings that change no number (devices, workers, logging, checkpoint cadence) do not restart a run.
    train = {k: v for k, v in dataclasses.asdict(params).items()
             if k not in ("devices", "num_workers", "log_every", "checkpoint_every", "compile",
                           "compile_losses")}
    return checkpoint.config_key({"train": train, "epochs": epochs, "lr": lr, "config": config,
                                  "state_version": STATE_VERSION})


def _validate(run: _Run, validation: Validation | None, epochs: int, info: DistInfo) -> None:
    """After epoch `run.epoch` (1-based, just finished): measure the val metric when it is due (main rank).

    The measurement draws no training randomness: every generator is restored afterwards, so a run with a
    validation trains exactly as one without.
    """
    if (validation is None or validation.measure is None or not info.main
            or run.epoch not in convergence.validation_epochs(epochs, validation.every)):
        return
    with _rng_preserved():
        value = validation.measure()
    if value is None or not math.isfinite(value):
        print(f"{validation.label} after epoch {run.epoch}: no image scored", file=sys.stderr)
        return
    value = float(value)
    run.val.append({"epoch": run.epoch, "step": run.global_step, validation.metric: value})
    print(f"{validation.label} after epoch {run.epoch}: {value:.4f}", file=sys.stderr)


def _epoch(run: _Run, dataset: Dataset, params: TrainParams, info: DistInfo, state_dir: Path,
           sigterm: _SigtermFlag, bar_label: str, progress: bool) -> int:
    """One (possibly resumed) epoch; returns the number of samples this process consumed."""
    device = run.objective.device
    loader = _loader(dataset, params, info, run.epoch, run.step_in_epoch, device)
    total = loader.batch_sampler.steps()  # type: ignore[union-attr]
    bar = tqdm(total=total, initial=run.step_in_epoch, desc=bar_label, disable=not (progress and info.main),
               dynamic_ncols=True, leave=False)
    seen, t0 = 0, time.perf_counter()
    for batch in loader:
        seed_everything(derived_seed(params.seed, run.epoch, run.step_in_epoch, 1))
        terms = _train_step(run, to_device(batch, device, params.channels_last), params, info, state_dir)
        run.step_in_epoch += 1
        run.global_step += 1
        seen += params.batch_size
        _log(run, terms, params, info, end=run.step_in_epoch == total)
        if run.probe_set is not None and run.global_step in run.probe_set.steps:
            run.probe.append({"step": run.global_step, "loss": probe_loss(run.objective, run.probe_set, params)})
        bar.update(1)
        bar.set_postfix(loss=f"{float(terms['loss']):.4f}", sps=f"{seen / (time.perf_counter() - t0):.1f}")
        if (run.global_step % params.checkpoint_every == 0 or sigterm.raised) and info.main:
            checkpoint.save_state(state_dir, run.state())
        if sigterm.raised:
            raise _interrupted(run, state_dir)
    bar.close()
    return seen


def _interrupted(run: _Run, state_dir: Path) -> TrainingInterrupted:
    return TrainingInterrupted(f"stopped by SIGTERM at step {run.global_step}; the state is saved in "
                               f"'{state_dir}'. Rerun the same command to resume.")


def fit(objective: Any, dataset: Dataset, params: TrainParams, **kwargs: Any) -> FitResult:
    """`_fit` (its arguments below) holding the resume folder's lock: a second trainer on it stops at once."""
    with guard.resume_lock(kwargs["state_dir"], enabled=distributed.current().main):
        return _fit(objective, dataset, params, **kwargs)


def _fit(objective: Any, dataset: Dataset, params: TrainParams, *, epochs: int, lr: float,
         out_dir: str | Path, state_dir: str | Path, config: Any = None, progress: bool = True,
         summary: dict[str, Any] | None = None, criterion: Any = None,
         validation: Validation | None = None, lr_schedule: Any = None) -> FitResult:
    """Train `objective` on `dataset` and write the weights folder `out_dir` atomically.

    Args:
        objective: see `objectives.base.Objective` (its networks already on the target device).
        dataset: map-style dataset of batch dicts (docs/contracts.md keys); the loop collates them.
        params: the `train:` section (batch size is the global batch over all processes).
        epochs, lr: the stage's own values (e.g. train_day.epochs / train_day.lr).
        out_dir: weights folder to write (`models/<ds>/<run>`).
        state_dir: resume state folder (`.cache/train/<ds>/<run>`).
        config: JSON-able description of everything else that matters (stage params, inputs); it keys
            the resume state, so a changed config starts fresh.
        summary: extra fields for `train.json`.
        criterion: the stage's `convergence` params (`window`, `loss_tol`, `confidence`); None writes no `convergence`
            block. See `train/convergence.py`.
        validation: a held-out metric measured after the epochs it names (the day model's val AbsRel).
        lr_schedule: per-step lr multipliers (`warmup_steps`, `decay_share`, `decay_to`; `train/schedule.py`);
            None: StepLR alone. Key it through `config`: it changes the steps.
    """
    info = distributed.current()
    # `auto` becomes what this device runs natively, so train.json and the resume key name the real one.
    params = dataclasses.replace(params, precision=resolve_precision(params.precision, objective.device))
    # The probe's schedule is part of what the resume state records, so it keys the state too.
    probe_key = [getattr(criterion, k, None) for k in ("window", "probe_batches", "probe_points")]
    run = _start(objective, params, epochs, lr, {"config": config, "probe": probe_key}, state_dir, info)
    run.schedule, run.total_steps = lr_schedule, total_steps(dataset, params, info, epochs)
    run.probe_set = make_probe(dataset, params, run.total_steps, criterion, objective.device)
    resumed, t0 = run.global_step, time.perf_counter()
    seen = _run_epochs(run, dataset, params, epochs, Path(state_dir), validation, info, progress)
    wall = time.perf_counter() - t0
    result = FitResult(run.global_step, epochs, run.last, wall, seen / wall if wall > 0 else 0.0, resumed)
    if info.main:
        _finish(run, result, params, Path(out_dir), summary, config, criterion, validation, seen)
    distributed.barrier(info)
    if info.main:
        checkpoint.clear_state(state_dir)
    return result


def _start(objective: Any, params: TrainParams, epochs: int, lr: float, config: Any, state_dir: str | Path,
           info: DistInfo) -> _Run:
    """Prepare the networks and optimizer, and resume from `state_dir` when its key matches this run."""
    set_deterministic()
    prepare_modules(objective, params)
    trainable = list(objective.trainable_parameters())
    distributed.broadcast_parameters(trainable, info)
    optimizer = make_optimizer(trainable, lr)
    run = _Run(objective, optimizer, torch.optim.lr_scheduler.StepLR(optimizer, params.step_size, params.gamma),
               torch.amp.GradScaler(objective.device.type, enabled=params.precision == "fp16"),
               _run_key(params, epochs, lr, config))
    state = checkpoint.load_state(state_dir, run.key)
    if state is not None:
        run.restore(state)
    return run


def _run_epochs(run: _Run, dataset: Dataset, params: TrainParams, epochs: int, state_dir: Path,
                validation: Validation | None, info: DistInfo, progress: bool) -> int:
    """The remaining epochs, each followed by its validation and a resume state; returns samples consumed."""
    seen = 0
    objective = run.objective
    with _SigtermFlag() as sigterm:
        while run.epoch < epochs:
            if hasattr(objective, "on_epoch_start"):
                objective.on_epoch_start(run.epoch)
            objective.train_mode()
            seen += _epoch(run, dataset, params, info, state_dir, sigterm, f"epoch {run.epoch + 1}/{epochs}",
                           progress)
            run.scheduler.step()
            run.epoch, run.step_in_epoch = run.epoch + 1, 0
            _validate(run, validation, epochs, info)
            if info.main:
                checkpoint.save_state(state_dir, run.state())
            if sigterm.raised:  # it came during validation or the state write: still no weights folder
                raise _interrupted(run, state_dir)
    return seen


def _finish(run: _Run, result: FitResult, params: TrainParams, out_dir: Path, summary: dict[str, Any] | None,
            config: Any, criterion: Any, validation: Validation | None, seen: int) -> None:
    """Judge convergence, write the weights folder and print the verdict and throughput (main rank)."""
    checks = _judge(run, criterion, validation)
    result.converged = None if checks is None else all(c.passed for c in checks)
    _export(run.objective, run, result, out_dir, params,
            {**(summary or {}), **_convergence_fields(checks, validation, run, criterion)}, config, validation)
    if checks is not None:
        print(convergence.verdict_line(checks), file=sys.stderr)
    print(f"{result.steps} steps ({seen} samples) in {result.wall_s:.1f} s: {result.samples_per_s:.2f} samples/s",
          file=sys.stderr)


def curves_tsv(rows: list[dict[str, float]]) -> str:
    """TSV text with columns step, epoch, lr and one per term (first-seen order)."""
    cols: list[str] = []
    for row in rows:
        cols += [c for c in row if c not in cols]
    lines = ["\t".join(cols)]
    for row in rows:
        lines.append("\t".join(_fmt(row.get(c, math.nan)) for c in cols))
    return "\n".join(lines) + "\n"


def _fmt(v: float) -> str:
    return str(v) if isinstance(v, int) else f"{v:.6g}"


def _judge(run: _Run, criterion: Any, validation: Validation | None) -> list[convergence.Check] | None:
    """The convergence checks of a finished run (None without a criterion)."""
    if criterion is None:
        return None
    return convergence.judge(run.losses, criterion, validation, run.val)


def _convergence_fields(checks: list[convergence.Check] | None, validation: Validation | None,
                        run: _Run, criterion: Any) -> dict[str, Any]:
    """train.json's `convergence` block (empty without a criterion)."""
    if checks is None:
        return {}
    measured = validation is not None and validation.measure is not None
    probe = convergence.probe_record(run.probe, len(run.losses), criterion.window) if run.probe_set else None
    return {"convergence": convergence.summary(checks, run.val if measured else None, probe)}


def _export(objective: Any, run: _Run, result: FitResult, out_dir: Path, params: TrainParams,
            summary: dict[str, Any], config: Any, validation: Validation | None = None) -> None:
    with atomic_path(out_dir, directory=True) as tmp:
        objective.export(tmp)
        write_text(tmp / "curves.tsv", curves_tsv(run.curves))
        write_text(tmp / convergence.LOSSES_FILE, convergence.losses_tsv(run.losses))
        if run.probe:
            write_text(tmp / convergence.PROBE_FILE, convergence.probe_tsv(run.probe))
        if validation is not None and validation.measure is not None:
            write_text(tmp / "val.tsv", convergence.val_tsv(run.val, validation.metric))
        record = {"steps": result.steps, "epochs": result.epochs, "final": result.final,
                  "resumed_from_step": result.resumed_from_step, "world_size": distributed.current().world,
                  "train": dataclasses.asdict(params), "config": config, **summary}
        write_json(tmp / "train.json", record)
        write_text(tmp / card.CARD_FILE, card.render(out_dir, record, run.optimizer.param_groups[0]["initial_lr"]))
