"""Loss functions: each takes tensors and returns a tensor (or a dict of named terms); weights are the caller's.

Self-supervised (day model): `photometric`, `smoothness`, `consistency` (Manydepth), `velocity` (md4all).
Distillation (SA, RA): `distill` (L_d, L_cv, L_T, L_feat), `reweight` (C, W, L_cd), `histogram` (soft
histogram, KL prior), `adversarial` (depth discriminator for `ra-gan`).
"""

from syn2real.losses.adversarial import DepthDiscriminator, discriminator_loss, generator_loss
from syn2real.losses.consistency import consistency_loss, matching_mask, multi_frame_masks
from syn2real.losses.distill import (
    cost_volume_loss,
    depth_pseudo_label_loss,
    feature_loss,
    pose_loss,
    relative_error,
)
from syn2real.losses.histogram import (
    OFFICIAL_NUSCENES,
    OFFICIAL_ROBOTCAR,
    bin_centers,
    floor_histogram,
    hard_histogram,
    kl_prior_loss,
    official_histogram,
    soft_histogram,
)
from syn2real.losses.photometric import (
    automask,
    masked_mean,
    min_reprojection,
    photometric_error,
    reprojection_loss,
    ssim,
)
from syn2real.losses.reweight import consistency_map, reweight, reweighted_pseudo_label_loss
from syn2real.losses.smoothness import edge_aware_smoothness, smoothness_weight
from syn2real.losses.velocity import velocity_loss

__all__ = [
    "DepthDiscriminator",
    "OFFICIAL_NUSCENES",
    "OFFICIAL_ROBOTCAR",
    "automask",
    "bin_centers",
    "consistency_loss",
    "consistency_map",
    "cost_volume_loss",
    "depth_pseudo_label_loss",
    "discriminator_loss",
    "edge_aware_smoothness",
    "feature_loss",
    "floor_histogram",
    "generator_loss",
    "hard_histogram",
    "kl_prior_loss",
    "masked_mean",
    "matching_mask",
    "min_reprojection",
    "multi_frame_masks",
    "official_histogram",
    "photometric_error",
    "pose_loss",
    "relative_error",
    "reprojection_loss",
    "reweight",
    "reweighted_pseudo_label_loss",
    "smoothness_weight",
    "soft_histogram",
    "ssim",
    "velocity_loss",
]
