"""Report of a flight bag (launch/record.launch, `record:=true`): each episode's outcome as the
simulator's episode topic gave it, a summary, and the trajectory figures (top and side view over
the obstacles, one PNG per vehicle and layout).

    python -m ppo_trainer.bag_report runs/bags/fly_<date>.bag [--out DIR] [--no-figures]

Output lines (one per episode, bag order per vehicle):
    uav0 episode 2 layout 0: success after 412 steps, return 1130.4, 0 collision(s)
an episode the bag caught late says "recorded from step N" (its return covers the recorded
steps only); one the bag ends in says "unfinished". DIR defaults to <bag without .bag>_report/.
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
from typing import List, Optional, Sequence

from ppo_trainer.flight_bag import FlownEpisode, read_bag


def episode_line(e: FlownEpisode) -> str:
    who = f"{e.vehicle or '/'} episode {e.episode_id} layout {e.layout_id}"
    if e.outcome is None:
        return f"{who}: unfinished, steps {e.first_step}-{e.last_step} recorded"
    late = f", recorded from step {e.first_step}" if e.first_step > 0 else ""
    return (f"{who}: {e.outcome} after {e.last_step} steps, return {e.episode_return:.1f}, "
            f"{e.collisions} collision(s){late}")


def summary_line(episodes: Sequence[FlownEpisode]) -> str:
    finished = [e for e in episodes if e.outcome is not None]
    if not finished:
        return "summary: no episode finished in the bag"
    counts = collections.Counter(e.outcome for e in finished)
    split = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    return (f"summary: {len(finished)} finished episodes, {counts['success']} successes "
            f"({100.0 * counts['success'] / len(finished):.0f} %); {split}")


def write_figures(episodes: Sequence[FlownEpisode], out_dir: str) -> List[str]:
    from ppo_trainer.trajectory_figure import draw_layout, group_by_layout  # matplotlib only when drawing

    os.makedirs(out_dir, exist_ok=True)
    written = []
    for (vehicle, layout), group in sorted(group_by_layout(episodes).items()):
        name = f"{vehicle or 'root'}_layout{layout}.png"
        path = os.path.join(out_dir, name)
        draw_layout(group, path, f"{vehicle or '/'} layout {layout}")
        written.append(path)
    return written


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", help="a bag recorded with record:=true")
    parser.add_argument("--out", help="directory of the figures (default: <bag>_report/)")
    parser.add_argument("--no-figures", action="store_true", help="print the outcomes only")
    args = parser.parse_args(argv)
    if not os.path.isfile(args.bag):
        print(f"bag_report: no such bag {args.bag}", file=sys.stderr)
        return 2
    episodes = read_bag(args.bag)
    if not episodes:
        print(f"bag_report: {args.bag} holds no episode topic (uav_nav_msgs/EpisodeStep)", file=sys.stderr)
        return 1
    for e in episodes:
        print(episode_line(e))
    print(summary_line(episodes))
    if not args.no_figures:
        out = args.out or os.path.splitext(args.bag)[0] + "_report"
        for path in write_figures(episodes, out):
            print(f"figure: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
