"""`syn2real train_ra --variant <v>`: Real Adaptation against frozen day and SA models (paper §3.3)."""

from __future__ import annotations

from pathlib import Path

import torch

from syn2real.config import VIEW_PRIOR, ParamsError, ra_variant_reads, reads_prior
from syn2real.data.dataset import DepthDataset
from syn2real.data.frames import load_index
from syn2real.losses.dist_day import read_prior
from syn2real.train import setup
from syn2real.train.loop import fit
from syn2real.train.objectives.ra import RAObjective


def main(argv: list[str]) -> int:
    parser = setup.base_parser("train_ra", __doc__)
    parser.add_argument("--variant", required=True, help="a key of train_ra.variants")
    parser.add_argument("--day", required=True, type=Path, help="day model weights folder")
    parser.add_argument("--sa", required=True, type=Path, help="SA model weights folder (train_ra.init_from)")
    parser.add_argument("--view", required=True, type=Path,
                        help="data/checked/train_ra/<ds>-<variant>: what only this variant reads (stage "
                             "train_ra_params), Dist_day included for the KL prior")
    args = parser.parse_args(argv)
    params, info, device = setup.start(args)
    p, data = params["train_ra"], params["data"]
    if args.variant not in p.variants:
        raise ParamsError(f"--variant {args.variant!r} is not in 'train_ra.variants'; choose one of "
                          f"{sorted(p.variants)}.")
    variant = p.variants[args.variant]
    table, root = load_index(args.index, "train")
    dataset = DepthDataset.from_params(table, root, data, train=True, seed=params["train"].seed)
    dist_day = torch.tensor(read_prior(args.view / VIEW_PRIOR, params["prior"]), dtype=torch.float32) \
        if reads_prior(variant) else None
    objective = RAObjective(setup.load_student(args.sa, params, device), setup.load_frozen(args.sa, params, device),
                            setup.load_frozen(args.day, params, device), p, variant, prior=params["prior"],
                            dist_day=dist_day, num_scales=data.num_scales,
                            cv_edge_mask=params["train_sa"].cv_edge_mask, static_camera_p=p.static_camera_p,
                            zero_pose_p=p.zero_pose_p, height=data.height, width=data.width,
                            lr=params["train"].lr)
    config = {"stage": "train_ra", "variant": args.variant, "dataset": args.dataset,
              "inputs": setup.file_digest(args.index / "train.csv", args.day, args.sa, args.view),
              # only what this variant reads (prior keys for KL alone): its stage tracks no more
              "ra": ra_variant_reads(p, args.variant, params["prior"]),
              "v": variant.__dict__, **setup.sections(params, "model", "data")}
    config["cv_edge_mask"] = params["train_sa"].cv_edge_mask
    fit(objective, dataset, params["train"], epochs=p.epochs, lr=params["train"].lr, out_dir=args.out,
        state_dir=setup.state_dir(args), config=config, progress=not args.no_progress,
        summary={"stage": "train_ra", "variant": args.variant, "samples": len(dataset)},
        criterion=p.convergence, lr_schedule=p.schedule)
    setup.publish_curves(args)
    return 0
