"""The three training objectives as bench_train.py times them: networks, a synthetic batch, the phase.

- `day`: `DayObjective` with its mono teacher; phase `before` (epoch 0: every network trains) or `after`
  (`train_day.freeze_teacher_epoch`: the mono teacher and the pose network are frozen, their terms are 0).
- `sa`: `SAObjective`, variant `sa-cv` (L_d + L_cv + L_T, the heaviest: the high-level volumes are built): the
  frozen day model's forward on `color` plus the student's forward + backward on `color_aug`.
- `ra`: `RAObjective`, variant `ra-full` (reweighting + KL prior against a flat Dist_day): the frozen day model
  and the frozen SA model on `color`, the student on `color_aug`.

SA and RA have no phases (their teachers are frozen from the first step): their phase is `n/a`. All networks
are randomly initialised (step time does not depend on the weights' values).
"""

from __future__ import annotations

from typing import Any

import torch

OBJECTIVES = ("day", "sa", "ra")
DAY_PHASES = ("before", "after")
SA_VARIANT, RA_VARIANT = "sa-cv", "ra-full"
CONDITIONS = ("day", "night", "rain")  # cycled over the batch: RA's prior needs adverse samples


def phases(objective: str) -> tuple[str, ...]:
    """The phases timed for one objective: before / after freeze_teacher_epoch for day, `n/a` otherwise."""
    if objective not in OBJECTIVES:
        raise SystemExit(f"objective {objective!r} is not one of {', '.join(OBJECTIVES)}")
    return DAY_PHASES if objective == "day" else ("n/a",)


def synthetic_batch(b: int, h: int, w: int, num_scales: int = 4) -> dict:
    """A DepthDataset-shaped batch (docs/contracts.md keys) of random images and a forward-driving pose.

    `color_aug` is its own tensor (a darkened copy, as a synthetic night frame) because SA and RA feed
    `color` to the frozen teachers and `color_aug` to the student; `condition` cycles day / night / rain.
    """
    g = torch.Generator().manual_seed(0)
    batch: dict = {}
    for f in (0, -1, 1):
        for s in range(num_scales):
            x = torch.rand(b, 3, h >> s, w >> s, generator=g)
            batch[("color", f, s)], batch[("color_aug", f, s)] = x, x * 0.6
    K = torch.tensor([[0.6 * w, 0, w / 2, 0], [0, 0.6 * w, h / 2, 0], [0, 0, 1, 0], [0, 0, 0, 1]]).expand(b, 4, 4)
    batch[("K", 0)], batch[("inv_K", 0)] = K.clone(), torch.linalg.inv(K)
    for f in (-1, 1):
        T = torch.eye(4).expand(b, 4, 4).clone()
        T[:, 2, 3] = -0.6 * f
        batch[("relative_pose", f)] = T
    batch["condition"] = [CONDITIONS[i % len(CONDITIONS)] for i in range(b)]
    batch["condition_aug"] = list(batch["condition"])
    return batch


def frozen_model(p: dict[str, Any], h: int, w: int, device: torch.device) -> Any:
    """A frozen network set as `setup.load_frozen` returns it (eval, no gradients), randomly initialised."""
    from syn2real.models import build_model

    return build_model(p["model"], h, w, with_mono=False).to(device).eval().requires_grad_(False)


def build_objective(name: str, phase: str, p: dict[str, Any], h: int, w: int, device: torch.device) -> Any:
    """The objective `name` on fresh networks (seed 0), in training mode at the start of `phase`."""
    from syn2real.models import build_model
    from syn2real.train.objectives.day import DayObjective
    from syn2real.train.objectives.ra import RAObjective
    from syn2real.train.objectives.sa import SAObjective

    phases(name)  # validates the name
    torch.manual_seed(0)
    if name == "day":
        obj = DayObjective(build_model(p["model"], h, w, with_mono=True).to(device), p["train_day"], num_scales=4,
                           min_depth=0.1, max_depth=80.0, height=h, width=w,
                           compile_losses=p["train"].compile_losses)
        obj.on_epoch_start(p["train_day"].freeze_teacher_epoch if phase == "after" else 0)
    elif name == "sa":
        sa = p["train_sa"]
        obj = SAObjective(build_model(p["model"], h, w, with_mono=False).to(device), frozen_model(p, h, w, device),
                          sa.variants[SA_VARIANT], num_scales=4, cv_edge_mask=sa.cv_edge_mask,
                          static_camera_p=sa.static_camera_p, zero_pose_p=sa.zero_pose_p, height=h, width=w)
    else:
        ra, prior = p["train_ra"], p["prior"]
        flat = torch.full((prior.num_bins,), 1.0 / prior.num_bins)
        obj = RAObjective(build_model(p["model"], h, w, with_mono=False).to(device), frozen_model(p, h, w, device),
                          frozen_model(p, h, w, device), ra, ra.variants[RA_VARIANT], prior=prior, dist_day=flat,
                          num_scales=4, cv_edge_mask=p["train_sa"].cv_edge_mask, static_camera_p=ra.static_camera_p,
                          zero_pose_p=ra.zero_pose_p, height=h, width=w, lr=p["train"].lr)
    obj.train_mode()
    return obj
