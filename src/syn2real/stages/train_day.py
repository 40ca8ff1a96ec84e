"""`syn2real train_day`: the daytime Manydepth model with its mono teacher, self-supervised (paper §3.1)."""

from __future__ import annotations

from syn2real.data.dataset import DepthDataset, load_index
from syn2real.errors import DataError
from syn2real.train import setup
from syn2real.train.loop import fit
from syn2real.train.objectives.day import DayObjective


def main(argv: list[str]) -> int:
    args = setup.base_parser("train_day", __doc__).parse_args(argv)
    params, info, device = setup.start(args)
    data, p = params["data"], params["train_day"]
    table, root = load_index(args.index, "train")
    day = table[table["condition"] == "day"].reset_index(drop=True)
    if day.empty:
        raise DataError(f"the train split of '{args.index}' has no daytime samples; the day model needs them "
                        f"(check 'world.presets.<ds>.conditions' and 'split.fractions').")
    dataset = DepthDataset.from_params(day, root, data, train=True, seed=params["train"].seed)
    from syn2real.models import build_model

    model = build_model(params["model"], data.height, data.width, with_mono=True).to(device)
    objective = DayObjective(model, p, num_scales=data.num_scales, min_depth=params["model"].min_depth,
                             max_depth=params["model"].max_depth, height=data.height, width=data.width,
                             compile_losses=params["train"].compile_losses)
    config = {"stage": "train_day", "dataset": args.dataset, "index": setup.file_digest(args.index / "train.csv"),
              **setup.sections(params, "model", "data", "train_day")}
    fit(objective, dataset, params["train"], epochs=p.epochs, lr=p.lr, out_dir=args.out,
        state_dir=setup.state_dir(args), config=config, progress=not args.no_progress,
        summary={"stage": "train_day", "samples": len(dataset)})
    setup.publish_curves(args)
    return 0
