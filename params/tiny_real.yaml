# Tiny real-data profile: the tiny DAG (params/tiny.yaml) on a dataset folder instead of the embedded world,
# for smoke runs on a small copy of a real dataset (e.g. nuScenes v1.0-mini) and the tests' fake folders.
#   syn2real params use params/tiny.yaml params/tiny_real.yaml --set data.roots.nuscenes=/data/nuscenes \
#       --set data.roots.drivingstereo=/data/drivingstereo
# Merged over params.yaml (after tiny.yaml) key by key; folder layouts: docs/datasets.md.
data:
  source: real                 # read the datasets in place (data.roots); the embedded world is unused
pair:
  translator: external         # md4all's ForkGAN translations, as the paper (layout: docs/datasets.md)
