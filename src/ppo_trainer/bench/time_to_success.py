"""Wall clock from the start of a committed training run to a training success rate, from its
episodes.csv (issue 7's `train.time_to_90pct_minutes`): the first episode at which the success
rate of the last WINDOW finished episodes reaches TARGET.

    python time_to_success.py EPISODES_CSV [--target 0.9] [--window 100]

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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("episodes_csv")
    ap.add_argument("--target", type=float, default=0.9)
    ap.add_argument("--window", type=int, default=100)
    args = ap.parse_args()
    minutes, episodes = minutes_to(args.episodes_csv, args.target, args.window)
    pct = round(100 * args.target)
    if math.isnan(minutes):
        print(f"time_to_success: {args.episodes_csv} never reached {pct} % over {args.window} episodes")
        return 0
    print(f"time_to_success: {pct} % over the last {args.window} episodes after {minutes:.1f} min "
          f"({episodes} episodes) in {args.episodes_csv}")
    print("BENCH " + json.dumps({"name": f"train.time_to_{pct}pct_minutes", "value": round(minutes, 1), "unit": "min"}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
