# syn2real — the one configuration file. Sections are named after the stages that read them; each DVC stage
# and Snakemake rule lists only the keys it reads, so changing a key reruns exactly what depends on it.
# Every key is required here (no hidden defaults in Python); `src/syn2real/config.py` parses each section into
# a frozen dataclass and rejects unknown keys, wrong types and out-of-range values before any work starts.
# Profiles (params/tiny.yaml, params/nuscenes.yaml, ...) are override files merged on top of this one by
# `syn2real params use <profile>`.

# Which runs exist. dvc.yaml (foreach) and the Snakefile (wildcards) both expand these lists.
dag:
  # Datasets with a training split (embedded presets or real datasets; see `data.source`).
  train_datasets: [nuscenes, robotcar]
  # Every dataset the pipeline reads (train_datasets plus test-only ones).
  datasets: [nuscenes, robotcar, drivingstereo]
  # Synthetic-adaptation variants trained per dataset (keys of train_sa.variants).
  sa_runs:
    nuscenes-sa-ld: {dataset: nuscenes, variant: sa-ld}
    nuscenes-sa-feat: {dataset: nuscenes, variant: sa-feat}
    nuscenes-sa-cv: {dataset: nuscenes, variant: sa-cv}
    robotcar-sa-ld: {dataset: robotcar, variant: sa-ld}
    robotcar-sa-cv: {dataset: robotcar, variant: sa-cv}
  # Real-adaptation variants trained per dataset (keys of train_ra.variants); all start from train_ra.init_from.
  ra_runs:
    nuscenes-ra-plain: {dataset: nuscenes, variant: ra-plain}
    nuscenes-ra-cr: {dataset: nuscenes, variant: ra-cr}
    nuscenes-ra-full: {dataset: nuscenes, variant: ra-full}
    nuscenes-ra-gan: {dataset: nuscenes, variant: ra-gan}
    robotcar-ra-full: {dataset: robotcar, variant: ra-full}
  # The evaluation split of each dataset. The reference predictors (stage baselines: a constant depth, the
  # train split's median GT, and the untrained network, so "it learned" is a measured statement) and the seed
  # replicates are evaluated on it.
  baselines: {nuscenes: val, robotcar: test}
  # Seed replicates: every seed listed here retrains the chain day -> SA -> prior -> RA for the lists below
  # under models/<ds>/<run>-s<seed> and evaluates it (stages *_seed); the tables then print mean +- sample
  # std over train.seed (the plain-named runs) and these seeds. Empty: one seed and no replicate stage at
  # all, so adding seeds later reruns nothing that already ran. Cost: ~18 min of this 2-core CPU per seed.
  replicates:
    seeds: []                  # extra training seeds, e.g. [2, 3] (distinct from train.seed)
    datasets: [nuscenes]       # datasets whose chain is replicated (each needs its split in dag.baselines)
    sa_variants: [sa-ld, sa-feat, sa-cv]     # must include train_ra.init_from when ra_variants is not empty
    ra_variants: [ra-plain, ra-cr, ra-full]  # the Table 4 rows
    runs: [day, sa-ld, sa-feat, sa-cv, ra-plain, ra-cr, ra-full]  # evaluated per seed: day and the above
    frames: [multi]            # evaluation modes per seed: single | multi | mono
  # Evaluations: <test>-<models>-<run>-<frames>; frames = single (both inputs the same frame) | multi (-1, 0)
  # | mono (the mono teacher network). Test sets: nuscenes val, robotcar test, drivingstereo test (zero-shot).
  evals:
    nuscenes-nuscenes-day-mono: {test: nuscenes, split: val, models: nuscenes, run: day, frames: mono}
    nuscenes-nuscenes-day-single: {test: nuscenes, split: val, models: nuscenes, run: day, frames: single}
    nuscenes-nuscenes-day-multi: {test: nuscenes, split: val, models: nuscenes, run: day, frames: multi}
    nuscenes-nuscenes-sa-ld-multi: {test: nuscenes, split: val, models: nuscenes, run: sa-ld, frames: multi}
    nuscenes-nuscenes-sa-feat-multi: {test: nuscenes, split: val, models: nuscenes, run: sa-feat, frames: multi}
    nuscenes-nuscenes-sa-cv-multi: {test: nuscenes, split: val, models: nuscenes, run: sa-cv, frames: multi}
    nuscenes-nuscenes-ra-plain-multi: {test: nuscenes, split: val, models: nuscenes, run: ra-plain, frames: multi}
    nuscenes-nuscenes-ra-cr-multi: {test: nuscenes, split: val, models: nuscenes, run: ra-cr, frames: multi}
    nuscenes-nuscenes-ra-full-single: {test: nuscenes, split: val, models: nuscenes, run: ra-full, frames: single}
    nuscenes-nuscenes-ra-full-multi: {test: nuscenes, split: val, models: nuscenes, run: ra-full, frames: multi}
    nuscenes-nuscenes-ra-gan-multi: {test: nuscenes, split: val, models: nuscenes, run: ra-gan, frames: multi}
    robotcar-robotcar-day-mono: {test: robotcar, split: test, models: robotcar, run: day, frames: mono}
    robotcar-robotcar-day-single: {test: robotcar, split: test, models: robotcar, run: day, frames: single}
    robotcar-robotcar-sa-ld-single: {test: robotcar, split: test, models: robotcar, run: sa-ld, frames: single}
    robotcar-robotcar-sa-cv-single: {test: robotcar, split: test, models: robotcar, run: sa-cv, frames: single}
    robotcar-robotcar-ra-full-single: {test: robotcar, split: test, models: robotcar, run: ra-full, frames: single}
    drivingstereo-nuscenes-day-single: {test: drivingstereo, split: test, models: nuscenes, run: day, frames: single}
    drivingstereo-nuscenes-sa-ld-single: {test: drivingstereo, split: test, models: nuscenes, run: sa-ld, frames: single}
    drivingstereo-nuscenes-sa-cv-single: {test: drivingstereo, split: test, models: nuscenes, run: sa-cv, frames: single}
    drivingstereo-nuscenes-ra-full-single: {test: drivingstereo, split: test, models: nuscenes, run: ra-full, frames: single}

# Stage `generate`: the embedded procedural driving world (ignored when data.source is `real`).
world:
  seed: 0                      # master seed; same seed and params => byte-identical files
  fps: 12.0                    # camera frame rate (nuScenes sweeps are ~12 Hz)
  oracle_frames: 16            # frames per preset re-rendered under every condition (figures/tests only)
  presets:                     # one entry per dataset preset (names as in dag.datasets)
    nuscenes:                  # nuScenes-like: Boston/Singapore-style boulevard, day / rain / night
      style: boulevard         # town style: boulevard | terrace | highway
      scenes: 24               # number of driving sequences
      frames_per_scene: 24     # frames per sequence (context frames included; 24 frames = 2 s at 12 Hz)
      height: 128              # rendered image height (px)
      width: 384               # rendered image width (px)
      hfov_deg: 70.0           # horizontal field of view
      camera_height: 1.5       # metres above the road
      speed_mps: 8.0           # mean cruising speed
      stop_prob: 0.15          # probability that a scene contains a stop (static frames)
      lidar_beams: 32          # rows of the sparse LiDAR-like ground truth
      conditions: {day: 0.70, rain: 0.18, night: 0.12}   # share of scenes per condition
    robotcar:                  # RobotCar-like: narrow Oxford-style terraces, day / night, other camera
      style: terrace
      scenes: 16
      frames_per_scene: 24
      height: 128
      width: 352
      hfov_deg: 66.0
      camera_height: 1.3
      speed_mps: 6.0
      stop_prob: 0.15
      lidar_beams: 64
      conditions: {day: 0.5, night: 0.5}
    drivingstereo:             # DrivingStereo-like: wide Chinese ring road, rain / fog, test only
      style: highway
      scenes: 8
      frames_per_scene: 12
      height: 128
      width: 416
      hfov_deg: 60.0
      camera_height: 1.6
      speed_mps: 10.0
      stop_prob: 0.0
      lidar_beams: 64
      conditions: {rain: 0.5, fog: 0.5}

# Stage `split`: index tables per dataset, split by scene.
split:
  seed: 0                      # seed for assigning scenes to splits
  min_speed_mps: 0.5           # md4all static-frame rule: drop train frames slower than this to their neighbours
  fractions:                   # share of scenes per split (per dataset; 0 => split is written empty)
    nuscenes: {train: 0.75, val: 0.25, test: 0.0}
    robotcar: {train: 0.75, val: 0.0, test: 0.25}
    drivingstereo: {train: 0.0, val: 0.0, test: 1.0}

# Data source and loader settings shared by every stage that reads images.
data:
  source: procedural           # procedural (embedded world) | real (nuScenes / RobotCar / DrivingStereo)
  roots:                       # dataset roots for `source: real`, relative to the repo or absolute on your machine
    nuscenes: data/external/nuscenes
    robotcar: data/external/robotcar
    drivingstereo: data/external/drivingstereo
  height: 64                   # network input height (paper: 320)
  width: 192                   # network input width (paper: 576 nuScenes, 544 RobotCar)
  num_scales: 4                # decoder scales (full, 1/2, 1/4, 1/8)
  jitter_p: 0.5                # probability of monodepth2 colour jitter per sample
  brightness: 0.2              # colour-jitter ranges (monodepth2: 0.2 / 0.2 / 0.2 / 0.1)
  contrast: 0.2               # jitter: contrast factor range 1 +- contrast
  saturation: 0.2             # jitter: saturation factor range 1 +- saturation
  hue: 0.1                    # jitter: hue shift range +- hue
  flip_p: 0.5                  # probability of a horizontal flip (principal point mirrored)

# Stage `pair`: the translator Phi_aug that makes synthetic adverse images from daytime ones.
pair:
  translator: classical        # classical (image-space) | learned (small unpaired GAN) | external (md4all layout)
  seed: 0                      # noise / streak seed
  conditions: [night, rain]    # synthetic conditions to produce
  external_root: translated    # for `external`: folder of md4all's translations {night,rain}/<path>, relative to the
                               # dataset root (nuScenes: to the version folder, <root>/trainval/translated) or absolute
  learned_epochs: 2            # for `learned`: epochs of the small CycleGAN-style translator
  learned_size: 64             # for `learned`: training crop size (px)

# Network architecture shared by every training stage, prior and evaluation.
model:
  num_layers: 18               # ResNet depth: 18 (paper) | 50
  pretrained_path: null        # local ImageNet ResNet weights file (.pth); null = random init, never downloaded
  min_depth: 0.1               # disp_to_depth range (the authors use 0.1-80)
  max_depth: 80.0              # disp_to_depth maximum (m)
  cost_volume_mode: dot        # dot (paper: dot product) | difference (Manydepth's L1 difference)
  num_depth_bins: 32           # matching bins (paper: 128 nuScenes / 96 RobotCar)
  min_depth_bin: 3.5           # fixed bin range, as the paper (Manydepth adapts it; the paper fixes 3.5-80)
  max_depth_bin: 80.0          # matching bins' far end (m)
  hl_num_bins: 16              # bins of the high-level (layer-2, 1/8 res) volume distilled by L_cv (code: 64)

# Training loop shared by train_day, train_sa and train_ra.
train:
  seed: 1                      # the authors' --pytorch_random_seed
  batch_size: 8                # global batch (paper: 12)
  devices: 1                   # processes for DDP via torchrun (1 = plain process)
  precision: bf16              # fp32 | bf16 | fp16 autocast (bf16 uses AMX on this CPU; see benchmarks)
  channels_last: true          # NHWC memory format (faster convolutions with bf16)
  compile: false               # torch.compile the networks (GPU; slow to warm up on CPU)
  compile_losses: true         # torch.compile the photometric loss (fuses ~30 passes; eager fall-back, see docs/scaling.md)
  num_workers: 0               # DataLoader workers
  lr: 1.0e-4                   # Adam learning rate
  step_size: 5                 # StepLR period in epochs (authors: 5)
  gamma: 0.5                   # StepLR factor (authors: 0.5)
  log_every: 10                # steps between curve rows
  checkpoint_every: 25         # steps between resume states in .cache/train/ (also every epoch and on SIGTERM)

# Stage `train_day`: Manydepth with its mono teacher, self-supervised on daytime video.
train_day:
  epochs: 10                   # passes over the daytime training samples
  lr: 2.0e-4                   # overrides train.lr for the day model (md4all: 2e-4)
  ssim_weight: 0.85            # photometric = 0.85 SSIM + 0.15 L1
  smoothness_weight: 1.0e-3    # edge-aware smoothness on mean-normalised disparity
  # Poses that warp the source frames: predicted (Manydepth: the pose net, scaled by the velocity loss) |
  # ground_truth (the index's ego-motion; the pose net then learns from an L1 loss to it, pose_gt_weight).
  # Embedded default ground_truth: from random weights in a few hundred steps, the pose net's x0.01 output
  # learns metric translation too slowly for the photometric loss to teach depth (measured: depth collapses
  # to the far end). params/nuscenes.yaml and params/robotcar.yaml use predicted, as the paper.
  warp_pose: ground_truth
  pose_gt_weight: 1.0          # weight of | T_pred - T_gt |_1 (translation m, rotation entries) when warping with GT
  init_depth: 10.0             # disparity heads start at this depth (m); null = Manydepth's sigmoid(0) ~ 0.2 m
  velocity_weight: 0.02        # md4all velocity loss | |t_pred| - |t_gt| |
  consistency: true            # Manydepth consistency loss against the mono teacher
  freeze_teacher_epoch: 8      # implemented: from this epoch the mono teacher and pose net are frozen (eval, no grad)
  static_camera_p: 0.25        # Manydepth static-camera augmentation (lookup := current frame)
  zero_pose_p: 0.25            # Manydepth zero-pose augmentation (cost volume skipped)

# Stage `prior`: the daytime depth distribution Dist_day (paper Eq. 11-12).
prior:
  num_bins: 100                # N (paper 100; code 257 on nuScenes)
  min_depth: 3.5               # d_min
  max_depth: 80.0              # d_max
  softness: 0.05               # a = softness * L (paper a = L/20; code L/2 nuScenes, L/10 RobotCar)

# Stage `train_sa`: Synthetic Adaptation L_syn = w_d L_d + w_cv L_cv + w_T L_T (+ w_feat L_feat ablation).
train_sa:
  epochs: 2                    # passes over the daytime training samples (each with its mix draw)
  mix: {day: 0.5, night: 0.25, rain: 0.25}   # sampling shares of day / synthetic night / synthetic rain
  cv_edge_mask: fixed          # fixed | official (the authors' H/W-swapped edge mask; see official-implementation.md)
  static_camera_p: 0.25        # student-only Manydepth static-camera augmentation (authors' SA/RA: 0.25)
  zero_pose_p: 0.25            # student-only zero-pose augmentation (authors: 0.25; teachers never augmented)
  variants:                    # weights per SA variant (dag.sa_runs picks which are trained)
    sa-ld: {w_d: 1.0, w_cv: 0.0, w_T: 0.0, w_feat: 0.0}     # L_d only: the paper's "Manydepth + md4all"
    sa-feat: {w_d: 1.0, w_cv: 0.0, w_T: 0.0, w_feat: 1.0}   # L_d + L_feat ablation
    sa-cv: {w_d: 1.0, w_cv: 1.0, w_T: 1.0, w_feat: 0.0}     # full SA: L_d + L_cv + L_T

# Stage `train_ra`: Real Adaptation L_real = w_cd L_cd + w_kl L_KL + w_cv L_cv + w_T L_T.
train_ra:
  epochs: 1                    # passes over the real training samples of all conditions
  init_from: sa-cv             # SA variant that initialises the student and serves as frozen Phi_syn
  beta: 1.0                    # C = exp(-beta |D_syn - D_day| / D_syn)
  epsilon: 1.0                 # W = C + epsilon
  denominator: paper           # paper (|D_syn-D_day|/D_syn in depth) | code (divides by D_day: disparity form)
  kl_weight: 0.01              # alpha_2 (paper 0.01; code 0.001 nuScenes)
  kl_direction: paper          # paper KL(P_adv||P_day) | code KL(P_day||P_adv)/N (F.kl_div 'mean')
  # Student BatchNorm: train (default, as the authors' code: Manydepth's set_train, so batch statistics and
  # running statistics re-estimated on real images) | frozen (eval-mode BN keeps the SA model's statistics;
  # at batch 8 batch statistics alone make the student differ from its own initialisation, see README).
  batch_norm: train
  gan_weight: 0.01             # weight of the depth-map discriminator loss in ra-gan
  static_camera_p: 0.25        # student-only static-camera augmentation (as train_sa)
  zero_pose_p: 0.25            # student-only zero-pose augmentation (as train_sa)
  variants:                    # per RA variant: consistency reweighting on/off and which structure prior
    ra-plain: {reweight: false, prior: none}   # pseudo-labels only (W = 1), no prior
    ra-cr: {reweight: true, prior: none}       # consistency reweighting
    ra-full: {reweight: true, prior: kl}       # CR + KL structure prior: the paper's method
    ra-gan: {reweight: true, prior: gan}       # CR + depth-map discriminator (supplement)

# Stage `evaluate`: metrics per condition (raw metric-scale as primary, per-image median scaling as second mode).
evaluate:
  min_depth: 0.1               # valid ground truth > min_depth; predictions clamped to >= min_depth
  caps: {nuscenes: 80.0, robotcar: 50.0, drivingstereo: 80.0}   # valid ground truth < cap (per dataset)
  clamp_max: 80.0              # predictions clamped to [min_depth, clamp_max] (authors: 80 on RobotCar too)
  # per test set: md4all (0.1 < gt < cap, clamp [min_depth, clamp_max]) | weatherdepth (gt > 0, no cap,
  # always median-scaled, clamp [1e-3, 80]: WeatherDepth's DrivingStereo script, used for the paper's Table 3)
  protocols: {nuscenes: md4all, robotcar: md4all, drivingstereo: weatherdepth}
  batch_size: 32               # inference batch (no augmentation, no flip TTA); 32: 52.6 frames/s here vs 39.4 at 16
  num_workers: 0               # DataLoader workers for evaluation
  precision: bf16              # fp32 | bf16 autocast for the networks (metrics are always float64); bf16 ~1.8x faster here
  channels_last: true          # NHWC memory format for the networks (pairs well with bf16 on CPU)
  figure_samples: 2            # per condition: input, GT and prediction kept in <out>.samples.npz (Fig. 4)

# Stage `tables`: the paper's tables from our metrics, with the published numbers beside them.
tables:
  bootstrap_resamples: 10000   # paired-bootstrap resamples of the test images (significance.md)
