"""A verdict for every claim of the paper: our difference, its interval over seeds x images, and whether it holds.

The claims (`CLAIMS`), each judged per condition of its table, on AbsRel (primary) and on RMSE:

* Table 1 (nuScenes-like, multi-frame): Ours-Multi (ra-full) beats Manydepth + md4all (sa-ld), and beats the
  day model (Manydepth, multi); day / night / rain.
* Table 2 (RobotCar-like, single-frame): Ours-Single (ra-full) beats md4all (sa-ld) and the day model; day / night.
* Table 3 (DrivingStereo-like, zero-shot): Ours-Single beats md4all and the day model; rain / fog. The paper has
  no day-model row in Table 3, so that claim has no paper difference.
* Table 4 (ablation, night / rain): each step against the row it builds on,
  SA+L_feat vs SA (the one claim of *higher* error: "simply using L_feat leads to significantly worse
  performance than the baseline"), SA+L_cv vs SA (not vs SA+L_feat: L_feat and L_cv are alternative
  additions to SA, L_cv does not build on L_feat), SA+L_cv+RA vs SA+L_cv, SA+L_cv+RA+CR vs SA+L_cv+RA,
  SA+L_cv+RA+CR+L_KL vs SA+L_cv+RA+CR; plus the table's overall claim, SA+L_cv+RA+CR+L_KL vs SA. The paper's
  text is weaker for RA alone ("does not guarantee improved performance") but its numbers show a gain, so the
  step is judged as "lowers the error" like the others. Where the paper's own number for a condition goes
  against the claim (e.g. L_KL in rain, 0.1256 -> 0.1266), `paper_agrees` says so.
* Table S1: the structure prior (ra-full) beats the GAN (ra-gan); day / night / rain.

Signs: our difference is baseline - ours (positive: ours has the lower error), the mean over the drawn
(seed, image) pairs; relative = difference / mean baseline value, in percent. The paper's difference is the same
relative quantity on its published per-condition means, (baseline - ours) / baseline.

Interval (params `tables.seed_interval`): at two seeds or more, by default (``t``) the seed x scene t interval
of `seed_interval` (a seed term with S - 1 degrees of freedom plus a cluster-robust scene term, Student
quantile at their Welch-Satterthwaite degrees of freedom): the percentile bootstrap below decides a null
difference whenever all seeds agree in sign (50 % of the time at two seeds when training noise dominates), so it
is kept as the option ``bootstrap``. With one seed, and with ``bootstrap``: a paired bootstrap over seeds and
images together. Per resample, draw the seeds with replacement
from those both runs were evaluated at, draw the test images with replacement (one draw, shared by both runs
and by every drawn seed; images are paired by ``index``), and take the mean of baseline - ours over the drawn
(seed, image) pairs; the 95 % interval is the 2.5 / 97.5 percentiles. The images are drawn as params
`tables.bootstrap_unit` says: ``scene`` (default) draws whole scenes, ``image`` single images (see
`significance`: the frames of one scene are not independent). With one seed this is exactly
`significance.paired_bootstrap` (same draws, same numbers).

Verdict: "holds" when the whole interval is on the claim's side (above 0 for "ours lower", below 0 for "ours
higher"), "fails" when it is wholly on the other side, "unresolved" when it contains 0, "not run" without the
per-image metrics of both runs.

Seeds needed (unresolved rows): with d our difference, s2_seed the sample variance of the per-seed mean
differences, s2_img the within-seed sample variance of the per-unit differences (per image, or per scene mean
with the scene unit; mean over seeds) and N the units, the normal approximation of the interval's half-width
at n seeds is 1.96 * sqrt(s2_seed / n + s2_img / N); it falls below |d| for n > s2_seed / (d**2 / 1.96**2 -
s2_img / N). The image term does not shrink with more seeds (the test images stay the same), so where
d**2 / 1.96**2 <= s2_img / N no number of seeds suffices; the row then names the test units that would, at
unlimited seeds: N > 1.96**2 * s2_img / d**2, a lower bound. One seed gives no s2_seed: "n/a (one seed)".
With ``tables.seed_interval: t`` the count is that of the t interval instead (`seed_interval.seeds_to_decide`:
its Student quantile at the degrees of freedom n seeds would give, so small counts are not underestimated).
"""

from __future__ import annotations

import dataclasses
import io
import math
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from syn2real.report import convergence
from syn2real.report.published import published_value
from syn2real.report.seed_interval import seed_scene_t_interval, seeds_to_decide, variance_terms
from syn2real.report.significance import resample_weights, scene_labels, weighted_means
from syn2real.report.specs import TABLES, RowSpec, TableSpec
from syn2real.report.tables import metrics_file

RESAMPLES = 10_000
Z95 = 1.959964  # two-sided 95 % normal quantile, for the seeds-needed estimate
# abs_rel_median: AbsRel after per-image median scaling (evaluate's second mode), a secondary view: the paper's
# claims are on metric scale, and this one removes each image's global scale error, which dominates the
# training noise at night here (reports/experiments/test_size/README.md, section 3).
METRICS = ("abs_rel", "rmse", "abs_rel_median")
HEADERS = {"abs_rel": "AbsRel", "rmse": "RMSE (m)",
           "abs_rel_median": "AbsRel after per-image median scaling (secondary: scale removed)"}
DIGITS = {"abs_rel": 4, "rmse": 3, "abs_rel_median": 4}
HOLDS, FAILS, UNRESOLVED, NOT_RUN = "holds", "fails", "unresolved", "not run"
VERDICTS = (HOLDS, FAILS, UNRESOLVED, NOT_RUN)

Groups = Callable[[str], Iterable[str]]
SeedTables = dict[int | None, pd.DataFrame]  # seed (None: the plain-named run of train.seed) -> per-image table


@dataclasses.dataclass(frozen=True)
class PaperClaim:
    table: str        # TableSpec.name
    ours: str         # row label in that table
    baseline: str     # row label in that table
    text: str
    lower: bool = True  # the paper says ours has the lower error; False: the higher (L_feat)


CLAIMS: tuple[PaperClaim, ...] = (
    PaperClaim("table1", "Ours-Multi (ra-full)", "Manydepth + md4all (sa-ld)", "Ours-Multi beats Manydepth + md4all"),
    PaperClaim("table1", "Ours-Multi (ra-full)", "Manydepth (day model), multi", "Ours-Multi beats the day model"),
    PaperClaim("table2", "Ours-Single (ra-full)", "Manydepth + md4all (sa-ld)", "Ours-Single beats md4all"),
    PaperClaim("table2", "Ours-Single (ra-full)", "Manydepth (day model)", "Ours-Single beats the day model"),
    PaperClaim("table3", "Ours-Single (ra-full)", "Manydepth + md4all (sa-ld)", "zero-shot: Ours-Single beats md4all"),
    PaperClaim("table3", "Ours-Single (ra-full)", "Manydepth (day model)",
               "zero-shot: Ours-Single beats the day model"),
    PaperClaim("table4", "SA+L_feat", "SA", "L_feat raises the error of SA", lower=False),
    PaperClaim("table4", "SA+L_cv", "SA", "L_cv lowers the error of SA"),
    PaperClaim("table4", "SA+L_cv+RA", "SA+L_cv", "RA lowers the error of SA+L_cv"),
    PaperClaim("table4", "SA+L_cv+RA+CR", "SA+L_cv+RA", "CR lowers the error of SA+L_cv+RA"),
    PaperClaim("table4", "SA+L_cv+RA+CR+L_KL", "SA+L_cv+RA+CR", "L_KL lowers the error of SA+L_cv+RA+CR"),
    PaperClaim("table4", "SA+L_cv+RA+CR+L_KL", "SA", "the full pipeline lowers the error of SA"),
    PaperClaim("tableS1", "Structure Prior (ra-full)", "GAN (ra-gan)", "the structure prior beats the GAN"),
)


def resolve(claim: PaperClaim, tables: Sequence[TableSpec] = TABLES) -> tuple[TableSpec, RowSpec, RowSpec]:
    """The claim's table and its two rows (KeyError naming the label when specs.py no longer has it)."""
    spec = next(s for s in tables if s.name == claim.table)
    rows = {r.label: r for r in spec.rows}
    for label in (claim.ours, claim.baseline):
        if label not in rows:
            raise KeyError(f"claim {claim.text!r}: {spec.name} has no row {label!r}; rows: {sorted(rows)}")
    return spec, rows[claim.ours], rows[claim.baseline]


def seed_tables(metrics_dir: Path, test: str, row: RowSpec, seeds: Sequence[int | None]) -> SeedTables:
    """The per-image tables (``<metrics file stem>.tsv``) of the row at each seed that has one."""
    out: SeedTables = {}
    for seed in seeds:
        path = metrics_file(metrics_dir, test, row, seed).with_suffix(".tsv")
        if path.is_file():
            out[seed] = pd.read_csv(path, sep="\t", dtype={"condition": str})
    return out


def _paired(ours: pd.DataFrame, base: pd.DataFrame, what: str) -> pd.DataFrame:
    """Both runs' per-image rows side by side, by image ``index``; both must hold the same images."""
    joined = ours.merge(base, on="index", suffixes=("_ours", "_base"), validate="one_to_one")
    if len(joined) != len(ours) or len(joined) != len(base):
        raise ValueError(f"{what}: the two runs were evaluated on different images")
    return joined.sort_values("index")


class _EverySeed(dict):
    """The per-image table of a run that is not replicated (only its plain-named model exists, e.g. the
    day model, which the replicate chains share): the same table at every seed the other run has."""

    def __contains__(self, seed: object) -> bool:
        return True

    def __missing__(self, seed: int | None) -> pd.DataFrame:
        return dict.__getitem__(self, None)


def shared_model_at_every_seed(tables: SeedTables) -> SeedTables:
    """`tables` unchanged, or, when it holds only the plain-named seed, a view of it valid at every seed."""
    return _EverySeed(tables) if list(tables) == [None] else tables


def trained_once(tables: SeedTables, other: SeedTables) -> bool:
    """Whether `tables` is one training (the plain-named run only) judged against a replicated `other`, as the
    day model is against every chain trained from it: the interval then holds the other run's seed noise and
    the test scenes', none of this model's own training noise."""
    return list(tables) == [None] and len(other) > 1


def difference_matrix(ours: SeedTables, base: SeedTables, condition: str, metric: str, groups: Groups,
                      what: str, unit: str = "image"
                      ) -> tuple[list[int | None], np.ndarray, np.ndarray, np.ndarray | None] | None:
    """Per seed and image, baseline - ours, for the images of one condition group.

    Args:
        ours, base: per-image tables by seed (`seed_tables`).
        condition: condition group; `groups` maps an image's condition label to its groups.
        metric: per-image column, e.g. ``abs_rel``.
        what: names the comparison in errors.
        unit: ``scene`` also returns each image's scene (the bootstrap's clusters), ``image`` None for them.

    Returns:
        ``(seeds, diff, baseline, clusters)``: the seeds both runs have (a run that is not replicated counts
        as the same model at every seed), ``diff[s, i]`` = baseline - ours of image i
        (index order, the same images at every seed) at seed s, (S, N), the baseline's values, (S, N), and
        the images' scenes, (N,) or None; None when no seed is common or no image is in the condition.
    """
    ours, base = shared_model_at_every_seed(ours), shared_model_at_every_seed(base)
    replicated = base if isinstance(ours, _EverySeed) else ours
    seeds = [s for s in replicated if s in ours and s in base]
    diffs, bases, index, clusters = [], [], None, None
    for seed in seeds:
        joined = _paired(ours[seed], base[seed], f"{what}, seed {'train.seed' if seed is None else seed}")
        part = joined[[condition in groups(c) for c in joined["condition_ours"]]]
        if f"{metric}_base" not in part or f"{metric}_ours" not in part:
            return None  # an evaluation from before that column existed: not run, not an error
        if index is None:
            index, clusters = part["index"].to_numpy(), scene_labels(part, unit)
        elif not np.array_equal(index, part["index"].to_numpy()):
            raise ValueError(f"{what}: the seeds were evaluated on different {condition} images")
        bases.append(part[f"{metric}_base"].to_numpy(np.float64))
        diffs.append(bases[-1] - part[f"{metric}_ours"].to_numpy(np.float64))
    if not seeds or index.size == 0:
        return None
    return seeds, np.stack(diffs), np.stack(bases), clusters


def seed_image_bootstrap(diff: np.ndarray, resamples: int = RESAMPLES, seed: int = 0,
                         clusters: np.ndarray | None = None) -> tuple[float, float, float]:
    """Mean of ``diff`` and its 95 % percentile interval, resampling seeds and images together.

    Args:
        diff: baseline - ours, (S seeds, N images), images paired across seeds.
        resamples: bootstrap resamples.
        seed: resampling seed (the result is deterministic).
        clusters: (N,) scene of each image to draw whole scenes; None draws images.

    Returns:
        ``(mean, low, high)``; with S = 1 exactly `significance.paired_bootstrap` of the one row.
    """
    diff = np.asarray(diff, dtype=np.float64)
    if diff.ndim != 2 or diff.size == 0:
        raise ValueError(f"need a non-empty (seeds, images) array, got shape {diff.shape}")
    n_seeds, n_images = diff.shape
    rng = np.random.default_rng(seed)
    # Images first, drawn as paired_bootstrap draws them, so one seed reproduces significance.md exactly.
    images = resample_weights(rng, clusters, n_images, resamples)         # (R, N): times each image is drawn
    seeds = rng.integers(0, n_seeds, size=(resamples, n_seeds))
    weights = (seeds[:, :, None] == np.arange(n_seeds)).sum(1) / n_seeds  # (R, S): share of each seed drawn
    per_image = weights @ diff if n_seeds > 1 else diff[0]                 # mean over the drawn seeds
    stats = weighted_means(images, per_image)                              # mean over the drawn images
    low, high = np.percentile(stats, [2.5, 97.5])
    return float(diff.mean()), float(low), float(high)


def seeds_needed(diff: np.ndarray, z: float = Z95, clusters: np.ndarray | None = None, interval: str = "bootstrap"
                 ) -> str:
    """Seeds at which the interval's half-width would fall below |difference| (module docstring's formula;
    ``interval: t``: that of the t interval, `seed_interval.seeds_to_decide`).

    Args:
        diff: baseline - ours, (S seeds, N images).
        z: normal quantile of the interval.
        clusters: (N,) scene of each image: the image term then uses the per-scene mean differences.
        interval: params tables.seed_interval, ``t`` or ``bootstrap``.

    Returns:
        A count (at least one more seed than now), ``"n/a (one seed)"`` or ``"never at N images (≥ M at
        many seeds)"`` (``scenes`` with `clusters`), M the smallest test set that unlimited seeds would need.
    """
    n_seeds = diff.shape[0]
    if n_seeds < 2:
        return "n/a (one seed)"
    if interval == "t":
        return _seeds_needed_t(diff, z, clusters)
    units, noun = (diff, "images") if clusters is None else (_cluster_means(diff, clusters), "scenes")
    n_units = units.shape[1]
    s2_seed = float(diff.mean(1).var(ddof=1))
    s2_img = float(units.var(axis=1, ddof=1).mean()) if n_units > 1 else 0.0
    mean2 = float(diff.mean()) ** 2
    room = mean2 / z ** 2 - s2_img / n_units
    if room <= 0:
        if mean2 == 0:
            return f"never at {n_units} {noun}"
        # The test data that would suffice once seeds are many (s2_seed / n -> 0): a lower bound on its size.
        return f"never at {n_units} {noun} (≥ {math.floor(s2_img * z ** 2 / mean2) + 1} at many seeds)"
    return str(max(math.floor(s2_seed / room) + 1, n_seeds + 1))


def _seeds_needed_t(diff: np.ndarray, z: float, clusters: np.ndarray | None) -> str:
    """`seeds_needed` for the t interval: a count, or "never at K scenes (≥ M at many seeds)" with M the test
    scenes (images) at which the scene term alone would be narrow enough, a lower bound."""
    needed = seeds_to_decide(diff, clusters)
    if needed is not None:
        return str(needed)
    _, v_scene, _, n_units = variance_terms(diff, clusters)
    noun, mean2 = ("images" if clusters is None else "scenes"), float(diff.mean()) ** 2
    if mean2 == 0:
        return f"never at {n_units} {noun}"
    return f"never at {n_units} {noun} (≥ {math.floor(v_scene * n_units * z ** 2 / mean2) + 1} at many seeds)"


def _cluster_means(diff: np.ndarray, clusters: np.ndarray) -> np.ndarray:
    """(S, K): per seed, the mean of `diff` (S, N) over the images of each of the K clusters."""
    _, member = np.unique(np.asarray(clusters), return_inverse=True)
    sums = np.stack([np.bincount(member, weights=row) for row in diff])
    return sums / np.bincount(member)


def verdict(low: float, high: float, lower: bool = True) -> str:
    """`HOLDS` / `FAILS` when the interval of baseline - ours is wholly on / against the claim's side
    (`lower`: the claim is that ours has the lower error), else `UNRESOLVED`."""
    if low > 0:
        return HOLDS if lower else FAILS
    if high < 0:
        return FAILS if lower else HOLDS
    return UNRESOLVED


def paper_difference(spec: TableSpec, ours: RowSpec, base: RowSpec, condition: str, metric: str) -> float | None:
    """The paper's (baseline - ours) / baseline in percent, or None where it lacks either row."""
    if not ours.published or not base.published:
        return None
    o = published_value(spec.paper_table, ours.published, condition, metric)
    b = published_value(spec.paper_table, base.published, condition, metric)
    return None if o is None or b is None or b == 0 else 100.0 * (b - o) / b


def _seed_names(seeds: Iterable[int | None], train_seed: int) -> str:
    return ", ".join(str(train_seed if s is None else s) for s in seeds)


def flag_text(status: Mapping[str, Mapping[int | None, str]], train_seed: int) -> str:
    """``UNCONVERGED: ours seed 2`` (which model, which seeds), ``convergence unknown``, or empty.

    Args:
        status: ``{"ours" | "baseline": {seed: convergence status}}``.
        train_seed: the seed of the plain-named runs (seed None).
    """
    bad = [f"{who} seed {_seed_names([s for s, v in per.items() if v == convergence.UNCONVERGED], train_seed)}"
           for who, per in status.items() if convergence.UNCONVERGED in per.values()]
    if bad:
        return "UNCONVERGED: " + "; ".join(bad)
    if any(convergence.UNKNOWN in per.values() for per in status.values()):
        return "convergence unknown"
    return ""


def interval_of(diff: np.ndarray, resamples: int, clusters: np.ndarray | None = None,
                interval: str = "t") -> tuple[float, float, float]:
    """``(mean, low, high)`` of baseline - ours: `seed_interval.seed_scene_t_interval` (``interval: t``, two
    seeds or more) or the seed x image percentile bootstrap (``bootstrap``; always with one seed)."""
    if interval == "t" and diff.shape[0] > 1:
        return seed_scene_t_interval(diff, clusters)
    if interval not in ("t", "bootstrap"):
        raise ValueError(f"unknown interval {interval!r}; use 't' or 'bootstrap' (params tables.seed_interval)")
    return seed_image_bootstrap(diff, resamples, clusters=clusters)


def measure(diff: np.ndarray, baseline: np.ndarray, lower: bool, resamples: int,
            clusters: np.ndarray | None = None, interval: str = "t") -> dict:
    """Our difference (absolute and relative), its interval (`interval_of`), the verdict and the seeds needed
    (`clusters`: the images' scenes for the scene bootstrap, None for the image one)."""
    mean, low, high = interval_of(diff, resamples, clusters, interval)
    judged = verdict(low, high, lower)
    base_mean = float(baseline.mean())
    return {"our_diff": mean, "our_diff_pct": 100.0 * mean / base_mean if base_mean else math.nan,
            "ci_low": low, "ci_high": high, "n_seeds": diff.shape[0], "n_images": diff.shape[1],
            "n_scenes": diff.shape[1] if clusters is None else len(set(clusters)),
            "verdict": judged,
            "seeds_needed": seeds_needed(diff, clusters=clusters, interval=interval) if judged == UNRESOLVED else ""}


def _not_measured() -> dict:
    return {"our_diff": math.nan, "our_diff_pct": math.nan, "ci_low": math.nan, "ci_high": math.nan,
            "n_seeds": 0, "n_images": 0, "n_scenes": 0, "verdict": NOT_RUN, "seeds_needed": ""}


def run_flags(a: SeedTables, b: SeedTables, ours: RowSpec, base: RowSpec, models_dir: Path | None,
              train_seed: int) -> tuple[dict[str, dict[int | None, str]], str, str]:
    """Both runs' convergence per seed, which side (if any) is trained once, and the row's flag text.

    Args:
        a, b: ours' and the baseline's per-image tables by seed (`seed_tables`).
        ours, base: their rows; models_dir, train_seed: as `claim_records`.

    Returns:
        ``(status, once, flag)``: ``{"ours" | "baseline": {seed: status}}`` (a side trained once at its one
        seed only), ``"ours"``, ``"baseline"`` or ``""``, and e.g. ``UNCONVERGED: ours seed 1, 2; baseline
        seed 1; baseline trained once: ...``.
    """
    once = {"ours": trained_once(a, b), "baseline": trained_once(b, a)}
    every_a, every_b = shared_model_at_every_seed(a), shared_model_at_every_seed(b)
    used = [s for s in (b if once["ours"] else a) if s in every_a and s in every_b] or [None]
    status = {who: {s: convergence.run_status(models_dir, row.model_ds, row.run, s)
                    for s in ([None] if once[who] else used)}
              for who, row in (("ours", ours), ("baseline", base))}
    single = next((who for who, is_once in once.items() if is_once), "")
    note = f"{single} trained once: its training noise is not in the interval" if single else ""
    return status, single, "; ".join(filter(None, (flag_text(status, train_seed), note)))


def claim_records(claim: PaperClaim, metrics_dir: Path, groups: Groups, seeds: Sequence[int | None],
                  resamples: int = RESAMPLES, models_dir: Path | None = None, train_seed: int = 0,
                  unit: str = "scene", interval: str = "t") -> list[dict]:
    """The claim judged per condition of its table and per metric (`METRICS`).

    Args:
        claim: one of `CLAIMS`.
        metrics_dir: the evaluate stage's folder (per-image ``.tsv`` files).
        groups: an image's condition label -> its condition groups.
        seeds: None (the plain-named runs) and the replicate seeds; the claim uses those both runs have.
        resamples: bootstrap resamples.
        models_dir: folder of the runs' train.json (None: convergence unknown).
        train_seed: params train.seed, the name of seed None in the output.
        unit: what the bootstrap draws, ``scene`` or ``image`` (params tables.bootstrap_unit).
        interval: ``t`` or ``bootstrap`` at two seeds or more (params tables.seed_interval; `interval_of`).

    Returns:
        One record per (condition, metric); verdict "not run" where either run lacks per-image metrics.
    """
    spec, ours, base = resolve(claim)
    a, b = seed_tables(metrics_dir, spec.test, ours, seeds), seed_tables(metrics_dir, spec.test, base, seeds)
    status, once, flag = run_flags(a, b, ours, base, models_dir, train_seed)
    what = f"{spec.name}: {ours.label} vs {base.label}"
    records = []
    for cond in spec.conditions:
        for metric in METRICS:
            found = difference_matrix(a, b, cond, metric, groups, what, unit)
            paper = paper_difference(spec, ours, base, cond, metric)
            rec = {"table": spec.name, "claim": claim.text, "ours": ours.label, "baseline": base.label,
                   "condition": cond, "metric": metric, "paper_side": "ours lower" if claim.lower else "ours higher",
                   "paper_diff_pct": paper, "paper_agrees": None if paper is None else (paper > 0) == claim.lower}
            if found is None:
                rec.update(_not_measured())
            else:
                _, diff, baseline, scenes = found
                rec.update(measure(diff, baseline, claim.lower, resamples, scenes, interval))
            rec.update({"seeds": _seed_names(found[0], train_seed) if found else "",
                        "ours_convergence": convergence.combine(status["ours"].values()),
                        "baseline_convergence": convergence.combine(status["baseline"].values()),
                        "trained_once": once, "flag": flag if found else ""})  # not run: nothing to flag
            records.append(rec)
    return records


def claims_frame(metrics_dir: Path, groups: Groups, replicate_seeds: Sequence[int] = (),
                 resamples: int = RESAMPLES, models_dir: Path | None = None, train_seed: int = 0,
                 unit: str = "scene", claims: Sequence[PaperClaim] = CLAIMS, interval: str = "t") -> pd.DataFrame:
    """Every claim as one frame: the plain-named runs (train.seed) and their ``-s<seed>`` replicates."""
    seeds: list[int | None] = [None, *replicate_seeds]
    return pd.DataFrame.from_records([rec for claim in claims for rec in claim_records(
        claim, metrics_dir, groups, seeds, resamples, models_dir, train_seed, unit, interval)])


def _counts(frame: pd.DataFrame, metric: str) -> str:
    """``30 rows: 10 holds, 2 fails, 18 unresolved`` ("not run" only when there are such rows)."""
    verdicts = frame.loc[frame["metric"] == metric, "verdict"]
    parts = [f"{int((verdicts == v).sum())} {v}" for v in VERDICTS if v != NOT_RUN or (verdicts == v).any()]
    return f"{len(verdicts)} rows: " + ", ".join(parts)


def summary(frame: pd.DataFrame) -> str:
    """The paragraph at the top of claims.md: how many claims hold, fail, are unresolved."""
    primary = frame[frame["metric"] == "abs_rel"]
    unconverged = int(primary["flag"].str.startswith("UNCONVERGED").sum())
    unknown = int(primary["flag"].str.startswith("convergence unknown").sum())
    once = int((primary["trained_once"] != "").sum()) if "trained_once" in primary else 0
    most = int(primary["n_seeds"].max()) if len(primary) else 0
    one = int((primary["n_seeds"] == 1).sum())
    n_claims = len(set(zip(frame["table"], frame["claim"])))
    return (f"**Summary.** {n_claims} claims of the paper, judged per condition. On AbsRel, the "
            f"primary metric, {_counts(frame, 'abs_rel')}; on RMSE, {_counts(frame, 'rmse')}; on median-scaled "
            f"AbsRel (secondary, scale removed), {_counts(frame, 'abs_rel_median')}. "
            f"{unconverged} of the AbsRel rows involve a model that did not converge (flag UNCONVERGED: read them "
            f"as a statement about that training run, not the method) and {unknown} have unknown convergence. "
            f"The intervals use up to {most} seed(s); {one} AbsRel row(s) rest on one seed, where the interval is "
            "the test-set bootstrap alone (test-image noise, not training noise). "
            f"{once} AbsRel row(s) judge a model trained once (the day model, which every chain shares) against "
            "replicated runs: their interval holds the replicated run's seed noise and the test scenes', not the "
            "single model's own training noise (flag: trained once).")


def _number(value: float, digits: int, pct: bool = False) -> str:
    if value is None or pd.isna(value):
        return "n/a"
    return f"{value:+.1f} %" if pct else f"{value:+.{digits}f}"


def _md_row(r: Mapping) -> str:
    d = DIGITS[r["metric"]]
    paper = _number(r["paper_diff_pct"], d, pct=True)
    if r["paper_agrees"] is not None and not pd.isna(r["paper_agrees"]) and not r["paper_agrees"]:
        paper += " (against the claim)"
    ours = "-" if r["verdict"] == NOT_RUN else f"{_number(r['our_diff'], d)} ({_number(r['our_diff_pct'], d, True)})"
    ci = "-" if r["verdict"] == NOT_RUN else f"[{_number(r['ci_low'], d)}, {_number(r['ci_high'], d)}]"
    cells = [r["table"], r["claim"], r["ours"], r["baseline"], r["condition"], paper, ours, ci,
             f"{r['n_seeds']} ({r['seeds']})" if r["seeds"] else "0", f"{r['n_images']} / {r['n_scenes']}",
             f"**{r['verdict']}**",
             r["seeds_needed"] or "-", r["flag"] or "-"]
    return "| " + " | ".join(cells) + " |"


MD_HEADER = ("| Table | Claim | Ours | Baseline | Condition | Paper's Δ | Our Δ (rel.) | 95 % interval | Seeds | "
             "Images / scenes | Verdict | Seeds needed | Flag |")


def _interval_text(resamples: int, unit: str, interval: str) -> str:
    drawn = ("whole test scenes with replacement (every image of a drawn scene; the frames of one scene are "
             "not independent)" if unit == "scene" else "the images with replacement")
    boot = (f"paired bootstrap over seeds and test images together, {resamples} resamples "
            "(seed 0). Each resample draws the seeds with replacement from those both runs were evaluated at, and "
            f"{drawn} (one draw shared by both runs and every drawn seed, images paired by `index`; params "
            "`tables.bootstrap_unit`), and takes the mean of baseline - ours over the drawn (seed, image) pairs. With "
            "one seed it reduces to the bootstrap of significance.md (same numbers): it then measures test-image "
            "noise only, not training noise.")
    if interval == "bootstrap":
        return f"- **95 % interval** (`tables.seed_interval: bootstrap`): {boot}"
    clusters = "test scenes" if unit == "scene" else "test images"
    return ("- **95 % interval** (`tables.seed_interval: t`): with two seeds or more, mean ± t · sqrt(V), V = the "
            f"variance of the per-seed means / S (training noise) + the cluster-robust variance over the {clusters} "
            "of the seed-averaged differences (test noise), t the Student quantile at their Welch-Satterthwaite "
            "degrees of freedom (at two seeds dominated by training noise: 1, t = 12.7). A percentile bootstrap over "
            "2-3 seeds excludes 0 whenever every seed agrees in sign, so it decides a null difference far more often "
            f"than 5 % (src/syn2real/report/seed_interval.py). With one seed: {boot}")


def _seeds_needed_text(interval: str) -> str:
    if interval == "t":
        return ("- **Seeds needed** (unresolved rows): the smallest n (at least one more than now) at which the t "
                "interval above would exclude 0, were the seed variance and the test-scene term as measured: "
                "mean ± t(df(n)) · sqrt(s2_seed / n + V_scene) with s2_seed the sample variance of the per-seed mean "
                "differences. The scene term does not shrink with seeds (the test set stays the same): where it "
                "alone is too wide the row says \"never at N scenes\" (images with the image unit: more test data "
                "needed), with the N at which it would not be at unlimited seeds, N > 1.96² · N · V_scene / Δ² (a "
                "lower bound). One seed has no between-seed variance: \"n/a (one seed)\". It is a rough guide, not a "
                "promise: it takes the measured difference for the true one, and the rows nearest to deciding are "
                "those whose measured difference is largest by chance (of four rows it put at 4 seeds, a fourth seed "
                "decided one; of the two it put at 6 after four seeds, seeds 5 and 6 decided both, and two of the "
                "four it put at 7-8; of the four it put at 7-8 after six seeds, seeds 7 and 8 decided one: "
                "reports/experiments/test_size/README.md, sections 4, 6 and 7).")
    return ("- **Seeds needed** (unresolved rows): the smallest n with 1.96 * sqrt(s2_seed / n + s2_img / N) < |Δ|, "
            "i.e. n > s2_seed / (Δ² / 1.96² - s2_img / N), where s2_seed is the sample variance of the per-seed "
            "mean differences, s2_img the within-seed variance of the per-image (scene unit: per-scene mean) "
            "differences (mean over seeds) and N the images (scenes) now; at least one more seed than now. The "
            "image term does not shrink with seeds (the test images stay the same): where Δ² / 1.96² <= s2_img / N "
            "it says \"never at N images\" (or scenes: more test data needed), with the N that would suffice at "
            "unlimited seeds, N > 1.96² s2_img / Δ² (a lower bound). One seed has no between-seed variance: "
            "\"n/a (one seed)\".")


def how_to_read(resamples: int, unit: str = "scene", interval: str = "t") -> list[str]:
    """The reading guide under the summary: signs, interval, verdict, seeds needed."""
    return [
        "How to read it:", "",
        "- **Δ = baseline - ours**, so positive means ours has the lower error; *rel.* divides by the baseline's "
        "mean. The paper's Δ is the same relative difference of its published per-condition means on the real "
        "datasets, (baseline - ours) / baseline; \"(against the claim)\" marks a condition where the paper's own "
        "numbers go the other way. Raw metric scale, except the last table: AbsRel after scaling each prediction "
        "by median(ground truth) / median(prediction) of its image (evaluate's second mode; the paper publishes "
        "no such numbers). It asks whether the depth *structure* differs once each image's global scale error "
        "is removed; the claims themselves are on metric scale, so it is a reading aid, not a verdict.",
        _interval_text(resamples, unit, interval),
        "- **Verdict**: *holds* when the whole interval is on the claim's side (every claim says ours has the "
        "lower error, except \"L_feat raises the error of SA\"), *fails* when it is wholly on the other side, "
        "*unresolved* when it contains 0, *not run* without both runs' per-image metrics.",
        _seeds_needed_text(interval),
        "- **Flag**: UNCONVERGED names the model and seeds whose train.json has `convergence.converged` false; "
        "\"convergence unknown\" where train.json or the key is missing; \"trained once\" where one side is a "
        "single training judged at every seed of the other (the day model): another training of it could move "
        "the row by more than its interval says.",
        "- Table 4 pairs: each step vs the row it builds on, except SA+L_cv vs SA (L_feat and L_cv are "
        "alternatives), plus the overall SA+L_cv+RA+CR+L_KL vs SA.", ""]


def render(frame: pd.DataFrame, resamples: int = RESAMPLES, unit: str = "scene",
           interval: str = "t") -> dict[str, str]:
    """``{"md": ..., "csv": ...}``: the summary, the reading guide, then one table per metric."""
    lines = ["# Claims of the paper: holds, fails or unresolved", "", summary(frame), "",
             *how_to_read(resamples, unit, interval)]
    for metric in METRICS:
        sub = frame[frame["metric"] == metric]
        lines += [f"## {HEADERS[metric]}{' (primary)' if metric == 'abs_rel' else ''}", "", MD_HEADER,
                  "|" + "---|" * MD_HEADER.count(" | ") + "---|"]
        lines += [_md_row(r) for r in sub.to_dict("records")] + [""]
    buf = io.StringIO()
    frame.to_csv(buf, index=False, float_format="%.6g")
    return {"md": "\n".join(lines), "csv": buf.getvalue()}
