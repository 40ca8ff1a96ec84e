"""Presets -> scenes -> frames: seeding, condition assignment, trajectories, LiDAR-like sampling.

Seeds are derived from (world seed, preset name, scene, frame, condition) with `SeedSequence`, so any frame
can be rendered on its own, in any order, and comes out byte-identical.
"""

from __future__ import annotations

import dataclasses
import zlib
from typing import Iterator, Mapping

import numpy as np

from syn2real.world import layout as L
from syn2real.world.camera import Camera, Trajectory, ego_trajectory, intrinsics, rotation
from syn2real.world.conditions import CONDITIONS, Light, Physics, scene_light
from syn2real.world.materials import MaterialContext, lane_lines
from syn2real.world.render import FrameInput, render_frame
from syn2real.world.styles import STYLES, lane_centres
from syn2real.world.textures import NoiseBank


def _tag(text: str) -> int:
    return zlib.crc32(text.encode())


def seed_of(world_seed: int, preset: str, *keys: int | str) -> np.random.SeedSequence:
    """Deterministic seed for a (preset, keys...) tuple; strings are hashed with CRC-32 (stable across runs)."""
    ints = [k if isinstance(k, int) else _tag(k) for k in keys]
    return np.random.SeedSequence([world_seed, _tag(preset), *ints])


def assign_conditions(shares: Mapping[str, float], scenes: int, rng: np.random.Generator) -> list[str]:
    """One condition per scene with counts as close as possible to `shares` (largest remainder), shuffled."""
    names = [c for c in CONDITIONS if shares.get(c, 0) > 0]
    w = np.array([shares[c] for c in names], dtype=float)
    exact = w / w.sum() * scenes
    counts = np.floor(exact).astype(int)
    for k in np.argsort(-(exact - counts), kind="stable")[: scenes - counts.sum()]:
        counts[k] += 1
    labels = [c for c, k in zip(names, counts) for _ in range(k)]
    return [labels[i] for i in rng.permutation(scenes)]


@dataclasses.dataclass(frozen=True)
class ScenePlan:
    """One driving sequence: name, condition, scene geometry, lighting, materials, trajectory, intrinsics, and
    the physics of every condition it can be rendered under (its own, and the others for the oracle)."""

    name: str
    condition: str
    scene: L.Scene
    light: Light
    materials: MaterialContext
    traj: Trajectory
    K: np.ndarray
    height: int
    width: int
    fps: float
    physics: Mapping[str, Physics]


def plan_scenes(preset_name: str, preset, world_seed: int, fps: float, noise: NoiseBank,
                physics: Mapping[str, Physics]) -> list[ScenePlan]:
    """Every scene of a preset (geometry and trajectory only; nothing is rendered)."""
    conds = assign_conditions(preset.conditions, preset.scenes,
                              np.random.default_rng(seed_of(world_seed, preset_name, "conditions")))
    return [plan_scene(preset_name, preset, world_seed, fps, noise, i, c, physics) for i, c in enumerate(conds)]


def plan_scene(preset_name: str, preset, world_seed: int, fps: float, noise: NoiseBank, index: int,
               condition: str, physics: Mapping[str, Physics]) -> ScenePlan:
    """One scene; `physics` ({condition: Physics}, see `conditions.physics_table`) only rides along for
    rendering: the geometry, trajectory and scene lighting drawn here do not depend on it."""
    style = STYLES[preset.style]
    rng = np.random.default_rng(seed_of(world_seed, preset_name, "scene", index))
    lanes = lane_centres(style, +1)
    lane_x = float(lanes[rng.integers(len(lanes))])
    stop = rng.random() < preset.stop_prob
    traj = ego_trajectory(preset.frames_per_scene, fps, preset.speed_mps * rng.uniform(0.8, 1.2), stop, lane_x,
                          preset.camera_height, np.radians(style.pitch_deg), rng)
    zmax = float(traj.s[-1]) + 160.0
    scene = L.build_scene(style, seed_of(world_seed, preset_name, "layout", index), lane_x, zmax)
    light = scene_light(rng)
    zebra = float(rng.uniform(25, 90)) if rng.random() < 0.4 and style.curb_h > 0 else None
    mats = MaterialContext(noise, style, lane_lines(style), zebra, rng.uniform(0.6, 1.1), light.lit_share,
                           scene.lamp_color, preset.weathering)
    K = intrinsics(preset.height, preset.width, preset.hfov_deg)
    return ScenePlan(f"{preset_name}-{index:04d}", condition, scene, light, mats, traj, K, preset.height,
                     preset.width, fps, physics)


def frame_camera(plan: ScenePlan, i: int) -> Camera:
    tr = plan.traj
    return Camera(plan.K, rotation(float(tr.yaw[i]), float(tr.pitch[i])), tr.positions[i].copy(),
                  plan.height, plan.width)


def frame_input(plan: ScenePlan, i: int) -> FrameInput:
    return FrameInput(plan.scene, plan.light, plan.materials, i / plan.fps, float(plan.traj.s[i]))


def lidar_from_depth(depth: np.ndarray, K: np.ndarray, beams: int, rng: np.random.Generator,
                     dropout: float = 0.12, max_range: float = 80.0) -> np.ndarray:
    """Sparse LiDAR-like depth: `beams` scan lines of constant elevation (curved in the image, as real ones),
    one return every ~0.3 deg of azimuth, random dropouts, nothing beyond `max_range`.

    Args:
        depth: (H, W) dense z-depth (0 = invalid).
        K: (3, 3) intrinsics.
        beams: number of scan lines spread over the vertical field of view below the horizon + 3 deg.

    Returns:
        (H, W) float32 sparse depth (0 where no return).
    """
    H, W = depth.shape
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    top = max(-np.arctan((cy - 0.5) / fy), np.radians(-3.0))
    bottom = np.arctan((H - 0.5 - cy) / fy)
    elev = np.linspace(top, bottom, beams)  # positive = below the horizon
    half_fov = np.arctan(cx / fx)
    az = np.arange(-half_fov, half_fov, np.radians(0.3))
    A, E = np.meshgrid(az, elev)
    u = np.floor(cx + fx * np.tan(A)).astype(int)
    v = np.floor(cy + fy * np.tan(E) / np.cos(A)).astype(int)
    ok = (u >= 0) & (u < W) & (v >= 0) & (v < H) & (rng.random(A.shape) > dropout)
    out = np.zeros_like(depth, dtype=np.float32)
    d = depth[v[ok], u[ok]]
    keep = (d > 0) & (d < max_range)
    out[v[ok][keep], u[ok][keep]] = d[keep]
    return out


@dataclasses.dataclass(frozen=True)
class Frame:
    scene: str
    frame: int
    condition: str
    time_s: float
    rgb: np.ndarray
    depth: np.ndarray
    lidar: np.ndarray
    K: np.ndarray
    T_wc: np.ndarray


def render_plan_frame(plan: ScenePlan, i: int, condition: str, world_seed: int, preset_name: str,
                      beams: int) -> Frame:
    cam = frame_camera(plan, i)
    rng = np.random.default_rng(seed_of(world_seed, preset_name, plan.name, i, condition))
    rgb, depth = render_frame(cam, frame_input(plan, i), plan.physics[condition], rng)
    lidar = lidar_from_depth(depth, plan.K, beams, np.random.default_rng(seed_of(world_seed, preset_name,
                                                                                 plan.name, i, "lidar")))
    return Frame(plan.name, i, condition, i / plan.fps, rgb, depth, lidar, plan.K, cam.T_wc)


def iter_frames(plans: list[ScenePlan], world_seed: int, preset_name: str, beams: int) -> Iterator[Frame]:
    for plan in plans:
        for i in range(len(plan.traj.s)):
            yield render_plan_frame(plan, i, plan.condition, world_seed, preset_name, beams)


ORACLE_FRAMES_PER_SCENE = 12


def plan_oracle_scenes(preset_name: str, preset, world_seed: int, fps: float, noise: NoiseBank,
                       count: int, physics: Mapping[str, Physics]) -> list[ScenePlan]:
    """Scenes rendered only for the paired oracle, `ORACLE_FRAMES_PER_SCENE` oracle frames each.

    Their indices follow the preset's own scenes, so they share its style and camera but belong to no split:
    no model trains on them (not even on their Φ_aug versions, which the SA model would otherwise have seen
    for a train scene) and no table scores them. The preset's own scenes are unchanged by their number.
    """
    scenes = -(-count // ORACLE_FRAMES_PER_SCENE) if count > 0 else 0
    return [plan_scene(preset_name, preset, world_seed, fps, noise, preset.scenes + k, "day", physics)
            for k in range(scenes)]


def oracle_picks(plans: list[ScenePlan], count: int) -> list[tuple[int, int]]:
    """(scene index, frame) pairs for the paired oracle: `count` frames spread evenly over the scenes and,
    within a scene, evenly over its trajectory."""
    if not plans or count <= 0:
        return []
    per_scene = -(-count // len(plans))
    picks = []
    for k in range(count):
        s, j = k % len(plans), k // len(plans)
        n = len(plans[s].traj.s)
        picks.append((s, int((j + 0.5) * n / per_scene) % n))
    return list(dict.fromkeys(picks))
