"""Pinhole camera and the ego trajectory.

World frame: x right, y *down*, z forward along the street; the road is the plane y = 0, so a point at height h
above the road has y = -h. Camera axes are the same as the contract's (x right, y down, z forward).
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class Camera:
    """A posed pinhole camera.

    Attributes:
        K: (3, 3) intrinsics at the rendered resolution.
        R: (3, 3) camera-to-world rotation.
        o: (3,) camera centre in the world.
        height, width: image size in pixels.
    """

    K: np.ndarray
    R: np.ndarray
    o: np.ndarray
    height: int
    width: int

    @property
    def T_wc(self) -> np.ndarray:
        """(4, 4) camera-to-world transform."""
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = self.R, self.o
        return T

    def rays(self) -> np.ndarray:
        """(H, W, 3) world ray directions whose camera-frame z component is 1 (so ray t = z-depth)."""
        fx, fy, cx, cy = self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2]
        u = (np.arange(self.width) + 0.5 - cx) / fx
        v = (np.arange(self.height) + 0.5 - cy) / fy
        d = np.stack(np.broadcast_arrays(u[None, :], v[:, None], np.ones((1, 1))), axis=-1)
        return (d @ self.R.T).astype(np.float32)

    def to_camera(self, X: np.ndarray) -> np.ndarray:
        """World points (..., 3) to camera coordinates (..., 3)."""
        return (X - self.o) @ self.R


def intrinsics(height: int, width: int, hfov_deg: float) -> np.ndarray:
    """(3, 3) square-pixel intrinsics with the principal point at the image centre."""
    fx = 0.5 * width / np.tan(np.radians(hfov_deg) / 2)
    return np.array([[fx, 0, width / 2], [0, fx, height / 2], [0, 0, 1.0]])


def rotation(yaw: float, pitch: float, roll: float = 0.0) -> np.ndarray:
    """Camera-to-world rotation: yaw about world y (positive turns right), then pitch (positive looks down)."""
    cy, sy, cp, sp, cr, sr = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rx = np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]])
    Rz = np.array([[cr, -sr, 0], [sr, cr, 0], [0, 0, 1]])
    return Ry @ Rx @ Rz


def speed_profile(n: int, fps: float, cruise: float, stop: bool, rng: np.random.Generator) -> np.ndarray:
    """(n,) ego speed per frame in m/s: cruising, or (if `stop`) standing for a while and pulling away /
    braking to a standstill, with exactly zero speed on the static frames."""
    t = np.arange(n) / fps
    v = np.full(n, cruise)
    if stop:
        accel = rng.uniform(1.8, 3.0)
        hold = rng.uniform(0.25, 0.5) * t[-1]
        if rng.random() < 0.5:  # waiting at a light, then pulling away
            v = np.clip((t - hold) * accel, 0.0, cruise)
        else:  # braking to a halt
            v = np.clip((t[-1] - hold - t) * accel, 0.0, cruise)
    jitter = 1.0 + 0.03 * np.sin(2 * np.pi * t / rng.uniform(2.0, 5.0) + rng.uniform(0, 6.3))
    return v * jitter


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """Ego poses per frame: positions (n, 3), yaw and pitch (n,), speed (n,), distance travelled (n,)."""

    positions: np.ndarray
    yaw: np.ndarray
    pitch: np.ndarray
    speed: np.ndarray
    s: np.ndarray


def ego_trajectory(n: int, fps: float, cruise: float, stop: bool, lane_x: float, cam_height: float,
                   base_pitch: float, rng: np.random.Generator) -> Trajectory:
    """Drive along +z at `cruise` m/s with a gentle lateral weave (yaw follows the path) and road pitch bumps.

    Lateral offset and bumps are functions of the distance travelled, so stopped frames have identical poses.
    """
    v = speed_profile(n, fps, cruise, stop, rng)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) / fps)])
    amp, lam, phase = rng.uniform(0.05, 0.4), rng.uniform(40, 120), rng.uniform(0, 2 * np.pi)
    x = lane_x + amp * np.sin(2 * np.pi * s / lam + phase)
    slope = amp * 2 * np.pi / lam * np.cos(2 * np.pi * s / lam + phase)
    yaw = np.arctan(slope) + rng.normal(0, np.radians(0.8))
    bump = np.radians(0.25) * np.sin(2 * np.pi * s / rng.uniform(6, 14) + rng.uniform(0, 6.3))
    pitch = np.full(n, base_pitch) + bump
    pos = np.stack([x, np.full(n, -cam_height), s], axis=1)
    return Trajectory(pos, yaw, pitch, v, s)
