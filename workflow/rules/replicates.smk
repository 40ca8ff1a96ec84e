# Seed replicates (dag.replicates): the adaptation chain SA -> RA -> evaluate again with --seed, under
# models/<ds>/<run>-s<seed>, from the one day model and prior. With `seeds: []` no job of these rules is
# ever requested.

REP = RUNS["replicates"]
SEED = r"\d+"


def replicate_eval_outputs():
    """Every metrics file of the replicates (the tables' inputs beside dag.evals)."""
    return [f"reports/metrics/{ds}/{ds}-{run}-{frames}-s{seed}{ext}" for ds in REP["datasets"]
            for run in REP["runs"] for frames in REP["frames"] for seed in REP["seeds"]
            for ext in (".json", ".tsv", ".samples.npz")]


rule train_sa_seed:
    message: "Synthetic adaptation {wildcards.variant} on {wildcards.dataset}, seed {wildcards.seed}"
    input:
        index="data/index/{dataset}",
        paired="data/paired/{dataset}",
        day="models/{dataset}/day",
        code=TRAIN_CODE + ["src/syn2real/stages/train_sa.py"],
    output:
        weights=directory("models/{dataset}/{variant}-s{seed}"),
        curves="reports/plots/{dataset}/{variant}-s{seed}.tsv",
    params:
        tracked=tracked("train_sa"),
    log:
        "logs/train_sa/{dataset}-{variant}-s{seed}.log",
    threads: workflow.cores
    resources:
        gpu=1,
    wildcard_constraints:
        dataset=one_of(REP["datasets"]),
        variant=one_of(REP["sa_variants"]),
        seed=SEED,
    shell:
        "syn2real train_sa --variant {wildcards.variant} --dataset {wildcards.dataset} --index {input.index}"
        " --paired {input.paired} --day {input.day} --out {output.weights} --plots {output.curves}"
        " --seed {wildcards.seed} 2>&1 | tee {log}"


rule train_ra_seed:
    message: "Real adaptation {wildcards.variant} on {wildcards.dataset}, seed {wildcards.seed}"
    input:
        index="data/index/{dataset}",
        day="models/{dataset}/day",
        sa="models/{dataset}/" + INIT_FROM + "-s{seed}",
        prior="data/prior/{dataset}",
        code=TRAIN_CODE + ["src/syn2real/stages/train_ra.py"],
    output:
        weights=directory("models/{dataset}/{variant}-s{seed}"),
        curves="reports/plots/{dataset}/{variant}-s{seed}.tsv",
    params:
        tracked=tracked("train_ra"),
    log:
        "logs/train_ra/{dataset}-{variant}-s{seed}.log",
    threads: workflow.cores
    resources:
        gpu=1,
    wildcard_constraints:
        dataset=one_of(REP["datasets"]),
        variant=one_of(REP["ra_variants"]),
        seed=SEED,
    shell:
        "syn2real train_ra --variant {wildcards.variant} --dataset {wildcards.dataset} --index {input.index}"
        " --day {input.day} --sa {input.sa} --prior {input.prior}/dist_day.tsv --out {output.weights}"
        " --plots {output.curves} --seed {wildcards.seed} 2>&1 | tee {log}"


rule evaluate_seed:
    message: "Evaluate {wildcards.dataset}/{wildcards.run} seed {wildcards.seed} ({wildcards.frames})"
    input:
        index="data/index/{dataset}",
        weights="models/{dataset}/{run}-s{seed}",
        code=["src/syn2real/evaluation", "src/syn2real/stages/evaluate.py"],
    output:
        metrics="reports/metrics/{dataset}/{dataset}-{run}-{frames}-s{seed}.json",
        per_image="reports/metrics/{dataset}/{dataset}-{run}-{frames}-s{seed}.tsv",
        samples="reports/metrics/{dataset}/{dataset}-{run}-{frames}-s{seed}.samples.npz",
    params:
        tracked=tracked("evaluate_seed"),
    log:
        "logs/evaluate/{dataset}-{run}-{frames}-s{seed}.log",
    threads: workflow.cores  # same torch thread count as under DVC, so outputs match bit for bit
    wildcard_constraints:
        dataset=one_of(REP["datasets"]),
        run=one_of(REP["runs"]),
        frames="single|multi|mono",
        seed=SEED,
    shell:
        "syn2real evaluate --test {wildcards.dataset} --split default --weights {input.weights}"
        " --frames {wildcards.frames} --out {output.metrics} 2>&1 | tee {log}"
