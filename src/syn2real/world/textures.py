"""Procedural textures that stay stable from frame to frame.

Two ingredients keep the day model's photometric loss meaningful: textures are attached to world coordinates
(so they move exactly with the geometry), and they are pre-filtered by the pixel footprint (a mip pyramid for
noise, box-filtered analytic patterns for stripes and window grids), so distant surfaces do not shimmer.
"""

from __future__ import annotations

import numpy as np

TILE = 256  # texels per noise tile side


def f32(x) -> np.ndarray:
    """float32 array: shading runs in single precision (halves memory traffic; 8-bit output needs no more)."""
    return np.asarray(x, dtype=np.float32)


def _fractal_tile(rng: np.random.Generator, size: int, beta: float) -> np.ndarray:
    """Tileable 1/f^beta noise via the FFT (periodic by construction), normalised to mean 0.5, std ~0.17."""
    white = rng.standard_normal((size, size))
    fy = np.fft.fftfreq(size)[:, None]
    fx = np.fft.rfftfreq(size)[None, :]
    f = np.sqrt(fx**2 + fy**2)
    f[0, 0] = 1.0
    spec = np.fft.rfft2(white) / f**beta
    spec[0, 0] = 0.0
    tile = np.fft.irfft2(spec, s=(size, size))
    tile = (tile - tile.mean()) / (tile.std() + 1e-9)
    return np.clip(0.5 + 0.17 * tile, 0.0, 1.0).astype(np.float32)


class NoiseBank:
    """A few tileable noise tiles with mip pyramids, sampled with footprint-aware bilinear filtering.

    Args:
        seed: seed of the tiles (the world seed: textures are part of the world, not of a frame).
    """

    BETAS = (0.9, 1.6)  # fine grain (asphalt, foliage), blotches (stains, patches)

    def __init__(self, seed: int) -> None:
        rng = np.random.default_rng(np.random.SeedSequence([seed, 7041]))
        self.sizes, self.offsets, chunks, off = [], [], [], 0
        self.levels = int(np.log2(TILE)) - 1
        for beta in self.BETAS:
            level = _fractal_tile(rng, TILE, beta)
            offs, sizes = [], []
            for _ in range(self.levels):
                offs.append(off)
                sizes.append(level.shape[0])
                chunks.append(level.ravel())
                off += level.size
                level = level.reshape(level.shape[0] // 2, 2, level.shape[1] // 2, 2).mean(axis=(1, 3))
            self.offsets.append(np.array(offs, np.int32))
            self.sizes.append(np.array(sizes, np.int32))
        self.atlas = np.concatenate(chunks).astype(np.float32)

    def sample(self, tile: int, u: np.ndarray, v: np.ndarray, footprint: np.ndarray) -> np.ndarray:
        """Noise in [0, 1] at texel coordinates (u, v) of `tile`, pre-filtered for `footprint` texels/pixel.

        Args:
            tile: index into `BETAS`.
            u, v: (N,) texel coordinates at level 0 (any real value; the tile repeats).
            footprint: (N,) size of one pixel in level-0 texels.

        Returns:
            (N,) float32 values.
        """
        level = np.clip(np.floor(np.log2(np.maximum(footprint, 1.0))), 0, self.levels - 1).astype(np.int32)
        mask = self.sizes[tile][level] - 1  # sizes are powers of two: wrap with a bit mask
        shift = np.log2(mask + 1).astype(np.int32)
        base = self.offsets[tile][level]
        scale = np.ldexp(1.0, -level)
        x, y = u * scale - 0.5, v * scale - 0.5
        x0, y0 = np.floor(x), np.floor(y)
        fx, fy = (x - x0).astype(np.float32), (y - y0).astype(np.float32)
        x0 = (x0 % 65536).astype(np.int32)
        y0 = (y0 % 65536).astype(np.int32)
        x1, y1 = (x0 + 1) & mask, (y0 + 1) & mask
        x0, y0 = x0 & mask, y0 & mask
        r0, r1 = base + (y0 << shift), base + (y1 << shift)
        a = self.atlas
        top = a[r0 + x0] * (1 - fx) + a[r0 + x1] * fx
        bot = a[r1 + x0] * (1 - fx) + a[r1 + x1] * fx
        return top * (1 - fy) + bot * fy


def hash01(*keys: np.ndarray) -> np.ndarray:
    """Deterministic pseudo-random values in [0, 1) from integer-valued keys (per cell / per object)."""
    acc = np.zeros(np.broadcast(*keys).shape, dtype=np.float64)
    for i, k in enumerate(keys):
        acc = acc + np.asarray(k, dtype=np.float64) * (12.9898 + 41.233 * i)
    return np.mod(np.sin(np.mod(acc, 6283.185307)) * 43758.5453, 1.0).astype(np.float32)


def box_cover(x: np.ndarray, lo: float | np.ndarray, hi: float | np.ndarray, width: np.ndarray) -> np.ndarray:
    """Fraction of the pixel footprint [x - w/2, x + w/2] covered by the interval [lo, hi] (box filter)."""
    w = np.maximum(width, 1e-4)
    return np.clip((np.minimum(x + w / 2, hi) - np.maximum(x - w / 2, lo)) / w, 0.0, 1.0)


def pulse_cover(x: np.ndarray, period: float | np.ndarray, duty: float | np.ndarray,
                width: np.ndarray) -> np.ndarray:
    """Box-filtered periodic pulse: fraction of [x - w/2, x + w/2] where (x mod period) < duty * period.

    Exact, via the antiderivative F(x) = floor(x/p) * d p + min(x mod p, d p) of the square wave.
    """
    w = np.maximum(width, 1e-4)
    on = duty * period

    def prim(z: np.ndarray) -> np.ndarray:
        return np.floor(z / period) * on + np.minimum(np.mod(z, period), on)

    return np.clip((prim(x + w / 2) - prim(x - w / 2)) / w, 0.0, 1.0)
