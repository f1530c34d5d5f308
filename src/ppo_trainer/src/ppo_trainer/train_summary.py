"""A training run's learning curve as a markdown table, from its logs (episodes.csv, updates.csv).

    python -m ppo_trainer.train_summary RUN_DIR [--windows 8]

The run is cut into equal windows of training steps; per window: episodes, success rate (and,
when episodes.csv has the movers column, the success rate and episode count of the episodes
without moving obstacles and of those with some; episodes whose mover count is unknown are in
neither), mean return and progress term, collisions per episode, the split of episode endings,
and the policy entropy at the window's last update, and the curriculum's goal radii and mover
speeds during the window. This is the table docs/training.md quotes for each probe.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
from typing import Dict, List, Optional

from ppo_trainer.lcm_codec import END_CRASH, END_GOAL, END_OUT_OF_BOUNDS, END_TIME_LIMIT

END_REASONS = (END_GOAL, END_CRASH, END_OUT_OF_BOUNDS, END_TIME_LIMIT)


def _read(path: str) -> List[Dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _mean(xs: List[float]) -> float:
    return sum(xs) / len(xs) if xs else math.nan


def _success(eps: List[Dict[str, str]]) -> str:
    n = len(eps)
    return f"{100.0 * sum(1 for e in eps if int(e['end_reason']) == END_GOAL) / n:.1f}" if n else "-"


def _movers(e: Dict[str, str]) -> int:
    """An episode's mover count; -1 where its producer did not know it or the row predates the
    column (a log resumed by a newer trainer leaves it empty)."""
    return int(e["movers"]) if e.get("movers") else -1


def _split(eps: List[Dict[str, str]]) -> List[str]:
    """Success % (episodes) of the episodes without movers and of those with movers."""
    groups = ([e for e in eps if _movers(e) == 0], [e for e in eps if _movers(e) > 0])
    return [f"{_success(g)} ({len(g)})" for g in groups]


def _stages(ups: List[Dict[str, str]], column: str, own: float) -> str:
    """A curriculum column's values during a window ("-" where producers flew their own)."""
    values: List[float] = []
    for u in ups:  # in training order, each change once
        v = float(u.get(column) or own)  # logs older than the column: the producers' own
        if v != own and (not values or values[-1] != v):
            values.append(v)
    return " -> ".join(f"{v:g}" for v in values) or "-"


def summarise(run_dir: str, windows: int = 8) -> str:
    logs = os.path.join(run_dir, "logs")
    updates = _read(os.path.join(logs, "updates.csv"))
    episodes = _read(os.path.join(logs, "episodes.csv"))
    if not updates:
        raise ValueError(f"{logs}/updates.csv has no update yet")
    has_movers = bool(episodes) and "movers" in episodes[0]  # older logs lack the column
    step_of_update = {int(u["update"]): int(u["training_step"]) for u in updates}
    total = max(step_of_update.values())
    width = max(1, math.ceil(total / windows))
    rows = []
    for w in range(windows):
        lo, hi = w * width, min(total, (w + 1) * width)
        # An episode belongs to the window of the training step at which it was logged.
        eps = [e for e in episodes if lo <= step_of_update.get(int(e["update"]), 0) < hi
               or (w == windows - 1 and step_of_update.get(int(e["update"]), 0) == hi)]
        ups = [u for u in updates if lo < int(u["training_step"]) <= hi]
        ends = {r: sum(1 for e in eps if int(e["end_reason"]) == r) for r in END_REASONS}
        n = len(eps)
        rows.append([
            f"{lo / 1000:.0f}k-{hi / 1000:.0f}k", str(n), _success(eps),
            *(_split(eps) if has_movers else []),
            f"{_mean([float(e['raw_return']) for e in eps]):.0f}" if n else "-",
            f"{_mean([float(e['progress']) for e in eps]):.0f}" if n else "-",
            f"{_mean([float(e['collisions']) for e in eps]):.2f}" if n else "-",
            " / ".join(str(ends[r]) for r in END_REASONS),
            f"{float(ups[-1]['entropy']):.2f}" if ups else "-",
            _stages(ups, "goal_radius_m", 0.0),
            _stages(ups, "mover_speed_mps", -1.0),
        ])
    head = ["steps", "episodes", "success %",
            *(["success % no movers (episodes)", "success % movers (episodes)"] if has_movers else []),
            "return", "progress", "collisions/ep",
            "goal / crashed / out / time limit", "entropy", "goal radius (m)",
            "mover speed (m/s)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    last = updates[-1]
    lines.append("")
    lines.append(f"{total} steps in {float(last['wall_s']) / 60:.1f} min "
                 f"({total / max(float(last['wall_s']), 1e-9):.0f} steps/s), {len(episodes)} episodes, "
                 f"{last['lost']} chunks counted lost")
    return "\n".join(lines)


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir")
    p.add_argument("--windows", type=int, default=8)
    args = p.parse_args(argv)
    try:
        print(summarise(args.run_dir, args.windows))
    except (OSError, ValueError, KeyError) as err:
        print(f"train_summary: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
