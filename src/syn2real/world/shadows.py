"""Shadows and occlusion: an analytic test against the front rows of buildings, and exact shadow rays
against small casters (vehicles, trees, poles) for the receivers near them."""

from __future__ import annotations

import numpy as np

from syn2real.world.layout import SPHERE, Prims


def building_shadow(P: np.ndarray, sun: np.ndarray, fronts: np.ndarray) -> np.ndarray:
    """(N,) 1 where the sun ray from P clears the building row on the sun's side of the street, else 0.

    The ray is intersected with the plane of the facades (x = side * front), refined once with the front of
    the building it lands on, and compared with that building's height.

    Args:
        P: (N, 3) world points (y down).
        sun: (3,) unit vector toward the sun.
        fronts: (B, 5) rows (side, z0, z1, |front x|, height).
    """
    vis = np.ones(len(P), np.float32)
    side = np.sign(sun[0])
    rows = fronts[fronts[:, 0] == side]
    if abs(sun[0]) < 0.05 or len(rows) == 0:
        return vis
    rows = rows[np.argsort(rows[:, 1])]
    front = np.full(len(P), np.median(rows[:, 3]))
    for _ in range(2):
        lam = (side * front - P[:, 0]) / sun[0]
        zc = P[:, 2] + lam * sun[2]
        j = np.clip(np.searchsorted(rows[:, 1], zc, "right") - 1, 0, len(rows) - 1)
        front = rows[j, 3]
    inside = (zc >= rows[j, 1]) & (zc < rows[j, 2])
    height_at = -(P[:, 1] + lam * sun[1])
    street_side = side * P[:, 0] < front - 0.05
    vis[inside & street_side & (lam > 0) & (rows[j, 4] > height_at)] = 0.0
    return vis


def ray_shadow(P: np.ndarray, direction: np.ndarray, prims: Prims) -> np.ndarray:
    """(N,) 1 where the ray P + s * direction (s > 0) misses every primitive in `prims`, else 0.

    Candidates per primitive are the points whose ray can reach its height range, found by sorting on z.
    """
    vis = np.ones(len(P), np.float32)
    if len(prims.kind) == 0 or len(P) == 0:
        return vis
    order = np.argsort(P[:, 2], kind="stable")
    zs = P[order, 2]
    inv = 1.0 / np.where(np.abs(direction) < 1e-9, 1e-9, direction)
    rise = max(-direction[1], 1e-3)
    span = (-prims.lo[:, 1] + 0.5) / rise * direction[2]  # z travelled before the ray passes the top
    lo_z = np.searchsorted(zs, prims.lo[:, 2] - np.maximum(span, 0.0), "left")
    hi_z = np.searchsorted(zs, prims.hi[:, 2] - np.minimum(span, 0.0), "right")
    for i in np.flatnonzero(hi_z > lo_z):
        sel = order[lo_z[i]:hi_z[i]]
        p = P[sel]
        if prims.kind[i] == SPHERE:
            c, r = 0.5 * (prims.lo[i] + prims.hi[i]), 0.5 * (prims.hi[i, 0] - prims.lo[i, 0])
            oc = p - c
            b = oc @ direction
            disc = b * b - ((oc * oc).sum(1) - r * r)
            hit = (disc > 0) & (-b + np.sqrt(np.maximum(disc, 0)) > 0)
        else:
            t1, t2 = (prims.lo[i] - p) * inv, (prims.hi[i] - p) * inv
            tn, tf = np.minimum(t1, t2).max(1), np.maximum(t1, t2).min(1)
            hit = (tn <= tf) & (tf > 0)
        vis[sel[hit]] = 0.0
    return vis


def subset(prims: Prims, keep: np.ndarray) -> Prims:
    return Prims(prims.kind[keep], prims.lo[keep], prims.hi[keep], prims.mat[keep], prims.color[keep],
                 prims.param[keep])
