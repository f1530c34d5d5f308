"""Reward scaling by the running standard deviation of the discounted return (DESIGN 4.4).

Like gym's NormalizeReward / sb3's VecNormalize: each live episode keeps its discounted return
R <- gamma * R + r, and the running variance of R over all steps seen scales the rewards the
trainer learns from, r / sqrt(var + eps), clipped to +-clip. The trainer feeds rewards in as
chunks arrive and reads the scale when it builds a batch, so the scale is frozen during an
update. Logs and metrics always use raw rewards. The state goes into checkpoints.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Hashable

import numpy as np


@dataclass
class RunningMeanStd:
    """Running mean and variance (Chan et al. parallel update), float64."""
    mean: Any = 0.0
    var: Any = 1.0
    count: float = 1e-4

    @classmethod
    def of_shape(cls, shape: tuple) -> "RunningMeanStd":
        return cls(mean=np.zeros(shape), var=np.ones(shape), count=1e-4)

    def update(self, batch: np.ndarray) -> None:
        batch = np.asarray(batch, dtype=np.float64)
        n = batch.shape[0]
        if n == 0:
            return
        b_mean = batch.mean(axis=0)
        b_var = batch.var(axis=0)
        delta = b_mean - self.mean
        total = self.count + n
        self.mean = self.mean + delta * n / total
        m2 = self.var * self.count + b_var * n + delta ** 2 * self.count * n / total
        self.var = m2 / total
        self.count = total

    def state_dict(self) -> Dict[str, Any]:
        return {"mean": np.array(self.mean), "var": np.array(self.var), "count": float(self.count)}

    def load_state_dict(self, d: Dict[str, Any]) -> None:
        self.mean = np.array(d["mean"], dtype=np.float64)
        self.var = np.array(d["var"], dtype=np.float64)
        self.count = float(d["count"])
        if self.mean.ndim == 0:
            self.mean, self.var = float(self.mean), float(self.var)


class RewardScaler:
    def __init__(self, gamma: float = 0.99, clip: float = 10.0, eps: float = 1e-8) -> None:
        self.gamma = gamma
        self.clip = clip
        self.eps = eps
        self.stats = RunningMeanStd()
        self._returns: Dict[Hashable, float] = {}

    def observe(self, episode: Hashable, rewards: np.ndarray, episode_ends: bool) -> None:
        """Rewards of consecutive steps of one episode, in order; episode_ends after the last."""
        ret = self._returns.get(episode, 0.0)
        returns = np.empty(len(rewards))
        for i, r in enumerate(np.asarray(rewards, dtype=np.float64)):
            ret = self.gamma * ret + r
            returns[i] = ret
        self.stats.update(returns)
        if episode_ends:
            self._returns.pop(episode, None)
        else:
            self._returns[episode] = ret

    def forget(self, episode: Hashable) -> None:
        self._returns.pop(episode, None)

    @property
    def std(self) -> float:
        return float(np.sqrt(self.stats.var + self.eps))

    def scale(self, rewards: np.ndarray) -> np.ndarray:
        return np.clip(np.asarray(rewards, dtype=np.float64) / self.std, -self.clip, self.clip).astype(np.float32)

    def state_dict(self) -> Dict[str, Any]:
        return {"stats": self.stats.state_dict(), "returns": dict(self._returns),
                "gamma": self.gamma, "clip": self.clip, "eps": self.eps}

    def load_state_dict(self, d: Dict[str, Any]) -> None:
        self.stats.load_state_dict(d["stats"])
        self._returns = dict(d["returns"])
        self.gamma, self.clip, self.eps = d["gamma"], d["clip"], d["eps"]
