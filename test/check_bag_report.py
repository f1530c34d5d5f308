#!/usr/bin/env python3
"""rostest check (bag_report.test): the outcomes `python -m ppo_trainer.bag_report` prints from a
bag recorded by fly.launch record:=true equal the simulator's. The check follows /uav0/episode
live, stops the recorder once two episodes it saw from step 0 have ended, runs the report as a
user would and compares, per finished episode in the bag: outcome, layout, steps and (for the
episodes recorded from step 0) the return; and it wants a trajectory figure per layout.
On success it deletes the bag and figures (UAVNAV_KEEP_BAG=1 keeps them in /tmp/uavnav_bag_report)."""
import collections
import glob
import os
import re
import shutil
import subprocess
import sys
import threading
import time
import unittest
from typing import Dict, List, Set

import rosnode
import rospy
import rostest
from uav_nav_msgs.msg import EpisodeStep

from ppo_trainer.lcm_codec import OUTCOME_NAMES

NS = "/uav0"
LINE = re.compile(r"^uav0 episode (\d+) layout (\d+): (\S+) after (\d+) steps, return (-?[\d.]+), "
                  r"(\d+) collision\(s\)(, recorded from step \d+)?$")


class LiveEpisodes:
    """What the simulator's episode topic said: the terminal message and return per episode."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.seen_from_start: Set[int] = set()
        self.returns: Dict[int, float] = collections.defaultdict(float)
        self.ends: Dict[int, EpisodeStep] = {}
        self.last_stamp: Dict[int, rospy.Time] = {}
        rospy.Subscriber(NS + "/episode", EpisodeStep, self.on_step, queue_size=10000, tcp_nodelay=True)

    def on_step(self, m: EpisodeStep) -> None:
        with self.lock:
            if self.last_stamp.get(m.episode_id) == m.header.stamp or m.episode_id in self.ends:
                return  # a re-published observation
            self.last_stamp[m.episode_id] = m.header.stamp
            if m.step == 0:
                self.seen_from_start.add(m.episode_id)
            else:
                self.returns[m.episode_id] += m.reward
            if m.terminated or m.truncated:
                self.ends[m.episode_id] = m

    def whole(self) -> List[int]:
        with self.lock:
            return sorted(e for e in self.ends if e in self.seen_from_start)


class BagReportTest(unittest.TestCase):
    def test_report_outcomes_equal_the_simulators(self) -> None:
        rospy.init_node("check_bag_report")
        prefix = rospy.get_param("~bag_prefix")
        live = LiveEpisodes()
        deadline = time.monotonic() + 90.0  # wall: sim time moves with the loop only
        while len(live.whole()) < 2 and time.monotonic() < deadline and not rospy.is_shutdown():
            time.sleep(0.05)
        self.assertGreaterEqual(len(live.whole()), 2, "two episodes did not end within 90 s")

        _, failed = rosnode.kill_nodes([NS + "/record"])
        self.assertEqual(failed, [], "could not stop the recorder")
        bag = None
        deadline = time.monotonic() + 30.0
        while bag is None and time.monotonic() < deadline:
            bags = glob.glob(prefix + "_*.bag")  # .bag.active until rosbag closes it
            bag = bags[0] if bags else None
            time.sleep(0.1)
        self.assertIsNotNone(bag, f"no closed bag {prefix}_*.bag")

        out_dir = prefix + "_report"
        run = subprocess.run([sys.executable, "-m", "ppo_trainer.bag_report", bag, "--out", out_dir],
                             capture_output=True, text=True, timeout=120)
        self.assertEqual(run.returncode, 0, run.stderr)
        print(run.stdout)
        reported = [LINE.match(line) for line in run.stdout.splitlines()]
        reported = [m for m in reported if m is not None]
        compared = 0
        for m in reported:
            episode_id, layout, outcome, steps = int(m.group(1)), int(m.group(2)), m.group(3), int(m.group(4))
            if episode_id not in live.seen_from_start:
                continue  # started before the check subscribed
            end = live.ends.get(episode_id)
            self.assertIsNotNone(end, f"the bag has episode {episode_id} ending, the simulator did not say so")
            self.assertEqual(outcome, OUTCOME_NAMES[end.outcome], f"episode {episode_id}")
            self.assertEqual(layout, end.layout_id, f"episode {episode_id}")
            self.assertEqual(steps, end.step, f"episode {episode_id}")
            if m.group(7) is None:  # recorded whole: the same return
                self.assertAlmostEqual(float(m.group(5)), live.returns[episode_id], delta=0.051)
            compared += 1
        for episode_id in live.whole()[:2]:
            self.assertIn(episode_id, [int(m.group(1)) for m in reported], "a finished episode is missing from the report")
        self.assertGreaterEqual(compared, 2)
        figures = {os.path.basename(line.split(": ", 1)[1]): line.split(": ", 1)[1]
                   for line in run.stdout.splitlines() if line.startswith("figure: ")}
        for m in reported:
            self.assertIn(f"uav0_layout{m.group(2)}.png", figures, "no trajectory figure of a flown layout")
        for f in figures.values():
            self.assertGreater(os.path.getsize(f), 10000, f)
        if not os.environ.get("UAVNAV_KEEP_BAG"):
            shutil.rmtree(os.path.dirname(prefix), ignore_errors=True)


if __name__ == "__main__":
    rostest.rosrun("ppo_trainer", "check_bag_report", BagReportTest)
