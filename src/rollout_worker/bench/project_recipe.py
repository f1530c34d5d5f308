"""Projected wall clock of the paper's 3M-step recipe on this machine, from figures measured in
the same `make bench` run (read from its log of BENCH lines), DESIGN 5 target <= 45 min:

    components: minutes = ceil(3e6 / 2048) * (2048 / rollout.all.steps_per_s
                          + trainer.update.cycle_s + trainer.update.phase.checkpoint_s) / 60
    real run:   minutes = 3e6 / train.real_run.steps_per_s / 60

PPO stays on-policy and nothing overlaps: for each update the workers produce 2048 steps with
the current weights (both cores, the trainer idle but for its intake thread), then wait while
the trainer builds the batch, runs 4 epochs of 4 x 128-step minibatches and exports and
announces the next weights (cycle_s). The checkpoint comes after the announce, on one core
while the workers collect again; it is counted in full (a bound, not an estimate). The
components leave out what only a real run has: 8 instead of 16 environments per worker, the
workers loading and checking every new weight file, chunk intake and the quota hand-over. The
real run (`make train`'s recipe for 20 updates, bench_trainer --real-run) has all of it.

    python project_recipe.py BENCH_LOG
"""

from __future__ import annotations

import json
import math
import re
import sys
from typing import Dict

RECIPE_STEPS = 3_000_000
STEPS_PER_UPDATE = 2048
TARGET_MINUTES = 45.0


def figures(path: str) -> Dict[str, float]:
    out: Dict[str, float] = {}
    for line in open(path):
        m = re.match(r"^BENCH (\{.*\})\s*$", line.strip())
        if m:
            d = json.loads(m.group(1))
            out[d["name"]] = float(d["value"])
    return out


def bench(name: str, value: float) -> None:
    print("BENCH " + json.dumps({"name": name, "value": round(value, 1), "unit": "min"}))


def main(argv: list) -> int:
    f = figures(argv[1])
    rollout = f.get("rollout.all.steps_per_s")
    cycle = f.get("trainer.update.cycle_s")
    if not rollout or cycle is None:
        print("project_recipe: rollout.all.steps_per_s or trainer.update.cycle_s missing from the log",
              file=sys.stderr)
        return 1
    checkpoint = f.get("trainer.update.phase.checkpoint_s", 0.0)
    updates = math.ceil(RECIPE_STEPS / STEPS_PER_UPDATE)
    rollout_s = STEPS_PER_UPDATE / rollout
    per_update = rollout_s + cycle + checkpoint
    minutes = updates * per_update / 60.0
    print(f"3M-step recipe from components: {updates} updates x ({rollout_s:.2f} s rollout at {rollout:.0f} "
          f"steps/s + {cycle:.2f} s update to announce + {checkpoint:.2f} s checkpoint) = {minutes:.0f} min "
          f"(target <= {TARGET_MINUTES:.0f}; update share {(cycle + checkpoint) / per_update:.0%})")
    bench("train.recipe_3m.projected_minutes", minutes)
    real = f.get("train.real_run.steps_per_s")
    if real:
        real_minutes = RECIPE_STEPS / real / 60.0
        print(f"3M-step recipe from the real run: {real:.0f} steps/s -> {real_minutes:.0f} min "
              f"({real_minutes / minutes:.2f}x the components' figure)")
        bench("train.recipe_3m.real_run_projected_minutes", real_minutes)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
