"""Success-gated curriculum on the goal radius and the moving obstacles' speed (docs/training.md,
"Curriculum").

Training starts with an easier task (a large goal sphere, slow movers) and moves to the next
stage whenever the recent training episodes of the current stage succeed often enough; the last
stage is the full task. The trainer owns the stage, carries its goal radius and mover speed to
every producer in `policy_announce` (producers apply them from their next episode) and logs them
per update. Evaluation always flies the full task. Stages only advance.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass, field
from typing import Any, Deque, Dict, List


@dataclass
class CurriculumConfig:
    # Per stage; each list is empty (the producers' own value throughout), one value (every
    # stage) or one value per stage. Both empty = no curriculum.
    goal_radius_m: List[float] = field(default_factory=list)   # metres, non-increasing
    mover_speed_mps: List[float] = field(default_factory=list)  # m/s, non-decreasing
    advance_success: float = 0.8  # success rate over the window that advances a stage
    window_episodes: int = 200    # the most recent episodes of the current stage judged
    max_goal_radius_m: float = 5.0
    max_mover_speed_mps: float = 3.0  # the simulator's limit: a faster mover cannot be escaped

    def __post_init__(self) -> None:
        self.goal_radius_m = [float(r) for r in self.goal_radius_m]
        self.mover_speed_mps = [float(v) for v in self.mover_speed_mps]
        for r in self.goal_radius_m:
            if not (math.isfinite(r) and 0.0 < r <= self.max_goal_radius_m):
                raise ValueError(f"curriculum goal_radius_m {r} out of range (0, {self.max_goal_radius_m}] m")
        if any(b > a for a, b in zip(self.goal_radius_m, self.goal_radius_m[1:])):
            raise ValueError(f"curriculum goal_radius_m must not increase, got {self.goal_radius_m}")
        for v in self.mover_speed_mps:
            if not (math.isfinite(v) and 0.0 <= v <= self.max_mover_speed_mps):
                raise ValueError(f"curriculum mover_speed_mps {v} out of range [0, {self.max_mover_speed_mps}] m/s")
        if any(b < a for a, b in zip(self.mover_speed_mps, self.mover_speed_mps[1:])):
            raise ValueError(f"curriculum mover_speed_mps must not decrease, got {self.mover_speed_mps}")
        lengths = {len(x) for x in (self.goal_radius_m, self.mover_speed_mps)} - {0, 1}
        if len(lengths) > 1:
            raise ValueError(f"curriculum goal_radius_m ({len(self.goal_radius_m)} stages) and mover_speed_mps "
                             f"({len(self.mover_speed_mps)}) differ in length; give one value or one per stage")
        if not 0.0 < self.advance_success <= 1.0:
            raise ValueError(f"curriculum advance_success must lie in (0, 1], got {self.advance_success}")
        if self.window_episodes < 1:
            raise ValueError(f"curriculum window_episodes must be >= 1, got {self.window_episodes}")

    @property
    def stages(self) -> int:
        return max(len(self.goal_radius_m), len(self.mover_speed_mps))

    @property
    def enabled(self) -> bool:
        return self.stages > 0


def _at(values: List[float], stage: int, own: float) -> float:
    """A stage's value of one list: its own entry, the list's one value, or `own` if empty."""
    if not values:
        return own
    return values[stage] if len(values) > 1 else values[0]


class Curriculum:
    def __init__(self, config: CurriculumConfig) -> None:
        self.config = config
        self.stage = 0
        self._recent: Deque[bool] = collections.deque(maxlen=config.window_episodes)

    @property
    def goal_radius_m(self) -> float:
        """The radius producers are told; 0.0 means "your own configured task"."""
        return _at(self.config.goal_radius_m, self.stage, 0.0)

    @property
    def mover_speed_mps(self) -> float:
        """The mover speed producers are told; negative means "your own configured speed"."""
        return _at(self.config.mover_speed_mps, self.stage, -1.0)

    @property
    def final(self) -> bool:
        return not self.config.enabled or self.stage == self.config.stages - 1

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
        n = self.config.stages
        if stage != 0 and not 0 <= stage < n:
            raise ValueError(f"checkpoint curriculum stage {stage} is out of range for the configured {n} stage(s)")
        self.stage = stage
        self._recent.clear()
        self._recent.extend(bool(x) for x in state["recent"])
