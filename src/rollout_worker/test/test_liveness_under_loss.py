"""Liveness of the fast path under loss (DESIGN 4.7, docs/lcm_protocol.md "Liveness"): two C++
rollout_worker processes (the built binary) drop a fifth of their chunks before sending
(--drop_fraction, seeded), and ppo_trainer (in this process: real torch, real LCM) still
trains update after update. The trainer's stall timeout is set out of reach, so every top-up
it needs must come from the workers' producer_status messages."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

from ppo_trainer.trainer import Trainer, TrainerConfig
from worker_process import find_worker, new_key_file

UPDATES = 4


def test_workers_losing_a_fifth_of_their_chunks_still_feed_update_after_update(tmp_path: Path) -> None:
    worker = find_worker()
    key_file = new_key_file(tmp_path)
    prefix = f"RWLOSS{os.getpid()}_"
    cfg = TrainerConfig(variant="mlp", out_dir=str(tmp_path / "run"), key_file=str(key_file), channel_prefix=prefix,
                        steps_per_update=512, expected_producers=2, stall_timeout_s=600.0, resume=False,
                        progress_bar=False)
    trainer = Trainer(cfg)
    procs = [subprocess.Popen([str(worker), f"--key_file={key_file}", f"--channel_prefix={prefix}", f"--producer_id={pid}",
                               "--num_envs=4", f"--seed={pid}", "--status_period_s=0", "--drop_fraction=0.2",
                               "--print_stats"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for pid in (1, 2)]
    rows = []
    deadline = time.monotonic() + 240
    try:
        trainer.run(max_updates=UPDATES, should_stop=lambda: time.monotonic() > deadline,
                    on_update=lambda r: rows.append(r.row))
    finally:
        for p in procs:
            p.send_signal(signal.SIGINT)
        outs = [p.communicate(timeout=60) for p in procs]
        trainer.close()
    assert [p.returncode for p in procs] == [0, 0], [err for _, err in outs]
    assert len(rows) == UPDATES, [err[-2000:] for _, err in outs]
    stats = [json.loads(next(line for line in out.splitlines() if line.startswith("STATS "))[6:]) for out, _ in outs]
    k = trainer.counters()
    for s in stats:
        assert s["dropped"] > 0 and s["statuses"] > 0, s
        # Every dropped chunk that a later one followed is a gap the trainer counted.
        assert 0 < k.producers[s["producer_id"]].lost <= s["dropped"], (s, k.producers)
    last = rows[-1]
    # The log's per-producer loss, as it stood at the last update (the workers sent more since).
    logged = {int(p): int(n) for p, n in (item.split(":") for item in last["lost_by_producer"].split())}
    assert set(logged) == {1, 2} and sum(logged.values()) == last["lost"]
    assert all(0 < logged[p] <= k.producers[p].lost for p in logged), (logged, k.producers)
    assert last["top_ups"] >= 2 and last["stall_top_ups"] == 0, last
    assert last["statuses"] >= UPDATES
    assert max(r["max_log_prob_diff"] for r in rows) < 1e-4
