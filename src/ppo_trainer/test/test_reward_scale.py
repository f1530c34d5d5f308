"""Reward scaling by the running std of the discounted return."""

import numpy as np
import pytest

from ppo_trainer.reward_scale import RewardScaler, RunningMeanStd


def test_running_mean_std_matches_numpy_over_batches():
    rng = np.random.default_rng(0)
    data = rng.normal(3.0, 2.0, (500, 3))
    rms = RunningMeanStd.of_shape((3,))
    for lo in range(0, 500, 37):
        rms.update(data[lo:lo + 37])
    np.testing.assert_allclose(rms.mean, data.mean(axis=0), rtol=1e-5)
    np.testing.assert_allclose(rms.var, data.var(axis=0), rtol=1e-4)


def test_scale_is_std_of_discounted_returns_per_episode():
    s = RewardScaler(gamma=0.5)
    s.observe("a", np.array([1.0, 1.0]), episode_ends=False)
    s.observe("b", np.array([4.0]), episode_ends=True)
    s.observe("a", np.array([1.0]), episode_ends=True)  # continues episode a: 1, 1.5, 1.75
    returns = np.array([1.0, 1.5, 4.0, 1.75])
    assert s.std == pytest.approx(returns.std(), rel=1e-4)
    np.testing.assert_allclose(s.scale(np.array([2.0])), [2.0 / returns.std()], rtol=1e-4)


def test_episode_return_restarts_after_episode_end():
    s = RewardScaler(gamma=1.0)
    s.observe("a", np.array([5.0]), episode_ends=True)
    s.observe("a", np.array([1.0]), episode_ends=False)  # a new episode with the same key
    np.testing.assert_allclose(s.stats.mean, 3.0, rtol=1e-4)  # returns 5 and 1, not 5 and 6


def test_scaled_rewards_are_clipped_to_ten():
    s = RewardScaler(clip=10.0)
    s.observe("a", np.array([1.0, -1.0, 1.0, -1.0]), episode_ends=True)
    out = s.scale(np.array([1e6, -1e6, 0.0]))
    np.testing.assert_array_equal(out, [10.0, -10.0, 0.0])


def test_state_round_trip_restores_scale_and_open_returns():
    s = RewardScaler()
    s.observe(("p", 1, 2), np.array([3.0, 1.0, 4.0]), episode_ends=False)
    t = RewardScaler()
    t.load_state_dict(s.state_dict())
    assert t.std == s.std
    s.observe(("p", 1, 2), np.array([1.0]), episode_ends=True)
    t.observe(("p", 1, 2), np.array([1.0]), episode_ends=True)
    assert t.std == s.std
