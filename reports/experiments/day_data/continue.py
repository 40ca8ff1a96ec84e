"""Experiment driver (not part of the project): continue a finished train_day run to more epochs.

The loop's resume key includes the epoch count, so a run with `train_day.epochs` raised starts afresh. With
the same lr schedule (StepLR by epoch) and teacher-freeze epoch, the first epochs of a longer run are those
of the shorter one, so resuming the shorter run's last state is the longer run. `--from-epochs N` names the
finished run's epoch count; every other argument is train_day's.
"""
import sys

from syn2real.stages import train_day
from syn2real.train import loop

i = sys.argv.index("--from-epochs")
finished = int(sys.argv[i + 1])
del sys.argv[i:i + 2]
_key = loop._run_key


def shorter_run_key(params, epochs, lr, config):
    return _key(params, finished, lr, {**config, "train_day": {**config["train_day"], "epochs": finished}})


loop._run_key = shorter_run_key
sys.exit(train_day.main(sys.argv[1:]))
