"""Edge-aware disparity smoothness (monodepth2's `get_smooth_loss` on mean-normalised disparity)."""

from __future__ import annotations

from torch import Tensor

SMOOTHNESS_WEIGHT = 1e-3  # monodepth2's --disparity_smoothness
MEAN_NORM_EPS = 1e-7  # monodepth2: disp / (mean_disp + 1e-7)


def smoothness_weight(scale: int, base: float = SMOOTHNESS_WEIGHT) -> float:
    """Monodepth2's per-scale weight base / 2^scale, applied by the caller.

    Args:
        scale: decoder scale index (0 = full resolution).
        base: weight at scale 0.

    Returns:
        The weight for that scale.
    """
    return base / (2**scale)


def edge_aware_smoothness(disp: Tensor, image: Tensor, eps: float = MEAN_NORM_EPS) -> Tensor:
    """Mean |∂disp*| · exp(-mean_c |∂image|) along x and y, with disp* = disp / mean(disp) per image.

    Normalising by the mean disparity stops the network from shrinking disparities to lower this term
    (Wang et al., adopted by monodepth2). Unweighted: multiply by `smoothness_weight(scale)`.

    Args:
        disp: disparity, (B, 1, H, W), positive.
        image: the target image at the same resolution, (B, 3, H, W).
        eps: guards the mean normalisation.

    Returns:
        Scalar loss (sum of the x and y means).
    """
    mean_disp = disp.mean(dim=(2, 3), keepdim=True)
    disp = disp / (mean_disp + eps)
    grad_disp_x = (disp[:, :, :, :-1] - disp[:, :, :, 1:]).abs()
    grad_disp_y = (disp[:, :, :-1, :] - disp[:, :, 1:, :]).abs()
    grad_img_x = (image[:, :, :, :-1] - image[:, :, :, 1:]).abs().mean(1, keepdim=True)
    grad_img_y = (image[:, :, :-1, :] - image[:, :, 1:, :]).abs().mean(1, keepdim=True)
    return (grad_disp_x * (-grad_img_x).exp()).mean() + (grad_disp_y * (-grad_img_y).exp()).mean()
