"""Illumination, weather and sensor physics for the four conditions (linear HDR radiance -> 8-bit sRGB).

Nothing here filters a daytime image: each condition changes the light sources (sun, overcast sky, street
lamps, lit windows, headlights), the surfaces (wet road with mirror reflections), the medium (fog, rain haze)
and the camera (exposure, gain, noise, glare, lens droplets) before the image is formed.
"""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np

from syn2real.world.textures import NoiseBank, f32

CONDITIONS = ("day", "night", "rain", "fog")


@dataclasses.dataclass(frozen=True)
class Light:
    """Scene-level lighting parameters (drawn once per scene, shared by every condition of the oracle)."""

    sun_dir: np.ndarray      # (3,) unit vector toward the sun (world, y down)
    fog_beta: float          # fog extinction (1/m)
    lit_share: float         # share of lit windows at night
    exposure_jitter: float


@dataclasses.dataclass(frozen=True)
class Physics:
    """Per-condition constants (irradiances are linear units where white paper in sun ~ 1)."""

    sun: float
    sky: tuple[float, float, float]
    exposure: float
    gain: float              # sensor gain: scales noise
    city_lights: float       # street lamps and lit windows
    vehicle_lights: float
    headlights: float        # ego headlight intensity
    haze: float              # extinction multiplier on fog_beta (rain haze, fog)
    wet: bool


PHYSICS = {
    "day": Physics(1.25, (0.30, 0.36, 0.46), 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, False),
    "night": Physics(0.0, (0.002, 0.0025, 0.004), 1.0, 6.0, 1.0, 1.0, 110.0, 0.0, False),
    "rain": Physics(0.0, (0.36, 0.38, 0.41), 1.15, 1.6, 0.0, 0.5, 0.0, 0.12, True),
    "fog": Physics(0.0, (0.50, 0.51, 0.53), 1.0, 1.3, 0.0, 0.5, 0.0, 1.0, False),
}


def scene_light(rng: np.random.Generator) -> Light:
    az, el = rng.uniform(-1.2, 1.2), rng.uniform(0.35, 0.9)
    sun = f32([np.sin(az) * np.cos(el), -np.sin(el), np.cos(az) * np.cos(el)])
    visibility = rng.uniform(40.0, 110.0)  # metres (Koschmieder: beta = 3 / V)
    return Light(sun, 3.0 / visibility, rng.uniform(0.2, 0.45), rng.uniform(0.9, 1.1))


def sky_radiance(d: np.ndarray, cond: str, light: Light, noise: NoiseBank) -> np.ndarray:
    """(N, 3) radiance of the sky in directions d (N, 3) (any length)."""
    dn = d / np.linalg.norm(d, axis=-1, keepdims=True)
    up = np.clip(-dn[:, 1], -0.2, 1.0)
    if cond == "night":
        glow = np.exp(-np.maximum(up, 0) / 0.08)[:, None] * f32([0.03, 0.018, 0.01])
        return glow + f32([0.002, 0.003, 0.006])
    if cond in ("rain", "fog"):
        base = f32(PHYSICS[cond].sky) * 1.55
        return base * (0.85 + 0.25 * np.maximum(up, 0) ** 0.5)[:, None]
    horizon, zenith = f32([0.95, 1.05, 1.15]), f32([0.25, 0.45, 0.95])
    w = np.maximum(up, 0) ** 0.5
    sky = horizon * (1 - w[:, None]) + zenith * w[:, None]
    safe = np.maximum(up, 0.02)
    cu, cv = dn[:, 0] / safe * 300, dn[:, 2] / safe * 300
    cloud = np.clip((noise.sample(1, cu, cv, 1.0 / safe) - 0.5) * 3.5, 0, 1) * (up > 0)
    sky = sky * (1 - cloud[:, None]) + 1.3 * cloud[:, None]
    sun = np.clip(dn @ light.sun_dir, 0, 1)
    return sky + (sun ** 200 * 8 + sun ** 8 * 0.4)[:, None]


def lamp_irradiance(P: np.ndarray, n: np.ndarray, lamps: np.ndarray, color: np.ndarray,
                    intensity: float, reach: float = 40.0) -> np.ndarray:
    """(N, 3) irradiance from downward-facing street lamps (K, 3) with inverse-square fall-off.

    Each lamp lights the points within `reach` metres along the street (found by sorting on z); beyond that
    its contribution is below the sensor's noise floor.
    """
    E = np.zeros(len(P), np.float32)
    order = np.argsort(P[:, 2], kind="stable")
    zs = P[order, 2]
    lo = np.searchsorted(zs, lamps[:, 2] - reach, "left")
    hi = np.searchsorted(zs, lamps[:, 2] + reach, "right")
    for q, a, b in zip(lamps, lo, hi):
        sel = order[a:b]
        w = P[sel] - q
        d2 = np.einsum("ij,ij->i", w, w)
        inv = 1.0 / np.sqrt(d2)
        down = np.maximum(w[:, 1] * inv, 0.0)
        cos = np.maximum(-np.einsum("ij,ij->i", n[sel], w) * inv, 0.0)
        E[sel] += intensity * (down * np.sqrt(down) + 0.03) * cos / (d2 + 0.5)
    return E[:, None] * color[None]


def headlight_irradiance(P: np.ndarray, n: np.ndarray, cam_R: np.ndarray, cam_o: np.ndarray,
                         intensity: float) -> np.ndarray:
    """(N, 3) irradiance of the ego low-beam headlights: a cone that dips below the horizon, 1/d^2 fall-off."""
    E = np.zeros(len(P), np.float32)
    for side in (-0.75, 0.75):
        src = cam_o + cam_R @ np.array([side, 0.8, 1.8])
        w = (P - src) @ cam_R  # camera frame
        dist2 = (w * w).sum(1)
        zc = np.maximum(w[:, 2], 1e-3)
        horiz, vert = np.arctan2(w[:, 0], zc), np.arctan2(w[:, 1], zc)
        cone = np.exp(-(horiz / 0.32) ** 2) / (1 + np.exp(-(vert - 0.005) / 0.006)) + 0.02
        cone = cone * (w[:, 2] > 0)
        wn = (P - src) / np.sqrt(dist2)[:, None]
        cos = np.maximum(-(n * wn).sum(1), 0.0)
        E += intensity * cone * cos / (dist2 + 1.0)
    return E[:, None] * f32([1.0, 0.97, 0.9])


def ambient(n: np.ndarray, sky: np.ndarray) -> np.ndarray:
    """Hemispherical sky + ground-bounce irradiance for normals n (N, 3)."""
    up = -n[:, 1]
    return sky[None] * (0.55 + 0.45 * up)[:, None] + 0.25 * sky[None] * (0.5 - 0.5 * up)[:, None]


def fog(rad: np.ndarray, dist: np.ndarray, beta: float, airlight: np.ndarray) -> np.ndarray:
    """Koschmieder: L = L0 exp(-beta d) + A (1 - exp(-beta d)); dist (H, W) in metres (inf = sky)."""
    tr = np.exp(-beta * np.where(np.isfinite(dist), dist, 1e9))[..., None]
    return rad * tr + airlight * (1 - tr)


def glare(rad: np.ndarray, threshold: float, strength: float, fog_like: bool) -> np.ndarray:
    """Lens glare and veiling: bright sources bleed into their surroundings (halo plus horizontal streak)."""
    bright = np.maximum(rad - threshold, 0).astype(np.float32)
    if not bright.any():
        return rad
    halo = cv2.GaussianBlur(bright, (0, 0), 1.5) * 0.3 + cv2.GaussianBlur(bright, (0, 0), 6.0) * 0.12
    streak = cv2.blur(bright, (31, 1)) * 0.08
    if fog_like:
        halo = halo + cv2.GaussianBlur(bright, (0, 0), 12.0) * 0.4
    return rad + strength * (halo + streak)


def rain_streaks(rad: np.ndarray, rng: np.random.Generator, level: np.ndarray) -> np.ndarray:
    """Motion-blurred drops near the lens: thin slanted bright lines over the scene."""
    H, W = rad.shape[:2]
    layer = np.zeros((H * 2, W * 2), np.float32)
    n = int(H * W / 90)
    slant = rng.normal(0.25, 0.05)
    x0, y0 = rng.uniform(0, 2 * W, n), rng.uniform(-H, 2 * H, n)
    length = rng.uniform(8, 28, n)
    for x, y, ln, a in zip(x0, y0, length, rng.uniform(0.15, 0.6, n)):
        p1 = (int(x * 4), int(y * 4))
        p2 = (int((x + slant * ln) * 4), int((y + ln) * 4))
        cv2.line(layer, p1, p2, float(a), 1, cv2.LINE_AA, shift=2)
    layer = cv2.resize(cv2.GaussianBlur(layer, (0, 0), 0.7), (W, H), interpolation=cv2.INTER_AREA)
    return rad * (1 - 0.5 * layer[..., None]) + level * layer[..., None]


def lens_droplets(rad: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Water drops on the lens: round regions that show a defocused, locally inverted view of the scene."""
    H, W = rad.shape[:2]
    blurred = cv2.GaussianBlur(rad.astype(np.float32), (0, 0), 4.0)
    out = rad.copy()
    yy, xx = np.mgrid[0:H, 0:W]
    for _ in range(rng.integers(3, 9)):
        cx, cy, r = rng.uniform(0, W), rng.uniform(0, H), rng.uniform(0.02, 0.07) * H + 1.5
        d2 = ((xx - cx) ** 2 + (yy - cy) ** 2) / r**2
        inside = d2 < 1
        if not inside.any():
            continue
        sx = np.clip((2 * cx - xx[inside]).astype(int), 0, W - 1)
        sy = np.clip((2 * cy - yy[inside]).astype(int), 0, H - 1)
        edge = (d2[inside] ** 4)[:, None]
        drop = blurred[sy, sx] * (1 - 0.5 * edge) + 0.1 * edge * blurred[yy[inside], xx[inside]]
        out[inside] = 0.65 * drop + 0.35 * rad[inside]
    return out


def sensor(rad: np.ndarray, phys: Physics, light: Light, rng: np.random.Generator) -> np.ndarray:
    """Exposure, shot + read noise scaled by the gain, a soft highlight shoulder and sRGB encoding -> uint8."""
    y = rad * phys.exposure * light.exposure_jitter
    std = np.sqrt(0.0005 * phys.gain * np.maximum(y, 0) + (0.0008 * phys.gain) ** 2)
    y = y + std * rng.standard_normal(y.shape)
    y = np.maximum(y, 0)
    y = y * (1 + y / 9.0) / (1 + y)  # Reinhard with white point 3
    y = np.where(y <= 0.0031308, 12.92 * y, 1.055 * np.power(np.maximum(y, 0.0031308), 1 / 2.4) - 0.055)
    return np.clip(np.round(y * 255), 0, 255).astype(np.uint8)
