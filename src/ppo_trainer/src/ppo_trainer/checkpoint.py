"""Trainer checkpoints: everything needed to resume as if never stopped.

One torch file: the model's keys of `model_state` ("config", "model", "policy_version",
"training_step", what `export --checkpoint` reads through `load_model`) plus the optimiser, the
shuffling generator, the reward and observation normalisation statistics, the counters and
every RNG state. Written to a temp file in the same directory, fsynced, then os.replace'd: a
kill at any moment leaves the previous checkpoint or the new one, never a torn file.
"""

from __future__ import annotations

import io
import os
import random
from typing import Any, Dict, Optional, Tuple

import numpy as np
import torch

from ppo_trainer.model import PolicyConfig, PolicyNet
from ppo_trainer.weights import write_bytes_atomic

FORMAT = "ppo_trainer.checkpoint/1"


def rng_state() -> Dict[str, Any]:
    return {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}


def set_rng_state(s: Dict[str, Any]) -> None:
    torch.set_rng_state(s["torch"])
    np.random.set_state(s["numpy"])
    random.setstate(s["python"])


def model_state(model: PolicyNet, policy_version: int, training_step: int) -> Dict[str, Any]:
    """The keys of a checkpoint that describe the model; a trainer adds its own."""
    return {"config": model.config.to_dict(), "model": model.state_dict(),
            "policy_version": int(policy_version), "training_step": int(training_step)}


def save(path: str, state: Dict[str, Any]) -> None:
    """state must hold `model_state`'s keys; RNG states are added here."""
    for k in ("config", "model", "policy_version", "training_step"):
        if k not in state:
            raise ValueError(f"checkpoint state needs {k!r}")
    buf = io.BytesIO()
    torch.save({**state, "format": FORMAT, "rng": rng_state()}, buf)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    write_bytes_atomic(path, buf.getvalue())


def load(path: str, restore_rng: bool = True) -> Optional[Dict[str, Any]]:
    """The saved state, or None if there is no checkpoint at path."""
    if not os.path.exists(path):
        return None
    state = torch.load(path, map_location="cpu")
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise ValueError(f"{path}: not a {FORMAT} checkpoint")
    if restore_rng:
        set_rng_state(state["rng"])
    return state


def load_model(path: str) -> Tuple[PolicyNet, Dict[str, Any]]:
    """The checkpoint's model and its whole state, leaving the RNGs alone."""
    state = load(path, restore_rng=False)
    if state is None:
        raise FileNotFoundError(f"{path}: no checkpoint")
    model = PolicyNet(PolicyConfig.from_dict(state["config"]))
    model.load_state_dict(state["model"])
    return model, state
