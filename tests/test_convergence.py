"""Convergence criterion: the checks on hand-made series, its params, the loop's records (per step, across a
resume) and train.json's `convergence` block of a tiny real train_day run with its val AbsRel hook."""

from __future__ import annotations

import dataclasses
import json
import math
import random
import statistics
from pathlib import Path

import pytest
import torch

from syn2real.config import ConvergenceParams, ParamsError, deep_merge, read_yaml, validate_all
from syn2real.train import convergence as cv
from syn2real.train.loop import TrainingInterrupted, fit, make_probe, probe_loss
from test_train_loop import PARAMS, ToyData, ToyObjective

REPO = Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------------------------------------------------
# The loss plateau check


def test_flat_loss_converges():
    check = cv.loss_plateau([0.5] * 100, window=0.1, tol=0.02, confidence=0)
    assert check.passed and check.value == 0.0 and check.name == "loss_plateau"
    assert "steps 91-100" in check.note and "steps 81-90" in check.note


def test_loss_still_falling_ten_percent_does_not_converge():
    losses = [1.0] * 90 + [0.9] * 10  # window mean 1.0 over steps 81-90, 0.9 over 91-100
    check = cv.loss_plateau(losses, window=0.1, tol=0.02, confidence=0)
    assert not check.passed and check.value == pytest.approx(0.1)


def test_window_means_by_hand():
    # 10 steps, window 0.2 -> 2 steps: previous = steps 7-8 (2, 2), last = steps 9-10 (3, 3); |3 - 2| / 2
    check = cv.loss_plateau([4, 4, 4, 4, 4, 4, 2, 2, 3, 3], window=0.2, tol=0.6, confidence=0)
    assert check.value == pytest.approx(0.5) and check.passed
    assert "over steps 9-10" in check.note and "over steps 7-8" in check.note


def test_fewer_than_two_windows_of_steps_is_not_converged_and_says_why():
    check = cv.loss_plateau([1.0] * 9, window=0.1, tol=0.02, confidence=0)
    assert not check.passed and check.value is None
    assert "only 9 steps" in check.note and "at least 10 steps" in check.note
    assert cv.loss_plateau([1.0] * 10, window=0.1, tol=0.02, confidence=0).passed  # 10 steps: two windows of one step
    assert cv.window_steps(100, 0.29) == 29 and cv.window_steps(19, 0.1) == 1 and cv.window_steps(0, 0.5) == 0


def test_zero_previous_mean():
    assert cv.loss_plateau([0.0, 0.0], 0.5, 0.02, 0).passed
    assert not cv.loss_plateau([0.0, 1.0], 0.5, 0.02, 0).passed


# ---------------------------------------------------------------------------------------------------------
# The loss plateau check against the steps' own noise (confidence > 0)


def test_step_spread_and_z_by_hand():
    assert cv.step_spread([0.0, 1.0, 0.0, 1.0]) == pytest.approx(math.sqrt(3 / 6))  # diffs 1, -1, 1
    assert cv.step_spread([2.0, 2.0, 2.0]) == 0.0
    assert cv.z_value(0.95) == pytest.approx(1.959964, abs=1e-6) and cv.z_value(0) == 0.0


def test_step_spread_matches_the_sample_std_of_iid_steps():
    rng = random.Random(0)
    steps = [1.0 + rng.gauss(0, 0.1) for _ in range(20000)]
    assert cv.step_spread(steps) == pytest.approx(statistics.stdev(steps), rel=0.02)
    trend = [1.0 - 0.5 * i / 20000 + x - 1.0 for i, x in enumerate(steps)]  # a slow trend leaves it unbiased
    assert cv.step_spread(trend) == pytest.approx(0.1, rel=0.02)


def test_noisy_window_means_by_hand_are_unresolved():
    # window 0.2 of 10 steps -> w = 2; the last 4 steps 2, 2, 3, 3: diffs 0, 1, 0, s = sqrt(1 / 6);
    # h = 1.96 * s * sqrt(2 / 2) / 2 = 0.400; |d| = 0.5: 0.5 + 0.4 >= 0.6 and 0.5 - 0.4 < 0.6
    check = cv.loss_plateau([4, 4, 4, 4, 4, 4, 2, 2, 3, 3], window=0.2, tol=0.6, confidence=0.95)
    assert check.half_width == pytest.approx(cv.z_value(0.95) * math.sqrt(1 / 6) / 2)
    assert check.status == cv.UNRESOLVED and not check.passed and check.value == pytest.approx(0.5)
    # h falls as 1 / sqrt(steps); it decides once below | 0.5 - 0.6 |: 10 * (0.400 / 0.1)^2 = 160.0 -> 161
    assert "161 steps would decide it" in check.note and "+/- 0.4 at 0.95 confidence" in check.note
    assert cv.describe(check) == "loss plateau 50 % +/- 40 %: unresolved at 60 %, too short to tell"
    # h = 0.400 is already below the tolerance 0.6, so no plateau bound is added (it would be 10 * (0.4 / 0.6)^2 < 10)
    assert cv.steps_to_show_plateau(10, check.half_width, 0.6) == 5 and "can pass only after" not in check.note


def test_unresolved_noisy_run_names_the_fewest_steps_a_plateau_needs():
    # 20 steps alternating 1, 3 (window 0.5 -> w = 10): both window means 2, d = 0; diffs +-2, s = sqrt(4 / 2) =
    # sqrt(2); h = 1.96 * sqrt(2) * sqrt(2 / 10) / 2 = 0.620: unresolved at tol 0.5 (0 + 0.62 >= 0.5, 0 - 0.62 < 0.5)
    check = cv.loss_plateau([1.0, 3.0] * 10, window=0.5, tol=0.5, confidence=0.95)
    assert check.value == 0.0 and check.status == cv.UNRESOLVED
    assert check.half_width == pytest.approx(cv.z_value(0.95) * math.sqrt(2) * math.sqrt(0.2) / 2)
    # with d = 0 both bounds agree: 20 * (0.620 / 0.5)^2 = 30.7 -> 31 steps
    assert cv.steps_to_show_plateau(20, check.half_width, 0.5) == 31 == cv.steps_to_decide(20, 0.0, check.half_width, 0.5)
    assert "31 steps would decide it" in check.note and "can pass only after at least 31 steps" in check.note


def test_quiet_plateau_passes_and_clear_fall_is_shown_changing():
    rng = random.Random(1)
    flat = [1.0 + rng.gauss(0, 0.01) for _ in range(1000)]  # h = 1.96 * 0.01 * sqrt(2 / 100) = 0.28 %
    check = cv.loss_plateau(flat, window=0.1, tol=0.02, confidence=0.95)
    assert check.status == cv.PLATEAU and check.passed and check.half_width == pytest.approx(0.0028, rel=0.1)
    falling = [1.0 - 0.5 * i / 100 + rng.gauss(0, 0.01) for i in range(100)]  # d ~ 10 %/window, h ~ 1 %
    check = cv.loss_plateau(falling, window=0.1, tol=0.02, confidence=0.95)
    assert check.status == cv.CHANGING and not check.passed and ">= 2 %" in cv.describe(check)


def test_noise_aware_check_does_not_pass_a_noisy_plateau_by_luck():
    # A true plateau with a per-step spread of 20 % at 100 steps (w = 10: h = 1.96 * 0.2 * sqrt(0.2) = 17.5 %):
    # the point criterion passes whenever the two window means happen to agree within 2 %, the noise-aware
    # one never does, and it calls the plateau "changing" at most about as often as its 5 % error rate.
    plain, aware, shown_changing = 0, 0, 0
    for seed in range(400):
        rng = random.Random(seed)
        steps = [1.0 + rng.gauss(0, 0.2) for _ in range(100)]
        plain += cv.loss_plateau(steps, 0.1, 0.02, 0).passed
        check = cv.loss_plateau(steps, 0.1, 0.02, 0.95)
        aware += check.passed
        shown_changing += check.status == cv.CHANGING
    assert aware == 0 and plain >= 20  # about 400 * P(|N(0, 0.089)| < 0.02) = 71
    assert shown_changing <= 0.05 * 400


# ---------------------------------------------------------------------------------------------------------
# The val check


def _curve(*values: float) -> list[dict]:
    return [{"epoch": i + 1, "step": 10 * (i + 1), "abs_rel": v} for i, v in enumerate(values)]


def test_val_improvement_of_the_last_two_points():
    small = cv.val_improvement(_curve(0.30, 0.25, 0.249), "abs_rel", 0.02, "val AbsRel")
    assert small.passed and small.value == pytest.approx(0.004) and small.name == "val_abs_rel_change"
    big = cv.val_improvement(_curve(0.30, 0.27), "abs_rel", 0.02, "val AbsRel")
    assert not big.passed and big.value == pytest.approx(0.1)
    worse = cv.val_improvement(_curve(0.25, 0.26), "abs_rel", 0.02, "val AbsRel")  # more training won't help
    assert worse.passed and worse.value == pytest.approx(-0.04)
    one = cv.val_improvement(_curve(0.3), "abs_rel", 0.02, "val AbsRel")
    assert not one.passed and one.value is None and "needs two" in one.note


def test_no_val_split_does_not_block():
    v = cv.Validation("abs_rel", "val AbsRel", 1, 0.02, None, "no val split")
    checks = cv.judge([1.0] * 20, ConvergenceParams(window=0.1, loss_tol=0.02, confidence=0.95, probe_batches=0,
                                                         probe_points=8), v, [])
    assert [c.name for c in checks] == ["loss_plateau", "val_abs_rel_change"]
    assert checks[1].passed and checks[1].value is None and "no val split" in checks[1].note
    block = cv.summary(checks, None)
    assert block["converged"] is True and "val_curve" not in block
    assert cv.verdict_line(checks) == "converged: yes (loss plateau 0 % < 2 %; val AbsRel: no val split)"


def test_validation_epochs():
    assert cv.validation_epochs(10, 3) == [3, 6, 9, 10]
    assert cv.validation_epochs(3, 1) == [1, 2, 3] and cv.validation_epochs(2, 5) == [2]


def test_verdict_line_and_summary():
    loss = cv.loss_plateau([1.0] * 10 + [0.987] * 10, 0.5, 0.02, 0)
    val = cv.val_improvement(_curve(0.25, 0.248), "abs_rel", 0.02, "val AbsRel")
    assert cv.verdict_line([loss, val]) == "converged: yes (loss plateau 1.3 % < 2 %; val AbsRel change 0.8 % < 2 %)"
    falling = cv.loss_plateau([1.0] * 10 + [0.9] * 10, 0.5, 0.02, 0)
    assert cv.verdict_line([falling, val]).startswith("converged: no (loss plateau 10 % >= 2 %")
    block = cv.summary([falling, val], _curve(0.25, 0.248))
    assert block["converged"] is False and block["val_curve"][1] == {"epoch": 2, "step": 20, "abs_rel": 0.248}
    assert set(block["checks"][0]) == {"name", "value", "threshold", "passed", "note", "half_width", "status"}
    assert block["checks"][0]["status"] == cv.CHANGING and set(block["checks"][1]) == {"name", "value", "threshold",
                                                                                     "passed", "note"}
    json.dumps(block, allow_nan=False)
    assert cv.val_tsv(_curve(0.25, 0.248), "abs_rel") == "epoch\tstep\tabs_rel\n1\t10\t0.25\n2\t20\t0.248\n"


# ---------------------------------------------------------------------------------------------------------
# Params


def _raw() -> dict:
    return read_yaml(REPO / "params.yaml")


def test_params_hold_a_criterion_per_training_stage():
    raw = _raw()
    for stage in ("train_day", "train_sa", "train_ra"):
        section = validate_all(raw)[stage]
        assert 0 < section.convergence.window <= 0.5 and section.convergence.loss_tol > 0
    day = validate_all(raw)["train_day"].convergence
    assert day.val_tol > 0 and day.val_every >= 1


@pytest.mark.parametrize("stage, key, value, message", [
    ("train_sa", "windw", 0.1, "'train_sa.convergence.windw' (did you mean 'train_sa.convergence.window'?)"),
    ("train_ra", "val_tol", 0.02, "unknown params key 'train_ra.convergence.val_tol'"),
    ("train_day", "window", 0.6, "'train_day.convergence.window' = 0.6 is out of range"),
    ("train_day", "val_every", 0, "'train_day.convergence.val_every' = 0 is out of range"),
])
def test_bad_criterion_names_the_key(stage, key, value, message):
    raw = deep_merge(_raw(), {stage: {"convergence": {key: value}}})
    with pytest.raises(ParamsError) as err:
        validate_all(raw)
    assert message in str(err.value)


def test_day_criterion_needs_its_val_keys():
    raw = _raw()
    del raw["train_day"]["convergence"]["val_every"]
    with pytest.raises(ParamsError, match="'train_day.convergence' lacks 'val_every'"):
        validate_all(raw)


# ---------------------------------------------------------------------------------------------------------
# The loop: per-step record, val hook, resume


CRITERION = ConvergenceParams(window=1 / 3, loss_tol=0.5, confidence=0, probe_batches=0, probe_points=8)


def _toy_mse(objective: ToyObjective) -> float:
    net = objective.trainable["net"]
    was = net.training
    net.eval()
    with torch.no_grad():
        data = ToyData()
        value = float(((net(data.x) - data.y[:, None]) ** 2).mean())
    net.train(was)
    torch.rand(3)  # a hook that draws randomness must not change training (the loop restores the RNGs)
    return value


def _fit(out: Path, state: Path, params=PARAMS, criterion=CRITERION, **kw):
    torch.set_num_threads(1)
    objective = ToyObjective(**kw)
    validation = cv.Validation("mse", "val MSE", 2, 0.5, lambda: _toy_mse(objective))
    return fit(objective, ToyData(), params, epochs=3, lr=params.lr, out_dir=out, state_dir=state,
               config={"toy": 1}, progress=False, criterion=criterion, validation=validation)


def _summary(folder: Path) -> dict:
    return json.loads((folder / "train.json").read_text())


def test_loss_record_is_per_step_whatever_log_every(tmp_path):
    a = _fit(tmp_path / "a", tmp_path / "sa")
    _fit(tmp_path / "b", tmp_path / "sb", params=dataclasses.replace(PARAMS, log_every=4))
    conv_a, conv_b = _summary(tmp_path / "a")["convergence"], _summary(tmp_path / "b")["convergence"]
    assert conv_a == conv_b and a.converged is conv_a["converged"]
    loss = conv_a["checks"][0]
    assert loss["name"] == "loss_plateau" and "over steps 13-18" in loss["note"] and "steps 7-12" in loss["note"]
    # 3 epochs, val every 2: after epochs 2 and 3; the curve in train.json and val.tsv agree
    assert [r["epoch"] for r in conv_a["val_curve"]] == [2, 3] and [r["step"] for r in conv_a["val_curve"]] == [12, 18]
    tsv = (tmp_path / "a" / "val.tsv").read_text().splitlines()
    assert tsv[0] == "epoch\tstep\tmse" and len(tsv) == 3
    assert float(tsv[2].split("\t")[2]) == pytest.approx(conv_a["val_curve"][1]["mse"], rel=1e-5)
    # losses.tsv holds the series the loss check judged: judging it again gives train.json's check
    losses = cv.read_losses((tmp_path / "a" / cv.LOSSES_FILE).read_text())
    assert len(losses) == 18 and cv.read_losses((tmp_path / "b" / cv.LOSSES_FILE).read_text()) == losses
    again = cv.loss_plateau(losses, CRITERION.window, CRITERION.loss_tol, CRITERION.confidence).as_json()
    assert again == loss


def test_resumed_run_writes_the_same_convergence_and_val_curve(tmp_path):
    _fit(tmp_path / "a", tmp_path / "sa")
    with pytest.raises(TrainingInterrupted):
        _fit(tmp_path / "b", tmp_path / "sb", term_at=14)  # after the epoch-2 val point, before epoch 3's
    _fit(tmp_path / "b", tmp_path / "sb")
    a, b = _summary(tmp_path / "a"), _summary(tmp_path / "b")
    assert b["resumed_from_step"] == 14
    assert {k: v for k, v in a.items() if k != "resumed_from_step"} == \
        {k: v for k, v in b.items() if k != "resumed_from_step"}
    assert (tmp_path / "a" / "val.tsv").read_bytes() == (tmp_path / "b" / "val.tsv").read_bytes()
    assert (tmp_path / "a" / "net.pth").read_bytes() == (tmp_path / "b" / "net.pth").read_bytes()


def test_validation_does_not_change_training(tmp_path):
    _fit(tmp_path / "a", tmp_path / "sa")
    torch.set_num_threads(1)
    fit(ToyObjective(), ToyData(), PARAMS, epochs=3, lr=PARAMS.lr, out_dir=tmp_path / "b",
        state_dir=tmp_path / "sb", config={"toy": 1}, progress=False)
    assert (tmp_path / "a" / "net.pth").read_bytes() == (tmp_path / "b" / "net.pth").read_bytes()
    assert "convergence" not in _summary(tmp_path / "b") and not (tmp_path / "b" / "val.tsv").exists()


# ---------------------------------------------------------------------------------------------------------
# The probe: the objective on fixed batches decides the plateau


def test_probe_steps_are_evenly_spaced_in_the_last_two_windows():
    assert cv.probe_steps(100, 0.1, 5) == [82, 84, 86, 88, 90, 92, 94, 96, 98, 100]
    assert cv.probe_steps(100, 0.1, 8) == [82, 83, 84, 85, 87, 88, 89, 90, 92, 93, 94, 95, 97, 98, 99, 100]
    assert cv.probe_steps(20, 0.1, 8) == [17, 18, 19, 20]  # windows of 2 steps: every step
    assert cv.probe_steps(9, 0.1, 8) == []  # a window of 0.9 steps is empty


def _rows(steps, values):
    return [{"step": s, "loss": v} for s, v in zip(steps, values)]


def test_probe_record_by_hand():
    # windows of 10 steps at n = 20: prev 1-10, last 11-20; two points each
    record = cv.probe_record(_rows([5, 10, 15, 20], [1.0, 1.02, 0.99, 1.01]), 20, 0.5)
    assert record["points"] == [2, 2] and record["change"] == pytest.approx(0.01 / 1.01)
    # mean 1.005; deviations -0.005, 0.015, -0.015, 0.005: sd = sqrt(0.0005 / 3), lag-1 = -0.000375 / 0.0005
    assert record["spread"] == pytest.approx(math.sqrt(0.0005 / 3) / 1.005)
    assert record["lag1_autocorrelation"] == pytest.approx(-0.75)
    assert "recorded, not deciding" in record["note"]
    slow = cv.probe_record(_rows(range(11, 21), [1, 2, 3, 4, 5, 5, 4, 3, 2, 1]), 20, 0.25)
    assert slow["lag1_autocorrelation"] == pytest.approx(12 / 20)  # a slow swing: neighbours alike
    empty = cv.probe_record(_rows([15], [1.0]), 20, 0.5)
    assert empty["points"] == [0, 1] and empty["change"] is None and empty["spread"] is None
    assert cv.probe_record(_rows([5, 15], [1.0, math.nan]), 20, 0.5)["change"] is None
    assert cv.lag1_autocorrelation([1.0, 1.0, 1.0]) is None and cv.lag1_autocorrelation([1.0, 2.0]) is None


PROBED = dataclasses.replace(CRITERION, probe_batches=1, probe_points=8)


def test_probe_is_recorded_and_does_not_change_training(tmp_path):
    _fit(tmp_path / "a", tmp_path / "sa")
    torch.set_num_threads(1)
    objective = ToyObjective()
    validation = cv.Validation("mse", "val MSE", 2, 0.5, lambda: _toy_mse(objective))
    fit(objective, ToyData(), PARAMS, epochs=3, lr=PARAMS.lr, out_dir=tmp_path / "b", state_dir=tmp_path / "sb",
        config={"toy": 1}, progress=False, criterion=PROBED, validation=validation)
    assert (tmp_path / "a" / "net.pth").read_bytes() == (tmp_path / "b" / "net.pth").read_bytes()
    a, b = _summary(tmp_path / "a")["convergence"], _summary(tmp_path / "b")["convergence"]
    assert b["checks"] == a["checks"] and "probe" not in a  # the loss check decides, the probe is a record
    rows = (tmp_path / "b" / cv.PROBE_FILE).read_text().splitlines()
    assert rows[0] == "step\tloss" and [int(r.split("\t")[0]) for r in rows[1:]] == list(range(7, 19))
    values = [{"step": int(r.split("\t")[0]), "loss": float(r.split("\t")[1])} for r in rows[1:]]
    assert b["probe"] == cv.probe_record(values, 18, PROBED.window) and b["probe"]["points"] == [6, 6]
    # the last probe value is the trained objective's loss on the probe, measured again now
    probe = make_probe(ToyData(), PARAMS, 18, PROBED, torch.device("cpu"))
    assert sorted(probe.steps) == list(range(7, 19)) and len(probe.batches) == 1
    again = probe_loss(objective, probe, PARAMS)
    assert values[-1]["loss"] == again and probe_loss(objective, probe, PARAMS) == again


def test_resumed_probed_run_matches_the_uninterrupted_one(tmp_path):
    _fit(tmp_path / "a", tmp_path / "sa", criterion=PROBED)
    with pytest.raises(TrainingInterrupted, match="step 10"):
        _fit(tmp_path / "b", tmp_path / "sb", criterion=PROBED, term_at=14)  # the probe call after step 10
    _fit(tmp_path / "b", tmp_path / "sb", criterion=PROBED)
    a, b = _summary(tmp_path / "a"), _summary(tmp_path / "b")
    assert b["resumed_from_step"] == 10 and a["convergence"] == b["convergence"]
    assert (tmp_path / "a" / cv.PROBE_FILE).read_bytes() == (tmp_path / "b" / cv.PROBE_FILE).read_bytes()
    assert (tmp_path / "a" / "net.pth").read_bytes() == (tmp_path / "b" / "net.pth").read_bytes()


# ---------------------------------------------------------------------------------------------------------
# The day stage end to end on the tiny profile's world: train.json's block, val.tsv, the evaluate stage's number


@pytest.fixture(scope="module")
def tiny_day(module_tmp):
    """Generate + split the tiny nuScenes-like world, then train_day for 2 epochs with a val point each."""
    import yaml

    from syn2real.cli import main

    root = module_tmp.mktemp("day")
    raw = deep_merge(read_yaml(REPO / "params.yaml"), read_yaml(REPO / "params" / "tiny.yaml"))
    # window 0.5 of the 4 steps: windows of 2 steps, so the probe (one batch) is measured after every step
    raw = deep_merge(raw, {"train_day": {"epochs": 2, "convergence": {"val_every": 1, "window": 0.5,
                                                                       "probe_batches": 1}}})
    params = root / "params.yaml"
    params.write_text(yaml.safe_dump(raw, sort_keys=False))
    raw_dir, index, out = root / "raw", root / "index", root / "day"
    assert main(["generate", "--dataset", "nuscenes", "--out", str(raw_dir), "--params", str(params)]) == 0
    assert main(["split", "--dataset", "nuscenes", "--raw", str(raw_dir), "--out", str(index),
                 "--params", str(params)]) == 0
    assert main(["train_day", "--dataset", "nuscenes", "--index", str(index), "--out", str(out), "--params",
                 str(params), "--state-dir", str(root / "state"), "--no-progress"]) == 0
    return root, params, index, out


def test_train_day_states_whether_it_converged(tiny_day, capsys):
    root, params, index, out = tiny_day
    block = _summary(out)["convergence"]
    assert [c["name"] for c in block["checks"]] == ["loss_plateau", "val_abs_rel_change"]
    assert block["probe"]["points"] == [2, 2] and block["probe"]["change"] is not None
    probe_rows = (out / cv.PROBE_FILE).read_text().splitlines()
    assert [line.split("\t")[0] for line in probe_rows] == ["step", "1", "2", "3", "4"]
    assert isinstance(block["converged"], bool) and block["converged"] == all(c["passed"] for c in block["checks"])
    assert [r["epoch"] for r in block["val_curve"]] == [1, 2]
    assert block["checks"][1]["value"] is not None  # two val points: the change is measured
    tsv = (out / "val.tsv").read_text().splitlines()
    assert tsv[0] == "epoch\tstep\tabs_rel" and [line.split("\t")[0] for line in tsv[1:]] == ["1", "2"]
    # the last val point is the evaluate stage's day AbsRel of the exported model on the val split
    from syn2real.cli import main

    metrics = root / "eval.json"
    assert main(["evaluate", "--test", "nuscenes", "--split", "val", "--weights", str(out), "--frames", "multi",
                 "--out", str(metrics), "--index", str(index), "--params", str(params)]) == 0
    day = json.loads(metrics.read_text())["day"]["abs_rel"]
    assert block["val_curve"][-1]["abs_rel"] == pytest.approx(day, rel=1e-6)


def test_an_index_without_daytime_val_samples_skips_the_val_check(tiny_day, tmp_path):
    import shutil

    import pandas as pd

    from syn2real.config import load_params
    from syn2real.stages.train_day import day_val_rows, day_validation

    _, params, index, _ = tiny_day
    copy = tmp_path / "index"
    shutil.copytree(index, copy)
    val = pd.read_csv(copy / "val.csv")
    val[val["condition"] != "day"].to_csv(copy / "val.csv", index=False)
    assert day_val_rows(copy)[0].empty and not day_val_rows(index)[0].empty
    args = type("Args", (), {"index": copy, "dataset": "nuscenes"})()
    validation = day_validation(args, load_params(params), model=None, device=torch.device("cpu"))
    assert validation.measure is None and "no val split" in validation.missing
    check = cv.judge([1.0] * 20, ConvergenceParams(window=0.1, loss_tol=0.02, confidence=0, probe_batches=0,
                                                   probe_points=8), validation, [])[1]
    assert check.passed and "no val split" in check.note
