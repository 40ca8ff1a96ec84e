"""params.yaml parsing: every section valid, and bad input named precisely."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from syn2real.config import SECTIONS, ParamsError, deep_merge, load_params, read_yaml, replicate_seeds, validate_all
from syn2real.stages import params_tool


@pytest.fixture()
def raw(repo_root):
    return read_yaml(repo_root / "params.yaml")


def test_every_section_parses_into_a_frozen_dataclass(raw):
    parsed = validate_all(raw)
    assert set(parsed) == set(SECTIONS)
    with pytest.raises(Exception):
        parsed["train"].lr = 1.0  # frozen


def test_every_section_key_in_params_yaml_has_a_comment(repo_root):
    """Each key directly under a section carries a comment on its line or on the line above."""
    lines = (repo_root / "params.yaml").read_text().splitlines()
    for number, line in enumerate(lines, 1):
        if line.startswith("  ") and not line.startswith("   ") and not line.strip().startswith("#"):
            above = lines[number - 2].strip()
            assert "#" in line or above.startswith("#"), f"params.yaml line {number} has no comment: {line!r}"


@pytest.mark.parametrize("section,key,value,needle", [
    ("train", "lr", -1.0, "'train.lr' = -1.0 is out of range"),
    ("train", "precision", "fp8", "'train.precision' = 'fp8' is not allowed"),
    ("train", "batch_size", "eight", "'train.batch_size' must be int"),
    ("train_ra", "beta", True, "'train_ra.beta' must be a number"),
    ("data", "flip_p", 1.5, "'data.flip_p' = 1.5 is out of range"),
])
def test_bad_values_name_the_key(raw, section, key, value, needle):
    bad = copy.deepcopy(raw)
    bad[section][key] = value
    with pytest.raises(ParamsError, match=needle.replace("(", r"\(").replace(")", r"\)").replace(".", r"\.")):
        validate_all(bad)


def test_mistyped_key_suggests_the_right_one(raw):
    bad = copy.deepcopy(raw)
    bad["train_ra"]["betta"] = bad["train_ra"].pop("beta")
    with pytest.raises(ParamsError) as err:
        validate_all(bad)
    assert "'train_ra.betta'" in str(err.value) and "did you mean 'train_ra.beta'" in str(err.value)


def test_missing_key_and_unknown_section(raw):
    bad = copy.deepcopy(raw)
    del bad["model"]["num_depth_bins"]
    with pytest.raises(ParamsError, match="num_depth_bins"):
        validate_all(bad)
    with pytest.raises(ParamsError, match="unknown params section"):
        validate_all({**raw, "trian": {}})


def test_run_tables_reference_defined_variants(raw):
    bad = copy.deepcopy(raw)
    bad["dag"]["sa_runs"]["nuscenes-sa-xx"] = {"dataset": "nuscenes", "variant": "sa-xx", "tag": ""}
    with pytest.raises(ParamsError, match="sa-xx"):
        validate_all(bad)


REPLICATE = {"dataset": "nuscenes", "variant": "sa-cv", "tag": "-s7"}


@pytest.mark.parametrize("table,name,entry,needle", [
    ("sa_runs", "nuscenes-sa-cv-s8", REPLICATE, "must be named 'nuscenes-sa-cv-s7'"),
    ("sa_runs", "nuscenes-sa-cv-s7", {**REPLICATE, "tag": "s7"}, r"tag' = 's7' is invalid: String should match pattern '\^\(-s"),
    ("sa_runs", "nuscenes-sa-cv-s1", {**REPLICATE, "tag": "-s1"}, "repeats train.seed = 1: the plain-named run"),
    ("ra_runs", "nuscenes-ra-full-s7", {**REPLICATE, "variant": "ra-full"},
     "starts from SA run 'nuscenes-sa-cv-s7'.*which dag.sa_runs lacks"),
    ("evals", "nuscenes-nuscenes-sa-cv-multi-s7",
     {"test": "nuscenes", "split": "test", "models": "nuscenes", "run": "sa-cv", "frames": "multi", "tag": "-s7"},
     r"run' = 'sa-cv' with tag '-s7' is not a trained run on 'nuscenes'; choose one of \[.*'sa-cv-s2'"),
    ("evals", "nuscenes-nuscenes-day-multi-s7",
     {"test": "nuscenes", "split": "test", "models": "nuscenes", "run": "day", "frames": "multi", "tag": "-s7"},
     r"run' = 'day' with tag '-s7' is not a trained run on 'nuscenes'; choose one of \[.*'day-s2'"),
    ("day_runs", "nuscenes-s8", {"dataset": "nuscenes", "tag": "-s7"}, "must be named 'nuscenes-s7' \\(<dataset><tag>"),
    ("day_runs", "nuscenes-s1", {"dataset": "nuscenes", "tag": "-s1"},
     "repeats train.seed = 1: the plain-named run"),
    ("day_runs", "drivingstereo-s7", {"dataset": "drivingstereo", "tag": "-s7"},
     "'dag.day_runs.drivingstereo-s7.dataset' = 'drivingstereo' is not in dag.train_datasets"),
    ("day_runs", "robotcar", None, r"'dag.day_runs' lacks the day model of \['robotcar'\]"),
])
def test_seed_replicate_entries_are_checked(raw, table, name, entry, needle):
    """A replicate entry's key repeats its tag, which is not train.seed's; RA and evaluation replicates
    need the run they read at the same seed (the day model's: an entry of dag.day_runs, which holds one plain
    day model per trained dataset)."""
    bad = copy.deepcopy(raw)
    if entry is None:
        del bad["dag"][table][name]
    else:
        bad["dag"][table][name] = entry
    with pytest.raises(ParamsError, match=needle):
        validate_all(bad)


def test_replicate_seeds_are_read_from_the_run_tables(raw):
    shipped = validate_all(raw)["dag"]
    assert replicate_seeds(shipped) == (2, 3, 4)
    assert {n for n, r in shipped.sa_runs.items() if r.tag} == {
        f"{ds}-{v}-s{s}" for s in (2, 3, 4) for ds, v in (("nuscenes", "sa-ld"), ("nuscenes", "sa-feat"),
                                                      ("nuscenes", "sa-cv"), ("robotcar", "sa-ld"), ("robotcar", "sa-cv"))}
    # the day models every chain is judged against carry the chains' seeds too (no claim rests on one training)
    assert {n for n, r in shipped.day_runs.items() if r.tag} == {f"{ds}-s{s}" for s in (2, 3, 4)
                                                                 for ds in ("nuscenes", "robotcar")}


def test_params_seeds_adds_and_drops_replicates_and_round_trips_byte_for_byte(tmp_path, repo_root, capsys):
    """`syn2real params seeds` writes exactly the requested replicates (RA runs with the SA run they start
    from), keeps comments, refuses a seed a plain run has, and setting the shipped seeds back restores the file."""
    path = tmp_path / "params.yaml"
    original = (repo_root / "params.yaml").read_text()
    path.write_text(original)
    assert params_tool.main(["seeds", "2", "5", "--params", str(path)]) == 0
    dag = validate_all(read_yaml(path))["dag"]
    assert replicate_seeds(dag) == (2, 5) and "nuscenes-ra-cr-s5" in dag.ra_runs
    assert dag.evals["nuscenes-nuscenes-ra-full-multi-s5"].tag == "-s5"
    assert "# Synthetic-adaptation trainings" in path.read_text()
    params_tool.main(["seeds", "--params", str(path)])
    assert replicate_seeds(validate_all(read_yaml(path))["dag"]) == ()
    params_tool.main(["seeds", "3", "--runs", "robotcar-ra-full", "--params", str(path)])
    dag = validate_all(read_yaml(path))["dag"]
    assert {n for n, r in (*dag.sa_runs.items(), *dag.ra_runs.items()) if r.tag} == {"robotcar-sa-cv-s3",
                                                                                      "robotcar-ra-full-s3"}
    before = path.read_text()
    with pytest.raises(ParamsError, match="repeats train.seed"):
        params_tool.main(["seeds", "1", "--params", str(path)])
    with pytest.raises(ParamsError, match="nor plain runs"):
        params_tool.main(["seeds", "2", "--runs", "nuscenes-ra-xx", "--params", str(path)])
    assert path.read_text() == before  # a refused request changes nothing
    shipped_runs = ["nuscenes-day", "robotcar-day", *(f"nuscenes-{v}" for v in ("sa-ld", "sa-feat", "ra-plain", "ra-cr", "ra-full", "ra-gan")),
                    "robotcar-sa-ld", "robotcar-ra-full"]
    params_tool.main(["seeds", "--params", str(path)])  # entries kept stay in place: from none, the shipped order
    params_tool.main(["seeds", "2", "3", "4", "--runs", *shipped_runs, "--params", str(path)])
    assert path.read_text() == original


def test_params_seeds_replicates_a_day_model_alone_on_a_profile(tmp_path, repo_root):
    """On the tiny profile a day-model replicate is one day_runs entry and its evaluations; the chains stay
    unreplicated."""
    path = tmp_path / "params.yaml"
    path.write_text((repo_root / "params.yaml").read_text())
    params_tool.main(["use", str(repo_root / "params" / "tiny.yaml"), "--params", str(path)])
    assert params_tool.main(["seeds", "5", "--runs", "nuscenes-day", "--params", str(path)]) == 0
    dag = validate_all(read_yaml(path))["dag"]
    assert {n: r.tag for n, r in dag.day_runs.items()} == {"nuscenes": "", "nuscenes-s5": "-s5"}
    assert sorted(n for n, e in dag.evals.items() if e.tag) == ["nuscenes-nuscenes-day-mono-s5",
                                                               "nuscenes-nuscenes-day-multi-s5"]
    assert replicate_seeds(dag) == (5,) and not [n for n, r in (*dag.sa_runs.items(), *dag.ra_runs.items()) if r.tag]


def test_deep_merge_replaces_run_tables_but_merges_sections():
    base = {"dag": {"evals": {"a": 1, "b": 2}, "datasets": ["x"]}, "train": {"lr": 1, "seed": 2}}
    merged = deep_merge(base, {"dag": {"evals": {"c": 3}}, "train": {"lr": 5}})
    assert merged["dag"]["evals"] == {"c": 3}
    assert merged["train"] == {"lr": 5, "seed": 2}
    assert base["train"]["lr"] == 1


def test_params_use_keeps_comments_and_rejects_bad_profiles(tmp_path, repo_root):
    params = tmp_path / "params.yaml"
    params.write_text((repo_root / "params.yaml").read_text())
    before = params.read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"train": {"lr": 0}}))
    with pytest.raises(ParamsError, match="train.lr"):
        params_tool.main(["use", str(bad), "--params", str(params)])
    assert params.read_text() == before  # a bad profile changes nothing
    assert params_tool.main(["use", str(repo_root / "params/tiny.yaml"), "--set", "train_ra.beta=2",
                             "--params", str(params)]) == 0
    merged = load_params(params)
    assert merged["train_ra"].beta == 2.0 and merged["data"].height == 64
    assert "# C = exp(-beta" in params.read_text()


def test_params_use_round_trip_keeps_the_file_byte_for_byte(tmp_path, repo_root):
    """Setting a flow list and setting it back restores params.yaml exactly."""
    path = tmp_path / "params.yaml"
    original = (repo_root / "params.yaml").read_text()
    path.write_text(original)
    shipped = list(read_yaml(path)["world"]["physics"]["rain"]["droplets"])
    params_tool.main(["use", "--params", str(path), "--set", "world.physics.rain.droplets=[0, 0]"])
    assert validate_all(read_yaml(path))["world"].physics.rain.droplets == (0, 0)
    assert "      droplets: [0, 0]  " in path.read_text()
    params_tool.main(["use", "--params", str(path), "--set", f"world.physics.rain.droplets={shipped}"])
    assert path.read_text() == original


PROFILE_DIR = Path(__file__).resolve().parents[1] / "params"
PROFILES = sorted(p.stem for p in PROFILE_DIR.glob("*.yaml"))


def test_the_shipped_profiles_are_found():
    assert {"tiny", "nuscenes", "robotcar", "long_schedule"} <= set(PROFILES)


@pytest.mark.parametrize("profile", PROFILES)
def test_every_shipped_profile_merges_into_valid_params(profile, raw):
    """A profile that names a key params.yaml no longer has (or a bad value) fails here, not in a user's run."""
    override = read_yaml(PROFILE_DIR / f"{profile}.yaml")
    parsed = validate_all(deep_merge(raw, override))
    for section, values in override.items():
        if section == "dag" or not isinstance(values, dict):
            continue
        for key, value in values.items():
            if not isinstance(value, (dict, list)):
                assert getattr(parsed[section], key) == value, (profile, section, key)
