"""Networks: Manydepth's matching encoder, decoders, pose net and mono teacher, plus its checkpoint format.

High-level API (what training, evaluation and prediction use)::

    from syn2real.models import build_model, load_weights_folder, save_weights_folder

    model = build_model(params["model"], height, width, with_mono=True)   # -> Syn2RealModel
    axisangle, translation, T = model.predict_pose(source, target)         # (B,2,1,3), (B,2,1,3), (B,4,4)
    out = model.forward_multi(image, lookup, T, K, inv_K,                  # K, inv_K at network resolution
                              zero_pose=None, static_camera=None, need_hl=False, hl_edge_mask="fixed")
    out[("disp", s)], out[("depth", s)]          # s = 0..3, (B, 1, H/2^s, W/2^s), float32
    out["features"]                              # 5 encoder maps (1/2 .. 1/32)
    out["cost_volume"], out["confidence"]        # (B, D, H/4, W/4), (B, 1, H/4, W/4)
    out["lowest_cost"]                           # (B, 1, H/4, W/4) disparity of the best bin (consistency loss)
    out["hl_cost_volume"]                        # (B, hl_num_bins, H/8, W/8) when need_hl (L_cv)
    mono = model.forward_mono(image)             # ("disp", s), ("depth", s), "features"
    save_weights_folder(model, folder, height, width)
    model = load_weights_folder(folder, params["model"])   # architecture inferred from the files

Conventions: images are [0, 1] RGB, normalised inside as Manydepth ((x - 0.45) / 0.225). ``T`` maps points of
the current (target) frame to the source frame: for source frame -1 use ``predict_pose(prev, cur)``
(``previous=True``, inverted as Manydepth); for +1 ``predict_pose(next, cur, previous=False)``; a (B,) bool
``previous`` runs both pairs stacked along the batch in one call. The cost volume carries no gradient (as
Manydepth); the high-level volume is differentiable through the current frame's layer-2 features. Modules work
under ``torch.autocast(..., dtype=torch.bfloat16)`` and with channels-last inputs; geometry always runs in fp32.
"""

from syn2real.models.checkpoint import load_weights_folder, save_weights_folder
from syn2real.models.decoders import DepthDecoder, PoseDecoder
from syn2real.models.matching import ResnetEncoderMatching, high_level_volume, match_features, plane_sweep
from syn2real.models.network import Syn2RealModel, build_model
from syn2real.models.resnet import ResnetEncoder

__all__ = [
    "DepthDecoder", "PoseDecoder", "ResnetEncoder", "ResnetEncoderMatching", "Syn2RealModel", "build_model",
    "high_level_volume", "load_weights_folder", "match_features", "plane_sweep", "save_weights_folder",
]
