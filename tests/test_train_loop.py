"""The training loop on a toy objective: learning, resume after SIGKILL/SIGTERM, NaN stop, 2-process DDP.

Run as a script (`python tests/test_train_loop.py OUT STATE [kill_at]`) it trains the toy once; the
SIGKILL test uses that to kill a real process mid-epoch.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from torch import nn

from syn2real.config import TrainParams
from syn2real.errors import NonFiniteLossError
from syn2real.train import checkpoint
from syn2real.train.loop import TrainingInterrupted, fit, seed_everything
from syn2real.train.objectives.base import ModuleObjective

PARAMS = TrainParams(seed=3, precision="fp32", channels_last=False, compile=False, compile_losses=False,
                     batch_size=4, devices=1, num_workers=0, lr=5e-2, step_size=2, gamma=0.5, log_every=1, checkpoint_every=3)


class ToyData(torch.utils.data.Dataset):
    """y = x . w_true (+ augmentation noise drawn from the global RNG, like a colour jitter)."""

    def __init__(self, n: int = 24) -> None:
        g = torch.Generator().manual_seed(0)
        self.x = torch.randn(n, 6, generator=g)
        self.y = self.x @ torch.linspace(-1, 1, 6)

    def __len__(self) -> int:
        return len(self.x)

    def __getitem__(self, i: int) -> dict:
        return {"x": self.x[i] + 0.01 * torch.randn(6), "y": self.y[i:i + 1], "index": i}


class ToyObjective(ModuleObjective):
    def __init__(self, bn: bool = True, kill_at: int = 0, nan_at: int = 0, term_at: int = 0,
                 dropout: bool = True) -> None:
        seed_everything(0)
        layers = [nn.Linear(6, 16)] + ([nn.BatchNorm1d(16)] if bn else []) + [nn.Tanh(), nn.Linear(16, 1)]
        self.trainable = {"net": nn.Sequential(*layers)}
        self.frozen = {"ref": nn.Linear(6, 1)}
        self.freeze_frozen()
        self.calls, self.kill_at, self.nan_at, self.term_at = 0, kill_at, nan_at, term_at
        self.dropout = dropout

    def step(self, batch: dict) -> dict[str, torch.Tensor]:
        self.calls += 1
        if self.calls == self.kill_at:
            os.kill(os.getpid(), signal.SIGKILL)
        if self.calls == self.term_at:
            os.kill(os.getpid(), signal.SIGTERM)
        # Step randomness (dropout-like) is seeded per step; a per-rank draw cannot match one process.
        keep = (torch.rand(batch["x"].shape) > 0.1).float() if self.dropout else 1.0
        pred = self.trainable["net"](batch["x"] * keep)
        mse = ((pred - batch["y"]) ** 2).mean()
        reg = 1e-3 * sum((p ** 2).sum() for p in self.trainable["net"].parameters())
        if self.calls == self.nan_at:
            mse = mse * float("nan")
        return {"mse": mse, "reg": reg, "loss": mse + reg}

    def export(self, folder: Path) -> None:
        torch.save(self.trainable["net"].state_dict(), folder / "net.pth")


def _train(out: Path, state: Path, **kw) -> object:
    torch.set_num_threads(1)
    return fit(ToyObjective(**kw), ToyData(), PARAMS, epochs=3, lr=PARAMS.lr, out_dir=out, state_dir=state,
               config={"toy": 1}, progress=False)


def _curve(folder: Path) -> list[dict[str, str]]:
    lines = (folder / "curves.tsv").read_text().splitlines()
    return [dict(zip(lines[0].split("\t"), line.split("\t"))) for line in lines[1:]]


def test_loss_decreases_and_outputs_written(tmp_path):
    res = _train(tmp_path / "w", tmp_path / "s")
    rows = _curve(tmp_path / "w")
    assert res.steps == 3 * 6 and len(rows) == res.steps
    assert list(rows[0])[:3] == ["step", "epoch", "lr"] and {"mse", "reg", "loss"} <= set(rows[0])
    assert float(rows[-1]["mse"]) < 0.5 * float(rows[0]["mse"])
    # StepLR per epoch: epochs 1-2 at lr, epoch 3 at lr * gamma.
    assert float(rows[0]["lr"]) == pytest.approx(5e-2) and float(rows[-1]["lr"]) == pytest.approx(2.5e-2)
    assert (tmp_path / "w" / "train.json").is_file() and (tmp_path / "w" / "net.pth").is_file()


def test_resume_after_sigkill_is_byte_identical(tmp_path):
    script = [sys.executable, __file__]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    _train(tmp_path / "a", tmp_path / "sa")  # the uninterrupted reference, in this process
    killed = subprocess.run(script + [str(tmp_path / "b"), str(tmp_path / "sb"), "8"], env=env)
    assert killed.returncode == -signal.SIGKILL and not (tmp_path / "b").exists()
    saved = torch.load(tmp_path / "sb" / checkpoint.STATE_FILE, weights_only=False)
    assert (saved["epoch"], saved["step_in_epoch"]) == (1, 0)  # step 6 = end of epoch 1; 7 not a multiple of 3
    subprocess.run(script + [str(tmp_path / "b"), str(tmp_path / "sb")], check=True, env=env)
    assert (tmp_path / "a" / "net.pth").read_bytes() == (tmp_path / "b" / "net.pth").read_bytes()
    assert _curve(tmp_path / "a") == _curve(tmp_path / "b")


def test_sigterm_saves_state_and_resume_matches(tmp_path):
    _train(tmp_path / "a", tmp_path / "sa")
    with pytest.raises(TrainingInterrupted, match="SIGTERM at step 5"):
        _train(tmp_path / "b", tmp_path / "sb", term_at=5)
    saved = torch.load(tmp_path / "sb" / checkpoint.STATE_FILE, weights_only=False)
    assert saved["global_step"] == 5 and saved["step_in_epoch"] == 5
    res = _train(tmp_path / "b", tmp_path / "sb")
    assert res.resumed_from_step == 5
    a = torch.load(tmp_path / "a" / "net.pth")
    b = torch.load(tmp_path / "b" / "net.pth")
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_finished_run_leaves_no_state_and_a_rerun_trains_again(tmp_path):
    first = _train(tmp_path / "a", tmp_path / "s")
    assert first.resumed_from_step == 0 and not (tmp_path / "s").exists()  # the state was only for resuming
    before = {p.name: p.read_bytes() for p in (tmp_path / "a").iterdir()}
    (tmp_path / "a" / "net.pth").unlink()
    again = _train(tmp_path / "a", tmp_path / "s")  # e.g. `dvc repro -f`, or DVC saw changed code
    assert again.resumed_from_step == 0 and again.steps == first.steps and again.wall_s > 0
    # the same bytes, train.json included (no wall-clock times in it): a forced rerun restales nothing after it
    assert {p.name: p.read_bytes() for p in (tmp_path / "a").iterdir()} == before


def test_changed_config_starts_fresh(tmp_path):
    with pytest.raises(TrainingInterrupted):
        _train(tmp_path / "a", tmp_path / "s", term_at=5)  # leaves a resumable state at step 5
    assert (tmp_path / "s" / checkpoint.STATE_FILE).is_file()
    res = fit(ToyObjective(), ToyData(), dataclasses.replace(PARAMS, gamma=0.9), epochs=3, lr=PARAMS.lr,
              out_dir=tmp_path / "b", state_dir=tmp_path / "s", config={"toy": 1}, progress=False)
    assert res.resumed_from_step == 0 and res.steps == 18


def test_nan_loss_names_term_and_step_and_keeps_state(tmp_path):
    with pytest.raises(NonFiniteLossError, match=r"'mse'.*step 10 \(epoch 2\)"):
        _train(tmp_path / "w", tmp_path / "s", nan_at=10)
    saved = torch.load(tmp_path / "s" / checkpoint.STATE_FILE, weights_only=False)
    assert saved["global_step"] == 9
    assert all(torch.isfinite(v).all() for v in saved["objective"]["net"].values())
    assert not (tmp_path / "w").exists()


def _ddp_worker(rank: int, world: int, init: str, out: str) -> None:
    import torch.distributed as dist

    os.environ.update(WORLD_SIZE=str(world), RANK=str(rank), LOCAL_RANK=str(rank))
    torch.set_num_threads(1)
    dist.init_process_group("gloo", init_method=init, rank=rank, world_size=world)
    try:
        fit(ToyObjective(bn=False, dropout=False), ToyData(), PARAMS, epochs=2, lr=PARAMS.lr, out_dir=out,
            state_dir=out + "-state", config={"toy": 1}, progress=False)
    finally:
        dist.destroy_process_group()


def test_two_process_ddp_matches_single_process(tmp_path):
    import torch.multiprocessing as mp

    init = f"file://{tmp_path / 'rendezvous'}"
    mp.spawn(_ddp_worker, args=(2, init, str(tmp_path / "ddp")), nprocs=2, join=True)
    fit(ToyObjective(bn=False, dropout=False), ToyData(), PARAMS, epochs=2, lr=PARAMS.lr, out_dir=tmp_path / "one",
        state_dir=tmp_path / "one-state", config={"toy": 1}, progress=False)
    a, b = torch.load(tmp_path / "ddp" / "net.pth"), torch.load(tmp_path / "one" / "net.pth")
    start = ToyObjective(bn=False, dropout=False).trainable["net"].state_dict()
    for k in a:
        assert not torch.allclose(b[k], start[k])  # it trained
        torch.testing.assert_close(a[k], b[k], atol=1e-5, rtol=1e-4)


if __name__ == "__main__":
    _train(Path(sys.argv[1]), Path(sys.argv[2]), kill_at=int(sys.argv[3]) if len(sys.argv) > 3 else 0)


def test_train_json_records_the_resolved_precision(tmp_path):
    """`precision: auto` is resolved before training: train.json names what actually ran."""
    import json

    from syn2real import precision

    torch.set_num_threads(1)
    fit(ToyObjective(), ToyData(), dataclasses.replace(PARAMS, precision="auto"), epochs=1, lr=PARAMS.lr,
        out_dir=tmp_path / "out", state_dir=tmp_path / "state", config={"toy": 1}, progress=False)
    recorded = json.loads((tmp_path / "out" / "train.json").read_text())["train"]["precision"]
    assert recorded == precision.resolve("auto", "cpu") and recorded != "auto"
