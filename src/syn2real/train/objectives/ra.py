"""Real Adaptation (paper §3.3): L_real = α1 L_cd + α2 L_KL + α3 L_cv + α4 L_T (ra-gan: GAN instead of KL).

Frozen day model and frozen SA model (Φ_syn) both predict on the same real `color` frames of every
condition, once per batch under no_grad; the student (initialised from the SA model) sees `color_aug`.
The α are train_ra.cd_weight, kl_weight (gan_weight), cv_weight and pose_weight.
C = exp(-beta |D_syn - D_day| / D_syn) (`denominator: code` divides by D_day), W = C + epsilon (W = 1 for
`reweight: false`); L_cd = mean W |D_real - D_syn| / D_real (code: / D_syn) per scale. The KL prior compares
the soft histogram of the student's scale-0 depth on the batch's ADVERSE samples with Dist_day
(`kl_direction: code` floors and renormalises that histogram as the authors' code does). In ra-gan a
DepthDiscriminator (own Adam) learns day-model depth on daytime samples vs student depth on adverse ones.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from torch import Tensor

from syn2real.config import PriorParams, RAVariant, TrainRAParams
from syn2real.losses import adversarial, histogram
from syn2real.losses.reweight import consistency_map, reweight, reweighted_pseudo_label_loss
from syn2real.train import distributed
from syn2real.train.objectives.base import ModuleObjective
from syn2real.train.objectives.sa import (STUDENT_PARTS, cost_volume_term, depths, pose_terms, student_pass,
                                          teacher_pass)

LD_DENOMINATOR = {"paper": "student", "code": "teacher"}
GAN_BETAS = (0.5, 0.999)  # pix2pix/CycleGAN discriminator Adam


class RAObjective(ModuleObjective):
    """Student on real images of all conditions against frozen Φ_syn (pseudo-labels) and Φ_day (for C).

    Paper: Eq. (16)
    """

    def __init__(self, student: Any, sa: Any, day: Any, p: TrainRAParams, variant: RAVariant, *,
                 prior: PriorParams, dist_day: Tensor | None, num_scales: int, cv_edge_mask: str,
                 static_camera_p: float, zero_pose_p: float, height: int, width: int, lr: float) -> None:
        self.student, self.sa, self.day, self.p, self.variant, self.prior = student, sa, day, p, variant, prior
        self.num_scales, self.cv_edge_mask, self.height, self.width = num_scales, cv_edge_mask, height, width
        self.static_p, self.zero_p = static_camera_p, zero_pose_p
        self.trainable = {name: getattr(student, name) for name in STUDENT_PARTS}
        self.frozen = {f"sa.{n}": getattr(sa, n) for n in STUDENT_PARTS}
        self.frozen.update({f"day.{n}": getattr(day, n) for n in STUDENT_PARTS})
        self.freeze_frozen()
        self.dist_day = dist_day
        if variant.prior == "kl" and dist_day is None:
            raise ValueError("ra variant with prior 'kl' needs dist_day (the prior stage's table)")
        self.disc = self.disc_opt = None
        self._pending: tuple[Tensor, Tensor] | None = None
        if variant.prior == "gan":
            self.disc = adversarial.DepthDiscriminator().to(self.device)
            self.disc_opt = torch.optim.Adam(self.disc.parameters(), lr=lr, betas=GAN_BETAS)

    def modules(self) -> dict[str, torch.nn.Module]:
        return {**super().modules(), **({"discriminator": self.disc} if self.disc is not None else {})}

    def train_mode(self) -> None:
        super().train_mode()
        if self.p.batch_norm == "frozen":  # weights adapt, the SA model's BN statistics stay
            for part in self.trainable.values():
                for m in part.modules():
                    if isinstance(m, torch.nn.modules.batchnorm._BatchNorm):
                        m.eval()
        if self.disc is not None:
            self.disc.train()

    def _cd(self, student: dict, sa_out: dict, day_out: dict) -> Tensor:
        d_real, d_syn, d_day = depths(student, self.num_scales), depths(sa_out, self.num_scales), \
            depths(day_out, self.num_scales)
        weight = None
        if self.variant.reweight:
            weight = [reweight(consistency_map(s, d, self.p.beta, self.p.denominator), self.p.epsilon)
                      for s, d in zip(d_syn, d_day)]
        return reweighted_pseudo_label_loss(d_real, d_syn, weight, LD_DENOMINATOR[self.p.denominator])

    def _prior(self, student: dict, day_out: dict, batch: dict) -> Tensor:
        conditions = list(batch["condition"])
        adverse = torch.tensor([c != "day" for c in conditions], device=self.device)
        depth = student[("depth", 0)].float()
        zero = depth.new_zeros(())
        if self.variant.prior == "none" or not adverse.any():
            self._pending = None
            return zero
        if self.variant.prior == "kl":
            p_adv = histogram.soft_histogram(depth[adverse], self.prior.num_bins, self.prior.min_depth,
                                             self.prior.max_depth, self.prior.softness)
            if self.p.kl_direction == "code":  # the authors' floor: their log(P_adv) has no other
                p_adv = histogram.floor_histogram(p_adv, depth[adverse].numel())
            return self.p.kl_weight * histogram.kl_prior_loss(p_adv, self.dist_day.to(p_adv), self.p.kl_direction)
        real = day_out[("depth", 0)].float()[~adverse]
        self._pending = (real, depth[adverse].detach()) if len(real) else None
        return self.p.gan_weight * adversarial.generator_loss(self.disc(depth[adverse]))

    def step(self, batch: dict) -> dict[str, Tensor]:
        day_out = teacher_pass(self.day, batch, "color", False, self.cv_edge_mask)
        need_hl = self.p.cv_weight > 0  # the high-level volumes only feed L_cv
        sa_out = teacher_pass(self.sa, batch, "color", need_hl, self.cv_edge_mask)
        student = student_pass(self.student, batch, need_hl, self.cv_edge_mask, self.static_p, self.zero_p)
        # Only the terms L_real uses: L_cd replaces SA's L_d, and L_feat is not part of it.
        terms = {"cd": self.p.cd_weight * self._cd(student, sa_out, day_out),
                 "prior": self._prior(student, day_out, batch),
                 "cv": cost_volume_term(student, sa_out, self.p.cv_weight),
                 **pose_terms(student, sa_out, self.p.pose_weight)}
        terms["loss"] = torch.stack(list(terms.values())).sum()
        return terms

    def after_step(self) -> None:
        """One discriminator update on the batch's day-model (real) and student (fake) adverse depth."""
        if self.disc is None:
            return
        self.disc_opt.zero_grad(set_to_none=True)
        if self._pending is not None:
            real, fake = self._pending
            loss = adversarial.discriminator_loss(self.disc(real), self.disc(fake))
            loss.backward()
        distributed.all_reduce_gradients(self.disc.parameters(), distributed.current())
        if any(p.grad is not None for p in self.disc.parameters()):
            self.disc_opt.step()
        self._pending = None

    def extra_state(self) -> dict[str, Any]:
        if self.disc is None:
            return {}
        return {"discriminator": self.disc.state_dict(), "discriminator_opt": self.disc_opt.state_dict()}

    def load_extra_state(self, state: dict[str, Any]) -> None:
        if self.disc is not None and state:
            self.disc.load_state_dict(state["discriminator"])
            self.disc_opt.load_state_dict(state["discriminator_opt"])

    def export(self, folder: Path) -> None:
        from syn2real.models import save_weights_folder

        save_weights_folder(self.student, folder, self.height, self.width)
