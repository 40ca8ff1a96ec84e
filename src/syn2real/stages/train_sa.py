"""`syn2real train_sa --variant <v>`: Synthetic Adaptation against the frozen day model (paper §3.2)."""

from __future__ import annotations

from pathlib import Path

from syn2real.config import ParamsError
from syn2real.data.frames import load_index
from syn2real.data.paired import build_sa_dataset
from syn2real.train import setup
from syn2real.train.loop import fit
from syn2real.train.objectives.sa import SAObjective


def main(argv: list[str]) -> int:
    parser = setup.base_parser("train_sa", __doc__)
    parser.add_argument("--variant", required=True, help="a key of train_sa.variants")
    parser.add_argument("--paired", required=True, type=Path, help="data/paired/<ds>")
    parser.add_argument("--day", required=True, type=Path, help="day model weights folder")
    args = parser.parse_args(argv)
    params, info, device = setup.start(args)
    p, data = params["train_sa"], params["data"]
    if args.variant not in p.variants:
        raise ParamsError(f"--variant {args.variant!r} is not in 'train_sa.variants'; choose one of "
                          f"{sorted(p.variants)}.")
    table, root = load_index(args.index, "train")
    dataset = build_sa_dataset(table, root, args.paired, p.mix, params["train"].seed, data)
    day = setup.load_frozen(args.day, params, device)
    student = setup.load_student(args.day, params, device)
    objective = SAObjective(student, day, p.variants[args.variant], num_scales=data.num_scales,
                            cv_edge_mask=p.cv_edge_mask, static_camera_p=p.static_camera_p,
                            zero_pose_p=p.zero_pose_p, height=data.height, width=data.width)
    config = {"stage": "train_sa", "variant": args.variant, "dataset": args.dataset,
              "inputs": setup.file_digest(args.index / "train.csv", args.paired / "manifest.csv", args.day),
              "sa": {k: v for k, v in setup.sections(params, "train_sa")["train_sa"].items() if k != "variants"},
              "weights": p.variants[args.variant].__dict__, **setup.sections(params, "model", "data")}
    fit(objective, dataset, params["train"], epochs=p.epochs, lr=params["train"].lr, out_dir=args.out,
        state_dir=setup.state_dir(args), config=config, progress=not args.no_progress,
        summary={"stage": "train_sa", "variant": args.variant, "samples": len(dataset)},
        criterion=p.convergence, lr_schedule=p.schedule)
    setup.publish_curves(args)
    return 0
