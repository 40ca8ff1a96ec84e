"""params.yaml parsing: every section valid, and bad input named precisely."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from syn2real.config import SECTIONS, ParamsError, deep_merge, load_params, read_yaml, validate_all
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
    bad["dag"]["sa_runs"]["nuscenes-sa-xx"] = {"dataset": "nuscenes", "variant": "sa-xx"}
    with pytest.raises(ParamsError, match="sa-xx"):
        validate_all(bad)


@pytest.mark.parametrize("override,needle", [
    ({"seeds": [1]}, "must not repeat train.seed"),
    ({"seeds": [2, 2]}, "must be distinct"),
    ({"datasets": ["drivingstereo"]}, "need an evaluation split in dag.baselines"),
    ({"sa_variants": ["sa-xx"]}, "'dag.replicates.sa_variants' names 'sa-xx'"),
    ({"sa_variants": ["sa-ld"], "runs": ["sa-ld"]}, "must include train_ra.init_from = 'sa-cv'"),
    ({"runs": ["ra-full", "ra-gan"]}, "'dag.replicates.runs' names 'ra-gan'"),
    ({"runs": ["day", "ra-full"]}, "'dag.replicates.runs' names 'day'.*the day model is shared"),
    ({"frames": ["both"]}, r"'dag.replicates.frames\[0\]' = 'both' is not allowed"),
])
def test_seed_replicates_are_checked(raw, override, needle):
    bad = copy.deepcopy(raw)
    bad["dag"]["replicates"].update(override)
    with pytest.raises(ParamsError, match=needle):
        validate_all(bad)


def test_seed_replicates_parse(raw):
    good = copy.deepcopy(raw)
    good["dag"]["replicates"]["seeds"] = [2, 3]
    assert raw["train"]["seed"] == 1 and validate_all(good)["dag"].replicates.seeds == (2, 3)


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
    """Setting a flow list and setting it back restores params.yaml exactly (an empty list once made ruamel
    fold the next mapping into one invalid line)."""
    path = tmp_path / "params.yaml"
    original = (repo_root / "params.yaml").read_text()
    path.write_text(original)
    shipped = list(read_yaml(path)["dag"]["replicates"]["seeds"])
    params_tool.main(["use", "--params", str(path), "--set", "dag.replicates.seeds=[]"])
    assert validate_all(read_yaml(path))["dag"].replicates.seeds == ()
    params_tool.main(["use", "--params", str(path), "--set", "dag.replicates.seeds=[5, 6]"])
    assert "    seeds: [5, 6]  " in path.read_text() and validate_all(read_yaml(path))["dag"].replicates.seeds == (5, 6)
    params_tool.main(["use", "--params", str(path), "--set", f"dag.replicates.seeds={shipped}"])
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
