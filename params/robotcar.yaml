# Paper-scale Oxford RobotCar profile (CVPR 2025 paper, Sec. 4.1; md4all precomputed layout). Override file,
# merged over params.yaml key by key; the dag run tables (sa_runs, ra_runs, day_runs, evals) are replaced whole.
# No seed replicates at paper scale (each doubles the adaptation's GPU time); after `params use`, add them
# with `syn2real params seeds 2 --runs <plain run names>`.
#   syn2real params use params/robotcar.yaml --set data.roots.robotcar=/data/robotcar
# Folder layout and the md4all precomputation steps: docs/datasets.md.
dag:
  train_datasets: [robotcar]                  # only RobotCar is trained in this profile
  datasets: [robotcar]                        # day (2014-12-09) and night (2014-12-16) traversals
  baselines: {robotcar: test}                 # constant and untrained reference predictors on the test split
  day_runs: {robotcar: {dataset: robotcar, tag: ""}}   # the day model only; no replicates
  sa_runs:                                    # the paper's RobotCar SA variants
    robotcar-sa-ld: {dataset: robotcar, variant: sa-ld, tag: ""}
    robotcar-sa-cv: {dataset: robotcar, variant: sa-cv, tag: ""}
  ra_runs:                                    # the paper's RobotCar RA method
    robotcar-ra-full: {dataset: robotcar, variant: ra-full, tag: ""}
  evals:                                      # Table 2 (RobotCar test, 50 m cap)
    robotcar-robotcar-day-mono: {test: robotcar, split: test, models: robotcar, run: day, frames: mono, tag: ""}
    robotcar-robotcar-day-single: {test: robotcar, split: test, models: robotcar, run: day, frames: single, tag: ""}
    robotcar-robotcar-sa-ld-single: {test: robotcar, split: test, models: robotcar, run: sa-ld, frames: single, tag: ""}
    robotcar-robotcar-sa-cv-single: {test: robotcar, split: test, models: robotcar, run: sa-cv, frames: single, tag: ""}
    robotcar-robotcar-ra-full-single: {test: robotcar, split: test, models: robotcar, run: ra-full, frames: single, tag: ""}
data:
  source: real                 # read RobotCar in place (data.roots.robotcar); the embedded world is unused
  height: 320                  # network input 320x544: top-left 1280x768 crop, resized with LANCZOS
  width: 544
pair:
  translator: external         # md4all's ForkGAN day->night translations, as the paper
  external_root: translated    # <root>/translated/night/<scene>/stereo/left/<ts>.png (pre-cropped)
  conditions: [night]          # RobotCar has no rain: md4all translates day -> night only
model:
  # ImageNet ResNet-18 encoders, as the paper: where the file comes from is in params/nuscenes.yaml.
  init: imagenet
  pretrained_path: data/external/imagenet/resnet18-f37072fd.pth
  num_depth_bins: 96           # paper: 96 cost-volume bins on RobotCar
  hl_num_bins: 64              # high-level volume bins distilled by L_cv (authors' code: 64)
train:
  batch_size: 12               # paper: 12 (global; split across train.devices by DDP)
  lr: 1.0e-4                   # paper: Adam 1e-4
  step_size: 5                 # halved every 5 epochs
  gamma: 0.5
  num_workers: 8               # PNG decoding + crop + LANCZOS resize of 1280x960 frames
train_day:
  warp_pose: predicted            # Manydepth: the pose net warps; the velocity loss gives metric scale
  init_depth: null                # Manydepth initialisation (ImageNet encoder, long schedule)
  epochs: 20                   # paper / md4all: 20 epochs
  lr: 1.0e-4                   # paper: 1e-4 for every stage (md4all's own baseline used 2e-4)
  freeze_teacher_epoch: 15     # Manydepth's default for a 20-epoch schedule
train_sa:
  epochs: 20                   # paper: 20 epochs of synthetic adaptation
  mix: {day: 0.5, night: 0.5, rain: 0.0}   # no rain on RobotCar (md4all: night translation p = 0.5)
train_ra:
  epochs: 10                   # paper: 10 epochs of real adaptation
  # The paper's constant lr (its StepLR only): the embedded default's warm-up and decay were chosen on the
  # embedded world's val for its 92-step RA, not for 10 paper-scale epochs.
  schedule: {warmup_steps: 0, decay_share: 0.0, decay_to: 1.0}
evaluate:
  num_workers: 8               # loading 768x1280 GT maps
