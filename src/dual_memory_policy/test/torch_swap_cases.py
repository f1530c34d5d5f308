"""Writes the torch reference of weight swaps mid-episode for test_policy_continue.cpp.

    torch_swap_cases.py A.uavw B.uavw OUT_PREFIX

One episode of ROWS steps is flown by A for rows [0, 50), B for [50, 330), A for [330, 360)
and B for [360, ROWS): the first swap has less than n_layers*(W-1) = 126 observations behind
it (the context reaches the episode start), the others more than 300, and the last one's
context spans steps of both files. The expected outputs are what the
trainer computes for a chunk that starts at a swap (ppo.build_batch and ppo.forward): the LSTM
state before its first step, which is the previous weights' (stale), and the context of the
episode's previous min(step, 126) observations encoded with the chunk's weights
(PolicyNet.encode_context, zero-padded on the left with the episode's first step flagged, as
build_batch lays it out), pe of absolute episode steps.

Writes OUT_PREFIX_in.npy, float32 (ROWS, 2 + obs_dim): column 0 = 1 at the episode start,
column 1 = the file that steps the row (0 = A, 1 = B), then the raw observation; and
OUT_PREFIX_out.npy, float32 (ROWS, 10): mean(4), log_std(4), value, gate_mean (NaN without a
gate).
"""

import sys
from typing import List, Optional, Tuple

import numpy as np
import torch

from ppo_trainer.model import OUTPUT_COLUMNS, PolicyNet
from ppo_trainer.ppo import context_length
from ppo_trainer.weights import load_policy

torch.set_num_threads(1)

ROWS = 420
SWAPS = (50, 330, 360)  # rows where the other file takes over


def observations(rows: int, obs_dim: int, seed: int) -> np.ndarray:
    """Raw observations shaped like DESIGN 4.2: ranges in [0, 1], small other terms."""
    rng = np.random.default_rng(seed)
    obs = rng.normal(0.0, 0.5, (rows, obs_dim)).astype(np.float32)
    obs[:, :360] = rng.uniform(0.0, 1.0, (rows, 360))
    return obs


@torch.no_grad()
def segment(model: PolicyNet, obs: torch.Tensor, lo: int, hi: int,
            state: Optional[Tuple[torch.Tensor, torch.Tensor]]):
    """Rows [lo, hi) of the episode under `model`, continuing the memory at step lo."""
    c = model.config
    n = hi - lo
    starts = torch.zeros(1, n, dtype=torch.bool)
    starts[0, 0] = lo == 0
    steps = torch.arange(lo, hi)[None]
    context = None
    C = context_length(model)
    if C and lo > 0:
        k = min(lo, C)
        ctx_obs = torch.zeros(1, C, c.obs_dim)
        ctx_obs[0, C - k:] = obs[lo - k:lo]
        ctx_steps = torch.zeros(1, C, dtype=torch.long)
        ctx_steps[0, C - k:] = torch.arange(lo - k, lo)
        ctx_starts = torch.zeros(1, C, dtype=torch.bool)
        ctx_starts[0, C - k] = lo - k == 0
        context = model.encode_context(ctx_obs, ctx_starts, ctx_steps)
    return model(obs[lo:hi][None], starts, steps, state, context)


def main(path_a: str, path_b: str, prefix: str) -> None:
    models: List[PolicyNet] = [load_policy(p)[0].eval() for p in (path_a, path_b)]
    c = models[0].config
    obs_np = observations(ROWS, c.obs_dim, seed=17)
    obs = torch.from_numpy(obs_np)
    bounds = [0, *SWAPS, ROWS]
    out = np.full((ROWS, OUTPUT_COLUMNS), np.nan, dtype=np.float32)
    file_of_row = np.zeros(ROWS, dtype=np.float32)
    a = c.act_dim
    state = None
    for i, (lo, hi) in enumerate(zip(bounds, bounds[1:])):
        model = models[i % 2]
        file_of_row[lo:hi] = i % 2
        r = segment(model, obs, lo, hi, state)
        state = r.lstm_state
        out[lo:hi, :a] = r.mean[0].numpy()
        out[lo:hi, a:2 * a] = r.log_std.numpy()
        out[lo:hi, 2 * a] = r.value[0].numpy()
        if r.gate_mean is not None:
            out[lo:hi, 2 * a + 1] = r.gate_mean[0].numpy()
    table = np.zeros((ROWS, 2 + c.obs_dim), dtype=np.float32)
    table[0, 0] = 1.0
    table[:, 1] = file_of_row
    table[:, 2:] = obs_np
    np.save(prefix + "_in.npy", table)
    np.save(prefix + "_out.npy", out)


if __name__ == "__main__":
    main(*sys.argv[1:4])
