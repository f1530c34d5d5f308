"""Generalised advantage estimation (paper eq. 17) over one segment of consecutive steps.

A segment never crosses an episode: its last step is where it ends (termination, truncation, a
gap, or just the end of the data so far). Termination means the next state's value is 0
(no bootstrap); anything else bootstraps from the value of the observation after the step.
"""

from __future__ import annotations

from typing import Tuple

import numpy as np


def gae(rewards: np.ndarray, values: np.ndarray, bootstrap_value: float, terminated: bool,
        gamma: float = 0.99, lam: float = 0.95) -> Tuple[np.ndarray, np.ndarray]:
    """(advantages, returns) of a segment of T steps.

    rewards, values: (T,) the (scaled) reward of each step and the value of its observation;
    bootstrap_value: value of the observation after the last step (used unless terminated).
    delta_t = r_t + gamma * V_{t+1} - V_t, A_t = delta_t + gamma * lam * A_{t+1}, returns = A + V.
    """
    rewards = np.asarray(rewards, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    n = rewards.shape[0]
    if values.shape != (n,):
        raise ValueError(f"values {values.shape} and rewards {rewards.shape} differ")
    next_values = np.empty(n)
    next_values[:-1] = values[1:]
    if n:
        if not terminated and not np.isfinite(bootstrap_value):
            raise ValueError("a segment that does not terminate needs a finite bootstrap value")
        next_values[-1] = 0.0 if terminated else bootstrap_value
    deltas = rewards + gamma * next_values - values
    adv = np.empty(n)
    running = 0.0
    for t in range(n - 1, -1, -1):
        running = deltas[t] + gamma * lam * running
        adv[t] = running
    return adv.astype(np.float32), (adv + values).astype(np.float32)
