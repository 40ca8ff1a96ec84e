"""`params.yaml` as frozen, typed pydantic dataclasses.

Every section of `params.yaml` maps to one dataclass below, and :class:`Params` holds them all. pydantic does
the parsing (`extra="forbid"`, `frozen=True`, strict scalar types, `Field(ge=..., gt=...)` bounds, no inf/nan);
this module only turns its errors into the project's one-paragraph messages (dotted key, did-you-mean, the
bound that was violated) and adds the rules that span keys (:func:`_cross_checks`). Defaults live in
`params.yaml` only; the dataclasses carry types and ranges. The JSON schema that Snakemake's `validate()`
reads is rendered from the same models (:func:`params_schema`, `syn2real params schema`).

    lr: Positive                      # a finite float > 0
    mode: Literal["dot", "difference"]
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import os
import types
import typing
from pathlib import Path
from typing import Annotated, Any, Literal, Mapping, TypeVar

import pydantic
import yaml
from pydantic import AfterValidator, ConfigDict, Field, StrictBool, StrictFloat, StrictInt, StrictStr

from syn2real.errors import UserError

Dataset = Literal["nuscenes", "robotcar", "drivingstereo"]
Condition = Literal["day", "night", "rain", "fog"]
Adverse = Literal["night", "rain", "fog"]
Translated = Literal["night", "rain"]   # what the `pair` translators make (syn2real.augment.CONDITIONS)
Frames = Literal["single", "multi", "mono"]
Split = Literal["train", "val", "test"]
DATASETS: tuple[str, ...] = typing.get_args(Dataset)
CONDITIONS: tuple[str, ...] = typing.get_args(Condition)
TRANSLATED: tuple[str, ...] = typing.get_args(Translated)
# ResNet downsamples 5 times and the decoder reflect-pads the 1/32 map: inputs are multiples of 32, >= 64.
NETWORK_MULTIPLE, NETWORK_MIN_SIDE = 32, 64
# Run, variant and evaluation names become DVC stage names, Snakemake wildcards and paths.
NAME_PATTERN = r"^[a-z0-9][a-z0-9_-]*$"
SCHEMA_PATH = Path("workflow/schemas/params.schema.json")
# Set by the Snakefile (in its own process, inherited by its jobs) when --config / --configfile make the
# effective params differ from params.yaml: the stage commands then read the file it names.
PARAMS_ENV = "SYN2REAL_PARAMS"


def default_params_path() -> str:
    """`params.yaml`, or the effective params file a runner handed down through SYN2REAL_PARAMS."""
    return os.environ.get(PARAMS_ENV) or "params.yaml"
IMAGENET_FILES = {18: "resnet18-f37072fd.pth", 50: "resnet50-0676ba61.pth"}  # torchvision IMAGENET1K_V1
IMAGENET_URL = "https://download.pytorch.org/models/"


class ParamsError(UserError, ValueError):
    """A params file is missing, unreadable, or has a bad key or value."""


# ----------------------------------------------------------------------------------------------------------
# Value types (strict: YAML `"8"`, `true` or `8.5` is not an int; every float finite)

T = TypeVar("T")
Int, Float, Bool, Str = StrictInt, StrictFloat, StrictBool, StrictStr
Positive = Annotated[Float, Field(gt=0)]
NonNegative = Annotated[Float, Field(ge=0)]
Share = Annotated[Float, Field(ge=0, le=1)]      # a probability or a share
Count = Annotated[Int, Field(ge=1)]
NonNegInt = Annotated[Int, Field(ge=0)]
Name = Annotated[Str, Field(pattern=NAME_PATTERN)]
NetworkSide = Annotated[Int, Field(ge=NETWORK_MIN_SIDE, multiple_of=NETWORK_MULTIPLE)]


def _distinct(items: tuple) -> tuple:
    repeated = sorted({x for x in items if items.count(x) > 1}, key=str)
    if repeated:
        raise ValueError(f"it lists {repeated} more than once; name each entry once")
    return items


def _ordered(pair: tuple) -> tuple:
    if pair[0] > pair[1]:
        raise ValueError("the first entry must not be above the second")
    return pair


NonEmpty = Annotated[tuple[T, ...], Field(min_length=1), AfterValidator(_distinct)]  # a list a stage iterates
Triple = Annotated[tuple[NonNegative, ...], Field(min_length=3, max_length=3)]        # RGB
Range = Annotated[tuple[T, ...], Field(min_length=2, max_length=2), AfterValidator(_ordered)]  # [low, high]

_CONFIG = ConfigDict(extra="forbid", allow_inf_nan=False)


def section(cls: type) -> type:
    """`cls` as a frozen pydantic dataclass whose construction (also `dataclasses.replace`) raises
    :class:`ParamsError` with the project's message instead of pydantic's."""
    cls = pydantic.dataclasses.dataclass(frozen=True, config=_CONFIG)(cls)
    init = cls.__init__

    @functools.wraps(init)
    def checked_init(self: Any, *args: Any, **kwargs: Any) -> None:
        try:
            init(self, *args, **kwargs)
        except pydantic.ValidationError as err:
            raise params_error(err, type(self), type(self).__name__) from None

    cls.__init__ = checked_init
    return cls


# ----------------------------------------------------------------------------------------------------------
# Sections


# A run's or evaluation's seed tag: "" for the plain-named run (seed train.seed), "-s<seed>" for a seed
# replicate (its folder models/<ds>/<variant>-s<seed>, its metrics file <...>-<frames>-s<seed>.json). One
# dvc.yaml entry per stage kind instantiates every (run, seed) listed in the dag tables (DVC cannot template a
# union of a list and a product); `syn2real params seeds` writes the replicate entries.
TAG_PATTERN = r"^(-s[0-9]+)?$"
Tag = Annotated[Str, Field(pattern=TAG_PATTERN)]


@section
class RunSpec:
    dataset: Dataset
    variant: Name
    tag: Tag             # "" (the plain-named run, seed train.seed) or "-s<seed>" (a seed replicate)


@section
class DayRunSpec:
    dataset: Dataset
    tag: Tag             # "" (the day model every chain starts from) or "-s<seed>" (a comparator replicate)


@section
class EvalSpec:
    test: Dataset
    split: Split
    models: Dataset
    run: Name
    frames: Frames
    tag: Tag             # the evaluated run's seed tag ("" for the plain-named run)


@section
class DagParams:
    train_datasets: NonEmpty[Dataset]
    datasets: NonEmpty[Dataset]
    sa_runs: dict[Name, RunSpec]
    ra_runs: dict[Name, RunSpec]
    day_runs: dict[Name, DayRunSpec]
    evals: dict[Name, EvalSpec]
    baselines: dict[Dataset, Split]


def tag_seed(tag: str) -> int | None:
    """The replicate seed of a tag ("-s2" -> 2), None for the plain-named run."""
    return int(tag[2:]) if tag else None


def replicate_seeds(dag: DagParams) -> tuple[int, ...]:
    """The seeds of the ``-s<seed>`` replicates in the run tables, ascending."""
    tags = {r.tag for r in (*dag.sa_runs.values(), *dag.ra_runs.values(), *dag.day_runs.values())}
    return tuple(sorted(s for s in map(tag_seed, tags) if s is not None))


@section
class PresetParams:
    style: Literal["boulevard", "terrace", "highway"]
    scenes: Count
    frames_per_scene: Annotated[Int, Field(ge=3)]
    height: Annotated[Int, Field(ge=16)]
    width: Annotated[Int, Field(ge=16)]
    hfov_deg: Annotated[Float, Field(gt=10, lt=170)]
    camera_height: Positive
    speed_mps: NonNegative
    stop_prob: Share
    lidar_beams: Count
    weathering: Share
    conditions: dict[Condition, Share]
    physics: dict[str, Any]  # partial override of world.physics ({condition: {knob: value}}), see merge_physics


@section
class ConditionPhysics:
    """Knobs every condition has: sky light and camera (meanings and units: `world.physics` in params.yaml)."""

    ambient: Triple
    exposure: Positive
    gain: Positive
    shot_noise: NonNegative
    read_noise: NonNegative
    glare: NonNegative


@section
class DayPhysics(ConditionPhysics):
    sun: NonNegative


@section
class NightPhysics(ConditionPhysics):
    city_lights: NonNegative
    lamp_lumens: NonNegative
    vehicle_lights: NonNegative
    headlights: NonNegative
    headlight_width: Positive
    headlight_cutoff: Annotated[Float, Field(ge=-0.5, le=0.5)]


@section
class FogPhysics(ConditionPhysics):
    vehicle_lights: NonNegative
    haze: NonNegative
    visibility: Range[Positive]
    airlight: NonNegative
    veil: NonNegative


@section
class RainPhysics(ConditionPhysics):
    sun: NonNegative
    vehicle_lights: NonNegative
    haze: NonNegative
    visibility: Range[Positive]
    airlight: NonNegative
    wet_road_albedo: Share
    wet_albedo: Share
    reflectance: NonNegative
    puddles: NonNegative
    streak_density: NonNegative
    streak_length: Range[NonNegative]
    streak_opacity: Range[Share]
    streak_brightness: NonNegative
    droplets: Range[NonNegInt]
    droplet_size: Range[NonNegative]


@section
class PhysicsParams:
    """`world.physics`: one set of knobs per condition (`syn2real.world.conditions.Physics` renders them)."""

    day: DayPhysics
    night: NightPhysics
    rain: RainPhysics
    fog: FogPhysics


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
    return parse_dataclass(PhysicsParams, raw, key)


@section
class WorldParams:
    seed: Int
    fps: Positive
    oracle_frames: NonNegInt
    physics: PhysicsParams
    presets: dict[Dataset, PresetParams]

    def __post_init__(self) -> None:
        for name in self.presets:
            self.physics_for(name)  # a bad preset override fails when the file is read, naming its key

    def physics_for(self, preset: str) -> PhysicsParams:
        """`world.physics` with `world.presets.<preset>.physics` (a partial override) merged over it."""
        return merge_physics(self.physics, self.presets[preset].physics, f"world.presets.{preset}.physics")


@section
class SplitFractions:
    train: Share
    val: Share
    test: Share

    def __post_init__(self) -> None:
        total = self.train + self.val + self.test
        if abs(total - 1) > 1e-6:  # a remainder would silently drop (or double-count) scenes
            raise ValueError(f"train + val + test = {total:g}; the shares of one dataset must sum to 1 "
                             f"(within 1e-6)")


@section
class SplitParams:
    seed: Int
    min_speed_mps: NonNegative
    fractions: dict[Dataset, SplitFractions]


@section
class DataParams:
    source: Literal["procedural", "real"]
    roots: dict[Dataset, Str]
    height: NetworkSide
    width: NetworkSide
    num_scales: Annotated[Int, Field(ge=1, le=4)]
    jitter_p: Share
    brightness: NonNegative
    contrast: NonNegative
    saturation: NonNegative
    hue: Annotated[Float, Field(ge=0, le=0.5)]
    flip_p: Share


@section
class PairParams:
    translator: Literal["classical", "learned", "external"]
    seed: Int
    conditions: NonEmpty[Translated]
    external_root: Str
    learned_epochs: Count
    learned_size: Annotated[Int, Field(ge=16)]


@section
class ModelParams:
    num_layers: Literal[18, 50]
    init: Literal["imagenet", "random"]
    pretrained_path: Str | None
    cost_volume_mode: Literal["dot", "difference"]
    min_depth: Positive
    max_depth: Positive
    num_depth_bins: Annotated[Int, Field(ge=2)]
    min_depth_bin: Positive
    max_depth_bin: Positive
    hl_num_bins: Annotated[Int, Field(ge=2)]


@section
class TrainParams:
    seed: Int
    precision: Literal["auto", "fp32", "bf16", "fp16"]
    channels_last: Bool
    compile: Bool
    compile_losses: Bool
    batch_size: Count
    devices: Count
    num_workers: NonNegInt
    lr: Positive
    step_size: Count
    gamma: Annotated[Float, Field(gt=0, le=1)]
    log_every: Count
    checkpoint_every: Count


@section
class ConvergenceParams:
    """A training stage's convergence criterion (`syn2real.train.convergence`).

    Attributes:
        window: share of the steps in one window; converged if the mean total loss over the last window is
            within `loss_tol` (relative) of its mean over the window before.
        loss_tol: relative tolerance of that loss plateau check.
        confidence: level at which the plateau must be shown beyond the per-step noise (0: the point value
            alone decides).
        probe_batches: fixed training batches whose loss (eval mode, fixed randomness) is measured in the last
            two windows and recorded (train.json `convergence.probe`, probe.tsv); never deciding; 0: no probe.
        probe_points: probe measurements per window, at evenly spaced steps.
    """
    window: Annotated[Float, Field(gt=0, le=0.5)]
    loss_tol: Positive
    confidence: Annotated[Float, Field(ge=0, lt=1)]
    probe_batches: NonNegInt
    probe_points: Count


@section
class DayConvergenceParams(ConvergenceParams):
    """The day model's criterion: the loss plateau and the day AbsRel on the val split.

    Attributes:
        val_tol: converged only if the relative AbsRel improvement between the last two measurements is below.
        val_every: epochs between val measurements (the last epoch is always measured).
    """
    val_tol: Positive
    val_every: Count


@section
class TrainDayParams:
    consistency: Bool
    warp_pose: Literal["predicted", "ground_truth"]
    pose_gt_weight: NonNegative
    init_depth: Positive | None
    epochs: Count
    lr: Positive
    ssim_weight: Share
    smoothness_weight: NonNegative
    velocity_weight: NonNegative
    freeze_teacher_epoch: NonNegInt
    static_camera_p: Share
    zero_pose_p: Share
    convergence: DayConvergenceParams


@section
class PriorParams:
    num_bins: Annotated[Int, Field(ge=2)]
    min_depth: Positive
    max_depth: Positive
    softness: Positive


@section
class SAVariant:
    w_d: NonNegative
    w_cv: NonNegative
    w_T: NonNegative
    w_feat: NonNegative


@section
class ScheduleParams:
    """Per-step lr multipliers of an SA or RA run on top of StepLR (`syn2real.train.schedule`).

    Attributes:
        warmup_steps: the lr rises linearly over the first steps (step t at (t + 1) / warmup_steps); 0: none.
        decay_share: share of the last steps over which the lr falls linearly to `decay_to` times; 0: none.
        decay_to: the factor at the last step.
    """
    warmup_steps: NonNegInt
    decay_share: Share
    decay_to: Share


@section
class TrainSAParams:
    cv_edge_mask: Literal["fixed", "official"]
    epochs: Count
    schedule: ScheduleParams
    static_camera_p: Share
    zero_pose_p: Share
    mix: dict[Literal["day", "night", "rain"], Share]
    variants: dict[Name, SAVariant]
    convergence: ConvergenceParams


@section
class RAVariant:
    reweight: Bool
    prior: Literal["none", "kl", "gan"]


@section
class TrainRAParams:
    """`train_ra`: L_real = cd_weight L_cd + kl_weight L_KL (or gan_weight L_GAN) + cv_weight L_cv + pose_weight L_T."""
    init_from: Name
    denominator: Literal["paper", "code"]
    kl_direction: Literal["paper", "code"]
    batch_norm: Literal["train", "frozen"]
    epochs: Count
    schedule: ScheduleParams
    beta: NonNegative
    epsilon: NonNegative
    cd_weight: NonNegative
    kl_weight: NonNegative
    cv_weight: NonNegative
    pose_weight: NonNegative
    gan_weight: NonNegative
    static_camera_p: Share
    zero_pose_p: Share
    variants: dict[Name, RAVariant]
    convergence: ConvergenceParams


# The train_ra keys that only some RA variants read, by the switch of RAVariant that makes them read (prior:
# its value); a variant reads every other key of the section. DVC cannot template a per-variant params list,
# so stage train_ra_params writes each run's values of these (`ra_variant_view`) into a folder its training
# stages depend on: a change of one reruns exactly the variants that read it, in both runners. The KL prior
# also reads the whole `prior` section and the prior stage's Dist_day table (copied into that folder).
RA_SWITCHED_KEYS: dict[str, tuple[str, ...]] = {"reweight": ("beta", "epsilon"), "kl": ("kl_weight", "kl_direction"),
                                                "gan": ("gan_weight",)}
VIEW_PARAMS = "params.json"  # in a view folder: `ra_variant_view` of its variant
VIEW_PRIOR = "dist_day.tsv"  # in a KL variant's view folder: the prior stage's Dist_day table


def reads_prior(variant: RAVariant) -> bool:
    """Whether an RA variant reads Dist_day and the `prior` section (the KL structure prior)."""
    return variant.prior == "kl"


def ra_variant_view(p: TrainRAParams, name: str, prior: PriorParams) -> dict[str, Any]:
    """`{"<section>.<key>": value}` that RA variant `name` reads beyond the keys every variant reads: its
    RA_SWITCHED_KEYS and, for the KL prior, the `prior` section (ra-plain: none)."""
    if name not in p.variants:
        raise ParamsError(f"RA variant {name!r} is not a key of 'train_ra.variants'; choose one of "
                          f"{sorted(p.variants)}.")
    variant = p.variants[name]
    switches = (["reweight"] if variant.reweight else []) + ([variant.prior] if variant.prior != "none" else [])
    view = {f"train_ra.{key}": getattr(p, key) for s in switches for key in RA_SWITCHED_KEYS[s]}
    if reads_prior(variant):
        view.update({f"prior.{k}": v for k, v in dataclasses.asdict(prior).items()})
    return view


def ra_variant_reads(p: TrainRAParams, name: str, prior: PriorParams) -> dict[str, Any]:
    """The train_ra (and prior) values a run of variant `name` reads (its train.json records these, no
    others, so its outputs depend on no key its stage does not track): the shared keys and the variant's view,
    not `variants`."""
    switched = {key for keys in RA_SWITCHED_KEYS.values() for key in keys}
    view = ra_variant_view(p, name, prior)
    shared = {f"train_ra.{k}": v for k, v in dataclasses.asdict(p).items() if k != "variants" and k not in switched}
    return {**shared, **view}


@section
class EvaluateParams:
    protocols: dict[Dataset, Literal["md4all", "weatherdepth"]]
    precision: Literal["auto", "fp32", "bf16"]
    channels_last: Bool
    min_depth: Positive
    caps: dict[Dataset, Positive]
    clamp_max: Positive
    batch_size: Count
    num_workers: NonNegInt
    figure_samples: NonNegInt


@section
class TablesParams:
    bootstrap_resamples: Annotated[Int, Field(ge=100)]
    bootstrap_unit: Literal["scene", "image"]
    seed_interval: Literal["t", "bootstrap"]


@section
class RatioTarget:
    """An adverse / day error ratio of one evaluation: met within `target` +- `tolerance`, or at `at_least`."""

    evaluation: Str                     # a key of dag.evals (its metrics JSON is read)
    condition: Adverse
    metric: Literal["abs_rel", "sq_rel", "rmse", "rmse_log"]
    paper: Float | None                 # the paper's ratio (real data)
    target: Float | None
    tolerance: NonNegative | None
    at_least: Float | None


@section
class GapTarget:
    """The SA model's synthetic-vs-real AbsRel gap (%) on the paired oracle (`figures` stage, gap.json)."""

    dataset: Dataset
    condition: Adverse
    paper: Float | None                 # the paper's gap (%)
    at_least: Float                     # smallest gap (%) that meets the target
    min_frames: Count                   # fewest paired oracle frames it must be measured on


@section
class CalibrationParams:
    ratios: dict[Str, RatioTarget]
    gaps: dict[Str, GapTarget]

    def __post_init__(self) -> None:
        for name, r in self.ratios.items():
            if (r.target is None) != (r.tolerance is None) or (r.target is None) == (r.at_least is None):
                raise ParamsError(f"params key 'calibration.ratios.{name}' needs either 'target' and 'tolerance' "
                                  f"or 'at_least' (the others null); got target={r.target}, "
                                  f"tolerance={r.tolerance}, at_least={r.at_least}.")


@section
class Params:
    """The whole `params.yaml`: one attribute per section (also `params["train"]`)."""

    dag: DagParams
    world: WorldParams
    split: SplitParams
    data: DataParams
    pair: PairParams
    model: ModelParams
    train: TrainParams
    train_day: TrainDayParams
    prior: PriorParams
    train_sa: TrainSAParams
    train_ra: TrainRAParams
    evaluate: EvaluateParams
    tables: TablesParams
    calibration: CalibrationParams

    def __post_init__(self) -> None:
        _cross_checks(self)

    def __getitem__(self, name: str) -> Any:
        return getattr(self, name)

    def sections(self) -> dict[str, Any]:
        """{section name: section dataclass}, what :func:`load_params` returns."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


SECTIONS: dict[str, type] = typing.get_type_hints(Params)


# ----------------------------------------------------------------------------------------------------------
# pydantic's errors as the project's messages

_TYPES = {"int_type": "int", "float_type": "a number", "bool_type": "true or false", "string_type": "a string",
          "dict_type": "a mapping", "dataclass_type": "a mapping", "tuple_type": "a list", "list_type": "a list"}
_BOUNDS = {"greater_than": ("gt", ">"), "greater_than_equal": ("ge", ">="), "less_than": ("lt", "<"),
           "less_than_equal": ("le", "<=")}


def _dotted(key: str, loc: tuple) -> str:
    for part in loc:
        key = f"{key}[{part}]" if isinstance(part, int) else f"{key}.{part}" if key else str(part)
    return key


def _shown(value: Any) -> Any:
    """The value as the user wrote it (a direct construction's arguments as a mapping)."""
    return value.kwargs if type(value).__name__ == "ArgsKwargs" else value


def _unwrap(tp: Any) -> Any:
    while True:
        origin = typing.get_origin(tp)
        if origin is Annotated:
            tp = typing.get_args(tp)[0]
        elif origin in (typing.Union, types.UnionType):
            tp = next(a for a in typing.get_args(tp) if a is not type(None))
        else:
            return tp


def _fields_at(root: type, loc: tuple) -> list[str]:
    """Field names of the dataclass reached from `root` along `loc` ([] if it is no dataclass)."""
    tp = root
    for part in loc:
        tp = _unwrap(tp)
        if dataclasses.is_dataclass(tp):
            tp = typing.get_type_hints(tp)[part]
        elif typing.get_origin(tp) in (dict, tuple):
            tp = typing.get_args(tp)[-1 if typing.get_origin(tp) is dict else 0]
    tp = _unwrap(tp)
    return [f.name for f in dataclasses.fields(tp)] if dataclasses.is_dataclass(tp) else []


def _unknown(root: type, key: str, parent: tuple, names: list[str]) -> str:
    fields, where = _fields_at(root, parent), _dotted(key, parent)
    hints = []
    for name in names:
        close = difflib.get_close_matches(name, fields, n=1)
        full = _dotted(key, (*parent, name))
        hints.append(f"'{full}'" + (f" (did you mean '{_dotted(key, (*parent, close[0]))}'?)" if close else ""))
    if not where:
        return f"unknown params section(s) {', '.join(hints)}; allowed: {sorted(fields)}."
    return f"unknown params key {', '.join(hints)}; allowed keys in '{where}': {', '.join(sorted(fields))}."


def _missing(key: str, parent: tuple, names: list[str]) -> str:
    where = _dotted(key, parent)
    listed = ", ".join(repr(n) for n in names)
    return (f"params section '{where}' lacks {listed}" if where else f"the params file lacks section(s) {listed}") \
        + "; add them to params.yaml (see the comments there)."


def _entry_name(where: str, err: dict) -> str:
    """A mapping key that is not allowed (loc ends in '[key]')."""
    name, ctx = err.get("input"), err.get("ctx") or {}
    allowed = f"choose one of {ctx['expected']}" if "expected" in ctx else \
        f"names must match {ctx['pattern']} (stage names and paths are built from them)" if "pattern" in ctx \
        else err["msg"]
    return f"params key '{where}' names {name!r}, which is not allowed: {allowed}."


def _problem(key: str, err: dict) -> str:
    """One pydantic error (not unknown / missing keys) as a sentence naming the dotted key."""
    kind, ctx, where, value = err["type"], err.get("ctx") or {}, _dotted(key, err["loc"]), _shown(err.get("input"))
    if err["loc"] and err["loc"][-1] == "[key]":
        return _entry_name(_dotted(key, err["loc"][:-2]), err)
    if kind in _TYPES:
        return f"params key '{where}' must be {_TYPES[kind]}, got {value!r} ({type(value).__name__})."
    if kind in _BOUNDS:
        name, sym = _BOUNDS[kind]
        return f"params key '{where}' = {value!r} is out of range: it must be {sym} {ctx[name]:g}."
    if kind == "literal_error":
        return f"params key '{where}' = {value!r} is not allowed; choose one of {ctx['expected']}."
    if kind == "finite_number":
        return f"params key '{where}' = {value!r} is not a finite number; write a finite value (not .inf or .nan)."
    if kind == "too_short" and ctx.get("min_length") == 1:
        return f"params key '{where}' = {value!r} must not be empty: list at least one entry."
    if kind in ("too_short", "too_long"):
        count = ctx.get("min_length", ctx.get("max_length"))
        return f"params key '{where}' = {list(value)!r} must have {count} entries."
    if kind == "multiple_of":
        step = ctx["multiple_of"]
        return (f"params key '{where}' = {value!r} is not a size the networks accept: it must be a multiple of "
                f"{step} (ResNet downsamples 5 times), e.g. {max(step, round(value / step) * step)}.")
    if kind == "value_error" and isinstance(ctx.get("error"), ParamsError):
        return str(ctx["error"])
    if kind == "value_error":
        return f"params key '{where}' = {value!r} is invalid: {ctx['error']}."
    return f"params key '{where}' = {value!r} is invalid: {err['msg']}."


def params_error(err: pydantic.ValidationError, root: type, key: str) -> ParamsError:
    """pydantic's error list as one ParamsError: unknown keys first, then missing ones, then bad values."""
    errors = err.errors(include_url=False)
    locs = [e["loc"] for e in errors]
    # An entry that failed also fails its container's length check "after validation"; report the entry.
    errors = [e for e in errors if not any(len(o) > len(e["loc"]) and o[:len(e["loc"])] == e["loc"] for o in locs)]
    unknown: dict[tuple, list[str]] = {}
    missing: dict[tuple, list[str]] = {}
    rest = []
    for e in errors:
        group = unknown if e["type"] == "unexpected_keyword_argument" else missing if e["type"] == "missing" else None
        if group is None:
            rest.append(_problem(key, e))
        else:
            group.setdefault(e["loc"][:-1], []).append(str(e["loc"][-1]))
    lines = [_unknown(root, key, p, n) for p, n in unknown.items()] + [_missing(key, p, n) for p, n in missing.items()]
    lines += rest
    more = f" ({len(lines) - 5} more problems after these.)" if len(lines) > 5 else ""
    return ParamsError(" ".join(lines[:5]) + more)


@functools.cache
def _adapter(cls: type) -> pydantic.TypeAdapter:
    return pydantic.TypeAdapter(cls)


def parse_dataclass(cls: type, raw: Any, key: str) -> Any:
    """Parse a mapping into dataclass `cls`; a bad, unknown or missing key raises ParamsError under `key`."""
    try:
        return _adapter(cls).validate_python(raw)
    except pydantic.ValidationError as err:
        raise params_error(err, cls, key) from None


# ----------------------------------------------------------------------------------------------------------
# Rules that span keys (run by Params.__post_init__ once every section parsed)


def _check_entry(p: Params, key: str, run: RunSpec | DayRunSpec, name: str, canonical: str, form: str) -> None:
    """A run-table entry trains on a dataset of dag.train_datasets, at a seed other than train.seed (tag ''
    is that seed's plain-named run), under the name both runners derive its stage and paths from."""
    if run.dataset not in p.dag.train_datasets:
        raise ParamsError(f"{key}.dataset' = {run.dataset!r} is not in dag.train_datasets "
                          f"{list(p.dag.train_datasets)} (it has no day model); add it there or drop the run.")
    if tag_seed(run.tag) == p.train.seed:
        raise ParamsError(f"{key}.tag' = {run.tag!r} repeats train.seed = {p.train.seed}: the plain-named "
                          f"run (tag '') trains with that seed already; choose another replicate seed.")
    if name != canonical:
        raise ParamsError(f"{key}' must be named '{canonical}' ({form}): Snakemake derives its stage names and "
                          f"paths from those, DVC from the name.")


def _check_runs(p: Params) -> None:
    """Run tables name defined variants on trained datasets, under the names both runners give their stages;
    a replicate's seed is not train.seed (that is the plain-named run)."""
    for table, variants in (("sa_runs", p.train_sa.variants), ("ra_runs", p.train_ra.variants)):
        for name, run in getattr(p.dag, table).items():
            key = f"params key 'dag.{table}.{name}"
            if run.variant not in variants:
                raise ParamsError(f"{key}.variant' = {run.variant!r} is not a defined variant; choose one of "
                                  f"{sorted(variants)}.")
            _check_entry(p, key, run, name, f"{run.dataset}-{run.variant}{run.tag}", "<dataset>-<variant><tag>")
    names = [*p.train_sa.variants, *p.train_ra.variants, "day"]
    shared = sorted({n for n in names if names.count(n) > 1})
    if shared:
        raise ParamsError(f"variant name(s) {shared} are used twice: SA and RA variants and the day model all write "
                          f"models/<dataset>/<name>; rename them in train_sa.variants / train_ra.variants.")


def _check_day_runs(p: Params) -> None:
    """Day-model trainings as the other run tables, plus one plain day model per trained dataset."""
    for name, run in p.dag.day_runs.items():
        _check_entry(p, f"params key 'dag.day_runs.{name}", run, name, f"{run.dataset}{run.tag}", "<dataset><tag>")
    plain = {r.dataset for r in p.dag.day_runs.values() if not r.tag}
    lacking = [ds for ds in p.dag.train_datasets if ds not in plain]
    if lacking:
        raise ParamsError(f"params key 'dag.day_runs' lacks the day model of {lacking} (every dataset of "
                          f"dag.train_datasets has one): add e.g. '{lacking[0]}: {{dataset: {lacking[0]}, tag: \"\"}}'.")


def _check_evals(p: Params) -> None:
    """Each evaluation reads a trained run and is named <test>-<models>-<run>-<frames><tag>, as both runners
    need."""
    dag = p.dag
    trained = {(r.dataset, r.variant, r.tag) for r in (*dag.sa_runs.values(), *dag.ra_runs.values())}
    trained |= {(r.dataset, "day", r.tag) for r in dag.day_runs.values()}
    for name, ev in dag.evals.items():
        key = f"params key 'dag.evals.{name}"
        if ev.test not in dag.datasets:
            raise ParamsError(f"{key}.test' = {ev.test!r} is not in dag.datasets {list(dag.datasets)}.")
        if (ev.models, ev.run, ev.tag) not in trained:
            runs = sorted(f"{r}{t}" for ds, r, t in trained if ds == ev.models)
            tagged = f" with tag {ev.tag!r}" if ev.tag else ""
            raise ParamsError(f"{key}.run' = {ev.run!r}{tagged} is not a trained run on {ev.models!r}; choose one "
                              f"of {runs} (run + tag, from dag.day_runs / dag.sa_runs / dag.ra_runs).")
        canonical = f"{ev.test}-{ev.models}-{ev.run}-{ev.frames}{ev.tag}"
        if name != canonical:
            raise ParamsError(f"{key}' must be named '{canonical}' (<test>-<models>-<run>-<frames><tag>): "
                              f"Snakemake finds an evaluation by that name and both runners name its metrics "
                              f"file after it.")


def _check_datasets(p: Params) -> None:
    """Every dataset the DAG reads has its entry in each per-dataset table."""
    if not set(p.dag.train_datasets) <= set(p.dag.datasets):
        raise ParamsError(f"params key 'dag.train_datasets' = {list(p.dag.train_datasets)} must be a subset of "
                          f"dag.datasets = {list(p.dag.datasets)}.")
    tables = {"split.fractions": p.split.fractions, "evaluate.caps": p.evaluate.caps,
              "evaluate.protocols": p.evaluate.protocols,
              **({"world.presets": p.world.presets} if p.data.source == "procedural" else {"data.roots": p.data.roots})}
    for key, table in tables.items():
        absent = [ds for ds in p.dag.datasets if ds not in table]
        if absent:
            raise ParamsError(f"params key '{key}' has no entry for {absent}, which dag.datasets lists; add one "
                              f"(see the other datasets' entries in params.yaml).")
    for ds in p.dag.baselines:
        if ds not in p.dag.datasets:
            raise ParamsError(f"params key 'dag.baselines.{ds}': the dataset must be in dag.datasets.")


def _check_adaptation(p: Params) -> None:
    """RA starts from an SA run on every trained dataset; SA only mixes conditions `pair` makes."""
    init = p.train_ra.init_from
    if init not in p.train_sa.variants:
        raise ParamsError(f"params key 'train_ra.init_from' = {init!r}; choose one of {sorted(p.train_sa.variants)}.")
    for ds in p.dag.train_datasets:
        if f"{ds}-{init}" not in p.dag.sa_runs:
            raise ParamsError(f"params key 'dag.sa_runs' lacks '{ds}-{init}': the prior, figures and RA stages of "
                              f"{ds!r} read that SA model (train_ra.init_from = {init!r}); add the run.")
    for name, run in p.dag.ra_runs.items():
        start = f"{run.dataset}-{init}{run.tag}"
        if start not in p.dag.sa_runs:
            raise ParamsError(f"params key 'dag.ra_runs.{name}' starts from SA run '{start}' (train_ra.init_from "
                              f"= {init!r} at its seed tag {run.tag!r}), which dag.sa_runs lacks; add it "
                              f"(`syn2real params seeds` writes replicate entries in pairs).")
    unmade = sorted(c for c, share in p.train_sa.mix.items() if share > 0 and c != "day" and c not in p.pair.conditions)
    if unmade:
        raise ParamsError(f"params key 'train_sa.mix' gives {unmade} a share, but pair.conditions = "
                          f"{list(p.pair.conditions)} makes no synthetic {unmade} images; add them to "
                          f"pair.conditions or set their share to 0.0.")


def _check_init(m: ModelParams) -> None:
    """`model.init` and `model.pretrained_path` say the same thing (nothing is ignored silently)."""
    if m.init == "imagenet" and m.pretrained_path is None:
        raise ParamsError(f"params key 'model.init' = 'imagenet' needs model.pretrained_path, the ImageNet file; "
                          f"{imagenet_origin(m.num_layers)} Set model.pretrained_path to where you put it, or set "
                          f"model.init: random.")
    if m.init == "random" and m.pretrained_path is not None:
        raise ParamsError(f"params key 'model.pretrained_path' = {m.pretrained_path!r} would be ignored: model.init "
                          f"is 'random'. Set model.init: imagenet to start from that file, or "
                          f"model.pretrained_path: null.")


def imagenet_origin(num_layers: int) -> str:
    """Where the ImageNet ResNet file comes from (for messages)."""
    file = IMAGENET_FILES[num_layers]
    return (f"it is torchvision's published ImageNet ResNet-{num_layers} weights {file} ({IMAGENET_URL}{file}, "
            f"torchvision.models.ResNet{num_layers}_Weights.IMAGENET1K_V1); ImageNet weights are never "
            f"downloaded here: download the file once yourself (`python -c \"import torchvision; "
            f"torchvision.models.resnet{num_layers}(weights='IMAGENET1K_V1')\"` saves it in "
            f"~/.cache/torch/hub/checkpoints/).")


def imagenet_missing(path: str | Path, num_layers: int) -> str:
    """The message for `model.init: imagenet` whose file is not there."""
    return (f"model.init is 'imagenet' but model.pretrained_path '{path}' does not exist; "
            f"{imagenet_origin(num_layers)} Put it at that path, or set model.init: random and "
            f"model.pretrained_path: null to start from random weights.")


def _cross_checks(p: Params) -> None:
    _check_datasets(p)
    _check_runs(p)
    _check_day_runs(p)
    _check_evals(p)
    _check_adaptation(p)
    _check_init(p.model)


# ----------------------------------------------------------------------------------------------------------
# Files


# Run tables a profile replaces whole: merging them key by key could only ever add runs, never drop one.
REPLACED_WHOLE = frozenset({"dag.sa_runs", "dag.ra_runs", "dag.day_runs", "dag.evals", "dag.baselines"})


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


def parse_params(raw: Mapping[str, Any]) -> Params:
    """The typed :class:`Params` of a raw params mapping (every section and every cross-key rule checked)."""
    if not isinstance(raw, Mapping):
        raise ParamsError(f"params must be a mapping of sections, got {type(raw).__name__}.")
    return parse_dataclass(Params, dict(raw), "")


def validate_all(raw: Mapping[str, Any]) -> dict[str, Any]:
    """Parse every section; unknown top-level sections are errors too. Returns {section: dataclass}."""
    return parse_params(raw).sections()


def load(path: str | Path = "params.yaml") -> Params:
    """Read and validate the whole params file as one typed :class:`Params`."""
    return parse_params(read_yaml(path))


def load_params(path: str | Path = "params.yaml") -> dict[str, Any]:
    """Read and validate the whole params file; returns {section: dataclass}."""
    return load(path).sections()


def load_section(name: str, path: str | Path = "params.yaml") -> Any:
    """Validate the whole file (so no typo anywhere goes unnoticed) and return one section."""
    return load_params(path)[name]


def missing_files(p: Params) -> list[str]:
    """Files the params promise that are not there (checked by `syn2real params check`, not by every stage)."""
    m = p.model
    if m.init == "imagenet" and m.pretrained_path is not None and not Path(m.pretrained_path).is_file():
        return [imagenet_missing(m.pretrained_path, m.num_layers)]
    return []


def params_schema() -> dict[str, Any]:
    """The JSON schema of params.yaml (types, choices, bounds; not the cross-key rules) for Snakemake's
    `validate()`; rendered from the dataclasses above."""
    schema = pydantic.TypeAdapter(Params).json_schema()
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$comment": "Generated from src/syn2real/config.py by `syn2real params schema`; do not edit.", **schema}
