"""Benchmark helpers that decide what a reported ratio means."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import bench_train  # noqa: E402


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
