"""Memory across weight swaps, end to end (DESIGN 4.5): one C++ rollout_worker (the built
binary) and the trainer (this process) over a real LCM socket for several updates. Every
episode runs the full 600 steps (a wide empty hall, sampled actions) while a new version is
announced about every 136 steps per env, so each episode crosses four swaps, two of them past
step 300. The worker carries each episode's memory across the swaps (LSTM state kept,
attention rebuilt from the last 126 observations); a listener on the rollout channel sees the
chunks after each swap continue the episode's memory (memory_start 0), and the trainer's
log-probabilities of every update's fresh steps equal the worker's within 1e-4. Observation
normalisation is on, so each version's weight file also brings new normalisation statistics
that the rebuild must apply to the raw observations it kept.
"""

from __future__ import annotations

import os
import subprocess
import threading
import time
from pathlib import Path
from typing import Dict, List, Tuple

import lcm

from ppo_trainer import lcm_codec as codec
from ppo_trainer.trainer import Trainer, TrainerConfig
from worker_process import find_worker, new_key_file, stop_worker

URL = os.environ.get("UAVNAV_LCM_URL", codec.DEFAULT_URL)
ENVS = 4
UPDATES = 7
STEPS_PER_UPDATE = 512  # + the trainer's quota margin of 32: 136 steps per env per version
T_MAX = 600
HALL = ["--layouts=0", "--sim.world.length_m=60", "--sim.world.width_m=30", "--sim.world.height_m=20",
        "--sim.world.start_x_m=30", "--sim.world.goal_x_m=58", "--sim.world.start_altitude_m=10",
        "--sim.world.obstacle_density_per_m2=0", f"--sim.reward.t_max_steps={T_MAX}"]

ChunkKey = Tuple[int, int]  # (episode_id, first_step)


class ChunkListener:
    """Decodes every verified chunk on the rollout channel on its own LCM handle."""

    def __init__(self, key: bytes, channel: str, obs_dim: int) -> None:
        self.key, self.channel, self.obs_dim = key, channel, obs_dim
        self.chunks: Dict[ChunkKey, codec.Chunk] = {}
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self.lc = lcm.LCM(URL)
        self.lc.subscribe(channel, self.on_message)
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def on_message(self, channel: str, data: bytes) -> None:
        _, payload = codec.open_envelope(self.key, channel, data)
        c = codec.decode_chunk(payload, self.obs_dim)
        with self.lock:
            self.chunks[(c.episode_id, c.first_step)] = c

    def run(self) -> None:
        while not self.stop.is_set():
            self.lc.handle_timeout(100)

    def close(self) -> List[codec.Chunk]:
        self.stop.set()
        self.thread.join(timeout=5)
        with self.lock:
            return sorted(self.chunks.values(), key=lambda c: (c.episode_id, c.first_step))


def test_worker_memory_spans_swaps_past_step_300_and_the_trainer_replays_it_exactly(tmp_path: Path) -> None:
    worker = find_worker()
    key_file = new_key_file(tmp_path)
    prefix = f"SWAPMEM{os.getpid()}_"
    cfg = TrainerConfig(variant="dual", out_dir=str(tmp_path / "run"), key_file=str(key_file), lcm_url=URL,
                        channel_prefix=prefix, steps_per_update=STEPS_PER_UPDATE, total_steps=10**9, seed=0,
                        obs_norm=True, resume=False, progress_bar=False)
    trainer = Trainer(cfg)
    listener = ChunkListener(codec.read_key_file(str(key_file)), codec.rollout_channel(prefix),
                             trainer.model.config.obs_dim)
    proc = subprocess.Popen(
        [str(worker), f"--key_file={key_file}", f"--channel_prefix={prefix}", f"--lcm_url={URL}", "--producer_id=1",
         f"--num_envs={ENVS}", "--seed=3", "--status_period_s=0", *HALL],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rows: List[Dict[str, float]] = []
    deadline = time.monotonic() + 240
    try:
        trainer.run(max_updates=UPDATES, on_update=lambda r: rows.append(r.row),
                    should_stop=lambda: time.monotonic() > deadline)
    finally:
        _, err = stop_worker(proc)
        trainer.close()
        chunks = listener.close()
    diffs = [r["max_log_prob_diff"] for r in rows]
    print(f"max_log_prob_diff per update {['%.1e' % d for d in diffs]}; "
          f"max_value_diff {['%.1e' % r['max_value_diff'] for r in rows]}")
    assert proc.returncode == 0, err
    assert len(rows) == UPDATES, err

    # The swaps the trainer trained on: a chunk of version v >= 1 whose episode's previous chunk
    # is of version v - 1, for v up to the last trained version (UPDATES - 1).
    swaps: List[codec.Chunk] = []
    for prev, c in zip(chunks, chunks[1:]):
        if c.episode_id == prev.episode_id and c.policy_version != prev.policy_version:
            assert c.first_step == prev.end_step
            if c.policy_version < UPDATES:
                swaps.append(c)
    assert all(c.memory_start == 0 for c in chunks), "a memory restarted inside an episode"
    late = [c for c in swaps if c.first_step > 300]
    assert len(late) >= ENVS, [(c.policy_version, c.first_step) for c in swaps]
    assert all(c.lstm_h is not None and float(abs(c.lstm_h).max()) > 0 for c in late)
    assert max(c.end_step for c in chunks) == T_MAX  # positions reach the end of the episode

    # Every update checked the worker's log N(u) of its fresh steps (those after the swaps
    # included) before its first gradient step; nothing was dropped for a context gap.
    print(f"swaps past step 300 (version, step): {[(c.policy_version, c.first_step) for c in late]}")
    assert max(diffs) <= 1e-4, diffs
    assert max(r["max_value_diff"] for r in rows) <= 1e-4
    assert all(r["context_gaps"] == 0 and r["episode_gaps"] == 0 for r in rows)
    k = trainer.counters()
    assert k.total("lost") == 0 and k.unattributed.bad_tag == 0 and k.unattributed.decode_failures == 0
