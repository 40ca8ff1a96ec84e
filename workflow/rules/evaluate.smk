# evaluate@<test>-<models>-<run>-<frames> over dag.evals, then the tables.

EVALS = RUNS["evals"]


def eval_outputs(ev):
    stem = f"reports/metrics/{ev['test']}/{ev['models']}-{ev['run']}-{ev['frames']}"
    return [stem + ".json", stem + ".tsv", stem + ".samples.npz"]


rule evaluate:
    message: "Evaluate {wildcards.models}/{wildcards.run} ({wildcards.frames}) on {wildcards.test}"
    input:
        index="data/index/{test}",
        weights="models/{models}/{run}",
        code=["src/syn2real/evaluation", "src/syn2real/stages/evaluate.py"],
    output:
        metrics="reports/metrics/{test}/{models}-{run}-{frames}.json",
        per_image="reports/metrics/{test}/{models}-{run}-{frames}.tsv",
        samples="reports/metrics/{test}/{models}-{run}-{frames}.samples.npz",
    params:
        tracked=tracked("evaluate"),
        split=lambda wc: EVALS[f"{wc.test}-{wc.models}-{wc.run}-{wc.frames}"]["split"],
    log:
        "logs/evaluate/{test}-{models}-{run}-{frames}.log",
    threads: workflow.cores  # same torch thread count as under DVC, so outputs match bit for bit
    wildcard_constraints:
        test=one_of(RUNS["datasets"]),
        models=one_of(RUNS["train_datasets"]),
        frames="single|multi|mono",
    shell:
        "syn2real evaluate --test {wildcards.test} --split {params.split} --weights {input.weights}"
        " --frames {wildcards.frames} --out {output.metrics} 2>&1 | tee {log}"


def baseline_outputs(dataset):
    stems = [f"reports/metrics/{dataset}/{dataset}-{b}" for b in ("constant-single", "untrained-multi")]
    return [stem + ext for stem in stems for ext in (".json", ".tsv", ".samples.npz")]


rule baselines:
    message: "Reference predictors (constant, untrained) on {wildcards.dataset}"
    input:
        index="data/index/{dataset}",
        code=["src/syn2real/evaluation", "src/syn2real/models", "src/syn2real/stages/evaluate.py"],
    output:
        constant="reports/metrics/{dataset}/{dataset}-constant-single.json",
        constant_tsv="reports/metrics/{dataset}/{dataset}-constant-single.tsv",
        constant_npz="reports/metrics/{dataset}/{dataset}-constant-single.samples.npz",
        untrained="reports/metrics/{dataset}/{dataset}-untrained-multi.json",
        untrained_tsv="reports/metrics/{dataset}/{dataset}-untrained-multi.tsv",
        untrained_npz="reports/metrics/{dataset}/{dataset}-untrained-multi.samples.npz",
    params:
        tracked=tracked("baselines"),
        split=lambda wc: RUNS["baselines"][wc.dataset],
    log:
        "logs/baselines/{dataset}.log",
    threads: workflow.cores  # same torch thread count as under DVC, so outputs match bit for bit
    wildcard_constraints:
        dataset=one_of(RUNS["baselines"]),
    shell:
        "syn2real evaluate --test {wildcards.dataset} --split {params.split} --baseline constant --frames single"
        " --out {output.constant} 2>&1 | tee {log}"
        " && syn2real evaluate --test {wildcards.dataset} --split {params.split} --baseline untrained"
        " --frames multi --out {output.untrained} 2>&1 | tee -a {log}"


def model_dirs():
    """Every weights folder the DAG trains (dvc.yaml's `models` dep of the tables stage stands for the same):
    the tables read each run's train.json to mark the runs that did not converge."""
    trained = [f"models/{ds}/day" for ds in RUNS["train_datasets"]]
    adapted = [*RUNS["sa_runs"].values(), *RUNS["ra_runs"].values()]
    trained += [f"models/{r['dataset']}/{r['variant']}" for r in adapted]
    rep = RUNS["replicates"]
    return trained + [f"models/{ds}/{variant}-s{seed}" for ds in rep["datasets"]
                      for variant in [*rep["sa_variants"], *rep["ra_variants"]] for seed in rep["seeds"]]


rule tables:
    message: "The paper's tables from our metrics"
    input:
        metrics=[path for ev in EVALS.values() for path in eval_outputs(ev)],
        gaps=expand("reports/metrics/{dataset}/gap.json", dataset=RUNS["train_datasets"]),
        baselines=[path for ds in RUNS["baselines"] for path in baseline_outputs(ds)],
        replicates=replicate_eval_outputs(),
        models=model_dirs(),
        code=["src/syn2real/report", "src/syn2real/stages/tables.py"],
    output:
        tables=report(directory("reports/tables"), patterns=["{name}.csv"], caption="../report/tables.rst",
                      category="Tables"),
        figure=report("reports/figures/qualitative.png", caption="../report/qualitative.rst", category="Figures"),
    params:
        tracked=tracked("tables"),
    log:
        "logs/tables.log",
    threads: workflow.cores  # same torch thread count as under DVC, so outputs match bit for bit
    shell:
        "syn2real tables --metrics reports/metrics --models models --out {output.tables} --figures reports/figures"
        " --calibration 2>&1 | tee {log}"
