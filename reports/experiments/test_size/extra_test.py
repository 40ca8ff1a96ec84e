"""Experiment driver (not part of the project): more test scenes of an embedded preset.

The claims table (reports/tables/claims.md) leaves most night / rain rows unresolved with "never at 13 scenes":
the test split's 13 scenes per adverse condition bound the interval, whatever the seeds. This renders fresh
scenes of the same preset, physics and camera (scene indices from `--first`, far past the preset's own scenes,
0-119, and its paired-oracle scenes, 120-129, so no scene any model trained on, any choice looked at, or the
oracle calibrated on is reused), writes a test-only index of them, and later merges the per-image metrics of
the models evaluated on them into a copy of the run's metrics folder.

    python extra_test.py render --out $EXP/extra --night 40 --rain 40 --first 1000
    python extra_test.py render --preset robotcar --out $EXP/extra_robotcar --day 36 --night 36
    python extra_test.py merge --metrics reports/metrics --extra $EXP/metrics --out $EXP/metrics_ext
    python extra_test.py claims --metrics $EXP/metrics_ext --models models --out $EXP/claims_ext

Nothing is tuned on these scenes: they only score models that were trained and chosen before they existed.
"""
import argparse
import json
import os
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from syn2real.config import load_params, merge_physics
from syn2real.data import index as index_lib
from syn2real.world.conditions import physics_table
from syn2real.world.dataset import _render_scene, _write_csv, _write_frame, _write_rendered
from syn2real.world.generator import ORACLE_FRAMES_PER_SCENE, plan_scene
from syn2real.world.textures import NoiseBank

CONDITIONS = ("day", "night", "rain", "fog")
INDEX_OFFSET = 100_000  # extra images' `index` in merged tables: disjoint from the test split's 0..N-1


def render(args: argparse.Namespace) -> None:
    params, name = load_params(args.params), args.preset
    world = params["world"]
    preset = world.presets[name]
    counts = {c: getattr(args, c) for c in CONDITIONS if getattr(args, c)}
    assert counts, "name at least one condition's scene count (--day / --night / --rain / --fog)"
    assert set(counts) <= set(preset.conditions), f"preset {name} renders only {sorted(preset.conditions)}"
    oracle_scenes = -(-world.oracle_frames // ORACLE_FRAMES_PER_SCENE)
    assert args.first >= preset.scenes + oracle_scenes, "extra scenes must not reuse a split or oracle scene"
    physics = physics_table(merge_physics(world.physics, preset.physics, f"world.presets.{name}.physics"))
    noise = NoiseBank(world.seed)
    conditions = [c for c, n in counts.items() for _ in range(n)]
    plans = [plan_scene(name, preset, world.seed, world.fps, noise, args.first + k, c, physics)
             for k, c in enumerate(conditions)]
    raw = args.out / "raw"
    raw.mkdir(parents=True, exist_ok=True)
    bar = tqdm(total=len(plans) * preset.frames_per_scene, desc="extra scenes", unit="frame", mininterval=5.0)
    jobs = [(p, world.seed, name, preset.lidar_beams) for p in plans]
    rows = _write_rendered(raw, _render_scene, jobs, args.workers, _write_frame, bar)
    bar.close()
    _write_csv(raw / "frames.csv", rows)
    frames = pd.read_csv(raw / "frames.csv", dtype={"scene": str, "condition": str})
    test = index_lib.build_samples(frames, index_lib.GT_COLUMN[name])  # md4all: no static-frame rule on test
    index = args.out / "index"
    index.mkdir(exist_ok=True)
    for split in ("train", "val"):
        test.iloc[:0].to_csv(index / f"{split}.csv", index=False)
    test.to_csv(index / "test.csv", index=False)
    samples = test.groupby("condition").size().to_dict()
    (index / "meta.json").write_text(json.dumps({"dataset": name, "source": "procedural", "root": str(raw.resolve()),
                                                 "gt_scale": 256.0, "counts": {"test": samples}}, indent=2) + "\n")
    print(f"{len(plans)} {name} scenes {counts}, test samples {samples} -> {index}")


def merge(args: argparse.Namespace) -> None:
    """Copy of `--metrics` in which every per-image table that `--extra` also has gets the extra rows."""
    for test_dir in sorted(p for p in args.metrics.iterdir() if p.is_dir()):
        out_dir = args.out / test_dir.name
        out_dir.mkdir(parents=True, exist_ok=True)
        for path in sorted(test_dir.glob("*.tsv")):
            target, extra = out_dir / path.name, args.extra / test_dir.name / path.name
            if target.exists() or target.is_symlink():
                target.unlink()
            if not extra.is_file():
                os.symlink(path.resolve(), target)
                continue
            own, more = (pd.read_csv(p, sep="\t", dtype={"condition": str}) for p in (path, extra))
            assert own["index"].max() < INDEX_OFFSET
            more["index"] += INDEX_OFFSET
            pd.concat([own, more], ignore_index=True).to_csv(target, sep="\t", index=False)
            print(f"{target}: {len(own)} + {len(more)} images")


def claims_table(args: argparse.Namespace) -> None:
    """claims.md / .csv of `--metrics`, exactly as the tables stage computes them (params as committed)."""
    from syn2real.report import claims
    from syn2real.stages.tables import condition_groups_for, replicate_seeds

    params = load_params(args.params)
    tables = params["tables"]
    interval = args.interval or tables.seed_interval
    frame = claims.claims_frame(args.metrics, condition_groups_for(params["data"].source),
                                replicate_seeds(params["dag"]), tables.bootstrap_resamples, args.models,
                                params["train"].seed, tables.bootstrap_unit, interval=interval)
    args.out.mkdir(parents=True, exist_ok=True)
    for ext, text in claims.render(frame, tables.bootstrap_resamples, tables.bootstrap_unit, interval).items():
        (args.out / f"claims.{ext}").write_text(text)
    print(claims.summary(frame))


def compare(args: argparse.Namespace) -> None:
    """One markdown table: Δ (rel.), interval and verdict of each claims.csv, row by row of the first.

    By default the nuScenes-like rows only (the ones extra scenes can change); `--all` keeps every row, and
    `--brief` prints Δ and verdict alone (a one-screen view of how each verdict moved with the evidence).
    """
    frames = [pd.read_csv(p) for p in args.csv]
    keys = ["table", "claim", "condition", "metric"]
    rows = frames[0][keys] if args.all else frames[0][frames[0]["n_scenes"].isin([13, 26])][keys]
    rows = rows[rows["metric"] == args.metric]
    what = "Δ rel., verdict" if args.brief else "Δ rel., interval, verdict (scenes)"
    head = ("paper's Δ | " if args.brief else "") + " | ".join(f"{n}: {what}" for n in args.names)
    print(f"| claim | condition | {head} |\n|---|---|" + "---|" * (len(frames) + args.brief))
    for _, key in rows.iterrows():
        paper = frames[0][(frames[0][keys] == key.to_numpy()).all(axis=1)].iloc[0].paper_diff_pct
        cells = [f"{paper:+.1f} %" if pd.notna(paper) else "n/a"] if args.brief else []
        for f in frames:
            r = f[(f[keys] == key.to_numpy()).all(axis=1)].iloc[0]
            interval = "" if args.brief else f" [{r.ci_low:+.4f}, {r.ci_high:+.4f}]"
            scenes = "" if args.brief else f" ({r.n_scenes})"
            cells.append(f"{r.our_diff_pct:+.1f} %{interval} **{r.verdict}**{scenes}")
        print(f"| {key.table}: {key.claim} | {key.condition} | " + " | ".join(cells) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("render")
    r.add_argument("--out", type=Path, required=True)
    r.add_argument("--preset", default="nuscenes", help="a key of world.presets")
    r.add_argument("--day", type=int, default=0)
    r.add_argument("--night", type=int, default=0)
    r.add_argument("--rain", type=int, default=0)
    r.add_argument("--fog", type=int, default=0)
    r.add_argument("--first", type=int, default=1000)
    r.add_argument("--workers", type=int, default=len(os.sched_getaffinity(0)))
    r.add_argument("--params", default="params.yaml")
    m = sub.add_parser("merge")
    m.add_argument("--metrics", type=Path, required=True)
    m.add_argument("--extra", type=Path, required=True)
    m.add_argument("--out", type=Path, required=True)
    c = sub.add_parser("claims")
    c.add_argument("--metrics", type=Path, required=True)
    c.add_argument("--models", type=Path, required=True)
    c.add_argument("--out", type=Path, required=True)
    c.add_argument("--params", default="params.yaml")
    c.add_argument("--interval", choices=["t", "bootstrap"], help="override params tables.seed_interval")
    k = sub.add_parser("compare")
    k.add_argument("csv", type=Path, nargs="+")
    k.add_argument("--names", nargs="+", required=True)
    k.add_argument("--metric", default="abs_rel")
    k.add_argument("--all", action="store_true", help="every row, not only the nuScenes-like ones")
    k.add_argument("--brief", action="store_true", help="Δ and verdict only")
    args = parser.parse_args()
    {"render": render, "merge": merge, "claims": claims_table, "compare": compare}[args.command](args)


if __name__ == "__main__":
    main()
