"""Differentiable depth histogram and the KL structure prior (paper Eq. 10-13, supplementary §2).

P(n) = mean_x σ((D(x) - b_n + L/2) / a) - σ((D(x) - b_n - L/2) / a): the integral over bin n of a
kernel density estimate whose kernel is σ'(x) = σ(x)σ(-x). The authors' loop over bins kept 2 sigmoid maps
of every pixel alive per bin for backward (several GB at batch 12); here one autograd function computes all
bins in pixel chunks and recomputes the sigmoids in backward, so memory stays at one chunk whatever the
number of bins and pixels.
"""

from __future__ import annotations

from typing import Literal

import torch
from torch import Tensor
from torch.autograd.function import once_differentiable

from syn2real.errors import UserError

NUM_BINS = 100  # paper N
D_MIN = 3.5  # paper d_min (m)
D_MAX = 80.0  # paper d_max (m)
SOFTNESS = 1 / 20  # paper a = L / 20
# Sigmoid values held at once. On a CPU a cache-sized chunk is fastest (2**16: 2x faster than 2**22 on the
# 2-core box); on a GPU large chunks keep kernel launches few while memory stays bounded (128 MiB).
MAX_ELEMENTS_CPU = 2**16
MAX_ELEMENTS_GPU = 2**25
KL_EPS = 1e-7  # "paper" floor inside the logarithms; the authors add it to every bin's pixel sum (floor_histogram)
# The authors' released trainers (nuScenes, RobotCar): centres linspace(d_min, d_max, K), width and bandwidth.
OFFICIAL_NUSCENES = {"num_centers": 257, "bin_width": 76.5 / 256, "softness": 1 / 2}
OFFICIAL_ROBOTCAR = {"num_centers": 101, "bin_width": 76.5 / 101, "softness": 1 / 10}


def _pixel_chunks(num_pixels: int, num_edges: int, max_elements: int) -> range:
    step = max(1, max_elements // max(1, num_edges))
    return range(0, num_pixels, step)


def _sigmoids(x: Tensor, edges: Tensor, bandwidth: float) -> Tensor:
    """σ((x_i - e_j) / a) as an (E, P) matrix, built in place to keep one buffer per chunk."""
    return torch.sub(x[None, :], edges[:, None]).div_(bandwidth).sigmoid_()


class _MeanSigmoid(torch.autograd.Function):
    """S_j = mean_x σ((x - e_j) / a) for every edge e_j, in float64, chunked over pixels."""

    @staticmethod
    def forward(ctx, x: Tensor, edges: Tensor, bandwidth: float, max_elements: int) -> Tensor:
        sums = torch.zeros(edges.numel(), dtype=torch.float64, device=x.device)
        chunks = _pixel_chunks(x.numel(), edges.numel(), max_elements)
        for start in chunks:
            sums += _sigmoids(x[start : start + chunks.step], edges, bandwidth).sum(1, dtype=torch.float64)
        ctx.save_for_backward(x, edges)
        ctx.bandwidth, ctx.max_elements = bandwidth, max_elements
        return sums / x.numel()

    @staticmethod
    @once_differentiable
    def backward(ctx, grad_out: Tensor) -> tuple[Tensor | None, None, None, None]:
        x, edges = ctx.saved_tensors
        weights = (grad_out / (x.numel() * ctx.bandwidth)).to(x.dtype)
        grad_x = torch.empty_like(x)
        chunks = _pixel_chunks(x.numel(), edges.numel(), ctx.max_elements)
        # Backward may run inside the caller's autocast region; a bf16 matmul would lose the fine bins.
        with torch.autocast(x.device.type, enabled=False):
            for start in chunks:
                s = _sigmoids(x[start : start + chunks.step], edges, ctx.bandwidth)
                grad_x[start : start + chunks.step] = weights @ s.sub_(s * s)  # σ' = σ(1 - σ)
        return grad_x, None, None, None


def _work_dtype(depth: Tensor) -> torch.dtype:
    # Sigmoids of (D - e) / a need float32 at least: bf16 cannot resolve a = L/20 at 80 m.
    return torch.promote_types(depth.dtype, torch.float32)


def _flat_pixels(depth: Tensor) -> Tensor:
    return depth.reshape(-1).to(_work_dtype(depth))


def _mean_sigmoid(depth: Tensor, edges: Tensor, bandwidth: float, max_elements: int | None) -> Tensor:
    if max_elements is None:
        max_elements = MAX_ELEMENTS_CPU if depth.device.type == "cpu" else MAX_ELEMENTS_GPU
    x = _flat_pixels(depth)
    if x.numel() == 0:
        raise UserError("soft histogram of an empty depth map; check the batch and the valid-pixel mask.")
    return _MeanSigmoid.apply(x, edges.to(x), bandwidth, max_elements)


def bin_centers(
    num_bins: int = NUM_BINS, d_min: float = D_MIN, d_max: float = D_MAX,
    device: torch.device | None = None, dtype: torch.dtype = torch.float32,
) -> Tensor:
    """Bin centres b_n = d_min + L (n + 1/2), n = 0..N-1, with L = (d_max - d_min) / N.

    Returns:
        Centres, (N,).
    """
    width = (d_max - d_min) / num_bins
    return d_min + width * (torch.arange(num_bins, device=device, dtype=dtype) + 0.5)


def soft_histogram(
    depth: Tensor, num_bins: int = NUM_BINS, d_min: float = D_MIN, d_max: float = D_MAX,
    softness: float = SOFTNESS, max_elements: int | None = None,
) -> Tensor:
    """Differentiable histogram P(n) of all pixels of `depth` pooled together (paper Eq. 10).

    Paper: Eq. (12), (14)

    Args:
        depth: depth maps of any shape, e.g. (B, 1, H, W); the whole batch gives one histogram.
        num_bins: N.
        d_min: lower end of the first bin.
        d_max: upper end of the last bin.
        softness: bandwidth a as a fraction of the bin length L (paper 1/20); smaller is closer to hard.
        max_elements: sigmoid values computed at once (memory only, not the result); None picks one for
            the device.

    Returns:
        P, (N,), float64 accumulated then cast to the promoted input dtype; sums to the share of pixels
        inside [d_min, d_max] (~1 when all are inside). Not renormalised, as the paper writes it.
    """
    width = (d_max - d_min) / num_bins
    edges = d_min + width * torch.arange(num_bins + 1, device=depth.device, dtype=torch.float64)
    s = _mean_sigmoid(depth, edges, softness * width, max_elements)
    return (s[:-1] - s[1:]).to(_work_dtype(depth))


def official_histogram(
    depth: Tensor, num_centers: int = 257, d_min: float = D_MIN, d_max: float = D_MAX,
    bin_width: float = 76.5 / 256, softness: float = 1 / 2, eps: float = KL_EPS,
    max_elements: int | None = None,
) -> Tensor:
    """The authors' histogram: centres linspace(d_min, d_max, K), h = (Σ kernel + eps) / pixels, h /= Σ h.

    It differs from `soft_histogram` in the bins (the end centres sit on d_min and d_max; on RobotCar the
    width is not the centre spacing) and in the renormalisation, which hands the mass of pixels outside
    the range to the bins inside. Presets: `OFFICIAL_NUSCENES`, `OFFICIAL_ROBOTCAR`.

    Args:
        depth: depth maps of any shape; pooled.
        num_centers: K.
        d_min: first centre.
        d_max: last centre.
        bin_width: L.
        softness: bandwidth τ as a fraction of L.
        eps: added to every bin's pixel sum before normalising.
        max_elements: chunk size (memory only); None picks one for the device.

    Returns:
        Probabilities, (K,), summing to 1.
    """
    centers = torch.linspace(d_min, d_max, num_centers, device=depth.device, dtype=torch.float64)
    edges = torch.cat([centers - bin_width / 2, centers + bin_width / 2])
    s = _mean_sigmoid(depth, edges, softness * bin_width, max_elements)
    return floor_histogram(s[:num_centers] - s[num_centers:], depth.numel(), eps).to(_work_dtype(depth))


def floor_histogram(p: Tensor, num_pixels: int, eps: float = KL_EPS) -> Tensor:
    """The authors' normalisation of a pixel-mean histogram: h = P + eps / pixels, then h / Σ h.

    Their code adds `eps` to every bin's pixel sum before dividing by the pixel count, so no bin is 0 and
    `log h` is finite; the renormalisation hands the share of pixels outside the range to the bins.

    Args:
        p: histogram as a share of all pixels, (N,), e.g. `soft_histogram`'s.
        num_pixels: pixels it was computed over (N·H·W for a batch).
        eps: added to every bin's pixel sum.

    Returns:
        Probabilities, (N,), positive, summing to 1.
    """
    h = p + eps / num_pixels
    return h / h.sum()


def hard_histogram(depth: Tensor, num_bins: int = NUM_BINS, d_min: float = D_MIN, d_max: float = D_MAX) -> Tensor:
    """Share of all pixels in each of N equal bins over [d_min, d_max] (d_max falls in the last bin).

    Args:
        depth: depth maps of any shape; pooled.

    Returns:
        Shares, (N,), same normalisation as `soft_histogram` (pixels outside the range count in the
        denominator only). No gradient.
    """
    x = _flat_pixels(depth.detach())
    index = torch.floor((x - d_min) / ((d_max - d_min) / num_bins)).long()
    index = torch.where(x == d_max, num_bins - 1, index)
    inside = (index >= 0) & (index < num_bins)
    counts = torch.bincount(index[inside], minlength=num_bins).to(x.dtype)
    return counts / x.numel()


def kl_prior_loss(
    p_adv: Tensor, p_day: Tensor, direction: Literal["paper", "code"] = "paper", eps: float = KL_EPS
) -> Tensor:
    """L_dis^KL between the student's histogram on adverse images and the daytime prior.

    Paper: Eq. (15)

    "paper" (Eq. 13): Σ_n P_adv log(P_adv / P_day), both floored at `eps` inside the logarithms. "code": the
    authors' `F.kl_div(P_adv.log(), P_day, reduction='mean')` = (1/N) Σ_n P_day log(P_day / P_adv) =
    KL(P_day || P_adv) / N, with no floor: the authors' only floor is the one their histogram adds before
    normalising (`official_histogram`, `floor_histogram`). A student bin at exactly 0 where P_day > 0 makes
    it infinite, as in their code; bins where P_day = 0 add 0 with no gradient (F.kl_div: NaN if P_adv = 0).

    Args:
        p_adv: student histogram, (N,).
        p_day: daytime prior, (N,); never receives a gradient.
        direction: "paper" or "code".
        eps: floor inside the logarithms of "paper" (empty bins); "code" does not use it.

    Returns:
        Scalar loss, 0 when the two are equal.
    """
    p_day = p_day.detach()
    if direction == "paper":
        return (p_adv * (p_adv.clamp_min(eps).log() - p_day.clamp_min(eps).log())).sum()
    if direction == "code":
        log_adv = torch.where(p_day > 0, p_adv, 1.0).log()  # where P_day = 0: no 0 * log 0, no 0/0 gradient
        return (torch.xlogy(p_day, p_day) - p_day * log_adv).mean()
    raise UserError(f"unknown train_ra.kl_direction '{direction}'; use 'paper' (KL(P_adv||P_day)) or "
                    f"'code' (the authors' F.kl_div 'mean', KL(P_day||P_adv)/N).")
