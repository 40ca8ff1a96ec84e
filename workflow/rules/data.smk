# generate -> split -> pair, and the world figure.


rule generate:
    message: "Render the embedded world preset {wildcards.dataset}"
    input:
        code=["src/syn2real/world", "src/syn2real/stages/generate.py"],
    output:
        raw=directory("data/raw/{dataset}"),
    params:
        tracked=tracked("generate"),
    log:
        "logs/generate/{dataset}.log",
    wildcard_constraints:
        dataset=one_of(RUNS["datasets"]),
    shell:
        "syn2real generate --dataset {wildcards.dataset} --out {output.raw} 2>&1 | tee {log}"


rule world_figure:
    message: "Grid of presets x conditions"
    input:
        raw=expand("data/raw/{dataset}", dataset=RUNS["datasets"]),
        code="src/syn2real/stages/world_figure.py",
    output:
        figure=report("reports/figures/world_samples.png", caption="../report/world.rst", category="Data"),
    params:
        tracked=tracked("world_figure"),
    log:
        "logs/world_figure.log",
    shell:
        "syn2real world_figure --raw data/raw --out {output.figure} 2>&1 | tee {log}"


rule split:
    message: "Index tables for {wildcards.dataset}"
    input:
        raw="data/raw/{dataset}",
        code=["src/syn2real/data", "src/syn2real/stages/split.py"],
    output:
        index=directory("data/index/{dataset}"),
    params:
        tracked=tracked("split"),
    log:
        "logs/split/{dataset}.log",
    wildcard_constraints:
        dataset=one_of(RUNS["datasets"]),
    shell:
        "syn2real split --dataset {wildcards.dataset} --raw {input.raw} --out {output.index} 2>&1 | tee {log}"


rule pair:
    message: "Synthetic adverse images (Phi_aug) for {wildcards.dataset}"
    input:
        index="data/index/{dataset}",
        code=["src/syn2real/augment", "src/syn2real/stages/pair.py"],
    output:
        paired=directory("data/paired/{dataset}"),
    params:
        tracked=tracked("pair"),
    log:
        "logs/pair/{dataset}.log",
    threads: workflow.cores  # same torch thread count as under DVC, so outputs match bit for bit
    wildcard_constraints:
        dataset=one_of(RUNS["train_datasets"]),
    shell:
        "syn2real pair --dataset {wildcards.dataset} --index {input.index} --out {output.paired} 2>&1 | tee {log}"
