"""Training curves in TensorBoard: the event files hold every curves.tsv term (and val.tsv), at its step."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from test_train_loop import _train  # noqa: E402

from syn2real.train import setup, tensorboard_events  # noqa: E402
from syn2real.train.loop import curves_tsv  # noqa: E402


def read_events(logdir: Path) -> dict[str, list[tuple[int, float]]]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(logdir))
    acc.Reload()
    return {tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}


def test_every_term_and_the_val_curve_by_hand(tmp_path):
    weights = tmp_path / "models" / "nuscenes" / "day"
    weights.mkdir(parents=True)
    rows = [{"step": 1, "epoch": 1, "lr": 0.5, "photo": 2.0, "smooth": 0.25, "loss": 2.25},
            {"step": 2, "epoch": 1, "lr": 0.5, "photo": 1.0, "smooth": 0.5, "loss": 1.5}]
    (weights / "curves.tsv").write_text(curves_tsv(rows))
    (weights / "val.tsv").write_text("epoch\tstep\tabs_rel\n1\t2\t0.375\n")
    logdir = tensorboard_events.run_logdir(weights, tmp_path / "tb")
    assert logdir == tmp_path / "tb" / "nuscenes" / "day"
    assert tensorboard_events.write_events(weights, logdir) == 9  # 2 rows x 4 curves + 1 val point
    assert read_events(logdir) == {"lr": [(1, 0.5), (2, 0.5)], "photo": [(1, 2.0), (2, 1.0)],
                                   "smooth": [(1, 0.25), (2, 0.5)], "loss": [(1, 2.25), (2, 1.5)],
                                   "val/abs_rel": [(2, 0.375)]}
    tensorboard_events.write_events(weights, logdir)  # a rerun replaces the run's events: one curve per run
    assert len(list(logdir.iterdir())) == 1 and read_events(logdir)["loss"] == [(1, 2.25), (2, 1.5)]


def _args(out: Path, plots: Path | None) -> argparse.Namespace:
    return argparse.Namespace(out=out, plots=plots)


def test_a_trained_run_publishes_every_term_for_dvc_plots_and_tensorboard(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "models" / "toy" / "run"
    _train(out, tmp_path / "state")
    setup.publish_curves(_args(out, tmp_path / "reports" / "plots" / "toy" / "run.tsv"))
    tsv = (out / "curves.tsv").read_text()
    assert (tmp_path / "reports" / "plots" / "toy" / "run.tsv").read_text() == tsv  # dvc plots: unchanged TSV
    events = read_events(Path("logs") / "tensorboard" / "toy" / "run")
    header = tsv.splitlines()[0].split("\t")
    assert set(events) == set(header) - {"step", "epoch"} == {"lr", "mse", "reg", "loss"}
    rows = tensorboard_events.read_tsv(out / "curves.tsv")
    assert events["mse"] == [(int(r["step"]), pytest.approx(r["mse"], rel=1e-6)) for r in rows]


def test_no_plots_or_another_rank_writes_no_events(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "models" / "toy" / "run"
    out.mkdir(parents=True)
    (out / "curves.tsv").write_text("step\tepoch\tlr\tloss\n1\t1\t0.1\t2\n")
    setup.publish_curves(_args(out, None))  # a hand-run stage without --plots (and the in-process tests)
    monkeypatch.setenv("RANK", "1")
    setup.publish_curves(_args(out, tmp_path / "p.tsv"))
    assert not (tmp_path / "logs").exists() and not (tmp_path / "p.tsv").exists()
