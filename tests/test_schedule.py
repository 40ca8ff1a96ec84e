"""Per-step lr multipliers (warm-up, final decay): hand-computed factors, the lr the loop logs, and resume."""

from __future__ import annotations

import dataclasses

import pytest
import torch

from syn2real.config import ScheduleParams
from syn2real.train.loop import TrainingInterrupted, fit
from syn2real.train.schedule import decay_steps, lr_factor
from test_train_loop import PARAMS, ToyData, ToyObjective, _curve

NONE = ScheduleParams(warmup_steps=0, decay_share=0.0, decay_to=1.0)
BOTH = ScheduleParams(warmup_steps=4, decay_share=0.5, decay_to=0.1)


def test_factors_by_hand():
    assert [lr_factor(t, 10, NONE) for t in range(10)] == [1.0] * 10
    # warm-up (t + 1) / 4 for t < 4; decay over steps 5-9 (d = 5): 1 - 0.9 k / 5 for k = 1..5
    expected = [0.25, 0.5, 0.75, 1.0, 1.0, 0.82, 0.64, 0.46, 0.28, 0.1]
    assert [lr_factor(t, 10, BOTH) for t in range(10)] == pytest.approx(expected)
    overlap = ScheduleParams(warmup_steps=4, decay_share=1.0, decay_to=0.0)  # both act on step 1: 0.5 * (1 - 2 / 4)
    assert lr_factor(1, 4, overlap) == pytest.approx(0.5 * 0.5) and lr_factor(3, 4, overlap) == 0.0
    assert decay_steps(10, 0.3) == 3 and decay_steps(10, 0.0) == 0


def _train(out, state, schedule, **kw):
    torch.set_num_threads(1)
    params = dataclasses.replace(PARAMS, step_size=100)  # StepLR out of the way: the lr column is the schedule's
    return fit(ToyObjective(**kw), ToyData(), params, epochs=3, lr=params.lr, out_dir=out, state_dir=state,
               config={"toy": 1, "schedule": dataclasses.asdict(schedule)}, progress=False, lr_schedule=schedule)


def test_the_loop_steps_at_the_scheduled_lr(tmp_path):
    _train(tmp_path / "s", tmp_path / "ss", ScheduleParams(warmup_steps=3, decay_share=0.5, decay_to=0.0))
    lrs = [float(row["lr"]) for row in _curve(tmp_path / "s")]  # 18 steps, one curve row each
    expected = [PARAMS.lr * lr_factor(t, 18, ScheduleParams(3, 0.5, 0.0)) for t in range(18)]
    assert lrs == pytest.approx(expected, rel=1e-5) and lrs[0] == pytest.approx(PARAMS.lr / 3, rel=1e-5) and lrs[-1] == 0.0


def test_no_schedule_trains_exactly_as_without_one(tmp_path):
    torch.set_num_threads(1)
    _train(tmp_path / "a", tmp_path / "sa", NONE)
    fit(ToyObjective(), ToyData(), dataclasses.replace(PARAMS, step_size=100), epochs=3, lr=PARAMS.lr,
        out_dir=tmp_path / "b", state_dir=tmp_path / "sb", config={"toy": 1}, progress=False)
    assert (tmp_path / "a" / "net.pth").read_bytes() == (tmp_path / "b" / "net.pth").read_bytes()
    _train(tmp_path / "c", tmp_path / "sc", BOTH)
    assert (tmp_path / "c" / "net.pth").read_bytes() != (tmp_path / "a" / "net.pth").read_bytes()


def test_a_resumed_scheduled_run_matches_the_uninterrupted_one(tmp_path):
    _train(tmp_path / "a", tmp_path / "sa", BOTH)
    with pytest.raises(TrainingInterrupted, match="step 11"):
        _train(tmp_path / "b", tmp_path / "sb", BOTH, term_at=11)  # inside the decay (steps 10-18)
    _train(tmp_path / "b", tmp_path / "sb", BOTH)
    assert (tmp_path / "a" / "net.pth").read_bytes() == (tmp_path / "b" / "net.pth").read_bytes()
    assert _curve(tmp_path / "a") == _curve(tmp_path / "b")
