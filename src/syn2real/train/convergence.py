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
* probe plateau (`probe_batches` > 0, then it decides instead of the loss plateau): a step's loss is one
  batch's, and batches differ far more than the model does between steps (RA: ~24 % of the loss per step), so
  the per-step series needs thousands of steps to show a plateau. The probe loss is the objective on the same
  `probe_batches` fixed training batches, in eval mode with the same randomness every time, measured after
  `probe_points` evenly spaced steps of each of the two windows: the same comparison of window means with
  common random numbers, so what differs between two probe values is the model alone. Its half-width uses the
  successive-difference spread of the probe values (the model's own step-to-step jitter) and Student's t with
  2 k - 2 degrees of freedom (k points per window). The per-step check is still recorded, as information.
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

from syn2real.report.seed_interval import student_t_quantile

# Floating-point slack of the window arithmetic (0.29 * 100 = 28.999999999999996 must give 29 steps).
_EPS = 1e-9
LOSSES_FILE = "losses.tsv"  # the per-step total losses the loss check judged, in the weights folder
PROBE_FILE = "probe.tsv"  # the probe losses the probe check judged (step, loss), in the weights folder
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


def _compare_windows(prev: Sequence[float], last: Sequence[float], quantile: float
                     ) -> tuple[float | None, float, float, float]:
    """(d, h, mean_prev, mean_last): the relative change of the window means and its half-width.

    h = quantile * s * sqrt(1 / len(prev) + 1 / len(last)) / |mean_prev|, s the successive-difference spread of
    prev + last (in order); d is None where only mean_prev is 0.
    """
    prev_mean, last_mean = sum(prev) / len(prev), sum(last) / len(last)
    spread = step_spread(list(prev) + list(last)) if len(prev) + len(last) > 1 else 0.0
    half = quantile * spread * math.sqrt(1 / len(prev) + 1 / len(last)) / abs(prev_mean or 1.0)
    return relative_change(prev_mean, last_mean), half, prev_mean, last_mean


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
    change, half, prev_mean, last_mean = _compare_windows(losses[n - 2 * w:n - w], losses[n - w:],
                                                          z_value(confidence))
    note = (f"mean loss {last_mean:.6g} over steps {n - w + 1}-{n} vs {prev_mean:.6g} over steps "
            f"{n - 2 * w + 1}-{n - w}")
    if change is None:
        return Check("loss_plateau", None, tol, False, note, label)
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


def probe_quantile(confidence: float, points: int) -> float:
    """Student's t quantile of `confidence` with 2 k - 2 degrees of freedom (0 for confidence 0)."""
    if confidence <= 0:
        return 0.0
    return student_t_quantile(0.5 + confidence / 2, max(2 * points - 2, 1))


def probe_plateau(probe: Sequence[dict[str, float]], n: int, window: float, tol: float,
                  confidence: float) -> Check:
    """The probe check: mean probe loss of the last window vs the window before it (see the module docstring).

    Args:
        probe: rows ``{"step", "loss"}`` (1-based step after which it was measured), in step order.
        n: the run's number of steps (the windows are those of `loss_plateau` on n steps).
        window, tol, confidence: as for `loss_plateau`.

    Returns:
        a `Check` named ``probe_plateau``: `value` |d|, `half_width` h, `status`; passed iff `PLATEAU`.
    """
    w, label = window_steps(n, window), "probe loss plateau"
    prev = [r["loss"] for r in probe if n - 2 * w < r["step"] <= n - w]
    last = [r["loss"] for r in probe if n - w < r["step"] <= n]
    if w < 1 or not prev or not last:
        return Check("probe_plateau", None, tol, False, f"no probe loss in one of the two windows of the {n} "
                     f"steps (measured after {len(prev)} / {len(last)} steps; train longer or raise window)", label)
    if not all(math.isfinite(v) for v in prev + last):
        return Check("probe_plateau", None, tol, False, "a probe loss is not finite", label)
    k = min(len(prev), len(last))
    change, half, prev_mean, last_mean = _compare_windows(prev, last, probe_quantile(confidence, k))
    note = (f"mean probe loss {last_mean:.6g} after {len(last)} steps in {n - w + 1}-{n} vs {prev_mean:.6g} "
            f"after {len(prev)} steps in {n - 2 * w + 1}-{n - w}")
    if change is None:
        return Check("probe_plateau", None, tol, False, note, label)
    status = plateau_status(change, half, tol)
    if confidence > 0:
        note += f"; change +/- {half:.3g} at {confidence:g} confidence (t, {max(2 * k - 2, 1)} df)"
    if status == UNRESOLVED and abs(change) != tol:
        note += (f"; too short to tell: about {steps_to_decide(k, change, half, tol)} probe points per window "
                 f"would decide it at this spread (a window has {w} steps)")
    return Check("probe_plateau", change, tol, status == PLATEAU, note, label, half_width=half, status=status)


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
          val_curve: Sequence[dict[str, float]], probe: Sequence[dict[str, float]] = ()) -> list[Check]:
    """The checks that decide a run: the probe plateau (`probe_batches` > 0) or else the loss plateau, then the
    val check when the stage has a validation.

    Args:
        criterion: the stage's `convergence` params (`window`, `loss_tol`, `confidence`, `probe_batches`).
        probe: the probe rows (see `probe_plateau`).
    """
    if getattr(criterion, "probe_batches", 0):
        first = probe_plateau(probe, len(losses), criterion.window, criterion.loss_tol, criterion.confidence)
    else:
        first = loss_plateau(losses, criterion.window, criterion.loss_tol, criterion.confidence)
    checks = [first]
    if validation is not None:
        checks.append(not_checked(validation) if validation.measure is None else
                      val_improvement(val_curve, validation.metric, validation.tol, validation.label))
    return checks


def informational(losses: Sequence[float], criterion: Any) -> list[Check]:
    """Checks recorded but not deciding: the per-step loss plateau where the probe decides."""
    if not getattr(criterion, "probe_batches", 0):
        return []
    return [loss_plateau(losses, criterion.window, criterion.loss_tol, criterion.confidence)]


def summary(checks: Sequence[Check], val_curve: Sequence[dict[str, float]] | None,
            also: Sequence[Check] = ()) -> dict[str, Any]:
    """The ``convergence`` block of train.json: verdict, checks, the checks recorded but not deciding (`also`,
    under ``informational``), and the val curve where there is one."""
    out: dict[str, Any] = {"converged": all(c.passed for c in checks), "checks": [c.as_json() for c in checks]}
    if also:
        out["informational"] = [c.as_json() for c in also]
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
