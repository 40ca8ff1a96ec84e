"""Reference predictors of stage `baselines` (a constant depth, the untrained network) and the protocol of a
test set, shared by `evaluate` and `figures`."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import torch

from syn2real.errors import DataError, UserError
from syn2real.evaluation.inference import EvalProtocol


def protocol_for(params: dict, test: str) -> EvalProtocol:
    """The md4all / WeatherDepth protocol of test set `test` from the `evaluate` params."""
    ev = params["evaluate"]
    for key, table in (("caps", ev.caps), ("protocols", ev.protocols)):
        if test not in table:
            raise UserError(f"params key 'evaluate.{key}' has no entry for test set '{test}'; add one.")
    return EvalProtocol(name=ev.protocols[test], min_depth=ev.min_depth, cap=ev.caps[test],
                        clamp_max=ev.clamp_max)


class ConstantDepth(torch.nn.Module):
    """A predictor of one depth everywhere, with the methods the evaluator calls on a real model."""

    def __init__(self, depth: float, height: int, width: int):
        super().__init__()
        self.depth_m, self.height, self.width = depth, height, width

    def _out(self, image: torch.Tensor) -> dict:
        return {("depth", 0): torch.full_like(image[:, :1], self.depth_m)}

    def predict_pose(self, source: torch.Tensor, target: torch.Tensor):
        return None, None, torch.eye(4, device=source.device).expand(len(source), 4, 4)

    def forward_multi(self, image, lookup, T, K, inv_K, **_):
        return self._out(image)

    def forward_mono(self, image):
        return self._out(image)


def median_gt_depth(index_dir: Path, split: str) -> float | None:
    """Median of the valid ground-truth depths of one split (about 200 maps), None if it has no GT."""
    from syn2real.data.frames import load_index, read_depth

    rows, root = load_index(index_dir, split, require_rows=False)
    paths = [p for p in rows.get("depth_gt", pd.Series(dtype=str)).dropna() if str(p)]
    values = [d[d > 0] for d in (read_depth(Path(root) / p) for p in paths[:: max(1, len(paths) // 200)])]
    values = [v for v in values if v.size]
    return float(np.median(np.concatenate(values))) if values else None


def constant_depth(index_dir: Path, split: str) -> float:
    """The constant predictor's depth: the train split's median GT. Real datasets ship GT only for their
    evaluation splits (nuScenes: val/test), so there the evaluated split's median stands in, and we say so."""
    median = median_gt_depth(index_dir, "train")
    if median is not None:
        print(f"constant predictor: train-split median depth {median:.2f} m")
        return median
    median = median_gt_depth(index_dir, split)
    if median is None:
        raise DataError(f"neither the train nor the {split} split of '{index_dir}' has ground truth to take a "
                        f"median from; check the depth_gt column of the index.")
    print(f"constant predictor: the train split has no ground truth; using the {split} split's median depth "
          f"{median:.2f} m (an oracle constant, an optimistic reference)")
    return median


def baseline_model(kind: str, params: dict, index_dir: Path, split: str, device: torch.device) -> torch.nn.Module:
    data = params["data"]
    if kind == "constant":
        return ConstantDepth(constant_depth(index_dir, split), data.height, data.width).to(device)
    from syn2real.models import build_model

    torch.manual_seed(params["train"].seed)
    return build_model(params["model"], data.height, data.width, with_mono=True).to(device).eval()
