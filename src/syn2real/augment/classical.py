"""Classical image-space Phi_aug: day -> night and day -> rain from the daytime RGB image alone.

The translator knows no depth and no light positions: it darkens, tints and adds noise, glow, streaks and haze
uniformly or by image position. Real adverse images of the embedded world are rendered from their own physics
(lamps, headlight cones, wet roads), so the two differ the way ForkGAN output differs from real night: that is
the synthetic-to-real gap the RA stage exists for. All randomness comes from the `rng` argument.

Images are float32 (H, W, 3) RGB in [0, 1].
"""

from __future__ import annotations

import cv2
import numpy as np

_LUMA = np.array([0.299, 0.587, 0.114], dtype=np.float32)
NIGHT_EXPOSURE = (0.28, 0.38)       # range of the exposure drop (linear gain after the gamma)
NIGHT_GAMMA = 1.8                    # > 1 crushes the shadows, as an underexposed sensor curve does
NIGHT_TINT = np.array([0.78, 0.88, 1.15], dtype=np.float32)   # cold colour temperature (moonlight / LED)
GLOW_TINT = np.array([1.0, 0.82, 0.55], dtype=np.float32)     # warm bloom (sodium-like lamps)
RAIN_SATURATION = 0.45               # share of the original chroma kept
RAIN_CONTRAST = 0.65                 # contrast kept around the mean
RAIN_HAZE = (0.15, 0.55)             # (weight, grey level) of the overcast veil
RAIN_SKY_BAND = (0.4, 0.3)           # (top share of the image, darkening at the top edge)


def luminance(img: np.ndarray) -> np.ndarray:
    """Rec. 601 luma of an (H, W, 3) RGB image -> (H, W)."""
    return img @ _LUMA


def vignette(height: int, width: int, strength: float) -> np.ndarray:
    """Radial falloff (H, W, 1): 1 at the centre, 1 - strength at the corners."""
    y, x = np.mgrid[0:height, 0:width].astype(np.float32)
    r2 = ((x - (width - 1) / 2) / (width / 2)) ** 2 + ((y - (height - 1) / 2) / (height / 2)) ** 2
    return (1.0 - strength * r2 / 2.0)[..., None]


def _highlights(img: np.ndarray) -> np.ndarray:
    """(H, W) weights of pixels much brighter than their surroundings (would be lit at night)."""
    lum = luminance(img)
    k = max(3, (img.shape[1] // 8) | 1)
    local = cv2.blur(lum, (k, k))
    return np.clip((lum - local - 0.12) / 0.25, 0.0, 1.0) * (lum > 0.55)


def sensor_noise(img: np.ndarray, rng: np.random.Generator, shot: float, read: float) -> np.ndarray:
    """Add signal-dependent (shot) and constant (read) Gaussian noise."""
    sigma = np.sqrt(shot * np.clip(img, 0.0, 1.0) + read**2)
    return img + sigma * rng.standard_normal(img.shape, dtype=np.float32)


def day_to_night(img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Exposure + gamma drop, cold tint, vignetting, warm glow around highlights, sensor noise.

    Args:
        img: (H, W, 3) float32 daytime RGB in [0, 1].
        rng: source of the exposure draw and the noise.

    Returns:
        (H, W, 3) float32 in [0, 1].
    """
    h, w = img.shape[:2]
    exposure = rng.uniform(*NIGHT_EXPOSURE)
    dark = exposure * np.power(img, NIGHT_GAMMA) * NIGHT_TINT * vignette(h, w, 0.6)
    spots = _highlights(img)[..., None]
    sigma = max(1.0, 0.02 * w)
    glow = cv2.GaussianBlur(spots * GLOW_TINT, (0, 0), sigma)
    if glow.ndim == 2:
        glow = glow[..., None]
    out = dark + 0.6 * glow + 0.5 * spots * img
    return np.clip(sensor_noise(out, rng, shot=0.002, read=0.01), 0.0, 1.0)


def rain_streaks(height: int, width: int, rng: np.random.Generator, density: float = 0.004) -> np.ndarray:
    """(H, W) streak layer in [0, 1]: random drops smeared along one slanted direction (wind)."""
    drops = (rng.random((height, width), dtype=np.float32) < density) * rng.uniform(
        0.5, 1.0, (height, width)).astype(np.float32)
    length = max(5, height // 6) | 1
    angle = rng.uniform(-0.3, 0.3)
    kernel = np.zeros((length, length), np.float32)
    c = length // 2
    dx = np.tan(angle) * c
    cv2.line(kernel, (int(round(c - dx)), 0), (int(round(c + dx)), length - 1), 1.0, 1)
    return np.clip(cv2.filter2D(drops, -1, kernel), 0.0, 1.0)


def day_to_rain(img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Desaturation, contrast loss, overcast veil, darker sky band, slight blur and rain streaks.

    Args:
        img: (H, W, 3) float32 daytime RGB in [0, 1].
        rng: source of the streaks and the noise.

    Returns:
        (H, W, 3) float32 in [0, 1].
    """
    h, w = img.shape[:2]
    grey = luminance(img)[..., None]
    out = RAIN_SATURATION * img + (1 - RAIN_SATURATION) * grey
    mean = float(out.mean())
    out = mean + RAIN_CONTRAST * (out - mean)
    out = (1 - RAIN_HAZE[0]) * out + RAIN_HAZE[0] * RAIN_HAZE[1]
    band = int(RAIN_SKY_BAND[0] * h)
    ramp = np.ones((h, 1, 1), np.float32)
    ramp[:band, 0, 0] -= RAIN_SKY_BAND[1] * (1 - np.arange(band, dtype=np.float32) / max(band, 1))
    out = cv2.GaussianBlur(out * ramp, (0, 0), 0.7)
    streaks = 0.35 * rain_streaks(h, w, rng)[..., None]
    out = out * (1 - streaks) + 0.85 * streaks
    return np.clip(sensor_noise(out, rng, shot=0.0005, read=0.005), 0.0, 1.0)


TRANSLATIONS = {"night": day_to_night, "rain": day_to_rain}
