"""Intake over a real LCM socket: bad input is counted and dropped, the thread keeps running."""

import os
import time

import lcm
import pytest

from chunk_factory import make_chunk
from ppo_trainer import lcm_codec as codec
from ppo_trainer.intake import ChunkIntake, LcmIntake
from uavnav import policy_announce

URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608"
KEY = os.urandom(32)
SESSION = 4242


def unique_prefix(tag: str) -> str:
    return f"T{os.getpid()}_{tag}_{time.monotonic_ns() % 10**9}_"


def wait_for(cond, timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.01)
    return cond()


def sealed(channel: str, chunk, key: bytes = KEY, session: int = SESSION) -> bytes:
    return codec.seal(key, channel, session, codec.encode_chunk(chunk))


@pytest.fixture
def link():
    channel = codec.rollout_channel(unique_prefix("intake"))
    intake = LcmIntake(URL, KEY, channel, SESSION)
    intake.start()
    pub = lcm.LCM(URL)
    yield intake, pub, channel
    intake.stop()


def test_every_kind_of_bad_message_is_counted_and_dropped_while_intake_keeps_running(link):
    intake, pub, channel = link
    good0 = make_chunk(sequence=0, first_step=0)
    pub.publish(channel, sealed(channel, good0))
    pub.publish(channel, b"\x00garbage bytes that are no envelope at all")  # garbage
    # a valid LCM message of another type: wrong fingerprint
    other = policy_announce()
    other.sha256 = bytes(32)
    pub.publish(channel, other.encode())
    pub.publish(channel, sealed(channel, make_chunk(sequence=1, first_step=32))[:-100])  # truncated
    forged = bytearray(sealed(channel, make_chunk(sequence=1, first_step=32)))
    forged[200] ^= 0xFF  # bad tag: a flipped payload byte
    pub.publish(channel, bytes(forged))
    pub.publish(channel, sealed(channel, good0))  # replayed chunk
    pub.publish(channel, sealed(channel, make_chunk(sequence=1, first_step=32), session=SESSION + 1))
    pub.publish(channel, sealed(channel, make_chunk(sequence=1, first_step=32, version=0)))
    pub.publish(channel, sealed(channel, make_chunk(sequence=2, first_step=64, version=3)))  # stale at v5
    assert wait_for(lambda: intake.counters().producers.get(1) is not None
                    and intake.counters().producers[1].received == 3)
    assert wait_for(lambda: intake.handled >= 9)
    k = intake.counters()
    assert k.unattributed.decode_failures == 3  # garbage, wrong fingerprint, truncated
    assert k.unattributed.bad_tag == 1
    assert k.unattributed.wrong_session == 1
    assert k.producers[1].duplicates == 1
    assert k.producers[1].lost == 0
    drained = intake.drain(current_version=3)
    assert [c.sequence for c, fresh in drained] == [0, 1, 2]
    assert [fresh for _, fresh in drained] == [False, False, True]  # version 0 is 3 behind
    assert intake.counters().producers[1].stale == 2
    # still running after all that
    pub.publish(channel, sealed(channel, make_chunk(sequence=3, first_step=96, version=3)))
    assert wait_for(lambda: intake.queued() == 1)


def test_sequence_gap_counts_lost_chunks(link):
    intake, pub, channel = link
    for seq in (0, 1, 4, 5):
        pub.publish(channel, sealed(channel, make_chunk(sequence=seq, first_step=32 * seq)))
    assert wait_for(lambda: intake.queued() == 4)
    assert intake.counters().producers[1].lost == 2


def test_producer_restart_with_new_run_id_is_a_fresh_stream(link):
    intake, pub, channel = link
    for seq in range(3):
        pub.publish(channel, sealed(channel, make_chunk(sequence=seq, run_id=10, first_step=32 * seq)))
    # restarted producer: sequence numbers begin again at 0, not duplicates
    for seq in range(2):
        pub.publish(channel, sealed(channel, make_chunk(sequence=seq, run_id=11, first_step=32 * seq)))
    assert wait_for(lambda: intake.queued() == 5)
    k = intake.counters().producers[1]
    assert (k.received, k.duplicates, k.lost, k.restarts) == (5, 0, 0, 1)


def test_handle_never_raises_on_random_bytes():
    intake = ChunkIntake(KEY, "C", SESSION)
    rng = __import__("numpy").random.default_rng(0)
    for n in (0, 1, 7, 50, 60, 1000, 60000):
        intake.handle("C", rng.bytes(n))
    assert intake.counters().unattributed.decode_failures == 7
    assert intake.queued() == 0


def test_a_burst_beyond_lcm_default_queue_waits_for_a_busy_intake_thread():
    """LCM's receive thread queues at most 30 messages per subscription by default and drops
    the rest silently; a burst of chunks arriving while the intake thread is busy (here: not
    started) must wait in the queue instead."""
    channel = codec.rollout_channel(unique_prefix("burst"))
    intake = LcmIntake(URL, KEY, channel, SESSION)  # subscribed, but nobody handles yet
    pub = lcm.LCM(URL)
    try:
        for seq in range(100):
            pub.publish(channel, sealed(channel, make_chunk(sequence=seq, first_step=32 * seq)))
        time.sleep(0.5)
        intake.start()
        assert wait_for(lambda: intake.queued() == 100, 20.0), intake.counters()
        assert intake.counters().producers[1].lost == 0
    finally:
        intake.stop()


def test_statuses_come_through_their_channel_newest_per_producer_and_are_taken_once():
    prefix = unique_prefix("status")
    channel, status_ch = codec.rollout_channel(prefix), codec.status_channel(prefix)
    intake = LcmIntake(URL, KEY, channel, SESSION, status_channel=status_ch)
    intake.start()
    pub = lcm.LCM(URL)

    def status(pid, steps, session=SESSION):
        st = codec.Status(producer_id=pid, run_id=1, policy_version=0, quota=64, steps=steps, last_sequence=1)
        return codec.seal(KEY, status_ch, session, codec.encode_status(st))
    try:
        pub.publish(channel, sealed(channel, make_chunk(sequence=0, first_step=0)))
        pub.publish(channel, sealed(channel, make_chunk(sequence=1, first_step=32)))
        pub.publish(status_ch, status(1, 60))
        pub.publish(status_ch, status(1, 64))  # a newer wait of the same producer
        pub.publish(status_ch, status(2, 64, session=SESSION + 1))  # another trainer's session
        pub.publish(status_ch, sealed(status_ch, make_chunk(sequence=2)))  # a chunk on the status channel
        assert wait_for(lambda: intake.handled >= 6)
        # Statuses first, then the queue: the chunks a status speaks of are in it already.
        taken = intake.take_statuses()
        assert [(st.producer_id, st.steps) for st in taken] == [(1, 64)]
        assert [c.sequence for c, _ in intake.drain(0)] == [0, 1]
        assert intake.take_statuses() == []
        k = intake.counters()
        assert k.producers[1].statuses == 2 and k.producers[1].received == 2
        assert k.unattributed.wrong_session == 1 and k.unattributed.decode_failures == 1
    finally:
        intake.stop()
