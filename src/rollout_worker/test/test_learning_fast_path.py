"""Learning test of the fast path: ppo_trainer (in this process: real torch, real LCM, the
paper's recipe) trains the dual policy from the chunks of one C++ rollout_worker (the built
binary, its own process) on an easy corridor; then the C++ worker flies the trained weights.

Easy task (world params; DESIGN 4.4 rewards but a 1 m goal radius): empty 8 m corridor, goal
5 m ahead, 120-step episodes. Both the untrained (version 0) and the trained weights are scored
with the deterministic policy (mean action, as DESIGN 7 evaluates) on SEEDS fixed simulator
seeds, EVAL_STEPS steps each. Measured (docs/rollout_worker.md): untrained, success 0 on every
seed and mean return -2.5 (it hovers); this test at 10 % loss after 14 updates: success 0.56-0.78
per seed and mean return 600-821 (docs/rollout_worker.md; the drops and rollouts are seeded).
The test needs every trained seed above the best untrained seed by max(100, 10 sd of the
untrained seeds) and a success rate of at least 0.2 on every seed: the untrained policy's is
exactly 0 on every seed, so 0.2 of 32+ episodes per seed cannot happen without learning.

Datagram loss (issue 8, 7): the worker drops RW_LEARNING_DROP (default 0.1) of its chunks before
sending (--drop_fraction, seeded), so the run learns through the loss the protocol must survive
(docs/lcm_protocol.md "Liveness"); the trainer must count every drop as lost and nothing else.
RW_LEARNING_DROP=0 is the loss-free run (then nothing may be lost). The two are compared in
docs/rollout_worker.md.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Dict, List

import numpy as np

from ppo_trainer.trainer import Trainer, TrainerConfig
from worker_process import find_worker, new_key_file, stop_worker

UPDATES = int(os.environ.get("RW_LEARNING_UPDATES", "14"))
DROP = float(os.environ.get("RW_LEARNING_DROP", "0.1"))
SEEDS = (101, 102, 103, 104, 105)
EVAL_STEPS = 4096
EASY_WORLD = ["--layouts=0", "--sim.world.length_m=8", "--sim.world.goal_x_m=6.5",
              "--sim.world.obstacle_density_per_m2=0", "--sim.reward.goal_radius_m=1.0",
              "--sim.reward.t_max_steps=120"]


def score(worker: Path, weights: str, key_file: str, prefix: str) -> List[Dict[str, float]]:
    """Deterministic fixed-weights runs of the C++ worker, one per seed (as many at once as there
    are cores: each is one thread): mean raw return and success rate of the episodes the
    simulator ended."""
    def one(seed: int) -> Dict[str, float]:
        res = subprocess.run(
            [str(worker), f"--weights={weights}", f"--key_file={key_file}", f"--channel_prefix={prefix}EVAL{seed}_",
             "--num_envs=16", f"--seed={seed}", f"--max_steps={EVAL_STEPS}", "--status_period_s=0",
             "--print_stats", "--deterministic", *EASY_WORLD],
            capture_output=True, text=True, timeout=300, check=True)
        stats = json.loads(next(line for line in res.stdout.splitlines() if line.startswith("STATS "))[6:])
        assert stats["finished"] >= 20, stats
        return {"mean_return": stats["mean_return"], "success": stats["goals"] / stats["finished"]}

    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        return list(pool.map(one, SEEDS))


def test_fast_path_training_raises_return_far_beyond_the_untrained_spread(tmp_path: Path) -> None:
    worker = find_worker()
    key_file = new_key_file(tmp_path)
    prefix = f"RWLEARN{os.getpid()}_"
    cfg = TrainerConfig(variant="dual", out_dir=str(tmp_path / "run"), key_file=str(key_file),
                        channel_prefix=prefix, total_steps=10**9, seed=0, resume=False,
                        progress_bar=False)
    trainer = Trainer(cfg)
    untrained = trainer.weight_path(0)
    before = score(worker, untrained, str(key_file), prefix)

    proc = subprocess.Popen(
        [str(worker), f"--key_file={key_file}", f"--channel_prefix={prefix}", "--producer_id=1",
         "--num_envs=16", "--seed=1", "--status_period_s=0", f"--drop_fraction={DROP}", "--print_stats",
         *EASY_WORLD],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rows: List[Dict[str, float]] = []
    try:
        trainer.run(max_updates=UPDATES, on_update=lambda r: rows.append(r.row))
    finally:
        out, err = stop_worker(proc)
        trainer.close()
    assert proc.returncode == 0, err
    assert len(rows) == UPDATES, err
    # Every update's log-probabilities matched the C++ producer's before its first gradient step.
    assert max(r["max_log_prob_diff"] for r in rows) < 1e-4
    k = trainer.counters()
    assert k.unattributed.bad_tag == 0 and k.unattributed.decode_failures == 0 and k.unattributed.overflow == 0
    dropped = json.loads(next(line for line in out.splitlines() if line.startswith("STATS "))[6:])["dropped"]
    # Each drop a later chunk followed is a gap the trainer counted; no chunk was lost otherwise
    # (the drops after the trainer's last read are the slack).
    assert k.total("lost") <= dropped, (k.total("lost"), dropped)
    assert (k.total("lost") > 0) == (DROP > 0), (k.total("lost"), dropped)
    loss = (f"drop_fraction {DROP}: worker dropped {dropped} chunks, trainer counted {k.total('lost')} lost; "
            f"top-ups {rows[-1]['top_ups']} (stall {rows[-1]['stall_top_ups']}), short batches "
            f"{rows[-1]['short_batches']}; training success in the last 5 updates "
            f"{np.round([r['success_rate'] for r in rows[-5:]], 2)}")
    print(loss, file=sys.stderr)

    after = score(worker, trainer.weight_path(trainer.version), str(key_file), prefix)
    r0 = np.array([s["mean_return"] for s in before])
    r1 = np.array([s["mean_return"] for s in after])
    s0 = [s["success"] for s in before]
    s1 = [s["success"] for s in after]
    margin = max(100.0, 10.0 * float(r0.std(ddof=1)))
    report = (f"untrained per-seed mean return {np.round(r0, 1)} success {np.round(s0, 2)}; after {UPDATES} "
              f"updates {np.round(r1, 1)} success {np.round(s1, 2)}; margin {margin:.1f}")
    print(report, file=sys.stderr)
    assert max(s0) == 0.0, "the untrained policy reaches the goal: the task is not what the margins assume"
    assert r1.min() > r0.max() + margin, report
    assert min(s1) >= 0.2, report
