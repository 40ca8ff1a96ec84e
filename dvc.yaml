# The syn2real DAG: the one description of every stage, read by `dvc repro` and by the Snakefile (which makes
# one rule per stage kind from it through src/syn2real/dag.py). Run lists come from the `dag:` section of
# params.yaml; commands and artifacts are described in docs/contracts.md. Adding a stage: its module under
# src/syn2real/stages/ (the CLI finds it by its docstring), its params section, and its entry here.
#
# Every stage depends on check_params, which validates params.yaml before any runner deletes an output and
# writes a constant file (so a valid change reruns only the readers of the changed keys). The stages after
# `split` read raw frames only through the index, whose meta.json carries the digest of every raw file, so
# data/index/<ds> stands for data/raw/<ds> as their dependency (a no-op `dvc repro` then hash-checks far fewer
# files). Each stage is defined once: a seed replicate is one more entry of the dag run tables (seed and tag
# "-s<seed>", written by `syn2real params seeds`), so adding a seed adds stages and changes none; replicate
# chains share the one day model and prior (day-model replicates are comparators only). What
# only some RA variants read (train_ra keys; the prior section and Dist_day for the KL prior) reaches their
# trainings through data/checked/train_ra/<ds>-<variant>/ (stage train_ra_params), as DVC cannot template
# per-variant deps.

stages:
  check_params:
    cmd: syn2real params check --stamp data/checked/params.txt
    deps: [src/syn2real/config.py, src/syn2real/stages/params_tool.py]
    params:
      - params.yaml:
    outs: [data/checked/params.txt]

  generate:
    foreach: "${dag.datasets}"
    do:
      cmd: syn2real generate --dataset ${item} --out data/raw/${item}
      deps: [data/checked/params.txt, src/syn2real/world, src/syn2real/stages/generate.py, src/syn2real/portable.py]
      params: [world.seed, world.fps, world.oracle_frames, world.physics, "world.presets.${item}", data.source,
               "data.roots.${item}"]
      outs: ["data/raw/${item}"]

  world_figure:
    cmd: syn2real world_figure --raw data/raw --out reports/figures/world_samples.png
    deps: [data/checked/params.txt, data/raw, src/syn2real/stages/world_figure.py]
    params: [data.source]
    outs: [reports/figures/world_samples.png]

  split:
    foreach: "${dag.datasets}"
    do:
      cmd: syn2real split --dataset ${item} --raw data/raw/${item} --out data/index/${item}
      deps: [data/checked/params.txt, "data/raw/${item}", src/syn2real/data, src/syn2real/stages/split.py]
      params: [split.seed, split.min_speed_mps, "split.fractions.${item}", data.source]
      outs: ["data/index/${item}"]

  pair:
    foreach: "${dag.train_datasets}"
    do:
      cmd: syn2real pair --dataset ${item} --index data/index/${item} --out data/paired/${item}
      deps: [data/checked/params.txt, "data/index/${item}", src/syn2real/augment, src/syn2real/stages/pair.py,
             src/syn2real/portable.py]
      params: [pair, data.height, data.width]
      outs: ["data/paired/${item}"]

  train_day:
    # The day model of each trained dataset (tag "", models/<ds>/day: every SA / RA chain starts from it) and its
    # seed replicates (dag.day_runs, tag -s<seed>: comparators only, the day-model rows' own training noise).
    foreach: "${dag.day_runs}"
    do:
      cmd: >-
        syn2real train_day --dataset ${item.dataset} --index data/index/${item.dataset}
        --out models/${item.dataset}/day${item.tag} --plots reports/plots/${item.dataset}/day${item.tag}.tsv
        --seed-tag=${item.tag}
      deps: [data/checked/params.txt, "data/index/${item.dataset}", src/syn2real/models, src/syn2real/losses,
             src/syn2real/train, src/syn2real/data, src/syn2real/geometry.py, src/syn2real/evaluation,
             src/syn2real/stages/train_day.py]
      params: [model, train, train_day, data, evaluate.min_depth, "evaluate.caps.${item.dataset}",
               evaluate.clamp_max, evaluate.precision, evaluate.batch_size]
      outs: ["models/${item.dataset}/day${item.tag}", "reports/plots/${item.dataset}/day${item.tag}.tsv": {cache: false}]

  prior:
    foreach: "${dag.train_datasets}"
    do:
      cmd: syn2real prior --dataset ${item} --index data/index/${item} --day models/${item}/day --out data/prior/${item}
      deps: [data/checked/params.txt, "data/index/${item}", "models/${item}/day", src/syn2real/losses,
             src/syn2real/stages/prior.py]
      params: [prior, data, model, train.precision]
      outs: ["data/prior/${item}"]

  train_sa:
    foreach: "${dag.sa_runs}"
    do:
      cmd: >-
        syn2real train_sa --variant ${item.variant} --dataset ${item.dataset} --index data/index/${item.dataset}
        --paired data/paired/${item.dataset} --day models/${item.dataset}/day
        --out models/${item.dataset}/${item.variant}${item.tag} --plots reports/plots/${item.dataset}/${item.variant}${item.tag}.tsv
        --seed-tag=${item.tag}
      deps: [data/checked/params.txt, "data/index/${item.dataset}", "data/paired/${item.dataset}",
             "models/${item.dataset}/day", src/syn2real/models, src/syn2real/losses, src/syn2real/train,
             src/syn2real/data, src/syn2real/geometry.py, src/syn2real/stages/train_sa.py]
      params: [model, train, data, train_sa.epochs, train_sa.mix, train_sa.cv_edge_mask, train_sa.static_camera_p,
               train_sa.zero_pose_p, train_sa.convergence, train_sa.schedule, "train_sa.variants.${item.variant}"]
      outs: ["models/${item.dataset}/${item.variant}${item.tag}",
             "reports/plots/${item.dataset}/${item.variant}${item.tag}.tsv": {cache: false}]

  train_ra_params:  # what only some RA variants read (config.ra_variant_view), one folder per dataset x variant
    matrix: {dataset: "${dag.train_datasets}", variant: "${train_ra.variants}"}
    cmd: >-
      syn2real params view --variant ${item.variant} --prior data/prior/${item.dataset}/dist_day.tsv
      --out data/checked/train_ra/${item.dataset}-${item.variant}
    deps: [data/checked/params.txt, "data/prior/${item.dataset}", src/syn2real/config.py,
           src/syn2real/stages/params_tool.py]
    params: ["train_ra.variants.${item.variant}", train_ra.beta, train_ra.epsilon, train_ra.kl_weight,
             train_ra.kl_direction, train_ra.gan_weight, prior]
    outs: ["data/checked/train_ra/${item.dataset}-${item.variant}"]

  train_ra:
    foreach: "${dag.ra_runs}"
    do:
      cmd: >-
        syn2real train_ra --variant ${item.variant} --dataset ${item.dataset} --index data/index/${item.dataset}
        --day models/${item.dataset}/day --sa models/${item.dataset}/${train_ra.init_from}${item.tag}
        --view data/checked/train_ra/${item.dataset}-${item.variant} --out models/${item.dataset}/${item.variant}${item.tag}
        --plots reports/plots/${item.dataset}/${item.variant}${item.tag}.tsv --seed-tag=${item.tag}
      deps: [data/checked/params.txt, "data/checked/train_ra/${item.dataset}-${item.variant}",
             "data/index/${item.dataset}", "models/${item.dataset}/day",
             "models/${item.dataset}/${train_ra.init_from}${item.tag}", src/syn2real/models, src/syn2real/losses,
             src/syn2real/train, src/syn2real/data, src/syn2real/geometry.py, src/syn2real/stages/train_ra.py]
      params: [model, train, data, train_ra.epochs, train_ra.init_from, train_ra.denominator, train_ra.cd_weight,
               train_ra.cv_weight, train_ra.pose_weight, train_ra.static_camera_p, train_ra.zero_pose_p,
               train_ra.batch_norm, train_ra.convergence, train_ra.schedule, "train_ra.variants.${item.variant}",
               train_sa.cv_edge_mask]
      outs: ["models/${item.dataset}/${item.variant}${item.tag}",
             "reports/plots/${item.dataset}/${item.variant}${item.tag}.tsv": {cache: false}]

  figures:
    foreach: "${dag.train_datasets}"
    do:
      cmd: >-
        syn2real figures --dataset ${item} --raw data/raw/${item} --index data/index/${item}
        --day models/${item}/day --sa models/${item}/${train_ra.init_from} --out-dir reports/figures/${item}
        --gap reports/metrics/${item}/gap.json --distributions reports/figures/${item}/depth_distributions.png
      deps: [data/checked/params.txt, "data/raw/${item}", "data/index/${item}", "models/${item}/day",
             "models/${item}/${train_ra.init_from}", src/syn2real/stages/figures.py, src/syn2real/report,
             src/syn2real/augment, src/syn2real/evaluation, src/syn2real/losses]
      params: [pair, data, model, prior, train.precision, evaluate.min_depth, "evaluate.caps.${item}",
               evaluate.clamp_max, "evaluate.protocols.${item}", evaluate.precision, train_ra.beta,
               train_ra.denominator, train_ra.init_from]
      outs: ["reports/metrics/${item}/gap.json": {cache: false}, "reports/figures/${item}/synthetic_vs_real.png",
             "reports/figures/${item}/consistency_maps.png", "reports/figures/${item}/depth_distributions.png"]

  evaluate:
    foreach: "${dag.evals}"
    do:
      cmd: >-
        syn2real evaluate --test ${item.test} --split ${item.split} --weights models/${item.models}/${item.run}${item.tag}
        --frames ${item.frames} --out reports/metrics/${item.test}/${item.models}-${item.run}-${item.frames}${item.tag}.json
      deps: [data/checked/params.txt, "data/index/${item.test}", "models/${item.models}/${item.run}${item.tag}",
             src/syn2real/evaluation, src/syn2real/stages/evaluate.py]
      params: [evaluate.min_depth, "evaluate.caps.${item.test}", evaluate.clamp_max, "evaluate.protocols.${item.test}",
               evaluate.batch_size, evaluate.precision, evaluate.channels_last,
               evaluate.figure_samples, data.height, data.width]
      outs: ["reports/metrics/${item.test}/${item.models}-${item.run}-${item.frames}${item.tag}.json": {cache: false},
             "reports/metrics/${item.test}/${item.models}-${item.run}-${item.frames}${item.tag}.tsv",
             "reports/metrics/${item.test}/${item.models}-${item.run}-${item.frames}${item.tag}.samples.npz"]

  baselines:
    foreach: "${dag.baselines}"
    do:
      cmd:
        - >-
          syn2real evaluate --test ${key} --split ${item} --baseline constant --frames single
          --out reports/metrics/${key}/${key}-constant-single.json
        - >-
          syn2real evaluate --test ${key} --split ${item} --baseline untrained --frames multi
          --out reports/metrics/${key}/${key}-untrained-multi.json
      deps: [data/checked/params.txt, "data/index/${key}", src/syn2real/evaluation, src/syn2real/models,
             src/syn2real/stages/evaluate.py]
      params: [evaluate.min_depth, "evaluate.caps.${key}", evaluate.clamp_max, "evaluate.protocols.${key}",
               evaluate.batch_size, evaluate.precision, evaluate.channels_last,
               evaluate.figure_samples, data.height, data.width, model, train.seed]
      outs: ["reports/metrics/${key}/${key}-constant-single.json": {cache: false},
             "reports/metrics/${key}/${key}-constant-single.tsv", "reports/metrics/${key}/${key}-constant-single.samples.npz",
             "reports/metrics/${key}/${key}-untrained-multi.json": {cache: false},
             "reports/metrics/${key}/${key}-untrained-multi.tsv", "reports/metrics/${key}/${key}-untrained-multi.samples.npz"]

  tables:
    cmd: >-
      syn2real tables --metrics reports/metrics --models models --out reports/tables --figures reports/figures
      --calibration --headline reports/headline.json
    deps: [data/checked/params.txt, reports/metrics, models, reports/figures/world_samples.png, src/syn2real/report,
           src/syn2real/stages/tables.py]
    params: [tables, calibration, dag, data.source, train.seed]
    outs: [reports/tables, reports/figures/qualitative.png]
    metrics: [reports/headline.json: {cache: false}]

  paper_map:
    cmd: syn2real paper_map --tex docs/reference/paper_equations.tex --src src/syn2real --out docs/paper_map.md
    deps: [data/checked/params.txt, docs/reference/paper_equations.tex, src/syn2real]
    outs: [docs/paper_map.md: {cache: false}]

# Every loss term of every training stage kind, one plot each (`dvc plots show` / `dvc plots diff`).
plots:
  - day_terms:
      title: Day model (train_day), every training term
      x: step
      y: {reports/plots/nuscenes/day.tsv: [loss, photo_multi, photo_mono, smooth_multi, smooth_mono, consistency,
                                           velocity, pose_gt],
          reports/plots/robotcar/day.tsv: [loss, photo_multi, photo_mono, smooth_multi, smooth_mono, consistency,
                                           velocity, pose_gt]}
  - sa_terms:
      title: Synthetic adaptation (train_sa), L_d / L_cv / L_T / L_feat
      x: step
      y: {reports/plots/nuscenes/sa-ld.tsv: [loss, depth, cv, rot, trans, feat],
          reports/plots/nuscenes/sa-feat.tsv: [loss, depth, cv, rot, trans, feat],
          reports/plots/nuscenes/sa-cv.tsv: [loss, depth, cv, rot, trans, feat],
          reports/plots/robotcar/sa-cv.tsv: [loss, depth, cv, rot, trans, feat]}
  - ra_terms:
      title: Real adaptation (train_ra), L_cd / prior / L_cv / L_T
      x: step
      y: {reports/plots/nuscenes/ra-plain.tsv: [loss, cd, prior, cv, rot, trans],
          reports/plots/nuscenes/ra-cr.tsv: [loss, cd, prior, cv, rot, trans],
          reports/plots/nuscenes/ra-full.tsv: [loss, cd, prior, cv, rot, trans],
          reports/plots/nuscenes/ra-gan.tsv: [loss, cd, prior, cv, rot, trans],
          reports/plots/robotcar/ra-full.tsv: [loss, cd, prior, cv, rot, trans]}
