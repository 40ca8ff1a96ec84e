"""The config's cross-key rules (issue 18), its JSON schema and `model.init` (issue 20): each bad params file is
named by one message before any stage runs; the committed schema is what the models render."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import jsonschema
import pytest
import yaml

from syn2real.cli import main
from syn2real.config import (SCHEMA_PATH, ParamsError, SplitFractions, deep_merge, load, params_schema, read_yaml,
                             validate_all)
from syn2real.io import json_text
from syn2real.stages.params_tool import parse_assignment

ROOT = Path(__file__).resolve().parents[1]
PROFILES = sorted((ROOT / "params").glob("*.yaml"))


@pytest.fixture(scope="module")
def raw() -> dict:
    return read_yaml(ROOT / "params.yaml")


def with_(raw: dict, *assignments: str) -> dict:
    """`raw` with `a.b=value` assignments and `@profile` files merged in, in order."""
    for text in assignments:
        override = read_yaml(ROOT / "params" / f"{text[1:]}.yaml") if text.startswith("@") else parse_assignment(text)
        raw = deep_merge(raw, override)
    return raw


def message(raw: dict) -> str:
    with pytest.raises(ParamsError) as err:
        validate_all(raw)
    return str(err.value)


RULES = [
    # non-empty lists where a stage iterates one
    (["pair.conditions=[]"], "params key 'pair.conditions' = [] must not be empty"),
    (["dag.train_datasets=[]"], "params key 'dag.train_datasets' = [] must not be empty"),
    (["dag.datasets=[]"], "params key 'dag.datasets' = [] must not be empty"),
    # sums
    (["split.fractions.nuscenes.train=0.4"], "'split.fractions.nuscenes' = {'train': 0.4, 'val': 0.27, "
                                             "'test': 0.43} is invalid: train + val + test = 1.1; the shares"),
    (["split.fractions.robotcar.test=0.4"], "train + val + test = 0.95; the shares of one dataset must sum to 1"),
    # finite positive learning rates
    (["train.lr=.inf"], "params key 'train.lr' = inf is not a finite number"),
    (["train.lr=.nan"], "params key 'train.lr' = nan is not a finite number"),
    (["train_day.lr=-1e-4"], "params key 'train_day.lr' = -0.0001 is out of range: it must be > 0."),
    (["train.lr=0"], "params key 'train.lr' = 0 is out of range: it must be > 0."),
    # condition names
    (["pair.conditions=[snow]"], "params key 'pair.conditions[0]' = 'snow' is not allowed; choose one of 'night' "
                                 "or 'rain'."),
    (["pair.conditions=[night, night]"], "params key 'pair.conditions' = ['night', 'night'] is invalid: it lists "
                                         "['night'] more than once"),
    (["pair.conditions=[night]"], "params key 'train_sa.mix' gives ['rain'] a share, but pair.conditions = "
                                  "['night'] makes no synthetic ['rain'] images"),
    (["train_sa.mix.fog=0.1"], "params key 'train_sa.mix' names 'fog', which is not allowed: choose one of 'day', "
                               "'night' or 'rain'."),
    # sizes the networks accept
    (["data.height=65"], "params key 'data.height' = 65 is not a size the networks accept: it must be a multiple "
                         "of 32 (ResNet downsamples 5 times), e.g. 64."),
    (["data.width=200"], "'data.width' = 200 is not a size the networks accept: it must be a multiple of 32"),
    (["data.height=32"], "params key 'data.height' = 32 is out of range: it must be >= 64."),
    # names both runners accept, and what they refer to
    (["dag.evals={nuscenes-day: {test: nuscenes, split: test, models: nuscenes, run: day, frames: mono, tag: \"\"}}"],
     "params key 'dag.evals.nuscenes-day' must be named 'nuscenes-nuscenes-day-mono' (<test>-<models>-<run>-"
     "<frames><tag>)"),
    (["dag.evals={Night Eval: {test: nuscenes, split: test, models: nuscenes, run: day, frames: mono, tag: \"\"}}"],
     "params key 'dag.evals' names 'Night Eval', which is not allowed: names must match ^[a-z0-9][a-z0-9_-]*$"),
    (["dag.evals={robotcar-nuscenes-sa-feat-single: {test: robotcar, split: test, models: nuscenes, run: sa-feat, "
      "frames: single, tag: \"\"}}", "dag.sa_runs={nuscenes-sa-cv: {dataset: nuscenes, variant: sa-cv, tag: \"\"}, robotcar-sa-cv: "
      "{dataset: robotcar, variant: sa-cv, tag: \"\"}}"],
     "params key 'dag.evals.robotcar-nuscenes-sa-feat-single.run' = 'sa-feat' is not a trained run on 'nuscenes'"),
    (["dag.evals={drivingstereo-robotcar-day-single: {test: drivingstereo, split: test, models: robotcar, "
      "run: day, frames: single, tag: \"\"}}", "dag.datasets=[nuscenes, robotcar]"],
     "'dag.evals.drivingstereo-robotcar-day-single.test' = 'drivingstereo' is not in dag.datasets"),
    (["dag.sa_runs={cv-on-nuscenes: {dataset: nuscenes, variant: sa-cv, tag: \"\"}, robotcar-sa-cv: {dataset: robotcar, "
      "variant: sa-cv, tag: \"\"}}"], "params key 'dag.sa_runs.cv-on-nuscenes' must be named 'nuscenes-sa-cv'"),
    (["@tiny", "train_ra.init_from=sa-ld"],
     "params key 'dag.sa_runs' lacks 'nuscenes-sa-ld': the prior, figures and RA stages of 'nuscenes' read"),
    (["dag.train_datasets=[nuscenes]"], "'dag.sa_runs.robotcar-sa-ld.dataset' = 'robotcar' is not in "
                                        "dag.train_datasets ['nuscenes'] (it has no day model)"),
    (["train_ra.variants.sa-cv={reweight: true, prior: kl}"], "variant name(s) ['sa-cv'] are used twice"),
    (["dag.datasets=[nuscenes, drivingstereo]"], "params key 'dag.train_datasets' = ['nuscenes', 'robotcar'] must "
                                                 "be a subset of dag.datasets"),
    # model.init and model.pretrained_path agree
    (["model.init=imagenet"], "params key 'model.init' = 'imagenet' needs model.pretrained_path, the ImageNet "
                              "file; it is torchvision's published ImageNet ResNet-18 weights resnet18-f37072fd.pth"),
    (["model.pretrained_path=imagenet.pth"], "params key 'model.pretrained_path' = 'imagenet.pth' would be "
                                             "ignored: model.init is 'random'"),
]


@pytest.mark.parametrize("assignments, needle", RULES, ids=[" ".join(a)[:40] for a, _ in RULES])
def test_cross_key_rule_names_the_key(raw, assignments, needle):
    assert needle in message(with_(raw, *assignments))


def test_the_shipped_defaults_and_profiles_pass_every_rule(raw):
    validate_all(raw)
    for profile in PROFILES:
        validate_all(deep_merge(raw, read_yaml(profile)))


def test_several_problems_are_named_together(raw):
    bad = with_(raw, "train.lr=.inf", "data.height=65")
    bad["train"]["lrr"] = bad["train"].pop("lr")
    text = message(bad)
    assert text.startswith("unknown params key 'train.lrr' (did you mean 'train.lr'?)")
    assert "params section 'train' lacks 'lr'" in text and "'data.height' = 65" in text


def test_params_check_prints_one_message_and_exit_1(tmp_path, raw, capsys):
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(with_(raw, "pair.conditions=[night, night]")))
    assert main(["params", "check", "--params", str(path)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("syn2real params: error: params key 'pair.conditions'") and "Traceback" not in err


def test_direct_construction_raises_the_same_error():
    with pytest.raises(ParamsError, match=r"'SplitFractions' = .* train \+ val \+ test = 1\.2"):
        SplitFractions(train=0.6, val=0.1, test=0.5)
    good = SplitFractions(train=0.5, val=0.0, test=0.5)
    with pytest.raises(ParamsError, match=r"'SplitFractions\.val' = -0\.5 is out of range: it must be >= 0"):
        dataclasses.replace(good, val=-0.5)


def test_typed_params_hand_out_their_sections(raw):
    params = load(ROOT / "params.yaml")
    assert params.train.lr == raw["train"]["lr"] and params["train_ra"] is params.train_ra
    assert set(params.sections()) == set(raw)


# ----------------------------------------------------------------------------------------------------------
# JSON schema


def test_committed_schema_is_what_the_models_render():
    committed = (ROOT / SCHEMA_PATH).read_text()
    assert committed == json_text(params_schema()), "run `syn2real params schema` and commit the file"


def test_schema_cli_writes_the_file(tmp_path):
    out = tmp_path / "schemas" / "params.schema.json"
    assert main(["params", "schema", "--out", str(out)]) == 0
    assert json.loads(out.read_text()) == params_schema()


def test_schema_accepts_every_shipped_profile_and_rejects_a_typo(raw):
    from snakemake.utils import validate  # the schema's reader

    validate(dict(raw), str(ROOT / SCHEMA_PATH))
    schema = params_schema()
    for profile in [None, *PROFILES]:
        jsonschema.validate(deep_merge(raw, read_yaml(profile)) if profile else raw, schema)
    typo = deep_merge(raw, {"train": {"lrr": 1e-4}})
    with pytest.raises(jsonschema.ValidationError, match="lrr"):
        jsonschema.validate(typo, schema)
    with pytest.raises(jsonschema.ValidationError, match="fp8"):
        jsonschema.validate(deep_merge(raw, {"train": {"precision": "fp8"}}), schema)


# ----------------------------------------------------------------------------------------------------------
# model.init


@pytest.mark.parametrize("profile", ["nuscenes", "robotcar"])
def test_paper_profiles_start_from_imagenet(raw, profile):
    model = validate_all(deep_merge(raw, read_yaml(ROOT / "params" / f"{profile}.yaml")))["model"]
    assert (model.init, Path(model.pretrained_path).name) == ("imagenet", "resnet18-f37072fd.pth")
    assert validate_all(raw)["model"].init == "random"  # the embedded default (nothing is ever downloaded)


def test_params_check_stops_a_paper_profile_without_the_imagenet_file(tmp_path, raw, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # pretrained_path is relative to the repository root
    Path("params.yaml").write_text(yaml.safe_dump(deep_merge(raw, read_yaml(ROOT / "params" / "nuscenes.yaml"))))
    assert main(["params", "check"]) == 1
    err = capsys.readouterr().err
    for text in ("model.init is 'imagenet' but model.pretrained_path 'data/external/imagenet/resnet18-f37072fd.pth' "
                 "does not exist", "https://download.pytorch.org/models/resnet18-f37072fd.pth",
                 "never downloaded", "model.init: random"):
        assert text in err
    Path("data/external/imagenet").mkdir(parents=True)
    Path("data/external/imagenet/resnet18-f37072fd.pth").write_bytes(b"stand-in")
    assert main(["params", "check"]) == 0
