"""Procedural street layout: analytic primitives (axis-aligned boxes and spheres) plus vehicles and lamps.

Everything is drawn from one `numpy.random.Generator` per scene, so a scene is a pure function of its seed.
World frame as in `camera.py` (y down, road plane y = 0, street along +z).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from syn2real.world.styles import CAR_COLORS, Style, lane_centres, road_half_width

BOX, SPHERE = 0, 1
# Materials (indices into the shader table in shading.py).
GROUND, SIDEWALK, FACADE, TRUNK, FOLIAGE, METAL, SIGN, CAR, CABIN, BARRIER, HEDGE, LAMP, WHEELS = range(13)


@dataclasses.dataclass(frozen=True)
class Prims:
    """M primitives. kind (M,) BOX|SPHERE; lo, hi (M, 3) bounds (spheres: centre -/+ radius);
    mat (M,) material; color (M, 3) linear albedo; param (M, 4) material parameters."""

    kind: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    mat: np.ndarray
    color: np.ndarray
    param: np.ndarray

    @staticmethod
    def concat(parts: list["Prims"]) -> "Prims":
        return Prims(*(np.concatenate([getattr(p, f.name) for p in parts])
                       for f in dataclasses.fields(Prims)))


class PrimList:
    """Accumulates primitives, then freezes them into a `Prims`."""

    def __init__(self) -> None:
        self.rows: list[tuple] = []

    def box(self, lo, hi, mat: int, color, param=(0, 0, 0, 0)) -> None:
        lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
        self.rows.append((BOX, lo, hi, mat, color, param))

    def sphere(self, centre, radius: float, mat: int, color, param=(0, 0, 0, 0)) -> None:
        c = np.asarray(centre, dtype=float)
        self.rows.append((SPHERE, c - radius, c + radius, mat, color, param))

    def freeze(self) -> Prims:
        if not self.rows:
            z3 = np.zeros((0, 3))
            return Prims(np.zeros(0, np.int8), z3, z3, np.zeros(0, np.int16), z3, np.zeros((0, 4)))
        k, lo, hi, m, c, p = zip(*self.rows)
        return Prims(np.array(k, np.int8), np.array(lo, float), np.array(hi, float), np.array(m, np.int16),
                     np.array(c, float), np.array(p, float))


@dataclasses.dataclass(frozen=True)
class Vehicles:
    """N vehicles moving along z: centre x, z at t=0, speed v (m/s, signed), size (N, 3) = (width, height,
    length), color (N, 3), facing (+1 looks along +z), lights (bool), follow (gap to the ego, NaN = free)."""

    x: np.ndarray
    z0: np.ndarray
    v: np.ndarray
    size: np.ndarray
    color: np.ndarray
    facing: np.ndarray
    lights: np.ndarray
    follow: np.ndarray


@dataclasses.dataclass(frozen=True)
class Scene:
    """Static primitives, vehicles, street-lamp light positions (K, 3) and colour, front-row buildings
    (B, 5: side, z0, z1, |front x|, height; for analytic sun shadows), and the style."""

    static: Prims
    vehicles: Vehicles
    lamps: np.ndarray
    lamp_color: np.ndarray
    fronts: np.ndarray
    style: Style
    seed: int


def _facade_param(rng: np.random.Generator, style: Style) -> tuple:
    kind = rng.choice(3, p=np.array(style.facade_kinds) / sum(style.facade_kinds))
    floor_h = rng.uniform(2.9, 3.6) if kind < 2 else rng.uniform(3.4, 4.0)
    period = rng.uniform(2.2, 3.6) if kind < 2 else rng.uniform(1.5, 2.2)
    return (float(kind), floor_h, period, rng.uniform(0, 1000))


def _buildings(pl: PrimList, style: Style, rng: np.random.Generator, front: float, zmax: float,
               side: int, back: bool) -> list:
    """One row of building boxes along a street side; returns (side, z0, z1, |front x|, height) rows."""
    z, rows = -40.0 - rng.uniform(0, 10), []
    hmin, hmax = style.bld_height
    while z < zmax:
        length = rng.uniform(*style.bld_len) * (1.4 if back else 1.0)
        if rng.random() < style.gap_prob and not back:
            z += rng.uniform(3.0, 9.0)
            continue
        x0 = front + (rng.uniform(*style.setback) if style.setback[1] > 5 or rng.random() < 0.3 else 0.0)
        x0 = x0 + (rng.uniform(15, 30) if back else 0.0)
        depth = rng.uniform(8.0, 16.0)
        height = rng.uniform(hmin, hmax) * (1.5 if back else 1.0)
        color = np.array(style.facade_colors[rng.integers(len(style.facade_colors))])
        color = color * rng.uniform(0.85, 1.15, 3) ** 0.5
        pl.box((side * x0, -height, z), (side * (x0 + depth), 0.0, z + length), FACADE, color,
               _facade_param(rng, style))
        rows.append((side, z, z + length, x0, height))
        z += length
    return rows


def _trees(pl: PrimList, style: Style, rng: np.random.Generator, x_line: float, zmax: float, side: int,
           spacing: float) -> None:
    z = rng.uniform(-30, -20)
    while z < zmax:
        z += spacing * rng.uniform(0.6, 1.4)
        trunk_h = rng.uniform(2.2, 3.8)
        x = side * (x_line + rng.uniform(-0.3, 0.3))
        r = rng.uniform(1.4, 2.6)
        pl.box((x - 0.15, -trunk_h - r * 0.5, z - 0.15), (x + 0.15, 0.0, z + 0.15), TRUNK, (0.18, 0.12, 0.08))
        green = np.array([0.07, 0.13, 0.04]) * rng.uniform(0.7, 1.4, 3)
        for k in range(rng.integers(2, 4)):
            dx, dz = rng.uniform(-0.7, 0.7, 2) * r
            cy = -trunk_h - r * rng.uniform(0.6, 1.1)
            pl.sphere((x + dx, cy, z + dz), r * rng.uniform(0.7, 1.0), FOLIAGE, green, (rng.uniform(0, 999), 0, 0, 0))


def _lamp(pl: PrimList, x: float, z: float, toward: int, height: float, arm: float) -> np.ndarray:
    """A pole with an arm reaching `arm` m toward `toward` (sign of x); returns the bulb position."""
    grey = (0.3, 0.3, 0.32)
    pl.box((x - 0.1, -height, z - 0.1), (x + 0.1, 0.0, z + 0.1), METAL, grey)
    tip = x + toward * arm
    pl.box((x, -height - 0.1, z - 0.06), (tip, -height + 0.02, z + 0.06), METAL, grey)
    pl.box((tip - 0.35, -height - 0.12, z - 0.18), (tip + 0.35, -height + 0.12, z + 0.18), LAMP, (0.4, 0.4, 0.42))
    return np.array([tip, -height + 0.2, z])


def _lamps(pl: PrimList, style: Style, rng: np.random.Generator, half: float, zmax: float) -> list:
    bulbs, z, k = [], rng.uniform(-30, -10), 0
    while z < zmax:
        if style.lamp_median:
            bulbs += [_lamp(pl, 0.0, z, +1, style.lamp_height, 2.0), _lamp(pl, 0.0, z, -1, style.lamp_height, 2.0)]
        else:
            side = 1 if (k % 2 == 0 or style.lanes > 1) else -1
            for s in ([1, -1] if style.lanes > 1 else [side]):
                bulbs.append(_lamp(pl, s * (half + 0.6), z + (s < 0) * style.lamp_spacing / 2, -s,
                                   style.lamp_height, 1.8))
        z += style.lamp_spacing * rng.uniform(0.9, 1.1)
        k += 1
    return bulbs


def _signs(pl: PrimList, style: Style, rng: np.random.Generator, half: float, zmax: float) -> None:
    z = rng.uniform(0, style.sign_spacing)
    palette = [(0.05, 0.15, 0.45), (0.04, 0.25, 0.08), (0.55, 0.05, 0.04), (0.7, 0.7, 0.68), (0.7, 0.5, 0.05)]
    while z < zmax:
        side = style.drive_side if rng.random() < 0.7 else -style.drive_side
        x = side * (half + 0.5)
        top = rng.uniform(2.2, 3.0)
        pl.box((x - 0.04, -top, z - 0.04), (x + 0.04, 0.0, z + 0.04), METAL, (0.35, 0.35, 0.36))
        w, h = rng.uniform(0.5, 1.0), rng.uniform(0.5, 0.9)
        col = palette[rng.integers(len(palette))]
        pl.box((x - w / 2, -top - h + 0.1, z - 0.05), (x + w / 2, -top + 0.1, z + 0.02), SIGN, col,
               (rng.uniform(0, 999), 0, 0, 0))
        z += style.sign_spacing * rng.uniform(0.5, 1.5)


def _gantries(pl: PrimList, style: Style, rng: np.random.Generator, half: float, zmax: float) -> None:
    z = rng.uniform(40, style.gantry_spacing)
    while z < zmax:
        for x in (-half - 0.5, half + 0.5):
            pl.box((x - 0.2, -7.5, z - 0.2), (x + 0.2, 0.0, z + 0.2), METAL, (0.4, 0.4, 0.41))
        pl.box((-half - 0.5, -7.6, z - 0.25), (half + 0.5, -7.0, z + 0.25), METAL, (0.4, 0.4, 0.41))
        for x0 in rng.uniform(-half + 1, half - 5, 2):
            pl.box((x0, -7.0, z - 0.3), (x0 + rng.uniform(3.5, 5.0), -4.9, z - 0.25), SIGN, (0.04, 0.25, 0.1),
                   (rng.uniform(0, 999), 1, 0, 0))
        z += style.gantry_spacing * rng.uniform(0.8, 1.2)


def _street(pl: PrimList, style: Style, rng: np.random.Generator, zmax: float) -> tuple[list, np.ndarray]:
    """Sidewalks, buildings, trees, lamps, signs, barriers; returns lamp bulb positions and the front-row
    building table (side, z0, z1, |front x|, height)."""
    half = road_half_width(style)
    walk = half + style.sidewalk_w
    fronts = []
    for side in (-1, 1):
        if style.curb_h > 0:
            pl.box((side * half, -style.curb_h, -60.0), (side * walk, 0.0, zmax + 60), SIDEWALK, (0.36, 0.35, 0.33))
        fronts += _buildings(pl, style, rng, walk, zmax + 60, side, back=False)
        if style.back_row:
            _buildings(pl, style, rng, walk + 10, zmax + 60, side, back=True)
        if style.tree_spacing > 0:
            x_line = half + (1.2 if style.curb_h > 0 else rng.uniform(4, 9))
            _trees(pl, style, rng, x_line, zmax, side, style.tree_spacing)
        if style.barrier:
            pl.box((side * half, -0.8, -60.0), (side * (half + 0.12), -0.45, zmax + 60), BARRIER, (0.55, 0.55, 0.56))
    if style.barrier:
        pl.box((-0.3, -0.85, -60.0), (0.3, 0.0, zmax + 60), BARRIER, (0.62, 0.61, 0.58))
    if style.curb_h == 0 and style.tree_spacing > 0:
        for side in (-1, 1):
            for z in np.arange(-30, zmax, 18.0) + rng.uniform(0, 10):
                x = side * (half + rng.uniform(2, 7))
                pl.box((x - 1.5, -rng.uniform(0.8, 1.6), z), (x + 1.5, 0.0, z + rng.uniform(3, 8)), HEDGE,
                       np.array([0.06, 0.12, 0.04]) * rng.uniform(0.7, 1.3, 3), (rng.uniform(0, 999), 0, 0, 0))
    if style.gantry_spacing > 0:
        _gantries(pl, style, rng, half, zmax)
    _signs(pl, style, rng, half, zmax)
    return _lamps(pl, style, rng, half, zmax), np.array(fronts, float).reshape(-1, 5)


def _lane_traffic(style: Style, rng: np.random.Generator, x: float, direction: int, zmax: float) -> list:
    """Vehicles in one lane, spaced so that they never overlap (they share the lane speed)."""
    speed = direction * rng.uniform(5.0, 13.0)
    n_mean = style.movers_per_lane * (zmax + 40) / 100
    rows, z = [], -40 + rng.uniform(0, 30)
    while z < zmax:
        z += rng.exponential((zmax + 40) / max(n_mean, 1e-3)) + 9.0
        rows.append((x, z, speed, direction, True))
    return rows


def _vehicle_rows(style: Style, rng: np.random.Generator, ego_x: float, zmax: float) -> list:
    half = road_half_width(style)
    rows = []
    for direction in (1, -1):
        for x in lane_centres(style, direction):
            if direction == 1 and abs(x - ego_x) < 0.5:
                if rng.random() < 0.35:  # a lead car that keeps its distance to the ego
                    rows.append((x, rng.uniform(14, 30), np.nan, 1, True))
                continue
            rows += _lane_traffic(style, rng, x + rng.normal(0, 0.15), direction, zmax)
    if style.parking_w > 0:
        for side in (-1, 1):
            for z in np.arange(-30.0, zmax, 5.8):
                if rng.random() < style.parked_prob:
                    facing = style.drive_side * side
                    rows.append((side * (half - style.parking_w / 2), z + rng.uniform(0, 0.6), 0.0, facing, False))
    return rows


def _vehicles(style: Style, rng: np.random.Generator, ego_x: float, zmax: float) -> Vehicles:
    rows = _vehicle_rows(style, rng, ego_x, zmax)
    n = len(rows)
    x, z, v, facing, moving = (np.array(c, float) for c in zip(*rows)) if n else [np.zeros(0)] * 5
    kind = rng.random(n)
    big = kind > (0.94 if style.lanes > 1 else 0.97)
    size = np.stack([np.where(big, 2.5, rng.uniform(1.75, 1.95, n)), np.where(big, rng.uniform(2.8, 3.3, n),
                     rng.uniform(1.4, 1.65, n)), np.where(big, rng.uniform(8, 12, n), rng.uniform(4.0, 4.9, n))], 1)
    color = CAR_COLORS[rng.integers(len(CAR_COLORS), size=n)] * rng.uniform(0.85, 1.1, (n, 1))
    bus = np.array([(0.62, 0.6, 0.55), (0.45, 0.08, 0.05), (0.08, 0.2, 0.45), (0.6, 0.45, 0.08)])
    color[big] = bus[rng.integers(len(bus), size=int(big.sum()))] * rng.uniform(0.8, 1.1, (int(big.sum()), 1))
    follow = np.where(np.isnan(v), z, np.nan)
    return Vehicles(x, np.where(np.isnan(v), 0.0, z), np.nan_to_num(v), size, color, facing,
                    moving.astype(bool), follow)


def build_scene(style: Style, seed_seq: np.random.SeedSequence, ego_x: float, zmax: float) -> Scene:
    """Lay out one street for a drive that covers z in [0, zmax - 150]."""
    rng = np.random.default_rng(seed_seq)
    pl = PrimList()
    bulbs, fronts = _street(pl, style, rng, zmax)
    vehicles = _vehicles(style, rng, ego_x, zmax)
    return Scene(pl.freeze(), vehicles, np.array(bulbs).reshape(-1, 3), np.array(style.lamp_color), fronts,
                 style, int(rng.integers(0, 2**31)))


def vehicle_prims(veh: Vehicles, t: float, ego_z: float) -> tuple[Prims, np.ndarray]:
    """Boxes of every vehicle at time t (body, cabin, wheels) and their centres z (N,)."""
    z = np.where(np.isnan(veh.follow), veh.z0 + veh.v * t, ego_z + np.nan_to_num(veh.follow))
    w, h, L = veh.size.T
    n = len(z)
    big = h > 2.2
    body_top = np.where(big, -h + 0.05, -0.95)
    pr = lambda *cols: np.stack(cols, 1)  # noqa: E731
    lo_b, hi_b = pr(veh.x - w / 2, body_top, z - L / 2), pr(veh.x + w / 2, np.full(n, -0.32), z + L / 2)
    cab_len = np.where(big, 0.0, 0.5 * L)
    cab_c = z - veh.facing * 0.12 * L
    lo_c, hi_c = pr(veh.x - w / 2 + 0.1, -h, cab_c - cab_len / 2), pr(veh.x + w / 2 - 0.1, body_top, cab_c + cab_len / 2)
    lo_w, hi_w = pr(veh.x - w / 2 + 0.05, np.full(n, -0.34), z - L / 2 + 0.4), pr(veh.x + w / 2 - 0.05, np.zeros(n), z + L / 2 - 0.4)
    lights = (veh.lights & (veh.v != 0)) | ~np.isnan(veh.follow)
    param = pr(veh.facing, lights.astype(float), big.astype(float), np.arange(n, dtype=float))
    keep = cab_len > 0
    prims = Prims(np.zeros(3 * n - (~keep).sum(), np.int8), np.concatenate([lo_b, lo_c[keep], lo_w]),
                  np.concatenate([hi_b, hi_c[keep], hi_w]),
                  np.concatenate([np.full(n, CAR), np.full(keep.sum(), CABIN), np.full(n, WHEELS)]).astype(np.int16),
                  np.concatenate([veh.color, veh.color[keep], np.full((n, 3), 0.03)]),
                  np.concatenate([param, param[keep], param]))
    return prims, z
