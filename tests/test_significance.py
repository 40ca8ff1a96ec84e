"""Paired bootstrap over test images: hand-computable cases, a cross-check against the normal approximation,
pairing by image, and the tables stage writing the comparisons."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from syn2real.evaluation.aggregate import condition_groups
from syn2real.report.significance import (compare, comparisons, paired_bootstrap, render, resample_weights,
                                          scene_labels, significance_frame)
from syn2real.report.specs import TABLES
from syn2real.stages import tables as tables_stage

T4 = next(s for s in TABLES if s.name == "table4")
PARAMS = str(Path(__file__).resolve().parents[1] / "params.yaml")


def _per_image(root: Path, stem: str, abs_rel: np.ndarray, conditions: list[str], order=None) -> None:
    frame = pd.DataFrame({"index": np.arange(len(abs_rel)), "scene": [f"s{i // 2}" for i in range(len(abs_rel))],
                          "condition": conditions, "abs_rel": abs_rel, "rmse": 10 * abs_rel})
    if order is not None:
        frame = frame.iloc[order]
    path = root / "nuscenes" / f"{stem}.tsv"
    path.parent.mkdir(parents=True, exist_ok=True)
    frame.to_csv(path, sep="\t", index=False)


def test_identical_runs_differ_by_exactly_zero():
    x = np.linspace(0.1, 0.5, 20)
    assert paired_bootstrap(x, x) == (0.0, 0.0, 0.0)


def test_constant_offset_gives_a_point_interval_at_the_offset():
    x = np.linspace(0.1, 0.5, 20)
    mean, low, high = paired_bootstrap(x, x + 0.1)  # baseline worse by 0.1 on every image
    assert mean == pytest.approx(0.1) and low == pytest.approx(0.1) and high == pytest.approx(0.1)


def test_interval_matches_the_normal_approximation_for_many_images():
    rng = np.random.default_rng(1)
    ours = rng.uniform(0.1, 0.4, 400)
    base = ours + rng.normal(0.01, 0.05, 400)
    mean, low, high = paired_bootstrap(ours, base)
    d = base - ours
    half = 1.96 * d.std(ddof=1) / np.sqrt(d.size)
    assert mean == pytest.approx(d.mean())
    assert (high - low) / 2 == pytest.approx(half, rel=0.1)
    assert (low + high) / 2 == pytest.approx(d.mean(), abs=0.2 * half)


def test_bootstrap_is_deterministic_and_rejects_empty_input():
    rng = np.random.default_rng(2)
    a, b = rng.random(30), rng.random(30)
    assert paired_bootstrap(a, b) == paired_bootstrap(a, b)
    with pytest.raises(ValueError):
        paired_bootstrap(np.array([]), np.array([]))


def test_ablation_steps_and_claims_are_compared():
    pairs = {(spec.name, ours.label, base.label) for spec, ours, base in comparisons()}
    assert ("table4", "SA+L_cv", "SA+L_feat") in pairs and ("table4", "SA+L_cv+RA+CR+L_KL", "SA+L_cv+RA+CR") in pairs
    assert ("table4", "SA+L_cv+RA+CR+L_KL", "SA") in pairs  # the claim, listed once
    assert ("table1", "Ours-Multi (ra-full)", "Manydepth + md4all (sa-ld)") in pairs


def test_compare_pairs_images_by_index_and_names_the_winner(tmp_path):
    rng = np.random.default_rng(3)
    conditions = ["night"] * 20 + ["rain"] * 20
    base = rng.uniform(0.2, 0.4, 40)
    ours = base.copy()
    ours[:20] -= 0.05                      # better at night on every image
    ours[20:] += rng.normal(0, 0.02, 20)   # rain: noise only
    _per_image(tmp_path, "nuscenes-sa-ld-multi", base, conditions)
    _per_image(tmp_path, "nuscenes-ra-full-multi", ours, conditions, order=rng.permutation(40))  # rows shuffled
    rows = {s.run: s for s in T4.rows}
    records = {r["condition"]: r for r in compare(T4, rows["ra-full"], rows["sa-ld"], tmp_path, condition_groups)}
    assert records["night"]["abs_rel_diff"] == pytest.approx(0.05)
    assert records["night"]["abs_rel_verdict"] == "ours better"
    assert records["rain"]["abs_rel_verdict"] == "not distinguishable" and records["rain"]["images"] == 20
    assert records["night"]["rmse_diff"] == pytest.approx(0.5)


def test_compare_refuses_runs_evaluated_on_different_images(tmp_path):
    _per_image(tmp_path, "nuscenes-sa-ld-multi", np.full(5, 0.3), ["night"] * 5)
    _per_image(tmp_path, "nuscenes-sa-cv-multi", np.full(4, 0.3), ["night"] * 4)
    rows = {s.run: s for s in T4.rows}
    with pytest.raises(ValueError, match="different images"):
        compare(T4, rows["sa-cv"], rows["sa-ld"], tmp_path, condition_groups)


def test_missing_runs_are_skipped_and_the_stage_writes_both_files(tmp_path):
    assert significance_frame(tmp_path, condition_groups).empty
    assert "No pair of runs" in render(significance_frame(tmp_path, condition_groups))["md"]
    conditions = ["night", "rain"] * 5
    _per_image(tmp_path / "metrics", "nuscenes-sa-ld-multi", np.full(10, 0.3), conditions)
    _per_image(tmp_path / "metrics", "nuscenes-sa-feat-multi", np.full(10, 0.2), conditions)
    tables_stage.write_tables(tmp_path / "metrics", tmp_path / "tables", (), "procedural", 1000)
    md = (tmp_path / "tables" / "significance.md").read_text()
    assert "| table4 | SA+L_feat | SA | night | 5 | 5 | +0.1000 [+0.1000, +0.1000] ours better" in md
    csv = pd.read_csv(tmp_path / "tables" / "significance.csv")
    assert set(csv["condition"]) == {"night", "rain"} and (csv["abs_rel_verdict"] == "ours better").all()


def test_scene_weights_draw_whole_scenes_and_singleton_scenes_are_the_image_bootstrap():
    scenes = np.repeat(["a", "b", "c"], [2, 3, 5])
    w = resample_weights(np.random.default_rng(0), scenes, 10, 500)
    assert w.shape == (500, 10)
    for block in (slice(0, 2), slice(2, 5), slice(5, 10)):  # one count per scene, shared by its images
        assert (w[:, block] == w[:, block][:, :1]).all()
    assert (w[:, [0, 2, 5]].sum(1) == 3).all()  # three scenes drawn per resample
    plain = resample_weights(np.random.default_rng(0), None, 10, 500)
    assert (plain.sum(1) == 10).all()
    assert np.array_equal(plain, resample_weights(np.random.default_rng(0), np.arange(10), 10, 500))
    x = np.linspace(0.1, 0.5, 10)
    assert paired_bootstrap(x, x + 0.05, 400) == paired_bootstrap(x, x + 0.05, 400, clusters=np.arange(10))


def test_scene_bootstrap_matches_the_normal_approximation_over_scene_means():
    """20 scenes of 12 identical images: the images carry no more information than the scenes, so the
    interval's half-width is 1.96 sd(scene means) / sqrt(20), not / sqrt(240) as the image bootstrap says."""
    rng = np.random.default_rng(3)
    per_scene = rng.normal(0.02, 0.05, 20)
    diff = np.repeat(per_scene, 12)
    scenes = np.repeat(np.arange(20), 12)
    _, low, high = paired_bootstrap(np.zeros(240), diff, 10_000, clusters=scenes)
    half = 1.96 * per_scene.std(ddof=1) / np.sqrt(20)
    assert (high - low) / 2 == pytest.approx(half, rel=0.12)
    _, low_i, high_i = paired_bootstrap(np.zeros(240), diff, 10_000)
    assert (high - low) / (high_i - low_i) == pytest.approx(np.sqrt(12), rel=0.15)


def test_scene_labels_name_the_fix_when_the_scene_column_is_missing():
    joined = pd.DataFrame({"index": [0, 1], "scene_ours": ["a", "b"]})
    assert list(scene_labels(joined, "scene")) == ["a", "b"] and scene_labels(joined, "image") is None
    with pytest.raises(ValueError, match="bootstrap_unit: image"):
        scene_labels(joined.drop(columns="scene_ours"), "scene")
    with pytest.raises(ValueError, match="unknown bootstrap unit"):
        scene_labels(joined, "frame")
