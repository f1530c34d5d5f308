"""Evaluation and fixed-weights workers never publish on a channel a trainer listens to (issue 8,
6). A real trainer listens on its prefix; a sampling fixed-weights worker (`--weights`, its chunks
even signed with the trainer's own session, so they would be trained on if they reached it) and a
deterministic evaluation worker run on the same prefix and the same LCM URL, while a raw LCM
subscriber records every channel anyone publishes on. The trainer must receive nothing at all
(no chunk, no status, nothing refused); the fixed worker's chunks must all travel on
<prefix>ROLLOUT_FIXED and the evaluation worker's nowhere.
"""

from __future__ import annotations

import collections
import json
import os
import subprocess
import threading
import time
from pathlib import Path
from typing import Counter, Dict

import lcm

from ppo_trainer import lcm_codec as codec
from ppo_trainer.trainer import Trainer, TrainerConfig
from worker_process import find_worker, new_key_file

URL = "udpm://239.255.76.67:7855?ttl=0&recv_buf_size=8388608"


def run_worker(args: list) -> Dict:
    res = subprocess.run([str(find_worker()), *args, "--num_envs=4", "--max_steps=512", "--status_period_s=0",
                          "--print_stats", f"--lcm_url={URL}"], capture_output=True, text=True, timeout=120, check=True)
    return json.loads(next(ln for ln in res.stdout.splitlines() if ln.startswith("STATS "))[6:])


def test_fixed_weights_and_evaluation_workers_reach_no_trainer(tmp_path: Path) -> None:
    key_file = new_key_file(tmp_path)
    prefix = f"RWFIXED{os.getpid()}_"
    trainer = Trainer(TrainerConfig(variant="mlp", out_dir=str(tmp_path / "run"), key_file=str(key_file),
                                    channel_prefix=prefix, lcm_url=URL, resume=False, progress_bar=False))
    seen: Counter[str] = collections.Counter()
    lc = lcm.LCM(URL)
    lc.subscribe(f"{prefix}.*", lambda channel, _data: seen.update([channel]))
    stop = threading.Event()

    def listen() -> None:
        while not stop.is_set():
            lc.handle_timeout(50)

    listener = threading.Thread(target=listen)
    listener.start()
    trainer.start()
    try:
        weights = trainer.weight_path(0)
        common = [f"--weights={weights}", f"--key_file={key_file}", f"--channel_prefix={prefix}"]
        fixed = run_worker([*common, f"--session_id={trainer.session_id}", "--producer_id=7"])
        evaluation = run_worker([*common, "--deterministic", "--producer_id=8"])
        deadline = time.monotonic() + 2.0
        while time.monotonic() < deadline:
            trainer.poll()
            time.sleep(0.05)
    finally:
        stop.set()
        listener.join()
        trainer.close()
    k = trainer.counters()
    assert k.producers == {} and k.total("received") == 0 and k.total("statuses") == 0, k
    u = k.unattributed
    assert (u.wrong_session, u.bad_tag, u.decode_failures, u.overflow) == (0, 0, 0, 0), u
    assert fixed["published"] > 0 and evaluation["published"] == 0, (fixed, evaluation)
    assert seen[codec.fixed_rollout_channel(prefix)] == fixed["published"], seen
    for heard in (codec.rollout_channel(prefix), codec.status_channel(prefix)):
        assert seen[heard] == 0, seen
    assert set(seen) <= {codec.fixed_rollout_channel(prefix), codec.policy_channel(prefix)}, seen
