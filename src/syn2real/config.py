"""`params.yaml` as frozen, typed dataclasses.

Every section of `params.yaml` maps to one dataclass below. Parsing is strict: an unknown key, a missing key,
a wrong type or an out-of-range value raises :class:`ParamsError` naming the dotted key and what is allowed,
before any stage does work. Defaults live in `params.yaml` only; the dataclasses carry types and ranges.

Range and choice constraints are declared with :func:`spec` in the field metadata::

    lr: float = spec(gt=0)
    mode: Literal["dot", "difference"]
"""

from __future__ import annotations

import dataclasses
import types
import typing
from pathlib import Path
from typing import Any, Literal, Mapping

import yaml

from syn2real.errors import UserError

DATASETS = ("nuscenes", "robotcar", "drivingstereo")
CONDITIONS = ("day", "night", "rain", "fog")


class ParamsError(UserError, ValueError):
    """A params file is missing, unreadable, or has a bad key or value."""


def spec(*, ge: float | None = None, gt: float | None = None, le: float | None = None,
         lt: float | None = None) -> Any:
    """A dataclass field with numeric bounds (checked at parse time)."""
    return dataclasses.field(metadata={"ge": ge, "gt": gt, "le": le, "lt": lt})


# ----------------------------------------------------------------------------------------------------------
# Sections


@dataclasses.dataclass(frozen=True)
class RunSpec:
    dataset: Literal["nuscenes", "robotcar", "drivingstereo"]
    variant: str


@dataclasses.dataclass(frozen=True)
class EvalSpec:
    test: Literal["nuscenes", "robotcar", "drivingstereo"]
    split: Literal["train", "val", "test"]
    models: Literal["nuscenes", "robotcar", "drivingstereo"]
    run: str
    frames: Literal["single", "multi", "mono"]


@dataclasses.dataclass(frozen=True)
class ReplicateParams:
    """Seed replicates of the adaptation chain (stages *_seed) from the one day model; `seeds` empty: none."""
    seeds: tuple[int, ...]
    datasets: tuple[str, ...]
    sa_variants: tuple[str, ...]
    ra_variants: tuple[str, ...]
    runs: tuple[str, ...]
    frames: tuple[Literal["single", "multi", "mono"], ...]


@dataclasses.dataclass(frozen=True)
class DagParams:
    train_datasets: tuple[str, ...]
    datasets: tuple[str, ...]
    sa_runs: dict[str, RunSpec]
    ra_runs: dict[str, RunSpec]
    evals: dict[str, EvalSpec]
    baselines: dict[str, str]
    replicates: ReplicateParams


@dataclasses.dataclass(frozen=True)
class PresetParams:
    style: Literal["boulevard", "terrace", "highway"]
    scenes: int = spec(ge=1)
    frames_per_scene: int = spec(ge=3)
    height: int = spec(ge=16)
    width: int = spec(ge=16)
    hfov_deg: float = spec(gt=10, lt=170)
    camera_height: float = spec(gt=0)
    speed_mps: float = spec(ge=0)
    stop_prob: float = spec(ge=0, le=1)
    lidar_beams: int = spec(ge=1)
    conditions: dict[str, float]
    physics: dict[str, dict[str, Any]]  # partial override of world.physics ({condition: {knob: value}})


@dataclasses.dataclass(frozen=True)
class ConditionPhysics:
    """Knobs every condition has: sky light and camera (meanings and units: `world.physics` in params.yaml)."""

    ambient: tuple[float, ...]
    exposure: float = spec(gt=0)
    gain: float = spec(gt=0)
    shot_noise: float = spec(ge=0)
    read_noise: float = spec(ge=0)
    glare: float = spec(ge=0)


@dataclasses.dataclass(frozen=True)
class DayPhysics(ConditionPhysics):
    sun: float = spec(ge=0)


@dataclasses.dataclass(frozen=True)
class NightPhysics(ConditionPhysics):
    city_lights: float = spec(ge=0)
    lamp_lumens: float = spec(ge=0)
    vehicle_lights: float = spec(ge=0)
    headlights: float = spec(ge=0)
    headlight_width: float = spec(gt=0)
    headlight_cutoff: float = spec(ge=-0.5, le=0.5)


@dataclasses.dataclass(frozen=True)
class FogPhysics(ConditionPhysics):
    vehicle_lights: float = spec(ge=0)
    haze: float = spec(ge=0)
    visibility: tuple[float, ...]
    airlight: float = spec(ge=0)
    veil: float = spec(ge=0)


@dataclasses.dataclass(frozen=True)
class RainPhysics(ConditionPhysics):
    sun: float = spec(ge=0)
    vehicle_lights: float = spec(ge=0)
    haze: float = spec(ge=0)
    visibility: tuple[float, ...]
    airlight: float = spec(ge=0)
    wet_road_albedo: float = spec(ge=0, le=1)
    wet_albedo: float = spec(ge=0, le=1)
    reflectance: float = spec(ge=0)
    puddles: float = spec(ge=0)
    streak_density: float = spec(ge=0)
    streak_length: tuple[float, ...]
    streak_opacity: tuple[float, ...]
    streak_brightness: float = spec(ge=0)
    droplets: tuple[int, ...]
    droplet_size: tuple[float, ...]


@dataclasses.dataclass(frozen=True)
class PhysicsParams:
    """`world.physics`: one set of knobs per condition (`syn2real.world.conditions.Physics` renders them)."""

    day: DayPhysics
    night: NightPhysics
    rain: RainPhysics
    fog: FogPhysics


# Tuple-valued physics knobs: (length, smallest allowed entry, entries must not decrease).
_PHYSICS_TUPLES = {"ambient": (3, 0.0, False), "visibility": (2, 1e-6, True), "streak_length": (2, 0.0, True),
                   "streak_opacity": (2, 0.0, True), "droplets": (2, 0, True), "droplet_size": (2, 0.0, True)}


def _check_physics(physics: PhysicsParams, key: str) -> None:
    """Lengths and ranges of the tuple-valued knobs (the scalar ones are checked by their `spec`)."""
    for cond in CONDITIONS:
        knobs = getattr(physics, cond)
        for name, (length, low, ordered) in _PHYSICS_TUPLES.items():
            value = getattr(knobs, name, None)
            if value is None:
                continue
            if len(value) != length or min(value) < low or (ordered and list(value) != sorted(value)):
                shape = f"{length} numbers >= {low}" + (", the first not above the second" if ordered else "")
                raise ParamsError(f"params key '{key}.{cond}.{name}' = {list(value)} is invalid: it must be {shape}.")
    if physics.rain.streak_opacity[1] > 1:
        raise ParamsError(f"params key '{key}.rain.streak_opacity' = {list(physics.rain.streak_opacity)} is out "
                          f"of range: opacities are at most 1.")


def merge_physics(base: PhysicsParams, override: Mapping[str, Any], key: str) -> PhysicsParams:
    """`base` with a partial `{condition: {knob: value}}` override merged in, parsed and checked under `key`."""
    if not isinstance(override, Mapping):
        raise ParamsError(f"params key '{key}' must be a mapping of conditions, got {type(override).__name__}.")
    unknown = sorted(set(override) - set(CONDITIONS))
    if unknown:
        raise ParamsError(f"params key '{key}' names unknown condition(s) {unknown}; choose from {list(CONDITIONS)}.")
    raw = {}
    for cond in CONDITIONS:
        extra = override.get(cond) or {}
        if not isinstance(extra, Mapping):
            raise ParamsError(f"params key '{key}.{cond}' must be a mapping of knobs, got {type(extra).__name__}.")
        raw[cond] = {**dataclasses.asdict(getattr(base, cond)), **extra}
    merged = parse_dataclass(PhysicsParams, raw, key)
    _check_physics(merged, key)
    return merged


@dataclasses.dataclass(frozen=True)
class WorldParams:
    seed: int
    fps: float = spec(gt=0)
    oracle_frames: int = spec(ge=0)
    physics: PhysicsParams
    presets: dict[str, PresetParams]

    def __post_init__(self) -> None:
        _check_physics(self.physics, "world.physics")
        for name in self.presets:
            self.physics_for(name)  # a bad preset override fails when the file is read, naming its key

    def physics_for(self, preset: str) -> PhysicsParams:
        """`world.physics` with `world.presets.<preset>.physics` (a partial override) merged over it."""
        return merge_physics(self.physics, self.presets[preset].physics, f"world.presets.{preset}.physics")


@dataclasses.dataclass(frozen=True)
class SplitFractions:
    train: float = spec(ge=0, le=1)
    val: float = spec(ge=0, le=1)
    test: float = spec(ge=0, le=1)


@dataclasses.dataclass(frozen=True)
class SplitParams:
    seed: int
    min_speed_mps: float = spec(ge=0)
    fractions: dict[str, SplitFractions]


@dataclasses.dataclass(frozen=True)
class DataParams:
    source: Literal["procedural", "real"]
    roots: dict[str, str]
    height: int = spec(ge=16)
    width: int = spec(ge=16)
    num_scales: int = spec(ge=1, le=4)
    jitter_p: float = spec(ge=0, le=1)
    brightness: float = spec(ge=0)
    contrast: float = spec(ge=0)
    saturation: float = spec(ge=0)
    hue: float = spec(ge=0, le=0.5)
    flip_p: float = spec(ge=0, le=1)


@dataclasses.dataclass(frozen=True)
class PairParams:
    translator: Literal["classical", "learned", "external"]
    seed: int
    conditions: tuple[str, ...]
    external_root: str
    learned_epochs: int = spec(ge=1)
    learned_size: int = spec(ge=16)


@dataclasses.dataclass(frozen=True)
class ModelParams:
    num_layers: Literal[18, 50]
    pretrained_path: str | None
    cost_volume_mode: Literal["dot", "difference"]
    min_depth: float = spec(gt=0)
    max_depth: float = spec(gt=0)
    num_depth_bins: int = spec(ge=2)
    min_depth_bin: float = spec(gt=0)
    max_depth_bin: float = spec(gt=0)
    hl_num_bins: int = spec(ge=2)


@dataclasses.dataclass(frozen=True)
class TrainParams:
    seed: int
    precision: Literal["auto", "fp32", "bf16", "fp16"]
    channels_last: bool
    compile: bool
    compile_losses: bool
    batch_size: int = spec(ge=1)
    devices: int = spec(ge=1)
    num_workers: int = spec(ge=0)
    lr: float = spec(gt=0)
    step_size: int = spec(ge=1)
    gamma: float = spec(gt=0, le=1)
    log_every: int = spec(ge=1)
    checkpoint_every: int = spec(ge=1)


@dataclasses.dataclass(frozen=True)
class ConvergenceParams:
    """A training stage's convergence criterion (`syn2real.train.convergence`).

    Attributes:
        window: share of the steps in one window; converged if the mean total loss over the last window is
            within `loss_tol` (relative) of its mean over the window before.
        loss_tol: relative tolerance of that loss plateau check.
    """
    window: float = spec(gt=0, le=0.5)
    loss_tol: float = spec(gt=0)


@dataclasses.dataclass(frozen=True)
class DayConvergenceParams(ConvergenceParams):
    """The day model's criterion: the loss plateau and the day AbsRel on the val split.

    Attributes:
        val_tol: converged only if the relative AbsRel improvement between the last two measurements is below.
        val_every: epochs between val measurements (the last epoch is always measured).
    """
    val_tol: float = spec(gt=0)
    val_every: int = spec(ge=1)


@dataclasses.dataclass(frozen=True)
class TrainDayParams:
    consistency: bool
    warp_pose: Literal["predicted", "ground_truth"]
    pose_gt_weight: float = spec(ge=0)
    init_depth: float | None = spec(gt=0)
    epochs: int = spec(ge=1)
    lr: float = spec(gt=0)
    ssim_weight: float = spec(ge=0, le=1)
    smoothness_weight: float = spec(ge=0)
    velocity_weight: float = spec(ge=0)
    freeze_teacher_epoch: int = spec(ge=0)
    static_camera_p: float = spec(ge=0, le=1)
    zero_pose_p: float = spec(ge=0, le=1)
    convergence: DayConvergenceParams


@dataclasses.dataclass(frozen=True)
class PriorParams:
    num_bins: int = spec(ge=2)
    min_depth: float = spec(gt=0)
    max_depth: float = spec(gt=0)
    softness: float = spec(gt=0)


@dataclasses.dataclass(frozen=True)
class SAVariant:
    w_d: float = spec(ge=0)
    w_cv: float = spec(ge=0)
    w_T: float = spec(ge=0)
    w_feat: float = spec(ge=0)


@dataclasses.dataclass(frozen=True)
class TrainSAParams:
    cv_edge_mask: Literal["fixed", "official"]
    epochs: int = spec(ge=1)
    static_camera_p: float = spec(ge=0, le=1)
    zero_pose_p: float = spec(ge=0, le=1)
    mix: dict[str, float]
    variants: dict[str, SAVariant]
    convergence: ConvergenceParams


@dataclasses.dataclass(frozen=True)
class RAVariant:
    reweight: bool
    prior: Literal["none", "kl", "gan"]


@dataclasses.dataclass(frozen=True)
class TrainRAParams:
    init_from: str
    denominator: Literal["paper", "code"]
    kl_direction: Literal["paper", "code"]
    batch_norm: Literal["train", "frozen"]
    epochs: int = spec(ge=1)
    beta: float = spec(ge=0)
    epsilon: float = spec(ge=0)
    kl_weight: float = spec(ge=0)
    gan_weight: float = spec(ge=0)
    static_camera_p: float = spec(ge=0, le=1)
    zero_pose_p: float = spec(ge=0, le=1)
    variants: dict[str, RAVariant]
    convergence: ConvergenceParams


@dataclasses.dataclass(frozen=True)
class EvaluateParams:
    protocols: dict[str, Literal["md4all", "weatherdepth"]]
    precision: Literal["auto", "fp32", "bf16"]
    channels_last: bool
    min_depth: float = spec(gt=0)
    caps: dict[str, float]
    clamp_max: float = spec(gt=0)
    batch_size: int = spec(ge=1)
    num_workers: int = spec(ge=0)
    figure_samples: int = spec(ge=0)


@dataclasses.dataclass(frozen=True)
class TablesParams:
    bootstrap_resamples: int = spec(ge=100)


@dataclasses.dataclass(frozen=True)
class RatioTarget:
    """An adverse / day error ratio of one evaluation: met within `target` +- `tolerance`, or at `at_least`."""

    evaluation: str                     # a key of dag.evals (its metrics JSON is read)
    condition: Literal["night", "rain", "fog"]
    metric: Literal["abs_rel", "sq_rel", "rmse", "rmse_log"]
    paper: float | None                 # the paper's ratio (real data)
    target: float | None
    tolerance: float | None = spec(ge=0)
    at_least: float | None


@dataclasses.dataclass(frozen=True)
class GapTarget:
    """The SA model's synthetic-vs-real AbsRel gap (%) on the paired oracle (`figures` stage, gap.json)."""

    dataset: Literal["nuscenes", "robotcar", "drivingstereo"]
    condition: Literal["night", "rain", "fog"]
    paper: float | None                 # the paper's gap (%)
    at_least: float                     # smallest gap (%) that meets the target
    min_frames: int = spec(ge=1)        # fewest paired oracle frames it must be measured on


@dataclasses.dataclass(frozen=True)
class CalibrationParams:
    ratios: dict[str, RatioTarget]
    gaps: dict[str, GapTarget]

    def __post_init__(self) -> None:
        for name, r in self.ratios.items():
            if (r.target is None) != (r.tolerance is None) or (r.target is None) == (r.at_least is None):
                raise ParamsError(f"params key 'calibration.ratios.{name}' needs either 'target' and 'tolerance' "
                                  f"or 'at_least' (the others null); got target={r.target}, "
                                  f"tolerance={r.tolerance}, at_least={r.at_least}.")


SECTIONS: dict[str, type] = {
    "dag": DagParams,
    "world": WorldParams,
    "split": SplitParams,
    "data": DataParams,
    "pair": PairParams,
    "model": ModelParams,
    "train": TrainParams,
    "train_day": TrainDayParams,
    "prior": PriorParams,
    "train_sa": TrainSAParams,
    "train_ra": TrainRAParams,
    "evaluate": EvaluateParams,
    "tables": TablesParams,
    "calibration": CalibrationParams,
}


# ----------------------------------------------------------------------------------------------------------
# Parsing


def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin is Literal:
        return " | ".join(repr(a) for a in typing.get_args(tp))
    return getattr(tp, "__name__", str(tp))


def _check_bounds(value: float, meta: Mapping[str, Any], key: str) -> None:
    checks = {"ge": (lambda v, b: v >= b, ">="), "gt": (lambda v, b: v > b, ">"),
              "le": (lambda v, b: v <= b, "<="), "lt": (lambda v, b: v < b, "<")}
    for name, (ok, sym) in checks.items():
        bound = meta.get(name)
        if bound is not None and not ok(value, bound):
            raise ParamsError(f"params key '{key}' = {value!r} is out of range: it must be {sym} {bound}.")


def _coerce(value: Any, tp: Any, key: str) -> Any:
    """Check `value` against type `tp` (recursing into containers and dataclasses)."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        return _coerce(value, inner[0], key)
    if origin is Literal:
        if value not in args:
            raise ParamsError(f"params key '{key}' = {value!r} is not allowed; choose one of {_type_name(tp)}.")
        return value
    if dataclasses.is_dataclass(tp):
        return parse_dataclass(tp, value, key)
    if origin is dict:
        if not isinstance(value, dict):
            raise ParamsError(f"params key '{key}' must be a mapping, got {type(value).__name__}.")
        return {str(k): _coerce(v, args[1], f"{key}.{k}") for k, v in value.items()}
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ParamsError(f"params key '{key}' must be a list, got {type(value).__name__}.")
        return tuple(_coerce(v, args[0], f"{key}[{i}]") for i, v in enumerate(value))
    if tp is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if tp is bool and not isinstance(value, bool):
        raise ParamsError(f"params key '{key}' must be true or false, got {value!r}.")
    if tp in (int, float) and isinstance(value, bool):
        raise ParamsError(f"params key '{key}' must be a number, got {value!r}.")
    if tp in (int, float, str) and not isinstance(value, tp):
        raise ParamsError(f"params key '{key}' must be {tp.__name__}, got {value!r} ({type(value).__name__}).")
    return value


def parse_dataclass(cls: type, raw: Any, key: str) -> Any:
    """Parse a mapping into dataclass `cls`, rejecting unknown and missing keys."""
    if not isinstance(raw, dict):
        raise ParamsError(f"params section '{key}' must be a mapping, got {type(raw).__name__}.")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    unknown = sorted(set(raw) - set(fields))
    if unknown:
        import difflib

        hints_txt = []
        for name in unknown:
            close = difflib.get_close_matches(name, fields, n=1)
            hints_txt.append(f"'{key}.{name}'" + (f" (did you mean '{key}.{close[0]}'?)" if close else ""))
        raise ParamsError(f"unknown params key {', '.join(hints_txt)}; allowed keys in '{key}': "
                          f"{', '.join(sorted(fields))}.")
    missing = sorted(set(fields) - set(raw))
    if missing:
        raise ParamsError(f"params section '{key}' lacks {', '.join(repr(m) for m in missing)}; "
                          f"add them to params.yaml (see the comments there).")
    values = {}
    for name, field in fields.items():
        value = _coerce(raw[name], hints[name], f"{key}.{name}")
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            _check_bounds(value, field.metadata, f"{key}.{name}")
        values[name] = value
    return cls(**values)


# Run tables a profile replaces whole: merging them key by key could only ever add runs, never drop one.
REPLACED_WHOLE = frozenset({"dag.sa_runs", "dag.ra_runs", "dag.evals", "dag.baselines"})


def merges_recursively(path: str, new: Any, old: Any) -> bool:
    return isinstance(new, Mapping) and isinstance(old, Mapping) and path not in REPLACED_WHOLE


def deep_merge(base: dict, override: Mapping, _path: str = "") -> dict:
    """Return `base` with `override` merged in: mappings recursively (except the run tables in
    `REPLACED_WHOLE`), everything else replaced."""
    merged = dict(base)
    for k, v in override.items():
        path = f"{_path}.{k}" if _path else str(k)
        merged[k] = deep_merge(merged[k], v, path) if merges_recursively(path, v, merged.get(k)) else v
    return merged


def read_yaml(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise ParamsError(f"params file '{path}' does not exist; run from the repository root or pass --params.")
    try:
        raw = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as err:
        raise ParamsError(f"params file '{path}' is not valid YAML: {err}") from err
    if not isinstance(raw, dict):
        raise ParamsError(f"params file '{path}' must hold a mapping of sections.")
    return raw


def validate_all(raw: Mapping[str, Any]) -> dict[str, Any]:
    """Parse every section; unknown top-level sections are errors too."""
    unknown = sorted(set(raw) - set(SECTIONS))
    if unknown:
        raise ParamsError(f"unknown params section(s) {unknown}; allowed: {sorted(SECTIONS)}.")
    parsed = {name: parse_dataclass(cls, raw.get(name), name) for name, cls in SECTIONS.items()}
    _cross_checks(parsed)
    return parsed


def _cross_checks(p: Mapping[str, Any]) -> None:
    for name, run in {**p["dag"].sa_runs, **p["dag"].ra_runs}.items():
        table = p["train_sa"].variants if name in p["dag"].sa_runs else p["train_ra"].variants
        if run.variant not in table:
            raise ParamsError(f"params key 'dag.*_runs.{name}.variant' = {run.variant!r} is not a defined "
                              f"variant; choose one of {sorted(table)}.")
    for ds, split in p["dag"].baselines.items():
        if ds not in p["dag"].datasets or split not in ("train", "val", "test"):
            raise ParamsError(f"params key 'dag.baselines.{ds}' = {split!r}: the dataset must be in dag.datasets "
                              f"and the split one of train | val | test.")
    trained = {"day"} | {r.variant for r in {**p["dag"].sa_runs, **p["dag"].ra_runs}.values()}
    for name, ev in p["dag"].evals.items():
        if ev.run not in trained:
            raise ParamsError(f"params key 'dag.evals.{name}.run' = {ev.run!r} is not a trained run; choose one "
                              f"of {sorted(trained)}.")
    if p["train_ra"].init_from not in p["train_sa"].variants:
        raise ParamsError(f"params key 'train_ra.init_from' = {p['train_ra'].init_from!r}; choose one of "
                          f"{sorted(p['train_sa'].variants)}.")
    for ds in p["dag"].datasets:
        if ds not in DATASETS:
            raise ParamsError(f"params key 'dag.datasets' names {ds!r}; choose from {list(DATASETS)}.")
    _check_replicates(p)


def _check_replicates(p: Mapping[str, Any]) -> None:
    """Replicate lists name trained things, seeds are new, and every evaluated run is replicated."""
    rep, key = p["dag"].replicates, "params key 'dag.replicates"
    choices = {"datasets": tuple(p["dag"].baselines), "sa_variants": tuple(p["train_sa"].variants),
               "ra_variants": tuple(p["train_ra"].variants),
               "runs": (*rep.sa_variants, *rep.ra_variants)}
    for field, allowed in choices.items():
        for name in getattr(rep, field):
            if name not in allowed:
                raise ParamsError(f"{key}.{field}' names {name!r}; choose from {list(allowed)}"
                                  + (" (datasets need an evaluation split in dag.baselines)." if field == "datasets"
                                     else " (runs: the replicated SA/RA variants; the day model is shared)." if field == "runs"
                                     else "."))
    if rep.ra_variants and p["train_ra"].init_from not in rep.sa_variants:
        raise ParamsError(f"{key}.sa_variants' must include train_ra.init_from = {p['train_ra'].init_from!r}: "
                          f"the replicated RA variants start from its replicate.")
    train_seed = p["train"].seed
    if train_seed in rep.seeds or len(set(rep.seeds)) != len(rep.seeds):
        raise ParamsError(f"{key}.seeds' = {list(rep.seeds)} must be distinct and must not repeat train.seed "
                          f"= {train_seed} (that seed is the first replicate already, under the plain names).")


def load_params(path: str | Path = "params.yaml") -> dict[str, Any]:
    """Read and validate the whole params file; returns {section: dataclass}."""
    return validate_all(read_yaml(path))


def load_section(name: str, path: str | Path = "params.yaml") -> Any:
    """Validate the whole file (so no typo anywhere goes unnoticed) and return one section."""
    return load_params(path)[name]
