"""A verdict for every claim: hand-computable differences and intervals over seeds x images, the seed resampling,
the seeds-needed formula, the paper's side of each claim, and the unconverged flags (claims.md and Tables 1-4)."""

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from syn2real.evaluation.aggregate import condition_groups
from syn2real.report import claims, convergence
from syn2real.report.claims import seed_image_bootstrap, seeds_needed, verdict
from syn2real.report.significance import paired_bootstrap
from syn2real.report.specs import TABLES
from syn2real.report.tables import build_table
from syn2real.stages import tables as tables_stage

L_CV = next(c for c in claims.CLAIMS if c.text == "L_cv lowers the error of SA")  # sa-cv vs sa-ld, night / rain
T4 = next(s for s in TABLES if s.name == "table4")
CONDITIONS = ["night"] * 6 + ["rain"] * 6


def _tsv(root: Path, run: str, abs_rel, seed: int | None = None, conditions=CONDITIONS, median=None) -> None:
    """Per-image metrics of nuscenes-<run>-multi[-s<seed>] (RMSE = 10 x AbsRel; median-scaled AbsRel
    `median`, default AbsRel itself; "absent" leaves the column out, as evaluations before it had)."""
    abs_rel = np.asarray(abs_rel, dtype=float)
    frame = pd.DataFrame({"index": np.arange(abs_rel.size), "scene": [f"s{i // 2}" for i in range(abs_rel.size)],
                          "condition": conditions, "abs_rel": abs_rel, "rmse": 10 * abs_rel})
    if not isinstance(median, str):  # "absent"
        frame["abs_rel_median"] = abs_rel if median is None else np.asarray(median, dtype=float)
    path = root / "nuscenes" / f"nuscenes-{run}-multi{'' if seed is None else f'-s{seed}'}.tsv"
    path.parent.mkdir(parents=True, exist_ok=True)
    frame.to_csv(path, sep="\t", index=False)


def _train_json(models: Path, run: str, seed: int | None, body) -> None:
    path = convergence.train_json(models, "nuscenes", run, seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(body if isinstance(body, str) else json.dumps(body))


def _records(metrics: Path, seeds=(None,), models: Path | None = None) -> dict[tuple[str, str], dict]:
    recs = claims.claim_records(L_CV, metrics, condition_groups, list(seeds), 2000, models, train_seed=1)
    return {(r["condition"], r["metric"]): r for r in recs}


def test_identical_runs_differ_by_zero_and_stay_unresolved(tmp_path):
    x = np.linspace(0.1, 0.4, 12)
    _tsv(tmp_path, "sa-cv", x)
    _tsv(tmp_path, "sa-ld", x)
    rec = _records(tmp_path)[("night", "abs_rel")]
    assert (rec["our_diff"], rec["ci_low"], rec["ci_high"]) == (0.0, 0.0, 0.0)
    assert rec["verdict"] == "unresolved" and rec["seeds_needed"] == "n/a (one seed)"
    assert (rec["n_seeds"], rec["n_images"], rec["seeds"]) == (1, 6, "1")  # train.seed names the plain run


def test_uniformly_better_by_a_tenth_holds_with_a_point_interval(tmp_path):
    rng = np.random.default_rng(0)
    for seed in (None, 2, 3):
        base = rng.uniform(0.2, 0.5, 12)
        _tsv(tmp_path, "sa-ld", base, seed)
        _tsv(tmp_path, "sa-cv", base - 0.1, seed)
    recs = _records(tmp_path, seeds=(None, 2, 3))
    rec = recs[("rain", "abs_rel")]
    assert rec["our_diff"] == pytest.approx(0.1) and rec["ci_low"] == pytest.approx(0.1)
    assert rec["ci_high"] == pytest.approx(0.1) and rec["verdict"] == "holds" and rec["seeds_needed"] == ""
    assert (rec["n_seeds"], rec["seeds"]) == (3, "1, 2, 3")
    assert recs[("rain", "rmse")]["our_diff"] == pytest.approx(1.0)


def test_a_pure_scale_difference_decides_the_raw_claim_but_not_the_median_scaled_view(tmp_path):
    """Ours predicts the same structure at a better global scale: raw AbsRel lower by 0.1 on every image,
    median-scaled AbsRel identical, so the secondary view reads a zero difference."""
    rng = np.random.default_rng(1)
    for seed in (None, 2, 3):
        structure = rng.uniform(0.15, 0.3, 12)
        _tsv(tmp_path, "sa-ld", structure + 0.1, seed, median=structure)
        _tsv(tmp_path, "sa-cv", structure, seed, median=structure)
    recs = _records(tmp_path, seeds=(None, 2, 3))
    assert recs[("night", "abs_rel")]["verdict"] == "holds"
    assert recs[("night", "abs_rel")]["our_diff"] == pytest.approx(0.1)
    median = recs[("night", "abs_rel_median")]
    assert (median["our_diff"], median["ci_low"], median["ci_high"], median["verdict"]) == (0, 0, 0, "unresolved")
    assert median["paper_diff_pct"] is None  # the paper publishes no median-scaled numbers


def test_per_image_tables_without_the_median_column_leave_that_view_not_run(tmp_path):
    _tsv(tmp_path, "sa-ld", np.full(12, 0.3), median="absent")
    _tsv(tmp_path, "sa-cv", np.full(12, 0.2), median="absent")
    recs = _records(tmp_path)
    assert recs[("rain", "abs_rel")]["verdict"] == "holds"
    assert recs[("rain", "abs_rel_median")]["verdict"] == "not run"


def test_seeds_are_resampled_so_opposite_seeds_leave_the_claim_unresolved():
    rng = np.random.default_rng(1)
    noise = rng.normal(0, 0.005, (2, 40))
    diff = np.array([[0.05], [-0.05]]) + noise   # seed A: ours better, seed B: ours worse, each clearly
    _, low_a, _ = seed_image_bootstrap(diff[:1])
    _, _, high_b = seed_image_bootstrap(diff[1:])
    assert low_a > 0 and high_b < 0
    mean, low, high = seed_image_bootstrap(diff)
    # Resamples that draw seed A twice sit near +0.05, B twice near -0.05: the interval spans both.
    assert low < -0.04 and high > 0.04 and verdict(low, high) == "unresolved"
    assert mean == pytest.approx(diff.mean())


def test_one_seed_reproduces_the_image_bootstrap_of_significance_md():
    rng = np.random.default_rng(2)
    ours, base = rng.uniform(0.1, 0.4, 30), rng.uniform(0.1, 0.4, 30)
    assert seed_image_bootstrap((base - ours)[None, :], 1000) == paired_bootstrap(ours, base, 1000)


def test_seeds_needed_by_hand():
    pattern = np.array([0.02, -0.02, 0.02, -0.02])
    diff = np.stack([0.06 + pattern, 0.00 + pattern])    # per-seed means 0.06 and 0.00, d = 0.03
    s2_seed = np.var([0.06, 0.0], ddof=1)                 # 0.0018
    s2_img = np.var(pattern, ddof=1)                      # 0.0016 / 3, the same within each seed
    room = 0.03 ** 2 / claims.Z95 ** 2 - s2_img / 4       # 2.343e-4 - 1.333e-4 = 1.010e-4
    assert s2_seed / room == pytest.approx(17.83, abs=0.01)
    assert seeds_needed(diff) == "18"
    # image noise: 1.96² * var(2.5 * pattern) / 0.03² = 14.2, so 15 images would do at unlimited seeds
    assert seeds_needed(np.stack([0.06 + 2.5 * pattern, 2.5 * pattern])) == "never at 4 images (≥ 15 at many seeds)"
    assert seeds_needed(np.stack([pattern, -pattern])) == "never at 4 images"  # mean 0: no test set suffices
    assert seeds_needed(np.stack([0.031 + pattern / 20, 0.029 + pattern / 20])) == "3"  # at least one more
    assert seeds_needed(diff[:1]) == "n/a (one seed)"


def test_verdict_takes_the_side_of_the_claim():
    assert verdict(0.01, 0.02) == "holds" and verdict(-0.02, -0.01) == "fails"
    assert verdict(-0.02, -0.01, lower=False) == "holds" and verdict(0.01, 0.02, lower=False) == "fails"
    assert verdict(-0.01, 0.01) == verdict(-0.01, 0.01, lower=False) == "unresolved"
    assert verdict(0.0, 0.0) == "unresolved"


def test_claims_and_paper_differences():
    pairs = {(c.table, c.ours, c.baseline): c for c in claims.CLAIMS}
    assert ("table4", "SA+L_cv", "SA") in pairs and ("table4", "SA+L_cv", "SA+L_feat") not in pairs
    assert not pairs[("table4", "SA+L_feat", "SA")].lower  # the paper says L_feat makes it worse
    for c in claims.CLAIMS:
        claims.resolve(c)  # every label exists in specs.py
    spec, ours, base = claims.resolve(pairs[("table1", "Ours-Multi (ra-full)", "Manydepth + md4all (sa-ld)")])
    night = claims.paper_difference(spec, ours, base, "night", "abs_rel")
    assert night == pytest.approx(100 * (0.1865 - 0.1713) / 0.1865)  # +8.15 %
    spec, ours, base = claims.resolve(pairs[("table3", "Ours-Single (ra-full)", "Manydepth (day model)")])
    assert claims.paper_difference(spec, ours, base, "rain", "abs_rel") is None  # no day-model row in Table 3


def test_missing_runs_are_not_run_and_the_paper_side_is_reported(tmp_path):
    frame = claims.claims_frame(tmp_path, condition_groups, resamples=200)
    assert (frame["verdict"] == "not run").all() and len(frame) == len(claims.METRICS) * sum(
        len(claims.resolve(c)[0].conditions) for c in claims.CLAIMS)
    kl_rain = frame[(frame["claim"] == "L_KL lowers the error of SA+L_cv+RA+CR") & (frame["condition"] == "rain")
                    & (frame["metric"] == "abs_rel")].iloc[0]
    assert kl_rain["paper_agrees"] is not None and not kl_rain["paper_agrees"]  # the paper: 0.1256 -> 0.1266
    assert kl_rain["paper_diff_pct"] == pytest.approx(100 * (0.1256 - 0.1266) / 0.1256)


def test_seeds_evaluated_on_different_images_are_refused(tmp_path):
    _tsv(tmp_path, "sa-cv", np.full(12, 0.2))
    _tsv(tmp_path, "sa-ld", np.full(12, 0.3))
    _tsv(tmp_path, "sa-cv", np.full(12, 0.2), seed=2, conditions=["rain"] * 6 + ["night"] * 6)
    _tsv(tmp_path, "sa-ld", np.full(12, 0.3), seed=2, conditions=["rain"] * 6 + ["night"] * 6)
    with pytest.raises(ValueError, match="different night images"):
        _records(tmp_path, seeds=(None, 2))


def test_run_status_reads_train_json_and_says_unknown_otherwise(tmp_path):
    _train_json(tmp_path, "sa-cv", None, {"convergence": {"converged": True, "checks": []}})
    _train_json(tmp_path, "sa-cv", 2, {"convergence": {"converged": False}})
    _train_json(tmp_path, "sa-ld", None, {"steps": 10})                      # no key
    _train_json(tmp_path, "sa-ld", 2, {"convergence": {"converged": "no"}})  # not a boolean
    _train_json(tmp_path, "ra-cr", None, "{ truncated")
    status = lambda run, seed: convergence.run_status(tmp_path, "nuscenes", run, seed)  # noqa: E731
    assert (status("sa-cv", None), status("sa-cv", 2)) == ("converged", "unconverged")
    assert status("sa-ld", None) == status("sa-ld", 2) == status("ra-cr", None) == status("ra-full", 3) == "unknown"
    assert convergence.run_status(None, "nuscenes", "sa-cv", None) == "unknown"
    assert convergence.combine(["converged", "unknown", "unconverged"]) == "unconverged"
    assert convergence.combine(["converged", "unknown"]) == "unknown" and convergence.combine([]) == "unknown"


def test_unconverged_models_are_flagged_in_claims(tmp_path):
    metrics, models = tmp_path / "metrics", tmp_path / "models"
    for seed in (None, 2):
        _tsv(metrics, "sa-ld", np.full(12, 0.3), seed)
        _tsv(metrics, "sa-cv", np.full(12, 0.2), seed)
        _train_json(models, "sa-ld", seed, {"convergence": {"converged": True}})
    _train_json(models, "sa-cv", None, {"convergence": {"converged": True}})
    assert _records(metrics, (None, 2), models)[("night", "abs_rel")]["flag"] == "convergence unknown"
    _train_json(models, "sa-cv", 2, {"convergence": {"converged": False}})
    rec = _records(metrics, (None, 2), models)[("night", "abs_rel")]
    assert rec["flag"] == "UNCONVERGED: ours seed 2" and rec["ours_convergence"] == "unconverged"
    assert rec["baseline_convergence"] == "converged" and rec["verdict"] == "holds"
    _train_json(models, "sa-cv", 2, {"convergence": {"converged": True}})
    assert _records(metrics, (None, 2), models)[("night", "abs_rel")]["flag"] == ""


def test_a_model_trained_once_is_flagged_and_its_convergence_read_at_its_one_seed(tmp_path):
    """The day model against a replicated chain: its one training stands at every seed, so the interval has
    none of its training noise; the flag says so and the summary counts the rows."""
    metrics, models = tmp_path / "metrics", tmp_path / "models"
    _tsv(metrics, "sa-ld", np.full(12, 0.3))
    _train_json(models, "sa-ld", None, {"convergence": {"converged": True}})
    for seed in (None, 2):
        _tsv(metrics, "sa-cv", np.full(12, 0.2), seed)
        _train_json(models, "sa-cv", seed, {"convergence": {"converged": False}})
    rec = _records(metrics, (None, 2), models)[("night", "abs_rel")]
    assert rec["trained_once"] == "baseline" and rec["n_seeds"] == 2
    assert rec["flag"] == ("UNCONVERGED: ours seed 1, 2; baseline trained once: its training noise is not in "
                           "the interval")
    assert rec["baseline_convergence"] == "converged"  # read at its one seed, not "unknown" at seed 2
    frame = claims.claims_frame(metrics, condition_groups, [2], 2000, models, train_seed=1, claims=[L_CV])
    assert "2 AbsRel row(s) judge a model trained once" in claims.summary(frame)
    _tsv(metrics, "sa-ld", np.full(12, 0.3), 2)
    _train_json(models, "sa-ld", 2, {"convergence": {"converged": True}})
    rec = _records(metrics, (None, 2), models)[("night", "abs_rel")]
    assert rec["trained_once"] == "" and rec["flag"] == "UNCONVERGED: ours seed 1, 2"


def test_tables_mark_unconverged_rows_with_a_dagger(tmp_path):
    metrics, models = tmp_path / "metrics", tmp_path / "models"
    for run in ("sa-ld", "sa-cv"):
        path = metrics / "nuscenes" / f"nuscenes-{run}-multi.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        block = {"abs_rel": 0.2, "sq_rel": 1.0, "rmse": 5.0, "a1": 0.8}
        path.write_text(json.dumps({"night": block, "rain": block}))
    _train_json(models, "sa-ld", None, {"convergence": {"converged": True}})
    _train_json(models, "sa-cv", None, {"convergence": {"converged": False}})
    out = build_table(T4, metrics, models_dir=models)
    ours = out["md"].split("Published in the paper")[0]
    assert "| SA+L_cv † |" in ours and "| SA |" in ours and "† model did not converge" in ours
    assert "Convergence unknown" not in ours  # both runs have a verdict; rows not run have none
    assert r"SA+L\_cv $^\dagger$ &" in out["tex"] and r"\footnotesize $^\dagger$" in out["tex"]
    csv = pd.read_csv(pd.io.common.StringIO(out["csv"]))
    assert csv.loc[csv["method"] == "SA+L_cv", "convergence"].iloc[0] == "unconverged"
    plain = build_table(T4, metrics)["md"].split("Published in the paper")[0]
    assert "†" not in plain and "Convergence unknown (no train.json" in plain and "SA+L_cv." in plain


def test_stage_writes_claims_with_the_summary(tmp_path):
    metrics, models = tmp_path / "metrics", tmp_path / "models"
    _tsv(metrics, "sa-ld", np.full(12, 0.3))
    _tsv(metrics, "sa-cv", np.full(12, 0.2))
    _train_json(models, "sa-cv", None, {"convergence": {"converged": False}})
    params = str(Path(__file__).resolve().parents[1] / "params.yaml")
    rc = tables_stage.main(["--metrics", str(metrics), "--models", str(models), "--out", str(tmp_path / "tables"),
                            "--params", params])
    assert rc == 0
    md = (tmp_path / "tables" / "claims.md").read_text()
    n = sum(len(claims.resolve(c)[0].conditions) for c in claims.CLAIMS)
    assert f"On AbsRel, the primary metric, {n} rows: 2 holds, 0 fails, 0 unresolved, {n - 2} not run" in md
    assert "2 of the AbsRel rows involve a model that did not converge" in md
    assert "| SA+L_cv+RA+CR | rain | -0.8 % (against the claim) | - | - | 0 | 0 / 0 | **not run** | - | - |" in md
    assert ("| table4 | L_cv lowers the error of SA | SA+L_cv | SA | night | +3.0 % | +0.1000 (+33.3 %) | "
            "[+0.1000, +0.1000] | 1 (1) | 6 | **holds** | - | UNCONVERGED: ours seed 1 |")  # train.seed 1 in md
    csv = pd.read_csv(tmp_path / "tables" / "claims.csv")
    assert set(csv["metric"]) == {"abs_rel", "rmse", "abs_rel_median"} and len(csv) == 3 * n
    assert f"on median-scaled AbsRel (secondary, scale removed), {n} rows: 2 holds" in md
    assert math.isclose(csv.loc[(csv["verdict"] == "holds") & (csv["metric"] == "rmse"), "our_diff"].iloc[0], 1.0)


def test_a_shared_model_pairs_with_every_seed_of_the_replicated_run():
    """The day model is not replicated (the chains share it): it stands for itself at every seed of the run
    it is compared with, so that run's seed-to-seed spread enters the interval."""
    import pandas as pd

    from syn2real.report.claims import difference_matrix

    def table(values):
        return pd.DataFrame({"index": range(len(values)), "condition": "night", "abs_rel": values})

    day = {None: table([0.5, 0.5])}
    ours = {None: table([0.4, 0.4]), 2: table([0.3, 0.3]), 3: table([0.6, 0.6])}
    seeds, diff, base, scenes = difference_matrix(ours, day, "night", "abs_rel", lambda c: (c,), "t")
    assert scenes is None  # the image unit (the function's default) has no clusters
    assert seeds == [None, 2, 3]
    assert np.allclose(diff, [[0.1, 0.1], [0.2, 0.2], [-0.1, -0.1]]) and np.allclose(base, 0.5)
    seeds, diff, *_ = difference_matrix(day, ours, "night", "abs_rel", lambda c: (c,), "t")
    assert seeds == [None, 2, 3] and np.allclose(diff[:, 0], [-0.1, -0.2, 0.1])


def test_seeds_needed_counts_scenes_with_the_scene_unit():
    """Per-scene means enter the image term: 4 scenes of 10 images whose differences vary between scenes
    only. Over 40 images the term is small enough for a few seeds to resolve the mean 0.022; over the 4
    scenes it is not (var of the scene means / 4 > 0.022**2 / 1.96**2), whatever the seeds."""
    per_scene = np.array([0.05, -0.01, 0.04, 0.0])
    diff = np.stack([np.repeat(per_scene, 10) + 0.002 * k for k in range(3)])  # 3 seeds
    scenes = np.repeat(["a", "b", "c", "d"], 10)
    # 1.96² * var(scene means) / 0.022² = 3.8415 * 8.667e-4 / 4.84e-4 = 6.9
    assert seeds_needed(diff, clusters=scenes) == "never at 4 scenes (≥ 7 at many seeds)"
    assert seeds_needed(diff).isdigit()
