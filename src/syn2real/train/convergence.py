"""Whether a training run converged: a loss plateau check and, for the day model, a val-metric check.

The criterion of each training stage is its `params.yaml` key `convergence`:

* loss plateau: with `n` recorded steps and `w = floor(window * n)`, the relative change of the mean total
  loss (the objective's `loss`, one value per step) between the last `w` steps and the `w` steps before them,
  d = (m_prev - m_last) / |m_prev|, is within `loss_tol` -- shown beyond the steps' own noise at `confidence`.
  Each step's loss is one batch's, so two window means differ by chance: their difference has the standard
  error s * sqrt(2 / w), with s the per-step spread estimated from successive differences over the 2 w steps
  (the von Neumann estimator: a slow trend barely biases it). With z the two-sided normal quantile of
  `confidence`, h = z * s * sqrt(2 / w) / |m_prev| is the half-width of d's interval, and the check is
  ``plateau`` (passed) if |d| + h < loss_tol, ``changing`` if |d| - h >= loss_tol (shown still moving), else
  ``unresolved``: the run is too short for the check to tell, and the note says about how many steps would
  decide it if d and s stayed as measured (h falls as 1 / sqrt(steps)), and the fewest steps at which any
  plateau could pass (h < loss_tol; a lower bound that does not rest on the noisy d). `confidence: 0` is the
  plain criterion |d| < loss_tol, which at a true plateau passes or fails by chance wherever h is near the
  tolerance. Fewer than `2 / window` steps leave a window empty: not converged.
* probe (`probe_batches` > 0; recorded, never deciding): the objective's loss on `probe_batches` fixed training
  batches, in eval mode with the same randomness every time, measured after `probe_points` evenly spaced steps
  of each of the two windows. Two probe values differ by the model alone, not by which batches they saw, so
  the probe shows how much the model itself wanders from step to step: `probe_record` gives the change of its
  window means, its spread relative to the mean and its lag-1 autocorrelation. It cannot replace the loss
  check: measured on this project's runs (reports/experiments/convergence/README.md section 6) the probe
  wanders by 10-30 % of its mean in slow, autocorrelated swings, and a few autocorrelated points give no
  trustworthy interval.
* val metric (train_day): a held-out metric (lower is better, e.g. day AbsRel on the val split) measured every
  `val_every` epochs and at the last one; converged only if its relative improvement between the last two
  measurements is below `val_tol`. Without a val split the check is recorded as not run and does not block.

Everything here is pure: the loop records the numbers, these functions judge them.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
from typing import Any, Callable, Sequence

# Floating-point slack of the window arithmetic (0.29 * 100 = 28.999999999999996 must give 29 steps).
_EPS = 1e-9
LOSSES_FILE = "losses.tsv"  # the per-step total losses the loss check judged, in the weights folder
PROBE_FILE = "probe.tsv"  # the probe losses (step, loss) where a probe ran, in the weights folder
# What the loss plateau check could show: a plateau (passed), a change beyond the tolerance, or neither.
PLATEAU, CHANGING, UNRESOLVED = "plateau", "changing", "unresolved"


@dataclasses.dataclass(frozen=True)
class Check:
    """One convergence check as train.json records it.

    Attributes:
        name: e.g. ``loss_plateau``, ``val_abs_rel_change``.
        value: the measured relative change (None where it could not be measured).
        threshold: the tolerance it is compared with.
        passed: whether it allows "converged" (a check that could not run for want of data says so in `note`).
        note: what was compared, or why nothing was.
        label: short human name for the stderr line (not written to train.json).
        ran: False where there was nothing to check (no val split); such a check passes and says so.
        half_width: the loss check's half-width h of the interval around `value` (None for the val check).
        status: the loss check's `PLATEAU`, `CHANGING` or `UNRESOLVED` ("" for the val check).
    """

    name: str
    value: float | None
    threshold: float
    passed: bool
    note: str
    label: str = ""
    ran: bool = True
    half_width: float | None = None
    status: str = ""

    def as_json(self) -> dict[str, Any]:
        out = {"name": self.name, "value": self.value, "threshold": self.threshold, "passed": self.passed,
               "note": self.note}
        if self.status:
            out.update(half_width=self.half_width, status=self.status)
        return out


@dataclasses.dataclass(frozen=True)
class Validation:
    """A held-out metric the loop measures between epochs (lower is better).

    Attributes:
        metric: column name in the val curve, e.g. ``abs_rel``.
        label: human name, e.g. ``val AbsRel``.
        every: epochs between measurements (the last epoch is always measured).
        tol: converged if the relative improvement of the last two measurements is below this.
        measure: returns the metric of the current model (called on the main process only; it may leave the
            networks in eval mode; None or NaN: no image could be scored, the point is left out); None
            itself when there is nothing to measure on (see `missing`).
        missing: why there is no measurement, e.g. ``no val split``; used when `measure` is None.
    """

    metric: str
    label: str
    every: int
    tol: float
    measure: Callable[[], float | None] | None
    missing: str = "no val split"


def window_steps(n: int, window: float) -> int:
    """Steps in one window: floor(window * n), with float slack (0 when the series is too short)."""
    return int(math.floor(window * n + _EPS))


def relative_change(previous: float, last: float) -> float | None:
    """|last - previous| / |previous| (0 if both are 0, None if only `previous` is 0)."""
    if previous == 0:
        return 0.0 if last == 0 else None
    return abs(last - previous) / abs(previous)


def step_spread(losses: Sequence[float]) -> float:
    """Per-step standard deviation from successive differences: sqrt(sum (x_{i+1} - x_i)^2 / (2 (m - 1))).

    Args:
        losses: at least two consecutive per-step losses.
    """
    diffs = [b - a for a, b in zip(losses[:-1], losses[1:])]
    return math.sqrt(sum(d * d for d in diffs) / (2 * len(diffs)))


def z_value(confidence: float) -> float:
    """Two-sided standard-normal quantile: 1.96 for 0.95, 0 for 0 (the plain point criterion)."""
    return statistics.NormalDist().inv_cdf(0.5 + confidence / 2) if confidence > 0 else 0.0


def plateau_status(change: float, half_width: float, tol: float) -> str:
    """`PLATEAU` if |change| + h < tol, `CHANGING` if |change| - h >= tol, else `UNRESOLVED`."""
    if abs(change) + half_width < tol:
        return PLATEAU
    return CHANGING if abs(change) - half_width >= tol else UNRESOLVED


def steps_to_decide(n: int, change: float, half_width: float, tol: float) -> int:
    """About how many steps would make an unresolved check decide, if its change and spread stayed as measured.

    The half-width falls as 1 / sqrt(steps); it decides once it is below | |change| - tol |.
    """
    return math.ceil(n * (half_width / abs(abs(change) - tol)) ** 2)


def steps_to_show_plateau(n: int, half_width: float, tol: float) -> int:
    """The fewest steps at which even a perfectly flat loss could pass: where the half-width falls below `tol`.

    A lower bound that needs no measured change: a measured change at these lengths is mostly noise, so
    `steps_to_decide` can be far too optimistic (reports/experiments/convergence/README.md section 5).
    """
    return math.ceil(n * (half_width / tol) ** 2)


def loss_plateau(losses: Sequence[float], window: float, tol: float, confidence: float) -> Check:
    """The loss check: mean of the last window vs the window before it, judged against the steps' noise.

    Args:
        losses: total loss per step, in step order.
        window: share of the steps in one window, in (0, 0.5].
        tol: relative tolerance on the change of the window means.
        confidence: level of the interval around the change, in [0, 1); 0 judges the point value alone.

    Returns:
        a `Check` named ``loss_plateau``: `value` |d|, `half_width` h, `status`; passed iff `PLATEAU`.
    """
    n, w = len(losses), window_steps(len(losses), window)
    label = "loss plateau"
    if w < 1:
        need = math.ceil(1 / window - _EPS)
        return Check("loss_plateau", None, tol, False, f"only {n} steps: a window of {window:g} of them is "
                     f"empty; two windows need at least {need} steps (train longer or raise window)", label)
    prev, last = losses[n - 2 * w:n - w], losses[n - w:]
    prev_mean, last_mean = sum(prev) / w, sum(last) / w
    note = (f"mean loss {last_mean:.6g} over steps {n - w + 1}-{n} vs {prev_mean:.6g} over steps "
            f"{n - 2 * w + 1}-{n - w}")
    change = relative_change(prev_mean, last_mean)
    if change is None:
        return Check("loss_plateau", None, tol, False, note, label)
    half = z_value(confidence) * step_spread(losses[n - 2 * w:]) * math.sqrt(2 / w) / abs(prev_mean or 1.0)
    status = plateau_status(change, half, tol)
    if confidence > 0:
        note += f"; change +/- {half:.3g} at {confidence:g} confidence (step-to-step spread)"
    if status == UNRESOLVED and abs(change) != tol:
        note += f"; too short to tell: {steps_to_decide(n, change, half, tol)} steps would decide it at this spread"
        fewest = steps_to_show_plateau(n, half, tol)
        if fewest > n:
            note += (f" and change; a plateau can pass only after at least {fewest} steps (where the half-width "
                     "falls below loss_tol)")
    return Check("loss_plateau", change, tol, status == PLATEAU, note, label, half_width=half, status=status)


def probe_steps(n: int, window: float, points: int) -> list[int]:
    """The 1-based steps after which the probe loss is measured: `points` evenly spaced steps ending each of
    the last two windows' sub-intervals (every step of a window shorter than `points`); [] if a window is empty.
    """
    w = window_steps(n, window)
    if w < 1:
        return []
    return sorted({start + math.ceil(j * w / points - _EPS) for start in (n - 2 * w, n - w)
                   for j in range(1, points + 1)})


def lag1_autocorrelation(values: Sequence[float]) -> float | None:
    """sum (x_i - m)(x_{i+1} - m) / sum (x_i - m)^2 (None for fewer than 3 values or a constant series)."""
    if len(values) < 3:
        return None
    m = sum(values) / len(values)
    dev = [v - m for v in values]
    denom = sum(d * d for d in dev)
    return None if denom == 0 else sum(a * b for a, b in zip(dev[:-1], dev[1:])) / denom


def probe_record(probe: Sequence[dict[str, float]], n: int, window: float) -> dict[str, Any]:
    """What the probe measured in the last two windows of an n-step run (train.json ``convergence.probe``).

    Args:
        probe: rows ``{"step", "loss"}`` (1-based step after which it was measured), in step order.
        n, window: the run's steps and the criterion's window (the windows of `loss_plateau`).

    Returns:
        ``change`` (d of the window means, as `loss_plateau`'s value), ``spread`` (sample standard deviation of
        the probe values over both windows relative to their mean: how much the model wanders),
        ``lag1_autocorrelation`` (near 1: slow swings, the points far from independent), ``points`` (per
        window) and ``note``; the numbers are None where a window has no finite probe value.
    """
    w = window_steps(n, window)
    prev = [r["loss"] for r in probe if n - 2 * w < r["step"] <= n - w]
    last = [r["loss"] for r in probe if n - w < r["step"] <= n]
    out: dict[str, Any] = {"change": None, "spread": None, "lag1_autocorrelation": None,
                           "points": [len(prev), len(last)]}
    if w < 1 or not prev or not last or not all(math.isfinite(v) for v in prev + last):
        return {**out, "note": f"no finite probe loss in one of the two windows of the {n} steps"}
    both = prev + last
    mean, prev_mean, last_mean = sum(both) / len(both), sum(prev) / len(prev), sum(last) / len(last)
    out.update(change=relative_change(prev_mean, last_mean), lag1_autocorrelation=lag1_autocorrelation(both),
               spread=statistics.stdev(both) / abs(mean) if mean else None)
    out["note"] = (f"mean probe loss {last_mean:.6g} after {len(last)} steps in {n - w + 1}-{n} vs {prev_mean:.6g} "
                   f"after {len(prev)} steps in {n - 2 * w + 1}-{n - w}; recorded, not deciding")
    return out


def validation_epochs(epochs: int, every: int) -> list[int]:
    """The 1-based epochs after which the val metric is measured: every `every`-th and the last."""
    return [e for e in range(1, epochs + 1) if e % every == 0 or e == epochs]


def val_improvement(curve: Sequence[dict[str, float]], metric: str, tol: float, label: str) -> Check:
    """The val check: relative improvement (previous - last) / previous of the last two measurements.

    Args:
        curve: rows with ``epoch`` and `metric`, in epoch order.
        metric: the metric's key (lower is better).
        tol: converged if the improvement is below this (a worse last value passes: training more won't help).
        label: human name of the metric, e.g. ``val AbsRel``.

    Returns:
        a `Check` named ``val_<metric>_change``.
    """
    name = f"val_{metric}_change"
    if len(curve) < 2:
        return Check(name, None, tol, False, f"{len(curve)} val measurement(s): the change needs two (train "
                     f"more epochs or lower val_every)", f"{label} change")
    (e0, v0), (e1, v1) = ((r["epoch"], r[metric]) for r in curve[-2:])
    gain = None if v0 == 0 else (v0 - v1) / abs(v0)
    note = f"{label} {v1:.6g} after epoch {e1} vs {v0:.6g} after epoch {e0} (improvement > 0: better)"
    return Check(name, gain, tol, gain is not None and gain < tol, note, f"{label} change")


def not_checked(validation: Validation) -> Check:
    """The val check where nothing could be measured: it passes, and train.json says it did not run."""
    return Check(f"val_{validation.metric}_change", None, validation.tol, True,
                 f"{validation.missing}: not checked; converged rests on the loss check alone",
                 f"{validation.label}: {validation.missing}", ran=False)


def judge(losses: Sequence[float], criterion: Any, validation: Validation | None,
          val_curve: Sequence[dict[str, float]]) -> list[Check]:
    """All checks of one run: the loss plateau, then the val check when the stage has a validation.

    Args:
        criterion: the stage's `convergence` params (`window`, `loss_tol`, `confidence`).
    """
    checks = [loss_plateau(losses, criterion.window, criterion.loss_tol, criterion.confidence)]
    if validation is not None:
        checks.append(not_checked(validation) if validation.measure is None else
                      val_improvement(val_curve, validation.metric, validation.tol, validation.label))
    return checks


def summary(checks: Sequence[Check], val_curve: Sequence[dict[str, float]] | None,
            probe: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``convergence`` block of train.json: verdict, checks, the val curve where there is one, and the
    probe record (`probe_record`) where a probe ran."""
    out: dict[str, Any] = {"converged": all(c.passed for c in checks), "checks": [c.as_json() for c in checks]}
    if probe is not None:
        out["probe"] = probe
    if val_curve is not None:
        out["val_curve"] = [dict(r) for r in val_curve]
    return out


def _pct(x: float) -> str:
    return f"{100 * x:.2g} %" if abs(100 * x) < 10 else f"{100 * x:.0f} %"


def describe(check: Check) -> str:
    """One check in words: ``loss plateau 1.3 % < 2 %``, or why it could not be judged."""
    if not check.ran:
        return check.label
    if check.value is None:
        return f"{check.label}: {check.note.split(':')[0]}"
    if check.status == UNRESOLVED:
        return (f"{check.label} {_pct(check.value)} +/- {_pct(check.half_width)}: unresolved at "
                f"{_pct(check.threshold)}, too short to tell")
    spread = f" +/- {_pct(check.half_width)}" if check.half_width else ""
    sign = "<" if check.passed else ">="
    return f"{check.label} {_pct(check.value)}{spread} {sign} {_pct(check.threshold)}"


def verdict_line(checks: Sequence[Check]) -> str:
    """The stderr line: ``converged: yes (loss plateau 1.3 % < 2 %; val AbsRel change 0.8 % < 2 %)``."""
    word = "yes" if all(c.passed for c in checks) else "no"
    return f"converged: {word} ({'; '.join(describe(c) for c in checks)})"


def val_tsv(curve: Sequence[dict[str, float]], metric: str) -> str:
    """The val curve as TSV: epoch, step, metric."""
    lines = [f"epoch\tstep\t{metric}"]
    lines += [f"{r['epoch']}\t{r['step']}\t{r[metric]:.6g}" for r in curve]
    return "\n".join(lines) + "\n"


def losses_tsv(losses: Sequence[float]) -> str:
    """The per-step total losses as TSV: step (1-based), loss (repr: read back, the same float)."""
    return "step\tloss\n" + "".join(f"{i}\t{float(v)!r}\n" for i, v in enumerate(losses, 1))


def probe_tsv(probe: Sequence[dict[str, float]]) -> str:
    """The probe losses as TSV: step (after which it was measured), loss (repr)."""
    return "step\tloss\n" + "".join(f"{int(r['step'])}\t{float(r['loss'])!r}\n" for r in probe)


def read_losses(text: str) -> list[float]:
    """The losses of a `losses_tsv` text, in step order."""
    return [float(line.split("\t")[1]) for line in text.splitlines()[1:] if line]
