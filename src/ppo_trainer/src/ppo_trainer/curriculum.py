"""Success-gated curriculum on the goal radius (docs/training.md, "Curriculum").

Training starts with a large goal sphere and shrinks it stage by stage whenever the recent
training episodes of the current stage succeed often enough; the last stage is the full task.
The trainer owns the stage, carries its goal radius to every producer in `policy_announce`
(producers apply it from their next episode) and logs it per update. Evaluation always flies the
full task. Stages only advance.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass, field
from typing import Any, Deque, Dict, List


@dataclass
class CurriculumConfig:
    # Goal radius of each stage, in metres, non-increasing; empty = no curriculum (the
    # producers' own task throughout).
    goal_radius_m: List[float] = field(default_factory=list)
    advance_success: float = 0.8  # success rate over the window that advances a stage
    window_episodes: int = 200    # the most recent episodes of the current stage judged
    max_goal_radius_m: float = 5.0

    def __post_init__(self) -> None:
        self.goal_radius_m = [float(r) for r in self.goal_radius_m]
        for r in self.goal_radius_m:
            if not (math.isfinite(r) and 0.0 < r <= self.max_goal_radius_m):
                raise ValueError(f"curriculum goal_radius_m {r} out of range (0, {self.max_goal_radius_m}] m")
        if any(b > a for a, b in zip(self.goal_radius_m, self.goal_radius_m[1:])):
            raise ValueError(f"curriculum goal_radius_m must not increase, got {self.goal_radius_m}")
        if not 0.0 < self.advance_success <= 1.0:
            raise ValueError(f"curriculum advance_success must lie in (0, 1], got {self.advance_success}")
        if self.window_episodes < 1:
            raise ValueError(f"curriculum window_episodes must be >= 1, got {self.window_episodes}")

    @property
    def enabled(self) -> bool:
        return bool(self.goal_radius_m)


class Curriculum:
    def __init__(self, config: CurriculumConfig) -> None:
        self.config = config
        self.stage = 0
        self._recent: Deque[bool] = collections.deque(maxlen=config.window_episodes)

    @property
    def goal_radius_m(self) -> float:
        """The radius producers are told; 0.0 means "your own configured task"."""
        return self.config.goal_radius_m[self.stage] if self.config.enabled else 0.0

    @property
    def final(self) -> bool:
        return not self.config.enabled or self.stage == len(self.config.goal_radius_m) - 1

    def observe(self, success: bool, stage: int) -> None:
        """One finished training episode, flown at `stage` (episodes of earlier stages don't count)."""
        if stage == self.stage:
            self._recent.append(bool(success))

    def success_rate(self) -> float:
        return sum(self._recent) / len(self._recent) if self._recent else math.nan

    def maybe_advance(self) -> bool:
        """Moves to the next stage when the window is full and succeeds often enough."""
        if self.final or len(self._recent) < self.config.window_episodes:
            return False
        if self.success_rate() < self.config.advance_success:
            return False
        self.stage += 1
        self._recent.clear()
        return True

    def state_dict(self) -> Dict[str, Any]:
        return {"stage": self.stage, "recent": list(self._recent)}

    def load_state_dict(self, state: Dict[str, Any]) -> None:
        stage = int(state["stage"])
        n = len(self.config.goal_radius_m)
        if stage != 0 and not 0 <= stage < n:
            raise ValueError(f"checkpoint curriculum stage {stage} is out of range for the configured {n} stage(s)")
        self.stage = stage
        self._recent.clear()
        self._recent.extend(bool(x) for x in state["recent"])
