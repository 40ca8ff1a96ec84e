"""Frame rendering: ray cast -> materials -> light transport per condition -> medium -> lens -> sensor.

`render_frame` is the one entry point; `render_oracle` renders the same frame (same geometry, same scene
lighting parameters) under every condition. A condition is its `Physics` (params.yaml `world.physics`),
passed down explicitly.
"""

from __future__ import annotations

import dataclasses
from typing import Mapping

import cv2
import numpy as np

from syn2real.world import layout as L
from syn2real.world.camera import Camera
from syn2real.world.conditions import (CONDITIONS, GLARE_THRESHOLD, Light, Physics, ambient, extinction, fog,
                                       glare, headlight_irradiance, lamp_irradiance, lens_droplets, rain_streaks,
                                       sensor, sky_radiance)
from syn2real.world.materials import MaterialContext, Surface, shade_surface
from syn2real.world.raycast import GROUND_ID, SKY_ID, Hits, cast, normals
from syn2real.world.textures import f32
from syn2real.world.shadows import building_shadow, ray_shadow, subset

FAR = 220.0        # primitives beyond this distance are not tested
MAX_DEPTH = 250.0  # ground truth beyond this is stored as 0 (invalid), like sky


@dataclasses.dataclass(frozen=True)
class FrameInput:
    """Everything one frame needs: the scene, its lighting and material context, time and ego distance."""

    scene: L.Scene
    light: Light
    materials: MaterialContext
    time: float
    ego_z: float


def frame_prims(fi: FrameInput) -> L.Prims:
    vprims, _ = L.vehicle_prims(fi.scene.vehicles, fi.time, fi.ego_z)
    return L.Prims.concat([fi.scene.static, vprims])


def _surface(cam: Camera, hits: Hits, prims: L.Prims, fi: FrameInput) -> tuple[Surface, np.ndarray]:
    flat = hits.pid.ravel()
    idx = np.flatnonzero(flat != SKY_ID)
    d = hits.rays.reshape(-1, 3)[idx]
    t = hits.t.ravel()[idx]
    P = f32(cam.o) + t[:, None] * d
    pid = flat[idx]
    n = normals(P, pid, prims)
    dn = d / np.linalg.norm(d, axis=1, keepdims=True)
    grazing = np.abs((n * dn).sum(1))
    fp = t * np.linalg.norm(d, axis=1) / cam.K[0, 0]
    N = len(idx)
    z3 = np.zeros((N, 3), np.float32)
    s = Surface(P, n, fp, grazing, pid, z3, z3.copy(), np.zeros(N, np.int8), np.zeros(N, np.float32))
    if len(prims.kind) == 0:  # an empty street: keep gathers valid with one inert primitive
        pl = L.PrimList()
        pl.box((0, 0, 0), (0, 0, 0), L.METAL, (0, 0, 0))
        prims = pl.freeze()
    mat = np.where(pid == GROUND_ID, L.GROUND, prims.mat[np.maximum(pid, 0)])
    shade_surface(s, mat, prims, fi.materials)
    return s, mat


def _casters(cam: Camera, prims: L.Prims, mats: tuple[int, ...], reach: float) -> L.Prims:
    near = np.abs(0.5 * (prims.lo[:, 2] + prims.hi[:, 2]) - cam.o[2]) < reach
    return subset(prims, near & np.isin(prims.mat, mats))


def _irradiance(cam: Camera, s: Surface, mat: np.ndarray, prims: L.Prims, phys: Physics, fi: FrameInput
                ) -> np.ndarray:
    lift = s.P + 0.02 * s.n
    occl = np.ones(len(s.P), np.float32)
    low = (mat == L.GROUND) | (mat == L.SIDEWALK)
    low &= s.fp < 0.25  # beyond ~70 m contact occlusion is sub-pixel
    occl[low] = ray_shadow(lift[low], f32([0.0, -1.0, 0.0]),
                           _casters(cam, prims, (L.CAR, L.FOLIAGE, L.LAMP), 80.0))
    E = ambient(s.n, f32(phys.ambient)) * (0.4 + 0.6 * occl)[:, None]
    if phys.sun > 0:
        sun = fi.light.sun_dir
        cos = np.maximum(s.n @ sun, 0.0)
        lit = np.flatnonzero(cos > 0)
        vis = np.zeros(len(cos), np.float32)
        vis[lit] = building_shadow(lift[lit], sun, fi.scene.fronts)
        near = lit[(s.fp[lit] < 0.2) & (vis[lit] > 0)]
        small = _casters(cam, prims, (L.CAR, L.CABIN, L.FOLIAGE, L.TRUNK, L.METAL, L.LAMP, L.SIGN), 70.0)
        vis[near] = ray_shadow(lift[near], sun, small)
        E = E + (phys.sun * cos * vis)[:, None] * f32([1.0, 0.96, 0.88])
    if phys.city_lights > 0:
        near = np.linalg.norm(fi.scene.lamps - cam.o, axis=1) < 110
        lumens = phys.lamp_lumens * (fi.scene.style.lamp_height / 7.0) ** 2  # taller poles carry stronger lamps
        E = E + phys.city_lights * lamp_irradiance(s.P, s.n, fi.scene.lamps[near], fi.scene.lamp_color, lumens)
    if phys.headlights > 0:
        E = E + headlight_irradiance(s.P, s.n, cam.R, cam.o, phys.headlights, phys.headlight_width,
                                     phys.headlight_cutoff)
    return E


def surface_radiance(cam: Camera, hits: Hits, prims: L.Prims, phys: Physics, fi: FrameInput,
                     wet_pixels: bool) -> tuple[np.ndarray, np.ndarray]:
    """(H*W, 3) linear radiance of every pixel and (H*W,) wet-road reflectivity (0 where dry)."""
    rays = hits.rays.reshape(-1, 3)
    sky = hits.pid.ravel() == SKY_ID
    rad = np.zeros((len(rays), 3), np.float32)
    rad[sky] = sky_radiance(rays[sky], phys, fi.light, fi.materials.noise)
    wet = np.zeros(len(rad), np.float32)
    s, mat = _surface(cam, hits, prims, fi)
    ground_like = (mat == L.GROUND) | (mat == L.SIDEWALK)
    # soaked surfaces are darker (factors of 1 in dry conditions leave the albedo exactly as it is)
    s.albedo *= np.where(ground_like, phys.wet_road_albedo, phys.wet_albedo)[:, None]
    E = _irradiance(cam, s, mat, prims, phys, fi)
    scale = f32([0.0, phys.city_lights, phys.vehicle_lights])[s.kind]
    out = s.albedo * E + s.emission * scale[:, None]
    gloss = np.flatnonzero((s.spec > 0.01) & ~ground_like)
    d = rays[~sky][gloss]
    n = s.n[gloss]
    refl = d - 2 * (d * n).sum(1, keepdims=True) * n
    out[gloss] += s.spec[gloss, None] * sky_radiance(refl, phys, fi.light, fi.materials.noise) * \
        (1 - s.albedo[gloss])
    idx = np.flatnonzero(~sky)
    rad[idx] = out
    if wet_pixels:
        fresnel = 0.03 + 0.97 * (1 - s.grazing) ** 5
        puddle = np.clip((fi.materials.noise.sample(1, s.P[:, 0] * 2, s.P[:, 2] * 2, s.fp * 2) - 0.55) * 6, 0, 1)
        mirror = phys.reflectance * s.spec * np.clip(fresnel + phys.puddles * puddle, 0, 0.9)
        wet[idx] = np.where(ground_like, mirror, 0.0)
    return rad, wet


def _mirror(cam: Camera, prims: L.Prims, phys: Physics, fi: FrameInput) -> np.ndarray:
    """(H, W, 3) radiance reflected by the wet road: the scene seen from the camera mirrored in y = 0."""
    S = np.diag([1.0, -1.0, 1.0])
    K = cam.K.copy()
    K[:2] *= 0.5
    mcam = Camera(K, S @ cam.R @ S, S @ cam.o, cam.height // 2, cam.width // 2)
    hits = cast(mcam, prims, FAR * 0.6)
    hits.t[hits.pid == GROUND_ID] = np.inf
    hits.pid[hits.pid == GROUND_ID] = SKY_ID
    rad, _ = surface_radiance(mcam, hits, prims, phys, fi, wet_pixels=False)
    img = np.flipud(rad.reshape(mcam.height, mcam.width, 3)).astype(np.float32)
    img = cv2.resize(img, (cam.width, cam.height), interpolation=cv2.INTER_LINEAR)
    return cv2.blur(img, (3, 9))


def _lens_and_medium(rad: np.ndarray, dist: np.ndarray, phys: Physics, fi: FrameInput,
                     rng: np.random.Generator) -> np.ndarray:
    if phys.haze > 0:
        air = f32(phys.ambient) * phys.airlight
        rad = fog(rad, dist, extinction(fi.light, phys), air)
    rad = glare(rad, GLARE_THRESHOLD, phys.glare, phys.veil)
    if phys.streak_density > 0:
        rad = rain_streaks(rad, rng, f32(phys.ambient) * phys.streak_brightness, phys)
    if phys.droplets[1] > 0:
        rad = lens_droplets(rad, rng, phys)
    return rad


def render_frame(cam: Camera, fi: FrameInput, phys: Physics, rng: np.random.Generator
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Render one frame.

    Args:
        cam: posed camera.
        fi: scene, lighting and time of the frame.
        phys: the condition's physics (`conditions.physics_table` of params.yaml `world.physics`).
        rng: generator for sensor noise and lens effects (seed it per frame and condition).

    Returns:
        rgb (H, W, 3) uint8 and z-depth (H, W) float32 in metres (0 = sky or beyond `MAX_DEPTH`).
    """
    if phys.condition not in CONDITIONS:
        raise ValueError(f"unknown condition {phys.condition!r}; choose one of {CONDITIONS}")
    prims = frame_prims(fi)
    hits = cast(cam, prims, FAR)
    wet_road = phys.reflectance > 0
    rad, wet = surface_radiance(cam, hits, prims, phys, fi, wet_pixels=wet_road)
    H, W = cam.height, cam.width
    rad = rad.reshape(H, W, 3)
    if wet_road:
        w = wet.reshape(H, W, 1)
        rad = rad * (1 - w) + _mirror(cam, prims, phys, fi) * w
    dist = hits.t * np.linalg.norm(hits.rays, axis=-1)
    rad = _lens_and_medium(rad, dist, phys, fi, rng)
    depth = np.where((hits.pid != SKY_ID) & (hits.t < MAX_DEPTH), hits.t, 0.0).astype(np.float32)
    return sensor(rad, phys, fi.light, rng), depth


def render_oracle(cam: Camera, fi: FrameInput, physics: Mapping[str, Physics],
                  seeds: Mapping[str, np.random.SeedSequence]) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The same frame under every condition of `physics`: ({condition: rgb}, shared depth)."""
    images, depth = {}, None
    for cond, phys in physics.items():
        images[cond], depth = render_frame(cam, fi, phys, np.random.default_rng(seeds[cond]))
    return images, depth

