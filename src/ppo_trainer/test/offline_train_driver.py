"""Runs the Trainer without LCM on chunks of the toy stream producer, deterministically:
update k trains on steps a fresh producer (run id k + 1, seed k) made with the current
weights. Used by test_checkpoint.py, which kills it with SIGKILL and resumes it.

    python offline_train_driver.py OUT_DIR N_UPDATES
"""

import copy
import sys

import torch

from ppo_trainer.trainer import Trainer, TrainerConfig
from stream_producer import StreamProducer

STEPS = 256


def main() -> int:
    out_dir, n_updates = sys.argv[1], int(sys.argv[2])
    cfg = TrainerConfig(variant="dual", out_dir=out_dir, steps_per_update=STEPS, progress_bar=False, resume=True)
    tr = Trainer(cfg, use_lcm=False)
    print(f"start {tr.update_index}", flush=True)
    while tr.update_index < n_updates:
        u = tr.update_index
        chunks = []
        StreamProducer(copy.deepcopy(tr.model), tr.version, 1, u + 1, chunks.append, n_envs=2, seed=u).run(STEPS + 8)
        print(f"feeding {u + 1}", flush=True)
        tr.feed([(c, True) for c in chunks])
        r = tr.update()
        print(f"done {r.update} dlogp {r.stats.max_log_prob_diff:.3g}", flush=True)
    torch.save(tr.model.state_dict(), f"{out_dir}/final.pt")
    tr.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
