"""Analysis figures of the adaptation stages: the synthetic-to-real gap (issue 4) and consistency maps (issue 5).

* **Gap**: the paired oracle (`oracle.csv`) holds the very same frame rendered under every condition, so the
  SA model can be scored on a *synthetic* adverse image (Φ_aug applied to the oracle's day image, as the pair
  stage does) and on the *real* adverse render of the same frame, against the same ground truth. The relative
  gap 100 (AbsRel_real - AbsRel_syn) / AbsRel_syn is what Real Adaptation exists to close (the paper: ~70 % on
  real night).
* **Consistency maps** (paper Fig. 5): on real night / rain images, the frozen day model's depth D_day, the
  SA model's D_syn and C = exp(-β |D_syn - D_day| / D_syn) (`syn2real.losses.reweight.consistency_map`).

Inference on the oracle is single-frame (both network inputs the current frame): the oracle renders only the
centre frame under every condition, so no previous adverse frame exists. Consistency maps use index rows and
are multi-frame (-1, 0), as the RA stage's frozen teachers see them.
"""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path
from typing import Any, Callable, Iterable, Literal, Mapping, Sequence

import numpy as np
import torch
from torch import Tensor

from syn2real.errors import DataError
from syn2real.evaluation.inference import EvalProtocol, predict_depth, score_batch
from syn2real.io import atomic_path
from syn2real.losses.reweight import consistency_map
from syn2real.precision import autocast

Translate = Callable[[np.ndarray, str, str], np.ndarray]  # (day uint8 (H, W, 3), condition, key) -> uint8
Predict = Callable[[Tensor, Tensor], Tensor]  # (images (B, 3, H, W) in [0, 1], K (B, 4, 4)) -> depth (B, 1, H, W)
KINDS = ("synthetic", "real")


@dataclasses.dataclass(frozen=True)
class OracleFrame:
    """One oracle frame: its day image, synthetic and real adverse versions, GT and intrinsics.

    Images are uint8 (H, W, 3) RGB at the network size; `gt` is float32 (Hgt, Wgt) metres (0 = invalid) at the
    stored resolution; `K` is float64 (4, 4) at the network size.
    """

    scene: str
    frame: int
    day: np.ndarray
    synthetic: dict[str, np.ndarray]
    real: dict[str, np.ndarray]
    gt: np.ndarray
    K: np.ndarray


def read_oracle(raw: Path) -> list[dict[str, str]]:
    """Rows of `<raw>/oracle.csv` (one per frame x condition); a missing or empty table is a DataError."""
    path = Path(raw) / "oracle.csv"
    if not path.is_file():
        raise DataError(f"'{path}' does not exist: the paired oracle is written by the embedded world's "
                        f"generate stage only; run `syn2real generate` (data.source: procedural) first.")
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise DataError(f"'{path}' has no rows; raise 'world.oracle_frames' in params.yaml and rerun generate.")
    return rows


def group_oracle(rows: Iterable[Mapping[str, str]]) -> dict[tuple[str, int], dict[str, Mapping[str, str]]]:
    """{(scene, frame): {condition: row}} in file order."""
    groups: dict[tuple[str, int], dict[str, Mapping[str, str]]] = {}
    for row in rows:
        groups.setdefault((row["scene"], int(row["frame"])), {})[row["condition"]] = row
    return groups


def load_oracle_frames(raw: Path, rows: Iterable[Mapping[str, str]], translate: Translate,
                       conditions: Sequence[str], translate_size: tuple[int, int], net_size: tuple[int, int],
                       gt_column: str) -> list[OracleFrame]:
    """Every oracle frame that has a day render, with Φ_aug versions and the real renders of `conditions`.

    Args:
        raw: the raw dataset folder (oracle paths are relative to it).
        rows: `oracle.csv` rows.
        translate: Φ_aug; sees the day image resized to `translate_size` and its relative path as the key,
            exactly as the pair stage does; its output is then resized to `net_size` (as the SA loader does).
        conditions: adverse conditions to compare (those without a real render are skipped per frame).
        translate_size, net_size: (H, W).
        gt_column: `lidar` (nuScenes-like evaluation) or `depth` (dense).
    """
    from syn2real.data.frames import read_depth, read_rgb, resize, scale_intrinsics

    raw, frames = Path(raw), []
    for (scene, frame), per in group_oracle(rows).items():
        if "day" not in per:
            continue
        day_row = per["day"]
        day = resize(read_rgb(raw / day_row["image"]), *translate_size)
        synthetic = {c: resize(translate(day, c, day_row["image"]), *net_size) for c in conditions if c in per}
        real = {c: resize(read_rgb(raw / per[c]["image"]), *net_size) for c in synthetic}
        src_hw = (int(day_row["height"]), int(day_row["width"]))
        K = scale_intrinsics(*(float(day_row[k]) for k in ("fx", "fy", "cx", "cy")), src_hw, net_size)
        frames.append(OracleFrame(scene, frame, resize(day, *net_size), synthetic, real,
                                  read_depth(raw / day_row[gt_column]), K))
    if not frames:
        raise DataError(f"no oracle frame under '{raw}' has a day render; rerun `syn2real generate`.")
    return frames


def model_predictor(model: Any, device: torch.device, precision: str = "fp32") -> Predict:
    """Single-frame depth (both inputs the current frame, pose from the pose net) as a `Predict`."""
    def predict(images: Tensor, K: Tensor) -> Tensor:
        batch = {("color", 0, 0): images.to(device), ("K", 0): K.to(device),
                 ("inv_K", 0): torch.linalg.inv(K).to(device)}
        with torch.inference_mode(), autocast(device, precision):
            return predict_depth(model, batch, "single").float().cpu()

    return predict


def _to_batch(images: Sequence[np.ndarray]) -> Tensor:
    return torch.from_numpy(np.stack(images)).permute(0, 3, 1, 2).float().div(255.0)


def predict_oracle(frames: Sequence[OracleFrame], predict: Predict) -> dict[tuple[str, str], dict[int, Tensor]]:
    """Depth of every oracle image: {(condition, kind): {frame position: (1, H, W)}}; day is ("day", "real")."""
    K = torch.from_numpy(np.stack([f.K for f in frames])).float()
    groups: dict[tuple[str, str], list[tuple[int, np.ndarray]]] = {("day", "real"): list(enumerate(
        f.day for f in frames))}
    for i, f in enumerate(frames):
        for kind in KINDS:
            for cond, img in getattr(f, kind).items():
                groups.setdefault((cond, kind), []).append((i, img))
    out: dict[tuple[str, str], dict[int, Tensor]] = {}
    for key, items in groups.items():
        pos = [i for i, _ in items]
        depth = predict(_to_batch([img for _, img in items]), K[pos])
        out[key] = {i: d for i, d in zip(pos, depth)}
    return out


def score_oracle(frames: Sequence[OracleFrame], preds: Mapping[tuple[str, str], Mapping[int, Tensor]],
                 protocol: EvalProtocol) -> dict[tuple[str, str], list[dict[str, float]]]:
    """Per-image metrics rows (`frame_pos`, raw and `_median` metrics) of every prediction against its GT."""
    scores = {}
    for key, per_frame in preds.items():
        pos = sorted(per_frame)
        gt = torch.from_numpy(np.stack([frames[i].gt for i in pos]))[:, None]
        rows = score_batch(gt, torch.stack([per_frame[i] for i in pos]), protocol)
        scores[key] = [{"frame_pos": i, **r} for i, r in zip(pos, rows) if r is not None]
    return scores


def relative_gap_pct(synthetic: float, real: float) -> float | None:
    """100 (real - synthetic) / synthetic; None when the synthetic error is 0 (the gap is unbounded)."""
    if synthetic == 0.0:
        return None
    return 100.0 * (real - synthetic) / synthetic


def _mean(rows: Sequence[Mapping[str, float]], key: str) -> float:
    return float(np.mean([r[key] for r in rows]))


def paired_se(synthetic: Sequence[Mapping[str, float]], real: Sequence[Mapping[str, float]]) -> float | None:
    """Standard error of the mean per-frame AbsRel difference (real - synthetic) on the frames both scored.

    The images are paired (same frame, same GT), so this is the uncertainty of the gap's numerator; None with
    fewer than two frames.
    """
    syn = {r["frame_pos"]: r["abs_rel"] for r in synthetic}
    diffs = [r["abs_rel"] - syn[r["frame_pos"]] for r in real if r["frame_pos"] in syn]
    return float(np.std(diffs, ddof=1) / np.sqrt(len(diffs))) if len(diffs) > 1 else None


def summarize_gap(scores: Mapping[tuple[str, str], Sequence[Mapping[str, float]]]) -> dict[str, dict]:
    """The gap JSON: per adverse condition the mean per-image AbsRel on synthetic and real images, the gap.

    Returns:
        {"day": {"abs_rel", "abs_rel_median", "count"}, "<condition>": {"abs_rel_synthetic", "abs_rel_real",
        "gap_pct", "abs_rel_median_synthetic", "abs_rel_median_real", "gap_median_pct", "abs_rel_diff_se",
        "count"}, ...}; `gap_pct` is null when the synthetic AbsRel is 0, `abs_rel_diff_se` (see `paired_se`)
        with one frame. Conditions without scored images are left out.
    """
    out: dict[str, dict] = {}
    day = scores.get(("day", "real"), [])
    if day:
        out["day"] = {"abs_rel": _mean(day, "abs_rel"), "abs_rel_median": _mean(day, "abs_rel_median"),
                      "count": len(day)}
    conditions = sorted({c for c, kind in scores if kind == "synthetic"})
    for cond in conditions:
        syn, real = scores.get((cond, "synthetic"), []), scores.get((cond, "real"), [])
        if not syn or not real:
            continue
        entry: dict[str, Any] = {"count": min(len(syn), len(real)), "abs_rel_diff_se": paired_se(syn, real)}
        for metric, suffix in (("abs_rel", ""), ("abs_rel_median", "_median")):
            s, r = _mean(syn, metric), _mean(real, metric)
            entry.update({f"{metric}_synthetic": s, f"{metric}_real": r, f"gap{suffix}_pct": relative_gap_pct(s, r)})
        out[cond] = entry
    if not set(out) - {"day"}:
        raise DataError("no adverse oracle image had valid ground truth (or no condition of 'pair.conditions' "
                        "has a real oracle render); check oracle.csv and 'evaluate.caps'.")
    return out


def pick_rows(conditions: Sequence[str], wanted: Sequence[str], per_condition: int) -> list[int]:
    """Evenly spaced row positions of each wanted condition (deterministic), in `wanted` order."""
    cond = np.asarray(conditions)
    picks: list[int] = []
    for c in wanted:
        pos = np.flatnonzero(cond == c)
        if len(pos) and per_condition:
            picks += pos[np.linspace(0, len(pos) - 1, min(per_condition, len(pos))).round().astype(int)].tolist()
    return picks


def consistency_panels(day_model: Any, sa_model: Any, batch: Mapping[Any, Any], beta: float,
                       denominator: Literal["paper", "code"]) -> dict[str, Tensor]:
    """Multi-frame D_day, D_syn (B, 1, H, W) of a DepthDataset batch and C = consistency_map(D_syn, D_day)."""
    with torch.inference_mode():
        d_day = predict_depth(day_model, batch, "multi").float()
        d_syn = predict_depth(sa_model, batch, "multi").float()
    return {"d_day": d_day, "d_syn": d_syn, "C": consistency_map(d_syn, d_day, beta, denominator)}


# ---------------------------------------------------------------------------------------------------------
# Drawing


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, out: Path) -> None:
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    _pyplot().close(fig)


def _panel(ax: Any, img: np.ndarray, title: str | None = None, **kw: Any) -> Any:
    shown = ax.imshow(img, **kw)
    ax.set_xticks([]), ax.set_yticks([])
    if title:
        ax.set_title(title, fontsize=7)
    return shown


def draw_synthetic_vs_real(frames: Sequence[OracleFrame], preds: Mapping[tuple[str, str], Mapping[int, Tensor]],
                           gap: Mapping[str, Mapping[str, Any]], out: Path, max_frames: int, run: str) -> None:
    """Rows: image then depth per oracle frame; columns: day, then synthetic / real per adverse condition."""
    from syn2real.report.figures import colorize_depth

    plt = _pyplot()
    conditions = [c for c in gap if c != "day"]
    cols = [("day", "real")] + [(c, k) for c in conditions for k in KINDS]
    shown = list(range(min(max_frames, len(frames))))
    aspect = frames[0].day.shape[0] / frames[0].day.shape[1]
    fig, axes = plt.subplots(2 * len(shown), len(cols), squeeze=False, layout="constrained",
                             figsize=(2.6 * len(cols), (2.6 * aspect + 0.25) * 2 * len(shown) + 0.5))
    for r, i in enumerate(shown):
        f = frames[i]
        # one colour scale per frame, from the day prediction, so each adverse depth reads against day
        vmax = float(np.percentile(1.0 / preds[("day", "real")][i].clamp_min(1e-6).numpy(), 95))
        for c, (cond, kind) in enumerate(cols):
            img = f.day if cond == "day" else getattr(f, kind)[cond]
            title = "day" if cond == "day" else f"{kind} {cond}"
            _panel(axes[2 * r, c], img, f"{title} ({f.scene}/{f.frame})")
            depth = preds[(cond, kind)][i][0].numpy()
            _panel(axes[2 * r + 1, c], colorize_depth(depth, vmax))
    lines = [f"{c}: AbsRel synthetic {gap[c]['abs_rel_synthetic']:.3f} vs real {gap[c]['abs_rel_real']:.3f}"
             f" ({'n/a' if gap[c]['gap_pct'] is None else format(gap[c]['gap_pct'], '+.0f') + ' %'})"
             for c in conditions]
    fig.suptitle(f"{run} (single-frame) on the paired oracle, {gap[conditions[0]]['count']} frames — "
                 + "; ".join(lines), fontsize=8)
    _save(fig, out)


def draw_consistency_maps(panels: Sequence[Mapping[str, Any]], out: Path, beta: float, denominator: str) -> None:
    """One row per real adverse image: image, D_day, D_syn (shared colour scale) and C in [0, 1]."""
    from syn2real.report.figures import colorize_depth

    plt = _pyplot()
    aspect = panels[0]["image"].shape[0] / panels[0]["image"].shape[1]
    fig, axes = plt.subplots(len(panels), 4, squeeze=False, layout="constrained",
                             figsize=(10.6, (2.5 * aspect + 0.2) * len(panels) + 0.3))
    shown = None
    for r, p in enumerate(panels):
        vmax = float(np.percentile(1.0 / p["d_day"], 95))  # same scale for both models, so disagreement shows
        titles = (f"real {p['condition']}", "D_day", "D_syn",
                  f"C = exp(-{beta:g} |D_syn - D_day| / {'D_syn' if denominator == 'paper' else 'D_day'})")
        titles = titles if r == 0 else (f"real {p['condition']}", None, None, None)
        _panel(axes[r, 0], p["image"], titles[0])
        _panel(axes[r, 1], colorize_depth(p["d_day"], vmax), titles[1])
        _panel(axes[r, 2], colorize_depth(p["d_syn"], vmax), titles[2])
        shown = _panel(axes[r, 3], p["C"], titles[3], cmap="viridis", vmin=0.0, vmax=1.0)
    fig.colorbar(shown, ax=axes[:, 3].tolist(), fraction=0.05)
    _save(fig, out)
