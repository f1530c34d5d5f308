"""The shipped weights (src/dual_memory_policy/weights/dual_gate.uavw) still fly: the C++ worker
flies them deterministically (mean action, as `make eval` does) on fixed episodes of the static
training layouts; they must carry the vehicle down the corridor, to the goal's neighbourhood and
into the goal sphere in some episodes.

What the shipped policy does (its model card, dual_gate.md beside it): it reaches the 0.3 m goal
in 90 of 96 static episodes of its reported evaluation (91 % on unseen static layouts, 38 % with
movers). On this test's episodes (seed 7, 36 episodes) it reaches the goal in 34 (seed 3: 31),
as many come within 2 m of it, and episodes end at a mean x of 27.5 m (sd 3.9: its failures are
presses mid-corridor; seed 3: 26.9, sd 4.5); an untrained dual policy: 0, 0 and 0.15 m. The
episodes are fixed, so a rerun on one machine repeats the numbers; the thresholds (30 goals, 30
near, 26 m) leave room for another CPU's rounding (a few episodes ending otherwise), while a
change that breaks flying (observation, inference, weight loading, simulator) fails them.
"""

from __future__ import annotations

import statistics
from pathlib import Path

import pytest

from ppo_trainer import evaluate

SHIPPED = Path(__file__).resolve().parents[2] / "dual_memory_policy" / "weights" / "dual_gate.uavw"
EPISODES = 36
EVAL_SEED = 7
MIN_MEAN_END_X_M = 26.0
NEAR_GOAL_M = 2.0
MIN_NEAR_GOAL_EPISODES = 30
MIN_GOALS = 30


def test_shipped_weights_fly_down_the_corridor_into_the_goal(tmp_path):
    assert SHIPPED.is_file(), f"{SHIPPED} is missing"
    try:
        worker = evaluate.find_worker()
    except evaluate.EvaluationError as e:
        pytest.fail(str(e))
    rows = evaluate.run_worker(str(SHIPPED), evaluate.EVAL_SETS["static"], EPISODES, EVAL_SEED,
                               str(tmp_path / "static.csv"), envs=12, worker=worker)
    assert len(rows) == EPISODES
    outcomes = sorted(str(r["outcome"]) for r in rows)
    mean_end_x = statistics.mean(float(r["end_x"]) for r in rows)
    assert mean_end_x >= MIN_MEAN_END_X_M, f"episodes end at a mean x of {mean_end_x:.1f} m ({outcomes})"
    near = sum(float(r["closest_goal_m"]) <= NEAR_GOAL_M for r in rows)
    assert near >= MIN_NEAR_GOAL_EPISODES, f"{near} of {EPISODES} episodes came within {NEAR_GOAL_M} m of the goal ({outcomes})"
    goals = outcomes.count("success")
    assert goals >= MIN_GOALS, f"{goals} of {EPISODES} episodes reached the goal ({outcomes})"
