"""The embedded procedural driving world: layout, camera motion, CPU ray casting, conditions from physics.

Entry points: `plan_scenes` / `render_plan_frame` (one frame), `render_oracle` (one frame under every
condition) and `write_preset` (a whole preset in the `data/raw/<ds>/` layout). Each condition's physics is a
`Physics` built from params.yaml `world.physics` by `physics_table`.
"""

from syn2real.world.conditions import CONDITIONS, Physics, physics_table
from syn2real.world.dataset import COLUMNS, encode_depth, write_preset
from syn2real.world.generator import (ScenePlan, frame_camera, frame_input, lidar_from_depth, plan_scene,
                                      plan_scenes, render_plan_frame)
from syn2real.world.render import render_frame, render_oracle
from syn2real.world.styles import STYLES

__all__ = ["CONDITIONS", "COLUMNS", "STYLES", "Physics", "ScenePlan", "encode_depth", "frame_camera",
           "frame_input", "lidar_from_depth", "physics_table", "plan_scene", "plan_scenes", "render_frame",
           "render_oracle", "render_plan_frame", "write_preset"]
