"""The shipped weights (src/dual_memory_policy/weights/dual_gate.uavw) still fly: the C++ worker
flies them deterministically (mean action, as `make eval` does) on fixed episodes of the static
training layouts; they must carry the vehicle down the corridor and to the goal's neighbourhood.

What the shipped policy does (its model card, dual_gate.md beside it): it reaches the 0.3 m goal
in ~6 % of the static episodes, gets within 2 m of it in most, and fails mainly by touching the
floor or passing the goal. A success-rate assertion would be near empty (4 of this test's 36
episodes), so the test asserts what it measurably does, on this test's episodes (seed 7, 36
episodes): episodes end at a mean x of 28.0 m (sd 5.0; seed 3: 27.8, sd 5.2), against 0.15 m
for an untrained dual policy; 31 of 36 come within 2 m of the goal (seed 3: 29), against 0
untrained. The thresholds (20 m, 18 episodes) are ~9 standard errors and ~5 binomial standard
deviations below the measurements: run-to-run noise does not reach them, while a change that
breaks flying (observation, inference, weight loading, simulator) does.
"""

from __future__ import annotations

import statistics
from pathlib import Path

import pytest

from ppo_trainer import evaluate

SHIPPED = Path(__file__).resolve().parents[2] / "dual_memory_policy" / "weights" / "dual_gate.uavw"
EPISODES = 36
EVAL_SEED = 7
MIN_MEAN_END_X_M = 20.0
NEAR_GOAL_M = 2.0
MIN_NEAR_GOAL_EPISODES = 18


def test_shipped_weights_fly_down_the_corridor_to_the_goal(tmp_path):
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
