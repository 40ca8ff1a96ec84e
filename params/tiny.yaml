# Tiny profile: every stage of the whole DAG in seconds, for tests and smoke runs.
#   syn2real params use params/tiny.yaml
# Merged over params.yaml key by key; the dag run tables (sa_runs, ra_runs, day_runs, evals, baselines) are replaced whole.
dag:
  train_datasets: [nuscenes]
  datasets: [nuscenes, drivingstereo]
  sa_runs:
    nuscenes-sa-cv: {dataset: nuscenes, variant: sa-cv, tag: ""}
  ra_runs:
    nuscenes-ra-full: {dataset: nuscenes, variant: ra-full, tag: ""}
  baselines: {nuscenes: val}
  day_runs: {nuscenes: {dataset: nuscenes, tag: ""}}
  evals:
    nuscenes-nuscenes-day-mono: {test: nuscenes, split: val, models: nuscenes, run: day, frames: mono, tag: ""}
    nuscenes-nuscenes-day-multi: {test: nuscenes, split: val, models: nuscenes, run: day, frames: multi, tag: ""}
    nuscenes-nuscenes-ra-full-single: {test: nuscenes, split: val, models: nuscenes, run: ra-full, frames: single, tag: ""}
    drivingstereo-nuscenes-ra-full-single: {test: drivingstereo, split: test, models: nuscenes, run: ra-full, frames: single, tag: ""}
world:
  oracle_frames: 2
  presets:
    nuscenes: {scenes: 6, frames_per_scene: 6, height: 64, width: 128, stop_prob: 0.0, conditions: {day: 0.34, rain: 0.33, night: 0.33}}
    robotcar: {scenes: 2, frames_per_scene: 5, height: 64, width: 128}
    drivingstereo: {scenes: 2, frames_per_scene: 4, height: 64, width: 128}
split:
  fractions:
    nuscenes: {train: 0.5, val: 0.5, test: 0.0}
data:
  height: 64
  width: 96
model:
  num_depth_bins: 8
  hl_num_bins: 4
train:
  batch_size: 2
  log_every: 1
  compile_losses: false  # a handful of steps: compiling would take longer than it saves
train_day:
  epochs: 1
  freeze_teacher_epoch: 1
train_sa:
  epochs: 1
train_ra:
  epochs: 1
