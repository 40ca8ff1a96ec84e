# The syn2real DAG for Snakemake: the same stages, commands, inputs, outputs and params keys as dvc.yaml
# (tests/test_dag_parity.py keeps them identical). Config is the one params.yaml; override with
# `--configfile other.yaml` or `--config key=value`. `snakemake --cores 2 tables` reproduces the tables.

configfile: "params.yaml"
report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/data.smk"
include: "workflow/rules/train.smk"
include: "workflow/rules/replicates.smk"
include: "workflow/rules/evaluate.smk"


rule all:
    default_target: True
    input:
        rules.tables.output,
        rules.world_figure.output,
        expand(rules.figures.output, dataset=RUNS["train_datasets"]),
