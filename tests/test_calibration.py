"""The calibration table (issue 16): targets of params `calibration` against hand-made metrics JSONs."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from pathlib import Path

import pytest
import yaml

from syn2real.config import EvalSpec, ParamsError, load_params
from syn2real.errors import DataError, UserError
from syn2real.report import calibration as cal
from syn2real.report.published import published_value
from syn2real.stages import calibration as stage

ROOT = Path(__file__).resolve().parents[1]
PARAMS = str(ROOT / "params.yaml")


@pytest.fixture(scope="module")
def params():
    return load_params(PARAMS)


def write_metrics(metrics: Path, path: str, per_condition: dict[str, dict[str, float]]) -> None:
    """An evaluate-stage JSON: per condition abs_rel, rmse, ... and the image count."""
    body = {c: {"abs_rel": 0.1, "rmse": 5.0, "sq_rel": 1.0, "rmse_log": 0.2, "a1": 0.8, "a2": 0.9, "a3": 0.95,
                "count": 40, **v} for c, v in per_condition.items()}
    (metrics / path).parent.mkdir(parents=True, exist_ok=True)
    (metrics / path).write_text(json.dumps(body))


def write_gap(metrics: Path, dataset: str, night_pct: float | None, count: int) -> None:
    gap = {"frames": "single", "day": {"abs_rel": 0.2, "abs_rel_median": 0.2, "count": count},
           "night": {"abs_rel_synthetic": 0.2, "abs_rel_real": 0.2 * (1 + (night_pct or 0) / 100),
                     "gap_pct": night_pct, "count": count, "abs_rel_diff_se": 0.01}}
    (metrics / dataset).mkdir(parents=True, exist_ok=True)
    (metrics / dataset / "gap.json").write_text(json.dumps(gap))


def world_like_paper(metrics: Path, night=2.0, rain=1.1, night_rmse=1.84, rain_rmse=1.15, robotcar=3.5,
                     gap=55.0, gap_frames=120) -> None:
    write_metrics(metrics, "nuscenes/nuscenes-day-multi.json", {
        "day": {"abs_rel": 0.1, "rmse": 5.0, "count": 88},
        "night": {"abs_rel": 0.1 * night, "rmse": 5.0 * night_rmse, "count": 22},
        "rain": {"abs_rel": 0.1 * rain, "rmse": 5.0 * rain_rmse, "count": 22}})
    write_metrics(metrics, "robotcar/robotcar-day-single.json", {
        "day": {"abs_rel": 0.12}, "night": {"abs_rel": 0.12 * robotcar}})
    write_gap(metrics, "nuscenes", gap, gap_frames)


def verdicts(rows) -> dict[str, str]:
    return {r.target: r.verdict for r in rows}


def test_every_target_met(tmp_path, params):
    world_like_paper(tmp_path)
    rows = cal.calibration_rows(params, tmp_path)
    assert verdicts(rows) == {"nuscenes-night-abs_rel": "yes", "nuscenes-rain-abs_rel": "yes",
                              "nuscenes-night-rmse": "yes", "nuscenes-rain-rmse": "yes",
                              "robotcar-night-abs_rel": "yes", "nuscenes-night": "yes"}
    night = rows[0]
    assert night.measured == pytest.approx(2.0) and night.bound == "2.0 ± 0.3"
    assert night.split == f"{params['dag'].evals['nuscenes-nuscenes-day-multi'].split}, multi-frame"
    assert night.images == "night 22, day 88"
    assert rows[-1].images == "night 120" and rows[-1].measured == 55.0


def test_targets_missed(tmp_path, params):
    world_like_paper(tmp_path, night=2.4, rain=1.35, robotcar=2.9, gap=35.0)
    got = verdicts(cal.calibration_rows(params, tmp_path))
    assert got["nuscenes-night-abs_rel"] == "no" and got["nuscenes-rain-abs_rel"] == "no"
    assert got["robotcar-night-abs_rel"] == "no" and got["nuscenes-night"] == "no"
    assert got["nuscenes-night-rmse"] == "yes"  # the other targets are judged on their own


def test_edges_of_the_bounds(tmp_path, params):
    # 2.3 sits on the edge of 2.0 ± 0.3 (0.23 / 0.1 is 2.3000000000000003 in floating point): met
    world_like_paper(tmp_path, night=2.3, robotcar=3.0, gap=40.0, gap_frames=99)
    rows = {r.target: r for r in cal.calibration_rows(params, tmp_path)}
    assert rows["nuscenes-night-abs_rel"].verdict == "yes" and rows["robotcar-night-abs_rel"].verdict == "yes"
    # a big enough gap on too few paired frames is not a met target, and the note says why
    assert rows["nuscenes-night"].verdict == "no" and "only 99 frames (< 100)" in rows["nuscenes-night"].note


def test_missing_inputs_are_not_measured(tmp_path, params):
    rows = cal.calibration_rows(params, tmp_path / "nothing")
    assert set(verdicts(rows).values()) == {"not measured"}
    assert all(r.measured is None for r in rows)
    assert "run the evaluate stage" in rows[0].note and "run the figures stage" in rows[-1].note
    text = cal.markdown(rows)
    assert f"**0 of {len(rows)} targets met**, 0 not met, {len(rows)} not measured." in text
    assert text.count("| not measured |") == len(rows)


def test_partly_missing_inputs(tmp_path, params):
    write_metrics(tmp_path, "nuscenes/nuscenes-day-multi.json", {"day": {}, "night": {"abs_rel": 0.2}})
    (tmp_path / "nuscenes").mkdir(exist_ok=True)
    (tmp_path / "nuscenes" / "gap.json").write_text(json.dumps({"available": False, "reason": "data.source is real"}))
    rows = {r.target: r for r in cal.calibration_rows(params, tmp_path)}
    assert rows["nuscenes-night-abs_rel"].verdict == "yes"
    assert rows["nuscenes-rain-abs_rel"].verdict == "not measured"
    assert rows["nuscenes-rain-abs_rel"].note == "no rain images"
    assert rows["robotcar-night-abs_rel"].verdict == "not measured"
    assert rows["nuscenes-night"].verdict == "not measured" and rows["nuscenes-night"].note == "data.source is real"


def test_evaluation_not_in_the_dag_is_not_measured(tmp_path, params):
    """A profile whose dag.evals lacks a target's evaluation (e.g. the tiny one has no RobotCar)."""
    world_like_paper(tmp_path)
    evals = {"nuscenes-nuscenes-day-multi": EvalSpec("nuscenes", "val", "nuscenes", "day", "multi", "")}
    rows = {r.target: r for r in cal.calibration_rows({**params, "dag": dataclasses.replace(params["dag"],
                                                                                            evals=evals)}, tmp_path)}
    assert rows["robotcar-night-abs_rel"].verdict == "not measured"
    assert "'robotcar-robotcar-day-single' is not in dag.evals" in rows["robotcar-night-abs_rel"].note
    assert rows["nuscenes-night-abs_rel"].verdict == "yes"


def test_corrupt_metrics_file_is_an_error(tmp_path, params):
    world_like_paper(tmp_path)
    (tmp_path / "robotcar" / "robotcar-day-single.json").write_text("{not json")
    with pytest.raises(DataError, match="robotcar-day-single.json"):
        cal.calibration_rows(params, tmp_path)


def test_stage_writes_markdown_and_csv(tmp_path, capsys):
    metrics = tmp_path / "metrics"
    world_like_paper(metrics, night=2.4)
    out = tmp_path / "calibration" / "calibration.md"
    assert stage.main(["--metrics", str(metrics), "--out", str(out), "--params", PARAMS]) == 0
    md, table = out.read_text(), list(csv.DictReader(io.StringIO(out.with_suffix(".csv").read_text())))
    assert "| target | quantity | paper | measured | bound | met | split | images | note |" in md
    assert "**5 of 6 targets met**, 1 not met, 0 not measured." in md
    assert [r["target"] for r in table][0] == "nuscenes-night-abs_rel" and len(table) == 6
    assert table[0]["met"] == "no" and float(table[0]["measured"]) == pytest.approx(2.4)
    assert table[0]["paper"] == "2.013" and table[-1]["unit"] == "%"
    assert "nuscenes-night-abs_rel: 2.40 vs 2.0 ± 0.3 -> no" in capsys.readouterr().out
    with pytest.raises(UserError, match="names the CSV"):
        stage.main(["--metrics", str(metrics), "--out", str(tmp_path / "c.csv"), "--params", PARAMS])


def test_tables_stage_writes_calibration_into_its_folder(tmp_path, monkeypatch):
    from syn2real.stages import tables as tables_stage

    monkeypatch.setattr(tables_stage, "write_tables", lambda *a, **k: [])  # only the calibration part here
    metrics, out = tmp_path / "metrics", tmp_path / "tables"
    world_like_paper(metrics)
    assert tables_stage.main(["--metrics", str(metrics), "--out", str(out), "--params", PARAMS]) == 0
    assert not (out / "calibration.md").exists()  # opt-in: the DAG passes --calibration
    assert tables_stage.main(["--metrics", str(metrics), "--out", str(out), "--params", PARAMS,
                              "--calibration"]) == 0
    assert "**6 of 6 targets met**" in (out / "calibration.md").read_text()
    assert (out / "calibration.csv").is_file()


def test_paper_values_are_the_published_manydepth_ratios(params):
    """Each ratio's `paper` is the Manydepth row of Table 1 (nuScenes, multi-frame) or 2 (RobotCar)."""
    table = {"nuscenes": "1", "robotcar": "2"}
    for name, t in params["calibration"].ratios.items():
        ev = params["dag"].evals[t.evaluation]
        adverse, day = (published_value(table[ev.test], "Manydepth [manydepth]", c, t.metric)
                        for c in (t.condition, "day"))
        assert t.paper == pytest.approx(adverse / day, abs=5e-4), name


@pytest.mark.parametrize("change, needle", [
    ({"at_least": 1.5}, "'calibration.ratios.nuscenes-night-abs_rel' needs either 'target' and 'tolerance'"),
    ({"tolerance": None}, "'calibration.ratios.nuscenes-night-abs_rel' needs either"),
    ({"metric": "delta"}, "'calibration.ratios.nuscenes-night-abs_rel.metric' = 'delta' is not allowed"),
    ({"tolerance": -0.1}, "'calibration.ratios.nuscenes-night-abs_rel.tolerance' = -0.1 is out of range"),
])
def test_bad_ratio_target_names_its_key(tmp_path, change, needle):
    raw = yaml.safe_load(Path(PARAMS).read_text())
    raw["calibration"]["ratios"]["nuscenes-night-abs_rel"].update(change)
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(raw))
    with pytest.raises(ParamsError, match=needle.replace("(", r"\(").replace(".", r"\.")):
        load_params(tmp_path / "p.yaml")
