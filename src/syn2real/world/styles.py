"""Town styles: layout, palette and camera mounting that make the three presets look like different datasets.

`boulevard` ~ nuScenes (Boston/Singapore: wide multi-lane streets, tall mixed facades, street trees, LED lamps,
right-hand traffic), `terrace` ~ Oxford RobotCar (narrow streets of brick terraces, parked cars both sides,
sodium lamps, left-hand traffic), `highway` ~ DrivingStereo (wide ring road, median barrier, tall poles,
overhead gantries, buildings far back).
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class Style:
    """Layout and palette of one town style (lengths in metres, colours linear RGB)."""

    lane_w: float               # lane width
    lanes: int                  # lanes per direction
    drive_side: int             # +1 right-hand traffic, -1 left-hand
    parking_w: float            # parking strip next to each curb (0 = none)
    sidewalk_w: float           # sidewalk (or verge) width beyond the curb
    curb_h: float               # sidewalk height above the road (0 = verge at road level)
    setback: tuple[float, float]     # building front distance beyond the sidewalk (min, max)
    bld_height: tuple[float, float]  # building heights
    bld_len: tuple[float, float]     # building lengths along the street
    gap_prob: float             # probability of an alley between buildings
    back_row: bool              # a second, taller row behind the first
    facade_kinds: tuple[float, float, float]  # shares of brick, plaster, glass-office facades
    facade_colors: tuple[tuple[float, float, float], ...]
    tree_spacing: float         # mean distance between street trees (0 = none)
    lamp_spacing: float         # distance between street lamps
    lamp_height: float
    lamp_color: tuple[float, float, float]
    lamp_median: bool           # lamps stand on the median (highway) rather than at the curbs
    parked_prob: float          # probability that a parking slot holds a car
    movers_per_lane: float      # moving vehicles per lane per 100 m
    barrier: bool               # concrete median barrier and side guard rails
    gantry_spacing: float       # overhead sign gantries (0 = none)
    sign_spacing: float         # roadside signs
    line_color: tuple[float, float, float]     # lane-divider paint
    centre_color: tuple[float, float, float]   # centre-line paint
    asphalt: tuple[float, float, float]
    verge: tuple[float, float, float]          # ground beyond the street (grass, gravel)
    pitch_deg: float            # camera pitch (positive looks down)


STYLES: dict[str, Style] = {
    "boulevard": Style(
        lane_w=3.4, lanes=2, drive_side=1, parking_w=2.2, sidewalk_w=4.0, curb_h=0.15,
        setback=(0.0, 2.0), bld_height=(10.0, 38.0), bld_len=(12.0, 30.0), gap_prob=0.25, back_row=True,
        facade_kinds=(0.3, 0.35, 0.35),
        facade_colors=((0.42, 0.36, 0.30), (0.55, 0.52, 0.47), (0.30, 0.33, 0.38), (0.62, 0.58, 0.50),
                       (0.38, 0.22, 0.16), (0.50, 0.47, 0.42)),
        tree_spacing=11.0, lamp_spacing=28.0, lamp_height=8.0, lamp_color=(1.0, 0.93, 0.8), lamp_median=False,
        parked_prob=0.35, movers_per_lane=2.2, barrier=False, gantry_spacing=0.0, sign_spacing=45.0,
        line_color=(0.75, 0.75, 0.72), centre_color=(0.75, 0.58, 0.12), asphalt=(0.16, 0.16, 0.165),
        verge=(0.22, 0.21, 0.2), pitch_deg=1.0),
    "terrace": Style(
        lane_w=3.0, lanes=1, drive_side=-1, parking_w=2.1, sidewalk_w=2.2, curb_h=0.13,
        setback=(0.0, 3.0), bld_height=(7.0, 12.0), bld_len=(6.0, 14.0), gap_prob=0.08, back_row=False,
        facade_kinds=(0.7, 0.3, 0.0),
        facade_colors=((0.40, 0.18, 0.11), (0.46, 0.24, 0.14), (0.58, 0.50, 0.38), (0.33, 0.16, 0.10),
                       (0.64, 0.60, 0.52), (0.50, 0.33, 0.22)),
        tree_spacing=30.0, lamp_spacing=24.0, lamp_height=6.0, lamp_color=(1.0, 0.62, 0.26), lamp_median=False,
        parked_prob=0.75, movers_per_lane=1.2, barrier=False, gantry_spacing=0.0, sign_spacing=60.0,
        line_color=(0.72, 0.72, 0.70), centre_color=(0.72, 0.72, 0.70), asphalt=(0.13, 0.125, 0.12),
        verge=(0.2, 0.19, 0.18), pitch_deg=2.0),
    "highway": Style(
        lane_w=3.6, lanes=3, drive_side=1, parking_w=0.0, sidewalk_w=12.0, curb_h=0.0,
        setback=(20.0, 45.0), bld_height=(15.0, 60.0), bld_len=(20.0, 45.0), gap_prob=0.45, back_row=True,
        facade_kinds=(0.1, 0.5, 0.4),
        facade_colors=((0.60, 0.60, 0.58), (0.52, 0.55, 0.58), (0.66, 0.62, 0.55), (0.40, 0.44, 0.48),
                       (0.70, 0.70, 0.68)),
        tree_spacing=9.0, lamp_spacing=36.0, lamp_height=11.0, lamp_color=(1.0, 0.78, 0.48), lamp_median=True,
        parked_prob=0.0, movers_per_lane=1.6, barrier=True, gantry_spacing=140.0, sign_spacing=80.0,
        line_color=(0.78, 0.78, 0.76), centre_color=(0.78, 0.62, 0.15), asphalt=(0.19, 0.19, 0.19),
        verge=(0.12, 0.17, 0.07), pitch_deg=0.5),
}

CAR_COLORS = np.array([(0.6, 0.6, 0.6), (0.38, 0.39, 0.41), (0.04, 0.04, 0.045), (0.2, 0.2, 0.22),
                       (0.5, 0.05, 0.04), (0.06, 0.12, 0.35), (0.08, 0.2, 0.12), (0.6, 0.55, 0.42)])


def road_half_width(style: Style) -> float:
    """Distance from the street centre to the curb."""
    median = 1.0 if style.barrier else 0.0
    return style.lanes * style.lane_w + style.parking_w + median / 2 + (0.8 if style.barrier else 0.0)


def lane_centres(style: Style, direction: int) -> np.ndarray:
    """x of the lane centres for traffic in `direction` (+1 along +z, the ego's; -1 oncoming)."""
    median = 0.5 if style.barrier else 0.0
    side = style.drive_side * direction
    return side * (median + style.lane_w * (np.arange(style.lanes) + 0.5))
