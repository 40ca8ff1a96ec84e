"""`syn2real prior`: Dist_day, the daytime depth distribution (paper Eq. (13)), from the frozen day model.

Only I/O: the computation is `syn2real.losses.dist_day`. The Fig. 3c-d figure (day vs SA distributions) is
drawn by stage `figures`, so retraining an SA model does not rerun the prior.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from syn2real.config import load_params, default_params_path
from syn2real.errors import DataError
from syn2real.io import write_text


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="syn2real prior", description=__doc__.splitlines()[0])
    for flag in ("--dataset", "--index", "--day", "--out"):
        parser.add_argument(flag, required=True)
    parser.add_argument("--params", default=default_params_path())
    args = parser.parse_args(argv)
    params = load_params(args.params)
    from syn2real.data.frames import load_index
    from syn2real.losses.dist_day import condition_histograms, prior_tsv
    from syn2real.train import setup
    from syn2real.train.distributed import DistInfo, default_device

    device = default_device(DistInfo())
    table, root = load_index(Path(args.index), "train")
    day_rows = table[table["condition"] == "day"]
    if day_rows.empty:
        raise DataError(f"the train split of '{args.index}' has no daytime samples; Dist_day needs them.")
    hists = condition_histograms(setup.load_frozen(Path(args.day), params, device), day_rows, root, params, device)
    write_text(Path(args.out) / "dist_day.tsv", prior_tsv(hists["day"], params["prior"]))
    return 0
