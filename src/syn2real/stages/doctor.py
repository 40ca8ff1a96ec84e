"""`syn2real doctor`: what this machine has and whether the pipeline can run here.

Prints versions, compute devices, the dataset roots (found or missing) for the configured `data.source`,
whether params.yaml is valid, and whether DVC and Snakemake see the same DAG. Exit code 1 if anything a run
needs is broken.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import platform
from pathlib import Path

PACKAGES = ("syn2real", "torch", "torchvision", "numpy", "pandas", "opencv-python-headless", "dvc",
            "snakemake", "dvclive", "nuscenes-devkit")


def versions() -> list[tuple[str, str]]:
    rows = [("python", platform.python_version())]
    for name in PACKAGES:
        try:
            rows.append((name, importlib.metadata.version(name)))
        except importlib.metadata.PackageNotFoundError:
            rows.append((name, "not installed"))
    return rows


def devices() -> list[tuple[str, str]]:
    import torch

    rows = [("cpu", f"{torch.get_num_threads()} threads")]
    if torch.cuda.is_available():
        for i in range(torch.cuda.device_count()):
            rows.append((f"cuda:{i}", torch.cuda.get_device_name(i)))
    else:
        rows.append(("cuda", "none"))
    return rows


def dataset_roots(params_path: Path) -> tuple[list[tuple[str, str]], bool]:
    from syn2real.config import load_params

    params = load_params(params_path)
    data, ok = params["data"], True
    rows = []
    for dataset in params["dag"].datasets:
        if data.source == "procedural":
            raw = Path("data/raw") / dataset
            rows.append((dataset, f"embedded world, {'generated' if raw.is_dir() else 'not generated yet'}: {raw}"))
        else:
            root = Path(data.roots[dataset])
            found = root.is_dir()
            ok &= found
            rows.append((dataset, f"{'found' if found else 'MISSING'}: {root}"))
    return rows, ok


def dag_agreement(root: Path) -> tuple[str, bool]:
    from syn2real import dag

    try:
        problems = dag.compare(dag.dvc_graph(root), dag.snakemake_graph(root))
    except Exception as err:  # noqa: BLE001 - doctor reports any failure instead of crashing
        return f"could not build both DAGs: {type(err).__name__}: {err}", False
    if problems:
        return f"{len(problems)} difference(s): " + "; ".join(problems[:3]), False
    return "DVC and Snakemake see the same DAG", True


def _print(title: str, rows: list[tuple[str, str]]) -> None:
    print(f"\n{title}")
    width = max(len(k) for k, _ in rows)
    for key, value in rows:
        print(f"  {key:<{width}}  {value}")


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="syn2real doctor", description=__doc__)
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    parser.add_argument("--no-dag", action="store_true", help="skip the (slower) DAG comparison")
    args = parser.parse_args(argv)
    _print("versions", versions())
    _print("devices", devices())
    ok = True
    try:
        rows, ok = dataset_roots(args.params)
        _print("datasets", rows)
        _print("params", [(str(args.params), "valid")])
    except Exception as err:  # noqa: BLE001
        _print("params", [(str(args.params), f"INVALID: {err}")])
        ok = False
    if not args.no_dag:
        text, agree = dag_agreement(Path.cwd())
        _print("pipeline", [("dag", text)])
        ok &= agree
    print("\nall good" if ok else "\nproblems found (see above)")
    return 0 if ok else 1
