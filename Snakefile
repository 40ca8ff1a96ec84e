# The syn2real DAG for Snakemake, read from dvc.yaml (the one description; src/syn2real/dag.py resolves its
# `${...}`, foreach and matrix): one rule per stage kind, its jobs the stage's instances, with the same
# commands, inputs, outputs and params keys as under DVC. Config is params.yaml, validated before any job
# runs (src/syn2real/config.py); override with `--configfile other.yaml` or `--config key=value`.
# `snakemake --cores 2 tables` reproduces the tables; workflow/profiles/default sets the rerun triggers.
import os
import re

from syn2real import dag
from syn2real.config import ra_variant_view, validate_all

configfile: "params.yaml"
report: "workflow/report/workflow.rst"

PARAMS = dag.typed(config)
SECTIONS = validate_all(PARAMS)  # a typo in params.yaml stops here, before any output is touched
dag.hand_down_overrides(PARAMS, "params.yaml")  # --config / --configfile reach the stage commands too
DVC = dag.load_dvc_yaml(".")
STAGES = dag.resolve(DVC, PARAMS)
PATTERNS = dag.kind_outputs(DVC, PARAMS)

# Cluster resources per stage kind (profiles map them to partitions); training takes one GPU.
RESOURCES = {kind: {"gpu": 1} for kind in ("train_day", "train_sa", "train_ra")}
# Outputs shown in `snakemake --report`: pattern -> (caption, category).
REPORT = {
    "reports/tables": ("tables.rst", "Tables"),
    "reports/figures/qualitative.png": ("qualitative.rst", "Figures"),
    "reports/figures/world_samples.png": ("world.rst", "Data"),
    "reports/figures/{item}/synthetic_vs_real.png": ("gap.rst", "Figures"),
    "reports/figures/{item}/consistency_maps.png": ("consistency.rst", "Figures"),
    "reports/figures/{item}/depth_distributions.png": ("distributions.rst", "Figures"),
}


def output_of(pattern):
    """A directory() for a suffix-less path (a folder output), report() where REPORT names it."""
    out = directory(pattern) if not re.search(r"\.\w+$", pattern) else pattern
    if pattern not in REPORT:
        return out
    caption, category = REPORT[pattern]
    extra = {"patterns": ["{name}.csv"]} if pattern == "reports/tables" else {}
    sub = {"subcategory": "{item}"} if "{item}" in pattern else {}
    return report(out, caption=f"workflow/report/{caption}", category=category, **extra, **sub)


def instance_finder(kind):
    """The resolved stage of a job of `kind`, found by its first output."""
    by_out = {s.outs[0]: s for s in STAGES.values() if s.kind == kind}
    return lambda wc: by_out[PATTERNS[kind][0].format(**wc)]


def constraints(kind):
    """Each wildcard may only take the values this kind's instances give it."""
    names = {n for p in PATTERNS[kind] for n in re.findall(r"{(\w+)}", p)}
    values = {n: set() for n in names}
    for s in (s for s in STAGES.values() if s.kind == kind):
        item = s.item if isinstance(s.item, dict) else {"item": s.item}
        for n in names:
            values[n].add(str(s.name.split("@", 1)[1]) if n == "key" else str(item[n]))
    # a group, so a wildcard whose only value is "" (a plain run's seed tag) matches the empty string
    return {n: "(?:" + "|".join(map(re.escape, sorted(v, key=len, reverse=True))) + ")" for n, v in values.items()}


def tracked(find):
    """The params values a job reads (dotted key -> value), so a changed value reruns exactly its readers."""
    keys = lambda wc: [k for k in find(wc).params if k != dag.WHOLE_FILE]
    return lambda wc: {k: dag.lookup(k, PARAMS) for k in keys(wc)}


def tracked_view(find):
    """A params view job (train_ra_params) is tracked by its content, the values its variant reads: DVC reruns
    every view on any key it lists and skips the unchanged downstream by hash; Snakemake reruns whatever follows
    a rerun job, so it reruns a view only when its content changes. (A rerun prior job still reruns every view
    after it, hence every RA training: Snakemake plans before it runs, DVC compares hashes as it goes.)"""
    def values(wc):
        variant = find(wc).item["variant"]
        return {f"train_ra.variants.{variant}": dag.lookup(f"train_ra.variants.{variant}", PARAMS),
                **ra_variant_view(SECTIONS["train_ra"], variant, SECTIONS["prior"])}
    return values


PRODUCED = {o for s in STAGES.values() for o in s.outs}


def missing_inputs(find):
    """Stage-made inputs of a job that are absent. A params value, so an input removed after the job ran (an
    interrupted `--forcerun` of its producer) reruns the job and hence its producer: Snakemake alone would
    leave a missing intermediate folder missing, as long as the targets after it exist."""
    return lambda wc: sorted(d for d in find(wc).deps if d in PRODUCED and not os.path.exists(d))


for kind, patterns in PATTERNS.items():
    if not any(s.kind == kind for s in STAGES.values()):
        continue  # e.g. no RA run in the dag tables
    find = instance_finder(kind)
    wildcards = list(dict.fromkeys(re.findall(r"{(\w+)}", patterns[0])))  # in path order
    rule:
        name: kind
        input: lambda wc, find=find: find(wc).deps
        output: *[output_of(p) for p in patterns]
        params: cmd=lambda wc, find=find: find(wc).cmd, missing=missing_inputs(find),
                tracked=tracked_view(find) if kind == "train_ra_params" else tracked(find)
        log: f"logs/{kind}/" + "-".join("{%s}" % w for w in wildcards) + ".log" if wildcards else f"logs/{kind}.log"
        conda: "workflow/envs/syn2real.yaml"
        threads: workflow.cores  # the torch thread count of a DVC run, so outputs match bit for bit
        resources: **RESOURCES.get(kind, {})
        wildcard_constraints: **constraints(kind)
        shell: "({params.cmd}) 2>&1 | tee {log}"


rule all:
    default_target: True
    input: [o for s in STAGES.values() for o in s.outs]
