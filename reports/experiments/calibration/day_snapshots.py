"""Experiment driver (not part of the project): train_day exactly as the stage does, exporting a weights
snapshot every `--every` epochs so val AbsRel can be traced over the schedule without rerunning it."""
import sys
from pathlib import Path

from syn2real.stages import train_day
from syn2real.train.objectives import day as day_mod

def _take(flag):
    i = sys.argv.index(flag)
    value = sys.argv[i + 1]
    del sys.argv[i:i + 2]
    return value


snap_root = Path(_take("--snap"))
every = int(_take("--every"))
orig = day_mod.DayObjective.on_epoch_start if hasattr(day_mod.DayObjective, "on_epoch_start") else None


def on_epoch_start(self, epoch):
    if epoch > 0 and epoch % every == 0:
        out = snap_root / f"e{epoch:03d}"
        out.mkdir(parents=True, exist_ok=True)
        self.export(out)
        print(f"snapshot {out}", file=sys.stderr, flush=True)
    if orig is not None:
        orig(self, epoch)


day_mod.DayObjective.on_epoch_start = on_epoch_start
sys.exit(train_day.main(sys.argv[1:]))
