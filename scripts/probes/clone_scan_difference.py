"""Offline probe (docs/training.md, "Probes H and V"): would the paper's scan difference make the
oracle's labels easier to clone?

    python scripts/probes/clone_scan_difference.py --demos RUN/dagger/demos_1[12]_*.bin \
        --init src/dual_memory_policy/weights/dual_gate.uavw [--diff] [--epochs 2] [--lr 1e-4]

Clones the file on the demonstrations as DAgger does (batch 4, decision weight 10, absolute error),
with --diff after appending 360 scan-difference inputs to each observation: per bin,
clamp((r_t - r'_{t-1}) / 0.1 m, -1, 1), where r' is the previous scan moved by the flown
displacement (the mean of the two observed velocities times 0.05 s) and binned again, and 0 where
either scan has no return. The new inputs start with zero weights, so before training both models
answer alike. Prints the held-out squared error over all steps, over mover steps up to 20 before a
contact onset, over the other mover steps, and over static steps."""

from __future__ import annotations

import argparse
import copy
import sys
from typing import Dict, List

import numpy as np
import torch

from ppo_trainer.demos import Episode, episodes, read_demos
from ppo_trainer.imitation import CloneConfig, clone, contact_lead, split
from ppo_trainer.model import PolicyNet
from ppo_trainer.observation import LIDAR_BINS, OBS_DIM
from ppo_trainer.weights import load_policy

BIN_RAD = 2.0 * np.pi / LIDAR_BINS
ANGLES = -np.pi + np.arange(LIDAR_BINS) * BIN_RAD
COS, SIN = np.cos(ANGLES), np.sin(ANGLES)
STEP_S = 0.05


def ranges(obs: np.ndarray) -> np.ndarray:
    """v4 lidar inputs back to metres (log(range / 0.25) / log(20))."""
    return 0.25 * 20.0 ** obs[:, :LIDAR_BINS].astype(np.float64)


def scan_difference(obs: np.ndarray, limits_xy: np.ndarray) -> np.ndarray:
    x = obs[:, :LIDAR_BINS]
    r = ranges(obs)
    valid = (x > 1e-4) & (x < 1.0 - 1e-4)  # 0: too close, 1: no return
    v = obs[:, LIDAR_BINS:LIDAR_BINS + 2].astype(np.float64) * limits_xy
    out = np.zeros((len(obs), LIDAR_BINS), np.float32)
    for t in range(1, len(obs)):
        d = STEP_S * 0.5 * (v[t] + v[t - 1])
        m = valid[t - 1]
        px = r[t - 1, m] * COS[m] - d[0]
        py = r[t - 1, m] * SIN[m] - d[1]
        b = np.floor((np.arctan2(py, px) + np.pi) / BIN_RAD).astype(int) % LIDAR_BINS
        previous = np.full(LIDAR_BINS, np.inf)
        np.minimum.at(previous, b, np.hypot(px, py))
        ok = valid[t] & np.isfinite(previous)
        out[t, ok] = np.clip((r[t, ok] - previous[ok]) / 0.1, -1.0, 1.0)
    return out


def widened(model: PolicyNet, extra: int) -> PolicyNet:
    """The same model reading `extra` more inputs with zero weights."""
    c = copy.deepcopy(model.config)
    c.obs_dim = model.config.obs_dim + extra
    wide = PolicyNet(c)
    state = wide.state_dict()
    for k, t in model.state_dict().items():
        if state[k].shape == t.shape:
            state[k] = t
        elif k in ("obs_mean", "obs_std"):
            state[k][:t.shape[0]] = t
        else:  # the first layer's weight
            state[k].zero_()
            state[k][:, :t.shape[1]] = t
    wide.load_state_dict(state)
    return wide


def held_out_errors(model: PolicyNet, held: List[Episode]) -> Dict[str, float]:
    groups: Dict[str, List[np.ndarray]] = {"all": [], "movers, near contact": [], "movers, elsewhere": [], "static": []}
    model.eval()
    with torch.no_grad():
        for e in held:
            starts = torch.zeros(1, len(e.obs), dtype=torch.bool)
            starts[0, 0] = True
            mean = model(torch.from_numpy(e.obs)[None], starts, torch.arange(len(e.obs))[None]).mean[0]
            err = ((mean - torch.from_numpy(e.expert_u)) ** 2).sum(-1).numpy()
            groups["all"].append(err)
            if e.movers > 0:
                lead = contact_lead(e.collided, 20)
                groups["movers, near contact"].append(err[lead])
                groups["movers, elsewhere"].append(err[~lead])
            else:
                groups["static"].append(err)
    return {k: float(np.concatenate(v).mean()) if v else float("nan") for k, v in groups.items()}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--demos", nargs="+", required=True)
    p.add_argument("--init", required=True)
    p.add_argument("--diff", action="store_true", help="append the scan difference")
    p.add_argument("--epochs", type=int, default=2)
    p.add_argument("--lr", type=float, default=1e-4)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    torch.set_num_threads(1)
    model, _ = load_policy(a.init)
    eps = episodes([read_demos(f) for f in a.demos], model.config.obs_version)
    if a.diff:
        limits_xy = np.array(model.config.action_limits[:2])  # the velocity inputs' scale
        for e in eps:
            e.obs = np.ascontiguousarray(np.concatenate([e.obs, scan_difference(e.obs, limits_xy)], 1))
        model = widened(model, LIDAR_BINS)
    assert eps[0].obs.shape[1] == model.config.obs_dim == OBS_DIM + (LIDAR_BINS if a.diff else 0)
    print(f"{len(eps)} episodes, {sum(len(e.obs) for e in eps)} steps, scan difference {a.diff}", file=sys.stderr)
    cfg = CloneConfig(epochs=a.epochs, lr=a.lr, episodes_per_batch=4, decision_weight=10, loss="absolute", seed=a.seed)
    res = clone(model, eps, cfg)
    print(f"scan difference {a.diff}: train loss {res['train_loss']:.4f}")
    for k, v in held_out_errors(model, split(eps, cfg.holdout_every)[1]).items():
        print(f"  held out, {k}: squared error {v:.4f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
