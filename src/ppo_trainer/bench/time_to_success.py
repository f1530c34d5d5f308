"""Wall clock from the start of a committed training run to a training success rate, from its
episodes.csv (issue 7's `train.time_to_90pct_minutes`): the first episode at which the success
rate of the last WINDOW finished episodes reaches TARGET. A recipe whose PPO phase ends below
TARGET goes on in its DAgger log (--dagger dagger.csv): the first iteration whose student flew
alone (oracle share 0) and reached TARGET on the static layouts, timed at the end of that
iteration's flights, after the whole PPO phase.

    python time_to_success.py EPISODES_CSV [--dagger DAGGER_CSV] [--target 0.9] [--window 100]

Prints a BENCH line in minutes, or only a note when the run never got there.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from collections import deque


def minutes_to(path: str, target: float, window: int) -> tuple[float, int]:
    """(minutes, training episodes so far) at the first episode where the rolling rate reaches target."""
    recent: deque = deque(maxlen=window)
    with open(path, newline="") as f:
        for n, row in enumerate(csv.DictReader(f), start=1):
            recent.append(row["success"] == "1")
            if len(recent) == window and sum(recent) >= target * window:
                return float(row["wall_s"]) / 60.0, n
    return math.nan, 0


def ppo_minutes(path: str) -> float:
    """Wall clock of the whole PPO run: its last episode's time."""
    wall = 0.0
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            wall = float(row["wall_s"])
    return wall / 60.0


def dagger_minutes_to(path: str, target: float) -> tuple[float, int]:
    """(minutes into DAgger, iteration) at the end of the first student-only iteration's flights
    whose static success reaches target."""
    elapsed_s = 0.0
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            flights_end_s = elapsed_s + float(row["collect_s"])
            if float(row["share"]) == 0.0 and float(row["success_static"]) >= target:
                return flights_end_s / 60.0, int(row["iteration"])
            elapsed_s = flights_end_s + float(row["clone_s"])
    return math.nan, -1


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("episodes_csv")
    ap.add_argument("--dagger", help="the recipe's dagger.csv, read when the PPO phase never reached the target")
    ap.add_argument("--target", type=float, default=0.9)
    ap.add_argument("--window", type=int, default=100)
    args = ap.parse_args()
    minutes, episodes = minutes_to(args.episodes_csv, args.target, args.window)
    pct = round(100 * args.target)
    if not math.isnan(minutes):
        print(f"time_to_success: {pct} % over the last {args.window} episodes after {minutes:.1f} min "
              f"({episodes} episodes) in {args.episodes_csv}")
    else:
        print(f"time_to_success: {args.episodes_csv} never reached {pct} % over {args.window} episodes")
        if not args.dagger:
            return 0
        into_dagger, iteration = dagger_minutes_to(args.dagger, args.target)
        if math.isnan(into_dagger):
            print(f"time_to_success: {args.dagger} never reached {pct} % on the static layouts either")
            return 0
        minutes = ppo_minutes(args.episodes_csv) + into_dagger
        print(f"time_to_success: {pct} % of the DAgger student's own static flights in iteration {iteration}, "
              f"{minutes:.1f} min after the start ({args.dagger})")
    print("BENCH " + json.dumps({"name": f"train.time_to_{pct}pct_minutes", "value": round(minutes, 1), "unit": "min"}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
