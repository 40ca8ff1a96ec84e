"""Per-condition physics knobs (`world.physics`, issue 16): byte-identical to the constants they replaced,
partial per-preset overrides, errors that name the key, and knobs that act only on their own condition."""

from __future__ import annotations

import dataclasses
import hashlib
import types
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from syn2real.config import ParamsError, PhysicsParams, load_params, merge_physics, parse_dataclass
from syn2real.world.conditions import CONDITIONS, physics_table
from syn2real.world.dataset import write_preset
from syn2real.world.generator import plan_scene, render_plan_frame
from syn2real.world.textures import NoiseBank

ROOT = Path(__file__).resolve().parents[1]

# The constants of world/conditions.py and world/render.py before they became params (PHYSICS, glare
# strengths, streak and droplet literals, wet albedo 0.5 / 0.8, puddles 0.35, noise 0.0005 / 0.0008, headlight
# cone 0.32 / 0.005, lamp 12 lumens, visibility 40-110 m), written as `world.physics`.
ORIGINAL = yaml.safe_load("""
day: {sun: 1.25, ambient: [0.30, 0.36, 0.46], exposure: 1.0, gain: 1.0, shot_noise: 0.0005, read_noise: 0.0008,
      glare: 0.4}
night: {ambient: [0.002, 0.0025, 0.004], exposure: 1.0, gain: 6.0, shot_noise: 0.0005, read_noise: 0.0008,
        glare: 1.0, city_lights: 1.0, lamp_lumens: 12.0, vehicle_lights: 1.0, headlights: 110.0,
        headlight_width: 0.32, headlight_cutoff: 0.005}
rain: {sun: 0.0, ambient: [0.36, 0.38, 0.41], exposure: 1.15, gain: 1.6, shot_noise: 0.0005, read_noise: 0.0008, glare: 0.4,
       vehicle_lights: 0.5, haze: 0.12, visibility: [40.0, 110.0], airlight: 1.5, wet_road_albedo: 0.5,
       wet_albedo: 0.8, reflectance: 1.0, puddles: 0.35, streak_density: 1.0, streak_length: [8.0, 28.0],
       streak_opacity: [0.15, 0.6], streak_brightness: 2.2, droplets: [3, 8], droplet_size: [0.02, 0.07]}
fog: {ambient: [0.50, 0.51, 0.53], exposure: 1.0, gain: 1.3, shot_noise: 0.0005, read_noise: 0.0008, glare: 0.8,
      vehicle_lights: 0.5, haze: 1.0, visibility: [40.0, 110.0], airlight: 1.5, veil: 0.4}
""")

# sha256 (first 16 hex digits) of rgb + depth bytes of frame 1 of scene 1 (seed 3, 32 x 96), computed with the
# renderer *before* its constants became params (linux x86_64, numpy 1.26, opencv 4.10). Another numpy /
# OpenCV build may round differently; the files are only byte-identical on the same software stack.
BEFORE = {
    "boulevard/day": "3c275b248fedd145", "boulevard/night": "e32492b278c12150",
    "boulevard/rain": "23231bd3a921c24d", "boulevard/fog": "d91c92b350f367e6",
    "terrace/day": "cda0d560409c96be", "terrace/night": "0c2cacb0d568220a",
    "terrace/rain": "8523b4a640794abf", "terrace/fog": "ea5f27be8659450e",
    "highway/day": "2cc9ec93b4ceac51", "highway/night": "c1fd66dd3551cc0b",
    "highway/rain": "42dbf46ad9dd68a0", "highway/fog": "f1716a6cd83e22c8",
}


def tiny_preset(style="boulevard", h=32, w=96, physics=None):
    return types.SimpleNamespace(style=style, scenes=2, frames_per_scene=4, height=h, width=w, hfov_deg=70.0,
                                 camera_height=1.5, speed_mps=8.0, stop_prob=0.0, lidar_beams=8,
                                 weathering=0.0, conditions={"day": 0.5, "night": 0.5}, physics=physics or {})


@pytest.fixture(scope="module")
def original() -> PhysicsParams:
    return parse_dataclass(PhysicsParams, ORIGINAL, "world.physics")


@pytest.fixture(scope="module")
def noise():
    return NoiseBank(3)


def frame(noise, knobs, cond, style="boulevard", h=32, w=96):
    plan = plan_scene("nuscenes", tiny_preset(style, h, w), 3, 12.0, noise, 1, cond, physics_table(knobs))
    return render_plan_frame(plan, 1, cond, 3, "nuscenes", 8)


def digest(f) -> str:
    return hashlib.sha256(f.rgb.tobytes() + f.depth.tobytes()).hexdigest()[:16]


def test_original_constants_render_byte_identical_frames(noise, original):
    got = {f"{style}/{cond}": digest(frame(noise, original, cond, style))
           for style in ("boulevard", "terrace", "highway") for cond in CONDITIONS}
    assert got == BEFORE


def test_params_yaml_ships_the_original_constants(original):
    """Today the defaults are the constants the world was built with (so `generate` reproduces its files).
    Recalibrating the world is a deliberate change of every image: update ORIGINAL's role here then."""
    assert load_params(ROOT / "params.yaml")["world"].physics == original


def with_override(world, preset: str, override: dict):
    presets = dict(world.presets)
    presets[preset] = dataclasses.replace(presets[preset], physics=override)
    return dataclasses.replace(world, presets=presets)  # __post_init__ validates the override


def test_preset_override_is_partial_and_merged():
    world = with_override(load_params(ROOT / "params.yaml")["world"], "robotcar", {"night": {"gain": 8}})
    dark, base = world.physics_for("robotcar"), world.physics
    assert dark.night.gain == 8.0 and isinstance(dark.night.gain, float)
    assert dataclasses.replace(dark.night, gain=base.night.gain) == base.night
    assert (dark.day, dark.rain, dark.fog) == (base.day, base.rain, base.fog)
    assert world.physics_for("drivingstereo") == base  # no override of its own


@pytest.mark.parametrize("override, needle", [
    ({"night": {"gian": 8.0}}, r"'world\.presets\.robotcar\.physics\.night\.gian' \(did you mean "
                               r"'world\.presets\.robotcar\.physics\.night\.gain'\?\)"),
    ({"dusk": {"gain": 2.0}}, r"'world\.presets\.robotcar\.physics' names unknown condition\(s\) \['dusk'\]"),
    ({"night": {"gain": -1.0}}, r"'world\.presets\.robotcar\.physics\.night\.gain' = -1\.0 is out of range"),
    ({"rain": {"visibility": [110.0, 40.0]}}, r"'world\.presets\.robotcar\.physics\.rain\.visibility'"),
    ({"day": {"ambient": [0.3, 0.3]}}, r"'world\.presets\.robotcar\.physics\.day\.ambient'"),
    ({"day": {"headlights": 3.0}}, r"unknown params key 'world\.presets\.robotcar\.physics\.day\.headlights'"),
    ({"night": 8.0}, r"'world\.presets\.robotcar\.physics\.night' must be a mapping"),
])
def test_bad_override_names_its_key(override, needle):
    world = load_params(ROOT / "params.yaml")["world"]
    with pytest.raises(ParamsError, match=needle):
        with_override(world, "robotcar", override)


def test_bad_base_physics_names_its_key(tmp_path):
    raw = yaml.safe_load((ROOT / "params.yaml").read_text())
    raw["world"]["physics"]["rain"]["streak_opacity"] = [0.2, 1.5]
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(raw))
    with pytest.raises(ParamsError, match=r"'world\.physics\.rain\.streak_opacity\[1\]' = 1\.5 is out of range"):
        load_params(tmp_path / "p.yaml")


def test_knobs_act_only_on_their_condition(noise, original):
    tuned = merge_physics(original, {"night": {"gain": 12.0}, "fog": {"visibility": [400.0, 500.0]}}, "t")
    for cond in ("day", "rain"):
        assert digest(frame(noise, tuned, cond)) == BEFORE[f"boulevard/{cond}"]
    night, night0 = frame(noise, tuned, "night").rgb, frame(noise, original, "night").rgb
    assert not np.array_equal(night, night0)
    fog, fog0 = frame(noise, tuned, "fog", h=64, w=192), frame(noise, original, "fog", h=64, w=192)
    far = fog.depth > 25
    luma = np.array([0.299, 0.587, 0.114])
    # thinner fog: more contrast left far away
    assert (fog.rgb[far] @ luma).std() > 1.3 * (fog0.rgb[far] @ luma).std()


def test_headlights_light_the_near_road(noise, original):
    off = merge_physics(original, {"night": {"headlights": 0.0}}, "t")
    lit, dark = frame(noise, original, "night", h=64, w=192), frame(noise, off, "night", h=64, w=192)
    near = (lit.depth > 0) & (lit.depth < 8)
    near[: lit.depth.shape[0] // 2] = False  # the road below the horizon
    assert near.sum() > 50
    assert lit.rgb[near].mean() > 2.0 * dark.rgb[near].mean() + 1


def test_dry_lens_and_no_streaks_leave_a_cleaner_rain_image(noise, original):
    dry = merge_physics(original, {"rain": {"streak_density": 0.0, "droplets": [0, 0], "reflectance": 0.0}}, "t")
    wet, clean = frame(noise, original, "rain", h=64, w=192), frame(noise, dry, "rain", h=64, w=192)
    assert np.array_equal(wet.depth, clean.depth) and not np.array_equal(wet.rgb, clean.rgb)


def test_generate_applies_the_preset_override(tmp_path, original):
    """write_preset merges `world.presets.<ds>.physics` over `world.physics`: night changes, day does not."""
    outs = {}
    for label, override in (("base", {}), ("dark", {"night": {"gain": 20.0, "exposure": 0.5}})):
        world = types.SimpleNamespace(seed=3, fps=12.0, oracle_frames=0, physics=original,
                                      presets={"nuscenes": tiny_preset(physics=override)})
        out = tmp_path / label
        out.mkdir()
        write_preset(out, "nuscenes", world.presets["nuscenes"], world, progress=False)
        outs[label] = out
    rows = [r.split(",") for r in (outs["base"] / "frames.csv").read_text().splitlines()[1:]]
    seen = set()
    for r in rows:
        cond, image = r[2], r[4]
        a, b = (cv2.imread(str(outs[k] / image)) for k in ("base", "dark"))
        same = np.array_equal(a, b)
        assert same == (cond != "night"), (cond, image)
        if cond == "night":
            assert b.mean() < a.mean()
        seen.add(cond)
    assert seen == {"day", "night"}
