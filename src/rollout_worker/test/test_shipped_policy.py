"""The shipped weights (src/dual_memory_policy/weights/dual_gate.uavw) still fly: the C++ worker
flies them deterministically (mean action, as `make eval` does) on fixed episodes of the static
training layouts, and they must carry the vehicle down the corridor.

What the shipped policy does (its model card, dual_gate.md beside it): it reaches the 0.3 m
goal in ~2 % of the episodes; it flies the corridor and mostly passes the goal or stalls. So
the test asserts what it measurably does, the mean x at which its episodes end: measured 23.3 m
(sd 8.1, 48 episodes, seed 2) and 23.9 m (sd 7.5, 36 episodes, seed 7, this test's episodes),
against 0.15 m for an untrained dual policy (it drifts at the start until the time limit).
MIN_MEAN_END_X_M = 12 m is ~8 standard errors below the measured mean: run-to-run noise does
not reach it, while a change that breaks flying (observation, inference, weight loading,
simulator) does. When a shipped policy reaches the goal, this test should assert a success rate.
"""

from __future__ import annotations

import statistics
from pathlib import Path

import pytest

from ppo_trainer import evaluate

SHIPPED = Path(__file__).resolve().parents[2] / "dual_memory_policy" / "weights" / "dual_gate.uavw"
EPISODES = 36
EVAL_SEED = 7
MIN_MEAN_END_X_M = 12.0


def test_shipped_weights_fly_down_the_corridor(tmp_path):
    assert SHIPPED.is_file(), f"{SHIPPED} is missing"
    try:
        worker = evaluate.find_worker()
    except evaluate.EvaluationError as e:
        pytest.fail(str(e))
    rows = evaluate.run_worker(str(SHIPPED), evaluate.EVAL_SETS["static"], EPISODES, EVAL_SEED,
                               str(tmp_path / "static.csv"), envs=12, worker=worker)
    assert len(rows) == EPISODES
    mean_end_x = statistics.mean(float(r["end_x"]) for r in rows)
    outcomes = sorted(str(r["outcome"]) for r in rows)
    assert mean_end_x >= MIN_MEAN_END_X_M, f"episodes end at a mean x of {mean_end_x:.1f} m ({outcomes})"
