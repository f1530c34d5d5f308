"""ppo_trainer.run_check, the verdict of scripts/chaos_train.sh: it passes a run whose log and
weights are whole, and names a hole, a duplicate, a step jump, a missing row and foreign weights."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path
from typing import Dict, List

import torch

from ppo_trainer import checkpoint as ckpt
from ppo_trainer.model import PolicyConfig, PolicyNet
from ppo_trainer.run_check import check_run, check_updates
from ppo_trainer.train_log import UPDATE_COLUMNS, TrainLog
from ppo_trainer.weights import encode_weight_file, write_bytes_atomic


def rows(steps: List[int]) -> List[Dict[str, str]]:
    out, total = [], 0
    for i, n in enumerate(steps, start=1):
        total += n
        out.append({**{c: "0" for c in UPDATE_COLUMNS}, "update": str(i), "policy_version": str(i),
                    "batch_steps": str(n), "training_step": str(total)})
    return out


def test_a_whole_log_passes_and_each_kind_of_hole_is_named() -> None:
    good = rows([512, 530, 512])
    assert check_updates(good, 3, 1554) == []
    hole = [good[0], good[2]]
    assert "expected 2 (a hole or a duplicate)" in check_updates(hole, 3, 1554)[0]
    dup = [good[0], good[1], good[1], good[2]]
    assert "expected 3 (a hole or a duplicate)" in check_updates(dup, 3, 1554)[0]
    jump = [good[0], {**good[1], "training_step": "2048"}, good[2]]
    assert "training_step 2048, expected 1042" in check_updates(jump, 3, 1554)[0]
    assert "the checkpoint is at update 4" in check_updates(good, 4, 1554)[0]
    torn = [good[0], {**good[1], "checkpoint_s": None}]
    assert "incomplete" in check_updates(torn, 2, 1042)[0]


def make_run(run_dir: Path, model: PolicyNet, update: int, steps: int) -> None:
    log = TrainLog(str(run_dir / "logs"))
    for r in rows([steps // update] * update):
        log.log_update(r)
    log.close()
    (run_dir / "weights").mkdir()
    data = encode_weight_file(model, update, steps, reference_form="sequence")
    for name in (f"policy_{update:06d}.uavw", "policy_latest.uavw"):
        write_bytes_atomic(str(run_dir / "weights" / name), data)
    ckpt.save(str(run_dir / "checkpoint.pt"), {**ckpt.model_state(model, update, steps), "update": update})


def test_weights_must_be_the_checkpoints(tmp_path: Path) -> None:
    torch.manual_seed(0)
    model = PolicyNet(PolicyConfig(variant="mlp"))
    make_run(tmp_path / "run", model, 3, 1536)
    assert check_run(str(tmp_path / "run"), min_steps=1500) == []
    assert "fewer than 2000" in check_run(str(tmp_path / "run"), min_steps=2000)[0]
    other = PolicyNet(PolicyConfig(variant="mlp"))
    write_bytes_atomic(str(tmp_path / "run" / "weights" / "policy_latest.uavw"),
                       encode_weight_file(other, 3, 1536, reference_form="sequence"))
    assert any("differs" in p for p in check_run(str(tmp_path / "run")))
    shutil.copy(tmp_path / "run" / "weights" / "policy_latest.uavw", tmp_path / "run" / "weights" / "policy_000003.uavw")
    assert any("is not the checkpoint model's" in p for p in check_run(str(tmp_path / "run")))
    with open(tmp_path / "run" / "weights" / "policy_000003.uavw", "r+b") as f:
        f.seek(200)
        f.write(b"\xff\xff")
    assert any("refused" in p for p in check_run(str(tmp_path / "run")))
