#!/usr/bin/env python3
"""rostest: several vehicles in one lockstep sim share one clock, which advances by exactly 50 ms
once every vehicle has answered its latest scan; a reset of one vehicle publishes its step 0 in
the next common tick."""
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import TwistStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from uav_nav_msgs.msg import EpisodeStep
from uav_nav_msgs.srv import ResetEpisode, ResetEpisodeRequest

from check_util import Collector, wait_connected

VEHICLES = ("uav0", "uav1")
PERIOD_NS = 50_000_000


class TestLockstepFleet(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("check_lockstep_fleet")
        cls.clocks = Collector("/clock", Clock)
        cls.scans = {ns: Collector(f"/{ns}/scan", LaserScan) for ns in VEHICLES}
        cls.episodes = {ns: Collector(f"/{ns}/episode", EpisodeStep) for ns in VEHICLES}
        cls.pubs = {ns: rospy.Publisher(f"/{ns}/mavros/setpoint_velocity/cmd_vel", TwistStamped, queue_size=10)
                    for ns in VEHICLES}
        for ns in VEHICLES:
            assert wait_connected(cls.pubs[ns]), f"sim does not subscribe /{ns}/...cmd_vel"
            assert cls.scans[ns].wait_count(1, 30.0), f"no scan on /{ns}/scan"

    def latest(self, ns: str) -> LaserScan:
        return max(self.scans[ns].all(), key=lambda s: s.header.stamp.to_nsec())

    def answer(self, ns: str, stamp: rospy.Time) -> None:
        msg = TwistStamped()
        msg.header.stamp = stamp
        self.pubs[ns].publish(msg)

    def wait_newer(self, ns: str, stamp: rospy.Time, timeout_s: float):
        t = stamp.to_nsec()
        return self.scans[ns].wait_for(lambda s: s.header.stamp.to_nsec() > t, timeout_s)

    def test_clock_waits_for_every_vehicle(self) -> None:
        for _ in range(5):
            s = self.latest("uav0")
            self.assertEqual(self.latest("uav1").header.stamp, s.header.stamp)
            self.answer("uav0", s.header.stamp)
            self.assertIsNone(self.wait_newer("uav0", s.header.stamp, 0.5), "advanced without uav1's answer")
            self.answer("uav1", s.header.stamp)
            for ns in VEHICLES:
                n = self.wait_newer(ns, s.header.stamp, 5.0)
                self.assertIsNotNone(n, f"{ns} got no scan after both answered")
                self.assertEqual(n.header.stamp.to_nsec() - s.header.stamp.to_nsec(), PERIOD_NS)
            self.assertIsNotNone(self.clocks.wait_for(
                lambda c: c.clock.to_nsec() == s.header.stamp.to_nsec() + PERIOD_NS, 5.0))

    def test_vehicles_have_own_frames_layouts_and_seeds(self) -> None:
        self.assertEqual(self.latest("uav0").header.frame_id, "uav0/laser")
        self.assertEqual(self.latest("uav1").header.frame_id, "uav1/laser")
        first = {ns: self.episodes[ns].all()[0] for ns in VEHICLES}
        self.assertEqual((first["uav0"].layout_id, first["uav1"].layout_id), (0, 1))

    def test_reset_of_one_vehicle_publishes_its_step_zero_at_next_tick(self) -> None:
        s = self.latest("uav0")
        res = rospy.ServiceProxy("/uav1/reset_episode", ResetEpisode)(ResetEpisodeRequest(layout_id=3, seed=77))
        self.assertTrue(res.success, res.message)
        self.answer("uav1", s.header.stamp)  # answers the old episode's scan: stale, ignored
        time.sleep(0.3)
        self.assertIsNone(self.wait_newer("uav1", s.header.stamp, 0.2), "ticked before uav0 answered")
        self.answer("uav0", s.header.stamp)
        ep = self.episodes["uav1"].wait_for(lambda e: e.episode_id == res.episode_id, 5.0)
        self.assertIsNotNone(ep, "uav1's new episode was not published")
        self.assertEqual((ep.step, ep.layout_id), (0, 3))
        self.assertEqual(ep.header.stamp.to_nsec() - s.header.stamp.to_nsec(), PERIOD_NS)
        ep0 = self.episodes["uav0"].wait_for(lambda e: e.header.stamp == ep.header.stamp, 5.0)
        self.assertIsNotNone(ep0)
        self.assertGreater(ep0.step, 0)  # uav0 kept its episode and stepped


if __name__ == "__main__":
    rostest.rosrun("uav_sim", "check_lockstep_fleet", TestLockstepFleet)
