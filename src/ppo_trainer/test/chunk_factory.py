"""Hand-made rollout chunks for the trainer's tests (not a test module)."""

from __future__ import annotations

import math
from typing import Optional, Tuple

import numpy as np

from ppo_trainer import lcm_codec as codec
from ppo_trainer.lcm_codec import Chunk
from ppo_trainer.observation import OBS_DIM


def make_chunk(first_step: int = 0, n: int = 32, producer_id: int = 1, run_id: int = 1, episode_id: int = 0,
               sequence: int = 0, version: int = 0, obs_dim: int = OBS_DIM, end_reason: int = codec.END_NONE,
               bootstrap: float = math.nan, memory_start: int = 0, lstm_dim: int = 128,
               reward: float = 1.0, seed: Optional[int] = None, end_outcome: Optional[int] = None,
               end_position: Tuple[float, float, float] = (0.0, 0.0, 0.0), end_layout: int = 0,
               end_movers: int = 0) -> Chunk:
    """Observation row t holds the episode step index in column 0 (and noise elsewhere), so a
    test can tell which steps ended up where. end_outcome defaults to the first outcome of the
    end reason (success, crashed_floor, out_back, timeout; none for a producer end)."""
    if end_outcome is None:
        end_outcome = {codec.END_GOAL: 1, codec.END_CRASH: 2, codec.END_OUT_OF_BOUNDS: 6,
                       codec.END_TIME_LIMIT: codec.OUTCOME_TIMEOUT}.get(end_reason, codec.OUTCOME_NONE)
    rng = np.random.default_rng(first_step if seed is None else seed)
    obs = rng.uniform(0, 1, (n, obs_dim)).astype(np.float32)
    obs[:, 0] = np.arange(first_step, first_step + n)
    terminated = np.zeros(n, bool)
    truncated = np.zeros(n, bool)
    if end_reason in (codec.END_GOAL, codec.END_CRASH, codec.END_OUT_OF_BOUNDS):
        terminated[-1] = True
        bootstrap = 0.0
    elif end_reason in (codec.END_TIME_LIMIT, codec.END_PRODUCER):
        truncated[-1] = True
        if not math.isfinite(bootstrap):
            bootstrap = 0.5
    terms = np.zeros((n, 5), np.float32)
    terms[:, 4] = reward
    if end_reason == codec.END_GOAL:
        terms[-1, 0] = 1000.0
    return Chunk(producer_id=producer_id, run_id=run_id, episode_id=episode_id, sequence=sequence,
                 first_step=first_step, memory_start=memory_start, policy_version=version, obs=obs,
                 u=rng.normal(0, 1, (n, 4)).astype(np.float32), log_prob=np.full(n, -3.0, np.float32),
                 value=np.linspace(0.0, 1.0, n).astype(np.float32), reward=terms.sum(axis=1),
                 reward_terms=terms, collided=np.zeros(n, bool), terminated=terminated,
                 truncated=truncated, end_reason=end_reason, end_outcome=end_outcome, end_position=end_position,
                 end_layout=end_layout, end_movers=end_movers,
                 lstm_h=np.full(lstm_dim, 0.1, np.float32) if lstm_dim else None,
                 lstm_c=np.full(lstm_dim, -0.1, np.float32) if lstm_dim else None,
                 bootstrap_value=bootstrap)
