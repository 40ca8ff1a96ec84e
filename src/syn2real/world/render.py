"""Frame rendering: ray cast -> materials -> light transport per condition -> medium -> lens -> sensor.

`render_frame` is the one entry point; `render_oracle` renders the same frame (same geometry, same scene
lighting parameters) under every condition.
"""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np

from syn2real.world import layout as L
from syn2real.world.camera import Camera
from syn2real.world.conditions import (CONDITIONS, PHYSICS, Light, ambient, fog, glare, headlight_irradiance,
                                       lamp_irradiance, lens_droplets, rain_streaks, sensor, sky_radiance)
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


def _irradiance(cam: Camera, s: Surface, mat: np.ndarray, prims: L.Prims, cond: str, fi: FrameInput
                ) -> np.ndarray:
    phys = PHYSICS[cond]
    lift = s.P + 0.02 * s.n
    occl = np.ones(len(s.P), np.float32)
    low = (mat == L.GROUND) | (mat == L.SIDEWALK)
    low &= s.fp < 0.25  # beyond ~70 m contact occlusion is sub-pixel
    occl[low] = ray_shadow(lift[low], f32([0.0, -1.0, 0.0]),
                           _casters(cam, prims, (L.CAR, L.FOLIAGE, L.LAMP), 80.0))
    E = ambient(s.n, f32(phys.sky)) * (0.4 + 0.6 * occl)[:, None]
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
        lumens = 12.0 * (fi.scene.style.lamp_height / 7.0) ** 2  # taller poles carry stronger lamps
        E = E + phys.city_lights * lamp_irradiance(s.P, s.n, fi.scene.lamps[near], fi.scene.lamp_color, lumens)
    if phys.headlights > 0:
        E = E + headlight_irradiance(s.P, s.n, cam.R, cam.o, phys.headlights)
    return E


def surface_radiance(cam: Camera, hits: Hits, prims: L.Prims, cond: str, fi: FrameInput,
                     wet_pixels: bool) -> tuple[np.ndarray, np.ndarray]:
    """(H*W, 3) linear radiance of every pixel and (H*W,) wet-road reflectivity (0 where dry)."""
    phys = PHYSICS[cond]
    rays = hits.rays.reshape(-1, 3)
    sky = hits.pid.ravel() == SKY_ID
    rad = np.zeros((len(rays), 3), np.float32)
    rad[sky] = sky_radiance(rays[sky], cond, fi.light, fi.materials.noise)
    wet = np.zeros(len(rad), np.float32)
    s, mat = _surface(cam, hits, prims, fi)
    ground_like = (mat == L.GROUND) | (mat == L.SIDEWALK)
    if phys.wet:
        s.albedo *= np.where(ground_like, 0.5, 0.8)[:, None]
    E = _irradiance(cam, s, mat, prims, cond, fi)
    scale = f32([0.0, phys.city_lights, phys.vehicle_lights])[s.kind]
    out = s.albedo * E + s.emission * scale[:, None]
    gloss = np.flatnonzero((s.spec > 0.01) & ~ground_like)
    d = rays[~sky][gloss]
    n = s.n[gloss]
    refl = d - 2 * (d * n).sum(1, keepdims=True) * n
    out[gloss] += s.spec[gloss, None] * sky_radiance(refl, cond, fi.light, fi.materials.noise) * \
        (1 - s.albedo[gloss])
    idx = np.flatnonzero(~sky)
    rad[idx] = out
    if wet_pixels:
        fresnel = 0.03 + 0.97 * (1 - s.grazing) ** 5
        puddle = np.clip((fi.materials.noise.sample(1, s.P[:, 0] * 2, s.P[:, 2] * 2, s.fp * 2) - 0.55) * 6, 0, 1)
        wet[idx] = np.where(ground_like, s.spec * np.clip(fresnel + 0.35 * puddle, 0, 0.9), 0.0)
    return rad, wet


def _mirror(cam: Camera, prims: L.Prims, cond: str, fi: FrameInput) -> np.ndarray:
    """(H, W, 3) radiance reflected by the wet road: the scene seen from the camera mirrored in y = 0."""
    S = np.diag([1.0, -1.0, 1.0])
    K = cam.K.copy()
    K[:2] *= 0.5
    mcam = Camera(K, S @ cam.R @ S, S @ cam.o, cam.height // 2, cam.width // 2)
    hits = cast(mcam, prims, FAR * 0.6)
    hits.t[hits.pid == GROUND_ID] = np.inf
    hits.pid[hits.pid == GROUND_ID] = SKY_ID
    rad, _ = surface_radiance(mcam, hits, prims, cond, fi, wet_pixels=False)
    img = np.flipud(rad.reshape(mcam.height, mcam.width, 3)).astype(np.float32)
    img = cv2.resize(img, (cam.width, cam.height), interpolation=cv2.INTER_LINEAR)
    return cv2.blur(img, (3, 9))


def _lens_and_medium(rad: np.ndarray, dist: np.ndarray, cond: str, fi: FrameInput,
                     rng: np.random.Generator) -> np.ndarray:
    phys = PHYSICS[cond]
    if phys.haze > 0:
        air = f32(phys.sky) * 1.5
        rad = fog(rad, dist, fi.light.fog_beta * phys.haze, air)
    rad = glare(rad, 1.5, {"night": 1.0, "fog": 0.8}.get(cond, 0.4), fog_like=cond == "fog")
    if cond == "rain":
        rad = rain_streaks(rad, rng, f32(phys.sky) * 2.2)
        rad = lens_droplets(rad, rng)
    return rad


def render_frame(cam: Camera, fi: FrameInput, cond: str, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Render one frame.

    Args:
        cam: posed camera.
        fi: scene, lighting and time of the frame.
        cond: one of `CONDITIONS`.
        rng: generator for sensor noise and lens effects (seed it per frame and condition).

    Returns:
        rgb (H, W, 3) uint8 and z-depth (H, W) float32 in metres (0 = sky or beyond `MAX_DEPTH`).
    """
    if cond not in CONDITIONS:
        raise ValueError(f"unknown condition {cond!r}; choose one of {CONDITIONS}")
    prims = frame_prims(fi)
    hits = cast(cam, prims, FAR)
    rad, wet = surface_radiance(cam, hits, prims, cond, fi, wet_pixels=PHYSICS[cond].wet)
    H, W = cam.height, cam.width
    rad = rad.reshape(H, W, 3)
    if PHYSICS[cond].wet:
        w = wet.reshape(H, W, 1)
        rad = rad * (1 - w) + _mirror(cam, prims, cond, fi) * w
    dist = hits.t * np.linalg.norm(hits.rays, axis=-1)
    rad = _lens_and_medium(rad, dist, cond, fi, rng)
    depth = np.where((hits.pid != SKY_ID) & (hits.t < MAX_DEPTH), hits.t, 0.0).astype(np.float32)
    return sensor(rad, PHYSICS[cond], fi.light, rng), depth


def render_oracle(cam: Camera, fi: FrameInput, seeds: dict[str, np.random.SeedSequence]
                  ) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The same frame under every condition: ({condition: rgb}, shared depth)."""
    images, depth = {}, None
    for cond in CONDITIONS:
        images[cond], depth = render_frame(cam, fi, cond, np.random.default_rng(seeds[cond]))
    return images, depth

