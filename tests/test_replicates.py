"""syn2real.replicates: the replicate entries `syn2real params seeds` writes, on a hand-made dag section."""

from __future__ import annotations

import argparse

import pytest

from syn2real.replicates import replicated_runs, with_seeds


def entry(ds: str, variant: str, tag: str = "") -> dict:
    return {"dataset": ds, "variant": variant, "tag": tag}


def evaluation(run: str, frames: str, tag: str = "") -> dict:
    return {"test": "a", "split": "test", "models": "a", "run": run, "frames": frames, "tag": tag}


DAG = {
    "day_runs": {"a": {"dataset": "a", "tag": ""}},
    "sa_runs": {"a-sa-ld": entry("a", "sa-ld"), "a-sa-cv": entry("a", "sa-cv"), "a-sa-cv-s9": entry("a", "sa-cv", "-s9")},
    "ra_runs": {"a-ra-full": entry("a", "ra-full")},
    "evals": {"a-a-day-multi": evaluation("day", "multi"), "a-a-ra-full-single": evaluation("ra-full", "single"),
              "a-a-sa-cv-multi-s9": evaluation("sa-cv", "multi", "-s9")},
}


def test_an_ra_run_brings_the_sa_run_it_starts_from_and_its_evaluations():
    out = with_seeds(DAG, [3], ["a-ra-full"], init_from="sa-cv")
    assert list(out["sa_runs"]) == ["a-sa-ld", "a-sa-cv", "a-sa-cv-s3"]   # -s9 dropped: not asked for
    assert out["sa_runs"]["a-sa-cv-s3"] == entry("a", "sa-cv", "-s3")
    assert list(out["ra_runs"]) == ["a-ra-full", "a-ra-full-s3"]
    assert list(out["evals"]) == ["a-a-day-multi", "a-a-ra-full-single", "a-a-ra-full-single-s3"]  # never the day model
    assert out["evals"]["a-a-ra-full-single-s3"] == evaluation("ra-full", "single", "-s3")
    assert DAG["sa_runs"]["a-sa-cv-s9"]["tag"] == "-s9"  # the input is not modified


def test_two_seeds_follow_the_plain_entries_in_order_and_no_seeds_drop_every_replicate():
    out = with_seeds(DAG, [2, 5], ["a-sa-ld"], init_from="sa-cv")
    assert list(out["sa_runs"]) == ["a-sa-ld", "a-sa-cv", "a-sa-ld-s2", "a-sa-ld-s5"]
    assert out["ra_runs"] == DAG["ra_runs"]
    none = with_seeds(DAG, [], ["a-sa-cv"], init_from="sa-cv")
    assert [n for t in none.values() for n, e in t.items() if e["tag"]] == []


def test_the_runs_replicated_now_and_an_unknown_run():
    assert replicated_runs(DAG) == ["a-sa-cv"]
    with pytest.raises(ValueError, match=r"\['a-sa-cv-s9'\], which are neither day models.*choose from \['a-day'"):
        with_seeds(DAG, [3], ["a-sa-cv-s9"], init_from="sa-cv")


def test_a_day_model_replicate_is_a_day_runs_entry_with_its_evaluations_and_no_chain():
    out = with_seeds(DAG, [2, 5], ["a-day"], init_from="sa-cv")
    assert out["day_runs"] == {"a": {"dataset": "a", "tag": ""}, "a-s2": {"dataset": "a", "tag": "-s2"},
                               "a-s5": {"dataset": "a", "tag": "-s5"}}
    assert list(out["evals"]) == ["a-a-day-multi", "a-a-ra-full-single", "a-a-day-multi-s2", "a-a-day-multi-s5"]
    assert [n for t in ("sa_runs", "ra_runs") for n, e in out[t].items() if e["tag"]] == []  # chains: plain only
    assert replicated_runs({**DAG, **out}) == ["a-day"]
    assert with_seeds({**DAG, **out}, [], ["a-day"], init_from="sa-cv")["day_runs"] == DAG["day_runs"]


def test_the_training_commands_seed_tag_argument():
    from syn2real.train.setup import seed_of_tag

    assert seed_of_tag("") is None and seed_of_tag("-s12") == 12  # None: train.seed
    for bad in ("s2", "-s", "-s2x"):
        with pytest.raises(argparse.ArgumentTypeError, match="a seed tag is '' or '-s<seed>'"):
            seed_of_tag(bad)
