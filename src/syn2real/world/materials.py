"""Surface appearance per material: albedo, emission (with its kind) and mirror reflectivity at hit points.

Patterns are functions of world / object-local coordinates and are box-filtered by the pixel footprint.
Emission kinds: 1 = city lights (street lamps, lit windows; on at night), 2 = vehicle lights (on at night
and in bad weather).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from syn2real.world import layout as L
from syn2real.world.styles import road_half_width
from syn2real.world.textures import NoiseBank, box_cover, f32, hash01, pulse_cover

FINE, BLOTCH = 0, 1
WEATHER_FREQ = 3.0  # texels per metre of the weathering pattern: 0.33 m texels, patches of ~0.3-3 m


@dataclasses.dataclass
class Surface:
    """N visible surface points: P (N, 3) world, n (N, 3) normals, fp (N,) pixel footprint in metres,
    grazing (N,) |cos| between view ray and normal, pid (N,), plus outputs albedo/emission (N, 3),
    kind (N,) emission kind, spec (N,) mirror reflectivity."""

    P: np.ndarray
    n: np.ndarray
    fp: np.ndarray
    grazing: np.ndarray
    pid: np.ndarray
    albedo: np.ndarray
    emission: np.ndarray
    kind: np.ndarray
    spec: np.ndarray


def _face_coords(P: np.ndarray, n: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal coordinate along a box face and height above the box bottom (top faces: x and z)."""
    along_z = np.abs(n[:, 0]) > 0.5
    top = np.abs(n[:, 1]) > 0.5
    a = np.where(along_z, P[:, 2] - lo[:, 2], P[:, 0] - lo[:, 0])
    b = np.where(top, P[:, 2] - lo[:, 2], hi[:, 1] - P[:, 1])
    return a, b


def _mix(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    return a + (b - a) * w[:, None]


def weathered(ctx: "MaterialContext", u: np.ndarray, v: np.ndarray, fp: np.ndarray,
              offset: float | np.ndarray) -> np.ndarray | float:
    """Albedo factor of mid-scale weathering (patches, stains, dirt) at surface coordinates (u, v) in metres.

    Real streets carry parallax cues at 0.3-3 m (asphalt repairs, tyre marks, grime on walls and cars) that a
    64x192 network still resolves; the finer grain of the other patterns averages out at that size.

    Args:
        ctx: the scene's materials; `ctx.weathering` w in [0, 1] sets the contrast (factor 1 - w + 2 w n for
            noise n of mean 0.5, std ~0.17: standard deviation 0.34 w).
        u, v: (N,) coordinates on the surface (metres); fp: (N,) pixel footprint (metres).
        offset: texel offset that decorrelates surfaces sharing coordinates.

    Returns:
        (N,) float32 factors, or exactly 1.0 when w = 0 (the world's bytes are then those without the knob).
    """
    w = ctx.weathering
    if w == 0:
        return 1.0
    n = ctx.noise.sample(FINE, u * WEATHER_FREQ + offset, v * WEATHER_FREQ, fp * WEATHER_FREQ)
    return np.float32(1 - w) + np.float32(2 * w) * n


def shade_ground(s: Surface, i: np.ndarray, ctx: "MaterialContext") -> None:
    x, z, fp = s.P[i, 0], s.P[i, 2], s.fp[i]
    fpz = fp / np.maximum(s.grazing[i], 0.03)
    fpm = np.sqrt(fp * fpz)
    st, nb = ctx.style, ctx.noise
    grain = nb.sample(FINE, x * 40, z * 40, fpm * 40)
    patch = nb.sample(BLOTCH, x * 1.5 + 50, z * 1.5, fpm * 1.5)
    half = road_half_width(st)
    wear = 1.0 - 0.25 * np.exp(-((np.abs(np.abs(x) - ctx.track_x) % st.lane_w - 0.9) ** 2) / 0.15)
    weather = weathered(ctx, x, z, fpm, 0.0)
    asphalt = f32(st.asphalt)[None] * ((0.7 + 0.6 * grain) * (0.8 + 0.4 * patch) * wear * weather)[:, None]
    verge = f32(st.verge)[None] * (0.6 + 0.8 * nb.sample(FINE, x * 12, z * 12, fpm * 12))[:, None]
    paint = np.zeros_like(x)
    for xl, width, period, duty, _ in ctx.lines:
        dash = 1.0 if duty >= 1 else pulse_cover(z + 3.0, period, duty, fpz)
        paint = np.maximum(paint, box_cover(x, xl - width / 2, xl + width / 2, fp) * dash)
    if ctx.zebra is not None:
        z0 = ctx.zebra
        stripes = pulse_cover(x + 20.0, 1.2, 0.5, fp) * box_cover(z, z0, z0 + 4.0, fpz)
        paint = np.maximum(paint, stripes * (np.abs(x) < half - st.parking_w))
    colors = ctx.line_colors(x)
    road = _mix(asphalt, colors * (0.8 + 0.3 * grain)[:, None], paint * (0.75 + 0.25 * patch))
    s.albedo[i] = np.where((np.abs(x) < half)[:, None], road, verge)
    s.spec[i] = np.where(np.abs(x) < half, 1.0, 0.3)  # wetness mask: used only in rain


def shade_sidewalk(s: Surface, i: np.ndarray, ctx: "MaterialContext") -> None:
    x, z, fp, c = s.P[i, 0], s.P[i, 2], s.fp[i], ctx.color[i]
    top = s.n[i, 1] < -0.5
    fpz = fp / np.maximum(s.grazing[i], 0.03)
    joints = 1 - 0.45 * np.maximum(pulse_cover(x, 0.6, 0.06, fp), pulse_cover(z, 0.6, 0.06, fpz))
    grain = ctx.noise.sample(FINE, x * 30 + 7, z * 30, np.sqrt(fp * fpz) * 30)
    stain = ctx.noise.sample(BLOTCH, x * 0.8, z * 0.8 + 13, fpz * 0.8)
    weather = weathered(ctx, x, z, np.sqrt(fp * fpz), 57.0)
    slab = c * ((0.75 + 0.5 * grain) * (0.75 + 0.5 * stain) * joints * weather)[:, None]
    curb = f32([0.5, 0.5, 0.48])[None] * (0.85 + 0.3 * grain)[:, None]
    s.albedo[i] = np.where(top[:, None], slab, curb)
    s.spec[i] = 0.6


def _windows(a, b, fp, period, floor_h, kind, height):
    """Coverage of window glass on a facade at (a along, b up) and integer cell ids (col, row)."""
    glass = kind == 2
    w_duty = np.where(glass, 0.86, 0.42)
    h_duty = np.where(glass, 0.78, 0.5)
    col = np.floor(a / period)
    row = np.floor(b / floor_h)
    horiz = pulse_cover(a - period * (1 - w_duty) / 2, period, w_duty, fp)
    vert = pulse_cover(b - floor_h * np.where(glass, 0.12, 0.32), floor_h, h_duty, fp)
    below_roof = box_cover(b, 0.2, height - 1.2, fp)
    return horiz * vert * below_roof, col, row


def shade_facade(s: Surface, i: np.ndarray, ctx: "MaterialContext") -> None:
    lo, hi, prm, c = ctx.lo[i], ctx.hi[i], ctx.param[i], ctx.color[i]
    a, b = _face_coords(s.P[i], s.n[i], lo, hi)
    fp, kind, floor_h, period, seed = s.fp[i], prm[:, 0], prm[:, 1], prm[:, 2], prm[:, 3]
    height = hi[:, 1] - lo[:, 1]
    nb = ctx.noise
    brick = (0.8 + 0.4 * nb.sample(FINE, a * 14 + seed, b * 45, fp * 45)) * \
        (1 - 0.3 * pulse_cover(b, 0.075, 0.18, fp))
    plaster = (0.85 + 0.3 * nb.sample(BLOTCH, a * 1.2 + seed, b * 1.2, fp * 1.2)) * \
        (1 - 0.25 * pulse_cover(b - 0.1, floor_h, 0.05, fp))
    concrete = 0.85 + 0.3 * nb.sample(FINE, a * 6 + seed, b * 6, fp * 6)
    wall = np.choose(kind.astype(int), [brick, plaster, concrete]) * weathered(ctx, a, b, fp, seed)
    win, col, row = _windows(a, b, fp, period, floor_h, kind, height)
    cell = hash01(col, row, seed)
    glass = f32([0.03, 0.035, 0.045])[None] * (0.6 + 0.8 * cell)[:, None]
    s.albedo[i] = _mix(c * wall[:, None], glass, win)
    s.spec[i] = 0.3 * win
    lit = (cell > 1 - ctx.lit_share) * win
    warm = f32([1.0, 0.72, 0.42])[None] * (0.4 + 0.8 * hash01(col, row, seed + 1))[:, None]
    s.emission[i] = warm * lit[:, None] * 0.3
    s.kind[i] = 1


def shade_plain(s: Surface, i: np.ndarray, ctx: "MaterialContext", freq: float, contrast: float) -> None:
    """Albedo = colour x noise in object coordinates (bark, metal, barriers, hedges, wheels)."""
    P = s.P[i]
    nz = ctx.noise.sample(FINE, (P[:, 0] + P[:, 2]) * freq + ctx.param[i, 0], P[:, 1] * freq, s.fp[i] * freq)
    s.albedo[i] = ctx.color[i] * (1 - contrast + 2 * contrast * nz)[:, None]


def shade_foliage(s: Surface, i: np.ndarray, ctx: "MaterialContext") -> None:
    P, fp = s.P[i], s.fp[i]
    u, v = P[:, 0] * 9 + P[:, 2] * 4 + ctx.param[i, 0], P[:, 1] * 9 - P[:, 2] * 6
    leaves = ctx.noise.sample(FINE, u, v, fp * 9)
    clumps = ctx.noise.sample(BLOTCH, u * 0.2, v * 0.2, fp * 2)
    s.albedo[i] = ctx.color[i] * (0.25 + 1.6 * leaves ** 2 * (0.6 + 0.8 * clumps))[:, None]


def shade_lamp(s: Surface, i: np.ndarray, ctx: "MaterialContext") -> None:
    s.albedo[i] = ctx.color[i]
    under = s.n[i, 1] > 0.5
    s.emission[i] = ctx.lamp_color[None] * 40.0 * under[:, None]
    s.kind[i] = 1


def shade_sign(s: Surface, i: np.ndarray, ctx: "MaterialContext") -> None:
    lo, hi, c = ctx.lo[i], ctx.hi[i], ctx.color[i]
    a, b = _face_coords(s.P[i], s.n[i], lo, hi)
    fp = s.fp[i]
    w, h = hi[:, 0] - lo[:, 0], hi[:, 1] - lo[:, 1]
    inner = box_cover(a, 0.06, w - 0.06, fp) * box_cover(b, 0.06, h - 0.06, fp)
    glyph = (hash01(np.floor(a / 0.15), np.floor(b / 0.2), ctx.param[i, 0]) > 0.6) * \
        box_cover(a, 0.2, w - 0.2, fp) * box_cover(b, 0.2, h - 0.2, fp)
    face = _mix(np.full_like(c, 0.75), c, inner)
    face = _mix(face, np.full_like(c, 0.75), glyph * (fp < 0.15))
    back = s.n[i, 2] > 0.5
    s.albedo[i] = np.where(back[:, None], 0.3, face)
    s.spec[i] = 0.0


def shade_car(s: Surface, i: np.ndarray, ctx: "MaterialContext") -> None:
    lo, hi, prm, c = ctx.lo[i], ctx.hi[i], ctx.param[i], ctx.color[i]
    n, fp = s.n[i], s.fp[i]
    a, b = _face_coords(s.P[i], n, lo, hi)
    w, h = hi[:, 0] - lo[:, 0], hi[:, 1] - lo[:, 1]
    facing, lights_on, big = prm[:, 0], prm[:, 1], prm[:, 2]
    end = np.abs(n[:, 2]) > 0.5
    front = end & (np.sign(n[:, 2]) == facing)
    lamp = (box_cover(a, 0.12, 0.4, fp) + box_cover(a, w - 0.4, w - 0.12, fp)) * \
        box_cover(b, 0.55 * h, 0.82 * h, fp) * end
    bumper = box_cover(b, 0.0, 0.16, fp)
    body = c * ((1 - 0.6 * bumper) * weathered(ctx, a, b, fp, lo[:, 0] * 7 + lo[:, 2] * 3))[:, None]
    band = box_cover(b, 0.45 * h, 0.88 * h, fp) * (big > 0) * (1 - box_cover(a % 2.2, 0, 0.25, fp))
    body = _mix(body, np.full_like(c, 0.03), band)
    lamp_col = np.where(front[:, None], f32([0.8, 0.8, 0.75]), f32([0.45, 0.03, 0.02]))
    s.albedo[i] = _mix(body, lamp_col, lamp)
    glow = np.where(front[:, None], f32([45.0, 43.0, 38.0]), f32([9.0, 0.5, 0.3]))
    s.emission[i] = glow * (lamp * lights_on)[:, None] + (band * big)[:, None] * f32([0.5, 0.45, 0.35])
    s.kind[i] = 2
    s.spec[i] = 0.12 + 0.08 * band


def shade_cabin(s: Surface, i: np.ndarray, ctx: "MaterialContext") -> None:
    lo, hi, c = ctx.lo[i], ctx.hi[i], ctx.color[i]
    a, b = _face_coords(s.P[i], s.n[i], lo, hi)
    roof = s.n[i, 1] < -0.5
    length = hi[:, 2] - lo[:, 2]
    pillar = np.maximum(box_cover(a, 0, 0.12, s.fp[i]), box_cover(a, length / 2 - 0.06, length / 2 + 0.06, s.fp[i]))
    pillar = pillar * (np.abs(s.n[i, 0]) > 0.5)
    glass = np.full_like(c, 0.025)
    s.albedo[i] = np.where(roof[:, None], c, _mix(glass, c, pillar))
    s.spec[i] = np.where(roof, 0.15, 0.45 * (1 - pillar))


@dataclasses.dataclass
class MaterialContext:
    """Per-scene inputs of the material shaders: noise, style, primitive attributes gathered per hit."""

    noise: NoiseBank
    style: object
    lines: list           # lane paint: (x, width, dash period, duty, colour)
    zebra: float | None   # z of a zebra crossing
    track_x: float        # lateral offset of wheel tracks within a lane
    lit_share: float      # share of windows lit at night
    lamp_color: np.ndarray
    weathering: float     # contrast of mid-scale weathering, world.presets.<ds>.weathering (see `weathered`)
    lo: np.ndarray = None
    hi: np.ndarray = None
    color: np.ndarray = None
    param: np.ndarray = None

    def line_colors(self, x: np.ndarray) -> np.ndarray:
        near_centre = min((abs(xl) for xl, *_ in self.lines), default=99.0)
        centre = np.abs(np.abs(x) - near_centre) < 0.4
        return np.where(centre[:, None], f32(self.lines[0][4] if self.lines else (0.7,) * 3),
                        f32(self.style.line_color))


SHADERS = {
    L.GROUND: shade_ground, L.SIDEWALK: shade_sidewalk, L.FACADE: shade_facade,
    L.TRUNK: lambda s, i, c: shade_plain(s, i, c, 25.0, 0.35), L.FOLIAGE: shade_foliage,
    L.METAL: lambda s, i, c: shade_plain(s, i, c, 4.0, 0.1), L.SIGN: shade_sign, L.CAR: shade_car,
    L.CABIN: shade_cabin, L.BARRIER: lambda s, i, c: shade_plain(s, i, c, 10.0, 0.25),
    L.HEDGE: lambda s, i, c: shade_plain(s, i, c, 12.0, 0.45), L.LAMP: shade_lamp,
    L.WHEELS: lambda s, i, c: shade_plain(s, i, c, 10.0, 0.2),
}


def lane_lines(style) -> list:
    """Lane paint of a style: (x, width, dash period, duty, colour); the centre line first."""
    half = road_half_width(style)
    edge = half - style.parking_w - (0.8 if style.barrier else 0.0)
    centre_x = 0.55 if style.barrier else 0.0
    lines = []
    for sgn in ((-1, 1) if style.barrier else (1,)):
        dbl = style.lanes > 1 and not style.barrier
        for off in ((-0.12, 0.12) if dbl else (0.0,)):
            lines.append((sgn * centre_x + off, 0.12, 12.0, 1.0 if (dbl or style.barrier) else 0.45,
                          style.centre_color))
    for sgn in (-1, 1):
        centre = 0.5 if style.barrier else 0.0
        for k in range(1, style.lanes):
            lines.append((sgn * (centre + k * style.lane_w), 0.13, 12.0, 0.33, style.line_color))
        lines.append((sgn * edge, 0.15, 12.0, 1.0, style.line_color))
    return lines


def shade_surface(s: Surface, mat: np.ndarray, prims, ctx: MaterialContext) -> None:
    """Fill `s.albedo`, `s.emission`, `s.kind`, `s.spec` for every point by its material."""
    ids = np.maximum(s.pid, 0)
    ctx.lo, ctx.hi = f32(prims.lo)[ids], f32(prims.hi)[ids]
    ctx.color, ctx.param = f32(prims.color)[ids], prims.param[ids]
    for m in np.unique(mat):
        SHADERS[int(m)](s, np.flatnonzero(mat == m), ctx)
