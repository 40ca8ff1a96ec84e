# Paper-scale nuScenes profile (CVPR 2025 paper, Sec. 4.1; md4all data protocol). Override file, merged over
# params.yaml key by key; the dag run tables (sa_runs, ra_runs, day_runs, evals) are replaced whole.
# No seed replicates at paper scale (each doubles the adaptation's GPU time); after `params use`, add them
# with `syn2real params seeds 2 --runs <plain run names>`.
#   syn2real params use params/nuscenes.yaml --set data.roots.nuscenes=/data/nuscenes \
#       --set data.roots.drivingstereo=/data/drivingstereo
# Folder layouts and what to download: docs/datasets.md.
dag:
  train_datasets: [nuscenes]                  # only nuScenes is trained in this profile
  datasets: [nuscenes, drivingstereo]         # nuScenes (train + val) and DrivingStereo (zero-shot test)
  baselines: {nuscenes: val}                  # constant and untrained reference predictors on nuScenes val
  day_runs: {nuscenes: {dataset: nuscenes, tag: ""}}   # the day model only; no replicates
  sa_runs:                                    # the paper's nuScenes SA variants (Table 4 ablation)
    nuscenes-sa-ld: {dataset: nuscenes, variant: sa-ld, tag: ""}
    nuscenes-sa-feat: {dataset: nuscenes, variant: sa-feat, tag: ""}
    nuscenes-sa-cv: {dataset: nuscenes, variant: sa-cv, tag: ""}
  ra_runs:                                    # the paper's nuScenes RA variants
    nuscenes-ra-plain: {dataset: nuscenes, variant: ra-plain, tag: ""}
    nuscenes-ra-cr: {dataset: nuscenes, variant: ra-cr, tag: ""}
    nuscenes-ra-full: {dataset: nuscenes, variant: ra-full, tag: ""}
    nuscenes-ra-gan: {dataset: nuscenes, variant: ra-gan, tag: ""}
  evals:                                      # Table 1 (nuScenes val) and Table 3 (DrivingStereo zero-shot)
    nuscenes-nuscenes-day-mono: {test: nuscenes, split: val, models: nuscenes, run: day, frames: mono, tag: ""}
    nuscenes-nuscenes-day-single: {test: nuscenes, split: val, models: nuscenes, run: day, frames: single, tag: ""}
    nuscenes-nuscenes-day-multi: {test: nuscenes, split: val, models: nuscenes, run: day, frames: multi, tag: ""}
    nuscenes-nuscenes-sa-ld-single: {test: nuscenes, split: val, models: nuscenes, run: sa-ld, frames: single, tag: ""}
    nuscenes-nuscenes-sa-ld-multi: {test: nuscenes, split: val, models: nuscenes, run: sa-ld, frames: multi, tag: ""}
    nuscenes-nuscenes-sa-feat-single: {test: nuscenes, split: val, models: nuscenes, run: sa-feat, frames: single, tag: ""}
    nuscenes-nuscenes-sa-feat-multi: {test: nuscenes, split: val, models: nuscenes, run: sa-feat, frames: multi, tag: ""}
    nuscenes-nuscenes-sa-cv-single: {test: nuscenes, split: val, models: nuscenes, run: sa-cv, frames: single, tag: ""}
    nuscenes-nuscenes-sa-cv-multi: {test: nuscenes, split: val, models: nuscenes, run: sa-cv, frames: multi, tag: ""}
    nuscenes-nuscenes-ra-plain-single: {test: nuscenes, split: val, models: nuscenes, run: ra-plain, frames: single, tag: ""}
    nuscenes-nuscenes-ra-plain-multi: {test: nuscenes, split: val, models: nuscenes, run: ra-plain, frames: multi, tag: ""}
    nuscenes-nuscenes-ra-cr-single: {test: nuscenes, split: val, models: nuscenes, run: ra-cr, frames: single, tag: ""}
    nuscenes-nuscenes-ra-cr-multi: {test: nuscenes, split: val, models: nuscenes, run: ra-cr, frames: multi, tag: ""}
    nuscenes-nuscenes-ra-full-single: {test: nuscenes, split: val, models: nuscenes, run: ra-full, frames: single, tag: ""}
    nuscenes-nuscenes-ra-full-multi: {test: nuscenes, split: val, models: nuscenes, run: ra-full, frames: multi, tag: ""}
    nuscenes-nuscenes-ra-gan-single: {test: nuscenes, split: val, models: nuscenes, run: ra-gan, frames: single, tag: ""}
    nuscenes-nuscenes-ra-gan-multi: {test: nuscenes, split: val, models: nuscenes, run: ra-gan, frames: multi, tag: ""}
    drivingstereo-nuscenes-day-single: {test: drivingstereo, split: test, models: nuscenes, run: day, frames: single, tag: ""}
    drivingstereo-nuscenes-sa-ld-single: {test: drivingstereo, split: test, models: nuscenes, run: sa-ld, frames: single, tag: ""}
    drivingstereo-nuscenes-sa-cv-single: {test: drivingstereo, split: test, models: nuscenes, run: sa-cv, frames: single, tag: ""}
    drivingstereo-nuscenes-ra-full-single: {test: drivingstereo, split: test, models: nuscenes, run: ra-full, frames: single, tag: ""}
data:
  source: real                 # read nuScenes / DrivingStereo in place (data.roots); the embedded world is unused
  height: 320                  # network input 320x576 (md4all resizes 1600x900 with LANCZOS, no crop)
  width: 576
pair:
  translator: external         # md4all's ForkGAN day->night / day->rain translations, as the paper
  external_root: translated    # <root>/trainval/translated/{night,rain}/{samples,sweeps}/CAM_FRONT/...
model:
  # The paper initialises the ResNet-18 encoders from ImageNet. The file is torchvision's published weights
  # (https://download.pytorch.org/models/resnet18-f37072fd.pth, ResNet18_Weights.IMAGENET1K_V1), which this
  # project never downloads: fetch it once yourself and put it at pretrained_path, e.g.
  #   python -c "import torchvision; torchvision.models.resnet18(weights='IMAGENET1K_V1')"
  #   cp ~/.cache/torch/hub/checkpoints/resnet18-f37072fd.pth data/external/imagenet/
  # Without it `syn2real params check` and the first training stage stop and say so (or set init: random).
  init: imagenet
  pretrained_path: data/external/imagenet/resnet18-f37072fd.pth
  num_depth_bins: 128          # cost-volume bins (the authors' released nuScenes encoder has 128)
  hl_num_bins: 64              # high-level volume bins distilled by L_cv (authors' code: 64)
train:
  batch_size: 12               # paper: 12 (global; split across train.devices by DDP)
  lr: 1.0e-4                   # paper: Adam 1e-4
  step_size: 5                 # halved every 5 epochs
  gamma: 0.5
  num_workers: 8               # JPEG decoding + LANCZOS resize of 1600x900 frames needs worker processes
train_day:
  warp_pose: predicted            # Manydepth: the pose net warps; the velocity loss gives metric scale
  init_depth: null                # Manydepth initialisation (ImageNet encoder, long schedule)
  epochs: 20                   # paper / md4all: 20 epochs
  lr: 1.0e-4                   # paper: 1e-4 for every stage (md4all's own baseline used 2e-4)
  freeze_teacher_epoch: 15     # Manydepth's default for a 20-epoch schedule
train_sa:
  epochs: 20                   # paper: 20 epochs of synthetic adaptation
train_ra:
  epochs: 10                   # paper: 10 epochs of real adaptation
  # The paper's constant lr (its StepLR only): the embedded default's warm-up and decay were chosen on the
  # embedded world's val for its 92-step RA, not for 10 paper-scale epochs.
  schedule: {warmup_steps: 0, decay_share: 0.0, decay_to: 1.0}
evaluate:
  num_workers: 8               # loading 900x1600 GT maps for 6019 val images
