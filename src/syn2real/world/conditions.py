"""Illumination, weather and sensor physics for the four conditions (linear HDR radiance -> 8-bit sRGB).

Nothing here filters a daytime image: each condition changes the light sources (sun, overcast sky, street
lamps, lit windows, headlights), the surfaces (wet road with mirror reflections), the medium (fog, rain haze)
and the camera (exposure, gain, noise, glare, lens droplets) before the image is formed. How strong each of
these is per condition comes from params.yaml (`world.physics`, one `Physics` per condition); the functions
below take it as an argument, never from module state.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import cv2
import numpy as np

from syn2real.world.textures import NoiseBank, f32

CONDITIONS = ("day", "night", "rain", "fog")


@dataclasses.dataclass(frozen=True)
class Light:
    """Scene-level lighting parameters (drawn once per scene, shared by every condition of the oracle)."""

    sun_dir: np.ndarray      # (3,) unit vector toward the sun (world, y down)
    medium: float            # uniform [0, 1) draw: where in a condition's visibility range this scene falls
    lit_share: float         # share of lit windows at night
    exposure_jitter: float


@dataclasses.dataclass(frozen=True)
class Physics:
    """One condition's light sources, medium, surfaces and camera (params.yaml `world.physics.<condition>`).

    Irradiances are linear units in which white paper in sun is ~1. A process that a condition's params do not
    name keeps its neutral value below (no sun, no lamps, clear air, dry road, dry lens), so each condition
    lists only the knobs of the physics it has. Lamp and window *positions* are scene geometry, not knobs.
    """

    condition: str                          # one of CONDITIONS (selects the sky model)
    ambient: tuple[float, float, float]     # sky irradiance (RGB)
    exposure: float                         # exposure multiplier
    gain: float                             # sensor gain: scales shot and read noise
    shot_noise: float                       # shot-noise variance per unit of exposed signal at gain 1
    read_noise: float                       # read-noise std at gain 1 (linear units)
    glare: float                            # lens glare strength (halo + streak of sources above threshold)
    sun: float = 0.0                        # sun irradiance
    city_lights: float = 0.0                # street lamps and lit windows (emission and lamp irradiance scale)
    lamp_lumens: float = 0.0                # street-lamp intensity for a 7 m pole (scales with height^2)
    vehicle_lights: float = 0.0             # other vehicles' head and tail lights (emission scale)
    headlights: float = 0.0                 # ego low-beam intensity (1/d^2 fall-off: far regions go dark)
    headlight_width: float = 0.0            # cone half-width (rad, 1/e of the horizontal profile)
    headlight_cutoff: float = 0.0           # beam's upper edge below the optical axis (rad)
    haze: float = 0.0                       # extinction multiplier on 3 / visibility (0: clear air)
    visibility: tuple[float, float] = (0.0, 0.0)  # range of the scene's meteorological visibility (m)
    airlight: float = 0.0                   # airlight radiance as a multiple of `ambient`
    veil: float = 0.0                       # wide veiling glare of scattering media (fog halos)
    wet_road_albedo: float = 1.0            # albedo factor of wet road and sidewalk
    wet_albedo: float = 1.0                 # albedo factor of the other wet surfaces
    reflectance: float = 0.0                # scale of the wet road's mirror reflectivity (0: dry road)
    puddles: float = 0.0                    # extra reflectivity where puddles lie
    streak_density: float = 0.0             # rain streaks per STREAK_AREA pixels
    streak_length: tuple[float, float] = (0.0, 0.0)   # streak length range (px of the 2x streak layer)
    streak_opacity: tuple[float, float] = (0.0, 0.0)  # streak opacity range
    streak_brightness: float = 0.0          # streak radiance as a multiple of `ambient`
    droplets: tuple[int, int] = (0, 0)      # lens drops per frame (inclusive range; 0: dry lens)
    droplet_size: tuple[float, float] = (0.0, 0.0)    # drop radius range (share of image height)


GLARE_THRESHOLD = 1.5   # radiance above which a source blooms (a lens property: the same in every condition)
STREAK_AREA = 90.0      # image pixels per unit of `streak_density`


def condition_physics(condition: str, knobs: Any) -> Physics:
    """A condition's `Physics` from its params dataclass (field names are the params keys)."""
    return Physics(condition=condition, **dataclasses.asdict(knobs))


def physics_table(knobs: Any) -> dict[str, Physics]:
    """{condition: Physics} from a `world.physics`-like object with one attribute per condition."""
    return {c: condition_physics(c, getattr(knobs, c)) for c in CONDITIONS}


def scene_light(rng: np.random.Generator) -> Light:
    az, el = rng.uniform(-1.2, 1.2), rng.uniform(0.35, 0.9)
    sun = f32([np.sin(az) * np.cos(el), -np.sin(el), np.cos(az) * np.cos(el)])
    medium = rng.random()  # one double, as uniform(lo, hi) = lo + (hi - lo) * random() draws it
    return Light(sun, medium, rng.uniform(0.2, 0.45), rng.uniform(0.9, 1.1))


def extinction(light: Light, phys: Physics) -> float:
    """Extinction coefficient (1/m) of the scene's medium: haze * 3 / V (Koschmieder), V in `phys.visibility`."""
    lo, hi = phys.visibility
    return 3.0 / (lo + (hi - lo) * light.medium) * phys.haze


def sky_radiance(d: np.ndarray, phys: Physics, light: Light, noise: NoiseBank) -> np.ndarray:
    """(N, 3) radiance of the sky in directions d (N, 3) (any length): a night glow, an overcast dome (rain,
    fog; as bright as the ambient light it gives) or a clear sky with clouds and the sun (day)."""
    dn = d / np.linalg.norm(d, axis=-1, keepdims=True)
    up = np.clip(-dn[:, 1], -0.2, 1.0)
    if phys.condition == "night":
        glow = np.exp(-np.maximum(up, 0) / 0.08)[:, None] * f32([0.03, 0.018, 0.01])
        return glow + f32([0.002, 0.003, 0.006])
    if phys.condition in ("rain", "fog"):
        base = f32(phys.ambient) * 1.55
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
                         intensity: float, width: float, cutoff: float) -> np.ndarray:
    """(N, 3) irradiance of the ego low-beam headlights: a cone that dips below the horizon, 1/d^2 fall-off.

    Args:
        intensity: on-axis intensity; width: horizontal half-width (rad, 1/e); cutoff: angle (rad) below the
            optical axis where the low beam's upper edge lies (a soft 6 mrad step, plus 2 % spill light).
    """
    E = np.zeros(len(P), np.float32)
    for side in (-0.75, 0.75):
        src = cam_o + cam_R @ np.array([side, 0.8, 1.8])
        w = (P - src) @ cam_R  # camera frame
        dist2 = (w * w).sum(1)
        zc = np.maximum(w[:, 2], 1e-3)
        horiz, vert = np.arctan2(w[:, 0], zc), np.arctan2(w[:, 1], zc)
        cone = np.exp(-(horiz / width) ** 2) / (1 + np.exp(-(vert - cutoff) / 0.006)) + 0.02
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


def glare(rad: np.ndarray, threshold: float, strength: float, veil: float) -> np.ndarray:
    """Lens glare and veiling: bright sources bleed into their surroundings (halo plus horizontal streak);
    `veil` > 0 adds the wide halo that scattering media (fog) put around every source."""
    bright = np.maximum(rad - threshold, 0).astype(np.float32)
    if not bright.any():
        return rad
    halo = cv2.GaussianBlur(bright, (0, 0), 1.5) * 0.3 + cv2.GaussianBlur(bright, (0, 0), 6.0) * 0.12
    streak = cv2.blur(bright, (31, 1)) * 0.08
    if veil > 0:
        halo = halo + cv2.GaussianBlur(bright, (0, 0), 12.0) * veil
    return rad + strength * (halo + streak)


def rain_streaks(rad: np.ndarray, rng: np.random.Generator, level: np.ndarray, phys: Physics) -> np.ndarray:
    """Motion-blurred drops near the lens: thin slanted bright lines over the scene.

    Drawn on a 2x layer: `phys.streak_density` streaks per `STREAK_AREA` image pixels, lengths and opacities
    uniform in `phys.streak_length` (layer px) and `phys.streak_opacity`, radiance `level`.
    """
    H, W = rad.shape[:2]
    layer = np.zeros((H * 2, W * 2), np.float32)
    n = int(H * W / STREAK_AREA * phys.streak_density)
    slant = rng.normal(0.25, 0.05)
    x0, y0 = rng.uniform(0, 2 * W, n), rng.uniform(-H, 2 * H, n)
    length = rng.uniform(*phys.streak_length, n)
    for x, y, ln, a in zip(x0, y0, length, rng.uniform(*phys.streak_opacity, n)):
        p1 = (int(x * 4), int(y * 4))
        p2 = (int((x + slant * ln) * 4), int((y + ln) * 4))
        cv2.line(layer, p1, p2, float(a), 1, cv2.LINE_AA, shift=2)
    layer = cv2.resize(cv2.GaussianBlur(layer, (0, 0), 0.7), (W, H), interpolation=cv2.INTER_AREA)
    return rad * (1 - 0.5 * layer[..., None]) + level * layer[..., None]


def lens_droplets(rad: np.ndarray, rng: np.random.Generator, phys: Physics) -> np.ndarray:
    """Water drops on the lens: round regions that show a defocused, locally inverted view of the scene.

    `phys.droplets` (inclusive count range) drops of radius uniform in `phys.droplet_size` x H + 1.5 px.
    """
    H, W = rad.shape[:2]
    blurred = cv2.GaussianBlur(rad.astype(np.float32), (0, 0), 4.0)
    out = rad.copy()
    yy, xx = np.mgrid[0:H, 0:W]
    lo, hi = phys.droplets
    for _ in range(rng.integers(lo, hi + 1)):
        cx, cy, r = rng.uniform(0, W), rng.uniform(0, H), rng.uniform(*phys.droplet_size) * H + 1.5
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
    std = np.sqrt(phys.shot_noise * phys.gain * np.maximum(y, 0) + (phys.read_noise * phys.gain) ** 2)
    y = y + std * rng.standard_normal(y.shape)
    y = np.maximum(y, 0)
    y = y * (1 + y / 9.0) / (1 + y)  # Reinhard with white point 3
    y = np.where(y <= 0.0031308, 12.92 * y, 1.055 * np.power(np.maximum(y, 0.0031308), 1 / 2.4) - 0.055)
    return np.clip(np.round(y * 255), 0, 255).astype(np.uint8)
