"""Camera geometry as pure functions on batched tensors (monodepth2 / Manydepth conventions).

Conventions:

* Camera axes: x right, y down, z forward. Pixel (u, v) = (column, row), pixel centres at integers.
* Intrinsics ``K`` and their inverse ``inv_K`` are homogeneous ``(B, 4, 4)`` matrices, as in the batch keys
  ``("K", s)`` / ``("inv_K", s)``.
* A transform ``T`` of shape ``(B, 4, 4)`` maps points of the *target* (current) camera to the *source*
  camera: ``X_src = T @ X_tgt`` (Manydepth's ``("cam_T_cam", 0, f)``).
* Sampling grids are normalised for ``F.grid_sample(..., align_corners=True)`` as monodepth2's ``Project3D``.

The batch size is never baked in. Every function runs its arithmetic in at least float32 with autocast off:
under bf16 autocast a matmul of pixel coordinates would lose about half a pixel at 192 px width.
"""

from __future__ import annotations

import functools
import math
from typing import Callable, TypeVar

import torch
import torch.nn.functional as F
from torch import Tensor

_F = TypeVar("_F", bound=Callable)

EPS = 1e-7  # monodepth2's projection epsilon


def _full_precision(fn: _F) -> _F:
    """Run `fn` with autocast disabled and low-precision float tensor arguments promoted to float32."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        def up(x):
            if isinstance(x, Tensor) and x.is_floating_point() and x.dtype in (torch.float16, torch.bfloat16):
                return x.float()
            return x

        args = tuple(up(a) for a in args)
        kwargs = {k: up(v) for k, v in kwargs.items()}
        device = next((a.device.type for a in (*args, *kwargs.values()) if isinstance(a, Tensor)), "cpu")
        with torch.autocast(device_type=device, enabled=False):
            return fn(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def pixel_grid(height: int, width: int, *, device: torch.device | None = None,
               dtype: torch.dtype = torch.float32) -> Tensor:
    """Homogeneous pixel coordinates ``[u; v; 1]`` in row-major order.

    Returns:
        Tensor of shape (3, H*W).
    """
    v, u = torch.meshgrid(torch.arange(height, device=device, dtype=dtype),
                          torch.arange(width, device=device, dtype=dtype), indexing="ij")
    return torch.stack([u.reshape(-1), v.reshape(-1), torch.ones_like(u).reshape(-1)], 0)


@_full_precision
def backproject(depth: Tensor, inv_K: Tensor) -> Tensor:
    """Lift every pixel to a homogeneous 3-D point in its camera frame (monodepth2 ``BackprojectDepth``).

    Args:
        depth: z-depth, (B, 1, H, W).
        inv_K: inverse intrinsics, (B, 4, 4).

    Returns:
        Points ``[X; Y; Z; 1]``, (B, 4, H*W).
    """
    b, _, h, w = depth.shape
    pix = pixel_grid(h, w, device=depth.device, dtype=depth.dtype)
    rays = inv_K[:, :3, :3].to(depth.dtype) @ pix  # (B, 3, N)
    points = rays * depth.reshape(b, 1, -1)
    return torch.cat([points, torch.ones_like(points[:, :1])], 1)


def _normalise_pixels(cam: Tensor, height: int, width: int) -> Tensor:
    """(..., 3, N) camera points -> (..., H, W, 2) grid_sample coordinates."""
    pix = cam[..., :2, :] / (cam[..., 2:3, :] + EPS)
    pix = pix.unflatten(-1, (height, width)).movedim(-3, -1)
    scale = pix.new_tensor([width - 1, height - 1])
    return (pix / scale - 0.5) * 2


@_full_precision
def project(points: Tensor, K: Tensor, T: Tensor, height: int, width: int) -> Tensor:
    """Project homogeneous points through ``K @ T`` (monodepth2 ``Project3D``).

    Args:
        points: homogeneous points, (B, 4, N) with N = height*width.
        K: intrinsics of the camera projected into, (B, 4, 4).
        T: transform applied to the points first, (B, 4, 4).
        height: rows of the output grid.
        width: columns of the output grid.

    Returns:
        Sampling grid (B, H, W, 2): x then y, normalised to [-1, 1] for ``align_corners=True``.
    """
    P = (K.to(points.dtype) @ T.to(points.dtype))[:, :3, :]
    return _normalise_pixels(P @ points, height, width)


@_full_precision
def warp(image: Tensor, depth: Tensor, T: Tensor, K: Tensor, inv_K: Tensor,
         padding_mode: str = "border") -> Tensor:
    """Inverse-warp a source image into the target view (monodepth2 ``generate_images_pred``).

    Args:
        image: source image, (B, C, H, W).
        depth: target depth, (B, 1, H, W).
        T: target-to-source transform, (B, 4, 4).
        K: intrinsics at this resolution, (B, 4, 4).
        inv_K: their inverse, (B, 4, 4).
        padding_mode: ``grid_sample`` padding (monodepth2 uses ``border``).

    Returns:
        The source image resampled at the target pixels, (B, C, H, W), dtype of `image` (>= float32).
    """
    h, w = depth.shape[-2:]
    grid = project(backproject(depth, inv_K), K, T, h, w)
    return F.grid_sample(image, grid.to(image.dtype), mode="bilinear", padding_mode=padding_mode,
                         align_corners=True)


@_full_precision
def project_depth_bins(depths: Tensor, K: Tensor, T: Tensor, inv_K: Tensor, height: int, width: int) -> Tensor:
    """Sampling grids for fronto-parallel depth hypotheses, all bins at once (plane sweep).

    Equivalent to ``project(backproject(d * ones, inv_K), K, T)`` for every bin ``d``; since the depth is
    constant per bin, ``K T [d r; 1] = d (P r) + p`` with rays ``r`` and ``[P | p] = (K T)[:3]``.

    Args:
        depths: bin depths, (D,).
        K: intrinsics at this resolution, (B, 4, 4).
        T: target-to-source transform, (B, 4, 4).
        inv_K: inverse intrinsics, (B, 4, 4).
        height: rows.
        width: columns.

    Returns:
        Grids (B, D, H, W, 2) for ``grid_sample(align_corners=True)``.
    """
    dtype = K.dtype
    pix = pixel_grid(height, width, device=K.device, dtype=dtype)
    rays = inv_K[:, :3, :3].to(dtype) @ pix  # (B, 3, N)
    KT = K @ T.to(dtype)
    along = KT[:, :3, :3] @ rays  # (B, 3, N)
    cam = depths.to(dtype)[None, :, None, None] * along[:, None] + KT[:, None, :3, 3:]  # (B, D, 3, N)
    return _normalise_pixels(cam, height, width)


@_full_precision
def axisangle_to_matrix(axisangle: Tensor) -> Tensor:
    """Rodrigues' formula (monodepth2 ``rot_from_axisangle``): axis * angle -> homogeneous rotation.

    Args:
        axisangle: rotation vectors, (..., 3); the norm is the angle in radians.

    Returns:
        Homogeneous rotations, (..., 4, 4).
    """
    angle = axisangle.norm(dim=-1, keepdim=True)
    axis = axisangle / (angle + EPS)
    x, y, z = axis.unbind(-1)
    zero = torch.zeros_like(x)
    skew = torch.stack([zero, -z, y, z, zero, -x, -y, x, zero], -1).unflatten(-1, (3, 3))
    eye = torch.eye(3, dtype=axisangle.dtype, device=axisangle.device).expand_as(skew)
    s, c = torch.sin(angle)[..., None], torch.cos(angle)[..., None]
    R = eye + s * skew + (1 - c) * (skew @ skew)
    out = torch.zeros(*axisangle.shape[:-1], 4, 4, dtype=axisangle.dtype, device=axisangle.device)
    out[..., :3, :3] = R
    out[..., 3, 3] = 1
    return out


@_full_precision
def matrix_to_axisangle(R: Tensor) -> Tensor:
    """Inverse of :func:`axisangle_to_matrix` for angles in [0, pi).

    Args:
        R: rotations, (..., 3, 3) or homogeneous (..., 4, 4).

    Returns:
        Rotation vectors, (..., 3).
    """
    R = R[..., :3, :3]
    cos = ((R.diagonal(dim1=-2, dim2=-1).sum(-1) - 1) / 2).clamp(-1, 1)
    angle = torch.acos(cos)
    vee = torch.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    sin = torch.sin(angle)[..., None]
    # angle/sin(angle) -> 1 as angle -> 0; the small-angle branch avoids 0/0
    factor = torch.where(sin.abs() > 1e-6, angle[..., None] / (2 * sin.clamp_min(1e-12)), torch.full_like(sin, 0.5))
    return vee * factor


def translation_matrix(translation: Tensor) -> Tensor:
    """Homogeneous translation matrices.

    Args:
        translation: (..., 3).

    Returns:
        (..., 4, 4).
    """
    out = torch.eye(4, dtype=translation.dtype, device=translation.device).expand(
        *translation.shape[:-1], 4, 4).clone()
    out[..., :3, 3] = translation
    return out


@_full_precision
def transformation_from_parameters(axisangle: Tensor, translation: Tensor,
                                   invert: bool | Tensor = False) -> Tensor:
    """4x4 transform from a pose-network output (monodepth2 semantics).

    ``invert=False`` gives ``T = [R | t]`` (rotate, then translate); ``invert=True`` gives its inverse
    ``R^T @ translation(-t)``. Manydepth uses ``invert=True`` for source frame -1 (the pose net saw
    (I_-1, I_0) in that order) so that in both cases ``T`` maps current-frame points to the source frame.

    Args:
        axisangle: (B, 1, 3) as sliced from the PoseDecoder output, or (B, 3).
        translation: same shape as `axisangle`.
        invert: a bool for the whole batch, or a (B,) bool tensor per sample.

    Returns:
        Transforms, (B, 4, 4).
    """
    aa, t = axisangle.reshape(-1, 3), translation.reshape(-1, 3)
    R = axisangle_to_matrix(aa)
    forward = translation_matrix(t) @ R
    if isinstance(invert, bool):
        if not invert:
            return forward
        return R.transpose(-1, -2) @ translation_matrix(-t)
    inverse = R.transpose(-1, -2) @ translation_matrix(-t)
    return torch.where(invert.to(torch.bool).reshape(-1, 1, 1), inverse, forward)


def disp_to_depth(disp: Tensor, min_depth: float, max_depth: float) -> tuple[Tensor, Tensor]:
    """Map a sigmoid output to a scaled disparity and its depth (monodepth2 ``disp_to_depth``).

    Args:
        disp: sigmoid output in [0, 1], any shape (typically (B, 1, H, W)).
        min_depth: depth at disp = 1.
        max_depth: depth at disp = 0.

    Returns:
        ``(scaled_disp, depth)`` with ``scaled_disp`` in [1/max_depth, 1/min_depth] and ``depth = 1/scaled_disp``.
    """
    min_disp, max_disp = 1.0 / max_depth, 1.0 / min_depth
    scaled = min_disp + (max_disp - min_disp) * disp
    return scaled, 1.0 / scaled


def depth_bins_sid(min_depth: float, max_depth: float, num_bins: int, *, device: torch.device | None = None,
                   dtype: torch.dtype = torch.float32) -> Tensor:
    """Spacing-increasing (log-uniform) depth bins, as the authors' ``depth_binning='sid'``.

    ``d_i = exp(log(min) + log(max/min) * i / (n - 1))`` for i = 0..n-1, so the ends are exactly `min_depth`
    and `max_depth` and consecutive bins have a constant ratio.

    Returns:
        Bin depths, (n,), increasing.
    """
    if num_bins < 2 or not 0 < min_depth < max_depth:
        raise ValueError(f"need num_bins >= 2 and 0 < min_depth < max_depth, got {num_bins}, {min_depth}, "
                         f"{max_depth}")
    i = torch.arange(num_bins, dtype=torch.float64)
    bins = torch.exp(math.log(min_depth) + math.log(max_depth / min_depth) * i / (num_bins - 1))
    return bins.to(device=device, dtype=dtype)


def scale_intrinsics(K: Tensor, sx: float, sy: float) -> Tensor:
    """Intrinsics for a resized image: the first row times `sx`, the second times `sy` (monodepth2 scaling).

    Args:
        K: (..., 4, 4) or (..., 3, 3).
        sx: new width / old width.
        sy: new height / old height.

    Returns:
        Scaled copy of `K`, same shape.
    """
    scale = torch.ones(K.shape[-2], 1, dtype=K.dtype, device=K.device)
    scale[0, 0], scale[1, 0] = sx, sy
    return K * scale


def scale_inv_intrinsics(inv_K: Tensor, sx: float, sy: float) -> Tensor:
    """Inverse of ``scale_intrinsics(K, sx, sy)`` computed from ``inv_K`` (exact: its columns scale by 1/s).

    Args:
        inv_K: (..., 4, 4) or (..., 3, 3).
        sx: new width / old width.
        sy: new height / old height.

    Returns:
        ``inv(scale_intrinsics(inv(inv_K), sx, sy))``, same shape.
    """
    scale = torch.ones(1, inv_K.shape[-1], dtype=inv_K.dtype, device=inv_K.device)
    scale[0, 0], scale[0, 1] = 1.0 / sx, 1.0 / sy
    return inv_K * scale
