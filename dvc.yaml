# The syn2real DAG for DVC. The Snakefile (workflow/rules/*.smk) declares the same stages with the same
# commands, deps, outs and params keys; tests/test_dag_parity.py fails on any drift. Run lists come from the
# `dag:` section of params.yaml. Commands and artifacts are described in docs/contracts.md.
#
# The stages after `split` read raw frames only through the index, whose meta.json carries the digest of every
# file of data/raw/<ds> (`raw_sha256`), so data/index/<ds> stands for data/raw/<ds> as their dependency: a
# changed raw file reruns split and, through the changed index, them. Listing data/raw/<ds> in each of them
# made a no-op `dvc repro` hash-check 65 000 files; only split and the figure stages, which open data/raw
# themselves, list it.

stages:
  generate:
    foreach: ${dag.datasets}
    do:
      cmd: syn2real generate --dataset ${item} --out data/raw/${item}
      deps:
        - src/syn2real/world
        - src/syn2real/stages/generate.py
      params:
        - world.seed
        - world.fps
        - world.oracle_frames
        - world.physics
        - world.presets.${item}
        - data.source
        - data.roots.${item}
      outs:
        - data/raw/${item}

  world_figure:
    cmd: syn2real world_figure --raw data/raw --out reports/figures/world_samples.png
    deps:
      - data/raw
      - src/syn2real/stages/world_figure.py
    outs:
      - reports/figures/world_samples.png

  split:
    foreach: ${dag.datasets}
    do:
      cmd: syn2real split --dataset ${item} --raw data/raw/${item} --out data/index/${item}
      deps:
        - data/raw/${item}
        - src/syn2real/data
        - src/syn2real/stages/split.py
      params:
        - split.seed
        - split.min_speed_mps
        - split.fractions.${item}
        - data.source
      outs:
        - data/index/${item}

  pair:
    foreach: ${dag.train_datasets}
    do:
      cmd: syn2real pair --dataset ${item} --index data/index/${item} --out data/paired/${item}
      deps:
        - data/index/${item}
        - src/syn2real/augment
        - src/syn2real/stages/pair.py
      params:
        - pair
        - data.height
        - data.width
      outs:
        - data/paired/${item}

  train_day:
    foreach: ${dag.train_datasets}
    do:
      cmd: >-
        syn2real train_day --dataset ${item} --index data/index/${item} --out models/${item}/day
        --plots reports/plots/${item}/day.tsv
      deps:
        - data/index/${item}
        - src/syn2real/models
        - src/syn2real/losses
        - src/syn2real/train
        - src/syn2real/data
        - src/syn2real/geometry.py
        - src/syn2real/evaluation
        - src/syn2real/stages/train_day.py
      params:
        - model
        - train
        - train_day
        - data
        - evaluate.min_depth
        - evaluate.caps.${item}
        - evaluate.clamp_max
        - evaluate.precision
        - evaluate.batch_size
      outs:
        - models/${item}/day
      plots:
        - reports/plots/${item}/day.tsv:
            cache: false
            x: step

  train_sa:
    foreach: ${dag.sa_runs}
    do:
      cmd: >-
        syn2real train_sa --variant ${item.variant} --dataset ${item.dataset} --index data/index/${item.dataset}
        --paired data/paired/${item.dataset} --day models/${item.dataset}/day --out models/${item.dataset}/${item.variant}
        --plots reports/plots/${item.dataset}/${item.variant}.tsv
      deps:
        - data/index/${item.dataset}
        - data/paired/${item.dataset}
        - models/${item.dataset}/day
        - src/syn2real/models
        - src/syn2real/losses
        - src/syn2real/train
        - src/syn2real/data
        - src/syn2real/geometry.py
        - src/syn2real/stages/train_sa.py
      params:
        - model
        - train
        - data
        - train_sa.epochs
        - train_sa.mix
        - train_sa.cv_edge_mask
        - train_sa.static_camera_p
        - train_sa.zero_pose_p
        - train_sa.variants.${item.variant}
      outs:
        - models/${item.dataset}/${item.variant}
      plots:
        - reports/plots/${item.dataset}/${item.variant}.tsv:
            cache: false
            x: step

  prior:
    foreach: ${dag.train_datasets}
    do:
      cmd: >-
        syn2real prior --dataset ${item} --index data/index/${item} --day models/${item}/day
        --sa models/${item}/${train_ra.init_from} --out data/prior/${item}
        --figure reports/figures/depth_distributions_${item}.png
      deps:
        - data/index/${item}
        - models/${item}/day
        - models/${item}/${train_ra.init_from}
        - src/syn2real/losses
        - src/syn2real/stages/prior.py
      params:
        - prior
        - data
        - model
        - train.precision
      outs:
        - data/prior/${item}
        - reports/figures/depth_distributions_${item}.png

  figures:
    foreach: ${dag.train_datasets}
    do:
      cmd: >-
        syn2real figures --dataset ${item} --raw data/raw/${item} --index data/index/${item}
        --day models/${item}/day --sa models/${item}/${train_ra.init_from} --out-dir reports/figures/${item}
        --gap reports/metrics/${item}/gap.json
      deps:
        - data/raw/${item}
        - data/index/${item}
        - models/${item}/day
        - models/${item}/${train_ra.init_from}
        - src/syn2real/stages/figures.py
        - src/syn2real/report/analysis.py
        - src/syn2real/augment
        - src/syn2real/evaluation
        - src/syn2real/losses/reweight.py
      params:
        - pair
        - data.height
        - data.width
        - model
        - evaluate.min_depth
        - evaluate.caps.${item}
        - evaluate.clamp_max
        - evaluate.protocols.${item}
        - evaluate.precision
        - train_ra.beta
        - train_ra.denominator
        - train_ra.init_from
      metrics:
        - reports/metrics/${item}/gap.json:
            cache: false
      outs:
        - reports/figures/${item}/synthetic_vs_real.png
        - reports/figures/${item}/consistency_maps.png

  train_ra:
    foreach: ${dag.ra_runs}
    do:
      cmd: >-
        syn2real train_ra --variant ${item.variant} --dataset ${item.dataset} --index data/index/${item.dataset}
        --day models/${item.dataset}/day --sa models/${item.dataset}/${train_ra.init_from}
        --prior data/prior/${item.dataset}/dist_day.tsv --out models/${item.dataset}/${item.variant}
        --plots reports/plots/${item.dataset}/${item.variant}.tsv
      deps:
        - data/index/${item.dataset}
        - models/${item.dataset}/day
        - models/${item.dataset}/${train_ra.init_from}
        - data/prior/${item.dataset}
        - src/syn2real/models
        - src/syn2real/losses
        - src/syn2real/train
        - src/syn2real/data
        - src/syn2real/geometry.py
        - src/syn2real/stages/train_ra.py
      params:
        - model
        - train
        - data
        - train_ra.epochs
        - train_ra.init_from
        - train_ra.beta
        - train_ra.epsilon
        - train_ra.denominator
        - train_ra.kl_weight
        - train_ra.kl_direction
        - train_ra.gan_weight
        - train_ra.static_camera_p
        - train_ra.zero_pose_p
        - train_ra.batch_norm
        - train_ra.variants.${item.variant}
        - train_sa.cv_edge_mask
        - prior
      outs:
        - models/${item.dataset}/${item.variant}
      plots:
        - reports/plots/${item.dataset}/${item.variant}.tsv:
            cache: false
            x: step

  evaluate:
    foreach: ${dag.evals}
    do:
      cmd: >-
        syn2real evaluate --test ${item.test} --split ${item.split} --weights models/${item.models}/${item.run}
        --frames ${item.frames} --out reports/metrics/${item.test}/${item.models}-${item.run}-${item.frames}.json
      deps:
        - data/index/${item.test}
        - models/${item.models}/${item.run}
        - src/syn2real/evaluation
        - src/syn2real/stages/evaluate.py
      params:
        - evaluate.min_depth
        - evaluate.caps.${item.test}
        - evaluate.clamp_max
        - evaluate.protocols.${item.test}
        - evaluate.batch_size
        - evaluate.precision
        - evaluate.channels_last
        - evaluate.figure_samples
        - data.height
        - data.width
      metrics:
        - reports/metrics/${item.test}/${item.models}-${item.run}-${item.frames}.json:
            cache: false
      outs:
        - reports/metrics/${item.test}/${item.models}-${item.run}-${item.frames}.tsv
        - reports/metrics/${item.test}/${item.models}-${item.run}-${item.frames}.samples.npz

  # Seed replicates (dag.replicates): the adaptation chain SA -> RA -> evaluate again with --seed, under
  # models/<ds>/<run>-s<seed>, from the one day model and prior (the paper's ablations vary the adaptation of
  # a fixed daytime model). With `seeds: []` these matrices are empty and no such stage exists.
  train_sa_seed:
    matrix:
      dataset: ${dag.replicates.datasets}
      variant: ${dag.replicates.sa_variants}
      seed: ${dag.replicates.seeds}
    cmd: >-
      syn2real train_sa --variant ${item.variant} --dataset ${item.dataset} --index data/index/${item.dataset}
      --paired data/paired/${item.dataset} --day models/${item.dataset}/day
      --out models/${item.dataset}/${item.variant}-s${item.seed}
      --plots reports/plots/${item.dataset}/${item.variant}-s${item.seed}.tsv --seed ${item.seed}
    deps:
      - data/index/${item.dataset}
      - data/paired/${item.dataset}
      - models/${item.dataset}/day
      - src/syn2real/models
      - src/syn2real/losses
      - src/syn2real/train
      - src/syn2real/data
      - src/syn2real/geometry.py
      - src/syn2real/stages/train_sa.py
    params:
      - model
      - train
      - data
      - train_sa.epochs
      - train_sa.mix
      - train_sa.cv_edge_mask
      - train_sa.static_camera_p
      - train_sa.zero_pose_p
      - train_sa.variants.${item.variant}
    outs:
      - models/${item.dataset}/${item.variant}-s${item.seed}
    plots:
      - reports/plots/${item.dataset}/${item.variant}-s${item.seed}.tsv:
          cache: false
          x: step

  train_ra_seed:
    matrix:
      dataset: ${dag.replicates.datasets}
      variant: ${dag.replicates.ra_variants}
      seed: ${dag.replicates.seeds}
    cmd: >-
      syn2real train_ra --variant ${item.variant} --dataset ${item.dataset} --index data/index/${item.dataset}
      --day models/${item.dataset}/day --sa models/${item.dataset}/${train_ra.init_from}-s${item.seed}
      --prior data/prior/${item.dataset}/dist_day.tsv
      --out models/${item.dataset}/${item.variant}-s${item.seed}
      --plots reports/plots/${item.dataset}/${item.variant}-s${item.seed}.tsv --seed ${item.seed}
    deps:
      - data/index/${item.dataset}
      - models/${item.dataset}/day
      - models/${item.dataset}/${train_ra.init_from}-s${item.seed}
      - data/prior/${item.dataset}
      - src/syn2real/models
      - src/syn2real/losses
      - src/syn2real/train
      - src/syn2real/data
      - src/syn2real/geometry.py
      - src/syn2real/stages/train_ra.py
    params:
      - model
      - train
      - data
      - train_ra.epochs
      - train_ra.init_from
      - train_ra.beta
      - train_ra.epsilon
      - train_ra.denominator
      - train_ra.kl_weight
      - train_ra.kl_direction
      - train_ra.gan_weight
      - train_ra.static_camera_p
      - train_ra.zero_pose_p
      - train_ra.batch_norm
      - train_ra.variants.${item.variant}
      - train_sa.cv_edge_mask
      - prior
    outs:
      - models/${item.dataset}/${item.variant}-s${item.seed}
    plots:
      - reports/plots/${item.dataset}/${item.variant}-s${item.seed}.tsv:
          cache: false
          x: step

  evaluate_seed:
    matrix:
      dataset: ${dag.replicates.datasets}
      run: ${dag.replicates.runs}
      frames: ${dag.replicates.frames}
      seed: ${dag.replicates.seeds}
    cmd: >-
      syn2real evaluate --test ${item.dataset} --split default --weights models/${item.dataset}/${item.run}-s${item.seed}
      --frames ${item.frames} --out reports/metrics/${item.dataset}/${item.dataset}-${item.run}-${item.frames}-s${item.seed}.json
    deps:
      - data/index/${item.dataset}
      - models/${item.dataset}/${item.run}-s${item.seed}
      - src/syn2real/evaluation
      - src/syn2real/stages/evaluate.py
    params:
      - evaluate.min_depth
      - evaluate.caps.${item.dataset}
      - evaluate.clamp_max
      - evaluate.protocols.${item.dataset}
      - evaluate.batch_size
      - evaluate.precision
      - evaluate.channels_last
      - evaluate.figure_samples
      - data.height
      - data.width
      - dag.baselines.${item.dataset}
    metrics:
      - reports/metrics/${item.dataset}/${item.dataset}-${item.run}-${item.frames}-s${item.seed}.json:
          cache: false
    outs:
      - reports/metrics/${item.dataset}/${item.dataset}-${item.run}-${item.frames}-s${item.seed}.tsv
      - reports/metrics/${item.dataset}/${item.dataset}-${item.run}-${item.frames}-s${item.seed}.samples.npz

  baselines:
    foreach: ${dag.baselines}
    do:
      cmd:
        - >-
          syn2real evaluate --test ${key} --split ${item} --baseline constant --frames single
          --out reports/metrics/${key}/${key}-constant-single.json
        - >-
          syn2real evaluate --test ${key} --split ${item} --baseline untrained --frames multi
          --out reports/metrics/${key}/${key}-untrained-multi.json
      deps:
        - data/index/${key}
        - src/syn2real/evaluation
        - src/syn2real/models
        - src/syn2real/stages/evaluate.py
      params:
        - evaluate.min_depth
        - evaluate.caps.${key}
        - evaluate.clamp_max
        - evaluate.protocols.${key}
        - evaluate.batch_size
        - evaluate.precision
        - evaluate.channels_last
        - evaluate.figure_samples
        - data.height
        - data.width
        - model
        - train.seed
      metrics:
        - reports/metrics/${key}/${key}-constant-single.json:
            cache: false
        - reports/metrics/${key}/${key}-untrained-multi.json:
            cache: false
      outs:
        - reports/metrics/${key}/${key}-constant-single.tsv
        - reports/metrics/${key}/${key}-constant-single.samples.npz
        - reports/metrics/${key}/${key}-untrained-multi.tsv
        - reports/metrics/${key}/${key}-untrained-multi.samples.npz

  tables:
    cmd: >-
      syn2real tables --metrics reports/metrics --models models --out reports/tables --figures reports/figures
      --calibration
    deps:
      - reports/metrics
      - models
      - src/syn2real/report
      - src/syn2real/stages/tables.py
    params:
      - tables
      - calibration
      - dag
      - data.source
      - train.seed
    outs:
      - reports/tables
      - reports/figures/qualitative.png
