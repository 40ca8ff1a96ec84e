"""Experiment driver (not part of the project): continue a finished train_day run to more epochs.

The loop's resume key includes the epoch count, so a run with `train_day.epochs` raised starts afresh. With
the same lr schedule (StepLR by epoch) and teacher-freeze epoch, the first epochs of a longer run are those
of the shorter one, so resuming the shorter run's last state is the longer run. `--from-epochs N` names the
finished run's epoch count; every other argument is train_day's.

`--from-freeze F` (optional) names the finished run's `freeze_teacher_epoch` when the continuation uses another
one. That is exact only while the finished run never reached its freeze epoch (F >= N): until then the two
runs are the same (section 6: a 12-epoch run, teacher freeze at 12, continued to 15 epochs never frozen).
"""
import sys

from syn2real.stages import train_day
from syn2real.train import loop

i = sys.argv.index("--from-epochs")
finished = int(sys.argv[i + 1])
del sys.argv[i:i + 2]
finished_day = {"epochs": finished}
if "--from-freeze" in sys.argv:
    j = sys.argv.index("--from-freeze")
    finished_day["freeze_teacher_epoch"] = int(sys.argv[j + 1])
    assert finished_day["freeze_teacher_epoch"] >= finished, "the finished run must not have reached its freeze"
    del sys.argv[j:j + 2]
_key = loop._run_key


def shorter_run_key(params, epochs, lr, config):
    return _key(params, finished, lr, {**config, "train_day": {**config["train_day"], **finished_day}})


loop._run_key = shorter_run_key
sys.exit(train_day.main(sys.argv[1:]))
