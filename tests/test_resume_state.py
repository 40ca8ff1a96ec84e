"""The resume state holds no optimizer moments of frozen parameters, and resume stays exact without them.

The day stage freezes its mono teacher and pose network from `train_day.freeze_teacher_epoch`; from then on
their Adam moments are dead weight (2 x their size, ~220 of 499 MB on the tiny profile's day model).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import torch

sys.path.insert(0, str(Path(__file__).parent))
from test_train_loop import PARAMS, ToyData, ToyObjective  # noqa: E402

from syn2real.train import checkpoint  # noqa: E402
from syn2real.train.loop import TrainingInterrupted, fit  # noqa: E402


class FreezingToy(ToyObjective):
    """The toy whose first layer is frozen from epoch 2 (0-based 1) on, as the day teacher is."""

    def on_epoch_start(self, epoch: int) -> None:
        self.trainable["net"][0].requires_grad_(epoch < 1)


def _fit(out: Path, state: Path, **kw) -> object:
    torch.set_num_threads(1)
    return fit(FreezingToy(**kw), ToyData(), PARAMS, epochs=3, lr=PARAMS.lr, out_dir=out, state_dir=state,
               config={"toy": "freezing"}, progress=False)


def test_optimizer_state_drops_only_frozen_parameters():
    net = torch.nn.Sequential(torch.nn.Linear(2, 3), torch.nn.Linear(3, 1))
    opt = torch.optim.Adam(net.parameters(), lr=0.1)
    net(torch.ones(1, 2)).sum().backward()
    opt.step()
    net[0].requires_grad_(False)
    state = checkpoint.optimizer_state(opt)
    # parameters 0, 1 (first layer's weight, bias) are frozen; 2, 3 keep their two moments
    assert sorted(state["state"]) == [2, 3] and set(state["state"][2]) == {"step", "exp_avg", "exp_avg_sq"}
    assert state["param_groups"][0]["params"] == [0, 1, 2, 3]
    assert len(opt.state_dict()["state"]) == 4  # the optimizer itself is untouched


def test_resume_in_a_frozen_epoch_is_exact_and_the_state_is_smaller(tmp_path):
    _fit(tmp_path / "a", tmp_path / "sa")
    with pytest.raises(TrainingInterrupted, match="SIGTERM at step 9"):
        _fit(tmp_path / "b", tmp_path / "sb", term_at=9)  # epoch 2, step 3 of 6: the first layer is frozen
    saved = torch.load(tmp_path / "sb" / checkpoint.STATE_FILE, weights_only=False)
    # net.0.weight / net.0.bias are optimizer indices 0, 1; BatchNorm and the last Linear keep their moments
    assert sorted(saved["optimizer"]["state"]) == [2, 3, 4, 5]
    assert set(saved["objective"]["net"]) >= {"0.weight", "0.bias"}  # the frozen weights themselves stay
    res = _fit(tmp_path / "b", tmp_path / "sb")
    assert res.resumed_from_step == 9
    assert (tmp_path / "a" / "net.pth").read_bytes() == (tmp_path / "b" / "net.pth").read_bytes()
    assert (tmp_path / "a" / "curves.tsv").read_text() == (tmp_path / "b" / "curves.tsv").read_text()
