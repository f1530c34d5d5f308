#!/usr/bin/env python3
"""Prints each finished episode of a vehicle namespace (outcome, steps, return, end position)
and a closing summary line, then shuts the launch down after ~episodes episodes (0 = never).

Used by `make fly` for whatever flies the vehicle (policy_node or the scripted pilot):
    rosrun uav_sim episode_monitor.py _episodes:=6   (in the vehicle's namespace)
"""

import collections
from typing import Dict, Optional, Tuple

import rospy
from nav_msgs.msg import Odometry
from uav_nav_msgs.msg import EpisodeStep

# EpisodeStep.outcome codes (uav_sim::EpisodeOutcome, docs/simulator.md).
OUTCOMES = ("none", "success", "crashed_floor", "crashed_tilt", "crashed_press", "crashed_nonfinite",
            "out_back", "out_front", "out_roof", "out_side", "timeout")


class EpisodeReporter:
    """Counts outcomes from the episode topic; one line per episode, one summary at the end."""

    def __init__(self, episodes: int) -> None:
        self.episodes_wanted = episodes
        self.counts: Dict[str, int] = collections.Counter()
        self.collisions = 0
        self.episode_id: Optional[int] = None
        self.episode_return = 0.0
        self.episode_collisions = 0
        # rospy runs each subscription in its own thread: keep odometry by stamp to find the
        # position of the very step that ended the episode.
        self.positions: "collections.OrderedDict[int, Tuple[float, float, float]]" = collections.OrderedDict()
        rospy.Subscriber("mavros/local_position/odom", Odometry, self.on_odom, queue_size=10, tcp_nodelay=True)
        rospy.Subscriber("episode", EpisodeStep, self.on_episode, queue_size=100, tcp_nodelay=True)
        rospy.on_shutdown(self.print_summary)

    def on_odom(self, msg: Odometry) -> None:
        p = msg.pose.pose.position
        self.positions[msg.header.stamp.to_nsec()] = (p.x, p.y, p.z)
        while len(self.positions) > 100:
            self.positions.popitem(last=False)

    def on_episode(self, msg: EpisodeStep) -> None:
        if msg.episode_id != self.episode_id:
            self.episode_id = msg.episode_id
            self.episode_return = 0.0
            self.episode_collisions = 0
        self.episode_return += msg.reward
        self.episode_collisions += int(msg.collided)
        if not (msg.terminated or msg.truncated):
            return
        outcome = OUTCOMES[msg.outcome] if msg.outcome < len(OUTCOMES) else f"outcome {msg.outcome}"
        self.counts[outcome] += 1
        self.collisions += self.episode_collisions
        p = self.positions.get(msg.header.stamp.to_nsec())
        where = f", ended at ({p[0]:.1f}, {p[1]:.1f}, {p[2]:.1f}) m" if p is not None else ""
        print(f"episode {msg.episode_id} layout {msg.layout_id}: {outcome} after {msg.step} steps, "
              f"return {self.episode_return:.1f}, {self.episode_collisions} collision(s){where}", flush=True)
        if self.episodes_wanted and self.finished >= self.episodes_wanted:
            rospy.signal_shutdown(f"{self.finished} episodes flown")

    @property
    def finished(self) -> int:
        return sum(self.counts.values())

    def print_summary(self) -> None:
        n = self.finished
        if n == 0:
            print("summary: no episode finished", flush=True)
            return
        split = ", ".join(f"{k} {v}" for k, v in sorted(self.counts.items()))
        print(f"summary: {n} episodes, {self.counts['success']} successes ({100.0 * self.counts['success'] / n:.0f} %), "
              f"{self.collisions / n:.2f} collisions per episode; {split}", flush=True)


def main() -> int:
    rospy.init_node("episode_monitor")
    EpisodeReporter(int(rospy.get_param("~episodes", 0)))
    rospy.spin()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
