"""Wall time of `generate` (render + write a whole preset) with 1 and with N render processes.

    python benchmarks/bench_generate.py [--params params.yaml] [--preset nuscenes] [--scenes 6] [--workers 2]
                                        [--repeats 3]

The preset is the default one cut to `--scenes` scenes (and 12 oracle frames). The two settings alternate, so
a change of machine load hits both; the median of each and their ratio go to `reports/benchmarks/generate.tsv`
(common.write_tsv), and the check that both wrote the same bytes.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import write_tsv  # noqa: E402

from syn2real.config import load_params  # noqa: E402
from syn2real.world.dataset import write_preset  # noqa: E402


def digest(folder: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        if p.is_file():
            h.update(str(p.relative_to(folder)).encode() + p.read_bytes())
    return h.hexdigest()


def run_once(world, name: str, preset, workers: int) -> tuple[float, str]:
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        write_preset(Path(tmp), name, preset, world, progress=False, workers=workers)
        return time.perf_counter() - start, digest(Path(tmp))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default=str(Path(__file__).resolve().parents[1] / "params.yaml"))
    ap.add_argument("--preset", default="nuscenes")
    ap.add_argument("--scenes", type=int, default=6)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    world = load_params(args.params)["world"]
    preset = dataclasses.replace(world.presets[args.preset], scenes=args.scenes)
    world = dataclasses.replace(world, oracle_frames=12, presets={args.preset: preset})
    times: dict[int, list[float]] = {1: [], args.workers: []}
    digests = set()
    for _ in range(args.repeats):
        for workers in times:
            seconds, d = run_once(world, args.preset, preset, workers)
            times[workers].append(seconds)
            digests.add(d)
            print(f"workers {workers}: {seconds:.2f} s", flush=True)
    frames = args.scenes * preset.frames_per_scene + 12 * 4
    base = statistics.median(times[1])
    rows = [[args.preset, args.scenes, frames, w, round(statistics.median(t), 2), round(base / statistics.median(t), 2)]
            for w, t in times.items()]
    note = (f"median of {args.repeats} alternating runs; every run wrote the same bytes: "
            f"{'yes' if len(digests) == 1 else 'NO'}")
    print(note)
    write_tsv("generate", ["preset", "scenes", "frames", "workers", "wall_s", "speedup"], rows, [note])
    return 0 if len(digests) == 1 else 1


if __name__ == "__main__":
    raise SystemExit(main())
