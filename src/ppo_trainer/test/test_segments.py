"""Segments never cross an episode, a gap or a producer restart; context survives updates."""

import math

import numpy as np

from chunk_factory import make_chunk
from ppo_trainer import lcm_codec as codec
from ppo_trainer.segments import SegmentBuilder

CTX = 126


def steps_of(seg):
    return seg.concat("obs")[:, 0].astype(int).tolist()


def test_one_episode_in_three_chunks_is_one_segment_and_one_episode_record():
    sb = SegmentBuilder(371, CTX)
    for i in range(3):
        sb.add(make_chunk(first_step=32 * i, sequence=i, end_reason=codec.END_GOAL if i == 2 else 0), True)
    segs = sb.take(0)
    assert len(segs) == 1 and steps_of(segs[0]) == list(range(96))
    assert segs[0].terminated and segs[0].trainable_steps == 96
    (ep,) = sb.pop_finished()
    assert ep.length == 96 and ep.success and ep.complete
    assert ep.raw_return == np.float32(1.0) * 96 + 1000.0
    assert sb.live_episodes == 0


def test_episode_reset_starts_a_new_segment():
    sb = SegmentBuilder(371, CTX)
    sb.add(make_chunk(first_step=0, n=10, episode_id=0, end_reason=codec.END_CRASH), True)
    sb.add(make_chunk(first_step=0, n=12, episode_id=1, sequence=1), True)
    segs = sb.take(0)
    assert sorted(s.length for s in segs) == [10, 12]
    assert all(s.key[2] in (0, 1) and len({c.episode_id for c in s.chunks}) == 1 for s in segs)


def test_gap_closes_the_segment_and_a_chunk_without_context_is_dropped():
    sb = SegmentBuilder(371, CTX)
    sb.add(make_chunk(first_step=0, sequence=0), True)
    sb.add(make_chunk(first_step=32, sequence=1), True)
    sb.add(make_chunk(first_step=96, sequence=3), True)  # chunk 2 was lost
    segs = sb.take(0)
    assert [steps_of(s) for s in segs] == [list(range(64))]
    assert sb.counters.episode_gaps == 1 and sb.counters.context_gaps == 1
    assert segs[0].trainable_steps == 63  # bootstrap of chunk 1 unknown


def test_without_transformer_a_chunk_after_a_gap_forms_its_own_segment():
    sb = SegmentBuilder(371, 0)
    sb.add(make_chunk(first_step=0, sequence=0), True)
    sb.add(make_chunk(first_step=96, sequence=3, end_reason=codec.END_TIME_LIMIT), True)
    segs = sb.take(0)
    assert sorted(s.first_step for s in segs) == [0, 96]
    (ep,) = sb.pop_finished()
    assert not ep.complete and ep.length == 64


def test_stale_chunks_serve_as_context_and_context_survives_an_update():
    sb = SegmentBuilder(371, CTX)
    for i in range(5):  # 160 steps of version 0, not trained on at version 1
        sb.add(make_chunk(first_step=32 * i, sequence=i, version=0), False)
    sb.add(make_chunk(first_step=160, sequence=5, version=1), True)
    (seg,) = sb.take(1)
    assert seg.context_start == 160 - CTX
    np.testing.assert_array_equal(seg.context_obs[:, 0], np.arange(160 - CTX, 160))
    # next update: the episode goes on and its context is still there
    sb.add(make_chunk(first_step=192, sequence=6, version=2), True)
    (seg,) = sb.take(2)
    assert seg.context_start == 192 - CTX and seg.context_obs.shape == (CTX, 371)
    np.testing.assert_array_equal(seg.context_obs[:, 0], np.arange(192 - CTX, 192))


def test_context_starts_at_the_memory_start():
    sb = SegmentBuilder(371, CTX)
    sb.add(make_chunk(first_step=0, sequence=0), False)
    sb.add(make_chunk(first_step=32, sequence=1, memory_start=20), True)
    (seg,) = sb.take(0)
    assert seg.context_start == 20
    np.testing.assert_array_equal(seg.context_obs[:, 0], np.arange(20, 32))


def test_chunks_of_another_version_do_not_join_and_are_discarded_at_take():
    sb = SegmentBuilder(371, CTX)
    sb.add(make_chunk(first_step=0, sequence=0, version=0), True)
    sb.add(make_chunk(first_step=32, sequence=1, version=1), True)
    assert sb.fresh_steps(1) == 31
    segs = sb.take(1)
    assert [s.policy_version for s in segs] == [1]


def test_producer_restart_closes_unfinished_segments_and_accepts_the_new_run():
    sb = SegmentBuilder(371, CTX)
    sb.add(make_chunk(first_step=0, sequence=0, run_id=1, episode_id=0), True)
    sb.add(make_chunk(first_step=32, sequence=1, run_id=1, episode_id=0), True)
    assert sb.live_episodes == 1
    sb.add(make_chunk(first_step=0, sequence=0, run_id=2, episode_id=0), True)
    assert sb.counters.closed_by_restart == 1 and sb.live_episodes == 1
    segs = sb.take(0)
    runs = sorted((s.key[1], s.length) for s in segs)
    assert runs == [(1, 64), (2, 32)]
    # a late chunk of the old run is dropped, not a new live episode
    assert not sb.add(make_chunk(first_step=64, sequence=2, run_id=1, episode_id=0), True)
    assert sb.counters.old_run_chunks == 1 and sb.live_episodes == 1


def test_silent_episode_times_out():
    now = [0.0]
    sb = SegmentBuilder(371, CTX, episode_timeout_s=10.0, clock=lambda: now[0])
    sb.add(make_chunk(first_step=0, sequence=0), True)
    now[0] = 11.0
    assert sb.expire() == [(1, 1, 0)]
    assert sb.live_episodes == 0 and sb.counters.timeouts == 1
    (seg,) = sb.take(0)
    assert math.isnan(seg.bootstrap_value) and seg.trainable_steps == 31
