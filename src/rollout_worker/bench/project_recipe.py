"""Projected wall clock of the paper's 3M-step recipe on this machine, from figures measured in
the same `make bench` run (read from its log of BENCH lines):

    minutes = ceil(3e6 / 2048) * (2048 / rollout.all.steps_per_s + trainer.update.cycle_s) / 60

PPO stays on-policy and nothing overlaps: for each update the workers produce 2048 steps with
the current weights (both cores, the trainer idle but for its intake thread), then wait while
the trainer builds the batch, runs 4 epochs of 4 x 128-step minibatches, exports and
announces the next weights and checkpoints (cycle_s; 2048 / trainer.update.samples_per_s if
cycle_s is missing).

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


def figures(path: str) -> Dict[str, float]:
    out: Dict[str, float] = {}
    for line in open(path):
        m = re.match(r"^BENCH (\{.*\})\s*$", line.strip())
        if m:
            d = json.loads(m.group(1))
            out[d["name"]] = float(d["value"])
    return out


def main(argv: list) -> int:
    f = figures(argv[1])
    rollout = f.get("rollout.all.steps_per_s")
    if not rollout:
        print("project_recipe: rollout.all.steps_per_s missing from the log", file=sys.stderr)
        return 1
    cycle = f.get("trainer.update.cycle_s")
    source = "trainer.update.cycle_s"
    if cycle is None:
        rate = f.get("trainer.update.samples_per_s")
        if not rate:
            print("project_recipe: neither trainer.update.cycle_s nor samples_per_s in the log", file=sys.stderr)
            return 1
        cycle, source = STEPS_PER_UPDATE / rate, "2048 / trainer.update.samples_per_s"
    updates = math.ceil(RECIPE_STEPS / STEPS_PER_UPDATE)
    rollout_s = STEPS_PER_UPDATE / rollout
    minutes = updates * (rollout_s + cycle) / 60.0
    print(f"3M-step recipe: {updates} updates x ({rollout_s:.2f} s rollout at {rollout:.0f} steps/s + "
          f"{cycle:.2f} s update [{source}]) = {minutes:.0f} min (target <= 90; rollout share "
          f"{rollout_s / (rollout_s + cycle):.0%})")
    print("BENCH " + json.dumps({"name": "train.recipe_3m.projected_minutes", "value": round(minutes, 1),
                                 "unit": "min"}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
