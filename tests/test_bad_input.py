"""Bad input through the real commands: each gives exit 1, a one-paragraph message naming the path or key
and the fix, and leaves no output that looks complete (the target is absent, or unchanged if it existed).

One tiny embedded world (the tiny profile's nuScenes-like preset) is generated per module and copied where a
test breaks it; commands run in-process through `syn2real.cli.main`.
"""

from __future__ import annotations

import dataclasses
import errno
import json
import os
import shutil
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
import yaml

from syn2real import io as sio
from syn2real.cli import main
from syn2real.config import deep_merge, load_params, read_yaml
from syn2real.errors import DataError
from syn2real.stages.params_tool import parse_assignment

REPO = Path(__file__).resolve().parents[1]


@dataclasses.dataclass(frozen=True)
class World:
    root: Path
    params: Path
    raw: Path
    index: Path
    weights: Path


def write_params(path: Path, *assignments: str, drop: str | None = None) -> Path:
    """params.yaml + params/tiny.yaml (+ `a.b=value` assignments; `drop` deletes one dotted key) -> `path`."""
    raw = deep_merge(read_yaml(REPO / "params.yaml"), read_yaml(REPO / "params" / "tiny.yaml"))
    for text in assignments:
        raw = deep_merge(raw, parse_assignment(text))
    if drop:
        *parents, last = drop.split(".")
        node = raw
        for key in parents:
            node = node[key]
        del node[last]
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def make_world(root: Path, *, weights: bool = True) -> World:
    """Generate + split the tiny nuScenes-like world under `root`; an untrained weights folder beside it."""
    params = write_params(root / "params.yaml")
    raw, index = root / "raw" / "nuscenes", root / "index" / "nuscenes"
    assert main(["generate", "--dataset", "nuscenes", "--out", str(raw), "--params", str(params)]) == 0
    assert main(["split", "--dataset", "nuscenes", "--raw", str(raw), "--out", str(index),
                 "--params", str(params)]) == 0
    folder = root / "weights"
    if weights:
        from syn2real.models import build_model
        from syn2real.models.checkpoint import save_weights_folder

        p = load_params(params)
        model = build_model(p["model"], p["data"].height, p["data"].width, with_mono=True)
        save_weights_folder(model, folder, p["data"].height, p["data"].width)
    return World(root, params, raw, index, folder)


@pytest.fixture(scope="module")
def world(module_tmp) -> World:
    return make_world(module_tmp.mktemp("world"))


def error_of(argv: list[str], capsys) -> str:
    """Run a command that must fail; return its one-paragraph message (exit code 1, no traceback)."""
    capsys.readouterr()
    assert main(argv) == 1
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.startswith(f"syn2real {argv[0]}: error: ")]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def assert_nothing_left(target: Path) -> None:
    """The target does not exist and no temp sibling survived the failure."""
    assert not target.exists()
    leftovers = list(target.parent.glob(f".tmp-{target.name}-*")) if target.parent.is_dir() else []
    assert leftovers == []


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def broken_copy(world: World, dest: Path) -> tuple[Path, Path, pd.DataFrame]:
    """A copy of the raw folder and of the index (its meta.json root pointing at the copy); the val rows."""
    raw, index = dest / "raw", dest / "index"
    shutil.copytree(world.raw, raw)
    shutil.copytree(world.index, index)
    meta = json.loads((index / "meta.json").read_text())
    (index / "meta.json").write_text(json.dumps({**meta, "root": str(raw)}))
    return raw, index, pd.read_csv(index / "val.csv", dtype=str, keep_default_na=False)


def evaluate_argv(world: World, index: Path, out: Path, split: str = "val", weights: Path | None = None,
                  frames: str = "single") -> list[str]:
    return ["evaluate", "--test", "nuscenes", "--split", split, "--weights", str(weights or world.weights),
            "--frames", frames, "--out", str(out), "--index", str(index), "--params", str(world.params)]


def assert_no_metrics(out: Path) -> None:
    for path in (out, out.with_suffix(".tsv"), out.with_suffix(".samples.npz")):
        assert_nothing_left(path)


# ---------------------------------------------------------------------------------------------------------
# images: missing, corrupt, unexpected size


def test_split_names_a_missing_image(world, tmp_path, capsys):
    raw, _, _ = broken_copy(world, tmp_path)
    victim = raw / pd.read_csv(raw / "frames.csv")["image"].iloc[3]
    victim.unlink()
    out = tmp_path / "out"
    msg = error_of(["split", "--dataset", "nuscenes", "--raw", str(raw), "--out", str(out),
                    "--params", str(world.params)], capsys)
    assert f"'{victim}'" in msg and "does not exist" in msg and "syn2real generate" in msg
    assert_nothing_left(out)


def test_split_names_a_corrupt_frames_table(world, tmp_path, capsys):
    raw, _, _ = broken_copy(world, tmp_path)
    (raw / "frames.csv").write_bytes(b"\x89PNG\r\n\x1a\n garbage \x00\xff")
    out = tmp_path / "out"
    msg = error_of(["split", "--dataset", "nuscenes", "--raw", str(raw), "--out", str(out),
                    "--params", str(world.params)], capsys)
    assert f"'{raw / 'frames.csv'}'" in msg and "syn2real generate" in msg
    assert_nothing_left(out)


def damage_image(victim, damage: str):
    """Break one image file the way a user's disk might: missing, corrupt, truncated or wrong-sized."""
    if damage == "missing":
        victim.unlink()
    elif damage == "corrupt":
        victim.write_bytes(b"this is not a png")
    elif damage == "truncated":
        victim.write_bytes(victim.read_bytes()[:60])
    else:
        cv2.imwrite(str(victim), np.zeros((10, 20, 3), np.uint8))
    return victim


@pytest.mark.parametrize("damage", ["missing", "corrupt", "truncated", "wrong_size"])
def test_dataset_names_a_bad_image(world, tmp_path, damage):
    from syn2real.data.dataset import DepthDataset
    from syn2real.data.frames import load_index

    raw, index, val = broken_copy(world, tmp_path)
    victim = damage_image(raw / val["image"].iloc[0], damage)
    rows, root = load_index(index, "val")
    data = DepthDataset(rows, root, height=64, width=96, num_scales=1, frame_ids=(0,), train=False)
    data[1]  # an intact row still loads
    expected = "is 20x10 but its index row says 128x64" if damage == "wrong_size" else "missing or corrupt"
    with pytest.raises(DataError, match=expected) as err:
        data[0]
    assert str(victim) in str(err.value) and "dvc repro" in str(err.value)


@pytest.mark.parametrize("damage", ["missing", "corrupt", "wrong_size"])
def test_evaluate_names_a_bad_image_and_writes_no_metrics(world, tmp_path, capsys, damage):
    raw, index, val = broken_copy(world, tmp_path)
    victim = damage_image(raw / val["image"].iloc[2], damage)
    out = tmp_path / "metrics" / "m.json"
    msg = error_of(evaluate_argv(world, index, out), capsys)
    assert f"'{victim}'" in msg and "dvc repro" in msg
    assert_no_metrics(out)


# ---------------------------------------------------------------------------------------------------------
# empty splits, dataset roots


def test_evaluate_on_an_empty_split(world, tmp_path, capsys):
    out = tmp_path / "m.json"
    assert pd.read_csv(world.index / "test.csv").empty  # the tiny profile gives nuScenes no test scenes
    msg = error_of(evaluate_argv(world, world.index, out, split="test"), capsys)
    assert "split 'test'" in msg and str(world.index / "test.csv") in msg and "split.fractions" in msg
    assert_no_metrics(out)


@pytest.mark.parametrize("keep", ["no_day", "no_rows"])
def test_train_day_without_day_samples(world, tmp_path, capsys, keep):
    _, index, _ = broken_copy(world, tmp_path)
    train = pd.read_csv(index / "train.csv")
    train[train["condition"] != "day"].iloc[: 0 if keep == "no_rows" else None].to_csv(index / "train.csv",
                                                                                          index=False)
    out, state = tmp_path / "models" / "day", tmp_path / "state"
    msg = error_of(["train_day", "--dataset", "nuscenes", "--index", str(index), "--out", str(out),
                    "--params", str(world.params), "--state-dir", str(state), "--no-progress"], capsys)
    assert str(index) in msg
    assert ("no daytime samples" in msg) if keep == "no_day" else ("has no samples" in msg)
    assert "split.fractions" in msg
    assert_nothing_left(out)
    assert not state.exists()


def test_real_source_with_a_missing_root(world, tmp_path, capsys):
    missing = tmp_path / "external" / "nuscenes"
    params = write_params(tmp_path / "params.yaml", "data.source=real", f"data.roots.nuscenes={missing}")
    raw = tmp_path / "raw" / "nuscenes"
    msg = error_of(["generate", "--dataset", "nuscenes", "--out", str(raw), "--params", str(params)], capsys)
    assert f"'{missing}'" in msg and "'data.roots.nuscenes'" in msg
    assert_nothing_left(raw)
    # a generate output from before the root went away: split names the root and writes nothing
    raw.mkdir(parents=True)
    (raw / "SOURCE.json").write_text(json.dumps({"source": "real", "root": str(missing)}))
    out = tmp_path / "index"
    msg = error_of(["split", "--dataset", "nuscenes", "--raw", str(raw), "--out", str(out),
                    "--params", str(params)], capsys)
    assert f"'{missing}'" in msg and "'data.roots.nuscenes'" in msg and "dvc repro generate" in msg
    assert_nothing_left(out)


# ---------------------------------------------------------------------------------------------------------
# params


@pytest.mark.parametrize("assignment, drop, expected", [
    ("split.sed=0", None, ["'split.sed'", "did you mean 'split.seed'"]),
    ("split.seed=zero", None, ["'split.seed'", "must be int", "'zero'"]),
    ("data.flip_p=1.5", None, ["'data.flip_p'", "out of range", "<= 1"]),
    ("split.fractions.nuscenes.val=-0.5", None, ["'split.fractions.nuscenes.val'", ">= 0"]),
    ("model.cost_volume_mode=dots", None, ["'model.cost_volume_mode'", "'dot'", "'difference'"]),
    ("splt.seed=0", None, ["'splt'", "allowed"]),
    (None, "train.lr", ["'train'", "'lr'", "params.yaml"]),
])
def test_bad_params_key_through_the_cli(world, tmp_path, capsys, assignment, drop, expected):
    params = write_params(tmp_path / "params.yaml", *([assignment] if assignment else []), drop=drop)
    out = tmp_path / "index"
    msg = error_of(["split", "--dataset", "nuscenes", "--raw", str(world.raw), "--out", str(out),
                    "--params", str(params)], capsys)
    for text in expected:
        assert text in msg
    assert_nothing_left(out)


def test_missing_params_file(world, tmp_path, capsys):
    msg = error_of(["split", "--dataset", "nuscenes", "--raw", str(world.raw), "--out", str(tmp_path / "i"),
                    "--params", str(tmp_path / "nope.yaml")], capsys)
    assert str(tmp_path / "nope.yaml") in msg and "--params" in msg


# ---------------------------------------------------------------------------------------------------------
# weights folders


@pytest.fixture(scope="module")
def foreign(world, module_tmp) -> dict[str, Path]:
    """Weights folders that must not load: missing, incomplete, mixed architectures, not Manydepth."""
    import torch

    from syn2real.models.resnet import ResnetEncoder

    base = module_tmp.mktemp("foreign")
    folders = {name: base / name for name in ("missing", "incomplete", "mixed", "monodepth2", "no_mono",
                                              "contradicts", "bins")}
    for name in list(folders)[1:]:
        shutil.copytree(world.weights, folders[name])
    (folders["incomplete"] / "pose.pth").unlink()
    # a ResNet-50 depth decoder beside a ResNet-18 encoder: its first layer reads 2048 encoder channels
    depth = torch.load(folders["mixed"] / "depth.pth")
    depth["decoder.0.conv.conv.weight"] = torch.zeros(256, 2048, 3, 3)
    torch.save(depth, folders["mixed"] / "depth.pth")
    # a plain single-frame (monodepth2) encoder: no cost volume
    torch.save({**ResnetEncoder(18, 1).state_dict(), "height": 64, "width": 96},
               folders["monodepth2"] / "encoder.pth")
    for name in ("mono_encoder.pth", "mono_depth.pth"):
        (folders["no_mono"] / name).unlink()
    # train.json as `syn2real train_*` writes it (the run's model + data config), beside an encoder.pth of a
    # 64x128 model: the folder says 64x96 and holds 64x128 weights
    from syn2real.models import build_model
    from syn2real.models.checkpoint import save_weights_folder

    p = load_params(world.params)
    summary = {"steps": 1, "config": {"model": dataclasses.asdict(p["model"]), "data": dataclasses.asdict(p["data"])}}
    for name in ("contradicts", "bins"):
        (folders[name] / "train.json").write_text(json.dumps(summary))
    wide = base / "wide"
    save_weights_folder(build_model(p["model"], 64, 128, with_mono=True), wide, 64, 128)
    shutil.copy(wide / "encoder.pth", folders["contradicts"] / "encoder.pth")
    # model.json and train.json say 8 depth bins, the encoder's cost volume was built with 12
    bins = base / "bins12"
    save_weights_folder(build_model(dataclasses.replace(p["model"], num_depth_bins=12), 64, 96, with_mono=True),
                        bins, 64, 96)
    shutil.copy(bins / "encoder.pth", folders["bins"] / "encoder.pth")
    return folders


WEIGHT_MESSAGES = {
    "missing": ["does not exist", "train it first"],
    "incomplete": ["lacks pose.pth"],
    "mixed": ["depth.pth", "mis-shaped: decoder.0.conv.conv.weight (256, 2048, 3, 3) (model expects "
              "(256, 512, 3, 3))", "belong together"],
    "monodepth2": ["encoder.pth", "is not a Manydepth ResnetEncoderMatching checkpoint", "reduce_conv.0.weight"],
    "contradicts": ["contradicts itself", "data.width: encoder.pth has 128, train.json says 96",
                    "copy the whole folder from one training run, or retrain it"],
    "bins": ["contradicts itself", "model.num_depth_bins: encoder.pth has 12, model.json says 8",
             "model.num_depth_bins: encoder.pth has 12, train.json says 8"],
}


@pytest.mark.parametrize("kind", list(WEIGHT_MESSAGES))
def test_bad_weights_folder_evaluate_and_predict(world, foreign, tmp_path, capsys, kind):
    folder = foreign[kind]
    out = tmp_path / "m.json"
    msg = error_of(evaluate_argv(world, world.index, out, weights=folder), capsys)
    assert str(folder) in msg and all(text in msg for text in WEIGHT_MESSAGES[kind]), msg
    assert_no_metrics(out)
    image = world.raw / pd.read_csv(world.raw / "frames.csv")["image"].iloc[1]
    pred = tmp_path / "pred"
    msg = error_of(["predict", "--weights", str(folder), "--image", str(image), "--out-dir", str(pred),
                    "--params", str(world.params)], capsys)
    assert str(folder) in msg and all(text in msg for text in WEIGHT_MESSAGES[kind]), msg
    assert not pred.exists()


def test_consistent_weights_folder_with_train_json_loads(world, foreign, tmp_path):
    """The check does not reject a folder whose train.json agrees with its files."""
    from syn2real.models import load_weights_folder

    folder = tmp_path / "ok"
    shutil.copytree(world.weights, folder)
    shutil.copy(foreign["contradicts"] / "train.json", folder / "train.json")
    model = load_weights_folder(folder)
    assert (model.height, model.width) == (64, 96)


def test_mono_evaluation_of_a_folder_without_mono_network(world, foreign, tmp_path, capsys):
    out = tmp_path / "m.json"
    msg = error_of(evaluate_argv(world, world.index, out, weights=foreign["no_mono"], frames="mono"), capsys)
    assert "no mono network" in msg and "--frames single or multi" in msg
    assert_no_metrics(out)


@pytest.mark.parametrize("what", ["missing", "text", "folder"])
def test_unreadable_predict_input(world, tmp_path, capsys, what):
    image = {"missing": tmp_path / "nope.png", "text": tmp_path / "notes.png", "folder": tmp_path}[what]
    if what == "text":
        image.write_text("not an image")
    pred = tmp_path / "pred"
    msg = error_of(["predict", "--weights", str(world.weights), "--image", str(image), "--out-dir", str(pred),
                    "--params", str(world.params)], capsys)
    assert f"cannot read image '{image}'" in msg and "PNG/JPEG" in msg
    assert not pred.exists()


def test_predict_names_a_truncated_jpeg(world, tmp_path, capsys):
    image = tmp_path / "photo.jpg"
    cv2.imwrite(str(image), np.random.default_rng(0).integers(0, 255, (60, 90, 3), dtype=np.uint8))
    image.write_bytes(image.read_bytes()[: image.stat().st_size // 3])
    assert cv2.imread(str(image)) is not None  # OpenCV decodes it, only warning "Premature end of JPEG file"
    pred = tmp_path / "pred"
    msg = error_of(["predict", "--weights", str(world.weights), "--image", str(image), "--out-dir", str(pred),
                    "--params", str(world.params)], capsys)
    assert f"cannot read image '{image}': the JPEG file is truncated" in msg and "copy the complete file" in msg
    assert not pred.exists()


@pytest.mark.parametrize("hfov", ["0", "-60", "nan", "inf", "180", "200"])
def test_predict_rejects_an_impossible_field_of_view(world, tmp_path, capsys, hfov):
    image = world.raw / pd.read_csv(world.raw / "frames.csv")["image"].iloc[1]
    pred = tmp_path / "pred"
    msg = error_of(["predict", "--weights", str(world.weights), "--image", str(image), "--out-dir", str(pred),
                    "--hfov-deg", hfov, "--params", str(world.params)], capsys)
    assert f"--hfov-deg {float(hfov):g} is not a horizontal field of view" in msg
    assert "strictly between 0 and 180" in msg
    assert not pred.exists()


@pytest.mark.parametrize("device, expected", [
    ("cuda", ["--device cuda: this machine has no usable CUDA GPU", "use --device cpu"]),
    ("cuda:3", ["--device cuda:3: this machine has no usable CUDA GPU"]),
    ("gpu", ["--device gpu is not a torch device name", "use cpu, cuda or cuda:<index>"]),
])
def test_predict_on_a_device_the_machine_lacks(world, tmp_path, capsys, monkeypatch, device, expected):
    import torch

    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)  # a machine without a GPU, even on one
    image = world.raw / pd.read_csv(world.raw / "frames.csv")["image"].iloc[1]
    pred = tmp_path / "pred"
    msg = error_of(["predict", "--weights", str(world.weights), "--image", str(image), "--out-dir", str(pred),
                    "--device", device, "--params", str(world.params)], capsys)
    assert all(text in msg for text in expected), msg
    assert not pred.exists()


def test_truncated_image_in_the_embedded_world_names_its_generate_stage(world, tmp_path, capsys):
    raw, index, val = broken_copy(world, tmp_path)
    victim = raw / val["image"].iloc[2]
    victim.write_bytes(victim.read_bytes()[: victim.stat().st_size // 3])
    out = tmp_path / "metrics" / "m.json"
    msg = error_of(evaluate_argv(world, index, out), capsys)
    assert f"cannot read image '{victim}'" in msg and "`dvc repro -f generate@nuscenes`" in msg
    assert_no_metrics(out)


# ---------------------------------------------------------------------------------------------------------
# full disk, read-only output folder


def _full_disk(original, path_arg: int = 0):
    """Wrap a write method so that writing into an atomic temp fails with ENOSPC (reads keep working)."""
    def write(*args, **kwargs):
        path = str(args[path_arg])
        if ".tmp-" in path:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), path)
        return original(*args, **kwargs)
    return write


def test_full_disk_leaves_the_previous_index_unchanged(world, tmp_path, capsys, monkeypatch):
    out = tmp_path / "index"
    shutil.copytree(world.index, out)
    before = snapshot(out)
    monkeypatch.setattr(pd.DataFrame, "to_csv", _full_disk(pd.DataFrame.to_csv, path_arg=1))
    msg = error_of(["split", "--dataset", "nuscenes", "--raw", str(world.raw), "--out", str(out),
                    "--params", str(world.params)], capsys)
    assert f"no space left on the device while writing '{out}'" in msg and "free some disk space" in msg
    assert snapshot(out) == before
    assert list(tmp_path.glob(".tmp-*")) == []


def test_full_disk_writes_no_metrics(world, tmp_path, capsys, monkeypatch):
    out = tmp_path / "m.json"
    monkeypatch.setattr(Path, "write_text", _full_disk(Path.write_text))
    msg = error_of(evaluate_argv(world, world.index, out), capsys)
    assert "no space left on the device while writing" in msg and str(tmp_path) in msg
    assert_no_metrics(out)


OLD_SET = {".tsv": b"old tsv\n", ".samples.npz": b"old npz", ".json": b'{"old": true}\n'}


def _old_metrics(out: Path) -> dict[str, bytes]:
    out.parent.mkdir(parents=True, exist_ok=True)
    for suffix, data in OLD_SET.items():
        out.with_suffix(suffix).write_bytes(data)
    return snapshot(out.parent)


def test_full_disk_keeps_the_previous_metrics_set_whole(world, tmp_path, capsys, monkeypatch):
    """The .tsv and .samples.npz are written first; the disk fills on the .json: none of the three changes."""
    out = tmp_path / "metrics" / "m.json"
    before = _old_metrics(out)
    original = Path.write_text

    def write_text(self, *args, **kwargs):
        if ".tmp-" in str(self) and self.suffix == ".json":
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self))
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", write_text)
    msg = error_of(evaluate_argv(world, world.index, out), capsys)
    assert f"no space left on the device while writing '{out}'" in msg and "MB are free on its disk" in msg
    assert "'m.tsv', 'm.samples.npz', 'm.json' were not replaced: they keep the previous results" in msg
    assert snapshot(out.parent) == before  # no new .tsv beside the old .json, and no temp left


def test_failed_rename_puts_the_previous_metrics_set_back(world, tmp_path, capsys, monkeypatch):
    """The .tsv and .npz are already renamed into place when renaming the .json fails: both are put back."""
    out = tmp_path / "metrics" / "m.json"
    before = _old_metrics(out)
    real = os.replace

    def replace(src, dst):
        if Path(dst) == out and ".tmp-" in str(src) and not str(src).endswith(".previous"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(dst))
        return real(src, dst)

    monkeypatch.setattr(sio.os, "replace", replace)
    msg = error_of(evaluate_argv(world, world.index, out), capsys)
    assert f"no space left on the device while writing '{out}'" in msg and "were not replaced" in msg
    assert snapshot(out.parent) == before


def test_a_first_evaluation_on_a_full_disk_writes_none_of_the_set(world, tmp_path, capsys, monkeypatch):
    out = tmp_path / "metrics" / "m.json"
    monkeypatch.setattr(np, "savez_compressed", lambda fh, **arrays: (_ for _ in ()).throw(
        OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), fh.name)))
    msg = error_of(evaluate_argv(world, world.index, out), capsys)
    assert f"no space left on the device while writing '{out.with_suffix('.samples.npz')}'" in msg
    assert "None of 'm.tsv', 'm.samples.npz', 'm.json' was written, and no temp file was left behind" in msg
    assert_no_metrics(out)


@pytest.mark.parametrize("how", ["ENOSPC", "imwrite_false"])
def test_generate_on_a_full_disk_names_the_cause_and_the_fix(world, tmp_path, capsys, monkeypatch, how):
    import collections

    raw = tmp_path / "raw" / "nuscenes"
    if how == "ENOSPC":  # the write raises, as Python's own writes do
        def imwrite(path, *args, **kwargs):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
    else:  # OpenCV only returns False; the disk then has (almost) no free space left
        def imwrite(path, *args, **kwargs):
            return False
        usage = collections.namedtuple("usage", "total used free")
        monkeypatch.setattr(sio.shutil, "disk_usage", lambda path: usage(10 * 2**30, 10 * 2**30, 3 * 2**20))
    monkeypatch.setattr(cv2, "imwrite", imwrite)
    msg = error_of(["generate", "--dataset", "nuscenes", "--out", str(raw), "--params", str(world.params)], capsys)
    assert f"no space left on the device while writing '{raw}'" in msg
    assert f"{raw}/images/" in msg and ".tmp-" not in msg  # the file that failed, under its final name
    assert "MB are free on its disk" in msg and "free some disk space" in msg and "rerun" in msg
    if how == "imwrite_false":
        assert "only 3 MB are free" in msg
    assert_nothing_left(raw)


def test_read_only_output_folder_simulated(world, tmp_path, capsys, monkeypatch):
    out = tmp_path / "index"
    shutil.copytree(world.index, out)
    before = snapshot(out)

    def denied(src, dst):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(dst))

    monkeypatch.setattr(sio.os, "replace", denied)
    msg = error_of(["split", "--dataset", "nuscenes", "--raw", str(world.raw), "--out", str(out),
                    "--params", str(world.params)], capsys)
    assert f"cannot write '{out}'" in msg and "read-only" in msg and "fix its permissions" in msg
    assert snapshot(out) == before
    assert list(tmp_path.glob(".tmp-*")) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores folder permissions (CI runs as root)")
def test_read_only_output_folder_chmod(world, tmp_path, capsys):
    parent = tmp_path / "ro"
    parent.mkdir()
    parent.chmod(0o555)
    try:
        msg = error_of(["split", "--dataset", "nuscenes", "--raw", str(world.raw), "--out",
                        str(parent / "index"), "--params", str(world.params)], capsys)
    finally:
        parent.chmod(0o755)
    assert "read-only" in msg and str(parent / "index") in msg
    assert list(parent.iterdir()) == []


def test_pair_cannot_write_leaves_no_paired_folder(world, tmp_path, capsys, monkeypatch):
    out = tmp_path / "paired" / "nuscenes"
    monkeypatch.setattr(cv2, "imwrite", lambda *a, **k: False)  # what OpenCV reports on a full disk
    msg = error_of(["pair", "--dataset", "nuscenes", "--index", str(world.index), "--out", str(out),
                    "--params", str(world.params)], capsys)
    assert "cannot write" in msg and "free disk space" in msg and str(out.parent) in msg
    assert_nothing_left(out)


# Messages that are not one paragraph yet: they need the CLI to flatten them (see docs/troubleshooting.md).



def test_params_file_with_a_syntax_error_is_one_paragraph(world, tmp_path, capsys):
    params = tmp_path / "params.yaml"
    params.write_text((REPO / "params.yaml").read_text().replace("seed: 0", "seed: [0", 1))
    msg = error_of(["split", "--dataset", "nuscenes", "--raw", str(world.raw), "--out", str(tmp_path / "i"),
                    "--params", str(params)], capsys)
    assert str(params) in msg and "line" in msg



def test_bad_image_read_in_a_loader_worker_is_one_paragraph(world, tmp_path, capsys):
    raw, index, val = broken_copy(world, tmp_path)
    victim = raw / val["image"].iloc[2]
    victim.write_bytes(b"this is not a png")
    params = write_params(tmp_path / "params.yaml", "evaluate.num_workers=1")
    out = tmp_path / "m.json"
    argv = evaluate_argv(world, index, out)
    argv[argv.index("--params") + 1] = str(params)
    msg = error_of(argv, capsys)
    assert f"cannot read image '{victim}'" in msg
    assert_no_metrics(out)


def test_a_kl_variant_view_without_its_prior_table_names_the_prior_stage(tmp_path, capsys):
    """The view of a KL variant copies Dist_day: a missing table stops it with the fix and leaves no folder;
    a variant without the KL prior needs no table."""
    out = tmp_path / "checked" / "nuscenes-ra-full"
    code = main(["params", "view", "--variant", "ra-full", "--prior", str(tmp_path / "none.tsv"), "--out", str(out)])
    err = capsys.readouterr().err
    assert code != 0 and "KL prior" in err and "dvc repro prior" in err and not out.exists()
    plain = tmp_path / "checked" / "nuscenes-ra-plain"
    assert main(["params", "view", "--variant", "ra-plain", "--out", str(plain)]) == 0
    assert json.loads((plain / "params.json").read_text()) == {} and not (plain / "dist_day.tsv").exists()
