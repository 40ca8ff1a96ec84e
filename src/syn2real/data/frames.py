"""Files of an index: its CSV tables, frames, depth maps and intrinsics, read with NumPy and OpenCV only.

No torch here, so stages that only read or write images (`pair`, `split`) start without importing it; the
batches the networks see are built from these in `data/dataset.py`. Pixel convention and crop rule: see
`data/dataset.py`.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from syn2real.errors import DataError

FRAME_COLUMN = {0: "image", -1: "image_prev", 1: "image_next"}
POSE_COLUMN = {-1: "T_prev", 1: "T_next"}
GT_PREFIX = "gt/"  # depth_gt computed by the split stage, relative to the index folder
_STR_COLUMNS = {c: str for c in ("scene", "condition", "image", "image_prev", "image_next", "depth_gt",
                                 "T_prev", "T_next")}


def read_index_csv(path: Path) -> pd.DataFrame:
    """One `data/index/<ds>/<split>.csv` (empty `depth_gt` stays an empty string)."""
    if not path.is_file():
        raise DataError(f"index table '{path}' does not exist; run `dvc repro split` (or `syn2real split`).")
    return pd.read_csv(path, dtype=_STR_COLUMNS, keep_default_na=False)


def load_index(index_dir: Path, split: str, *, require_rows: bool = True) -> tuple[pd.DataFrame, Path]:
    """Read `<index_dir>/<split>.csv` and the root its paths are relative to (from `meta.json`).

    `depth_gt` values starting with `gt/` are GT maps the split stage computed into the index folder (real
    datasets' projected LiDAR); they are returned as absolute paths, which `root / path` leaves unchanged.
    """
    index_dir = Path(index_dir)
    meta_path = index_dir / "meta.json"
    if not meta_path.is_file():
        raise DataError(f"'{meta_path}' is missing; run `dvc repro split` (or `syn2real split`).")
    root = Path(json.loads(meta_path.read_text())["root"])
    table = read_index_csv(index_dir / f"{split}.csv")
    computed = table["depth_gt"].str.startswith(GT_PREFIX)
    table.loc[computed, "depth_gt"] = [str(index_dir.resolve() / v) for v in table.loc[computed, "depth_gt"]]
    if require_rows and table.empty:
        raise DataError(f"split '{split}' of '{index_dir}' has no samples (its split.fractions share is 0 or "
                        f"every frame was static); raise 'split.fractions.<ds>.{split}' in params.yaml.")
    return table, root


_JPEG_START, _JPEG_END = b"\xff\xd8", b"\xff\xd9"
_PNG_START, _PNG_END = b"\x89PNG\r\n\x1a\n", b"IEND\xaeB`\x82"
_TAIL_BYTES = 64


def truncation(path: Path) -> str | None:
    """Why a JPEG/PNG that decoded is incomplete, or None when it is complete (other formats: None).

    OpenCV decodes a JPEG cut off mid-scan into a partly grey image with only libjpeg's "Premature end of JPEG
    file" on stderr, and may do the like for a PNG. A complete JPEG ends with the end-of-image marker FFD9, a
    PNG with its IEND chunk, so reading the first and last bytes tells; only a file with data after its end
    marker (e.g. a phone's motion photo) is decoded once more, by Pillow, to be sure.
    """
    with open(path, "rb") as fh:
        head = fh.read(8)
        size = fh.seek(0, 2)
        fh.seek(max(0, size - _TAIL_BYTES))
        tail = fh.read().rstrip(b"\x00")  # some writers pad the file after the end marker
    if head.startswith(_JPEG_START):
        kind, end, missing = "JPEG", _JPEG_END, "its end-of-image marker FFD9"
    elif head.startswith(_PNG_START):
        kind, end, missing = "PNG", _PNG_END, "its IEND chunk"
    else:
        return None
    if tail.endswith(end) or _decodes_fully(path):
        return None
    return f"the {kind} file is truncated ({size} bytes, without {missing})"


def _decodes_fully(path: Path) -> bool:
    from PIL import Image, ImageFile

    if ImageFile.LOAD_TRUNCATED_IMAGES:  # someone asked Pillow to accept truncated files: it cannot tell
        return False
    try:
        with Image.open(path) as img:
            img.load()
    except Exception:  # noqa: BLE001 - any failure to decode the whole file means it is incomplete
        return False
    return True


def restore_fix(path: Path) -> str:
    """How to get a missing or damaged input file back, from where it lives (worded only on the error path).

    The embedded world's frames are rendered again by their generate stage, synthetic versions by pair,
    computed GT maps by split; a real dataset's files come only from its download.
    """
    from syn2real.data.sources.real_common import identify, restore_fix as real_fix

    for folder in Path(path).absolute().parents:
        if (folder / "SOURCE.json").is_file():  # a generate output
            try:
                info = json.loads((folder / "SOURCE.json").read_text())
            except (OSError, ValueError):
                info = {}
            if info.get("source") == "procedural":
                return f"regenerate it (`dvc repro -f generate@{info.get('preset') or folder.name}`)"
            break
        if (folder / "manifest.csv").is_file():  # a pair output (data/paired/<ds>)
            return f"regenerate it (`dvc repro -f pair@{folder.name}`)"
        if (folder / "meta.json").is_file() and (folder / "gt").is_dir():  # GT computed by split
            try:
                dataset = json.loads((folder / "meta.json").read_text()).get("dataset") or folder.name
            except (OSError, ValueError):
                dataset = folder.name
            return f"rebuild it (`dvc repro -f split@{dataset}`)"
    found = identify(Path(path))
    if found is not None:
        return real_fix(*found)
    return ("regenerate it (`dvc repro -f generate@<ds>` for the embedded world, `dvc repro -f pair@<ds>` for "
            "data/paired/), or, for a real dataset, restore it from the dataset's download")


def read_rgb(path: Path) -> np.ndarray:
    """8-bit RGB image (H, W, 3) uint8; a missing, undecodable or truncated file raises DataError naming it."""
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise DataError(f"cannot read image '{path}': the file is missing or corrupt; {restore_fix(path)}.")
    cut = truncation(path)
    if cut:
        raise DataError(f"cannot read image '{path}': {cut}; {restore_fix(path)}.")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def read_depth(path: Path, scale: float = 256.0) -> np.ndarray:
    """16-bit depth PNG -> float32 (H, W) metres (stored value / scale; 0 = invalid)."""
    raw = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if raw is None or raw.dtype != np.uint16 or raw.ndim != 2:
        raise DataError(f"cannot read depth '{path}' as a single-channel 16-bit PNG (missing, corrupt or "
                        f"wrong format); {restore_fix(path)}.")
    cut = truncation(path)
    if cut:
        raise DataError(f"cannot read depth '{path}': {cut}; {restore_fix(path)}.")
    return raw.astype(np.float32) / scale


def crop_to_row(img: np.ndarray, height: int, width: int, path: Path) -> np.ndarray:
    """The top-left (height, width) of an image at least that large (RobotCar: 1280x960 -> 1280x768).

    The crop keeps the top-left origin, so the row's intrinsics (given at the crop) stay valid; a smaller
    image, or one of another size with no crop declared, means the index no longer describes the file.
    """
    if img.shape[0] < height or img.shape[1] < width:
        raise DataError(f"image '{path}' is {img.shape[1]}x{img.shape[0]} but its index row says "
                        f"{width}x{height}, so its intrinsics would be wrong; rerun `dvc repro split` on the "
                        f"current raw data.")
    return img[:height, :width]


def resize(img: np.ndarray, height: int, width: int) -> np.ndarray:
    """cv2 resize: INTER_AREA when shrinking (fast box filter, no aliasing), INTER_LINEAR when enlarging."""
    if img.shape[:2] == (height, width):
        return img
    shrink = height <= img.shape[0] and width <= img.shape[1]
    return cv2.resize(img, (width, height), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)


def scale_intrinsics(fx: float, fy: float, cx: float, cy: float, src_hw: tuple[int, int],
                     dst_hw: tuple[int, int]) -> np.ndarray:
    """Intrinsics of an image resized from `src_hw` to `dst_hw` (pixel centres at integer coordinates).

    Returns:
        float64 (4, 4) K with fx' = fx a_x, cx' = (cx + 0.5) a_x - 0.5, a_x = W'/W (likewise y).
    """
    ax, ay = dst_hw[1] / src_hw[1], dst_hw[0] / src_hw[0]
    K = np.eye(4)
    K[0, 0], K[1, 1] = fx * ax, fy * ay
    K[0, 2], K[1, 2] = (cx + 0.5) * ax - 0.5, (cy + 0.5) * ay - 0.5
    return K


def flip_intrinsics(K: np.ndarray, width: int) -> np.ndarray:
    """K of the horizontally mirrored image of width `width`: cx' = width - 1 - cx."""
    K = K.copy()
    K[0, 2] = width - 1 - K[0, 2]
    return K
