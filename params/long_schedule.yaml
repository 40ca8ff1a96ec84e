# Long-schedule profile for the embedded world: synthetic and real adaptation trained three times longer.
#   syn2real params use params/long_schedule.yaml
# The defaults (SA 2 epochs, RA 1 epoch) keep the paper's 2:1 ratio of SA to RA epochs (20 / 10) at CPU scale;
# this profile keeps it at 6 / 3. SA's training loss is still falling when the default stops; RA's levels off
# after its first epoch (reports/experiments/schedule/curves.png). Cost on a 2-core CPU, measured with
# `dvc exp run --temp`: the 29 stages it reruns take 31 min instead of 12, so a full `dvc repro` takes about
# 48 min, not 28. Measured over three seeds (reports/experiments/schedule/README.md): rain AbsRel falls and
# rain RMSE rises, night is unchanged within the seed spread, and ra-full beats sa-cv in rain on every seed.
train_sa:
  epochs: 6
train_ra:
  epochs: 3
