"""The weights card (CARD.md) every exported weights folder carries: data, params digest, schedule, verdict."""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from test_train_loop import _train  # noqa: E402

from syn2real.train import card  # noqa: E402

RECORD = {"steps": 96, "epochs": 2, "final": {"loss": 0.5, "photo": 0.25}, "world_size": 1, "stage": "train_sa",
          "variant": "sa-cv", "samples": 48, "train": {"batch_size": 8, "gamma": 0.5, "step_size": 10,
                                                      "precision": "bf16", "seed": 1},
          "config": {"dataset": "nuscenes", "inputs": "0123456789abcdef"},
          "convergence": {"converged": False, "checks": [
              {"name": "loss_plateau", "passed": False, "note": "last window 3 % below the one before | x"}]}}


def _rows(text: str) -> dict[str, str]:
    return {line.split(" | ")[0][2:]: line.split(" | ", 1)[1][:-2] for line in text.splitlines()
            if line.startswith("| ") and not line.startswith("| |")}


def test_card_by_hand():
    rows = _rows(card.render(Path("/somewhere/models/nuscenes/sa-cv"), RECORD, 1e-4))
    assert rows["stage"] == "`train_sa --variant sa-cv`"
    assert rows["data"] == ("dataset `nuscenes`, 48 training samples, inputs digest `0123456789abcdef` "
                            "(index, paired data or prior, teacher weights)")
    assert rows["schedule"] == ("2 epochs, 96 steps of global batch 8, Adam lr 0.0001 (StepLR x0.5 every 10 "
                                "epochs), precision bf16, seed 1, 1 process(es)")
    assert rows["converged"] == "no: loss_plateau failed (last window 3 % below the one before / x)"
    assert rows["final losses"] == "loss 0.5, photo 0.25"
    assert "`reports/metrics/<test>/nuscenes-sa-cv-<frames>.json`" in rows["test metrics"]
    assert "/somewhere" not in card.render(Path("/somewhere/models/nuscenes/sa-cv"), RECORD, 1e-4)


def test_params_digest_follows_the_settings_only():
    other_seed = {**RECORD, "train": {**RECORD["train"], "seed": 2}}
    other_loss = {**RECORD, "final": {"loss": 9.0}}
    assert card.params_digest(RECORD) != card.params_digest(other_seed)
    assert card.params_digest(RECORD) == card.params_digest(other_loss)


def test_converged_and_not_judged():
    yes = {**RECORD, "convergence": {"converged": True, "checks": [{"name": "loss_plateau", "passed": True}]}}
    assert _rows(card.render(Path("m/d/r"), yes, 1e-4))["converged"] == "yes: loss_plateau passed"
    none = {k: v for k, v in RECORD.items() if k != "convergence"}
    assert _rows(card.render(Path("m/d/r"), none, 1e-4))["converged"].startswith("not judged")


def test_every_exported_folder_has_a_card_matching_its_train_json(tmp_path):
    out = tmp_path / "models" / "toy" / "run"
    _train(out, tmp_path / "s")
    record = json.loads((out / "train.json").read_text())
    text = (out / card.CARD_FILE).read_text()
    assert text == card.render(out, record, 5e-2)  # the toy's lr
    rows = _rows(text)
    assert rows["params digest"].startswith(f"`{card.params_digest(record)}`")
    assert rows["schedule"].startswith("3 epochs, 18 steps of global batch 4, Adam lr 0.05")
