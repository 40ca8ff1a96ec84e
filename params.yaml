# syn2real — the one configuration file. Sections are named after the stages that read them; each DVC stage
# and Snakemake rule lists only the keys it reads, so changing a key reruns exactly what depends on it.
# Every key is required here (no hidden defaults in Python); `src/syn2real/config.py` parses each section into
# a frozen pydantic dataclass and rejects unknown keys, wrong types, out-of-range values and contradicting keys
# before any work starts; workflow/schemas/params.schema.json is its JSON schema (`syn2real params schema`).
# Profiles (params/tiny.yaml, params/nuscenes.yaml, ...) are override files merged on top of this one by
# `syn2real params use <profile>`.

# Which runs exist. dvc.yaml (foreach) and the Snakefile (wildcards) both expand these lists.
dag:
  # Datasets with a training split (embedded presets or real datasets; see `data.source`).
  train_datasets: [nuscenes, robotcar]
  # Every dataset the pipeline reads (train_datasets plus test-only ones).
  datasets: [nuscenes, robotcar, drivingstereo]
  # Synthetic-adaptation trainings: <dataset>-<variant><tag> -> variant (a key of train_sa.variants) and seed
  # tag. tag "": the plain-named run of train.seed, models/<ds>/<variant>; tag "-s<seed>": the replicate of
  # that seed, models/<ds>/<variant>-s<seed>. Replicates retrain SA -> RA from the one day model and prior; the tables print
  # mean +- sample std over a run's seeds and claims.md judges over them. `syn2real params seeds 2 3` writes
  # (or `syn2real params seeds` drops) the replicate entries of these tables and of evals; adding a seed adds
  # stages and reruns nothing that already ran. Default: seeds 2, 3 and 4 of every chain the claims compare
  # (nuScenes-like Table 4 + GAN, RobotCar-like md4all + ours), ~45 min per seed on a 2-core CPU, over the
  # 90-min budget: with two seeds a third overturned the night verdicts, and a fourth dissolved the two rain
  # fails of three (reports/experiments/test_size/README.md, sections 2 and 4); a claim is only as decided as
  # its training noise allows.
  sa_runs:
    nuscenes-sa-ld: {dataset: nuscenes, variant: sa-ld, tag: ""}
    nuscenes-sa-feat: {dataset: nuscenes, variant: sa-feat, tag: ""}
    nuscenes-sa-cv: {dataset: nuscenes, variant: sa-cv, tag: ""}
    robotcar-sa-ld: {dataset: robotcar, variant: sa-ld, tag: ""}
    robotcar-sa-cv: {dataset: robotcar, variant: sa-cv, tag: ""}
    nuscenes-sa-ld-s2: {dataset: nuscenes, variant: sa-ld, tag: -s2}
    nuscenes-sa-feat-s2: {dataset: nuscenes, variant: sa-feat, tag: -s2}
    nuscenes-sa-cv-s2: {dataset: nuscenes, variant: sa-cv, tag: -s2}
    robotcar-sa-ld-s2: {dataset: robotcar, variant: sa-ld, tag: -s2}
    robotcar-sa-cv-s2: {dataset: robotcar, variant: sa-cv, tag: -s2}
    nuscenes-sa-ld-s3: {dataset: nuscenes, variant: sa-ld, tag: -s3}
    nuscenes-sa-feat-s3: {dataset: nuscenes, variant: sa-feat, tag: -s3}
    nuscenes-sa-cv-s3: {dataset: nuscenes, variant: sa-cv, tag: -s3}
    robotcar-sa-ld-s3: {dataset: robotcar, variant: sa-ld, tag: -s3}
    robotcar-sa-cv-s3: {dataset: robotcar, variant: sa-cv, tag: -s3}
    nuscenes-sa-ld-s4: {dataset: nuscenes, variant: sa-ld, tag: -s4}
    nuscenes-sa-feat-s4: {dataset: nuscenes, variant: sa-feat, tag: -s4}
    nuscenes-sa-cv-s4: {dataset: nuscenes, variant: sa-cv, tag: -s4}
    robotcar-sa-ld-s4: {dataset: robotcar, variant: sa-ld, tag: -s4}
    robotcar-sa-cv-s4: {dataset: robotcar, variant: sa-cv, tag: -s4}
  # Real-adaptation trainings (keys of train_ra.variants), as sa_runs; each starts from the SA run
  # <dataset>-<train_ra.init_from><tag> (its own seed's).
  ra_runs:
    nuscenes-ra-plain: {dataset: nuscenes, variant: ra-plain, tag: ""}
    nuscenes-ra-cr: {dataset: nuscenes, variant: ra-cr, tag: ""}
    nuscenes-ra-full: {dataset: nuscenes, variant: ra-full, tag: ""}
    nuscenes-ra-gan: {dataset: nuscenes, variant: ra-gan, tag: ""}
    robotcar-ra-full: {dataset: robotcar, variant: ra-full, tag: ""}
    nuscenes-ra-plain-s2: {dataset: nuscenes, variant: ra-plain, tag: -s2}
    nuscenes-ra-cr-s2: {dataset: nuscenes, variant: ra-cr, tag: -s2}
    nuscenes-ra-full-s2: {dataset: nuscenes, variant: ra-full, tag: -s2}
    nuscenes-ra-gan-s2: {dataset: nuscenes, variant: ra-gan, tag: -s2}
    robotcar-ra-full-s2: {dataset: robotcar, variant: ra-full, tag: -s2}
    nuscenes-ra-plain-s3: {dataset: nuscenes, variant: ra-plain, tag: -s3}
    nuscenes-ra-cr-s3: {dataset: nuscenes, variant: ra-cr, tag: -s3}
    nuscenes-ra-full-s3: {dataset: nuscenes, variant: ra-full, tag: -s3}
    nuscenes-ra-gan-s3: {dataset: nuscenes, variant: ra-gan, tag: -s3}
    robotcar-ra-full-s3: {dataset: robotcar, variant: ra-full, tag: -s3}
    nuscenes-ra-plain-s4: {dataset: nuscenes, variant: ra-plain, tag: -s4}
    nuscenes-ra-cr-s4: {dataset: nuscenes, variant: ra-cr, tag: -s4}
    nuscenes-ra-full-s4: {dataset: nuscenes, variant: ra-full, tag: -s4}
    nuscenes-ra-gan-s4: {dataset: nuscenes, variant: ra-gan, tag: -s4}
    robotcar-ra-full-s4: {dataset: robotcar, variant: ra-full, tag: -s4}
  # Day-model trainings (stage train_day): <dataset><tag> -> dataset and tag. tag "": the day model of a
  # dataset of train_datasets (one each), models/<ds>/day, which every SA / RA chain above starts from; tag
  # "-s<seed>": a replicate, models/<ds>/day-s<seed>, a comparator only, whose evaluations give the day-model
  # rows of the tables and claims.md the day model's own training noise (one training leaves it out of the
  # interval). Default: seeds 2-4 of both day models, the seeds of the chains they are judged against: the
  # nuScenes-like one for the "vs the day model" claims of Tables 1 and 3 (~15 min each on a 2-core CPU), the
  # RobotCar-like one for Table 2's (~9 min each). `syn2real params seeds 2 3 4 --runs <ds>-day <the runs
  # replicated now>` writes such entries.
  day_runs:
    nuscenes: {dataset: nuscenes, tag: ""}
    robotcar: {dataset: robotcar, tag: ""}
    nuscenes-s2: {dataset: nuscenes, tag: -s2}
    robotcar-s2: {dataset: robotcar, tag: -s2}
    nuscenes-s3: {dataset: nuscenes, tag: -s3}
    robotcar-s3: {dataset: robotcar, tag: -s3}
    nuscenes-s4: {dataset: nuscenes, tag: -s4}
    robotcar-s4: {dataset: robotcar, tag: -s4}
  # The evaluation split of each dataset. The reference predictors (stage baselines: a constant depth, the
  # train split's median GT, and the untrained network, so "it learned" is a measured statement) are evaluated
  # on it.
  baselines: {nuscenes: test, robotcar: test}
  # Evaluations: <test>-<models>-<run>-<frames><tag>; frames = single (both inputs the same frame) | multi
  # (-1, 0) | mono (the mono teacher network); tag: the evaluated run's seed tag ("" for the plain-named run).
  # Every table number is on a test split (scenes disjoint from train and val; val is for choices only). Test
  # sets: nuscenes, robotcar, drivingstereo (zero-shot).
  evals:
    nuscenes-nuscenes-day-mono: {test: nuscenes, split: test, models: nuscenes, run: day, frames: mono, tag: ""}
    nuscenes-nuscenes-day-single: {test: nuscenes, split: test, models: nuscenes, run: day, frames: single, tag: ""}
    nuscenes-nuscenes-day-multi: {test: nuscenes, split: test, models: nuscenes, run: day, frames: multi, tag: ""}
    nuscenes-nuscenes-sa-ld-multi: {test: nuscenes, split: test, models: nuscenes, run: sa-ld, frames: multi, tag: ""}
    nuscenes-nuscenes-sa-feat-multi: {test: nuscenes, split: test, models: nuscenes, run: sa-feat, frames: multi, tag: ""}
    nuscenes-nuscenes-sa-cv-multi: {test: nuscenes, split: test, models: nuscenes, run: sa-cv, frames: multi, tag: ""}
    nuscenes-nuscenes-ra-plain-multi: {test: nuscenes, split: test, models: nuscenes, run: ra-plain, frames: multi, tag: ""}
    nuscenes-nuscenes-ra-cr-multi: {test: nuscenes, split: test, models: nuscenes, run: ra-cr, frames: multi, tag: ""}
    nuscenes-nuscenes-ra-full-single: {test: nuscenes, split: test, models: nuscenes, run: ra-full, frames: single, tag: ""}
    nuscenes-nuscenes-ra-full-multi: {test: nuscenes, split: test, models: nuscenes, run: ra-full, frames: multi, tag: ""}
    nuscenes-nuscenes-ra-gan-multi: {test: nuscenes, split: test, models: nuscenes, run: ra-gan, frames: multi, tag: ""}
    robotcar-robotcar-day-mono: {test: robotcar, split: test, models: robotcar, run: day, frames: mono, tag: ""}
    robotcar-robotcar-day-single: {test: robotcar, split: test, models: robotcar, run: day, frames: single, tag: ""}
    robotcar-robotcar-sa-ld-single: {test: robotcar, split: test, models: robotcar, run: sa-ld, frames: single, tag: ""}
    robotcar-robotcar-sa-cv-single: {test: robotcar, split: test, models: robotcar, run: sa-cv, frames: single, tag: ""}
    robotcar-robotcar-ra-full-single: {test: robotcar, split: test, models: robotcar, run: ra-full, frames: single, tag: ""}
    drivingstereo-nuscenes-day-single: {test: drivingstereo, split: test, models: nuscenes, run: day, frames: single, tag: ""}
    drivingstereo-nuscenes-sa-ld-single: {test: drivingstereo, split: test, models: nuscenes, run: sa-ld, frames: single, tag: ""}
    drivingstereo-nuscenes-sa-cv-single: {test: drivingstereo, split: test, models: nuscenes, run: sa-cv, frames: single, tag: ""}
    drivingstereo-nuscenes-ra-full-single: {test: drivingstereo, split: test, models: nuscenes, run: ra-full, frames: single, tag: ""}
    nuscenes-nuscenes-day-mono-s2: {test: nuscenes, split: test, models: nuscenes, run: day, frames: mono, tag: -s2}
    nuscenes-nuscenes-day-single-s2: {test: nuscenes, split: test, models: nuscenes, run: day, frames: single, tag: -s2}
    nuscenes-nuscenes-day-multi-s2: {test: nuscenes, split: test, models: nuscenes, run: day, frames: multi, tag: -s2}
    nuscenes-nuscenes-sa-ld-multi-s2: {test: nuscenes, split: test, models: nuscenes, run: sa-ld, frames: multi, tag: -s2}
    nuscenes-nuscenes-sa-feat-multi-s2: {test: nuscenes, split: test, models: nuscenes, run: sa-feat, frames: multi, tag: -s2}
    nuscenes-nuscenes-sa-cv-multi-s2: {test: nuscenes, split: test, models: nuscenes, run: sa-cv, frames: multi, tag: -s2}
    nuscenes-nuscenes-ra-plain-multi-s2: {test: nuscenes, split: test, models: nuscenes, run: ra-plain, frames: multi, tag: -s2}
    nuscenes-nuscenes-ra-cr-multi-s2: {test: nuscenes, split: test, models: nuscenes, run: ra-cr, frames: multi, tag: -s2}
    nuscenes-nuscenes-ra-full-single-s2: {test: nuscenes, split: test, models: nuscenes, run: ra-full, frames: single, tag: -s2}
    nuscenes-nuscenes-ra-full-multi-s2: {test: nuscenes, split: test, models: nuscenes, run: ra-full, frames: multi, tag: -s2}
    nuscenes-nuscenes-ra-gan-multi-s2: {test: nuscenes, split: test, models: nuscenes, run: ra-gan, frames: multi, tag: -s2}
    robotcar-robotcar-day-mono-s2: {test: robotcar, split: test, models: robotcar, run: day, frames: mono, tag: -s2}
    robotcar-robotcar-day-single-s2: {test: robotcar, split: test, models: robotcar, run: day, frames: single, tag: -s2}
    robotcar-robotcar-sa-ld-single-s2: {test: robotcar, split: test, models: robotcar, run: sa-ld, frames: single, tag: -s2}
    robotcar-robotcar-sa-cv-single-s2: {test: robotcar, split: test, models: robotcar, run: sa-cv, frames: single, tag: -s2}
    robotcar-robotcar-ra-full-single-s2: {test: robotcar, split: test, models: robotcar, run: ra-full, frames: single, tag: -s2}
    drivingstereo-nuscenes-day-single-s2: {test: drivingstereo, split: test, models: nuscenes, run: day, frames: single, tag: -s2}
    drivingstereo-nuscenes-sa-ld-single-s2: {test: drivingstereo, split: test, models: nuscenes, run: sa-ld, frames: single, tag: -s2}
    drivingstereo-nuscenes-sa-cv-single-s2: {test: drivingstereo, split: test, models: nuscenes, run: sa-cv, frames: single, tag: -s2}
    drivingstereo-nuscenes-ra-full-single-s2: {test: drivingstereo, split: test, models: nuscenes, run: ra-full, frames: single, tag: -s2}
    nuscenes-nuscenes-day-mono-s3: {test: nuscenes, split: test, models: nuscenes, run: day, frames: mono, tag: -s3}
    nuscenes-nuscenes-day-single-s3: {test: nuscenes, split: test, models: nuscenes, run: day, frames: single, tag: -s3}
    nuscenes-nuscenes-day-multi-s3: {test: nuscenes, split: test, models: nuscenes, run: day, frames: multi, tag: -s3}
    nuscenes-nuscenes-sa-ld-multi-s3: {test: nuscenes, split: test, models: nuscenes, run: sa-ld, frames: multi, tag: -s3}
    nuscenes-nuscenes-sa-feat-multi-s3: {test: nuscenes, split: test, models: nuscenes, run: sa-feat, frames: multi, tag: -s3}
    nuscenes-nuscenes-sa-cv-multi-s3: {test: nuscenes, split: test, models: nuscenes, run: sa-cv, frames: multi, tag: -s3}
    nuscenes-nuscenes-ra-plain-multi-s3: {test: nuscenes, split: test, models: nuscenes, run: ra-plain, frames: multi, tag: -s3}
    nuscenes-nuscenes-ra-cr-multi-s3: {test: nuscenes, split: test, models: nuscenes, run: ra-cr, frames: multi, tag: -s3}
    nuscenes-nuscenes-ra-full-single-s3: {test: nuscenes, split: test, models: nuscenes, run: ra-full, frames: single, tag: -s3}
    nuscenes-nuscenes-ra-full-multi-s3: {test: nuscenes, split: test, models: nuscenes, run: ra-full, frames: multi, tag: -s3}
    nuscenes-nuscenes-ra-gan-multi-s3: {test: nuscenes, split: test, models: nuscenes, run: ra-gan, frames: multi, tag: -s3}
    robotcar-robotcar-day-mono-s3: {test: robotcar, split: test, models: robotcar, run: day, frames: mono, tag: -s3}
    robotcar-robotcar-day-single-s3: {test: robotcar, split: test, models: robotcar, run: day, frames: single, tag: -s3}
    robotcar-robotcar-sa-ld-single-s3: {test: robotcar, split: test, models: robotcar, run: sa-ld, frames: single, tag: -s3}
    robotcar-robotcar-sa-cv-single-s3: {test: robotcar, split: test, models: robotcar, run: sa-cv, frames: single, tag: -s3}
    robotcar-robotcar-ra-full-single-s3: {test: robotcar, split: test, models: robotcar, run: ra-full, frames: single, tag: -s3}
    drivingstereo-nuscenes-day-single-s3: {test: drivingstereo, split: test, models: nuscenes, run: day, frames: single, tag: -s3}
    drivingstereo-nuscenes-sa-ld-single-s3: {test: drivingstereo, split: test, models: nuscenes, run: sa-ld, frames: single, tag: -s3}
    drivingstereo-nuscenes-sa-cv-single-s3: {test: drivingstereo, split: test, models: nuscenes, run: sa-cv, frames: single, tag: -s3}
    drivingstereo-nuscenes-ra-full-single-s3: {test: drivingstereo, split: test, models: nuscenes, run: ra-full, frames: single, tag: -s3}
    nuscenes-nuscenes-day-mono-s4: {test: nuscenes, split: test, models: nuscenes, run: day, frames: mono, tag: -s4}
    nuscenes-nuscenes-day-single-s4: {test: nuscenes, split: test, models: nuscenes, run: day, frames: single, tag: -s4}
    nuscenes-nuscenes-day-multi-s4: {test: nuscenes, split: test, models: nuscenes, run: day, frames: multi, tag: -s4}
    nuscenes-nuscenes-sa-ld-multi-s4: {test: nuscenes, split: test, models: nuscenes, run: sa-ld, frames: multi, tag: -s4}
    nuscenes-nuscenes-sa-feat-multi-s4: {test: nuscenes, split: test, models: nuscenes, run: sa-feat, frames: multi, tag: -s4}
    nuscenes-nuscenes-sa-cv-multi-s4: {test: nuscenes, split: test, models: nuscenes, run: sa-cv, frames: multi, tag: -s4}
    nuscenes-nuscenes-ra-plain-multi-s4: {test: nuscenes, split: test, models: nuscenes, run: ra-plain, frames: multi, tag: -s4}
    nuscenes-nuscenes-ra-cr-multi-s4: {test: nuscenes, split: test, models: nuscenes, run: ra-cr, frames: multi, tag: -s4}
    nuscenes-nuscenes-ra-full-single-s4: {test: nuscenes, split: test, models: nuscenes, run: ra-full, frames: single, tag: -s4}
    nuscenes-nuscenes-ra-full-multi-s4: {test: nuscenes, split: test, models: nuscenes, run: ra-full, frames: multi, tag: -s4}
    nuscenes-nuscenes-ra-gan-multi-s4: {test: nuscenes, split: test, models: nuscenes, run: ra-gan, frames: multi, tag: -s4}
    robotcar-robotcar-day-mono-s4: {test: robotcar, split: test, models: robotcar, run: day, frames: mono, tag: -s4}
    robotcar-robotcar-day-single-s4: {test: robotcar, split: test, models: robotcar, run: day, frames: single, tag: -s4}
    robotcar-robotcar-sa-ld-single-s4: {test: robotcar, split: test, models: robotcar, run: sa-ld, frames: single, tag: -s4}
    robotcar-robotcar-sa-cv-single-s4: {test: robotcar, split: test, models: robotcar, run: sa-cv, frames: single, tag: -s4}
    robotcar-robotcar-ra-full-single-s4: {test: robotcar, split: test, models: robotcar, run: ra-full, frames: single, tag: -s4}
    drivingstereo-nuscenes-day-single-s4: {test: drivingstereo, split: test, models: nuscenes, run: day, frames: single, tag: -s4}
    drivingstereo-nuscenes-sa-ld-single-s4: {test: drivingstereo, split: test, models: nuscenes, run: sa-ld, frames: single, tag: -s4}
    drivingstereo-nuscenes-sa-cv-single-s4: {test: drivingstereo, split: test, models: nuscenes, run: sa-cv, frames: single, tag: -s4}
    drivingstereo-nuscenes-ra-full-single-s4: {test: drivingstereo, split: test, models: nuscenes, run: ra-full, frames: single, tag: -s4}

# Stage `generate`: the embedded procedural driving world (ignored when data.source is `real`).
world:
  seed: 0                      # master seed; same seed and params => byte-identical files
  fps: 12.0                    # camera frame rate (nuScenes sweeps are ~12 Hz)
  oracle_frames: 120           # paired-oracle frames per preset: every condition rendered for the same frame, on
                               # dedicated scenes of no split (12 frames each; gap figure and tests only)
  # Physics of each condition (world.conditions.Physics renders them; none of it filters a day image). Units:
  # irradiance and radiance are linear, white paper in sun ~ 1; angles in radians; lengths in metres unless
  # said. A knob a condition does not list is absent there (no sun at night, no headlights by day, dry road
  # outside rain, ...). Street-lamp and window *positions* are scene geometry (they appear by day too), not
  # knobs. These are the values the world was first built with; each preset's partial override
  # (world.presets.<ds>.physics) holds its calibration against the `calibration` targets (how it was chosen:
  # reports/experiments/calibration/README.md).
  physics:
    day:
      sun: 1.25                # direct sun irradiance (shadows from buildings, cars, trees)
      ambient: [0.30, 0.36, 0.46]   # sky irradiance, RGB (hemisphere + ground bounce)
      exposure: 1.0            # exposure multiplier before the sensor
      gain: 1.0                # sensor gain: scales shot and read noise
      shot_noise: 0.0005       # shot-noise variance per unit of exposed signal at gain 1
      read_noise: 0.0008       # read-noise standard deviation at gain 1 (linear units)
      glare: 0.4               # lens glare strength: halo + streak around sources above radiance 1.5
    night:
      ambient: [0.002, 0.0025, 0.004]   # moonless urban sky irradiance, RGB
      exposure: 1.0
      gain: 6.0                # high gain of a dark scene: 6x the noise of day
      shot_noise: 0.0005
      read_noise: 0.0008
      glare: 1.0               # glare around lamps and headlights
      city_lights: 1.0         # street lamps and lit windows: scale of their emission and of the lamps' light
      lamp_lumens: 12.0        # street-lamp intensity for a 7 m pole (taller poles: x (height / 7)^2), 1/d^2
      vehicle_lights: 1.0      # other vehicles' head and tail lights (emission scale)
      headlights: 110.0        # ego low-beam intensity (1/d^2 fall-off: far regions go dark)
      headlight_width: 0.32    # low-beam cone half-width (rad, 1/e of the horizontal profile)
      headlight_cutoff: 0.005  # low beam's upper edge below the optical axis (rad; soft 6 mrad edge, 2 % spill)
    rain:
      sun: 0.0                 # direct sun through thin rain clouds (0: fully overcast, no cast shadows)
      ambient: [0.36, 0.38, 0.41]   # overcast sky irradiance, RGB (the sky dome is 1.55x as bright)
      exposure: 1.15
      gain: 1.6
      shot_noise: 0.0005
      read_noise: 0.0008
      glare: 0.4
      vehicle_lights: 0.5      # vehicles drive with lights on in rain
      haze: 0.12               # rain haze: extinction = haze x 3 / V (Koschmieder), V drawn from `visibility`
      visibility: [40.0, 110.0]     # range of the scene's meteorological visibility V (m, uniform per scene)
      airlight: 1.5            # radiance of the haze (x ambient)
      wet_road_albedo: 0.5     # albedo factor of the soaked road and sidewalk
      wet_albedo: 0.8          # albedo factor of the other wet surfaces
      reflectance: 1.0         # scale of the wet road's mirror reflectivity (Fresnel; 0: no reflections)
      puddles: 0.35            # extra reflectivity where puddles lie
      streak_density: 1.0      # rain streaks per 90 image pixels (546 in a 128 x 384 frame)
      streak_length: [8.0, 28.0]    # streak length range (px of the 2x-supersampled streak layer)
      streak_opacity: [0.15, 0.6]   # streak opacity range
      streak_brightness: 2.2   # streak radiance (x ambient)
      droplets: [3, 8]         # water drops on the lens per frame (inclusive range; [0, 0]: dry lens)
      droplet_size: [0.02, 0.07]    # drop radius range (share of the image height, + 1.5 px)
    fog:
      ambient: [0.50, 0.51, 0.53]   # bright, flat fog light, RGB
      exposure: 1.0
      gain: 1.3
      shot_noise: 0.0005
      read_noise: 0.0008
      glare: 0.8
      vehicle_lights: 0.5
      haze: 1.0                # extinction = haze x 3 / V: 1 makes V the fog's visibility
      visibility: [40.0, 110.0]     # fog visibility range (m): contrast halves at ~V / 4, 5 % is left at V
      airlight: 1.5            # radiance of the fog (x ambient)
      veil: 0.4                # wide veiling halo that scattering puts around every light source
  presets:                     # one entry per dataset preset (names as in dag.datasets)
    nuscenes:                  # nuScenes-like: Boston/Singapore-style boulevard, day / rain / night
      style: boulevard         # town style: boulevard | terrace | highway
      # 120 scenes x 26 frames (24 samples each): with split.fractions below the test split holds 26 day,
      # 13 night and 13 rain scenes (624 / 312 / 312 images), val 16 / 8 / 8 scenes (384 / 192 / 192), train
      # 18 / 9 / 9 scenes. 26 frames = 2.2 s at 12 Hz. Val has 16 day scenes because 4 could not steer a
      # choice (reports/experiments/day_data/README.md, section 5: they picked the worse camera rate).
      scenes: 120              # number of driving sequences
      frames_per_scene: 26     # frames per sequence (context frames included: the first and last are never samples)
      height: 128              # rendered image height (px)
      width: 384               # rendered image width (px)
      hfov_deg: 70.0           # horizontal field of view
      camera_height: 1.5       # metres above the road
      speed_mps: 8.0           # mean cruising speed
      stop_prob: 0.15          # probability that a scene contains a stop (static frames)
      lidar_beams: 32          # rows of the sparse LiDAR-like ground truth
      weathering: 0.0          # contrast of mid-scale weathering on road, pavement, walls and car bodies (asphalt
                               # repairs, tyre marks, grime; patches of 0.3-3 m, albedo std 0.34 x this; 0-1): the
                               # parallax cues a 64x192 network resolves. 0 = the world as first built; 0.5 and
                               # 1 were tried on daytime val: more photometric signal, the same day model
                               # (reports/experiments/day_data/README.md, section 7)
      conditions: {day: 0.50, rain: 0.25, night: 0.25}   # share of scenes per condition (adverse over-sampled
                                                          # so that each split has enough of them)
      # Calibrated toward Table 1's Manydepth ratios night/day 2.0, rain/day 1.1 on the paired oracle and the
      # train/val adverse scenes, never test, never an SA/RA result: first with the day model of 2026-12-15,
      # then again on 2026-12-22 with the default day model of this 120-scene world (night: no lamps or lit
      # windows, a 4x darker sky, brighter glaring vehicle lights; rain: haze 0.04 for the RMSE ratio). The
      # night target is at this day model's reach only near darkness (a pitch-black night reads 1.73 on the
      # oracle): calibration/README.md, section 3.
      # nuScenes night is dark (weak low beams, unlit streets) with bright glaring vehicle lights and high gain;
      # nuScenes rain is light rain with a wet road, not a fog: thin haze, some sun, few streaks and drops.
      # vehicle_lights 32 / glare 64 (was 12 / 24; 2026-12-24, calibration/README.md section 4, try `g64`):
      # darkness alone caps night/day near 1.75 (the day model under-estimates range at night, AbsRel <= 1 per
      # pixel); the bloom of oncoming lights misleads it into near over-estimation. Chosen by a rule written
      # before the choice, on the paired oracle and train/val adverse scenes only (oracle 1.76, scenes 1.80).
      physics:                 # partial override of world.physics for this preset
        night: {headlights: 20.0, gain: 12.0, city_lights: 0.0, vehicle_lights: 32.0, glare: 64.0, ambient: [0.0005, 0.000625, 0.001]}
        rain: {sun: 0.8, haze: 0.04, reflectance: 0.3, puddles: 0.1, streak_density: 0.5, droplets: [1, 4]}
    robotcar:                  # RobotCar-like: narrow Oxford-style terraces, day / night, other camera
      style: terrace
      scenes: 40               # 20 day + 20 night: train 9 / val 2 / test 9 scenes each (test 216 images each)
      frames_per_scene: 26
      height: 128
      width: 352
      hfov_deg: 66.0
      camera_height: 1.3
      speed_mps: 6.0
      stop_prob: 0.15
      lidar_beams: 64
      weathering: 0.0
      conditions: {day: 0.5, night: 0.5}
      # RobotCar night (Table 2: the day model's night AbsRel is 4.1x its day one) is far darker than nuScenes'
      # (Oxford back streets): fewer lamps, weaker beams, more gain. Not measured before the run (no RobotCar
      # day model existed yet): a physical prior, checked afterwards by calibration.md. Then (2026-12-24,
      # calibration/README.md section 4, try `rc_xg2`, chosen on the oracle and train/val scenes only): that night
      # sat at the darkness bound (2.45 = a black frame), so an auto-exposed night instead (exposure 12x, gain
      # 240: the noise of a 15x higher sensor gain) with the bloom of `g96` (vehicle_lights 48, glare 96): oracle
      # 2.89, scenes 2.83; no try reached the >= 3 target.
      physics:
        night: {headlights: 10.0, gain: 240.0, exposure: 12.0, city_lights: 0.15, vehicle_lights: 48.0, glare: 96.0}
    drivingstereo:             # DrivingStereo-like: wide Chinese ring road, rain / fog, test only
      style: highway
      scenes: 44               # 22 rain + 22 fog scenes, all test: 220 images per condition
      frames_per_scene: 12
      height: 128
      width: 416
      hfov_deg: 60.0
      camera_height: 1.6
      speed_mps: 10.0
      stop_prob: 0.0
      lidar_beams: 64
      weathering: 0.0
      conditions: {rain: 0.5, fog: 0.5}
      physics: {}

# Stage `split`: index tables per dataset, split by scene.
split:
  seed: 0                      # seed for assigning scenes to splits
  min_speed_mps: 0.5           # md4all static-frame rule: drop train frames slower than this to their neighbours
  fractions:                   # share of scenes per split (per dataset; 0 => split is written empty)
    nuscenes: {train: 0.30, val: 0.27, test: 0.43}   # val: every choice; test: every number of the tables
    robotcar: {train: 0.45, val: 0.10, test: 0.45}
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
  # Encoder initialisation: imagenet (the paper: ResNet encoders start from torchvision's published ImageNet
  # weights, read from model.pretrained_path) | random (Kaiming). Embedded default random: this project never
  # downloads anything and the embedded world is trained from scratch on a CPU; the paper-scale profiles
  # (params/nuscenes.yaml, params/robotcar.yaml) set imagenet and stop with a message if the file is missing.
  init: random
  pretrained_path: null        # the local ImageNet file for init: imagenet (torchvision resnet18-f37072fd.pth,
                               # downloaded once by you; see params/nuscenes.yaml); null for init: random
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
  precision: auto              # auto | fp32 | bf16 | fp16 autocast. auto: bf16 where the device computes it natively
                               # (CUDA with bf16, CPUs with AVX512-BF16 or AMX), else fp32: bf16 on an AVX2-only CPU
                               # falls back to slow convolutions, 6.4x slower (reports/benchmarks/precision_auto.tsv)
  channels_last: true          # NHWC memory format (faster convolutions with bf16)
  compile: false               # torch.compile the networks (GPU; slow to warm up on CPU)
  compile_losses: true         # torch.compile the photometric loss (fuses ~30 passes; eager fall-back, see docs/scaling.md)
  num_workers: 0               # DataLoader workers
  lr: 1.0e-4                   # Adam learning rate
  step_size: 10                # StepLR period in epochs (authors: 5; 10 for the embedded day model's 15 epochs:
                               # lr halves once, at epoch 10; SA and RA runs are shorter and keep their lr)
  gamma: 0.5                   # StepLR factor (authors: 0.5)
  log_every: 10                # steps between curve rows
  checkpoint_every: 100        # steps between resume states in .cache/train/ (also every epoch and on SIGTERM;
                               # a state is ~500 MB for the day model, so not every few steps)

# Stage `train_day`: Manydepth with its mono teacher, self-supervised on daytime video. Its loss (paper Eq. 4,
# Manydepth) sums the photometric terms and L_consist with weight 1 by definition; the weighted terms are below.
train_day:
  epochs: 15                   # passes over the daytime training samples (15 x 48 steps on the nuScenes-like
                               # preset; chosen on daytime val: a 30-epoch run's val AbsRel was best at epoch 12,
                               # see reports/experiments/calibration/README.md)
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
  freeze_teacher_epoch: 12      # implemented: from this epoch the mono teacher and pose net are frozen (eval, no grad)
  static_camera_p: 0.25        # Manydepth static-camera augmentation (lookup := current frame)
  zero_pose_p: 0.25            # Manydepth zero-pose augmentation (cost volume skipped)
  # When the day model counts as converged (train.json "convergence", src/syn2real/train/convergence.py):
  # both the loss plateau and the val check must pass.
  convergence:
    window: 0.1                # share of the steps in one window (0 < window <= 0.5)
    loss_tol: 0.02             # loss plateau: mean total loss of the last window within 2 % of the window before
    # The plateau must hold beyond the steps' own noise: |change| + its half-width at this confidence < loss_tol
    # (the half-width from the step-to-step spread of the loss; train.json: status plateau | changing |
    # unresolved). 0 = the plain point criterion |change| < loss_tol, which at these lengths passes or fails
    # by chance (reports/experiments/convergence/README.md section 1). 0.95: a pass is evidence of a plateau.
    confidence: 0.95
    # The probe (recorded in train.json convergence.probe and probe.tsv, never deciding): the objective's loss
    # on probe_batches fixed training batches (eval mode, the same randomness each time) after probe_points
    # evenly spaced steps of each window, so it moves with the model alone, not with the batches. It showed
    # that the model itself wanders by 10-30 % of the loss in slow swings (convergence README section 6), so
    # it gives no interval of its own. 0 = no probe (default: it costs ~2 forward passes per measurement).
    probe_batches: 0
    probe_points: 8            # probe measurements per window (every step where a window is shorter)
    val_tol: 0.02              # val check: day AbsRel improved by < 2 % between the last two measurements
    # Epochs between measurements of the day AbsRel on the val split (its daytime samples, multi-frame, raw
    # metric scale, md4all protocol with evaluate's caps/clamp/precision; also after the last epoch, and into
    # val.tsv). An empty val split skips the val check (the loss check decides alone).
    val_every: 3

# Stage `prior`: the daytime depth distribution Dist_day (paper Eq. 11-12).
prior:
  num_bins: 100                # N (paper 100; code 257 on nuScenes)
  min_depth: 3.5               # d_min
  max_depth: 80.0              # d_max
  softness: 0.05               # a = softness * L (paper a = L/20; code L/2 nuScenes, L/10 RobotCar)

# Stage `train_sa`: Synthetic Adaptation L_syn = w_d L_d + w_cv L_cv + w_T L_T (+ w_feat L_feat ablation): the
# paper's L_syn (Sec. 3.2) with alpha_1..3 = w_d, w_cv, w_T (supplementary Sec. 1: all 1.0, the sa-cv row).
train_sa:
  epochs: 3                    # passes over the daytime training samples (each with its mix draw)
  # Per-step lr multipliers on top of StepLR (src/syn2real/train/schedule.py): a linear warm-up over the first
  # warmup_steps, and over the last decay_share of the steps a linear fall to decay_to x lr. Defaults: none (the
  # runs behind the committed tables); at the constant lr the models wander (convergence README section 6).
  schedule: {warmup_steps: 0, decay_share: 0.0, decay_to: 1.0}
  mix: {day: 0.5, night: 0.25, rain: 0.25}   # sampling shares of day / synthetic night / synthetic rain
  cv_edge_mask: fixed          # fixed | official (the authors' public code swaps H and W in its high-level edge mask)
  static_camera_p: 0.25        # student-only Manydepth static-camera augmentation (authors' SA/RA: 0.25)
  zero_pose_p: 0.25            # student-only zero-pose augmentation (authors: 0.25; teachers never augmented)
  variants:                    # weights per SA variant (dag.sa_runs picks which are trained)
    sa-ld: {w_d: 1.0, w_cv: 0.0, w_T: 0.0, w_feat: 0.0}     # L_d only: the paper's "Manydepth + md4all"
    sa-feat: {w_d: 1.0, w_cv: 0.0, w_T: 0.0, w_feat: 1.0}   # L_d + L_feat ablation
    sa-cv: {w_d: 1.0, w_cv: 1.0, w_T: 1.0, w_feat: 0.0}     # full SA: L_d + L_cv + L_T
  convergence:                 # when an SA run counts as converged (train.json "convergence")
    window: 0.1                # share of the steps in one window (0 < window <= 0.5)
    loss_tol: 0.02             # loss plateau: mean total loss of the last window within 2 % of the window before
    confidence: 0.95           # shown beyond the per-step noise at this level (see train_day.convergence)
    probe_batches: 0           # fixed batches of the probe, 0 = none (see train_day.convergence)
    probe_points: 8            # probe measurements per window

# Stage `train_ra`: Real Adaptation L_real = alpha_1 L_cd + alpha_2 L_KL + alpha_3 L_cv + alpha_4 L_T (paper
# Sec. 3.3; the alphas: supplementary material, Sec. 1 "Implementation Details": 1.0, 0.01, 1.0, 1.0).
train_ra:
  epochs: 1                    # passes over the real training samples of all conditions
  # Per-step lr multipliers as train_sa.schedule. RA's first Adam step from the SA model, with fresh moments,
  # raises its loss 15-fold (convergence README section 6): warmup_steps softens it. Default chosen on val
  # (section 7; fixed before its one run): warm-up 10 steps, linear decay over the last half to 0.1 x lr; against
  # constant-lr twins, seeds 1-4, val day AbsRel -0.0066 [-0.0110, -0.0022], night and rain lower on average with
  # intervals that include 0. {warmup_steps: 0, decay_share: 0.0, decay_to: 1.0} is the constant lr.
  schedule: {warmup_steps: 10, decay_share: 0.5, decay_to: 0.1}
  init_from: sa-cv             # SA variant that initialises the student and serves as frozen Phi_syn
  beta: 1.0                    # C = exp(-beta |D_syn - D_day| / D_syn)
  epsilon: 1.0                 # W = C + epsilon
  denominator: paper           # paper (|D_syn-D_day|/D_syn in depth) | code (divides by D_day: disparity form)
  cd_weight: 1.0               # alpha_1, weight of the reweighted pseudo-label loss L_cd (paper 1.0)
  kl_weight: 0.01              # alpha_2 (paper 0.01; code 0.001 nuScenes)
  cv_weight: 1.0               # alpha_3, weight of the cost-volume distillation L_cv against Phi_syn (paper 1.0)
  pose_weight: 1.0             # alpha_4, weight of the pose distillation L_T (rotation + translation; paper 1.0)
  kl_direction: paper          # paper KL(P_adv||P_day) | code KL(P_day||P_adv)/N (F.kl_div 'mean')
  # Student BatchNorm: train (default, as the authors' code: Manydepth's set_train, so batch statistics and
  # running statistics re-estimated on real images) | frozen (eval-mode BN keeps the SA model's statistics;
  # at batch 8 batch statistics alone make the student differ from its own initialisation, see README).
  batch_norm: train
  gan_weight: 0.01             # weight of the depth-map discriminator loss in ra-gan
  static_camera_p: 0.25        # student-only static-camera augmentation (as train_sa)
  zero_pose_p: 0.25            # student-only zero-pose augmentation (as train_sa)
  # per RA variant: consistency reweighting on/off and which structure prior. Only variants with reweight: true
  # read beta and epsilon, only prior: kl reads kl_weight / kl_direction, the prior section and Dist_day, only
  # prior: gan reads gan_weight (stage train_ra_params), so changing one of these reruns just those variants.
  variants:
    ra-plain: {reweight: false, prior: none}   # pseudo-labels only (W = 1), no prior
    ra-cr: {reweight: true, prior: none}       # consistency reweighting
    ra-full: {reweight: true, prior: kl}       # CR + KL structure prior: the paper's method
    ra-gan: {reweight: true, prior: gan}       # CR + depth-map discriminator (supplement)
  convergence:                 # when an RA run counts as converged (train.json "convergence")
    window: 0.1                # share of the steps in one window (0 < window <= 0.5)
    loss_tol: 0.02             # loss plateau: mean total loss of the last window within 2 % of the window before
    confidence: 0.95           # shown beyond the per-step noise at this level (see train_day.convergence)
    probe_batches: 0           # fixed batches of the probe, 0 = none (see train_day.convergence)
    probe_points: 8            # probe measurements per window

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
  precision: auto              # auto | fp32 | bf16 autocast for the networks (metrics are always float64); auto as
                               # train.precision: bf16 ~1.8x faster with AMX, far slower on AVX2-only CPUs
  channels_last: true          # NHWC memory format for the networks (pairs well with bf16 on CPU)
  figure_samples: 2            # per condition: input, GT and prediction kept in <out>.samples.npz (Fig. 4)

# Stage `tables`: the paper's tables from our metrics, with the published numbers beside them.
tables:
  bootstrap_resamples: 10000   # paired-bootstrap resamples: of the test images (significance.md), of
                               # seeds x test images (claims.md)
  # What the bootstraps draw from the test set: scene (whole scenes with all their images, a cluster bootstrap)
  # | image (single images). Default scene: the images of one scene are consecutive frames of one drive (24 in
  # 2.2 s here), not independent; on 36 unseen embedded daytime scenes the scene bootstrap's standard error was
  # 3.1-3.4x the image one's (reports/experiments/day_data/README.md, section 5), so image intervals are ~3x
  # too narrow. image reproduces the intervals of runs before 2026-12-22.
  bootstrap_unit: scene
  # The claims' 95 % interval at two seeds or more: t (a seed term with S - 1 degrees of freedom plus the
  # cluster-robust test-scene term, Student quantile at their Welch-Satterthwaite df; src/syn2real/report/
  # seed_interval.py) | bootstrap (the percentile bootstrap over seeds x scenes of runs before 2026-12-24).
  # Default t: over 2-3 seeds the bootstrap decides a null difference whenever all seeds agree in sign (50 % /
  # 25 % when training noise dominates; tests/test_seed_interval.py), and on this world a third seed overturned
  # four of its two-seed AbsRel verdicts (reports/experiments/test_size/README.md, section 2).
  seed_interval: t

# Stage `calibration`: is the embedded world calibrated to the paper's *problem* (not to its results)? The
# converged baseline's adverse / day error ratios (Table 1 and 2 Manydepth rows) and the SA model's
# synthetic-vs-real gap (Fig. 2a), each measured and judged -> reports/calibration/calibration.{md,csv}. Only
# world.physics is tuned against these; no comparison the tables judge (SA, RA, CR, KL, GAN) is ever used.
calibration:
  # Ratio = metric on `condition` / metric on day, both from the metrics JSON of `evaluation` (a key of
  # dag.evals; missing => "not measured"). Met: |ratio - target| <= tolerance, or ratio >= at_least (set
  # either target and tolerance or at_least, the others null). paper: the published ratio on real data.
  ratios:
    nuscenes-night-abs_rel:    # Table 1, Manydepth: 0.2442 / 0.1213
      evaluation: nuscenes-nuscenes-day-multi
      condition: night
      metric: abs_rel
      paper: 2.013
      target: 2.0
      tolerance: 0.3
      at_least: null
    nuscenes-rain-abs_rel:     # Table 1, Manydepth: 0.1347 / 0.1213
      evaluation: nuscenes-nuscenes-day-multi
      condition: rain
      metric: abs_rel
      paper: 1.110
      target: 1.1
      tolerance: 0.1
      at_least: null
    nuscenes-night-rmse:       # Table 1, Manydepth: 11.38 / 6.183
      evaluation: nuscenes-nuscenes-day-multi
      condition: night
      metric: rmse
      paper: 1.841
      target: 1.84
      tolerance: 0.3
      at_least: null
    nuscenes-rain-rmse:        # Table 1, Manydepth: 7.110 / 6.183
      evaluation: nuscenes-nuscenes-day-multi
      condition: rain
      metric: rmse
      paper: 1.150
      target: 1.15
      tolerance: 0.1
      at_least: null
    robotcar-night-abs_rel:    # Table 2, Manydepth: 0.4974 / 0.1200
      evaluation: robotcar-robotcar-day-single
      condition: night
      metric: abs_rel
      paper: 4.145
      target: null
      tolerance: null
      at_least: 3.0
  # The SA model's relative AbsRel gap 100 (real - synthetic) / synthetic on the paired oracle
  # (reports/metrics/<dataset>/gap.json of the `figures` stage). Met: gap >= at_least (%) on at least
  # min_frames paired frames. paper: Fig. 2a's real-night gap (read off the bar chart; not printed as a number).
  gaps:
    nuscenes-night: {dataset: nuscenes, condition: night, paper: 70.0, at_least: 40.0, min_frames: 100}
