"""Trainer rules without sockets: when an update starts, quota grants and top-ups, the reward
scale frozen during an update, refusing to overwrite a run."""

import numpy as np
import pytest

from chunk_factory import make_chunk
from ppo_trainer import lcm_codec as codec
from ppo_trainer.trainer import Trainer, TrainerConfig


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def make_trainer(tmp_path, clock, **kw):
    cfg = TrainerConfig(variant="mlp", out_dir=str(tmp_path), steps_per_update=256, progress_bar=False,
                        resume=False, expected_producers=2, **kw)
    return Trainer(cfg, use_lcm=False, clock=clock)


def chunks_of(producer, n_chunks, version=0, episode=0, start_seq=0):
    return [(make_chunk(first_step=32 * i, producer_id=producer, episode_id=episode, sequence=start_seq + i,
                        version=version, lstm_dim=0, bootstrap=0.5), True) for i in range(n_chunks)]


def test_update_waits_for_every_listed_quota_or_the_grace_period(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    assert tr.default_quota == 256 // 2 + 32
    tr.feed(chunks_of(1, 5) + chunks_of(2, 4))  # 160 + 128 steps: enough, quotas not listed yet
    assert tr.poll() is None  # grace starts
    clock.t += 0.6
    r = tr.poll()
    assert r is not None and r.policy_version == 1 and r.stats.steps == 288
    assert tr.quotas == {1: 160, 2: 160} and tr.default_quota == 160
    tr.feed(chunks_of(1, 5, version=1, episode=1, start_seq=5) + chunks_of(2, 4, version=1, episode=1, start_seq=4))
    assert tr.poll() is None  # producer 2 has 32 of its 160 steps to go: wait
    tr.feed([(make_chunk(first_step=128, producer_id=2, episode_id=1, sequence=8, version=1, lstm_dim=0,
                         bootstrap=0.5), True)])
    assert tr.poll() is not None  # every listed quota delivered: no grace needed


def test_stalled_batch_tops_up_the_quota_of_waiting_producers(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    tr.feed(chunks_of(1, 5))  # producer 1 used its 160; producer 2 never came
    clock.t += 4.0
    assert tr.poll() is None and tr.quotas == {}
    clock.t += 2.0
    assert tr.poll() is None
    assert tr.quotas[1] == 160 + (256 - 160) + 32
    assert tr.announce.quotas == tr.quotas


def test_no_top_up_without_a_waiting_producer(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    clock.t += 60.0
    assert tr.poll() is None
    assert tr.quotas == {} and tr.default_quota == 160


def test_stale_chunks_are_not_trained_on(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    tr.version = 2
    tr.feed(chunks_of(1, 10, version=1))
    assert tr.segments.fresh_steps(tr.version) == 0 and tr.poll() is None


def test_reward_scale_is_frozen_during_an_update(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    tr.feed([(make_chunk(first_step=32 * i, n=32, sequence=i, lstm_dim=0, reward=float(i),
                         end_reason=codec.END_TIME_LIMIT if i == 8 else 0), True) for i in range(9)])
    std_before = tr.scaler.std
    r = tr.update()
    assert tr.scaler.std == std_before
    assert r.row["reward_std"] == pytest.approx(std_before)
    assert np.isfinite(r.stats.value_loss)


def test_refuses_to_overwrite_a_run_when_resume_is_off(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    tr.feed(chunks_of(1, 9))
    tr.update()
    tr.close()
    with pytest.raises(ValueError, match="resume"):
        make_trainer(tmp_path, clock)
