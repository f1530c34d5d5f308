"""GAE against values computed by hand (gamma 0.9, lambda 0.8 so every digit shows)."""

import math

import numpy as np
import pytest
import torch

from chunk_factory import make_chunk
from ppo_trainer import lcm_codec as codec
from ppo_trainer.gae import gae
from ppo_trainer.model import PolicyConfig, PolicyNet
from ppo_trainer.ppo import PPOConfig, build_batch
from ppo_trainer.segments import SegmentBuilder

R = np.array([1.0, 2.0, 3.0])
V = np.array([0.5, 1.0, 1.5])
# deltas with next values 1.0, 1.5: 1 + .9*1 - .5 = 1.4 ; 2 + .9*1.5 - 1 = 2.35


def test_terminal_step_does_not_bootstrap():
    adv, ret = gae(R, V, bootstrap_value=123.0, terminated=True, gamma=0.9, lam=0.8)
    # d2 = 3 - 1.5 = 1.5; A1 = 2.35 + .72*1.5 = 3.43; A0 = 1.4 + .72*3.43 = 3.8696
    np.testing.assert_allclose(adv, [3.8696, 3.43, 1.5], rtol=1e-6)
    np.testing.assert_allclose(ret, [4.3696, 4.43, 3.0], rtol=1e-6)


def test_truncated_step_bootstraps_from_the_value_after_it():
    adv, ret = gae(R, V, bootstrap_value=2.0, terminated=False, gamma=0.9, lam=0.8)
    # d2 = 3 + .9*2 - 1.5 = 3.3; A1 = 2.35 + .72*3.3 = 4.726; A0 = 1.4 + .72*4.726 = 4.80272
    np.testing.assert_allclose(adv, [4.80272, 4.726, 3.3], rtol=1e-6)
    np.testing.assert_allclose(ret, adv + V, rtol=1e-6)


def test_default_coefficients_are_the_papers():
    adv, _ = gae(np.array([1.0]), np.array([0.0]), 10.0, terminated=False)
    assert adv[0] == pytest.approx(1.0 + 0.99 * 10.0)
    adv, _ = gae(np.array([0.0, 0.0]), np.array([0.0, 0.0]), 1.0, terminated=False)
    assert adv[0] == pytest.approx(0.99 * 0.95 * 0.99)


def test_open_segment_needs_a_finite_bootstrap():
    with pytest.raises(ValueError):
        gae(R, V, math.nan, terminated=False)


def batch_of(chunks, gamma=0.9, lam=0.8):
    model = PolicyNet(PolicyConfig(variant="mlp"))
    sb = SegmentBuilder(371, 0)
    for c in chunks:
        sb.add(c, True)
    return build_batch(sb.take(0), model, None, PPOConfig(gamma=gamma, gae_lambda=lam))


def three_steps(**kw):
    c = make_chunk(n=3, lstm_dim=0, **kw)
    c.reward = R.astype(np.float32)
    c.value = V.astype(np.float32)
    return c


def test_batch_advantages_at_termination_truncation_and_unknown_bootstrap():
    b = batch_of([three_steps(end_reason=codec.END_CRASH)])
    np.testing.assert_allclose(b.advantages[0, :3], [3.8696, 3.43, 1.5], rtol=1e-5)
    assert b.train[0, :3].all() and not b.train[0, 3:].any()
    b = batch_of([three_steps(end_reason=codec.END_TIME_LIMIT, bootstrap=2.0)])
    np.testing.assert_allclose(b.advantages[0, :3], [4.80272, 4.726, 3.3], rtol=1e-5)
    # A chunk cut mid-episode (bootstrap NaN): its last step lends its stored value
    # (1.5) to the step before and is not trained on: A1 = 2.35, A0 = 1.4 + .72*2.35.
    b = batch_of([three_steps()])
    np.testing.assert_allclose(b.advantages[0, :2], [3.092, 2.35], rtol=1e-5)
    assert b.train[0].tolist()[:3] == [True, True, False] and b.valid[0, :3].all()


def test_segment_end_bootstrap_comes_from_the_chunk():
    c = three_steps(bootstrap=2.0)  # a full chunk whose next step's value is known
    b = batch_of([c])
    np.testing.assert_allclose(b.advantages[0, :3], [4.80272, 4.726, 3.3], rtol=1e-5)
    assert b.train[0, :3].all()


def test_returns_and_advantages_span_chunk_boundaries_within_a_segment():
    a = make_chunk(first_step=0, n=2, lstm_dim=0, bootstrap=9.0)
    a.reward[:] = [1.0, 2.0]
    a.value[:] = [0.5, 1.0]
    b = make_chunk(first_step=2, n=1, sequence=1, lstm_dim=0, end_reason=codec.END_CRASH)
    b.reward[:] = [3.0]
    b.value[:] = [1.5]
    batch = batch_of([a, b])
    # one segment of three steps; the inner bootstrap (9.0) is ignored: V of step 2 is used
    np.testing.assert_allclose(batch.advantages[0, :3], [3.8696, 3.43, 1.5], rtol=1e-5)
    assert torch.equal(batch.obs[0, :3, 0], torch.tensor([0.0, 1.0, 2.0]))
