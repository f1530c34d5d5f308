"""The shipped weights (src/dual_memory_policy/weights/dual_gate.uavw) still fly: the C++ worker
flies them deterministically (mean action, as `make eval` does) on fixed episodes of the static
training layouts and of the dynamic layouts; they must carry the vehicle down the corridor, to
the goal's neighbourhood and into the goal sphere, and past the movers in some episodes.

What the shipped policy does (its model card, dual_gate.md beside it): it reaches the 0.3 m goal
in every static episode of its reported evaluation (96 of 96, seed 17), 96 % on unseen static
layouts and 84 % with movers. On this test's static episodes (seed 7, 36 episodes) it reaches
the goal in 36 (seed 3: 36) and episodes end at a mean x of 28.3 m (sd 0.08); on the dynamic
ones it reaches the goal in 28 of 36 (seed 3: 31; the previous shipped file 25 and 30); an
untrained dual policy: 0, 0 and 0.15 m. The episodes are fixed, so a rerun on one machine repeats
the numbers; the thresholds (33 goals, 33 near, 27.5 m; 22 goals with movers) leave room for
another CPU's rounding (a few episodes ending otherwise), while a change that breaks flying
(observation, inference, weight loading, simulator, the movers) fails them.
"""

from __future__ import annotations

import statistics
from pathlib import Path

import pytest

from ppo_trainer import evaluate

SHIPPED = Path(__file__).resolve().parents[2] / "dual_memory_policy" / "weights" / "dual_gate.uavw"
EPISODES = 36
EVAL_SEED = 7
MIN_MEAN_END_X_M = 27.5
NEAR_GOAL_M = 2.0
MIN_NEAR_GOAL_EPISODES = 33
MIN_GOALS = 33
MIN_DYNAMIC_GOALS = 22


def _fly(set_name: str, tmp_path: Path):
    assert SHIPPED.is_file(), f"{SHIPPED} is missing"
    try:
        worker = evaluate.find_worker()
    except evaluate.EvaluationError as e:
        pytest.fail(str(e))
    rows = evaluate.run_worker(str(SHIPPED), evaluate.EVAL_SETS[set_name], EPISODES, EVAL_SEED,
                               str(tmp_path / f"{set_name}.csv"), envs=12, worker=worker)
    assert len(rows) == EPISODES
    return rows, sorted(str(r["outcome"]) for r in rows)


def test_shipped_weights_fly_down_the_corridor_into_the_goal(tmp_path):
    rows, outcomes = _fly("static", tmp_path)
    mean_end_x = statistics.mean(float(r["end_x"]) for r in rows)
    assert mean_end_x >= MIN_MEAN_END_X_M, f"episodes end at a mean x of {mean_end_x:.1f} m ({outcomes})"
    near = sum(float(r["closest_goal_m"]) <= NEAR_GOAL_M for r in rows)
    assert near >= MIN_NEAR_GOAL_EPISODES, f"{near} of {EPISODES} episodes came within {NEAR_GOAL_M} m of the goal ({outcomes})"
    goals = outcomes.count("success")
    assert goals >= MIN_GOALS, f"{goals} of {EPISODES} episodes reached the goal ({outcomes})"


def test_shipped_weights_get_past_the_movers(tmp_path):
    _, outcomes = _fly("dynamic", tmp_path)
    goals = outcomes.count("success")
    assert goals >= MIN_DYNAMIC_GOALS, f"{goals} of {EPISODES} dynamic episodes reached the goal ({outcomes})"
