"""End to end without the simulator: two Python stream producers (subprocesses) and the
trainer talk over a real LCM socket while a third party floods the channel with garbage,
forged and foreign-session chunks; the policy version advances, every update's log-prob
check holds, the bad messages are counted, and quotas are granted per producer. Then
liveness: producers (threads) whose last chunks before every quota are lost, with their
statuses delivered or lost as well, and training still goes on."""

import csv
import math
import os
import random
import subprocess
import sys
import threading
import time
from typing import Dict

import lcm
import pytest

from chunk_factory import make_chunk
from conftest import BENCH
from ppo_trainer import lcm_codec as codec
from ppo_trainer.trainer import Trainer, TrainerConfig
from stream_producer import LcmStreamProducer

URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608"


@pytest.fixture
def setup(tmp_path):
    key_file = tmp_path / "key"
    key_file.write_text(os.urandom(32).hex())
    prefix = f"E{os.getpid()}_{time.monotonic_ns() % 10**9}_"
    cfg = TrainerConfig(variant="dual", out_dir=str(tmp_path / "run"), steps_per_update=256, progress_bar=False,
                        lcm_url=URL, channel_prefix=prefix, key_file=str(key_file), expected_producers=2,
                        resume=False)
    procs = [subprocess.Popen([sys.executable, str(BENCH / "stream_producer.py"), "--url", URL, "--prefix", prefix,
                               "--key-file", str(key_file), "--producer-id", str(pid), "--envs", "2",
                               "--seed", str(pid), "--duration-s", "120"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
             for pid in (11, 12)]
    yield cfg
    for p in procs:
        p.terminate()
    for p in procs:
        p.wait(timeout=10)


def attack(cfg, key: bytes, stop: threading.Event) -> None:
    """Garbage, forged, foreign-session and replayed chunks on the trainer's channel."""
    channel = codec.rollout_channel(cfg.channel_prefix)
    lc = lcm.LCM(URL)
    forged = codec.seal(os.urandom(32), channel, 1, codec.encode_chunk(make_chunk(producer_id=99)))
    foreign = codec.seal(key, channel, 12345, codec.encode_chunk(make_chunk(producer_id=98)))
    while not stop.is_set():
        lc.publish(channel, b"garbage")
        lc.publish(channel, forged)
        lc.publish(channel, foreign)
        time.sleep(0.05)


def test_trainer_updates_from_two_lcm_producers_and_announces_new_versions(setup):
    cfg = setup
    trainer = Trainer(cfg)
    results = []
    deadline = time.monotonic() + 120
    stop = threading.Event()
    attacker = threading.Thread(target=attack, args=(cfg, codec.read_key_file(cfg.key_file), stop))
    attacker.start()
    try:
        trainer.run(max_updates=3, should_stop=lambda: time.monotonic() > deadline, on_update=results.append)
    finally:
        stop.set()
        attacker.join()
        trainer.close()
    assert [r.policy_version for r in results] == [1, 2, 3]
    assert all(r.stats.max_log_prob_diff < 1e-4 for r in results), [r.stats.max_log_prob_diff for r in results]
    assert all(r.stats.steps >= 256 for r in results)
    k = trainer.counters()
    assert set(k.producers) == {11, 12}
    assert k.total("lost") == 0 and k.total("duplicates") == 0
    assert k.unattributed.bad_tag > 0 and k.unattributed.decode_failures > 0
    assert k.unattributed.wrong_session > 0
    assert set(trainer.quotas) == {11, 12}  # both delivered, both granted a share
    assert all(q == 256 // 2 + cfg.quota_margin for q in trainer.quotas.values())
    assert os.path.exists(trainer.weight_path(3)) and os.path.exists(trainer.checkpoint_path)
    with open(os.path.join(trainer.log_dir, "updates.csv")) as f:
        rows = list(csv.DictReader(f))
    assert [int(r["policy_version"]) for r in rows] == [1, 2, 3]
    assert int(rows[-1]["producers"]) == 2


class LossyProducer(LcmStreamProducer):
    """Loses a fifth of its chunks at random (seeded) and every chunk cut by a version's first
    quota (the last one of each environment before it waits: its bootstrap is unknown); with
    send_status False every status too."""

    def __init__(self, *args, send_status: bool, **kw) -> None:
        super().__init__(*args, **kw)
        self.send_status = send_status
        self.lost = 0
        self._rng = random.Random(self.producer_id)
        self._first_quota: Dict[int, int] = {}

    def _publish(self, chunk) -> None:
        quota = self.announce.quota_for(self.producer_id)
        first = self._first_quota.setdefault(self.announce.version, quota)
        cut_by_quota = chunk.end_reason == codec.END_NONE and math.isnan(chunk.bootstrap_value)
        if (quota == first and cut_by_quota) or self._rng.random() < 0.2:
            self.lost += 1  # its sequence number is used: the trainer sees the gap
            return
        super()._publish(chunk)

    def _report_wait(self) -> None:
        if self.send_status:
            super()._report_wait()


@pytest.mark.parametrize("send_status", [True, False], ids=["statuses_arrive", "statuses_lost"])
def test_training_goes_on_when_chunks_and_the_last_ones_before_every_quota_are_lost(tmp_path, send_status):
    key_file = tmp_path / "key"
    key_file.write_text(os.urandom(32).hex())
    key = codec.read_key_file(str(key_file))
    prefix = f"L{os.getpid()}_{time.monotonic_ns() % 10**9}_"
    # With statuses the stall timeout is out of reach (4 updates cannot wait 4 x 60 s in the
    # deadline); without them it is what keeps the run going.
    cfg = TrainerConfig(variant="mlp", out_dir=str(tmp_path / "run"), steps_per_update=256, progress_bar=False,
                        lcm_url=URL, channel_prefix=prefix, key_file=str(key_file), expected_producers=2,
                        resume=False, stall_timeout_s=60.0 if send_status else 1.0)
    trainer = Trainer(cfg)
    producers = [LossyProducer(URL, prefix, key, pid, n_envs=2, seed=pid, send_status=send_status)
                 for pid in (21, 22)]
    stop = threading.Event()
    threads = [threading.Thread(target=p.run, args=(stop,)) for p in producers]
    for t in threads:
        t.start()
    results = []
    deadline = time.monotonic() + (100 if send_status else 150)
    try:
        trainer.run(max_updates=4, should_stop=lambda: time.monotonic() > deadline, on_update=results.append)
    finally:
        stop.set()
        for t in threads:
            t.join()
        trainer.close()
    assert [r.policy_version for r in results] == [1, 2, 3, 4]
    k = trainer.counters()
    assert k.producers[21].lost >= 8 and k.producers[22].lost >= 8
    assert all(p.lost >= k.producers[p.producer_id].lost for p in producers)  # gaps are what was lost
    row = results[-1].row
    logged = {int(p): int(n) for p, n in (item.split(":") for item in row["lost_by_producer"].split())}
    assert set(logged) == {21, 22} and sum(logged.values()) == row["lost"]
    assert all(0 < logged[p] <= k.producers[p].lost for p in logged)
    # A full batch every update, unless a top-up brought nothing at all (counted).
    assert all(r.stats.steps >= 256 for r in results) or row["short_batches"] > 0
    if send_status:
        assert row["top_ups"] >= 2 and row["stall_top_ups"] == 0
        assert k.producers[21].statuses > 0 and k.producers[22].statuses > 0
    else:
        assert row["statuses"] == 0 and row["top_ups"] == 0 and row["stall_top_ups"] >= 2
