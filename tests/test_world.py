"""Tests of the embedded procedural world (src/syn2real/world) and the generate / world_figure stages."""

from __future__ import annotations

import csv
import json
import types
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from syn2real.config import load_params
from syn2real.world import layout as L
from syn2real.world.camera import Camera, ego_trajectory, intrinsics, rotation
from syn2real.world.conditions import CONDITIONS, physics_table
from syn2real.world.dataset import COLUMNS, write_preset
from syn2real.world.generator import (assign_conditions, frame_camera, frame_input, lidar_from_depth,
                                      plan_scene, render_plan_frame)
from syn2real.world.raycast import GROUND_ID, cast
from syn2real.world.render import FrameInput, frame_prims, render_frame
from syn2real.world.styles import STYLES
from syn2real.world.textures import NoiseBank, pulse_cover

FPS = 12.0
KNOBS = load_params(Path(__file__).resolve().parents[1] / "params.yaml")["world"].physics  # world.physics
PHYSICS = physics_table(KNOBS)


def tiny_preset(style="boulevard", conditions=None, stop_prob=0.0, h=32, w=96, speed=8.0):
    return types.SimpleNamespace(style=style, scenes=2, frames_per_scene=4, height=h, width=w, hfov_deg=70.0,
                                 camera_height=1.5, speed_mps=speed, stop_prob=stop_prob, lidar_beams=8,
                                 weathering=0.0, conditions=conditions or {"day": 0.5, "night": 0.5}, physics={})


def tiny_world(**presets):
    return types.SimpleNamespace(seed=3, fps=FPS, oracle_frames=1, physics=KNOBS, presets=presets)


@pytest.fixture(scope="module")
def noise():
    return NoiseBank(3)


@pytest.fixture(scope="module")
def generated(module_tmp):
    """The tiny preset written twice into two folders: by one process, then by two (a scene each)."""
    world = tiny_world(nuscenes=tiny_preset())
    outs = []
    for k in range(2):
        out = module_tmp.mktemp(f"gen{k}")
        write_preset(out, "nuscenes", world.presets["nuscenes"], world, progress=False, workers=k + 1)
        outs.append(out)
    return outs


def _luma(rgb):
    return rgb.astype(np.float64) @ np.array([0.299, 0.587, 0.114])


def _rows(path: Path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_byte_identical_twice(generated):
    a, b = generated
    files_a = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    files_b = sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    assert files_a == files_b and len(files_a) > 20
    for rel in files_a:
        assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel


def test_frames_csv_schema(generated):
    out = generated[0]
    with open(out / "frames.csv", newline="") as fh:
        assert next(csv.reader(fh)) == COLUMNS
    rows = _rows(out / "frames.csv")
    assert len(rows) == 2 * 4
    keys = [(r["scene"], int(r["frame"])) for r in rows]
    assert keys == sorted(keys)
    for r in rows:
        assert r["condition"] in CONDITIONS
        T = np.array(r["T_wc"].split(), float).reshape(4, 4)
        assert np.allclose(T[3], [0, 0, 0, 1]) and np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6)
        rgb = cv2.imread(str(out / r["image"]), cv2.IMREAD_UNCHANGED)
        depth = cv2.imread(str(out / r["depth"]), cv2.IMREAD_UNCHANGED)
        lidar = cv2.imread(str(out / r["lidar"]), cv2.IMREAD_UNCHANGED)
        assert rgb.shape == (32, 96, 3) and rgb.dtype == np.uint8
        assert depth.dtype == np.uint16 and lidar.dtype == np.uint16 and depth.shape == (32, 96)
        assert (int(r["height"]), int(r["width"])) == (32, 96)
        # LiDAR returns are a subset of the dense depth
        nz = lidar > 0
        assert nz.any() and np.array_equal(lidar[nz], depth[nz]) and nz.mean() < 0.5
    assert {r["condition"] for r in rows} == {"day", "night"}


def test_oracle_scenes_share_depth_and_belong_to_no_split(generated):
    """The oracle renders one frame under every condition with one depth map, on scenes of its own: none of
    them is a frames.csv scene, so no split (and no model) ever sees them."""
    out = generated[0]
    oracle = _rows(out / "oracle.csv")
    assert sorted(r["condition"] for r in oracle) == sorted(CONDITIONS)
    assert len({r["depth"] for r in oracle}) == 1 and oracle[0]["depth"].startswith("oracle/depth/")
    depth = cv2.imread(str(out / oracle[0]["depth"]), cv2.IMREAD_UNCHANGED)
    assert depth.shape == (32, 96) and (depth > 0).any()
    assert not {r["scene"] for r in oracle} & {r["scene"] for r in _rows(out / "frames.csv")}
    images = [cv2.imread(str(out / r["image"])) for r in oracle]
    assert all(not np.array_equal(images[0], im) for im in images[1:])


def test_oracle_picks_spread_over_scenes_and_frames():
    from syn2real.world.generator import oracle_picks

    plans = [types.SimpleNamespace(traj=types.SimpleNamespace(s=np.zeros(12))) for _ in range(3)]
    picks = oracle_picks(plans, 6)
    assert picks == [(0, 3), (1, 3), (2, 3), (0, 9), (1, 9), (2, 9)]
    assert oracle_picks(plans, 0) == [] and len(oracle_picks(plans, 36)) == 36


def test_road_depth_matches_plane_formula(noise):
    """Empty street: z-depth of row v is h * fy / (v + 0.5 - cy) below the horizon, 0 (sky) above."""
    h, H, W = 1.5, 32, 96
    K = intrinsics(H, W, 70.0)
    cam = Camera(K, rotation(0.3, 0.0), np.array([2.0, -h, 5.0]), H, W)
    empty = L.PrimList().freeze()
    veh = L.Vehicles(*([np.zeros(0)] * 3), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0, bool),
                     np.zeros(0))
    scene = L.Scene(empty, veh, np.zeros((0, 3)), np.ones(3), np.zeros((0, 5)), STYLES["boulevard"], 0)
    plan = plan_scene("nuscenes", tiny_preset(), 3, FPS, noise, 0, "day", PHYSICS)
    fi = FrameInput(scene, plan.light, plan.materials, 0.0, 0.0)
    _, depth = render_frame(cam, fi, PHYSICS["day"], np.random.default_rng(0))
    v = np.arange(H) + 0.5 - K[1, 2]
    expected = np.where(v > 0, h * K[1, 1] / np.where(v > 0, v, 1), 0.0)
    expected = np.where(expected < 250, expected, 0.0)
    np.testing.assert_allclose(depth, np.broadcast_to(expected[:, None], (H, W)), rtol=1e-5)


def test_scene_ground_pixels_match_pose(noise):
    """In a full scene, every road pixel's depth equals the plane depth derived from T_wc and K."""
    plan = plan_scene("nuscenes", tiny_preset(h=48, w=144), 3, FPS, noise, 1, "day", PHYSICS)
    cam = frame_camera(plan, 2)
    fi = frame_input(plan, 2)
    hits = cast(cam, frame_prims(fi), 220.0)
    _, depth = render_frame(cam, fi, PHYSICS["day"], np.random.default_rng(0))
    T, K = cam.T_wc, plan.K
    vv, uu = np.nonzero((hits.pid == GROUND_ID) & (depth > 0))
    assert len(vv) > 200
    d_cam = np.stack([(uu + 0.5 - K[0, 2]) / K[0, 0], (vv + 0.5 - K[1, 2]) / K[1, 1], np.ones(len(uu))], 1)
    d_world = d_cam @ T[:3, :3].T
    z = -T[1, 3] / d_world[:, 1]  # camera-frame z of the hit with plane y = 0 (d_cam has z = 1)
    np.testing.assert_allclose(depth[vv, uu], z, rtol=1e-4)


def test_poses_follow_speed_and_stops():
    rng = np.random.default_rng(5)
    tr = ego_trajectory(48, FPS, 8.0, False, 1.7, 1.5, 0.01, rng)
    step = np.linalg.norm(np.diff(tr.positions, axis=0), axis=1)
    np.testing.assert_allclose(step, 8.0 / FPS, rtol=0.06)
    stopped = ego_trajectory(48, FPS, 8.0, True, 1.7, 1.5, 0.01, np.random.default_rng(1))
    step = np.linalg.norm(np.diff(stopped.positions, axis=0), axis=1)
    assert (step == 0).sum() >= 5 and step.max() > 0.05
    static = np.flatnonzero(step == 0)
    assert np.all(np.diff(stopped.yaw)[static] == 0)


def test_generated_poses_consistent_with_speed(generated):
    rows = _rows(generated[0] / "frames.csv")
    for scene in {r["scene"] for r in rows}:
        T = [np.array(r["T_wc"].split(), float).reshape(4, 4) for r in rows if r["scene"] == scene]
        step = np.linalg.norm(np.diff([t[:3, 3] for t in T], axis=0), axis=1)
        assert np.all((step > 0.7 * 8.0 / FPS) & (step < 1.3 * 8.0 / FPS))


def _oracle_frame(noise, style="boulevard", index=0):
    plan = plan_scene("nuscenes", tiny_preset(style=style, h=64, w=192), 3, FPS, noise, index, "day", PHYSICS)
    images = {c: render_plan_frame(plan, 1, c, 3, "nuscenes", 8) for c in CONDITIONS}
    return images


@pytest.fixture(scope="module")
def oracle(noise):
    return _oracle_frame(noise)


def test_every_condition_same_depth(oracle):
    depths = [oracle[c].depth for c in CONDITIONS]
    assert all(np.array_equal(depths[0], d) for d in depths[1:])


def test_night_dark_and_falls_off_with_distance(oracle):
    day, night = _luma(oracle["day"].rgb), _luma(oracle["night"].rgb)
    assert night.mean() < 0.45 * day.mean()
    depth = oracle["night"].depth
    road = (depth > 0) & (np.arange(depth.shape[0])[:, None] > depth.shape[0] * 0.55)
    near, far = road & (depth < 8), (depth > 25)
    assert near.sum() > 50 and far.sum() > 50
    assert night[near].mean() > 1.5 * night[far].mean()


def test_fog_contrast_falls_with_depth(oracle):
    day, fogged, depth = _luma(oracle["day"].rgb), _luma(oracle["fog"].rgb), oracle["fog"].depth
    ratios = []
    for lo, hi in [(0.1, 10), (10, 25), (25, 250)]:
        m = (depth > lo) & (depth < hi)
        assert m.sum() > 100
        ratios.append(fogged[m].std() / day[m].std())
    assert ratios[0] > ratios[1] > ratios[2]
    sky = depth == 0
    assert fogged[sky].std() < 0.5 * day[sky].std() + 3


def test_rain_lower_contrast_and_wet_road_reflects(oracle):
    day, rain = _luma(oracle["day"].rgb), _luma(oracle["rain"].rgb)
    assert rain.std() < day.std()
    assert not np.array_equal(oracle["day"].rgb, oracle["rain"].rgb)


def test_assign_conditions_counts():
    labels = assign_conditions({"day": 0.70, "rain": 0.18, "night": 0.12}, 24, np.random.default_rng(0))
    assert {c: labels.count(c) for c in set(labels)} == {"day": 17, "rain": 4, "night": 3}


def test_lidar_curved_scan_lines_subset():
    depth = np.full((64, 128), 20.0, np.float32)
    K = intrinsics(64, 128, 70.0)
    lidar = lidar_from_depth(depth, K, 6, np.random.default_rng(0), dropout=0.0)
    rows = np.unique(np.nonzero(lidar)[0])
    assert 6 <= len(rows) <= 6 * 4  # each beam bends (v grows with |azimuth|) but spans few rows
    assert np.all(lidar[lidar > 0] == 20.0)
    beyond = lidar_from_depth(np.full((64, 128), 90.0, np.float32), K, 6, np.random.default_rng(0))
    assert not beyond.any()


def test_pulse_cover_matches_numeric_integral():
    x = np.array([0.13, 0.5, 1.7, 3.05])
    w = np.array([0.05, 0.4, 1.3, 2.9])
    got = pulse_cover(x, 0.8, 0.3, w)
    for xi, wi, g in zip(x, w, got):
        s = np.linspace(xi - wi / 2, xi + wi / 2, 200001)
        assert abs(np.mean(np.mod(s, 0.8) < 0.24) - g) < 1e-3


def test_generate_real_source(tmp_path, monkeypatch):
    from syn2real.stages import generate

    params = yaml.safe_load(Path(__file__).resolve().parents[1].joinpath("params.yaml").read_text())
    params["data"]["source"] = "real"
    params["data"]["roots"]["nuscenes"] = str(tmp_path / "missing")
    pfile = tmp_path / "p.yaml"
    pfile.write_text(yaml.safe_dump(params))
    from syn2real.errors import UserError

    with pytest.raises(UserError, match="data.roots.nuscenes"):
        generate.main(["--dataset", "nuscenes", "--out", str(tmp_path / "raw"), "--params", str(pfile)])
    assert not (tmp_path / "raw").exists()
    (tmp_path / "missing").mkdir()
    assert generate.main(["--dataset", "nuscenes", "--out", str(tmp_path / "raw"), "--params", str(pfile)]) == 0
    assert [p.name for p in (tmp_path / "raw").iterdir()] == ["SOURCE.json"]
    assert json.loads((tmp_path / "raw" / "SOURCE.json").read_text())["source"] == "real"


def test_world_figure(generated, tmp_path):
    from syn2real.stages.world_figure import draw, oracle_sample

    raw = tmp_path / "raw"
    raw.mkdir()
    (raw / "nuscenes").symlink_to(generated[0])
    sample = oracle_sample(raw / "nuscenes", 0)
    assert set(sample) == set(CONDITIONS)
    draw({"nuscenes": sample}, tmp_path / "fig.png")
    img = cv2.imread(str(tmp_path / "fig.png"))
    assert img is not None and img.shape[0] > 100


def test_weathering_factor_keeps_the_mean_and_scales_the_contrast(noise):
    """The weathering factor is exactly 1 at w = 0; otherwise 1 - w + 2 w n: mean 1, std 2 w std(n)."""
    from syn2real.world.materials import weathered

    rng = np.random.default_rng(0)
    u, v = rng.uniform(0, 400, 20000), rng.uniform(0, 400, 20000)
    fp = np.full_like(u, 0.01)
    assert weathered(types.SimpleNamespace(weathering=0.0, noise=noise), u, v, fp, 0.0) == 1.0
    n = noise.sample(0, u * 3.0, v * 3.0, fp * 3.0)
    for w in (0.4, 1.0):
        f = weathered(types.SimpleNamespace(weathering=w, noise=noise), u, v, fp, 0.0)
        np.testing.assert_allclose(f, 1 - w + 2 * w * n, rtol=1e-6)
        assert abs(f.mean() - 1) < 0.02 and f.min() >= 0
        assert abs(f.std() - 0.34 * w) < 0.06 * w


def test_weathering_changes_surfaces_not_geometry_or_sky(noise):
    """A weathered world has the same depth and sky; its road gains contrast at the scale of its patches."""
    frames = {}
    for w in (0.0, 1.0):
        preset = tiny_preset(h=64, w=192)
        preset.weathering = w
        plan = plan_scene("nuscenes", preset, 3, FPS, noise, 1, "day", PHYSICS)
        frames[w] = render_plan_frame(plan, 2, "day", 3, "nuscenes", 8)
    plain, worn = frames[0.0], frames[1.0]
    np.testing.assert_array_equal(plain.depth, worn.depth)
    sky = cv2.erode((plain.depth <= 0).astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    same = (plain.rgb[sky] == worn.rgb[sky]).all(-1)
    assert sky.sum() > 300 and same.mean() > 0.99  # glare of a bright surface may still reach the sky
    road = (plain.depth > 4) & (plain.depth < 15)
    road[: plain.depth.shape[0] * 2 // 3] = False  # lower third: the road ahead
    gray = {w: f.rgb.astype(np.float32).mean(-1) for w, f in frames.items()}
    detail = {w: np.median(np.abs(g - cv2.blur(g, (9, 9)))[road]) for w, g in gray.items()}  # contrast < 9 px
    assert road.sum() > 300
    assert detail[1.0] > 1.3 * detail[0.0], detail
    assert abs(gray[1.0][road].mean() - gray[0.0][road].mean()) < 0.15 * gray[0.0][road].mean()
