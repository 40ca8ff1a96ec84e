"""Day / SA / RA objectives on a tiny batch with the real networks: term names, finiteness, gradient flow."""

from __future__ import annotations

import pytest
import torch

from syn2real.config import (ConvergenceParams, DayConvergenceParams, ModelParams, PriorParams, RAVariant, SAVariant,
                             ScheduleParams, TrainDayParams, TrainRAParams)
from syn2real.models import build_model
from syn2real.train.objectives.day import DayObjective
from syn2real.train.objectives.ra import RAObjective
from syn2real.train.objectives.sa import SAObjective

H, W = 64, 96
MODEL = ModelParams(num_layers=18, init="random", pretrained_path=None, cost_volume_mode="dot", min_depth=0.1,
                    max_depth=80.0, num_depth_bins=8, min_depth_bin=3.5, max_depth_bin=80.0, hl_num_bins=4)
DAY = TrainDayParams(consistency=True, warp_pose="predicted", pose_gt_weight=1.0, init_depth=None, epochs=1, lr=1e-4,
                     ssim_weight=0.85, smoothness_weight=1e-3, velocity_weight=0.02, freeze_teacher_epoch=1,
                     static_camera_p=0.25, zero_pose_p=0.25,
                     convergence=DayConvergenceParams(window=0.1, loss_tol=0.02, confidence=0.95, probe_batches=0,
                                                      probe_points=8, val_tol=0.02,
                                                      val_every=1))
RA = TrainRAParams(init_from="sa-cv", denominator="paper", kl_direction="paper", batch_norm="train", epochs=1,
                   schedule=ScheduleParams(warmup_steps=0, decay_share=0.0, decay_to=1.0), beta=1.0, epsilon=1.0,
                   cd_weight=1.0, kl_weight=0.01, cv_weight=1.0, pose_weight=1.0, gan_weight=0.01,
                   static_camera_p=0.25, zero_pose_p=0.25, variants={},
                   convergence=ConvergenceParams(window=0.1, loss_tol=0.02, confidence=0.95, probe_batches=0,
                                                 probe_points=8))
PRIOR = PriorParams(num_bins=10, min_depth=3.5, max_depth=80.0, softness=0.05)
STUDENT = ("encoder", "depth", "pose_encoder", "pose")


def _batch(conditions=("day",)) -> dict:
    B = len(conditions)  # one sample keeps the CPU test fast; BatchNorm still sees 2x3 values at 1/32
    g = torch.Generator().manual_seed(0)
    b = {}
    for f in (0, -1, 1):
        for s in range(4):
            x = torch.rand(B, 3, H >> s, W >> s, generator=g)
            b[("color", f, s)], b[("color_aug", f, s)] = x, (x * 0.5).clone()
    K = torch.tensor([[60.0, 0, 47.5, 0], [0, 60, 31.5, 0], [0, 0, 1, 0], [0, 0, 0, 1]]).expand(B, 4, 4).clone()
    b[("K", 0)], b[("inv_K", 0)] = K, torch.linalg.inv(K)
    for f in (-1, 1):
        T = torch.eye(4).expand(B, 4, 4).clone()
        T[:, 2, 3] = -0.5 * f
        b[("relative_pose", f)] = T
    b["condition"] = list(conditions)
    return b


def _model(seed: int, mono: bool = False):
    torch.manual_seed(seed)
    return build_model(MODEL, H, W, with_mono=mono)


def _grad_norm(module) -> float:
    return sum(float(p.grad.abs().sum()) for p in module.parameters() if p.grad is not None)


def test_day_objective_terms_and_gradients():
    obj = DayObjective(_model(0, mono=True), DAY, num_scales=4, min_depth=0.1, max_depth=80.0, height=H, width=W)
    obj.on_epoch_start(0)
    obj.train_mode()
    terms = obj.step(_batch())
    assert list(terms) == ["photo_multi", "photo_mono", "smooth_multi", "smooth_mono", "consistency", "velocity",
                           "pose_gt", "loss"]
    assert terms["pose_gt"].item() == 0  # predicted-pose warping: no pose supervision
    assert all(torch.isfinite(v) for v in terms.values())
    torch.testing.assert_close(terms["loss"], sum(v for k, v in terms.items() if k != "loss"))
    # velocity: | |t_pred| - 0.5 | with t_pred ~ 0 at init is close to 0.02 * 0.5
    assert 0.0 < terms["velocity"].detach().item() <= 0.02 * 0.5 + 1e-3
    terms["loss"].backward()
    for name in ("encoder", "depth", "pose_encoder", "pose", "mono_encoder", "mono_depth"):
        assert _grad_norm(obj.trainable[name]) > 0, name


def test_day_teacher_freezing_stops_teacher_and_pose_gradients():
    obj = DayObjective(_model(0, mono=True), DAY, num_scales=4, min_depth=0.1, max_depth=80.0, height=H, width=W)
    obj.on_epoch_start(1)  # freeze_teacher_epoch = 1
    obj.train_mode()
    terms = obj.step(_batch())
    terms["loss"].backward()
    assert terms["photo_mono"].item() == 0 and terms["velocity"].item() == 0
    assert not obj.trainable["mono_encoder"].training
    for name in ("mono_encoder", "mono_depth", "pose_encoder", "pose"):
        assert _grad_norm(obj.trainable[name]) == 0, name
    assert _grad_norm(obj.trainable["depth"]) > 0


def test_sa_frozen_day_model_gets_no_gradient():
    variant = SAVariant(1.0, 1.0, 1.0, 0.0)
    day, student = _model(0), _model(1)
    obj = SAObjective(student, day, variant, num_scales=4, cv_edge_mask="fixed", static_camera_p=0.25,
                      zero_pose_p=0.25, height=H, width=W)
    obj.train_mode()
    terms = obj.step(_batch())
    assert set(terms) == {"depth", "cv", "rot", "trans", "feat", "loss"}
    assert all(torch.isfinite(v) for v in terms.values())
    assert terms["cv"].item() > 0 and terms["feat"].item() == 0  # w_feat = 0: not even computed
    terms["loss"].backward()
    assert all(p.grad is None and not p.requires_grad for p in day.parameters())
    assert _grad_norm(student.encoder) > 0 and _grad_norm(student.depth) > 0
    # the pose net learns from L_T only (its matching pose is detached)
    assert _grad_norm(student.pose) > 0


def test_sa_identical_student_and_teacher_on_same_images_gives_zero_distillation():
    day = _model(0)
    student = _model(0)
    obj = SAObjective(student, day, SAVariant(1.0, 1.0, 1.0, 1.0), num_scales=4, cv_edge_mask="fixed",
                      static_camera_p=0.0, zero_pose_p=0.0, height=H, width=W)
    student.eval()  # same BN statistics as the frozen copy
    batch = _batch(("day", "rain"))
    for f in (0, -1, 1):
        batch[("color_aug", f, 0)] = batch[("color", f, 0)]
    terms = obj.step(batch)
    for name in ("depth", "cv", "rot", "trans", "feat"):
        assert terms[name].item() == pytest.approx(0.0, abs=1e-6), name


@pytest.mark.parametrize("prior", ["kl", "gan"])
def test_ra_frozen_models_get_no_gradient(prior):
    day, sa, student = _model(0), _model(1), _model(1)
    obj = RAObjective(student, sa, day, RA, RAVariant(reweight=True, prior=prior), prior=PRIOR,
                      dist_day=torch.full((10,), 0.1), num_scales=4, cv_edge_mask="fixed", static_camera_p=0.25,
                      zero_pose_p=0.25, height=H, width=W, lr=1e-3)
    obj.train_mode()
    terms = obj.step(_batch(("day", "night")))
    assert set(terms) == {"cd", "prior", "cv", "rot", "trans", "loss"}
    assert all(torch.isfinite(v) for v in terms.values()) and terms["prior"].item() != 0
    terms["loss"].backward()
    for frozen in (day, sa):
        assert all(p.grad is None for p in frozen.parameters())
    assert _grad_norm(student.encoder) > 0 and _grad_norm(student.pose) > 0
    if prior == "gan":
        before = [p.detach().clone() for p in obj.disc.parameters()]
        obj.after_step()
        assert any(not torch.equal(a, p) for a, p in zip(before, obj.disc.parameters()))
        assert obj.trainable_parameters() == [p for n in STUDENT for p in getattr(student, n).parameters()]


@pytest.mark.parametrize("batch_norm", ["train", "frozen"])
def test_ra_batch_norm_mode_decides_whether_statistics_move(batch_norm):
    import dataclasses

    day, sa, student = _model(0), _model(1), _model(1)
    obj = RAObjective(student, sa, day, dataclasses.replace(RA, batch_norm=batch_norm),
                      RAVariant(reweight=True, prior="none"), prior=PRIOR, dist_day=None, num_scales=4,
                      cv_edge_mask="fixed", static_camera_p=0.0, zero_pose_p=0.0, height=H, width=W, lr=1e-3)
    obj.train_mode()
    bn = student.encoder.encoder.bn1 if hasattr(student.encoder, "encoder") else next(
        m for m in student.encoder.modules() if isinstance(m, torch.nn.BatchNorm2d))
    before = bn.running_mean.clone()
    batch = _batch(("night", "rain"))
    batch.update({("color_aug", f, s): batch[("color", f, s)] for f in (0, -1, 1) for s in range(4)})
    terms = obj.step(batch)
    terms["loss"].backward()
    assert bn.training == (batch_norm == "train")
    assert torch.equal(bn.running_mean, before) == (batch_norm == "frozen")
    # Same weights and images: with the SA model's statistics the student starts exactly at its teacher; with
    # batch statistics it already differs before any update.
    if batch_norm == "frozen":
        assert terms["cd"].item() == pytest.approx(0.0, abs=1e-6)
    else:
        assert terms["cd"].item() > 1e-3


def test_ra_no_adverse_sample_means_no_prior_term():
    day, sa, student = _model(0), _model(1), _model(1)
    obj = RAObjective(student, sa, day, RA, RAVariant(reweight=False, prior="kl"), prior=PRIOR,
                      dist_day=torch.full((10,), 0.1), num_scales=4, cv_edge_mask="fixed", static_camera_p=0.0,
                      zero_pose_p=0.0, height=H, width=W, lr=1e-3)
    assert obj.step(_batch(("day", "day")))["prior"].item() == 0.0


def _ra(prior: str, reweight: bool = True, p: TrainRAParams = RA) -> RAObjective:
    obj = RAObjective(_model(2), _model(1), _model(0), p, RAVariant(reweight=reweight, prior=prior), prior=PRIOR,
                      dist_day=torch.full((10,), 0.1), num_scales=4, cv_edge_mask="fixed", static_camera_p=0.25,
                      zero_pose_p=0.25, height=H, width=W, lr=1e-3)
    obj.train_mode()
    return obj


# RA's terms on this fixed batch before it stopped computing L_d and L_feat (the values it then discarded).
RA_TERMS_BEFORE = {"cd": 0.19059470295906067, "prior": -1.1546030691533815e-05, "cv": 0.3981623947620392,
                   "rot": 1.8937347476821742e-06, "trans": 8.622558311799366e-07, "loss": 0.5887483358383179}


def test_ra_computes_only_its_terms_and_they_are_unchanged(monkeypatch):
    from syn2real.losses import distill

    def unused(*args, **kwargs):
        raise AssertionError("RA does not use L_d or L_feat")

    monkeypatch.setattr(distill, "depth_pseudo_label_loss", unused)
    monkeypatch.setattr(distill, "feature_loss", unused)
    obj = _ra("kl")
    torch.manual_seed(5)  # the student's matching augmentation
    terms = obj.step(_batch(("day", "night")))
    assert list(terms) == list(RA_TERMS_BEFORE)
    for name, value in RA_TERMS_BEFORE.items():
        assert terms[name].item() == pytest.approx(value, rel=1e-5, abs=1e-12), name


@pytest.mark.filterwarnings("ignore:reduction. 'mean' divides")
def test_ra_code_direction_floors_the_student_histogram_as_the_authors(monkeypatch):
    import dataclasses

    import torch.nn.functional as F

    from syn2real.losses import histogram

    seen, soft, kl = {}, histogram.soft_histogram, histogram.kl_prior_loss

    def spy_soft(*args):
        seen["raw"] = soft(*args)
        return seen["raw"]

    def spy_kl(p_adv, *args):
        seen["p_adv"] = p_adv
        return kl(p_adv, *args)

    monkeypatch.setattr(histogram, "soft_histogram", spy_soft)
    monkeypatch.setattr(histogram, "kl_prior_loss", spy_kl)
    obj = _ra("kl", p=dataclasses.replace(RA, kl_direction="code"))
    terms = obj.step(_batch(("day", "night")))
    assert (seen["raw"] == 0).any()  # the untrained student leaves far bins empty: log 0 without the floor
    p_adv = seen["p_adv"]
    assert (p_adv > 0).all() and p_adv.sum().item() == pytest.approx(1.0)
    expected = RA.kl_weight * F.kl_div(p_adv.log(), obj.dist_day, reduction="mean")
    assert torch.isfinite(terms["prior"]) and terms["prior"].item() == pytest.approx(expected.item(), rel=1e-6)


def test_day_ground_truth_warping_supervises_the_pose_net():
    import dataclasses

    p = dataclasses.replace(DAY, warp_pose="ground_truth", init_depth=10.0)
    obj = DayObjective(_model(0, mono=True), p, num_scales=4, min_depth=0.1, max_depth=80.0, height=H, width=W)
    obj.on_epoch_start(0)
    obj.train_mode()
    terms = obj.step(_batch())
    assert terms["pose_gt"].item() > 0 and torch.isfinite(terms["loss"])
    terms["loss"].backward()
    assert _grad_norm(obj.trainable["pose"]) > 0


def test_disparity_bias_init_predicts_the_requested_depth():
    from syn2real.geometry import disp_to_depth
    from syn2real.train.objectives.day import init_disparity_bias

    model = _model(0, mono=True)
    init_disparity_bias(model.mono_depth, 10.0, 0.1, 80.0)
    for s in range(4):
        conv = model.mono_depth._conv("dispconv", s)
        disp = torch.sigmoid(conv.conv.bias)  # a zero feature map gives sigmoid(bias)
        torch.testing.assert_close(disp_to_depth(disp, 0.1, 80.0)[1], torch.tensor([10.0]), rtol=1e-5, atol=0)


def test_ground_truth_poses_are_mirrored_for_flipped_samples():
    from syn2real.train.objectives.day import ground_truth_poses

    T = torch.eye(4)
    T[:3, 3] = torch.tensor([0.3, 0.0, -1.0])  # right and forward
    yaw = torch.tensor(0.1)
    T[0, 0], T[0, 2], T[2, 0], T[2, 2] = yaw.cos(), yaw.sin(), -yaw.sin(), yaw.cos()
    batch = {("relative_pose", -1): torch.stack([T, T]), ("relative_pose", 1): torch.stack([T, T]),
             "flipped": torch.tensor([False, True])}
    out = ground_truth_poses(batch)[-1]
    torch.testing.assert_close(out[0], T)
    assert out[1][0, 3] == -0.3 and out[1][2, 3] == -1.0          # lateral motion mirrored, forward kept
    assert torch.isclose(out[1][0, 2], -T[0, 2]) and torch.isclose(out[1][2, 0], -T[2, 0])  # yaw mirrored


def test_ra_alphas_are_read_from_params():
    """train_ra.cd_weight, cv_weight and pose_weight scale L_cd, L_cv and L_T (the paper's alpha_1, 3, 4)."""
    import dataclasses

    def terms(p: TrainRAParams) -> dict:
        obj = RAObjective(_model(2), _model(1), _model(0), p, RAVariant(reweight=True, prior="none"), prior=PRIOR,
                          dist_day=None, num_scales=4, cv_edge_mask="fixed", static_camera_p=0.0, zero_pose_p=0.0,
                          height=H, width=W, lr=1e-3)
        obj.train_mode()
        with torch.no_grad():
            return obj.step(_batch(("night",)))

    base, scaled = terms(RA), terms(dataclasses.replace(RA, cd_weight=2.0, cv_weight=3.0, pose_weight=0.5))
    for name, factor in (("cd", 2.0), ("cv", 3.0), ("rot", 0.5), ("trans", 0.5)):
        assert base[name].item() > 0, name
        assert scaled[name].item() == pytest.approx(factor * base[name].item(), rel=1e-5), name


def _adaptation(kind: str, cast_to: torch.dtype | None):
    """SA (sa-cv weights) or RA (ra-full) on seed-0/1 networks; frozen weights cast to `cast_to` if given."""
    if kind == "sa":
        obj = SAObjective(_model(1), _model(0).eval().requires_grad_(False), SAVariant(1.0, 1.0, 1.0, 0.0),
                          num_scales=4, cv_edge_mask="fixed", static_camera_p=0.25, zero_pose_p=0.25, height=H, width=W)
    else:
        obj = _ra("kl")
    if cast_to is not None:
        obj.cast_frozen_weights(cast_to)
    obj.train_mode()
    return obj


def _bf16_step(obj) -> tuple[dict, list]:
    torch.manual_seed(3)  # the same matching augmentation draw on both paths
    with torch.autocast("cpu", dtype=torch.bfloat16):
        terms = obj.step(_batch(("day", "night")))
    terms["loss"].backward()
    return {k: v.detach() for k, v in terms.items()}, [p.grad for p in obj.trainable_parameters()]


@pytest.mark.parametrize("kind", ["sa", "ra"])
def test_frozen_weights_cast_once_to_bf16_give_bit_identical_losses_and_gradients(kind):
    plain_terms, plain_grads = _bf16_step(_adaptation(kind, None))
    cast = _adaptation(kind, torch.bfloat16)
    layers = [m for frozen in cast.frozen.values() for m in frozen.modules()]
    convs = [m for m in layers if isinstance(m, torch.nn.Conv2d)]
    bns = [m for m in layers if isinstance(m, torch.nn.BatchNorm2d)]
    assert convs and all(m.weight.dtype == torch.bfloat16 for m in convs)
    assert bns and all(m.weight.dtype == m.running_var.dtype == torch.float32 for m in bns)
    cast_terms, cast_grads = _bf16_step(cast)
    # tolerance 0: autocast runs these convolutions in bf16 anyway, so only the per-call cast disappears
    assert plain_terms.keys() == cast_terms.keys() and plain_terms["loss"] != 0
    for name in plain_terms:
        torch.testing.assert_close(cast_terms[name], plain_terms[name], rtol=0, atol=0, msg=name)
    assert sum(g is not None for g in plain_grads) > 0
    for a, b in zip(plain_grads, cast_grads):
        assert (a is None) == (b is None) and (a is None or torch.equal(a, b))


def test_prepare_modules_casts_frozen_weights_only_for_low_precision():
    import dataclasses
    from pathlib import Path

    from syn2real.config import load_params
    from syn2real.train.loop import prepare_modules

    train = load_params(Path(__file__).resolve().parents[1] / "params.yaml")["train"]
    for precision, dtype in (("fp32", torch.float32), ("bf16", torch.bfloat16)):
        obj = _adaptation("sa", None)
        prepare_modules(obj, dataclasses.replace(train, precision=precision, channels_last=False, compile=False))
        assert obj.day.encoder.layer0[0].weight.dtype == dtype
        assert obj.student.encoder.layer0[0].weight.dtype == torch.float32  # the trainable net never


@pytest.mark.parametrize("kind", ["sa", "ra"])
def test_frozen_teachers_run_once_per_step_in_eval_mode_without_autograd(kind):
    obj = _adaptation(kind, None)
    calls: list[tuple[str, bool, bool, bool]] = []
    for name, part in obj.frozen.items():
        part.register_forward_hook(lambda m, i, out, name=name: calls.append(
            (name, m.training, torch.is_grad_enabled(),
             any(t.requires_grad for t in (out if isinstance(out, (list, tuple)) else [out])
                 if isinstance(t, torch.Tensor)))))
    obj.step(_batch(("day", "night")))
    used = ("encoder", "depth", "pose_encoder", "pose")
    expected = [n for n in obj.frozen if n.split(".")[-1] in used]
    assert sorted(c[0] for c in calls) == sorted(expected)  # each frozen network exactly once per step
    assert not any(training or grad or requires for _, training, grad, requires in calls)
