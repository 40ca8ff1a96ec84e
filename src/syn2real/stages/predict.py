"""`syn2real predict`: depth for your own images from any Manydepth-format weights folder.

One image gives a single-frame prediction (both network inputs the same frame, pose net on (I0, I0)); with
``--prev`` the previous frame is the lookup and the model predicts the pose (multi-frame); ``--mono`` uses the
single-frame teacher network. Writes ``<stem>_depth.png`` (inverse depth through magma, near = bright) and
``<stem>_depth.npy`` (float32 metres at the input image's resolution).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import cv2
import numpy as np
import torch

from syn2real.train.distributed import DistInfo, default_device

from syn2real.errors import UserError
from syn2real.evaluation.inference import predict_depth
from syn2real.evaluation.metrics import upsample_to
from syn2real.io import atomic_path, write_bytes


def parse_args(argv: list[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="syn2real predict", description=__doc__)
    ap.add_argument("--weights", required=True, help="Manydepth-format weights folder")
    ap.add_argument("--image", required=True, help="image to predict (any format OpenCV reads)")
    ap.add_argument("--prev", default=None, help="previous frame, for a multi-frame prediction")
    ap.add_argument("--mono", action="store_true", help="use the single-frame (mono teacher) network")
    ap.add_argument("--out-dir", required=True)
    ap.add_argument("--hfov-deg", type=float, default=70.0,
                    help="horizontal field of view of your camera in degrees, 0 < hfov < 180 (square pixels, "
                         "centred principal point)")
    ap.add_argument("--params", default="params.yaml", help="params file (model section, network size)")
    ap.add_argument("--device", default=None, help="torch device (default: cuda if present, else cpu)")
    return ap.parse_args(argv)


def read_image(path: str | Path) -> np.ndarray:
    """RGB uint8 (H, W, 3); an unreadable, missing or truncated file raises UserError naming it."""
    from syn2real.data.frames import truncation

    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise UserError(f"cannot read image '{path}': the file is missing, not an image or corrupt; pass a "
                        f"PNG/JPEG file that opens in an image viewer.")
    cut = truncation(Path(path))
    if cut:
        raise UserError(f"cannot read image '{path}': {cut}; copy the complete file again and rerun.")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB, dst=img)  # in place: a 64-Mpixel photo is 192 MB a copy


def check_hfov(hfov_deg: float) -> float:
    """`--hfov-deg` as a pinhole camera's horizontal field of view: finite, strictly between 0 and 180."""
    if not math.isfinite(hfov_deg) or not 0 < hfov_deg < 180:
        raise UserError(f"--hfov-deg {hfov_deg:g} is not a horizontal field of view a pinhole camera can have: "
                        f"give a finite angle in degrees strictly between 0 and 180 (a dashcam or phone "
                        f"camera has about 60-90; the default is 70).")
    return hfov_deg


def intrinsics(height: int, width: int, hfov_deg: float) -> torch.Tensor:
    """Pinhole K (4, 4) at the network size from a horizontal field of view (square pixels)."""
    f = (width / 2) / math.tan(math.radians(hfov_deg) / 2)
    K = torch.eye(4)
    K[0, 0], K[1, 1], K[0, 2], K[1, 2] = f, f, (width - 1) / 2, (height - 1) / 2
    return K


def make_batch(image: np.ndarray, prev: np.ndarray | None, size: tuple[int, int], hfov_deg: float) -> dict:
    """A one-sample batch with the DepthDataset keys the model reads."""
    h, w = size

    def tensor(img: np.ndarray) -> torch.Tensor:
        img = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA)
        return torch.from_numpy(img).permute(2, 0, 1).float().div(255)[None]

    K = intrinsics(h, w, check_hfov(hfov_deg))
    batch = {("color", 0, 0): tensor(image), ("K", 0): K[None], ("inv_K", 0): torch.linalg.inv(K)[None]}
    if prev is not None:
        batch[("color", -1, 0)] = tensor(prev)
    return batch


def predict_file(model, image: np.ndarray, prev: np.ndarray | None, size: tuple[int, int], hfov_deg: float,
                 mono: bool = False) -> np.ndarray:
    """Depth (H, W) float32 metres at the input's resolution."""
    frames = "mono" if mono else "multi" if prev is not None else "single"
    batch = {k: v.to(next(model.parameters()).device) for k, v in make_batch(image, prev, size, hfov_deg).items()}
    with torch.inference_mode():
        depth = predict_depth(model, batch, frames).float()
    full = upsample_to(depth, image.shape[:2])[0, 0]  # float64 (H, W): 8 bytes a pixel of the photo
    return full.to("cpu", torch.float32).numpy()


def main(argv: list[str]) -> int:
    args = parse_args(argv)
    from syn2real.config import load_params
    from syn2real.evaluation.loading import load_model, network_size, resolve_device
    from syn2real.report.figures import colorize_depth

    check_hfov(args.hfov_deg)
    device = resolve_device(args.device, "--device") if args.device else default_device(DistInfo())
    image = read_image(args.image)
    prev = read_image(args.prev) if args.prev else None
    if prev is not None and prev.shape != image.shape:
        raise UserError(f"'{args.prev}' is {prev.shape[1]}x{prev.shape[0]} but '{args.image}' is "
                        f"{image.shape[1]}x{image.shape[0]}; both frames must come from the same camera.")
    params = load_params(args.params)
    model = load_model(args.weights, params, device)
    depth = predict_file(model, image, prev, network_size(model, params), args.hfov_deg, args.mono)
    out, stem = Path(args.out_dir), Path(args.image).stem
    with atomic_path(out / f"{stem}_depth.npy") as tmp:
        np.save(tmp, depth)  # straight to the file: no in-memory copy of a full-resolution map
    colour = colorize_depth(depth)
    ok, png = cv2.imencode(".png", cv2.cvtColor(colour, cv2.COLOR_RGB2BGR, dst=colour))
    write_bytes(out / f"{stem}_depth.png", png.tobytes())
    print(f"wrote {out / (stem + '_depth.png')} and {out / (stem + '_depth.npy')} "
          f"(median depth {float(np.median(depth)):.2f} m)")
    return 0
