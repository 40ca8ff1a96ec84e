"""Per-step lr multipliers of a run: a linear warm-up at the start and a linear decay at the end.

They act on top of the epoch-level StepLR (`train.step_size`, `train.gamma`). Both are pure functions of the
step, so a resumed run takes exactly the uninterrupted run's steps. Why SA and RA have them: at a constant lr the
RA model does not settle, and its first Adam step from the SA model raises its loss 15-fold
(reports/experiments/convergence/README.md section 6).
"""

from __future__ import annotations

import math
from typing import Any

_EPS = 1e-9  # float slack of share * steps (0.3 * 10 = 3.0000000000000004 must give 3 steps)


def decay_steps(total: int, decay_share: float) -> int:
    """The last floor(decay_share * total) steps decay."""
    return int(math.floor(decay_share * total + _EPS))


def lr_factor(step: int, total: int, schedule: Any) -> float:
    """The lr multiplier of 0-based step `step` of a `total`-step run.

    Args:
        schedule: `warmup_steps` (step t < warmup_steps takes (t + 1) / warmup_steps), `decay_share` and
            `decay_to` (over the last d = floor(decay_share * total) steps the factor falls linearly from
            1 - (1 - decay_to) / d to `decay_to` at the last step). 0 steps / 0 share: no change.
    """
    factor = 1.0
    if schedule.warmup_steps and step < schedule.warmup_steps:
        factor *= (step + 1) / schedule.warmup_steps
    decay = decay_steps(total, schedule.decay_share)
    start = total - decay
    if decay and step >= start:
        factor *= 1.0 - (1.0 - schedule.decay_to) * (step - start + 1) / decay
    return factor
