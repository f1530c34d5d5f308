"""Runs a weight file through the torch streaming model: the Python twin of `policy_replay`.

    python -m ppo_trainer.replay WEIGHTS IN.npy OUT.npy

IN is float32 (T, 1 + obs_dim = 372): column 0 is 1.0 where an episode starts (else 0.0), the rest the raw
observation. OUT is float32 (T, 10): mean of u (4), log_std (4), value, gate mean (NaN without
a gate), the layout of reference.outputs (docs/weight_format.md).
"""

from __future__ import annotations

import argparse
import sys
from typing import List, Optional

import numpy as np
import torch

from ppo_trainer.model import replay_stream
from ppo_trainer.weights import WeightFileError, load_policy


class ReplayInputError(ValueError):
    pass


def check_inputs(inputs: np.ndarray, obs_dim: int) -> None:
    if inputs.dtype != np.float32:
        raise ReplayInputError(f"inputs must be float32, got {inputs.dtype}")
    if inputs.ndim != 2 or inputs.shape[1] != 1 + obs_dim or inputs.shape[0] < 1:
        raise ReplayInputError(f"inputs must have shape (T >= 1, {1 + obs_dim}), got {inputs.shape}")
    flags = inputs[:, 0]
    if not np.isin(flags, (0.0, 1.0)).all():
        row = int(np.argwhere(~np.isin(flags, (0.0, 1.0)))[0, 0])
        raise ReplayInputError(f"column 0 must be 0.0 or 1.0 (episode start), row {row} has {flags[row]!r}")
    if not np.isfinite(inputs).all():
        row, col = (int(i) for i in np.argwhere(~np.isfinite(inputs))[0])
        raise ReplayInputError(f"non-finite value {inputs[row, col]!r} at row {row}, column {col}")


def replay_file(weights_path: str, in_path: str, out_path: str) -> np.ndarray:
    model, _ = load_policy(weights_path)
    try:
        inputs = np.load(in_path, allow_pickle=False)
    except ValueError as err:
        raise ReplayInputError(f"{in_path}: not a plain .npy array: {err}") from None
    check_inputs(inputs, model.config.obs_dim)
    out = replay_stream(model, inputs)
    np.save(out_path, out)
    return out


def main(argv: Optional[List[str]] = None) -> int:
    torch.set_num_threads(1)
    p = argparse.ArgumentParser(description="Replay observations through a weight file (torch, streaming).")
    p.add_argument("weights")
    p.add_argument("inputs", help="IN.npy, float32 (T, 1 + obs_dim = 372)")
    p.add_argument("outputs", help="OUT.npy, float32 (T, 10)")
    args = p.parse_args(argv)
    try:
        out = replay_file(args.weights, args.inputs, args.outputs)
    except (WeightFileError, ReplayInputError, OSError) as err:
        print(f"replay: {err}", file=sys.stderr)
        return 2
    print(f"wrote {args.outputs}: {out.shape[0]} rows")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
