"""The GPU path (CUDA only, `@pytest.mark.gpu`, skipped elsewhere) and the benchmark suite's pure helpers (CPU).

GPU: one `fit` of the day objective under bf16 and under fp16 (GradScaler) autocast with channels-last
weights and inputs, through the training loop's own loader (pinned memory, non-blocking copies); the first
step's loss under autocast is cross-checked against fp32 on the same weights and batch; evaluation on CUDA
matches evaluation on the CPU. CPU: the `run_all.py --quick` plan, the table helpers, the threads/OpenMP
pick, one tiny real benchmark run, and the `train.compile` wiring.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import pytest
import torch

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH))

import bench_train  # noqa: E402
import common  # noqa: E402
import run_all  # noqa: E402

H, W, B = 64, 64, 2


class SyntheticItems(torch.utils.data.Dataset):
    """`n` unbatched copies of bench_train's synthetic batch (docs/contracts.md keys)."""

    def __init__(self, n: int) -> None:
        batch = bench_train.synthetic_batch(n, H, W)
        self.items = [{k: v[i] for k, v in batch.items()} for i in range(n)]

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, i: int) -> dict:
        return self.items[i]


def _objective(device: torch.device):
    from syn2real.config import load_params
    from syn2real.models import build_model
    from syn2real.train.objectives.day import DayObjective

    p = load_params(BENCH.parent / "params.yaml")
    torch.manual_seed(0)
    model = build_model(p["model"], H, W, with_mono=True).to(device)
    return p, DayObjective(model, p["train_day"], num_scales=4, min_depth=0.1, max_depth=80.0, height=H, width=W)


def _train_params(p: dict, precision: str):
    return dataclasses.replace(p["train"], precision=precision, channels_last=True, compile=False, batch_size=B,
                               devices=1, num_workers=0, log_every=1, checkpoint_every=100)


def _loss(obj, batch: dict, precision: str, device: torch.device) -> float:
    from syn2real.train.loop import DTYPES

    torch.manual_seed(1)  # same augmentation draws for every precision
    with torch.no_grad(), torch.autocast(device.type, dtype=DTYPES[precision], enabled=precision != "fp32"):
        return float(obj.step(batch)["loss"])


def day_fit_check(precision: str, device: torch.device, tmp_path: Path) -> None:
    """fit() the day objective for 2 steps with `precision` and channels-last on `device`; check the result."""
    from syn2real.train.loop import fit, prepare_modules, to_device

    p, obj = _objective(device)
    params = _train_params(p, precision)
    prepare_modules(obj, params)
    obj.on_epoch_start(0)
    obj.train_mode()
    batch = to_device(bench_train.synthetic_batch(B, H, W), device, True)
    ref, mixed = _loss(obj, batch, "fp32", device), _loss(obj, batch, precision, device)
    assert abs(mixed - ref) <= 0.05 * abs(ref), (precision, mixed, ref)
    before = [t.detach().clone() for t in obj.trainable_parameters()]
    result = fit(obj, SyntheticItems(2 * B), params, epochs=1, lr=1e-3, out_dir=tmp_path / "w",
                 state_dir=tmp_path / "s", progress=False)
    assert result.steps == 2 and all(torch.isfinite(torch.tensor(v)) for v in result.final.values())
    after = list(obj.trainable_parameters())
    assert all(torch.isfinite(t).all() for t in after)
    assert all(t.device.type == device.type for t in after)
    convs = [t for t in after if t.dim() == 4 and t.shape[-1] > 1]
    assert convs and all(t.is_contiguous(memory_format=torch.channels_last) for t in convs)
    changed = sum(not torch.equal(a.detach(), b) for a, b in zip(after, before))
    # fp16: GradScaler may skip a first overflowing step, but not both steps of every network
    assert changed > 0
    assert (tmp_path / "w" / "train.json").is_file()


def eval_device_check(device: torch.device) -> None:
    """Evaluation on `device` (bf16) gives the CPU fp32 metrics within bf16 rounding."""
    from syn2real.config import load_params
    from syn2real.evaluation.inference import EvalProtocol, run_evaluation
    from syn2real.models import build_model

    from bench_eval import make_batch

    torch.manual_seed(0)
    model = build_model(load_params(BENCH.parent / "params.yaml")["model"], H, W, with_mono=True).eval()
    batches = [make_batch(2, H, W)]
    protocol = EvalProtocol("md4all", 0.1, 80.0, 80.0)
    cpu_rows, _ = run_evaluation(model, batches, "single", protocol, device="cpu", precision="fp32")
    model = model.to(device).to(memory_format=torch.channels_last)
    dev_rows, _ = run_evaluation(model, batches, "single", protocol, device=device, precision="bf16")
    assert len(dev_rows) == len(cpu_rows) == 2
    for a, b in zip(cpu_rows, dev_rows):
        assert abs(a["abs_rel"] - b["abs_rel"]) <= 0.05 * abs(a["abs_rel"]) + 1e-3, (a, b)


@pytest.mark.gpu
@pytest.mark.parametrize("precision", ["bf16", "fp16"])
def test_day_training_step_on_cuda(precision, tmp_path):
    if precision == "bf16" and not torch.cuda.is_bf16_supported():
        pytest.skip("this GPU has no bf16")
    day_fit_check(precision, torch.device("cuda"), tmp_path)


@pytest.mark.gpu
def test_evaluate_on_cuda():
    eval_device_check(torch.device("cuda"))


# ---- CPU: benchmark helpers -------------------------------------------------------------------------------

def test_quick_plan_covers_every_benchmark_and_keeps_smoke_apart(monkeypatch, tmp_path):
    quick = run_all.plan(quick=True)
    assert [s.name for s in quick] == ["world", "loader", "train_threads", "models", "train", "profile", "eval", "dvc"]
    assert all((BENCH / s.script).is_file() for s in quick)
    assert [s.name for s in run_all.plan(True, only=["eval", "world"])] == ["world", "eval"]
    assert "dvc" not in [s.name for s in run_all.plan(False, skip=["dvc"])]
    with pytest.raises(SystemExit):
        run_all.plan(True, only=["nope"])
    full = {s.name: s for s in run_all.plan(False)}
    assert "320x576:2" in full["train_large"].args[1] and "320x576" not in full["train"].args[1]
    assert "day,sa,ra" in full["train"].args and "auto" in full["train"].args[3]  # every objective; bf16 only where native
    assert "train_threads" not in [s.name for s in run_all.plan(False, "cuda")]
    monkeypatch.setenv("SYN2REAL_BENCH_DIR", str(tmp_path))
    assert run_all.out_dir(True) == tmp_path / "quick" and run_all.out_dir(False) == tmp_path


def test_table_helpers_round_trip_and_env(monkeypatch):
    text = common.tsv_text(["a", "b"], [[1, 0.123456], ["x", 2.0]], ["note"])
    assert text.startswith("# machine: ") and text.rstrip().endswith("# note")
    assert common.read_tsv_text(text) == [{"a": "1", "b": "0.1235"}, {"a": "x", "b": "2"}]
    assert common.parse_size("320x576:2", 8) == (320, 576, 2) and common.parse_size("64x192", 8) == (64, 192, 8)
    with pytest.raises(SystemExit):
        common.parse_size("64by192", 8)
    monkeypatch.setenv("OMP_WAIT_POLICY", "ACTIVE")
    env = common.child_env({"OMP_WAIT_POLICY": None, "OMP_NUM_THREADS": "1"})
    assert "OMP_WAIT_POLICY" not in env and env["OMP_NUM_THREADS"] == "1"


def test_best_env_sums_over_precisions(tmp_path):
    # per row, (1, default) has the single fastest step, but (2, PASSIVE) has the lowest total
    rows = [["fp32", 1, "default", 1.0], ["bf16", 1, "default", 9.0],
            ["fp32", 2, "PASSIVE", 2.0], ["bf16", 2, "PASSIVE", 3.0]]
    path = tmp_path / "train_threads.tsv"
    path.write_text(common.tsv_text(["precision", "threads", "omp_wait_policy", "median_s"], rows))
    assert bench_train.best_env(path) == {"OMP_NUM_THREADS": "2", "OMP_WAIT_POLICY": "PASSIVE"}
    rows[1][3] = 1.5  # now (1, default) totals 2.5 < 5.0; "default" means unset
    path.write_text(common.tsv_text(["precision", "threads", "omp_wait_policy", "median_s"], rows))
    assert bench_train.best_env(path) == {"OMP_NUM_THREADS": "1", "OMP_WAIT_POLICY": None}
    assert bench_train.best_env(tmp_path / "missing.tsv") == {}
    assert bench_train.reference_ratio(64, 192, 8, 0.605) == (1.21, 2.0)
    assert bench_train.reference_ratio(64, 192, 2, 0.605) == ("", "")


def test_world_benchmark_writes_its_table(monkeypatch, tmp_path):
    import bench_world

    monkeypatch.setenv("SYN2REAL_BENCH_DIR", str(tmp_path))
    assert bench_world.main(["--frames", "1", "--repeats", "1", "--presets", "drivingstereo",
                             "--conditions", "day"]) == 0
    rows = common.read_tsv(tmp_path / "world.tsv")
    assert [(r["preset"], r["condition"]) for r in rows] == [("drivingstereo", "day")]
    assert float(rows[0]["cpu_fps"]) > 0 and float(rows[0]["wall_fps"]) > 0


def test_compile_option_reaches_the_networks():
    from syn2real.train.loop import prepare_modules
    from syn2real.train.objectives.base import ModuleObjective

    p, day = _objective(torch.device("cpu"))
    whole = ModuleObjective()
    whole.trainable, whole.frozen = {}, {"model": day.model}  # a container used via forward_multi etc.
    prepare_modules(whole, dataclasses.replace(p["train"], compile=True, channels_last=False))
    parts = [m for m in day.model.children()]
    assert parts and all(m._compiled_call_impl is not None for m in parts)
    _, fresh = _objective(torch.device("cpu"))
    prepare_modules(fresh, dataclasses.replace(p["train"], compile=False, channels_last=True))
    assert all(m._compiled_call_impl is None for m in fresh.model.children())
    convs = [w for w in fresh.model.parameters() if w.dim() == 4 and w.shape[-1] > 1]
    assert convs and all(w.is_contiguous(memory_format=torch.channels_last) for w in convs)
