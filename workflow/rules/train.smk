# train_day -> train_sa@variant -> prior -> train_ra@variant. Training rules take every core: torch uses
# them all, and two trainings side by side would only slow each other down.

TRAIN_CODE = ["src/syn2real/models", "src/syn2real/losses", "src/syn2real/train", "src/syn2real/data",
              "src/syn2real/geometry.py"]


rule train_day:
    message: "Daytime Manydepth model on {wildcards.dataset}"
    input:
        index="data/index/{dataset}",
        code=TRAIN_CODE + ["src/syn2real/evaluation", "src/syn2real/stages/train_day.py"],
    output:
        weights=directory("models/{dataset}/day"),
        curves="reports/plots/{dataset}/day.tsv",
    params:
        tracked=tracked("train_day"),
    log:
        "logs/train_day/{dataset}.log",
    threads: workflow.cores
    resources:
        gpu=1,
    wildcard_constraints:
        dataset=one_of(RUNS["train_datasets"]),
    shell:
        "syn2real train_day --dataset {wildcards.dataset} --index {input.index} --out {output.weights}"
        " --plots {output.curves} 2>&1 | tee {log}"


rule train_sa:
    message: "Synthetic adaptation {wildcards.variant} on {wildcards.dataset}"
    input:
        index="data/index/{dataset}",
        paired="data/paired/{dataset}",
        day="models/{dataset}/day",
        code=TRAIN_CODE + ["src/syn2real/stages/train_sa.py"],
    output:
        weights=directory("models/{dataset}/{variant}"),
        curves="reports/plots/{dataset}/{variant}.tsv",
    params:
        tracked=tracked("train_sa"),
    log:
        "logs/train_sa/{dataset}-{variant}.log",
    threads: workflow.cores
    resources:
        gpu=1,
    wildcard_constraints:
        dataset=one_of(RUNS["train_datasets"]),
        variant=one_of(SA_VARIANTS),
    shell:
        "syn2real train_sa --variant {wildcards.variant} --dataset {wildcards.dataset} --index {input.index}"
        " --paired {input.paired} --day {input.day} --out {output.weights} --plots {output.curves} 2>&1 | tee {log}"


rule prior:
    message: "Daytime depth distribution for {wildcards.dataset}"
    input:
        index="data/index/{dataset}",
        day="models/{dataset}/day",
        sa="models/{dataset}/" + INIT_FROM,
        code=["src/syn2real/losses", "src/syn2real/stages/prior.py"],
    output:
        prior=directory("data/prior/{dataset}"),
        figure=report("reports/figures/depth_distributions_{dataset}.png", caption="../report/distributions.rst",
                      category="Figures", subcategory="{dataset}"),
    params:
        tracked=tracked("prior"),
    log:
        "logs/prior/{dataset}.log",
    threads: workflow.cores  # same torch thread count as under DVC, so outputs match bit for bit
    wildcard_constraints:
        dataset=one_of(RUNS["train_datasets"]),
    shell:
        "syn2real prior --dataset {wildcards.dataset} --index {input.index} --day {input.day} --sa {input.sa}"
        " --out {output.prior} --figure {output.figure} 2>&1 | tee {log}"


rule train_ra:
    message: "Real adaptation {wildcards.variant} on {wildcards.dataset}"
    input:
        index="data/index/{dataset}",
        day="models/{dataset}/day",
        sa="models/{dataset}/" + INIT_FROM,
        prior="data/prior/{dataset}",
        code=TRAIN_CODE + ["src/syn2real/stages/train_ra.py"],
    output:
        weights=directory("models/{dataset}/{variant}"),
        curves="reports/plots/{dataset}/{variant}.tsv",
    params:
        tracked=tracked("train_ra"),
    log:
        "logs/train_ra/{dataset}-{variant}.log",
    threads: workflow.cores
    resources:
        gpu=1,
    wildcard_constraints:
        dataset=one_of(RUNS["train_datasets"]),
        variant=one_of(RA_VARIANTS),
    shell:
        "syn2real train_ra --variant {wildcards.variant} --dataset {wildcards.dataset} --index {input.index}"
        " --day {input.day} --sa {input.sa} --prior {input.prior}/dist_day.tsv --out {output.weights}"
        " --plots {output.curves} 2>&1 | tee {log}"


rule figures:
    message: "Synthetic-vs-real gap and consistency maps ({wildcards.dataset})"
    input:
        raw="data/raw/{dataset}",
        index="data/index/{dataset}",
        day="models/{dataset}/day",
        sa="models/{dataset}/" + INIT_FROM,
        code=["src/syn2real/stages/figures.py", "src/syn2real/report/analysis.py", "src/syn2real/augment",
              "src/syn2real/evaluation", "src/syn2real/losses/reweight.py"],
    output:
        gap="reports/metrics/{dataset}/gap.json",
        gap_figure=report("reports/figures/{dataset}/synthetic_vs_real.png", caption="../report/gap.rst",
                          category="Figures", subcategory="{dataset}"),
        maps=report("reports/figures/{dataset}/consistency_maps.png", caption="../report/consistency.rst",
                    category="Figures", subcategory="{dataset}"),
    params:
        tracked=tracked("figures"),
    log:
        "logs/figures/{dataset}.log",
    threads: workflow.cores  # same torch thread count as under DVC, so outputs match bit for bit
    wildcard_constraints:
        dataset=one_of(RUNS["train_datasets"]),
    shell:
        "syn2real figures --dataset {wildcards.dataset} --raw {input.raw} --index {input.index} --day {input.day}"
        " --sa {input.sa} --out-dir reports/figures/{wildcards.dataset} --gap {output.gap} 2>&1 | tee {log}"
