"""Vectorised ray casting against the road plane, axis-aligned boxes and spheres.

Each primitive is tested only on the pixels inside its projected screen rectangle (its bounding box clipped to
the near plane), so cost grows with covered area rather than with pixels x primitives.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from syn2real.world.camera import Camera
from syn2real.world.layout import SPHERE, Prims

NEAR = 0.05
GROUND_ID, SKY_ID = -2, -1
_EDGES = np.array([(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)])


@dataclasses.dataclass
class Hits:
    """Per-pixel nearest hit: t (H, W) ray parameter = z-depth (inf = sky); pid (H, W) primitive index,
    GROUND_ID or SKY_ID; rays (H, W, 3) world directions (camera z = 1)."""

    t: np.ndarray
    pid: np.ndarray
    rays: np.ndarray


def screen_boxes(cam: Camera, lo: np.ndarray, hi: np.ndarray, far: float) -> np.ndarray:
    """(M, 4) integer pixel rectangles [u0, u1, v0, v1) covering each AABB; empty (u0 >= u1) when unseen.

    Args:
        cam: the camera.
        lo, hi: (M, 3) world AABB corners.
        far: primitives whose nearest corner is farther than this (camera z) are dropped.
    """
    bits = ((np.arange(8)[:, None] >> np.arange(3)[None, :]) & 1).astype(bool)  # (8, 3)
    corners = np.where(bits[None], hi[:, None, :], lo[:, None, :])  # (M, 8, 3)
    Xc = cam.to_camera(corners)
    a, b = Xc[:, _EDGES[:, 0]], Xc[:, _EDGES[:, 1]]  # (M, 12, 3) edge ends
    za, zb = a[..., 2], b[..., 2]
    cross = (za - NEAR) * (zb - NEAR) < 0
    s = np.where(cross, (NEAR - za) / np.where(cross, zb - za, 1.0), 0.0)
    clip = a + s[..., None] * (b - a)
    pts = np.concatenate([Xc, clip], axis=1)
    ok = np.concatenate([Xc[..., 2] >= NEAR, cross], axis=1)
    z = np.maximum(pts[..., 2], NEAR)
    K = cam.K
    u = K[0, 0] * pts[..., 0] / z + K[0, 2]
    v = K[1, 1] * pts[..., 1] / z + K[1, 2]
    big = 1e9
    u0 = np.where(ok, u, big).min(1)
    u1 = np.where(ok, u, -big).max(1)
    v0 = np.where(ok, v, big).min(1)
    v1 = np.where(ok, v, -big).max(1)
    rect = np.stack([np.floor(u0), np.ceil(u1), np.floor(v0), np.ceil(v1)], 1)
    rect = np.clip(rect, 0, [cam.width, cam.width, cam.height, cam.height]).astype(np.int64)
    nearest = np.where(ok, pts[..., 2], np.inf).min(1)
    dead = ~ok.any(1) | (nearest > far) | (Xc[..., 2].max(1) < NEAR)
    rect[dead] = 0
    return rect


def _box_t(o: np.ndarray, inv: tuple[np.ndarray, ...], lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Entry parameter of rays into one AABB (slab test); inf where missed or behind.

    Args:
        o: (3,) ray origin.
        inv: three (h, w) planes of inverse ray direction components.
        lo, hi: (3,) box corners.
    """
    tn, tf = None, None
    for k in range(3):
        a = (lo[k] - o[k]) * inv[k]
        b = (hi[k] - o[k]) * inv[k]
        near, far = np.minimum(a, b), np.maximum(a, b)
        tn = near if tn is None else np.maximum(tn, near)
        tf = far if tf is None else np.minimum(tf, far)
    return np.where((tn <= tf) & (tn > NEAR), tn, np.inf)


def _sphere_t(o: np.ndarray, d: np.ndarray, centre: np.ndarray, r: float) -> np.ndarray:
    """Nearest positive intersection parameter of rays `d` with a sphere; inf where missed."""
    oc = o - centre
    a = (d * d).sum(-1)
    b = d @ oc
    c = oc @ oc - r * r
    disc = b * b - a * c
    t = (-b - np.sqrt(np.maximum(disc, 0.0))) / a
    return np.where((disc >= 0) & (t > NEAR), t, np.inf)


def ground_t(cam: Camera, rays: np.ndarray) -> np.ndarray:
    """(H, W) parameter of the road plane y = 0 along each ray (inf where the ray looks up)."""
    dy = rays[..., 1]
    with np.errstate(divide="ignore"):
        t = -cam.o[1] / dy
    return np.where(dy > 1e-6, t, np.inf)


def cast(cam: Camera, prims: Prims, far: float) -> Hits:
    """Nearest hit per pixel over the road plane and every primitive.

    Args:
        cam: posed camera.
        prims: M primitives.
        far: maximum distance at which a primitive is tested.
    """
    rays = cam.rays()
    t = ground_t(cam, rays)
    pid = np.where(np.isfinite(t), GROUND_ID, SKY_ID).astype(np.int32)
    inv_all = 1.0 / np.where(np.abs(rays) < 1e-12, 1e-12, rays)
    inv = [np.ascontiguousarray(inv_all[..., k]) for k in range(3)]
    rects = screen_boxes(cam, prims.lo, prims.hi, far)
    o = cam.o
    for i in np.flatnonzero((rects[:, 1] > rects[:, 0]) & (rects[:, 3] > rects[:, 2])):
        u0, u1, v0, v1 = rects[i]
        if prims.kind[i] == SPHERE:
            c = 0.5 * (prims.lo[i] + prims.hi[i])
            ti = _sphere_t(o, rays[v0:v1, u0:u1], c, 0.5 * (prims.hi[i, 0] - prims.lo[i, 0]))
        else:
            ti = _box_t(o, tuple(c[v0:v1, u0:u1] for c in inv), prims.lo[i], prims.hi[i])
        tv = t[v0:v1, u0:u1]
        closer = ti < tv
        tv[closer] = ti[closer]
        pid[v0:v1, u0:u1][closer] = i
    return Hits(t, pid, rays)


def normals(points: np.ndarray, pid: np.ndarray, prims: Prims) -> np.ndarray:
    """(N, 3) outward unit normals at hit `points` (N, 3) of primitives `pid` (N,) (GROUND_ID: up).

    Box faces are found as the axis where the point lies farthest out relative to the half size.
    """
    n = np.zeros(points.shape, np.float32)
    n[:, 1] = -1.0
    obj = np.flatnonzero(pid >= 0)
    if len(obj) == 0:
        return n
    ids = pid[obj]
    lo, hi = prims.lo[ids].astype(np.float32), prims.hi[ids].astype(np.float32)
    c, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    r = (points[obj] - c) / np.maximum(half, 1e-4)
    axis = np.abs(r).argmax(1)
    rows = np.arange(len(obj))
    nb = np.zeros_like(r)
    nb[rows, axis] = np.sign(r[rows, axis])
    sph = np.flatnonzero(prims.kind[ids] == SPHERE)
    nb[sph] = r[sph] / np.maximum(np.linalg.norm(r[sph], axis=1, keepdims=True), 1e-6)
    n[obj] = nb
    return n
