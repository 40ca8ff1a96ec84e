"""Tables: bold/underline on the right cells, "not run" rows, seeds mean ± std, improvements by hand."""

import json
from pathlib import Path

import numpy as np
import pytest

from syn2real.report.published import load_published, published_value
from syn2real.report.specs import TABLES
from syn2real.report.tables import Stat, build_table, our_block, rank_marks, relative_improvement
from syn2real.stages import tables as tables_stage

PARAMS = str(Path(__file__).resolve().parents[1] / "params.yaml")
T4 = next(s for s in TABLES if s.name == "table4")


def _metrics(abs_rel, rmse, a1=0.8, conds=("night", "rain")):
    block = {c: {"abs_rel": abs_rel, "sq_rel": 10 * abs_rel, "rmse": rmse, "rmse_log": 0.2, "a1": a1, "a2": 0.9,
                 "a3": 0.95, "count": 3} for c in conds}
    return {**block, "all": block[conds[0]], "median_scaled": block}


def _write(root, name, obj):
    path = root / "nuscenes" / f"{name}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj))


def test_published_numbers_are_transcribed():
    frame = load_published()
    assert set(frame["table"]) == {"1", "2", "3", "4", "S1"}
    assert published_value("1", "Ours-Multi", "night", "abs_rel") == pytest.approx(0.1713)
    assert published_value("1", "DM-MDE [diffusionadverse]", "day", "sq_rel") is None  # "-" in the paper


def test_bold_best_underline_second_and_not_run(tmp_path):
    _write(tmp_path, "nuscenes-sa-ld-multi", _metrics(0.30, 9.0, a1=0.70))
    _write(tmp_path, "nuscenes-sa-cv-multi", _metrics(0.20, 8.0, a1=0.75))
    _write(tmp_path, "nuscenes-ra-full-multi", _metrics(0.10, 7.0, a1=0.80))
    out = build_table(T4, tmp_path)
    ours = out["md"].split("Published in the paper")[0]
    md = {line.split(" | ")[0].strip("| "): line for line in ours.splitlines() if line.startswith("| SA")}
    assert "**0.1000**" in md["SA+L_cv+RA+CR+L_KL"] and "**80.00**" in md["SA+L_cv+RA+CR+L_KL"]
    assert "<u>0.2000</u>" in md["SA+L_cv"] and "<u>8.000</u>" in md["SA+L_cv"]
    assert "**" not in md["SA"] and "<u>" not in md["SA"]
    assert "not run" in md["SA+L_feat"] and "not run" in md["SA+L_cv+RA+CR"]
    tex_ours = out["tex"].split("Published in the paper")[0]
    assert r"\textbf{0.1000}" in tex_ours and r"\underline{0.2000}" in tex_ours and "0.3000" in tex_ours
    assert "not run" in out["csv"]


def test_our_block_names_the_data_it_ran_on(tmp_path):
    _write(tmp_path, "nuscenes-sa-ld-multi", _metrics(0.30, 9.0, a1=0.70))
    embedded = build_table(T4, tmp_path)
    real = build_table(T4, tmp_path, source="real")
    assert "embedded procedural world" in embedded["md"] and "data.roots" not in embedded["md"]
    assert "real datasets of data.roots" in real["md"] and "embedded procedural world" not in real["md"]
    assert "real datasets of data.roots" in real["tex"]
    assert real["csv"] == embedded["csv"]  # the csv's block column says ours / published either way


def test_published_block_marks_its_own_best():
    spec = T4
    out = build_table(spec, Path("/nonexistent"))
    pub = out["md"].split("Published in the paper")[1]
    # night AbsRel: best 0.1713 (full), second 0.1743 (CR); published rows never hold "not run"
    assert "**0.1713**" in pub and "<u>0.1743</u>" in pub and "not run" not in pub.split("## Relative")[0]


def test_improvement_percentage_by_hand(tmp_path):
    _write(tmp_path, "nuscenes-sa-ld-multi", _metrics(0.20, 10.0, a1=0.50))
    _write(tmp_path, "nuscenes-ra-full-multi", _metrics(0.15, 9.0, a1=0.60))
    block = our_block(T4, tmp_path)
    rows = {r.label: r.values for r in block.rows}
    ours, base = rows["SA+L_cv+RA+CR+L_KL"], rows["SA"]
    assert relative_improvement(ours, base, ("night", "rain"), "abs_rel") == pytest.approx(25.0)
    assert relative_improvement(ours, base, ("night", "rain"), "rmse") == pytest.approx(10.0)
    assert relative_improvement(ours, base, ("night", "rain"), "delta1") == pytest.approx(20.0)
    # mixed conditions: mean of per-condition gains, not gain of the means: (50 % + 0 %) / 2
    a = {"night": {"abs_rel": Stat(0.1)}, "rain": {"abs_rel": Stat(0.3)}}
    b = {"night": {"abs_rel": Stat(0.2)}, "rain": {"abs_rel": Stat(0.3)}}
    assert relative_improvement(a, b, ("night", "rain"), "abs_rel") == pytest.approx(25.0)
    md = build_table(T4, tmp_path)["md"]
    assert "+25.0 %" in md


def test_published_claim_matches_paper_numbers():
    md = build_table(T4, Path("/nonexistent"))["md"]
    night = (0.1865 - 0.1713) / 0.1865
    rain = (0.1310 - 0.1266) / 0.1310
    expected = f"{100 * (night + rain) / 2:+.1f} %"
    line = next(x for x in md.splitlines() if "| published |" in x)
    assert line.split(" | ")[2] == expected


def test_seeds_mean_and_std(tmp_path):
    """train.seed's plain-named run plus its -s<seed> replicates; a row without replicates stays one seed."""
    _write(tmp_path, "nuscenes-sa-ld-multi", _metrics(0.10, 8.0))
    _write(tmp_path, "nuscenes-sa-ld-multi-s2", _metrics(0.20, 8.0))
    _write(tmp_path, "nuscenes-sa-cv-multi", _metrics(0.30, 8.0))
    block = our_block(T4, tmp_path, replicate_seeds=(2,))
    stat = next(r for r in block.rows if r.label == "SA").values["night"]["abs_rel"]
    assert stat.mean == pytest.approx(0.15) and stat.std == pytest.approx(np.std([0.1, 0.2], ddof=1))
    assert stat.n == 2
    single = next(r for r in block.rows if r.label == "SA+L_cv").values["night"]["abs_rel"]
    assert (single.mean, single.std, single.n) == (pytest.approx(0.30), None, 1)
    md = build_table(T4, tmp_path, replicate_seeds=(2,))["md"]
    assert "0.1500 ± 0.0707" in md and "sample std over up to 2 training seeds" in md
    assert "training seeds" not in build_table(T4, tmp_path)["md"]  # replicates not asked for: one seed


def test_rank_ties_share_best():
    from syn2real.report.tables import Block, Row

    v, worse = {"night": {"abs_rel": Stat(0.1)}}, {"night": {"abs_rel": Stat(0.2)}}
    block = Block("x", (Row("a", "1", "", v), Row("b", "1", "", v), Row("c", "1", "", worse)))
    marks = rank_marks(block, ("night",))
    assert marks[("a", "night", "abs_rel")] == marks[("b", "night", "abs_rel")] == "best"
    assert marks[("c", "night", "abs_rel")] == "second"


def test_reference_rows_take_no_rank_mark():
    from syn2real.report.tables import Block, Row

    best, mid, worst = ({"night": {"abs_rel": Stat(x)}} for x in (0.05, 0.1, 0.2))
    block = Block("x", (Row("Reference: constant", "1", "", best), Row("a", "1", "", mid), Row("b", "1", "", worst)))
    marks = rank_marks(block, ("night",))
    assert ("Reference: constant", "night", "abs_rel") not in marks
    assert marks[("a", "night", "abs_rel")] == "best" and marks[("b", "night", "abs_rel")] == "second"


def test_stage_writes_all_tables_and_figure(tmp_path):
    metrics = tmp_path / "metrics"
    rng = np.random.default_rng(0)
    for run in ("day", "sa-ld", "ra-full"):
        _write(metrics, f"nuscenes-{run}-multi", _metrics(0.2, 8.0, conds=("day", "night", "rain")))
        np.savez(metrics / "nuscenes" / f"nuscenes-{run}-multi.samples.npz", index=np.array([0, 5, 9]),
                 condition=np.array(["day", "night", "rain"]), image=rng.integers(0, 255, (3, 8, 24, 3), np.uint8),
                 gt=rng.uniform(0, 40, (3, 16, 48)), pred=rng.uniform(1, 40, (3, 8, 24)))
    rc = tables_stage.main(["--metrics", str(metrics), "--out", str(tmp_path / "tables"), "--params", PARAMS,
                            "--figures", str(tmp_path / "fig")])
    assert rc == 0
    names = sorted(p.name for p in (tmp_path / "tables").iterdir())
    assert names == sorted([f"table{t}.{e}" for t in ("1", "2", "3", "4", "S1") for e in ("md", "tex", "csv")]
                           + ["significance.csv", "significance.md", "depth_ranges.csv", "depth_ranges.md",
                              "claims.csv", "claims.md"])
    assert (tmp_path / "fig" / "qualitative.png").stat().st_size > 1000
    assert "not run" in (tmp_path / "tables" / "table2.md").read_text()


def test_colorize_depth_near_is_bright_and_invalid_black():
    from syn2real.report.figures import colorize_depth, dilate_sparse

    rgb = colorize_depth(np.array([[0.0, 2.0, 40.0]]), vmax=0.5)
    assert rgb[0, 0].tolist() == [0, 0, 0] and rgb[0, 1].sum() > rgb[0, 2].sum()
    sparse = np.zeros((3, 3))
    sparse[1, 1] = 5.0
    assert (dilate_sparse(sparse) == 5.0).all()


def test_depth_ranges_pool_pixels_over_images(tmp_path):
    import pandas as pd

    from syn2real.report.ranges import range_frame, render

    def per_image(rows):  # (condition, n_0_5, abs_rel_sum_0_5, log_ratio_sum_0_5); other ranges empty
        cols = {"index": range(len(rows)), "condition": [r[0] for r in rows]}
        for name in ("0_5", "5_10", "10_20", "20_40", "40_inf"):
            cols[f"n_{name}"] = [r[1] if name == "0_5" else 0 for r in rows]
            cols[f"abs_rel_sum_{name}"] = [r[2] if name == "0_5" else 0 for r in rows]
            cols[f"log_ratio_sum_{name}"] = [r[3] if name == "0_5" else 0 for r in rows]
        return pd.DataFrame(cols)

    (tmp_path / "nuscenes").mkdir()
    # night: 10 px with sum 1.0 and 30 px with sum 9.0 -> pooled 10/40 = 0.25 (the per-image mean would be 0.2)
    per_image([("night", 10, 1.0, 2.0), ("night", 30, 9.0, -6.0), ("day", 5, 0.5, 0.0)]).to_csv(
        tmp_path / "nuscenes" / "nuscenes-sa-cv-multi.tsv", sep="\t", index=False)
    frame = range_frame(tmp_path)
    night = frame[(frame.condition == "night") & (frame.range_m == "0-5")].iloc[0]
    assert night.run == "SA+L_cv" and night.pixels == 40
    assert night.abs_rel == pytest.approx(0.25) and night.log_bias == pytest.approx(-0.1)
    assert set(frame.run) == {"SA+L_cv"} and "rain" not in set(frame.condition)  # only what was run
    md = render(frame)["md"]
    assert "## night" in md and "| SA+L_cv | 0.250 / -0.100 | - | - | - | - |" in md
