"""Benchmark helpers that decide what a reported ratio means."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import bench_activation  # noqa: E402
import bench_train  # noqa: E402
import bench_wait_policy  # noqa: E402
import pytest  # noqa: E402
import torch  # noqa: E402
from common import child_env  # noqa: E402


def test_interleaved_medians_alternate_and_take_each_median(monkeypatch):
    calls: list[str] = []
    clock = iter([0.0, 1.0, 1.0, 3.0, 3.0, 4.5, 4.5, 8.5, 8.5, 9.0, 9.0, 15.0])  # a=1, b=2, a=1.5, b=4, a=.5, b=6

    def timed(name):
        return lambda: calls.append(name)

    monkeypatch.setattr(bench_train.time, "perf_counter", lambda: next(clock))
    (a_med, a_times), (b_med, b_times) = bench_train.interleaved_medians([timed("a"), timed("b")], 3)
    assert calls == ["a", "b", "a", "b", "a", "b"]
    assert a_times == [1.0, 1.5, 0.5] and a_med == 1.0
    assert b_times == [2.0, 4.0, 6.0] and b_med == 4.0


def test_partial_run_keeps_the_earlier_summary_rows_of_steps_it_did_not_run(tmp_path, monkeypatch):
    import common
    import run_all

    monkeypatch.setenv("SYN2REAL_BENCH_DIR", str(tmp_path))
    columns = ["step", "status", "wall_s", "env", "command"]
    common.write_tsv("summary", columns, [["world", "ok", 14.4, "", "w"], ["train", "ok", 433.3, "", "t"],
                                          ["dvc", "FAILED (exit 1)", 98.5, "", "d"]])
    merged = run_all.with_earlier_rows([["dvc", "ok", 97.0, "", "d"]], tmp_path / "summary.tsv", columns)
    assert merged == [["world", "ok", "14.4", "", "w"], ["train", "ok", "433.3", "", "t"], ["dvc", "ok", 97.0, "", "d"]]
    assert run_all.with_earlier_rows([["eval", "ok", 1.0, "", "e"]], tmp_path / "missing.tsv", columns) == \
        [["eval", "ok", 1.0, "", "e"]]


def test_wait_settings_map_to_the_libgomp_variables(monkeypatch):
    monkeypatch.setenv("OMP_WAIT_POLICY", "PASSIVE")  # as a syn2real command would have it
    monkeypatch.setenv("GOMP_SPINCOUNT", "7")
    default = child_env(bench_wait_policy.setting_env("default"))
    assert "OMP_WAIT_POLICY" not in default and "GOMP_SPINCOUNT" not in default
    spin = child_env(bench_wait_policy.setting_env("10000"))
    assert spin["GOMP_SPINCOUNT"] == "10000" and "OMP_WAIT_POLICY" not in spin
    active = child_env(bench_wait_policy.setting_env("active"))
    assert active["OMP_WAIT_POLICY"] == "ACTIVE" and "GOMP_SPINCOUNT" not in active
    with pytest.raises(SystemExit, match="unknown wait setting 'spin'"):
        bench_wait_policy.setting_env("spin")


def test_rerun_closure_follows_changed_outputs_and_stops_at_inert_stages():
    import rerun_cost

    upstream = {"check": set(), "view": {"check"}, "a": {"check"}, "b": {"a", "view"}, "c": {"b"}, "d": {"view"}}
    assert rerun_cost.rerun_closure(upstream, {"check", "view"}, inert={"check", "view"}) == {"check", "view"}
    assert rerun_cost.rerun_closure(upstream, {"check", "view"}, inert={"check"}) == {"check", "view", "b", "c", "d"}
    assert rerun_cost.rerun_closure(upstream, {"a"}, inert=set()) == {"a", "b", "c"}


def test_rerun_cost_of_beta_counts_the_reweighting_run_its_evaluation_and_the_tables():
    import rerun_cost
    import yaml

    params = yaml.safe_load((Path(__file__).resolve().parents[1] / "params.yaml").read_text())
    views = ["train_ra_params@nuscenes-ra-plain", "train_ra_params@nuscenes-ra-cr"]
    upstream = {"check_params": set(), **{v: {"check_params"} for v in views},
                "train_ra@nuscenes-ra-plain": {"check_params", views[0]}, "train_ra@nuscenes-ra-cr": {views[1]},
                "evaluate@cr": {"train_ra@nuscenes-ra-cr"}, "evaluate@plain": {"train_ra@nuscenes-ra-plain"},
                "tables": {"evaluate@cr", "evaluate@plain"}}
    tracked = {"check_params": ["train_ra"], **{v: ["train_ra.beta", "prior"] for v in views},
               "train_ra@nuscenes-ra-plain": ["train_ra.epochs"], "train_ra@nuscenes-ra-cr": ["train_ra.epochs"],
               "evaluate@cr": [], "evaluate@plain": [], "tables": []}
    outs = {s: [f"out/{s}"] for s in upstream} | {"evaluate@cr": ["reports/m/cr.json", "reports/m/cr.tsv"]}
    times = {"out/train_ra@nuscenes-ra-cr": 180.0, "reports/m": 60.0, "out/tables": 12.0}
    row = rerun_cost.cost_row("train_ra.beta=2.0", params, (upstream, tracked, outs), times)
    # ra-plain's view does not hold beta, so its training and evaluation stay; (180 + 60 + 12) s; the ra-cr
    # view has no logged time (unmeasured), the inert check_params and ra-plain view are not counted as such
    assert row[:7] == ["train_ra.beta=2.0", 6, "check_params 1, evaluate 1, tables 1, train_ra 1, train_ra_params 2",
                       1, "4.2", "4.2", 1]
    # DVC's own time per rerun stage on top: 4.2 + 6 x 10 s
    assert rerun_cost.cost_row("train_ra.beta=2.0", params, (upstream, tracked, outs), times, 10.0)[5] == "5.2"
    assert rerun_cost.cost_row("train_ra.epochs=2", params, (upstream, tracked, outs), times)[3] == 2
    with pytest.raises(SystemExit, match="not a key"):
        rerun_cost.assign(params, "train_ra.betta=2")


def test_exp_elu_is_torchs_elu_in_value_and_gradient():
    """The benchmarked candidate computes the same function: values within fp32 rounding of exp(x) - 1, and the
    gradient ELU(inplace=True) backpropagates (1 for x > 0, exp(x) below), checked by hand at x = -1, 0, 2."""
    x = torch.linspace(-12, 6, 4001, dtype=torch.float64).to(torch.float32).requires_grad_()
    ref = torch.nn.functional.elu(x)
    y = bench_activation.exp_elu(x)
    assert torch.allclose(y, ref, rtol=0, atol=2e-7)
    (g,) = torch.autograd.grad(y.sum(), x)
    (g_ref,) = torch.autograd.grad(ref.sum(), x)
    assert torch.allclose(g, g_ref, rtol=0, atol=2e-7)
    x3 = torch.tensor([-1.0, 0.0, 2.0], requires_grad=True)
    y3 = bench_activation.exp_elu(x3)
    y3.backward(torch.ones(3))
    assert torch.allclose(y3, torch.tensor([torch.e ** -1 - 1, 0.0, 2.0]), atol=1e-7)
    assert torch.allclose(x3.grad, torch.tensor([torch.e ** -1, 1.0, 1.0]), atol=1e-7)
    patched = bench_activation.with_elu(True, lambda: torch.nn.ELU.forward is not bench_activation.TORCH_ELU)()
    assert patched and torch.nn.ELU.forward is bench_activation.TORCH_ELU  # swapped inside, restored after
