"""Checks a training run directory after faults (scripts/chaos_train.sh): its updates.csv has no
hole and its final weights are the checkpoint's.

    python -m ppo_trainer.run_check RUN_DIR [--min-steps N]

No hole in updates.csv: every row complete; `update` exactly 1, 2, ..., N in file order (no gap,
no duplicate, nothing after), N the checkpoint's update; `policy_version` equal to `update` (each
update makes one version); `training_step` grows by each row's `batch_steps` from 0 (nothing
trained twice or skipped) and ends at the checkpoint's training step. Wall time restarts at each
resume and is not checked. Final weights: policy_NNNNNN.uavw of version N and policy_latest.uavw
are the same bytes, pass the full check of `ppo_trainer.weights` (SHA-256, header, tensor table,
reference replay), name version N and the checkpoint's training step, and hold exactly the
checkpoint model's tensors. Prints one line per problem and a PASS or FAIL line; exit 0 on pass.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
from typing import Any, Dict, List, Optional

import numpy as np

from ppo_trainer import checkpoint as ckpt
from ppo_trainer.train_log import UPDATE_COLUMNS
from ppo_trainer.weights import WeightFileError, read_weight_file


def check_updates(rows: List[Dict[str, Optional[str]]], last_update: int, last_step: int) -> List[str]:
    """Problems of updates.csv's rows against the checkpoint's update and training step."""
    problems: List[str] = []
    step = 0
    for i, row in enumerate(rows, start=1):
        missing = [c for c in UPDATE_COLUMNS if row.get(c) is None]
        if missing or None in row:
            problems.append(f"updates.csv row {i}: incomplete ({len(missing)} fields missing or extra fields)")
            return problems
        if row["update"] != str(i):
            problems.append(f"updates.csv row {i}: update {row['update']}, expected {i} (a hole or a duplicate)")
            return problems
        if row["policy_version"] != str(i):
            problems.append(f"updates.csv update {i}: policy_version {row['policy_version']}, expected {i}")
        step += int(row["batch_steps"])
        if int(row["training_step"]) != step:
            problems.append(f"updates.csv update {i}: training_step {row['training_step']}, expected {step} "
                            f"(the previous one + batch_steps {row['batch_steps']})")
            return problems
    if len(rows) != last_update:
        problems.append(f"updates.csv has {len(rows)} updates, the checkpoint is at update {last_update}")
    if step != last_step:
        problems.append(f"updates.csv ends at training step {step}, the checkpoint at {last_step}")
    return problems


def check_weights(weights_dir: str, state: Dict[str, Any]) -> List[str]:
    """Problems of the final weight files against the checkpoint's state."""
    version, step = int(state["policy_version"]), int(state["training_step"])
    final = os.path.join(weights_dir, f"policy_{version:06d}.uavw")
    latest = os.path.join(weights_dir, "policy_latest.uavw")
    problems: List[str] = []
    for path in (final, latest):
        if not os.path.exists(path):
            return [f"{path}: missing"]
    with open(final, "rb") as a, open(latest, "rb") as b:
        if a.read() != b.read():
            problems.append(f"{latest} differs from {final}")
    try:
        wf = read_weight_file(final)
    except WeightFileError as e:
        return problems + [f"{final}: refused: {e}"]
    if int(wf.header["policy_version"]) != version or int(wf.header["training_step"]) != step:
        problems.append(f"{final}: header says version {wf.header['policy_version']} step "
                        f"{wf.header['training_step']}, the checkpoint {version} / {step}")
    for name, tensor in state["model"].items():
        if name not in wf.tensors or not np.array_equal(wf.tensors[name], tensor.numpy()):
            problems.append(f"{final}: tensor {name} is not the checkpoint model's")
    return problems


def check_run(run_dir: str, min_steps: int = 0) -> List[str]:
    state = ckpt.load(os.path.join(run_dir, "checkpoint.pt"), restore_rng=False)
    if state is None:
        return [f"{run_dir}: no checkpoint.pt"]
    with open(os.path.join(run_dir, "logs", "updates.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    problems = check_updates(rows, int(state["update"]), int(state["training_step"]))
    if int(state["training_step"]) < min_steps:
        problems.append(f"the checkpoint is at training step {state['training_step']}, fewer than {min_steps}")
    return problems + check_weights(os.path.join(run_dir, "weights"), state)


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir")
    p.add_argument("--min-steps", type=int, default=0, help="training steps the run must have reached")
    args = p.parse_args(argv)
    problems = check_run(args.run_dir, args.min_steps)
    for line in problems:
        print(f"run_check: {line}")
    state = ckpt.load(os.path.join(args.run_dir, "checkpoint.pt"), restore_rng=False) if not problems else None
    if state is None:
        print(f"run_check: FAIL ({len(problems)} problems) in {args.run_dir}")
        return 1
    print(f"run_check: PASS: {args.run_dir}: updates 1..{state['update']} without a hole, "
          f"{state['training_step']} steps, final weights v{state['policy_version']} verify")
    return 0


if __name__ == "__main__":
    sys.exit(main())
