#!/usr/bin/env python3
"""rostest: two sim instances in /uav0 and /uav1 do not interfere: each has its own frames,
layout and episodes, both hang under map in one tf tree, and resetting one leaves the other."""
import unittest

import rospy
import rostest
import tf2_ros
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan
from uav_nav_msgs.msg import EpisodeStep
from uav_nav_msgs.srv import ResetEpisode, ResetEpisodeRequest

from check_util import Collector


class TestTwoVehicles(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("check_two_vehicles")
        cls.episodes = {ns: Collector(f"/{ns}/episode", EpisodeStep) for ns in ("uav0", "uav1")}
        cls.buffer = tf2_ros.Buffer(rospy.Duration(10.0))
        cls.listener = tf2_ros.TransformListener(cls.buffer)
        for c in cls.episodes.values():
            assert c.wait_count(1, 30.0), "no episode message"

    def test_each_vehicle_has_its_own_frames(self) -> None:
        for ns in ("uav0", "uav1"):
            scan = rospy.wait_for_message(f"/{ns}/scan", LaserScan, timeout=10.0)
            odom = rospy.wait_for_message(f"/{ns}/mavros/local_position/odom", Odometry, timeout=10.0)
            self.assertEqual(scan.header.frame_id, f"{ns}/laser")
            self.assertEqual((odom.header.frame_id, odom.child_frame_id), (f"{ns}/odom", f"{ns}/base_link"))
            t = self.buffer.lookup_transform("map", f"{ns}/laser", odom.header.stamp, rospy.Duration(10.0))
            self.assertAlmostEqual(t.transform.translation.x, odom.pose.pose.position.x, places=6)
        # One tree: uav1's laser resolves in uav0's body frame through map.
        self.assertTrue(self.buffer.can_transform("uav0/base_link", "uav1/laser", rospy.Time(0), rospy.Duration(5.0)))

    def test_each_vehicle_flies_its_own_layout(self) -> None:
        self.assertEqual(self.episodes["uav0"].latest().layout_id, 0)
        self.assertEqual(self.episodes["uav1"].latest().layout_id, 2)

    def test_reset_of_one_leaves_the_other(self) -> None:
        rospy.wait_for_service("/uav1/reset_episode", timeout=10.0)
        before = self.episodes["uav0"].latest().episode_id
        res = rospy.ServiceProxy("/uav1/reset_episode", ResetEpisode)(ResetEpisodeRequest(layout_id=4, seed=9))
        self.assertTrue(res.success, res.message)
        self.assertIsNotNone(self.episodes["uav1"].wait_for(
            lambda m: m.episode_id == res.episode_id and m.layout_id == 4, 5.0))
        n = self.episodes["uav0"].count()
        self.assertTrue(self.episodes["uav0"].wait_count(n + 5, 5.0))
        after = self.episodes["uav0"].latest()
        self.assertEqual((after.episode_id, after.layout_id), (before, 0))


if __name__ == "__main__":
    rostest.rosrun("uav_sim", "check_two_vehicles", TestTwoVehicles)
