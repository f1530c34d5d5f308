"""End to end without the simulator: two Python stream producers (subprocesses) and the
trainer talk over a real LCM socket while a third party floods the channel with garbage,
forged and foreign-session chunks; the policy version advances, every update's log-prob
check holds, the bad messages are counted, and quotas are granted per producer."""

import csv
import os
import subprocess
import sys
import time

import threading

import lcm
import pytest

from chunk_factory import make_chunk
from ppo_trainer import lcm_codec as codec
from ppo_trainer.trainer import Trainer, TrainerConfig

URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608"


@pytest.fixture
def setup(tmp_path):
    key_file = tmp_path / "key"
    key_file.write_text(os.urandom(32).hex())
    prefix = f"E{os.getpid()}_{time.monotonic_ns() % 10**9}_"
    cfg = TrainerConfig(variant="dual", out_dir=str(tmp_path / "run"), steps_per_update=256, progress_bar=False,
                        lcm_url=URL, channel_prefix=prefix, key_file=str(key_file), expected_producers=2,
                        resume=False)
    procs = [subprocess.Popen([sys.executable, "-m", "ppo_trainer.stream_producer", "--url", URL, "--prefix", prefix,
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
