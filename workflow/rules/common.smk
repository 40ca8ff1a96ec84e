# Shared helpers: the params keys each rule tracks (identical to the `params:` lists in dvc.yaml) and
# wildcard constraints built from the `dag:` section. Plain Python, so tests can exec it with a config.
import re

RUNS = config["dag"]
SA_VARIANTS = sorted({r["variant"] for r in RUNS["sa_runs"].values()})
RA_VARIANTS = sorted({r["variant"] for r in RUNS["ra_runs"].values()})
INIT_FROM = config["train_ra"]["init_from"]

TRACKED = {
    "generate": ["world.seed", "world.fps", "world.oracle_frames", "world.physics", "world.presets.{dataset}",
                 "data.source", "data.roots.{dataset}"],
    "world_figure": [],
    "split": ["split.seed", "split.min_speed_mps", "split.fractions.{dataset}", "data.source"],
    "pair": ["pair", "data.height", "data.width"],
    "train_day": ["model", "train", "train_day", "data", "evaluate.min_depth", "evaluate.caps.{dataset}",
                  "evaluate.clamp_max", "evaluate.precision", "evaluate.batch_size"],
    "train_sa": ["model", "train", "data", "train_sa.epochs", "train_sa.mix", "train_sa.cv_edge_mask",
                 "train_sa.static_camera_p", "train_sa.zero_pose_p", "train_sa.variants.{variant}"],
    "prior": ["prior", "data", "model", "train.precision"],
    "train_ra": ["model", "train", "data", "train_ra.epochs", "train_ra.init_from", "train_ra.beta",
                 "train_ra.epsilon", "train_ra.denominator", "train_ra.kl_weight", "train_ra.kl_direction",
                 "train_ra.gan_weight", "train_ra.static_camera_p", "train_ra.zero_pose_p", "train_ra.batch_norm",
                 "train_ra.variants.{variant}", "train_sa.cv_edge_mask", "prior"],
    "evaluate": ["evaluate.min_depth", "evaluate.caps.{test}", "evaluate.clamp_max", "evaluate.protocols.{test}",
                 "evaluate.batch_size", "evaluate.precision", "evaluate.channels_last", "evaluate.figure_samples",
                 "data.height", "data.width"],
    "figures": ["pair", "data.height", "data.width", "model", "evaluate.min_depth", "evaluate.caps.{dataset}",
                "evaluate.clamp_max", "evaluate.protocols.{dataset}", "evaluate.precision", "train_ra.beta",
                "train_ra.denominator", "train_ra.init_from"],
    "baselines": ["evaluate.min_depth", "evaluate.caps.{dataset}", "evaluate.clamp_max",
                  "evaluate.protocols.{dataset}", "evaluate.batch_size", "evaluate.precision",
                  "evaluate.channels_last", "evaluate.figure_samples", "data.height", "data.width", "model",
                  "train.seed"],
    "tables": ["tables", "calibration", "dag", "data.source", "train.seed"],
}
TRACKED["evaluate_seed"] = [k.replace("{test}", "{dataset}") for k in TRACKED["evaluate"]] + ["dag.baselines.{dataset}"]


def lookup_key(dotted):
    node = config
    for part in dotted.split("."):
        node = node[part]
    return node


def tracked(rule_name):
    """Params of a rule as a function of its wildcards, so a changed value triggers a rerun."""

    def values(wildcards):
        return {key.format(**wildcards): lookup_key(key.format(**wildcards)) for key in TRACKED[rule_name]}

    return values


def one_of(names):
    return "|".join(re.escape(n) for n in names)


def runs_of(table, dataset):
    return [r["variant"] for r in RUNS[table].values() if r["dataset"] == dataset]
