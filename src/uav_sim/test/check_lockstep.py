#!/usr/bin/env python3
"""rostest: lockstep mode. Each setpoint stamped with the latest scan's stamp advances /clock by
exactly one 50 ms control step; duplicate and stale answers advance nothing and are counted; the
control step after an episode's end publishes step 0 of the next episode."""
import re
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock, Log
from sensor_msgs.msg import LaserScan
from uav_nav_msgs.msg import EpisodeStep

from check_util import Collector, wait_connected

NS = "/uav0"
SIM_NODE = NS + "/uav_sim"
PERIOD_NS = 50_000_000


class TestLockstep(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("check_lockstep")
        cls.clocks = Collector("/clock", Clock)
        cls.scans = Collector(NS + "/scan", LaserScan)
        cls.odoms = Collector(NS + "/mavros/local_position/odom", Odometry)
        cls.episodes = Collector(NS + "/episode", EpisodeStep)
        cls.logs = Collector("/rosout", Log, tcp_nodelay=False)
        cls.pub = rospy.Publisher(NS + "/mavros/setpoint_velocity/cmd_vel", TwistStamped, queue_size=100)
        assert wait_connected(cls.pub), "sim does not subscribe the setpoint topic"
        # The sim re-publishes its first observation until answered, so a late start cannot stall.
        assert cls.scans.wait_count(1, 30.0), "no scan"

    def tearDown(self) -> None:
        stamps = [c.clock.to_nsec() for c in self.clocks.all()]
        self.assertTrue(all(b >= a for a, b in zip(stamps, stamps[1:])), "/clock went backwards")

    def answer(self, stamp: rospy.Time, vx: float = 0.0) -> None:
        msg = TwistStamped()
        msg.header.stamp = stamp
        msg.twist.linear.x = vx
        self.pub.publish(msg)

    def latest_scan(self) -> LaserScan:
        return max(self.scans.all(), key=lambda s: s.header.stamp.to_nsec())

    def next_scan(self, after: LaserScan, timeout_s: float = 5.0) -> LaserScan:
        t = after.header.stamp.to_nsec()
        nxt = self.scans.wait_for(lambda s: s.header.stamp.to_nsec() > t, timeout_s)
        self.assertIsNotNone(nxt, "no scan after answering %d ns" % t)
        return nxt

    def step(self, vx: float = 0.0) -> LaserScan:
        s = self.latest_scan()
        self.answer(s.header.stamp, vx)
        return self.next_scan(s)

    def test_answer_advances_clock_by_exactly_one_period(self) -> None:
        s = self.latest_scan()
        for _ in range(25):
            self.answer(s.header.stamp, 0.5)
            n = self.next_scan(s)
            self.assertEqual(n.header.stamp.to_nsec() - s.header.stamp.to_nsec(), PERIOD_NS)
            clock = self.clocks.wait_for(lambda c: c.clock == n.header.stamp, 5.0)
            self.assertIsNotNone(clock, "/clock never reached the new scan's stamp")
            s = n
        self.assertEqual(max(c.clock.to_nsec() for c in self.clocks.all()), s.header.stamp.to_nsec())

    def test_duplicate_and_stale_answers_do_not_advance(self) -> None:
        s = self.latest_scan()
        self.answer(s.header.stamp)
        n = self.next_scan(s)
        logs_start = self.logs.count()
        self.answer(s.header.stamp)                                  # duplicate of an answered scan
        self.answer(rospy.Time(0))                                   # a watchdog's zero
        self.answer(rospy.Time.from_sec(n.header.stamp.to_sec() + 1.0))  # not a published stamp
        time.sleep(1.0)
        self.assertEqual(self.latest_scan().header.stamp, n.header.stamp)
        self.assertEqual(max(c.clock.to_nsec() for c in self.clocks.all()), n.header.stamp.to_nsec())
        # The counters appear in the node's periodic status line (status_period_s 0.5 in the .test).
        pattern = re.compile(r"(\d+) duplicates, (\d+) stale")

        def counted(m: Log) -> bool:
            found = m.name == SIM_NODE and pattern.search(m.msg)
            return bool(found) and int(found.group(1)) >= 1 and int(found.group(2)) >= 2
        self.assertIsNotNone(self.logs.wait_for(counted, 5.0, start=logs_start),
                             "status line does not count the duplicate and stale answers")
        # The right answer still advances it.
        self.answer(n.header.stamp)
        self.assertEqual(self.next_scan(n).header.stamp.to_nsec() - n.header.stamp.to_nsec(), PERIOD_NS)

    def test_episode_and_odometry_carry_the_scan_stamp(self) -> None:
        for _ in range(10):
            n = self.step()
            ep = self.episodes.wait_for(lambda e: e.header.stamp == n.header.stamp, 5.0)
            od = self.odoms.wait_for(lambda o: o.header.stamp == n.header.stamp, 5.0)
            self.assertIsNotNone(ep, "no episode message with the scan's stamp")
            self.assertIsNotNone(od, "no odometry with the scan's stamp")

    def test_episode_end_is_followed_by_step_zero_of_next_episode(self) -> None:
        end = None
        for _ in range(40):  # t_max_steps is 8 in the .test
            n = self.step()
            ep = self.episodes.wait_for(lambda e: e.header.stamp == n.header.stamp, 5.0)
            self.assertIsNotNone(ep)
            if ep.terminated or ep.truncated:
                end = ep
                break
        self.assertIsNotNone(end, "no episode ended within 40 steps although t_max_steps is 8")
        self.assertLessEqual(end.step, 8)
        # The terminal observation was published as such; the next answer starts a new episode.
        n = self.step()
        first = self.episodes.wait_for(lambda e: e.header.stamp == n.header.stamp, 5.0)
        self.assertIsNotNone(first)
        self.assertEqual(first.step, 0)
        self.assertEqual(first.episode_id, end.episode_id + 1)
        self.assertEqual((first.terminated, first.truncated, first.reward), (False, False, 0.0))
        self.assertNotEqual(first.layout_id, end.layout_id)  # ~layouts [0, 1] cycles
        self.assertEqual(first.header.stamp.to_nsec() - end.header.stamp.to_nsec(), PERIOD_NS)


if __name__ == "__main__":
    rostest.rosrun("uav_sim", "check_lockstep", TestLockstep)
